"""The result of inverse kinematics: :class:`IKSolution`, whatever solver produced it.

Every pose gets the same fixed number ``K`` of branches, and branch ``k`` is always the same
configuration (``IKSolution.labels[k]``), NaN where it does not exist: a batch is one array
and the selection's graph has stable labels (as opw_kinematics always writes 8 solutions).
2*pi equivalents inside the limits are a separate step (:mod:`kinematics.variants`).

Singularities are results, never NaN: where the pose leaves a joint free (theta4 at the wrist
singularity, theta1 at the shoulder singularity) the solver holds it at the reference
``q_ref`` and flags the branch (``wrist_singular``, ``shoulder_singular``).
"""

from __future__ import annotations

import math

import numpy as np

from .fk import chain_of, fk
from .labels import BRANCH_LABELS, Label
from .status import (BEYOND_REACH, BEYOND_REACH_INT, INSIDE_MIN_RADIUS, INSIDE_MIN_RADIUS_INT, OK, OK_INT,
                     OUTSIDE_LIMITS_INT, STATUS_NAMES, IKStatus)
from .tolerances import LIMIT_TOL_RAD, REACH_TOL_M
from .transforms import rotation_angle_between


class IKSolution:
    """Every IK solution of each pose, in a fixed shape: ``K`` branches per pose, branch ``k``
    always the configuration ``labels[k]`` (for the closed-form classes ``K = 8`` in the row
    order of the paper's Table 6, :data:`~kinematics.labels.BRANCH_LABELS`).

    Attributes
    ----------
    q : (..., K, 6)
        Controller joints (rad), branch ``k`` in ``labels`` order; NaN where the branch does
        not exist. Each joint is wrapped to (-pi, pi] and, when that value is outside the
        limits but a 2*pi equivalent is inside, shifted to the nearest such equivalent (lai6r
        J3: -197.591 deg, not 162.409).
    valid : (..., K) bool
        The branch exists: the pose is geometrically reachable in it.
    within_limits : (..., K) bool
        Valid, and ``q`` is inside the joint limits.
    sin_theta5 : (..., K)
        ``|sin theta5|``: 0 at the wrist singularity.
    shoulder_m : (..., K)
        Distance (m) of the wrist centre from the J1 axis, net of the lateral offset.
    elbow : (..., K)
        ``|sin(theta3 + phi)|``: 0 with the arm stretched or folded.
    wrist_singular, shoulder_singular : (..., K) bool
        Where a reference value was used for a free joint (the module docstring).
    status : (...) int
        An :class:`~kinematics.status.IKStatus` value per pose: ``OK``, ``BEYOND_REACH``,
        ``INSIDE_MIN_RADIUS`` or ``OUTSIDE_LIMITS``.
    reach_excess_m : (...)
        How far (m) the wrist centre lies beyond the reach of the arm (best shoulder
        branch); negative when within it.
    inner_deficit_m : (...)
        How far (m) the wrist centre lies inside an unreachable inner region (the lateral
        offset cylinder, or the elbow's inner sphere); <= 0 when not.
    labels : tuple of Label
        The ``K`` branch labels (the same for every pose), from the solver.

    The singularity measures may be given compact, broadcastable to the batch shape plus
    ``branch_shape`` (the spherical solver's ``(2 elbow, 2 shoulder, 2 wrist)``), or as a
    ``(list, shape)`` pair from a single-pose solver; they are expanded on access.
    """

    labels: tuple[Label, ...] = BRANCH_LABELS

    def __init__(self, *, chain, shape, q, valid, within, status, excess, deficit, sin5, elbow, shoulder,
                 wsing, ssing, labels: tuple[Label, ...] | None = None, branch_shape: tuple[int, ...] = (2, 2, 2),
                 label_index: np.ndarray | None = None):
        if labels is not None:
            self.labels = labels
        self._branch_shape = branch_shape
        self._label_index = label_index
        self.chain = chain
        self.shape = tuple(shape)
        self.q = q
        self.valid = valid
        self.within_limits = within
        self.status = status
        self.reach_excess_m = excess
        self.inner_deficit_m = deficit
        self._sin5, self._elbow, self._shoulder, self._wsing, self._ssing = sin5, elbow, shoulder, wsing, ssing

    @classmethod
    def one_pose(cls, chain, q, valid, within, status, excess, deficit, sin5, elbow, shoulder, wsing,
                 ssing) -> "IKSolution":
        """``IKSolution(chain=chain, shape=(), ...)`` with the default labels, branch shape and
        label index, the attributes set at once (the single-pose solvers build one per call, and
        ``__init__``'s keyword call is most of its cost): the same object."""
        self = cls.__new__(cls)
        self.__dict__.update(_branch_shape=(2, 2, 2), _label_index=None, chain=chain, shape=(), q=q, valid=valid,
                             within_limits=within, status=status, reach_excess_m=excess, inner_deficit_m=deficit,
                             _sin5=sin5, _elbow=elbow, _shoulder=shoulder, _wsing=wsing, _ssing=ssing)
        return self

    @property
    def K(self) -> int:
        """Branches (slots) per pose: 8 for the closed-form classes, 16 for the general class."""
        return int(self.q.shape[-2])

    @property
    def fixed_slots(self) -> bool:
        """Branch ``k`` is the same configuration in every pose (its label ``labels[k]``): true
        for the closed-form classes; false for the general class, whose slots hold each pose's
        solutions in the order of their labels, so that a path follows a solution by continuity."""
        return self._label_index is None

    @property
    def label_index(self) -> np.ndarray:
        """(..., K) int: the index into :data:`~kinematics.labels.BRANCH_LABELS` of each
        solution's label (-1 where the branch does not exist). For the closed-form classes
        branch ``k`` is always label ``k``; for the general class each solution's own label
        (its slot has no fixed meaning, and two solutions may share a label)."""
        if self._label_index is not None:
            return np.where(self.valid, self._label_index, -1)
        return np.where(self.valid, np.arange(self.K), -1)

    def label(self, index, k: int) -> Label:
        """The label of branch ``k`` of pose ``index`` (for the closed forms ``labels[k]``)."""
        if self._label_index is None:
            return self.labels[k]
        li = int(np.asarray(self._label_index)[index][k])
        return BRANCH_LABELS[li] if li >= 0 else self.labels[0]

    def _expand(self, a):
        if isinstance(a, tuple):   # (list, shape) from the scalar path
            a = np.array(a[0]).reshape(a[1])
        return np.broadcast_to(a, self.shape + self._branch_shape).reshape(self.shape + (self.K,))

    def _expanded(self, name: str):
        """The measure ``name`` expanded (:meth:`_expand`), once per solution: a single-pose
        answer reads each measure once per solution it lists. Read-only, as the arrays are shared."""
        cache = self.__dict__.setdefault("_expanded_cache", {})
        out = cache.get(name)
        if out is None:
            out = self._expand(getattr(self, name))
            if out.flags.writeable:
                out.flags.writeable = False
            cache[name] = out
        return out

    @property
    def sin_theta5(self):
        return self._expanded("_sin5")

    @property
    def elbow(self):
        return self._expanded("_elbow")

    @property
    def shoulder_m(self):
        return self._expanded("_shoulder")

    @property
    def wrist_singular(self):
        return self._expanded("_wsing")

    @property
    def shoulder_singular(self):
        return self._expanded("_ssing")

    def reason(self, index=()) -> str:
        """Human-readable status of one pose (``index`` into the batch shape)."""
        st = IKStatus(int(self.status[index]))  # type: ignore[call-arg]  # mypy: an Enum call looks a value up, it does not call __new__
        if st is OK:
            n = int(np.count_nonzero(self.within_limits[index]))
            return f"{st.message}: {n} of {self.K} branches inside the joint limits"
        if st is BEYOND_REACH:
            return f"{st.message} by {1e3 * float(self.reach_excess_m[index]):.3f} mm (wrist centre)"
        if st is INSIDE_MIN_RADIUS:
            return f"{st.message} by {1e3 * float(self.inner_deficit_m[index]):.3f} mm (wrist centre)"
        q = self.q[index]
        lo, hi = self.chain.lower, self.chain.upper
        bad = []
        for k in np.flatnonzero(self.valid[index]):
            out = [f"{self.chain.joint_names[j]} {math.degrees(q[k, j]):.3f} deg not in "
                   f"[{math.degrees(lo[j]):g}, {math.degrees(hi[j]):g}]"
                   for j in range(6) if not lo[j] - LIMIT_TOL_RAD <= q[k, j] <= hi[j] + LIMIT_TOL_RAD]
            bad.append(f"{self.label(index, int(k)).short}: {', '.join(out)}")
        return f"{st.message} (" + "; ".join(bad) + ")"

    @property
    def reasons(self) -> list[str]:
        return [self.reason(i) for i in np.ndindex(*self.shape)]

    def status_name(self, index=()) -> str:
        return STATUS_NAMES[int(self.status[index])]

    def __repr__(self) -> str:
        return f"IKSolution(shape={self.shape}, valid={int(self.valid.sum())}/{self.valid.size})"


