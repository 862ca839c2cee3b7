"""The service layer: scenario resolution, the gates that bound the work, and the result cache.

Routes translate requests into calls of this layer; it calls the core and answers refusals as the API's
errors (ApiError: 422 naming the field, 503 when a gate is full), never as HTTP responses.
An operating point (a scenario's model, modes and both steady states at its speed) is computed once
and kept in an LRU cache keyed by the canonical scenario hash that share ids use, so that one settled
change of the dashboard computes it once for /api/solve, /api/time and the 3D scene alike.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from contextlib import contextmanager
from typing import TYPE_CHECKING, Iterator

from pydantic import ValidationError

from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import Scenario, UnknownPreset, default_preset_name, presets, resolve
from flipflow.core.steady import SAMPLES_PER_PERIOD

from .errors import busy, unprocessable, validation_error
from .limits import SharedLimit, Slot
from .operating_point import (MODEL_ERRORS, OperatingPoint, compute_operating_point,  # noqa: F401 (the
                              operating_point_key, run_model)                          # service's names)
from .schemas import ScenarioRequest

if TYPE_CHECKING:  # the server passes its Metrics; the service needs no Prometheus of its own
    from .telemetry import Metrics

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
        it are bounded by app.api.security.CpuGate, streams by the heavy gate)."""
        return self.cache.get(scenario)

    def model(self, scenario: Scenario, n_samples: int = SAMPLES_PER_PERIOD) -> FlipFlowModel:
        """The scenario's model: the cached operating point's, or a new one (cheap: no solve yet)."""
        hit = self.cache.peek(operating_point_key(scenario, n_samples))
        return hit.model if hit is not None else FlipFlowModel(scenario, n_samples)
