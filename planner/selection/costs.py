"""Cost terms of the branch selection, each a small named function behind one interface.

Like descartes_light's state and edge evaluators: a *node* term scores each candidate of one
rung, ``(K,)``; an *edge* term scores every pair of consecutive candidates, ``(Kb, Ka)`` (to,
from); a term returns ``inf`` where a hard constraint forbids the candidate or the move. The weights
come from a :class:`~planner.selection.weights.Profile`; a term whose weight is 0 is skipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kinematics import accel
from kinematics.labels import BRANCH_LABELS
from kinematics.variants import Variants

from .weights import Profile

if TYPE_CHECKING:
    from robots import RobotSpec


@dataclass(frozen=True, eq=False)
class Context:
    """What the terms may read besides the candidates."""

    robot: RobotSpec
    profile: Profile
    fj: np.ndarray         # (W,) joint feed percent of each waypoint's move
    theta5_offset: float   # D-H offset and sign of J5 (wrist-crossing test in D-H terms)
    theta5_sign: float


@dataclass(frozen=True, eq=False)
class Side(Variants):
    """One rung as the terms see it (the start configuration is a rung of one): the in-limit
    joint vectors with their branch and singularity measures (:class:`kinematics.variants.Variants`)
    and ``limit_margin`` (K,), the smallest distance (rad) of any joint to its limit. A
    :class:`~planner.selection.candidates.Rung` is one, with where each candidate came from."""

    limit_margin: np.ndarray


def _hinge(x: np.ndarray, threshold: float) -> np.ndarray:
    """(1 - x / threshold)^2 below the threshold, 0 above: smooth, 1 at x = 0."""
    return np.square(np.clip(1.0 - x / threshold, 0.0, None))


# ----------------------------------------------------------------------------- node terms
def wrist_singularity(ctx: Context, s: Side) -> np.ndarray:
    return ctx.profile.wrist * _hinge(s.sin_theta5, math.sin(math.radians(ctx.profile.wrist_threshold_deg)))


def shoulder_singularity(ctx: Context, s: Side) -> np.ndarray:
    return ctx.profile.shoulder * _hinge(s.shoulder_m, ctx.profile.shoulder_threshold_mm / 1000.0)


def elbow_singularity(ctx: Context, s: Side) -> np.ndarray:
    return ctx.profile.elbow * _hinge(s.elbow, ctx.profile.elbow_threshold)


def limit_margin(ctx: Context, s: Side) -> np.ndarray:
    return ctx.profile.limit * _hinge(s.limit_margin, math.radians(ctx.profile.limit_threshold_deg))


def clearance_penalty(profile: Profile, dist_m: np.ndarray, clearance_m: float) -> np.ndarray:
    """The soft clearance term of candidates at least distance ``dist_m`` (K,) from anything
    checked (:mod:`planner.cell`): ``clearance * (1 - (d - c) / threshold)^2`` within the
    threshold above the clearance ``c``, 0 farther. A node term, added by
    :mod:`planner.selection.collision` (only a job with a cell has the distances)."""
    return profile.clearance * _hinge(np.maximum(np.asarray(dist_m) - clearance_m, 0.0),
                                      profile.clearance_threshold_mm / 1000.0)


# ----------------------------------------------------------------------------- edge terms
# An edge term returns the (Kb, Ka) matrix [to, from]: the DP's min and argmin then run along
# contiguous rows. The sides may carry leading batch dimensions (``q`` (B, K, 6), ``branch`` (B, K),
# ``i`` (B,) move indices): the term then returns (B, Kb, Ka), B moves at once, each entry the
# same number as the move alone (every operation is elementwise). With ``pair=True`` the two sides
# are the same length (consecutive candidates of one path, ``i`` an array of move indices) and the
# term returns the (n,) costs of those moves: the cost breakdown of the chosen path, vectorised.

#: Which candidate fields each term reads (the recursion stacks only these, rung batch by batch).
READS = {"motion": ("q",), "time": ("q",), "wrist_cross": ("q",), "config_change": ("branch",), "max_step": ("q",),
         "wrist": ("sin_theta5",), "shoulder": ("shoulder_m",), "elbow": ("elbow",), "limit": ("limit_margin",)}


class Scratch:
    """Reusable work buffers of one selection call: :meth:`take` hands out a view of a buffer
    kept under a name, grown when a larger shape is asked for.

    The DP computes its edge terms batch after batch in arrays of the same few sizes (0.5 MB
    each); fresh ones every batch cost a page fault per 4 KB page touched (the allocator gives
    such blocks back to the system when they are freed): 0.79 s against 0.45 s for the
    10,000 x 64 ladder with the uniform profile (same run, ``MALLOC_TRIM_THRESHOLD_`` set high
    for the second). One ``Scratch`` per call: nothing is shared between threads or calls."""

    def __init__(self) -> None:
        self._bufs: dict[str, np.ndarray] = {}
        self._views: dict[tuple, np.ndarray] = {}     # (name, shape, dtype) -> its view, while valid

    def take(self, name: str, shape: tuple[int, ...], dtype=np.float64) -> np.ndarray:
        """An uninitialised array of ``shape`` (C order), the same memory on every call with
        ``name`` (a caller must be done with the previous one). A name holds one dtype."""
        key = (name, shape, dtype)
        view = self._views.get(key)
        if view is not None:
            return view
        n = math.prod(shape)
        buf = self._bufs.get(name)
        if buf is None or buf.size < n or buf.dtype != dtype:
            buf = self._bufs[name] = np.empty(n, dtype=dtype)
            self._views = {k: v for k, v in self._views.items() if k[0] != name}
        view = self._views[key] = buf[:n].reshape(shape)
        return view


def _buffer(work: Scratch | None, name: str, shape: tuple[int, ...]) -> np.ndarray:
    return np.empty(shape) if work is None else work.take(name, shape)


def pairwise(xb: np.ndarray, xa: np.ndarray, metric: str, out: np.ndarray | None = None,
             work: Scratch | None = None) -> np.ndarray:
    """Distances between every row of ``xb`` (..., Kb, n) and of ``xa`` (..., Ka, n): (..., Kb, Ka),
    ``cityblock`` (sum_j |xb_j - xa_j|, summed in order j = 0, 1, ...) or ``chebyshev``
    (max_j |xb_j - xa_j|); the same numbers as ``scipy.spatial.distance.cdist`` (tested).

    Plain numpy, one coordinate at a time over the whole (..., Kb, Ka) block (never the
    (..., Kb, Ka, n) differences). Each coordinate's differences ``xb_j - xa_j`` come from a
    matrix product ``[xb_j, 1] @ [1, -xa_j]`` (inner dimension 2): both products are exact, so
    each entry is the one rounding of ``xb_j - xa_j``, bit for bit the broadcast subtraction,
    written about twice as fast as numpy's broadcasting loop over short rows (measured).

    ``out`` (C-contiguous, the result's shape) receives the result; ``work`` lends the
    temporaries (:class:`Scratch`); without them they are allocated."""
    reduce = {"cityblock": np.add, "chebyshev": np.maximum}[metric]
    if xb.ndim == 3 and xa.ndim == 3 and xa.shape[0] in (1, xb.shape[0]):
        compiled = accel.kernel("pairwise")       # None unless the compiled kernels are on
        if compiled is not None:
            if out is None:
                out = np.empty(xb.shape[:2] + xa.shape[1:2])
            # C-contiguous operands, the layout it was compiled for (a block of rows is a strided view)
            compiled(np.ascontiguousarray(xb), np.ascontiguousarray(xa), reduce is np.maximum, out)
            return out
    if xb.ndim == 3 and xa.ndim == 3 and xa.shape[-2] < SHORT_ROWS:
        return _pairwise_batch_inner(xb, xa, reduce, out, work)
    (kb, n), ka = xb.shape[-2:], xa.shape[-2]
    lead_b, lead_a = xb.shape[:-2], xa.shape[:-2]
    shape = (lead_b if lead_b == lead_a else np.broadcast_shapes(lead_b, lead_a)) + (kb, ka)
    lhs = _buffer(work, "pairwise.lhs", lead_b + (n, kb, 2))   # leading dimensions broadcast in the products
    lhs[..., 0] = xb.swapaxes(-1, -2)
    lhs[..., 1] = 1.0
    rhs = _buffer(work, "pairwise.rhs", lead_a + (n, 2, ka))
    rhs[..., 0, :] = 1.0
    np.negative(xa.swapaxes(-1, -2), out=rhs[..., 1, :])
    if out is None:
        out = np.empty(shape)
    np.matmul(lhs[..., 0, :, :], rhs[..., 0, :, :], out=out)
    np.abs(out, out=out)
    tmp = _buffer(work, "pairwise.tmp", shape)
    for j in range(1, n):
        np.matmul(lhs[..., j, :, :], rhs[..., j, :, :], out=tmp)
        np.abs(tmp, out=tmp)
        reduce(out, tmp, out=out)
    return out


#: Below this many candidates in the earlier rung, a batch of moves is computed with the batch
#: innermost, (Kb, Ka, B): numpy's loops then run over B contiguous entries instead of rows of
#: Ka, and one matrix product per move (the other layout) would cost more in calls than in work.
#: Measured (20k x 16, blocks of 128 moves, same run): 0.37x the time of the matrix products.
SHORT_ROWS = 32


def _pairwise_batch_inner(xb: np.ndarray, xa: np.ndarray, reduce, out=None, work=None) -> np.ndarray:
    """:func:`pairwise` of (B, Kb, n) and (B or 1, Ka, n) with the batch innermost: the same
    subtractions and the same order of the sum, then one transposing copy to (B, Kb, Ka)."""
    tb = np.ascontiguousarray(xb.transpose(2, 1, 0))       # (n, Kb, B)
    ta = np.ascontiguousarray(xa.transpose(2, 1, 0))       # (n, Ka, B or 1)
    B = max(tb.shape[2], ta.shape[2])
    inner = _buffer(work, "pairwise.inner", (tb.shape[1], ta.shape[1], B))
    np.subtract(tb[0][:, None, :], ta[0][None, :, :], out=inner)
    np.abs(inner, out=inner)
    tmp = _buffer(work, "pairwise.tmp", inner.shape)
    for j in range(1, tb.shape[0]):
        np.subtract(tb[j][:, None, :], ta[j][None, :, :], out=tmp)
        np.abs(tmp, out=tmp)
        reduce(inner, tmp, out=inner)
    if out is None:
        return np.ascontiguousarray(inner.transpose(2, 0, 1))
    np.copyto(out, inner.transpose(2, 0, 1))
    return out


def joint_motion(ctx: Context, a: Side, b: Side, i, pair: bool = False, out=None, work=None) -> np.ndarray:
    """The paper's weighted minimum rotary angle: ``sum_j w_j |dq_j|`` (rad).

    (Every edge term: ``out``, the result's (..., Kb, Ka) array to write, and ``work``, a
    :class:`Scratch` for its temporaries, are optional; the numbers are the same.)"""
    w = ctx.profile.motion * np.asarray(ctx.profile.joint_weights)   # >= 0: |w dq| = w |dq|
    if pair:
        return np.abs(b.q - a.q) @ w
    return pairwise(b.q * w, a.q * w, "cityblock", out, work)


def move_time(ctx: Context, a: Side, b: Side, i, pair: bool = False, out=None, work=None) -> np.ndarray:
    """``max_j |dq_j| / (v_j fj / 100)`` (s): the duration of a synchronised MOVJ at full speed."""
    v = np.asarray(ctx.robot.max_vel)
    if pair:
        return ctx.profile.time * (np.abs(b.q - a.q) / (v[None, :] * (ctx.fj[i] / 100.0)[:, None])).max(axis=1)
    s = 1.0 / (v * (np.asarray(ctx.fj[i])[..., None] / 100.0))      # (6,), or (B, 6) for B moves
    s = s[..., None, :]
    d = pairwise(b.q * s, a.q * s, "chebyshev", out, work)
    return np.multiply(ctx.profile.time, d, out=d)


def crosses_pi_multiple(ta, tb) -> np.ndarray:
    """True where a multiple of pi lies strictly between ``ta`` and ``tb`` (broadcast): the
    number of integers strictly between x = lo/pi and y = hi/pi is ceil(y) - floor(x) - 1."""
    lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
    return np.ceil(hi / math.pi) - np.floor(lo / math.pi) >= 2.0


def theta5_dh(ctx: Context, q: np.ndarray) -> np.ndarray:
    return ctx.theta5_offset + ctx.theta5_sign * q[..., 4]


def wrist_crossing(ctx: Context, a: Side, b: Side, i, pair: bool = False, out=None, work=None) -> np.ndarray:
    """A MOVJ interpolates theta5 linearly; it passes the wrist singularity when a multiple of
    pi (D-H theta5 = 0 or 180 deg) lies strictly between the two ends: with x = theta5 / pi at
    the ends, when ``ceil(max x) - floor(min x) >= 2`` (:func:`crosses_pi_multiple`)."""
    if pair:
        return ctx.profile.wrist_cross * crosses_pi_multiple(theta5_dh(ctx, a.q), theta5_dh(ctx, b.q))
    xa, xb = theta5_dh(ctx, a.q) / math.pi, theta5_dh(ctx, b.q) / math.pi
    xa, xb = xa[..., None, :], xb[..., :, None]
    cross = (np.maximum(np.ceil(xb), np.ceil(xa)) - np.minimum(np.floor(xb), np.floor(xa))) >= 2.0
    return np.multiply(ctx.profile.wrist_cross, cross, out=out)


#: labels (shoulder, elbow, wrist) that differ between branches k and l
#: how many of the labels (shoulder, elbow, wrist) of branches k and l differ (the labels own the branch order)
_LABEL_DIFF = np.array([[sum(x != y for x, y in zip(BRANCH_LABELS[k], BRANCH_LABELS[m])) for m in range(8)]
                        for k in range(8)], dtype=float)


def config_change(ctx: Context, a: Side, b: Side, i, pair: bool = False, out=None, work=None) -> np.ndarray:
    """Count of configuration labels (shoulder, elbow, wrist) that differ."""
    if pair:
        return ctx.profile.config_change * _LABEL_DIFF[b.branch, a.branch]
    return np.multiply(ctx.profile.config_change, _LABEL_DIFF[b.branch[..., :, None], a.branch[..., None, :]], out=out)


def max_step(ctx: Context, a: Side, b: Side, i, pair: bool = False, out=None, work=None) -> np.ndarray:
    """Hard constraint: inf where any joint moves more than ``max_step_deg`` in one move."""
    s = 1.0 / np.radians(ctx.profile.max_step_deg)  # type: ignore[arg-type]  # not None: EDGE_TERMS runs this term only then
    if pair:
        return np.where((np.abs(b.q - a.q) * s).max(axis=1) > 1.0, np.inf, 0.0)
    d = pairwise(b.q * s, a.q * s, "chebyshev", out, work)
    far = d > 1.0
    d.fill(0.0)
    d[far] = np.inf
    return d


#: (name, function, active(profile)) — the order is the order of the cost breakdown.
NODE_TERMS = (
    ("wrist", wrist_singularity, lambda p: p.wrist > 0),
    ("shoulder", shoulder_singularity, lambda p: p.shoulder > 0),
    ("elbow", elbow_singularity, lambda p: p.elbow > 0),
    ("limit", limit_margin, lambda p: p.limit > 0),
)
EDGE_TERMS = (
    ("motion", joint_motion, lambda p: p.motion > 0),
    ("time", move_time, lambda p: p.time > 0),
    ("wrist_cross", wrist_crossing, lambda p: p.wrist_cross > 0),
    ("config_change", config_change, lambda p: p.config_change > 0),
    ("max_step", max_step, lambda p: p.max_step_deg is not None),
)
