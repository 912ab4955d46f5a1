"""A NaN between samples fails the verifier (the last guard before the program): a linear
move's joint path that is undefined between two samples (its position, velocity, acceleration
or jerk), a constant-jerk phase with a NaN extreme, the smooth law's re-sampled points, a NaN
at a waypoint's sample. Before, every such comparison (``x > limit``) was false for NaN and the
trajectory passed with the samples themselves all finite. Each case raises the check's own
message, with the compiled kernels off and on."""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pytest

from test_linear import _kuka_lines, _verify
from planner.pipeline import linear_paths, plan, run_selection, time_selection
from planner.timing import TrajectoryViolation, verify
from planner.timing.limits import move_limits
from planner.timing.trajectory import PhaseSegment

import planner.timing.trajectory as TR
import planner.timing.verify  # noqa: F401  (the module: the package exports the function of the same name)

V = sys.modules["planner.timing.verify"]


class _NanBetween:
    """A segment that evaluates as ``inner`` except one point of its fine re-sampling (not a
    sample: those are already in the trajectory), where ``field`` (0 q, 1 qd, 2 qdd, 3 jerk) of
    joint 3 is NaN."""

    def __init__(self, inner, field: int):
        self.inner, self.field = inner, field

    def evaluate(self, tau):
        out = [None if x is None else np.array(x, copy=True) for x in self.inner.evaluate(tau)]
        if len(tau) > 20:
            out[self.field][len(tau) // 2 + 1, 2] = np.nan
        return tuple(out)

    def __getattr__(self, name):
        return getattr(self.inner, name)


@pytest.fixture(scope="module")
def line_plan():
    return plan(_kuka_lines())


@pytest.mark.parametrize("accel", [False, True])
@pytest.mark.parametrize("field, check", [(0, "position between samples: A3 reaches nan deg"),
                                          (1, "velocity between samples: A3 nan deg/s"),
                                          (2, "acceleration between samples: A3 nan deg/s\\^2"),
                                          (3, "jerk between samples: A3 nan deg/s\\^3")])
def test_a_linear_moves_path_undefined_between_samples_fails(line_plan, kernels, accel, field, check):
    traj = line_plan.trajectory
    kernels(accel)
    assert isinstance(_verify(line_plan, traj), dict)           # as planned: accepted
    segs = list(traj.segments)
    segs[1] = _NanBetween(segs[1], field)
    with pytest.raises(TrajectoryViolation, match=check + r".*move into waypoints\[1\]"):
        _verify(line_plan, dataclasses.replace(traj, segments=segs))


@pytest.mark.parametrize("name", ["p", "v", "a", "j"])
def test_a_phase_with_a_nan_extreme_fails_move_by_move(name):
    """The loop's check between samples (what runs when the batched checks hand over) on a
    constant-jerk segment whose phase data hold a NaN: its analytic extremes are NaN."""
    from robots import load
    r = load("kuka_kr6_r700_sixx")
    lim = move_limits(r, 50.0)
    t = np.tile([0.1, 0.1, 0.0, 0.0, 0.0, 0.1, 0.1], (6, 1))
    j = np.tile([1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0], (6, 1))
    p, v, a = np.zeros((6, 8)), np.zeros((6, 8)), np.zeros((6, 8))
    seg = PhaseSegment(0.4, t, p, v, a, j)
    V._between_samples(r, seg, lim, 0.0, 0, True, 0.004, None, {})     # finite: passes
    bad = {"p": p, "v": v, "a": a, "j": j}
    bad[name] = bad[name].copy()
    bad[name][2, 1] = np.nan
    seg = PhaseSegment(0.4, t, bad["p"], bad["v"], bad["a"], bad["j"])
    with pytest.raises(TrajectoryViolation, match=r"between samples: A3 .*nan"):
        V._between_samples(r, seg, lim, 0.0, 0, True, 0.004, None, {})


def test_the_smooth_laws_resampled_points_with_a_nan_fail(monkeypatch):
    from planner.job import parse_job
    job = parse_job({"name": "s", "robot": "kuka_kr6_r700_sixx", "tool": {"length_mm": 100},
                     "waypoints": [{"xyz_mm": [450, -200, 400], "rpy_deg": [0, 180, 0]},
                                   {"xyz_mm": [450, 200, 450], "rpy_deg": [0, 170, 20]},
                                   {"xyz_mm": [350, 100, 350], "rpy_deg": [10, 180, 0]}]})
    rep = run_selection(job)
    traj = time_selection(rep, mode="smooth")
    q_path = np.vstack([rep.q_start, rep.selection.q])
    W = len(q_path) - 1       # what the smooth law verifies with (planner.timing.time_path)
    args = (rep.robot, traj, q_path, np.full(W, min(w.fj for w in rep.job.waypoints)), np.full(W, 100))
    assert isinstance(verify(*args), dict)
    orig = TR.const_accel_eval

    def nan_between(out, ts):
        q, qd, qdd = (np.array(x, copy=True) for x in orig(out, ts))
        if len(ts) > 20:                            # the re-sampling, not a sample
            qd[len(ts) // 2 + 1, 2] = np.nan
        return q, qd, qdd
    monkeypatch.setattr(TR, "const_accel_eval", nan_between)
    monkeypatch.setattr(V, "const_accel_eval", nan_between)
    with pytest.raises(TrajectoryViolation, match=r"velocity between samples: A3 nan deg/s"):
        verify(*args)


@pytest.mark.parametrize("accel", [False, True])
def test_a_nan_at_a_waypoints_sample_fails(line_plan, kernels, accel):
    """A waypoint's reach check with a NaN on its sample: the sample checks see it first; the
    reach comparison itself fails on NaN too (tested on its own by giving the path a NaN)."""
    traj = line_plan.trajectory
    rep = line_plan.selection
    kernels(accel)
    q_path = np.vstack([rep.q_start, rep.selection.q])
    q_path[1, 4] = np.nan
    with pytest.raises(TrajectoryViolation, match=r"waypoint: waypoints\[0\] missed by nan rad on A5"):
        verify(rep.robot, traj, q_path, [50.0, 100.0], [0, 0], lines=linear_paths(rep, {1: 200.0}))


@pytest.mark.parametrize("accel", [False, True])
def test_the_batched_extremes_fail_a_nan_phase_position(kernels, accel):
    """A NaN boundary position of a phase that holds no sample fails the batched extremes (numpy
    and compiled alike); np.nanmin passed over it before."""
    from planner.timing.trajectory import PhaseStack
    t = np.tile([0.1, 0.1, 0.0, 0.0, 0.0, 0.1, 0.1], (6, 1))
    j = np.tile([1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0], (6, 1))
    p = np.zeros((6, 8))
    big, low, up = np.full((1, 6), 1e9), np.full(6, -1.0), np.full(6, 1.0)
    kernels(accel)
    assert V._extrema_pass(PhaseStack([PhaseSegment(0.4, t, p, p, p, j)]), low, up, big, big, big)
    p = p.copy()
    p[4, 3] = np.nan
    assert not V._extrema_pass(PhaseStack([PhaseSegment(0.4, t, p, np.zeros((6, 8)), np.zeros((6, 8)), j)]),
                               low, up, big, big, big)
