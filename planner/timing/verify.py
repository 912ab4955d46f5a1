"""The one independent verifier every trajectory passes before it is returned.

Checks, each to a named tolerance: time strictly increasing from 0; joint positions inside
the limits, and velocity, acceleration (and jerk where the time law defines it) inside the
move's limits (:mod:`.limits`) at every sample **and between samples** (the analytic extremes of
every constant-jerk segment; a fine re-sampling for other segments); every ``pl = 0``
waypoint reached; joint moves between two stops straight in joint space (ruckig's phase
synchronisation can silently fall back to time synchronisation, measured on this project's ruckig); samples on
one regular grid of the control period (none skipped).

Every linear move (MOVL) is checked against the line the program states (``lines``), from the
forward kinematics of its samples and of a re-sampling ``RESAMPLE`` times finer (between
samples): the TCP within ``LINE_POS_TOL_M`` of the segment and its orientation within
``LINE_ORI_TOL_RAD`` of the slerp at the same point of the line, never moving backwards along
it; the TCP speed at most the feed and the robot's max TCP speed (x ``1 + FEED_REL_TOL``), the
orientation speed and the TCP acceleration inside the robot's ``[cartesian]`` limits. At the
samples the TCP velocity comes from their joint velocities (:mod:`kinematics.velocity`);
between them, speed and acceleration are first and second differences of the re-sampled TCP
positions, which uses nothing of the time law but its positions.

A violation raises :class:`TrajectoryViolation` naming the check, joint, time, value and limit:
never a silent clip.

The joint checks run on all moves at once (:func:`_check_moves_batched`: every sample of every
move in one gather, the constant-jerk segments' extremes as one :class:`.trajectory.PhaseStack`,
the smooth law's moves in one re-sampling and one inverse-dynamics call). They compute the same
numbers as the move-by-move loop (:func:`_check_move`), which runs only when they find a
violation, or a straight-line deviation within a relative 1e-6 of its tolerance (its sums are
rounded in another order there): the loop then raises the first violation with its message, as
before. With the compiled kernels on (:mod:`kinematics.accel`), the sample checks and the
extremes run compiled (:mod:`._verify_jit`: the same answers and margins, tested). A NaN fails
every check in every path, with the check's own message: a time, a sample, a ratio, a phase
position or extreme, a point of a re-sampling between samples (a linear move's joint path, the
smooth law's), a waypoint's reach, a line's deviation or speed (every comparison is written so
that NaN is not within a limit; ``tests/timing/test_verify_nan.py``).
"""

from __future__ import annotations

import math

import numpy as np

from kinematics import accel

from ..errors import PlanningError
from .limits import limit_arrays, move_limits
from .trajectory import PhaseSegment, PhaseStack, SmoothSegment, Trajectory, const_accel_eval

#: relative slack on velocity / acceleration / jerk limits (float round-off of the profiles)
LIMIT_REL_TOL = 1e-6
#: absolute slack on joint position limits, rad
POSITION_TOL_RAD = 1e-9
#: a waypoint with pl = 0 must be reached to this, rad (the issue's acceptance figure)
REACH_TOL_RAD = 1e-6
#: largest deviation from the straight joint-space line of a stop-to-stop move, rad
STRAIGHT_TOL_RAD = 1e-6
#: fine re-sampling factor for segments without analytic extremes
RESAMPLE = 10
#: a linear move's TCP stays this close to its programmed segment, m (0.05 mm)
LINE_POS_TOL_M = 5e-5
#: ... and its orientation this close to the slerp, rad (0.01 deg)
LINE_ORI_TOL_RAD = math.radians(0.01)
#: relative slack on the feed and the Cartesian speed / acceleration limits
FEED_REL_TOL = 1e-3
#: samples are on one grid: each step is the control period to this, s
GRID_TOL_S = 1e-9


class TrajectoryViolation(PlanningError):
    """A trajectory broke a limit; the message says which, where and by how much. ``move``: the
    index of the move it happened in (None when it is not one move's)."""

    def __init__(self, message: str, move: int | None = None):
        super().__init__(message)
        self.move = move


def _fail(check: str, robot, j: int, t: float, value: float, limit: float, unit: str, move: int) -> TrajectoryViolation:
    name = robot.joint_names[j]
    conv = math.degrees(1.0)
    return TrajectoryViolation(f"{check}: {name} {value * conv:.6g} {unit} at t = {t:.6f} s (move into waypoints[{move}]) "
                               f"exceeds its limit {limit * conv:.6g} {unit}")


