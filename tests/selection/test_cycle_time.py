"""The cycle-time profile: its move durations are the time law's own (ruckig, rest to rest), and
the DP picks the sequence whose timed cycle is least (brute force over every sequence, each timed
by planner.timing.time_path with PL 0)."""

import itertools
import math

import numpy as np
import pytest

import kinematics
from conftest import load
from planner.job import load_job, parse_job, resolve_robot, targets
from planner.pipeline import plan, run_selection
from planner.selection import candidates as C
from planner.selection.cycle_time import (BOUNDARY_REL, CycleTimeTerm, _stop_durations, joint_stop_times,
                                          stop_duration_matrix)
from planner.selection.select import select
from planner.selection.weights import PROFILES, Profile, get_profile
from planner.errors import JobError
from planner.timing import time_path
from planner.timing.limits import move_limits
from planner.timing.ptp import ruckig_segment

ROBOTS = ["lai6r", "ur5e", "fanuc_crx10ia", "abb_irb1200"]


def random_moves(rng, n):
    """Start and end joints: moves from 1e-5 to ~5 rad, some joints still (the cases of the closed form)."""
    scale = rng.choice([1e-5, 1e-3, 0.05, 0.5, 2.5], size=(n, 1))
    dq = rng.uniform(-1, 1, (n, 6)) * scale
    dq[rng.random((n, 6)) < 0.25] = 0.0
    qa = rng.uniform(-2, 2, (n, 6))
    return qa, qa + dq


@pytest.mark.parametrize("name", ROBOTS)
def test_stop_durations_equal_ruckig_segment(name):
    robot = load(name)
    rng = np.random.default_rng(len(name))
    qa, qb = random_moves(rng, 60)
    qb[0] = qa[0]                                             # a move of zero length
    fj = rng.choice([100.0, 50.0, 7.5], size=60)
    for dt in (0.004, 0.0021):
        got = _stop_durations(robot, qa, qb, fj, dt)
        want = [ruckig_segment(a, np.zeros(6), b, np.zeros(6), move_limits(robot, f), dt).duration
                for a, b, f in zip(qa, qb, fj)]
        assert got.tolist() == want                           # bit for bit
    assert got[0] == 0.0


@pytest.mark.parametrize("name", ROBOTS)
def test_closed_form_is_ruckigs_continuous_duration(name):
    """max_j of each joint's time-optimal rest-to-rest time (joint_stop_times) against ruckig's
    own phase-synchronised duration, before the stretch to whole periods."""
    from ruckig import InputParameter, Ruckig, Synchronization, Trajectory
    robot = load(name)
    rng = np.random.default_rng(7 + len(name))
    for fj in (100.0, 50.0, 7.3):
        lim = move_limits(robot, fj)
        otg, inp, tr = Ruckig(6), InputParameter(6), Trajectory(6)
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = lim.vel.tolist(), lim.acc.tolist(), lim.jerk.tolist()
        inp.synchronization = Synchronization.Phase
        qa, qb = random_moves(rng, 1500)
        want = []
        for a, b in zip(qa.tolist(), qb.tolist()):
            inp.current_position, inp.target_position = a, b
            otg.calculate(inp, tr)
            want.append(tr.duration)
        got = joint_stop_times(qb - qa, lim.vel, lim.acc, lim.jerk).max(axis=1)
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-15)   # BOUNDARY_REL's margin


