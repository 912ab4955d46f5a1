"""The single-pose fast paths of issue 17 against the paths they replace.

* ``kinematics.ik(T, check=True)`` of one (4, 4) pose (``sixr ik``, ``/v1/ik``) ran the batched
  solver and the batched FK guard; it now runs the scalar twin with the batched arithmetic
  (``SphericalWrist.solve_one_batched``) and the scalar FK guard: the same IKSolution, float for
  float, on random poses, poses outside the limits or the reach, and exactly singular poses.
* ``kinematics.variants`` of a single-pose solution: the same variants as the batched expansion
  (a solution of batch shape (1,)), and as a brute force over 2*pi multiples.
* ``kinematics.fk.fk_check_single``: the same flags as ``fk_check``, and it catches a miss.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinematics
from conftest import NUMPY_TRIG_IS_LIBM, SOLVABLE, SPHERICAL, load, same_angles
from kinematics.fk import fk_check, fk_check_single
from kinematics.solvers import solver_for
from kinematics.solvers.spherical import SPHERICAL as SPHERICAL_SOLVER
from kinematics.solvers.spherical import ik_constants
from kinematics.tolerances import LIMIT_TOL_RAD, SAME_JOINTS_RAD
from test_singularities import _Robot, q_with_dh, regular_q, wide_j5, wrist_centre_target

MEASURES = ("sin_theta5", "elbow", "shoulder_m", "wrist_singular", "shoulder_singular", "label_index")


def poses(robot, n, seed):
    """``(chain, T, q_ref)``: random joints 0.5 rad beyond the limits, every 7th pose's position
    tripled (out of reach), every 11th's shrunk to 1/20 (near the base: inside the minimum radius
    or the shoulder cylinder), every other one with a random ``q_ref``; then the exact singular
    poses: theta5 = 0 and 180 deg (J5 widened), near them (|sin theta5| ~ 1e-9 .. 1e-6), and the
    wrist centre on the J1 axis when the arm has no lateral offset."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower - 0.5, robot.upper + 0.5, (n, 6))
    T = kinematics.fk(robot, q)
    T[::7, :3, 3] *= 3.0
    T[::11, :3, 3] *= 0.05
    refs = rng.uniform(robot.lower, robot.upper, (n, 6))
    out = [(robot.chain, T[i], refs[i] if i % 2 else None) for i in range(n)]
    for theta5, r in ((0.0, robot), (np.pi, _Robot(wide_j5(robot)))):
        base = regular_q(r)
        for eps in (0.0, 3e-10, 1e-9, 1e-7, 1e-6):
            qs = q_with_dh(r, base, 4, theta5 + eps)
            ref = np.array(qs)
            ref[3] = 0.3
            out.append((r.chain, kinematics.fk(r, qs), ref))
            out.append((r.chain, kinematics.fk(r, qs), None))
    C = ik_constants(robot.chain)
    if not C.e:
        T0 = robot.chain.T_base_0
        for off in (0.0, 1e-13, 1e-7):
            w0 = T0[:3, 3] + T0[:3, :3] @ np.array([off, 0.0, C.b1 + 0.3 * C.reach_max])
            Tw = wrist_centre_target(robot, w0, T0[:3, :3] @ np.array([[0, 0, 1], [0, -1, 0], [1, 0, 0.0]]))
            ref = np.zeros(6)
            ref[0] = 0.2
            out += [(robot.chain, Tw, ref), (robot.chain, Tw, None)]
    return out


def assert_same(a, b, i=0):
    """Two IKSolutions of one pose (``b`` batched, pose ``i``): every array equal as floats (the
    angles to conftest.IK_KERNEL_ATOL where numpy's trigonometry is not libm's)."""
    assert same_angles(a.q, b.q[i])
    assert np.array_equal(a.valid, b.valid[i]) and np.array_equal(a.within_limits, b.within_limits[i])
    assert int(a.status) == int(b.status[i])
    assert float(a.reach_excess_m) == float(b.reach_excess_m[i])
    assert float(a.inner_deficit_m) == float(b.inner_deficit_m[i])
    for m in MEASURES:
        assert np.array_equal(getattr(a, m), getattr(b, m)[i], equal_nan=True), m
    assert a.reason() == b.reason(i)


def test_math_gives_numpys_floats():
    """The premise of the batched twin: math's atan2, acos, sqrt, cos, sin return numpy's
    float64 results where both call the C library. numpy's own SIMD atan2 and acos (x86-64 with
    AVX-512, conftest.NUMPY_TRIG_IS_LIBM) differ by an ulp at most: the twin's angles are then
    held to conftest.IK_KERNEL_ATOL (same_angles), everything else still float for float."""
    rng = np.random.default_rng(0)
    y, x = rng.normal(size=20000), rng.normal(size=20000)
    c = rng.uniform(-1, 1, 20000)
    for got, want in ((np.arctan2(y, x), [math.atan2(a, b) for a, b in zip(y.tolist(), x.tolist())]),
                      (np.arccos(c), [math.acos(v) for v in c.tolist()])):
        if NUMPY_TRIG_IS_LIBM:
            assert np.array_equal(got, want)
        else:
            assert np.all(np.abs(got - want) <= np.spacing(np.abs(got)))
    assert np.array_equal(np.sqrt(np.abs(y)), [math.sqrt(abs(v)) for v in y.tolist()])
    assert np.array_equal(np.cos(4 * c), [math.cos(4 * v) for v in c.tolist()])
    assert np.array_equal(np.sin(4 * c), [math.sin(4 * v) for v in c.tolist()])


