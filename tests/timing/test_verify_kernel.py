"""The verifier's compiled checks (planner/timing/_verify_jit.py, on with kinematics.accel)
against its numpy checks: the same answer and the same margins bit for bit, on random inputs
made to land on both sides of every comparison (limits at the tolerance's edge, jerk spikes on
and inside move boundaries, positions at the limits, NaN), on strided views and contiguous
arrays, and on planned trajectories, passing and violated (verify's result or error the same).
The numpy checks are held to the move-by-move loop and to independent limits elsewhere
(tests/timing/test_timing.py, test_verify_chunks.py); here the compiled twin is held to them."""

from __future__ import annotations

import dataclasses
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from test_verify_chunks import _plans
from planner.timing import TrajectoryViolation, verify
from planner.timing.trajectory import PhaseSegment, PhaseStack

import planner.timing.verify  # noqa: F401  (the module: the package exports the function of the same name)

V = sys.modules["planner.timing.verify"]
SLACK = 1.0 + V.LIMIT_REL_TOL


def both(kernels, fn, *args):
    """``fn(*args)`` with the kernels off, then on (each on its own copies of dict arguments)."""
    out = []
    for on in (False, True):
        kernels(on)
        a = [dict(x) if isinstance(x, dict) else x for x in args]
        out.append((fn(*a), [x for x in a if isinstance(x, dict)]))
    kernels(False)
    return out


def edge(L, rng, size):
    """Values on and about the largest that passes ``|x| <= L slack + 1e-12``."""
    top = L * SLACK + 1e-12
    pick = rng.integers(0, 4, size)
    return np.select([pick == 0, pick == 1, pick == 2], [top, np.nextafter(top, np.inf), np.nextafter(top, 0)],
                     top * 1.01)


def random_samples(rng, strided: bool):
    M, W, n = int(rng.integers(1, 120)), int(rng.integers(1, 9)), 6
    t = np.arange(M) * 0.004
    cuts = np.sort(rng.choice(M, W - 1)) if W > 1 else np.zeros(0, int)
    starts = np.concatenate([[0.0], t[cuts], [t[-1]]])
    if rng.random() < 0.5:                             # starts between samples too
        starts[1:-1] += rng.choice([0.0, 0.002, 1e-13], W - 1)
    bounds = np.searchsorted(t, starts, side="left")
    bounds[0], bounds[-1] = 0, M
    m_lo = np.minimum(bounds[:-1], np.maximum(bounds[:-1] - rng.integers(0, 2, W), 0))
    m_hi = np.maximum(bounds[1:], np.minimum(bounds[1:] + rng.integers(0, 2, W), M))
    # limits per move (one feed for all in half the cases): a sample in two moves meets the smaller
    base = rng.uniform(0.5, 3.0, (3, 1, n)) * (rng.uniform(0.3, 1.0, (3, W, 1)) if rng.random() < 0.5 else 1.0)
    L = {k: np.broadcast_to(base[i], (W, n)).copy() for i, k in enumerate(("vel", "acc", "jerk"))}
    arrays = {}
    for key, name in (("vel", "qd"), ("acc", "qdd"), ("jerk", "jerk")):
        Lmin = np.full((M, n), np.inf)
        for i in range(W):
            Lmin[m_lo[i]:m_hi[i]] = np.minimum(Lmin[m_lo[i]:m_hi[i]], L[key][i])
        Lmin[~np.isfinite(Lmin)] = 1.0
        x = rng.uniform(-1, 1, (M, n)) * Lmin * rng.choice([0.5, 1.0, SLACK])
        for _ in range(int(rng.integers(0, 3))):       # a few values on the tolerance's edge
            k, d = int(rng.integers(0, M)), int(rng.integers(0, n))
            x[k, d] = edge(Lmin[k, d], rng, 1)[0] * rng.choice([-1, 1])
        if key == "jerk" and rng.random() < 0.5:       # a spike on a sample at a move's start: not inner
            k = int(bounds[int(rng.integers(0, W))])
            x[min(k, M - 1), int(rng.integers(0, n))] = 50.0 * Lmin.max()
        arrays[name] = x
    lo, hi = -np.ones(n) * 2.0, np.ones(n) * 2.0
    q = rng.uniform(-1.99, 1.99, (M, n))
    if rng.random() < 0.3:
        q[int(rng.integers(0, M)), int(rng.integers(0, n))] = rng.choice([2.0, np.nextafter(2.0, 3), -2.0,
                                                                          np.nextafter(-2.0, -3)])
    arrays["q"] = q
    if rng.random() < 0.1:                              # a NaN somewhere
        name = str(rng.choice(["qd", "qdd", "jerk", "q"]))
        arrays[name][int(rng.integers(0, M)), int(rng.integers(0, n))] = np.nan
    if strided:                                         # views with strides, as a caller may hand them
        arrays = {k: np.repeat(v, 2, axis=1)[:, ::2] for k, v in arrays.items()}
        assert not arrays["qd"].flags.c_contiguous
    jerk = arrays["jerk"] if rng.random() < 0.8 else None
    traj = SimpleNamespace(t=t, q=arrays["q"], qd=arrays["qd"], qdd=arrays["qdd"], jerk=jerk)
    return traj, m_lo, m_hi, starts, L, lo, hi


