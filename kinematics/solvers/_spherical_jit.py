"""The compiled twin of :func:`kinematics.solvers.spherical._solve_chunk` (numba): imported only
by :mod:`kinematics.accel` when the compiled kernels are on (it imports numba). The arithmetic
and the data layout are described in :mod:`.spherical_kernel`; the functions are at module
level so that numba's on-disk cache finds them (a kernel calling another one through a closure
misses the cache and compiles again in every process)."""

from __future__ import annotations

import math

import numba
import numpy as np

from ..status import BEYOND_REACH_INT as ST_BEYOND
from ..status import INSIDE_MIN_RADIUS_INT as ST_INSIDE
from ..status import OK_INT as ST_OK
from ..status import OUTSIDE_LIMITS_INT as ST_OUTSIDE
from .spherical_kernel import (F_2SOFF4, F_A1, F_A2, F_A2L2, F_ABSE, F_B1, F_B6, F_CF, F_CPHI, F_E,
                               F_HI, F_INV2A2L, F_INVL, F_L, F_LO, F_OFF, F_PHI, F_PK, F_PL, F_REACHTOL, F_RK, F_RL,
                               F_RMAX, F_RMIN, F_S4, F_S5, F_SA1, F_SA3, F_SG, F_SHTOL, F_SPHI, F_SS2, F_WS,
                               I_B5DOWN, I_B5MODE, I_B5UP, I_CI, I_CJ, I_DOWN, I_IDL, I_IDR, I_KIND, I_MODE,
                               I_NCOUPLE, I_UP, INV_TWO_PI, PI, TWO_PI,
                               G_A, G_B, G_C, G_CA, G_NC, G_OFF, G_POS2, G_ROT, G_SA, G_SG, G_T0, G_TT)

njit = numba.njit(cache=True, nogil=True, error_model="numpy")


@njit
def wrap(d, mode, up, down):   # pragma: no cover - runs compiled
    if mode == 1:
        if up == 1 and d > PI:
            d = d - TWO_PI
        if down == 1 and d <= -PI:
            d = d + TWO_PI
        return d
    t = (d - PI) * INV_TWO_PI
    t = math.ceil(t) * TWO_PI
    return d - t


@njit
def limit(q, kind, lo, hi):   # pragma: no cover - runs compiled; returns (q, inside)
    if kind == 0:
        return q, True
    if kind == 2:
        above = q > hi
        below = q < lo
        if above:
            q = q - TWO_PI
        if below:
            q = q + TWO_PI
    elif kind == 3:
        k_lo = math.ceil((lo - q) / TWO_PI)
        k_hi = math.floor((hi - q) / TWO_PI)
        ok = k_lo <= k_hi
        k = 0.0
        if ok:                      # np.clip(0.0, k_lo, k_hi): numpy's (a > b ? a : b), then (a < b ? a : b)
            k = 0.0 if 0.0 > k_lo else k_lo
            k = k if k < k_hi else k_hi
        return q + TWO_PI * k, ok
    return q, (q >= lo) and (q <= hi)


