"""Issue 17: the batched paths of the time laws against the one-at-a-time paths they replace,
on random inputs: the same numbers bit for bit (``np.array_equal``) and the same errors."""

import math

import numpy as np
import pytest

from conftest import load
from planner.timing import TrajectoryViolation, time_path, verify
from planner.timing.limits import move_limits
from planner.timing.ptp import ruckig_segment, stop_durations
from planner.timing.trajectory import PhaseSegment, PhaseStack, phase_segment

INERTIAL = ("lai6r", "fanuc_crx10ia", "lai6r_b80")


def fresh_ruckig_segment(q0, v0, q1, v1, lim, dt):
    """ruckig_segment as it was before issue 17: new ruckig objects for every move, the profiles
    read joint by joint (the reference for the reused objects)."""
    from ruckig import DurationDiscretization, InputParameter, Ruckig, Synchronization
    from ruckig import Trajectory as RTrajectory
    at_rest = not np.any(v0) and not np.any(v1)
    otg, inp, tr = Ruckig(6, dt), InputParameter(6), RTrajectory(6)
    inp.current_position, inp.current_velocity = list(map(float, q0)), list(map(float, v0))
    inp.current_acceleration = [0.0] * 6
    inp.target_position, inp.target_velocity = list(map(float, q1)), list(map(float, v1))
    inp.target_acceleration = [0.0] * 6
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = lim.vel.tolist(), lim.acc.tolist(), lim.jerk.tolist()
    inp.synchronization = Synchronization.Phase
    inp.duration_discretization = DurationDiscretization.Continuous if at_rest else DurationDiscretization.Discrete
    otg.calculate(inp, tr)
    rows = []
    for d in range(6):
        pr = tr.profiles[0][d]
        t, j, p, v, a = list(pr.t), list(pr.j), list(pr.p), list(pr.v), list(pr.a)
        if pr.brake.duration > 0:
            b = pr.brake
            bp, bv, ba = list(b.p), list(b.v), list(b.a)
            if not b.t[1] > 0:             # ruckig does not write a zero-length brake phase's start
                bp[1], bv[1], ba[1] = p[0], v[0], a[0]
            t, j, p, v, a = list(b.t) + t, list(b.j) + j, bp + p, bv + v, ba + a
        rows.append((t, j, p, v, a))
    P = max(len(r[0]) for r in rows)
    T, J = np.zeros((6, P)), np.zeros((6, P))
    Pp, V, A = np.zeros((6, P + 1)), np.zeros((6, P + 1)), np.zeros((6, P + 1))
    for d, (t, j, p, v, a) in enumerate(rows):
        pad = P - len(t)
        T[d, pad:], J[d, pad:], Pp[d, pad:], V[d, pad:], A[d, pad:] = t, j, p, v, a
        Pp[d, :pad], V[d, :pad], A[d, :pad] = p[0], v[0], a[0]
    seg = PhaseSegment(duration=float(tr.duration), t=T, p=Pp, v=V, a=A, j=J)
    n = int(math.ceil(seg.duration / dt - 1e-9))
    return seg.stretched(n * dt) if at_rest and n > 0 else seg


def random_moves(robot, rng, n):
    q0 = rng.uniform(robot.lower * 0.9, robot.upper * 0.9, (n, 6))
    q1 = np.clip(q0 + rng.normal(0, 0.6, (n, 6)), robot.lower * 0.9, robot.upper * 0.9)
    q1[::7] = q0[::7]                                   # some moves of zero length
    q1[3::7, 2:] = q0[3::7, 2:]                         # some with joints at rest
    return q0, q1


