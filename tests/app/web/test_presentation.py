"""The presentation table (core/presentation.py) and the two views built from it: every quantity of the
served view (POST /api/solve's body: mm, g, Hz; `api_body` is that body, tests/app/library/test_library.py checks it
over HTTP) and of the library's SI view (`to_dict()`, `verdicts()`) against the core's SI solve result,
with the conversion factors stated here, independently of the table; and every key-figure verdict
against its value and bands."""

from __future__ import annotations

import math

import numpy as np
import pytest

import flipflow
from flipflow.app.api.serialize import sweep_block_json
from flipflow.core.presentation import DOFS, INDICATORS, STATS
from flipflow.core.verdicts import KEY_FIGURES

# SI -> the API's unit, written out here (MODEL.md s.0: g = 9.81 m/s²), not read from the table under test
API_FACTOR = {"mm": 1e3, "g": 1 / 9.81, "-": 1.0, "N": 1.0, "rad": 1.0, "bool": None}
EXACT = 1e-12
STATUSES = ("pass", "warn", "fail")


@pytest.fixture(scope="module")
def solved():
    """The default preset, and the same machine judged under targets that move K and the strokes' verdicts."""
    out = []
    for targets in (None, {"machine_index": {"pass": [3.5, 5.0], "warn": [3.0, 5.5]},
                           "main_stroke_m": {"pass": [0.010, 0.012], "warn": [0.006, 0.014]},
                           "floating_accel_m_s2": {"pass": [0.0, 5.0 * 9.81], "warn": [0.0, 8.0 * 9.81]}}):
        m = flipflow.Model(flipflow.load_preset("paper-calibrated"))
        if targets:
            m.targets = targets
        r = m.solve()
        out.append((r, r.api_body, r.to_dict()))
    return out


def at(d: dict, path: tuple[str, ...]):
    for part in path:
        d = d[part]
    return d


def test_every_indicator_of_both_views_is_the_si_result_in_its_unit(solved):
    r, body, d = solved[0]
    ind = r.design_checks.indicators
    assert len(INDICATORS) == 14
    for q in INDICATORS:
        si = getattr(ind, q.attr)
        served = at(body["design_checks"], q.api_path())
        library = at(d["design_checks"], q.si_path())
        assert q.api_path()[-1].endswith({"mm": "_mm", "g": "_g", "N": "_N"}.get(q.shown_unit, "")), q
        assert library == si, q
        if q.si_unit == "bool":
            assert served is si, q
        else:
            assert served == pytest.approx(si * API_FACTOR[q.shown_unit], rel=EXACT), q


def test_the_served_accelerations_use_the_models_g(solved):
    r, body, _ = solved[0]
    ind = r.design_checks.indicators
    assert body["design_checks"]["floating_accel_g"] == pytest.approx(ind.floating_accel_peak / 9.81, rel=EXACT)
    assert body["design_checks"]["floating_accel_g"] != pytest.approx(ind.floating_accel_peak / 9.80665, rel=1e-6)
    assert body["design_checks"]["machine_index"]["panel_accel_g"] == pytest.approx(50.0, rel=EXACT)
    assert body["design_checks"]["kpis"]["floating_accel"]["value"] == pytest.approx(ind.floating_accel_peak / 9.81,
                                                                                     rel=EXACT)


def test_every_dof_statistic_and_series_of_both_views_is_the_si_result(solved):
    r, body, d = solved[0]
    for case in ("with_impact", "without_impact"):
        for dof in DOFS:
            unit, si_unit = ("rad", "rad") if dof == "phi" else ("mm", "m")
            stats = getattr(r, case)[dof]
            for stat in STATS:
                si = getattr(stats, stat)
                assert d[case][dof][f"{stat}_{si_unit}"] == si
                assert body[case][dof][f"{stat}_{unit}"] == pytest.approx(si * API_FACTOR[unit], rel=EXACT, abs=1e-300)
    period = r.core.period_series(len(body["period"]["t_s"]))
    assert body["period"]["t_s"] == period["t"].tolist()
    for case in ("with_impact", "without_impact"):
        for i, dof in enumerate(DOFS):
            key, unit = ("phi_rad", "rad") if dof == "phi" else (f"{dof}_mm", "mm")
            assert np.allclose(body["period"][case][key], period[case][i] * API_FACTOR[unit], rtol=1e-12, atol=0)


