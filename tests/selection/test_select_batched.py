"""The batched selection DP (issue 17) against the recursion before it, written out here.

The reference below is the recursion of ``planner/selection/select.py`` before issue 17: one
move at a time, each term's (Kb, Ka) matrix computed from its formula with scipy's ``cdist``
(the distances it used then), summed in the order of the cost breakdown, plus the previous
costs, then min/argmin per row and the node terms. The batched DP must choose the same indices
with the same cost on random ladders of mixed rung sizes (batches with padding, back-pointers of
uint8 and uint16), with and without ``edge_extra`` and hard constraints.
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.distance import cdist

from conftest import load
from kinematics.labels import BRANCH_LABELS
from planner.selection import candidates as C
from planner.selection.costs import EDGE_TERMS, Scratch, Side, pairwise
from planner.selection.select import make_context, select, start_side
from planner.selection.weights import PROFILES, Profile

ALL_TERMS = Profile("all", joint_weights=(3, 2.5, 2, 1, 0.5, 0.25), time=2.0, wrist=1.0, wrist_threshold_deg=40,
                    wrist_cross=0.7, shoulder=1.0, shoulder_threshold_mm=300, elbow=1.0, elbow_threshold=0.5,
                    limit=1.0, limit_threshold_deg=60, config_change=0.3)
STEP = Profile("step", max_step_deg=(150.0,) * 6, wrist=1.0)


def ladder(robot, sizes, seed):
    rng = np.random.default_rng(seed)
    rungs = []
    for K in sizes:
        m = rng.uniform(0.05, 1.0, (4, K))
        rungs.append(C.Rung(q=rng.uniform(robot.lower, robot.upper, (K, 6)), branch=rng.integers(0, 8, K),
                            sample=np.zeros(K, dtype=int), sin_theta5=m[0], shoulder_m=m[1], elbow=m[2],
                            limit_margin=m[3], T_base_tcp=np.zeros((1, 4, 4))))
    return C.Candidates(rungs=rungs)


# ----------------------------------------------------------------------------- the reference
def _hinge(x, thr):
    return np.square(np.clip(1.0 - x / thr, 0.0, None))


def ref_node(p, r):
    out = np.zeros(len(r.q))
    for w, x, thr in ((p.wrist, r.sin_theta5, math.sin(math.radians(p.wrist_threshold_deg))),
                      (p.shoulder, r.shoulder_m, p.shoulder_threshold_mm / 1000.0),
                      (p.elbow, r.elbow, p.elbow_threshold),
                      (p.limit, r.limit_margin, math.radians(p.limit_threshold_deg))):
        if w > 0:
            out = out + w * _hinge(x, thr)
    return out


def ref_edges(robot, p, fj, i, a, b):
    """The (Kb, Ka) edge terms of move i, in breakdown order, from their formulas."""
    mats = []
    if p.motion > 0:
        w = p.motion * np.asarray(p.joint_weights)
        mats.append(cdist(b.q * w, a.q * w, "cityblock"))
    if p.time > 0:
        s = 1.0 / (np.asarray(robot.max_vel) * (fj[i] / 100.0))
        mats.append(p.time * cdist(b.q * s, a.q * s, "chebyshev"))
    if p.wrist_cross > 0:
        off, sgn = float(robot.chain.theta_offset[4]), float(robot.chain.joint_map[4, 4])
        xa, xb = (off + sgn * a.q[:, 4]) / math.pi, (off + sgn * b.q[:, 4]) / math.pi
        mats.append(p.wrist_cross * ((np.maximum.outer(np.ceil(xb), np.ceil(xa))
                                      - np.minimum.outer(np.floor(xb), np.floor(xa))) >= 2.0))
    if p.config_change > 0:
        diff = np.array([[sum(x != y for x, y in zip(BRANCH_LABELS[k], BRANCH_LABELS[m])) for m in range(8)]
                         for k in range(8)], dtype=float)
        mats.append(p.config_change * diff[b.branch][:, a.branch])
    if p.max_step_deg is not None:
        s = 1.0 / np.radians(p.max_step_deg)
        mats.append(np.where(cdist(b.q * s, a.q * s, "chebyshev") > 1.0, np.inf, 0.0))
    return mats


def ref_select(robot, cands, p, q_start, fj, edge_extra=None):
    """(index, cost) or ("infeasible", rung): the per-move Viterbi recursion before issue 17."""
    prev = start_side(robot, np.asarray(q_start, dtype=float))
    acc = np.zeros(1)
    back = []
    hard = p.max_step_deg is not None or edge_extra is not None
    for i, r in enumerate(cands.rungs):
        mats = ref_edges(robot, p, fj, i, prev, r)
        if edge_extra is not None:
            ex = edge_extra(i, prev, r)
            if ex is not None:
                mats += list(ex.values()) if isinstance(ex, dict) else [ex]
        total = sum(mats) + acc
        a = np.argmin(total, axis=1)
        acc = total[np.arange(len(a)), a] + ref_node(p, r)
        back.append(a)
        prev = r
        if hard and not np.isfinite(acc).any():
            return "infeasible", i
    idx = [int(np.argmin(acc))]
    for i in range(len(cands.rungs) - 1, 0, -1):
        idx.append(int(back[i][idx[-1]]))
    return np.array(idx[::-1]), float(acc[idx[0]])


# ----------------------------------------------------------------------------- the tests
@pytest.mark.parametrize("metric", ["cityblock", "chebyshev"])
def test_pairwise_equals_scipy_cdist(metric):
    """costs.pairwise against scipy's cdist: one pair of sides, and batches of moves (leading
    dimensions, broadcast ones too); the same numbers bit for bit (the docstring's claim; the
    issue asks 1e-12)."""
    rng = np.random.default_rng(7)
    for Kb, Ka in [(1, 1), (1, 40), (17, 33), (64, 64), (300, 5)]:
        xb, xa = rng.uniform(-7, 7, (Kb, 6)), rng.uniform(-7, 7, (Ka, 6))
        np.testing.assert_array_equal(pairwise(xb, xa, metric), cdist(xb, xa, metric))
    XB, XA = rng.uniform(-7, 7, (9, 16, 6)), rng.uniform(-7, 7, (9, 11, 6))
    got = pairwise(XB, XA, metric)
    assert got.shape == (9, 16, 11)
    for k in range(9):
        np.testing.assert_array_equal(got[k], cdist(XB[k], XA[k], metric))
    got = pairwise(XB, XA[:1], metric)                       # one "from" side for every batch entry
    for k in range(9):
        np.testing.assert_allclose(got[k], cdist(XB[k], XA[0], metric), rtol=1e-12, atol=1e-12)


def test_pairwise_into_reused_buffers_equals_scipy_cdist():
    """costs.pairwise writing into ``out`` with one Scratch lending its temporaries across calls
    of changing shapes (both layouts: short rows batch-innermost, long rows by matrix products;
    buffers grown and shrunk, stale contents from the previous call): cdist's numbers bit for bit."""
    rng = np.random.default_rng(23)
    work = Scratch()
    shapes = [(16, 64, 64), (3, 5, 7), (16, 16, 16), (1, 200, 150), (40, 31, 31), (2, 64, 64), (7, 1, 32)]
    for metric in ("cityblock", "chebyshev"):
        for B, Kb, Ka in shapes + shapes[::-1]:
            XB, XA = rng.uniform(-7, 7, (B, Kb, 6)), rng.uniform(-7, 7, (B, Ka, 6))
            out = work.take("E", (B, Kb, Ka))
            out.fill(np.nan)                                   # nothing of it may survive
            got = pairwise(XB, XA, metric, out, work)
            assert got is out
            for k in range(B):
                np.testing.assert_array_equal(got[k], cdist(XB[k], XA[k], metric))


