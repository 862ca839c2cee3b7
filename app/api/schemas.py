"""Request and response models of the HTTP API (units in every name)."""

from __future__ import annotations

from typing import Any, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, model_validator

from flipflow.core.scenario import default_preset_name, field_range, presets
from flipflow.core.study import PAPER_STUDY_VALUES
from flipflow.core.sweep import SWEEP_SPAN_OF_SPEED, default_sweep_max_hz
from flipflow.core.checks import RUBBER_HEIGHT_M
from flipflow.core.presentation import factor
from flipflow.core.springs import BLOCK_LENGTH_RANGE_M, MAX_SPRINGS
from flipflow.core.targets import DEFAULT_TARGETS, Targets, check_ordered
from flipflow.core.verdicts import KEY_FIGURE_NAMES

STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)

# request limits of the HTTP API (GET /api/schema serves them under limits.api)
MAX_SWEEP_POINTS = 1000
SWEEP_SAMPLES = (512, 1024, 2048)
MAX_STUDY_VALUES = 8
MAX_STUDY_POINTS = 300
MAX_TIME_POINTS = 200_000
MAX_DURATION_S = 60.0
MAX_WINDOW_POINTS = 400
# the command line runs on the user's own machine and allows larger sweeps (limits.cli)
CLI_MAX_SWEEP_POINTS = 2000
CLI_SWEEP_SAMPLES = (512, 1024, 2048, 4096)

# request examples (/docs prefills "Try it out" with them): the default preset and section 5's material-mass study
EXAMPLE_PRESET = default_preset_name()
EXAMPLE_STUDY_FIELD, _, EXAMPLE_STUDY_VALUES = PAPER_STUDY_VALUES["material_mass"]
EXAMPLE_PARAMS = {EXAMPLE_STUDY_FIELD: EXAMPLE_STUDY_VALUES[-1]}


def with_example(example: dict[str, Any], config: ConfigDict = STRICT) -> ConfigDict:
    """`config` plus ONE request example in the model's JSON schema (Swagger UI prefills the body with it).

    A subclass inherits its parent's config, example included: every concrete request model sets its own."""
    return ConfigDict(**config, json_schema_extra={"examples": [example]})


class ScenarioRequest(BaseModel):
    """A preset (default: the default preset) with some fields overridden."""

    model_config = STRICT
    preset: Optional[str] = Field(None, max_length=64, description="preset name")
    params: dict[str, Any] = Field(default_factory=dict, description="scenario fields overriding the preset")


class ChecksInput(BaseModel):
    """Inputs of the design checks (defaults: the paper's rubber height and the design targets).

    resonance_margin and the allowed strains are views of the targets (their fail thresholds); a
    request's `targets` overrides them."""

    model_config = STRICT
    resonance_margin: float = Field(DEFAULT_TARGETS.resonance_flag_margin, gt=0, le=1,
                                    description="fail threshold of the resonance margin (targets: "
                                                "resonance_margin_min warn end)")
    rubber_height_m: float = Field(RUBBER_HEIGHT_M, gt=0, le=1)
    allowed_shear_strain: float = Field(DEFAULT_TARGETS.allowed_shear_strain, gt=0, le=5)
    allowed_compression_strain: float = Field(DEFAULT_TARGETS.allowed_compression_strain, gt=0, le=5)


TARGETS_FIELD = Field(None, description="design targets overriding the defaults (SI; schema: targets); "
                                        "targets not named keep their defaults")


class KpiBand(BaseModel):
    """Allowed band of a key figure in its API unit (GET /api/schema: kpis); null is an open end."""

    model_config = STRICT
    pass_: tuple[Optional[float], Optional[float]] = Field(..., alias="pass")
    warn: tuple[Optional[float], Optional[float]]

    @model_validator(mode="after")
    def _ordered(self) -> "KpiBand":
        check_ordered(self.pass_, self.warn)
        return self


class SolveRequest(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "params": EXAMPLE_PARAMS})
    checks: ChecksInput = Field(default_factory=ChecksInput)
    kpi_bands: dict[Literal[KEY_FIGURE_NAMES], KpiBand] = Field(
        default_factory=dict, description="bands of the key figures overriding the defaults (schema: kpis, API "
                                          "units); a view of the targets, which `targets` overrides")
    targets: Optional[Targets] = TARGETS_FIELD
    viewer_token: Optional[str] = Field(None, pattern=r"^[A-Za-z0-9_-]{8,64}$",
                                        description="a page's 3D viewer token: its scene shows this solve")
    same_machine_speed_rpm: Optional[float] = Field(
        None, ge=field_range("speed_rpm")[0], le=field_range("speed_rpm")[1], description="solve the scenario's machine moved to this speed as sweeps move it "
        "(T, t1, m0e scaled, MODEL.md s.5; as POST /api/same-machine); the answer's params are the moved scenario")


