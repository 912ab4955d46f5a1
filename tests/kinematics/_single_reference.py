"""The single-pose paths as they were at bc7fba8 (before issue 17's single-pose work), kept
verbatim as the reference that ``test_single_reference.py`` holds the new paths to, bit for bit.

Copied from ``kinematics/solvers/spherical_single.py`` (``ik_single``, ``ik_single_batched`` and
their helpers), ``kinematics/fk.py`` (``fk_check_single``), ``kinematics/variants.py``
(``_variants_single``), ``kinematics/solvers/spherical.py`` (``SphericalWrist._one``) and
``kinematics/ik.py`` (the single-pose branch of ``ik`` and ``_invalidate_misses_single``);
only the imports are adjusted. Do not edit: it is the old behaviour.
"""

from __future__ import annotations

import math
import struct
from array import array
from functools import lru_cache
from itertools import product

import numpy as np

from kinematics.errors import KinematicsError
from kinematics.fk import scalar_constants
from kinematics.joint_map import wrap_and_limit
from kinematics.solution import IKSolution, pose_status, pose_status_single
from kinematics.solvers._chunks import single_refs
from kinematics.solvers.spherical import _constants
from kinematics.tolerances import (CHECK_POS_TOL_M, CHECK_ROT_TOL_RAD, LIMIT_TOL_RAD, ORTHONORMAL_TOL, REACH_TOL_M,
                                   SAME_JOINTS_RAD, SHOULDER_SINGULAR_M, WRIST_SINGULAR_SIN)
from kinematics.transforms import check_pose_single
from kinematics.variants import Variants

PI = math.pi
TWO_PI = 2.0 * math.pi
_atan2, _sqrt, _acos = math.atan2, math.sqrt, math.acos
_PACK_Q = struct.Struct("48d")


