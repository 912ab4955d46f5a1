"""The single-pose twin of the spherical-wrist solver, in plain Python floats.

numpy costs ~0.5-1 us per call on small arrays, and the batched solver makes ~150 of them:
a single pose through it takes ~300 us. :func:`ik_single` follows the batched code in
:mod:`kinematics.solvers.spherical` step by step (same equations, same names, same branch
order, same singularity policy) with ``math`` instead of numpy, for ~10 us.
``tests/kinematics/test_ik_solvers.py`` checks the two paths against each other on random and singular
poses.

The controller joints of each arm branch (wrap, shift into the limits, the flipped wrist) are
the chain's own straight-line code, written out once per joint map (:func:`_fast_branch_code`
for :func:`ik_single`, :func:`_branch_code` for :func:`ik_single_batched`, compiled by
:func:`kinematics.codegen.compiled`): each kernel's own per-joint operations with the choices
that depend only on constants made once, one call per branch instead of one or three per
joint. ``tests/kinematics/test_single_reference.py`` holds both kernels to the code they
replaced, bit for bit.
"""

from __future__ import annotations

import math
from functools import lru_cache

from ..codegen import compiled, lit
from ..joint_map import wrap_and_limit
from ..tolerances import REACH_TOL_M, SHOULDER_SINGULAR_M, WRIST_SINGULAR_SIN

PI = math.pi
TWO_PI = 2.0 * math.pi
_atan2, _sqrt, _acos = math.atan2, math.sqrt, math.acos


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
    reach_max, reach_min = C.reach_max, C.reach_min
    atan2, sqrt = _atan2, _sqrt
    joint1, branch = _fast_branch_fns(JM)   # the controller joints, this chain's code (_fast_branch_code)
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
        qa1, in1 = joint1(t1)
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
            qa2, qa3, in23, qa4, qa5, qa6, in_a, qb4, qb5, qb6, in_b = branch(qa1, t2, t3, t4, t5, t6)
            arm_in = in1 and in23
            k = 4 * ei + 2 * si
            q_out[6 * k:6 * k + 12] = (qa1, qa2, qa3, qa4, qa5, qa6, qa1, qa2, qa3, qb4, qb5, qb6)
            valid[k] = valid[k + 1] = True
            within[k] = arm_in and in_a
            within[k + 1] = arm_in and in_b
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


def _map_lines(JM, j: int, src: str, q: str, ok: str, bnd, pre: list[str] | None = None) -> list[str]:
    """Source lines that map the D-H angle ``src`` of joint ``j`` to the controller joint ``q``
    and its in-limits flag ``ok`` as the batched solver maps it (the per-joint code that
    :func:`ik_single_batched` ran before, kept in ``tests/kinematics/_single_reference.py``),
    written out for one joint: its offset, coupling terms ``pre``, sign, ``map_joint``'s wrap on
    the range ``bnd`` (None: the general formula) and :func:`_limit` of its kind, the same
    operations in the same order."""
    off, sg, kind = JM.offset_list[j], JM.sign_list[j], JM.kind[j]
    lo, hi = lit(JM.lo_list[j]), lit(JM.hi_list[j])
    out = [f"d = {src} - {lit(off)}" if off else f"d = {src}"]
    out += pre or []
    if sg < 0:
        out.append("d = -d")
    if bnd is not None and -3.0 * PI < bnd[0] and bnd[1] <= 3.0 * PI:
        if bnd[1] > PI:
            out.append("if d > PI: d = d - TWO_PI")
        if bnd[0] <= -PI:
            out.append("if d <= -PI: d = d + TWO_PI")
        out.append(f"{q} = d")
    else:
        out.append(f"{q} = d - TWO_PI * ceil((d - PI) * {lit(1.0 / TWO_PI)})")
    out += _limit_lines(kind, q, ok, lo, hi)
    return out


