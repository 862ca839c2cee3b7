"""Global sensitivity: Sobol' first-order and total indices of every study metric, and a tornado.

Sampling and analysis are SALib's (Saltelli's scheme on a scrambled Sobol' sequence; Saltelli 2010
and Jansen estimators; bootstrap confidence intervals). SALib samples the unit cube; each column is
mapped onto its field's distribution by the inverse CDF (`Distribution.ppf`), so uniform, normal
truncated to the field's bounds and log-uniform fields share one design. The runs are the studies'
samples (speed moved as the same machine, MODEL.md s.5), evaluated by `run_local` or `run_dask`.

Refused samples. The estimators pair each base row A with its cross rows AB_j and B, so a refused
run cannot be replaced by a fresh draw without breaking the design. A Saltelli block (the D + 2 runs,
or 2D + 2 with second order, of one base point) that contains a refused run is dropped as a whole;
the rest is still a valid Saltelli design of fewer base points. Per metric, blocks where the metric
is undefined (a change of a DOF that does not move) are dropped the same way. The counts are reported.
A metric that is constant over the kept runs has no variance to apportion: its indices are None.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, replace
from typing import Any, Callable

import numpy as np
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample

from .designspace import Distribution, refusal_reasons, run_dask, run_local
from .metrics import METRICS
from .scenario import NUMERIC_FIELDS, field_range

SOBOL_MAX_RUNS = 100_000  # the study sample cap for the Sobol kind: N·(D + 2) runs
TORNADO_FRACTION = 0.10  # default one-at-a-time band: nominal ± 10 %
CONF_LEVEL = 0.95
BOOTSTRAP_RESAMPLES = 100


def field_distribution(field: str, kind: str, a: float, b: float) -> Distribution:
    """`uniform:LOW:HIGH`, `loguniform:LOW:HIGH` or `normal:MEAN:STD` (truncated to the field's valid
    range) as a Distribution; raises ValueError naming the field when it does not fit that range."""
    if field not in NUMERIC_FIELDS:
        raise ValueError(f"{field}: not a numeric scenario field")
    lo, hi = field_range(field)
    if kind == "normal":
        if not (b > 0 and lo <= a <= hi):
            raise ValueError(f"{field}: normal needs STD > 0 and MEAN in [{lo:g}, {hi:g}]")
        return Distribution(field, "normal", lo, hi, mean=a, std=b)
    if kind not in ("uniform", "loguniform"):
        raise ValueError(f"{field}: distribution {kind!r} is not one of uniform, normal, loguniform")
    if not lo <= a < b <= hi:
        raise ValueError(f"{field}: need {lo:g} <= LOW < HIGH <= {hi:g}")
    if kind == "loguniform" and a <= 0:
        raise ValueError(f"{field}: loguniform needs LOW > 0")
    return Distribution(field, kind, a, b)


def _step(D: int, second_order: bool) -> int:
    return 2 * D + 2 if second_order else D + 2


def sobol_design(dists: list[Distribution], n: int, seed: int, second_order: bool = False) -> np.ndarray:
    """The Saltelli design in field units, shape (n·(D + 2), D) (n·(2D + 2) with second order).

    n must be a power of 2 (the Sobol' sequence's balance) and the runs at most SOBOL_MAX_RUNS."""
    D = len(dists)
    if D < 1 or len({d.field for d in dists}) != D:
        raise ValueError("fields: give one or more distinct fields")
    if seed < 0:
        raise ValueError(f"seed: {seed} is negative")
    if n < 2 or n & (n - 1):
        raise ValueError(f"n: {n} is not a power of 2 (2, 4, ..., 512, 1024, ...)")
    if n * _step(D, second_order) > SOBOL_MAX_RUNS:
        raise ValueError(f"n: {n}·{_step(D, second_order)} = {n * _step(D, second_order)} runs exceed "
                         f"the limit of {SOBOL_MAX_RUNS}")
    problem = {"num_vars": D, "names": [d.field for d in dists], "bounds": [[0.0, 1.0]] * D}
    unit = sobol_sample.sample(problem, n, calc_second_order=second_order, seed=seed)
    return np.column_stack([d.ppf(unit[:, j]) for j, d in enumerate(dists)])


@dataclass(frozen=True)
class Indices:
    """Sobol' indices of one output per field (order of the fields); None where undefined."""

    S1: list[float] | None
    S1_conf: list[float] | None
    ST: list[float] | None
    ST_conf: list[float] | None
    S2: list[list[float | None]] | None  # upper triangle, with second order
    blocks_used: int


def sobol_indices(y: np.ndarray, D: int, seed: int, second_order: bool = False,
                  conf_level: float = CONF_LEVEL, resamples: int = BOOTSTRAP_RESAMPLES) -> Indices:
    """SALib's Sobol' analysis of one output y of a Saltelli design (rows in design order).

    Blocks with a non-finite value are dropped whole; a constant output gives None indices."""
    step = _step(D, second_order)
    blocks = np.asarray(y, dtype=float).reshape(-1, step)
    kept = blocks[np.isfinite(blocks).all(axis=1)]
    if len(kept) < 2 or np.ptp(kept) == 0.0:
        return Indices(None, None, None, None, None, len(kept))
    problem = {"num_vars": D, "names": [f"x{j}" for j in range(D)], "bounds": [[0.0, 1.0]] * D}
    # SALib treats seed 0 as "no seed": shift by one so every seed is reproducible
    si = sobol_analyze.analyze(problem, kept.ravel(), calc_second_order=second_order, num_resamples=resamples,
                               conf_level=conf_level, seed=seed + 1)
    s2 = [[_finite(v) for v in row] for row in si["S2"]] if second_order else None
    return Indices(*[[float(v) for v in si[k]] for k in ("S1", "S1_conf", "ST", "ST_conf")], s2, len(kept))