@pytest.mark.parametrize("name", [n for n, _, _ in EDGE_TERMS])
def test_edge_terms_into_buffers_equal_the_terms_alone(name):
    """Every edge term given ``out`` and ``work`` (what the DP passes): the same numbers as the
    term allocating its own result, on random batched sides, a buffer reused across calls."""
    robot = load("lai6r", 0.0)
    f = dict((n, fn) for n, fn, _ in EDGE_TERMS)[name]
    ctx = make_context(robot, ALL_TERMS if name != "max_step" else STEP, np.random.default_rng(3).uniform(10, 100, 50))
    rng = np.random.default_rng(31)
    work = Scratch()
    for B, Kb, Ka in [(8, 64, 64), (4, 20, 9), (1, 300, 40), (16, 33, 33)]:
        def side(K):
            m = rng.uniform(0.05, 1.0, (4, B, K))
            return Side(q=rng.uniform(robot.lower, robot.upper, (B, K, 6)), branch=rng.integers(0, 8, (B, K)),
                        sin_theta5=m[0], shoulder_m=m[1], elbow=m[2], limit_margin=m[3])
        a, b = side(Ka), side(Kb)
        moves = rng.integers(0, 50, B)
        want = np.asarray(f(ctx, a, b, moves), dtype=float)
        out = work.take("E", (B, Kb, Ka))
        out.fill(np.nan)
        got = f(ctx, a, b, moves, out=out, work=work)
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("profile", ["uniform", "paper", "time", "singularity-averse", "all", "step"])
@pytest.mark.parametrize("sizes", ["equal", "mixed", "large"])
def test_batched_dp_equals_the_reference_recursion(profile, sizes):
    robot = load("kuka_kr6_r700_sixx", 0.0)
    p = {"all": ALL_TERMS, "step": STEP}.get(profile) or PROFILES[profile]
    rng = np.random.default_rng(len(profile) * 7 + len(sizes))
    K = {"equal": [16] * 300,
         "mixed": list(rng.integers(1, 40, 300)),                  # batches padded to their largest rung
         "large": [3, 300, 2, 260, 290, 1, 270]}[sizes]            # above 256: uint16 back-pointers
    cands = ladder(robot, K, seed=len(profile) + len(sizes))
    fj = rng.uniform(10, 100, len(K))
    q0 = robot.home
    sel = select(robot, cands, p, q0, fj)
    ref = ref_select(robot, cands, p, q0, fj)
    if isinstance(ref[0], str):
        assert sel.status == "infeasible" and sel.failed[0][0] == ref[1]
        return
    idx, cost = ref
    assert sel.status == "ok"
    np.testing.assert_array_equal(sel.index, idx)
    assert sel.cost == pytest.approx(cost, rel=1e-9)
    assert sel.cost == cost                                 # (the same sums in the same order)
    assert sum(sel.breakdown.values()) == pytest.approx(sel.cost, rel=1e-12)