@pytest.mark.parametrize("name", ["lai6r", "ur5e"])
def test_duration_matrix_closed_form_equals_ruckig(name):
    """The vectorised matrix (closed form, ruckig at period boundaries) is the all-ruckig one bit
    for bit, on random rungs and on moves built to last exactly whole periods."""
    robot = load(name)
    rng = np.random.default_rng(3)
    dt = 0.004
    for fj in (100.0, 35.0):
        qa = rng.uniform(robot.lower, robot.upper, (9, 6))
        qb = rng.uniform(robot.lower, robot.upper, (7, 6))
        qb[0] = qa[0]
        a = stop_duration_matrix(robot, qa, qb, fj, dt)
        b = stop_duration_matrix(robot, qa, qb, fj, dt, method="ruckig")
        assert a.tolist() == b.tolist() and a[0, 0] == 0.0
    # joint 0 cruising: T = tau(v) + d / v = n dt exactly (to rounding), ten whole periods n
    lim = move_limits(robot, 100.0)
    v, acc, jerk = lim.vel[0], lim.acc[0], lim.jerk[0]
    tau = v / acc + acc / jerk if v >= acc * acc / jerk else 2 * math.sqrt(v / jerk)
    n0 = math.ceil(2 * tau / dt) + 1
    n = np.arange(n0, n0 + 10)
    for shift in (0.0, 1e-9):       # exactly n periods; exactly where the count changes (ruckig decides)
        d = ((n + shift) * dt - tau) * v
        assert np.all(d >= v * tau)                            # the cruise case
        qa = np.zeros((1, 6))
        qb = np.zeros((len(d), 6))
        qb[:, 0] = d
        x = joint_stop_times(d, v, acc, jerk) / dt - 1e-9
        near = np.abs(x - np.rint(x)) < BOUNDARY_REL * x + 1e-12
        assert near.all() if shift else not near.any()
        got = stop_duration_matrix(robot, qa, qb, 100.0, dt)[:, 0]
        assert got.tolist() == _stop_durations(robot, np.repeat(qa, len(d), 0), qb, 100.0, dt).tolist()
    # near-identical candidates: ruckig times a move of 1e-15 rad or less as zero, the closed form
    # as a period (the tiny moves go to ruckig)
    qa = rng.uniform(robot.lower * 0.5, robot.upper * 0.5, (4, 6))
    qb = np.vstack([qa[0] + 1e-15, qa[1] + 1e-14, qa[2] + 1e-9, qa[3]])
    got = stop_duration_matrix(robot, qa, qb, 100.0, dt)
    assert got.tolist() == stop_duration_matrix(robot, qa, qb, 100.0, dt, method="ruckig").tolist()
    with pytest.raises(ValueError, match="method"):
        stop_duration_matrix(robot, qa, qb, 100.0, dt, method="proxy")


def small_job(name, W, seed, keep):
    """Reachable random targets (FK of random joints) and their candidates cut to ``keep`` per rung."""
    r = load(name, 0.0)
    rng = np.random.default_rng(seed)
    q = rng.uniform(r.lower, r.upper, (W, 6))
    T = kinematics.fk(r, q)
    wps = [{"xyz_mm": list(T[i, :3, 3] * 1000), "quat_wxyz": list(kinematics.transforms.matrix_to_quat(T[i, :3, :3])),
            "fj": float(rng.choice([20.0, 60.0, 100.0]))} for i in range(W)]
    job = parse_job({"robot": name, "tool": {"length_mm": 0}, "waypoints": wps})
    robot = resolve_robot(job)
    Tt, has = targets(job)
    cands = C.build(job, robot, Tt, has, robot.home)
    rungs = []
    for rung in cands.rungs:
        pick = np.sort(rng.choice(len(rung), size=min(keep, len(rung)), replace=False))
        rungs.append(C.Rung(q=rung.q[pick], branch=rung.branch[pick], sample=rung.sample[pick],
                            sin_theta5=rung.sin_theta5[pick], shoulder_m=rung.shoulder_m[pick], elbow=rung.elbow[pick],
                            limit_margin=rung.limit_margin[pick], T_base_tcp=rung.T_base_tcp))
    return robot, C.Candidates(rungs=rungs), np.array([w["fj"] for w in wps])


@pytest.mark.parametrize("name,W,keep,dt,home_fj", [("lai6r", 3, 6, 0.004, None), ("ur5e", 4, 4, 0.004, None),
                                                    ("fanuc_crx10ia", 4, 4, 0.008, 150.0),
                                                    ("abb_irb1200", 3, 6, 0.002, 30.0)])
