"""Selection by the real cycle time: the ``cycle-time`` profile's edge cost is the duration of
the move itself under the time law that will time it, not a proxy.

For a joint move (MOVJ) from candidate ``a`` to candidate ``b`` at the move's FJ, the cost is
the duration of the rest-to-rest ruckig move :func:`planner.timing.ptp.ruckig_segment` computes
(phase-synchronised, stretched to whole control periods ``dt``); for a linear move (MOVL) it is
the duration of the linear time law (:func:`planner.timing.linear.time_linear`) along the joint
path that start candidate's branch follows (a linear move's joint path, hence its duration, is
fixed by its start: :meth:`planner.selection.movl.Segment.path_from`; the end candidates it
cannot reach are refused by the MOVL term already). With the job's ``[return_home]`` the move
from each last candidate back to the start configuration (at ``min(fj, 100)``, as
:func:`planner.pipeline.time_selection` times it) is added to the last move's cost, so the
total is the whole program's. The DP (:func:`planner.selection.select.select`) then finds,
exactly, the sequence whose summed durations is least.

What it minimises is the **rest-to-rest** cycle: the sum of the moves' durations when every
waypoint is an exact stop (PL 0). A job with PL > 0 blends through waypoints, and its planned
trajectory (:func:`planner.pipeline.plan`) is shorter than that sum by what the blends save; the
profile does not model the blends (their passing velocities depend on the neighbouring moves,
which a move-by-move cost cannot see), so it is optimal for the stop-at-every-waypoint cycle
and a close, not a proven, optimum of the blended one. ``experiments/compare_cycle_time.py``
reports both.

How the durations are computed (:func:`stop_duration_matrix`): ruckig's rest-to-rest duration
is the largest of the joints' own time-optimal rest-to-rest times (phase synchronisation scales
the limiting joint's profile to the others; where that would break a limit, ruckig falls back to
time synchronisation at the same duration), and a joint's time-optimal
rest-to-rest time under velocity, acceleration and jerk limits (v, a, j) over a distance d has
a closed form (:func:`joint_stop_times`), evaluated once per pair of distinct joint values (a
rung's 2*pi variants repeat each joint's few values). It matched ruckig's continuous duration
to 5e-16 relative (1e-14 s) on 60,000 random moves of four robots at three feeds
(tests/selection/test_cycle_time.py checks 18,000 on every run). The closed form fills the
whole (Kb, Ka) matrix vectorised; the whole-period stretch ``ceil(T / dt - 1e-9)``
(:func:`planner.timing.ptp.ruckig_segment`) is then exact except for a move whose continuous
duration lies within rounding (:data:`BOUNDARY_REL`) of where the period count changes, which
is timed by ruckig itself (:func:`_stop_durations`), as is a move of at most one period (ruckig
times a move of 1e-15 rad or less as zero; :func:`planner.timing.stop_time.tiny_moves`). The closed
form and its constants live in :mod:`planner.timing.stop_time` (the ptp law's passing velocities
use them too). ``method="ruckig"`` times every pair with
ruckig (Ka x Kb calls per move): the reference, tested equal to the closed form bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..timing.stop_time import BOUNDARY_REL, CEIL_SLACK, joint_stop_times, tiny_moves

METHODS = ("closed-form", "ruckig")


def _limits(robot, fj: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    from ..timing.limits import move_limits
    lim = move_limits(robot, float(fj))
    return lim.vel, lim.acc, lim.jerk


def _stop_durations(robot, q_from, q_to, fj, dt: float = 0.004) -> np.ndarray:
    """Durations (N,) s of the rest-to-rest moves ``q_from[n] -> q_to[n]`` ((N, 6) rad each) at
    joint feed ``fj`` (percent, a number or (N,)): :func:`planner.timing.ptp.stop_durations`
    with ``method="ruckig"`` (exactly ``ruckig_segment(...).duration``, one reused ruckig object per
    move, not the closed form: the reference), imported when needed."""
    from ..timing.ptp import stop_durations
    return stop_durations(robot, q_from, q_to, fj, dt, method="ruckig")


def _unique_columns(q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """``np.unique(q[:, j], return_inverse=True)`` for each column j of ``q`` (K, 6), the six in
    one sort: (sorted distinct values, index of each row's value among them)."""
    order = np.argsort(q, axis=0, kind="stable")
    srt = np.take_along_axis(q, order, axis=0)
    new = np.ones(srt.shape, dtype=bool)
    new[1:] = srt[1:] != srt[:-1]
    inv = np.empty(srt.shape, dtype=np.intp)
    np.put_along_axis(inv, order, np.cumsum(new, axis=0) - 1, axis=0)
    return [(srt[new[:, jt], jt], inv[:, jt]) for jt in range(q.shape[1])]


def stop_duration_matrix(robot, q_from: np.ndarray, q_to: np.ndarray, fj: float, dt: float,
                         method: str = "closed-form") -> np.ndarray:
    """Rest-to-rest durations (Kb, Ka) s of every move ``q_from[a] -> q_to[b]`` ((Ka, 6) and
    (Kb, 6) rad) at joint feed ``fj``: ``ruckig_segment(...).duration`` for each pair (module
    docstring). ``method``: ``"closed-form"`` (vectorised, ruckig only near a period boundary)
    or ``"ruckig"`` (one ruckig call per pair; the reference)."""
    qa = np.asarray(q_from, dtype=float)
    qb = np.asarray(q_to, dtype=float)
    Ka, Kb = len(qa), len(qb)
    if method == "ruckig":
        A = np.broadcast_to(qa[None], (Kb, Ka, 6)).reshape(-1, 6)
        B = np.broadcast_to(qb[:, None], (Kb, Ka, 6)).reshape(-1, 6)
        return _stop_durations(robot, A, B, fj, dt).reshape(Kb, Ka)
    if method != "closed-form":
        raise ValueError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    v, a, j = _limits(robot, fj)
    # A joint takes few distinct values in a rung (the 2*pi variants repeat them): each joint's
    # times over its distinct pairs of values, all joints in one call, stretched to whole periods
    # there (g below), then gathered into the (Kb, Ka) matrix joint by joint (never a (Kb, Ka, 6)
    # array). g is non-decreasing, so max_j g(T_j) = g(max_j T_j), bit for bit.
    uniq = list(zip(_unique_columns(qa), _unique_columns(qb)))
    d = np.concatenate([(ub[:, None] - ua[None, :]).ravel() for (ua, _), (ub, _) in uniq])
    sizes = [len(ua) * len(ub) for (ua, _), (ub, _) in uniq]
    t_all = joint_stop_times(d, np.repeat(v, sizes), np.repeat(a, sizes), np.repeat(j, sizes))
    x = t_all / dt - CEIL_SLACK
    k = np.ceil(x)
    g_all = np.where(k > 0, k * dt, t_all)          # ruckig_segment's stretch: k periods (a zero move: T)
    near_all = np.abs(x - np.rint(x)) < BOUNDARY_REL * np.abs(x) + 1e-12
    out = np.zeros((Kb, Ka))
    tables = []
    start = 0
    for ((ua, ia), (ub, ib)), n in zip(uniq, sizes):
        shape = (len(ub), len(ua))
        gj, nj = g_all[start:start + n].reshape(shape), near_all[start:start + n].reshape(shape)
        start += n
        tables.append((gj, nj, ia, ib))
        np.maximum(out, np.take(gj[ib], ia, axis=1), out=out)    # rows, then columns: 5x a 2-D fancy index
    # A joint whose duration is within rounding of a period change may round either way by one
    # period: where such a joint comes within a period of the move's maximum, ruckig decides.
    amb = tiny_moves(out, dt)             # a period or less: ruckig times the tiniest as zero
    for gj, nj, ia, ib in tables:
        if nj.any():
            m = np.take(nj[ib], ia, axis=1) & (np.take(gj[ib], ia, axis=1) > out - 1.5 * dt)
            amb |= m
    if amb.any():
        bb, aa = np.nonzero(amb)
        out[bb, aa] = _stop_durations(robot, qa[aa], qb[bb], fj, dt)
    return out


@dataclass
class CycleTimeTerm:
    """The ``cycle-time`` edge cost of one selection, as an ``edge_extra`` callback of
    :func:`planner.selection.select.select` (named ``cycle_time`` in the breakdown).

    ``fj`` (W,) percent per move; ``dt`` s; ``lines``: move index -> (segment, T_from, T_to,
    feed m/s) of the linear moves (:class:`planner.selection.movl.Segment`); ``home_fj``: the
    return home's FJ (None: no return home); ``inner``: an ``edge_extra`` this one adds to (the
    linear moves' term). ``weight`` scales the durations (the profile's ``cycle_time``)."""

    robot: Any
    q_start: np.ndarray
    fj: np.ndarray
    dt: float
    weight: float = 1.0
    lines: dict = field(default_factory=dict)
    home_fj: float | None = None
    last: int = -1
    inner: Callable[..., Any] | None = None
    method: str = "closed-form"
    _line_cache: dict = field(default_factory=dict)

    def __call__(self, i: int, prev, rung):
        out = {}
        if self.inner is not None:
            ex = self.inner(i, prev, rung)
            if isinstance(ex, dict):
                out.update(ex)
            elif ex is not None:
                out["movl"] = ex
        out["cycle_time"] = self.weight * self.durations(i, prev, rung)
        return out

    def durations(self, i: int, prev, rung) -> np.ndarray:
        """(Kb, Ka) s of move ``i`` from every candidate of ``prev`` to every one of ``rung``, the
        return home added on the last move."""
        if i in self.lines:
            M = np.repeat(self._line_durations(i, prev)[None, :], len(rung.q), axis=0)
        else:
            M = stop_duration_matrix(self.robot, prev.q, rung.q, float(self.fj[i]), self.dt, self.method)
        if i == self.last and self.home_fj is not None:
            home = stop_duration_matrix(self.robot, rung.q, self.q_start[None], min(self.home_fj, 100.0), self.dt,
                                        self.method)           # (1, Kb): from each end candidate home
            M = M + home.T
        return M

    def _line_durations(self, i: int, prev) -> np.ndarray:
        """(Ka,) s: the linear move ``i`` timed along the path each start candidate follows (inf
        where none starts there, or where the path cannot be timed: the MOVL term refuses it)."""
        from ..errors import PlanningError
        from ..timing.linear import LinePath, time_linear
        seg, T0, T1, feed = self.lines[i]
        if getattr(self.robot, "cartesian", None) is None:     # time_linear's own error names the robot
            time_linear(self.robot, LinePath(T0=T0, T1=T1, q=seg.paths[0], branch=0, feed=feed, waypoint=i), self.dt)
        out = np.full(len(prev.q), np.inf)
        for a in range(len(prev.q)):
            key = (i, prev.q[a].tobytes(), int(prev.branch[a]))
            if key not in self._line_cache:
                followed = seg.path_from(prev.q[a], int(prev.branch[a]))
                t = math.inf
                if followed is not None and seg.ok[followed[0]]:
                    k, Q = followed
                    try:
                        t = time_linear(self.robot, LinePath(T0=T0, T1=T1, q=Q, branch=k, feed=feed, waypoint=i),
                                        self.dt).duration
                    except PlanningError:      # a path the time law refuses (a singularity near the line)
                        t = math.inf
                self._line_cache[key] = t
            out[a] = self._line_cache[key]
        return out


def cycle_time_term(job, robot, profile, q_start: np.ndarray, T_base_tcp: np.ndarray, fj: np.ndarray, segments: dict,
                    dt: float | None = None, inner=None) -> CycleTimeTerm:
    """The :class:`CycleTimeTerm` of a job's selection (:func:`planner.pipeline.run_selection`):
    its moves' FJ, its linear moves (``segments``: move index -> :class:`~planner.selection.movl.Segment`)
    at their feeds (``fl_mm_s``, lowered to the robot's TCP speed under ``clamp_feed`` as the
    time law will), its ``[return_home]`` FJ, the control period ``dt`` (default 4 ms); ``inner``:
    the linear moves' own edge term, which this one adds to. (A plan's ``return_home_fj``
    override, ``sixr plan --return-home-fj``, is not seen here: the selection costs the return
    home at the job's FJ; the MOVL end is the followed path's, which arrives at the selected
    candidate to 1e-6 rad, ``movl.ARRIVE_TOL_RAD``.)"""
    import kinematics

    from ..timing import DEFAULT_DT
    lines = {}
    cart = getattr(robot, "cartesian", None)
    for i, seg in segments.items():
        wp = job.waypoints[i]
        fl = float(wp.fl_mm_s if wp.fl_mm_s is not None else job.fl_mm_s)
        if cart is not None and job.clamp_feed:
            fl = min(fl, cart.max_speed * 1e3)
        T0 = kinematics.fk(robot, q_start) if i == 0 else T_base_tcp[i - 1]
        lines[i] = (seg, T0, T_base_tcp[i], fl / 1000.0)
    home = job.return_home.fj if job.return_home is not None else None
    return CycleTimeTerm(robot=robot, q_start=np.asarray(q_start, dtype=float), fj=np.asarray(fj, dtype=float),
                         dt=DEFAULT_DT if dt is None else float(dt), weight=profile.cycle_time, lines=lines,
                         home_fj=home, last=len(job.waypoints) - 1, inner=inner)


__all__ = ["CycleTimeTerm", "cycle_time_term", "joint_stop_times", "stop_duration_matrix", "METHODS", "BOUNDARY_REL"]