def verify(robot, traj: Trajectory, q_path: np.ndarray, fj, pl, *, torque=None, lines=None, corners=None) -> dict:
    """Verify ``traj`` for the joint path ``q_path`` (start + waypoints). Returns a summary of the
    margins (largest fraction of each limit used); raises :class:`TrajectoryViolation`.

    ``torque``: an inverse-dynamics callable ``tau(q, qd, qdd)`` (:mod:`.dynamics`); then joint
    torques are checked against ``robot.max_torque`` at every sample and between samples.
    ``lines``: move index -> the programmed line (anything with ``T0``, ``T1`` base-frame TCP
    poses and ``feed`` m/s, e.g. :class:`.linear.LinePath`): those moves are checked in
    Cartesian space (module docstring) instead of as straight joint-space lines.
    ``corners``: waypoint index -> zone radius (m) of blended corners between two linear moves:
    near such a corner the TCP may leave both lines but not the sphere of that radius about the
    corner, at most at the faster of the two feeds.
    """
    t = traj.t
    lines = lines or {}
    step = np.diff(t)
    if t[0] != 0.0 or not np.all(step > 0.0):       # (a NaN time fails)
        k = int(np.argmax(~(step > 0.0))) if t[0] == 0.0 else 0
        raise TrajectoryViolation(f"time: not strictly increasing from 0 (sample {k}: t = {t[k]:.9g} s)")
    off = np.abs(step[:-1] - traj.dt) > GRID_TOL_S
    if off.any() or (len(step) and step[-1] > traj.dt + GRID_TOL_S):
        k = int(np.argmax(off)) if off.any() else len(step) - 1
        raise TrajectoryViolation(f"time: samples {k} and {k + 1} are {step[k]:.9g} s apart at t = {t[k]:.6f} s, "
                                  f"expected the control period {traj.dt:g} s (a sample skipped or repeated)")
    del step, off                # (a sample each: not held through the checks below)
    lo, hi = robot.lower - POSITION_TOL_RAD, robot.upper + POSITION_TOL_RAD
    W = len(traj.segments)
    starts = np.concatenate([traj.segment_start, [t[-1]]])
    bounds = move_bounds(t, starts, W)   # t is sorted: move i's samples are one slice
    # a sample at a boundary (to np.isclose's default tolerance) belongs to both moves: check it
    # against the stricter limits
    tol = 1e-8 + 1e-5 * np.abs(starts)
    near_lo = np.searchsorted(t, starts - tol, side="left")
    near_hi = np.searchsorted(t, starts + tol, side="right")
    fast = _check_moves_batched(robot, traj, q_path, fj, pl, bounds, near_lo, near_hi, starts, lo, hi, torque,
                                lines)
    if fast is not None:       # every joint check passed, with the same margins as the loop below
        used, pending = fast
    else:                      # a check failed (or came near its limit): the move by move loop says which, first
        used = {"vel": 0.0, "acc": 0.0, "jerk": 0.0}
        pending = []   # the linear moves, checked together after the loop (one batched FK)
        for i in range(W):
            try:
                _check_move(robot, traj, q_path, fj, pl, i, bounds, near_lo, near_hi, starts, lo, hi, torque, used,
                            pending, lines)
            except TrajectoryViolation as exc:
                exc.move = i if exc.move is None else exc.move
                raise
    if pending:
        _check_lines(robot, traj, pending, used, corners or {})
    return used


#: the batched checks hand over to the move by move loop when a straight-line deviation comes
#: this close to its tolerance (their sums are rounded in another order)
_NEAR = 1.0 - 1e-6


#: samples gathered per step of the batched checks (:func:`_check_moves_batched`)
CHECK_CHUNK = 1 << 14
#: constant-jerk segments bounded together (:meth:`.trajectory.PhaseStack.extrema`)
EXTREMA_CHUNK = 1 << 8


