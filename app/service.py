"""The service layer: scenario resolution, the gates that bound the work, and the result cache.

Routes translate requests into calls of this layer; it calls the core and knows nothing of JSON.
An operating point (a scenario's model, modes and both steady states at its speed) is computed once
and kept in an LRU cache keyed by the canonical scenario hash that share ids use, so that one settled
change of the dashboard computes it once for /api/solve, /api/time and the 3D scene alike.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Any, Callable, Iterator

from pydantic import ValidationError

from flipflow.core.harmonic import ModelNotFinite
from flipflow.core.impact import QuadratureTooLarge
from flipflow.core.model import FlipFlowModel, design_warnings
from flipflow.core.results import SolveResult
from flipflow.core.scenario import Scenario, UnknownPreset, default_preset_name, presets, resolve
from flipflow.core.steady import SAMPLES_PER_PERIOD, FeedbackNotConverged

from .errors import busy, unprocessable, validation_error
from .metrics import Metrics
from .schemas import ScenarioRequest
from .serialize import NotFinite
from .store import scenario_id
from .streaming import SharedLimit, Slot

MODEL_ERRORS: tuple[type[Exception], ...] = (ModelNotFinite, QuadratureTooLarge, FeedbackNotConverged, NotFinite)
CACHE_SIZE = 64  # operating points kept (a few kB of harmonics each, plus the model)


def resolve_request(req: ScenarioRequest) -> tuple[Scenario, str]:
    """Preset + overrides as a validated scenario, or a 422 naming the field."""
    name = req.preset or default_preset_name()
    try:
        return resolve(name, req.params), name
    except UnknownPreset:
        raise unprocessable("preset", f"unknown preset {name!r}; one of {', '.join(presets())}") from None
    except ValidationError as exc:
        raise validation_error(exc) from None


def run_model(fn: Callable[[], Any]) -> Any:
    """Call the core; model failures on valid input become 422 with the reason."""
    try:
        return fn()
    except MODEL_ERRORS as exc:
        raise unprocessable("scenario", str(exc)) from None


class Gate:
    """At most n holders at once, at most half of them one client's (the request's CLIENT); a request that
    finds no free place, or its client's share taken, gets 503 with Retry-After."""

    def __init__(self, n: int, what: str, share: int | None = None):
        self.limit, self.what = SharedLimit(n, share), what

    def slot(self) -> Slot:
        """Enter, and return the held place (released once: by a stream when it ends, a run's thread, ...)."""
        refused, release = self.limit.acquire()
        if refused is not None:
            raise busy(f"{self.what} ({refused})")
        return Slot(release)

    @contextmanager
    def held(self) -> Iterator[None]:
        slot = self.slot()
        try:
            yield
        finally:
            slot.release()


@dataclass(frozen=True)
class OperatingPoint:
    """A scenario solved at its operating speed: the model and its SolveResult (modes, both steady states)."""

    key: str
    model: FlipFlowModel
    solve: SolveResult

    @property
    def scenario(self) -> Scenario:
        return self.model.scenario

    def with_margin(self, resonance_margin: float) -> SolveResult:
        """The result with its warnings for another resonance margin (the steady state is the same)."""
        r = self.solve
        return replace(r, warnings=design_warnings(r.modal, r.omega, r.impact, resonance_margin))


def compute_operating_point(scenario: Scenario, n_samples: int = SAMPLES_PER_PERIOD) -> OperatingPoint:
    """Solve a scenario at its operating speed (no cache): model, modes, both steady states."""
    model = FlipFlowModel(scenario, n_samples)
    return OperatingPoint(operating_point_key(scenario, n_samples), model, run_model(model.run_solve))


def operating_point_key(scenario: Scenario, n_samples: int = SAMPLES_PER_PERIOD) -> str:
    """The canonical scenario hash (as share ids are made) with the resolution of the steady state."""
    return scenario_id({"params": scenario.model_dump(), "n_samples": n_samples})


class ResultCache:
    """LRU of operating points; concurrent requests for the same scenario compute it once."""

    def __init__(self, metrics: Metrics, size: int = CACHE_SIZE):
        self.metrics, self.size = metrics, size
        self._items: OrderedDict[str, OperatingPoint] = OrderedDict()
        self._lock = threading.Lock()
        self._computing: dict[str, threading.Lock] = {}

    def get(self, scenario: Scenario, n_samples: int = SAMPLES_PER_PERIOD) -> OperatingPoint:
        key = operating_point_key(scenario, n_samples)
        hit = self.peek(key)
        if hit is not None:
            self.metrics.cache_hits.inc()
            return hit
        with self._lock:
            computing = self._computing.setdefault(key, threading.Lock())
        with computing:  # a second request for the same key waits for the first one's result
            hit = self.peek(key)
            if hit is not None:
                self.metrics.cache_hits.inc()
                return hit
            self.metrics.cache_misses.inc()
            point = compute_operating_point(scenario, n_samples)
            self.metrics.operating_point_solves.inc()
            with self._lock:
                self._items[key] = point
                while len(self._items) > self.size:
                    self._items.popitem(last=False)
                self._computing.pop(key, None)
            return point

    def peek(self, key: str) -> OperatingPoint | None:
        with self._lock:
            hit = self._items.get(key)
            if hit is not None:
                self._items.move_to_end(key)
            return hit


class Service:
    """What the routes call: resolution, gates, the cache. One per app."""

    def __init__(self, metrics: Metrics, heavy_concurrency: int):
        self.metrics = metrics
        self.cache = ResultCache(metrics)
        self.heavy = Gate(heavy_concurrency, "other computations")  # sweeps, time responses, studies, run-ups

    resolve = staticmethod(resolve_request)

    def operating_point(self, scenario: Scenario) -> OperatingPoint:
        """The scenario's operating point, from the cache or computed (the CPU-bound routes that ask for
        it are bounded by app.security.CpuGate, streams by the heavy gate)."""
        return self.cache.get(scenario)

    def model(self, scenario: Scenario, n_samples: int = SAMPLES_PER_PERIOD) -> FlipFlowModel:
        """The scenario's model: the cached operating point's, or a new one (cheap: no solve yet)."""
        hit = self.cache.peek(operating_point_key(scenario, n_samples))
        return hit.model if hit is not None else FlipFlowModel(scenario, n_samples)
