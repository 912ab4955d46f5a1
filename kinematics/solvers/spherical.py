"""Closed-form, all-solution inverse kinematics for 6R arms with a spherical wrist: the
``spherical`` solver class (:class:`SphericalWrist`, registered in :mod:`kinematics.solvers`),
batched here and for one pose in :mod:`.spherical_single`.

Generalises the paper's derivation (eqs. 21-57, written for ``a1 = 0`` and no lateral offset)
to the whole class handled by :attr:`Chain.spherical_wrist_defect`: a shoulder offset ``a1``,
an elbow offset ``a3``, a lateral offset ``b2 + b3`` (Puma 560) and any signs of the twists.

Decoupling (paper section 3): the wrist centre ``w`` depends on theta1..3 only.

1. ``T' = T_base_0^-1 T_base_tcp T_flange_tcp^-1 (Trans(a6) Rx(alpha6))^-1`` and
   ``w = p' - b6 z'`` (paper eq. 23 with the tool folded in).
2. theta1 (paper eq. 24 plus the lateral offset ``e = -sin(alpha1) (b2 + b3)``): in the frame
   turned by theta1 the wrist centre is at ``(u, e)`` with ``u = +-sqrt(rho^2 - e^2)``, so
   ``theta1 = atan2(w_y, w_x) - atan2(e, u)``.
3. theta3 (paper eqs. 32-34): in the J2 plane the wrist centre is
   ``(X, Y) = a2 (c2, s2) + L (cos(theta23 + phi), sin(theta23 + phi))`` with
   ``X = u - a1``, ``Y = sin(alpha1) (w_z - b1)``, ``L = hypot(a3, b4)`` and
   ``phi = atan2(-sin(alpha3) b4, a3)``; ``gamma = theta3 + phi = +-acos((r^2 - a2^2 - L^2) / (2 a2 L))``.
4. theta2 (paper eqs. 39-41): ``theta2 = atan2(Y, X) - atan2(L sin gamma, a2 + L cos gamma)``.
5. theta4..6 (paper eqs. 54-57): ``M = R_0_3^T R' = Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5) Rz(t6)``;
   with ``s4 = sin(alpha4)``, ``s5 = sin(alpha5)``: ``M_13 = s5 c4 s(t5)``, ``M_23 = s5 s4 s(t5)``,
   ``M_33 = -s4 s5 c(t5)``. theta6 is taken from the whole residual rotation
   ``(Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5))^T M``, so it stays exact when theta4 had to be chosen.
   The flipped wrist is ``(t4 + pi, -t5, t6 + pi)`` (paper eqs. 58-59).

Every cosine and sine the later steps need comes from the arguments of the atan2 calls, not
from ``cos``/``sin`` of the angles: per pose the batched solver evaluates 18 ``arctan2`` and 2
``arccos`` and no ``sin``/``cos`` (numpy's float64 ``sin``/``cos`` are not vectorised on the
builds measured, 11-16 ns per element against 2.6-5 ns for ``arctan2``).

Singularities (never NaN, never a silent jump):

* wrist, ``|sin theta5| < WRIST_SINGULAR_SIN`` (theta5 = 0 or +-180 deg): theta4 is held at
  the reference ``q_ref`` (default 0; pass the previous waypoint's joints), theta5 is set to the
  singularity itself (exactly 0 or 180 deg, from the sign of ``cos theta5``), theta6 takes the
  rest; the flipped branch holds ``theta4_ref + 180 deg``. The reported ``sin_theta5`` stays the
  computed ``|sin theta5|`` (round-off at an exact singularity, see the tolerance's comment).
* shoulder, wrist centre on the J1 axis (``rho < SHOULDER_SINGULAR_M`` and no lateral
  offset): theta1 = the reference for ``left``, reference + 180 deg for ``right``.
* elbow, arm stretched or folded: the ``acos`` argument is clamped within ``REACH_TOL_M``;
  both elbow branches then coincide.

References: Y.-L. Lai, "A fast task planning system for 6R articulated robots based on inverse
kinematics", eqs. (21)-(59); M. Brandstoetter et al. (2014), "An analytical solution of the
inverse kinematics problem of industrial serial manipulators with an ortho-parallel basis and a
spherical wrist" (the same class, other parameterisation).
"""

from __future__ import annotations

import math
import struct
from functools import lru_cache

import numpy as np