@njit
def nanmin2(a, b):   # pragma: no cover - np.minimum of two floats (NaN propagates)
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@njit
def nanmax2(a, b):   # pragma: no cover - np.maximum of two floats (NaN propagates)
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@njit
def pose(cf, ci, T, ref1, ref4, fo, bo):   # pragma: no cover - runs compiled
    # --- step 1: T' = L T K (frame_prime): x and z axes, origin, wrist centre
    rx0, rx1, rx2 = T[0, 0], T[1, 0], T[2, 0]
    ry0, ry1, ry2 = T[0, 1], T[1, 1], T[2, 1]
    rz0, rz1, rz2 = T[0, 2], T[1, 2], T[2, 2]
    p0, p1, p2 = T[0, 3], T[1, 3], T[2, 3]
    if ci[I_IDR] == 0:
        K = F_RK
        nx0 = rx0 * cf[K] + ry0 * cf[K + 3] + rz0 * cf[K + 6]
        nx1 = rx1 * cf[K] + ry1 * cf[K + 3] + rz1 * cf[K + 6]
        nx2 = rx2 * cf[K] + ry2 * cf[K + 3] + rz2 * cf[K + 6]
        nz0 = rx0 * cf[K + 2] + ry0 * cf[K + 5] + rz0 * cf[K + 8]
        nz1 = rx1 * cf[K + 2] + ry1 * cf[K + 5] + rz1 * cf[K + 8]
        nz2 = rx2 * cf[K + 2] + ry2 * cf[K + 5] + rz2 * cf[K + 8]
    else:
        nx0, nx1, nx2, nz0, nz1, nz2 = rx0, rx1, rx2, rz0, rz1, rz2
    k0, k1, k2 = cf[F_PK], cf[F_PK + 1], cf[F_PK + 2]
    if k0 != 0.0:
        p0, p1, p2 = p0 + rx0 * k0, p1 + rx1 * k0, p2 + rx2 * k0
    if k1 != 0.0:
        p0, p1, p2 = p0 + ry0 * k1, p1 + ry1 * k1, p2 + ry2 * k1
    if k2 != 0.0:
        p0, p1, p2 = p0 + rz0 * k2, p1 + rz1 * k2, p2 + rz2 * k2
    x0, x1, x2, z0, z1, z2 = nx0, nx1, nx2, nz0, nz1, nz2
    if ci[I_IDL] == 0:
        R = F_RL
        x0, x1, x2 = (cf[R] * nx0 + cf[R + 1] * nx1 + cf[R + 2] * nx2, cf[R + 3] * nx0 + cf[R + 4] * nx1 + cf[R + 5] * nx2,
                      cf[R + 6] * nx0 + cf[R + 7] * nx1 + cf[R + 8] * nx2)
        z0, z1, z2 = (cf[R] * nz0 + cf[R + 1] * nz1 + cf[R + 2] * nz2, cf[R + 3] * nz0 + cf[R + 4] * nz1 + cf[R + 5] * nz2,
                      cf[R + 6] * nz0 + cf[R + 7] * nz1 + cf[R + 8] * nz2)
        p0, p1, p2 = (cf[R] * p0 + cf[R + 1] * p1 + cf[R + 2] * p2, cf[R + 3] * p0 + cf[R + 4] * p1 + cf[R + 5] * p2,
                      cf[R + 6] * p0 + cf[R + 7] * p1 + cf[R + 8] * p2)
    if cf[F_PL] != 0.0:
        p0 = p0 + cf[F_PL]
    if cf[F_PL + 1] != 0.0:
        p1 = p1 + cf[F_PL + 1]
    if cf[F_PL + 2] != 0.0:
        p2 = p2 + cf[F_PL + 2]
    b6 = cf[F_B6]
    if b6 != 0.0:
        wx, wy, wz = p0 - b6 * z0, p1 - b6 * z1, p2 - b6 * z2
    else:
        wx, wy, wz = p0, p1, p2

    # --- step 2: theta1 per shoulder (left u >= 0, right u < 0)
    e = cf[F_E]
    rho2 = wx * wx + wy * wy
    u2 = rho2 - e * e
    has_shoulder = u2 >= cf[F_SHTOL]
    u_abs = math.sqrt(u2 if u2 > 0.0 else (0.0 if u2 <= 0.0 else u2))   # np.maximum(u2, 0.0): NaN stays
    ssing = rho2 < cf[F_SS2]
    inv_rho2 = 1.0 / rho2
    a1, a2, L, sa1, sa3, phi = cf[F_A1], cf[F_A2], cf[F_L], cf[F_SA1], cf[F_SA3], cf[F_PHI]
    cphi, sphi, s4, s5 = cf[F_CPHI], cf[F_SPHI], cf[F_S4], cf[F_S5]
    Y = (wz - cf[F_B1]) * sa1
    k3 = -sa3 * sa1
    c5_pos = (-s4 * s5) * -sa3 > 0
    n6_neg = s4 * s5 < 0
    c6_add = s4 * -sa3 > 0
    beyond0 = beyond1 = inside0 = inside1 = 0.0
    for si in range(2):
        u = u_abs if si == 0 else -u_abs
        num_c = u * wx
        num_s = u * wy
        if e != 0.0:
            num_c = num_c + e * wy
            num_s = num_s - e * wx
        if ssing:
            t1 = ref1 if si == 0 else ref1 + PI
            C1, S1 = math.cos(t1), math.sin(t1)
        else:
            t1 = math.atan2(num_s, num_c)
            C1, S1 = num_c * inv_rho2, num_s * inv_rho2
        # --- step 3
        X = u - a1 if a1 != 0.0 else u
        r2 = X * X + Y * Y
        cg = (r2 - cf[F_A2L2]) * cf[F_INV2A2L]
        r = math.sqrt(r2)
        beyond = r - cf[F_RMAX]
        inside = cf[F_RMIN] - r
        if si == 0:
            beyond0, inside0 = beyond, inside
        else:
            beyond1, inside1 = beyond, inside
        reach_ok = beyond <= cf[F_REACHTOL] and inside <= cf[F_REACHTOL] and has_shoulder
        if cg < -1.0:
            cg = -1.0
        elif cg > 1.0:
            cg = 1.0
        g_abs = math.acos(cg)
        sg2 = 1.0 - cg * cg
        if sg2 < 0.0:
            sg2 = 0.0
        sg_abs = math.sqrt(sg2)
        fo[52 + si] = sg_abs
        kc = cg * L + a2
        Xkc, Ykc = X * kc, kc * Y
        ks = sg_abs * L
        Xks, Yks = X * ks, ks * Y
        # Rz(theta1)^T, Rx(alpha1)^T of x' and z' (first_half)
        v1x_x = C1 * x0 + S1 * x1
        v1y_x = C1 * x1 - S1 * x0
        v2y_x = x2 if sa1 > 0 else -x2
        v1x_z = C1 * z0 + S1 * z1
        v1y_z = C1 * z1 - S1 * z0
        v2y_z = z2 if sa1 > 0 else -z2
        M21 = v1y_x if k3 > 0 else -v1y_x
        M23 = v1y_z if k3 > 0 else -v1y_z
        # the shoulder's controller joint (in1 of the arm's limits)
        d = t1 - cf[F_OFF]                # (J1 is never coupled: the solver couples J2/J3 only)
        if cf[F_SG] < 0:
            d = -d
        q1 = wrap(d, ci[I_MODE], ci[I_UP], ci[I_DOWN])
        q1, in1 = limit(q1, ci[I_KIND], cf[F_LO], cf[F_HI])
        for ei in range(2):
            row = 2 * ei + si
            plus = (row == 1 or row == 2) if sa1 > 0 else (row == 0 or row == 3)
            t3 = (g_abs - phi) if plus else (-g_abs - phi)
            # --- step 4
            if plus:
                nc2 = Xkc + Yks
                ns2 = Ykc - Xks
            else:
                nc2 = Xkc - Yks
                ns2 = Ykc + Xks
            t2 = math.atan2(ns2, nc2)
            a2r = a2 / r2
            dx = (X - a2r * nc2) * cf[F_INVL]
            dy = (Y - a2r * ns2) * cf[F_INVL]
            C23 = dx * cphi + dy * sphi
            S23 = dy * cphi - dx * sphi
            # --- step 5 (second_half)
            M11 = C23 * v1x_x + S23 * v2y_x
            v3y_x = C23 * v2y_x - S23 * v1x_x
            M13 = C23 * v1x_z + S23 * v2y_z
            v3y_z = C23 * v2y_z - S23 * v1x_z
            S5 = math.sqrt(M13 * M13 + M23 * M23)
            C5 = v3y_z if c5_pos else -v3y_z
            t5 = math.atan2(S5, C5)
            ws = S5 < cf[F_WS]
            if s5 > 0:
                t4 = math.atan2(M23, M13)
            else:
                t4 = math.atan2(-M23, -M13)
            k5 = s5 / S5
            C4 = M13 * k5
            S4 = M23 * k5
            S5w = S5
            if ws:
                t4 = ref4
                C4, S4 = math.cos(ref4), math.sin(ref4)
                C5 = -1.0 if C5 < 0.0 else 1.0
                t5 = PI if C5 < 0.0 else 0.0
                S5w = 0.0
            ns6 = S4 * M11 - C4 * M21
            if n6_neg:
                ns6 = -ns6
            nc6 = (C4 * M11 + S4 * M21) * C5
            term = S5w * v3y_x
            nc6 = nc6 + term if c6_add else nc6 - term
            t6 = math.atan2(ns6, nc6)
            # --- controller joints: J2, J3 (couplings), then the wrist a (noflip) and b (flip)
            q2 = q1
            q3 = q1
            arm_in = reach_ok and in1
            for j in (1, 2):
                d = (t2 if j == 1 else t3) - cf[F_OFF + j]
                for n in range(ci[I_NCOUPLE]):
                    if ci[I_CJ + n] == j:
                        qi = q1 if ci[I_CI + n] == 0 else q2
                        d = d - cf[F_CF + n] * qi
                if cf[F_SG + j] < 0:
                    d = -d
                qj = wrap(d, ci[I_MODE + j], ci[I_UP + j], ci[I_DOWN + j])
                qj, inj = limit(qj, ci[I_KIND + j], cf[F_LO + j], cf[F_HI + j])
                arm_in = arm_in and inj
                if j == 1:
                    q2 = qj
                else:
                    q3 = qj
            ina = True
            inb = True
            qa4 = qa5 = qa6 = qb4 = qb5 = qb6 = 0.0
            for j in (3, 4, 5):
                d = (t4 if j == 3 else (t5 if j == 4 else t6)) - cf[F_OFF + j]
                if cf[F_SG + j] < 0:
                    d = -d
                qa = wrap(d, ci[I_MODE + j], ci[I_UP + j], ci[I_DOWN + j])
                qa, oka = limit(qa, ci[I_KIND + j], cf[F_LO + j], cf[F_HI + j])
                if j == 4:
                    d = -d
                    if cf[F_OFF + 4] != 0.0:
                        d = d - cf[F_2SOFF4]
                    qb = wrap(d, ci[I_B5MODE], ci[I_B5UP], ci[I_B5DOWN])
                elif ci[I_KIND + j] <= 1:
                    w = TWO_PI if qa <= 0.0 else 0.0
                    w = PI - w
                    qb = qa - w
                else:
                    w = qa + PI
                    qb = w - TWO_PI * math.ceil((w - PI) * INV_TWO_PI)
                qb, okb = limit(qb, ci[I_KIND + j], cf[F_LO + j], cf[F_HI + j])
                ina = ina and oka
                inb = inb and okb
                if j == 3:
                    qa4, qb4 = qa, qb
                elif j == 4:
                    qa5, qb5 = qa, qb
                else:
                    qa6, qb6 = qa, qb
            k = 4 * ei + 2 * si
            if reach_ok:
                base = 6 * k
                fo[base], fo[base + 1], fo[base + 2] = q1, q2, q3
                fo[base + 3], fo[base + 4], fo[base + 5] = qa4, qa5, qa6
                fo[base + 6], fo[base + 7], fo[base + 8] = q1, q2, q3
                fo[base + 9], fo[base + 10], fo[base + 11] = qb4, qb5, qb6
                fo[48 + row] = S5
            else:
                for c in range(12):
                    fo[6 * k + c] = np.nan
                fo[48 + row] = np.nan
            bo[k] = reach_ok
            bo[k + 1] = reach_ok
            bo[8 + k] = arm_in and ina
            bo[8 + k + 1] = arm_in and inb
            bo[16 + row] = ws
    fo[54] = u_abs
    fo[55] = nanmin2(beyond0, beyond1)
    deficit = nanmax2(inside0, inside1) if has_shoulder else cf[F_ABSE] - math.sqrt(rho2)
    fo[56] = deficit
    bo[20] = ssing
    # the pose's status (solution.pose_status_single)
    any_valid = False
    for k in range(8):
        if bo[8 + k]:
            return ST_OK
        any_valid = any_valid or bo[k]
    if any_valid:
        return ST_OUTSIDE
    return ST_INSIDE if deficit > cf[F_REACHTOL] else ST_BEYOND


