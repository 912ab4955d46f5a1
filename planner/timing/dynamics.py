"""Joint torques from pinocchio's inverse dynamics (RNEA), in controller joints.

The pinocchio model's variables are the D-H joint variables ``q_dh = M q`` (``M`` the joint map);
by virtual work the controller torques are ``tau = M^T tau_dh``. pinocchio is imported here only.

A batch of rows goes to pinocchio in one call (``rneaInParallel`` on a one-thread model pool)
where this pinocchio has it, else row by row; both give the numbers of ``pin.rnea`` row by row.
``M`` has entries 0 and +-1 with at most two non-zeros a row (a joint map couples at most two
joints), so ``q @ M.T`` is exact and equals ``M @ q[k]`` in every bit.
"""

from __future__ import annotations

import numpy as np

from ..errors import TimingError


class InverseDynamics:
    """``tau(q, qd, qdd)`` for one robot (controller joints, SI); batched over rows."""

    def __init__(self, robot):
        import pinocchio as pin

        from kinematics.pinocchio_model import build_model
        if getattr(robot, "inertia", None) is None:
            raise TimingError(f"robot {robot.name!r}: no inertial data in its file: torque limits need [[inertia]]")
        self._pin = pin
        self.model, _ = build_model(robot)
        self.data = self.model.createData()
        self.M = np.asarray(robot.chain.joint_map)
        self._pool = None
        #: whether batches go to pinocchio in one call (False: row by row; the two agree bit for bit)
        self.batched = hasattr(pin, "rneaInParallel") and hasattr(pin, "ModelPool")

    def __call__(self, q, qd, qdd) -> np.ndarray:
        q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        if self.batched and len(q) > 1:
            return self._rnea_batch(q, qd, qdd)
        return self._rnea_rows(q, qd, qdd)

    def _rnea_rows(self, q, qd, qdd) -> np.ndarray:
        out = np.empty_like(q)
        M, MT = self.M, self.M.T
        for k in range(len(q)):
            tau = self._pin.rnea(self.model, self.data, M @ q[k], M @ qd[k], M @ qdd[k])
            out[k] = MT @ tau
        return out

    def _rnea_batch(self, q, qd, qdd) -> np.ndarray:
        pin = self._pin
        if self._pool is None:
            self._pool = pin.ModelPool(self.model, 1)
        cols = [_times_transposed(x, self.M).T for x in (q, qd, qdd)]      # (6, N) column-major: x[k] @ M.T
        tau_dh = np.asarray(pin.rneaInParallel(1, self._pool, *cols))
        return _times_transposed(tau_dh.T, self.M.T)


def _times_transposed(x: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``x @ M.T`` (each row ``M @ x[k]``) from the non-zeros of ``M`` (0 and +-1, at most two a
    row: every product and sum is exact, so this is the matrix product to the bit, up to the sign
    of a zero; numpy's matmul of a tall (N, 6) by (6, 6) is several times slower)."""
    out = np.zeros((len(x), M.shape[0]))
    for r, c in zip(*np.nonzero(M)):
        m = M[r, c]
        out[:, r] += x[:, c] if m == 1.0 else (-x[:, c] if m == -1.0 else m * x[:, c])
    return out