from ..chain import Chain
from ..errors import ChainError, KinematicsError
from ..joint_map import JointMap, limit_joint, map_joint, wrap_pm_pi
from ..labels import BRANCH_LABELS
from ..solution import IKSolution, pose_status, pose_status_single
from ..tolerances import ORTHONORMAL_TOL, REACH_TOL_M, SHOULDER_SINGULAR_M, WRIST_SINGULAR_SIN
from ..transforms import check_pose_single, invert_transform
from ._chunks import batch_inputs, chunk_inputs, for_chunks, single_refs, solver_constants
from .spherical_single import ik_single, ik_single_batched

_PACK_Q = struct.Struct("48d")

_NOT_SPHERICAL = "closed-form IK needs a spherical wrist with parallel J2/J3"

#: Poses per chunk of the batched solver: the temporaries stay in cache (a chunk of ~10k poses
#: ran ~3x faster than one array of a million).
CHUNK = 8192


class IKConstants:
    """Chain constants of the solver, derived once per chain; immutable: a class with slots,
    read as fast as a dataclass and defined at import in a fraction of a frozen one's time."""

    RL: np.ndarray      # rotation of T_base_0^-1
    pL: np.ndarray
    RK: np.ndarray      # rotation of K = T_flange_tcp^-1 (Trans(a6) Rx(alpha6))^-1
    pK: np.ndarray
    identity_left: bool
    identity_right_rot: bool
    a1: float
    a2: float
    b1: float
    b6: float
    e: float            # lateral offset in the J1-turned frame
    sa1: float
    L: float
    cphi: float
    sphi: float
    phi: float
    sa3: float
    s4: float
    s5: float
    reach_max: float
    reach_min: float
    RL_list: list
    pL_list: list
    RK_list: list
    pK_list: list

    __slots__ = tuple(__annotations__)

    def __init__(self, **values) -> None:
        if values.keys() != set(self.__slots__):
            raise TypeError(f"IKConstants: expected the fields {', '.join(self.__slots__)}, got {', '.join(values)}")
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def __setattr__(self, name, value):
        raise AttributeError(f"IKConstants is frozen: cannot set {name}")


def _sgn(x: float) -> float:
    return 1.0 if x > 0 else -1.0


@lru_cache(maxsize=128)
def ik_constants(chain: Chain) -> IKConstants:
    defect = chain.spherical_wrist_defect
    if defect is not None:
        raise ChainError(f"chain {chain.name!r}: {_NOT_SPHERICAL}: {defect}")
    L0 = invert_transform(chain.T_base_0)
    tail = np.eye(4)
    tail[0, 3] = chain.a[5]
    ca6, sa6 = math.cos(chain.alpha[5]), math.sin(chain.alpha[5])
    tail[1:3, 1:3] = [[ca6, -sa6], [sa6, ca6]]
    K = invert_transform(chain.T_flange_tcp) @ invert_transform(tail)
    sa1, sa3 = _sgn(math.sin(chain.alpha[0])), _sgn(math.sin(chain.alpha[2]))
    a2 = float(chain.a[1])
    a3, b4 = float(chain.a[2]), float(chain.b[3])
    L = math.hypot(a3, b4)
    phi = math.atan2(-sa3 * b4, a3)
    consts = IKConstants(
        RL=L0[:3, :3].copy(), pL=L0[:3, 3].copy(), RK=K[:3, :3].copy(), pK=K[:3, 3].copy(),
        identity_left=bool(np.array_equal(L0[:3, :3], np.eye(3))),
        identity_right_rot=bool(np.array_equal(K[:3, :3], np.eye(3))),
        a1=float(chain.a[0]), a2=a2, b1=float(chain.b[0]), b6=float(chain.b[5]),
        e=-sa1 * float(chain.b[1] + chain.b[2]), sa1=sa1, L=L,
        cphi=math.cos(phi), sphi=math.sin(phi), phi=phi, sa3=sa3,
        s4=_sgn(math.sin(chain.alpha[3])), s5=_sgn(math.sin(chain.alpha[4])),
        reach_max=a2 + L, reach_min=abs(a2 - L),
        RL_list=L0[:3, :3].tolist(), pL_list=L0[:3, 3].tolist(), RK_list=K[:3, :3].tolist(), pK_list=K[:3, 3].tolist(),
    )
    return consts