@njit
def rigid(T, tol):   # pragma: no cover - runs compiled
    """Whether ``T`` passes :func:`kinematics.transforms.check_rotations` (and is finite): its
    deviations, float for float (column dot products minus 1, their cross products, the
    determinant minus 1, as :func:`kinematics.solvers._chunks.rotations_ok`), within ``tol``,
    and the last row exactly [0, 0, 0, 1]. A pose it refuses goes to the numpy check, which
    names the defect (so its only job is to accept exactly what that check accepts)."""
    if T[3, 0] != 0.0 or T[3, 1] != 0.0 or T[3, 2] != 0.0 or T[3, 3] != 1.0:
        return False
    for i in range(3):
        for j in range(4):
            if not math.isfinite(T[i, j]):
                return False
    a0, a1, a2 = T[0, 0], T[1, 0], T[2, 0]
    b0, b1, b2 = T[0, 1], T[1, 1], T[2, 1]
    c0, c1, c2 = T[0, 2], T[1, 2], T[2, 2]
    det = ((a1 * b2 - a2 * b1) * c0 + (a2 * b0 - a0 * b2) * c1) + (a0 * b1 - a1 * b0) * c2
    devs = (a0 * a0 + a1 * a1 + a2 * a2 - 1.0, b0 * b0 + b1 * b1 + b2 * b2 - 1.0, c0 * c0 + c1 * c1 + c2 * c2 - 1.0,
            a0 * b0 + a1 * b1 + a2 * b2, a0 * c0 + a1 * c1 + a2 * c2, b0 * c0 + b1 * c1 + b2 * c2, det - 1.0)
    for d in devs:
        if not abs(d) <= tol:
            return False
    return True


