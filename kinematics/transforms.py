"""Homogeneous transforms, orientation conversions and input checks.

Conventions: 4x4 arrays, ``T_a_b`` is the pose of frame b in frame a,
batch dimensions first. RPY is Z-Y-X: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` with the
argument ordered ``(roll, pitch, yaw)``. Quaternions are ``(w, x, y, z)``. The paper's n-o-a
vectors are the columns of ``R``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import KinematicsError
from .tolerances import GIMBAL_LOCK_TOL, ORTHONORMAL_TOL


def as_float_array(x, name: str, last_shape: tuple[int, ...]) -> np.ndarray:
    """``x`` as a float64 array whose trailing shape is ``last_shape``; finite.

    Raises
    ------
    KinematicsError
        Naming ``name`` and the defect (shape, NaN or inf with its first index).
    """
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise KinematicsError(f"{name}: expected numbers of shape (..., {', '.join(map(str, last_shape))}), got {type(x).__name__} ({exc})") from None
    n = len(last_shape)
    if arr.ndim < n or arr.shape[arr.ndim - n:] != last_shape:
        want = ", ".join(map(str, last_shape))
        raise KinematicsError(f"{name}: expected shape (..., {want}), got {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise KinematicsError(f"{name}: value at index {idx} is {arr[idx]}, expected a finite number")
    return arr


def check_transform(T, name: str = "T") -> np.ndarray:
    """Validate a stack of 4x4 homogeneous transforms; return it as float64.

    The rotation part must be orthonormal with determinant +1 to ``ORTHONORMAL_TOL`` and
    the last row must be ``[0, 0, 0, 1]``.
    """
    T = as_float_array(T, name, (4, 4))
    R = T[..., :3, :3]
    err = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(axis=(-1, -2))
    det = np.linalg.det(R)
    bad = (err > ORTHONORMAL_TOL) | (np.abs(det - 1.0) > ORTHONORMAL_TOL)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0]) if bad.ndim else ()
        e = float(np.atleast_1d(err)[idx] if bad.ndim else err)
        d = float(np.atleast_1d(det)[idx] if bad.ndim else det)
        where = f" at index {idx}" if idx else ""
        raise KinematicsError(
            f"{name}: rotation{where} is not orthonormal (max |R^T R - I| = {e:.3g}, det = {d:.9g}; "
            f"tolerance {ORTHONORMAL_TOL:g})"
        )
    last = np.abs(T[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max()
    if last > 0:
        raise KinematicsError(f"{name}: last row must be [0, 0, 0, 1]")
    return T


def check_rotations(T: np.ndarray, offset: int, shape) -> None:
    """Validate a chunk ``T`` (m, 4, 4) of a batch of TCP poses ``T_base_tcp`` of batch shape
    ``shape`` that starts at flat index ``offset``: orthonormality and det = +1 of each rotation
    to ``ORTHONORMAL_TOL`` by column dot products (no batched matmul) and the last row
    ``[0, 0, 0, 1]``. The fast path only reduces; the failing pose is located when there is one.

    Raises
    ------
    KinematicsError
        Naming the pose's index in ``shape``, the defect and the tolerance.
    """
    c0, c1, c2 = T[:, :3, 0], T[:, :3, 1], T[:, :3, 2]

    def dot(u, v):
        return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]

    devs = [dot(c0, c0) - 1.0, dot(c1, c1) - 1.0, dot(c2, c2) - 1.0, dot(c0, c1), dot(c0, c2), dot(c1, c2)]
    det = ((c0[:, 1] * c1[:, 2] - c0[:, 2] * c1[:, 1]) * c2[:, 0] + (c0[:, 2] * c1[:, 0] - c0[:, 0] * c1[:, 2]) * c2[:, 1]
           + (c0[:, 0] * c1[:, 1] - c0[:, 1] * c1[:, 0]) * c2[:, 2])
    devs.append(det - 1.0)
    row_ok = not np.any(T[:, 3, :3]) and bool(np.all(T[:, 3, 3] == 1.0))
    if row_ok and max(float(np.max(np.abs(d))) for d in devs) <= ORTHONORMAL_TOL:
        return
    err = np.maximum.reduce([np.abs(d) for d in devs])
    last_row_bad = np.any(T[:, 3, :3] != 0, axis=1) | (T[:, 3, 3] != 1.0)
    i = int(np.argmax((err > ORTHONORMAL_TOL) | last_row_bad))
    idx = np.unravel_index(offset + i, shape) if shape else ()
    where = f" at index {tuple(int(x) for x in idx)}" if shape else ""
    if last_row_bad[i]:
        raise KinematicsError(f"T_base_tcp{where}: last row is {T[i, 3].tolist()}, expected [0, 0, 0, 1]")
    raise KinematicsError(f"T_base_tcp{where}: rotation is not orthonormal with det +1 (max deviation "
                          f"{float(err[i]):.3g}, det = {float(det[i]):.9g}; tolerance {ORTHONORMAL_TOL:g})")


def check_pose_single(T, name: str, tol: float) -> str | None:
    """Defect of one pose, a 4x4 nested list, as a rigid transform, or None: the scalar twin of
    :func:`check_rotations` (the same tests, plus finiteness, which ``as_float_array`` checks there)."""
    (a0, b0, c0, p0), (a1, b1, c1, p1), (a2, b2, c2, p2), last = T
    if not math.isfinite(a0 + b0 + c0 + p0 + a1 + b1 + c1 + p1 + a2 + b2 + c2 + p2):
        for i in range(3):
            for j in range(4):
                if not math.isfinite(T[i][j]):
                    return f"{name}: value at index ({i}, {j}) is {T[i][j]}, expected a finite number"
    if last != [0.0, 0.0, 0.0, 1.0]:
        return f"{name}: last row is {last}, expected [0, 0, 0, 1]"
    det = (a1 * b2 - a2 * b1) * c0 + (a2 * b0 - a0 * b2) * c1 + (a0 * b1 - a1 * b0) * c2
    n_a, n_b, n_c = a0 * a0 + a1 * a1 + a2 * a2 - 1.0, b0 * b0 + b1 * b1 + b2 * b2 - 1.0, c0 * c0 + c1 * c1 + c2 * c2 - 1.0
    d_ab, d_ac, d_bc = a0 * b0 + a1 * b1 + a2 * b2, a0 * c0 + a1 * c1 + a2 * c2, b0 * c0 + b1 * c1 + b2 * c2
    # max(|x|) <= tol is -tol <= x <= tol for each (finite) x: the usual case without the abs and max calls
    ntol = -tol
    if (ntol <= n_a <= tol and ntol <= n_b <= tol and ntol <= n_c <= tol and ntol <= d_ab <= tol
            and ntol <= d_ac <= tol and ntol <= d_bc <= tol and ntol <= det - 1.0 <= tol):
        return None
    err = max(abs(n_a), abs(n_b), abs(n_c), abs(d_ab), abs(d_ac), abs(d_bc), abs(det - 1.0))
    if err > tol:
        return (f"{name}: rotation is not orthonormal with det +1 (max deviation {err:.3g}, det = {det:.9g}; "
                f"tolerance {tol:g})")
    return None


def rot_x(angle) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(np.shape(angle) + (3, 3))
    out[..., 0, 0] = 1.0
    out[..., 1, 1], out[..., 1, 2] = c, -s
    out[..., 2, 1], out[..., 2, 2] = s, c
    return out


def rot_y(angle) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(np.shape(angle) + (3, 3))
    out[..., 1, 1] = 1.0
    out[..., 0, 0], out[..., 0, 2] = c, s
    out[..., 2, 0], out[..., 2, 2] = -s, c
    return out


def rot_z(angle) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(np.shape(angle) + (3, 3))
    out[..., 2, 2] = 1.0
    out[..., 0, 0], out[..., 0, 1] = c, -s
    out[..., 1, 0], out[..., 1, 1] = s, c
    return out


def rpy_to_matrix(rpy) -> np.ndarray:
    """Roll-pitch-yaw (rad, ``(..., 3)`` as roll, pitch, yaw) to ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    rpy = as_float_array(rpy, "rpy", (3,))
    return rot_z(rpy[..., 2]) @ rot_y(rpy[..., 1]) @ rot_x(rpy[..., 0])