def ik_single(C, JM, T, ref1: float, ref4: float):
    """All 8 branches of one pose. ``T`` is a 4x4 nested list (validated by the caller).

    Returns ``(q, valid, within, sin5, elbow, shoulder, wsing, ssing, excess, deficit)`` with
    ``q`` a flat list of 8 x 6 floats (NaN where invalid), ``sin5`` and ``wsing`` 4 values in
    (elbow, shoulder) order, ``elbow`` 2 values per shoulder.
    """
    (r00, r01, r02, p0), (r10, r11, r12, p1), (r20, r21, r22, p2) = T[0], T[1], T[2]
    # --- step 1: T' = L T K
    RK, pk = C.RK_list, C.pK_list
    if C.identity_right_rot:
        x0, x1, x2, z0, z1, z2 = r00, r10, r20, r02, r12, r22
    else:
        x0 = r00 * RK[0][0] + r01 * RK[1][0] + r02 * RK[2][0]
        x1 = r10 * RK[0][0] + r11 * RK[1][0] + r12 * RK[2][0]
        x2 = r20 * RK[0][0] + r21 * RK[1][0] + r22 * RK[2][0]
        z0 = r00 * RK[0][2] + r01 * RK[1][2] + r02 * RK[2][2]
        z1 = r10 * RK[0][2] + r11 * RK[1][2] + r12 * RK[2][2]
        z2 = r20 * RK[0][2] + r21 * RK[1][2] + r22 * RK[2][2]
    q0 = p0 + r00 * pk[0] + r01 * pk[1] + r02 * pk[2]
    q1 = p1 + r10 * pk[0] + r11 * pk[1] + r12 * pk[2]
    q2 = p2 + r20 * pk[0] + r21 * pk[1] + r22 * pk[2]
    if not C.identity_left:
        RL = C.RL_list
        x0, x1, x2 = (RL[i][0] * x0 + RL[i][1] * x1 + RL[i][2] * x2 for i in range(3))
        z0, z1, z2 = (RL[i][0] * z0 + RL[i][1] * z1 + RL[i][2] * z2 for i in range(3))
        q0, q1, q2 = (RL[i][0] * q0 + RL[i][1] * q1 + RL[i][2] * q2 for i in range(3))
    pL = C.pL_list
    b6 = C.b6
    wx = q0 + pL[0] - b6 * z0
    wy = q1 + pL[1] - b6 * z1
    wz = q2 + pL[2] - b6 * z2

    # --- step 2: theta1 per shoulder (left u >= 0, right u < 0)
    e = C.e
    rho2 = wx * wx + wy * wy
    u2 = rho2 - e * e
    has_shoulder = u2 >= -2.0 * REACH_TOL_M * max(abs(e), 1.0)
    u_abs = _sqrt(u2) if u2 > 0.0 else 0.0
    ssing = rho2 < SHOULDER_SINGULAR_M * SHOULDER_SINGULAR_M
    if ssing:   # wrist centre on the J1 axis: theta1 from the reference (docstring of .spherical)
        t1a, t1b = ref1, ref1 + PI
        sh = ((t1a, math.cos(t1a), math.sin(t1a), u_abs), (t1b, math.cos(t1b), math.sin(t1b), -u_abs))
    else:
        nca, nsa = u_abs * wx + e * wy, u_abs * wy - e * wx
        ncb, nsb = -u_abs * wx + e * wy, -u_abs * wy - e * wx
        sh = ((_atan2(nsa, nca), nca / rho2, nsa / rho2, u_abs), (_atan2(nsb, ncb), ncb / rho2, nsb / rho2, -u_abs))

    a1, a2, L, sa1, sa3, phi = C.a1, C.a2, C.L, C.sa1, C.sa3, C.phi
    cphi, sphi, s4, s5 = C.cphi, C.sphi, C.s4, C.s5
    s45 = s4 * s5
    k3 = -sa3 * sa1
    two_a2L = 2.0 * a2 * L
    a2L2 = a2 * a2 + L * L
    inv_L = 1.0 / L
    m0, m1, m2, m3, m4, m5 = JM.mappers
    coupled = bool(JM.couple)
    reach_max, reach_min = C.reach_max, C.reach_min
    atan2, sqrt = _atan2, _sqrt
    # flipped wrist from the mapped noflip values when the joint is not shifted by 2*pi
    # (limit kinds 0/1): theta4/6 + pi -> q -+ pi; theta5 -> -q when its offset is 0
    kind = JM.kind
    flip4 = kind[3] <= 1
    flip6 = kind[5] <= 1
    flip5 = kind[4] <= 1 and JM.offset_list[4] == 0.0
    lo4, hi4, lo5, hi5, lo6, hi6 = JM.lo_list[3], JM.hi_list[3], JM.lo_list[4], JM.hi_list[4], JM.lo_list[5], JM.hi_list[5]
    all4, all5, all6 = kind[3] == 0, kind[4] == 0, kind[5] == 0
    # "simple" joints (zero offset, limits of kind 0/1) map an atan2 value t in [-pi, pi] as
    # q = sign * t with -pi -> +pi, inline instead of through the mapper call. The four inline
    # blocks below repeat on purpose: a call costs ~7% of the whole solve (callgrind).
    offs, signs = JM.offset_list, JM.sign_list
    simple2, simple4, simple5, simple6 = (offs[j] == 0.0 and kind[j] <= 1 and not (coupled and j == 1)
                                          for j in (1, 3, 4, 5))
    sg2, sg4, sg5, sg6 = signs[1], signs[3], signs[4], signs[5]
    lo2, hi2, all2 = JM.lo_list[1], JM.hi_list[1], kind[1] == 0
    Y = sa1 * (wz - C.b1)
    q_out = [math.nan] * 48     # flat (8, 6), row k = branch k
    valid = [False] * 8
    within = [False] * 8
    sin5 = [0.0] * 4
    wsing = [False] * 4
    elbow = [0.0, 0.0]
    beyond_min = math.inf
    inside_max = -math.inf
    for si in (0, 1):
        t1, C1, S1, u = sh[si]
        # --- step 3
        X = u - a1
        r2 = X * X + Y * Y
        r = sqrt(r2)
        cg = (r2 - a2L2) / two_a2L
        beyond = r - reach_max
        inside = reach_min - r
        if beyond < beyond_min:
            beyond_min = beyond
        if inside > inside_max:
            inside_max = inside
        ok = beyond <= REACH_TOL_M and inside <= REACH_TOL_M and has_shoulder
        cg = 1.0 if cg > 1.0 else (-1.0 if cg < -1.0 else cg)
        sg_abs = _sqrt(1.0 - cg * cg) if cg * cg < 1.0 else 0.0
        elbow[si] = sg_abs
        if not ok:
            sin5[si] = sin5[2 + si] = math.nan
            continue
        g_abs = _acos(cg)
        up = -sa1 if si == 0 else sa1
        kc = a2 + L * cg
        # first half of R_0_3^T (Rz(theta1)^T, Rx(alpha1)^T): depends on the shoulder only
        vx_x, vy_x, vz_x = C1 * x0 + S1 * x1, C1 * x1 - S1 * x0, sa1 * x2
        vx_z, vy_z, vz_z = C1 * z0 + S1 * z1, C1 * z1 - S1 * z0, sa1 * z2
        M21, M23 = k3 * vy_x, k3 * vy_z
        qa1, in1 = m0(t1)
        for ei in (0, 1):
            es = up if ei == 0 else -up
            sg = es * sg_abs
            t3 = es * g_abs - phi
            # --- step 4
            ks = L * sg
            nc2 = X * kc + Y * ks
            ns2 = Y * kc - X * ks
            t2 = atan2(ns2, nc2)
            a2r = a2 / r2
            dx = (X - a2r * nc2) * inv_L
            dy = (Y - a2r * ns2) * inv_L
            C23 = dx * cphi + dy * sphi
            S23 = dy * cphi - dx * sphi
            # --- step 5: second half of R_0_3^T (Rz(theta23)^T, Rx(alpha3)^T)
            M11 = C23 * vx_x + S23 * vz_x
            M31 = -sa3 * (C23 * vz_x - S23 * vx_x)
            M13 = C23 * vx_z + S23 * vz_z
            M33 = -sa3 * (C23 * vz_z - S23 * vx_z)
            S5 = sqrt(M13 * M13 + M23 * M23)
            C5 = -s45 * M33
            t5 = atan2(S5, C5)
            ws = S5 < WRIST_SINGULAR_SIN
            if ws:   # theta4 from the reference, theta5 snapped to 0 or pi (as the batched solver)
                t4 = ref4
                C4, S4 = math.cos(ref4), math.sin(ref4)
                if C5 < 0.0:
                    C5, t5 = -1.0, PI
                else:
                    C5, t5 = 1.0, 0.0
                t6 = atan2(s45 * (S4 * M11 - C4 * M21), C5 * (C4 * M11 + S4 * M21))
            else:
                t4 = atan2(s5 * M23, s5 * M13)
                C4, S4 = s5 * M13 / S5, s5 * M23 / S5
                t6 = atan2(s45 * (S4 * M11 - C4 * M21), C5 * (C4 * M11 + S4 * M21) + s4 * S5 * M31)
            ai = 2 * ei + si
            sin5[ai] = S5
            wsing[ai] = ws
            # --- controller joints
            if coupled:
                qa2, in2, qa3, in3 = _coupled_arm(JM, qa1, t2, t3)
            else:
                if simple2:
                    qa2 = sg2 * t2
                    if qa2 <= -PI:
                        qa2 += TWO_PI
                    in2 = all2 or lo2 <= qa2 <= hi2
                else:
                    qa2, in2 = m1(t2)
                qa3, in3 = m2(t3)
            if simple4:
                qa4 = sg4 * t4
                if qa4 <= -PI:
                    qa4 += TWO_PI
                in4 = all4 or lo4 <= qa4 <= hi4
            else:
                qa4, in4 = m3(t4)
            if simple5:
                qa5 = sg5 * t5
                if qa5 <= -PI:
                    qa5 += TWO_PI
                in5 = all5 or lo5 <= qa5 <= hi5
            else:
                qa5, in5 = m4(t5)
            if simple6:
                qa6 = sg6 * t6
                if qa6 <= -PI:
                    qa6 += TWO_PI
                in6 = all6 or lo6 <= qa6 <= hi6
            else:
                qa6, in6 = m5(t6)
            if flip4:
                qb4 = qa4 - PI if qa4 > 0.0 else qa4 + PI
                jn4 = all4 or lo4 <= qb4 <= hi4
            else:
                qb4, jn4 = m3(t4 + PI)
            if flip5:
                qb5 = -qa5 if qa5 != PI else PI
                jn5 = all5 or lo5 <= qb5 <= hi5
            else:
                qb5, jn5 = m4(-t5)
            if flip6:
                qb6 = qa6 - PI if qa6 > 0.0 else qa6 + PI
                jn6 = all6 or lo6 <= qb6 <= hi6
            else:
                qb6, jn6 = m5(t6 + PI)
            arm_in = in1 and in2 and in3
            k = 4 * ei + 2 * si
            q_out[6 * k:6 * k + 12] = (qa1, qa2, qa3, qa4, qa5, qa6, qa1, qa2, qa3, qb4, qb5, qb6)
            valid[k] = valid[k + 1] = True
            within[k] = arm_in and in4 and in5 and in6
            within[k + 1] = arm_in and jn4 and jn5 and jn6
    deficit = inside_max if has_shoulder else abs(e) - _sqrt(rho2)
    return q_out, valid, within, sin5, elbow, u_abs, wsing, ssing, beyond_min, deficit


