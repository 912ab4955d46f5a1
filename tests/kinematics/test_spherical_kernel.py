"""The compiled spherical-wrist solver (kinematics.solvers.spherical_kernel, on with
kinematics.accel) against the numpy solver and the old single-pose code kept verbatim: every
array of every answer the same bytes, on every spherical library robot, with tools, on random,
out-of-reach, near-base, singular, near-singular and limit poses, random references, one pose
and batches, one thread and two; the same errors."""

from __future__ import annotations

import numpy as np
import pytest

import _single_reference as ref
import kinematics
from conftest import NUMPY_TRIG_IS_LIBM, SPHERICAL, load, same_angles
from kinematics.errors import KinematicsError
from kinematics.solvers import spherical
from kinematics.solvers.spherical import CHUNK
from test_single_reference import (MEASURES, assert_identical, assert_same_variants, bad_poses, bumped_joints, cases,
                                   same_array, tooled)

FIELDS = ("q", "valid", "within_limits", "status", "reach_excess_m", "inner_deficit_m") + MEASURES



def assert_batches_identical(a, b):
    """Every field the same bytes; the angles too where numpy's trigonometry is libm's, else
    within conftest.IK_KERNEL_ATOL (conftest.NUMPY_TRIG_IS_LIBM)."""
    assert a.shape == b.shape
    for f in FIELDS:
        assert (same_angles if f == "q" else same_array)(getattr(a, f), getattr(b, f)), f
    assert [a.reason(i) for i in np.ndindex(a.shape)] == [b.reason(i) for i in np.ndindex(b.shape)]


@pytest.mark.parametrize("tool", [None, 137.5, "tilted"])
@pytest.mark.parametrize("name", SPHERICAL)
def test_batched_solver_compiled_equals_numpy(kernels, name, tool):
    robot = tooled(load(name), tool)
    cs = [c for c in cases(robot, 400 if tool is None else 120, 51) if c[0] is robot.chain]
    T = np.stack([T for _, T, _ in cs])
    refs = np.stack([np.zeros(6) if r is None else r for _, _, r in cs])
    for q_ref in (None, refs, refs[7]):
        kernels(False)
        want = kinematics.ik(robot, T, q_ref=q_ref, check=True)
        kernels(True)
        got = kinematics.ik(robot, T, q_ref=q_ref, check=True)
        assert_batches_identical(got, want)
        for i in range(0, len(T), 17):
            new, old = kinematics.variants(robot, got, (i,)), kinematics.variants(robot, want, (i,))
            assert_same_variants(new, old, same_angles)
    kernels(False)
    want = kinematics.ik(robot, T.reshape(-1, 2, 4, 4)[:, ::-1] if len(T) % 2 == 0 else T[None])
    kernels(True)
    got = kinematics.ik(robot, T.reshape(-1, 2, 4, 4)[:, ::-1] if len(T) % 2 == 0 else T[None])   # batch shapes, strides
    assert_batches_identical(got, want)


@pytest.mark.parametrize("name", ["lai6r", "kuka_kr6_r700_sixx"])
def test_chunks_on_two_threads_equal_one_numpy_pass(kernels, name, monkeypatch):
    robot = load(name)
    rng = np.random.default_rng(9)
    T = kinematics.fk(robot, rng.uniform(robot.lower - 0.4, robot.upper + 0.4, (2 * CHUNK + 123, 6)))
    kernels(False)
    want = kinematics.ik(robot, T)
    kernels(True)
    monkeypatch.setattr(spherical, "COMPILED_MAX_POSES", 1 << 62)     # the compiled chunks at any size
    for workers in (1, 2):
        assert_batches_identical(kinematics.ik(robot, T, workers=workers), want)


def test_large_batches_stay_numpy_where_numpy_has_simd_trig(kernels, monkeypatch):
    """With the kernels on, a batch of COMPILED_MAX_POSES poses or more is solved by numpy where
    numpy's trigonometry is its own SIMD code (faster there: the constant's comment), so it is
    numpy's answer byte for byte; a smaller batch, and every batch where numpy's trigonometry is
    libm's, by the compiled solver."""
    robot = load("lai6r")
    calls = []
    real = spherical._solve_compiled
    monkeypatch.setattr(spherical, "_solve_compiled", lambda *a: calls.append(a[4]) or real(*a))
    rng = np.random.default_rng(2)
    N = spherical.COMPILED_MAX_POSES
    T = kinematics.fk(robot, rng.uniform(robot.lower, robot.upper, (N, 6)))
    kernels(False)
    want, want_small = kinematics.ik(robot, T), kinematics.ik(robot, T[:N - 1])
    kernels(True)
    got_small = kinematics.ik(robot, T[:N - 1])
    got = kinematics.ik(robot, T)
    assert calls == ([N - 1, N] if NUMPY_TRIG_IS_LIBM else [N - 1])
    assert_batches_identical(got_small, want_small)
    if not NUMPY_TRIG_IS_LIBM:
        assert all(same_array(getattr(got, f), getattr(want, f)) for f in FIELDS)


