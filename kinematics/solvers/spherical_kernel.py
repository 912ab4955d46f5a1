"""The compiled spherical-wrist solver's constants and data layout: its kernels
(:mod:`._spherical_jit`, numba, on with :mod:`kinematics.accel`) run the arithmetic of
:func:`kinematics.solvers.spherical._solve_chunk`, one pose at a time, operation for operation.
This module imports no numba, so the solver can read the layout without loading it.

The numpy solver evaluates each expression over whole rows; here each pose runs the same
expressions on floats in the same order, with the same terms left out where a constant is zero
(``x + 0.0`` would turn -0.0 into +0.0), the same folded signs (``x + (-y)`` is ``x - y``, a
product with a negated factor the negated product, exactly) and the same conditional shifts
(``q - w`` with ``w = +0.0`` where a shift does not apply is ``q``, signed zeros included). So
every output is the numpy solver's float, bit for bit (tested on random, singular and
out-of-reach poses of every spherical library robot, with tools, references and joint limits:
``tests/kinematics/test_spherical_kernel.py``). The trigonometric functions are the C
library's (numba calls them as Python's ``math`` does; numpy's float64 ``arctan2``, ``arccos``,
``cos`` and ``sin`` give the same floats here, which ``tests/kinematics/test_single_paths.py``
checks, and the kernel's tests check again through the whole solver).

Layout: the constants of a chain are two flat arrays (:func:`params`, cached on the chain):
floats ``cf`` (indices ``F_*``) and integers ``ci`` (``I_*``). A pose's results go into one row
of a float array (48 joints, branch-major as ``IKSolution.q``, then sin theta5 (2 elbow x 2
shoulder), the elbow's |sin gamma| per shoulder, the shoulder offset, the reach excess and
deficit: :data:`NF` values) and one row of a bool array (valid 8, within 8, the wrist
singularity per arm branch 4, the shoulder's 1: :data:`NB`).
"""

from __future__ import annotations

import math

import numpy as np

from ..tolerances import REACH_TOL_M, SHOULDER_SINGULAR_M, WRIST_SINGULAR_SIN

PI = math.pi
TWO_PI = 2.0 * math.pi
INV_TWO_PI = 1.0 / TWO_PI

# float constants
(F_A1, F_A2, F_L, F_SA1, F_SA3, F_PHI, F_CPHI, F_SPHI, F_S4, F_S5, F_E, F_B1, F_B6, F_RMAX, F_RMIN, F_SHTOL,
 F_A2L2, F_INV2A2L, F_INVL, F_REACHTOL, F_SS2, F_WS, F_ABSE) = range(23)
F_RK, F_PK, F_RL, F_PL = 24, 33, 36, 45                   # 9, 3, 9, 3 values
F_OFF, F_SG, F_LO, F_HI, F_BLO, F_BHI = 48, 54, 60, 66, 72, 78   # 6 each: offset, sign, limits, wrap bounds (for reading: the kernel uses I_MODE/UP/DOWN)
F_B5LO, F_B5HI, F_2SOFF4, F_CF = 84, 85, 86, 87           # flipped theta5's bounds, 2 sign5 offset5, coupling factors (4)
NCF = 91
# int constants
I_IDL, I_IDR, I_KIND, I_MODE, I_UP, I_DOWN = 0, 1, 2, 8, 14, 20   # kind/mode/up/down: 6 each
I_B5MODE, I_B5UP, I_B5DOWN, I_NCOUPLE, I_CJ, I_CI = 26, 27, 28, 29, 30, 34   # couplings: up to 4 (joint, earlier joint)
NCI = 38

NF = 48 + 4 + 2 + 1 + 2      # joints, sin5 (e, s), elbow (s), shoulder, excess, deficit
NB = 8 + 8 + 4 + 1           # valid, within, wsing (e, s), ssing
MAX_COUPLINGS = 4


def _wrap_mode(bounds) -> tuple[int, int, int]:
    """How ``_wrap_into`` wraps into ``bounds`` (None: the general formula): (conditional?,
    shift down above pi?, shift up at or below -pi?)."""
    if bounds is not None and -3 * math.pi < bounds[0] and bounds[1] <= 3 * math.pi:
        return 1, int(bounds[1] > math.pi), int(bounds[0] <= -math.pi)
    return 0, 0, 0


