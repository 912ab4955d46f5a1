"""Plain-data answers shared by the CLI and the HTTP service (so both say the same thing)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import UserError


def tool_mm(robot) -> float | None:
    return None if robot.tool_length_m is None else robot.tool_length_m * 1000.0


def fk_view(robot, joints_deg) -> dict:
    import kinematics
    q = np.radians(np.asarray(joints_deg, dtype=float))
    T = kinematics.fk(robot, q)
    return {"robot": robot.name, "tool_mm": tool_mm(robot), "joints_deg": [float(x) for x in joints_deg],
            "xyz_mm": (T[:3, 3] * 1000.0).tolist(),
            "noa": {"n": T[:3, 0].tolist(), "o": T[:3, 1].tolist(), "a": T[:3, 2].tolist()},
            "T_base_tcp": T.tolist(), "units": {"xyz_mm": "mm", "T_base_tcp": "m (rotation dimensionless)"}}


def _singular(wrist: bool, shoulder: bool, sin5: float, shoulder_m: float, elbow: float, near_sin: float) -> dict:
    """Singularity measures of one solution (plain values); ``near_wrist``: |sin theta5| below
    ``near_sin``, the sine of the planner's warning distance of 0/180 deg
    (:data:`planner.selection.select.NEAR_SINGULAR_DEG`)."""
    return {"sin_theta5": sin5, "shoulder_mm": shoulder_m * 1000.0, "elbow": elbow,
            "wrist": wrist, "shoulder": shoulder, "near_wrist": abs(sin5) < near_sin}


def _labels(k: int) -> dict:
    import kinematics
    lab = kinematics.BRANCH_LABELS[k]
    return {"shoulder": lab.shoulder, "elbow": lab.elbow, "wrist": lab.wrist, "short": lab.short}


def _outside(robot, q) -> list[int]:
    """Indices of the joints of ``q`` (rad) outside the robot's limits (with LIMIT_TOL_RAD)."""
    from kinematics.tolerances import LIMIT_TOL_RAD
    ch = robot.chain
    return [j for j in range(6) if not ch.lower[j] - LIMIT_TOL_RAD <= q[j] <= ch.upper[j] + LIMIT_TOL_RAD]


def ik_view(robot, T, q_ref_deg=None, *, all_branches: bool = False) -> dict:
    """Every in-limit solution (2*pi variants included) with labels and singularity measures.

    With ``all_branches`` the answer also lists, after them, every existing branch that lies
    outside the limits (``within_limits: false``, ``outside_limits``: the joint indices, 0-based),
    and ``branches``: one row per existing branch in the fixed order of the paper's Table 6 (the
    branch's own joint values, wrapped to (-180, 180] and shifted into the limits where a 2*pi
    equivalent is; ``variants``: how many in-limit 2*pi equivalents it has), as in the paper's
    Tables 6 and 7.
    """
    import kinematics
    q_ref = None if q_ref_deg is None else np.radians(np.asarray(q_ref_deg, dtype=float))
    sol = kinematics.ik(robot, T, q_ref=q_ref, check=True)
    var = kinematics.variants(robot, sol)
    from .selection.select import NEAR_SINGULAR_DEG
    near = math.sin(math.radians(NEAR_SINGULAR_DEG))
    sols = []
    # plain values once per answer (one numpy conversion per array, not one per joint)
    wrist, shoulder = sol.wrist_singular.tolist(), sol.shoulder_singular.tolist()
    q_deg, branch = np.degrees(var.q).tolist(), var.branch.tolist()
    sin5, shoulder_m, elbow = var.sin_theta5.tolist(), var.shoulder_m.tolist(), var.elbow.tolist()
    for i, lab in enumerate(var.labels):
        k = branch[i]
        sols.append({
            "joints_deg": [round(x, 10) for x in q_deg[i]],
            "branch": k,
            "labels": {"shoulder": lab.shoulder, "elbow": lab.elbow, "wrist": lab.wrist},
            "within_limits": True,
            "singular": _singular(wrist[k], shoulder[k], sin5[i], shoulder_m[i], elbow[i], near),
        })
    out = {"robot": robot.name, "tool_mm": tool_mm(robot), "status": sol.status_name(), "reason": sol.reason(),
           "solutions": sols}
    if not all_branches:
        return out
    counts = np.bincount(var.branch, minlength=sol.K).tolist() if len(var) else [0] * sol.K
    valid, within, label_index = sol.valid.tolist(), sol.within_limits.tolist(), sol.label_index.tolist()
    b_deg = np.degrees(sol.q).tolist()
    b_sin5, b_shoulder_m, b_elbow = sol.sin_theta5.tolist(), sol.shoulder_m.tolist(), sol.elbow.tolist()
    branches = []
    for k in range(sol.K):
        if not valid[k]:
            continue
        row: dict[str, Any] = {"joints_deg": [round(x, 10) + 0.0 for x in b_deg[k]], "branch": k,
               "labels": _labels(int(label_index[k])),
               "within_limits": bool(within[k]), "outside_limits": _outside(robot, sol.q[k]),
               "variants": int(counts[k]),
               "singular": _singular(wrist[k], shoulder[k], b_sin5[k], b_shoulder_m[k], b_elbow[k], near)}
        branches.append(row)
        if not row["within_limits"]:
            sols.append({key: row[key] for key in ("joints_deg", "branch", "within_limits", "outside_limits", "singular")}
                        | {"labels": {key: v for key, v in row["labels"].items() if key != "short"}})
    out["branches"] = branches
    return out