@pytest.mark.parametrize("strided", [False, True])
def test_sample_checks_equal_numpy(kernels, strided):
    rng = np.random.default_rng(11 + strided)
    outcomes = {True: 0, False: 0}
    for _ in range(600):
        traj, m_lo, m_hi, starts, L, lo, hi = random_samples(rng, strided)
        used = {"vel": 0.0, "acc": 0.0, "jerk": 0.0}
        (a, ua), (b, ub) = both(kernels, V._samples_pass, traj, m_lo, m_hi, starts, L, lo, hi, used)
        assert a == b
        if a:        # the same margins, bit for bit
            assert {k: float(x).hex() for k, x in ua[-1].items()} == {k: float(x).hex() for k, x in ub[-1].items()}
        outcomes[a] += 1
    assert min(outcomes.values()) > 100, outcomes       # both sides of the checks are exercised


def test_sample_checks_by_hand(kernels):
    """Cases whose answer is known without either implementation."""
    n = 6
    t = np.arange(5) * 0.004
    starts = np.array([0.0, 0.008, 0.016])
    m_lo, m_hi = np.array([0, 2]), np.array([3, 5])
    L = {k: np.ones((2, n)) for k in ("vel", "acc", "jerk")}
    lo, hi = -np.ones(n), np.ones(n)

    def run(**change):
        arrays = {k: np.zeros((5, n)) for k in ("q", "qd", "qdd", "jerk")}
        for k, (i, d, x) in change.items():
            arrays[k][i, d] = x
        traj = SimpleNamespace(t=t, **arrays)
        res = []
        for on in (False, True):
            kernels(on)
            used = {"vel": 0.0, "acc": 0.0, "jerk": 0.0}
            res.append((V._samples_pass(traj, m_lo, m_hi, starts, L, lo, hi, used), used))
        kernels(False)
        assert res[0] == res[1]
        return res[0]

    ok, used = run(qd=(1, 2, 0.5), qdd=(3, 0, -0.25), jerk=(1, 4, 0.75))
    assert ok and used == {"vel": 0.5, "acc": 0.25, "jerk": 0.75}
    assert run(qd=(1, 2, 1.0 + 2e-6))[0] is False
    assert run(qd=(1, 2, SLACK))[0] is True                  # the tolerance itself passes
    assert run(jerk=(2, 1, 5.0))[0] is True                  # on the boundary sample t = 0.008: not inner
    assert run(jerk=(3, 1, 5.0))[0] is False
    assert run(q=(4, 5, 1.0 + 1e-9))[0] is False
    assert run(q=(4, 5, 1.0))[0] is True
    for name in ("q", "qd", "qdd", "jerk"):
        assert run(**{name: (2, 3, np.nan)})[0] is False      # a NaN fails, also a boundary jerk