class SphericalWrist:
    """The spherical-wrist solver class (the module docstring): 8 branches, labels of Table 6.

    Stateless; the constants of a chain are derived once and kept on the chain. Implements
    :class:`kinematics.solvers.Solver`.
    """

    name = "spherical"
    labels = BRANCH_LABELS
    K = 8

    def accepts(self, chain: Chain) -> str | None:
        """Why this class does not handle ``chain``, or None if it does."""
        defect = chain.spherical_wrist_defect
        if defect is not None:
            return f"{_NOT_SPHERICAL}: {defect}"
        M = chain.joint_map
        if any(M[j, i] != 0 for j in range(3, 6) for i in range(j)):
            return "joint coupling is supported on J2 and J3 only"
        return None

    def solve(self, chain: Chain, T_base_tcp, q_ref=None, *, workers: int = 1) -> IKSolution:
        """Every branch of each pose, batched: ``T_base_tcp`` (..., 4, 4), ``q_ref`` (6,) or
        (..., 6) controller joints for the free joints at a singularity (default the zero
        joints), ``workers`` threads over chunks of :data:`CHUNK` poses."""
        C, JM = _constants(chain)
        Tf, shape, n, theta_ref = batch_inputs(chain, T_base_tcp, q_ref)

        # Batch-last buffers: every row a contiguous run of poses, so that each numpy loop is long.
        # The public arrays are transposed views of them: q (n, 8, 6), valid (n, 8), ...
        qb = np.empty((6, 8, n))
        validb = np.empty((8, n), dtype=bool)
        withinb = np.empty((8, n), dtype=bool)
        sin5b = np.empty((2, 2, n))
        elbowb = np.empty((2, n))
        shoulderb = np.empty(n)
        wsingb = np.empty((2, 2, n), dtype=bool)
        ssingb = np.empty(n, dtype=bool)
        excess = np.empty(n)
        deficit = np.empty(n)

        def run(start: int) -> None:
            sl, tr = chunk_inputs(Tf, theta_ref, start, CHUNK, shape)
            _solve_chunk(C, JM, Tf[sl], tr, qb[:, :, sl], validb[:, sl], withinb[:, sl], sin5b[:, :, sl],
                         elbowb[:, sl], shoulderb[sl], wsingb[:, :, sl], ssingb[sl], excess[sl], deficit[sl])

        for_chunks(n, CHUNK, workers, run)

        q = qb.transpose(2, 1, 0)
        valid = validb.T
        within = withinb.T
        status = pose_status(valid, within, deficit)

        def rs(a):
            return a.reshape(shape + a.shape[1:])

        return IKSolution(chain=chain, shape=shape, q=rs(q), valid=rs(valid), within=rs(within), status=rs(status),
                          excess=rs(excess), deficit=rs(deficit),
                          sin5=rs(sin5b.transpose(2, 0, 1)[..., None]),
                          elbow=rs(elbowb.T[:, None, :, None]),
                          shoulder=rs(shoulderb[:, None, None, None]),
                          wsing=rs(wsingb.transpose(2, 0, 1)[..., None]),
                          ssing=rs(ssingb[:, None, None, None]))

    def solve_one(self, chain: Chain, T_base_tcp: np.ndarray, q_ref=None) -> IKSolution:
        """One pose, a (4, 4) array, through the scalar twin (:mod:`.spherical_single`): the
        result of :meth:`solve` for that pose, without numpy's cost per call on small arrays."""
        return self._one(ik_single, chain, T_base_tcp, q_ref)

    def solve_one_batched(self, chain: Chain, T_base_tcp: np.ndarray, q_ref=None) -> IKSolution:
        """One pose, a (4, 4) array, with the batched solver's arithmetic in plain floats
        (:func:`.spherical_single.ik_single_batched`): ``solve(chain, T[None], q_ref)`` for that
        pose exactly, at the scalar path's speed. ``kinematics.ik(..., check=True)`` of one pose."""
        return self._one(ik_single_batched, chain, T_base_tcp, q_ref)

    def _one(self, kernel, chain: Chain, T_base_tcp: np.ndarray, q_ref) -> IKSolution:
        C, JM = _constants(chain)
        Tl = T_base_tcp.tolist()
        defect = check_pose_single(Tl, "T_base_tcp", ORTHONORMAL_TOL)
        if defect is not None:
            raise KinematicsError(defect)
        ref1, ref4 = single_refs(chain, JM, q_ref, (0, 3))
        q, valid, within, sin5, elbow, shoulder, wsing, ssing, excess, deficit = kernel(C, JM, Tl, ref1, ref4)
        status = pose_status_single(valid, within, deficit)
        # the singularity measures stay lists until asked for (IKSolution._expand)
        buf = bytearray(384)
        _PACK_Q.pack_into(buf, 0, *q)   # 4x fewer instructions than np.array(list) for 48 floats
        flags = np.array((valid, within), dtype=bool)
        return IKSolution(chain=chain, shape=(), q=np.frombuffer(buf).reshape(8, 6), valid=flags[0], within=flags[1],
                          status=np.int64(status), excess=np.float64(excess), deficit=np.float64(deficit),
                          sin5=(sin5, (2, 2, 1)), elbow=(elbow, (1, 2, 1)), shoulder=(shoulder, (1, 1, 1)),
                          wsing=(wsing, (2, 2, 1)), ssing=(ssing, (1, 1, 1)))


