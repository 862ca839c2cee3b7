"""Reliability, round two: clients that stop reading, slow heads and bodies, the connection cap,
descriptor exhaustion and a flood of CPU-bound solves, each against the real server."""

from __future__ import annotations

import json
import re
import resource
import socket
import threading
from pathlib import Path

import httpx
import pytest

from tests.support.servers import RunningServer
from tests.support.waiting import wait_until

WAIT_S = 60.0  # upper bound of every wait on a condition below (never reached when the server behaves)
# a schema-valid scenario the model refuses (self-consistent feedback does not converge)
REFUSED_SOLVE = {"params": {
    "speed_rpm": 2485.6522, "gamma_deg": 0.2465, "beta_deg": 21.8909, "m1_kg": 51456.7575, "m2_kg": 482.7618,
    "J1_kg_m2": 504809.4983, "m0e_kg_m": 0.0161, "l1_m": -0.4408, "l2_m": 6.9181, "k1x_N_per_m": 43282751.3919,
    "k1y_N_per_m": 29013933.3983, "k2x_N_per_m": 207927094.2594, "k2y_N_per_m": 263859694.8179,
    "k3x_N_per_m": 386168.872, "c1x_N_s_per_m": 423.5673, "c1y_N_s_per_m": 1.0431, "c2x_N_s_per_m": 16.5601,
    "c2y_N_s_per_m": 16.678, "c3x_N_s_per_m": 547.2606, "material_mass_kg": 98494.3432, "binding_coefficient": 0.3526,
    "panel_accel_g": 0.6159, "panel_work_time_s": 0.0372, "impact_duration_s": 0.5815, "arc_angle_deg": 80.6235,
    "arc_radius_m": 88.9184, "centroid_radius_m": 37.7762, "centroid_angle_deg": 71.3033,
    "impact_feedback": "self_consistent"}}


def wait_for(condition, what: str, timeout_s: float = WAIT_S, every_s: float = 0.05):
    return wait_until(condition, timeout=timeout_s, interval=every_s, what=what)


def raw_request(server: RunningServer, head: bytes, rcvbuf: int | None = None) -> socket.socket:
    s = socket.socket()
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.connect(("127.0.0.1", server.port))
    s.sendall(head)
    return s


def post_head(path: str, body: bytes, length: int | None = None) -> bytes:
    return (f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(body) if length is None else length}\r\n\r\n").encode() + body


def read_reply(s: socket.socket, timeout_s: float = WAIT_S) -> bytes:
    """Everything the server sends until it closes the connection."""
    s.settimeout(timeout_s)
    data = b""
    while True:
        try:
            chunk = s.recv(65536)
        except ConnectionResetError:
            return data
        if not chunk:
            return data
        data += chunk


def log_lines(server: RunningServer, pattern: str) -> list[str]:
    return [line for line in server.log_path.read_text(errors="replace").splitlines() if re.search(pattern, line)]


@pytest.fixture()
def server_with(tmp_path):
    started: list[RunningServer] = []

    def start(**env: str) -> RunningServer:
        s = RunningServer(tmp_path / f"s{len(started)}", env={f"FLIPFLOW_{k.upper()}": v for k, v in env.items()})
        started.append(s.start())
        return s

    yield start
    for s in started:
        s.stop()


def test_a_client_that_stops_reading_a_stream_loses_its_slot(server_with):
    """Finding 1: a time stream whose reader stalls held the heavy slot for 600 s."""
    server = server_with(heavy_concurrency="1", send_timeout_s="1")
    body = json.dumps({"duration_s": 28.8, "samples_per_period": 512, "chunk_points": 100}).encode()
    stalled = raw_request(server, post_head("/api/time", body), rcvbuf=4096)  # and never read
    try:
        def sweep_status() -> int:
            return httpx.post(server.base + "/api/sweep", json={"n_points": 4, "block": 4}, timeout=WAIT_S).status_code

        wait_for(lambda: sweep_status() == 503, "the stalled stream to hold the only heavy slot")
        wait_for(lambda: sweep_status() == 200, "the stalled client to lose its slot", every_s=0.2)
        assert log_lines(server, "stopped reading")
    finally:
        stalled.close()


def test_a_trickled_request_head_is_cut(server_with):
    """Finding 3: 2000 connections trickling headers stayed open."""
    server = server_with(header_timeout_s="1")
    s = raw_request(server, b"GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n")
    closed = threading.Event()

    def trickle() -> None:  # one more header line now and then, never the blank line that ends the head
        while not closed.wait(0.2):
            try:
                s.sendall(b"X-Slow: 1\r\n")
            except OSError:
                return

    threading.Thread(target=trickle, daemon=True).start()
    try:
        reply = read_reply(s)
    finally:
        closed.set()
        s.close()
    assert reply.startswith(b"HTTP/1.1 408")
    assert httpx.get(server.base + "/healthz").status_code == 200


