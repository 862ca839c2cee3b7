"""Design-space studies: grids and Monte Carlo equal single solves; Dask equals local; cancel stops."""

from __future__ import annotations

import threading

import httpx
import numpy as np
import pytest

from flipflow.core.metrics import METRICS
from flipflow.core.designspace import (Distribution, StudyCancelled, evaluate_chunk, grid_samples,
                              monte_carlo_samples, run_dask, run_local)
from flipflow.core.matrices import DOFS
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve
from flipflow.core.speed import moved_sample

from tests.support.waiting import wait_until


@pytest.fixture(scope="module")
def base():
    return resolve().model_dump()


def single_solve_metrics(base: dict, override: dict) -> dict[str, float]:
    """The same headline figures from a full, independent run_solve (speed moves the same machine)."""
    r = FlipFlowModel(moved_sample(base, override)).run_solve()
    out = {f"amplitude_with_{d}_{'rad' if d == 'phi' else 'm'}": r.with_impact[d].amplitude for d in DOFS}
    out.update({f"amplitude_without_{d}_{'rad' if d == 'phi' else 'm'}": r.without_impact[d].amplitude for d in DOFS})
    out["Fx_max_over_P"] = r.impact.Fx_max_over_P
    out["Fy_max_over_P"] = r.impact.Fy_max_over_P
    return out


def test_grid_equals_single_solves(base):
    samples = grid_samples([("speed_rpm", [700.0, 813.0, 950.0]), ("binding_coefficient", [0.1, 0.3])])
    assert len(samples) == 6 and samples[0] == {"speed_rpm": 700.0, "binding_coefficient": 0.1}
    metrics = run_local(base, samples, chunk_size=4)
    for i in (0, 3, 5):
        ref = single_solve_metrics(base, samples[i])
        for name, value in ref.items():
            j = METRICS.index(name)
            # studies keep 256 harmonics and sample the force extrema (MODEL.md s.6: 1e-3)
            assert metrics[i, j] == pytest.approx(value, rel=1e-3), name


def test_monte_carlo_samples_respect_bounds_and_seed():
    dists = [Distribution("k2x_N_per_m", "normal", 3.0e6, 4.0e6, mean=3.511e6, std=5e5),
             Distribution("material_mass_kg", "uniform", 4800.0, 7200.0)]
    a = monte_carlo_samples(dists, 500, seed=7)
    b = monte_carlo_samples(dists, 500, seed=7)
    assert a == b
    k = np.array([s["k2x_N_per_m"] for s in a])
    assert k.min() >= 3.0e6 and k.max() <= 4.0e6
    assert abs(np.mean(k) - 3.511e6) < 0.05e6
    m = np.array([s["material_mass_kg"] for s in a])
    assert m.min() >= 4800 and m.max() <= 7200


def test_monte_carlo_equals_single_solves(base):
    samples = monte_carlo_samples([Distribution("k2y_N_per_m", "uniform", 2e8, 4e8),
                                   Distribution("panel_accel_g", "uniform", 40.0, 60.0)], 4, seed=3)
    metrics = evaluate_chunk(base, samples)
    for i, s in enumerate(samples):
        ref = single_solve_metrics(base, s)
        for name in ("amplitude_with_x2_m", "amplitude_with_y2_m", "amplitude_without_phi_rad", "Fy_max_over_P"):
            assert metrics[i, METRICS.index(name)] == pytest.approx(ref[name], rel=1e-3), name


def test_invalid_samples_give_nan_rows_not_errors(base):
    out = evaluate_chunk(base, [{"centroid_angle_deg": 80.0}, {"speed_rpm": 900.0}])
    assert np.isnan(out[0]).all() and np.isfinite(out[1, :10]).all()


def test_refused_samples_say_why_and_other_errors_are_not_hidden(base, monkeypatch):
    """A sample the model cannot solve is a NaN row whose reason is reported; a programming error
    (any other exception) is raised, never turned into a NaN row."""
    import flipflow.core.designspace as ds
    from flipflow.core.harmonic import ModelNotFinite

    real = ds.headline

    def headline(scenario):
        if scenario.speed_rpm == 700.0:
            raise ModelNotFinite("the response at 73.3 rad/s is not finite")
        if scenario.speed_rpm == 710.0:
            raise RuntimeError("a bug")
        return real(scenario)

    monkeypatch.setattr(ds, "headline", headline)
    samples = [{"speed_rpm": 813.0}, {"speed_rpm": 700.0}, {"centroid_angle_deg": 80.0}]
    out = evaluate_chunk(base, samples)
    assert np.isfinite(out[0, :10]).all() and np.isnan(out[1:]).all()
    reasons = ds.refusal_reasons(base, samples, out)
    assert [r["index"] for r in reasons] == [1, 2]
    assert reasons[0]["reason"] == "the response at 73.3 rad/s is not finite"
    assert "centroid_angle_deg" in reasons[1]["reason"] or "arc_angle_deg" in reasons[1]["reason"]
    with pytest.raises(RuntimeError):
        evaluate_chunk(base, [{"speed_rpm": 710.0}])