def same_segment(a, b):
    assert a.duration == b.duration
    for f in ("t", "p", "v", "a", "j"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


@pytest.mark.parametrize("name", ["kuka_kr6_r700_sixx", "lai6r", "ur5e"])
def test_stop_durations_equal_ruckig_segment(name):
    robot = load(name)
    rng = np.random.default_rng(17)
    q0, q1 = random_moves(robot, rng, 60)
    fj = rng.uniform(5, 100, 60)
    for dt in (0.004, 0.0012):
        got = stop_durations(robot, q0, q1, fj, dt)
        ref = np.array([ruckig_segment(a, np.zeros(6), b, np.zeros(6), move_limits(robot, f), dt).duration
                        for a, b, f in zip(q0, q1, fj)])
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
        assert np.array_equal(got, ref)
        assert np.all(got[::7] == 0.0)                                      # zero length: zero duration
        k = got / dt
        assert np.allclose(k, np.round(k), atol=1e-9)                       # whole control periods
    # a scalar fj is every move's
    assert np.array_equal(stop_durations(robot, q0, q1, 70.0), stop_durations(robot, q0, q1, np.full(60, 70.0)))


def test_reused_ruckig_equals_fresh_objects():
    """One Ruckig object for every move gives each move's segment as new objects did, in any
    order of rest-to-rest and passing moves (with brake pre-phases: a start faster than the limits)."""
    robot = load("kuka_kr6_r700_sixx")
    rng = np.random.default_rng(3)
    q0, q1 = random_moves(robot, rng, 40)
    for k in range(40):
        lim = move_limits(robot, float(rng.uniform(20, 100)))
        kind = k % 4
        v0 = np.zeros(6) if kind == 0 else rng.uniform(-1, 1, 6) * lim.vel * (1.3 if kind == 3 else 0.5)
        v1 = np.zeros(6) if kind in (0, 1) else rng.uniform(-0.3, 0.3, 6) * lim.vel
        try:
            ref = fresh_ruckig_segment(q0[k], v0, q1[k], v1, lim, 0.004)
        except Exception:                       # ruckig may reject a random passing move: so must we
            with pytest.raises(Exception):
                ruckig_segment(q0[k], v0, q1[k], v1, lim, 0.004)
            continue
        same_segment(ruckig_segment(q0[k], v0, q1[k], v1, lim, 0.004), ref)


def random_segments(robot, rng, n):
    """Rest-to-rest, passing and braking ruckig segments (7 and 9 phases: PhaseStack pads)."""
    q0, q1 = random_moves(robot, rng, n)
    segs = []
    for k in range(n):
        lim = move_limits(robot, float(rng.uniform(20, 100)))
        v0 = np.zeros(6) if k % 3 == 0 else rng.uniform(-1, 1, 6) * lim.vel * (1.4 if k % 3 == 2 else 0.4)
        try:
            segs.append(ruckig_segment(q0[k], v0, q1[k], np.zeros(6), lim, 0.004))
        except Exception:
            continue
    return segs


def test_phase_stack_evaluate_and_extrema_equal_each_segment():
    robot = load("abb_irb1200")
    rng = np.random.default_rng(5)
    segs = random_segments(robot, rng, 45)
    assert len({s.t.shape[1] for s in segs}) > 1            # padded and unpadded segments together
    stack = PhaseStack(segs)
    # local times inside, at the phase boundaries, at and past the end, before the start (sorted:
    # the stack evaluates samples in order, as sample_segments has them)
    taus = [np.sort(np.concatenate([rng.uniform(-0.01, s.duration + 0.01, 30), np.cumsum(s.t[0]), [0.0, s.duration]]))
            for s in segs]
    seg = np.concatenate([np.full(len(x), i) for i, x in enumerate(taus)])
    got = stack.evaluate_sorted(seg, np.concatenate(taus))
    ref = [np.concatenate(r) for r in zip(*(s.evaluate(x) for s, x in zip(segs, taus)))]
    for g, r in zip(got, ref):
        assert np.array_equal(g, r)
    for g, r in zip(stack.extrema(), zip(*(s.extrema() for s in segs))):
        assert np.array_equal(g, np.array(r))


def test_phase_stack_evaluate_sorted_equals_each_segment_in_chunks():
    """The sampler's search-based phase lookup against each segment's own count of phase ends,
    bit for bit: sorted local times at every phase end of every joint, just before and after
    them, past the end (holds), and chunks that start and stop inside a segment (as
    sample_segments cuts)."""
    robot = load("abb_irb1200")
    rng = np.random.default_rng(11)
    segs = random_segments(robot, rng, 45)
    stack = PhaseStack(segs)
    taus = []
    for s in segs:
        ends = np.cumsum(s.t, axis=1).ravel()
        taus.append(np.sort(np.concatenate([rng.uniform(-0.01, s.duration + 0.01, 25), ends, np.nextafter(ends, -1),
                                            np.nextafter(ends, 2), [0.0, s.duration, s.duration + 1.0]])))
    seg = np.concatenate([np.full(len(x), i) for i, x in enumerate(taus)])
    tau = np.concatenate(taus)
    cuts = [0, *sorted(rng.choice(np.arange(1, len(tau)), 12, replace=False)), len(tau)]
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        got = stack.evaluate_sorted(seg[lo:hi], tau[lo:hi])
        part = [(k, seg[lo:hi] == k) for k in np.unique(seg[lo:hi])]
        ref = [np.concatenate(r) for r in zip(*(segs[k].evaluate(tau[lo:hi][m]) for k, m in part))]
        for g, r in zip(got, ref):
            assert np.array_equal(g, r)
    assert all(len(x) == 0 for x in stack.evaluate_sorted(seg[:0], tau[:0]))


@pytest.mark.parametrize("which", ["stop", "blend"])
def test_paper_job_samples_equal_fresh_segments_evaluated_one_by_one(paper_path, which):
    """The paper job's ptp trajectory: every segment equals the one new ruckig objects give, and
    every sample equals that segment's own evaluation at its local time (the per-segment loop
    the stacked sampler replaced)."""
    robot, path, fj, pl = paper_path
    tr = time_path(robot, path, fj, np.zeros_like(pl) if which == "stop" else pl)
    starts = np.concatenate([tr.segment_start, [tr.t[-1]]])
    z = np.zeros(6)
    for i, seg in enumerate(tr.segments):
        if which == "stop":
            same_segment(seg, fresh_ruckig_segment(path[i], z, path[i + 1], z, move_limits(robot, fj[i]), tr.dt))
        inside = (tr.t >= starts[i]) & ((tr.t < starts[i + 1]) | (i == len(tr.segments) - 1))
        ref = seg.evaluate(tr.t[inside] - starts[i])
        for got, r in zip((tr.q, tr.qd, tr.qdd, tr.jerk), ref):
            assert np.array_equal(got[inside], r)


def verify_one_by_one(monkeypatch, *args, **kw):
    """verify() through its move-by-move loop only (the path the batched checks hand over to)."""
    import importlib
    V = importlib.import_module("planner.timing.verify")     # the module (the package exports its function)
    with monkeypatch.context() as m:
        m.setattr(V, "_check_moves_batched", lambda *a, **k: None)
        return V.verify(*args, **kw)


def test_batched_verifier_margins_equal_the_loop(paper_path, monkeypatch):
    robot, path, fj, pl = paper_path
    rng = np.random.default_rng(9)
    cases = [(robot, path, fj, pl)]
    for name in ("kuka_kr6_r700_sixx", "staubli_tx40", "lai6r"):
        r = load(name)
        qp = np.clip(np.cumsum(rng.normal(0, 0.3, (10, 6)), axis=0) + r.home, r.lower * 0.9, r.upper * 0.9)
        qp[4] = qp[3]
        cases.append((r, qp, rng.uniform(30, 100, 9), rng.choice([0, 10, 50, 100], 9)))
    for r, qp, f, p in cases:
        for mode in ("ptp", "smooth") if r.inertia is not None else ("ptp",):
            tr = time_path(r, qp, f, p, mode=mode)
            fj_used = np.full(len(f), float(np.min(f))) if mode == "smooth" else f
            pl_used = np.full(len(f), 100) if mode == "smooth" else np.array(tr.pl)
            torque = None
            if mode == "smooth":
                from planner.timing.dynamics import InverseDynamics
                torque = InverseDynamics(r)
            got = verify(r, tr, qp, fj_used, pl_used, torque=torque)
            ref = verify_one_by_one(monkeypatch, r, tr, qp, fj_used, pl_used, torque=torque)
            assert got == ref and got["vel"] > 0


@pytest.mark.parametrize("limit", ["vel", "acc", "jerk", "position", "straight", "reach"])
def test_batched_verifier_raises_the_loops_error(paper_path, monkeypatch, limit):
    """A trajectory the loop rejects is rejected with the loop's message (the first violation)."""
    import dataclasses
    robot, path, fj, pl = paper_path
    tr = time_path(robot, path, fj, np.zeros_like(pl))
    q, qd, qdd, jk = tr.q.copy(), tr.qd.copy(), tr.qdd.copy(), tr.jerk.copy()
    k = tr.waypoint_sample[2] + 5
    if limit == "vel":
        qd[k, 1] = -2.0 * robot.max_vel[1]
    elif limit == "acc":
        qdd[k, 2] = 1e3
    elif limit == "jerk":
        jk[k, 0] = 1e6
    elif limit == "position":
        q[k, 3] = robot.upper[3] + 0.1
    elif limit == "straight":
        q[k, 4] += 1e-3
    else:
        q[tr.waypoint_sample[3], 0] += 1e-3
    bad = dataclasses.replace(tr, q=q, qd=qd, qdd=qdd, jerk=jk)
    with pytest.raises(TrajectoryViolation) as ref:
        verify_one_by_one(monkeypatch, robot, bad, path, fj, np.zeros_like(pl))
    with pytest.raises(TrajectoryViolation) as got:
        verify(robot, bad, path, fj, np.zeros_like(pl))
    assert str(got.value) == str(ref.value) and got.value.move == ref.value.move


@pytest.mark.parametrize("name", INERTIAL)
def test_batched_rnea_equals_row_by_row(name):
    """One pinocchio call for a batch gives rnea's numbers row by row (Fanuc: coupled J2/J3 map)."""
    from planner.timing.dynamics import InverseDynamics
    import pinocchio as pin
    inv = InverseDynamics(load(name))
    assert inv.batched
    rng = np.random.default_rng(11)
    q, qd, qdd = (rng.normal(0, 1.5, (400, 6)) for _ in range(3))
    q[:5] = 0.0
    got = inv(q, qd, qdd)
    assert np.array_equal(got, inv._rnea_rows(q, qd, qdd))
    M = np.asarray(load(name).chain.joint_map)              # and against pinocchio with the map by hand
    for k in (0, 7, 399):
        assert np.array_equal(got[k], M.T @ pin.rnea(inv.model, inv.data, M @ q[k], M @ qd[k], M @ qdd[k]))


def _toppra_problem(name="lai6r", n=8):
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    from planner.timing.smooth import _within_limits_path
    robot = load(name)
    rng = np.random.default_rng(2)
    qp = np.clip(np.cumsum(rng.normal(0, 0.3, (n, 6)), axis=0) + robot.home, robot.lower * 0.9, robot.upper * 0.9)
    _, _, path, s = _within_limits_path(robot, qp)
    grid = np.unique(np.concatenate([np.linspace(s[i], s[i + 1], 13) for i in range(len(s) - 1)]))
    lim = move_limits(robot, 80)
    cons = [constraint.JointVelocityConstraint(np.column_stack([-lim.vel, lim.vel])),
            constraint.JointAccelerationConstraint(np.column_stack([-lim.acc, lim.acc]))]
    out = algo.TOPPRA(cons, path, gridpoints=grid, parametrizer="ParametrizeConstAccel").compute_trajectory(0, 0)
    return robot, path, grid, out


def test_const_accel_eval_equals_toppra():
    from planner.timing.smooth import const_accel_eval
    _, _, _, out = _toppra_problem()
    rng = np.random.default_rng(4)
    ts = np.concatenate([[0.0, out.duration], np.sort(rng.uniform(0, out.duration, 3000)), out._ts])
    for got, ref in zip(const_accel_eval(out, ts), (out.eval(ts), out.evald(ts), out.evaldd(ts))):
        assert np.array_equal(got, ref)


def test_batched_torque_constraint_equals_toppras():
    """The batched torque constraint's coefficients are toppra's JointTorqueConstraint's, for the
    first margin and (from its cache) for the next."""
    import toppra.constraint as constraint

    from planner.timing.dynamics import InverseDynamics
    from planner.timing.smooth import _torque_constraint
    robot, path, grid, _ = _toppra_problem("fanuc_crx10ia")
    inv = InverseDynamics(robot)
    cache: dict = {}
    for margin in (0.97, 0.85):
        tl = np.asarray(robot.max_torque) * margin
        ref = constraint.JointTorqueConstraint(lambda q, qd, qdd: inv(q, qd, qdd)[0], np.column_stack([-tl, tl]),
                                               np.zeros(6),
                                               discretization_scheme=constraint.DiscretizationType.Interpolation)
        got = _torque_constraint(inv, tl, cache)
        for g, r in zip(got.compute_constraint_params(path, grid), ref.compute_constraint_params(path, grid)):
            assert (g is None and r is None) or np.array_equal(g, r)
        assert cache["path"] is path


def passing_velocities_one_by_one(q_path, durations_stop, limits, pl):
    """The heuristic waypoint by waypoint, as it was written before issue 17 (the reference)."""
    W = len(q_path) - 1
    v = np.zeros((W + 1, 6))
    for i in range(1, W):
        f = int(pl[i - 1]) / 100.0
        if f == 0.0:
            continue
        d_in, d_out = q_path[i] - q_path[i - 1], q_path[i + 1] - q_path[i]
        m_in = d_in / max(durations_stop[i - 1], 1e-12)
        m_out = d_out / max(durations_stop[i], 1e-12)
        same = np.sign(d_in) * np.sign(d_out) > 0
        lim_in, lim_out = limits[i - 1], limits[i]
        speed = np.minimum(np.abs(m_in), np.abs(m_out))
        speed = np.minimum(speed, f * np.minimum(lim_in.vel, lim_out.vel))
        speed = np.minimum(speed, np.sqrt(2 * lim_in.acc * np.abs(d_in)))
        speed = np.minimum(speed, np.sqrt(2 * lim_out.acc * np.abs(d_out)))
        v[i] = np.where(same, np.sign(d_in) * speed, 0.0)
    return v


def test_passing_velocities_equal_waypoint_by_waypoint():
    from planner.errors import TimingError
    from planner.timing.ptp import passing_velocities
    robot = load("staubli_tx40")
    rng = np.random.default_rng(21)
    for W in (1, 2, 3, 30):
        qp = np.cumsum(rng.normal(0, 0.3, (W + 1, 6)), axis=0)
        qp[W // 2] = qp[W // 2 - 1] if W > 2 else qp[W // 2]         # a move of zero length
        fj = rng.uniform(10, 100, W)
        limits = [move_limits(robot, f) for f in fj]
        d = stop_durations(robot, qp[:-1], qp[1:], fj)
        pl = rng.choice([0, 1, 30, 100], W)
        assert np.array_equal(passing_velocities(qp, d, limits, pl), passing_velocities_one_by_one(qp, d, limits, pl))
    with pytest.raises(TimingError, match="pl: expected 0..100, got 101"):
        passing_velocities(qp, d, limits, np.full(W, 101))


@pytest.mark.parametrize("dt", [0.004, 0.0008])
def test_stop_segments_in_one_array_equal_ruckig_segment(dt):
    """The pl = 0 path's batched conversion and stretch give ruckig_segment's segments (zero-length
    moves kept at zero duration)."""
    from planner.timing.ptp import _stop_segments
    robot = load("abb_irb1200")
    rng = np.random.default_rng(8)
    q0, q1 = random_moves(robot, rng, 50)
    limits = [move_limits(robot, f) for f in rng.uniform(5, 100, 50)]
    z = np.zeros(6)
    got = _stop_segments(q0, q1, limits, dt)
    for g, a, b, lim in zip(got, q0, q1, limits):
        same_segment(g, ruckig_segment(a, z, b, z, lim, dt))
        same_segment(g, fresh_ruckig_segment(a, z, b, z, lim, dt))
    assert got[0].duration == 0.0 and got[1].duration > 0


def test_moves_from_rest_have_no_brake_pre_phase():
    """The assumption behind skipping the brake check of rest-to-rest moves (profile_values with
    brakes=False): ruckig brakes first only from a state beyond the limits, never from rest."""
    from ruckig import InputParameter, Ruckig, Synchronization
    from ruckig import Trajectory as RTrajectory
    rng = np.random.default_rng(21)
    for name in ("lai6r", "ur5e", "abb_irb1200"):
        robot = load(name)
        q0, q1 = random_moves(robot, rng, 150)
        for a, b, f in zip(q0, q1, rng.uniform(1, 100, 150)):
            lim = move_limits(robot, float(f))
            otg, inp, tr = Ruckig(6, 0.004), InputParameter(6), RTrajectory(6)
            inp.synchronization = Synchronization.Phase
            inp.current_position, inp.target_position = a.tolist(), b.tolist()
            inp.max_velocity, inp.max_acceleration, inp.max_jerk = lim.vel.tolist(), lim.acc.tolist(), lim.jerk.tolist()
            otg.calculate(inp, tr)
            assert all(pr.brake.duration == 0.0 for pr in tr.profiles[0])


def test_phase_stack_views_consecutive_rows_of_a_batch_and_copies_otherwise():
    """The ptp batch's segments are rows of one array: a stack of consecutive ones views them,
    any other list (every second one, a replaced segment) is copied; the numbers are the same
    as a stack of fresh copies either way."""
    import dataclasses
    from planner.timing.ptp import _stop_segments
    robot = load("staubli_tx40")
    rng = np.random.default_rng(8)
    q0, q1 = random_moves(robot, rng, 40)
    segs = _stop_segments(q0, q1, [move_limits(robot, f) for f in rng.uniform(10, 100, 40)], 0.004)

    def copies(ss):
        return [PhaseSegment(duration=s.duration, t=s.t.copy(), p=s.p.copy(), v=s.v.copy(), a=s.a.copy(),
                             j=s.j.copy()) for s in ss]

    bumped = dataclasses.replace(segs[5], p=segs[5].p + 1e-3)
    for ss, viewed in ((segs, True), (segs[3:20], True), (segs[::2], False),
                       (segs[:5] + [bumped] + segs[6:], False)):
        got, ref = PhaseStack(ss), PhaseStack(copies(ss))
        assert np.shares_memory(got.p, ss[0].p) == viewed
        for name in ("t", "j", "p", "v", "a", "starts", "end", "duration"):
            assert np.array_equal(getattr(got, name), getattr(ref, name))
        for g, r in zip(got.extrema(), ref.extrema()):
            assert np.array_equal(g, r)
        seg = np.repeat(np.arange(len(ss)), 20)
        tau = np.concatenate([np.sort(rng.uniform(0, s.duration, 20)) for s in ss])
        for g, r in zip(got.evaluate_sorted(seg, tau), ref.evaluate_sorted(seg, tau)):
            assert np.array_equal(g, r)


def test_batch_rows_are_the_segments_the_dataclass_makes():
    """batch_rows builds each row's PhaseSegment without the dataclass's __init__: the same
    fields (views of the row), still frozen, and dataclasses.replace drops the batch marks."""
    import dataclasses
    from planner.timing.trajectory import batch_rows
    rng = np.random.default_rng(2)
    X = rng.normal(size=(5, 6, 38))
    durations = [0.1, 0.2, 0.3, 0.4, 0.5]
    segs = batch_rows(X, durations)
    for r, seg in enumerate(segs):
        ref = PhaseSegment(duration=durations[r], t=X[r, :, :7], j=X[r, :, 7:14], p=X[r, :, 14:22],
                           v=X[r, :, 22:30], a=X[r, :, 30:38])
        assert seg.duration == ref.duration
        for f in dataclasses.fields(PhaseSegment):
            if f.name != "duration":
                got, want = getattr(seg, f.name), getattr(ref, f.name)
                assert got.shape == want.shape and np.array_equal(got, want) and np.shares_memory(got, X[r])
        assert repr(seg) == repr(ref)
        with pytest.raises(dataclasses.FrozenInstanceError):
            seg.t = X[r, :, :7]
        assert getattr(dataclasses.replace(seg, p=seg.p.copy()), "_batch", None) is None
        import copy
        import pickle
        for twin in (copy.deepcopy(seg), pickle.loads(pickle.dumps(seg))):     # the row travels with its batch
            assert twin.duration == seg.duration and repr(twin) == repr(ref)
            assert all(np.array_equal(getattr(twin, n), getattr(ref, n)) for n in "tjpva")
    assert PhaseStack(segs).t.base is not None and np.shares_memory(PhaseStack(segs).p, X)


def test_limit_arrays_are_the_stacked_rows():
    """limit_arrays against stacking every move's limits: the same arrays, with shared and
    distinct limits objects in any order (and none)."""
    from planner.timing.limits import limit_arrays
    robot = load("ur5e")
    a, b = move_limits(robot, 30.0), move_limits(robot, 80.0)
    for limits in ([a] * 5, [a, b, a, b, b, move_limits(robot, 30.0)], [b], []):
        got = limit_arrays(limits)
        for g, f in zip(got, ("vel", "acc", "jerk")):
            ref = np.array([getattr(x, f) for x in limits])
            assert g.shape == ref.shape and np.array_equal(g, ref)
        assert limit_arrays(limits, ("acc",))[0].tobytes() == got[1].tobytes()


def test_a_brake_pre_phase_needs_a_start_beyond_the_velocity_limit():
    """The assumption behind may_brake (the blended moves' brake check skipped): from zero
    acceleration, ruckig brakes first only when a joint starts faster than its limit. Starts
    inside, exactly at and one ulp inside the limits never brake; starts beyond them may, and
    may_brake says so for every one that does (and sees some)."""
    from ruckig import InputParameter, Result, Ruckig, Synchronization
    from ruckig import Trajectory as RTrajectory
    from planner.timing.ptp import may_brake
    rng = np.random.default_rng(33)
    braked = inside = 0
    for name in ("lai6r", "ur5e", "abb_irb1200"):
        robot = load(name)
        q0, q1 = random_moves(robot, rng, 120)
        for k, (a, b, f) in enumerate(zip(q0, q1, rng.uniform(5, 100, 120))):
            lim = move_limits(robot, float(f))
            kind = k % 4
            v0 = rng.uniform(-1, 1, 6) * lim.vel
            if kind == 1:                                   # some joints exactly at the limit
                at = rng.random(6) < 0.5
                v0[at] = np.sign(v0[at]) * lim.vel[at]
            elif kind == 2:                                 # one ulp inside
                v0 = np.nextafter(np.sign(v0) * lim.vel, 0.0)
            elif kind == 3:                                 # one joint beyond
                d = rng.integers(6)
                v0[d] = np.sign(v0[d]) * lim.vel[d] * rng.uniform(1.0 + 1e-12, 1.5)
            v1 = rng.uniform(-0.3, 0.3, 6) * lim.vel
            otg, inp, tr = Ruckig(6, 0.004), InputParameter(6), RTrajectory(6)
            inp.synchronization = Synchronization.Phase
            inp.current_position, inp.target_position = a.tolist(), b.tolist()
            inp.current_velocity, inp.target_velocity = v0.tolist(), v1.tolist()
            inp.max_velocity, inp.max_acceleration, inp.max_jerk = lim.vel.tolist(), lim.acc.tolist(), lim.jerk.tolist()
            if otg.calculate(inp, tr) not in (Result.Working, Result.Finished):
                continue
            brakes = any(pr.brake.duration > 0.0 for pr in tr.profiles[0])
            assert may_brake(v0, lim.vel) == (kind == 3)
            if brakes:
                assert kind == 3
                braked += 1
            inside += kind != 3
    assert braked > 20 and inside > 200


def test_blended_moves_converted_together_equal_fresh_segments():
    """_blended's batched conversion: each move is the segment new ruckig objects give (passing
    moves with ruckig's discrete duration, moves at rest at both ends stretched), and a blend
    ruckig rejects becomes a stop there, as move by move."""
    from planner.timing.ptp import _blended
    robot = load("kuka_kr6_r700_sixx")
    rng = np.random.default_rng(4)
    W = 40
    q_path = np.vstack([robot.lower * 0.5, rng.uniform(robot.lower * 0.8, robot.upper * 0.8, (W, 6))])
    limits = [move_limits(robot, float(f)) for f in rng.uniform(20, 100, W)]
    v = rng.uniform(-1, 1, (W + 1, 6)) * np.array([x.vel for x in limits] + [limits[-1].vel]) * 0.5
    v[0] = v[-1] = 0.0
    v[5::6] = 0.0                                       # some moves at rest at one or both ends
    v[7] *= 40.0                                        # a passing velocity ruckig must reject
    notes: list = []
    got, stopped = _blended(q_path, v, limits, 0.004, notes, [None] * W, {})
    vv = v.copy()
    ref_stopped = []
    for i in range(W):
        try:
            ref = fresh_ruckig_segment(q_path[i], vv[i], q_path[i + 1], vv[i + 1], limits[i], 0.004)
        except Exception:
            vv[i + 1] = 0.0
            ref_stopped.append(i)
            ref = fresh_ruckig_segment(q_path[i], vv[i], q_path[i + 1], vv[i + 1], limits[i], 0.004)
        same_segment(got[i], ref)
    assert stopped == ref_stopped and 6 in stopped and len(notes) == len(stopped)


@pytest.mark.parametrize("name", ["lai6r", "ur5e", "fanuc_crx10ia"])
def test_stop_durations_closed_form_equal_ruckig_at_period_boundaries(name):
    """The closed form against ruckig, bit for bit, where it is hardest: moves whose limiting joint
    cruises for a whole number of periods (the duration at a change of period count), moves of
    1e-15 to 1e-9 rad (a fraction of a period), zero moves, and random moves at random feeds."""
    from planner.timing.stop_time import joint_stop_times
    robot = load(name)
    rng = np.random.default_rng(9)
    dt = 0.004
    lim = move_limits(robot, 100.0)
    q0 = rng.uniform(robot.lower * 0.5, robot.upper * 0.5, (300, 6))
    d = np.zeros((300, 6))
    jt = rng.integers(0, 6, 300)
    v, a, j = lim.vel[jt], lim.acc[jt], lim.jerk[jt]
    tau = np.where(v >= a * a / j, v / a + a / j, 2 * np.sqrt(v / j))
    n = np.ceil(2 * tau / dt) + rng.integers(1, 200, 300)                        # long enough to cruise
    d[np.arange(300), jt] = v * (n * dt - tau) * rng.choice([-1, 1], 300)        # T = n dt, give or take rounding
    assert np.allclose(joint_stop_times(d[np.arange(300), jt], v, a, j), n * dt, rtol=1e-12)
    d[:40] = rng.choice([1e-15, 1e-12, 1e-9], (40, 6)) * rng.choice([0, 1], (40, 6))
    d[40:50] = 0.0
    q1 = q0 + d
    q1r = np.clip(q0 + rng.normal(0, 0.5, (300, 6)), robot.lower, robot.upper)
    for qa, qb, fj in ((q0, q1, 100.0), (q0, q1r, rng.uniform(1, 100, 300))):
        got = stop_durations(robot, qa, qb, fj, dt)
        ref = stop_durations(robot, qa, qb, fj, dt, method="ruckig")
        assert got.tolist() == ref.tolist()
    with pytest.raises(Exception, match="method"):
        stop_durations(robot, q0, q1, 100.0, dt, method="cdist")


@pytest.mark.parametrize("stack_chunk, sample_chunk", [(1 << 10, 1 << 11), (3, 7), (1, 1)])
def test_sample_segments_groups_and_chunks_equal_each_segment(monkeypatch, stack_chunk, sample_chunk):
    """sample_segments with constant-jerk segments between others (quintic moves: groups of
    segments that are not consecutive), in any grouping and chunking: each sample is its own
    segment's evaluation at its local time, bit for bit."""
    from planner.timing import trajectory as TR
    robot = load("lai6r")
    rng = np.random.default_rng(12)
    q0, q1 = random_moves(robot, rng, 14)
    z = np.zeros(6)
    segs = [TR.QuinticSegment(q0[k], q1[k], 0.3 + 0.01 * k) if k % 4 == 3 else
            ruckig_segment(q0[k], z, q1[k], z, move_limits(robot, 60.0), 0.004) for k in range(14)]
    durations = np.array([s.duration for s in segs])
    monkeypatch.setattr(TR, "STACK_CHUNK", stack_chunk)
    monkeypatch.setattr(TR, "SAMPLE_CHUNK", sample_chunk)
    t, q, qd, qdd, jk, _, starts = TR.sample_segments(segs, durations, 0.004)
    ends = np.concatenate([starts, [t[-1]]])
    for i, seg in enumerate(segs):
        inside = (t >= ends[i]) & ((t < ends[i + 1]) | (i == len(segs) - 1))
        ref = seg.evaluate(t[inside] - ends[i])
        for got, r in zip((q, qd, qdd), ref[:3]):
            assert np.array_equal(got[inside], r)
        if isinstance(seg, PhaseSegment):
            assert np.array_equal(jk[inside], ref[3])
