"""``ptp`` time law (what MOVJ means in the paper: "propel each joint to the desired position
simultaneously and linearly"): ruckig, phase-synchronised, one segment per move.

Every joint starts and stops together; between two stops the motion is a straight line in
joint space. Limits come from the robot file scaled by the move's FJ (:mod:`.limits`). Each
segment's duration is a whole number of control periods (ruckig's discrete duration), so the
waypoints fall on samples. ``pl = 0`` stops exactly at the waypoint; ``pl > 0`` passes it with
the velocity :func:`passing_velocities` chooses, and ruckig computes the segment exactly to that
target velocity (the community edition's intermediate waypoints need a cloud service we do not
use). With a passing velocity that is not along the next line, ruckig's phase synchronisation
falls back to time synchronisation: a blended move is not a straight line (that is the blend).
"""

from __future__ import annotations

import math
import threading
from typing import TYPE_CHECKING

import numpy as np

from ..errors import TimingError
from ..registry import BLENDS
from .limits import MoveLimits, limit_arrays, move_limits, pl_fraction
from .stop_time import CEIL_SLACK, stretched_stop_durations
from .trajectory import PhaseSegment, Trajectory, batch_rows, phase_segment, profile_values, sample_segments

if TYPE_CHECKING:
    from .linear import LinearSegment


def ruckig_segment(q0, v0, q1, v1, lim: MoveLimits, dt: float, a0=None) -> PhaseSegment:
    """One phase-synchronised ruckig move from (q0, v0, a0) to (q1, v1, 0), duration a multiple of dt.

    A rest-to-rest move is computed with a continuous duration and then stretched in time to the
    next whole period (limits and the straight line are kept; ruckig's own discrete duration
    was seen to fall back to time synchronisation there, bending the line by 0.3 deg). A move
    with a passing velocity uses ruckig's discrete duration (a stretch would change the velocity).
    """
    at_rest = not np.any(v0) and not np.any(v1) and (a0 is None or not np.any(a0))
    seg = _ruckig(q0, v0, q1, v1, lim, dt, a0, discrete=not at_rest)
    if at_rest:
        n = _whole_periods(seg.duration, dt)     # 0 for a move of zero length: zero duration
        if n > 0:
            seg = seg.stretched(n * dt)
    return seg


_ENGINES = threading.local()   # per thread: dt -> _Engine, reused


class _Engine:
    """One ruckig object set per control period (and thread), reused for every move: building
    them costs more than the calculation. ``calculate`` keeps no state between calls; the
    limits and the duration discretisation stay set from the last move and are set again only
    when a move's differ (``lim`` holds the last limits object itself, so ``is`` is safe)."""

    __slots__ = ("otg", "inp", "traj", "lim", "discrete", "rest", "modes", "ok", "error")

    def __init__(self, dt: float):
        from ruckig import DurationDiscretization, InputParameter, Result, Ruckig, RuckigError, Synchronization
        from ruckig import Trajectory as RTrajectory
        self.otg, self.inp, self.traj = Ruckig(6, dt), InputParameter(6), RTrajectory(6)
        self.inp.synchronization = Synchronization.Phase
        self.inp.target_acceleration = _ZERO6          # (every move ends at zero acceleration)
        self.lim: MoveLimits | None = None
        self.discrete: bool | None = None
        # whether the current velocity, current acceleration, target velocity are set to zero
        # now (a move from or to rest does not set them again: 0.25 us each)
        self.rest = [False, False, False]
        # (ruckig's names, looked up once: an import statement per move cost 0.5 us)
        self.modes = {False: DurationDiscretization.Continuous, True: DurationDiscretization.Discrete}
        self.ok = (Result.Working, Result.Finished)
        self.error = RuckigError


def _engine(dt: float) -> _Engine:
    cache = getattr(_ENGINES, "by_dt", None)
    if cache is None:
        cache = _ENGINES.by_dt = {}
    eng = cache.get(dt)
    if eng is None:
        if len(cache) >= 8:            # a long-lived service sees few control periods: keep it small
            cache.clear()
        eng = cache[dt] = _Engine(dt)
    return eng


