"""Reliability: load on loopback, SIGKILL during saves, old schema versions, exposure, stream limits."""

from __future__ import annotations

import importlib.util
import os
import signal
import sqlite3
import sys
import threading
import time

import httpx
import pytest

from flipflow.app.api.settings import Settings
from flipflow.app.api.store import ScenarioStore

from tests.support.servers import REPO, RunningServer
from tests.support.waiting import wait_until


def load_module():
    spec = importlib.util.spec_from_file_location("flipflow_load", REPO / "tests" / "bench" / "load.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_short_load_has_no_errors(tmp_path):
    server = RunningServer(tmp_path).start()
    try:
        report = load_module().run_load(server.base, clients=16, seconds=10, server_pid=server.proc.pid)
    finally:
        server.stop()
    assert report["errors"] == 0, report["error_samples"]
    assert report["requests"] > 50


def test_sigkill_during_concurrent_saves_loses_nothing_acknowledged(tmp_path):
    server = RunningServer(tmp_path).start()
    acknowledged: list[tuple[str, str]] = []
    lock = threading.Lock()
    stop = threading.Event()

    def saver(k: int) -> None:
        with httpx.Client(base_url=server.base, timeout=10) as c:
            for i in range(10_000):
                if stop.is_set():
                    return
                title = f"burst {k}-{i}"
                try:
                    r = c.post("/api/scenarios", json={"title": title})
                except httpx.TransportError:
                    return
                if r.status_code == 200:
                    with lock:
                        acknowledged.append((r.json()["id"], title))

    threads = [threading.Thread(target=saver, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    # kill once a good number of saves are acknowledged and more are in flight
    wait_until(lambda: len(acknowledged) > 20, timeout=300, interval=0.02, what="20 acknowledged saves")
    server.stop(kill=True)
    stop.set()
    for t in threads:
        t.join(15)
    assert len(acknowledged) > 20
    restarted = RunningServer(tmp_path).start()
    try:
        with httpx.Client(base_url=restarted.base, timeout=120) as c:
            for sid, title in acknowledged:
                r = c.get(f"/api/scenarios/{sid}")
                assert r.status_code == 200 and r.json()["title"] == title
    finally:
        restarted.stop()
    assert ScenarioStore(Settings(data_dir=tmp_path).database_path).integrity_ok()
    with sqlite3.connect(Settings(data_dir=tmp_path).database_path) as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_older_schema_version_answers_a_clear_error(tmp_path):
    store = ScenarioStore(Settings(data_dir=tmp_path).database_path)
    with sqlite3.connect(store.path) as db:
        db.execute("INSERT INTO scenarios (id, schema_version, body) VALUES (?, 0, ?)",
                   ("0123456789abcdef0123", '{"schema_version": 0, "params": {}}'))
    server = RunningServer(tmp_path).start()
    try:
        r = httpx.get(server.base + "/api/scenarios/0123456789abcdef0123")
    finally:
        server.stop()
    assert r.status_code == 422 and "schema version 0" in r.json()["message"]


def test_binds_to_loopback_by_default():
    s = Settings()
    assert s.host == "127.0.0.1" and s.viewer_host == "127.0.0.1"


def test_saturation_answers_503_with_retry_after_and_a_dropped_stream_frees_its_slot(tmp_path):
    server = RunningServer(tmp_path, env={"FLIPFLOW_HEAVY_CONCURRENCY": "1"}).start()
    try:
        def hold() -> None:  # a run-up holds the only heavy slot for seconds (retried if a probe has it)
            for _ in range(200):
                r = httpx.post(server.base + "/api/runup", json={"ramp_time_s": 30, "settle_time_s": 10}, timeout=120)
                if r.status_code != 503:
                    return
                time.sleep(0.01)

        holder = threading.Thread(target=hold)
        holder.start()
        busy = wait_until(lambda: (r := httpx.post(server.base + "/api/sweep", json={"n_points": 10}, timeout=120))
                          .status_code == 503 and r, timeout=300, what="the run-up to take the only slot")
        assert busy.headers["retry-after"]
        holder.join(120)
        with httpx.Client(base_url=server.base, timeout=60) as c:
            with c.stream("POST", "/api/sweep", json={"n_points": 1000, "block": 5, "f_max_hz": 60}) as r:
                assert r.status_code == 200
                next(r.iter_lines())  # then drop the connection mid-stream
        wait_until(lambda: httpx.post(server.base + "/api/sweep", json={"n_points": 10, "block": 10},
                                      timeout=120).status_code == 200,
                   timeout=300, interval=0.2, what="the dropped stream's slot to come back")
    finally:
        server.stop()


@pytest.mark.skipif(not hasattr(signal, "SIGPIPE"), reason="POSIX signal")
def test_a_broken_pipe_does_not_kill_the_server(tmp_path):
    """A write to a socket whose peer has just closed raises SIGPIPE; the server must ignore it (and see
    EPIPE) like any Python program, or a page closed mid-stream ends the server without a word."""
    server = RunningServer(tmp_path).start()
    try:
        os.kill(server.proc.pid, signal.SIGPIPE)
        # a pending signal is delivered before the process runs any more of its own code, so a server
        # that answers after the kill has received it (no sleep needed); one that dies of it does not answer
        assert server.healthy(timeout_s=10), f"the server died of SIGPIPE: {server.proc.poll()}"
        assert server.proc.poll() is None
    finally:
        server.stop()
