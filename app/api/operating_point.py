"""An operating point: a scenario solved at its operating speed (model, modes, both steady states),
and the translation of the model's refusals on valid input into a 422 (no web stack: the library,
the service's cache and the design report share it)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable

from flipflow.core.harmonic import ModelNotFinite
from flipflow.core.impact import QuadratureTooLarge
from flipflow.core.model import FlipFlowModel, design_warnings
from flipflow.core.results import SolveResult
from flipflow.core.scenario import Scenario
from flipflow.core.steady import SAMPLES_PER_PERIOD, FeedbackNotConverged

from .errors import unprocessable
from .ids import scenario_id
from .serialize import NotFinite

MODEL_ERRORS: tuple[type[Exception], ...] = (ModelNotFinite, QuadratureTooLarge, FeedbackNotConverged, NotFinite)


def run_model(fn: Callable[[], Any]) -> Any:
    """Call the core; model failures on valid input become 422 with the reason."""
    try:
        return fn()
    except MODEL_ERRORS as exc:
        raise unprocessable("scenario", str(exc)) from None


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
