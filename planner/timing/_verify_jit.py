"""The compiled twins of the verifier's batched joint checks (numba):
:func:`planner.timing.verify._check_moves_batched`'s sample checks and the constant-jerk
segments' analytic extremes (:func:`planner.timing.trajectory.phase_extrema`, compared with the
limits). Imported only by :mod:`kinematics.accel` when the compiled kernels are on (it imports
numba).

They decide as the numpy code does (:func:`planner.timing.verify._samples_pass`,
:func:`~planner.timing.verify._extrema_pass`), operation for operation: the same comparisons of
the same numbers (``|x| <= L (1 + tol) + 1e-12``, written so that a NaN fails; the extremes'
arithmetic in the numpy expressions' order, no fast-math), the same treatment of NaN (a NaN
sample, ratio, phase position or extreme fails),
and the same margins (the largest ``|x| / L``: a maximum, whatever the order). Tested against
the numpy code in ``tests/timing/test_verify_kernel.py``.

Explicit signatures with arrays of any layout (``float64[:, :]``): the segments' stacks are
strided views of a batch (a ptp plan) or contiguous copies (the others), one compiled version
for both.
"""

from __future__ import annotations

import math

import numba

_A1 = "float64[:]"
_A2 = "float64[:, :]"
_A3 = "float64[:, :, :]"
_I1 = "intp[:]"


def njit(signature: str):
    return numba.njit(signature, cache=True, nogil=True, error_model="numpy")


@njit(f"int64({_A2}, {_A2}, {_A2}, {_A2}, {_A1}, {_I1}, {_I1}, {_A1}, {_A2}, {_A2}, {_A2}, boolean, {_A1}, {_A1}, "
      f"float64, {_A1})")
def sample_checks(qd, qdd, jk, q, t, m_lo, m_hi, starts, Lv, La, Lj, has_jerk, lo, hi, slack, used):   # pragma: no cover - compiled
    """The samples ``m_lo[i]:m_hi[i]`` of every move i against its limits ``Lv[i], La[i],
    Lj[i]`` (x ``slack`` = 1 + LIMIT_REL_TOL, + 1e-12), the jerk inside the move only, and the
    positions against ``lo``, ``hi``. Returns 1 at the first failure, else 0 with
    ``used`` (3,) raised to the largest ``|x| / L`` of velocity, acceleration, jerk."""
    uv, ua, uj = used[0], used[1], used[2]
    n = q.shape[1]
    for i in range(m_lo.shape[0]):
        s0 = starts[i] + 1e-12
        s1 = starts[i + 1] - 1e-12
        for k in range(m_lo[i], m_hi[i]):
            inner = t[k] > s0 and t[k] < s1
            for d in range(n):
                x = abs(qd[k, d])
                L = Lv[i, d]
                r = x / L
                if not x <= L * slack + 1e-12 or r != r:          # (a NaN fails)
                    return 1
                if r > uv:
                    uv = r
                x = abs(qdd[k, d])
                L = La[i, d]
                r = x / L
                if not x <= L * slack + 1e-12 or r != r:
                    return 1
                if r > ua:
                    ua = r
                if has_jerk:
                    x = abs(jk[k, d])
                    L = Lj[i, d]
                    r = x / L
                    if (inner and not x <= L * slack + 1e-12) or r != r:
                        return 1
                    if r > uj:
                        uj = r
                x = q[k, d]
                if not (x >= lo[d] and x <= hi[d]):
                    return 1
    used[0], used[1], used[2] = uv, ua, uj
    return 0


@njit(f"int64({_A3}, {_A3}, {_A3}, {_A3}, {_A3}, {_A1}, {_A1}, {_A2}, {_A2}, {_A2}, boolean, float64)")
def extrema_checks(t, j, a, v, p, low, up, Lv, La, Lj, has_jerk, slack):   # pragma: no cover - compiled
    """:func:`phase_extrema` of each segment s and joint d of the stack (``t``, ``j`` (S, n, P),
    ``a``, ``v``, ``p`` (S, n, P + 1)) against ``low[d]``, ``up[d]`` and ``Lv[s, d]``, ``La``,
    ``Lj`` (x ``slack``, + 1e-12; the jerk with ``has_jerk``). Returns 1 at the first failure,
    else 0."""
    S, n, P = t.shape
    inf, nan = math.inf, math.nan
    for s in range(S):
        for d in range(n):
            qmin, qmax = inf, -inf
            vmax = amax = jmax = 0.0    # (a NaN stays: np.max)
            for k in range(P + 1):
                x = p[s, d, k]
                if x != x:              # a NaN position: np.min's NaN, which fails
                    return 1
                if x < qmin:
                    qmin = x
                if x > qmax:
                    qmax = x
                x = abs(v[s, d, k])
                if x > vmax or x != x:
                    vmax = x if x > vmax else nan
                x = abs(a[s, d, k])
                if x > amax or x != x:
                    amax = x if x > amax else nan
            for k in range(P):
                T = t[s, d, k]
                j0 = j[s, d, k]
                a0 = a[s, d, k]
                v0 = v[s, d, k]
                p0 = p[s, d, k]
                x = abs(j0)
                if x > jmax or x != x:
                    jmax = x if x > jmax else nan
                if not T > 0.0:
                    continue
                # v(s) = v + a s + j s^2 / 2 = 0: two roots where j != 0, one where only a != 0
                if j0 != 0.0:
                    disc = a0 * a0 - 2.0 * j0 * v0
                    sq = math.sqrt(disc) if disc >= 0 else nan
                    r1 = (-a0 + sq) / j0
                    r2 = (-a0 - sq) / j0
                    s_a = -a0 / j0                      # a(s) = a + j s = 0
                    if s_a > 0.0 and s_a < T:
                        x = abs(v0 + s_a * (a0 + s_a * j0 / 2.0))
                        if x > vmax or x != x:
                            vmax = x if x > vmax else nan
                else:
                    r1 = -v0 / a0 if a0 != 0.0 else nan
                    r2 = nan
                for r in (r1, r2):
                    if r > 0.0 and r < T:
                        x = p0 + r * (v0 + r * (a0 / 2.0 + r * j0 / 6.0))
                        if x < qmin:
                            qmin = x
                        if x > qmax:
                            qmax = x
            if not (qmin >= low[d] and qmax <= up[d]):
                return 1
            if not (vmax <= Lv[s, d] * slack + 1e-12 and amax <= La[s, d] * slack + 1e-12):
                return 1
            if has_jerk and not jmax <= Lj[s, d] * slack + 1e-12:
                return 1
    return 0