def _coupled_arm(JM, q1, t2, t3):
    """J2/J3 with a coupling ``theta_j = off_j + s_j q_j + f q_i`` (Fanuc, ABB parallel arms)."""
    qs = [q1, None, None]
    out = []
    for j, t in ((1, t2), (2, t3)):
        d = t - JM.offset_list[j]
        for (jj, i, f) in JM.couple:
            if jj == j:
                d -= f * qs[i]
        if JM.sign_list[j] < 0:
            d = -d
        qj, inj = wrap_and_limit(d, JM.kind[j], JM.lo_list[j], JM.hi_list[j])
        qs[j] = qj
        out += [qj, inj]
    return out



def _wrap(d: float, lo_b: float, hi_b: float) -> float:
    """:func:`kinematics.joint_map.map_joint`'s wrap of one value that lies in ``[lo_b, hi_b]``."""
    if -3.0 * PI < lo_b and hi_b <= 3.0 * PI:
        if hi_b > PI and d > PI:
            d = d - TWO_PI
        if lo_b <= -PI and d <= -PI:
            d = d + TWO_PI
        return d
    return d - TWO_PI * math.ceil((d - PI) * (1.0 / TWO_PI))


def _limit(q: float, kind: int, lo: float, hi: float) -> tuple[float, bool]:
    """:func:`kinematics.joint_map.limit_joint` of one value, the same arithmetic."""
    if kind == 0:
        return q, True
    if kind == 1:
        return q, lo <= q <= hi
    if kind == 2:
        q = q - TWO_PI if q > hi else (q + TWO_PI if q < lo else q)
        return q, lo <= q <= hi
    k_lo = float(math.ceil((lo - q) / TWO_PI))
    k_hi = float(math.floor((hi - q) / TWO_PI))
    ok = k_lo <= k_hi
    return q + TWO_PI * (min(max(0.0, k_lo), k_hi) if ok else 0.0), ok