def _finite(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


@dataclass(frozen=True)
class SobolResult:
    fields: tuple[str, ...]
    n_base: int
    n_samples: int  # model runs
    valid: int  # runs the model solved
    blocks_dropped: int  # base points dropped because one of their runs was refused
    second_order: bool
    seed: int
    metrics: dict[str, Indices]  # by metric name (METRICS order)
    refused: tuple[dict[str, Any], ...] = ()  # ({index, reason}, ...) as in studies (the first 20)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of `flipflow sensitivity --json` (None for undefined indices)."""
        out: dict[str, Any] = {}
        for name, ind in self.metrics.items():
            row = {k: dict(zip(self.fields, getattr(ind, k) or [None] * len(self.fields)))
                   for k in ("S1", "S1_conf", "ST", "ST_conf")}
            if self.second_order:
                row["S2"] = ind.S2
            row["blocks_used"] = ind.blocks_used
            out[name] = row
        return {"metrics": out, "n_base": self.n_base, "n_samples": self.n_samples, "valid": self.valid,
                "blocks_dropped": self.blocks_dropped, "refused": list(self.refused), "fields": list(self.fields),
                "seed": self.seed, "second_order": self.second_order}


def sobol_samples(dists: list[Distribution], n: int, seed: int, second_order: bool = False) -> list[dict[str, float]]:
    """The Saltelli design as study sample overrides."""
    X = sobol_design(dists, n, seed, second_order)
    return [{d.field: float(X[i, j]) for j, d in enumerate(dists)} for i in range(X.shape[0])]


def analyse(dists: list[Distribution], n: int, seed: int, metrics: np.ndarray,
            second_order: bool = False) -> SobolResult:
    """Indices of every metric from the runs' metrics (rows in design order, NaN rows refused)."""
    D = len(dists)
    refused = np.isnan(metrics).all(axis=1)
    dropped = int(refused.reshape(-1, _step(D, second_order)).any(axis=1).sum())
    return SobolResult(tuple(d.field for d in dists), n, len(metrics), int((~refused).sum()), dropped,
                       second_order, seed,
                       {m: sobol_indices(metrics[:, j], D, seed, second_order) for j, m in enumerate(METRICS)})


def run_sobol(base: dict[str, Any], dists: list[Distribution], n: int, seed: int = 1, second_order: bool = False,
              address: str | None = None, chunk_size: int = 64,
              on_chunk: Callable[[int, np.ndarray], None] | None = None,
              cancel: threading.Event | None = None, threads: int = 2,
              on_design: Callable[[list[dict[str, float]]], None] | None = None) -> SobolResult:
    """Sobol' indices of every metric to the fields of `dists` around the base params (the one Sobol'
    pipeline: `flipflow sensitivity` and the studies of kind sobol call it).

    In-process (`threads`), or on the Dask scheduler at `address`, with the same numbers. Progress:
    `on_design(samples)` once the design is drawn, then `on_chunk(start, metrics)` per evaluated chunk;
    `cancel` stops between chunks (StudyCancelled)."""
    samples = sobol_samples(dists, n, seed, second_order)
    if on_design is not None:
        on_design(samples)
    if address:
        metrics = run_dask(base, samples, address, chunk_size, on_chunk, cancel)
    else:
        metrics = run_local(base, samples, chunk_size, on_chunk, cancel, threads)
    return replace(analyse(dists, n, seed, metrics, second_order), refused=tuple(refusal_reasons(base, samples, metrics)))


# --- one-at-a-time tornado -------------------------------------------------------------------

def tornado_band(base: dict[str, Any], field: str, dist: Distribution | None = None,
                 fraction: float = TORNADO_FRACTION) -> tuple[float, float]:
    """The band of one field: a distribution's [low, high] (normal: mean ± std within the bounds), or
    the base value ± `fraction` of it, clipped to the field's valid range."""
    if dist is not None:
        if dist.kind == "normal":
            return max(dist.low, dist.mean - dist.std), min(dist.high, dist.mean + dist.std)
        return dist.low, dist.high
    lo, hi = field_range(field)
    a, b = sorted((base[field] * (1 - fraction), base[field] * (1 + fraction)))
    return max(lo, a), min(hi, b)


@dataclass(frozen=True)
class Tornado:
    fields: tuple[str, ...]
    bands: tuple[tuple[float, float], ...]
    base: np.ndarray  # METRICS at the base
    low: np.ndarray  # (D, METRICS) with each field at the low end of its band
    high: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        """Per metric: base value and per field the values at the band's ends (None if refused)."""
        def v(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return {"fields": {f: {"low": b[0], "high": b[1]} for f, b in zip(self.fields, self.bands)},
                "metrics": {m: {"base": v(self.base[j]),
                                "bars": {f: {"low": v(self.low[i, j]), "high": v(self.high[i, j])}
                                         for i, f in enumerate(self.fields)}}
                            for j, m in enumerate(METRICS)}}


def run_tornado(base: dict[str, Any], fields: list[str], dists: dict[str, Distribution] | None = None,
                fraction: float = TORNADO_FRACTION, address: str | None = None, threads: int = 2) -> Tornado:
    """2D + 1 runs: the base, then each field alone at the low and the high end of its band."""
    bands = tuple(tornado_band(base, f, (dists or {}).get(f), fraction) for f in fields)
    samples = [{}] + [{f: band[k]} for f, band in zip(fields, bands) for k in (0, 1)]
    rows = run_dask(base, samples, address) if address else run_local(base, samples, threads=threads)
    return Tornado(tuple(fields), bands, rows[0], rows[1::2], rows[2::2])