def _limit_lines(kind: int, q: str, ok: str, lo: str, hi: str) -> list[str]:
    """:func:`_limit` of ``q`` in place, its flag into ``ok``, as source lines."""
    if kind == 0:
        return [f"{ok} = True"]
    if kind == 1:
        return [f"{ok} = {lo} <= {q} <= {hi}"]
    if kind == 2:
        return [f"if {q} > {hi}: {q} = {q} - TWO_PI",
                f"elif {q} < {lo}: {q} = {q} + TWO_PI",
                f"{ok} = {lo} <= {q} <= {hi}"]
    return [f"{q}, {ok} = _limit({q}, 3, {lo}, {hi})"]


def _branch_code(JM, phi: float) -> str:
    """The source of ``joint1(t1) -> (q1, in1)`` and ``branch(q1, t2, t3, t4, t5, t6) -> (q2,
    q3, in23, qa4, qa5, qa6, in_a, qb4, qb5, qb6, in_b)``: the controller joints of one arm
    branch and its two wrists (noflip a, flip b) as :func:`ik_single_batched` maps them, for
    the joint map ``JM``, with each joint's constants as literals and its branches chosen."""
    arm_b, wr_b, b5 = _bounds(JM, phi)
    ind = "    "
    src = ["def joint1(t1):"]
    src += [ind + ln for ln in _map_lines(JM, 0, "t1", "q1", "in1", arm_b[0])]
    src += [ind + "return q1, in1", "", "", "def branch(q1, t2, t3, t4, t5, t6):"]
    for j, t in ((1, "t2"), (2, "t3")):
        pre = [f"d = d - {lit(f)} * q{i + 1}" for (jj, i, f) in JM.couple if jj == j]
        src += [ind + ln for ln in _map_lines(JM, j, t, f"q{j + 1}", f"in{j + 1}", arm_b[j], pre)]
    for jw, t in ((3, "t4"), (4, "t5"), (5, "t6")):
        n = jw + 1
        kind = JM.kind[jw]
        lo, hi = lit(JM.lo_list[jw]), lit(JM.hi_list[jw])
        src += [ind + ln for ln in _map_lines(JM, jw, t, f"qa{n}", f"ina{n}", wr_b[jw - 3])]
        if jw == 4:   # the flipped theta5 from the noflip one's d, as the loop
            off, sgn = JM.offset_list[jw], JM.sign_list[jw]
            src.append(ind + (f"d = -d - {lit(2.0 * sgn * off)}" if off else "d = -d"))
            if -3.0 * PI < b5[0] and b5[1] <= 3.0 * PI:
                if b5[1] > PI:
                    src.append(ind + "if d > PI: d = d - TWO_PI")
                if b5[0] <= -PI:
                    src.append(ind + "if d <= -PI: d = d + TWO_PI")
                src.append(ind + f"qb{n} = d")
            else:
                src.append(ind + f"qb{n} = d - TWO_PI * ceil((d - PI) * {lit(1.0 / TWO_PI)})")
        elif kind <= 1:
            src.append(ind + f"qb{n} = qa{n} - PI if qa{n} > 0.0 else qa{n} + PI")
        else:
            src.append(ind + f"w = qa{n} + PI")
            src.append(ind + f"qb{n} = w - TWO_PI * ceil((w - PI) * {lit(1.0 / TWO_PI)})")
        src += [ind + ln for ln in _limit_lines(kind, f"qb{n}", f"inb{n}", lo, hi)]
    src.append(ind + "return (q2, q3, in2 and in3, qa4, qa5, qa6, ina4 and ina5 and ina6, qb4, qb5, qb6, "
               "inb4 and inb5 and inb6)")
    return "\n".join(src) + "\n"


def _jm_key(JM) -> tuple:
    """What the generated joint-map code of ``JM`` depends on, as a hashable value."""
    return (tuple(JM.offset_list), tuple(JM.sign_list), JM.kind, tuple(JM.lo_list), tuple(JM.hi_list), JM.couple)