def _list(x) -> list:
    return x if isinstance(x, list) else np.asarray(x, dtype=float).tolist()


def _calculate(q0, v0, q1, v1, lim: MoveLimits, dt: float, a0, discrete: bool):
    """ruckig's calculation of one move on the reused objects; returns its Trajectory (valid until
    the next call). The states may be lists of floats (taken as they are) or arrays; ``v0``,
    ``v1`` may be ``_ZERO6`` (at rest) and ``a0`` None (zero)."""
    eng = _engine(dt)
    inp = eng.inp
    inp.current_position = _list(q0)
    inp.target_position = _list(q1)
    rest = eng.rest
    if v0 is _ZERO6:
        if not rest[0]:
            inp.current_velocity, rest[0] = _ZERO6, True
    else:
        inp.current_velocity, rest[0] = _list(v0), False
    if a0 is None:
        if not rest[1]:
            inp.current_acceleration, rest[1] = _ZERO6, True
    else:
        inp.current_acceleration, rest[1] = _list(a0), False
    if v1 is _ZERO6:
        if not rest[2]:
            inp.target_velocity, rest[2] = _ZERO6, True
    else:
        inp.target_velocity, rest[2] = _list(v1), False
    if eng.lim is not lim:
        inp.max_velocity = lim.vel.tolist()
        inp.max_acceleration = lim.acc.tolist()
        inp.max_jerk = lim.jerk.tolist()
        eng.lim = lim
    if eng.discrete is not discrete:
        inp.duration_discretization = eng.modes[discrete]
        eng.discrete = discrete
    try:
        res = eng.otg.calculate(inp, eng.traj)
    except eng.error as exc:   # ruckig raises for invalid input instead of returning an error
        raise TimingError(f"ruckig rejected the move: {exc}") from None
    if res not in eng.ok:
        raise TimingError(f"ruckig could not compute the move: {res}")
    return eng.traj


_ZERO6 = [0.0] * 6


def _ruckig(q0, v0, q1, v1, lim: MoveLimits, dt: float, a0, discrete: bool) -> PhaseSegment:
    return phase_segment(_calculate(q0, v0, q1, v1, lim, dt, a0, discrete))


class _Segments:
    """ruckig moves converted together: each move's profiles go into one flat list as it is
    calculated (ruckig's Trajectory object is reused), and all of them become one array at the
    end, the rest-to-rest ones stretched to whole periods in one operation each
    (:meth:`PhaseSegment.stretched`'s, per element: the same numbers as :func:`ruckig_segment`)."""

    #: moves whose profiles are converted from the flat list at once: the list's float objects
    #: cost 32 bytes a number (73 MB for 10,000 moves at once), the array 8; and 16 moves' floats
    #: are still in the cache when they are read (the stop segments of 200 moves, flushed every
    #: 512 / 16 moves: 1.1-1.4x / 1.0x, same run)
    FLUSH = 16

    def __init__(self, dt: float, n: int):
        self.dt = dt
        self.flat: list[float] = []
        self.X = np.empty((n, 6 * 38))  # rows of the moves read into ``flat``, FLUSH at a time
        self.filled = 0
        self.rows: list = []            # (key, k, duration, stretched) per move read into ``flat``
        self.done: dict = {}            # key -> PhaseSegment of the moves read the general way

    def add(self, key, traj, at_rest: bool, brakes: bool | None = None) -> None:
        """``traj``: the move's ruckig Trajectory; ``at_rest``: it starts and ends at rest (it is
        stretched to whole periods); ``brakes``: a joint may brake first (default: unless at
        rest; :func:`may_brake`)."""
        d = float(traj.duration)
        m = _whole_periods(d, self.dt) if at_rest else 0
        if not profile_values(traj, self.flat, brakes=not at_rest if brakes is None else brakes):
            seg = phase_segment(traj)
            self.done[key] = seg.stretched(m * self.dt) if m > 0 else seg
            return
        k, duration = 1.0, d
        if m > 0:                               # m > 0 needs d > 0
            duration = float(m * self.dt)
            k = duration / d
            if k < 1.0 - 1e-12:
                raise ValueError(f"stretched: {duration} s is shorter than the segment's {d} s")
        self.rows.append((key, k, duration, m > 0))
        if len(self.rows) % self.FLUSH == 0:
            self._flush()

    def _flush(self) -> None:
        r = len(self.rows)
        if r > self.filled:
            # (fromiter: 0.75x np.array's time on a list of floats)
            self.X[self.filled:r] = np.fromiter(self.flat, float, len(self.flat)).reshape(r - self.filled, -1)
            self.filled = r
            self.flat.clear()

    def segments(self) -> dict:
        out = dict(self.done)
        if not self.rows:
            return out
        self._flush()
        R = len(self.rows)
        X = self.X[:R].reshape(R, 6, 38)
        stretched = [r for r, row in enumerate(self.rows) if row[3]]
        if stretched:
            ks = [self.rows[r][1] for r in stretched]
            k1 = np.array(ks)[:, None, None]
            k2 = np.array([k ** 2 for k in ks])[:, None, None]
            k3 = np.array([k ** 3 for k in ks])[:, None, None]
            # t k, j / k^3, v / k, a / k^2 (in place where every move is stretched, the common case)
            ops = ((slice(0, 7), np.multiply, k1), (slice(7, 14), np.divide, k3), (slice(22, 30), np.divide, k1),
                   (slice(30, 38), np.divide, k2))
            if len(stretched) == R:
                for cols, op, k in ops:
                    op(X[:, :, cols], k, out=X[:, :, cols])
            else:
                sel = np.array(stretched)
                for cols, op, k in ops:
                    X[sel, :, cols] = op(X[sel, :, cols], k)
        for (key, _, _, _), seg in zip(self.rows, batch_rows(X, [row[2] for row in self.rows])):
            out[key] = seg
        return out