@pytest.mark.parametrize("name", SPHERICAL)
def test_batched_twin_is_the_batched_solver(name):
    robot = load(name)
    for chain, T, ref in poses(robot, 150, 5):
        assert_same(SPHERICAL_SOLVER.solve_one_batched(chain, T, ref), SPHERICAL_SOLVER.solve(chain, T[None], ref))


@pytest.mark.parametrize("name", SOLVABLE)
def test_ik_check_of_one_pose_is_the_batched_answer(name):
    """``ik(T, check=True)`` (one pose) against ``ik(T[None], check=True)`` (what it ran before),
    for every solvable library robot (classes without a batched twin keep the batched path)."""
    robot = load(name)
    cases = poses(robot, 150, 9) if solver_for(robot.chain).name == "spherical" else \
        [(robot.chain, T, None) for T in kinematics.fk(robot, np.random.default_rng(9).uniform(robot.lower, robot.upper, (12, 6)))]
    for chain, T, ref in cases:
        assert_same(kinematics.ik(chain, T, q_ref=ref, check=True), kinematics.ik(chain, T[None], q_ref=ref, check=True))


@pytest.mark.parametrize("name", SOLVABLE)
def test_scalar_fk_guard_is_the_batched_guard(name):
    """Exact solutions pass, and a branch moved by 1e-6 rad in one joint (a real miss) or by
    1e-13 rad (round-off) gets the batched guard's flag."""
    robot = load(name)
    rng = np.random.default_rng(2)
    q = rng.uniform(robot.lower, robot.upper, (60, 6))
    T = kinematics.fk(robot, q)
    sol = kinematics.ik(robot, T)
    K = sol.K
    qq = np.where(sol.valid[..., None], sol.q, 0.0).copy()
    j = rng.integers(0, 6, qq.shape[:2])
    bump = rng.choice([0.0, 1e-13, 1e-6], qq.shape[:2])
    np.put_along_axis(qq, j[..., None], np.take_along_axis(qq, j[..., None], -1) + bump[..., None], -1)
    ok = fk_check(robot.chain, qq, sol.valid, T)
    moved = 0
    for i in range(len(q)):
        single = fk_check_single(robot.chain, qq[i].reshape(-1).tolist(), sol.valid[i].tolist(), T[i].tolist())
        assert single == [bool(v) or not s for v, s in zip(ok[i], sol.valid[i])]
        moved += sum(not s for s, b, v in zip(single, bump[i], sol.valid[i]) if b == 1e-6 and v)
        assert all(s for s, b, v in zip(single, bump[i], sol.valid[i]) if b < 1e-6 and v)
    assert moved > 0 and K == qq.shape[1]


def brute_variants(chain, sol):
    """Independent of ``expand_variants``: every q + 2 pi k (k in -3..3 per joint) of each
    in-limit branch inside the limits, repeats (every joint within SAME_JOINTS_RAD of an earlier
    one) dropped, in branch order."""
    lo, hi = chain.lower - LIMIT_TOL_RAD, chain.upper + LIMIT_TOL_RAD
    rows = []
    for k in np.flatnonzero(sol.within_limits):
        per = [[x + 2 * np.pi * m for m in range(-3, 4) if lo[j] <= x + 2 * np.pi * m <= hi[j]]
               for j, x in enumerate(sol.q[k])]
        grid = np.array(np.meshgrid(*per, indexing="ij")).reshape(6, -1).T
        for v in grid:
            kept = np.array([w for _, w in rows]).reshape(-1, 6)
            if not np.any(np.all(np.abs(kept - v) < SAME_JOINTS_RAD, axis=1)):
                rows.append((int(k), v))
    return rows


@pytest.mark.parametrize("name", SOLVABLE)
def test_variants_of_one_pose_are_the_batched_variants(name):
    robot = load(name)
    if solver_for(robot.chain).name == "spherical":
        cases = poses(robot, 60, 13)
        # the arm stretched (gamma = theta3 + phi = 0): both elbows coincide, repeats to drop
        stretched = q_with_dh(robot, regular_q(robot), 2, -ik_constants(robot.chain).phi)
        cases.append((robot.chain, kinematics.fk(robot, stretched), None))
    else:
        cases = [(robot.chain, T, None) for T in kinematics.fk(robot, np.random.default_rng(13).uniform(robot.lower, robot.upper, (4, 6)))]
    for chain, T, ref in cases:
        s1 = kinematics.ik(chain, T, q_ref=ref, check=True)
        sb = kinematics.ik(chain, T[None], q_ref=ref, check=True)
        v1, vb = kinematics.variants(chain, s1), kinematics.variants(chain, sb, 0)
        assert same_angles(v1.q, vb.q) and np.array_equal(v1.branch, vb.branch)
        for m in ("sin_theta5", "shoulder_m", "elbow", "label_index"):
            assert np.array_equal(getattr(v1, m), getattr(vb, m), equal_nan=True), m
        assert v1.labels == vb.labels
        bf = brute_variants(chain, s1)
        assert [k for k, _ in bf] == v1.branch.tolist()
        assert np.allclose(np.array([v for _, v in bf]).reshape(-1, 6), v1.q, rtol=0, atol=1e-12)
