"""One set of design targets: every place that judges a design follows a band changed through the API
(the verdict row, the design-checks table, the resonance flags and Campbell band, the operating window,
the optimiser's 'meet the targets' constraints, the report), against the real server."""

from __future__ import annotations

import httpx
import pytest

from flipflow.app.report.build import build_report
from flipflow.core.optimize import RECHECK_TOL
from flipflow.core.targets import DEFAULT_TARGETS, TARGET_NAMES, TargetBand, Targets

from tests.support.servers import RunningServer
from tests.support.waiting import wait_until

K_DEFAULT = 3.277176026881471  # machine index of the default preset (tests/app/web/test_service.py)
STRICTER_K = {"machine_index": {"pass": [3.5, 5.0], "warn": [3.0, 5.5]}}  # K = 3.28 now warns


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("targets-data")).start()
    with httpx.Client(base_url=srv.base, timeout=120) as c:
        yield c
    srv.stop()


def test_the_schema_serves_every_target_with_unit_default_and_provenance(client):
    schema = client.get("/api/schema").json()
    targets = {t["name"]: t for t in schema["targets"]}
    assert tuple(targets) == TARGET_NAMES
    assert targets["main_stroke_m"]["unit"] == "m" and targets["main_stroke_m"]["api_unit"] == "mm"
    assert targets["main_stroke_m"]["default"] == {"pass": [0.006, 0.01], "warn": [0.005, 0.012]}
    assert targets["resonance_margin_min"]["default"] == {"pass": [0.15, None], "warn": [0.10, None]}
    assert targets["rubber_shear_strain"]["default"]["pass"] == [None, 0.5]
    assert all(t["provenance"] for t in targets.values())
    assert {k["name"]: k["target"] for k in schema["kpis"]}["foundation_force"] == "foundation_force_ratio"
    # today's knobs are views of the targets: their defaults are the targets'
    assert schema["requests"]["checks"]["resonance_margin"]["default"] == 0.10
    assert schema["requests"]["window"]["main_amplitude_min_mm"]["default"] is None


def test_a_band_changed_through_the_api_moves_the_verdict_row_and_the_checks_table(client):
    default = client.post("/api/solve", json={}).json()["design_checks"]
    assert default["kpis"]["machine_index"]["status"] == "pass"
    dc = client.post("/api/solve", json={"targets": STRICTER_K}).json()["design_checks"]
    kpi, row = dc["kpis"]["machine_index"], dc["judged"]["machine_index"]
    assert kpi["value"] == pytest.approx(K_DEFAULT, rel=1e-9)
    assert kpi["status"] == row["status"] == "warn" and kpi["pass"] == row["pass"] == [3.5, 5.0]
    assert dc["targets"]["machine_index"] == STRICTER_K["machine_index"]
    # every indicator row of a key figure has the verdict card's status and its band in the row's unit
    for key, name in (("amplitude", "main_stroke"), ("x2_pp", "floating_stroke"), ("floating_accel", "floating_accel"),
                      ("foundation_force_ratio", "foundation_force"), ("foundation_force", "foundation_force"),
                      ("resonance_margin", "resonance_margin")):
        assert dc["judged"][key]["status"] == dc["kpis"][name]["status"], key
    assert dc["judged"]["amplitude"]["pass"] == [3.0, 5.0]  # 0-pk: the stroke's 6-10 mm p-p / 2
    assert dc["judged"]["shear"]["status"] == "pass" and dc["judged"]["panel_accel_g"]["target"] is None
    # the old knob, kpi_bands in API units, is a view of the same targets
    old = client.post("/api/solve", json={"kpi_bands": STRICTER_K}).json()["design_checks"]
    assert old["kpis"] == dc["kpis"] and old["judged"] == dc["judged"]


def test_the_fail_threshold_flags_resonances_and_the_campbell_band_shows_both(client):
    body = client.post("/api/solve", json={"targets": {"resonance_margin_min": {"pass": [0.15, None],
                                                                                "warn": [0.04, None]}}}).json()
    dc = body["design_checks"]
    assert dc["kpis"]["resonance_margin"]["status"] == "warn"  # φ 4.3 % above the speed
    assert not any(r["flagged"] for r in dc["resonance_margins"]) and not any("resonance" in w for w in body["warnings"])
    assert dc["campbell"]["resonance_margin"] == 0.04 and dc["campbell"]["resonance_pass_margin"] == 0.15
    default = client.post("/api/solve", json={}).json()
    assert sum(r["flagged"] for r in default["design_checks"]["resonance_margins"]) == 2  # within 10 %
    assert sum("resonance risk" in w for w in default["warnings"]) == 2
    # checks.resonance_margin, the old knob, sets the fail threshold
    old = client.post("/api/solve", json={"checks": {"resonance_margin": 0.04}}).json()["design_checks"]
    assert old["kpis"]["resonance_margin"]["warn"] == [0.04, None] and not any(r["flagged"] for r in old["resonance_margins"])


