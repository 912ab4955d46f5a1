"""The fast paths of the batched spherical IK and its FK guard (issue 17) against the paths
they stand beside.

* ``_chunks.rotations_ok`` (the rotation check on batch-last rows) accepts exactly the chunks
  ``transforms.check_rotations`` accepts, on rotations perturbed around the tolerance, bad last
  rows and left-handed frames; a bad pose in a batch still gets check_rotations' error naming it.
* ``fk.fk_check``'s shared-frame path (8 branches whose wrists share J1-J3) gives the flags of
  FK of every branch by ``kinematics.fk`` compared with the target by the guard's tolerances
  (a brute force that shares nothing), on exact and perturbed IK branches, also for chains with
  coupled J2/J3; and the path that shares nothing gives them when the wrists' arms differ.
* The batched solver against FK of its own branches on poses at the limit kinds that shift by
  2*pi (kind 2) and flip the wrist, so the in-place shifts meet the cases np.where handled.
"""

from __future__ import annotations

import numpy as np
import pytest

import kinematics
from conftest import SPHERICAL, load
from kinematics import KinematicsError
from kinematics.fk import fk_check
from kinematics.solvers._chunks import rotations_ok
from kinematics.tolerances import CHECK_POS_TOL_M, CHECK_ROT_TOL_RAD, ORTHONORMAL_TOL
from kinematics.transforms import check_rotations


def rows_of(T):
    return np.ascontiguousarray(T.reshape(-1, 16).T)


def accepts(T) -> bool:
    try:
        check_rotations(T, 0, (len(T),))
    except KinematicsError:
        return False
    return True


def random_rotations(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    R = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                  2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                  2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1).reshape(n, 3, 3)
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = R
    T[:, :3, 3] = rng.normal(size=(n, 3))
    T[:, 3, 3] = 1.0
    return T


def test_rotation_rows_accept_what_check_rotations_accepts():
    rng = np.random.default_rng(0)
    seen = {True: 0, False: 0}
    for trial in range(300):
        T = random_rotations(rng, 6)
        k = rng.integers(0, 6)
        kind = trial % 5
        if kind == 1:      # one entry moved by about the tolerance (either side of it)
            T[k, rng.integers(0, 3), rng.integers(0, 3)] += rng.choice([0.3, 0.9, 1.1, 3.0]) * ORTHONORMAL_TOL * rng.choice([-1, 1])
        elif kind == 2:    # a scaled rotation
            T[k, :3, :3] *= 1.0 + rng.choice([0.2, 0.45, 0.55, 2.0]) * ORTHONORMAL_TOL
        elif kind == 3:    # a bad last row
            T[k, 3, rng.integers(0, 4)] += rng.choice([1e-300, 1e-12, 1.0])
        elif kind == 4:    # a reflection
            T[k, :3, 0] *= -1.0
        ok = accepts(T)
        assert rotations_ok(rows_of(T)) == ok, (trial, kind)
        seen[ok] += 1
    assert seen[True] > 50 and seen[False] > 50


def test_a_bad_pose_in_a_batch_is_still_named():
    robot = load("lai6r")
    T = kinematics.fk(robot, np.random.default_rng(1).uniform(robot.lower, robot.upper, (20_000, 6)))
    T[12_345, 0, 0] += 1e-3
    with pytest.raises(KinematicsError, match=r"T_base_tcp at index \(12345,\): rotation is not orthonormal"):
        kinematics.ik(robot, T)


def brute_guard(chain, q, valid, T):
    """FK of every branch (kinematics.fk, nothing shared) against the target, by the guard's
    tests: every rotation entry within CHECK_ROT_TOL_RAD and |dp|^2 <= CHECK_POS_TOL_M^2."""
    n, K = valid.shape
    qq = np.where(valid[..., None], q, 0.0)
    Tq = kinematics.fk(chain, qq.reshape(-1, 6)).reshape(n, K, 4, 4)
    rot = np.abs(Tq[..., :3, :3] - T[:, None, :3, :3]).max(axis=(-1, -2)) <= CHECK_ROT_TOL_RAD
    dp = Tq[..., :3, 3] - T[:, None, :3, 3]
    pos = (dp[..., 0] * dp[..., 0] + dp[..., 1] * dp[..., 1]) + dp[..., 2] * dp[..., 2] <= CHECK_POS_TOL_M ** 2
    return rot & pos


@pytest.mark.parametrize("name", SPHERICAL)
def test_shared_frame_guard_is_fk_of_every_branch(name):
    robot = load(name)
    rng = np.random.default_rng(4)
    n = 3000
    T = kinematics.fk(robot, rng.uniform(robot.lower - 0.3, robot.upper + 0.3, (n, 6)))
    T[::9, :3, 3] *= 2.5                                   # some out of reach: invalid branches
    sol = kinematics.ik(robot, T)
    q = sol.q.copy()
    # wrist joints moved around the tolerances (the arms stay shared), in a random branch each
    k = rng.integers(0, 8, n)
    j = rng.integers(3, 6, n)
    q[np.arange(n), k, j] += rng.choice([0.0, 1e-12, 5e-7, 2e-6, 1e-4], n)
    for qq in (sol.q, q):
        ok = fk_check(robot.chain, qq, sol.valid, T)
        ref = brute_guard(robot.chain, qq, sol.valid, T)
        assert np.array_equal(ok[sol.valid], ref[sol.valid])
    assert not ok[sol.valid].all() and ok[sol.valid].any()
    # an arm joint moved in one wrist only: the path that shares nothing, the same tests
    q2 = sol.q.copy()
    q2[np.arange(n), k, rng.integers(0, 3, n)] += rng.choice([0.0, 1e-12, 2e-6], n)
    ok = fk_check(robot.chain, q2, sol.valid, T)
    assert np.array_equal(ok[sol.valid], brute_guard(robot.chain, q2, sol.valid, T)[sol.valid])


@pytest.mark.parametrize("name", ["kuka_kr6_r700_sixx", "abb_irb1200", "puma560"])
def test_shifted_and_flipped_joints_reach_their_poses(name):
    """Limits of kind 2 (shifted by 2*pi into them) on J2/J3 and the flipped wrists: every
    valid branch of random poses reaches its pose by FK, and every in-limit branch is inside
    the limits, its joints wrapped to within 2*pi of them."""
    robot = load(name)
    rng = np.random.default_rng(6)
    T = kinematics.fk(robot, rng.uniform(robot.lower, robot.upper, (4000, 6)))
    sol = kinematics.ik(robot, T)
    ok = brute_guard(robot.chain, sol.q, sol.valid, T)
    assert ok[sol.valid].all()
    assert (sol.valid.sum(axis=1) >= 1).all()
    q = sol.q[sol.within_limits]
    lo, hi = robot.chain.lower - 1e-9, robot.chain.upper + 1e-9
    assert ((q >= lo) & (q <= hi)).all()
    assert sol.within_limits.any(axis=1).all()