@pytest.mark.parametrize("tool", [None, 20.0, "tilted"])
@pytest.mark.parametrize("name", SPHERICAL)
def test_one_pose_compiled_is_the_batched_answer(kernels, name, tool):
    """One pose with the kernels on: with check=True, the old code's answer (the batched
    solver's floats and the FK guard's flags); without it, the same (the compiled path gives the
    batched floats in both cases, where the scalar twin ``ik_single`` rounds differently)."""
    robot = tooled(load(name), tool)
    kernels(True)
    for chain, T, q_ref in cases(robot, 200 if tool is None else 60, 61):
        old = ref.ik_one(chain, T, q_ref=q_ref, check=True)
        new = kinematics.ik(chain, T, q_ref=q_ref, check=True)
        assert_identical(new, old)
        assert_identical(kinematics.ik(chain, T, q_ref=q_ref), old)
        assert_same_variants(kinematics.variants(chain, new), ref.variants_one(chain, old))


@pytest.mark.parametrize("name", ["lai6r", "abb_irb2400", "fanuc_r2000ib"])
def test_errors_are_the_same_with_the_kernels(kernels, name):
    if name not in SPHERICAL:
        pytest.skip(f"{name} is not a spherical library robot")
    robot = load(name)

    def outcome(*args, **kw):
        try:
            kinematics.ik(robot, *args, **kw)
        except KinematicsError as exc:
            return str(exc)
        return "answered"
    for T, q_ref in bad_poses(robot):
        got = {}
        for on in (False, True):
            kernels(on)
            got[on] = [outcome(T, q_ref=q_ref, check=True), outcome(T, q_ref=q_ref),
                       outcome(np.stack([np.eye(4), T, T]), q_ref=q_ref)]
        assert got[True] == got[False]
        assert got[True][0] != "answered"


@pytest.mark.parametrize("tool", [None, 137.5, 20.0, "tilted"])
@pytest.mark.parametrize("name", SPHERICAL)
def test_compiled_fk_guard_flags_are_the_old_flags(kernels, name, tool):
    """The compiled FK guard on joints moved off the solution by 0, 1e-13, 1e-10, 3e-10, 1e-9
    or 1e-6 rad (flags on both sides of the tolerances): the old guard's flags, for each tool."""
    from kinematics.solvers import _spherical_jit as jit
    from kinematics.solvers.spherical_kernel import guard_params
    robot = tooled(load(name), tool)
    gc = guard_params(robot.chain)
    n = 0
    for chain, qq, valid, T, want in bumped_joints(robot, 80, 43, 14):
        ok = np.empty(8, dtype=bool)
        jit.fk_guard(gc, qq, np.array(valid), np.ascontiguousarray(T, dtype=float), ok)
        assert ok.tolist() == want
        n += not all(want)
    assert n > 0


@pytest.mark.parametrize("name", ["lai6r", "kuka_kr6_r700_sixx"])
def test_a_chain_solved_before_goes_straight_to_its_compiled_solver(kernels, name, monkeypatch):
    """With the kernels on, ik() of one pose on a chain whose compiled solver an earlier call
    prepared skips SphericalWrist._one (its lookups), and answers as _one does; with a q_ref, or
    with the kernels off, _one runs as before."""
    robot = load(name)
    kernels(True)
    chain = robot.chain
    Ts = kinematics.fk(robot, np.random.default_rng(3).uniform(robot.lower, robot.upper, (40, 6)))
    Ts[::5, :3, 3] *= 3.0                                   # out of reach too
    want = [kinematics.ik(chain, T) for T in Ts]            # the first call prepares the solver; _one answers
    calls = []
    orig = spherical.SphericalWrist._one
    monkeypatch.setattr(spherical.SphericalWrist, "_one", lambda self, *a: calls.append(1) or orig(self, *a))
    got = [kinematics.ik(chain, T) for T in Ts]
    assert calls == []
    for g, w in zip(got, want):
        assert_identical(g, w)
        assert_same_variants(kinematics.variants(chain, g), kinematics.variants(chain, w))
    kinematics.ik(chain, Ts[0], q_ref=np.zeros(6))
    assert calls == [1]
    kernels(False)
    kinematics.ik(chain, Ts[0])
    assert calls == [1, 1]
