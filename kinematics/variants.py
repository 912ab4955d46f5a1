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
from itertools import product

import numpy as np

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


def _variants_single(chain, sol: IKSolution) -> Variants:
    """:func:`variants` of a single-pose solution (batch shape ()) in plain floats: the same
    arithmetic as :func:`expand_variants` (``q + 2 pi (m_lo + digit)``, digits of the last joint
    fastest) and the same repeat test, without a numpy call per pair of variants."""
    lo, hi = _limit_lists(chain)
    lo0, lo1, lo2, lo3, lo4, lo5 = lo
    hi0, hi1, hi2, hi3, hi4, hi5 = hi
    qf = sol.q.reshape(-1).tolist()
    ok = sol.within_limits.tolist()
    ceil, floor = math.ceil, math.floor
    same = SAME_JOINTS_RAD
    flat: list[float] = []
    br: list[int] = []
    kept: dict[int, list[tuple[float, ...]]] = {}   # per branch, its variants kept so far
    bases: list[tuple[int, list[float]]] = []
    for k in range(len(ok)):
        if not ok[k]:
            continue
        qk = [0.0 if x != x else x for x in qf[6 * k:6 * k + 6]]
        # a variant of this branch can repeat one of branch k' only if the two branches' joints
        # agree modulo 2 pi (variants of one branch differ by 2 pi somewhere): compare with
        # those branches' variants only (1e-9: far looser than SAME_JOINTS_RAD plus round-off)
        near: list[tuple[float, ...]] = []
        for kk, qb in bases:
            for j in range(6):
                d = qk[j] - qb[j]
                if abs(d - TWO_PI * round(d / TWO_PI)) >= 1e-9:
                    break
            else:
                near += kept[kk]
        bases.append((k, qk))
        mine: list[tuple[float, ...]] = []
        kept[k] = mine
        # per joint: the in-limit values q + 2 pi m, m from ceil((lo - q) / 2 pi) to floor((hi - q) / 2 pi)
        choices = []
        for j, l, h in ((0, lo0, hi0), (1, lo1, hi1), (2, lo2, hi2), (3, lo3, hi3), (4, lo4, hi4), (5, lo5, hi5)):
            x = qk[j]
            m_lo = ceil((l - x) / TWO_PI)
            m_hi = floor((h - x) / TWO_PI)
            choices.append((x + TWO_PI * m_lo,) if m_lo == m_hi else [x + TWO_PI * m for m in range(m_lo, m_hi + 1)])
        for v in product(*choices):
            # drop repeats: branches that coincide at a singularity give the same joint vector
            for w in near:
                if (abs(v[0] - w[0]) < same and abs(v[1] - w[1]) < same and abs(v[2] - w[2]) < same
                        and abs(v[3] - w[3]) < same and abs(v[4] - w[4]) < same and abs(v[5] - w[5]) < same):
                    break
            else:
                flat += v
                br.append(k)
                mine.append(v)
    b = np.array(br, dtype=np.int64)
    q = np.frombuffer(array("d", flat), dtype=np.float64).reshape(-1, 6)
    return Variants(q=q, branch=b, sin_theta5=sol.sin_theta5[b],
                    shoulder_m=sol.shoulder_m[b], elbow=sol.elbow[b], label_index=sol.label_index[b])
