"""Exports of a plan: the trajectory as CSV and the plan report as JSON (the joint plot is
:func:`planner.outputs.plots.joints_png`).

Pure text/bytes builders plus writers through :mod:`planner.atomic` (nothing half-written).
"""

from __future__ import annotations

import json
import math
from functools import lru_cache

import numpy as np

import kinematics

CSV_HEADER = (["t_s"] + [f"q{j}_deg" for j in range(1, 7)] + [f"qd{j}_deg_s" for j in range(1, 7)]
              + ["x_mm", "y_mm", "z_mm", "tcp_speed_mm_s", "qw", "qx", "qy", "qz"])


@lru_cache(maxsize=1)
def tcp_speeds(robot, traj) -> np.ndarray:
    """TCP path speed at every sample, m/s (from the forward kinematics along the joint
    velocities, :func:`kinematics.velocity.tcp_velocity`), read-only. The CSV, the plot and
    plan.json's move rows of one plan all need it: the last trajectory's is kept (robot and
    trajectory are compared by identity), so writing the outputs computes it once."""
    from kinematics.velocity import tcp_velocity
    speed = np.linalg.norm(tcp_velocity(robot, traj.q, traj.qd)[0], axis=-1)
    speed.flags.writeable = False
    return speed


#: trajectory CSV rows formatted at once (:func:`csv_blocks`): the rows' numbers as Python floats
#: and the block's text stay a few MB whatever the plan's length (a 296,000-sample plan at once
#: held 7.1 million floats, 0.23 GB, and its text twice)
CSV_BLOCK = 4096


def trajectory_csv(robot, traj) -> str:
    """t (s), joints (deg), joint velocities (deg/s), the TCP position (mm, base frame), the
    TCP speed (mm/s) and the TCP orientation as a unit quaternion (w, x, y, z; base frame,
    w >= 0): the header and :func:`csv_blocks` as one text (:func:`write_trajectory_csv` writes
    them to a file instead)."""
    return "".join(csv_blocks(robot, traj))


def write_trajectory_csv(f, robot, traj) -> None:
    """:func:`trajectory_csv`'s text written to the text file ``f`` a block at a time."""
    f.writelines(csv_blocks(robot, traj))


def csv_blocks(robot, traj):
    """The trajectory CSV's header line, then its rows :data:`CSV_BLOCK` samples at a time: each
    block's forward kinematics, quaternions and text computed for it alone (the same numbers as
    one call over every sample: each sample's own arithmetic; tested)."""
    speed = tcp_speeds(robot, traj) * 1000.0
    return _csv_text(len(traj.t), lambda b0: _csv_numbers(robot, traj, speed, b0, b0 + CSV_BLOCK))


def csv_array(robot, traj) -> np.ndarray:
    """The trajectory CSV's numbers, (M, 24) in :data:`CSV_HEADER`'s order, computed a block at a
    time (:func:`csv_blocks`' numbers): what the plot worker writes as text for a long plan
    (:func:`write_csv_array`)."""
    speed = tcp_speeds(robot, traj) * 1000.0
    M = len(traj.t)
    out = np.empty((M, len(CSV_HEADER)))
    for b0 in range(0, M, CSV_BLOCK):
        out[b0:b0 + CSV_BLOCK] = _csv_numbers(robot, traj, speed, b0, b0 + CSV_BLOCK)
    return out


def write_csv_array(f, data: np.ndarray) -> None:
    """The trajectory CSV of :func:`csv_array`'s ``data`` written to the text file ``f``
    (:func:`write_trajectory_csv`'s text)."""
    f.writelines(_csv_text(len(data), lambda b0: data[b0:b0 + CSV_BLOCK]))


def _csv_text(M: int, block):
    """The CSV's header line, then the text of ``block(b0)``, the numbers of rows ``b0`` ..
    ``b0 + CSV_BLOCK - 1`` of ``M``, a block at a time."""
    yield ",".join(CSV_HEADER) + "\n"
    for b0 in range(0, M, CSV_BLOCK):
        yield csv_rows(block(b0))


def _csv_numbers(robot, traj, speed: np.ndarray, b0: int, b1: int) -> np.ndarray:
    """The CSV's numbers of samples ``b0 .. b1 - 1`` (``speed``: the TCP speeds, mm/s)."""
    from kinematics.transforms import matrix_to_quat
    q = traj.q[b0:b1]
    T = kinematics.fk(robot, q)
    return np.column_stack([traj.t[b0:b1], np.degrees(q), np.degrees(traj.qd[b0:b1]), T[:, :3, 3] * 1000.0,
                            speed[b0:b1], matrix_to_quat(T[:, :3, :3])])


