"""The planner as an HTTP service (FastAPI), a thin shell over the pipeline.

``create_app(data_dir)`` builds the app; ``sixr serve`` runs it with uvicorn, on 127.0.0.1 by
default. Endpoints live under ``/v1`` (the OpenAPI document is served at ``/openapi.json`` and
committed as ``planner/service/openapi.json``; a test keeps the two in sync).

A synchronous ``POST /v1/plan`` answers with the summary and the NC program as soon as they
are planned; the CSV, MCAP and plot are rendered on their first GET (planned again from the
stored request: the plan is deterministic). Asynchronous jobs write every artifact.

Errors carry the same text as the CLI: invalid input (a :class:`~planner.errors.PlanningError`
or ``ValueError``) is 422, an unknown robot or job 404, a body above ``max_body_bytes`` 413, a
job above ``max_waypoints`` 413, a full work queue 503 with ``Retry-After``, a plan that takes
longer than ``plan_timeout_s`` 504. Planning runs off the event loop in a bounded thread pool.
"""

from __future__ import annotations

import asyncio
import shutil
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from ..errors import PlanningError

API = "/v1"
ARTIFACTS = {"program": None, "mcap": "trajectory.mcap", "csv": "trajectory.csv", "plot": "joints.png",
             "plan": "plan.json"}
MEDIA = {"mcap": "application/octet-stream", "csv": "text/csv", "plot": "image/png", "plan": "application/json",
         "program": "text/plain"}


