"""ABB's confdata of a joint vector, ``[cf1, cf4, cf6, cfx]``: the quadrants of axes 1, 4 and 6 and
the cfx bits from the arm's geometry, and the wrist singularity where confdata cannot choose (the
definition, the table and the references: :mod:`planner.post.abb`)."""

from __future__ import annotations

import math

import numpy as np

from .._vec import cross3

#: an angle (deg) within this of a multiple of 90 deg is taken as that multiple before its
#: quadrant is formed, and an axis 5 within it of 0 is positive: a joint the plan has at 0, 90 or
#: -90 deg re-solves from the written target some 1e-8 deg off it, and must keep its quadrant.
#: Far above that round-off (6 decimals of mm, 12 of the quaternion), far below anything a
#: controller resolves.
QUADRANT_TOL_DEG = 1e-6
#: a wrist centre within this (m) of the axis-1 line or of the lower arm's line is on it, and
#: counts as "in front of" (the same reasoning, for the wrist centre's round-off, ~1e-9 m)
SIDE_TOL_M = 1e-7


def quadrant(angle_deg: float) -> int:
    """ABB's quarter revolution of a joint angle (deg): ``int(angle / 90)`` for angle >= 0,
    ``int(angle / 90 - 1)`` for angle < 0 (package docstring, References), so quadrant 0 is
    [0, 90), 1 is [90, 180), -1 is (-90, 0), -2 is (-180, -90]; an angle within
    :data:`QUADRANT_TOL_DEG` of a multiple of 90 deg is that multiple first."""
    a = float(angle_deg)
    k = round(a / 90.0)
    if abs(a - 90.0 * k) <= QUADRANT_TOL_DEG:
        a = 90.0 * k
    return int(a / 90.0) if a >= 0.0 else int(a / 90.0 - 1.0)


def cfx_bits(robot, q) -> tuple[int, int, int]:
    r"""ABB's three cfx conditions of controller joints ``q`` (rad, (6,)), from the arm's geometry
    (:func:`kinematics.fk_frames`, D-H frames in the base frame): (wrist centre behind axis 1,
    wrist centre behind the lower arm, axis 5 negative), each 0 or 1, as

    .. math::
        b_1 = [(w - o_0) \cdot x_1 < 0], \quad
        b_2 = [(w - o_1) \cdot (x_2 \times (x_1 \times z_0)) < 0], \quad
        b_3 = [q_5 < 0]

    with ``w`` the wrist centre (origin of frame 4), ``o_0`` a point of the axis-1 line (origin
    of frame 0), ``z_0`` its direction (up, away from the mounting face), ``x_1`` the direction
    the arm faces at its axis-1 angle, ``o_1`` a point of the axis-2 line, ``x_2`` the lower arm
    (axis 2 -> axis 3): ``x_2 x (x_1 x z_0)`` is the lower arm's front normal, ``x_1`` when the
    lower arm stands along ``z_0``. Tolerances :data:`SIDE_TOL_M` and :data:`QUADRANT_TOL_DEG`
    (on the line, at 0: "in front of", "positive")."""
    import kinematics
    return _cfx_bits(q, kinematics.fk_frames(robot, np.asarray(q, dtype=float)))


def _cfx_bits(q, F) -> tuple[int, int, int]:
    """:func:`cfx_bits` of joints ``q`` with their link frames ``F``."""
    o0, z0 = F[0, :3, 3], F[0, :3, 2]
    x1, o1 = F[1, :3, 0], F[1, :3, 3]
    x2 = F[2, :3, 0]
    w = F[4, :3, 3]
    behind_axis1 = float(np.dot(w - o0, x1)) < -SIDE_TOL_M
    behind_lower_arm = float(np.dot(w - o1, cross3(x2, cross3(x1, z0)))) < -SIDE_TOL_M
    negative_5 = math.degrees(float(q[4])) < -QUADRANT_TOL_DEG
    return int(behind_axis1), int(behind_lower_arm), int(negative_5)


def confdata(robot, q) -> tuple[int, int, int, int]:
    """``(cf1, cf4, cf6, cfx)`` of controller joints ``q`` (rad, (6,)): the quadrants of axes 1,
    4 and 6 (:func:`quadrant`) and ``cfx = 4 b1 + 2 b2 + b3`` (:func:`cfx_bits`)."""
    return _confdata(q, cfx_bits(robot, q))


def confdatas(robot, Q) -> list[tuple[int, int, int, int]]:
    """:func:`confdata` of every row of ``Q`` (rad, (n, 6)), the link frames of all in one
    :func:`kinematics.fk_frames` call (row k of a batch is that row's own frames, bit for bit:
    tests/post/test_post_configurations_batched.py)."""
    import kinematics
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != 6:
        return [confdata(robot, q) for q in Q]
    F = kinematics.fk_frames(robot, Q)
    return [_confdata(q, _cfx_bits(q, F[k])) for k, q in enumerate(Q)]


def _confdata(q, bits) -> tuple[int, int, int, int]:
    b1, b2, b3 = bits
    return (quadrant(math.degrees(float(q[0]))), quadrant(math.degrees(float(q[3]))),
            quadrant(math.degrees(float(q[5]))), 4 * b1 + 2 * b2 + b3)


def wrist_singular(robot, q) -> bool:
    """The planned joints ``q`` (rad) are at the wrist singularity (``|sin theta5|`` below the
    IK's :data:`kinematics.tolerances.WRIST_SINGULAR_SIN`): axes 4 and 6 then turn together and
    every split of their sum reaches the target with the same confdata."""
    from kinematics.fk import chain_of
    from kinematics.tolerances import WRIST_SINGULAR_SIN
    theta = chain_of(robot).to_dh(np.asarray(q, dtype=float))
    return abs(math.sin(float(theta[4]))) < WRIST_SINGULAR_SIN
