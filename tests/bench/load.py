"""Load test on loopback: concurrent clients mixing solve, sweep, study, time and scenario calls.

Run: python tests/bench/load.py [--clients 16] [--seconds 60] [--think-s 0] [--url http://127.0.0.1:PORT]
     python tests/bench/load.py --memory-cycles 50     (RSS over cycles of big uploads and cancelled studies)
     python tests/bench/load.py --large-reads 8        (GETs of a finished 20 000-sample study, concurrently)
Without --url it starts its own server on a free loopback port. --think-s T makes each client a
designer who pauses a random time (exponential, mean T seconds) after each answer; 0 is a flood. Bounded in count
and time; stops by itself. Reports requests/s, p50/p99 latency, the share of
503s (with Retry-After, under deliberate saturation: not an error), errors (any
other 5xx, a timeout, a reset connection or a wrong result), the server's
memory growth, and the latency of GET /healthz probed every 0.1 s while the
load saturates the CPU-bound gates.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from flipflow.app.api.serialize import solve_json  # noqa: E402
from flipflow.core.model import FlipFlowModel  # noqa: E402
from flipflow.core.scenario import resolve  # noqa: E402

SOLVE_VARIANTS = [{}, {"material_mass_kg": 5000.0}, {"binding_coefficient": 0.3}, {"speed_rpm": 900.0}]
MAX_REQUESTS_PER_CLIENT = 100_000


def expected_solutions() -> list[float]:
    """x2 amplitude with impact [mm] of each solve variant, from the core directly."""
    return [solve_json(FlipFlowModel(resolve(None, v)).run_solve(), "paper-calibrated")["with_impact"]["x2"]["amplitude_mm"]
            for v in SOLVE_VARIANTS]


@dataclass
class Tally:
    latencies: list[float] = field(default_factory=list)
    ok: int = 0
    busy: int = 0
    errors: list[str] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def record(self, dt: float, status: str, detail: str = "") -> None:
        with self.lock:
            self.latencies.append(dt)
            if status == "ok":
                self.ok += 1
            elif status == "busy":
                self.busy += 1
            else:
                self.errors.append(detail)


def one_call(c: httpx.Client, rng: random.Random, expected: list[float]) -> tuple[str, str]:
    kind = rng.choices(["solve", "sweep", "study", "time", "scenario"], weights=[6, 2, 1, 1, 2])[0]
    if kind == "solve":
        i = rng.randrange(len(SOLVE_VARIANTS))
        r = c.post("/api/solve", json={"params": SOLVE_VARIANTS[i]})
        if r.status_code == 200:
            got = r.json()["with_impact"]["x2"]["amplitude_mm"]
            return ("ok", "") if abs(got - expected[i]) <= 1e-9 * abs(expected[i]) else ("error", "wrong solve result")
    elif kind == "scenario":
        title = f"load {rng.random()}"
        r = c.post("/api/scenarios", json={"title": title})
        if r.status_code == 200:
            back = c.get(f"/api/scenarios/{r.json()['id']}")
            return ("ok", "") if back.status_code == 200 and back.json()["title"] == title else ("error", "lost scenario")
    else:
        body = {"sweep": ("/api/sweep", {"n_points": 60, "block": 20}),
                "study": ("/api/study", {"field": "binding_coefficient", "values": [0.2, 0.3], "n_points": 20}),
                "time": ("/api/time", {"duration_s": 2.0, "samples_per_period": 32})}[kind]
        with c.stream("POST", body[0], json=body[1]) as r:
            if r.status_code == 200:
                lines = [l for l in r.iter_lines() if l]
                last = json.loads(lines[-1]) if lines else {}
                return ("ok", "") if last.get("done") else ("error", f"{kind} stream ended early: {last}")
            r.read()
    if r.status_code == 503 and "retry-after" in r.headers:
        return "busy", ""
    return "error", f"{kind}: HTTP {r.status_code}"


def client_loop(base: str, seconds: float, seed: int, expected: list[float], tally: Tally,
                think_s: float = 0.0) -> None:
    rng = random.Random(seed)
    deadline = time.monotonic() + seconds
    with httpx.Client(base_url=base, timeout=60) as c:
        for _ in range(MAX_REQUESTS_PER_CLIENT):
            if time.monotonic() >= deadline:
                return
            t = time.perf_counter()
            try:
                status, detail = one_call(c, rng, expected)
            except (httpx.TimeoutException, httpx.TransportError) as exc:
                status, detail = "error", f"{type(exc).__name__}: {exc}"
            tally.record(time.perf_counter() - t, status, detail)
            pause = rng.expovariate(1 / think_s) if think_s > 0 else 0.0  # a designer reads the answer
            time.sleep(max(0.0, min(pause, deadline - time.monotonic())))


def probe_healthz(base: str) -> None:
    """`--probe URL`: GET /healthz every 0.1 s until stdin closes, then print the latencies [s] and
    failures as JSON. A process of its own, so that the load clients' JSON parsing cannot delay it."""
    latencies, failures = [], []
    print("ready", flush=True)  # imported and about to probe: the load may start
    stop = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    with httpx.Client(base_url=base, timeout=30) as c:
        while not stop.wait(0.1):
            t = time.perf_counter()
            try:
                ok, detail = c.get("/healthz").status_code == 200, "healthz: not 200"
            except httpx.TransportError as exc:
                ok, detail = False, f"{type(exc).__name__}: {exc}"
            latencies.append(time.perf_counter() - t)
            if not ok:
                failures.append(detail)
    print(json.dumps({"latencies": latencies, "failures": failures}), flush=True)