@lru_cache(maxsize=128)
def _branch_fns(JM, phi: float):
    """``(joint1, branch)`` of :func:`_branch_code` for ``JM`` (compiled once per set of
    constants, :func:`kinematics.codegen.compiled`)."""
    env = {"PI": PI, "TWO_PI": TWO_PI, "ceil": math.ceil, "_limit": _limit}
    return compiled(("spherical batched map", _jm_key(JM), phi), lambda: _branch_code(JM, phi), ("joint1", "branch"),
                    env, "spherical joint map")


def _mapper_lines(JM, j: int, src: str, q: str, ok: str) -> list[str]:
    """``JM.mappers[j]`` (:func:`kinematics.joint_map.make_mapper`) of the value ``src`` into
    ``q`` and ``ok``, written out: ``(d - off) * sg``, the wrapping loops, the limit of its kind."""
    off, sg, kind = JM.offset_list[j], JM.sign_list[j], JM.kind[j]
    lo, hi = lit(JM.lo_list[j]), lit(JM.hi_list[j])
    out = [f"d = ({src} - {lit(off)}) * {lit(sg)}",
           "while d > PI: d -= TWO_PI",
           "while d <= -PI: d += TWO_PI"]
    if kind == 0:
        out.append(f"{ok} = True")
    elif kind == 1:
        out.append(f"{ok} = {lo} <= d <= {hi}")
    elif kind == 2:
        out += [f"if d > {hi}: d -= TWO_PI", f"elif d < {lo}: d += TWO_PI", f"{ok} = {lo} <= d <= {hi}"]
    else:
        out.append(f"d, {ok} = wrap_and_limit(d, 3, {lo}, {hi})")
    out.append(f"{q} = d")
    return out


def _fast_branch_code(JM) -> str:
    """The source of ``joint1(t1) -> (q1, in1)`` and ``branch(q1, t2, t3, t4, t5, t6) -> (q2,
    q3, in23, qa4, qa5, qa6, in_a, qb4, qb5, qb6, in_b)`` for :func:`ik_single`: its controller
    joints of one arm branch and both wrists, its choices per joint (the inline "simple" map,
    the mapper, :func:`_coupled_arm`, the flipped wrist derived from the noflip values) made
    once for ``JM`` and written out, the same operations."""
    ind = "    "
    kind, offs, signs, lo_l, hi_l = JM.kind, JM.offset_list, JM.sign_list, JM.lo_list, JM.hi_list
    coupled = bool(JM.couple)

    def simple(j):
        return offs[j] == 0.0 and kind[j] <= 1 and not (coupled and j == 1)

    def inline(j, src, q, ok):   # q = sign * t with -pi -> +pi, the limit check of kind 0/1
        test = "True" if kind[j] == 0 else f"{lit(lo_l[j])} <= {q} <= {lit(hi_l[j])}"
        return [f"{q} = {lit(signs[j])} * {src}", f"if {q} <= -PI: {q} += TWO_PI", f"{ok} = {test}"]

    src = ["def joint1(t1):"] + [ind + ln for ln in _mapper_lines(JM, 0, "t1", "q1", "in1")]
    src += [ind + "return q1, in1", "", "", "def branch(q1, t2, t3, t4, t5, t6):"]
    if coupled:
        src.append(ind + "q2, in2, q3, in3 = _coupled_arm(JM, q1, t2, t3)")
    else:
        src += [ind + ln for ln in (inline(1, "t2", "q2", "in2") if simple(1) else _mapper_lines(JM, 1, "t2", "q2", "in2"))]
        src += [ind + ln for ln in _mapper_lines(JM, 2, "t3", "q3", "in3")]
    for j, t in ((3, "t4"), (4, "t5"), (5, "t6")):
        n = j + 1
        src += [ind + ln for ln in (inline(j, t, f"qa{n}", f"ina{n}") if simple(j)
                                    else _mapper_lines(JM, j, t, f"qa{n}", f"ina{n}"))]
    test = {j: ("True" if kind[j] == 0 else f"{lit(lo_l[j])} <= qb{j + 1} <= {lit(hi_l[j])}") for j in (3, 4, 5)}
    for j, t in ((3, "t4"), (5, "t6")):   # theta4/6 + pi -> q -+ pi when not shifted by 2 pi (kinds 0/1)
        n = j + 1
        if kind[j] <= 1:
            src += [ind + f"qb{n} = qa{n} - PI if qa{n} > 0.0 else qa{n} + PI", ind + f"inb{n} = {test[j]}"]
        else:
            src += [ind + ln for ln in _mapper_lines(JM, j, f"({t} + PI)", f"qb{n}", f"inb{n}")]
        if j == 3:   # theta5 -> -q when its offset is 0
            if kind[4] <= 1 and offs[4] == 0.0:
                src += [ind + "qb5 = -qa5 if qa5 != PI else PI", ind + f"inb5 = {test[4]}"]
            else:
                src += [ind + ln for ln in _mapper_lines(JM, 4, "(-t5)", "qb5", "inb5")]
    src.append(ind + "return (q2, q3, in2 and in3, qa4, qa5, qa6, ina4 and ina5 and ina6, qb4, qb5, qb6, "
               "inb4 and inb5 and inb6)")
    return "\n".join(src) + "\n"