def move_bounds(t: np.ndarray, starts: np.ndarray, W: int) -> np.ndarray:
    """(W + 1,): move i's samples are ``t[bounds[i]:bounds[i + 1]]``, for sorted ``t`` and the
    moves' start times ``starts`` (W + 1, nondecreasing, the end last): the first sample of each
    move but the first at or after its start. The same indices as assigning every sample to the
    last move started at or before it (clipped to the moves) and finding where each move's run of
    samples begins, without that (samples,) array."""
    out = np.empty(W + 1, dtype=np.intp)
    out[0], out[W] = 0, len(t)
    out[1:W] = np.searchsorted(t, starts[1:W], side="left")
    return out


def _ranges(lo: np.ndarray, hi: np.ndarray):
    """The indices of the slices ``[lo[i], hi[i])`` one after the other, and each one's slice number."""
    n = np.maximum(hi - lo, 0)
    owner = np.repeat(np.arange(len(lo)), n)
    first = np.concatenate([[0], np.cumsum(n)[:-1]])
    return lo[owner] + np.arange(int(n.sum())) - first[owner], owner


def _range_chunks(lo: np.ndarray, hi: np.ndarray, size: int):
    """:func:`_ranges` ``(indices, slice numbers)`` in consecutive pieces of ``size`` entries
    (the last shorter), each built from the slices it overlaps only: the same entries in the same
    order, without the whole (entries,) arrays at once."""
    n = np.maximum(hi - lo, 0)
    end = np.cumsum(n)                      # where each slice ends in the whole sequence
    total = int(end[-1]) if len(end) else 0
    for c0 in range(0, total, size):
        c1 = min(c0 + size, total)
        a = int(np.searchsorted(end, c0, side="right"))           # the slice holding entry c0 ...
        b = int(np.searchsorted(end, c1 - 1, side="right")) + 1   # ... and the one holding entry c1 - 1
        idx, owner = _ranges(lo[a:b], hi[a:b])
        first = int(end[a] - n[a])          # slice a's first entry
        yield idx[c0 - first:c1 - first], owner[c0 - first:c1 - first] + a


def _check_moves_batched(robot, traj, q_path, fj, pl, bounds, near_lo, near_hi, starts, lo, hi, torque, lines):
    """The joint checks of :func:`_check_move` for all moves at once. Returns ``(used, pending)``
    as the move by move loop leaves them when nothing fails, or None when anything fails or comes
    near a tolerance that the two compute in a different order (the loop then finds the first
    violation and raises it, with its message)."""
    W = len(traj.segments)
    pl = np.asarray(pl)
    by_fj: dict = {}
    lims = []
    for i in range(W):
        f = float(fj[i])
        if f not in by_fj:
            by_fj[f] = move_limits(robot, f)
        lims.append(by_fj[f])
    L = dict(zip(("vel", "acc", "jerk"), limit_arrays(lims)))
    m_lo = np.minimum(bounds[:-1], near_lo[:-1])
    m_hi = np.maximum(bounds[1:], near_hi[1:])
    used = {"vel": 0.0, "acc": 0.0, "jerk": 0.0}
    if not _samples_pass(traj, m_lo, m_hi, starts, L, lo, hi, used):
        return None
    # between samples: the constant-jerk segments' analytic extremes all at once, the others one by one
    segs = traj.segments
    with_jerk = traj.jerk is not None
    fines: dict = {}
    phase = [i for i in range(W) if torque is None and isinstance(segs[i], PhaseSegment)]
    low, up = robot.lower - POSITION_TOL_RAD, robot.upper + POSITION_TOL_RAD
    # in chunks of segments: the extremes' (S, 6, 3P + 1) temporaries stay a few MB
    for c0 in range(0, len(phase), EXTREMA_CHUNK):
        part = phase[c0:c0 + EXTREMA_CHUNK]
        if not _extrema_pass(PhaseStack([segs[i] for i in part]), low, up, L["vel"][part], L["acc"][part],
                             L["jerk"][part] if with_jerk else None):
            return None
    in_phase = set(phase)
    smooth = [i for i in range(W) if i not in in_phase and isinstance(segs[i], SmoothSegment)]
    if smooth and not _smooth_between_batched(robot, traj, smooth, lims, torque, used, fines):
        return None
    for i in range(W):
        if i in fines or i in in_phase:
            continue
        try:
            fines[i] = _between_samples(robot, segs[i], lims[i], starts[i], i, with_jerk, traj.dt, torque, used)
        except TrajectoryViolation:
            return None
    # waypoints reached
    reach = np.flatnonzero((pl[:W].astype(int) == 0) | (np.arange(W) == W - 1))
    if len(reach):
        err = np.abs(traj.q[traj.waypoint_sample[reach]] - q_path[reach + 1])
        if not err.max() <= REACH_TOL_RAD:         # (a NaN fails)
            return None
    # straight lines between two stops
    if traj.mode == "ptp":
        rest = pl[:W].astype(int) == 0
        start_rest = np.concatenate([[True], rest[:-1]])
        end_rest = rest | (np.arange(W) == W - 1)
        d = q_path[1:] - q_path[:-1]
        dd = np.einsum("ij,ij->i", d, d)
        sel = start_rest & end_rest & (dd > 0)
        sel[list(lines)] = False
        moves = np.flatnonzero(sel)
        if len(moves):
            for k, owner in _range_chunks(m_lo[moves], m_hi[moves], CHECK_CHUNK):
                mvs = moves[owner]
                r = traj.q[k] - q_path[mvs]
                dm = d[mvs]
                dev = np.abs(r - (np.einsum("ij,ij->i", r, dm) / dd[mvs])[:, None] * dm)
                if dev.size and not dev.max() <= STRAIGHT_TOL_RAD * _NEAR:
                    return None
    pending = [(i, lines[i], slice(m_lo[i], m_hi[i]), starts[i], fines.get(i)) for i in range(W) if i in lines]
    return used, pending