def test_dp_picks_the_least_timed_cycle(name, W, keep, dt, home_fj):
    """Every candidate sequence timed by the real time law (time_path, PL 0, verified; with a
    return home at min(fj, 100) when ``home_fj``): the DP's path has the least summed duration,
    and its cost is that sum."""
    robot, cands, fj = small_job(name, W, seed=W * 13 + len(name), keep=keep)
    term = CycleTimeTerm(robot=robot, q_start=robot.home, fj=fj, dt=dt, home_fj=home_fj, last=W - 1)
    sel = select(robot, cands, PROFILES["cycle-time"], robot.home, fj, edge_extra=term)
    assert sel.status == "ok"
    times = {}
    home = [] if home_fj is None else [robot.home]
    fj_all = fj if home_fj is None else np.append(fj, min(home_fj, 100.0))
    for combo in itertools.product(*[range(len(r.q)) for r in cands.rungs]):
        q_path = np.vstack([robot.home] + [r.q[k] for r, k in zip(cands.rungs, combo)] + home)
        times[combo] = float(time_path(robot, q_path, fj_all, np.zeros(len(fj_all), int), dt=dt).durations.sum())
    best = min(times.values())
    assert len(set(times.values())) > 1                        # the choice matters
    assert times[tuple(int(k) for k in sel.index)] == pytest.approx(best, abs=1e-9)
    assert sel.cost == pytest.approx(best, abs=1e-9)
    assert sel.breakdown == {"cycle_time": pytest.approx(best, abs=1e-9)}


def test_plan_cycle_equals_the_selected_rest_to_rest_sum():
    """With PL 0 everywhere, a linear move and a return home, the planned trajectory's cycle is
    exactly the selection's cycle_time (the term times each move as the time law does)."""
    job = load_job("experiments/jobs/paper_box.toml")
    d = job.model_dump()
    for i, wp in enumerate(d["waypoints"]):
        wp["pl"] = 0
        if i in (2, 5):
            wp["motion"] = "movl"
            wp["fl_mm_s"] = 200.0
    d["return_home"]["fj"] = 80
    job = parse_job(d)
    p = plan(job, profile="cycle-time")
    tr = p.trajectory
    assert len(tr.durations) == len(job.waypoints) + 1          # the return home is timed too
    assert p.selection.selection.breakdown["cycle_time"] == pytest.approx(float(tr.durations.sum()), abs=1e-9)
    for other in ("time", "uniform"):
        t = float(plan(job, profile=other).trajectory.durations.sum())
        assert float(tr.durations.sum()) <= t + 1e-9


def test_cycle_time_with_a_control_period():
    """The period the plan is timed at is the one the selection's durations are multiples of."""
    job = load_job("experiments/jobs/paper_box.toml")
    for dt in (0.004, 0.012):
        rep = run_selection(job, "cycle-time", dt=dt)
        n = rep.selection.breakdown["cycle_time"] / dt
        assert abs(n - round(n)) < 1e-6


def test_profile_listed_and_validated():
    p = PROFILES["cycle-time"]
    assert p.cycle_time == 1.0 and p.motion == 0.0 and p.time == 0.0
    assert get_profile("cycle-time") is p
    from planner import registry
    assert "cycle-time" in registry.profiles()
    mine = get_profile("mine", {"mine": {"base": "cycle-time", "wrist": 0.5}})
    assert mine.cycle_time == 1.0 and mine.wrist == 0.5
    with pytest.raises(JobError, match=r"weights.bad.cycle_time.*finite number >= 0"):
        get_profile("bad", {"bad": {"base": "cycle-time", "cycle_time": -1.0}})
    with pytest.raises(JobError, match="cycle_time > 0"):
        Profile("none", motion=0.0).validate("weights.none")


def test_cli_and_service_accept_cycle_time(sixr, tmp_path):
    code, out, err = sixr("select", "experiments/jobs/paper_box.toml", "--profile", "cycle-time")
    assert code == 0, err
    assert "cycle-time" in out or "cycle_time" in out
    code, out, err = sixr("plan", "experiments/jobs/paper_box.toml", "--profile", "cycle-time", "--out",
                          str(tmp_path / "o"))
    assert code == 0, err