@pytest.mark.parametrize("profile", ["uniform", "singularity-averse", "all", "step"])
@pytest.mark.parametrize("sizes", ["equal", "mixed", "large"])
def test_batched_dp_reading_candidates_flat_equals_the_reference(profile, sizes):
    """With ``Candidates.flat`` present (as build() leaves it), the recursion reads each batch
    from it (a view for equal rungs, one gather with short rungs padded by their last candidate)
    and the path from it: the same indices and cost as the reference, and the same Selection as
    without ``flat``."""
    robot = load("kuka_kr6_r700_sixx", 0.0)
    p = {"all": ALL_TERMS, "step": STEP}.get(profile) or PROFILES[profile]
    rng = np.random.default_rng(len(profile) * 3 + len(sizes))
    K = {"equal": [24] * 200, "mixed": list(rng.integers(1, 40, 250)), "large": [3, 300, 2, 260, 1, 270]}[sizes]
    plain = ladder(robot, K, seed=len(profile) * 5 + len(sizes))
    with_flat = C.Candidates(rungs=plain.rungs)
    _ = with_flat.flat                                        # computed once: the concatenation
    assert "flat" in with_flat.__dict__ and "flat" not in plain.__dict__
    fj = rng.uniform(10, 100, len(K))
    got = select(robot, with_flat, p, robot.home, fj)
    ref = ref_select(robot, plain, p, robot.home, fj)
    alone = select(robot, plain, p, robot.home, fj)
    if isinstance(ref[0], str):
        assert got.status == "infeasible" and got.failed == alone.failed and got.failed[0][0] == ref[1]
        return
    np.testing.assert_array_equal(got.index, ref[0])
    assert got.cost == ref[1]
    assert got.breakdown == alone.breakdown
    np.testing.assert_array_equal(got.q, alone.q)
    np.testing.assert_array_equal(got.motion_cost_per_joint, alone.motion_cost_per_joint)
    assert got.label_changes == alone.label_changes and got.warnings == alone.warnings