def test_the_main_stroke_is_peak_to_peak_in_both_views(solved):
    """The stroke along the excitation line, max − min of x1·cos β + y1·sin β over the steady period with
    impact: twice the 0-peak amplitude A of the machine index."""
    r, body, d = solved[0]
    beta = math.radians(r.scenario.beta_deg)
    _, q = r.core.steady.with_impact.waveform(4096)
    line = q[0] * math.cos(beta) + q[1] * math.sin(beta)
    pp = float(line.max() - line.min())
    assert d["design_checks"]["indicators"]["main_stroke_pp_m"] == pytest.approx(pp, rel=1e-4)
    assert d["design_checks"]["indicators"]["main_stroke_pp_m"] == pytest.approx(
        2 * d["design_checks"]["indicators"]["excitation_line_amplitude_m"], rel=EXACT)
    assert r.verdicts()["main_stroke"]["value"] == pytest.approx(pp, rel=1e-4)
    assert d["design_checks"]["kpis"]["main_stroke"]["value"] == pytest.approx(pp, rel=1e-4)
    assert body["design_checks"]["main_stroke_mm"] == pytest.approx(pp * 1e3, rel=1e-4)
    assert body["design_checks"]["kpis"]["main_stroke"]["value"] == pytest.approx(pp * 1e3, rel=1e-4)


def inside(v: float, band: list) -> bool:
    lo, hi = band
    return (lo is None or v >= lo) and (hi is None or v <= hi)


def expected_status(value: float, kpi: dict) -> str:
    return "pass" if inside(value, kpi["pass"]) else "warn" if inside(value, kpi["warn"]) else "fail"


def test_every_verdict_is_its_value_judged_by_its_bands_in_both_views(solved):
    seen = set()
    for r, body, d in solved:
        served = body["design_checks"]["kpis"]
        library = r.verdicts()
        assert set(served) == set(library) == {k.name for k in KEY_FIGURES}
        for name, kpi in served.items():
            assert kpi["status"] == expected_status(kpi["value"], kpi), (name, kpi)
            assert library[name]["status"] == expected_status(library[name]["value"], library[name]), name
            assert kpi["status"] == library[name]["status"] == d["design_checks"]["kpis"][name]["status"], name
            seen.add(kpi["status"])
        judged = body["design_checks"]["judged"]
        for row, name in (("machine_index", "machine_index"), ("amplitude", "main_stroke"), ("x2_pp", "floating_stroke"),
                          ("floating_accel", "floating_accel"), ("foundation_force_ratio", "foundation_force"),
                          ("resonance_margin", "resonance_margin")):
            assert judged[row]["status"] == served[name]["status"], row
    assert seen == set(STATUSES)  # the cases reach every verdict


def test_the_default_presets_verdicts(solved):
    """README "Design targets": on paper-calibrated K, both strokes and the acceleration pass; the foundation
    force and the resonance margin fail."""
    _, body, _ = solved[0]
    status = {k: v["status"] for k, v in body["design_checks"]["kpis"].items()}
    assert status == {"machine_index": "pass", "main_stroke": "pass", "floating_stroke": "pass",
                      "floating_accel": "pass", "foundation_force": "fail", "resonance_margin": "fail"}
    _, body, _ = solved[1]
    status = {k: v["status"] for k, v in body["design_checks"]["kpis"].items()}
    assert status["machine_index"] == "warn" and status["main_stroke"] == "warn"


def test_every_key_figure_is_served_in_its_si_value_times_its_unit(solved):
    for r, body, _ in solved:
        for name, v in r.verdicts().items():
            kpi = body["design_checks"]["kpis"][name]
            f = {"m": 1e3, "m/s2": 1 / 9.81, "-": 1.0}[v["si_unit"]]
            assert kpi["unit"] == {"m": "mm", "m/s2": "g", "-": "-"}[v["si_unit"]]
            assert kpi["value"] == pytest.approx(v["value"] * f, rel=EXACT), name
            for band in ("pass", "warn"):
                assert kpi[band] == [None if x is None else pytest.approx(x * f, rel=1e-11) for x in v[band]], name


