"""The DP's compiled kernels (kinematics.accel: ``minplus``, ``pairwise``) against the numpy paths
they replace and against the reference recursion (scipy's cdist, one rung at a time): the same
bits, ties, infinities and NaN included."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from conftest import load
from kinematics import accel
from planner.selection.costs import pairwise
from planner.selection.select import select
from planner.selection.weights import PROFILES
from test_select_batched import ALL_TERMS, STEP, ladder, ref_select



def numpy_minplus(E, acc, nodes):
    """The numpy loop of select._recursion (add, first argmin, its value, plus the nodes)."""
    n, kb, ka = E.shape
    arg = np.empty((n, kb), np.intp)
    accs = np.empty((n, kb))
    for k in range(n):
        S = E[k] + acc
        arg[k] = S.argmin(axis=1)
        accs[k] = S[np.arange(kb), arg[k]]
        if nodes is not None:
            accs[k] += nodes[k]
        acc = accs[k]
    return arg, accs


@pytest.mark.parametrize("case", ["ties", "random", "inf", "nan", "one"])
@pytest.mark.parametrize("with_nodes", [False, True])
def test_minplus_kernel_equals_the_numpy_loop(kernels, case, with_nodes):
    kernels(True)
    rng = np.random.default_rng(len(case) * 11 + with_nodes)
    n, kp = {"one": (1, 1)}.get(case, (37, 19))
    if case == "ties":                      # small integers: many exact ties, the first must win
        E = rng.integers(0, 3, (n, kp, kp)).astype(float)
    else:
        E = rng.uniform(0, 5, (n, kp, kp))
    if case == "inf":
        E[rng.random(E.shape) < 0.3] = np.inf
        E[3, :, :] = np.inf                  # a rung where every cost is infinite
    if case == "nan":
        E[rng.random(E.shape) < 0.02] = np.nan
    acc = rng.integers(0, 3, kp).astype(float) if case == "ties" else rng.uniform(0, 1, kp)
    nodes = rng.uniform(0, 2, (n, kp)) if with_nodes else None
    if with_nodes and case == "inf":
        nodes[:, -2:] = np.inf              # padded candidates, as the DP marks them
    want_arg, want_acc = numpy_minplus(E, acc.copy(), nodes)
    arg, accs = np.empty((n, kp), np.intp), np.empty((n, kp))
    acc_in = acc.copy()
    accel.kernel("minplus")(E, acc_in, nodes if with_nodes else accs, with_nodes, arg, accs)
    np.testing.assert_array_equal(arg, want_arg)
    assert accs.tobytes() == want_acc.tobytes()          # bit for bit (NaN and -0.0 alike)
    assert acc_in.tobytes() == acc.tobytes()             # its input is not written


@pytest.mark.parametrize("metric", ["cityblock", "chebyshev"])
def test_pairwise_kernel_equals_numpy_and_scipy(kernels, metric):
    """costs.pairwise with the kernel on against the same call with it off and against cdist:
    batches, a broadcast "from" side, short and long rows (both numpy layouts), NaN."""
    rng = np.random.default_rng(3)
    for B, Kb, Ka, Ba in [(9, 16, 11, 9), (9, 16, 11, 1), (3, 64, 64, 3), (2, 1, 300, 2), (1, 40, 1, 1)]:
        XB, XA = rng.uniform(-7, 7, (B, Kb, 6)), rng.uniform(-7, 7, (Ba, Ka, 6))
        XB[0, 0, 2] = np.nan
        XA[-1, -1, 4] = np.nan             # (a NaN on either side propagates, in any coordinate)
        kernels(False)
        want = pairwise(XB, XA, metric)
        kernels(True)
        got = pairwise(XB, XA, metric)
        out = np.full((B, Kb, Ka), 7.0)
        assert pairwise(XB, XA, metric, out) is out
        assert got.tobytes() == want.tobytes() and out.tobytes() == want.tobytes()
        for k in range(B):                  # (cdist's chebyshev drops a NaN: its row and column are left out)
            r0 = 1 if k == 0 else 0
            ka = XA[k if Ba > 1 else 0]
            c1 = Ka - 1 if (Ba == 1 or k == B - 1) else Ka
            np.testing.assert_array_equal(got[k, r0:, :c1], cdist(XB[k, r0:], ka[:c1], metric))
        assert np.isnan(got[0, 0]).all()
        assert np.isnan(got[-1, :, -1]).all()


@pytest.mark.parametrize("profile", ["uniform", "paper", "time", "singularity-averse", "all", "step"])
@pytest.mark.parametrize("sizes", ["equal", "mixed", "large"])
def test_select_with_kernels_equals_numpy_and_the_reference(kernels, profile, sizes):
    """select() with the kernels on: the reference recursion's path and cost, and the very
    Selection of the numpy path (cost, breakdown, joints), with and without ``Candidates.flat``."""
    robot = load("kuka_kr6_r700_sixx", 0.0)
    p = {"all": ALL_TERMS, "step": STEP}.get(profile) or PROFILES[profile]
    rng = np.random.default_rng(len(profile) * 13 + len(sizes))
    K = {"equal": [16] * 300, "mixed": list(rng.integers(1, 40, 300)), "large": [3, 300, 2, 260, 290, 1, 270]}[sizes]
    cands = ladder(robot, K, seed=len(profile) * 2 + len(sizes))
    fj = rng.uniform(10, 100, len(K))
    kernels(False)
    plain = select(robot, cands, p, robot.home, fj)
    ref = ref_select(robot, cands, p, robot.home, fj)
    kernels(True)
    fast = select(robot, cands, p, robot.home, fj)
    _ = cands.flat
    fast_flat = select(robot, cands, p, robot.home, fj)
    for got in (fast, fast_flat):
        assert got.status == plain.status and got.failed == plain.failed
        if isinstance(ref[0], str):
            assert got.status == "infeasible" and got.failed[0][0] == ref[1]
            continue
        np.testing.assert_array_equal(got.index, ref[0])
        assert got.cost == ref[1] == plain.cost
        assert got.breakdown == plain.breakdown
        assert got.q.tobytes() == plain.q.tobytes()