def start_prober(base: str) -> subprocess.Popen:
    """The /healthz prober process, once it probes (its imports take seconds on a loaded machine)."""
    prober = subprocess.Popen([sys.executable, __file__, "--probe", base], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    prober.stdout.readline()
    return prober


def percentile_ms(values: list[float], q: float) -> float:
    v = sorted(values) or [0.0]
    return 1e3 * v[min(len(v) - 1, int(q * len(v)))]


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def run_load(base: str, clients: int, seconds: float, server_pid: int | None = None,
             warmup_seconds: float = 0.0, think_s: float = 0.0) -> dict:
    """Load for `seconds`; memory growth is measured from the end of a `warmup_seconds` load
    (thread pools and allocator arenas fill up first)."""
    expected = expected_solutions()
    with httpx.Client(base_url=base, timeout=60) as c:  # warm up the server's compiled kernels
        c.post("/api/solve", json={})
    if warmup_seconds > 0:
        warm = [threading.Thread(target=client_loop, args=(base, warmup_seconds, 1000 + k, expected, Tally()))
                for k in range(clients)]
        for t in warm:
            t.start()
        for t in warm:
            t.join(warmup_seconds + 120)
    rss0 = rss_kib(server_pid) if server_pid else 0
    tally = Tally()
    threads = [threading.Thread(target=client_loop, args=(base, seconds, k, expected, tally, think_s))
               for k in range(clients)]
    prober = start_prober(base)
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join(seconds + 120)
    probed = json.loads(prober.communicate(input="", timeout=120)[0])
    health = probed["latencies"]
    tally.errors.extend(probed["failures"])
    wall = time.perf_counter() - t0
    lat = sorted(tally.latencies) or [0.0]
    rss1 = rss_kib(server_pid) if server_pid else 0
    n = len(tally.latencies)
    return {
        "clients": clients, "think_s": think_s, "seconds": round(wall, 2), "requests": n, "requests_per_s": n / wall,
        "p50_ms": percentile_ms(lat, 0.5), "p99_ms": percentile_ms(lat, 0.99),
        "share_503": tally.busy / max(n, 1), "errors": len(tally.errors), "error_samples": tally.errors[:5],
        "rss_before_MiB": rss0 / 1024, "rss_after_MiB": rss1 / 1024,
        "memory_growth": (rss1 - rss0) / rss0 if rss0 else None,
        "healthz_probes": len(health), "healthz_p50_ms": percentile_ms(health, 0.5),
        "healthz_p99_ms": percentile_ms(health, 0.99), "healthz_max_ms": 1e3 * max(health, default=0.0),
    }


QUANTITIES = ("x1_amplitude", "y1_amplitude", "x2_amplitude", "y2_amplitude", "phi_amplitude")


def big_upload(cycle: int, note_chars: int = 17_000) -> str:
    """~7 MB of measurement CSV: 400 rows at 40 speeds, each with a long note (cut to the cap by the server)."""
    lines = ["speed_rpm,quantity,condition,value,unit,note"]
    for k in range(40):
        for q in QUANTITIES:
            for cond in ("with_impact", "without_impact"):
                unit = "rad" if q.startswith("phi") else "mm"
                lines.append(f"{700 + 5 * k + cycle * 1e-3},{q},{cond},1.0,{unit},{'n' * note_chars}")
    return "\n".join(lines) + "\n"


def wait_ended(c: httpx.Client, url: str, timeout_s: float = 300.0) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        st = c.get(url).json().get("status")
        if st != "running":
            return st
        time.sleep(0.1)
    raise RuntimeError(f"{url} still running after {timeout_s:g} s")


def one_memory_cycle(c: httpx.Client, cycle: int) -> None:
    """A fit of a big upload cancelled at once, and a D = 20 Sobol' study cancelled after its first results."""
    fit = {"measurements": {"text": big_upload(cycle)}, "fit": [{"field": "m0e_kg_m"}], "starts": 1, "seed": cycle}
    r = c.post("/api/calibrations", json=fit)
    if r.status_code == 200:
        cid = r.json()["id"]
        c.post(f"/api/calibrations/{cid}/cancel")
        wait_ended(c, f"/api/calibrations/{cid}")
    sobol = {"kind": "sobol", "sobol": {"n": 512, "seed": cycle, "fields": [
        {"field": f, "a": lo, "b": hi} for f, lo, hi in SOBOL_FIELDS]}}
    r = c.post("/api/studies", json=sobol)
    if r.status_code == 200:
        sid = r.json()["id"]
        c.post(f"/api/studies/{sid}/cancel")
        wait_ended(c, f"/api/studies/{sid}/status")


SOBOL_FIELDS = [("k2x_N_per_m", 2.5e6, 4.5e6), ("k2y_N_per_m", 2e8, 4e8), ("material_mass_kg", 4000, 7000),
                ("binding_coefficient", 0.1, 0.4), ("m0e_kg_m", 100, 140), ("J1_kg_m2", 5000, 7000),
                ("k1x_N_per_m", 2e6, 4e6), ("k1y_N_per_m", 2e6, 4e6), ("c1x_N_s_per_m", 1e3, 5e3),
                ("c1y_N_s_per_m", 1e3, 5e3), ("c2x_N_s_per_m", 1e3, 5e3), ("c2y_N_s_per_m", 1e3, 5e3),
                ("panel_accel_g", 30, 60), ("panel_work_time_s", 5e-4, 2e-3), ("impact_duration_s", 2e-3, 4e-3),
                ("speed_rpm", 780, 840), ("k3x_N_per_m", 1e5, 5e5), ("c3x_N_s_per_m", 100, 500),
                ("m2_kg", 2000, 3000), ("m1_kg", 9000, 11000)]


def run_memory_cycles(base: str, cycles: int, server_pid: int | None, warmup: int = 3) -> dict:
    """RSS after `warmup` cycles and after `cycles` more, with /healthz probed throughout."""
    with httpx.Client(base_url=base, timeout=120, headers={"X-Flipflow": "1"}) as c:
        for k in range(warmup):
            one_memory_cycle(c, 10_000 + k)
        rss0 = rss_kib(server_pid) if server_pid else 0
        prober = start_prober(base)
        t0 = time.perf_counter()
        for k in range(cycles):
            one_memory_cycle(c, k)
        wall = time.perf_counter() - t0
        health = json.loads(prober.communicate(input="", timeout=120)[0])
        rss1 = rss_kib(server_pid) if server_pid else 0
    return {"cycles": cycles, "seconds": round(wall, 1), "rss_before_MiB": rss0 / 1024, "rss_after_MiB": rss1 / 1024,
            "healthz_p50_ms": percentile_ms(health["latencies"], 0.5),
            "healthz_p99_ms": percentile_ms(health["latencies"], 0.99), "healthz_failures": len(health["failures"])}


def run_large_reads(base: str, readers: int, seconds: float, server_pid: int | None) -> dict:
    """`readers` clients GET a finished 20 000-sample study over and over while /healthz is probed."""
    spec = {"kind": "monte_carlo", "monte_carlo": {"n": 20000, "seed": 5, "fields": [
        {"field": "k2x_N_per_m", "low": 2e6, "high": 5e6}, {"field": "material_mass_kg", "low": 4000, "high": 7000}]}}
    with httpx.Client(base_url=base, timeout=600, headers={"X-Flipflow": "1"}) as c:
        sid = c.post("/api/studies", json=spec).json()["id"]
        wait_ended(c, f"/api/studies/{sid}/status", 1800)
    tally, rss0 = Tally(), rss_kib(server_pid) if server_pid else 0

    def reader() -> None:
        deadline = time.monotonic() + seconds
        with httpx.Client(base_url=base, timeout=120) as rc:
            while time.monotonic() < deadline:
                t = time.perf_counter()
                r = rc.get(f"/api/studies/{sid}")
                ok = "ok" if r.status_code == 200 else "busy" if r.status_code == 503 else "error"
                tally.record(time.perf_counter() - t, ok, f"HTTP {r.status_code}")

    prober = start_prober(base)
    threads = [threading.Thread(target=reader) for _ in range(readers)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join(seconds + 300)
    wall = time.perf_counter() - t0
    health = json.loads(prober.communicate(input="", timeout=120)[0])
    n = len(tally.latencies)
    return {"readers": readers, "requests": n, "requests_per_s": n / wall, "p50_ms": percentile_ms(tally.latencies, 0.5),
            "p99_ms": percentile_ms(tally.latencies, 0.99), "share_503": tally.busy / max(n, 1),
            "errors": len(tally.errors), "rss_before_MiB": rss0 / 1024,
            "rss_after_MiB": (rss_kib(server_pid) if server_pid else 0) / 1024,
            "healthz_p50_ms": percentile_ms(health["latencies"], 0.5),
            "healthz_p99_ms": percentile_ms(health["latencies"], 0.99)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--clients", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--think-s", type=float, default=0.0, help="mean pause of a client after each answer [s]")
    ap.add_argument("--url", default=None)
    ap.add_argument("--warmup", type=float, default=10.0, help="seconds of load before the memory baseline")
    ap.add_argument("--memory-cycles", type=int, default=0, help="instead: RSS over this many upload/cancel cycles")
    ap.add_argument("--large-reads", type=int, default=0, help="instead: this many clients GET a large study")
    ap.add_argument("--probe", metavar="URL", help=argparse.SUPPRESS)  # the /healthz prober (see probe_healthz)
    args = ap.parse_args()
    if args.probe:
        probe_healthz(args.probe)
        return

    def measure(base: str, pid: int | None) -> dict:
        if args.memory_cycles:
            return run_memory_cycles(base, args.memory_cycles, pid)
        if args.large_reads:
            return run_large_reads(base, args.large_reads, args.seconds, pid)
        return run_load(base, args.clients, args.seconds, pid, args.warmup, think_s=args.think_s)

    if args.url:
        print(json.dumps(measure(args.url, None), indent=1))
        return
    from tests.support.servers import RunningServer

    with tempfile.TemporaryDirectory() as d:
        server = RunningServer(Path(d)).start()
        try:
            print(json.dumps(measure(server.base, server.proc.pid), indent=1))
        finally:
            server.stop()


if __name__ == "__main__":
    main()
