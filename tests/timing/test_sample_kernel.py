"""The compiled ptp sampler (planner/timing/_sample_jit.py, on with kinematics.accel) against
PhaseStack.evaluate_sorted's numpy path: the same q, qd, qdd and jerk bit for bit, on the stacks
real plans build (views of a ptp batch, padded segments of several phase counts), at samples
on phase ends, inside phases, past a joint's end and beyond the segment (clipped)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bench_timing import grid_job
from planner.job import load_job, parse_job
from planner.pipeline import plan
from planner.timing.trajectory import PhaseSegment, PhaseStack

from conftest import NUMPY_TRIG_IS_LIBM, ROOT, without_kernel



def sample_points(stack, rng):
    """Sorted (segment, local time): every phase end of every joint, those +- 1 ulp, random
    times, 0, the duration and beyond it."""
    seg, tau = [], []
    for k in range(len(stack.duration)):
        ends = np.unique(stack.starts[k].reshape(-1))
        pts = np.concatenate([ends, np.nextafter(ends, -np.inf), np.nextafter(ends, np.inf),
                              rng.uniform(0, stack.duration[k], 20), [0.0, stack.duration[k], stack.duration[k] * 1.5]])
        pts = np.sort(pts[pts >= 0.0])
        seg += [k] * len(pts)
        tau += pts.tolist()
    return np.array(seg), np.array(tau)


@pytest.mark.parametrize("job", ["paper", "grid"])
def test_compiled_sampler_equals_numpy(kernels, job):
    j = load_job(str(ROOT / "experiments/jobs/paper_box.toml")) if job == "paper" else parse_job(grid_job(300))
    kernels(False)
    p = plan(j)
    segs = [s for s in p.trajectory.segments if hasattr(s, "t")]
    rng = np.random.default_rng(3)
    stacks = [PhaseStack(segs)]                              # views of the ptp batch
    copies = [dataclasses.replace(s) for s in segs[::3]]    # own arrays: the stacking path
    stacks.append(PhaseStack(copies))
    mixed = [s if k % 2 else PhaseSegment(s.duration, s.t[:, :4].copy(), s.p[:, :5].copy(), s.v[:, :5].copy(),
                                          s.a[:, :5].copy(), s.j[:, :4].copy())
             for k, s in enumerate(copies)]                  # phase counts 7 and 4: the padded path
    stacks.append(PhaseStack(mixed))
    assert stacks[2].P == 7 and (stacks[2].count == 4).any()
    for stack in stacks:
        seg, tau = sample_points(stack, rng)
        kernels(False)
        want = stack.evaluate_sorted(seg, tau)
        kernels(True)
        got = stack.evaluate_sorted(seg, tau)
        out = tuple(np.full((len(tau), stack.n), 7.0) for _ in range(4))
        stack.evaluate_sorted(seg, tau, out=out)
        for w, g, o in zip(want, got, out):
            assert w.tobytes() == g.tobytes() == o.tobytes()


def test_plans_sample_the_same_with_the_kernels(kernels, monkeypatch):
    j = parse_job(grid_job(400))
    kernels(False)
    a = plan(j).trajectory
    kernels(True)
    if not NUMPY_TRIG_IS_LIBM:      # the IK's angles would be a few ulp off (tests/kinematics/test_spherical_kernel.py)
        without_kernel(monkeypatch, "spherical_ik")
    b = plan(j).trajectory
    for f in ("t", "q", "qd", "qdd", "jerk"):
        assert getattr(a, f).tobytes() == getattr(b, f).tobytes(), f
