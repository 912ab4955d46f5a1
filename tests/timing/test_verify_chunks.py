"""The verifier in bounded memory (issue 17): each move's sample range found without a
(samples,) array, the sample indices gathered chunk by chunk, the constant-jerk extremes
bounded a few hundred segments at a time. Each piece is held to the whole-array computation it
replaces (on random inputs and on planned trajectories), and the verifier's answer (its margins,
or its error) to itself at other chunk sizes."""

import dataclasses
import sys

import numpy as np
import pytest

from conftest import load
from planner.timing import TrajectoryViolation, time_path, verify

import planner.timing.verify  # noqa: F401  (the module: the package exports the function of the same name)

V = sys.modules["planner.timing.verify"]


def bounds_by_owner(t, starts, W):
    """The bounds as the verifier found them before: every sample's move (the last started at or
    before it, clipped to the moves), then where each move's run of samples begins."""
    seg_of = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, W - 1)
    return np.searchsorted(seg_of, np.arange(W + 1))


def test_move_bounds_equal_the_owner_of_every_sample():
    rng = np.random.default_rng(3)
    for _ in range(400):
        n, W = int(rng.integers(1, 60)), int(rng.integers(1, 12))
        t = np.cumsum(rng.uniform(0.001, 0.01, n)) - 0.001 * rng.integers(0, 2)
        d = rng.uniform(0, 0.05, W) * (rng.random(W) > 0.3)         # zero-length moves too
        starts = np.concatenate([[0.0], np.cumsum(d)])
        starts[-1] = max(starts[-1], t[-1]) if rng.random() < 0.5 else starts[-1]
        k = int(rng.integers(0, n))
        if rng.random() < 0.3 and W > 1:                             # a start exactly on a sample
            starts[1 + int(rng.integers(0, W - 1))] = t[k]
            starts[:-1] = np.sort(starts[:-1])
            starts[-1] = max(starts[-1], starts[-2])
        assert np.array_equal(V.move_bounds(t, starts, W), bounds_by_owner(t, starts, W))


def _plans():
    from bench_timing import grid_job

    from planner.job import parse_job
    from planner.pipeline import run_selection, time_selection
    out = []
    for job in (parse_job(grid_job(150)),):
        rep = run_selection(job)
        traj = time_selection(rep)
        q_path = np.vstack([rep.q_start, rep.selection.q])
        fj = np.array([w.fj for w in rep.job.waypoints], float)
        out.append((rep.robot, traj, q_path, fj, np.array(traj.pl)))
    r = load("kuka_kr6_r700_sixx")
    rng = np.random.default_rng(4)
    qp = np.clip(np.cumsum(rng.normal(0, 0.3, (30, 6)), axis=0) + r.home, r.lower * 0.9, r.upper * 0.9)
    qp[7] = qp[6]                                                    # a move of zero length
    f, p = rng.uniform(30, 100, 29), rng.choice([0, 10, 50, 100], 29)
    tr = time_path(r, qp, f, p)
    out.append((r, tr, qp, f, np.array(tr.pl)))
    return out


@pytest.fixture(scope="module")
def plans():
    return _plans()


def test_move_bounds_of_planned_trajectories(plans):
    for _, traj, *_ in plans:
        W = len(traj.segments)
        starts = np.concatenate([traj.segment_start, [traj.t[-1]]])
        assert np.array_equal(V.move_bounds(traj.t, starts, W), bounds_by_owner(traj.t, starts, W))


def test_range_chunks_are_the_ranges_in_pieces():
    rng = np.random.default_rng(8)
    for _ in range(300):
        m = int(rng.integers(0, 15))
        lo = rng.integers(0, 50, m)
        hi = lo + rng.integers(-3, 20, m)                            # empty and inverted slices too
        idx, owner = V._ranges(lo, hi)
        size = int(rng.choice([1, 2, 5, 16, 1000]))
        parts = list(V._range_chunks(lo, hi, size))
        assert all(len(a) == size for a, _ in parts[:-1]) and all(len(a) == len(b) for a, b in parts)
        got_i = np.concatenate([a for a, _ in parts]) if parts else np.zeros(0, dtype=int)
        got_o = np.concatenate([b for _, b in parts]) if parts else np.zeros(0, dtype=int)
        assert np.array_equal(got_i, idx) and np.array_equal(got_o, owner)
        # by hand: slice i contributes lo[i] .. hi[i] - 1, owned by i
        want = [(x, i) for i in range(m) for x in range(lo[i], hi[i])]
        assert [(int(a), int(b)) for a, b in zip(got_i, got_o)] == want


@pytest.mark.parametrize("check_chunk, extrema_chunk", [(1, 1), (7, 3), (333, 5), (V.CHECK_CHUNK, V.EXTREMA_CHUNK),
                                                        (1 << 20, 1 << 12)])
def test_the_verifier_does_not_depend_on_its_chunks(plans, monkeypatch, check_chunk, extrema_chunk):
    ref = [verify(r, tr, qp, f, p) for r, tr, qp, f, p in plans]
    monkeypatch.setattr(V, "CHECK_CHUNK", check_chunk)
    monkeypatch.setattr(V, "EXTREMA_CHUNK", extrema_chunk)
    for (r, tr, qp, f, p), want in zip(plans, ref):
        assert verify(r, tr, qp, f, p) == want
    # and a violation is found, with the same message, whatever the chunks
    r, tr, qp, f, p = plans[-1]
    qd = tr.qd.copy()
    qd[len(qd) // 2, 2] = 3.0 * r.max_vel[2]
    bad = dataclasses.replace(tr, qd=qd)
    with pytest.raises(TrajectoryViolation) as got:
        verify(r, bad, qp, f, p)
    monkeypatch.undo()
    with pytest.raises(TrajectoryViolation) as exp:
        verify(r, bad, qp, f, p)
    assert str(got.value) == str(exp.value) and got.value.move == exp.value.move
