"""The configuration data of many joint vectors at once (``Dialect.configurations``, what the
parse-back's controller model asks for every IK solution and 2*pi turn of a Cartesian target)
against the data of each vector alone (``Dialect.configuration``, what the writers write), on
every library robot each dialect programs, at random joints and at the boundaries of the
definitions (multiples of 90 and 180 deg, A5 at 0); and the two premises: a batch of link frames
is each vector's own frames bit for bit, and ``cross3`` is ``numpy.cross``."""

import numpy as np
import pytest

import kinematics
import robots
from kinematics.ik import solver_class
from planner.post import DIALECTS, Dialect, PostError, get_dialect
from planner.post._vec import cross3

CONFIGURED = [d for d in DIALECTS if type(get_dialect(d)).configuration is not Dialect.configuration]


def _joints(rng, n=200):
    Q = rng.uniform(-2 * np.pi, 2 * np.pi, (n, 6))
    k = rng.integers(-8, 9, (n // 2, 6)) * (np.pi / 4)              # multiples of 45 deg (90, 180 among them)
    Q[: n // 2] = np.where(rng.random((n // 2, 6)) < 0.5, k, Q[: n // 2])
    Q[::7, 4] = 0.0                                                  # A5 at 0 (the wrist singularity)
    Q[1::7, 4] = rng.choice([-1e-9, 1e-9], size=len(Q[1::7]))
    return Q


@pytest.mark.parametrize("name", CONFIGURED)
def test_configurations_are_each_vectors_configuration(name):
    d = get_dialect(name)
    rng = np.random.default_rng(sum(map(ord, name)))
    checked = 0
    for robot_name in robots.names():
        robot = robots.load(robot_name)
        if not d.programs(solver_class(robot) or ""):
            continue
        Q = _joints(rng)
        try:
            one = [d.configuration(robot, q) for q in Q]
        except PostError:            # a robot whose geometry the definition excludes (Fanuc's flip): the batch too
            with pytest.raises(PostError):
                d.configurations(robot, Q)
            continue
        assert d.configurations(robot, Q) == one, robot_name
        checked += 1
    assert checked >= 2


@pytest.mark.parametrize("name", CONFIGURED)
def test_a_non_finite_row_is_the_same_error(name):
    d = get_dialect(name)
    robot = next(robots.load(n) for n in robots.names() if d.programs(solver_class(robots.load(n)) or ""))
    Q = np.zeros((3, 6))
    Q[1, 2] = np.nan
    try:
        [d.configuration(robot, q) for q in Q]
    except Exception as e:            # noqa: BLE001  (whatever the definition raises, the batch raises)
        with pytest.raises(type(e), match=None):
            d.configurations(robot, Q)
    else:
        assert d.configurations(robot, Q) == [d.configuration(robot, q) for q in Q]


def test_a_batch_of_link_frames_is_each_vectors_frames():
    rng = np.random.default_rng(11)
    for robot_name in robots.names():
        robot = robots.load(robot_name)
        Q = _joints(rng, 100)
        F = kinematics.fk_frames(robot, Q)
        assert all(np.array_equal(F[k], kinematics.fk_frames(robot, Q[k])) for k in range(len(Q))), robot_name


def test_cross3_is_numpy_cross():
    rng = np.random.default_rng(12)
    A = rng.normal(size=(5000, 3)) * 10.0 ** rng.integers(-8, 8, (5000, 1))
    B = rng.normal(size=(5000, 3))
    assert all(np.array_equal(np.cross(a, b), cross3(a, b)) for a, b in zip(A, B))