@lru_cache(maxsize=128)
def _bounds(JM, phi: float):
    """The ranges ``map_joint`` gets per joint in ``spherical._solve_chunk`` (None where J2/J3
    are coupled): the arm's three, the wrist's three, the flipped theta5's; once per chain."""
    offs, signs = JM.offset_list, JM.sign_list
    raw = ((-PI, PI), (-PI, PI), (-PI - phi, PI - phi))
    arm_b: list[list[float] | None] = [sorted((signs[j] * (raw[j][0] - offs[j]), signs[j] * (raw[j][1] - offs[j])))
                                       for j in range(3)]
    for (jj, _, _) in JM.couple:
        arm_b[jj] = None
    wr_b = [sorted((signs[j] * (-PI - offs[j]), signs[j] * (PI - offs[j]))) for j in (3, 4, 5)]
    off4, sg4 = offs[4], signs[4]
    b5 = (-wr_b[1][1] - 2.0 * sg4 * off4, -wr_b[1][0] - 2.0 * sg4 * off4)
    return arm_b, wr_b, b5


def frame_prime(C, rx, ry, rz, pp):
    """Step 1 of the spherical solvers: ``T' = L T K`` from the target's axes ``rx, ry, rz`` and
    origin ``pp`` (three floats each, or three arrays of a chunk's poses), and the wrist centre
    ``w = p' - b6 z'``: returns ``(x', z', w)``, each three floats or arrays. One code for
    :func:`ik_single_batched` and the batched chunk solver
    (:func:`kinematics.solvers.spherical._solve_chunk`): the same operations in the same order
    on floats and on arrays, terms with a zero constant left out, so the same numbers."""
    if not C.identity_right_rot:
        RK = C.RK_list
        rx_n = [rx[i] * RK[0][0] + ry[i] * RK[1][0] + rz[i] * RK[2][0] for i in range(3)]
        rz_n = [rx[i] * RK[0][2] + ry[i] * RK[1][2] + rz[i] * RK[2][2] for i in range(3)]
    else:
        rx_n, rz_n = rx, rz
    pk = C.pK_list
    pp = list(pp)
    for i in range(3):
        acc = pp[i]
        for col, kcoef in ((rx, pk[0]), (ry, pk[1]), (rz, pk[2])):
            if kcoef:
                acc = acc + col[i] * kcoef
        pp[i] = acc
    rx, rz = rx_n, rz_n
    if not C.identity_left:
        RL = C.RL_list
        rx = [RL[i][0] * rx[0] + RL[i][1] * rx[1] + RL[i][2] * rx[2] for i in range(3)]
        rz = [RL[i][0] * rz[0] + RL[i][1] * rz[1] + RL[i][2] * rz[2] for i in range(3)]
        pp = [RL[i][0] * pp[0] + RL[i][1] * pp[1] + RL[i][2] * pp[2] for i in range(3)]
    pL = C.pL_list
    pp = [pp[i] + pL[i] if pL[i] else pp[i] for i in range(3)]
    b6 = C.b6
    w = [pp[i] - b6 * rz[i] if b6 else pp[i] for i in range(3)]
    return rx, rz, w