def may_brake(v0: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """Whether ruckig may give a move from velocity ``v0`` (..., 6) under velocity limits ``vel``
    (zero acceleration, no minimum velocity set: ``_calculate``'s input) a brake pre-phase: only
    when a joint starts faster than its limit. ruckig's
    ``BrakeProfile::get_position_brake_trajectory`` (src/ruckig/brake.cpp) brakes from
    ``a0 = 0`` only if ``v0 > vMax`` or ``v0 < vMin`` (= -vMax), and ``BrakeProfile::finalize``
    gives a duration of zero otherwise (tested against ruckig on random moves at and near the
    limits)."""
    return (np.abs(v0) > vel).any(axis=-1)


def _row_lists(a: np.ndarray, block: int = 512):
    """The rows of ``a`` as lists of floats, converted a block at a time: one ``tolist`` a block,
    and at most ``block`` of them alive (a list per row of a 10,000-waypoint path at once, twice,
    was 20,000 objects for the cyclic GC to track: one more full collection, 0.1-0.17 s)."""
    for b in range(0, len(a), block):
        yield from a[b:b + block].tolist()


def _stop_segments(q_from: np.ndarray, q_to: np.ndarray, limits: list[MoveLimits], dt: float) -> list[PhaseSegment]:
    """``ruckig_segment(q_from[n], 0, q_to[n], 0, limits[n], dt)`` for every n, the same numbers,
    converted together (:class:`_Segments`)."""
    batch = _Segments(dt, len(q_from))
    rows = zip(_row_lists(np.asarray(q_from, dtype=float)), _row_lists(np.asarray(q_to, dtype=float)))
    for n, (a, b) in enumerate(rows):
        batch.add(n, _calculate(a, _ZERO6, b, _ZERO6, limits[n], dt, None, False), True)
    made = batch.segments()
    return [made[n] for n in range(len(q_from))]


def _whole_periods(duration: float, dt: float) -> int:
    """The number of control periods a rest-to-rest move of continuous ``duration`` is stretched to
    (0 for a move of zero length: it keeps its zero duration)."""
    return int(math.ceil(duration / dt - CEIL_SLACK))


def stop_durations(robot, q_from, q_to, fj, dt: float = 0.004, method: str = "closed-form") -> np.ndarray:
    """Durations (s) of the rest-to-rest phase-synchronised moves ``q_from[n] -> q_to[n]``.

    Exactly ``ruckig_segment(q_from[n], 0, q_to[n], 0, move_limits(robot, fj[n]), dt).duration``
    (the continuous duration stretched to whole control periods).

    Parameters
    ----------
    q_from, q_to : (N, 6)
        Controller joints, rad.
    fj : float or (N,)
        Joint feed of each move, percent.
    dt : float
        Control period, s.
    method : "closed-form" | "ruckig"
        ``"closed-form"``: the joints' time-optimal times in closed form, stretched
        (:func:`.stop_time.stretched_stop_durations`), and ruckig for the moves within rounding
        of a change of period count; ``"ruckig"``: one ruckig calculation per move on one reused
        object (the reference). The two are equal bit for bit (tested).
    """
    if method not in ("closed-form", "ruckig"):
        raise TimingError(f"method: expected 'closed-form' or 'ruckig', got {method!r}")
    q_from, q_to = (np.asarray(x, dtype=float).reshape(-1, 6) for x in (q_from, q_to))
    if len(q_from) != len(q_to):
        raise TimingError(f"stop_durations: q_from has {len(q_from)} moves, q_to {len(q_to)}")
    fjs = np.broadcast_to(np.asarray(fj, dtype=float), (len(q_from),))
    by_fj: dict[float, MoveLimits] = {}
    for f in map(float, fjs):
        if f not in by_fj:
            by_fj[f] = move_limits(robot, f)
    limits = [by_fj[float(f)] for f in fjs]
    if method == "ruckig":
        return _ruckig_stop_durations(q_from, q_to, limits, dt)
    return _stop_durations(q_from, q_to, limits, dt)


def _stop_durations(q_from: np.ndarray, q_to: np.ndarray, limits: list[MoveLimits], dt: float) -> np.ndarray:
    """:func:`stop_durations` (closed form) with each move's limits given."""
    if not len(q_from):
        return np.empty(0)
    v, a, j = limit_arrays(limits)
    out, amb = stretched_stop_durations(q_to - q_from, v, a, j, dt)
    if amb.any():
        k = np.flatnonzero(amb)
        out[k] = _ruckig_stop_durations(q_from[k], q_to[k], [limits[i] for i in k], dt)
    return out


def _ruckig_stop_durations(q_from: np.ndarray, q_to: np.ndarray, limits: list[MoveLimits], dt: float) -> np.ndarray:
    """:func:`stop_durations` by ruckig, move by move, with each move's limits given."""
    out = np.empty(len(q_from))
    rows = zip(_row_lists(np.asarray(q_from, dtype=float)), _row_lists(np.asarray(q_to, dtype=float)))
    for n, (a, b) in enumerate(rows):
        d = float(_calculate(a, _ZERO6, b, _ZERO6, limits[n], dt, None, False).duration)
        k = _whole_periods(d, dt)
        out[n] = float(k * dt) if k > 0 else d
    return out


def passing_velocities(q_path: np.ndarray, durations_stop: np.ndarray, limits: list[MoveLimits], pl) -> np.ndarray:
    """Velocities (W + 1, 6) at the start, every waypoint and the end (start and end: 0).

    The documented heuristic (PL semantics in :mod:`.limits`): at waypoint i, joint j passes
    with the smaller of its mean speeds on the moves in and out when it moves the same way on
    both (0 where it reverses or rests), at most ``pl_i / 100`` of the lower of the two moves'
    velocity limits, and no faster than it can still stop inside either move (``v^2 <= 2 a |dq|``).
    """
    W = len(q_path) - 1
    v = np.zeros((W + 1, 6))
    if W < 2:
        return v
    f = np.array([pl_fraction(int(pl[i - 1])) for i in range(1, W)])     # waypoint i-1 in job numbering is path point i
    d = np.diff(q_path, axis=0)
    d_in, d_out = d[:-1], d[1:]
    dur = np.maximum(np.asarray(durations_stop, dtype=float), 1e-12)
    m_in = d_in / dur[:-1, None]
    m_out = d_out / dur[1:, None]
    same = np.sign(d_in) * np.sign(d_out) > 0
    vel, acc = limit_arrays(limits, ("vel", "acc"))
    speed = np.minimum(np.abs(m_in), np.abs(m_out))
    speed = np.minimum(speed, f[:, None] * np.minimum(vel[:-1], vel[1:]))
    speed = np.minimum(speed, np.sqrt(2 * acc[:-1] * np.abs(d_in)))
    speed = np.minimum(speed, np.sqrt(2 * acc[1:] * np.abs(d_out)))
    v[1:W] = np.where(same & (f[:, None] != 0.0), np.sign(d_in) * speed, 0.0)
    return v


def time_ptp(robot, q_path: np.ndarray, fj, pl, dt: float = 0.004, blend: str = "heuristic", lines=None,
             corners=None) -> Trajectory:
    """Time a joint path (start + waypoints, (W + 1, 6) rad) move by move with ruckig.

    ``blend`` chooses the passing velocities of ``pl > 0`` waypoints: ``"heuristic"``
    (:func:`passing_velocities`) or ``"optimal"`` (casadi, :mod:`.blend_opt`). ``lines``: move
    index -> :class:`.linear.LinePath` for the linear moves, timed along their line
    (:mod:`.linear`); they start and end at rest (:func:`.limits.effective_pl`), except at the
    ``corners`` (waypoint index -> zone radius, m) between two linear moves, which blend inside
    the zone (:mod:`.blend`).
    """
    from .blend import corner_radius, corner_zone, overlap, superpose
    from .limits import effective_pl
    from .linear import joint_paths, time_linear
    q_path = np.asarray(q_path, dtype=float)
    W = len(q_path) - 1
    lines = lines or {}
    corners = corners or {}
    pl = effective_pl(pl, lines, corners)
    by_fj: dict[float, MoveLimits] = {}
    for f in map(float, fj):
        if f not in by_fj:
            by_fj[f] = move_limits(robot, f)
    limits = [by_fj[float(f)] for f in fj]
    notes: list[str] = []        # of the joint blends (replaced with the optimised ones' below)
    line_notes: list[str] = []   # of the linear moves
    # where a move overlaps its neighbour at a blended corner, its ramps add to the neighbour's
    lines = dict(sorted(lines.items()))
    paths = joint_paths(robot, lines)
    linear = {i: time_linear(robot, line, dt, (corner_zone(lines, corners, i - 1), corner_zone(lines, corners, i)),
                             path=paths[i]) for i, line in lines.items()}
    for i, seg in linear.items():
        for sd in seg.slowdowns:
            line_notes.append(f"waypoints[{i}]: the feed {seg.line.feed * 1e3:g} mm/s is not reached from {sd.from_mm:.1f} to "
                         f"{sd.to_mm:.1f} mm along the line: down to {sd.speed_mm_s:.1f} mm/s at {sd.at_mm:.1f} mm "
                         f"({sd.why} limit)")
    # the ruckig stop segments are built only where they are used (one ruckig pass per move): all
    # of them when nothing blends; else only their durations (for the passing velocities) and,
    # inside _blended, a stop segment where a move starts and ends at rest
    stop: list[LinearSegment | PhaseSegment | None] = [linear.get(i) for i in range(W)]
    radius = {i: corner_radius(lines, corners, i) for i in corners}
    overlaps = {}
    for i in sorted(corners):
        tau = overlap(linear[i], linear[i + 1], radius[i], dt)
        if tau > 0:
            overlaps[i] = tau
        else:
            line_notes.append(f"waypoints[{i}]: the corner cannot blend (no deceleration into it to overlap): "
                              f"an exact stop")
    stop = superpose(stop, overlaps)
    pl = np.array(pl)
    for i in corners:
        if i not in overlaps:
            pl[i] = 0
    if not any(pl[i] > 0 and i not in overlaps for i in range(W - 1)):     # no joint move passes a waypoint
        joint = [i for i in range(W) if stop[i] is None]
        made = dict(zip(joint, _stop_segments(q_path[joint], q_path[[i + 1 for i in joint]],
                                              [limits[i] for i in joint], dt)))
        segments: list = [made[i] if s is None else s for i, s in enumerate(stop)]
    else:
        if blend not in BLENDS:
            raise TimingError(f"blend: expected {' or '.join(map(repr, BLENDS))}, got {blend!r}")
        joint = [i for i in range(W) if stop[i] is None]
        d_stop = np.array([s.duration if s is not None else 0.0 for s in stop])
        d_stop[joint] = _stop_durations(q_path[joint], q_path[[i + 1 for i in joint]], [limits[i] for i in joint], dt)
        v = passing_velocities(q_path, d_stop, limits, pl)
        segments, stopped = _blended(q_path, v, limits, dt, notes, stop, lines)
        if blend == "optimal":
            from .blend_opt import optimal_passing_velocities
            v_opt = optimal_passing_velocities(q_path, limits, pl, warm=v)
            notes_opt: list[str] = []
            seg_opt, stopped_opt = _blended(q_path, v_opt, limits, dt, notes_opt, stop, lines)
            t_h, t_o = sum(s.duration for s in segments), sum(s.duration for s in seg_opt)
            if t_o <= t_h:
                segments, notes, stopped = seg_opt, notes_opt, stopped_opt
            else:   # the model ignores jerk: keep whichever ruckig actually makes faster
                notes.append(f"optimised passing velocities gave {t_o:.3f} s against the heuristic's {t_h:.3f} s: "
                             f"the heuristic's are used")
        pl[stopped] = 0                   # blends ruckig rejected are stops, in the program too
    durations = np.array([s.duration for s in segments])
    t, q, qd, qdd, jk, wp, starts = sample_segments(segments, durations, dt)
    for i, tau in overlaps.items():
        line_notes.append(f"waypoints[{i}]: the corner between two linear moves is blended: the moves overlap by "
                          f"{tau:.3f} s inside its {radius[i] * 1e3:g} mm zone")
    return Trajectory(t=t, q=q, qd=qd, qdd=qdd, jerk=jk, waypoint_sample=wp, durations=durations, mode="ptp",
                      dt=dt, segments=segments, segment_start=starts, notes=line_notes + notes,
                      pl=tuple(int(x) for x in pl), corners={i: radius[i] for i in overlaps})


def _blended(q_path, v, limits, dt, notes, stop, lines) -> tuple[list, list]:
    """ruckig segments through the passing velocities ``v``, and the waypoints whose blend ruckig
    rejected (they become stops). The linear moves (``lines``) keep their segment from ``stop``
    (they start and end at rest, or overlap at their blended corners). Each move is
    :func:`ruckig_segment`'s, the profiles converted together (:class:`_Segments`)."""
    v = np.array(v)
    stopped = []
    W = len(q_path) - 1
    batch = _Segments(dt, W)
    # (a blend rejected below only stops a move's end: the flags stay safe, reading brakes is)
    brakes = may_brake(v[:-1], limit_arrays(limits, ("vel",))[0]).tolist()
    # the states as lists a block at a time (:func:`_row_lists`); a state at rest as _ZERO6 itself
    # (:func:`_calculate` then sets no zero again)
    qs = _row_lists(q_path)
    vs = (row if moving else _ZERO6 for row, moving in zip(_row_lists(v), v.any(axis=1).tolist()))
    q_next, v_next = next(qs), next(vs)
    for i in range(W):
        q_prev, v_prev = q_next, v_next
        q_next, v_next = next(qs), next(vs)
        if i in lines:
            batch.done[i] = stop[i]
            continue
        at_rest = v_prev is _ZERO6 and v_next is _ZERO6
        try:
            traj = _calculate(q_prev, v_prev, q_next, v_next, limits[i], dt, None, not at_rest)
        except TimingError as exc:
            # keep the plan safe: stop at this waypoint instead (and say so)
            notes.append(f"waypoints[{i}]: blend into it not possible ({exc}); it stops there")
            v[i + 1] = 0.0
            v_next = _ZERO6
            stopped.append(i)
            at_rest = v_prev is _ZERO6
            traj = _calculate(q_prev, v_prev, q_next, v_next, limits[i], dt, None, not at_rest)
        batch.add(i, traj, at_rest, brakes[i])
    made = batch.segments()
    return [made[i] for i in range(len(q_path) - 1)], stopped


__all__ = ["time_ptp", "ruckig_segment", "stop_durations", "passing_velocities", "TimingError"]