def _samples_pass(traj, m_lo, m_hi, starts, L, lo, hi, used) -> bool:
    """The sample checks of every move i: its samples ``m_lo[i]:m_hi[i]`` against its limits
    ``L[key][i]`` (velocity, acceleration, and the jerk inside the move only), and their
    positions against ``lo``, ``hi``. False at the first failure (a NaN fails); else True, with
    ``used`` raised to the largest ``|x| / L`` of each (the loop's margins). Compiled
    (:mod:`._verify_jit`) when the kernels are on: the same answer and margins."""
    kernels = accel.kernel("verify")
    if kernels is not None:
        has_jerk = traj.jerk is not None
        got = np.array([used["vel"], used["acc"], used["jerk"]])
        if kernels[0](traj.qd, traj.qdd, traj.jerk if has_jerk else np.zeros((0, traj.q.shape[1])), traj.q, traj.t,
                      m_lo.astype(np.intp), m_hi.astype(np.intp), starts, L["vel"], L["acc"], L["jerk"], has_jerk,
                      lo, hi, 1.0 + LIMIT_REL_TOL, got):
            return False
        used.update(vel=float(got[0]), acc=float(got[1]), jerk=float(got[2]))
        return True
    t = traj.t
    checks = [(traj.qd, "vel"), (traj.qdd, "acc")] + ([(traj.jerk, "jerk")] if traj.jerk is not None else [])
    # in chunks of samples, so that the gathered (m, 6) temporaries (and the sample indices
    # themselves) stay a few MB on any plan (the running maximum of the ratios is the maximum
    # over all: the same number)
    for ii, mm in _range_chunks(m_lo, m_hi, CHECK_CHUNK):
        for arr, key in checks:
            vals = np.abs(arr[ii])
            Lm = L[key][mm]
            bad = ~(vals <= Lm * (1 + LIMIT_REL_TOL) + 1e-12)        # (a NaN fails)
            if key == "jerk":
                tm = t[ii]
                bad &= ((tm > starts[mm] + 1e-12) & (tm < starts[mm + 1] - 1e-12))[:, None]
            if bad.any():
                return False
            if vals.size:
                r = float((vals / Lm).max())
                if r != r:          # a NaN ratio (a NaN jerk on a boundary, inf / inf) fails too
                    return False
                used[key] = max(used[key], r)
        qs = traj.q[ii]
        if not ((qs >= lo) & (qs <= hi)).all():
            return False
    return True


def _extrema_pass(stack, low, up, Lv, La, Lj) -> bool:
    """The analytic extremes of a :class:`PhaseStack`'s segments s (:meth:`PhaseStack.extrema`)
    within ``[low, up]`` and the limits ``Lv[s]``, ``La[s]`` and, unless None, ``Lj[s]``; a NaN
    extreme or phase position fails. Compiled when the kernels are on: the same answer."""
    kernels = accel.kernel("verify")
    if kernels is not None:
        return not kernels[1](stack.t, stack.j, stack.a, stack.v, stack.p, low, up, Lv, La,
                              Lv if Lj is None else Lj, Lj is not None, 1.0 + LIMIT_REL_TOL)
    qmin, qmax, vmax, amax, jmax = stack.extrema()
    if not ((qmin >= low) & (qmax <= up)).all():
        return False
    return all(((val <= lim * (1 + LIMIT_REL_TOL) + 1e-12).all()
               for val, lim in ((vmax, Lv), (amax, La)) + (((jmax, Lj),) if Lj is not None else ())))