class WindowRequest(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "n_points": 41})
    f_min_hz: float = Field(5.0, ge=0.1, le=200)
    f_max_hz: float = Field(25.0, ge=0.1, le=200)
    n_points: int = Field(81, ge=2, le=MAX_WINDOW_POINTS)
    main_amplitude_min_mm: Optional[float] = Field(
        None, ge=0, le=1000, description="0-peak; null: the main-frame stroke's pass band's lower end / 2 (targets)")
    main_amplitude_max_mm: Optional[float] = Field(
        None, ge=0, le=1000, description="0-peak; null: the main-frame stroke's pass band's upper end / 2 (targets)")
    relative_amplitude_max_mm: Optional[float] = Field(
        None, ge=0, le=1000, description="0-peak of max(x2, y2); null: the floating-frame stroke's pass band's "
                                         "upper end / 2 (targets)")
    resonance_margin: Optional[float] = Field(
        None, ge=0, le=1, description="null: the resonance margin's fail threshold (targets)")
    targets: Optional[Targets] = TARGETS_FIELD


class SpeedMoveRequest(ScenarioRequest):
    """The same machine at another speed (MODEL.md s.5): the scenario written out at `speed_rpm`."""

    model_config = with_example({"preset": EXAMPLE_PRESET,
                                 "speed_rpm": round(presets()[EXAMPLE_PRESET].scenario.speed_rpm * 1.1)})
    speed_rpm: float = Field(..., ge=field_range("speed_rpm")[0], le=field_range("speed_rpm")[1],
                             description="the speed to move the machine to [rpm]")


class RunUpRequest(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "ramp_time_s": 4.0, "points": 1000})
    ramp_time_s: float = Field(8.0, gt=0.1, le=30)
    settle_time_s: float = Field(1.0, ge=0, le=10)
    direction: Literal["up", "down"] = "up"
    with_impact: bool = False
    points: int = Field(2000, ge=100, le=20_000)


class SweepRequest(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "n_points": 30, "samples_per_period": SWEEP_SAMPLES[0]})
    f_min_hz: float = Field(1.0, ge=0.1, le=200)
    f_max_hz: Optional[float] = Field(
        None, ge=0.1, le=200, json_schema_extra={"of_speed": SWEEP_SPAN_OF_SPEED},
        description=f"null: {SWEEP_SPAN_OF_SPEED:g} × the operating frequency n/60, so that the modes near 3× the "
                    "speed are in range")
    n_points: int = Field(200, ge=2, le=MAX_SWEEP_POINTS)
    with_impact: bool = True
    block: int = Field(20, ge=1, le=200, description="frequencies per NDJSON line")
    samples_per_period: Literal[SWEEP_SAMPLES] = Field(
        2048, description="launch times per period: 2048 is the reference resolution; 1024 and 512 are faster "
                          "but coarser (1024: 2.3e-4 from 2048 on the default preset up to 30 Hz, up to 4e-3 of an "
                          "amplitude on other scenarios)")

    def f_max_for(self, speed_rpm: float) -> float:
        """The highest frequency [Hz]: the given one, else the default of the scenario's speed."""
        return default_sweep_max_hz(speed_rpm) if self.f_max_hz is None else self.f_max_hz


class CliSweepRequest(SweepRequest):
    """The command line's sweep: the same fields with the larger local limits (limits.cli)."""

    n_points: int = Field(200, ge=2, le=CLI_MAX_SWEEP_POINTS)
    samples_per_period: Literal[CLI_SWEEP_SAMPLES] = Field(2048, description=SweepRequest.model_fields[
        "samples_per_period"].description)


class TimeRequest(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "duration_s": 1.0})
    duration_s: float = Field(5.0, gt=0, le=MAX_DURATION_S)
    samples_per_period: int = Field(64, ge=8, le=512)
    chunk_points: int = Field(4000, ge=100, le=50_000, description="samples per NDJSON line")


class StudyRequest(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "field": EXAMPLE_STUDY_FIELD,
                                 "values": list(EXAMPLE_STUDY_VALUES), "n_points": 30})
    field: str = Field(..., max_length=64, description="numeric scenario field to vary")
    values: list[float] = Field(..., min_length=1, max_length=MAX_STUDY_VALUES)
    f_min_hz: float = Field(1.0, ge=0.1, le=200)
    f_max_hz: float = Field(30.0, ge=0.1, le=200)
    n_points: int = Field(100, ge=2, le=MAX_STUDY_POINTS)