@njit
def solve_rows(cf, ci, T, ref, tol, fo, bo, st):   # pragma: no cover - runs compiled
    """Every pose of ``T`` into its rows of ``fo``, ``bo`` and its status into ``st``; returns
    how many poses :func:`rigid` refuses (then the caller's numpy check raises)."""
    one = ref.shape[1] == 1
    bad = 0
    for p in range(T.shape[0]):
        if not rigid(T[p], tol):
            bad += 1
        c = 0 if one else p
        st[p] = pose(cf, ci, T[p], ref[0, c], ref[3, c], fo[p], bo[p])
    return bad


@njit
def solve_one(cf, ci, T, ref1, ref4, tol, fo, bo):   # pragma: no cover - runs compiled
    """One pose into ``fo`` (14, 6) and ``bo`` (3, 8), a row's values in order (2-D, so that the
    caller's views of them are plain rows: the joints ``fo[:8]``, valid ``bo[0]``, within
    ``bo[1]``), then each branch's three measures in ``fo[10:14]`` ((8, 3) as a view): its
    status, or -1 when :func:`rigid` refuses it (nothing is written then)."""
    if not rigid(T, tol):
        return -1
    f = fo.reshape(fo.size)
    st = pose(cf, ci, T, ref1, ref4, f, bo.reshape(24))
    for k in range(8):      # each branch's measures (sin theta5, shoulder, elbow) from f[60:84], for variants
        f[60 + 3 * k] = f[48 + (k >> 1)]
        f[61 + 3 * k] = f[54]
        f[62 + 3 * k] = f[52 + ((k >> 1) & 1)]
    return st


