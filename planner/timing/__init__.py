"""Time laws: a selected joint sequence -> a time-stamped trajectory inside the robot's limits.

``time_path`` is the one entry point; every trajectory it returns has passed
:func:`planner.timing.verify.verify` (a violation is an error, never a silent clip).

Modes: ``ptp`` (ruckig, phase-synchronised MOVJ, :mod:`.ptp`), ``smooth`` (toppra along a
spline through the waypoints, velocity/acceleration/torque limits, :mod:`.smooth`), ``fixed``
(user durations, quintic, :mod:`.fixed`).
"""

from __future__ import annotations

import numpy as np

from ..errors import TimingError
from ..registry import MODES
from .trajectory import Trajectory
from .verify import TrajectoryViolation, verify

DEFAULT_DT = 0.004
#: the control periods a plan may be sampled at, s: 0.1 ms (finer than any robot controller's
#: interpolation cycle: UR 2 ms, ABB 4 ms, Fanuc 8 ms, KUKA 12 ms) to 100 ms (a coarse preview)
DT_RANGE_S = (1e-4, 0.1)


def time_path(robot, q_path, fj, pl, *, mode: str = "ptp", dt: float = DEFAULT_DT, durations=None,
              blend: str = "heuristic", lines=None, corners=None, cell=None, moves=None) -> Trajectory:
    """Time the joint path ``q_path`` and verify it (:func:`_time_path` says how), then, with a
    ``cell`` (:class:`planner.cell.Cell`), check its samples against the cell
    (:func:`planner.cell.trajectory.first_hit`: at the samples and between them): a move whose
    blend cuts a corner into an obstacle (or the arm into itself) is timed again with exact stops
    (PL 0) at its blended ends, and a note says so (``Trajectory.pl`` is what the program states).
    A move that comes too close between two stops, or in ``smooth`` mode (one spline, no stops
    to add), is a :class:`~planner.errors.PlanningError` naming the move and the pair.
    ``moves``: what each move goes to, for the messages (default ``waypoints[i]``)."""
    traj = _time_path(robot, q_path, fj, pl, mode=mode, dt=dt, durations=durations, blend=blend, lines=lines,
                      corners=corners)
    if cell is None:
        return traj
    import dataclasses

    from ..cell.trajectory import first_hit
    from ..errors import PlanningError
    names = list(moves) if moves is not None else [f"waypoints[{i}]" for i in range(len(q_path) - 1)]
    pl_now = np.array(traj.pl if len(traj.pl) else pl, dtype=int)
    corners = dict(traj.corners)
    notes = []
    while True:
        hit = first_hit(cell, traj.q)
        if hit is None:
            break
        ends = np.concatenate([[0.0], np.cumsum(traj.durations)])
        i = int(np.clip(np.searchsorted(ends, traj.t[hit.sample], side="right") - 1, 0, len(traj.durations) - 1))
        where = f"the move into {names[i]} at t = {traj.t[hit.sample]:.3f} s"
        if mode == "smooth":
            raise PlanningError(f"the cell: {where}: {hit.describe()} (clearance {cell.clearance * 1e3:g} mm): the "
                                f"smooth time law's spline leaves the straight moves the selection proved clear; "
                                f"use mode 'ptp'")
        blended = [w for w in (i - 1, i) if 0 <= w < len(pl_now) and pl_now[w] > 0]
        if not blended:
            raise PlanningError(f"the cell: {where}: {hit.describe()} (clearance {cell.clearance * 1e3:g} mm) between "
                                f"two exact stops")
        for w in blended:
            pl_now[w] = 0
            corners.pop(w, None)
            notes.append(f"{names[w]}: PL becomes an exact stop (PL0): the blended path of {where} would bring "
                         f"{hit.describe()} (clearance {cell.clearance * 1e3:g} mm)")
        traj = _time_path(robot, q_path, fj, pl_now, mode=mode, dt=dt, durations=durations, blend=blend, lines=lines,
                          corners=corners)
    if notes:
        traj = dataclasses.replace(traj, notes=notes + list(traj.notes))
    return traj