def test_the_window_limits_are_the_stroke_bands_halved_unless_given(client):
    w = client.post("/api/window", json={"n_points": 5, "targets": {"main_stroke_m": {"pass": [0.004, 0.008],
                                                                                         "warn": [0.003, 0.01]}}})
    assert w.status_code == 200, w.text
    assert w.json()["limits"] == {"main_amplitude_min_mm": 2.0, "main_amplitude_max_mm": 4.0,
                                  "relative_amplitude_max_mm": 8.0, "resonance_margin": 0.10}
    given = client.post("/api/window", json={"n_points": 5, "main_amplitude_max_mm": 6}).json()["limits"]
    assert given["main_amplitude_min_mm"] == 3.0 and given["main_amplitude_max_mm"] == 6.0


def test_the_optimisers_target_constraints_follow_the_band(client):
    spec = {"kind": "optimize", "optimize": {"vary": [{"field": "speed_rpm", "min": 700, "max": 1000}],
                                             "objectives": [{"metric": "floating_stroke_m", "sense": "maximize"}],
                                             "meet_targets": True, "targets": STRICTER_K, "popsize": 2, "maxiter": 1}}
    started = client.post("/api/studies", json=spec)
    assert started.status_code == 200, started.text
    sid = started.json()["id"]
    wait_until(lambda: client.get(f"/api/studies/{sid}").json()["status"] != "running", timeout=600, interval=0.2,
               what="the optimisation to finish")
    res = client.get(f"/api/studies/{sid}").json()["optimize"]
    limits = {(c["metric"], c["sense"]): c["limit"] for c in res["constraints"]}
    assert limits[("machine_index", ">=")] == pytest.approx(3.5 * (1 + RECHECK_TOL), rel=1e-12)
    assert limits[("resonance_margin_min", ">=")] == pytest.approx(0.15 * (1 + RECHECK_TOL), rel=1e-12)
    assert len(limits) == len(DEFAULT_TARGETS.constraints())
    plain = dict(spec, optimize={**spec["optimize"], "meet_targets": False})
    assert client.post("/api/studies", json=plain).status_code == 200  # without the flag: only the given ones


def test_the_report_judges_the_presets_under_the_targets():
    stricter = DEFAULT_TARGETS.with_bands({"machine_index": TargetBand(pass_=(3.5, 5.0), warn=(3.0, 5.5))})
    report = build_report(targets=stricter)
    assert report["verdicts"]["paper-calibrated"]["machine_index"]["status"] == "warn"
    assert report["targets"]["machine_index"] == STRICTER_K["machine_index"]
    assert any(n.startswith("key figures under the design targets: machine_index 3.277 warn")
               for n in report["observations"]["paper-calibrated"])


@pytest.mark.parametrize("targets, field", [
    ({"main_stroke_m": {"pass": [0.01, 0.006], "warn": [0.005, 0.012]}}, "main_stroke_m"),
    ({"main_stroke_mm": {"pass": [6, 10], "warn": [5, 12]}}, "main_stroke_mm"),
    ({"machine_index": {"pass": [3, "x"], "warn": [2, 6]}}, "machine_index"),
])
def test_bad_targets_are_refused_naming_the_target(client, targets, field):
    r = client.post("/api/solve", json={"targets": targets})
    assert r.status_code == 422 and field in r.json()["detail"][0]["field"], r.text


def test_targets_validate_as_one_document():
    t = Targets.model_validate({"floating_accel_m_s2": {"pass": [9.81, 50], "warn": [5, 60]}})
    assert t.floating_accel_m_s2.pass_ == (9.81, 50) and t.machine_index == DEFAULT_TARGETS.machine_index
    assert t.window_amplitudes() == (0.003, 0.005, 0.008) and t.resonance_flag_margin == 0.10


def test_solve_body_still_takes_the_older_kpi_bands():
    """Callers that pass kpi_bands (API units, KpiBand by key figure) get the same body as with the targets."""
    import flipflow
    from flipflow.app.api.schemas import SolveRequest
    from flipflow.app.api.serialize import solve_body

    r = flipflow.Model(flipflow.load_preset()).solve()
    bands = SolveRequest(kpi_bands=STRICTER_K).kpi_bands
    old = solve_body(r.core, r.preset, r.design_checks, bands)["design_checks"]
    new = solve_body(r.core, r.preset, r.design_checks, Targets.model_validate(STRICTER_K))["design_checks"]
    assert old == new and old["kpis"]["machine_index"]["status"] == "warn"
