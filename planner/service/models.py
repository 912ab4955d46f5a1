"""The service's request and answer models (pydantic), and the error answers the routes document.

Every request model forbids unknown fields (a misspelt option is a 422, not silently ignored).
Their fields are bounded as a job's (``planner/job.py``): numbers are numbers (``true`` is not
1, ``"5"`` not 5) and finite (NaN, inf, 1e400 refused), flags are true or false, a robot,
dialect or profile name is at most 200 characters (``job.MAX_NAME_CHARS``) on one line, a
``profiles`` list has at most 64 names (``job.MAX_PROFILES``), every vector its exact length.
A refusal of the request's shape is answered by :func:`request_invalid` in the CLI's words
(``joints_deg[0]: expected a finite number (degrees), got nan``), never with the value echoed
whole (FastAPI's own answer echoes it, and a NaN there made the answer itself fail: a 500).
:func:`error_responses` is the ``responses=`` of a route: each listed status code answers an
:class:`ErrorOut` and says why it can happen.
"""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict, Field

from ..job import MAX_OBSTACLES, MAX_PROFILES, Flag, Name, Number, Obstacle

from ..registry import DEFAULT_DIALECT, DEFAULT_MODE, DEFAULT_PROGRAM_TIMING, MODES, PROGRAM_TIMINGS


class _Req(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


Vec = Annotated[list[Number], Field(min_length=3, max_length=3)]


_TOOL = Field(None, description="the tool as in a job file: {length_mm} or {xyz_mm, rpy_deg | quat_wxyz} (flange -> TCP); "
                               "instead of tool_mm")


class FkRequest(_Req):
    """Forward kinematics of a library robot: ``joints_deg`` six finite numbers (degrees)."""

    robot: Name
    tool_mm: Number | None = None
    tool: dict | None = _TOOL
    joints_deg: list[Number] = Field(min_length=6, max_length=6)


class _CellFields(_Req):
    """A job's cell (planner/cell), with the job's keys: the obstacles, the clearance, the
    self-collision flag; the tool's collision shape is the ``tool`` table's ``radius_mm`` or
    ``mesh`` (a tool given as ``tool_mm`` has the default radius)."""

    obstacles: list[Obstacle] | None = Field(None, max_length=MAX_OBSTACLES, description="the job's [[obstacles]]")
    clearance_mm: Number | None = Field(None, ge=0.0, description="the job's clearance_mm (default 10 mm)")
    self_collision: Flag | None = Field(None, description="the job's self_collision (default: when there are obstacles)")

    def cell_fields(self) -> dict:
        """The keyword arguments of :func:`planner.views.request_cell` / :func:`~planner.views.cell_view`."""
        return {"obstacles": self.obstacles, "work_frame": self.work_frame, "tool": self.tool,  # type: ignore[attr-defined]
                "clearance_mm": self.clearance_mm, "self_collision": self.self_collision}


class CellRequest(_CellFields):
    """The cell of a job as the page draws it: the obstacles in the base frame and the tool's shape."""

    robot: Name
    tool_mm: Number | None = None
    tool: dict | None = _TOOL
    work_frame: dict | None = Field(None, description="pose of the work frame in the base frame ({xyz_mm, rpy_deg | quat_wxyz})")


class IkRequest(_CellFields):
    """Every IK solution of one TCP pose: ``xyz_mm`` (mm) and one orientation, finite numbers.
    With a cell (``obstacles``, or ``self_collision = true``), every configuration of the answer
    carries ``collision``: null, or the closest pair that breaks the clearance and its distance."""

    robot: Name
    tool_mm: Number | None = None
    tool: dict | None = _TOOL
    xyz_mm: Vec
    noa: list[Number] | None = Field(None, min_length=9, max_length=9, description="nx ny nz ox oy oz ax ay az")
    rpy_deg: Vec | None = None
    quat_wxyz: list[Number] | None = Field(None, min_length=4, max_length=4)
    q_ref_deg: list[Number] | None = Field(None, min_length=6, max_length=6)
    # --- the browser page's configuration table
    all_branches: Flag = Field(False, description="also every branch outside the limits, and one row per branch (Tables 6, 7)")
    work_frame: dict | None = Field(None, description="pose of the work frame in the base frame ({xyz_mm, rpy_deg | quat_wxyz},"
                                    " as in a job); xyz_mm and the orientation are then in the work frame")
    # --- end of the page's fields


class PlanRequest(_Req):
    job: dict = Field(description="a job, as in a job file (planner/job.py)")
    dialect: Name = DEFAULT_DIALECT      # any name: an unknown dialect is the planner's 422, with the known ones
    profile: Name | None = None
    mode: Literal[MODES] = DEFAULT_MODE  # type: ignore[valid-type]  # mypy: a Literal of a tuple constant (registry.MODES)
    timing: Literal[PROGRAM_TIMINGS] = Field(  # type: ignore[valid-type]  # mypy: a Literal of a tuple constant
        DEFAULT_PROGRAM_TIMING,
        description="feeds: the program states percent feeds and mm/s; plan: where the language can "
                    "state a move's duration (RAPID \\T, Fanuc sec, URScript t=) it states the "
                    "planned one (the CLI's --timing)")


class CompareRequest(_Req):
    job: dict
    profiles: list[Name] | None = Field(None, min_length=1, max_length=MAX_PROFILES,
                                        description="the profiles to compare (default: every built-in one, "
                                                    "then the job's own [weights.NAME], as the CLI's compare-weights)")


class ErrorOut(BaseModel):
    detail: str = Field(description="what is wrong, in the CLI's words: 'field: problem', or 'N problems:' and "
                                    "one such line each")


#: status code -> when a route answers it
WHY = {400: "the body is not JSON (or not UTF-8), or the Host header is not the service's", 401: "the service "
            "has a token (sixr serve --token) and the request does not carry it", 404: "unknown robot, job or artifact", 409: "the job is not in a state for this",
       413: "body or job too large", 422: "invalid input (the text names the field; a JSON body nested deeper than 32 levels or with a "
                                         "key given twice is refused before it is read)",
       408: "the request's body did not arrive within the service's deadline",
       503: "work queue full (see Retry-After)", 504: "plan time-out", 507: "the disk is full: nothing was stored"}
#: what any route may answer, from the middleware and the app's handlers (create_app's ``responses``)
EVERY_ROUTE = (400, 401, 408, 507)


def error_responses(*codes: int) -> dict:
    """The OpenAPI ``responses`` of a route that can answer with these error ``codes``: an
    :class:`ErrorOut` each, with the reason from :data:`WHY`."""
    return {c: {"model": ErrorOut, "description": WHY[c]} for c in codes}


async def request_invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
    """The answer to a request whose shape the models refuse (FastAPI's RequestValidationError):
    422 with the problems in the CLI's words, each naming its field (``body`` left out of the
    path) and the value given, shown as :func:`planner.job.show` shows it (never whole)."""
    from ..errors import JobError
    from ..job import problems
    errs = []
    for e in exc.errors():
        loc = tuple(e.get("loc", ()))
        if e.get("type") == "model_attributes_type" and loc == ("body",):   # a body that is not a JSON object
            errs.append(("body", "expected a JSON object (with Content-Type: application/json)"))
            continue
        drop = 1 if loc and loc[0] in ("body", "query", "path", "header", "cookie") else 0
        errs += [(path or "body", msg) for path, msg in problems([e], drop)]
    return JSONResponse({"detail": str(JobError(errs))}, status_code=422)