@pytest.mark.parametrize("block", [1 << 20, 50, 1])
def test_batched_dp_with_edge_extra_and_hard_constraints(block):
    """edge_extra terms ((Kb, Ka) and (Kb, 1), some inf) on mixed rungs: the same path as the
    reference; edge_extra is asked once per move in order, and never after the move where
    every cost became infinite (as before: its calls have side effects, e.g. movl reports)."""
    robot = load("lai6r", 0.0)
    rng = np.random.default_rng(5)
    K = list(rng.integers(1, 30, 40))
    cands = ladder(robot, K, seed=11)
    fj = np.full(len(K), 100.0)
    p = ALL_TERMS

    def make(dead_at=None):
        calls = []

        def extra(i, prev, rung):
            calls.append(i)
            r = np.random.default_rng(i)
            if i == dead_at:
                return {"movl": np.full((len(rung.q), len(prev.q)), np.inf)}
            if i % 3 == 0:
                return None
            m = r.uniform(0, 0.5, (len(rung.q), len(prev.q)))
            m[r.random(m.shape) < 0.3] = np.inf                  # refused moves
            col = r.uniform(0, 0.2, (len(rung.q), 1))
            return m if i % 3 == 1 else {"movl": m, "clearance": col}
        return extra, calls

    extra, calls = make()
    ref = ref_select(robot, cands, p, robot.home, fj, extra)
    calls.clear()
    sel = select(robot, cands, p, robot.home, fj, extra, block=block)
    if isinstance(ref[0], str):
        assert sel.status == "infeasible" and sel.failed[0][0] == ref[1]
    else:
        np.testing.assert_array_equal(sel.index, ref[0])
        assert sel.cost == ref[1]
    assert calls[:len(K)] == list(range(len(K)))          # the recursion's calls (then the breakdown's)

    extra, calls = make(dead_at=17)
    assert ref_select(robot, cands, p, robot.home, fj, extra) == ("infeasible", 17)  # noqa: the reference agrees
    calls.clear()
    sel = select(robot, cands, p, robot.home, fj, extra, block=block)
    assert sel.status == "infeasible" and sel.failed[0][0] == 17
    assert calls == list(range(18))


def test_selection_does_not_import_scipy():
    """The selection is plain numpy: a select() in a fresh interpreter leaves scipy unimported."""
    code = "\n".join([
        "import sys, numpy as np",
        "import robots",
        "from planner.selection import candidates as C",
        "from planner.selection.select import select",
        "from planner.selection.weights import PROFILES",
        "r = robots.load('lai6r')",
        "g = np.random.default_rng(1)",
        "rungs = [C.Rung(q=g.uniform(r.lower, r.upper, (k, 6)), branch=g.integers(0, 8, k), sample=np.zeros(k, int),",
        "                sin_theta5=g.uniform(.05, 1, k), shoulder_m=g.uniform(.05, 1, k), elbow=g.uniform(.05, 1, k),",
        "                limit_margin=g.uniform(.05, 1, k), T_base_tcp=np.zeros((1, 4, 4))) for k in (5, 8, 3)]",
        "for name in ('uniform', 'all-terms' if 'all-terms' in PROFILES else 'singularity-averse', 'time'):",
        "    assert select(r, C.Candidates(rungs=rungs), PROFILES[name], r.home, np.full(3, 50.0)).status == 'ok'",
        "print('scipy' in sys.modules)"])
    # the kernels off (numba itself imports scipy; they are never on in a cold process unless asked)
    env = {**os.environ, "SIXR_ACCEL": "0"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert out.stdout.strip() == "False", out.stderr


def test_peak_memory_is_a_few_batches_not_the_ladder():
    """3,000 rungs of 64: the candidates' joints alone are 9.2 MB; the DP's tracemalloc peak is the
    back-pointers (0.2 MB), the path and a few (B, Kb, Ka) batches, not a copy of the ladder (the
    flat concatenation before issue 17: 17 MB, plus the scaled joints, 9 MB)."""
    import tracemalloc
    robot = load("lai6r", 0.0)
    cands = ladder(robot, [64] * 3000, seed=3)
    fj = np.full(3000, 100.0)
    for name in ("uniform", "singularity-averse"):
        select(robot, cands, PROFILES[name], robot.home, fj)
        tracemalloc.start()
        try:
            sel = select(robot, cands, PROFILES[name], robot.home, fj)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert sel.status == "ok"
        assert peak < 6e6, (name, peak)
        assert "flat" not in cands.__dict__                  # the cached concatenation is never built