def ik_single_batched(C, JM, T, ref1: float, ref4: float):
    """All 8 branches of one pose with the batched solver's arithmetic, operation for operation
    (:func:`kinematics.solvers.spherical._solve_chunk`; ``math``'s atan2, acos, sqrt, cos and
    sin give the same floats as numpy's here, which ``tests/kinematics/test_single_paths.py``
    checks): the batched result of the pose, bit for bit (signed zeros aside), in plain floats.
    The batched solver evaluates some of these expressions in an exactly equivalent form (a
    factor of +-1 folded into a sign, ``x + (-y)`` as ``x - y``, a product shared by the two
    elbows computed once, a conditional shift as ``q - w`` with ``w = +0.0`` where it does not
    apply), which changes no float: a change there that does must be made here too.

    :func:`ik_single` is faster but rounds differently (it divides where the batched code
    multiplies by a reciprocal, ...): its joints agree to ~1e-11, further near a singularity.
    ``kinematics.ik(..., check=True)`` of one pose (``sixr ik``, ``/v1/ik``) used the batched
    solver, so it uses this one. Returns what :func:`ik_single` returns.
    """
    (r00, r01, r02, p0), (r10, r11, r12, p1), (r20, r21, r22, p2) = T[0], T[1], T[2]
    # --- step 1: T' = L T K
    rx, rz, (wx, wy, wz) = frame_prime(C, [r00, r10, r20], [r01, r11, r21], [r02, r12, r22], [p0, p1, p2])
    x0, x1, x2 = rx
    z0, z1, z2 = rz

    # --- step 2: theta1 per shoulder
    e = C.e
    rho2 = wx * wx + wy * wy
    u2 = rho2 - e * e
    has_shoulder = u2 >= -2.0 * REACH_TOL_M * max(abs(e), 1.0)
    u_abs = _sqrt(u2 if u2 > 0.0 else 0.0)
    ssing = rho2 < SHOULDER_SINGULAR_M ** 2
    sh: list[tuple[float, float, float, float]] = []
    if ssing:
        t1a, t1b = ref1, ref1 + PI
        sh = [(t1a, math.cos(t1a), math.sin(t1a), u_abs), (t1b, math.cos(t1b), math.sin(t1b), -u_abs)]
    else:
        inv_rho2 = 1.0 / rho2
        for u in (u_abs, -u_abs):
            num_c = u * wx
            num_s = u * wy
            if e:
                num_c += e * wy
                num_s -= e * wx
            sh.append((_atan2(num_s, num_c), num_c * inv_rho2, num_s * inv_rho2, u))

    a1, a2, L, sa1, sa3, phi = C.a1, C.a2, C.L, C.sa1, C.sa3, C.phi
    cphi, sphi, s4, s5 = C.cphi, C.sphi, C.s4, C.s5
    a2L2 = a2 * a2 + L * L
    inv_2a2L = 1.0 / (2.0 * a2 * L)
    inv_L = 1.0 / L
    k3 = -sa3 * sa1
    nsa3 = -sa3
    ns45 = -s4 * s5
    s45 = s4 * s5
    kind, offs, signs, lo_l, hi_l = JM.kind, JM.offset_list, JM.sign_list, JM.lo_list, JM.hi_list
    couple = JM.couple
    arm_b, wr_b, b5 = _bounds(JM, phi)
    wrist_simple = all(offs[j] == 0.0 and kind[j] <= 1 for j in (3, 4, 5))
    neg4, neg5, neg6 = signs[3] < 0, signs[4] < 0, signs[5] < 0
    all4, all5, all6 = kind[3] == 0, kind[4] == 0, kind[5] == 0
    lo4, lo5, lo6, hi4, hi5, hi6 = lo_l[3], lo_l[4], lo_l[5], hi_l[3], hi_l[4], hi_l[5]

    def arm_joint(j, t, qs):
        d = t - offs[j] if offs[j] else t
        for (jj, i, f) in couple:
            if jj == j:
                d = d - f * qs[i]
        if signs[j] < 0:
            d = -d
        bnd = arm_b[j]
        q = _wrap(d, bnd[0], bnd[1]) if bnd is not None else d - TWO_PI * math.ceil((d - PI) * (1.0 / TWO_PI))
        return _limit(q, kind[j], lo_l[j], hi_l[j])

    Y = sa1 * (wz - C.b1)
    q_out = [math.nan] * 48
    valid = [False] * 8
    within = [False] * 8
    sin5 = [0.0] * 4
    wsing = [False] * 4
    elbow = [0.0, 0.0]
    beyond_l = [0.0, 0.0]
    inside_l = [0.0, 0.0]
    for si in (0, 1):
        t1, C1, S1, u = sh[si]
        # --- step 3
        X = u - a1 if a1 else u
        r2 = X * X + Y * Y
        cg = (r2 - a2L2) * inv_2a2L
        r = _sqrt(r2)
        beyond = r - C.reach_max
        inside = C.reach_min - r
        beyond_l[si], inside_l[si] = beyond, inside
        ok = beyond <= REACH_TOL_M and inside <= REACH_TOL_M and has_shoulder
        cg = 1.0 if cg > 1.0 else (-1.0 if cg < -1.0 else cg)
        g_abs = _acos(cg)
        sg_abs = _sqrt(max(1.0 - cg * cg, 0.0))
        elbow[si] = sg_abs
        up = -sa1 * (1.0 if si == 0 else -1.0)
        kc = a2 + L * cg
        # Rz(theta1)^T, Rx(alpha1)^T of x' and z' (to_frame3's first half)
        v1x_x, v1y_x, v2y_x = C1 * x0 + S1 * x1, C1 * x1 - S1 * x0, sa1 * x2
        v1x_z, v1y_z, v2y_z = C1 * z0 + S1 * z1, C1 * z1 - S1 * z0, sa1 * z2
        M21, M23 = k3 * v1y_x, k3 * v1y_z
        q1, in1 = arm_joint(0, t1, (None, None, None))
        for ei in (0, 1):
            es = up if ei == 0 else -up
            sg = es * sg_abs
            t3 = es * g_abs - phi
            # --- step 4
            ks = L * sg
            nc2 = X * kc + Y * ks
            ns2 = Y * kc - X * ks
            t2 = _atan2(ns2, nc2)
            a2r = a2 / r2 if r2 else math.copysign(math.inf, a2)
            dx = (X - a2r * nc2) * inv_L
            dy = (Y - a2r * ns2) * inv_L
            C23 = dx * cphi + dy * sphi
            S23 = dy * cphi - dx * sphi
            # --- step 5
            M11 = C23 * v1x_x + S23 * v2y_x
            M31 = nsa3 * (C23 * v2y_x - S23 * v1x_x)
            M13 = C23 * v1x_z + S23 * v2y_z
            M33 = nsa3 * (C23 * v2y_z - S23 * v1x_z)
            S5 = _sqrt(M13 * M13 + M23 * M23)
            C5 = ns45 * M33
            t5 = _atan2(S5, C5)
            ws = S5 < WRIST_SINGULAR_SIN
            if ws:
                t4 = ref4
                C4, S4 = math.cos(ref4), math.sin(ref4)
                C5 = -1.0 if C5 < 0.0 else 1.0
                t5 = PI if C5 < 0.0 else 0.0
                S5w = 0.0
            else:
                t4 = _atan2(s5 * M23, s5 * M13)
                k5 = s5 / S5
                C4, S4 = M13 * k5, M23 * k5
                S5w = S5
            t6 = _atan2(s45 * (S4 * M11 - C4 * M21), C5 * (C4 * M11 + S4 * M21) + s4 * S5w * M31)
            ai = 2 * ei + si
            sin5[ai] = S5 if ok else math.nan
            wsing[ai] = ws
            # --- controller joints (spherical._solve_chunk's loops)
            q2, in2 = arm_joint(1, t2, (q1, None, None))
            q3, in3 = arm_joint(2, t3, (q1, q2, None))
            if wrist_simple:   # zero offsets, limits of kind 0/1: _wrap and _limit inline, the same arithmetic
                d = -t4 if neg4 else t4
                qa4 = d + TWO_PI if d <= -PI else d
                qb4 = qa4 - PI if qa4 > 0.0 else qa4 + PI
                d = -t5 if neg5 else t5
                qa5 = d + TWO_PI if d <= -PI else d
                d = -d
                qb5 = d + TWO_PI if d <= -PI else d
                d = -t6 if neg6 else t6
                qa6 = d + TWO_PI if d <= -PI else d
                qb6 = qa6 - PI if qa6 > 0.0 else qa6 + PI
                k = 4 * ei + 2 * si
                arm_in = ok and in1 and in2 and in3
                within[k] = arm_in and (all4 or lo4 <= qa4 <= hi4) and (all5 or lo5 <= qa5 <= hi5) and (all6 or lo6 <= qa6 <= hi6)
                within[k + 1] = arm_in and (all4 or lo4 <= qb4 <= hi4) and (all5 or lo5 <= qb5 <= hi5) and (all6 or lo6 <= qb6 <= hi6)
                if ok:
                    q_out[6 * k:6 * k + 12] = (q1, q2, q3, qa4, qa5, qa6, q1, q2, q3, qb4, qb5, qb6)
                    valid[k] = valid[k + 1] = True
                continue
            wa: list = []
            wb: list = []
            for jw, t in ((3, t4), (4, t5), (5, t6)):
                off, sgn = offs[jw], signs[jw]
                d = t - off if off else t
                if sgn < 0:
                    d = -d
                lo_b, hi_b = wr_b[jw - 3]
                qa, ina = _limit(_wrap(d, lo_b, hi_b), kind[jw], lo_l[jw], hi_l[jw])
                if jw == 4:
                    d = -d - (2.0 * sgn * off) if off else -d
                    qb, inb = _limit(_wrap(d, b5[0], b5[1]), kind[jw], lo_l[jw], hi_l[jw])
                elif kind[jw] <= 1:
                    qb, inb = _limit(qa - PI if qa > 0.0 else qa + PI, kind[jw], lo_l[jw], hi_l[jw])
                else:
                    w = qa + PI
                    qb, inb = _limit(w - TWO_PI * math.ceil((w - PI) * (1.0 / TWO_PI)), kind[jw], lo_l[jw], hi_l[jw])
                wa += (qa, ina)
                wb += (qb, inb)
            k = 4 * ei + 2 * si
            arm_in = ok and in1 and in2 and in3
            within[k] = arm_in and wa[1] and wa[3] and wa[5]
            within[k + 1] = arm_in and wb[1] and wb[3] and wb[5]
            if ok:
                q_out[6 * k:6 * k + 12] = (q1, q2, q3, wa[0], wa[2], wa[4], q1, q2, q3, wb[0], wb[2], wb[4])
                valid[k] = valid[k + 1] = True
    excess = min(beyond_l)
    deficit = max(inside_l) if has_shoulder else abs(e) - _sqrt(rho2)
    return q_out, valid, within, sin5, elbow, u_abs, wsing, ssing, excess, deficit


