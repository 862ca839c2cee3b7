"""Sobol' indices and the tornado: the wrapper against Ishigami's analytic indices, the model against its
known structure (a field that cannot affect a metric has ST ≈ 0), refused runs drop whole blocks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from SALib.analyze import sobol as sobol_analyze
from SALib.test_functions import Ishigami

from flipflow.core.designspace import Distribution, evaluate_chunk
from flipflow.core.metrics import METRICS, metric_index
from flipflow.core.scenario import resolve
from flipflow.core.sensitivity import (SOBOL_MAX_RUNS, analyse, field_distribution, run_sobol, run_tornado, sobol_design,
                              sobol_indices, sobol_samples, tornado_band)
from flipflow.core.speed import moved_sample

# Ishigami (a = 7, b = 0.1) on [-π, π]³: Sobol 1990, Saltelli et al. 2008
ISHIGAMI_S1 = (0.3139, 0.4424, 0.0)
ISHIGAMI_ST = (0.5576, 0.4424, 0.2437)


def ishigami_dists() -> list[Distribution]:
    return [Distribution(f"x{j}", "uniform", -math.pi, math.pi) for j in range(3)]


def test_ishigami_indices_match_the_analytic_values():
    X = sobol_design(ishigami_dists(), 2048, seed=11)
    assert X.shape == (2048 * 5, 3) and X.min() >= -math.pi and X.max() <= math.pi
    ind = sobol_indices(Ishigami.evaluate(X), 3, seed=11)
    for j in range(3):
        assert abs(ind.S1[j] - ISHIGAMI_S1[j]) <= max(ind.S1_conf[j], 0.02), j
        assert abs(ind.ST[j] - ISHIGAMI_ST[j]) <= max(ind.ST_conf[j], 0.02), j
    again = sobol_indices(Ishigami.evaluate(sobol_design(ishigami_dists(), 2048, seed=11)), 3, seed=11)
    assert again == ind, "seeded: the same design and the same bootstrap intervals"


def test_a_refused_run_drops_its_whole_block():
    X = sobol_design(ishigami_dists(), 256, seed=5)
    y = Ishigami.evaluate(X)
    y[[7, 8, 51]] = np.nan  # runs of blocks 1 (rows 5-9) and 10 (rows 50-54)
    ind = sobol_indices(y, 3, seed=5)
    kept = np.delete(y.reshape(-1, 5), [1, 10], axis=0).ravel()
    ref = sobol_analyze.analyze({"num_vars": 3, "names": ["a", "b", "c"], "bounds": [[0, 1]] * 3}, kept,
                                calc_second_order=False, seed=6)
    assert ind.blocks_used == 254
    np.testing.assert_allclose(ind.S1, ref["S1"], rtol=1e-12)
    np.testing.assert_allclose(ind.ST_conf, ref["ST_conf"], rtol=1e-12)


def test_second_order_and_distributions():
    dists = [Distribution("x0", "uniform", -math.pi, math.pi), field_distribution("k2x_N_per_m", "loguniform", 1e6, 1e7),
             field_distribution("k2y_N_per_m", "normal", 3e8, 3e7)]
    X = sobol_design(dists, 64, seed=2, second_order=True)
    assert X.shape == (64 * 8, 3)
    assert 1e6 <= X[:, 1].min() and X[:, 1].max() <= 1e7
    assert abs(np.median(np.log10(X[:, 1])) - 6.5) < 0.1 and abs(np.mean(X[:, 2]) - 3e8) < 1e7
    ind = sobol_indices(Ishigami.evaluate(np.column_stack([X[:, 0], X[:, 0], X[:, 0]])), 3, seed=2, second_order=True)
    assert len(ind.S2) == 3


@pytest.mark.parametrize("args, word", [
    (("gamma_deg", "uniform", 0.0, 90.0), "gamma_deg"),
    (("k2x_N_per_m", "normal", 3e6, 0.0), "STD"),
    (("l1_m", "loguniform", -1.0, 1.0), "LOW > 0"),
    (("nonsense", "uniform", 0.0, 1.0), "nonsense"),
    (("k2x_N_per_m", "beta", 1e6, 2e6), "beta"),
])
def test_bad_distributions_are_refused_in_words(args, word):
    with pytest.raises(ValueError, match=word):
        field_distribution(*args)


def test_run_counts_are_capped_and_n_is_a_power_of_two():
    d = [field_distribution("k2x_N_per_m", "uniform", 2e6, 5e6)]
    with pytest.raises(ValueError, match="power of 2"):
        sobol_design(d, 1000, seed=1)
    assert SOBOL_MAX_RUNS == 100_000
    with pytest.raises(ValueError, match="exceed"):
        sobol_design(d * 1 + [field_distribution("k2y_N_per_m", "uniform", 2e8, 4e8)], 32768, seed=1)


def roundoff_atol(y: np.ndarray) -> float:
    """The largest index that round-off alone can produce for an output y of n runs.

    Each index is a mean of n products of model outputs divided by Var(y); an output's relative
    round-off is a few ε (the field changes nothing, so only the solve's last bits differ) and a sum of
    n terms accumulates at most n·ε (the worst-case summation bound). So round-off indices stay below
    n·ε·E[y²]/Var(y): ST 1.3e-28 vs S1 6.1e-15 on the foundation-force ratio of 160 runs, against an
    atol of 8.2e-13 there (5.7e-10 at most over the metrics). Real indices (0.01 … 1) are far above it."""
    y = np.asarray(y, dtype=float)
    y = y[np.isfinite(y)]
    return len(y) * np.finfo(float).eps * float(np.mean(y ** 2)) / float(np.var(y))


def check_index_inequalities(result, metrics: np.ndarray):
    """Σ S1 ≤ 1 and ST ≥ S1 (within their confidence intervals), indices at round-off level aside."""
    for j, (name, ind) in enumerate(result.metrics.items()):
        if ind.S1 is None:
            continue
        s1, s1c, st, stc = map(np.array, (ind.S1, ind.S1_conf, ind.ST, ind.ST_conf))
        assert s1.sum() <= 1 + np.sqrt(np.sum(s1c ** 2)) + 0.05, name
        assert np.all(st >= s1 - s1c - stc - roundoff_atol(metrics[:, j])), name


def sobol_with_metrics(base, dists, n, seed):
    """run_sobol's result and the metrics of its runs (the same numbers, evaluated once more)."""
    res = run_sobol(base, dists, n, seed=seed)
    metrics = evaluate_chunk(base, sobol_samples(dists, n, seed=seed))
    assert analyse(dists, n, seed, metrics).metrics == res.metrics
    return res, metrics


@pytest.fixture(scope="module")
def no_material():
    """binding_coefficient cannot matter without material; the changes are then exactly zero."""
    base = resolve(None, {"material_mass_kg": 0.0}).model_dump()
    dists = [field_distribution("k2x_N_per_m", "normal", 3.511e6, 3.5e5),
             field_distribution("binding_coefficient", "uniform", 0.1, 0.4),
             field_distribution("speed_rpm", "uniform", 700.0, 900.0)]
    return (base, dists, *sobol_with_metrics(base, dists, 32, seed=4))


def test_a_field_that_cannot_matter_has_no_total_index(no_material):
    _, _, res, metrics = no_material
    assert res.n_samples == 32 * 5 and res.valid == res.n_samples and res.blocks_dropped == 0
    for name, ind in res.metrics.items():
        if ind.ST is not None:
            assert abs(ind.ST[1]) <= ind.ST_conf[1] + 1e-12, name
            assert abs(ind.S1[1]) <= ind.S1_conf[1] + 1e-12, name
    check_index_inequalities(res, metrics)
    for d in ("x1", "y1", "x2", "y2", "phi"):
        assert res.metrics[f"change_{d}"].S1 is None, "zero variance: null indices, not NaN"
    body = res.to_dict()
    assert body["metrics"]["change_x2"]["ST"] == {"k2x_N_per_m": None, "binding_coefficient": None, "speed_rpm": None}
    assert set(body["metrics"]) == set(METRICS) and body["n_base"] == 32 and body["valid"] == 160


def test_the_runs_are_study_samples_with_speed_moved(no_material):
    base, dists, _, _ = no_material
    samples = sobol_samples(dists, 32, seed=4)
    rows = evaluate_chunk(base, samples[:3])
    assert moved_sample(base, samples[0]).panel_accel_g != base["panel_accel_g"]
    again = run_sobol(base, dists, 32, seed=4, threads=1)
    assert again.metrics["amplitude_with_x2_m"] == no_material[2].metrics["amplitude_with_x2_m"]
    assert np.isfinite(rows[:, metric_index("main_stroke_m")]).all()


def test_impact_only_fields_do_not_drive_the_response_without_impact():
    base = resolve().model_dump()
    dists = [field_distribution("k2x_N_per_m", "normal", 3.511e6, 3.5e5),
             field_distribution("impact_duration_s", "uniform", 0.005, 0.02),
             field_distribution("panel_accel_g", "uniform", 40.0, 60.0)]
    res, metrics = sobol_with_metrics(base, dists, 64, seed=2)
    check_index_inequalities(res, metrics)
    for d in ("x1", "x2"):
        ind = res.metrics[f"amplitude_without_{d}_m"]
        assert ind.ST[1] == 0.0 and ind.ST[2] == 0.0 and ind.ST[0] > 0.5
    for name in ("amplitude_without_y1_m", "amplitude_without_y2_m", "amplitude_without_phi_rad"):
        assert res.metrics[name].ST is None, "k2x (shear) does not reach y and φ without impact: constant"
    assert res.metrics["change_x2"].ST[1] > 0.3  # the impact duration drives the impact's effect


def test_refused_samples_are_counted_and_their_blocks_dropped():
    base = resolve().model_dump()
    lo = base["arc_angle_deg"] - 10
    dists = [field_distribution("centroid_angle_deg", "uniform", lo, min(85.0, base["arc_angle_deg"] + 10)),
             field_distribution("k2x_N_per_m", "uniform", 3e6, 4e6)]
    samples = sobol_samples(dists, 16, seed=3)
    refused = np.array([s["centroid_angle_deg"] > base["arc_angle_deg"] for s in samples])
    metrics = evaluate_chunk(base, samples)
    res = analyse(dists, 16, 3, metrics)
    assert res.valid == int((~refused).sum()) < res.n_samples
    assert res.blocks_dropped == int(refused.reshape(16, 4).any(axis=1).sum()) > 0
    assert res.metrics["amplitude_with_x2_m"].blocks_used == 16 - res.blocks_dropped


def test_tornado_bands_and_values():
    base = resolve().model_dump()
    assert tornado_band(base, "k2x_N_per_m") == pytest.approx((0.9 * base["k2x_N_per_m"], 1.1 * base["k2x_N_per_m"]))
    assert tornado_band({**base, "binding_coefficient": 0.95}, "binding_coefficient") == pytest.approx((0.855, 1.0))
    n = field_distribution("k2y_N_per_m", "normal", 3e8, 3e7)
    assert tornado_band(base, "k2y_N_per_m", n) == (2.7e8, 3.3e8)
    t = run_tornado(base, ["k2x_N_per_m", "speed_rpm"])
    j = metric_index("amplitude_without_x2_m")
    ref = evaluate_chunk(base, [{}, {"speed_rpm": 0.9 * base["speed_rpm"]}])
    assert t.base[j] == ref[0, j] and t.low[1, j] == ref[1, j]
    # the x2 mode lies below the speed: a stiffer rubber spring brings it closer and moves x2 more
    assert t.low[0, j] < t.base[j] < t.high[0, j]
    body = t.to_dict()
    assert body["metrics"]["amplitude_without_x2_m"]["bars"]["speed_rpm"]["low"] == ref[1, j]


def test_dask_gives_the_same_indices():
    base = resolve().model_dump()
    dists = [field_distribution("k2x_N_per_m", "uniform", 3e6, 4e6), field_distribution("speed_rpm", "uniform", 780, 840)]
    local = run_sobol(base, dists, 8, seed=9, chunk_size=8)
    remote = run_sobol(base, dists, 8, seed=9, chunk_size=8, address="local")
    for name in ("amplitude_with_x2_m", "main_stroke_m", "foundation_force_N"):
        np.testing.assert_allclose(remote.metrics[name].ST, local.metrics[name].ST, rtol=1e-9, atol=1e-12)
