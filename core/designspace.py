"""Design-space studies at scale: grids of 2-3 fields and Monte Carlo samples.

Every sample is one scenario (the base with some fields changed) and gives the
headline figures with impact at its operating speed. A sample that varies
speed_rpm is the base machine moved to that speed (MODEL.md s.5,
`core.speed.moved_sample`); its other fields are applied literally first. Samples are evaluated in
chunks by a pure, picklable function (`evaluate_chunk`), so the same study runs
in-process or on a Dask cluster with identical numbers.
"""

from __future__ import annotations

import itertools
import threading
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Literal

import numpy as np
from pydantic import ValidationError
from scipy.stats import truncnorm

from .harmonic import ModelNotFinite
from .impact import QuadratureTooLarge
from .metrics import METRICS, headline
from .scenario import validation_reason
from .speed import moved_sample
from .steady import FeedbackNotConverged


class StudyCancelled(Exception):
    """The study was cancelled before it finished."""


@dataclass(frozen=True)
class Distribution:
    """A sampled field: uniform or log-uniform on [low, high], or normal(mean, std) truncated to [low, high]."""

    field: str
    kind: Literal["uniform", "normal", "loguniform"]
    low: float
    high: float
    mean: float | None = None
    std: float | None = None

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """The inverse CDF at u in [0, 1] (maps a unit-cube design onto this distribution)."""
        u = np.asarray(u, dtype=float)
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        if self.kind == "loguniform":
            return np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        a, b = (self.low - self.mean) / self.std, (self.high - self.mean) / self.std
        return np.clip(truncnorm.ppf(u, a, b, loc=self.mean, scale=self.std), self.low, self.high)


def grid_samples(axes: list[tuple[str, list[float]]]) -> list[dict[str, float]]:
    """Cartesian product of 1-3 fields' values; the first field varies slowest."""
    names = [a[0] for a in axes]
    return [dict(zip(names, map(float, combo))) for combo in itertools.product(*[a[1] for a in axes])]


def monte_carlo_samples(dists: list[Distribution], n: int, seed: int) -> list[dict[str, float]]:
    """n samples; normal draws outside [low, high] are drawn again (truncated normal)."""
    rng = np.random.default_rng(seed)
    columns = {}
    for d in dists:
        if d.kind == "uniform":
            columns[d.field] = rng.uniform(d.low, d.high, n)
        elif d.kind == "loguniform":
            columns[d.field] = d.ppf(rng.uniform(0.0, 1.0, n))
        else:
            col = rng.normal(d.mean, d.std, n)
            bad = (col < d.low) | (col > d.high)
            for _ in range(1000):
                if not bad.any():
                    break
                col[bad] = rng.normal(d.mean, d.std, int(bad.sum()))
                bad = (col < d.low) | (col > d.high)
            columns[d.field] = np.clip(col, d.low, d.high)
    return [{f: float(columns[f][i]) for f in columns} for i in range(n)]


# a sample the schema refuses (a cross-field rule) or the model cannot solve (MODEL.md s.7: not
# finite, quadrature unresolvable, feedback not converged) is a NaN row; `refusal_reasons` says why
REFUSED = (ValidationError, ModelNotFinite, QuadratureTooLarge, FeedbackNotConverged)


def evaluate_chunk(base: dict[str, Any], overrides: list[dict[str, float]]) -> np.ndarray:
    """METRICS for each override of the base params, shape (n, len(METRICS)); NaN rows for refused samples.

    Module-level and pure so that Dask can ship it to workers.
    """
    out = np.full((len(overrides), len(METRICS)), np.nan)
    for i, o in enumerate(overrides):
        try:
            out[i] = headline(moved_sample(base, o))
        except REFUSED:
            pass
    return out