def random_stack(rng, kind: str):
    S, n = int(rng.integers(1, 5)), 6
    segs = []
    for _ in range(S):
        P = 7 if kind != "padded" else int(rng.choice([4, 7]))
        tt = rng.uniform(0, 0.2, (n, P)) * (rng.random((n, P)) > 0.2)          # zero-length phases too
        j = rng.uniform(-50, 50, (n, P)) * (rng.random((n, P)) > 0.3)          # jerk-free phases too
        a0 = rng.uniform(-5, 5, (n, 1)) * (rng.random((n, 1)) > 0.3)
        a = np.concatenate([a0, a0 + np.cumsum(j * tt, axis=1)], axis=1)
        v0 = rng.uniform(-1, 1, (n, 1))
        v = np.concatenate([v0, v0 + np.cumsum(a[:, :-1] * tt + j * tt * tt / 2, axis=1)], axis=1)
        p0 = rng.uniform(-1, 1, (n, 1))
        p = np.concatenate([p0, p0 + np.cumsum(v[:, :-1] * tt + a[:, :-1] * tt ** 2 / 2 + j * tt ** 3 / 6, axis=1)],
                           axis=1)
        if rng.random() < 0.05:
            (p, v, a)[int(rng.integers(0, 3))][int(rng.integers(0, n)), int(rng.integers(0, P + 1))] = np.nan
        segs.append(PhaseSegment(float(tt.sum(axis=1).max()), tt, p, v, a, j))
    if kind == "batch":           # rows of one (R, n, 38) batch: the strided views of a ptp plan
        X = np.concatenate([np.concatenate([s.t, s.j, s.p, s.v, s.a], axis=1)[None] for s in segs])
        for r, s in enumerate(segs):
            object.__setattr__(s, "_batch", X)
            object.__setattr__(s, "_row", r)
    stack = PhaseStack(segs)
    if kind == "batch":
        assert not stack.t.flags.c_contiguous and np.shares_memory(stack.t, X)
    return stack


@pytest.mark.parametrize("kind", ["contiguous", "batch", "padded"])
def test_extrema_checks_equal_numpy(kernels, kind):
    rng = np.random.default_rng({"contiguous": 1, "batch": 2, "padded": 3}[kind])
    outcomes = {True: 0, False: 0}
    for _ in range(500):
        stack = random_stack(rng, kind)
        with np.errstate(invalid="ignore"):
            qmin, qmax, vmax, amax, jmax = stack.extrema()
        # limits on the extremes' tolerance edges: one of them tight, the others loose
        S, n = qmin.shape
        loose = {k: np.nan_to_num(x, nan=1.0) * 2 + 1 for k, x in (("v", vmax), ("a", amax), ("j", jmax))}
        low, up = np.full(n, -10.0), np.full(n, 10.0)
        which, s, d = str(rng.choice(["v", "a", "j", "low", "up"])), int(rng.integers(0, S)), int(rng.integers(0, n))
        shift = rng.choice([-1, 0, 1])
        if which in "vaj":
            x = {"v": vmax, "a": amax, "j": jmax}[which][s, d]
            lim = (x - 1e-12) / SLACK
            loose[which][s, d] = {-1: np.nextafter(lim, 0), 0: lim, 1: np.nextafter(lim, np.inf)}[shift] \
                if np.isfinite(lim) else 1.0
        elif which == "low":
            low[d] = np.nextafter(qmin[:, d].min(), -np.inf * shift) if shift else qmin[:, d].min()
        else:
            up[d] = np.nextafter(qmax[:, d].max(), np.inf * shift) if shift else qmax[:, d].max()
        with_jerk = rng.random() < 0.7
        args = (stack, low, up, loose["v"], loose["a"], loose["j"] if with_jerk else None)
        with np.errstate(invalid="ignore"):
            (a, _), (b, _) = both(kernels, V._extrema_pass, *args)
        assert a == b
        outcomes[a] += 1
    assert min(outcomes.values()) > 100, outcomes


