"""Plain-data views of a selection for the CLI, JSON and the comparison table (no I/O).

The weight-profile comparison (``sixr compare-weights`` and the service's
``/v1/compare-weights``, one computation: :func:`compare_job_rows`): by default every built-in
profile and then the job's own ``[weights.NAME]`` ones (:func:`compare_profile_names`); per
profile the path metrics (:func:`path_metrics`) and ``cycle_time_s``, the planned cycle time:
the duration of the trajectory ``sixr plan`` would time with its defaults (time law
:data:`planner.registry.DEFAULT_MODE`, dialect :data:`planner.registry.DEFAULT_DIALECT`, the
job's return home), None with ``timing_error`` when that time law fails for the profile's path.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..model import SelectionReport


def selection_dict(rep: SelectionReport) -> dict:
    """The selection as plain data: one row per waypoint of ``rep.job`` (approach and retract
    moves included), each with its ``origin``: the user's waypoint and the role (planner/approach.py)."""
    from ..approach import origin_dict
    s = rep.selection
    wps = []
    for i, wp in enumerate(rep.job.waypoints):
        row: dict[str, Any] = {"index": i, "name": wp.name, "xyz_mm": list(wp.xyz_mm), "motion": wp.motion,
                               "origin": origin_dict(rep, i)}
        if s.status == "ok":
            lab = s.labels[i]
            row.update({
                "joints_deg": [round(float(x), 10) for x in np.degrees(s.q[i])],
                "labels": {"shoulder": lab.shoulder, "elbow": lab.elbow, "wrist": lab.wrist},
                "candidates": int(s.candidate_counts[i]),
                "sin_theta5": float(s.sin_theta5[i]),
            })
        wps.append(row)
    return {
        "job": rep.job.name, "robot": rep.robot.name, "profile": rep.profile.name, "status": s.status,
        "failed": [{"waypoint": i, "reason": r} for i, r in s.failed],
        "start_deg": [float(x) for x in np.degrees(rep.q_start)],
        "waypoints": wps,
        "cost": {"total": s.cost if math.isfinite(s.cost) else None, "by_term": s.breakdown,
                 "motion_by_joint": [float(x) for x in s.motion_cost_per_joint]},
        "motion_per_joint_deg": [float(x) for x in s.motion_per_joint_deg],
        "largest_move_deg": s.largest_move_deg,
        "min_abs_theta5_deg": _deg_of_sin(s.min_sin_theta5),
        "theta5_crossings": s.theta5_crossings,
        "label_changes": [{"waypoint": i, "from": a, "to": b} for i, a, b in s.label_changes],
        "warnings": s.warnings,
    }


def _deg_of_sin(x: float) -> float | None:
    return None if not math.isfinite(x) else math.degrees(math.asin(min(1.0, max(0.0, x))))


def selection_table(rep: SelectionReport) -> str:
    """The chosen joints per waypoint, like the paper's Table 5, and the cost breakdown."""
    s = rep.selection
    lines = [f"{rep.job.name}: {rep.robot.title}, profile {rep.profile.name!r}: {s.status}"]
    if s.status != "ok":
        lines += [f"  {r}" for _, r in s.failed]
        return "\n".join(lines)
    names = rep.robot.joint_names
    lines.append(f"{'i':>3} {'name':<12} {'cfg':>4} " + "".join(f"{n:>11}" for n in names) + f" {'cands':>6}")
    lines.append(f"{'':>3} {'start':<12} {'':>4} " + "".join(f"{v:>11.4f}" for v in np.degrees(rep.q_start)))
    for i, wp in enumerate(rep.job.waypoints):
        lines.append(f"{i:>3} {(wp.name or '')[:12]:<12} {s.labels[i].short:>4} "
                     + "".join(f"{v:>11.4f}" for v in np.degrees(s.q[i])) + f" {int(s.candidate_counts[i]):>6}")
    lines.append("")
    lines.append(f"cost {s.cost:.6g}: " + ", ".join(f"{k} {v:.6g}" for k, v in s.breakdown.items()))
    lines.append("motion cost by joint: " + " ".join(f"{n} {v:.4g}" for n, v in zip(names, s.motion_cost_per_joint)))
    lines.append("motion per joint (deg): " + " ".join(f"{n} {v:.3f}" for n, v in zip(names, s.motion_per_joint_deg)))
    lines.append(f"largest single-joint move {s.largest_move_deg:.3f} deg; min |theta5| {_deg_of_sin(s.min_sin_theta5):.4f} deg; "
                 f"label changes {len(s.label_changes)}; theta5 zero crossings {len(s.theta5_crossings)}")
    for w in s.warnings:
        lines.append(f"warning: {w}")
    return "\n".join(lines)


COMPARE_COLUMNS = ("profile", "status", "total_weighted_motion", "motion_deg_total", "J1_deg", "J2_deg", "J3_deg",
                   "J4_deg", "J5_deg", "J6_deg", "largest_move_deg", "min_abs_theta5_deg", "label_changes",
                   "theta5_crossings", "cycle_time_s")


