"""The pipeline (DESIGN.md): job -> targets -> candidates -> selection [-> timing -> outputs].

Pure functions, no I/O. The CLI and the service are thin shells over these.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import kinematics

from . import candidates as cand_mod
from . import movl
from .errors import JobError
from .job import Job, resolve_robot, start_joints, targets
from .select import Selection, select
from .weights import Profile, get_profile

DEFAULT_PROFILE = "paper"


@dataclass
class SelectionReport:
    job: Job
    robot: object
    profile: Profile
    T_base_tcp: np.ndarray
    q_start: np.ndarray
    candidates: cand_mod.Candidates
    selection: Selection
    segments: dict          # waypoint index -> movl.Segment


def _check_movl(job: Job, has_rot: np.ndarray) -> None:
    errs = []
    for i, wp in enumerate(job.waypoints):
        if wp.motion == "movl":
            if not has_rot[i]:
                errs.append((f"waypoints[{i}].motion", "movl needs a full orientation (noa, rpy_deg or quat_wxyz), not approach only"))
            elif i > 0 and not has_rot[i - 1]:
                errs.append((f"waypoints[{i}].motion", f"movl needs a full orientation at its start, waypoints[{i - 1}] gives approach only"))
    if errs:
        raise JobError(errs)


def run_selection(job: Job, profile: str | Profile | None = None) -> SelectionReport:
    """Targets, candidates and the optimal configuration sequence of a job."""
    robot = resolve_robot(job)
    prof = profile if isinstance(profile, Profile) else get_profile(profile or job.profile or DEFAULT_PROFILE, job.weights)
    q_start = start_joints(job, robot)
    T, has_rot = targets(job)
    _check_movl(job, has_rot)
    cands = cand_mod.build(job, robot, T, has_rot, q_start)
    fj = np.array([wp.fj for wp in job.waypoints], dtype=float)
    segments: dict[int, movl.Segment] = {}
    limit_hits: dict[int, dict] = {}
    if not cands.failed:
        for i, wp in enumerate(job.waypoints):
            if wp.motion == "movl":
                T_from = kinematics.fk(robot, q_start) if i == 0 else T[i - 1]
                segments[i] = movl.follow(robot, T_from, T[i], job.sampling.movl_step_mm, job.sampling.movl_step_deg,
                                          q_start, i)

    def extra(i, prev, rung):
        seg = segments.get(i)
        if seg is None:
            return None
        rep = limit_hits.setdefault(i, {})
        return movl.edge_matrix(robot, seg, prev.q, prev.branch, rung.q, rung.branch, prof.joint_weights,
                                prof.motion, rep)

    sel = select(robot, cands, prof, q_start, fj, edge_extra=extra if segments else None)
    if sel.status == "infeasible":
        i = sel.failed[0][0]
        if i in segments:
            stops = dict(segments[i].stops)
            for k, v in limit_hits.get(i, {}).items():
                stops.setdefault(k, v)
            detail = "; ".join(f"{kinematics.BRANCH_LABELS[k].short}: {why} at {d:.1f} mm" for k, (why, d) in sorted(stops.items()))
            sel.failed = [(i, f"waypoints[{i}]: the linear move from {'the start' if i == 0 else f'waypoints[{i - 1}]'} "
                              f"cannot keep a configuration ({detail or 'no branch arrives at a candidate'})")]
    return SelectionReport(job=job, robot=robot, profile=prof, T_base_tcp=T, q_start=q_start, candidates=cands,
                           selection=sel, segments=segments)


def time_selection(rep: SelectionReport, mode: str = "ptp", dt: float | None = None, blend: str = "heuristic"):
    """The time law of a selected job (:func:`planner.timing.time_path`, verified). The job's
    ``fj`` / ``pl`` per waypoint, and for ``mode = "fixed"`` its ``duration_s`` (every waypoint)."""
    from .timing import DEFAULT_DT, time_path
    if rep.selection.status != "ok":
        raise JobError([("waypoints", f"nothing to time: the selection is {rep.selection.status}")])
    wps = rep.job.waypoints
    fj = np.array([w.fj for w in wps], dtype=float)
    pl = np.array([w.pl for w in wps], dtype=int)
    durations = None
    if mode == "fixed":
        missing = [i for i, w in enumerate(wps) if w.duration_s is None]
        if missing:
            raise JobError([(f"waypoints[{i}].duration_s", "the fixed time law needs a duration for every move")
                            for i in missing])
        durations = np.array([w.duration_s for w in wps], dtype=float)
    q_path = np.vstack([rep.q_start, rep.selection.q])
    return time_path(rep.robot, q_path, fj, pl, mode=mode, dt=dt or DEFAULT_DT, durations=durations, blend=blend)


@dataclass
class Plan:
    """A planned job: the selection, its time law and the robot program (no I/O was done)."""

    selection: SelectionReport
    trajectory: object
    program_text: str
    dialect: str
    program_file: str
    stage_seconds: dict


def plan(job: Job, *, profile: str | None = None, mode: str = "ptp", dialect: str = "syntec",
         dt: float | None = None, blend: str = "heuristic", return_home_fj: float | None = None,
         on_stage: Callable[[str], None] | None = None) -> Plan:
    """The whole pipeline without I/O: targets, candidates, selection, time law, program.

    ``on_stage(name)`` is called as each stage starts (``select``, ``timing``, ``program``): the
    CLI's progress bar and the service's job progress."""
    import time

    from .post import emit_checked, get_dialect
    from .post.program import program_from_selection
    stage = on_stage or (lambda _name: None)
    stages = {}
    stage("select")
    t0 = time.perf_counter()
    rep = run_selection(job, profile)
    stages["select"] = time.perf_counter() - t0
    if rep.selection.status != "ok":
        raise JobError([("waypoints", "; ".join(r for _, r in rep.selection.failed))])
    stage("timing")
    t0 = time.perf_counter()
    traj = time_selection(rep, mode, dt, blend)
    stages["timing"] = time.perf_counter() - t0
    stage("program")
    t0 = time.perf_counter()
    d = get_dialect(dialect)
    rh = job.return_home
    fj_home = return_home_fj if return_home_fj is not None else (rh.fj if rh is not None else None)
    text = emit_checked(d, program_from_selection(rep, return_home_fj=fj_home,
                                                  return_home_pl=rh.pl if rh is not None else 10))
    stages["program"] = time.perf_counter() - t0
    return Plan(selection=rep, trajectory=traj, program_text=text, dialect=dialect,
                program_file=f"program.{d.extension}", stage_seconds=stages)


def write_outputs(p: Plan, out_dir, *, png: bool = True, mcap: bool = True, csv: bool = True,
                  durable: bool = False) -> list:
    """Write every output into ``out_dir`` atomically: all files are built in a temporary
    directory beside it first, then renamed into place; on any error nothing is left behind.
    ``durable`` also flushes the files and the folders to the disk (fsync) before returning, for
    a caller that then reports them as done (the service). Returns the written paths."""
    import os
    import shutil
    import tempfile
    from pathlib import Path

    from . import export
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    from .atomic import current_umask, fsync_path
    os.chmod(tmp, 0o777 & ~current_umask())   # mkdtemp makes 0700
    try:
        (tmp / p.program_file).write_text(p.program_text)
        if csv:
            (tmp / "trajectory.csv").write_text(export.trajectory_csv(p.selection.robot, p.trajectory))
        if mcap:
            from .record import write_mcap
            write_mcap(tmp / "trajectory.mcap", p.selection.robot, p.trajectory, job=p.selection.job,
                       T_targets=p.selection.T_base_tcp, summary={"cycle_time_s": p.trajectory.duration,
                                                                  "profile": p.selection.profile.name})
        if png:
            from .plots import joints_png
            joints_png(p, tmp / "joints.png")
        (tmp / "plan.json").write_text(export.plan_json(p))
        names = sorted(x.name for x in tmp.iterdir())
        if durable:
            for n in names:
                fsync_path(tmp / n)
        if not out.exists():
            os.replace(tmp, out)          # one rename: the whole set appears at once
        else:
            for n in names:
                os.replace(tmp / n, out / n)
            shutil.rmtree(tmp, ignore_errors=True)
        if durable:
            fsync_path(out)
            fsync_path(out.parent)
        return [out / n for n in names]
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
