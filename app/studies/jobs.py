"""One runner for the service's background jobs (design-space studies, calibrations).

A job's id is the hash of its request (the same request runs and is stored once). `JobRunner` owns what
every job shares: the thread, a place of its gate held until the job ends, the progress log, cancel,
forgetting a job when it ends (app/studies/runs.py), the stream's deadline, logging an unexpected failure, and
reading a job interrupted by a restart as "interrupted". A job kind (app/studies/designspace_jobs.py,
app/studies/calibration_jobs.py) says what to compute, how to store the result and how its answers look.

Every read takes one snapshot (`state`): the running job and the ended record change together under one
lock, and a finished result is stored before its job leaves `runs`, so a job is always found in one of
`runs`, the store or `ended`, never in none of them while it ends or restarts.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Protocol

from ..api.errors import ApiError
from ..api.limits import Slot
from .runs import INTERRUPTED_REASON, EndedRun, EndedRuns, ProgressLog
from ..api.store import ScenarioStore

log = logging.getLogger("flipflow.jobs")

STREAM_POLL_S = 0.25
STREAM_MAX_S = 3600.0  # a progress stream ends after this long (the client may open another)
RUNNING, DONE, CANCELLED, FAILED, INTERRUPTED = "running", "done", "cancelled", "failed", "interrupted"


class JobGate(Protocol):
    def slot(self) -> Slot:
        """A held place, or an ApiError (503) when none is free."""


@dataclass
class Job:
    """A running job: its stored request (`spec`), counts, progress lines and cancel flag; `detail` is the
    kind's own running state (a study's samples and finished chunks)."""

    id: str
    spec: dict[str, Any]
    total: int = 0
    done: int = 0
    progress: ProgressLog = field(default_factory=ProgressLog)
    cancel: threading.Event = field(default_factory=threading.Event)
    detail: Any = None


@dataclass(frozen=True)
class RunState:
    """One consistent reading of a job: its status and counts, and the running job or the ended record."""

    id: str
    status: str  # running | done | cancelled | failed | interrupted
    error: str | None = None
    done: int = 0
    total: int = 0
    job: Job | None = None
    ended: EndedRun | None = None

    def lines_since(self, n: int) -> tuple[list[dict[str, Any]], int]:
        """The progress lines from number `n` on and the number of the next one."""
        if self.job is not None:
            return self.job.progress.since(n)
        if self.ended is not None:
            return self.ended.since(n), self.ended.lines
        return [], n


Work = Callable[[Job], None]  # computes and stores the job's result; raises one of `cancelled` when cancelled


class JobRunner:
    """Runs jobs of one kind in threads; only running ones are held (`runs`), an ended one is in the
    store (done; `stored_total` finds it) or in `ended` (id, status, reason, counts, last lines)."""

    def __init__(self, store: ScenarioStore, gate: JobGate, noun: str, stored_total: Callable[[str], int | None],
                 cancelled: tuple[type[BaseException], ...]):
        self.store, self.gate, self.noun = store, gate, noun
        self.stored_total, self.cancelled = stored_total, cancelled
        self.runs: dict[str, Job] = {}
        self.ended = EndedRuns()
        self._lock = threading.Lock()  # `runs` and `ended` change together under it
        self._starting = threading.Lock()

    def start(self, rid: str, spec: dict[str, Any], total: int, work: Work) -> bool:
        """Start `work` unless the job runs or is stored (then nothing happens: False). A place of the gate
        is taken first (503 when none is free) and held by the job's thread until it ends."""
        with self._starting:
            if rid in self.runs or self.stored_total(rid) is not None:
                return False
            slot = self.gate.slot()
            job = Job(rid, spec, total)
            with self._lock:
                self.runs[rid] = job
                self.ended.forget(rid)
            marked = False
            try:
                self.store.run_started(rid)
                marked = True
                threading.Thread(target=self._execute, args=(job, work, slot), name=f"flipflow-{rid}",
                                 daemon=True).start()
            except BaseException:  # not started: nothing of it stays (nor reads "interrupted" after a restart)
                with self._lock:
                    self.runs.pop(rid, None)
                slot.release()
                if marked:
                    self.store.run_ended(rid)
                raise
            return True

    def _execute(self, job: Job, work: Work, slot: Slot) -> None:
        status, error = DONE, None
        try:
            work(job)
        except self.cancelled:
            status = CANCELLED
        except Exception as exc:  # reported to the client, never a silent result
            log.exception("%s %s failed", self.noun, job.id)
            status, error = FAILED, str(exc) or type(exc).__name__
        finally:
            try:
                self._end(job, status, error)
            finally:
                slot.release()

    def _end(self, job: Job, status: str, error: str | None) -> None:
        """Forget the job (its result is stored when done); keep its record unless it is done and wrote no
        progress lines (a late stream reads a done job from the store)."""
        record = EndedRun(job.id, status, error, job.done, job.total, job.progress.tail(), len(job.progress))
        with self._starting:  # the same id started again meanwhile would lose its 'running' mark to this one
            self.store.run_ended(job.id)
            with self._lock:
                if status != DONE or record.lines:
                    self.ended.add(record)
                self.runs.pop(job.id, None)

    def state(self, rid: str) -> RunState:
        """The job's status now (404 for an id never started here nor interrupted by a restart)."""
        with self._lock:
            job, ended = self.runs.get(rid), self.ended.get(rid)
        if job is not None:
            return RunState(rid, RUNNING, None, job.done, job.total, job=job)
        total = self.stored_total(rid)
        if total is not None:
            return RunState(rid, DONE, None, total, total, ended=ended)
        if ended is not None:
            return RunState(rid, ended.status, ended.error, ended.done, ended.total, ended=ended)
        if self.store.interrupted(rid):
            return RunState(rid, INTERRUPTED, INTERRUPTED_REASON)
        raise ApiError(404, f"no {self.noun} with id {rid!r}")

    def follow(self, rid: str, lines: Callable[[RunState], Iterator[dict[str, Any]]],
               max_s: float = STREAM_MAX_S) -> Iterator[dict[str, Any]]:
        """The kind's `lines` of each reading, every STREAM_POLL_S, until the job is no longer running
        (or `max_s` has passed)."""
        deadline = time.monotonic() + max_s
        while True:
            st = self.state(rid)
            yield from lines(st)
            if st.status != RUNNING or time.monotonic() > deadline:
                return
            time.sleep(STREAM_POLL_S)

    def cancel(self, rid: str) -> RunState:
        """Ask the running job to stop; its state (404 for unknown ids; an ended job stays as it ended)."""
        st = self.state(rid)
        if st.job is not None:
            st.job.cancel.set()
        return st