@lru_cache(maxsize=128)
def _fast_branch_fns(JM):
    """``(joint1, branch)`` of :func:`_fast_branch_code` for ``JM`` (compiled once per set of
    constants, :func:`kinematics.codegen.compiled`; ``_coupled_arm`` reads only JM's constants)."""
    env = {"PI": PI, "TWO_PI": TWO_PI, "JM": JM, "_coupled_arm": _coupled_arm, "wrap_and_limit": wrap_and_limit}
    return compiled(("spherical single map", _jm_key(JM)), lambda: _fast_branch_code(JM), ("joint1", "branch"),
                    env, "spherical joint map, ik_single")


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
    if C.identity_left and C.identity_right_rot:
        # frame_prime's operations on floats when L and K do not turn (every library robot with
        # a straight tool), inline: p' = p + (x k0 + y k1 + z k2) term by term, + pL, w = p' - b6 z
        x0, x1, x2, z0, z1, z2 = r00, r10, r20, r02, r12, r22
        k0, k1, k2 = C.pK_list
        if k0:
            p0, p1, p2 = p0 + r00 * k0, p1 + r10 * k0, p2 + r20 * k0
        if k1:
            p0, p1, p2 = p0 + r01 * k1, p1 + r11 * k1, p2 + r21 * k1
        if k2:
            p0, p1, p2 = p0 + r02 * k2, p1 + r12 * k2, p2 + r22 * k2
        l0, l1, l2 = C.pL_list
        if l0:
            p0 = p0 + l0
        if l1:
            p1 = p1 + l1
        if l2:
            p2 = p2 + l2
        b6 = C.b6
        wx, wy, wz = (p0 - b6 * z0, p1 - b6 * z1, p2 - b6 * z2) if b6 else (p0, p1, p2)
    else:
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
    joint1, branch = _branch_fns(JM, phi)   # the controller joints, this chain's code (_branch_code)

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
        q1, in1 = joint1(t1)
        arm1 = ok and in1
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
            q2, q3, in23, qa4, qa5, qa6, in_a, qb4, qb5, qb6, in_b = branch(q1, t2, t3, t4, t5, t6)
            k = 4 * ei + 2 * si
            arm_in = arm1 and in23
            within[k] = arm_in and in_a
            within[k + 1] = arm_in and in_b
            if ok:
                q_out[6 * k:6 * k + 12] = (q1, q2, q3, qa4, qa5, qa6, q1, q2, q3, qb4, qb5, qb6)
                valid[k] = valid[k + 1] = True
    excess = min(beyond_l)
    deficit = max(inside_l) if has_shoulder else abs(e) - _sqrt(rho2)
    return q_out, valid, within, sin5, elbow, u_abs, wsing, ssing, excess, deficit


__all__ = ["ik_single", "ik_single_batched"]