def path_metrics(robot, q_start: np.ndarray, q: np.ndarray, joint_weights) -> dict:
    """The comparison metrics of any joint path (start + waypoints), e.g. a selection or the
    paper's Table 5: weighted and per-joint motion, largest move, min |theta5| from the first
    waypoint on, configuration label changes, theta5 zero crossings along the MOVJs."""
    import kinematics
    from ..selection.costs import crosses_pi_multiple
    path = np.vstack([q_start, q])
    dq = np.abs(np.diff(path, axis=0))
    motion = np.degrees(dq.sum(axis=0))
    sol = kinematics.ik(robot, kinematics.fk(robot, path), q_ref=q_start)
    d = np.abs((sol.q - path[:, None, :] + math.pi) % (2 * math.pi) - math.pi).max(axis=-1)
    branch = np.argmin(np.where(np.isnan(d), np.inf, d), axis=1)
    label = sol.label_index[np.arange(len(path)), branch]     # the configuration's label (any class)
    ch = robot.chain
    t5 = ch.theta_offset[4] + ch.joint_map[4, 4] * path[:, 4]
    cross = crosses_pi_multiple(t5[:-1], t5[1:])
    row = {"total_weighted_motion": float(np.sum(dq @ np.asarray(joint_weights))),
           "motion_deg_total": float(motion.sum())}
    for j, v in enumerate(motion):
        row[f"J{j + 1}_deg"] = float(v)
    row["largest_move_deg"] = float(np.degrees(dq.max()))
    row["min_abs_theta5_deg"] = 0.0 if cross.any() else float(np.degrees(np.abs(np.arcsin(np.sin(t5[1:])))).min())
    row["label_changes"] = int(np.count_nonzero(label[1:] != label[:-1]))
    row["theta5_crossings"] = int(np.count_nonzero(cross))
    return row


def compare_profile_names(job, names=None) -> list[str]:
    """The profiles a comparison runs: ``names`` when given (in order), else every built-in
    profile and then the job's own ``[weights.NAME]`` (those not shadowing a built-in name)."""
    if names is not None:
        return list(names)
    from ..registry import profiles
    builtin = list(profiles())
    return builtin + [n for n in job.weights if n not in builtin]


def planned_cycle_time(rep: SelectionReport) -> float:
    """The cycle time ``sixr plan`` gives this selection with its defaults (module docstring), s.
    Raises the time law's :class:`planner.errors.TimingError` (or a JobError) when it fails."""
    from ..pipeline import time_selection
    from ..registry import DEFAULT_DIALECT, DEFAULT_MODE
    rh = rep.job.return_home
    traj = time_selection(rep, DEFAULT_MODE, return_home_fj=rh.fj if rh is not None else None,
                          return_home_pl=rh.pl if rh is not None else 10, dialect=DEFAULT_DIALECT)
    return float(traj.duration)


def compare_rows(reports: list[SelectionReport], *, timed: bool = True) -> list[dict]:
    """One row per report: ``profile``, ``status``, and for a selection that is ok its
    :func:`path_metrics` and (``timed``) ``cycle_time_s`` (:func:`planned_cycle_time`; None and
    ``timing_error`` when the time law fails)."""
    from ..errors import UserError
    rows = []
    for rep in reports:
        s = rep.selection
        row: dict[str, Any] = {"profile": rep.profile.name, "status": s.status}
        if s.status == "ok":
            row.update(path_metrics(rep.robot, rep.q_start, s.q, rep.profile.joint_weights))
            if timed:
                try:
                    row["cycle_time_s"] = planned_cycle_time(rep)
                except UserError as exc:      # the profile's path has no valid time law: say why, keep the row
                    row.update(cycle_time_s=None, timing_error=str(exc))
        rows.append(row)
    return rows


def compare_job_rows(job, names=None) -> list[dict]:
    """The comparison of ``job`` under ``names`` (default :func:`compare_profile_names`): the
    rows of :func:`compare_rows`, as the CLI and the service answer them."""
    from ..pipeline import run_selection
    return compare_rows([run_selection(job, n) for n in compare_profile_names(job, names)])


def compare_table(rows: list[dict], joint_names) -> str:
    head = ["profile", "cycle s", "weighted", "total deg"] + [f"{n} deg" for n in joint_names] + \
        ["max move", "min|t5|", "cfg chg", "t5 cross"]
    keys = ["profile", "cycle_time_s", "total_weighted_motion", "motion_deg_total"] + [f"J{j}_deg" for j in range(1, 7)] + \
        ["largest_move_deg", "min_abs_theta5_deg", "label_changes", "theta5_crossings"]
    widths = [max(18, max(len(str(r.get("profile"))) for r in rows))] + [max(9, len(h)) for h in head[1:]]
    out = ["  ".join(h.rjust(w) if i else h.ljust(w) for i, (h, w) in enumerate(zip(head, widths)))]
    for r in rows:
        if r["status"] != "ok":
            out.append(f"{r['profile']:<{widths[0]}}  {r['status']}")
            continue
        cells = []
        for i, (k, w) in enumerate(zip(keys, widths)):
            v = r.get(k)
            text = "-" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)   # -: not timed
            cells.append(text.ljust(w) if i == 0 else text.rjust(w))
        out.append("  ".join(cells))
    return "\n".join(out)
