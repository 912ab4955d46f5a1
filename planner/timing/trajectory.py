"""The time-stamped trajectory every time law returns, and the segments it is made of."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from itertools import repeat
from typing import Any

import numpy as np

from kinematics import accel


@dataclass(frozen=True, eq=False)
class PhaseSegment:
    """A move as constant-jerk phases per joint (what ruckig produces). ``t`` (n, P) phase
    durations; ``p, v, a`` (n, P + 1) values at the phase boundaries; ``j`` (n, P) the jerk of
    each phase, for n = 6 joints (or n = 1: a path parameter, :mod:`.linear`). After a joint's
    phases end (before ``duration``) it holds its final state.

    A segment whose arrays are views of row ``r`` of a batch ``X`` (R, n, 38) in
    :func:`profile_values`' layout may carry ``_batch = X, _row = r`` (:func:`batch_rows`; not fields,
    so :func:`dataclasses.replace` and :meth:`stretched`, which make other arrays, drop it):
    :class:`PhaseStack` then views consecutive rows of one batch instead of copying them."""

    duration: float
    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray

    def evaluate(self, tau: np.ndarray):
        """Exact position, velocity, acceleration, jerk at local times ``tau`` (m,): (m, n) each."""
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, self.duration)
        n, P = self.t.shape
        starts = np.zeros((n, P + 1))
        np.cumsum(self.t, axis=1, out=starts[:, 1:])
        # phase of each (sample, joint): how many phase ends lie at or before tau
        k = np.minimum((starts[None, :, 1:] <= tau[:, None, None]).sum(axis=2), P - 1)
        d = np.arange(n)[None, :]
        s = np.minimum(tau[:, None] - starts[d, k], self.t[d, k])
        j, a, v, p = self.j[d, k], self.a[d, k], self.v[d, k], self.p[d, k]
        q = p + s * (v + s * (a / 2.0 + s * j / 6.0))
        qd = v + s * (a + s * j / 2.0)
        qdd = a + s * j
        jk = j.copy()
        # ruckig's discrete duration pads the end with a hold at the final state (its phases
        # can end before the whole-period duration)
        hold = tau[:, None] >= starts[None, :, -1]
        if hold.any():
            q = np.where(hold, self.p[:, -1], q)
            qd = np.where(hold, self.v[:, -1], qd)
            qdd = np.where(hold, self.a[:, -1], qdd)
            jk[hold] = 0.0
        return q, qd, qdd, jk

    def stretched(self, duration: float) -> "PhaseSegment":
        """The same path slowed down to ``duration`` (>= this one's): time x k, velocity / k,
        acceleration / k^2, jerk / k^3, so every limit still holds and the path is unchanged. A
        segment of zero duration (a move of zero length) becomes a dwell: it holds its state, at
        rest, for ``duration``."""
        if self.duration == 0.0:
            if np.any(self.v) or np.any(self.a):
                raise ValueError("stretched: a zero-duration segment that is not at rest cannot become a dwell")
            return PhaseSegment(duration=float(duration), t=self.t, p=self.p, v=self.v, a=self.a, j=self.j)
        k = duration / self.duration
        if k < 1.0 - 1e-12:
            raise ValueError(f"stretched: {duration} s is shorter than the segment's {self.duration} s")
        return PhaseSegment(duration=float(duration), t=self.t * k, p=self.p, v=self.v / k, a=self.a / k ** 2,
                            j=self.j / k ** 3)

    def extrema(self):
        """Analytic extremes over the whole segment, per joint: (q_min, q_max, |v|max, |a|max,
        |j|max) (:func:`phase_extrema`)."""
        return phase_extrema(self.t, self.j, self.a, self.v, self.p)


def phase_extrema(t, j, a, v, p):
    """Analytic extremes of constant-jerk phases, over the last axis (the phases): ``t``, ``j``
    (..., P) durations and jerks, ``a``, ``v``, ``p`` (..., P + 1) the states at the phase
    boundaries. Returns (q_min, q_max, |v|max, |a|max, |j|max), each (...): one segment's per
    joint (:meth:`PhaseSegment.extrema`) or a stack's (:meth:`PhaseStack.extrema`); NaN where
    any of a joint's numbers is NaN (a NaN extreme fails the verifier).

    Position extremes lie at phase boundaries or where v(s) = 0 inside a phase; velocity
    extremes at boundaries or where a(s) = 0; acceleration is piecewise linear.
    """
    T, j0, a0, v0, p0 = t, j, a[..., :-1], v[..., :-1], p[..., :-1]
    live = T > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        # v(s) = v + a s + j s^2 / 2 = 0: two roots where j != 0, one where only a != 0
        disc = a0 * a0 - 2.0 * j0 * v0
        sq = np.sqrt(np.where(disc >= 0, disc, np.nan))
        quad = j0 != 0.0
        r1 = np.where(quad, (-a0 + sq) / j0, np.where(a0 != 0.0, -v0 / a0, np.nan))
        r2 = np.where(quad, (-a0 - sq) / j0, np.nan)
        s_a = np.where(quad, -a0 / j0, np.nan)           # a(s) = a + j s = 0
    cand_q = [p]
    for r in (r1, r2):
        inside = live & (r > 0.0) & (r < T)
        qr = p0 + r * (v0 + r * (a0 / 2.0 + r * j0 / 6.0))
        # a root outside its phase stands in as the phase's start, a candidate already: the same
        # extremes, and a NaN boundary position is not passed over (np.min, not np.nanmin)
        cand_q.append(np.where(inside, qr, p0))
    inside = live & (s_a > 0.0) & (s_a < T)
    v_ext = np.where(inside, np.abs(v0 + s_a * (a0 + s_a * j0 / 2.0)), 0.0)
    allq = np.concatenate(cand_q, axis=-1)
    qmin, qmax = np.min(allq, axis=-1), np.max(allq, axis=-1)
    phases = t.shape[-1]
    vmax = np.maximum(np.abs(v).max(axis=-1), v_ext.max(axis=-1) if phases else 0.0)
    amax = np.abs(a).max(axis=-1)
    jmax = np.abs(j).max(axis=-1) if phases else np.zeros(t.shape[:-1])
    return qmin, qmax, vmax, amax, jmax


def profile_values(traj, into: list, brakes: bool = True) -> bool:
    """Append a ruckig ``Trajectory``'s profiles to the flat list ``into``, joint by joint
    ``t (7), j (7), p (8), v (8), a (8)`` (38 numbers); False (and ``into`` unchanged) when a
    joint brakes first or the profile has other lengths (then :func:`phase_segment` reads it).
    ``brakes=False``: the caller knows the move has no brake pre-phase (a move from rest), and
    the check is skipped."""
    profiles = traj.profiles[0]          # one copy of ruckig's profiles (each access copies them all)
    if brakes and any(pr.brake.duration > 0 for pr in profiles):
        return False
    mark = len(into)
    ext = into.extend
    for pr in profiles:        # (30 conversions of ruckig's arrays to lists: 0.38 us each, the floor)
        ext(pr.t)
        ext(pr.j)
        ext(pr.p)
        ext(pr.v)
        ext(pr.a)
    if len(into) - mark != 38 * len(profiles):
        del into[mark:]
        return False
    return True


def profile_array(traj):
    """A ruckig ``Trajectory`` without brake pre-phases as one (n, 38) array (the layout of
    :func:`profile_values`, one conversion: numpy's nested-list path is slower); None when a joint
    brakes first (or the profile has other lengths)."""
    flat: list[float] = []
    if not profile_values(traj, flat):
        return None
    return np.array(flat, dtype=float).reshape(-1, 38)


def batch_rows(X: np.ndarray, durations) -> list[PhaseSegment]:
    """The PhaseSegments of the rows of the batch ``X`` (R, n, 38) in :func:`profile_values`'
    layout (``durations[r]`` each), each marked as its row (``_batch``, ``_row``: the class
    docstring) and holding nothing else: its arrays are views of the row made when they are read
    (:class:`_BatchRow`). Built without the frozen dataclass's ``__init__``, whose six
    ``object.__setattr__`` calls and the two marks cost 3.4 us a move against about 1 us (a ptp
    plan makes one per move): the same attributes (tested)."""
    out: list[PhaseSegment] = []
    for r, d in enumerate(durations):
        seg = _NEW(_BatchRow)
        seg.__dict__.update(duration=d, _batch=X, _row=r)
        out.append(seg)
    return out


class _RowView:
    """A field of a :class:`_BatchRow`: the columns ``cols`` of its batch row, as a new view each
    time it is read; a value the dataclass's ``__init__`` sets (:func:`dataclasses.replace`) is
    kept and read instead."""

    __slots__ = ("name", "cols")

    def __init__(self, name: str, cols: slice):
        self.name, self.cols = name, cols

    def __get__(self, seg, cls=None):
        if seg is None:
            return self
        d = seg.__dict__
        own = d.get(self.name)
        return own if own is not None else d["_batch"][d["_row"], :, self.cols]

    def __set__(self, seg, value) -> None:
        seg.__dict__[self.name] = value


class _BatchRow(PhaseSegment):
    """A :class:`PhaseSegment` read from row ``_row`` of a batch ``_batch`` (:func:`batch_rows`).
    Its five arrays are views made when read, not kept: five views and their shape and stride
    blocks were 0.9 kB a move, 9.1 MB of a 10,000-waypoint plan's 92 MB (tracemalloc). The same
    fields, values, repr and frozen fields as the dataclass's (tested)."""

    t = _RowView("t", slice(0, 7))
    j = _RowView("j", slice(7, 14))
    p = _RowView("p", slice(14, 22))
    v = _RowView("v", slice(22, 30))
    a = _RowView("a", slice(30, 38))

    def __repr__(self) -> str:
        return PhaseSegment.__repr__(self).replace(type(self).__qualname__, PhaseSegment.__qualname__, 1)


_NEW = object.__new__


def _rows_of_one_batch(segments, X: np.ndarray) -> bool:
    """Whether ``segments`` are consecutive rows of the batch ``X`` (:func:`batch_rows`), checked in
    C-level loops (a Python loop over the segments cost 2 us each)."""
    S = len(segments)
    batches = set(map(id, map(getattr, segments, repeat("_batch", S), repeat(None, S))))
    if batches != {id(X)}:
        return False
    rows = list(map(getattr, segments, repeat("_row", S), repeat(-1, S)))
    return rows == list(range(rows[0], rows[0] + S))


def segment_of_row(X: np.ndarray, duration: float) -> PhaseSegment:
    """The PhaseSegment of one (n, 38) profile array (:func:`profile_values`' layout), as views."""
    return PhaseSegment(duration=duration, t=X[:, :7], j=X[:, 7:14], p=X[:, 14:22], v=X[:, 22:30], a=X[:, 30:38])


def phase_segment(traj) -> PhaseSegment:
    """A ruckig ``Trajectory``'s per-joint profiles (brake pre-phases included) as one PhaseSegment."""
    X = profile_array(traj)
    if X is not None:                 # the common case: 7 phases on every joint
        return segment_of_row(X, float(traj.duration))
    profiles = traj.profiles[0]
    brakes = [pr.brake for pr in profiles]
    rows = []
    n = len(profiles)
    for pr, b in zip(profiles, brakes):
        t, j = list(pr.t), list(pr.j)
        p, v, a = list(pr.p), list(pr.v), list(pr.a)
        if b.duration > 0:
            t, j = list(b.t) + t, list(b.j) + j
            bp, bv, ba = list(b.p), list(b.v), list(b.a)
            if not b.t[1] > 0.0:
                # ruckig leaves a zero-length second brake phase's start unwritten (whatever the
                # Trajectory held: zeros when new, the last move's values when reused): it is
                # the state where the brake ends and the profile begins
                bp[1], bv[1], ba[1] = p[0], v[0], a[0]
            p, v, a = bp + p, bv + v, ba + a
        rows.append((t, j, p, v, a))
    P = max(len(r[0]) for r in rows)
    T = np.zeros((n, P))
    J = np.zeros((n, P))
    Pp, V, A = np.zeros((n, P + 1)), np.zeros((n, P + 1)), np.zeros((n, P + 1))
    for d, (t, j, p, v, a) in enumerate(rows):
        pad = P - len(t)   # a joint without brake phases: pad at the front with zero-length phases
        T[d, pad:], J[d, pad:] = t, j
        Pp[d, pad:], V[d, pad:], A[d, pad:] = p, v, a
        Pp[d, :pad], V[d, :pad], A[d, :pad] = p[0], v[0], a[0]
    return PhaseSegment(duration=float(traj.duration), t=T, p=Pp, v=V, a=A, j=J)


_EVAL_WORK = threading.local()


def _sample_kernel(numba):
    """The compiled :meth:`PhaseStack.evaluate_sorted` (:mod:`._sample_jit`)."""
    from ._sample_jit import evaluate_sorted
    return evaluate_sorted


def _warm_sample_kernel(evaluate_sorted) -> None:
    flat = np.zeros(8)
    out = np.zeros((4, 1, 1))
    evaluate_sorted(np.zeros(1, dtype=np.int64), np.zeros(1), 1, 7, flat, flat, flat, flat, flat, flat, np.ones(1),
                    out[0], out[1], out[2], out[3])


accel.register("sample", _sample_kernel, _warm_sample_kernel)


def _eval_work(m: int, n: int):
    """:meth:`PhaseStack.evaluate_sorted`'s temporaries for ``m`` samples of ``n`` joints, (m, n)
    each: the flat index (int64), then five float buffers; carved from one buffer kept per thread
    between calls (1.2 MB at SAMPLE_CHUNK samples). Fresh temporaries for every chunk cost a
    plan 100-1,100 page faults per 16k samples, depending on the allocator's state (glibc gives
    a heap top beyond its trim threshold back to the system): up to 2.6 ms of a 10 ms plan of
    200 moves (measured with ``getrusage``)."""
    size = m * n
    flat = getattr(_EVAL_WORK, "flat", None)
    if flat is None or flat.size < 6 * size:
        flat = _EVAL_WORK.flat = np.empty(6 * max(size, SAMPLE_CHUNK * 6))
    at = flat[:size].view(np.int64).reshape(m, n)
    return (at, *(flat[i * size:(i + 1) * size].reshape(m, n) for i in range(1, 6)))


class PhaseStack:
    """Many PhaseSegments of the same joint count as padded arrays, for evaluating and bounding
    them together (one numpy call per operation for all, instead of one per segment). Each
    segment's phases are padded at the end with zero-length phases that hold its final state,
    which leaves every phase start (a cumulative sum), phase index and value of
    :meth:`PhaseSegment.evaluate` and :meth:`PhaseSegment.extrema` exactly as they are for the
    segment alone."""

    def __init__(self, segments):
        S = len(segments)
        self.duration = np.array([s.duration for s in segments], dtype=float)
        X = getattr(segments[0], "_batch", None)
        if X is not None and _rows_of_one_batch(segments, X):
            # consecutive rows of one batch (a ptp plan's moves): views, no copy
            r0 = getattr(segments[0], "_row")
            B = X[r0:r0 + S]
            n, P = B.shape[1], 7
            self.count = np.full(S, P)
            self.t, self.j, self.p, self.v, self.a = B[..., :7], B[..., 7:14], B[..., 14:22], B[..., 22:30], B[..., 30:38]
        else:
            n = segments[0].t.shape[0]
            self.count = np.array([s.t.shape[1] for s in segments])        # each segment's own phase count
            P = int(self.count.max())
            if (self.count == P).all():           # no padding
                # (one concatenate of the (n, P) arrays, reshaped: np.stack's per-array reshaping cost more)
                self.t, self.j, self.p, self.v, self.a = (
                    np.concatenate([getattr(s, name) for s in segments]).reshape(S, n, -1) for name in "tjpva")
            else:
                self.t, self.j = np.zeros((S, n, P)), np.zeros((S, n, P))
                self.p, self.v, self.a = (np.empty((S, n, P + 1)) for _ in range(3))
                for k, s in enumerate(segments):
                    c = s.t.shape[1]
                    self.t[k, :, :c], self.j[k, :, :c] = s.t, s.j
                    for name in ("p", "v", "a"):
                        dst, src = getattr(self, name), getattr(s, name)
                        dst[k, :, :c + 1] = src
                        dst[k, :, c + 1:] = src[:, -1:]
        self.n, self.P = n, P
        self.starts = np.zeros((S, n, P + 1))
        np.cumsum(self.t, axis=2, out=self.starts[:, :, 1:])
        # a segment's own end: the start after its last real phase (the padding adds 0.0 to it)
        self.end = np.take_along_axis(self.starts, self.count[:, None, None], axis=2)[:, :, 0]

    def _sampling_tables(self):
        """What :meth:`evaluate_sorted` looks phases up in, built on its first call (the verifier
        only bounds a stack): every phase end's key ``segment + i end`` (S n P,), in the order of
        segment, joint and phase; its joint; ``t`` and ``j`` padded to P + 1 phases like ``p, v,
        a`` (a zero-length last phase of zero jerk), so that one index reads all six; and each
        segment's earliest joint end (a sample before it holds no joint)."""
        S, n, P = self.t.shape
        keys = np.empty((S, n, P), dtype=complex)
        keys.real = np.arange(S)[:, None, None]
        keys.imag = self.starts[:, :, 1:]
        joint = np.broadcast_to(np.arange(n)[None, :, None], (S, n, P)).reshape(-1)
        t1, j1 = np.zeros((S, n, P + 1)), np.zeros((S, n, P + 1))
        t1[:, :, :P], j1[:, :, :P] = self.t, self.j
        flat = tuple(x.reshape(-1) for x in (self.starts, t1, j1, self.a, self.v, self.p))
        self._tables = (keys.reshape(-1), joint, flat, self.end.min(axis=1))
        return self._tables

    def evaluate_sorted(self, seg: np.ndarray, tau: np.ndarray, out=None):
        """:meth:`PhaseSegment.evaluate` of segment ``seg[m]`` at its local time ``tau[m]``, for
        every m, the samples in order of segment and of time within a segment (what
        :func:`sample_segments` passes): (m, n) each, the same numbers bit for bit. A sample's
        phase is not counted phase end by phase end: one search finds, for every phase end, the
        first sample at or after it (the samples' keys ``seg + i tau`` are sorted, and numpy
        orders complex numbers by real part, then imaginary: the comparisons are ``seg`` and
        ``tau`` themselves, exact), and a running sum over the samples of those first samples
        gives each sample's count of phase ends at or before it, as the segment's evaluation
        counts them. The counts and indices are worked joint-major, (n, m), and the values
        sample-major, with no (m, 1) operand broadcast against an (m, n) one: numpy runs such an
        operation as m loops of n = 6 elements, 3-6x the time of one contiguous pass. ``out``:
        four (m, n) arrays to write q, qd, qdd and jerk into (returned)."""
        seg = np.asarray(seg)
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, self.duration[seg])
        m = len(tau)
        n, P = self.n, self.P
        if out is None:
            out = tuple(np.empty((m, n)) for _ in range(4))
        if m == 0:
            return out
        keys, joint, (starts, t1, j1, a1, v1, p1), end_min = getattr(self, "_tables", None) or self._sampling_tables()
        compiled = accel.kernel("sample")
        if compiled is not None and all(o.flags.c_contiguous for o in out):   # the same steps compiled (_sample_jit.py)
            end = self.__dict__.get("_end_flat")
            if end is None:
                end = self._end_flat = np.ascontiguousarray(self.end, dtype=float).reshape(-1)
            compiled(np.ascontiguousarray(seg, dtype=np.int64), tau, n, P, starts, t1, j1, a1, v1, p1, end, *out)
            return out
        s0, s1 = int(seg[0]), int(seg[-1]) + 1
        key = np.empty(m, dtype=complex)
        key.real, key.imag = seg, tau
        first = np.searchsorted(key, keys[s0 * n * P:s1 * n * P], side="left")
        # row d of the histogram: joint d's phase ends by the first sample at or after them
        first += joint[:len(first)] * (m + 1)
        k = np.bincount(first, minlength=n * (m + 1)).reshape(n, m + 1)[:, :m]
        np.cumsum(k, axis=1, out=k)
        # k counts the ends of the segments before a sample's too (P each): the flat index of
        # (segment, joint, phase) in the (S, n, P + 1) arrays is
        # seg (n (P + 1)) + d (P + 1) + k - P (seg - s0)
        k += (seg * (n * (P + 1) - P) + P * s0)[None, :]
        k += (np.arange(n) * (P + 1))[:, None]
        at, s, x, a, v, p = _eval_work(m, n)
        np.copyto(at, k.T)
        # (take's out= with mode="wrap": "raise" buffers; every index is in range)
        np.subtract(tau[:, None], starts.take(at, out=x, mode="wrap"), out=s)
        np.minimum(s, t1.take(at, out=x, mode="wrap"), out=s)
        q, qd, qdd, jk = out
        j1.take(at, out=jk, mode="wrap")
        a1.take(at, out=a, mode="wrap")
        v1.take(at, out=v, mode="wrap")
        p1.take(at, out=p, mode="wrap")
        # q = p + s * (v + s * (a / 2 + s * j / 6)), qd = v + s * (a + s * j / 2), qdd = a + s * j,
        # as evaluate() writes them (the same operations in the same order, into ``out``; the
        # additions' operands swapped, which IEEE addition leaves exact)
        np.multiply(s, jk, out=qdd)
        np.divide(qdd, 2.0, out=qd)
        np.divide(qdd, 6.0, out=q)
        qdd += a
        qd += a
        qd *= s
        qd += v
        a /= 2.0
        q += a
        q *= s
        q += v
        q *= s
        q += p
        # past a joint's own end (its last real phase's end: the padding's ends equal it) it holds
        # its final state; no sample of the chunk is there unless one reaches its segment's
        # earliest joint end
        if (tau >= end_min[seg]).any():
            r, c = np.nonzero(tau[:, None] >= self.end[seg])
            last = seg[r]
            q[r, c], qd[r, c], qdd[r, c] = self.p[last, c, -1], self.v[last, c, -1], self.a[last, c, -1]
            jk[r, c] = 0.0
        return q, qd, qdd, jk

    def extrema(self):
        """:meth:`PhaseSegment.extrema` of every segment: (S, n) each, the same numbers."""
        return phase_extrema(self.t, self.j, self.a, self.v, self.p)


# peaks of the quintic's derivatives for u in [0, 1]: s' max 15/8 at u = 1/2, |s''| max
# 10/sqrt(3) at u = (3 -+ sqrt 3)/6, |s'''| max 60 at u = 0, 1
S1_MAX, S2_MAX, S3_MAX = 15.0 / 8.0, 10.0 / np.sqrt(3.0), 60.0


@dataclass(frozen=True, eq=False)
class QuinticSegment:
    q0: np.ndarray
    q1: np.ndarray
    duration: float

    def evaluate(self, tau):
        u = np.clip(np.asarray(tau, dtype=float) / self.duration, 0.0, 1.0)[:, None]
        T, d = self.duration, (self.q1 - self.q0)[None, :]
        s = u ** 3 * (10 - 15 * u + 6 * u * u)
        s1 = 30 * u ** 2 * (1 - u) ** 2
        s2 = 60 * u * (1 - u) * (1 - 2 * u)
        s3 = 60 * (1 - 6 * u + 6 * u * u)
        return self.q0 + d * s, d * s1 / T, d * s2 / T ** 2, d * s3 / T ** 3

    def extrema(self):
        d = np.abs(self.q1 - self.q0)
        T = self.duration
        return (np.minimum(self.q0, self.q1), np.maximum(self.q0, self.q1), d * S1_MAX / T,
                d * S2_MAX / T ** 2, d * S3_MAX / T ** 3)


@dataclass(frozen=True, eq=False)
class SmoothSegment:
    """The part of the global time law between two waypoints (for the verifier)."""

    traj: Any          # toppra ParametrizeConstAccel (toppra has no type information)
    t0: float
    duration: float

    def evaluate(self, tau):
        t = np.clip(self.t0 + np.asarray(tau, dtype=float), 0.0, self.traj.duration)
        return (*const_accel_eval(self.traj, t), None)


def const_accel_eval(out, ts: np.ndarray):
    """``out.eval(ts), out.evald(ts), out.evaldd(ts)`` of a toppra ``ParametrizeConstAccel``, the
    same numbers bit for bit, in one vectorised pass: toppra finds the path parameter of each
    time in a Python loop, three times over. Falls back to toppra's own calls where the
    parametrisation does not have the attributes read here (another toppra version)."""
    ts = np.asarray(ts, dtype=float)
    try:
        t_k, u_k, v_k, s_k, path = out._ts, out._us, out._velocities, out._ss, out._path
    except AttributeError:
        return out.eval(ts), out.evald(ts), out.evaldd(ts)
    # toppra's ParametrizeConstAccel._eval_params, per element the same operations
    idx = np.searchsorted(t_k, ts, side="right") - 1
    idx = np.where(idx == len(u_k), idx - 1, idx)
    dt = ts - t_k[idx]
    us = u_k[idx]
    vs = v_k[idx] + dt * us
    ss = s_k[idx] + dt * v_k[idx] + 0.5 * dt ** 2 * us
    p1 = path(ss, 1)
    return (path(ss), np.multiply(p1, vs[:, np.newaxis]),
            np.multiply(path(ss, 2), vs[:, np.newaxis] ** 2) + np.multiply(p1, us[:, np.newaxis]))


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Samples of a whole job's motion at a fixed control period.

    Attributes
    ----------
    t : (M,)
        Time, s, from 0; strictly increasing.
    q, qd, qdd : (M, 6)
        Controller joints (rad), velocities (rad/s), accelerations (rad/s^2).
    jerk : (M, 6) or None
        Where defined (ptp: piecewise constant).
    waypoint_sample : (N,) int
        Index of the sample at which each waypoint is reached (or passed closest, for blends).
    durations : (N,)
        Duration of each move (into waypoint i), s.
    mode : str
    dt : float
        The control period, s.
    segments : list
        The continuous segments the samples came from (for the verifier).
    segment_start : (N,)
        Start time of each segment, s.
    notes : list of str
        Decisions the time law took (e.g. a blend reduced to a stop), for the plan report.
    moves : tuple of str
        What each move goes to (``"waypoints[3]"``, ``"return home"``), when the caller said.
    pl : tuple of int
        The blending level each move was timed with (``ptp``: after the exact stops at linear
        moves and any blend dropped; ``fixed``: 0), for the program; empty when the time law
        does not say (``smooth``).
    corners : dict
        The blended corners between linear moves: waypoint index -> zone radius, m
        (:mod:`planner.timing.blend`).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray | None
    waypoint_sample: np.ndarray
    durations: np.ndarray
    mode: str
    dt: float
    segments: list = field(repr=False)
    segment_start: np.ndarray = field(repr=False)
    notes: list = field(default_factory=list)
    moves: tuple = ()
    pl: tuple = ()
    corners: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return float(self.t[-1])


#: the most samples one trajectory may have: 4 arrays of (M, 6) float64 are 192 bytes a sample,
#: so 5e6 samples are about 1 GB (a 5.5 h program at 4 ms)
MAX_SAMPLES = 5_000_000


#: samples evaluated per PhaseStack call in :func:`sample_segments`: bounds its temporaries,
#: and keeps them in the cache. Measured (200 moves, 16k samples, CPU time, same run, the
#: joint-major lookup): 1,024 / 2,048 / 4,096 / 8,192 samples a chunk 1.33 / 1.19 / 1.0 /
#: 1.6-2.0x the sampling time at 4,096
SAMPLE_CHUNK = 1 << 12
#: segments stacked together in :func:`sample_segments` (a stack is 300 bytes a segment)
STACK_CHUNK = 1 << 10


def _sample_arrays(m: int):
    """q, qd, qdd and jerk, (m, 6) each, as views of one allocation. Four separate ones cost a
    repeated plan 2 ms of page faults per 16k samples here (of a 7.5 ms sampling; ``getrusage``:
    858 minor faults a call with four, 0 with one): glibc gave the four blocks back to the
    system when they were freed and every plan touched fresh pages, one block of their size it
    keeps for the next (its mmap and trim thresholds follow the largest block freed)."""
    return tuple(np.empty((4, m, 6)))


def sample_segments(segments, durations: np.ndarray, dt: float):
    """Sample consecutive segments on one grid of period ``dt``; the segment ends (multiples of
    ``dt`` when the time law discretised them) and the final time are samples."""
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    T = float(starts[-1])
    n = int(np.floor(T / dt + 1e-9))
    if n + 2 > MAX_SAMPLES:
        from ..errors import TimingError
        raise TimingError(f"dt: a {T:.6g} s trajectory at {dt * 1e3:g} ms is {n + 1} samples, above the limit of "
                          f"{MAX_SAMPLES} (about {MAX_SAMPLES * 192 / 1e9:.1f} GB of samples): use a longer control period")
    # (k dt in place, and the final time in the one array: no temporaries of the samples' length)
    tail = T - n * dt > 1e-9
    t = np.arange(n + 1 + tail, dtype=float)
    t *= dt
    if tail:
        t[-1] = T
    q, qd, qdd, jk = _sample_arrays(len(t))
    # t is sorted, so each segment's samples are one slice: [bounds[i], bounds[i + 1]), from the
    # first sample at or after its start (the last segment's to the end; no per-sample array of
    # segment numbers: seg_of() gives a chunk's)
    S = len(segments)
    bounds = np.empty(S + 1, dtype=np.intp)
    bounds[0], bounds[S] = 0, len(t)
    bounds[1:S] = np.searchsorted(t, starts[1:S], side="left")

    def seg_of(i):
        return np.searchsorted(bounds, i, side="right") - 1
    # the joint-space constant-jerk segments all at once (PhaseStack), the others one by one
    phase = [i for i, seg in enumerate(segments) if isinstance(seg, PhaseSegment) and seg.t.shape[0] == 6]
    stack_of = np.full(len(segments), -1)
    # in groups of segments (each group's stack a few MB whatever the plan's length), each
    # group's samples in chunks: evaluate's dozen (m, 6) temporaries stay in the cache (each
    # sample's values are elementwise: the same numbers in any grouping and chunking)
    for g0 in range(0, len(phase), STACK_CHUNK):
        group = phase[g0:g0 + STACK_CHUNK]
        stack_of[group] = np.arange(len(group))
        if group[-1] - group[0] == len(group) - 1:          # consecutive segments: one slice of samples
            lo, hi = int(bounds[group[0]]), int(bounds[group[-1] + 1])
            at = None
            m = hi - lo
        else:
            at = np.concatenate([np.arange(bounds[i], bounds[i + 1]) for i in group])
            m = len(at)
        if not m:
            continue
        stack = PhaseStack([segments[i] for i in group])
        for c0 in range(0, m, SAMPLE_CHUNK):
            if at is None:
                c = slice(lo + c0, lo + min(m, c0 + SAMPLE_CHUNK))
                so = seg_of(np.arange(c.start, c.stop))
                stack.evaluate_sorted(stack_of[so], t[c] - starts[so], out=(q[c], qd[c], qdd[c], jk[c]))
            else:
                ci = at[c0:c0 + SAMPLE_CHUNK]
                so = seg_of(ci)
                q[ci], qd[ci], qdd[ci], jk[ci] = stack.evaluate_sorted(stack_of[so], t[ci] - starts[so])
    is_phase = np.zeros(len(segments), dtype=bool)
    is_phase[phase] = True
    for i, seg in enumerate(segments):
        a, b = bounds[i], bounds[i + 1]
        if b > a and not is_phase[i]:
            q[a:b], qd[a:b], qdd[a:b], jk[a:b] = seg.evaluate(t[a:b] - starts[i])
    return t, q, qd, qdd, jk, nearest_samples(t, starts[1:]), starts[:-1]


def nearest_samples(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Index of the sample of sorted ``t`` nearest to each of ``times`` (the first on a tie, as
    ``argmin(|t - x|)``)."""
    k = np.searchsorted(t, times, side="left")
    lo = np.clip(k - 1, 0, len(t) - 1)
    hi = np.clip(k, 0, len(t) - 1)
    return np.where(np.abs(t[lo] - times) <= np.abs(t[hi] - times), lo, hi).astype(np.int64)