def _constants(chain: Chain) -> tuple[IKConstants, JointMap]:
    """The solver's constants and joint map of ``chain``, cached on the frozen chain."""
    return solver_constants(chain, "_ik_spherical", ik_constants)


#: The solver instance :mod:`kinematics.solvers` registers.
SPHERICAL = SphericalWrist()


def _solve_chunk(C: IKConstants, JM: JointMap, T, theta_ref, q_out, valid_out, within_out, sin5_out, elbow_out,
                 shoulder_out, wsing_out, ssing_out, excess_out, deficit_out) -> None:
    """The batched solver for one chunk. Batch-last layout: per-pose (n,), per shoulder
    (2, n), per arm branch (2 elbow, 2 shoulder, n); outputs (6, 8, n) and (8, n)."""
    n = T.shape[0]
    # --- step 1: T' = L T K; only its x and z axes and origin are needed
    rx = [T[:, 0, 0], T[:, 1, 0], T[:, 2, 0]]
    ry = [T[:, 0, 1], T[:, 1, 1], T[:, 2, 1]]
    rz = [T[:, 0, 2], T[:, 1, 2], T[:, 2, 2]]
    pp = [T[:, 0, 3], T[:, 1, 3], T[:, 2, 3]]
    if not C.identity_right_rot:
        RK = C.RK
        rx_n = [rx[i] * RK[0, 0] + ry[i] * RK[1, 0] + rz[i] * RK[2, 0] for i in range(3)]
        rz_n = [rx[i] * RK[0, 2] + ry[i] * RK[1, 2] + rz[i] * RK[2, 2] for i in range(3)]
    else:
        rx_n, rz_n = rx, rz
    pk = C.pK
    for i in range(3):
        acc = pp[i]
        for col, kcoef in ((rx, pk[0]), (ry, pk[1]), (rz, pk[2])):
            if kcoef:
                acc = acc + col[i] * kcoef
        pp[i] = acc
    rx, rz = rx_n, rz_n
    if not C.identity_left:
        RL = C.RL
        rx = [RL[i, 0] * rx[0] + RL[i, 1] * rx[1] + RL[i, 2] * rx[2] for i in range(3)]
        rz = [RL[i, 0] * rz[0] + RL[i, 1] * rz[1] + RL[i, 2] * rz[2] for i in range(3)]
        pp = [RL[i, 0] * pp[0] + RL[i, 1] * pp[1] + RL[i, 2] * pp[2] for i in range(3)]
    pp = [pp[i] + C.pL[i] if C.pL[i] else pp[i] for i in range(3)]
    wx = pp[0] - C.b6 * rz[0] if C.b6 else pp[0]
    wy = pp[1] - C.b6 * rz[1] if C.b6 else pp[1]
    wz = pp[2] - C.b6 * rz[2] if C.b6 else pp[2]

    # --- step 2: theta1; shoulder axis: left u >= 0, right u < 0  -> (2, n)
    rho2 = wx * wx + wy * wy
    u2 = rho2 - C.e * C.e
    has_shoulder = u2 >= -2.0 * REACH_TOL_M * max(abs(C.e), 1.0)
    u_abs = np.sqrt(np.maximum(u2, 0.0))
    u = np.stack([u_abs, -u_abs])
    num_c = u * wx
    num_s = u * wy
    if C.e:
        num_c += C.e * wy
        num_s -= C.e * wx
    theta1 = np.arctan2(num_s, num_c)
    shoulder_sing = rho2 < SHOULDER_SINGULAR_M ** 2
    with np.errstate(invalid="ignore", divide="ignore"):   # rho2 = 0 (shoulder singular) rows are replaced below
        inv_rho2 = 1.0 / rho2
        C1 = num_c * inv_rho2
        S1 = num_s * inv_rho2
    if shoulder_sing.any():
        ref1 = np.broadcast_to(theta_ref[0], (n,))
        t1 = np.stack([ref1, ref1 + math.pi])
        theta1 = np.where(shoulder_sing, t1, theta1)
        C1 = np.where(shoulder_sing, np.cos(t1), C1)
        S1 = np.where(shoulder_sing, np.sin(t1), S1)

    # --- step 3: theta3 in the J2 plane, per shoulder branch (2, n)
    X = u - C.a1 if C.a1 else u
    Y = C.sa1 * (wz - C.b1)
    r2 = X * X + Y * Y
    cg = (r2 - (C.a2 * C.a2 + C.L * C.L)) * (1.0 / (2.0 * C.a2 * C.L))
    r = np.sqrt(r2)
    beyond = r - C.reach_max
    inside = C.reach_min - r
    reach_ok = (beyond <= REACH_TOL_M) & (inside <= REACH_TOL_M) & has_shoulder
    np.clip(cg, -1.0, 1.0, out=cg)
    g_abs = np.arccos(cg)
    sg_abs = np.sqrt(np.maximum(1.0 - cg * cg, 0.0))
    # elbow up <=> sign(sin gamma) * shoulder_sign == -sin(alpha1)   (kinematics.labels)
    up = -C.sa1 * np.array([1.0, -1.0])          # sign of sin(gamma) for "up", per shoulder
    esign = np.stack([up, -up])[:, :, None]      # (elbow, shoulder, 1)
    gamma = esign * g_abs                        # (2e, 2s, n)
    sg = esign * sg_abs
    theta3 = gamma - C.phi

    # --- step 4: theta2 (2e, 2s, n)
    kc = C.a2 + C.L * cg                         # (2s, n)
    ks = C.L * sg
    num_c2 = X * kc + Y * ks
    num_s2 = Y * kc - X * ks
    theta2 = np.arctan2(num_s2, num_c2)
    with np.errstate(invalid="ignore", divide="ignore"):
        a2r = C.a2 / r2
    # direction elbow -> wrist = (cos, sin)(theta2 + gamma); turn by -phi for theta23
    dx = (X - a2r * num_c2) * (1.0 / C.L)
    dy = (Y - a2r * num_s2) * (1.0 / C.L)
    C23 = dx * C.cphi + dy * C.sphi
    S23 = dy * C.cphi - dx * C.sphi

    # --- step 5: wrist. M columns 1 and 3 = R_0_3^T x', R_0_3^T z'
    def to_frame3(r):
        v1x = C1 * r[0] + S1 * r[1]              # Rz(theta1)^T, then Rx(alpha1)^T: (x, sa1 z, -sa1 y)
        v1y = C1 * r[1] - S1 * r[0]
        v2y = C.sa1 * r[2]
        v3x = C23 * v1x + S23 * v2y              # Rz(theta23)^T, then Rx(alpha3)^T: (x, sa3 z, -sa3 y)
        v3y = C23 * v2y - S23 * v1x
        return v3x, np.broadcast_to((-C.sa3 * C.sa1) * v1y, v3x.shape), -C.sa3 * v3y

    M11, M21, M31 = to_frame3(rx)
    M13, M23, M33 = to_frame3(rz)
    S5 = np.sqrt(M13 * M13 + M23 * M23)          # >= 0: the noflip branch
    C5 = (-C.s4 * C.s5) * M33
    theta5 = np.arctan2(S5, C5)
    wsing = S5 < WRIST_SINGULAR_SIN
    theta4 = np.arctan2(C.s5 * M23, C.s5 * M13)
    with np.errstate(invalid="ignore", divide="ignore"):   # S5 = 0 rows are replaced below
        k5 = C.s5 / S5
        C4 = M13 * k5
        S4 = M23 * k5
    if wsing.any():
        ref4 = np.broadcast_to(theta_ref[3], (n,))
        theta4 = np.where(wsing, ref4, theta4)
        C4 = np.where(wsing, np.cos(ref4), C4)
        S4 = np.where(wsing, np.sin(ref4), S4)
        # theta5 snaps to the singularity itself (0 or pi): the pose then misses its target by at
        # most |sin theta5| whatever theta4 is (kinematics.tolerances.WRIST_SINGULAR_SIN)
        C5 = np.where(wsing, np.where(C5 < 0.0, -1.0, 1.0), C5)
        theta5 = np.where(wsing, np.where(C5 < 0.0, math.pi, 0.0), theta5)
        S5w = np.where(wsing, 0.0, S5)
    else:
        S5w = S5
    num_s6 = (C.s4 * C.s5) * (S4 * M11 - C4 * M21)
    num_c6 = C5 * (C4 * M11 + S4 * M21) + C.s4 * S5w * M31
    theta6 = np.arctan2(num_s6, num_c6)

    # --- controller joints, wrapped and shifted into the limits, written per (joint, branch)
    within = np.empty((8, n), dtype=bool)
    within4 = within.reshape(2, 2, 2, n)              # (elbow, shoulder, wrist, n) view
    within4[:] = reach_ok[None, :, None, :]
    arm = [theta1, theta2.reshape(4, n), theta3.reshape(4, n)]
    arm_view = [(1, 2, 1, n), (2, 2, 1, n), (2, 2, 1, n)]   # how each broadcasts over the branches
    # ranges of the raw D-H angles: atan2 in [-pi, pi]; theta3 = gamma - phi
    raw = [(-math.pi, math.pi), (-math.pi, math.pi), (-math.pi - C.phi, math.pi - C.phi)]
    qs: list = [None] * 6
    for j in range(3):
        off, sg = float(JM.offset[j]), float(JM.sign[j])
        d = arm[j] - off if off else arm[j]
        bounds: list[float] | None = sorted((sg * (raw[j][0] - off), sg * (raw[j][1] - off)))
        for (jj, i, f) in JM.couple:
            if jj == j:   # theta_j = off + s_j q_j + f q_i: broadcast q_i (2 | 4 rows) to this joint's rows
                qi = qs[i] if qs[i].shape[0] == d.shape[0] else qs[i][[0, 1, 0, 1]]
                d = d - f * qi
                bounds = None
        if sg < 0:
            d = -d
        qj, inj = map_joint(JM, j, d, bounds)
        qs[j] = qj
        q_out[j].reshape(2, 2, 2, n)[:] = qj.reshape(arm_view[j])
        if inj is not None:
            within4 &= inj.reshape(arm_view[j])
    # wrist: the noflip values through the general map; the flipped ones derived from them,
    # theta4/theta6 + pi -> q +- pi, theta5 -> -theta5 (paper eqs. 58-59)
    for j, t in zip((3, 4, 5), (theta4, theta5, theta6)):
        off, sg = float(JM.offset[j]), float(JM.sign[j])
        d = t.reshape(4, n)
        d = d - off if off else d
        if sg < 0:
            d = -d
        lo_b, hi_b = sorted((sg * (-math.pi - off), sg * (math.pi - off)))
        qa, ina = map_joint(JM, j, d, (lo_b, hi_b))
        q_out[j, 0::2] = qa
        if j == 4:
            d = -d - (2.0 * sg * off) if off else -d      # s(-theta5 - off) = -q - 2 s off
            qb, inb = map_joint(JM, j, d, (-hi_b - 2.0 * sg * off, -lo_b - 2.0 * sg * off))
        else:
            qb, inb = limit_joint(JM, j, np.where(qa > 0.0, qa - math.pi, qa + math.pi) if JM.kind[j] <= 1
                                  else wrap_pm_pi(qa))
        q_out[j, 1::2] = qb
        if ina is not None:
            within[0::2] &= ina
        if inb is not None:
            within[1::2] &= inb
    valid_out.reshape(2, 2, 2, n)[:] = reach_ok[None, :, None, :]
    within_out[:] = within
    if not reach_ok.all():
        q_out[:, ~valid_out] = np.nan
    sin5_out[:] = S5
    if not reach_ok.all():
        sin5_out[:, ~reach_ok] = np.nan
    elbow_out[:] = sg_abs
    shoulder_out[:] = u_abs
    wsing_out[:] = wsing
    ssing_out[:] = shoulder_sing
    # reach diagnostics: how far beyond the outer sphere (best branch), how deep inside the
    # inner region (the lateral-offset cylinder, or the elbow's inner sphere in any branch)
    excess_out[:] = beyond.min(axis=0)
    deficit_out[:] = np.where(has_shoulder, inside.max(axis=0), abs(C.e) - np.sqrt(rho2))


__all__ = ["SphericalWrist", "SPHERICAL", "IKConstants", "ik_constants", "CHUNK"]
