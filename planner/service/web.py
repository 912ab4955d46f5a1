"""The browser page of the service, and the small read-only endpoints it needs.

:func:`mount_web` adds to an app from :func:`planner.service.create_app`:

- ``GET /`` the page (``web/index.html``) and ``/web/...`` its static files (ES modules, CSS and
  the vendored three.js / urdf-loader, see ``web/README.md``); nothing is fetched from a CDN;
- ``GET /v1/robots/{name}/urdf?tool_mm=`` (or ``tool_xyz_mm=&tool_rpy_deg=``) the robot's URDF (:func:`kinematics.pinocchio_model.urdf`,
  the arm the page draws; joint values are ``urdf_joint_map @ q`` of ``GET /v1/robots/{name}``);
- ``GET /v1/profiles`` the built-in weight profiles, ``GET /v1/dialects`` the NC dialects;
- ``POST /v1/job-import`` a job file's text (TOML or JSON) -> the job as JSON, parsed, not validated
  (the page shows validation errors beside the fields when it plans); read as a job file is
  (:mod:`planner.jobtext`: nesting at most 32 levels, a duplicate key refused with its path),
  a 422 naming ``import`` otherwise; the text's length is bounded by the body limit.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

WEB_DIR = Path(__file__).resolve().parent / "web"


class ImportRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    text: str = Field(description="a job file's content")
    format: Literal["toml", "json"] = "toml"


def _numbers(field: str, text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        from ..errors import JobError
        raise JobError([(field, f"expected comma-separated numbers, got {text!r}")]) from None


def mount_web(app, robot_for, api: str = "/v1") -> None:
    """Add the page and its endpoints to ``app``; ``robot_for(name, tool_mm, tool)`` resolves a
    library robot with its tool (404/422 as the other endpoints)."""
    from fastapi import Query
    from fastapi.responses import FileResponse, Response
    from fastapi.staticfiles import StaticFiles

    from .models import error_responses

    @app.get(f"{api}/robots/{{name}}/urdf", response_class=Response,
             responses={200: {"content": {"application/xml": {}}, "description": "URDF text"}, **error_responses(404, 422)})
    def robot_urdf(name: str, tool_mm: float | None = Query(None, description="tool length, mm (default: the robot's)"),
                   tool_xyz_mm: str | None = Query(None, description="a tool transform instead: 'x,y,z' (mm) ..."),
                   tool_rpy_deg: str | None = Query(None, description="... with 'r,p,y' (deg) ..."),
                   tool_quat_wxyz: str | None = Query(None, description="... or 'w,x,y,z'")):
        from kinematics.pinocchio_model import urdf

        from ..cell import urdf_collision
        parts = {"xyz_mm": tool_xyz_mm, "rpy_deg": tool_rpy_deg, "quat_wxyz": tool_quat_wxyz}
        tool = {k: _numbers(f"tool_{k}", v) for k, v in parts.items() if v is not None} or None
        robot = robot_for(name, tool_mm, tool)      # collision: the arm's shapes and the default tool cylinder
        return Response(urdf(robot, collision=urdf_collision(robot)), media_type="application/xml")

    @app.get(f"{api}/profiles")
    def profiles():
        from ..registry import profiles as builtin_profiles
        return [{"name": n, "description": d} for n, d in builtin_profiles().items()]

    @app.get(f"{api}/dialects")
    def dialects():
        from ..registry import DIALECTS
        return list(DIALECTS)

    @app.post(f"{api}/job-import", responses=error_responses(400, 413, 422))
    def job_import(req: ImportRequest):
        from ..errors import JobError
        from ..jobtext import loads
        job = loads(req.text, req.format, "import")
        if not isinstance(job, dict):
            raise JobError([("import", f"expected a table/object at the top level, got {type(job).__name__}")])
        return {"job": job}

    @app.get("/", include_in_schema=False)
    def index():
        return FileResponse(WEB_DIR / "index.html", media_type="text/html")

    app.mount("/web", StaticFiles(directory=WEB_DIR), name="web")
