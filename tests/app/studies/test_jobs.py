"""The one job runner of studies and calibrations: every read of a job that ends, or starts again, finds it
in one state (never a 404, never "done" without its result), on a real SQLite store."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import pytest

from flipflow.app.studies.calibration_jobs import CalibrationRequest, CalibrationRunner
from flipflow.app.studies.designspace_jobs import StudyRunner
from flipflow.app.studies.study_specs import StudySpec
from flipflow.app.api.errors import ApiError
from flipflow.app.api.service import Gate
from flipflow.app.api.store import ScenarioStore

from tests.support.waiting import wait_until

GRID = {"kind": "grid", "grid": [{"field": "material_mass_kg", "min": 4000, "max": 6000, "n": 2}]}
FIT = {"dataset": "paper-section4", "starts": 1, "fit": [{"field": "m0e_kg_m"}]}


@pytest.fixture()
def busy_switching():
    """Thread switches as often as the interpreter allows, so that a window between two reads is hit."""
    before = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    yield
    sys.setswitchinterval(before)


def hammer(read, stop: threading.Event, problems: list[str]) -> threading.Thread:
    def loop() -> None:
        while not stop.is_set():
            try:
                problem = read()
            except ApiError as exc:  # 503: more large reads at once than allowed, retried
                problem = None if exc.status == 503 else f"{exc.status}: {exc.message}"
            if problem:
                problems.append(problem)
    t = threading.Thread(target=loop, daemon=True)
    t.start()
    return t


def study_read_problem(runner: StudyRunner, sid: str) -> str | None:
    st = runner.status(sid)["status"]
    body = runner.get(sid)
    if st not in ("running", "done", "cancelled"):
        return f"status {st}"
    if body["status"] == "done" and ("partial" in body or len(body.get("samples", ())) != 2):
        return f"done without its results: {sorted(body)}"
    return None


def test_status_and_reads_while_studies_end_and_start_again(tmp_path: Path, busy_switching):
    runner = StudyRunner(ScenarioStore(tmp_path / "s.sqlite3"))
    stop, problems = threading.Event(), []
    for seed in range(6):
        spec = StudySpec(**{**GRID, "title": f"race {seed}"})
        sid = runner.start(spec)["id"]
        runner.cancel(sid)
        wait_until(lambda: runner.status(sid)["status"] != "running", timeout=120, what="the cancel")
        readers = [hammer(lambda: study_read_problem(runner, sid), stop, problems) for _ in range(3)]
        for _ in range(3):  # started again while read: a cancelled study restarts, a done one stays done
            runner.start(spec)
            wait_until(lambda: runner.status(sid)["status"] != "running", timeout=120, what="the study")
        stop.set()
        for t in readers:
            t.join(60)
        stop.clear()
        assert runner.status(sid)["status"] == "done"
    assert sorted(set(problems)) == []


def test_reads_while_calibrations_end(tmp_path: Path, busy_switching):
    runner = CalibrationRunner(ScenarioStore(tmp_path / "s.sqlite3"), Gate(4, "fits"))
    stop, problems = threading.Event(), []

    def read(cid: str) -> str | None:
        got = runner.get(cid)
        if got["status"] == "done" and "result" not in got:
            return f"done without its result: {sorted(got)}"
        return None if got["status"] in ("running", "done") else f"status {got['status']}"

    for seed in range(3):
        cid = runner.start(CalibrationRequest(**FIT, seed=seed))["id"]
        readers = [hammer(lambda: read(cid), stop, problems) for _ in range(3)]
        wait_until(lambda: runner.status(cid)["status"] != "running", timeout=300, what="the fit")
        stop.set()
        for t in readers:
            t.join(60)
        stop.clear()
    assert sorted(set(problems)) == []


# --- failures are logged; streams end; the Sobol' study is the core's pipeline ------------------------------

def test_a_study_that_fails_is_logged_with_its_traceback_and_read_as_failed(tmp_path: Path, caplog):
    store = ScenarioStore(tmp_path / "s.sqlite3", max_bytes=1024)  # too small for the result: storing fails
    runner = StudyRunner(store)
    with caplog.at_level("ERROR", logger="flipflow.jobs"):
        sid = runner.start(StudySpec(**GRID))["id"]
        st = wait_until(lambda: (s := runner.status(sid))["status"] != "running" and s, timeout=120, what="the study")
    assert st["status"] == "failed" and st["error"]
    logged = [r for r in caplog.records if sid in r.getMessage()]
    assert len(logged) == 1 and logged[0].exc_info is not None


def test_a_progress_stream_ends_at_its_deadline_while_the_job_runs(tmp_path: Path):
    from flipflow.app.studies.jobs import JobRunner
    store = ScenarioStore(tmp_path / "s.sqlite3")
    runner = JobRunner(store, Gate(1, "jobs"), "job", lambda rid: None, (RuntimeError,))

    def work(job) -> None:
        job.cancel.wait(120)
        raise RuntimeError("cancelled")
    assert runner.start("jb1", {}, 1, work)
    try:
        readings = list(runner.follow("jb1", lambda st: iter([{"status": st.status}]), max_s=0.0))
        assert readings == [{"status": "running"}]
    finally:
        runner.cancel("jb1")
    st = wait_until(lambda: (s := runner.state("jb1")).status != "running" and s, timeout=60, what="the cancel")
    assert st.status == "cancelled" and runner.runs == {}


SOBOL = {"kind": "sobol", "params": {"material_mass_kg": 0.0},
         "sobol": {"n": 16, "seed": 3, "fields": [{"field": "k2x_N_per_m", "dist": "normal", "a": 3.511e6, "b": 3.5e5},
                                                   {"field": "c3x_N_s_per_m", "dist": "uniform", "a": 2e4, "b": 4e4}]}}


def test_a_sobol_study_is_the_cores_run_sobol_with_the_indices_it_had(tmp_path: Path):
    from flipflow.core.sensitivity import run_sobol
    runner = StudyRunner(ScenarioStore(tmp_path / "s.sqlite3"))
    spec = StudySpec(**SOBOL)
    sid = runner.start(spec)["id"]
    wait_until(lambda: runner.status(sid)["status"] != "running", timeout=300, what="the Sobol' study")
    body = runner.get(sid)
    from flipflow.app.studies.designspace_jobs import sobol_dists
    designs: list[list[dict]] = []
    direct = run_sobol(body["spec"]["params"], sobol_dists(spec.sobol), 16, 3, threads=1, on_design=designs.append)
    assert body["sobol"] == direct.to_dict() and len(designs) == 1 and len(designs[0]) == body["total"] == 64
    # the indices the study's own pipeline gave before it called the core's (same seed, same numbers)
    x2 = body["sobol"]["metrics"]["amplitude_without_x2_m"]
    assert x2["S1"] == pytest.approx({"c3x_N_s_per_m": 0.1484815823706074, "k2x_N_per_m": 0.8963851994178876},
                                     rel=1e-6, abs=1e-9)
    assert x2["ST"] == pytest.approx({"c3x_N_s_per_m": 0.13371704982813254, "k2x_N_per_m": 0.8748866524872031},
                                     rel=1e-6, abs=1e-9)


# --- large reads: encoded once when the study ends, sent in pieces between which the loop answers others --------

def test_a_finished_study_is_encoded_in_its_own_thread_before_any_read(tmp_path: Path):
    runner = StudyRunner(ScenarioStore(tmp_path / "s.sqlite3"))
    sid = runner.start(StudySpec(**GRID))["id"]
    wait_until(lambda: runner.status(sid)["status"] == "done", timeout=120, what="the grid study")
    cached = runner.bodies.get(sid)
    assert cached is not None and runner.body(sid) is cached  # the read sends the bytes encoded at the end
    assert runner.get(sid)["samples"] == [{"material_mass_kg": 4000.0}, {"material_mass_kg": 6000.0}]


def test_a_large_body_is_sent_in_views_with_a_turn_of_the_loop_after_each():
    import asyncio
    from flipflow.app.web.streaming import BODY_CHUNK_BYTES, large_json_response
    body = b"[" + b"1," * (2 * BODY_CHUNK_BYTES) + b"1]"
    response = large_json_response(body)

    async def read() -> tuple[list, int]:
        ticks = 0

        async def other_request() -> None:
            nonlocal ticks
            while True:
                ticks += 1
                await asyncio.sleep(0)
        other = asyncio.ensure_future(other_request())
        await asyncio.sleep(0)
        pieces, seen = [], []
        async for piece in response.body_iterator:
            pieces.append(piece)
            seen.append(ticks)
        other.cancel()
        return pieces, seen

    pieces, seen = asyncio.run(read())
    assert b"".join(pieces) == body and all(isinstance(p, memoryview) for p in pieces)
    assert max(len(p) for p in pieces) == BODY_CHUNK_BYTES and len(pieces) == 5
    assert all(b > a for a, b in zip(seen, seen[1:]))  # the other task ran between every two pieces