class _Req(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FkRequest(_Req):
    robot: str
    tool_mm: float | None = None
    joints_deg: list[float] = Field(min_length=6, max_length=6)


class IkRequest(_Req):
    robot: str
    tool_mm: float | None = None
    xyz_mm: list[float] = Field(min_length=3, max_length=3)
    noa: list[float] | None = Field(None, min_length=9, max_length=9, description="nx ny nz ox oy oz ax ay az")
    rpy_deg: list[float] | None = Field(None, min_length=3, max_length=3)
    quat_wxyz: list[float] | None = Field(None, min_length=4, max_length=4)
    q_ref_deg: list[float] | None = Field(None, min_length=6, max_length=6)
    # --- ui (issue 7): the page's configuration table
    all_branches: bool = Field(False, description="also every branch outside the limits, and one row per branch (Tables 6, 7)")
    work_frame: dict | None = Field(None, description="pose of the work frame in the base frame ({xyz_mm, rpy_deg | quat_wxyz},"
                                    " as in a job); xyz_mm and the orientation are then in the work frame")
    # --- end ui


class PlanRequest(_Req):
    job: dict = Field(description="a job, as in a job file (planner/job.py)")
    dialect: str = "syntec"
    profile: str | None = None
    mode: Literal["ptp", "smooth"] = "ptp"


class CompareRequest(_Req):
    job: dict
    profiles: list[str] = Field(default_factory=lambda: ["paper", "uniform", "wrist-averse", "singularity-averse", "time"],
                                min_length=1)


def create_app(data_dir, *, workers: int = 2, queue_limit: int = 32, max_body_bytes: int = 8 << 20,
               max_waypoints: int = 10_000, plan_timeout_s: float = 60.0):
    from fastapi import FastAPI, HTTPException, Request
    from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse

    import robots as robot_lib

    from ..job import parse_job
    from ..views import fk_view, ik_view, robot_view, target_matrix, work_frame_matrix
    from .store import JobStore

    store = JobStore(Path(data_dir))
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="sixr-plan")
    slots = threading.BoundedSemaphore(queue_limit + workers) if queue_limit >= 0 else None
    app = FastAPI(title="sixr-planner", version="0.1.0",
                  description="Task planning for 6R arms: every IK solution, DP selection, verified time laws, NC programs.")
    app.state.store, app.state.pool = store, pool

    @app.middleware("http")
    async def limit_body(request: Request, call_next):
        n = request.headers.get("content-length")
        if n is not None and n.isdigit() and int(n) > max_body_bytes:
            return JSONResponse({"detail": f"request body: {n} bytes exceed the limit of {max_body_bytes}"}, status_code=413)
        return await call_next(request)

    @app.exception_handler(PlanningError)
    async def planning_error(request, exc):
        return JSONResponse({"detail": str(exc)}, status_code=422)

    @app.exception_handler(ValueError)
    async def value_error(request, exc):
        return JSONResponse({"detail": str(exc)}, status_code=422)

    def _robot(name, tool_mm=None):
        if name not in robot_lib.names():   # library names only: never a path on the server
            raise HTTPException(404, f"robot {name!r} is not in the library (known: {', '.join(robot_lib.names())})")
        try:
            return robot_lib.load(name, tool_length_mm=tool_mm)
        except robot_lib.RobotFileError as exc:
            raise HTTPException(404 if "not in the library" in str(exc) else 422, str(exc)) from None

    def _job(d: dict):
        wps = d.get("waypoints")
        if isinstance(wps, list) and len(wps) > max_waypoints:
            raise HTTPException(413, f"waypoints: {len(wps)} waypoints exceed the service limit of {max_waypoints}")
        if isinstance(d.get("robot"), str) and ("/" in d["robot"] or d["robot"].endswith(".toml")):
            raise HTTPException(422, "robot: the service takes library robot names only (see GET /v1/robots)")
        return parse_job(d)

    async def _run(fn, *args):
        """Run ``fn`` in the worker pool; 503 when the queue is full, 504 past the time-out."""
        if slots is not None and not slots.acquire(blocking=False):
            raise HTTPException(503, "the planner is busy: work queue full", headers={"Retry-After": "1"})
        loop = asyncio.get_running_loop()
        fut = loop.run_in_executor(pool, fn, *args)
        fut.add_done_callback(lambda _f: slots.release() if slots is not None else None)
        try:
            return await asyncio.wait_for(asyncio.shield(fut), timeout=plan_timeout_s)
        except asyncio.TimeoutError:
            raise HTTPException(504, f"plan time-out: longer than {plan_timeout_s:g} s") from None

    @app.get(f"{API}/health")
    def health():
        return {"status": "ok", "version": app.version}

    @app.get(f"{API}/robots")
    def list_robots():
        return [{"name": n, "title": robot_lib.load(n).title} for n in robot_lib.names()]

    @app.get(f"{API}/robots/{{name}}")
    def get_robot(name: str):
        return robot_view(_robot(name))

    @app.post(f"{API}/fk")
    def fk(req: FkRequest):
        return fk_view(_robot(req.robot, req.tool_mm), req.joints_deg)

    @app.post(f"{API}/ik")
    def ik(req: IkRequest):
        robot = _robot(req.robot, req.tool_mm)
        T = target_matrix(req.xyz_mm, noa=req.noa, rpy_deg=req.rpy_deg, quat_wxyz=req.quat_wxyz)
        if req.work_frame is not None:   # ui (issue 7): waypoints are in the job's work frame
            T = work_frame_matrix(req.work_frame) @ T
        return ik_view(robot, T, req.q_ref_deg, all_branches=req.all_branches)

    def _plan_into(jid: str, req: PlanRequest, full: bool = True) -> dict:
        """Plan and write the artifacts; ``full=False`` writes the program and plan.json only (the
        synchronous answer), the others are rendered on their first GET (:func:`_ensure`)."""
        import numpy as np

        from ..pipeline import plan, write_outputs
        job = _job(req.job)
        p = plan(job, profile=req.profile, mode=req.mode, dialect=req.dialect)
        out = store.artifact_root(jid)
        write_outputs(p, out, png=full, mcap=full, csv=full)
        sel, traj = p.selection.selection, p.trajectory
        summary = {"job": job.name, "robot": p.selection.robot.name, "profile": p.selection.profile.name,
                   "mode": traj.mode, "cycle_time_s": traj.duration, "waypoints": len(job.waypoints),
                   "joints_deg": [[float(x) for x in row] for row in np.degrees(sel.q)],
                   "labels": [lab.short for lab in sel.labels], "warnings": sel.warnings + traj.notes,
                   "program_file": p.program_file, "dialect": p.dialect}
        return {"summary": summary, "program": p.program_text, "dir": out}

    def _links(jid: str) -> dict:
        return {k: f"{API}/jobs/{jid}/artifacts/{k}" for k in ARTIFACTS}

    @app.post(f"{API}/plan")
    async def plan_sync(req: PlanRequest):
        _job(req.job)   # validate before queueing: 4xx with the CLI's text
        jid = store.create(req.model_dump())
        store.start(jid)
        try:
            res = await _run(_plan_into, jid, req, False)
        except HTTPException as exc:
            store.fail(jid, str(exc.detail))
            raise
        except (PlanningError, ValueError) as exc:
            store.fail(jid, str(exc))
            raise
        store.finish(jid, res["summary"], res["dir"])
        return {"id": jid, "summary": res["summary"], "program": res["program"], "artifacts": _links(jid)}

    @app.post(f"{API}/jobs", status_code=202)
    async def submit(req: PlanRequest):
        _job(req.job)
        jid = store.create(req.model_dump())
        if slots is not None and not slots.acquire(blocking=False):
            store.fail(jid, "the planner is busy: work queue full")
            raise HTTPException(503, "the planner is busy: work queue full", headers={"Retry-After": "1"})

        def work():
            try:
                store.start(jid)
                res = _plan_into(jid, req)
                store.finish(jid, res["summary"], res["dir"])
            except Exception as exc:   # the job's failure is its result, recorded with its reason
                store.fail(jid, str(exc))
            finally:
                if slots is not None:
                    slots.release()
        pool.submit(work)
        return {"id": jid, "status": "queued", "links": {"self": f"{API}/jobs/{jid}"}}

    @app.get(f"{API}/jobs/{{jid}}")
    def job_status(jid: str):
        d = store.get(jid)
        if d is None:
            raise HTTPException(404, f"job {jid!r} not found")
        d.pop("artifact_dir", None)
        if d["status"] == "done":
            d["artifacts"] = _links(jid)
        return d

    render_locks: dict[str, threading.Lock] = {}
    render_guard = threading.Lock()

    def _ensure(jid: str) -> None:
        """Render a synchronous plan's remaining artifacts (CSV, MCAP, plot) on first request: the
        plan is deterministic, so it is planned again from the stored request, once per job."""
        with render_guard:
            lock = render_locks.setdefault(jid, threading.Lock())
        with lock:
            d = store.get(jid)
            if all((Path(d["artifact_dir"]) / f).exists() for f in ARTIFACTS.values() if f):
                return
            _plan_into(jid, PlanRequest(**store.request(jid)), True)

    @app.get(f"{API}/jobs/{{jid}}/artifacts/{{name}}")
    def artifact(jid: str, name: str):
        d = store.get(jid)
        if d is None:
            raise HTTPException(404, f"job {jid!r} not found")
        if name not in ARTIFACTS:
            raise HTTPException(404, f"artifact {name!r}: expected one of {', '.join(ARTIFACTS)}")
        if d["status"] != "done":
            raise HTTPException(409, f"job {jid!r} is {d['status']}: no artifacts")
        fname = ARTIFACTS[name] or d["summary"]["program_file"]
        path = Path(d["artifact_dir"]) / fname
        if not path.exists():
            _ensure(jid)
        if name == "program":
            return PlainTextResponse(path.read_text())
        return FileResponse(path, media_type=MEDIA[name], filename=fname)

    @app.delete(f"{API}/jobs/{{jid}}")
    def delete_job(jid: str):
        d = store.get(jid)
        if d is None:
            raise HTTPException(404, f"job {jid!r} not found")
        if d["status"] in ("queued", "running"):
            raise HTTPException(409, f"job {jid!r} is {d['status']}: wait for it to finish")
        store.delete(jid)
        shutil.rmtree(store.artifact_root(jid), ignore_errors=True)
        return {"id": jid, "deleted": True}

    @app.post(f"{API}/compare-weights")
    async def compare(req: CompareRequest):
        from ..pipeline import run_selection
        from ..report import compare_rows
        job = _job(req.job)
        reports = await _run(lambda: [run_selection(job, n) for n in req.profiles])
        return {"job": job.name, "rows": compare_rows(reports)}

    # --- ui (issue 7): the browser page at / and its read-only endpoints (planner/service/web.py)
    from .web import mount_web
    mount_web(app, _robot, API)
    # --- end ui
    return app