def _kernels(numba):
    """The compiled sample and extrema checks (:mod:`._verify_jit`): ``(sample_checks, extrema_checks)``."""
    from ._verify_jit import extrema_checks, sample_checks
    return sample_checks, extrema_checks


def _warm_kernels(kernels) -> None:
    one, two, three = np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1, 1))
    kernels[0](two, two, two, two, one, np.zeros(1, np.intp), np.zeros(1, np.intp), np.zeros(2), two, two, two, False,
               one, one, 1.0, np.zeros(3))
    kernels[1](three, three, np.zeros((1, 1, 2)), np.zeros((1, 1, 2)), np.zeros((1, 1, 2)), one, one, two, two, two,
               False, 1.0)


accel.register("verify", _kernels, _warm_kernels)


def _smooth_between_batched(robot, traj, moves, lims, torque, used, fines) -> bool:
    """:func:`_between_samples` for the smooth law's segments (one toppra trajectory), all
    re-sampled in one evaluation and, with ``torque``, one inverse-dynamics call. False when any
    check fails (the caller then runs the move by move loop)."""
    segs = traj.segments
    taus = [np.linspace(0.0, segs[i].duration, max(2, int(math.ceil(segs[i].duration / traj.dt * RESAMPLE)) + 1))
            for i in moves]
    n = np.array([len(x) for x in taus])
    cut = np.concatenate([[0], np.cumsum(n)])
    src = segs[moves[0]].traj
    if any(segs[i].traj is not src for i in moves):
        return _smooth_each(robot, traj, moves, lims, torque, used, fines)
    tt = np.clip(np.concatenate([segs[i].t0 + x for i, x in zip(moves, taus)]), 0.0, src.duration)
    q, qd, qdd = const_accel_eval(src, tt)
    tau_j = np.abs(torque(q, qd, qdd)) if torque is not None else None
    Lt = np.asarray(robot.max_torque) if torque is not None else None
    starts = cut[:-1]
    qmin, qmax = np.minimum.reduceat(q, starts), np.maximum.reduceat(q, starts)
    vmax, amax = np.maximum.reduceat(np.abs(qd), starts), np.maximum.reduceat(np.abs(qdd), starts)
    # (written so that a NaN fails: the loop then names it)
    if not (np.all(qmin >= robot.lower - POSITION_TOL_RAD) and np.all(qmax <= robot.upper + POSITION_TOL_RAD)):
        return False
    for val, key in ((vmax, "vel"), (amax, "acc")):
        Lm = np.array([getattr(lims[i], key) for i in moves])
        if not np.all(val <= Lm * (1 + LIMIT_REL_TOL) + 1e-12):
            return False
    if tau_j is not None and Lt is not None:
        if not np.all(tau_j <= Lt * (1 + LIMIT_REL_TOL)):
            return False
        used["torque"] = max(used.get("torque", 0.0), float((tau_j / Lt).max()))
    for k, i in enumerate(moves):
        fines[i] = (taus[k], q[cut[k]:cut[k + 1]], qd[cut[k]:cut[k + 1]], qdd[cut[k]:cut[k + 1]])
    return True


def _smooth_each(robot, traj, moves, lims, torque, used, fines) -> bool:
    for i in moves:
        try:
            fines[i] = _between_samples(robot, traj.segments[i], lims[i], traj.segment_start[i], i, False, traj.dt,
                                        torque, used)
        except TrajectoryViolation:
            return False
    return True


