"""Issue 17's faster single-pose paths against the code they replace, kept verbatim in
``_single_reference.py``: bit for bit the same IKSolution (every float by its bytes, NaN
patterns included, every flag, status and reason), the same variants, the same errors.

* ``kinematics.ik(T)`` of one (4, 4) pose (``sixr ik``): the scalar solver ``ik_single``;
* ``kinematics.ik(T, check=True)`` + ``kinematics.variants`` (the ``/v1/ik`` computation): the
  scalar twin of the batched solver, the scalar FK guard and the single-pose variants;

on random poses of every spherical library robot (joints 0.5 rad beyond the limits, poses out of
reach or inside the minimum radius, random ``q_ref``), exactly singular and near-singular poses
(``test_single_paths.poses``), poses with joints at, just inside and just outside the limits,
and invalid poses; the variants also for every other solvable robot (their batched solutions of
one pose go through the same single-pose variants).
"""

from __future__ import annotations

import numpy as np
import pytest

import _single_reference as ref
import kinematics
from conftest import SOLVABLE, SPHERICAL, load
from kinematics.errors import KinematicsError
from kinematics.tolerances import LIMIT_TOL_RAD
from kinematics.solvers.spherical import ik_constants
from test_single_paths import poses
from test_singularities import q_with_dh, regular_q

MEASURES = ("sin_theta5", "elbow", "shoulder_m", "wrist_singular", "shoulder_singular", "label_index")


