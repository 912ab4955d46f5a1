"""The service's job runner: its own worker processes, two lanes of waiting work, the stages the
workers report, the time-outs that stop a worker's work, and the one thread that writes the job
store.

Planning is CPU-bound, so it runs in worker processes (:mod:`.work` says why not threads), off the
event loop; the store's commits (fsync) run on a thread of their own, in order. A request waits
for its plan with :meth:`JobRunner.run`; an asynchronous job is queued with
:meth:`JobRunner.submit` and records its own end; :meth:`JobRunner.cancel` takes back a queued job
that no worker has taken; :meth:`JobRunner.shutdown` drains.

Why not a ``concurrent.futures.ProcessPoolExecutor``: a running future cannot be cancelled
(``Future.cancel`` returns False for a call being executed,
https://docs.python.org/3/library/concurrent.futures.html#concurrent.futures.Future.cancel), and
the pool cannot stop one of its processes; a plan past its time-out went on in the background
with its slot taken (pebble's issue noxdafox/pebble#25 says the same of ``Executor`` and
``multiprocessing.Pool``). The runner therefore keeps ``workers`` processes of its own (spawned,
never forked: the service runs threads), each driven by one *keeper* thread over its own duplex
pipe (``multiprocessing.Pipe``): the keeper takes the next task, sends it, and waits for the
answer, the process's death (its ``sentinel``) or the task's deadline
(``multiprocessing.connection.wait``). Past the deadline it terminates the process (SIGTERM, then
SIGKILL after :data:`KILL_GRACE_S`) and starts a new one at once, so the CPU is freed and the
slot comes back. A terminated process can leave a shared pipe or queue corrupt ("liable to
become corrupted", ``Process.terminate`` in
https://docs.python.org/3/library/multiprocessing.html#multiprocessing.Process.terminate), so
nothing is shared: the stages a worker reports come back over its own pipe, which is discarded
with the process.

Lanes: synchronous plans (``POST /v1/plan``, renders, comparisons) and asynchronous jobs wait
in two queues of the runner, and a free worker takes the oldest synchronous plan first; an
asynchronous job is handed to a worker only when one is free, no synchronous plan waits, and
fewer than ``job_workers`` jobs run (default ``workers - 1``, at least 1: with two workers or more,
one is always free of jobs, so that a synchronous plan never waits for a job to end; measured in
``experiments/bench_service.py --part lanes``). A steady stream of synchronous plans can hold
asynchronous jobs back: they wait, they are never lost. ``queue_limit`` requests may wait in each lane beyond the ones free workers take at once
(negative: no limit); one more is a 503 with ``Retry-After``, before anything is stored.

Time-outs: a synchronous plan's ``plan_timeout_s`` (default 60 s) counts from its arrival (its
wait in the lane included: the request is bounded); past it the answer is a 504 and the plan, if a
worker has it, is stopped with its worker. An asynchronous job's ``job_timeout_s`` (default
600 s) counts from the moment a worker takes it (waiting behind other jobs is not its own time);
past it the job is recorded failed, "job time-out: ...", its worker stopped and its partial files
removed. A worker that dies (killed, out of memory) fails only the task it ran (503 for a
synchronous plan, a failed job) and is replaced.

A job's end that the store cannot take (a full disk: SQLite's "database or disk is full") is
kept in memory, reported by ``GET /v1/jobs/{id}`` as failed with its reason (:meth:`JobRunner.unrecorded`),
and written on the store's next job record, once space is back; a job is never left "running"
because its end could not be written.
"""

from __future__ import annotations

import asyncio
import collections
import functools
import multiprocessing
import os
import logging
import shutil
import sqlite3
import threading
import time
from concurrent.futures import CancelledError, Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from multiprocessing.connection import wait as wait_ready
from pathlib import Path
from typing import Any

from fastapi import HTTPException

from . import work
from .store import JobStore