def test_extrema_between_samples_by_hand(kernels):
    """One joint: from rest, jerk +J for T, then -J for T (a = J T at the middle, back to 0),
    v = J T^2 at the end, and a mid-phase velocity extremum on a reversing phase."""
    J, T = 10.0, 0.1
    n = 1
    t = np.array([[T, T]])
    j = np.array([[J, -J]])
    a = np.array([[0.0, J * T, 0.0]])
    v = np.array([[0.0, J * T * T / 2, J * T * T]])
    p = np.array([[0.0, J * T ** 3 / 6, J * T ** 3]])
    stack = PhaseStack([PhaseSegment(2 * T, t, p, v, a, j)])
    for on in (False, True):
        kernels(on)
        lo, hi = np.full(n, -1.0), np.full(n, 1.0)
        big = np.ones((1, n)) * 100
        assert V._extrema_pass(stack, lo, hi, big, big, big)
        assert not V._extrema_pass(stack, lo, hi, np.full((1, n), 0.99 * J * T * T), big, big)
        assert not V._extrema_pass(stack, lo, hi, big, np.full((1, n), 0.99 * J * T), big)
        assert not V._extrema_pass(stack, lo, hi, big, big, np.full((1, n), 0.99 * J))
        assert V._extrema_pass(stack, lo, hi, big, big, None)
        # a phase whose velocity reverses inside it: the position's extreme is between the boundaries
        t2, j2 = np.array([[0.2]]), np.array([[0.0]])
        a2, v2, p2 = np.array([[-10.0, -10.0]]), np.array([[1.0, -1.0]]), np.array([[0.0, 0.0]])
        s2 = PhaseStack([PhaseSegment(0.2, t2, p2, v2, a2, j2)])    # q(0.1) = 0.05 is the top
        assert not V._extrema_pass(s2, np.full(1, -1.0), np.full(1, 0.049), big, big, None)
        assert V._extrema_pass(s2, np.full(1, -1.0), np.full(1, 0.051), big, big, None)
    kernels(False)


@pytest.fixture(scope="module")
def plans():
    return _plans()          # a 150-waypoint grid job and a blended KUKA path with a zero-length move


def outcome(r, tr, qp, f, p):
    try:
        return verify(r, tr, qp, f, p)
    except TrajectoryViolation as exc:
        return (str(exc), exc.move)


def test_verify_answers_the_same_with_the_kernels(kernels, plans):
    for r, tr, qp, f, p in plans:
        M = len(tr.t)
        bad = []
        qd = tr.qd.copy()
        qd[M // 2, 2] = 3.0 * r.max_vel[2]
        bad.append(dataclasses.replace(tr, qd=qd))
        q = tr.q.copy()
        q[M // 3, 0] = r.upper[0] + 1e-6
        bad.append(dataclasses.replace(tr, q=q))
        for name in ("q", "qd", "qdd"):
            x = getattr(tr, name).copy()
            x[M // 4, 1] = np.nan
            bad.append(dataclasses.replace(tr, **{name: x}))
        # a NaN jerk on a sample at a move's start, where the jerk limit is not checked
        k0 = int(next(k for k, s in zip(np.searchsorted(tr.t, tr.segment_start), tr.segment_start)
                      if 0 < k < M and abs(tr.t[k] - s) <= 1e-12))
        x = tr.jerk.copy()
        x[k0, 3] = np.nan
        bad.append(dataclasses.replace(tr, jerk=x))
        # a phase between samples past the velocity limit: only the extremes see it
        segs = list(tr.segments)
        k = next(i for i, s in enumerate(segs) if isinstance(s, PhaseSegment) and s.duration > 0.1)
        s = segs[k]
        v = s.v.copy()
        v[2, 3] = 1.5 * r.max_vel[2]
        segs[k] = dataclasses.replace(s, v=v)
        bad.append(dataclasses.replace(tr, segments=segs))
        for case in [tr] + bad:
            kernels(False)
            want = outcome(r, case, qp, f, p)
            kernels(True)
            got = outcome(r, case, qp, f, p)
            kernels(False)
            assert got == want
        assert isinstance(outcome(r, tr, qp, f, p), dict)
        for n, case in enumerate(bad):   # each perturbation is caught
            assert isinstance(outcome(r, case, qp, f, p), tuple), n