def params(C, JM) -> tuple[np.ndarray, np.ndarray] | None:
    """``(cf, ci)`` of the chain's solver constants ``C`` and joint map ``JM``, or None when the
    kernel does not cover the chain (more than :data:`MAX_COUPLINGS` couplings)."""
    if len(JM.couple) > MAX_COUPLINGS:
        return None
    cf = np.zeros(NCF)
    ci = np.zeros(NCI, dtype=np.int64)
    vals = [C.a1, C.a2, C.L, C.sa1, C.sa3, C.phi, C.cphi, C.sphi, C.s4, C.s5, C.e, C.b1, C.b6, C.reach_max,
            C.reach_min, -2.0 * REACH_TOL_M * max(abs(C.e), 1.0), C.a2 * C.a2 + C.L * C.L, 1.0 / (2.0 * C.a2 * C.L),
            1.0 / C.L, REACH_TOL_M, SHOULDER_SINGULAR_M ** 2, WRIST_SINGULAR_SIN, abs(C.e)]
    cf[:len(vals)] = vals
    cf[F_RK:F_RK + 9] = np.asarray(C.RK_list, dtype=float).reshape(9)
    cf[F_PK:F_PK + 3] = C.pK_list
    cf[F_RL:F_RL + 9] = np.asarray(C.RL_list, dtype=float).reshape(9)
    cf[F_PL:F_PL + 3] = C.pL_list
    ci[I_IDL], ci[I_IDR] = int(C.identity_left), int(C.identity_right_rot)
    raw = [(-math.pi, math.pi), (-math.pi, math.pi), (-math.pi - C.phi, math.pi - C.phi)]
    for j in range(6):
        off, sg = float(JM.offset[j]), float(JM.sign[j])
        cf[F_OFF + j], cf[F_SG + j] = off, sg
        cf[F_LO + j], cf[F_HI + j] = float(JM.lo[j]), float(JM.hi[j])
        ci[I_KIND + j] = JM.kind[j]
        bounds: list[float] | None
        if j < 3:
            bounds = sorted((sg * (raw[j][0] - off), sg * (raw[j][1] - off)))
            if any(jj == j for (jj, _, _) in JM.couple):
                bounds = None
        else:
            bounds = sorted((sg * (-math.pi - off), sg * (math.pi - off)))
        if bounds is not None:
            cf[F_BLO + j], cf[F_BHI + j] = bounds
        ci[I_MODE + j], ci[I_UP + j], ci[I_DOWN + j] = _wrap_mode(bounds)
        if j == 4 and bounds is not None:       # (the wrist's bounds are never None)
            lo_b, hi_b = bounds
            b5 = (-hi_b - 2.0 * sg * off, -lo_b - 2.0 * sg * off)
            cf[F_B5LO], cf[F_B5HI], cf[F_2SOFF4] = b5[0], b5[1], 2.0 * sg * off
            ci[I_B5MODE], ci[I_B5UP], ci[I_B5DOWN] = _wrap_mode(b5)
    ci[I_NCOUPLE] = len(JM.couple)
    for n, (jj, i, f) in enumerate(JM.couple):
        ci[I_CJ + n], ci[I_CI + n], cf[F_CF + n] = jj, i, float(f)
    return cf, ci


# the FK guard's constants (guard_params): the chain's base transform and tool (3 x 4 each,
# row-major), its D-H rows, the joint map's offsets and signs, the couplings (joint, earlier
# joint, factor; up to 3) and the check's two tolerances
G_T0, G_TT, G_B, G_OFF, G_A, G_CA, G_SA, G_SG, G_NC, G_C, G_ROT, G_POS2 = 0, 12, 24, 30, 36, 42, 48, 54, 60, 61, 70, 71
NGC = 72


def guard_params(chain) -> np.ndarray | None:
    """The FK guard's constants of ``chain`` (:func:`kinematics.fk.scalar_constants`, the values
    :func:`kinematics.fk.fk_check_single` computes with) as one float array, or None with more
    than 3 couplings."""
    from ..fk import scalar_constants
    from ..tolerances import CHECK_POS_TOL_M, CHECK_ROT_TOL_RAD
    T0, b, off, a, ca, sa, sign, couple, Tt = scalar_constants(chain)
    if len(couple) > 3:
        return None
    gc = np.zeros(NGC)
    gc[G_T0:G_T0 + 12] = np.asarray(T0, dtype=float)[:3].reshape(12)
    gc[G_TT:G_TT + 12] = np.asarray(Tt, dtype=float)[:3].reshape(12)
    for base, vals in ((G_B, b), (G_OFF, off), (G_A, a), (G_CA, ca), (G_SA, sa), (G_SG, sign)):
        gc[base:base + 6] = vals
    gc[G_NC] = len(couple)
    for n, (j, i, f) in enumerate(couple):
        gc[G_C + 3 * n:G_C + 3 * n + 3] = (j, i, f)
    gc[G_ROT], gc[G_POS2] = CHECK_ROT_TOL_RAD, CHECK_POS_TOL_M * CHECK_POS_TOL_M
    return gc


__all__ = ["params", "guard_params", "NF", "NB"]
