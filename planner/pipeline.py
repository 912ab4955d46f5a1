"""The pipeline: job -> targets -> candidates -> selection [-> timing -> outputs].

Pure functions, no I/O: the wiring of the stages. The CLI and the service are thin shells over
these; :func:`planner.outputs.files.write_outputs` writes a plan's files.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

import kinematics

from .selection import candidates as cand_mod
from .selection import movl
from .errors import JobError
from .gcpause import collector_paused
from .job import Job, resolve_robot, start_joints, targets, unit_warnings
from .model import Plan, SelectionReport
from .registry import DEFAULT_MODE, MODES, PROGRAM_TIMINGS
from .selection.select import Selection, select
from .selection.weights import Profile, get_profile
from .cell import cell_active

DEFAULT_PROFILE = "paper"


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


def run_selection(job: Job, profile: str | Profile | None = None, dt: float | None = None) -> SelectionReport:
    """Targets, candidates and the optimal configuration sequence of a job, its approach and
    retract moves expanded into waypoints first (:func:`planner.approach.expand`; the report's
    ``job`` is the expanded one, ``source_job`` the user's). What the stages say of an expanded
    waypoint (errors, failures, warnings) names the user's: ``waypoints[2] (approach of 'pick')``.
    ``dt``: the control period the plan is timed at (default 4 ms), which the ``cycle-time``
    profile's move durations are whole multiples of."""
    from .approach import Restater, expand, restated
    expanded, origin = expand(job)
    if expanded is job:
        return _run_selection(job, profile, dt)
    say = Restater(job, expanded, origin)
    with restated(say):
        rep = _run_selection(expanded, profile, dt)
    sel = rep.selection
    sel.failed = [(i, say.text(r)) for i, r in sel.failed]
    sel.warnings = [say.text(w) for w in sel.warnings]
    rep.source_job, rep.origin = job, origin
    return rep


def _run_selection(job: Job, profile: str | Profile | None = None, dt: float | None = None) -> SelectionReport:
    robot = resolve_robot(job)
    prof = profile if isinstance(profile, Profile) else get_profile(profile or job.profile or DEFAULT_PROFILE, job.weights)
    q_start = start_joints(job, robot)
    T, has_rot = targets(job)
    _check_movl(job, has_rot)
    cands = cand_mod.build(job, robot, T, has_rot, q_start)
    cell = cell_report = node_dist = None
    if cell_active(job):
        from .cell import build_cell
        from .selection import collision
        cell = build_cell(job, robot)
        collision.check_start(job, cell, q_start)
        cands, cell_report, node_dist = collision.filter_candidates(job, cell, cands, prof)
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

    edge_extra = extra if segments else None
    if prof.cycle_time > 0 and not cands.failed:
        from .selection.cycle_time import cycle_time_term
        edge_extra = cycle_time_term(job, robot, prof, q_start, T, fj, segments, dt, edge_extra)
    if cell is not None and cell_report is not None and node_dist is not None:
        from .selection.collision import select_in_cell
        sel = select_in_cell(job, robot, cell, cands, prof, q_start, fj, segments, edge_extra,
                             node_dist, cell_report, home=q_start if job.return_home is not None else None)
        sel.warnings = list(cell_report.notes) + list(sel.warnings)
    else:
        sel = select(robot, cands, prof, q_start, fj, edge_extra=edge_extra)
    sel.warnings = unit_warnings(job) + list(sel.warnings)
    if sel.status == "infeasible" and not (cell_report is not None and cell_report.refused.get(sel.failed[0][0])):
        i = sel.failed[0][0]
        if i in segments:
            stops = dict(segments[i].stops)
            for k, v in limit_hits.get(i, {}).items():
                stops.setdefault(k, v)
            detail = "; ".join(f"{segments[i].label(k).short}: {why} at {d:.1f} mm" for k, (why, d) in sorted(stops.items()))
            sel.failed = [(i, f"waypoints[{i}]: the linear move from {'the start' if i == 0 else f'waypoints[{i - 1}]'} "
                              f"cannot keep a configuration ({detail or 'no branch arrives at a candidate'})")]
    return SelectionReport(job=job, robot=robot, profile=prof, T_base_tcp=T, q_start=q_start, candidates=cands,
                           selection=sel, segments=segments, cell=cell, cell_report=cell_report)


@dataclass(frozen=True)
class MoveSettings:
    """How each move is timed and programmed, from the job and the robot: the linear feeds
    (waypoint index -> mm/s), the blending levels (W,) after :func:`planner.timing.limits.effective_pl`,
    the blended corners between linear moves, and what changed with respect to the job (warnings for the plan)."""

    feeds_mm_s: dict
    pl: np.ndarray
    warnings: tuple
    corners: dict              # waypoint index -> blend zone radius (m) of the blended linear corners


def move_settings(rep: SelectionReport, dialect: str | None = None) -> MoveSettings:
    """:func:`_move_settings`, its errors in the user's words (planner/approach.py); its warnings
    stay in the indices of ``rep.job`` (:func:`time_selection`'s notes restate them)."""
    from .approach import restated, restater
    with restated(restater(rep)):
        return _move_settings(rep, dialect)


def _move_settings(rep: SelectionReport, dialect: str | None = None) -> MoveSettings:
    """Feeds and blending levels of a selected job (:class:`MoveSettings`). A linear feed
    above the robot's max TCP speed is an error naming the waypoint, unless the job says
    ``clamp_feed = true`` (then it is lowered to the maximum, with a warning). A corner between
    two linear moves with PL > 0 blends when the ``dialect``'s PL is a distance
    (``Dialect.linear_blend``), with a zone of PL mm; else it is an exact stop."""
    from .timing.limits import effective_pl
    job, robot = rep.job, rep.robot
    cart = getattr(robot, "cartesian", None)
    feeds, warnings, errs = {}, [], []
    i: int | np.integer    # a waypoint index: from enumerate, then from np.flatnonzero
    for i, wp in enumerate(job.waypoints):
        if wp.motion != "movl":
            continue
        fl = float(wp.fl_mm_s if wp.fl_mm_s is not None else job.fl_mm_s)
        field = f"waypoints[{i}].fl_mm_s" if wp.fl_mm_s is not None else "fl_mm_s"
        if cart is None:              # (the time law says that it cannot time the move)
            feeds[i] = fl
            continue
        vmax = cart.max_speed * 1e3
        if fl > vmax * (1 + 1e-12):
            if not job.clamp_feed:
                errs.append((field, f"{fl:g} mm/s is above the max TCP speed of {robot.name} ({vmax:g} mm/s) at "
                                    f"waypoints[{i}]; lower it, or set clamp_feed = true"))
                continue
            warnings.append(f"waypoints[{i}]: feed {fl:g} mm/s lowered to the max TCP speed {vmax:g} mm/s (clamp_feed)")
            fl = vmax
        feeds[i] = fl
    if errs:
        raise JobError(errs)
    pl_job = np.array([wp.pl for wp in job.waypoints], dtype=int)
    distance = False
    if dialect is not None:
        from .post import get_dialect
        distance = get_dialect(dialect).linear_blend == "distance"
    corners = {i: pl_job[i] / 1000.0 for i in feeds if i + 1 in feeds and pl_job[i] > 0 and distance}
    pl = effective_pl(pl_job, feeds.keys(), corners)
    for i in np.flatnonzero(pl != pl_job):
        nxt = "it" if job.waypoints[i].motion == "movl" else f"waypoints[{i + 1}]"
        why = ("the dialect's PL for linear moves is not a blend distance" if i in feeds and i + 1 in feeds
               else "a joint move does not blend with a linear one")
        warnings.append(f"waypoints[{i}]: PL{pl_job[i]} becomes an exact stop (PL0) in the trajectory and the program: "
                        f"{nxt} is a linear move, which starts and ends at rest ({why})")
    return MoveSettings(feeds_mm_s=feeds, pl=pl, warnings=tuple(warnings), corners=corners)


def linear_paths(rep: SelectionReport, feeds_mm_s: dict) -> dict:
    """The programmed line of every linear move with the IK samples of its chosen branch
    (move index -> :class:`planner.timing.linear.LinePath`)."""
    from .timing.linear import LinePath
    sel = rep.selection
    out = {}
    for i, seg in rep.segments.items():
        q_prev = rep.q_start if i == 0 else sel.q[i - 1]
        followed = seg.path_from(q_prev, int(sel.branch[i]))
        if followed is None:           # the selection only takes moves whose path exists
            raise RuntimeError(f"waypoints[{i}]: no followed path starts at the selected configuration")
        k, Q = followed
        Q[-1] = sel.q[i]               # the selection's own end (it arrives to 1e-6 rad, movl.ARRIVE_TOL_RAD)
        T0 = kinematics.fk(rep.robot, rep.q_start) if i == 0 else rep.T_base_tcp[i - 1]
        out[i] = LinePath(T0=T0, T1=rep.T_base_tcp[i], q=Q, branch=k, feed=feeds_mm_s[i] / 1000.0, waypoint=i)
    return out


def time_selection(rep: SelectionReport, mode: str = "ptp", dt: float | None = None, blend: str = "heuristic",
                   return_home_fj: float | None = None, return_home_pl: int = 10, dialect: str | None = None,
                   settings: MoveSettings | None = None):
    """:func:`_time_selection`, in the user's words where the job was expanded (planner/approach.py):
    its errors, its notes and the names of its moves."""
    import dataclasses

    from .approach import restated, restater
    say = restater(rep)
    with restated(say):
        traj = _time_selection(rep, mode, dt, blend, return_home_fj, return_home_pl, dialect, settings)
    if say is None:
        return traj
    return dataclasses.replace(traj, notes=[say.text(n) for n in traj.notes], moves=tuple(say.text(m) for m in traj.moves))


def _time_selection(rep: SelectionReport, mode: str = "ptp", dt: float | None = None, blend: str = "heuristic",
                    return_home_fj: float | None = None, return_home_pl: int = 10, dialect: str | None = None,
                    settings: MoveSettings | None = None):
    """The time law of a selected job (:func:`planner.timing.time_path`, verified): every move
    of its program. The job's ``fj`` / ``pl`` per waypoint (PL as :func:`move_settings`
    makes it), the linear moves along their line at their feed, and for ``mode = "fixed"``
    its ``duration_s`` (every waypoint). ``return_home_fj``: the program's return to the start
    configuration is the last move (above 100 % it is timed at the arm's limits; a note says
    so; in ``fixed`` mode it takes the shortest duration the limits allow). ``dialect``: the
    program's, for what its PL means at corners between linear moves (:func:`move_settings`;
    ``settings``: its result, when the caller has it)."""
    import dataclasses

    from .post.program import return_home_move, return_home_target
    from .timing import DEFAULT_DT, time_path
    if rep.selection.status != "ok":
        raise JobError([("waypoints", f"nothing to time: the selection is {rep.selection.status}")])
    wps = rep.job.waypoints
    settings = settings or move_settings(rep, dialect)
    fj = np.array([w.fj for w in wps], dtype=float)
    pl = settings.pl
    durations = None
    if mode == "fixed":
        missing = [i for i, w in enumerate(wps) if w.duration_s is None]
        if missing:
            raise JobError([(f"waypoints[{i}].duration_s", "the fixed time law needs a duration for every move")
                            for i in missing])
        durations = np.array([w.duration_s for w in wps], dtype=float)
    q_path = np.vstack([rep.q_start, rep.selection.q])
    names = [f"waypoints[{i}]" for i in range(len(wps))]
    notes = []
    home = return_home_move(rep, return_home_fj, return_home_pl) if return_home_fj is not None else None
    if home is not None:
        q_path = np.vstack([q_path, return_home_target(rep, home)])
        fj = np.append(fj, min(home.fj, 100.0))
        pl = np.append(pl, 0)
        names.append("return home")
        if home.fj > 100.0:
            notes.append(f"return home: FJ{home.fj:g} is above 100 % of the arm's joint speeds: timed at the arm's "
                         f"own limits (100 %)")
        if durations is not None:
            from .timing.fixed import min_durations
            durations = np.append(durations, min_durations(rep.robot, q_path[-2:], fj[-1:]))
            notes.append("return home: the fixed time law gives it the shortest duration the limits allow")
    traj = time_path(rep.robot, q_path, fj, pl, mode=mode, dt=DEFAULT_DT if dt is None else dt, durations=durations, blend=blend,
                     lines=linear_paths(rep, settings.feeds_mm_s), corners=settings.corners, cell=rep.cell, moves=names)
    return dataclasses.replace(traj, notes=list(settings.warnings) + notes + list(traj.notes), moves=tuple(names))


def check_plannable(job: Job, dialect: str | None = None):
    """What the job's robot and the dialect decide alone, before any work (the CLI's ``plan``
    and the service's ``/v1/plan``, ``/v1/jobs`` and ``/v1/compare-weights`` alike): a
    ``kinematics.ChainError`` with :func:`kinematics.ik.no_solver_reason` when no IK solver handles
    the robot, a :class:`planner.post.PostError` for an unknown ``dialect`` or one that cannot
    program the robot's solver class (:meth:`planner.post.Dialect.refusal`: its configuration
    data is defined on other geometry). ``dialect`` None: the robot only. Returns the robot."""
    from kinematics.ik import no_solver_reason
    robot = resolve_robot(job)
    why = no_solver_reason(robot)
    if why is not None:
        raise kinematics.ChainError(why)
    if dialect is not None:
        from .post import get_dialect
        get_dialect(dialect).check_robot(robot)
    return robot


@collector_paused()     # no cyclic GC inside a plan: 10-15% of a 10,000-waypoint one's time (planner.gcpause)
def plan(job: Job, *, profile: str | None = None, mode: str = "ptp", dialect: str = "syntec",
         dt: float | None = None, blend: str = "heuristic", return_home_fj: float | None = None,
         on_stage: Callable[[str], None] | None = None, program_timing: str = "feeds") -> Plan:
    """The whole pipeline without I/O: targets, candidates, selection, time law, program.

    ``on_stage(name)`` is called as each stage starts (``select``, ``timing``, ``program``): the
    CLI's progress bar and the service's job progress. ``program_timing``: ``"feeds"`` (the
    program states the moves' feeds, and the controller's own profiles time them) or ``"plan"``
    (where the language can state a move's duration, ``Dialect.states_durations``, each move
    carries the trajectory's, so the controller's cycle is the plan's; elsewhere the feeds stay
    and a note says so)."""
    import dataclasses
    import time

    from .post import emit_checked_files, get_dialect
    from .post.program import program_from_selection
    if program_timing not in PROGRAM_TIMINGS:
        raise JobError([("timing", f"expected one of {', '.join(PROGRAM_TIMINGS)}, got {program_timing!r}")])
    check_plannable(job, dialect)      # a robot no solver handles, a dialect that cannot program it: before the work
    stage = on_stage or (lambda _name: None)
    stages = {}
    created_ns = time.time_ns()
    stage("select")
    t0 = time.perf_counter()
    rep = run_selection(job, profile, dt)
    stages["select"] = time.perf_counter() - t0
    if rep.selection.status != "ok":
        raise JobError([("waypoints", "; ".join(r for _, r in rep.selection.failed))])
    _release_candidates(rep)
    rh = job.return_home
    fj_home = return_home_fj if return_home_fj is not None else (rh.fj if rh is not None else None)
    pl_home = rh.pl if rh is not None else 10
    d = get_dialect(dialect)
    if fj_home is not None and fj_home > d.max_fj_percent:
        given = "--return-home-fj" if return_home_fj is not None else "the job's [return_home] fj"
        raise JobError([("return_home.fj", f"FJ{fj_home:g} ({given}) is above what a {dialect} joint move can state "
                         f"(at most {d.max_fj_percent:g} percent): plan with --return-home-fj {d.max_fj_percent:g} "
                         f"(sixr plan) or set fj = {d.max_fj_percent:g} under [return_home] in the job")])
    stage("timing")
    t0 = time.perf_counter()
    settings = move_settings(rep, dialect)
    traj = time_selection(rep, mode, dt, blend, return_home_fj=fj_home, return_home_pl=pl_home, dialect=dialect,
                          settings=settings)
    stages["timing"] = time.perf_counter() - t0
    if _large(rep):     # what the time law freed: before the program stage's many small objects
        _trim_heap()
    stage("program")
    t0 = time.perf_counter()
    W = len(rep.job.waypoints)     # the expanded job's (approach and retract moves included)
    pl = traj.pl[:W] if len(traj.pl) >= W else settings.pl     # as timed (a blend that did not verify stops)
    program = program_from_selection(rep, return_home_fj=fj_home, return_home_pl=pl_home,
                                     feeds_mm_s=settings.feeds_mm_s, pl=pl, final_stop=d.final_exact_stop)
    if program_timing == "plan":
        if len(program.moves) != len(traj.durations):     # one move of the trajectory per program move
            raise RuntimeError(f"plan: {len(program.moves)} program moves but {len(traj.durations)} timed moves")
        if d.states_durations:
            program = dataclasses.replace(program, moves=[dataclasses.replace(m, duration_s=float(t))
                                                          for m, t in zip(program.moves, traj.durations)])
        else:
            traj = dataclasses.replace(traj, notes=list(traj.notes) + [
                f"timing plan: {dialect} programs cannot state a move's duration; the feeds stay, and the "
                f"controller's own speed profiles time the moves"])
    files = emit_checked_files(d, program)
    stages["program"] = time.perf_counter() - t0
    stem = d.file_stem(job.name)
    return Plan(selection=rep, trajectory=traj, dialect=dialect, stage_seconds=stages, created_ns=created_ns,
                program_files={f"{stem}.{ext}": text for ext, text in files.items()})


#: candidates of a plan (all rungs together) from which :func:`_release_candidates` gives the heap
#: space they leave back to the system: below it the heap walk (0.2-0.7 ms measured at 10-1,000
#: waypoints) costs more than the few MB it returns; at 10,000 waypoints (376,000 candidates) 3.4 ms
TRIM_CANDIDATES = 50_000


def _release_candidates(rep: SelectionReport) -> None:
    """Drop the candidates of a report whose path is chosen, before the time law allocates its
    samples (issue 17: 48 of the 131 MB a 10,000-waypoint plan held): what the later stages and
    the outputs read of them is in the selection (``branch``, ``sin_theta5``, ``candidate_counts``).

    Freed, most of that memory stays with the process: the allocator keeps the holes the
    candidates and the selection's temporaries leave in its heap (30 MB at 10,000 waypoints), and
    the samples, a few arrays of megabytes each, mostly do not fit them. So a large plan then
    gives those free pages back to the system (:func:`_trim_heap`). Measured (plan() of the
    10,000-waypoint grid job, peak RSS growth, fresh processes under five different heap
    histories): without it 109-114 MB, and 110-127 MB with the time law as of 9842b27 (as its large
    arrays happened to reuse the holes or not); with it 108-111 and 111-112 MB."""
    rep.candidates = None
    if _large(rep):
        _trim_heap()


def _large(rep: SelectionReport) -> bool:
    """A plan large enough that its stages give the heap space they free back to the system
    (:data:`TRIM_CANDIDATES`): after the selection (:func:`_release_candidates`) and after the
    time law, whose freed temporaries (the ruckig pass's, the sampling's and the verifier's
    chunks) otherwise stay with the process under the program stage's allocations. Measured
    (plan() of the 10,000-waypoint grid job, peak RSS growth, fresh processes): 105.6-108.4 MB
    without the second trim (the program stage's 10,000 moves, text and parse-back on top of
    them), 99.4-99.6 MB with it, the time law's own peak (its samples and the verifier)."""
    return int(rep.selection.candidate_counts.sum()) >= TRIM_CANDIDATES


def _trim_heap() -> None:
    """glibc's ``malloc_trim(0)``: the free pages of the heap go back to the system (the memory
    in use is not touched). Elsewhere (another C library, another system) nothing."""
    import sys
    if not sys.platform.startswith("linux"):
        return
    import ctypes              # (numpy has imported it already)
    try:
        trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return
    trim(0)


def warm_up(modes=(DEFAULT_MODE,)) -> None:
    """Import what planning needs, so that a long-lived process pays for it once rather than in
    its first plan (the service's workers): the postprocessors, and the module of each time law
    in ``modes`` (:data:`planner.registry.MODES`; ``smooth``'s toppra and ``optimal`` blends'
    casadi still load on first use)."""
    import importlib
    for mode in modes:
        if mode not in MODES:
            raise ValueError(f"modes: {mode!r} is not a time law (known: {', '.join(MODES)})")
    importlib.import_module(f"{__package__}.post")
    for mode in modes:
        importlib.import_module(f"{__package__}.timing.{mode}")