def refusal_reasons(base: dict[str, Any], samples: list[dict[str, float]], metrics: np.ndarray,
                    limit: int = 20) -> list[dict[str, Any]]:
    """Why the first `limit` NaN rows were refused: [{index, reason}] (each one re-evaluated)."""
    out = []
    for i in np.flatnonzero(np.isnan(metrics).all(axis=1))[:limit]:
        try:
            headline(moved_sample(base, samples[i]))
            reason = "not evaluated (the study stopped before this sample)"
        except ValidationError as exc:
            reason = validation_reason(exc)
        except REFUSED as exc:
            reason = str(exc)
        out.append({"index": int(i), "reason": reason})
    return out


def chunked(items: list, size: int) -> list[list]:
    return [items[i:i + size] for i in range(0, len(items), size)]


def run_local(base: dict[str, Any], samples: list[dict[str, float]], chunk_size: int = 64,
              on_chunk: Callable[[int, np.ndarray], None] | None = None,
              cancel: threading.Event | None = None, threads: int = 2) -> np.ndarray:
    """Evaluate in-process; chunks run in `threads` threads (the numba kernel releases the GIL)."""
    chunks = chunked(samples, chunk_size)
    out = np.empty((len(samples), len(METRICS)))
    with ThreadPoolExecutor(max(threads, 1)) as pool:
        futures = {}
        for k, ch in enumerate(chunks):
            futures[k] = pool.submit(_guarded_chunk, base, ch, cancel)
        for k in range(len(chunks)):
            res = futures[k].result()
            if res is None:
                for f in futures.values():
                    f.cancel()
                raise StudyCancelled()
            out[k * chunk_size:k * chunk_size + len(res)] = res
            if on_chunk:
                on_chunk(k * chunk_size, res)
    return out


def _guarded_chunk(base, chunk, cancel):
    if cancel is not None and cancel.is_set():
        return None
    return evaluate_chunk(base, chunk)


LOCAL_HTTP_ADDRESS = "127.0.0.1:0"


@contextmanager
def dask_client(address: str) -> Iterator[Any]:
    """A Dask client for `address` ("local": a 2-worker LocalCluster), closed on exit. The local cluster's
    HTTP services (the scheduler's would take 127.0.0.1:8787, the workers' any port on every interface)
    bind free loopback ports (LOCAL_HTTP_ADDRESS), so that two clusters never meet."""
    from distributed import Client, LocalCluster  # optional dependency (the `dask` extra)

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=LOCAL_HTTP_ADDRESS,
                           worker_dashboard_address=LOCAL_HTTP_ADDRESS) if address == "local" else None
    client = Client(cluster if cluster is not None else address)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_on_client(client: Any, base: dict[str, Any], samples: list[dict[str, float]], chunk_size: int = 64,
                  on_chunk: Callable[[int, np.ndarray], None] | None = None,
                  cancel: threading.Event | None = None) -> np.ndarray:
    """Evaluate the chunks on an open Dask client (see `dask_client`)."""
    from distributed import as_completed  # optional dependency (the `dask` extra)

    chunks = chunked(samples, chunk_size)
    futures = [client.submit(evaluate_chunk, base, ch, pure=True) for ch in chunks]
    index = {f.key: k for k, f in enumerate(futures)}
    out = np.empty((len(samples), len(METRICS)))
    for fut in as_completed(futures):
        if cancel is not None and cancel.is_set():
            client.cancel(futures)
            raise StudyCancelled()
        k = index[fut.key]
        res = fut.result()
        out[k * chunk_size:k * chunk_size + len(res)] = res
        if on_chunk:
            on_chunk(k * chunk_size, res)
    return out


def run_dask(base: dict[str, Any], samples: list[dict[str, float]], address: str, chunk_size: int = 64,
             on_chunk: Callable[[int, np.ndarray], None] | None = None,
             cancel: threading.Event | None = None) -> np.ndarray:
    """Evaluate on a Dask distributed cluster at `address` ("local": a 2-worker LocalCluster)."""
    with dask_client(address) as client:
        return run_on_client(client, base, samples, chunk_size, on_chunk, cancel)


def percentiles(values: np.ndarray, qs: tuple[float, ...] = (1, 5, 50, 95, 99)) -> dict[str, float | None]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {f"p{q:g}": None for q in qs}
    return {f"p{q:g}": float(np.percentile(v, q)) for q in qs}