def _check_move(robot, traj, q_path, fj, pl, i, bounds, near_lo, near_hi, starts, lo, hi, torque, used, pending,
                lines) -> None:
    """The joint checks of move i (a linear move's Cartesian ones are queued in ``pending``)."""
    W = len(traj.segments)
    t = traj.t
    lim = move_limits(robot, float(fj[i]))
    m = slice(min(bounds[i], near_lo[i]), max(bounds[i + 1], near_hi[i + 1]))
    checks = [("velocity", traj.qd, lim.vel, "deg/s", "vel"), ("acceleration", traj.qdd, lim.acc, "deg/s^2", "acc")]
    if traj.jerk is not None:
        checks.append(("jerk", traj.jerk, lim.jerk, "deg/s^3", "jerk"))
    for check, arr, L, unit, key in checks:
        vals = np.abs(arr[m])
        bad = ~(vals <= L * (1 + LIMIT_REL_TOL) + 1e-12)        # (a NaN fails)
        if key == "jerk":   # the jerk of a sample on a boundary is the next phase's: check inside only (a NaN anywhere)
            inner = (t[m] > starts[i] + 1e-12) & (t[m] < starts[i + 1] - 1e-12)
            bad &= inner[:, None] | np.isnan(vals)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise _fail(f"{check} at a sample", robot, int(j), float(t[m][k]), float(vals[k, j]), float(L[j]), unit, i)
        if vals.size:
            used[key] = max(used[key], float((vals / L).max()))
    qs = traj.q[m]
    out = ~((qs >= lo) & (qs <= hi))
    if out.any():
        k, j = np.argwhere(out)[0]
        raise TrajectoryViolation(f"position at a sample: {robot.joint_names[j]} {math.degrees(qs[k, j]):.6g} deg at "
                                  f"t = {t[m][k]:.6f} s is outside [{math.degrees(robot.lower[j]):g}, "
                                  f"{math.degrees(robot.upper[j]):g}] deg")
    fine = _between_samples(robot, traj.segments[i], lim, starts[i], i, traj.jerk is not None, traj.dt, torque, used)
    # waypoints and straight lines
    if int(pl[i]) == 0 or i == W - 1:
        err = np.abs(traj.q[traj.waypoint_sample[i]] - q_path[i + 1])
        if not err.max() <= REACH_TOL_RAD:         # (a NaN fails; argmax finds the first NaN)
            j = int(np.argmax(err))
            raise TrajectoryViolation(f"waypoint: waypoints[{i}] missed by {err[j]:.3g} rad on {robot.joint_names[j]} "
                                      f"(tolerance {REACH_TOL_RAD:g} rad)")
    if i in lines:
        pending.append((i, lines[i], m, starts[i], fine))
        return
    starts_at_rest = i == 0 or int(pl[i - 1]) == 0
    if starts_at_rest and (int(pl[i]) == 0 or i == W - 1) and traj.mode == "ptp":
        d = q_path[i + 1] - q_path[i]
        dd = float(d @ d)
        if dd > 0:
            r = traj.q[m] - q_path[i]
            dev = np.abs(r - np.outer(r @ d / dd, d)).max()
            if not dev <= STRAIGHT_TOL_RAD:         # (a NaN fails)
                raise TrajectoryViolation(f"straight line: the move into waypoints[{i}] leaves the joint-space line by "
                                          f"{dev:.3g} rad (tolerance {STRAIGHT_TOL_RAD:g}); phase synchronisation failed")