def fk_check_single(chain: Chain, q, valid, T) -> list[bool]:
    """Scalar twin of :func:`fk_check` for the branches of one pose, in plain floats.

    ``q`` is the flat list of the ``K x 6`` controller joints (rad), ``valid`` the K flags of
    the branches to check (the others get True: nothing to check), ``T`` the target
    ``T_base_tcp`` as a 4x4 nested list. The same recursion as :func:`fk_single`; branches that
    share their first three D-H angles (the two wrists of one arm) share the frame after J3.
    Returns, per branch, ``|dp|^2 <= CHECK_POS_TOL_M^2`` and every rotation entry within
    ``CHECK_ROT_TOL_RAD``, the tests of :func:`fk_check`.
    """
    (T0, b, off, a, ca_l, sa_l, sign, couple, Tt) = scalar_constants(chain)
    cos, sin = math.cos, math.sin
    (t00, t01, t02, t03), (t10, t11, t12, t13), (t20, t21, t22, t23) = Tt[0], Tt[1], Tt[2]
    (g00, g01, g02, g03), (g10, g11, g12, g13), (g20, g21, g22, g23) = T[0], T[1], T[2]
    rot_tol, pos_tol2 = CHECK_ROT_TOL_RAD, CHECK_POS_TOL_M * CHECK_POS_TOL_M
    arms: dict = {}
    out = [True] * len(valid)
    for k, v in enumerate(valid):
        if not v:
            continue
        qk = q[6 * k:6 * k + 6]
        th = [off[j] + sign[j] * qk[j] for j in range(6)]
        for (j, i, f) in couple:
            th[j] += f * qk[i]
        key = (th[0], th[1], th[2])
        frame = arms.get(key)
        if frame is None:
            frame = _frames_single(T0, b, a, ca_l, sa_l, th, 0, 3, cos, sin)
            arms[key] = frame
        x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2 = _frames_single(frame, b, a, ca_l, sa_l, th, 3, 6, cos, sin)
        # frame @ T_flange_tcp, compared entry by entry
        d = (x0 * t00 + y0 * t10 + z0 * t20 - g00, x1 * t00 + y1 * t10 + z1 * t20 - g10,
             x2 * t00 + y2 * t10 + z2 * t20 - g20, x0 * t01 + y0 * t11 + z0 * t21 - g01,
             x1 * t01 + y1 * t11 + z1 * t21 - g11, x2 * t01 + y2 * t11 + z2 * t21 - g21,
             x0 * t02 + y0 * t12 + z0 * t22 - g02, x1 * t02 + y1 * t12 + z1 * t22 - g12,
             x2 * t02 + y2 * t12 + z2 * t22 - g22)
        e0 = x0 * t03 + y0 * t13 + z0 * t23 + p0 - g03
        e1 = x1 * t03 + y1 * t13 + z1 * t23 + p1 - g13
        e2 = x2 * t03 + y2 * t13 + z2 * t23 + p2 - g23
        bad = e0 * e0 + e1 * e1 + e2 * e2 > pos_tol2
        for di in d:
            if abs(di) > rot_tol:
                bad = True
        out[k] = not bad
    return out