def test_service_lists_and_compares_cycle_time(client):
    import tomllib
    assert "cycle-time" in [p["name"] for p in client.get("/v1/profiles").json()]
    job = tomllib.loads(open("experiments/jobs/paper_box.toml").read())
    r = client.post("/v1/compare-weights", json={"job": job, "profiles": ["time", "cycle-time"]})
    assert r.status_code == 200, r.text
    rows = r.json()["rows"]
    assert [x["profile"] for x in rows] == ["time", "cycle-time"] and all(x["cycle_time_s"] > 0 for x in rows)


@pytest.mark.parametrize("name", ["ur5e", "lai6r"])
def test_duration_matrix_on_real_rungs(name):
    """Candidates of real waypoints (2*pi variants repeat each joint's values: the closed form's
    per-value tables): the matrix equals the all-ruckig one bit for bit."""
    robot, cands, fj = small_job(name, 2, seed=5, keep=40)
    a, b = cands.rungs[0].q, cands.rungs[1].q
    assert len(np.unique(a[:, 0])) < len(a)                    # values repeat
    for f in (100.0, float(fj[1])):
        assert (stop_duration_matrix(robot, a, b, f, 0.004).tolist()
                == stop_duration_matrix(robot, a, b, f, 0.004, method="ruckig").tolist())


def test_cycle_time_in_a_cell_with_a_linear_move():
    """A ball at the elbow of the free cycle-time optimum's first configuration: the selection in
    the cell takes another configuration there, every move clear, its cycle_time still the
    timed rest-to-rest cycle of its path (time_path, PL 0, return home included), not shorter
    than the free one's; the linear move's term and the cell's pass through the same callback."""
    from kinematics.pinocchio_model import urdf_link_frames
    from planner.cell.check import distances
    d = load_job("experiments/jobs/paper_box.toml").model_dump(exclude_none=True)
    d["waypoints"][3]["motion"] = "movl"
    d["waypoints"][3]["fl_mm_s"] = 150.0
    free = run_selection(parse_job(d), "cycle-time")
    F = urdf_link_frames(free.robot, free.selection.q[:1])[0]
    ball = {"name": "lamp", "shape": "sphere", "radius_mm": 40, "xyz_mm": list(F[3, :3, 3] * 1000.0)}
    rep = run_selection(parse_job({**d, "obstacles": [ball], "self_collision": False}), "cycle-time")
    sel = rep.selection
    assert sel.status == "ok" and rep.cell_report.dropped
    assert not np.allclose(sel.q[0], free.selection.q[0])
    assert set(sel.breakdown) == {"cycle_time", "movl"} and sel.breakdown["movl"] == 0.0
    s = np.linspace(0, 1, 200)
    q_path = np.vstack([rep.q_start, sel.q])
    for i, (a, b) in enumerate(zip(q_path[:-1], q_path[1:])):
        if i != 3:                                             # the MOVJ moves, densely
            assert distances(rep.cell, a + s[:, None] * (b - a)).d.min() >= rep.cell.clearance - 1e-12
    p = plan(parse_job({**d, "obstacles": [ball], "self_collision": False,
                        "waypoints": [{**w, "pl": 0} for w in d["waypoints"]]}), profile="cycle-time")
    assert np.allclose(p.selection.selection.q, sel.q)          # PL does not enter the selection
    assert sel.breakdown["cycle_time"] == pytest.approx(float(p.trajectory.durations.sum()), abs=1e-9)
    assert sel.cost >= free.selection.cost - 1e-12


def test_unique_columns_is_numpys_unique():
    from planner.selection.cycle_time import _unique_columns
    rng = np.random.default_rng(2)
    for K in (1, 2, 7, 300):
        q = rng.choice(rng.uniform(-7, 7, 5), size=(K, 6))       # repeated values, like 2*pi variants
        for jt, (u, inv) in enumerate(_unique_columns(q)):
            want_u, want_inv = np.unique(q[:, jt], return_inverse=True)
            assert u.tolist() == want_u.tolist() and inv.tolist() == want_inv.tolist()
