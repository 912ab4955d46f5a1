"""The compiled twin of :meth:`planner.timing.trajectory.PhaseStack.evaluate_sorted` (numba):
imported only by :mod:`kinematics.accel` when the compiled kernels are on (it imports numba).

Per sample and joint, the phase is the number of the segment's phase ends at or before the
sample's time (what the numpy code's search and running count give), and the state is the
numpy code's, operation for operation: ``s = min(tau - start, t)``, ``qdd = s j + a``,
``qd = (s j / 2 + a) s + v``, ``q = ((s j / 6 + a / 2) s + v) s + p``, and past the joint's own
end its final state with zero jerk. So the same samples bit for bit
(``tests/timing/test_sample_kernel.py``)."""

from __future__ import annotations

import numba

njit = numba.njit(cache=True, nogil=True, error_model="numpy")


@njit
def evaluate_sorted(seg, tau, n, P, starts, t1, j1, a1, v1, p1, end, q, qd, qdd, jk):   # pragma: no cover - compiled
    """Sample ``i`` of segment ``seg[i]`` at its local time ``tau[i]`` (clipped by the caller)
    into row ``i`` of ``q``, ``qd``, ``qdd``, ``jk`` (m, n). The tables are
    :meth:`PhaseStack._sampling_tables`' flat (S, n, P + 1) arrays and ``end`` the (S n,)
    joint ends."""
    W = P + 1
    for i in range(tau.shape[0]):
        sg = seg[i]
        ti = tau[i]
        for d in range(n):
            base = (sg * n + d) * W
            k = 0
            for p in range(1, P + 1):
                if starts[base + p] <= ti:
                    k += 1
            at = base + k
            s = ti - starts[at]
            tk = t1[at]
            s = s if (s < tk or s != s) else tk   # np.minimum(s, t): (a < b or a is NaN) ? a : b
            if ti >= end[sg * n + d]:  # past the joint's own end: its final state
                last = base + P
                q[i, d], qd[i, d], qdd[i, d], jk[i, d] = p1[last], v1[last], a1[last], 0.0
                continue
            j = j1[at]
            a = a1[at]
            t = s * j
            qdd[i, d] = t + a
            qd[i, d] = (t / 2.0 + a) * s + v1[at]
            q[i, d] = ((t / 6.0 + a / 2.0) * s + v1[at]) * s + p1[at]
            jk[i, d] = j
    return 0