def pose_status(valid: np.ndarray, within: np.ndarray, deficit: np.ndarray) -> np.ndarray:
    """The :class:`~kinematics.status.IKStatus` value of each pose from its branches.

    ``valid`` and ``within`` are ``(..., K)``, ``deficit`` ``(...)`` (``IKSolution.inner_deficit_m``):
    OK where a branch is within the limits, OUTSIDE_LIMITS where branches exist but none is,
    and where none exists INSIDE_MIN_RADIUS if the deficit exceeds ``REACH_TOL_M``, else
    BEYOND_REACH.
    """
    status = np.where(within.any(axis=-1), OK_INT, OUTSIDE_LIMITS_INT)
    return np.where(~valid.any(axis=-1), np.where(deficit > REACH_TOL_M, INSIDE_MIN_RADIUS_INT, BEYOND_REACH_INT),
                    status)


def pose_status_single(valid, within, deficit: float) -> int:
    """:func:`pose_status` of one pose from its branches' flags (sequences of bools), for the
    single-pose paths."""
    if any(within):
        return OK_INT
    if any(valid):
        return OUTSIDE_LIMITS_INT
    return INSIDE_MIN_RADIUS_INT if deficit > REACH_TOL_M else BEYOND_REACH_INT


def solution_error(robot, sol: IKSolution, T_base_tcp) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and rotation (rad) error of every valid branch against the target; NaN elsewhere."""
    chain = chain_of(robot)
    T = np.asarray(T_base_tcp, dtype=np.float64)
    qq = np.where(sol.valid[..., None], sol.q, 0.0)
    Tq = fk(chain, qq)
    Tt = T[..., None, :, :]
    dp = np.linalg.norm(Tq[..., :3, 3] - Tt[..., :3, 3], axis=-1)
    dr = rotation_angle_between(Tq[..., :3, :3], np.broadcast_to(Tt[..., :3, :3], Tq[..., :3, :3].shape))
    return np.where(sol.valid, dp, np.nan), np.where(sol.valid, dr, np.nan)


__all__ = ["IKSolution", "pose_status", "pose_status_single", "solution_error"]