def target_matrix(xyz_mm, *, noa=None, rpy_deg=None, quat_wxyz=None) -> np.ndarray:
    """A TCP pose from the trade's units; exactly one orientation (a UserError naming it otherwise)."""
    from kinematics.transforms import make_transform, noa_to_matrix, quat_to_matrix, rpy_to_matrix
    given = [k for k, v in (("noa", noa), ("rpy_deg", rpy_deg), ("quat_wxyz", quat_wxyz)) if v is not None]
    if len(given) != 1:
        raise UserError(f"orientation: give exactly one of noa, rpy_deg, quat_wxyz (got {', '.join(given) or 'none'})")
    if noa is not None:
        v = list(noa)
        if len(v) != 9:
            raise UserError(f"noa: expected 9 numbers nx ny nz ox oy oz ax ay az, got {len(v)}")
        R = noa_to_matrix(v[0:3], v[3:6], v[6:9])
    elif rpy_deg is not None:
        R = rpy_to_matrix(np.radians(rpy_deg))
    else:
        R = quat_to_matrix(quat_wxyz)
    xyz = np.asarray(xyz_mm, dtype=float)
    if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
        raise UserError(f"xyz_mm: expected 3 finite numbers, got {list(np.ravel(xyz_mm))}")
    return make_transform(R, xyz / 1000.0)


def _validated(model, data, field: str):
    """``model.model_validate(data)``; a UserError naming the field as a job file would
    (``work_frame.rpy_deg: ...``) otherwise."""
    from pydantic import ValidationError

    from .job import problems
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        loc, msg = problems(exc.errors(include_url=False))[0]    # in the job's words, the value shown
        raise UserError(f"{field}{'.' + loc if loc else ''}: {msg}") from None


def work_frame_matrix(work_frame: dict) -> np.ndarray:
    """``T_base_work`` from a job's ``work_frame`` table ({xyz_mm, rpy_deg | quat_wxyz}); UserError
    naming the field otherwise (``work_frame.rpy_deg: ...``)."""
    from .job import Pose
    return _validated(Pose, work_frame, "work_frame").matrix()


def tool_load_args(tool_mm: float | None = None, tool: dict | None = None) -> dict:
    """Keyword arguments of ``robots.load`` for a tool given as a length (``tool_mm``) or as a
    job's ``tool`` table ({length_mm} or {xyz_mm, rpy_deg | quat_wxyz}); UserError naming the
    field otherwise."""
    from .job import Tool
    if tool is None:
        if tool_mm is None:
            return {}
        if not (math.isfinite(tool_mm) and tool_mm >= 0):   # the robot loader's own refusal names its file
            raise UserError(f"tool_mm: expected a finite tool length >= 0 mm (along the flange z), got {tool_mm:g}")
        return {"tool_length_mm": tool_mm}
    if tool_mm is not None:
        raise UserError("tool: give tool_mm or tool, not both")
    t = _validated(Tool, tool, "tool")
    T = t.T_flange_tcp()
    if T is not None:
        return {"T_flange_tcp": T}
    return {} if t.length_mm is None else {"tool_length_mm": t.length_mm}


def robot_view(robot) -> dict:
    ch = robot.chain
    from kinematics.ik import solver_class
    return {"name": robot.name, "title": robot.title, "joint_names": list(robot.joint_names),
            "solver_class": solver_class(robot),   # None: no IK solver handles the chain (FK only)
            "dh": [{"b_mm": float(ch.b[i] * 1000), "theta_offset_deg": math.degrees(ch.theta_offset[i]),
                    "a_mm": float(ch.a[i] * 1000), "alpha_deg": math.degrees(ch.alpha[i])} for i in range(6)],
            "limits_deg": [[math.degrees(lo), math.degrees(hi)] for lo, hi in zip(ch.lower, ch.upper)],
            "max_vel_deg_s": [math.degrees(v) for v in robot.max_vel],
            "default_tool_mm": robot.default_tool_length_m * 1000.0,
            "home_deg": [math.degrees(v) for v in robot.home], "sources": dict(robot.sources),
            # theta - theta_offset = joint_map @ q (controller joints); the URDF's joint values are
            # urdf_joint_map @ q: q itself when the map is diagonal (axis +-z), else the D-H variables
            "joint_map": ch.joint_map.tolist(),
            "urdf_joint_map": (np.eye(6) if ch.is_diagonal_map else ch.joint_map).tolist()}