def csv_rows(data: np.ndarray) -> str:
    """The rows of ``data`` (N, K) as ``%.10g`` numbers, comma-separated, one line each: the text
    ``np.savetxt(..., delimiter=",", fmt="%.10g")`` writes, in one ``%`` over every number (not
    one per row: a quarter less time; tests/outputs/test_export_csv.py compares the two)."""
    if data.size == 0:
        return ""
    return ((",".join(["%.10g"] * data.shape[1]) + "\n") * data.shape[0]) % tuple(data.ravel().tolist())


@lru_cache(maxsize=1)
def versions() -> dict:
    """Package versions for plan.json (read once per process: importlib.metadata is slow)."""
    from importlib import metadata
    out: dict[str, str | None] = {}
    for pkg in ("sixr-planner", "numpy", "scipy", "ruckig", "toppra", "casadi", "pin", "mcap", "pydantic"):
        try:
            out[pkg] = _version(metadata.distribution(pkg))
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def _version(dist) -> str:
    """``dist.version`` without the email parser that importlib.metadata runs over the whole
    METADATA file (a package's long description included: most of the 20 ms of ``versions``):
    the ``Version:`` line of its header (the core metadata's header ends at the first empty
    line), else ``dist.version`` itself. The same text: tests/outputs/test_export_versions.py
    holds it to ``importlib.metadata.version`` for every installed distribution."""
    text = dist.read_text("METADATA") or dist.read_text("PKG-INFO")
    if text:
        for line in text.splitlines():
            if not line.strip():
                break
            if line[:8].lower() == "version:":
                return line[8:].strip()
    return dist.version


def move_clearances(plan) -> dict:
    """Move index -> :class:`planner.cell.trajectory.MoveClearance` of a plan with a cell (its
    least distance over the move's samples, exact, and the pair), empty without one. Like
    :func:`tcp_speeds`, the last plan's is kept."""
    cell = plan.selection.cell
    return {} if cell is None else _clearances(cell, plan.trajectory)


@lru_cache(maxsize=1)
def _clearances(cell, traj) -> dict:
    from ..cell.trajectory import move_clearances as compute
    return {m.move: m for m in compute(cell, traj.t, traj.q, traj.durations)}


def cell_dict(plan) -> dict | None:
    """plan.json's ``cell``: the clearance, the obstacles (names, shapes), what the selection
    dropped and proved, and the least clearance of the whole plan (mm) with its pair."""
    rep = plan.selection
    cell, cr = rep.cell, rep.cell_report
    if cell is None:
        return None
    clear = list(move_clearances(plan).values())
    worst = min(clear, key=lambda m: m.min_m) if clear else None
    return {"clearance_mm": rep.job.clearance_mm, "self_collision": bool(any(b < cell.R for _, b in cell.pairs)),
            "obstacles": [{"name": o.name, "shape": o.shape, "frame": o.frame} for o in rep.job.obstacles],
            "pairs_checked": int(len(cell.pairs)),
            "dropped_candidates": [{"waypoint": d.waypoint, "label": d.label, "joints_deg": [float(x) for x in np.degrees(d.q)],
                                    "hits": list(d.hit), "distance_mm": d.distance * 1000.0} for d in cr.dropped],
            "moves_checked": cr.checked_moves, "moves_refused": sum(len(v) for v in cr.refused.values()),
            "selection_rounds": cr.rounds, "notes": list(cr.notes),
            "min_clearance_mm": None if worst is None else worst.min_m * 1000.0,
            "min_clearance_pair": None if worst is None else list(worst.pair),
            "min_clearance_move": None if worst is None else worst.move}


