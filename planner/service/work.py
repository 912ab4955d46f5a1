"""What the service's worker processes run: plain functions of plain data (picklable both ways).

Planning is CPU-bound Python and numpy on small arrays, so threads in one process share one
GIL (~30 plans/s on two cores, measured); the service therefore plans in a pool of worker
processes (:mod:`.runner` starts and stops them; :func:`worker_main` is their life). Each function takes the request as a dict, plans (writing the job's files when it is
given a folder) and returns a dict; an error caused by the job comes back as ``{"error": text}`` (our exception
types carry structured fields that do not survive pickling, the text does), any other
exception propagates as a bug.
"""

from __future__ import annotations

import os
import signal
import threading
import time

#: stage -> fraction of the work done when the stage starts (reported by GET /v1/jobs/{id})
STAGES = {"select": 0.05, "timing": 0.35, "program": 0.7, "outputs": 0.75}

_conn = None   # this worker's end of its pipe to the service (set by worker_main)
_jid: str | None = None   # the asynchronous job this worker runs, whose stages it reports


def init_worker(parent_pid: int | None = None) -> None:
    """Import what planning needs (paid once, before the worker reports ready, not by the first
    request), and exit when the service process is gone (a SIGKILLed service must not leave
    orphan workers behind: a thread checks the parent every 0.5 s)."""
    import gc

    from ..pipeline import warm_up
    from ..registry import DEFAULT_MODE
    warm_up((DEFAULT_MODE,))   # the default time law; smooth's and fixed's modules load on first use
    from kinematics import accel
    accel.enable(required=False)   # the compiled kernels, when numba is installed and SIXR_ACCEL is not 0
    # what the imports built lives as long as the worker: out of every later collection
    # (https://docs.python.org/3/library/gc.html#gc.freeze). A full collection otherwise walks
    # all of it: 31-45 ms of a 1,000-waypoint plan's 0.35-0.43 s, 100-170 ms at 10,000 (measured)
    gc.freeze()
    if parent_pid is not None:
        def watch():
            while os.getppid() == parent_pid:
                time.sleep(0.5)
            os._exit(1)
        threading.Thread(target=watch, name="sixr-parent-watch", daemon=True).start()


def kernels_state() -> str:
    """What this worker computes with: ``"compiled"`` (the kernels of :mod:`kinematics.accel`
    loaded), or ``"numpy"`` and why (``GET /v1/health`` reports it per worker)."""
    from kinematics import accel
    if accel.active():
        return "compiled"
    why = accel.why_off() or ("SIXR_ACCEL=0" if accel.setting() is False else "off")
    return f"numpy ({why})"


def worker_main(conn, parent_pid: int | None = None) -> None:
    """A worker process's life (the target of :class:`~planner.service.runner.JobRunner`'s
    processes): warm up, say ``("ready", kernels)`` (:func:`kernels_state`), then answer one task at a time from ``conn``, a
    ``(fn, args, kw, jid)`` tuple, with ``("ok", result)`` or ``("raise", exception)``, the job's
    stages as ``("stage", jid, stage, fraction)`` on the way; ``None`` or a closed pipe ends it.
    The service stops a task past its time-out by terminating this process (it shares nothing
    with the others, so nothing shared is left corrupt)."""
    global _conn, _jid
    _conn = conn
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C on a terminal reaches the whole group: the service drains, not us
    init_worker(parent_pid)
    conn.send(("ready", kernels_state()))
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        fn, args, kw, _jid = msg
        try:
            out = ("ok", fn(*args, **kw))
        except Exception as exc:   # a bug: it goes back to the service, which answers 500
            out = ("raise", exc)
        finally:
            _jid = None
        try:
            conn.send(out)
        except Exception as exc:   # an answer that does not pickle
            conn.send(("raise", RuntimeError(f"the worker's answer could not be sent: {type(exc).__name__}: {exc}")))


def _report(stage: str) -> None:
    if _jid is not None and _conn is not None:
        _conn.send(("stage", _jid, stage, STAGES[stage]))


def plan_job(req: dict, out_dir: str | None) -> dict:
    """Plan ``req`` (a :class:`~planner.service.models.PlanRequest` as a dict). With ``out_dir`` every
    output is written there and flushed to disk; without, nothing is written and the answer also
    carries ``plan_json`` (the synchronous plan, which the store keeps). Returns the summary and
    the program text, or ``{"error": ...}`` for a job the planner rejects. An asynchronous job's
    stages go back to the service as it reaches them (GET /v1/jobs/{id} reports them)."""

    from ..errors import UserError
    from ..outputs.export import plan_json
    from ..job import parse_job
    from ..model import plan_summary
    from ..outputs.files import write_outputs
    from ..pipeline import plan
    from ..registry import DEFAULT_DIALECT, DEFAULT_MODE, DEFAULT_PROGRAM_TIMING
    t0 = time.perf_counter()
    try:
        job = parse_job(req["job"])
        p = plan(job, profile=req.get("profile"), mode=req.get("mode", DEFAULT_MODE),
                 dialect=req.get("dialect", DEFAULT_DIALECT), program_timing=req.get("timing", DEFAULT_PROGRAM_TIMING),
                 on_stage=_report)
        _report("outputs")
        if out_dir is not None:
            write_outputs(p, out_dir, durable=True)
    except UserError as exc:
        return {"error": str(exc)}
    summary = plan_summary(p).service_dict()
    texts = list(p.program_files.values())
    out = {"summary": summary, "program": texts[0], "program_data": texts[1] if len(texts) > 1 else None}
    if out_dir is None:
        out["plan_json"] = plan_json(p)
    out["worker_s"] = time.perf_counter() - t0
    return out


def compare_job(job_dict: dict, profiles: list[str] | None) -> dict:
    """The weight-profile comparison table of one job (``profiles`` None: every built-in profile,
    then the job's own), or ``{"error": ...}``."""
    from ..errors import UserError
    from ..job import parse_job
    from ..outputs.report import compare_job_rows
    try:
        job = parse_job(job_dict)
        return {"job": job.name, "rows": compare_job_rows(job, profiles)}
    except UserError as exc:
        return {"error": str(exc)}