def _between_samples(robot, seg, lim, t0: float, i: int, with_jerk: bool, dt: float, torque, used: dict):
    """Limits between samples; returns the re-sampling ``(tau, q, qd, qdd)`` where it made one
    (else None), for the line check."""
    fine = None
    if isinstance(seg, PhaseSegment) and torque is None:
        qmin, qmax, vmax, amax, jmax = seg.extrema()
    else:   # no analytic extremes: re-sample RESAMPLE times finer than the control period
        tau = np.linspace(0.0, seg.duration, max(2, int(math.ceil(seg.duration / dt * RESAMPLE)) + 1))
        q, qd, qdd, jk = seg.evaluate(tau)
        fine = (tau, q, qd, qdd)
        qmin, qmax = q.min(axis=0), q.max(axis=0)
        vmax, amax = np.abs(qd).max(axis=0), np.abs(qdd).max(axis=0)
        jmax = np.abs(jk).max(axis=0) if jk is not None else np.zeros(6)
        if torque is not None:
            tau_j = np.abs(torque(q, qd, qdd))
            L = np.asarray(robot.max_torque)
            bad = ~(tau_j <= L * (1 + LIMIT_REL_TOL))          # (a NaN fails)
            if bad.any():
                k, j = np.argwhere(bad)[0]
                raise TrajectoryViolation(f"torque: {robot.joint_names[j]} {tau_j[k, j]:.6g} N m at t = {t0 + tau[k]:.6f} s "
                                          f"(move into waypoints[{i}]) exceeds its limit {L[j]:.6g} N m")
            used["torque"] = max(used.get("torque", 0.0), float((tau_j / L).max()))
    for j in range(6):      # (written so that a NaN fails: a joint path undefined between samples)
        if not (qmin[j] >= robot.lower[j] - POSITION_TOL_RAD and qmax[j] <= robot.upper[j] + POSITION_TOL_RAD):
            v = qmin[j] if not qmin[j] >= robot.lower[j] else qmax[j]
            raise TrajectoryViolation(f"position between samples: {robot.joint_names[j]} reaches {math.degrees(v):.6g} deg "
                                      f"in the move into waypoints[{i}] (limits [{math.degrees(robot.lower[j]):g}, "
                                      f"{math.degrees(robot.upper[j]):g}] deg)")
    for check, val, L, unit in (("velocity", vmax, lim.vel, "deg/s"), ("acceleration", amax, lim.acc, "deg/s^2")) + \
            ((("jerk", jmax, lim.jerk, "deg/s^3"),) if with_jerk else ()):
        bad = ~(val <= L * (1 + LIMIT_REL_TOL) + 1e-12)        # (a NaN fails)
        if bad.any():
            j = int(np.argmax(bad))
            raise _fail(f"{check} between samples", robot, j, t0, float(val[j]), float(L[j]), unit, i)
    return fine