def test_half_sent_and_trickled_bodies_are_cut(server_with):
    """Finding 3: a half-sent body was held 600 s."""
    server = server_with(body_timeout_s="1", body_total_timeout_s="2")
    half = raw_request(server, post_head("/api/solve", b'{"params":', length=100))
    assert read_reply(half).startswith(b"HTTP/1.1 408")
    half.close()
    slow = raw_request(server, post_head("/api/solve", b"", length=1000))
    done = threading.Event()

    def trickle() -> None:  # one byte every 0.2 s: each piece in time, the whole body not
        while not done.wait(0.2):
            try:
                slow.sendall(b" ")
            except OSError:
                return

    threading.Thread(target=trickle, daemon=True).start()
    try:
        assert read_reply(slow).startswith(b"HTTP/1.1 408")
    finally:
        done.set()
        slow.close()
    assert len(log_lines(server, "body did not arrive in time")) == 1  # two timeouts, one log line


def test_connections_beyond_the_cap_are_shed_and_logged_once(server_with):
    server = server_with(max_connections="8", log_interval_s="600", header_timeout_s="60")
    idle = [raw_request(server, b"") for _ in range(8)]
    try:
        wait_for(lambda: httpx.get(server.base + "/healthz").status_code == 503, "the cap to be reached")
        extra = [raw_request(server, b"") for _ in range(20)]
        replies = [read_reply(s, 10) for s in extra]
        for s in extra:
            s.close()
        assert all(r.startswith(b"HTTP/1.1 503") for r in replies)
    finally:
        for s in idle:
            s.close()
    wait_for(lambda: httpx.get(server.base + "/healthz").status_code == 200, "the server to answer again")
    assert len(log_lines(server, "shed connections")) == 1


def test_descriptor_exhaustion_is_logged_once_and_survived(server_with):
    """Finding 3: ~20 000 slow connections exhausted the file limit and nothing was logged."""
    server = server_with(max_connections="4000", log_interval_s="600", header_timeout_s="60")
    assert httpx.post(server.base + "/api/sweep", json={"n_points": 4}, timeout=WAIT_S).status_code == 200  # warm
    in_use = len(list(Path(f"/proc/{server.proc.pid}/fd").iterdir()))
    resource.prlimit(server.proc.pid, resource.RLIMIT_NOFILE, (in_use + 16, in_use + 16))
    held = []
    try:
        for _ in range(60):
            held.append(raw_request(server, b""))
        wait_for(lambda: log_lines(server, "out of file descriptors"), "the descriptor limit to be logged")
    finally:
        for s in held:
            s.close()
    wait_for(lambda: server.healthy(2), "the server to answer again")
    assert len(log_lines(server, "out of file descriptors")) == 1


def gauge(server: RunningServer, name: str) -> float:
    """An unlabelled gauge of GET /metrics."""
    text = httpx.get(server.base + "/metrics", timeout=WAIT_S).text
    return float(re.search(rf"^{name} (\S+)$", text, re.M).group(1))


SLOW_RUNUP = {"ramp_time_s": 20, "with_impact": True}  # several seconds of integration: slow by construction


def test_healthz_answers_while_a_flood_of_solves_is_computing(server_with):
    """Finding 4: 80 concurrent solves kept /healthz above 5 s. With the one CPU slot held by a slow run-up:
    every solve of a flood is refused with 503 + Retry-After, /healthz answers, and the run-up ends after it."""
    server = server_with(cpu_concurrency="1", cpu_queue="0")
    order: list[tuple[str, int]] = []
    lock = threading.Lock()

    def record(kind: str, status: int) -> None:
        with lock:
            order.append((kind, status))

    slow = threading.Thread(target=lambda: record("runup", httpx.post(
        server.base + "/api/runup", json=SLOW_RUNUP, timeout=WAIT_S).status_code))
    slow.start()
    wait_for(lambda: gauge(server, "flipflow_cpu_computing") == 1, "the run-up to hold the CPU slot", every_s=0.01)

    def solve() -> None:
        r = httpx.post(server.base + "/api/solve", json=REFUSED_SOLVE, timeout=WAIT_S)
        assert r.status_code != 503 or r.headers.get("retry-after")
        record("solve", r.status_code)

    flood = [threading.Thread(target=solve) for _ in range(20)]
    for t in flood:
        t.start()
    for t in flood:
        t.join(WAIT_S)
    health = httpx.get(server.base + "/healthz", timeout=WAIT_S)
    record("healthz", health.status_code)
    slow.join(WAIT_S)
    assert health.status_code == 200
    assert [status for kind, status in order if kind == "solve"] == [503] * len(flood), order
    assert order[-2:] == [("healthz", 200), ("runup", 200)], order  # the computation still ran after /healthz
    assert gauge(server, "flipflow_cpu_computing") == 0
