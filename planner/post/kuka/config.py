"""KUKA's Status and Turn of a joint vector: the configuration data every ``E6POS`` target carries
(the definition, the planner's labels and the references: :mod:`planner.post.kuka`, "Status and
Turn")."""

from __future__ import annotations

import math

import numpy as np

from .. import PARSE_TOL_DEG, PostError

#: an axis within this many degrees of 0 counts as 0 in the Turn (T bit 0): the resolution at
#: which the text's target and its re-solved joints agree (the controller-model tolerance)
TURN_ZERO_DEG = PARSE_TOL_DEG


def status_turn(robot, q) -> tuple[int, int]:
    r"""KUKA's Status and Turn of controller joints ``q`` (rad, (6,)) of ``robot`` (a
    ``robots.RobotSpec`` or ``kinematics.Chain``): ``(S, T)``, the package docstring's definition.

    With the link frames of :func:`kinematics.fk_frames` (``o_k``, ``x_k``, ``z_k`` the origin
    and axes of D-H frame k in the base frame), ``w = o_4`` the wrist root point and
    ``x_A1 = cos(t) x_0 + sin(t) y_0``, ``t = theta_1 - theta_offset_1`` (frame 0 turned with A1):

    .. math::
        S_0 = [(w - o_0) \cdot x_{A1} < 0],\quad
        S_1 = [(r \cdot z_0)(d \cdot x_1) - (r \cdot x_1)(d \cdot z_0) \ge 0],\quad
        S_2 = [-180 \le A_5 < 0 \ \lor\ A_5 \ge 180],\quad
        T_i = [A_{i+1} < -\mathrm{TURN\_ZERO\_DEG}]

    with ``r = o_2 - o_1`` (A2 axis -> A3 axis) and ``d = w - o_2`` (A3 axis -> wrist root
    point), the A-values the controller joints in degrees.
    """
    from kinematics import fk_frames
    from kinematics.fk import chain_of
    chain = chain_of(robot)
    q = np.asarray(q, dtype=float)
    if q.shape != (6,) or not np.all(np.isfinite(q)):
        raise PostError(f"kuka: status/turn needs six finite joint values (rad), got {q.tolist()}")
    return _status_turn(chain, q, fk_frames(chain, q))


def status_turns(robot, Q) -> list[tuple[int, int]]:
    """:func:`status_turn` of every row of ``Q`` (rad, (n, 6)), the link frames of all in one
    :func:`kinematics.fk_frames` call (row k of a batch is that row's own frames, bit for bit:
    tests/post/test_post_configurations_batched.py); row by row when some value is not finite
    (the same error)."""
    from kinematics import fk_frames
    from kinematics.fk import chain_of
    chain = chain_of(robot)
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != 6 or not np.all(np.isfinite(Q)):
        return [status_turn(robot, q) for q in Q]
    F = fk_frames(chain, Q)
    return [_status_turn(chain, q, F[k]) for k, q in enumerate(Q)]


def _status_turn(chain, q, F) -> tuple[int, int]:
    """:func:`status_turn` of joints ``q`` (rad, (6,), finite) with their link frames ``F``."""
    x0, y0, z0, o0 = F[0, :3, 0], F[0, :3, 1], F[0, :3, 2], F[0, :3, 3]
    t = float(chain.to_dh(q)[0] - chain.theta_offset[0])
    x_a1 = math.cos(t) * x0 + math.sin(t) * y0
    w = F[4, :3, 3]
    overhead = float((w - o0) @ x_a1) < 0.0
    x1 = F[1, :3, 0]
    r = F[2, :3, 3] - F[1, :3, 3]
    d = w - F[2, :3, 3]
    arm = float((r @ z0) * (d @ x1) - (r @ x1) * (d @ z0)) >= 0.0
    deg = np.degrees(q)
    a5 = float(deg[4])
    wrist = -180.0 <= a5 < 0.0 or a5 >= 180.0
    s = int(overhead) | int(arm) << 1 | int(wrist) << 2
    turn = sum(1 << i for i in range(6) if deg[i] < -TURN_ZERO_DEG)
    return s, int(turn)


def a3_status_angle_deg(robot) -> float | None:
    """phi: the A3 angle (deg, in (-180, 180]) at which Status bit 1 changes, where the wrist
    root point lies on the line through the A2 and A3 axes: D-H ``theta3 = -atan2(-sin(alpha3)
    b4, a3)`` (:mod:`kinematics.solvers.spherical` step 3, ``gamma = theta3 + phi_ik = 0``), in controller
    joints. None when J3 is coupled to J2 (Fanuc: the angle then depends on A2)."""
    from kinematics.fk import chain_of
    chain = chain_of(robot)
    if np.any(chain.joint_map[2, :2] != 0):
        return None
    sa3 = 1.0 if math.sin(chain.alpha[2]) > 0 else -1.0
    theta3 = -math.atan2(-sa3 * float(chain.b[3]), float(chain.a[2]))
    q3 = math.degrees(float(chain.joint_map[2, 2]) * (theta3 - float(chain.theta_offset[2])))
    return q3 - 360.0 * math.ceil((q3 - 180.0) / 360.0)