#: seconds a terminated (SIGTERM) worker gets to exit before it is killed (SIGKILL)
KILL_GRACE_S = 2.0
#: seconds a new worker gets to import the planner and report ready before it counts as failed
START_TIMEOUT_S = 120.0
#: seconds a worker asked to stop at shutdown (its pipe closed) gets before it is terminated
STOP_GRACE_S = 5.0

SYNC, ASYNC = "sync", "async"

log = logging.getLogger("sixr.service")


class TaskTimeout(Exception):
    """A task past its deadline; its worker was stopped (or it never reached one)."""


class WorkerDied(Exception):
    """The worker process that ran a task died before it answered (killed, out of memory)."""


@dataclass(eq=False)
class _Task:
    fn: object
    args: tuple
    kw: dict
    lane: str
    deadline: float | None = None     # time.monotonic() past which it is stopped (a synchronous plan)
    run_limit_s: float | None = None  # seconds it may run once a worker has it (an asynchronous job)
    jid: str | None = None            # the asynchronous job's id (its stages are reported)
    future: Future = field(default_factory=Future)


class _Worker:
    """One worker process and the keeper thread that feeds it tasks, one at a time."""

    def __init__(self, runner: JobRunner, index: int):
        self.runner, self.index = runner, index
        self.proc: Any = None   # a SpawnProcess while started
        self.conn: Any = None   # our end of its pipe (a multiprocessing Connection)
        self.kernels: str | None = None   # what the process computes with, as it said when ready (work.kernels_state)
        self.thread = threading.Thread(target=self._keep, name=f"sixr-keeper-{index}", daemon=True)

    # --- the process
    def _start(self) -> None:
        r = self.runner
        here, there = r._ctx.Pipe(duplex=True)
        proc = r._ctx.Process(target=work.worker_main, args=(there, os.getpid()), name=f"sixr-worker-{self.index}",
                              daemon=True)   # daemonic: multiprocessing terminates it if the service exits without a drain
        proc.start()
        there.close()   # the child holds its end; ours sees EOF when it dies
        self.proc, self.conn, self.kernels = proc, here, None

    def _ready(self) -> str | None:
        """Start the process unless it is alive; None once it reported ready, else why not."""
        if self.proc is not None and self.proc.is_alive():
            return None
        self._discard()
        self._start()
        assert self.proc is not None and self.conn is not None
        if not wait_ready([self.conn, self.proc.sentinel], timeout=START_TIMEOUT_S) or not self.conn.poll():
            self.proc.join(0.1)
            code = self.proc.exitcode
            self._stop_process(terminate=True)
            return f"a planner worker process failed to start (exit code {code})"
        try:
            msg = self.conn.recv()
        except (EOFError, OSError):
            msg = None
        if not (isinstance(msg, tuple) and len(msg) == 2 and msg[0] == "ready"):
            self._stop_process(terminate=True)
            return f"a planner worker process failed to start (it said {msg!r})"
        self.kernels = msg[1]
        return None

    def _discard(self) -> None:
        if self.conn is not None:
            self.conn.close()
        if self.proc is not None:
            self.proc.join(0)
        self.proc = self.conn = None

    def _stop_process(self, *, terminate: bool) -> None:
        """Stop the process: SIGTERM then SIGKILL (``terminate``), or close its pipe and let it
        exit (a drain), terminating it if it does not within :data:`STOP_GRACE_S`."""
        proc = self.proc
        if proc is None:
            return
        if not terminate and self.conn is not None:
            try:
                self.conn.send(None)
            except (OSError, ValueError):
                pass
            proc.join(STOP_GRACE_S)
        if proc.is_alive():
            proc.terminate()
            proc.join(KILL_GRACE_S)
        if proc.is_alive():
            proc.kill()
            proc.join(KILL_GRACE_S)
        self._discard()

    def _died(self) -> WorkerDied:
        """The process died while it ran a task: reaped (so its exit code is known) and discarded."""
        assert self.proc is not None
        self.proc.join(KILL_GRACE_S)
        code = self.proc.exitcode
        self._discard()
        return WorkerDied(f"a planner worker process died (exit code {code})")

    # --- the keeper thread
    def _keep(self) -> None:
        r = self.runner
        while True:
            with r._cond:
                while not r._closing and not r._takeable():
                    r._cond.wait()
                if r._closing:
                    break
            task = r._take()
            if task is None:
                continue           # another keeper took it
            try:
                # taken: no longer cancellable; a new process takes a second or two to import the
                # planner (inside a synchronous plan's time, outside a job's run time)
                why = self._ready()
                if why is not None:
                    task.future.set_exception(WorkerDied(why))
                    time.sleep(0.5)   # do not spin on a worker that cannot start
                else:
                    self._run(task)
            finally:
                r._done(task)
        self._stop_process(terminate=False)

    def _run(self, task: _Task) -> None:
        r, fut = self.runner, task.future
        start = time.monotonic()
        ends = [d for d in (task.deadline, None if task.run_limit_s is None else start + task.run_limit_s) if d is not None]
        deadline = min(ends) if ends else None
        if deadline is not None and deadline <= start:   # it waited out its time in the lane
            fut.set_exception(TaskTimeout(r._timeout_text(task, ran=False)))
            return
        assert self.proc is not None and self.conn is not None
        try:
            self.conn.send((task.fn, task.args, task.kw, task.jid))
        except (OSError, ValueError) as exc:
            self._stop_process(terminate=True)
            fut.set_exception(WorkerDied(f"a planner worker process died ({type(exc).__name__}: {exc})"))
            return
        while True:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            ready = wait_ready([self.conn, self.proc.sentinel], timeout=left)
            if not ready:                                   # past its deadline: stop its work
                self._stop_process(terminate=True)
                fut.set_exception(TaskTimeout(r._timeout_text(task, ran=True)))
                self._ready()                               # its replacement, warm before the next task
                return
            if self.conn not in ready and not self.conn.poll():
                fut.set_exception(self._died())
                return
            try:
                msg = self.conn.recv()
            except (EOFError, OSError):
                fut.set_exception(self._died())
                return
            kind = msg[0]
            if kind == "stage":
                r._stage(*msg[1:])
            elif kind == "ok":
                fut.set_result(msg[1])
                return
            else:                                           # "raise": a bug in the worker, as a 500
                fut.set_exception(msg[1])
                return


