"""FANUC's CONFIG of a joint vector, ``(flip, up, front, t1, t4, t6)``: the three letters from the
arm's geometry and the turn numbers of J1, J4, J6 (the definitions, the table and the references:
:mod:`planner.post.fanuc`, Configuration)."""

from __future__ import annotations

import math

import numpy as np

from .. import PostError
from .._vec import cross3

#: |a5 . n| at J4 = 0 below this: the J5 axis is not across the arm plane, FANUC's flip undefined
_J5_ACROSS_MIN = 0.5


def turn_number(angle_deg: float) -> int:
    """FANUC turn number of a joint value (deg): 0 in (-180, 180), +1 in [180, 540), -1 in
    (-540, -180], ... (package docstring, Configuration)."""
    a = float(angle_deg)
    return int(math.floor((a + 180.0) / 360.0)) if a >= 0.0 else -int(math.floor((-a + 180.0) / 360.0))


def configuration(robot, q) -> tuple:
    """FANUC CONFIG of controller joints ``q`` (rad, (6,)) of ``robot``:
    ``(flip, up, front, t1, t4, t6)``, e.g. ``("N", "U", "T", 0, 0, 0)``, by the geometric
    definitions of the package docstring (section Configuration), from
    :func:`kinematics.fk_frames` (wrist centre, elbow, J4/J5/J6 axes) and the turn numbers
    of the controller's J1, J4, J6."""
    import kinematics
    q = np.asarray(q, dtype=float)
    if q.shape != (6,) or not np.all(np.isfinite(q)):
        raise PostError(f"fanuc: configuration needs six finite joint values (rad), got {q!r}")
    q0 = q.copy()
    q0[3] = 0.0                                   # J4 at its zero: the J5 axis's reference
    return _configuration(robot, q, kinematics.fk_frames(robot, np.stack([q, q0])))


def configurations(robot, Q) -> list[tuple]:
    """:func:`configuration` of every row of ``Q`` (rad, (n, 6)), the link frames of all (and of
    each with J4 at zero) in one :func:`kinematics.fk_frames` call (row k of a batch is that
    row's own frames, bit for bit: tests/post/test_post_configurations_batched.py); row by row
    when some value is not finite (the same error)."""
    import kinematics
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != 6 or not np.all(np.isfinite(Q)):
        return [configuration(robot, q) for q in Q]
    Q0 = Q.copy()
    Q0[:, 3] = 0.0
    F = kinematics.fk_frames(robot, np.stack([Q, Q0], axis=1))       # (n, 2, 8, 4, 4)
    return [_configuration(robot, q, F[k]) for k, q in enumerate(Q)]


def _configuration(robot, q, F) -> tuple:
    """:func:`configuration` of joints ``q`` (finite) with the frames ``F`` of ``[q, q with J4 = 0]``."""
    (f0, f1, f2, f3, f4, f5) = (F[0, k] for k in range(6))
    p0, z0, x1 = f0[:3, 3], f0[:3, 2], f1[:3, 0]
    S, E, W = f1[:3, 3], f2[:3, 3], f4[:3, 3]
    n = cross3(x1, z0)
    d = W - f3[:3, 3]
    d = d / np.linalg.norm(d)
    across = float(np.dot(F[1, 4][:3, 2], n))     # D-H z4 (the J5 axis) . n with J4 at zero
    if abs(across) < _J5_ACROSS_MIN:
        raise PostError(f"fanuc: {getattr(robot, 'name', 'the robot')}: with J4 at zero the J5 axis is not "
                        f"across the arm plane (|z4 . n| = {abs(across):.3g}): FANUC's flip is undefined")
    a5 = math.copysign(1.0, across) * f4[:3, 2]   # the J5 axis oriented as FANUC's (+n at J4 = 0)
    flip = "F" if float(np.dot(cross3(d, f5[:3, 2]), a5)) > 0.0 else "N"
    up = "U" if float(np.dot(cross3(W - S, E - S), n)) > 0.0 else "D"
    front = "T" if float(np.dot(W - p0, x1)) >= 0.0 else "B"
    qd = np.degrees(q)
    return (flip, up, front, turn_number(qd[0]), turn_number(qd[3]), turn_number(qd[5]))