def _frames_single(F, b, a, ca_l, sa_l, th, j0, j1, cos, sin):
    """The frame ``F`` after D-H rows ``j0..j1-1`` (:func:`fk_single`'s recursion): ``F`` is
    the 12 floats ``x, y, z, p`` or the 4x4 nested list of a transform; returns the 12 floats."""
    if len(F) == 12:
        x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2 = F
    else:
        (x0, y0, z0, p0), (x1, y1, z1, p1), (x2, y2, z2, p2) = F[0][:4], F[1][:4], F[2][:4]
    for i in range(j0, j1):
        c, s = cos(th[i]), sin(th[i])
        ca, sa, bi, ai = ca_l[i], sa_l[i], b[i], a[i]
        if bi:
            p0, p1, p2 = p0 + bi * z0, p1 + bi * z1, p2 + bi * z2
        xn0, xn1, xn2 = c * x0 + s * y0, c * x1 + s * y1, c * x2 + s * y2
        r0, r1, r2 = c * y0 - s * x0, c * y1 - s * x1, c * y2 - s * x2
        if not ca:   # a twist of +-90 deg (the snapped cos is exactly 0): the same values, fewer terms
            y0, y1, y2, z0, z1, z2 = sa * z0, sa * z1, sa * z2, -sa * r0, -sa * r1, -sa * r2
        elif not sa:
            y0, y1, y2, z0, z1, z2 = ca * r0, ca * r1, ca * r2, ca * z0, ca * z1, ca * z2
        else:
            y0, y1, y2 = ca * r0 + sa * z0, ca * r1 + sa * z1, ca * r2 + sa * z2
            z0, z1, z2 = ca * z0 - sa * r0, ca * z1 - sa * r1, ca * z2 - sa * r2
        x0, x1, x2 = xn0, xn1, xn2
        if ai:
            p0, p1, p2 = p0 + ai * x0, p1 + ai * x1, p2 + ai * x2
    return (x0, x1, x2, y0, y1, y2, z0, z1, z2, p0, p1, p2)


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