def test_dask_local_cluster_equals_local(base):
    samples = grid_samples([("speed_rpm", [650.0, 813.0, 1000.0]), ("material_mass_kg", [3000.0, 6000.0])])
    local = run_local(base, samples, chunk_size=2)
    remote = run_dask(base, samples, "local", chunk_size=2)
    np.testing.assert_array_equal(np.isnan(local), np.isnan(remote))
    ok = np.isfinite(local)
    assert np.max(np.abs(local[ok] - remote[ok]) / np.maximum(np.abs(local[ok]), 1e-300)) <= 1e-12


def test_cancelling_stops_the_work(base):
    samples = grid_samples([("speed_rpm", list(np.linspace(600, 1000, 40))),
                            ("binding_coefficient", list(np.linspace(0.1, 0.4, 40)))])
    cancel = threading.Event()
    seen = []

    def on_chunk(start, res):
        seen.append(len(res))
        cancel.set()

    with pytest.raises(StudyCancelled):
        run_local(base, samples, chunk_size=16, on_chunk=on_chunk, cancel=cancel, threads=1)
    assert sum(seen) < len(samples) / 4


def test_study_api_round_trip_and_share(live_server):
    spec = {"kind": "grid", "grid": [{"field": "speed_rpm", "min": 700, "max": 900, "n": 5},
                                     {"field": "binding_coefficient", "min": 0.1, "max": 0.3, "n": 3}]}
    with httpx.Client(base_url=live_server, timeout=60) as c:
        started = c.post("/api/studies", json=spec).json()
        assert started["total"] == 15 and started["id"].startswith("st")
        kinds = []
        with c.stream("GET", f"/api/studies/{started['id']}/stream") as r:
            for line in r.iter_lines():
                if line:
                    kinds.append(httpx.Response(200, content=line).json()["kind"])
        assert "partial" in kinds and kinds[-1] == "progress"
        done = c.get(f"/api/studies/{started['id']}").json()
        assert done["status"] == "done" and len(done["samples"]) == 15
        assert done["spec"]["grid"][0]["field"] == "speed_rpm"
        again = c.post("/api/studies", json=spec).json()
        assert again["id"] == started["id"], "the same spec is the same (stored) study"
        assert c.get("/api/studies/st0000000000000000ff").status_code == 404
        bad = c.post("/api/studies", json={"kind": "grid", "grid": [{"field": "gamma_deg", "min": 0, "max": 90}]})
        assert bad.status_code == 422 and "gamma_deg" in bad.json()["message"]
        assert done["valid"] == 15 and done["refused"] == []
        assert c.get("/api/studies/" + "x" * 5000).status_code == 422  # not an id: refused, not echoed as 404


@pytest.mark.parametrize("sampled, field", [
    ({"mean": 1e308, "std": 1.0}, "monte_carlo.fields.mean"),
    ({"mean": 800.0, "std": 1e6}, "monte_carlo.fields.std"),
])
def test_normal_distributions_must_fit_their_bounds(live_server, sampled, field):
    """A normal draw far outside the bounds would be clipped onto them: refused instead."""
    spec = {"kind": "monte_carlo", "monte_carlo": {"n": 10, "fields": [
        {"field": "speed_rpm", "dist": "normal", "low": 600, "high": 1000, **sampled}]}}
    r = httpx.post(live_server + "/api/studies", json=spec, timeout=30)
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == field


def test_study_api_cancel(live_server):
    spec = {"kind": "monte_carlo", "monte_carlo": {"n": 20000, "seed": 99,
                                                   "fields": [{"field": "k2x_N_per_m", "low": 2e6, "high": 5e6}]}}
    with httpx.Client(base_url=live_server, timeout=60) as c:
        sid = c.post("/api/studies", json=spec).json()["id"]
        wait_until(lambda: c.get(f"/api/studies/{sid}").json()["done"] > 0, timeout=60, what="the study's first results")
        assert c.post(f"/api/studies/{sid}/cancel", headers={"X-Flipflow": "1"}).json()["status"] == "cancelling"

        def stopped() -> dict | None:
            st = c.get(f"/api/studies/{sid}").json()
            return st if st["status"] != "running" else None

        st = wait_until(stopped, timeout=30, what="the study to stop after the cancel")
        assert st["status"] == "cancelled" and st["done"] < st["total"]
        assert "metrics" not in st and "samples" not in st  # a cancelled study keeps its status and counts only
