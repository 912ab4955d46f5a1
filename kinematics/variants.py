"""Every 2*pi equivalent of each IK solution that lies inside the joint limits.

A revolute joint reaches the same pose at ``q + 2*pi*k`` for every integer ``k``; with limits
wider than 360 deg (J1 and J6 of ``lai6r`` span 720 deg, its J3 is [-270, 90]) several of them
are usable and the one a planner should take depends on where the arm comes from. This step
is kept apart from :func:`kinematics.ik` (fixed 8-branch shape) as opw_kinematics does.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import chain as chain_from
from itertools import product

import numpy as np

from . import accel
from .codegen import compiled, lit
from .fk import chain_of
from .solution import IKSolution
from .labels import BRANCH_LABELS, Label
from .tolerances import LIMIT_TOL_RAD, SAME_JOINTS_RAD

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, eq=False)
class Variants:
    """In-limit joint vectors of one pose.

    Attributes
    ----------
    q : (K, 6)
        Controller joints, rad. Ordered by branch, then lexicographically by joint value.
    branch : (K,) int
        The IK branch (slot of ``IKSolution.q``) each came from.
    label_index : (K,) int or None
        Its label, an index into :data:`~kinematics.labels.BRANCH_LABELS` (``IKSolution.label_index``:
        the branch itself for the closed-form classes).
    sin_theta5, shoulder_m, elbow : (K,)
        Singularity measures of the branch (see :class:`~kinematics.solution.IKSolution`).
    """

    q: np.ndarray
    branch: np.ndarray
    sin_theta5: np.ndarray
    shoulder_m: np.ndarray
    elbow: np.ndarray
    label_index: np.ndarray | None = field(default=None, kw_only=True)   # None: the branch is the label

    @property
    def labels(self) -> list[Label]:
        return [BRANCH_LABELS[int(k)] for k in (self.branch if self.label_index is None else self.label_index)]

    def __len__(self) -> int:
        return int(self.q.shape[0])


def expand_variants(robot, q: np.ndarray, ok: np.ndarray):
    """Vectorised expansion of every in-limit 2*pi equivalent.

    Parameters
    ----------
    q : (P, 6)
        Joint vectors (each joint the in-limit value nearest its wrapped value, as IK returns).
    ok : (P,) bool
        Which rows to expand (valid and within the limits).

    Returns
    -------
    rows : (K,) int
        Index into ``q`` of each variant (ascending).
    qs : (K, 6)
        The variants; within a row, lexicographic order of the joint values (ascending).

    Joint j of a variant is ``q_j + 2 pi m_j`` with ``m_j`` from ``ceil((lo_j - q_j) / 2 pi)``
    to ``floor((hi_j - q_j) / 2 pi)`` (the limits widened by ``LIMIT_TOL_RAD``), the last
    joint's ``m`` changing fastest. Computed joint by joint on contiguous columns (numpy's loops
    over rows of 6 are slow); a joint with a single choice in every row is computed once per
    row and then repeated, which is the same arithmetic (``m_j + 0``).
    """
    chain = chain_of(robot)
    idx = np.flatnonzero(ok)
    qT = np.ascontiguousarray(np.asarray(q, dtype=float)[idx].T)        # (6, P') columns
    lo = (chain.lower - LIMIT_TOL_RAD).tolist()
    hi = (chain.upper + LIMIT_TOL_RAD).tolist()
    P = qT.shape[1]
    m_lo = np.empty((6, P), dtype=np.int64)
    n = np.empty((6, P), dtype=np.int64)
    for j in range(6):
        m_lo[j] = np.ceil((lo[j] - qT[j]) / TWO_PI)
        n[j] = np.floor((hi[j] - qT[j]) / TWO_PI)
        n[j] -= m_lo[j] - 1                                              # m_hi - m_lo + 1
    np.maximum(n, 0, out=n)
    total = n.prod(axis=0)
    keep = total > 0
    if not keep.all():
        idx, qT, m_lo, n, total = idx[keep], qT[:, keep], m_lo[:, keep], n[:, keep], total[keep]
    single = (n == 1).all(axis=1)                                        # (6,): one choice in every row
    if single.all():                                                     # one variant per row
        qs = np.empty((len(idx), 6))
        for j in range(6):
            qs[:, j] = qT[j] + TWO_PI * m_lo[j]
        return idx, qs
    rep = np.repeat(np.arange(len(idx)), total)
    N = len(rep)
    starts = np.cumsum(total) - total
    t = np.arange(N) - np.repeat(starts, total)                          # the variant's rank within its row
    qs = np.empty((N, 6))
    stride = np.ones(len(idx), dtype=np.int64)                           # product of n over the later joints
    for j in range(5, -1, -1):
        if single[j]:
            qs[:, j] = (qT[j] + TWO_PI * m_lo[j])[rep]
        else:
            digit = t // stride[rep] if (stride != 1).any() else t.copy()
            digit %= n[j][rep]
            digit += m_lo[j][rep]
            qs[:, j] = qT[j][rep] + TWO_PI * digit
            stride = stride * n[j]
    return idx[rep], qs


def variants(robot, sol: IKSolution, index=()) -> Variants:
    """Every in-limit 2*pi equivalent of the valid solutions of one pose.

    Parameters
    ----------
    robot : robots.RobotSpec or Chain
    sol : IKSolution
        From :func:`kinematics.ik`.
    index : tuple, optional
        Which pose of a batched solution (default: ``sol`` holds a single pose).
    """
    chain = chain_of(robot)
    index = tuple(np.atleast_1d(index)) if not isinstance(index, tuple) else index
    if len(index) != len(sol.shape):
        raise ValueError(f"variants: index {index} does not address one pose of a solution with batch shape {sol.shape}")
    if not sol.shape:
        return _variants_single(chain, sol)
    q = sol.q[index]
    rows, qs = expand_variants(chain, np.where(np.isnan(q), 0.0, q), sol.within_limits[index])
    # drop repeats: branches that coincide at a singularity give the same joint vector
    keep: list[int] = []
    for i in range(len(qs)):
        if not any(np.all(np.abs(qs[i] - qs[j]) < SAME_JOINTS_RAD) for j in keep):
            keep.append(i)
    qs = qs[keep].reshape(-1, 6)
    br = rows[keep].astype(np.int64)
    return Variants(q=qs, branch=br, sin_theta5=sol.sin_theta5[index][br], shoulder_m=sol.shoulder_m[index][br],
                    elbow=sol.elbow[index][br], label_index=sol.label_index[index][br])


@lru_cache(maxsize=128)
def _limit_lists(chain) -> tuple[list[float], list[float]]:
    """``chain.lower - LIMIT_TOL_RAD`` and ``chain.upper + LIMIT_TOL_RAD`` as floats (the bounds
    of :func:`expand_variants`)."""
    return (chain.lower - LIMIT_TOL_RAD).tolist(), (chain.upper + LIMIT_TOL_RAD).tolist()


#: :func:`_expand_code`'s margin below one turn: far above the rounding of its quotients.
_ONE_TURN = TWO_PI - 1e-6


def _expand_code(chain) -> str:
    """The source of ``expand(q0, ..., q5) -> list of 6-tuples``: the 2*pi variants of one
    joint vector inside :func:`_limit_lists`' bounds in :func:`expand_variants`' order (the last
    joint fastest), the chain's bounds as literals. Per joint the values ``q + 2 pi m`` for
    ``m`` from ``ceil((lo - q) / 2 pi)`` to ``floor((hi - q) / 2 pi)``. For ``q`` in [lo, hi]
    within ``W = 2 pi - 1e-6`` of both bounds (``max(lo, hi - W) <= q <= min(hi, lo + W)``: for
    limits less than W apart, all of them; for +-180 deg, all but 1e-6 at each end) the
    quotients lie in (-1, 0] and [0, 1) even after rounding, so ``m = 0``: the one value is
    ``q + 2 pi * 0``, without the quotients."""
    lo, hi = _limit_lists(chain)
    src = ["def expand(q0, q1, q2, q3, q4, q5):", "    multi = False"]
    for j in range(6):
        L, H = lit(lo[j]), lit(hi[j])
        general = [f"m_lo = ceil(({L} - q{j}) / {lit(TWO_PI)})",
                   f"m_hi = floor(({H} - q{j}) / {lit(TWO_PI)})",
                   "if m_lo == m_hi:",
                   f"    c{j} = (q{j} + {lit(TWO_PI)} * m_lo,)",
                   "elif m_hi == m_lo + 1:   # the list below for two values, without its frame",
                   f"    c{j} = (q{j} + {lit(TWO_PI)} * m_lo, q{j} + {lit(TWO_PI)} * m_hi)",
                   "    multi = True",
                   "else:",
                   f"    c{j} = [q{j} + {lit(TWO_PI)} * m for m in range(m_lo, m_hi + 1)]",
                   "    multi = True"]
        a, b = max(lo[j], hi[j] - _ONE_TURN), min(hi[j], lo[j] + _ONE_TURN)
        if a <= b:
            src += [f"    if {lit(a)} <= q{j} <= {lit(b)}:", f"        c{j} = (q{j} + 0.0,)", "    else:"]
            src += ["        " + ln for ln in general]
        else:
            src += ["    " + ln for ln in general]
    src += ["    if multi:", "        return list(product(c0, c1, c2, c3, c4, c5))",
            "    return [(c0[0], c1[0], c2[0], c3[0], c4[0], c5[0])]"]
    return "\n".join(src) + "\n"


@lru_cache(maxsize=128)
def _expand_fn(chain):
    """:func:`_expand_code` of ``chain``, compiled once per set of limits
    (:func:`kinematics.codegen.compiled`)."""
    env = {"ceil": math.ceil, "floor": math.floor, "product": product}
    lo, hi = _limit_lists(chain)
    return compiled(("variants", tuple(lo), tuple(hi)), lambda: _expand_code(chain), ("expand",), env, "variants")


@lru_cache(maxsize=128)
def _kernel_bounds(chain):
    """:func:`_limit_lists` as arrays for the compiled variants, or None where a joint's limits
    span 15 turns or more (the kernel keeps at most 16 values per joint)."""
    lo, hi = _limit_lists(chain)
    if any(h - l >= 15 * TWO_PI for l, h in zip(lo, hi)):
        return None
    return np.array(lo), np.array(hi)


def _plain(a: np.ndarray, dtype) -> np.ndarray:
    """``a`` as the compiled kernels take it: C-contiguous and writeable (another layout or a
    read-only array is another type to numba, compiled on first sight)."""
    if a.dtype == dtype and a.flags.c_contiguous and a.flags.writeable:
        return a
    return np.array(a, dtype=dtype, order="C")


def _variants_compiled(kern, bounds, sol: IKSolution) -> Variants:
    """:func:`_variants_single` by the compiled kernel (:mod:`kinematics._variants_jit`): the
    same joint vectors, branches and measures, laid out the same way."""
    meas = sol.__dict__.get("_branch_measures")   # the compiled solver's (K, 3) measures, flattened
    meas = meas.reshape(-1, 3) if meas is not None else np.stack([sol.sin_theta5, sol.shoulder_m, sol.elbow], axis=1)
    buf, b = kern(_plain(sol.q, np.float64), _plain(sol.within_limits, np.bool_), bounds[0], bounds[1],
                  SAME_JOINTS_RAD, _plain(meas, np.float64))
    n = len(b)
    return Variants(q=buf[:6 * n].reshape(-1, 6), branch=b, sin_theta5=buf[6 * n:7 * n], shoulder_m=buf[7 * n:8 * n],
                    elbow=buf[8 * n:], label_index=b.copy() if sol._label_index is None else sol.label_index[b])


def _variants_single(chain, sol: IKSolution) -> Variants:
    """:func:`variants` of a single-pose solution (batch shape ()) in plain floats: the same
    arithmetic as :func:`expand_variants` (``q + 2 pi (m_lo + digit)``, digits of the last joint
    fastest; per branch :func:`_expand_code`) and the same repeat test, without a numpy call per
    pair of variants. The singularity measures of the spherical solvers' single-pose answers are
    read from their lists (:func:`_measure_lists`), not through the expanded (8,) arrays. With
    the compiled kernels on (:mod:`kinematics.accel`), their twin computes it."""
    kern = accel.kernel("variants")
    if kern is not None:
        bounds = _kernel_bounds(chain)
        if bounds is not None:
            return _variants_compiled(kern, bounds, sol)
    expand = _expand_fn(chain)
    qf = sol.q.reshape(-1).tolist()
    ok = sol.within_limits.tolist()
    same = SAME_JOINTS_RAD
    out: list[tuple[float, ...]] = []
    br: list[int] = []
    kept: dict[int, list[tuple[float, ...]]] = {}   # per branch, its variants kept so far
    bases: list[tuple[int, list[float], float]] = []
    for k in range(len(ok)):
        if not ok[k]:
            continue
        qk = qf[6 * k:6 * k + 6]
        if qk[0] != qk[0] or qk[1] != qk[1] or qk[2] != qk[2] or qk[3] != qk[3] or qk[4] != qk[4] or qk[5] != qk[5]:
            qk = [0.0 if x != x else x for x in qk]
        # a variant of this branch can repeat one of branch k' only if the two branches' joints
        # agree modulo 2 pi (variants of one branch differ by 2 pi somewhere): compare with
        # those branches' variants only (1e-9: far looser than SAME_JOINTS_RAD plus round-off).
        # J4 first, where the two wrists of one arm differ by pi, on J4 mod 2 pi: within 1e-8
        # of each other (or of 2 pi apart) wherever the 1e-9 test can pass (fmod is exact)
        w3 = qk[3] % TWO_PI
        near: list[tuple[float, ...]] = []
        for kk, qb, wb in bases:
            dw = w3 - wb
            if 1e-8 <= dw <= TWO_PI - 1e-8 or -TWO_PI + 1e-8 <= dw <= -1e-8:
                continue
            for j in (3, 1, 2, 4, 5, 0):
                d = qk[j] - qb[j]
                if abs(d - TWO_PI * round(d / TWO_PI)) >= 1e-9:
                    break
            else:
                near += kept[kk]
        bases.append((k, qk, w3))
        mine = expand(*qk)
        if near:   # drop repeats: branches that coincide at a singularity give the same joint vector
            mine = [v for v in mine if not any(
                abs(v[0] - w[0]) < same and abs(v[1] - w[1]) < same and abs(v[2] - w[2]) < same
                and abs(v[3] - w[3]) < same and abs(v[4] - w[4]) < same and abs(v[5] - w[5]) < same for w in near)]
        kept[k] = mine
        out += mine
        br += [k] * len(mine)
    flat = list(chain_from.from_iterable(out))
    b = np.array(br, dtype=np.int64)
    measures = _measure_lists(sol, br)
    if measures is not None:   # the joints and the three measures in one buffer, each a view of it
        n = len(br)
        sin5, shoulder, elbow = measures
        buf = np.frombuffer(array("d", flat + sin5 + shoulder + elbow), dtype=np.float64)
        return Variants(q=buf[:6 * n].reshape(-1, 6), branch=b, sin_theta5=buf[6 * n:7 * n],
                        shoulder_m=buf[7 * n:8 * n], elbow=buf[8 * n:], label_index=b.copy())
    q = np.frombuffer(array("d", flat), dtype=np.float64).reshape(-1, 6)
    return Variants(q=q, branch=b, sin_theta5=sol.sin_theta5[b],
                    shoulder_m=sol.shoulder_m[b], elbow=sol.elbow[b], label_index=sol.label_index[b])


def _measure_lists(sol: IKSolution, br: list[int]):
    """``(sin_theta5, shoulder_m, elbow)`` of branches ``br`` as lists, read from the compact
    lists of a spherical single-pose answer (``(list, shape)`` pairs over the branch axes
    (2 elbow, 2 shoulder, 2 wrist): branch ``k`` is element ``k >> 1`` of sin5's (2, 2, 1),
    ``(k >> 1) & 1`` of elbow's (1, 2, 1), 0 of shoulder's (1, 1, 1)); the values of
    ``sol.sin_theta5[br]`` etc. None for any other form (then the arrays are indexed). Every
    branch in ``br`` is valid, so its label index is the branch itself."""
    s5, el, sh = sol._sin5, sol._elbow, sol._shoulder
    if (sol._label_index is not None or sol._branch_shape != (2, 2, 2) or not isinstance(s5, tuple)
            or not isinstance(el, tuple) or not isinstance(sh, tuple) or s5[1] != (2, 2, 1)
            or el[1] != (1, 2, 1) or sh[1] != (1, 1, 1)):
        return None
    s5l, ell, shv = s5[0], el[0], sh[0]
    if not isinstance(shv, (list, tuple)):
        shv = [shv]
    return [s5l[k >> 1] for k in br], [shv[0]] * len(br), [ell[(k >> 1) & 1] for k in br]
