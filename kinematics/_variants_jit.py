"""The compiled twin of :func:`kinematics.variants._variants_single` (numba): imported only by
:mod:`kinematics.accel` when the compiled kernels are on (it imports numba).

The same arithmetic per joint (``q + 2 pi m`` for ``m`` from ``ceil((lo - q) / 2 pi)`` to
``floor((hi - q) / 2 pi)``, the last joint fastest; ``q + 0.0`` for the one value of a joint
whose ``m`` can only be 0, as the generated ``expand`` writes it), the same order and the same
repeat test (a branch's variants compared with those of the earlier branches whose joints agree
with its own modulo 2 pi, J4 first), so the same joint vectors bit for bit
(``tests/kinematics/test_variants_kernel.py``)."""

from __future__ import annotations

import math

import numba
import numpy as np

TWO_PI = 2.0 * math.pi
ONE_TURN = TWO_PI - 1e-6     # variants._ONE_TURN

njit = numba.njit(cache=True, nogil=True, error_model="numpy")


@njit
def _choices(q, lo, hi, fast_lo, fast_hi, vals):   # pragma: no cover - runs compiled
    """The values of one joint into ``vals``; returns how many (the generated code's cases)."""
    if fast_lo <= fast_hi and fast_lo <= q <= fast_hi:
        vals[0] = q + 0.0
        return 1
    m_lo = math.ceil((lo - q) / TWO_PI)
    m_hi = math.floor((hi - q) / TWO_PI)
    n = 0
    for m in range(m_lo, m_hi + 1):
        vals[n] = q + TWO_PI * m
        n += 1
    return n


@njit
def variants_one(q, ok, lo, hi, same, meas):   # pragma: no cover - runs compiled
    """``(buf (9 n,), branch (n,))``: every in-limit 2 pi equivalent of the branches ``k`` with
    ``ok[k]`` of ``q`` (K, 6), repeats dropped, in :func:`_variants_single`'s order; ``buf`` the
    n joint vectors (6 n values), then their branches' three measures ``meas[k]`` (K, 3: sin
    theta5, shoulder, elbow), n values each, as ``_variants_single`` lays them out."""
    K = q.shape[0]
    fast_lo = np.empty(6)
    fast_hi = np.empty(6)
    for j in range(6):
        fast_lo[j] = max(lo[j], hi[j] - ONE_TURN)
        fast_hi[j] = min(hi[j], lo[j] + ONE_TURN)
    # pass 1: each branch's choices per joint (at most 8 each: limits of 14 turns)
    vals = np.empty((K, 6, 16))
    cnt = np.zeros((K, 6), dtype=np.int64)
    qk = np.empty((K, 6))
    total = 0
    for k in range(K):
        if not ok[k]:
            continue
        p = 1
        for j in range(6):
            x = q[k, j]
            qk[k, j] = 0.0 if x != x else x
            c = _choices(qk[k, j], lo[j], hi[j], fast_lo[j], fast_hi[j], vals[k, j])
            cnt[k, j] = c
            p *= c
        total += p
    out = np.empty((total, 6))
    br = np.empty(total, dtype=np.int64)
    start = np.zeros(K + 1, dtype=np.int64)     # each branch's kept rows: out[start[k]:start[k] + kept[k]]
    kept = np.zeros(K, dtype=np.int64)
    done = np.zeros(K, dtype=np.bool_)           # the branches before this one (the "bases")
    w3s = np.empty(K)
    near = np.zeros(K, dtype=np.bool_)
    n = 0
    for k in range(K):
        if not ok[k]:
            continue
        w3 = qk[k, 3] % TWO_PI
        any_near = False
        for kk in range(k):
            near[kk] = False
            if not done[kk]:
                continue
            dw = w3 - w3s[kk]
            if (1e-8 <= dw <= TWO_PI - 1e-8) or (-TWO_PI + 1e-8 <= dw <= -1e-8):
                continue
            agree = True
            for j in (3, 1, 2, 4, 5, 0):
                d = qk[k, j] - qk[kk, j]
                if abs(d - TWO_PI * round(d / TWO_PI)) >= 1e-9:
                    agree = False
                    break
            if agree:
                near[kk] = True
                any_near = True
        done[k] = True
        w3s[k] = w3
        start[k] = n
        c0, c1, c2, c3, c4, c5 = cnt[k, 0], cnt[k, 1], cnt[k, 2], cnt[k, 3], cnt[k, 4], cnt[k, 5]
        V = vals[k]
        for i0 in range(c0):
            for i1 in range(c1):
                for i2 in range(c2):
                    for i3 in range(c3):
                        for i4 in range(c4):
                            for i5 in range(c5):
                                v0, v1, v2, v3, v4, v5 = V[0, i0], V[1, i1], V[2, i2], V[3, i3], V[4, i4], V[5, i5]
                                rep = False
                                if any_near:
                                    for kk in range(k):
                                        if not near[kk]:
                                            continue
                                        for r in range(start[kk], start[kk] + kept[kk]):
                                            if (abs(v0 - out[r, 0]) < same and abs(v1 - out[r, 1]) < same
                                                    and abs(v2 - out[r, 2]) < same and abs(v3 - out[r, 3]) < same
                                                    and abs(v4 - out[r, 4]) < same and abs(v5 - out[r, 5]) < same):
                                                rep = True
                                                break
                                        if rep:
                                            break
                                if not rep:
                                    out[n, 0], out[n, 1], out[n, 2] = v0, v1, v2
                                    out[n, 3], out[n, 4], out[n, 5] = v3, v4, v5
                                    br[n] = k
                                    n += 1
        kept[k] = n - start[k]
    buf = np.empty(9 * n)
    for r in range(n):
        for j in range(6):
            buf[6 * r + j] = out[r, j]
        k = br[r]
        buf[6 * n + r] = meas[k, 0]
        buf[7 * n + r] = meas[k, 1]
        buf[8 * n + r] = meas[k, 2]
    return buf, br[:n].copy()