@njit
def fk_guard(gc, q, valid, T, ok):   # pragma: no cover - runs compiled
    """The FK guard of one pose's 8 branches (:func:`kinematics.fk.fk_check_single`): ``ok[k]``
    True where branch ``k`` is not valid or its joints ``q[k]`` reach ``T`` within the check's
    tolerances. The recursion of the loop that function's generated code was derived from
    (``tests/kinematics/_single_reference.py``), the same operations in the same order (the
    generated code drops terms that are exactly zero, which changes at most the sign of a zero,
    never a flag). ``gc``: :func:`.spherical_kernel.guard_params`."""
    rot_tol, pos_tol2 = gc[G_ROT], gc[G_POS2]
    for k in range(8):
        if not valid[k]:
            ok[k] = True
            continue
        th = np.empty(6)
        for j in range(6):
            th[j] = gc[G_OFF + j] + gc[G_SG + j] * q[k, j]
        for n in range(int(gc[G_NC])):
            j, i, f = int(gc[G_C + 3 * n]), int(gc[G_C + 3 * n + 1]), gc[G_C + 3 * n + 2]
            th[j] = th[j] + f * q[k, i]
        th0 = th[0]
        x0, y0, z0, p0 = gc[G_T0], gc[G_T0 + 1], gc[G_T0 + 2], gc[G_T0 + 3]
        x1, y1, z1, p1 = gc[G_T0 + 4], gc[G_T0 + 5], gc[G_T0 + 6], gc[G_T0 + 7]
        x2, y2, z2, p2 = gc[G_T0 + 8], gc[G_T0 + 9], gc[G_T0 + 10], gc[G_T0 + 11]
        for i in range(6):
            t = th0 if i == 0 else th[i]
            c, s = math.cos(t), math.sin(t)
            ca, sa, bi, ai = gc[G_CA + i], gc[G_SA + i], gc[G_B + i], gc[G_A + i]
            if bi != 0.0:
                p0, p1, p2 = p0 + bi * z0, p1 + bi * z1, p2 + bi * z2
            xn0, xn1, xn2 = c * x0 + s * y0, c * x1 + s * y1, c * x2 + s * y2
            r0, r1, r2 = c * y0 - s * x0, c * y1 - s * x1, c * y2 - s * x2
            if ca == 0.0:
                y0, y1, y2, z0, z1, z2 = sa * z0, sa * z1, sa * z2, -sa * r0, -sa * r1, -sa * r2
            elif sa == 0.0:
                y0, y1, y2, z0, z1, z2 = ca * r0, ca * r1, ca * r2, ca * z0, ca * z1, ca * z2
            else:
                y0, y1, y2 = ca * r0 + sa * z0, ca * r1 + sa * z1, ca * r2 + sa * z2
                z0, z1, z2 = ca * z0 - sa * r0, ca * z1 - sa * r1, ca * z2 - sa * r2
            x0, x1, x2 = xn0, xn1, xn2
            if ai != 0.0:
                p0, p1, p2 = p0 + ai * x0, p1 + ai * x1, p2 + ai * x2
        t00, t01, t02, t03 = gc[G_TT], gc[G_TT + 1], gc[G_TT + 2], gc[G_TT + 3]
        t10, t11, t12, t13 = gc[G_TT + 4], gc[G_TT + 5], gc[G_TT + 6], gc[G_TT + 7]
        t20, t21, t22, t23 = gc[G_TT + 8], gc[G_TT + 9], gc[G_TT + 10], gc[G_TT + 11]
        bad = False
        for d in (x0 * t00 + y0 * t10 + z0 * t20 - T[0, 0], x1 * t00 + y1 * t10 + z1 * t20 - T[1, 0],
                  x2 * t00 + y2 * t10 + z2 * t20 - T[2, 0], x0 * t01 + y0 * t11 + z0 * t21 - T[0, 1],
                  x1 * t01 + y1 * t11 + z1 * t21 - T[1, 1], x2 * t01 + y2 * t11 + z2 * t21 - T[2, 1],
                  x0 * t02 + y0 * t12 + z0 * t22 - T[0, 2], x1 * t02 + y1 * t12 + z1 * t22 - T[1, 2],
                  x2 * t02 + y2 * t12 + z2 * t22 - T[2, 2]):
            if abs(d) > rot_tol:
                bad = True
        e0 = x0 * t03 + y0 * t13 + z0 * t23 + p0 - T[0, 3]
        e1 = x1 * t03 + y1 * t13 + z1 * t23 + p1 - T[1, 3]
        e2 = x2 * t03 + y2 * t13 + z2 * t23 + p2 - T[2, 3]
        if e0 * e0 + e1 * e1 + e2 * e2 > pos_tol2:
            bad = True
        ok[k] = not bad
    return 0


@njit
def solve_one_checked(cf, ci, gc, T, ref1, ref4, tol, fo, bo):   # pragma: no cover - runs compiled
    """:func:`solve_one` and the FK guard of its branches into ``bo[3]`` (``bo`` (4, 8))."""
    st = solve_one(cf, ci, T, ref1, ref4, tol, fo, bo[:3])
    if st >= 0:
        fk_guard(gc, fo[:8], bo[0], T, bo[3])
    return st