def _one(kernel, chain: Chain, T_base_tcp: np.ndarray, q_ref) -> IKSolution:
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


def _invalidate_misses_single(chain: Chain, sol: IKSolution, T: np.ndarray) -> None:
    """:func:`_invalidate_misses` for one pose (batch shape ()), by the scalar FK
    (:func:`kinematics.fk.fk_check_single`); ``T`` the validated (4, 4) target."""
    valid = sol.valid.tolist()
    ok = fk_check_single(chain, sol.q.reshape(-1).tolist(), valid, T.tolist())
    if all(ok):
        return
    miss = sol.valid & ~np.array(ok)   # never, unless a solver is wrong (as the batched guard)
    sol.valid = sol.valid & ~miss
    sol.within_limits = sol.within_limits & ~miss
    q = sol.q.copy()
    q[miss] = np.nan
    sol.q = q
    sol.status = np.int64(pose_status(sol.valid, sol.within_limits, sol.inner_deficit_m))



def ik_one(robot, T, *, q_ref=None, check: bool = False) -> IKSolution:
    """The old ``kinematics.ik`` of one (4, 4) array pose of a spherical-class chain."""
    chain = robot.chain if hasattr(robot, "chain") else robot
    if not check:
        return _one(ik_single, chain, T, q_ref)
    if q_ref is not None and np.shape(q_ref) != (6,):   # the batched solver (unchanged), as before
        from kinematics.solvers.spherical import SPHERICAL
        return SPHERICAL.solve(chain, T, q_ref)
    sol = _one(ik_single_batched, chain, T, q_ref)
    _invalidate_misses_single(chain, sol, T)
    return sol


def variants_one(robot, sol: IKSolution) -> Variants:
    """The old ``kinematics.variants`` of a single-pose solution."""
    return _variants_single(robot.chain if hasattr(robot, "chain") else robot, sol)