# ------------------------------------------------------------------ the cell of a request (the page)


def _cell_job(obstacles=None, work_frame: dict | None = None, tool: dict | None = None,
              clearance_mm: float | None = None, self_collision: bool | None = None):
    """A request's cell fields as the parts of a job that :mod:`planner.cell` reads (validated:
    a JobError naming the field for a duplicate obstacle name or a mesh file that does not load)."""
    from types import SimpleNamespace

    from .errors import JobError
    from .job import Job, Pose, Tool, _mesh_problems, obstacle_name_problems
    obs = list(obstacles or [])
    errs = obstacle_name_problems(obs)
    job = SimpleNamespace(obstacles=obs, self_collision=self_collision,
                          clearance_mm=Job.model_fields["clearance_mm"].default if clearance_mm is None else clearance_mm,
                          work_frame=_validated(Pose, work_frame or {}, "work_frame"),
                          tool=_validated(Tool, tool or {}, "tool"))
    errs += _mesh_problems(job)         # type: ignore[arg-type]   # a job's fields, not a whole job
    if errs:
        raise JobError(errs)
    return job


def request_cell(robot, **fields):
    """The :class:`planner.cell.Cell` of a request's cell fields, read as a job's
    (``obstacles``: :class:`planner.job.Obstacle` models, ``work_frame``, the ``tool`` table with
    its ``radius_mm`` / ``mesh``, ``clearance_mm`` (default the job's), ``self_collision``) on
    ``robot`` (loaded with that tool), or None when they name no cell
    (:func:`planner.cell.cell_active`). A JobError naming the field otherwise (a duplicate
    obstacle name, a mesh file that does not load, an obstacle within the clearance of the base)."""
    from .cell import build_cell
    return build_cell(_cell_job(**fields), robot)


def collision_marks(cell, joints_deg) -> list[dict | None]:
    """Per configuration of ``joints_deg`` (N, 6) (controller joints, degrees): None when every
    pair of ``cell`` keeps the clearance, else ``{"hits": [a, b], "distance_mm": d}``: a pair
    proven within the clearance (names as in plan.json's ``cell``) and its exact distance
    (negative when they overlap), by :meth:`planner.cell.Cell.check_configs`."""
    q = np.radians(np.asarray(joints_deg, dtype=float).reshape(-1, 6))
    if not len(q):
        return []
    chk = cell.check_configs(q)
    return [None if ok else {"hits": list(cell.pair_names(int(p))), "distance_mm": float(d) * 1000.0}
            for ok, d, p in zip(chk.ok.tolist(), chk.min_dist.tolist(), chk.pair.tolist())]


def mark_collisions(answer: dict, cell) -> dict:
    """:func:`ik_view`'s ``answer`` with, in a request with a cell, ``collision`` on every
    solution and branch (:func:`collision_marks`) and the cell's ``clearance_mm``; unchanged
    without one (``cell`` None)."""
    if cell is None:
        return answer
    rows = answer["solutions"] + answer.get("branches", [])
    for row, mark in zip(rows, collision_marks(cell, [r["joints_deg"] for r in rows])):
        row["collision"] = mark
    answer["clearance_mm"] = cell.clearance * 1000.0
    return answer


def _shape_view(s) -> dict:
    from .cell import LINKS
    out = {"name": s.name, "kind": s.kind, "frame": "base" if s.frame == -1 else LINKS[s.frame],
           "T": np.asarray(s.T, dtype=float).tolist(), "dims_m": [float(x) for x in s.dims]}
    if s.kind == "mesh":            # the page draws a mesh as its bounding box in the shape's frame
        from .cell.shapes import load_mesh
        _, v = load_mesh(s.mesh, s.dims[0])
        out["box_m"] = {"min": v.min(axis=0).tolist(), "max": v.max(axis=0).tolist()}
    return out


def cell_view(robot, **fields) -> dict:
    """What the page draws of a request's cell fields (as :func:`request_cell` reads them): the
    obstacles (in ``base``) and the tool's collision shape (in ``link6``, the URDF link it moves
    with; drawn whether or not the job has a cell), each ``{name, kind, frame, T (4x4, m, the
    pose in its frame), dims_m}`` in :mod:`planner.cell.shapes`' conventions (box: full edges;
    cylinder: radius, length along z, centred; sphere: radius; mesh: scale to m, with ``box_m``
    its bounding box (min, max) in its frame), the clearance (mm) and whether the plan checks
    them (``active``: :func:`planner.cell.cell_active`)."""
    from .cell import arm_shapes, cell_active, obstacle_shapes
    job = _cell_job(**fields)
    t = job.tool
    tool = [s for s in arm_shapes(robot, t.radius_mm, t.mesh, t.mesh_scale)[0] if s.name == "tool"]
    return {"active": cell_active(job), "clearance_mm": float(job.clearance_mm),
            "obstacles": [_shape_view(s) for s in obstacle_shapes(job)],
            "tool": _shape_view(tool[0]) if tool else None}