def test_the_schema_serves_the_dofs_and_unit_rules():
    s = flipflow.schema()
    assert [d["name"] for d in s["dofs"]] == list(DOFS)
    assert {d["name"]: (d["si_unit"], d["unit"], d["symbol"]) for d in s["dofs"]} == {
        "x1": ("m", "mm", "x₁"), "y1": ("m", "mm", "y₁"), "x2": ("m", "mm", "x₂"), "y2": ("m", "mm", "y₂"),
        "phi": ("rad", "rad", "φ")}
    p = s["presentation"]
    assert p["length_unit"] == "mm" and p["page_toggles"] == ["len", "freq", "amp"]
    assert p["default_units"] == {"len": "mm", "freq": "Hz", "amp": "0pk", "time": "s"}
    factors = {(f["from"], f["to"]): f["factor"] for f in p["factors"]}
    assert factors[("mm", "um")] == 1e3 and factors[("Hz", "rpm")] == 60.0
    assert factors[("m/s2", "g")] == pytest.approx(1 / 9.81, rel=EXACT)


def test_frequencies_and_the_sweep_of_both_views_are_the_si_result(solved):
    r, body, d = solved[0]
    two_pi = 2 * math.pi
    w = r.core.modal.natural_frequencies_rad_s
    assert body["natural_frequencies_hz"] == pytest.approx(w / two_pi, rel=EXACT)
    assert body["operating_frequency_hz"] == pytest.approx(r.scenario.speed_rpm / 60, rel=EXACT)
    for served, library in zip(body["design_checks"]["resonance_margins"], d["design_checks"]["resonance_margins"]):
        assert served["natural_frequency_hz"] == pytest.approx(library["natural_frequency_rad_s"] / two_pi, rel=EXACT)
        assert served["excitation_frequency_hz"] == pytest.approx(library["excitation_frequency_rad_s"] / two_pi, rel=EXACT)
    m = flipflow.Model(r.scenario)
    sweep = m.sweep(f_hz=np.array([5.0, 13.55, 20.0]))
    si = sweep.to_dict()
    served = sweep_block_json(sweep.core)
    assert served["f_hz"] == pytest.approx(si["f_hz"], rel=EXACT)
    for case, si_case in (("with_impact", "amplitude_with_impact"), ("without_impact", "amplitude_without_impact")):
        for i, dof in enumerate(DOFS):
            key, si_key, unit = ("phi_rad", "phi_rad", "rad") if dof == "phi" else (f"{dof}_mm", f"{dof}_m", "mm")
            assert np.allclose(served[case][key], np.array(si[si_case][si_key]) * API_FACTOR[unit], rtol=EXACT, atol=0)
            assert np.allclose(si[si_case][si_key], sweep.amplitude(dof, case == "with_impact"), rtol=0, atol=0)


def leaves(d: dict, prefix: tuple[str, ...] = ()) -> set[tuple[str, ...]]:
    out = set()
    for k, v in d.items():
        out |= leaves(v, prefix + (k,)) if isinstance(v, dict) else {prefix + (k,)}
    return out


def test_every_indicator_of_both_views_is_in_the_table(solved):
    """No indicator is written by hand beside the table: the views hold exactly its paths (and the per-side
    force rows, in N in both)."""
    _, body, d = solved[0]
    dc = body["design_checks"]
    sections = {q.api_path()[0] for q in INDICATORS}
    served = leaves({k: dc[k] for k in sections})
    served.discard(("transmitted_force", "sides"))
    assert served == {q.api_path() for q in INDICATORS}
    assert set(dc) - sections == {"limits", "judged", "resonance_margins", "warnings", "campbell", "kpis", "targets"}
    library = leaves(d["design_checks"]["indicators"], ("indicators",)) - {("indicators", "transmitted")}
    assert library == {q.si_path() for q in INDICATORS}
    assert dc["transmitted_force"]["sides"] == d["design_checks"]["indicators"]["transmitted"]