def move_rows(plan) -> list[dict]:
    """One row per move of the trajectory (every waypoint, then the return home when the
    program has one): what it goes to, its motion, start and duration (s), peak TCP speed
    (mm/s), for a linear move its feed and every stretch where the feed was not reached
    (:attr:`planner.timing.linear.LinearSegment.slowdowns`), and in a job with a cell the
    move's least clearance (``min_clearance_mm``, the ``clearance_pair`` and when:
    :func:`move_clearances`)."""
    from ..approach import origin_dict
    traj, job = plan.trajectory, plan.selection.job
    speed = tcp_speeds(plan.selection.robot, traj) * 1000.0
    ends = np.concatenate([traj.segment_start[1:], [traj.duration]])
    rows = []
    for i, seg in enumerate(traj.segments):
        a = int(np.searchsorted(traj.t, traj.segment_start[i] - 1e-9))
        b = int(np.searchsorted(traj.t, ends[i] + 1e-9))
        name = traj.moves[i] if i < len(traj.moves) else f"waypoints[{i}]"
        row = {"move": i, "to": name, "motion": job.waypoints[i].motion if i < len(job.waypoints) else "movj",
               "origin": origin_dict(plan.selection, i) if i < len(job.waypoints) else None,
               "start_s": float(traj.segment_start[i]), "duration_s": float(traj.durations[i]),
               "peak_tcp_speed_mm_s": float(speed[a:b].max()) if b > a else 0.0}
        mc = move_clearances(plan).get(i)
        if mc is not None:                  # a job with a cell: the move's least clearance (exact, at its samples)
            row.update({"min_clearance_mm": mc.min_m * 1000.0, "clearance_pair": list(mc.pair),
                        "clearance_at_s": mc.t_s})
        if hasattr(seg, "line"):            # a linear move (planner.timing.linear, .blend)
            row["feed_mm_s"] = seg.line.feed * 1000.0
            row["feed_not_reached"] = [{"from_mm": s.from_mm, "to_mm": s.to_mm, "speed_mm_s": s.speed_mm_s, "at_mm": s.at_mm,
                                        "limited_by": s.why} for s in seg.slowdowns]
        rows.append(row)
    return rows


def plan_json(plan) -> str:
    from .report import selection_dict
    rep, traj = plan.selection, plan.trajectory
    d = selection_dict(rep)
    for i, w in enumerate(d["waypoints"]):
        w["time_s"] = float(traj.t[traj.waypoint_sample[i]])
    out = {
        "job": rep.user_job.model_dump(mode="json"),      # the job as given (approach/retract not expanded)
        "robot": {"name": rep.robot.name, "title": rep.robot.title,
                  "tool_mm": None if rep.robot.tool_length_m is None else rep.robot.tool_length_m * 1000.0,
                  "joint_names": list(rep.robot.joint_names)},
        "selection": d,
        "timing": {"mode": traj.mode, "dt_s": traj.dt, "cycle_time_s": traj.duration,
                   "durations_s": [float(x) for x in traj.durations], "notes": list(traj.notes),
                   "samples": int(len(traj.t)), "moves": move_rows(plan)},
        "program": {"dialect": plan.dialect, "file": plan.program_file, "files": list(plan.program_files)},
        "cell": cell_dict(plan),
        "stage_seconds": plan.stage_seconds,
        "versions": dict(versions()),
    }
    return json_lines(out)


def _nan_to_none(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


#: the C encoder of the json module (``indent`` None selects it), with plan.json's settings
_ENCODER = json.JSONEncoder(allow_nan=False, default=_nan_to_none)


def json_lines(obj, indent: int = 2) -> str:
    """``obj`` as JSON text, laid out for a reader and written by the C encoder: the dicts
    indented a key a line, each item of a list that holds containers on one line of its own (a
    waypoint, a move), a list of numbers or strings on one line. The same data as
    ``json.dumps(obj, indent=indent)`` with plan.json's settings (non-finite floats refused,
    numpy scalars as their values; tested), whose pure-Python indenting encoder took 5-19x the
    C encoder's time: at 10,000 waypoints 0.79-1.27 s against 0.19-0.40 s this way (0.14-0.28 s
    for the C encoder without any layout; same run, this machine), and 16.2 MB in 770,000 lines
    against 9.2 MB in 30,000."""
    enc = _ENCODER.encode
    out: list[str] = []

    def walk(o, level: int) -> None:
        if isinstance(o, dict) and o:
            pad = " " * (indent * (level + 1))
            sep = "{\n"
            for k, v in o.items():       # keys as json converts them (a str, or a number, bool, None)
                out.append(sep + pad + enc(k if isinstance(k, str) else json.dumps(k)) + ": ")
                sep = ",\n"
                walk(v, level + 1)
            out.append("\n" + " " * (indent * level) + "}")
        elif isinstance(o, (list, tuple)) and any(isinstance(x, (dict, list, tuple)) for x in o):
            pad = " " * (indent * (level + 1))
            out.append("[\n" + pad + (",\n" + pad).join(map(enc, o)) + "\n" + " " * (indent * level) + "]")
        else:
            out.append(enc(o))
    walk(obj, 0)
    return "".join(out)
