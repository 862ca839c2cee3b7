"""Design checks beyond the paper: resonance margins, indicators, operating window, run-up.

Everything here is flipflow's own engineering practice, not the paper's; each
definition is stated in its docstring. SI in and out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .impact import ImpactInputs, screen_forces_at
from .matrices import DOFS
from .model import HARMONICS_CHECKED, RESONANCE_MARGIN, FlipFlowModel, resonance_distances, resonance_text
from .modal import ModalResult
from .results import SolveResult
from .scenario import Scenario, ValidationError, validation_reason
from .si import G_M_S2, rad_s_to_rpm
from .speed import same_machine_at
from .targets import DEFAULT_TARGETS, Targets
from .steady import PeriodicResponse, eq41_impact_rows, excitation_vector, harmonic_only, motion_of


RUBBER_HEIGHT_M = 0.04  # the paper's rubber spring height h


@dataclass(frozen=True)
class CheckLimits:
    """Inputs of the checks (defaults: the paper's rubber height and the default design targets)."""

    resonance_margin: float = DEFAULT_TARGETS.resonance_flag_margin  # below it a resonance is flagged (fail)
    rubber_height: float = RUBBER_HEIGHT_M  # h of the shear springs [m]
    allowed_shear_strain: float = DEFAULT_TARGETS.allowed_shear_strain
    allowed_compression_strain: float = DEFAULT_TARGETS.allowed_compression_strain
    resonance_pass_margin: float = DEFAULT_TARGETS.resonance_pass_margin  # the Campbell diagram's pass band

    @classmethod
    def of(cls, targets: Targets, rubber_height: float = RUBBER_HEIGHT_M) -> "CheckLimits":
        """The checks' limits under the design targets."""
        return cls(targets.resonance_flag_margin, rubber_height, targets.allowed_shear_strain,
                   targets.allowed_compression_strain, targets.resonance_pass_margin)


@dataclass(frozen=True)
class ResonanceMargin:
    mode: int  # 0-based, ascending frequency
    dominant_dof: str
    natural_frequency: float  # [rad/s]
    harmonic: int  # k of k·ω
    excitation_frequency: float  # k·ω [rad/s]
    relative_distance: float  # (ω_n - k·ω)/(k·ω)
    flagged: bool


def resonance_margins(modal: ModalResult, omega: float, margin: float = RESONANCE_MARGIN) -> list[ResonanceMargin]:
    """Every natural frequency against ω, 2ω and 3ω (the impact force excites superharmonics)."""
    wn = modal.natural_frequencies_rad_s
    d = resonance_distances(wn, omega)
    return [ResonanceMargin(i, modal.dominant_dof(i), float(wn[i]), k, k * omega, float(d[i, j]), bool(abs(d[i, j]) < margin))
            for i in range(len(wn)) for j, k in enumerate(HARMONICS_CHECKED)]


CAMPBELL_SPEED_SPAN = 2.0  # the Campbell diagram shows speeds from 0 to this multiple of the operating speed
CAMPBELL_HEADROOM = 1.1  # and frequencies up to 10 % above the highest mode and above the top order at ω


@dataclass(frozen=True)
class CampbellCrossing:
    mode: int  # 0-based, ascending frequency
    dominant_dof: str
    natural_frequency_rad_s: float  # ω_n
    harmonic: int  # k of the k× speed line
    speed_rad_s: float  # ω_n/k: the speed whose k-th harmonic meets ω_n
    relative_distance: float  # (ω_n/k - ω)/ω = (ω_n - k·ω)/(k·ω), the resonance margin's distance
    flagged: bool  # inside the resonance margin


@dataclass(frozen=True)
class CampbellDiagram:
    """Natural frequencies against speed: M and K do not depend on speed (no gyroscopic terms), so each
    mode is a horizontal line ω_n and meets the k× speed line at ω_n/k."""

    natural_frequencies_rad_s: list[float]  # ω_n, ascending
    dominant_dofs: list[str]
    operating_speed_rad_s: float  # ω
    margin: float  # relative band around ω: the fail threshold (closer crossings are flagged)
    max_speed_rad_s: float  # the diagram spans speeds 0..max_speed_rad_s
    max_frequency_rad_s: float  # and frequencies 0..max_frequency_rad_s
    crossings: list[CampbellCrossing]  # those at speeds up to max_speed_rad_s
    pass_margin: float | None = None  # the wider band a margin must clear to pass (at least `margin`)


def campbell_crossings(modal: ModalResult, omega: float, margin: float = RESONANCE_MARGIN,
                       max_speed_rad_s: float = math.inf) -> list[CampbellCrossing]:
    """Every mode on the k× speed lines (k in HARMONICS_CHECKED) at the speed ω_n/k ≤ max_speed_rad_s, with the
    relative distance from the operating speed ω of `resonance_margins` (the same numbers)."""
    return [CampbellCrossing(r.mode, r.dominant_dof, r.natural_frequency, r.harmonic, r.natural_frequency / r.harmonic,
                             r.relative_distance, r.flagged)
            for r in resonance_margins(modal, omega, margin) if r.natural_frequency / r.harmonic <= max_speed_rad_s]


def campbell_diagram(modal: ModalResult, omega: float, margin: float = RESONANCE_MARGIN,
                     pass_margin: float = DEFAULT_TARGETS.resonance_pass_margin) -> CampbellDiagram:
    """The Campbell diagram at the operating speed ω: speeds 0..CAMPBELL_SPEED_SPAN·ω, frequencies up to
    CAMPBELL_HEADROOM × the larger of the highest mode and max(k)·ω, and the crossings in that span."""
    wn = modal.natural_frequencies_rad_s
    max_speed = CAMPBELL_SPEED_SPAN * omega
    max_frequency = CAMPBELL_HEADROOM * max(float(np.max(wn)), max(HARMONICS_CHECKED) * omega)
    return CampbellDiagram([float(w) for w in wn], [modal.dominant_dof(i) for i in range(len(wn))], omega, margin,
                           max_speed, max_frequency, campbell_crossings(modal, omega, margin, max_speed),
                           max(margin, pass_margin))


def excitation_line_amplitude(q: np.ndarray, beta: float) -> float:
    """Amplitude of the main frame's displacement along the excitation direction, x1·cos β + y1·sin β."""
    s = q[0] * math.cos(beta) + q[1] * math.sin(beta)
    return float((s.max() - s.min()) / 2)


@dataclass(frozen=True)
class TransmittedForce:
    """Force of the isolation springs on the foundation, per side (±l2), screen axes [N]."""

    side: str  # "feed" (+l2) or "discharge" (-l2)
    horizontal_amplitude: float
    horizontal_mean: float
    vertical_amplitude: float
    vertical_mean: float


@dataclass(frozen=True)
class Indicators:
    """The figures a screen designer checks, over one steady period (normally with impact)."""

    machine_index: float  # K = A·ω²/g
    excitation_line_amplitude: float  # A [m], 0-peak along the excitation line
    main_stroke_pp: float  # 2A, peak-to-peak along the excitation line [m]
    panel_accel_m_s2: float  # T, the panel acceleration amplitude at this speed
    stroke_x2_pp: float  # peak-to-peak [m]
    stroke_y2_pp: float
    floating_accel_peak: float  # max √(ẍ2² + ÿ2²), relative to the main frame [m/s²]
    shear_strain: float  # x2 amplitude / h
    compression_strain: float  # y2 amplitude / h
    shear_strain_ok: bool
    compression_strain_ok: bool
    transmitted: list[TransmittedForce]
    isolation_ratio: float  # max |F_tr - mean| / P, F_tr the total transmitted force vector
    side_isolation_ratio: tuple[float, ...]  # per side (order of `transmitted`): max |F_side - mean| / (P/2)
    foundation_force: float  # the larger side's vertical dynamic amplitude [N]
    foundation_force_ratio: float  # foundation_force / (P/2), P/2 each side's share of the excitation


def _amp_mean(x: np.ndarray) -> tuple[float, float]:
    return float((x.max() - x.min()) / 2), float(x.mean())


def _samples(response: PeriodicResponse) -> int:
    """Waveform samples for the checks: 2048, or every harmonic of a finer steady state."""
    return max(2048, 2 * response.harmonics.shape[0])


SIDES = (("feed", 1.0), ("discharge", -1.0))  # at +l2 and -l2


def _side_forces(model: FlipFlowModel, response: PeriodicResponse, n: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Horizontal force per side (k1x·x1 + c1x·ẋ1)/2 and each side's vertical (k1y·(y1 ± l2·φ) + c1y·(ẏ1 ± l2·φ̇))/2."""
    m = model.machine
    _, q = response.waveform(n)
    v = response.velocity_waveform(n)
    horizontal = (m.k1x * q[0] + m.c1x * v[0]) / 2
    verticals = [(m.k1y * (q[1] + sign * m.l2 * q[4]) + m.c1y * (v[1] + sign * m.l2 * v[4])) / 2 for _, sign in SIDES]
    return horizontal, verticals


def transmitted_forces(model: FlipFlowModel, response: PeriodicResponse,
                       n: int | None = None) -> tuple[list[TransmittedForce], np.ndarray]:
    """Force of the isolation springs on the foundation per side (`_side_forces`), amplitudes and means.

    Returns the two sides and the total force vector over the period (2, n).
    """
    return _summarised(*_side_forces(model, response, n or _samples(response)))


def _summarised(horizontal: np.ndarray, verticals: list[np.ndarray]) -> tuple[list[TransmittedForce], np.ndarray]:
    sides = [TransmittedForce(name, *_amp_mean(horizontal), *_amp_mean(v)) for (name, _), v in zip(SIDES, verticals)]
    return sides, np.stack([2 * horizontal, sum(verticals)])


def _dynamic_peak(vector: np.ndarray) -> float:
    """max over the period of |F - mean F| for a force vector (2, n)."""
    dyn = vector - vector.mean(axis=1, keepdims=True)
    return float(np.max(np.hypot(dyn[0], dyn[1])))


def indicators(model: FlipFlowModel, response: PeriodicResponse, P: float, T: float,
               limits: CheckLimits = CheckLimits()) -> Indicators:
    """The figures a screen designer checks, from the steady state `response` (normally with impact);
    P the excitation force [N], T the panel acceleration amplitude [m/s²] at this speed.

    Floating-frame acceleration: ẍ2, ÿ2 from the periodic response's harmonics (-k²ω² X̂_k).
    Foundation force: each side's vertical dynamic amplitude against its share P/2 of the excitation,
    so that rocking (opposite vertical forces at ±l2) cannot hide in the total.
    """
    m = model.machine
    n = _samples(response)
    horizontal, verticals = _side_forces(model, response, n)
    sides, total = _summarised(horizontal, verticals)
    _, q = response.waveform(n)
    acc = response.derivative().derivative().waveform(n)[1]
    A = excitation_line_amplitude(q, m.beta)
    x2_amp, _ = _amp_mean(q[2])
    y2_amp, _ = _amp_mean(q[3])
    shear, comp = x2_amp / limits.rubber_height, y2_amp / limits.rubber_height
    foundation = max(t.vertical_amplitude for t in sides)
    return Indicators(
        machine_index=A * response.omega**2 / G_M_S2, excitation_line_amplitude=A, main_stroke_pp=2 * A,
        panel_accel_m_s2=T, stroke_x2_pp=2 * x2_amp, stroke_y2_pp=2 * y2_amp,
        floating_accel_peak=float(np.max(np.hypot(acc[2], acc[3]))), shear_strain=shear, compression_strain=comp,
        shear_strain_ok=shear <= limits.allowed_shear_strain,
        compression_strain_ok=comp <= limits.allowed_compression_strain,
        transmitted=sides, isolation_ratio=_dynamic_peak(total) / P,
        side_isolation_ratio=tuple(_dynamic_peak(np.stack([horizontal, v])) / (P / 2) for v in verticals),
        foundation_force=foundation, foundation_force_ratio=foundation / (P / 2),
    )


def check_warnings(margins: list[ResonanceMargin], ind: Indicators, limits: CheckLimits) -> list[str]:
    out = []
    for r in margins:
        if r.flagged:
            out.append(resonance_text(r.mode, r.dominant_dof, r.harmonic, r.relative_distance))
    if not ind.shear_strain_ok:
        out.append(f"rubber shear strain {ind.shear_strain:.3f} exceeds the allowed {limits.allowed_shear_strain:g}")
    if not ind.compression_strain_ok:
        out.append(f"rubber compression strain {ind.compression_strain:.3f} exceeds the allowed "
                   f"{limits.allowed_compression_strain:g}")
    return out


@dataclass(frozen=True)
class DesignChecks:
    resonance_margins: list[ResonanceMargin]
    indicators: Indicators
    warnings: list[str]
    limits: CheckLimits
    campbell: CampbellDiagram


def run_design_checks(model: FlipFlowModel, limits: CheckLimits = CheckLimits(),
                      solved: SolveResult | None = None) -> DesignChecks:
    """Resonance margins, indicators and the Campbell diagram at the operating speed, with impact
    (reuses `solved`)."""
    st = solved.steady if solved is not None else model.run_steady_state()
    modal = solved.modal if solved is not None else model.run_modal()
    margins = resonance_margins(modal, st.omega, limits.resonance_margin)
    ind = indicators(model, st.with_impact, st.P, st.impact.inputs.T, limits)
    return DesignChecks(margins, ind, check_warnings(margins, ind, limits), limits,
                        campbell_diagram(modal, st.omega, limits.resonance_margin, limits.resonance_pass_margin))


# --- operating window ------------------------------------------------------------------

@dataclass(frozen=True)
class WindowLimits:
    """0-peak amplitude limits and the resonance margin (fail threshold) of the window; `of(targets)`
    derives them from the design targets' stroke bands (peak-to-peak / 2)."""

    main_amplitude_min: float = 0.0  # band for A along the excitation line [m]
    main_amplitude_max: float = 1.0
    relative_amplitude_max: float = 1.0  # limit on max(x2, y2 amplitude) [m]
    resonance_margin: float = DEFAULT_TARGETS.resonance_flag_margin

    @classmethod
    def of(cls, targets: Targets) -> "WindowLimits":
        return cls(*targets.window_amplitudes(), targets.resonance_flag_margin)


@dataclass(frozen=True)
class OperatingWindow:
    omega: np.ndarray  # scanned speeds [rad/s]
    main_amplitude: np.ndarray  # A along the excitation line, with impact [m]
    relative_amplitude: np.ndarray  # max(x2, y2) amplitude with impact [m]
    resonance_clear: np.ndarray  # bool
    inside: np.ndarray  # bool: all limits met
    recommended: float | None  # [rad/s]
    movable: np.ndarray  # bool: the machine moved to this speed is a valid scenario (MODEL.md s.5, s.7)
    recommended_scenario: Scenario | None  # what "use this speed" applies: the same machine moved
    recommended_refusal: str | None  # why the recommended speed cannot be written as a scenario
    limits: WindowLimits = field(default_factory=WindowLimits)


def operating_window(model: FlipFlowModel, omegas: np.ndarray, limits: WindowLimits = WindowLimits()) -> OperatingWindow:
    """Scan speeds; mark where amplitudes with impact meet the limits and no resonance is near.

    The operating speed moves as the same machine (MODEL.md s.5: P, T and t1 as in a sweep), so at
    each ω the checks use ω as the operating speed. The recommended speed is the centre of the
    widest contiguous run of admissible speeds; `recommended_scenario` is that machine written out
    at it (`core.speed.same_machine_at`), which solves to the window's figures there.
    """
    solver = model.steady_solver
    wn = model.run_modal().natural_frequencies_rad_s
    omegas = np.asarray(omegas, dtype=float)
    main, rel, clear = np.empty(len(omegas)), np.empty(len(omegas)), np.empty(len(omegas), dtype=bool)
    for j, w in enumerate(omegas):
        st = solver.solve(float(w), harmonics=256)
        _, q = st.with_impact.waveform(2048)
        main[j] = excitation_line_amplitude(q, model.machine.beta)
        rel[j] = max(_amp_mean(q[2])[0], _amp_mean(q[3])[0])
        clear[j] = bool(np.all(np.abs(resonance_distances(wn, w)) >= limits.resonance_margin))
    inside = clear & (main >= limits.main_amplitude_min) & (main <= limits.main_amplitude_max) & \
        (rel <= limits.relative_amplitude_max)
    recommended = _widest_run_centre(omegas, inside)
    moved = [_moved_or_reason(model.scenario, float(w)) for w in omegas]
    at_recommended = (None, None) if recommended is None else _moved_or_reason(model.scenario, recommended)
    return OperatingWindow(omegas, main, rel, clear, inside, recommended,
                           np.array([s is not None for s, _ in moved]), *at_recommended, limits)


def _moved_or_reason(scenario: Scenario, omega: float) -> tuple[Scenario | None, str | None]:
    """The same machine at ω as a scenario, or why it is not a valid one (a scaled field out of range)."""
    try:
        return same_machine_at(scenario, rad_s_to_rpm(omega)), None
    except ValidationError as exc:
        return None, validation_reason(exc)


def _widest_run_centre(x: np.ndarray, ok: np.ndarray) -> float | None:
    best, start, best_span = None, None, -1.0
    for j, flag in enumerate(list(ok) + [False]):
        if flag and start is None:
            start = j
        elif not flag and start is not None:
            span = x[j - 1] - x[start]
            if span > best_span:
                best_span, best = span, 0.5 * (x[start] + x[j - 1])
            start = None
    return None if best is None else float(best)


# --- run-up and run-down -----------------------------------------------------------------

@dataclass(frozen=True)
class RunUp:
    t: np.ndarray
    omega: np.ndarray  # speed along the ramp [rad/s]
    q: np.ndarray  # (5, n) [m, rad]
    transmitted_vertical: np.ndarray  # total vertical force of the isolation springs [N]
    peak_amplitude: dict[str, float]  # max |q| per DOF over the run
    peak_speed: dict[str, float]  # speed at which it occurs [rad/s]
    peak_transmitted: float  # max |vertical transmitted force| [N]
    with_impact: bool
    direction: str
    evaluations: float = 0.0  # right-hand-side evaluations spent, those with impact weighted


class RunUpFailed(ValueError):
    """The run-up integration failed or exceeded its evaluation budget."""


# A run-up stops when its right-hand-side evaluations (those with impact weighted as below) pass this
# budget: twice the largest run the API accepts (RUNUP_MAX_EVALUATIONS), so an estimate that is off by
# up to 2x still completes. Counted, not timed, so a loaded machine gives the same answer.
RUNUP_EVALUATION_BUDGET = 4_000_000


RUNUP_MOTION_POINTS = 8192  # speeds at which S = B·e^{iψ} is tabulated for the run-up's impact


def _motion_table(model: FlipFlowModel, w_op: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ω, Re S, Im S) of the no-impact motion S (MODEL.md s.0 item 3) from 0 to ω_op, for linear
    interpolation: 8192 speeds resolve a resonance of damping ratio ζ to about (0.003/ζ)² relative."""
    w = np.linspace(0.0, w_op, RUNUP_MOTION_POINTS)[1:]
    S = motion_of(model.steady_solver.no_impact_first_harmonics(w), model.machine.beta)
    return w, S.real, S.imag


def run_up(model: FlipFlowModel, ramp_time: float, direction: str = "up", with_impact: bool = False,
           settle_time: float = 0.0, points: int = 4000, max_evaluations: float = RUNUP_EVALUATION_BUDGET) -> RunUp:
    """Linear speed ramp 0 -> ω (run-up) or ω -> 0 (run-down) over `ramp_time`, integrated with solve_ivp.

    P(t) = m0e·ω(t)² acting along the rotor angle Θ(t) = ∫ω dt. The impact force is left
    out by default (its model needs a steady state); `with_impact` adds it quasi-steadily
    with B, ψ of the no-impact steady state at the current speed. Stops with RunUpFailed once its
    evaluations (weighted as in `run_up_evaluations`) exceed `max_evaluations`.
    """
    m = model.machine
    sm = model.matrices
    w_op = m.omega
    total = ramp_time + settle_time
    e = excitation_vector(m)
    Minv = np.linalg.inv(sm.M)

    def speed(t: float) -> tuple[float, float]:
        """(ω, Θ) at t for the ramp (and the plateau after it)."""
        s = min(t, ramp_time)
        if direction == "up":
            w = w_op * s / ramp_time
            theta = 0.5 * w_op * s * s / ramp_time + (t - s) * w_op
        else:
            w = w_op * (1 - s / ramp_time)
            theta = w_op * s - 0.5 * w_op * s * s / ramp_time
        return w, theta

    motion = _motion_table(model, w_op) if with_impact and m.m3 > 0 else None

    def impact_at(w: float, theta: float) -> np.ndarray:
        if motion is None or w < 0.05 * w_op:
            return np.zeros(5)
        S = complex(np.interp(w, motion[0], motion[1]), np.interp(w, motion[0], motion[2]))
        Fx, Fy, M1 = screen_forces_at((theta + math.atan2(S.imag, S.real)) / w, ImpactInputs.of(m, w, abs(S)))
        return eq41_impact_rows(Fx, Fy, M1, m.force_split)

    weight = RUNUP_IMPACT_EVAL_WEIGHT if motion is not None else 1.0
    spent = [0.0]

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        spent[0] += weight
        if spent[0] > max_evaluations:
            raise RunUpFailed(f"the run-up integration exceeded its budget of {max_evaluations:g} evaluations")
        w, theta = speed(t)
        force = m.excitation_force(w) * math.sin(theta) * e + impact_at(w, theta)
        return np.concatenate([z[5:], Minv @ (force - sm.C @ z[5:] - sm.K @ z[:5])])

    t_eval = np.linspace(0.0, total, points)
    z0 = np.zeros(10)
    if direction == "down":  # start from the steady state at full speed (without impact)
        p = harmonic_only(w_op, model.steady_solver.no_impact_first_harmonic(w_op))
        z0 = np.concatenate([p.at(np.zeros(1))[:, 0], p.derivative().at(np.zeros(1))[:, 0]])
    A = sm.state_matrix()
    max_step = 2 * math.pi / w_op / 16
    stiff = float(np.max(np.abs(np.linalg.eigvals(A)))) * max_step > 2.5  # beyond RK45's stability region
    sol = solve_ivp(rhs, (0.0, total), z0, t_eval=t_eval, method="Radau" if stiff else "RK45",
                    rtol=1e-7, atol=1e-10, max_step=max_step, **({"jac": A} if stiff else {}))
    if not sol.success:
        raise RunUpFailed(f"run-up integration failed: {sol.message}")
    q, v = sol.y[:5], sol.y[5:]
    omega_t = np.array([speed(t)[0] for t in sol.t])
    vertical = m.k1y * q[1] + m.c1y * v[1]
    peaks = {dof: float(np.max(np.abs(q[i]))) for i, dof in enumerate(DOFS)}
    at = {dof: float(omega_t[int(np.argmax(np.abs(q[i])))]) for i, dof in enumerate(DOFS)}
    return RunUp(sol.t, omega_t, q, vertical, peaks, at, float(np.max(np.abs(vertical))), with_impact, direction,
                 spent[0])


# Run-up cost, estimated before integrating. Calibrated on solve_ivp's RK45 at rtol 1e-7 (run_up above):
# about 400 right-hand-side evaluations per excitation period without impact and 1500 with it, an
# evaluation with impact costing about 3.3 plain ones (the impact model per call).
RUNUP_EVALS_PER_PERIOD = 400
RUNUP_EVALS_PER_PERIOD_IMPACT = 1500
RUNUP_IMPACT_EVAL_WEIGHT = 3.3
RUNUP_MAX_EVALUATIONS = 2_000_000  # plain evaluations, about 30 s on a 2-core reference machine


def run_up_evaluations(model: FlipFlowModel, ramp_time: float, settle_time: float, with_impact: bool) -> int:
    """Estimated cost of `run_up` in plain right-hand-side evaluations: excitation periods over the
    run (ramp + plateau, at the operating speed) times the evaluations per period."""
    periods = (ramp_time + settle_time) * model.machine.omega / (2 * math.pi)
    impact = with_impact and model.machine.m3 > 0
    per_period = RUNUP_EVALS_PER_PERIOD_IMPACT * RUNUP_IMPACT_EVAL_WEIGHT if impact else RUNUP_EVALS_PER_PERIOD
    return int(periods * per_period)