def paper_spring_example(schema: dict[str, Any], cls: type[BaseModel]) -> None:
    """The request's one example: the paper's rubber spring (the fields' defaults) by E and G, no shore_hs."""
    schema["examples"] = [{name: cls.model_fields[name].default for name in ("a_mm", "b_mm", "h_mm", "E_MPa", "G_MPa")}]


class SpringsRequest(BaseModel):
    """One rubber spring (eqs 1-9) by its size and E and G, or by its Shore hardness."""

    model_config = ConfigDict(**STRICT, json_schema_extra=paper_spring_example)
    a_mm: float = Field(240.0, ge=BLOCK_LENGTH_RANGE_M[0] * factor("m", "mm"),
                        le=BLOCK_LENGTH_RANGE_M[1] * factor("m", "mm"), description="length a")
    b_mm: float = Field(80.0, ge=1, le=2000, description="width b")
    h_mm: float = Field(40.0, ge=1, le=2000, description="height h")
    E_MPa: Optional[float] = Field(1.8, ge=0.01, le=1000)
    G_MPa: Optional[float] = Field(0.6, ge=0.01, le=1000)
    shore_hs: Optional[float] = Field(None, ge=20, le=90, description="Shore hardness; overrides E and G (eqs 1-2)")
    count: int = Field(1, ge=1, le=MAX_SPRINGS)
    match_k2x_N_per_m: Optional[float] = Field(
        None, ge=field_range("k2x_N_per_m")[0], le=field_range("k2x_N_per_m")[1],
        description="choose count and a_mm so that the springs reproduce this shear stiffness (eq 4 solved "
                    "for a, from the given a_mm's nearest count; b, h and the rubber kept); the answer carries them")


class SpringsResponse(BaseModel):
    E_MPa: float
    G_MPa: float
    shape_coefficient_q: float
    area_ratio_phi: float
    compression_factor_K: float
    kx_one_kN_per_m: float
    ky_one_kN_per_m: float
    ratio_ky_over_kx: float
    count: int
    a_mm: float
    k2x_N_per_m: float
    k2y_N_per_m: float
    paper_printed: dict[str, float]


class ScenarioSave(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "params": EXAMPLE_PARAMS,
                                 "title": "paper machine, heavier material load"})
    title: Optional[str] = Field(None, max_length=200)
    view: dict[str, Any] = Field(default_factory=dict, description="the dashboard's view state")
    private: bool = Field(False, description="store under a random id instead of the content hash")


class ScenarioSaved(BaseModel):
    id: str
    url: str


class StoredScenario(BaseModel):
    id: str
    schema_version: int
    preset: str
    params: dict[str, Any]
    title: Optional[str]
    view: dict[str, Any]


class PresetInfo(BaseModel):
    name: str
    title: str
    description: str
    params: dict[str, Any]
    provenance: dict[str, str]


class PresetsResponse(BaseModel):
    default: str
    presets: list[PresetInfo]
    fields: dict[str, dict[str, Any]]


class DofMm(BaseModel):
    amplitude_mm: float
    offset_mm: float
    max_mm: float
    min_mm: float


class DofRad(BaseModel):
    amplitude_rad: float
    offset_rad: float
    max_rad: float
    min_rad: float


class DofTable(BaseModel):
    x1: DofMm
    y1: DofMm
    x2: DofMm
    y2: DofMm
    phi: DofRad


class ImpactForceSummary(BaseModel):
    Fx_max_N: float
    Fx_min_N: float
    Fx_mean_N: float
    Fy_max_N: float
    Fy_min_N: float
    Fy_mean_N: float
    M1_max_N_m: float
    M1_min_N_m: float
    M1_mean_N_m: float
    Fx_max_over_P: float
    Fy_max_over_P: float
    mean_flying_fraction: float


class SolveResponse(BaseModel):
    model_config = ConfigDict(extra="allow")
    preset: str
    params: dict[str, Any]
    provenance: dict[str, str]
    natural_frequencies_hz: list[float]
    operating_frequency_hz: float
    excitation_force_N: float
    B_m: float
    psi_rad: float
    B_noimpact_m: float
    psi_noimpact_rad: float
    without_impact: DofTable
    with_impact: DofTable
    amplitude_change: dict[str, Optional[float]]
    impact_force: ImpactForceSummary
    impact_feedback: dict[str, Any]
    modes: list[dict[str, Any]]
    period: dict[str, Any]
    warnings: list[str]