def _check_lines(robot, traj: Trajectory, pending: list, used: dict, corners: dict) -> None:
    """The Cartesian promise of every linear move (module docstring). ``pending``: per move
    ``(i, line, sample slice, start time, (tau, q, qd, qdd) re-sampled)``; the forward
    kinematics of all their points run as one batch."""
    from kinematics import fk
    from kinematics.transforms import matrix_to_quat, quat_to_matrix, rotation_angle_between
    from kinematics.velocity import tcp_velocity

    from ..selection.movl import slerp
    cart = robot.cartesian
    parts = []
    for i, line, m, t0, fine in pending:
        tau, fq, fqd, _ = fine
        n_s = len(traj.t[m])
        parts.append((i, line, t0, tau, n_s, np.concatenate([traj.t[m], t0 + tau]), np.concatenate([traj.q[m], fq]),
                      np.concatenate([traj.qd[m], fqd])))
    q, qd = (np.concatenate([p[k] for p in parts]) for k in (6, 7))
    T = fk(robot, q)
    at_samples = np.concatenate([np.arange(len(p[5])) < p[4] for p in parts])
    v, w = tcp_velocity(robot, q[at_samples], qd[at_samples])      # at the samples, from their joint velocities
    speed_s, rot_s = np.full(len(q), np.nan), np.full(len(q), np.nan)
    speed_s[at_samples], rot_s[at_samples] = np.linalg.norm(v, axis=1), np.linalg.norm(w, axis=1)
    feeds = {i: line.feed for i, line, *_ in pending}
    off = 0
    for i, line, t0, tau, n_s, tt, *_ in parts:
        sl = slice(off, off + len(tt))
        off += len(tt)
        where = f"the linear move into waypoints[{i}]"

        def fail(text: str, i=i):
            return TrajectoryViolation(text, move=i)
        p, R = T[sl, :3, 3], T[sl, :3, :3]
        # the blend zones of its corners: (corner position, radius, the other move's feed)
        zones = [(c, corners[k], feeds.get(k + 1 if k == i else k, line.feed))
                 for k, c in ((i - 1, line.T0[:3, 3]), (i, line.T1[:3, 3])) if k in corners]
        in_zone = np.zeros(len(tt), dtype=bool)
        zone_feed = np.full(len(tt), line.feed)
        for c, r, f_other in zones:
            z = np.linalg.norm(p - c, axis=1) <= r * (1 + 1e-9) + LINE_POS_TOL_M
            in_zone |= z
            zone_feed = np.where(z, np.maximum(zone_feed, f_other), zone_feed)
        p0, d = line.T0[:3, 3], line.T1[:3, 3] - line.T0[:3, 3]
        L = float(np.linalg.norm(d))
        qa, qb = matrix_to_quat(line.T0[:3, :3]), matrix_to_quat(line.T1[:3, :3])
        theta = float(rotation_angle_between(line.T0[:3, :3], line.T1[:3, :3]))
        if L > 1e-9:          # where on the line the TCP is: its projection (or, turning in place, its angle)
            u = np.clip((p - p0) @ d / (L * L), 0.0, 1.0)
        elif theta > 0:
            u = np.clip(rotation_angle_between(line.T0[:3, :3][None], R) / theta, 0.0, 1.0)
        else:
            u = np.zeros(len(tt))
        dev = np.where(in_zone, 0.0, np.linalg.norm(p - (p0 + u[:, None] * d), axis=1))
        ori = np.where(in_zone, 0.0, rotation_angle_between(R, quat_to_matrix(slerp(qa, qb, u))))   # a zone blends it too
        for name, val, tol, unit, k in (("position", dev, LINE_POS_TOL_M, "mm", 1e3),
                                        ("orientation", ori, LINE_ORI_TOL_RAD, "deg", math.degrees(1.0))):
            if not val.max() <= tol:               # (a NaN fails; argmax finds the first NaN)
                n = int(np.argmax(val))
                raise fail(f"line: {where}: the TCP {name} leaves the programmed line by {val[n] * k:.6g} {unit} "
                           f"at t = {tt[n]:.6f} s (tolerance {tol * k:g} {unit})")
        if len(tau) < 2 or tau[-1] <= 0.0:    # a move of zero duration: nothing moves between samples
            continue
        # never backwards along the line: a step back larger than what the position (or, turning in
        # place, the orientation) tolerance allows (u[n_s:]: the re-sampled points, in time order)
        back_tol = 1e-9 + (LINE_POS_TOL_M / L if L > 1e-9 else (LINE_ORI_TOL_RAD / theta if theta > 0 else 1.0))
        back = (np.diff(u[n_s:]) < -back_tol) & ~in_zone[n_s + 1:]
        if back.any():
            n = int(np.argmax(back))
            raise fail(f"line: {where}: the TCP moves backwards along the line at t = {t0 + tau[n]:.6f} s")
        # between samples, from the re-sampled positions alone (uniform in time): speed as first
        # differences, acceleration as second differences (round-off ~1e-16 m / h^2 ~ 1e-9 m/s^2)
        pf, h = p[n_s:], tau[1] - tau[0]
        fd_speed = np.linalg.norm(np.diff(pf, axis=0), axis=1) / h
        fd_acc = np.linalg.norm(pf[2:] - 2 * pf[1:-1] + pf[:-2], axis=1) / (h * h)
        vlim = np.minimum(zone_feed, cart.max_speed)
        vwhat = "the feed" if line.feed <= cart.max_speed else "the robot's max TCP speed"
        speed, rot = speed_s[sl][:n_s], rot_s[sl][:n_s]
        checks = [("TCP speed", speed, vlim[:n_s], "mm/s", 1e3, vwhat, tt),
                  ("TCP speed between samples", fd_speed, np.maximum(vlim[n_s:-1], vlim[n_s + 1:]), "mm/s", 1e3, vwhat,
                   t0 + 0.5 * (tau[:-1] + tau[1:])),
                  ("orientation speed", rot, cart.max_rot_speed, "deg/s", math.degrees(1.0),
                   "the robot's max orientation speed", tt),
                  ("TCP acceleration", fd_acc, cart.max_acc, "mm/s^2", 1e3, "the robot's max TCP acceleration",
                   t0 + tau[1:-1])]
        for name, val, lim, unit, k, what, times in checks:
            lim = np.broadcast_to(lim, val.shape)
            over = val - lim * (1 + FEED_REL_TOL) - 1e-12
            if val.size and not over.max() <= 0:       # (a NaN fails)
                n = int(np.argmax(over))            # the worst sample
                raise fail(f"{name}: {where}: {val[n] * k:.6g} {unit} at t = {times[n]:.6f} s exceeds {what} "
                           f"{lim[n] * k:.6g} {unit}")
        ratio = np.concatenate([speed / vlim[:n_s], fd_speed / np.maximum(vlim[n_s:-1], vlim[n_s + 1:])])
        used["tcp_speed"] = max(used.get("tcp_speed", 0.0), float(ratio.max(initial=0.0)))
        used["tcp_acc"] = max(used.get("tcp_acc", 0.0), float(fd_acc.max(initial=0.0) / cart.max_acc))
