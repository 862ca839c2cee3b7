"""The request models of a design-space study (POST /api/studies): grid axes, Monte Carlo and Sobol'
fields, an optimisation's decisions, goals and limits, and the study spec that holds one of them."""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import BaseModel, ConfigDict, Field

from flipflow.core.sensitivity import SOBOL_MAX_RUNS
from flipflow.core.targets import Targets

from ..api.schemas import EXAMPLE_PRESET, EXAMPLE_STUDY_FIELD, EXAMPLE_STUDY_VALUES, ScenarioRequest, with_example

MAX_SAMPLES = 20_000
STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


class GridAxis(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    min: float
    max: float
    n: int = Field(11, ge=2, le=201)  # LIMITS["grid_points_per_axis"]


class SampledField(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    dist: Literal["uniform", "normal"] = "uniform"
    low: Optional[float] = None  # default: the field's valid range
    high: Optional[float] = None
    mean: Optional[float] = None
    std: Optional[float] = Field(None, gt=0)


class MonteCarlo(BaseModel):
    model_config = STRICT
    n: int = Field(1000, ge=1, le=MAX_SAMPLES)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    fields: list[SampledField] = Field(..., min_length=1, max_length=10)


class SobolField(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    dist: Literal["uniform", "normal", "loguniform"] = "uniform"
    a: float = Field(..., description="uniform/loguniform: LOW; normal: MEAN")
    b: float = Field(..., description="uniform/loguniform: HIGH; normal: STD (truncated to the field's range)")


class Sobol(BaseModel):
    """Sobol' indices: N base points (a power of 2), N·(D + 2) model runs (N·(2D + 2) with second order)."""

    model_config = STRICT
    n: int = Field(256, ge=2, le=SOBOL_MAX_RUNS)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    second_order: bool = False
    fields: list[SobolField] = Field(..., min_length=1, max_length=20)


class Vary(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    min: float
    max: float


class Goal(BaseModel):
    model_config = STRICT
    metric: str = Field(..., max_length=64)
    sense: Literal["maximize", "minimize", "target"]
    target: Optional[float] = None


class Limit(BaseModel):
    model_config = STRICT
    metric: str = Field(..., max_length=64)
    sense: Literal[">=", "<="]
    limit: float


class Optimize(BaseModel):
    """Constrained optimisation (differential evolution, seeded); two objectives give a Pareto front."""

    model_config = STRICT
    vary: list[Vary] = Field(..., min_length=1, max_length=10)
    objectives: list[Goal] = Field(..., min_length=1, max_length=2)
    constraints: list[Limit] = Field(default_factory=list, max_length=20)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    popsize: int = Field(10, ge=2, le=50)
    maxiter: int = Field(30, ge=1, le=200)
    meet_targets: bool = Field(False, description="add every design target's pass band to the constraints")
    targets: Optional[Targets] = Field(None, description="the design targets meet_targets uses (SI; schema: "
                                                         "targets); unnamed ones keep their defaults")


class StudySpec(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "kind": "grid", "title": "material mass, section 5",
                                 "grid": [{"field": EXAMPLE_STUDY_FIELD, "min": min(EXAMPLE_STUDY_VALUES),
                                           "max": max(EXAMPLE_STUDY_VALUES), "n": len(EXAMPLE_STUDY_VALUES)}]})
    kind: Literal["grid", "monte_carlo", "sobol", "optimize"]
    grid: list[GridAxis] = Field(default_factory=list, max_length=3)
    monte_carlo: Optional[MonteCarlo] = None
    sobol: Optional[Sobol] = None
    optimize: Optional[Optimize] = None
    title: Optional[str] = Field(None, max_length=200)


REQUESTS = {"studies_grid_axis": GridAxis, "studies_monte_carlo": MonteCarlo, "studies_sampled_field": SampledField,
            "studies_sobol": Sobol, "studies_sobol_field": SobolField, "studies_optimize": Optimize}  # schema: requests