def same_array(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_identical(new, old):
    """Two single-pose IKSolutions: the same bytes in every array, the same status and reason."""
    assert new.shape == old.shape == ()
    assert same_array(new.q, old.q)
    assert same_array(new.valid, old.valid) and same_array(new.within_limits, old.within_limits)
    assert type(new.status) is type(old.status) and int(new.status) == int(old.status)
    assert same_array(new.reach_excess_m, old.reach_excess_m)
    assert same_array(new.inner_deficit_m, old.inner_deficit_m)
    for m in MEASURES:
        assert same_array(getattr(new, m), getattr(old, m)), m
    assert new.reason() == old.reason()
    assert new.status_name() == old.status_name()


def assert_same_variants(new, old, same_q=same_array):
    assert same_q(new.q, old.q) and same_array(new.branch, old.branch)
    for m in ("sin_theta5", "shoulder_m", "elbow", "label_index"):
        assert same_array(getattr(new, m), getattr(old, m)), m
    assert new.labels == old.labels and len(new) == len(old)


def limit_poses(robot, seed):
    """Joints at a limit, LIMIT_TOL_RAD / 2 inside and outside it, and 2 LIMIT_TOL_RAD outside,
    one joint at a time (the others random inside): the poses whose branches sit on the
    limit tests."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower, robot.upper
    out = []
    for j in range(6):
        for edge, sgn in ((lo[j], -1.0), (hi[j], 1.0)):
            for d in (0.0, -0.5 * LIMIT_TOL_RAD, 0.5 * LIMIT_TOL_RAD, 2 * LIMIT_TOL_RAD):
                q = rng.uniform(lo, hi)
                q[j] = edge + sgn * d
                out.append((robot.chain, kinematics.fk(robot, q), q if j % 2 else None))
    return out


def cases(robot, n, seed):
    """:func:`poses`, :func:`limit_poses`, and the arm stretched (theta3 + phi = 0: the two
    elbows coincide, repeats for the variants to drop) and 1e-13 rad off it."""
    out = poses(robot, n, seed) + limit_poses(robot, seed + 1)
    for eps in (0.0, 1e-13, -1e-13):
        stretched = q_with_dh(robot, regular_q(robot), 2, -ik_constants(robot.chain).phi + eps)
        out += [(robot.chain, kinematics.fk(robot, stretched), None), (robot.chain, kinematics.fk(robot, stretched), stretched)]
    return out


@pytest.fixture
def numpy_paths():
    """The scalar paths under test, whatever SIXR_ACCEL says: with the compiled kernels on, one
    pose without the check gets the batched solver's floats (test_spherical_kernel.py), which
    ``ik_single`` rounds differently by design (test_single_paths.py: within ~1e-11)."""
    from kinematics import accel
    was = accel.active()
    accel.disable()
    yield
    if was:
        accel.enable()


@pytest.mark.parametrize("name", SPHERICAL)
def test_ik_of_one_pose_is_the_old_answer(name, numpy_paths):
    robot = load(name)
    for chain, T, q_ref in cases(robot, 300, 21):
        assert_identical(kinematics.ik(chain, T, q_ref=q_ref), ref.ik_one(chain, T, q_ref=q_ref))


def tooled(robot, tool):
    """``robot`` with the tool ``tool``: None (its own), a length in mm, or "tilted" (a tool
    turned 30 deg about x and offset in x, y, z: every entry of T_flange_tcp a general number)."""
    if tool is None:
        return robot
    if tool == "tilted":
        from kinematics.transforms import make_transform, rot_x, rot_z
        return robot.with_tool(T_flange_tcp=make_transform(rot_z(0.4) @ rot_x(np.pi / 6), [0.01, -0.02, 0.15]))
    return robot.with_tool(tool_length_mm=tool)


@pytest.mark.parametrize("tool", [None, 137.5, "tilted"])
@pytest.mark.parametrize("name", SPHERICAL)
def test_v1_ik_computation_is_the_old_answer(name, tool):
    """Also with other tools: the FK guard's code is shared by the tools of one shape (their
    entries that are not 0 or +-1 are arguments), so a second tool of the same shape reuses it."""
    robot = tooled(load(name), tool)
    for chain, T, q_ref in cases(robot, 300 if tool is None else 60, 31):
        new = kinematics.ik(chain, T, q_ref=q_ref, check=True)
        old = ref.ik_one(chain, T, q_ref=q_ref, check=True)
        assert_identical(new, old)
        assert_same_variants(kinematics.variants(chain, new), ref.variants_one(chain, old))


def bumped_joints(robot, n: int, cases_seed: int, rng_seed: int):
    """``(chain, qq (8, 6), valid (8,), T, want)`` for the answers (the old code's, check=True)
    of :func:`cases`: the joints (zeros where a branch does not exist) with one random joint
    moved by 0, 1e-13, 1e-10, 3e-10, 1e-9 or 1e-6 rad, so that a guard's flags fall on both
    sides of its tolerances, and ``want`` the old guard's flags for them."""
    rng = np.random.default_rng(rng_seed)
    for chain, T, q_ref in cases(robot, n, cases_seed):
        sol = ref.ik_one(chain, T, q_ref=q_ref, check=True)
        q = np.where(sol.valid[:, None], sol.q, 0.0)
        for bump in (0.0, 1e-13, 1e-10, 3e-10, 1e-9, 1e-6):
            qq = q.copy()
            qq[rng.integers(0, 8), rng.integers(0, 6)] += bump
            yield chain, qq, sol.valid, T, ref.fk_check_single(chain, qq.reshape(-1).tolist(), sol.valid.tolist(), T.tolist())


@pytest.mark.parametrize("tool", [None, 137.5, 20.0, "tilted"])
@pytest.mark.parametrize("name", SPHERICAL)
def test_fk_guard_flags_are_the_old_flags(name, tool):
    """The scalar FK guard on joints moved off the solution by 0, 1e-13, 1e-10, 3e-10, 1e-9
    or 1e-6 rad (flags on both sides of the tolerance): the old guard's flags, for each tool."""
    from kinematics.fk import fk_check_single
    n = 0
    for chain, qq, valid, T, want in bumped_joints(tooled(load(name), tool), 80, 41, 4):
        got = fk_check_single(chain, qq.reshape(-1).tolist(), valid.tolist(), T.tolist())
        assert got == want
        n += not all(got)
    assert n > 0


@pytest.mark.parametrize("name", [n for n in SOLVABLE if n not in SPHERICAL])
def test_variants_of_other_classes_are_the_old_variants(name):
    robot = load(name)
    rng = np.random.default_rng(7)
    for T in kinematics.fk(robot, rng.uniform(robot.lower - 0.3, robot.upper + 0.3, (6, 6))):
        sol = kinematics.ik(robot, T, check=True)
        assert_same_variants(kinematics.variants(robot, sol), ref.variants_one(robot, sol))


def bad_poses(robot):
    T = kinematics.fk(robot, np.full(6, 0.2))
    out = []
    for i, j, v in ((0, 0, np.nan), (1, 3, np.inf), (2, 2, 1.1), (3, 0, 0.5), (3, 3, 2.0)):
        B = T.copy()
        B[i, j] = v
        out.append((B, None))
    out.append((T, np.zeros(5)))
    out.append((T, np.zeros((2, 6))))
    out.append((T, [0.0, 0.0, np.nan, 0.0, 0.0, 0.0]))
    return out


@pytest.mark.parametrize("name", SPHERICAL)
@pytest.mark.parametrize("check", [False, True])
def test_errors_are_the_old_errors(name, check):
    robot = load(name)
    for T, q_ref in bad_poses(robot):
        with pytest.raises(KinematicsError) as old:
            ref.ik_one(robot, T, q_ref=q_ref, check=check)
        with pytest.raises(KinematicsError) as new:
            kinematics.ik(robot, T, q_ref=q_ref, check=check)
        assert str(new.value) == str(old.value)


def test_the_cases_reach_the_repeat_test():
    """The exactly stretched arm gives repeats to drop: fewer variants than 1e-13 rad off it
    (abb_irb1200: 6 against 12), so the variants tests above cover the repeat test."""
    robot = load("abb_irb1200")
    counts = [len(ref.variants_one(chain, ref.ik_one(chain, T, q_ref=q_ref, check=True)))
              for chain, T, q_ref in cases(robot, 0, 3)[-6:]]
    assert counts[0] < counts[2]


@pytest.mark.parametrize("name", ["kuka_kr6_r700_sixx", "lai6r"])
def test_a_miss_is_invalidated_as_before(name):
    """A branch moved off its pose by 1e-6 rad: the new invalidation (from the guard's flags)
    and the old one (which ran the guard itself) give the same solution."""
    from kinematics.fk import fk_check_single
    from kinematics.ik import _invalidate_misses_single
    robot = load(name)
    T = kinematics.fk(robot, np.full(6, 0.4))
    for k in range(8):
        old = ref.ik_one(robot, T)
        if not old.valid[k]:
            continue
        q = old.q.copy()
        q[k, 4] += 1e-6
        old.q = q
        new = ref.ik_one(robot, T)
        new.q = q.copy()
        ok = fk_check_single(robot.chain, new.q.reshape(-1).tolist(), new.valid.tolist(), T.tolist())
        assert not ok[k]
        _invalidate_misses_single(new, ok)
        ref._invalidate_misses_single(robot.chain, old, T)
        assert_identical(new, old)
        assert not new.valid[k]


def old_expand(chain, q):
    """The old per-joint arithmetic of the single-pose variants (``_single_reference._variants_single``)."""
    import math
    from itertools import product
    lo, hi = ref._limit_lists(chain)
    choices = []
    for x, lj, hj in zip(q, lo, hi):
        m_lo = math.ceil((lj - x) / ref.TWO_PI)
        m_hi = math.floor((hj - x) / ref.TWO_PI)
        choices.append((x + ref.TWO_PI * m_lo,) if m_lo == m_hi else [x + ref.TWO_PI * m for m in range(m_lo, m_hi + 1)])
    return list(product(*choices))


@pytest.mark.parametrize("name", SOLVABLE)
def test_expansion_at_the_bounds_is_the_old_arithmetic(name):
    """The generated expansion (its shortcut m = 0 inside [max(lo, hi - W), min(hi, lo + W)])
    against the old quotients for each joint at its limits, 2 pi inside them, at the shortcut's
    ends and around all of these by 1e-12 .. 1e-5 rad, also -0.0: the same variants, bit for bit."""
    import math
    from kinematics.variants import _ONE_TURN, _expand_fn
    chain = load(name).chain
    expand = _expand_fn(chain)
    lo, hi = ref._limit_lists(chain)
    rng = np.random.default_rng(5)
    for j in range(6):
        edges = [lo[j], hi[j], lo[j] + 2 * math.pi, hi[j] - 2 * math.pi, max(lo[j], hi[j] - _ONE_TURN),
                 min(hi[j], lo[j] + _ONE_TURN), 0.0, -0.0, math.pi, -math.pi]
        xs = [e + s * d for e in edges for d in (0.0, 1e-12, 1e-9, 1e-7, 1e-5) for s in (1.0, -1.0)] + [-0.0]
        for x in xs:
            q = rng.uniform(chain.lower, chain.upper).tolist()
            q[j] = x
            new, old = expand(*q), old_expand(chain, q)
            assert np.asarray(new).tobytes() == np.asarray(old).tobytes() and len(new) == len(old), (j, x)


def test_one_pose_constructor_is_init():
    """``IKSolution.one_pose`` gives the object ``IKSolution(shape=(), ...)`` gives: the same
    attributes (names and values), so every property reads the same."""
    from kinematics.solution import IKSolution
    robot = load("lai6r")
    args = dict(chain=robot.chain, q=np.zeros((8, 6)), valid=np.ones(8, bool), within=np.ones(8, bool), status=np.int64(0),
                excess=np.float64(-0.1), deficit=np.float64(-0.2), sin5=([0.5] * 4, (2, 2, 1)), elbow=([0.3] * 2, (1, 2, 1)),
                shoulder=(0.2, (1, 1, 1)), wsing=([False] * 4, (2, 2, 1)), ssing=(False, (1, 1, 1)))
    a, b = IKSolution.one_pose(**args), IKSolution(shape=(), **args)
    assert type(a) is type(b) and a.__dict__.keys() == b.__dict__.keys()
    assert all(a.__dict__[k] is b.__dict__[k] or a.__dict__[k] == b.__dict__[k] for k in a.__dict__)
    assert a.labels is b.labels and a.K == b.K and a.fixed_slots == b.fixed_slots


def test_constants_are_kept_by_the_chains_numbers():
    """A new chain with the same numbers (the service's ``with_tool`` per request) gets the
    constants derived for the first one; another tool gets its own; the answers are the old ones."""
    from kinematics.codegen import chain_key
    from kinematics.fk import scalar_constants
    from kinematics.solvers.spherical import _constants
    robot = load("kuka_kr6_r700_sixx")
    a, b, c = robot.with_tool(tool_length_mm=50.0), robot.with_tool(tool_length_mm=50.0), robot.with_tool(tool_length_mm=60.0)
    assert a.chain is not b.chain and chain_key(a.chain) == chain_key(b.chain) != chain_key(c.chain)
    assert _constants(a.chain) is _constants(b.chain) and _constants(a.chain) is not _constants(c.chain)
    assert scalar_constants(a.chain) is scalar_constants(b.chain) and scalar_constants(c.chain) != scalar_constants(a.chain)
    T = kinematics.fk(c, np.full(6, 0.3))
    for r in (a, b, c):
        new = kinematics.ik(r, T, check=True)
        old = ref.ik_one(r, T, check=True)
        assert_identical(new, old)
        assert_same_variants(kinematics.variants(r, new), ref.variants_one(r, old))