class JobRunner:
    """``workers`` planning processes (spawned), of which asynchronous jobs hold at most
    ``job_workers`` at once (default ``workers - 1``, at least 1), ``queue_limit`` requests waiting in each lane
    beyond the ones free workers take at once (negative: no limit), a synchronous plan's time-out
    ``plan_timeout_s`` (from its arrival) and an asynchronous job's ``job_timeout_s`` (from the
    moment a worker takes it); the module docstring says how each is enforced.

    A full lane is a 503 with ``Retry-After``, a plan past the time-out a 504 (its worker stopped
    and replaced), a job the planner rejects a 422 with its text, a worker that died a 503.
    """

    def __init__(self, store: JobStore, *, workers: int = 2, queue_limit: int = 32, plan_timeout_s: float = 60.0,
                 job_timeout_s: float = 600.0, job_workers: int | None = None):
        if workers < 1:
            raise ValueError(f"workers: expected at least 1, got {workers}")
        for name, v in (("plan_timeout_s", plan_timeout_s), ("job_timeout_s", job_timeout_s)):
            if not v > 0:
                raise ValueError(f"{name}: expected a positive number of seconds, got {v!r}")
        self.store = store
        self.workers, self.queue_limit = workers, queue_limit
        self.plan_timeout_s, self.job_timeout_s = plan_timeout_s, job_timeout_s
        self.job_workers = max(1, workers - 1) if job_workers is None else job_workers
        if not 1 <= self.job_workers <= workers:
            raise ValueError(f"job_workers: expected 1 to workers ({workers}), got {job_workers}")
        self._ctx = multiprocessing.get_context("spawn")    # never fork a process that runs threads
        self._cond = threading.Condition()                  # guards the lanes and the counts below
        self._lanes: dict[str, collections.deque[_Task]] = {SYNC: collections.deque(), ASYNC: collections.deque()}
        self._reserved = {SYNC: 0, ASYNC: 0}                # admitted, not yet in their lane (the row is being created)
        self._busy = 0                                      # keepers holding a task
        self._busy_jobs = 0                                 # ... of them holding an asynchronous job
        self._closing = False
        self._progress: dict[str, dict] = {}                # job id -> {"stage", "fraction"} while it waits or runs
        self._progress_lock = threading.Lock()
        self._db = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sixr-store")   # commits (fsync) off the loop
        self._queued: dict[str, _Task] = {}                 # async job id -> its task, until it ends
        self._deleting: set[str] = set()                    # queued jobs whose DELETE cancelled them
        self._unrecorded: dict[str, str] = {}               # job id -> the failure the store could not take yet
        self._render_locks: dict[str, asyncio.Lock] = {}    # job id -> its lock while its files render
        self._keepers = [_Worker(self, k) for k in range(workers)]
        for k in self._keepers:
            k.thread.start()   # each starts its process when the first task arrives

    # --- lanes
    def _admit(self, lane: str) -> None:
        """Count a request into ``lane`` or answer 503: it may wait when fewer than
        ``queue_limit`` wait there, or when a worker is free for it."""
        with self._cond:
            if self._closing:
                raise HTTPException(503, "the service is stopping", headers={"Retry-After": "1"})
            if self.queue_limit >= 0:
                waiting = {ln: len(self._lanes[ln]) + self._reserved[ln] for ln in (SYNC, ASYNC)}
                free = max(0, self.workers - self._busy - waiting[SYNC] - waiting[ASYNC])
                if lane == ASYNC:
                    free = max(0, min(free, self.job_workers - self._busy_jobs - waiting[ASYNC]))
                if waiting[lane] >= self.queue_limit + free:
                    raise HTTPException(503, f"the planner is busy: work queue full ({self.queue_limit} waiting "
                                             f"{'plans' if lane == SYNC else 'jobs'}, queue_limit)",
                                        headers={"Retry-After": "1"})
            self._reserved[lane] += 1

    def _enqueue(self, task: _Task) -> None:
        with self._cond:
            self._reserved[task.lane] -= 1
            if not self._closing:
                self._lanes[task.lane].append(task)
                self._cond.notify()
                return
        task.future.cancel()   # the service began to stop meanwhile: it never runs

    def _unreserve(self, lane: str) -> None:
        with self._cond:
            self._reserved[lane] -= 1

    def _takeable(self) -> bool:
        """A task waits that a free worker may take (under ``_cond``)."""
        return bool(self._lanes[SYNC]) or (bool(self._lanes[ASYNC]) and self._busy_jobs < self.job_workers)

    def _take(self) -> _Task | None:
        """The next task for a free worker, synchronous plans first, a job only while fewer than
        ``job_workers`` run (None: nothing it may take)."""
        with self._cond:
            for lane in (SYNC, ASYNC):
                while self._lanes[lane] and (lane == SYNC or self._busy_jobs < self.job_workers):
                    task = self._lanes[lane].popleft()
                    if task.future.set_running_or_notify_cancel():
                        self._busy += 1
                        self._busy_jobs += lane == ASYNC
                        return task
        return None

    def _done(self, task: _Task) -> None:
        with self._cond:
            self._busy -= 1
            self._busy_jobs -= task.lane == ASYNC
            self._cond.notify_all()   # a job may have waited for this worker

    def _timeout_text(self, task: _Task, *, ran: bool) -> str:
        if task.lane == ASYNC:
            return f"job time-out: it ran longer than {self.job_timeout_s:g} s (job_timeout_s); its worker was stopped"
        how = "its worker was stopped" if ran else "no worker was free for it"
        return f"plan time-out: longer than {self.plan_timeout_s:g} s (plan_timeout_s); {how}"

    def _stage(self, jid: str, stage: str, fraction: float) -> None:
        """A stage reported by a worker (on its keeper's thread); the first marks the job running."""
        with self._progress_lock:   # the job may finish (and leave ``_progress``) meanwhile
            cur = self._progress.get(jid)
            if cur is None:
                return
            self._progress[jid] = {"stage": stage, "fraction": fraction}
        if cur["stage"] == "queued":
            try:
                self._db.submit(self.store.start, jid)
            except RuntimeError:   # shutting down
                pass

    async def db(self, fn, *args, **kw):
        """``fn(*args, **kw)`` (a store call) on the store's thread, awaited."""
        return await asyncio.get_running_loop().run_in_executor(self._db, functools.partial(fn, *args, **kw))

    # --- the faces
    async def run(self, fn, *args, **kw) -> dict:
        """Run ``fn`` in a worker process, ahead of the asynchronous jobs, and return its answer;
        503 when the lane is full (or a worker died), 504 past ``plan_timeout_s`` (the plan
        stopped), 422 with the text of a job the planner rejects (``{"error": ...}``)."""
        self._admit(SYNC)
        task = _Task(fn, args, kw, SYNC, deadline=time.monotonic() + self.plan_timeout_s)
        self._enqueue(task)
        fut = task.future
        try:
            try:
                res = await asyncio.wait_for(asyncio.shield(asyncio.wrap_future(fut)), timeout=self.plan_timeout_s)
            except asyncio.TimeoutError:
                if not fut.cancel():   # a worker has it: its keeper stops it at this same deadline
                    res = await asyncio.wrap_future(fut)
                else:
                    raise TaskTimeout(self._timeout_text(task, ran=False)) from None
        except TaskTimeout as exc:
            raise HTTPException(504, str(exc)) from None
        except WorkerDied as exc:
            raise HTTPException(503, f"{exc}; it was restarted, try again", headers={"Retry-After": "1"}) from None
        except (asyncio.CancelledError, CancelledError):
            fut.cancel()               # the request went away (or the service stops): a queued plan never runs
            if self._closing:
                raise HTTPException(503, "the service is stopping", headers={"Retry-After": "1"}) from None
            raise
        if "error" in res:
            raise HTTPException(422, res["error"])
        return res

    async def submit(self, body: dict) -> str:
        """Queue the plan request ``body`` as an asynchronous job and return its id: the job is
        stored ``queued``, then recorded done (its files written) or failed with the reason. A
        full lane answers 503 and stores nothing."""
        store = self.store
        self._admit(ASYNC)   # before the row: a refused job leaves no trace
        try:
            jid = await self.db(store.create, body)
        except BaseException:
            self._unreserve(ASYNC)
            raise
        root = store.artifact_root(jid)
        task = _Task(work.plan_job, (body, str(root)), {}, ASYNC, run_limit_s=self.job_timeout_s, jid=jid)
        with self._progress_lock:
            self._progress[jid] = {"stage": "queued", "fraction": 0.0}

        def finished(fut):   # on a keeper's thread (or the canceller's); the store's writes go to the store's thread
            def record():
                self._record_unrecorded()
                try:
                    if fut.cancelled():
                        if jid in self._deleting:   # DELETE /v1/jobs/{id} of a queued job
                            store.delete(jid)
                        else:
                            store.fail(jid, "interrupted: the service stopped before the job ran")
                        return
                    exc = fut.exception()
                    if exc is not None:
                        shutil.rmtree(root, ignore_errors=True)   # a stopped worker's partial files
                        store.fail(jid, str(exc) if isinstance(exc, (TaskTimeout, WorkerDied))
                                   else f"{type(exc).__name__}: {exc}")
                        return
                    res = fut.result()
                    if "error" in res:
                        store.fail(jid, res["error"])
                    else:
                        store.finish(jid, res["summary"], root)
                except Exception as exc:   # the job's failure is its result, recorded with its reason
                    self._record_failure(jid, f"{type(exc).__name__}: {exc}")
                finally:
                    self._queued.pop(jid, None)
                    self._deleting.discard(jid)
                    with self._progress_lock:
                        self._progress.pop(jid, None)
            try:
                self._db.submit(record)
            except RuntimeError:   # the store's thread is gone (after a drain): record here
                record()
        self._queued[jid] = task
        task.future.add_done_callback(finished)
        self._enqueue(task)
        return jid

    def _record_failure(self, jid: str, reason: str) -> None:
        """``store.fail(jid, reason)``, on the store's thread; kept for a later attempt when the
        store cannot take it (a full disk), so the job does not stay "running"."""
        try:
            self.store.fail(jid, reason)
        except (OSError, sqlite3.Error) as exc:
            self._unrecorded[jid] = reason
            log.warning("job %s ended (%s) but the store could not record it: %s; retried on the next record",
                        jid, reason, exc)
        else:
            self._unrecorded.pop(jid, None)

    def _record_unrecorded(self) -> None:
        for jid, reason in list(self._unrecorded.items()):
            self._record_failure(jid, reason)

    def unrecorded(self, jid: str) -> str | None:
        """The failure of job ``jid`` that ended but is not yet in the store (a full disk), or None."""
        return self._unrecorded.get(jid)

    def progress(self, jid: str, status: str) -> dict:
        """The stage of a queued or running job and the fraction of its work done (``status``,
        0 when no worker has reported yet)."""
        return self._progress.get(jid, {"stage": status, "fraction": 0.0})

    def cancel(self, jid: str) -> bool:
        """Cancel a queued job that no worker has taken yet: it never runs and its row is gone
        when this returns True; False when it is not queued here or a worker has it."""
        task = self._queued.get(jid)
        if task is None:
            return False
        self._deleting.add(jid)
        with self._cond:
            cancelled = task.future.cancel()   # not yet handed to a worker: it never runs
            if cancelled:
                try:
                    self._lanes[ASYNC].remove(task)
                except ValueError:
                    pass
        if cancelled:
            self._db.submit(lambda: None).result()   # its record (the row's removal) has run
            return True
        self._deleting.discard(jid)
        return False

    async def render(self, jid: str, out_dir: Path, files: list[str]) -> None:
        """Plan job ``jid`` again from its stored request, writing its files into ``out_dir``,
        unless every one of ``files`` is there (a synchronous plan's CSV, MCAP and plot, rendered
        on first request: the plan is deterministic); once per job: a request that waited for
        another's render finds the files and plans nothing."""
        lock = self._render_locks.setdefault(jid, asyncio.Lock())
        async with lock:
            if not all((out_dir / f).exists() for f in files):
                await self.run(work.plan_job, await self.db(self.store.request, jid), str(out_dir))
        self._render_locks.pop(jid, None)

    def kernels(self) -> list[str | None]:
        """What each worker computes with (``"compiled"``, or ``"numpy (why)"``), as it said when it
        last became ready; None for one that has not yet."""
        return [k.kernels if k.proc is not None else None for k in self._keepers]

    def worker_pids(self) -> list[int]:
        """The process ids of the workers now started (for tests and the benchmark)."""
        return [k.proc.pid for k in self._keepers if k.proc is not None and k.proc.pid is not None]

    def shutdown(self) -> None:
        """Drain: running tasks finish (each bounded by its time-out) and are recorded; every
        task still waiting is cancelled (a queued job recorded failed, "interrupted: ... before
        the job ran"); then the workers exit, and the store's thread stops."""
        with self._cond:
            self._closing = True
            waiting = [t for lane in (SYNC, ASYNC) for t in self._lanes[lane]]
            for lane in (SYNC, ASYNC):
                self._lanes[lane].clear()
            self._cond.notify_all()
        for t in waiting:
            t.future.cancel()
        for k in self._keepers:
            k.thread.join()
        self._db.shutdown(wait=True)