def matrix_to_rpy(R) -> np.ndarray:
    """Inverse of :func:`rpy_to_matrix` (pitch in [-pi/2, pi/2]); ``(..., 3)`` rad.

    Every angle is an ``atan2``: pitch from the third row against the first column's length,
    yaw from the first column, and roll from ``Rz(-yaw) R = Ry(pitch) Rx(roll)``, so the angles
    give ``R`` back to rounding next to pitch = +-90 deg too (an ``arcsin`` of ``-r20`` loses up
    to 1e-8 rad within 1e-8 rad of it). At gimbal lock (the first column's xy length below
    ``GIMBAL_LOCK_TOL``) only yaw -+ roll is defined: yaw takes it and roll is 0."""
    R = np.asarray(R, dtype=np.float64)
    cos_p = np.hypot(R[..., 0, 0], R[..., 1, 0])
    pitch = np.arctan2(-R[..., 2, 0], cos_p)
    gimbal = cos_p < GIMBAL_LOCK_TOL
    yaw = np.where(gimbal, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    cy, sy = np.cos(yaw), np.sin(yaw)
    roll = np.arctan2(sy * R[..., 0, 2] - cy * R[..., 1, 2], cy * R[..., 1, 1] - sy * R[..., 0, 1])
    roll = np.where(gimbal, 0.0, roll)
    return np.stack([roll, pitch, yaw], axis=-1)


def quat_to_matrix(quat_wxyz) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` to rotation matrix. The norm must be 1 to ``ORTHONORMAL_TOL``."""
    q = as_float_array(quat_wxyz, "quat_wxyz", (4,))
    norm = np.linalg.norm(q, axis=-1)
    if np.any(np.abs(norm - 1.0) > ORTHONORMAL_TOL):
        bad = float(np.atleast_1d(norm)[np.argmax(np.abs(np.atleast_1d(norm) - 1.0))])
        raise KinematicsError(f"quat_wxyz: norm is {bad:.9g}, expected 1 (tolerance {ORTHONORMAL_TOL:g})")
    q = q / norm[..., None]
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def matrix_to_quat(R) -> np.ndarray:
    """Rotation matrix to unit quaternion ``(w, x, y, z)`` with ``w >= 0``."""
    R = np.asarray(R, dtype=np.float64)
    if R.shape == (3, 3):   # one matrix: plain floats are ~10x faster than numpy on 9 numbers
        return np.array(_quat_single(R.tolist()))
    m = R
    t = np.stack([
        1 + m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2],
        1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2],
        1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2],
        1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2],
    ], axis=-1)
    k = np.argmax(t, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    s = np.sqrt(np.maximum(np.take_along_axis(t, k[..., None], -1)[..., 0], 1e-300)) * 2
    cand = [
        np.stack([s / 4, (m[..., 2, 1] - m[..., 1, 2]) / s, (m[..., 0, 2] - m[..., 2, 0]) / s, (m[..., 1, 0] - m[..., 0, 1]) / s], -1),
        np.stack([(m[..., 2, 1] - m[..., 1, 2]) / s, s / 4, (m[..., 0, 1] + m[..., 1, 0]) / s, (m[..., 0, 2] + m[..., 2, 0]) / s], -1),
        np.stack([(m[..., 0, 2] - m[..., 2, 0]) / s, (m[..., 0, 1] + m[..., 1, 0]) / s, s / 4, (m[..., 1, 2] + m[..., 2, 1]) / s], -1),
        np.stack([(m[..., 1, 0] - m[..., 0, 1]) / s, (m[..., 0, 2] + m[..., 2, 0]) / s, (m[..., 1, 2] + m[..., 2, 1]) / s, s / 4], -1),
    ]
    for i in range(4):
        q = np.where((k == i)[..., None], cand[i], q)
    q = np.where(q[..., :1] < 0, -q, q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _quat_single(m) -> list[float]:
    """:func:`matrix_to_quat` of one matrix given as nested lists (the same branch choice)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = m
    t = (1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22)
    k = max(range(4), key=t.__getitem__)          # the first largest, as np.argmax
    s = math.sqrt(max(t[k], 1e-300)) * 2
    if k == 0:
        q = [s / 4, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s]
    elif k == 1:
        q = [(m21 - m12) / s, s / 4, (m01 + m10) / s, (m02 + m20) / s]
    elif k == 2:
        q = [(m02 - m20) / s, (m01 + m10) / s, s / 4, (m12 + m21) / s]
    else:
        q = [(m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, s / 4]
    if q[0] < 0:
        q = [-x for x in q]
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return [x / n for x in q]


def noa_to_matrix(n, o, a) -> np.ndarray:
    """The paper's normal, orientation and approach vectors as the columns of ``R``.

    They must be unit length and mutually orthogonal with ``n x o = a`` (right-handed) to
    ``ORTHONORMAL_TOL``; the error names the defect.
    """
    n = as_float_array(n, "noa.n", (3,))
    o = as_float_array(o, "noa.o", (3,))
    a = as_float_array(a, "noa.a", (3,))
    R = np.stack(np.broadcast_arrays(n, o, a), axis=-1)
    for nm, v in (("n", n), ("o", o), ("a", a)):
        dev = np.abs(np.linalg.norm(v, axis=-1) - 1.0)
        if np.any(dev > ORTHONORMAL_TOL):
            raise KinematicsError(f"noa.{nm}: not a unit vector (|{nm}| = {float(np.max(np.linalg.norm(v, axis=-1))):.9g})")
    for (p, u), (q, v) in ((("n", n), ("o", o)), (("n", n), ("a", a)), (("o", o), ("a", a))):
        dot = np.abs(np.sum(u * v, axis=-1))
        if np.any(dot > ORTHONORMAL_TOL):
            raise KinematicsError(f"noa: vectors are not orthonormal (|{p}.{q}| = {float(np.max(dot)):.3g})")
    det = np.linalg.det(R)
    if np.any(det < 0):
        raise KinematicsError("noa: n x o = -a (left-handed); expected a right-handed frame with n x o = a")
    return R


def make_transform(R, p) -> np.ndarray:
    """Stack rotation ``(..., 3, 3)`` and translation ``(..., 3)`` into ``(..., 4, 4)``."""
    R = np.asarray(R, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def invert_transform(T) -> np.ndarray:
    """Inverse of a rigid transform (no general matrix inverse)."""
    T = np.asarray(T, dtype=np.float64)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return make_transform(Rt, -(Rt @ T[..., :3, 3:4])[..., 0])


def trans_z(d: float) -> np.ndarray:
    T = np.eye(4)
    T[2, 3] = d
    return T


def rotation_angle_between(Ra, Rb) -> np.ndarray:
    """Angle (rad) of ``Ra^T Rb``, accurate near zero (via the chordal distance)."""
    D = np.swapaxes(np.asarray(Ra), -1, -2) @ np.asarray(Rb)
    chord = np.linalg.norm(D - np.eye(3), axis=(-1, -2))  # = 2 sqrt(2) sin(angle/2)
    return 2.0 * np.arcsin(np.clip(chord / (2.0 * np.sqrt(2.0)), 0.0, 1.0))
