"""Health, the robot library, forward and inverse kinematics.

The views are plain JSON data (dicts with str keys, lists, str, int, float, bool, None: tested),
so the routes answer them as a ``JSONResponse`` themselves: FastAPI would first walk the answer
with ``jsonable_encoder``, which gives the same data back and was the largest cost of an
``/v1/ik`` request (~1 ms of an answer with 34 solutions against 0.2 ms for the JSON text). The
bytes are the same (``tests/service/test_json_bodies.py``).
"""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Request
from fastapi.responses import JSONResponse

import robots as robot_lib

from ... import views
from ..models import CellRequest, FkRequest, IkRequest, error_responses
from .common import API

router = APIRouter()


def library_robot(name: str, tool_mm: float | None = None, tool: dict | None = None):
    """A library robot with its tool: 404 for a name not in the library (never a path on the
    server), a RobotFileError for a bad tool (422, by its type). (The library keeps its names and
    its tooled robots until its files change: ``robots.names``, ``robots.load``.)"""
    names = robot_lib.names()
    if name not in names:
        shown = name if len(name) <= 100 else name[:100] + "..."
        raise HTTPException(404, f"robot {shown!r} is not in the library (known: {', '.join(names)}); "
                                 f"the service takes library robot names only")
    return robot_lib.load(name, **views.tool_load_args(tool_mm, tool))


@router.get(f"{API}/health")
def health(request: Request):
    # kernels: what each planner worker computes with ("compiled": kinematics.accel's kernels,
    # or "numpy (why)"; null for one not started yet: workers start when work first needs them)
    runner = getattr(request.app.state, "runner", None)
    return {"status": "ok", "version": request.app.version, "kernels": runner.kernels() if runner is not None else []}


@router.get(f"{API}/robots")
def list_robots():
    # name, title and IK solver class of every library robot (solver_class null where no
    # registered solver handles the chain: FK works, IK answers 422 with no_solver_reason);
    # a comment, not a docstring: FastAPI would publish a docstring in openapi.json
    from kinematics.ik import no_solver_reason, solver_class
    out = []
    for n in robot_lib.names():
        r = robot_lib.load(n)
        out.append({"name": n, "title": r.title, "solver_class": solver_class(r), "no_solver_reason": no_solver_reason(r)})
    return out


@router.get(f"{API}/robots/{{name}}", responses=error_responses(404))
def get_robot(name: str):
    return JSONResponse(views.robot_view(library_robot(name)))


@router.post(f"{API}/fk", responses=error_responses(400, 404, 413, 422))
def fk(req: FkRequest):
    return JSONResponse(views.fk_view(library_robot(req.robot, req.tool_mm, req.tool), req.joints_deg))


@router.post(f"{API}/ik", responses=error_responses(400, 404, 413, 422))
def ik(req: IkRequest):
    robot = library_robot(req.robot, req.tool_mm, req.tool)
    T = views.target_matrix(req.xyz_mm, noa=req.noa, rpy_deg=req.rpy_deg, quat_wxyz=req.quat_wxyz)
    if req.work_frame is not None:   # the page: waypoints are in the job's work frame
        T = views.work_frame_matrix(req.work_frame) @ T
    cell = views.request_cell(robot, **req.cell_fields())
    return JSONResponse(views.mark_collisions(views.ik_view(robot, T, req.q_ref_deg, all_branches=req.all_branches), cell))


@router.post(f"{API}/cell", responses=error_responses(400, 404, 413, 422))
def cell(req: CellRequest):
    # the page's drawing of a job's cell: the obstacles in base, the tool's shape in link6
    return JSONResponse(views.cell_view(library_robot(req.robot, req.tool_mm, req.tool), **req.cell_fields()))