def _time_path(robot, q_path, fj, pl, *, mode: str = "ptp", dt: float = DEFAULT_DT, durations=None,
               blend: str = "heuristic", lines=None, corners=None) -> Trajectory:
    """Time the joint path ``q_path`` (start + W waypoints, (W + 1, 6) rad, controller joints).

    Parameters
    ----------
    fj, pl : (W,)
        Joint feed (percent) and blending level of each move (into waypoint i). A linear move
        does not use its ``fj`` (its speed is its feed, its joints may use their full limits).
    mode : "ptp" | "smooth" | "fixed"
    dt : float
        Control period, s (default 4 ms).
    durations : (W,), for ``fixed``
        Duration of each move, s.
    blend : "heuristic" | "optimal", for ``ptp``
        How the passing velocities of ``pl > 0`` waypoints are chosen.
    lines : dict, optional
        Move index -> :class:`.linear.LinePath`: the linear moves (MOVL), timed along their
        Cartesian line at their feed (:mod:`.linear`) and verified on it.
    corners : dict, optional, for ``ptp``
        Waypoint index -> zone radius (m) of the corners between two linear moves that blend
        (:mod:`.blend`). A blended trajectory that the verifier rejects is timed again with
        those corners as exact stops (``Trajectory.pl`` and a note say so).
    """
    q_path = np.asarray(q_path, dtype=float)
    if q_path.ndim != 2 or q_path.shape[1] != 6 or len(q_path) < 2:
        raise TimingError(f"q_path: expected (W + 1, 6) joints with W >= 1, got shape {q_path.shape}")
    lo, hi = DT_RANGE_S
    number = isinstance(dt, (int, float, np.floating)) and not isinstance(dt, bool)
    if not number or not lo <= dt <= hi:
        got = f"{dt * 1e3:g} ms" if number else repr(dt)
        raise TimingError(f"dt: expected a control period of {lo * 1e3:g} to {hi * 1e3:g} ms, got {got}")
    lines = dict(lines or {})
    fj_used = np.array(fj, dtype=float)
    for i in lines:
        fj_used[i] = 100.0          # a linear move's joints: the robot's own limits
    if mode == "ptp":
        from .ptp import time_ptp
        corners = dict(corners or {})
        dropped = []
        traj = time_ptp(robot, q_path, fj, pl, dt, blend, lines=lines, corners=corners)
        while traj.corners:
            try:
                verify(robot, traj, q_path, fj_used, np.array(traj.pl), lines=lines, corners=traj.corners)
                break
            except TrajectoryViolation as exc:     # keep the plan safe: the corner it happened at stops
                bad = [c for c in traj.corners if exc.move in (c, c + 1)] or list(traj.corners)
                for c in bad:
                    corners.pop(c, None)
                dropped += [f"waypoints[{c}]: the blended corner did not verify ({exc}): an exact stop" for c in bad]
                traj = time_ptp(robot, q_path, fj, pl, dt, blend, lines=lines, corners=corners)
        if dropped:
            import dataclasses
            traj = dataclasses.replace(traj, notes=dropped + traj.notes)
        if traj.corners:                      # verified in the loop
            return traj
        pl_used = np.array(traj.pl)
    elif mode == "smooth":
        if lines:
            from ..errors import JobError
            raise JobError([(f"waypoints[{i}].motion", "the smooth time law is one joint-space spline through every "
                             "waypoint and cannot keep a linear move on its line: use mode 'ptp' (or 'fixed')")
                            for i in sorted(lines)])
        from .smooth import time_smooth
        fj_used = np.full(len(q_path) - 1, float(np.min(fj)))
        pl_used = np.full(len(q_path) - 1, 100)        # a smooth path passes its waypoints
        inv = None
        if robot.max_torque is not None and getattr(robot, "inertia", None) is not None:
            from .dynamics import InverseDynamics
            inv = InverseDynamics(robot)
        traj = time_smooth(robot, q_path, fj, dt, torque=inv is not None,
                           verify_fn=lambda tr: verify(robot, tr, q_path, fj_used, pl_used, torque=inv))
        return traj
    elif mode == "fixed":
        from .fixed import time_fixed
        if durations is None:
            raise TimingError("durations: the fixed mode needs one duration per move (s)")
        traj = time_fixed(robot, q_path, durations, dt, lines=lines)
        pl_used = np.zeros(len(q_path) - 1, dtype=int)   # quintic moves stop at every waypoint
    else:
        raise TimingError(f"mode: expected one of {', '.join(MODES)}, got {mode!r}")
    verify(robot, traj, q_path, fj_used, pl_used, lines=lines)
    return traj


__all__ = ["time_path", "Trajectory", "TimingError", "TrajectoryViolation", "verify", "MODES"]
