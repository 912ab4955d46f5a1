"""Time laws: ptp (ruckig) and fixed (quintic) trajectories, all verified; the verifier rejects
violations it is shown."""

import dataclasses

import numpy as np
import pytest

from conftest import ROBOT_NAMES, load
from planner.job import load_job
from planner.pipeline import run_selection
from planner.timing import TrajectoryViolation, time_path, verify
from planner.timing.fixed import min_durations
from planner.timing.ptp import ruckig_segment
from planner.timing.limits import move_limits


def test_ptp_stop_at_every_waypoint(paper_path):
    robot, path, fj, pl = paper_path
    tr = time_path(robot, path, fj, np.zeros_like(pl))
    assert tr.mode == "ptp" and np.all(np.diff(tr.t) > 0) and tr.t[0] == 0
    np.testing.assert_allclose(tr.q[tr.waypoint_sample], path[1:], atol=1e-6)
    np.testing.assert_allclose(tr.qd[tr.waypoint_sample], 0.0, atol=1e-9)
    assert np.allclose(tr.durations / tr.dt, np.round(tr.durations / tr.dt))   # whole control periods
    assert tr.duration == pytest.approx(tr.durations.sum())
    np.testing.assert_allclose(tr.t[1:10] - tr.t[:9], 0.004)


def test_ptp_blended_is_faster_and_passes_waypoints_moving(paper_path):
    robot, path, fj, pl = paper_path
    stop = time_path(robot, path, fj, np.zeros_like(pl))
    blend = time_path(robot, path, fj, np.full_like(pl, 60))
    assert blend.duration < stop.duration
    moving = np.abs(blend.qd[blend.waypoint_sample[:-1]]).max(axis=1) > 1e-6
    assert moving.any()
    np.testing.assert_allclose(blend.qd[blend.waypoint_sample[-1]], 0.0, atol=1e-9)   # the last move stops


def test_phase_segment_evaluation_equals_ruckig_at_time():
    """Our numpy evaluation of ruckig's profiles is exact against ruckig's own at_time."""
    from ruckig import InputParameter, Ruckig, Synchronization, Trajectory
    robot = load("kuka_kr6_r700_sixx")
    lim = move_limits(robot, 70)
    q0, q1 = np.radians([10, -80, 95, 20, 30, -40]), np.radians([-40, -60, 70, 80, -20, 100])
    v0 = 0.2 * lim.vel * np.sign(q1 - q0)
    seg = ruckig_segment(q0, v0, q1, np.zeros(6), lim, 0.004)
    otg, inp, tr = Ruckig(6, 0.004), InputParameter(6), Trajectory(6)
    inp.current_position, inp.current_velocity, inp.current_acceleration = q0.tolist(), v0.tolist(), [0.0] * 6
    inp.target_position, inp.target_velocity, inp.target_acceleration = q1.tolist(), [0.0] * 6, [0.0] * 6
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = lim.vel.tolist(), lim.acc.tolist(), lim.jerk.tolist()
    inp.synchronization = Synchronization.Phase
    from ruckig import DurationDiscretization
    inp.duration_discretization = DurationDiscretization.Discrete
    otg.calculate(inp, tr)
    ts = np.linspace(0, seg.duration, 501)
    q, qd, qdd, _ = seg.evaluate(ts)
    ref = np.array([np.concatenate(tr.at_time(t)[:3]) for t in ts])
    np.testing.assert_allclose(q, ref[:, :6], atol=1e-12)
    np.testing.assert_allclose(qd, ref[:, 6:12], atol=1e-12)
    np.testing.assert_allclose(qdd, ref[:, 12:], atol=1e-10)
    # and the analytic extremes bound a dense re-sampling
    qmin, qmax, vmax, amax, _ = seg.extrema()
    qq, vv, aa, _ = seg.evaluate(np.linspace(0, seg.duration, 20001))
    assert np.all(qq.min(0) >= qmin - 1e-12) and np.all(qq.max(0) <= qmax + 1e-12)
    assert np.all(np.abs(vv).max(0) <= vmax + 1e-12) and np.all(np.abs(aa).max(0) <= amax + 1e-12)
    np.testing.assert_allclose(np.abs(vv).max(0), vmax, rtol=1e-6)


def test_fj_is_a_time_stretch():
    robot = load("lai6r")
    path = np.radians([[0, 0, 0, 0, 0, 0], [30, -20, 40, 60, -30, 90]])
    t100 = time_path(robot, path, [100], [0], dt=0.0005).duration
    t50 = time_path(robot, path, [50], [0], dt=0.0005).duration
    assert t50 == pytest.approx(2 * t100, abs=2 * 0.0005)


@pytest.mark.parametrize("name", ROBOT_NAMES)
@pytest.mark.parametrize("mode", ["ptp", "fixed", "smooth"])
def test_random_jobs_verify(name, mode):
    robot = load(name)
    rng = np.random.default_rng(len(name))
    path = rng.uniform(robot.lower * 0.8, robot.upper * 0.8, (6, 6))
    path[0] = robot.home
    fj = rng.uniform(20, 100, 5)
    pl = rng.choice([0, 0, 10, 50, 100], 5)
    if mode == "ptp":
        tr = time_path(robot, path, fj, pl)
    elif mode == "smooth":
        tr = time_path(robot, path, fj, pl, mode="smooth")
    else:
        tr = time_path(robot, path, fj, pl, mode="fixed", durations=min_durations(robot, path, fj) * 1.001)
    np.testing.assert_allclose(tr.q[tr.waypoint_sample[-1]], path[-1], atol=1e-6)
    assert tr.duration > 0


def test_fixed_too_short_is_rejected(paper_path):
    robot, path, fj, pl = paper_path
    with pytest.raises(TrajectoryViolation, match=r"(jerk|velocity|acceleration) at a sample: J\d .* exceeds its limit"):
        time_path(robot, path, fj, pl, mode="fixed", durations=min_durations(robot, path, fj) * 0.9)


def _ok_ptp(paper_path):
    robot, path, fj, pl = paper_path
    pl0 = np.zeros_like(pl)
    return robot, path, fj, pl0, time_path(robot, path, fj, pl0)


def test_verifier_rejects_a_velocity_spike(paper_path):
    robot, path, fj, pl, tr = _ok_ptp(paper_path)
    qd = tr.qd.copy()
    k = tr.waypoint_sample[2] - 40
    qd[k, 1] = move_limits(robot, fj[2]).vel[1] * 1.001
    with pytest.raises(TrajectoryViolation, match=r"velocity at a sample: J2 .* exceeds its limit"):
        verify(robot, dataclasses.replace(tr, qd=qd), path, fj, pl)


def test_verifier_rejects_a_position_outside_limits_between_samples(paper_path):
    robot, path, fj, pl, tr = _ok_ptp(paper_path)
    seg = tr.segments[3]
    # push J2's position profile just past its limit: the samples are then checked on the
    # original trajectory, only the segment (between the samples) is off
    shift = robot.upper[1] - seg.p[1].max() + 1e-6
    p = seg.p.copy()
    p[1] += shift
    bad = dataclasses.replace(seg, p=p)
    segs = list(tr.segments)
    segs[3] = bad
    with pytest.raises(TrajectoryViolation, match=r"position between samples: J2"):
        verify(robot, dataclasses.replace(tr, segments=segs), path, fj, pl)


def test_verifier_rejects_missed_waypoint_time_and_bent_line(paper_path):
    robot, path, fj, pl, tr = _ok_ptp(paper_path)
    q = tr.q.copy()
    q[tr.waypoint_sample[4], 0] += 2e-6
    with pytest.raises(TrajectoryViolation, match=r"waypoint: waypoints\[4\] missed by 2e-06 rad on J1"):
        verify(robot, dataclasses.replace(tr, q=q), path, fj, pl)
    t = tr.t.copy()
    t[50] = t[49]
    with pytest.raises(TrajectoryViolation, match="time: not strictly increasing"):
        verify(robot, dataclasses.replace(tr, t=t), path, fj, pl)
    q = tr.q.copy()
    mid = (tr.waypoint_sample[1] + tr.waypoint_sample[2]) // 2
    q[mid, 3] += 1e-4
    with pytest.raises(TrajectoryViolation, match=r"straight line: the move into waypoints\[2\]"):
        verify(robot, dataclasses.replace(tr, q=q), path, fj, pl)


def test_bad_arguments():
    robot = load("lai6r")
    with pytest.raises(ValueError, match="q_path"):
        time_path(robot, np.zeros((1, 6)), [], [])
    with pytest.raises(ValueError, match="mode: expected one of ptp, smooth, fixed"):
        time_path(robot, np.zeros((2, 6)), [50], [0], mode="warp")
    with pytest.raises(ValueError, match="fj: expected 0 < fj <= 100"):
        time_path(robot, np.zeros((2, 6)) + [[0] * 6, [0.1] * 6], [150], [0])


def test_stop_moves_stay_straight_on_a_long_random_job():
    """Regression: ruckig's discrete duration fell back to time synchronisation on a rest-to-rest
    move (0.3 deg off the line); such moves are now stretched to whole periods instead."""
    robot = load("lai6r")
    rng = np.random.default_rng(0)
    q = np.clip(np.cumsum(rng.normal(0, 0.15, (201, 6)), axis=0) * 0.5, robot.lower * 0.9, robot.upper * 0.9)
    tr = time_path(robot, q, np.full(200, 80.0), np.zeros(200, dtype=int))   # verify() checks every line
    np.testing.assert_allclose(tr.q[tr.waypoint_sample], q[1:], atol=1e-6)


def test_optimised_blending_is_never_slower_than_the_heuristic(paper_path):
    robot, path, fj, pl = paper_path
    for level in (10, 50, 100):
        plv = np.full_like(pl, level)
        h = time_path(robot, path, fj, plv, blend="heuristic").duration
        o = time_path(robot, path, fj, plv, blend="optimal").duration
        assert o <= h + 1e-12
    # and on the paper job at PL10 the optimiser finds a faster cycle than the heuristic
    assert time_path(robot, path, fj, np.full_like(pl, 10), blend="optimal").duration < \
        time_path(robot, path, fj, np.full_like(pl, 10), blend="heuristic").duration


def test_smooth_mode_with_torque_limits(paper_path):
    robot, path, fj, pl = paper_path
    assert robot.max_torque is not None and robot.inertia is not None   # lai6r's estimated model
    sm = time_path(robot, path, fj, pl, mode="smooth")
    ptp = time_path(robot, path, fj, np.zeros_like(pl))
    assert sm.mode == "smooth" and sm.duration < ptp.duration
    # the smooth path passes every waypoint exactly (between samples in general)
    for i, seg in enumerate(sm.segments):
        q_end = seg.evaluate(np.array([seg.duration]))[0][0]
        np.testing.assert_allclose(q_end, path[i + 1], atol=1e-6)
    np.testing.assert_allclose(sm.q[-1], path[-1], atol=1e-9)
    np.testing.assert_allclose(sm.qd[-1], 0.0, atol=1e-6)


def test_smooth_respects_a_binding_torque_limit():
    """With J2's torque limit just above the static load, toppra slows down instead of violating it."""
    import dataclasses as dc
    robot = load("lai6r")
    path = np.radians([[0, 0, 0, 0, 0, 0], [0, 80, -60, 0, 30, 0], [40, 60, -40, 30, 20, 10]])
    free = time_path(robot, path, [100, 100], [0, 0], mode="smooth")
    from planner.timing.dynamics import InverseDynamics
    tau = np.abs(InverseDynamics(robot)(free.q, free.qd, free.qdd)).max(axis=0)
    tight = dc.replace(robot, max_torque=np.where(np.arange(6) == 1, tau[1] * 0.8, robot.max_torque))
    slow = time_path(tight, path, [100, 100], [0, 0], mode="smooth")
    assert slow.duration > free.duration
    tau_slow = np.abs(InverseDynamics(tight)(slow.q, slow.qd, slow.qdd)).max(axis=0)
    assert tau_slow[1] <= tight.max_torque[1] * (1 + 1e-6)
    # and the verifier rejects the unconstrained trajectory against the tighter limit
    with pytest.raises(TrajectoryViolation, match="torque: J2"):
        verify(tight, free, path, [100, 100], [100, 100], torque=InverseDynamics(tight))


def test_smooth_without_inertia_uses_kinematic_limits_only():
    robot = load("kuka_kr6_r700_sixx")
    path = np.vstack([robot.home, robot.home + np.radians([30, 10, -20, 40, 30, -60]), robot.home + np.radians([-20, 20, 10, 0, -30, 60])])
    tr = time_path(robot, path, [80, 80], [0, 0], mode="smooth")
    assert tr.duration > 0 and tr.jerk is None


def test_time_a_job_from_its_file(tmp_path):
    from planner.errors import JobError
    from planner.job import parse_job
    from planner.pipeline import time_selection
    noa = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}
    wps = [{"xyz_mm": [220, 0, 830], "noa": noa, "fj": 50, "pl": 0, "duration_s": 2.0},
           {"xyz_mm": [270, -100, 830], "noa": noa, "fj": 50, "pl": 0, "duration_s": 1.5}]
    rep = run_selection(parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": wps}))
    tr = time_selection(rep, "fixed")
    np.testing.assert_allclose(tr.durations, [2.0, 1.5])
    for mode in ("ptp", "smooth"):
        assert time_selection(rep, mode).duration > 0
    del wps[1]["duration_s"]
    rep = run_selection(parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": wps}))
    with pytest.raises(JobError, match=r"waypoints\[1\].duration_s: the fixed time law needs a duration"):
        time_selection(rep, "fixed")


@pytest.mark.parametrize("motion", ["movj", "movl"])
@pytest.mark.parametrize("pl", [0, 10])
def test_two_identical_consecutive_waypoints_are_a_move_of_zero_duration(motion, pl, tmp_path):
    """Regression (issue 14): a zero-length move crashed in timing (ZeroDivisionError in
    PhaseSegment.stretched). It is a valid move of zero duration; the plan verifies and writes."""
    from planner.job import parse_job
    from planner.outputs.files import write_outputs
    from planner.pipeline import plan
    job = parse_job({"robot": "kuka_kr6_r700_sixx", "tool": {"length_mm": 100}, "waypoints": [
        {"xyz_mm": [450, -200, 400], "rpy_deg": [0, 180, 0], "pl": pl},
        {"xyz_mm": [450, -200, 400], "rpy_deg": [0, 180, 0], "pl": pl, "motion": motion},
        {"xyz_mm": [450, 100, 400], "rpy_deg": [0, 180, 0], "pl": 0}]})
    for mode in (("ptp", "smooth") if motion == "movj" else ("ptp",)):
        p = plan(job, mode=mode, dialect="kuka")
        d = p.trajectory.durations
        assert d[1] == 0.0 and d[0] > 0 and d[2] > 0, (mode, d)
        np.testing.assert_allclose(p.selection.selection.q[0], p.selection.selection.q[1], atol=1e-12)
        assert np.all(np.diff(p.trajectory.t) > 0)          # one grid, no repeated sample time
        files = {f.name for f in write_outputs(p, tmp_path / f"{mode}_{motion}_{pl}", png=False)}
        assert {"trajectory.mcap", "trajectory.csv", "plan.json"} <= files


def test_a_zero_duration_segment_stretches_into_a_dwell():
    from planner.timing.trajectory import PhaseSegment
    z = np.zeros((6, 7))
    q = np.tile(np.arange(6.0)[:, None], (1, 8))
    seg = PhaseSegment(duration=0.0, t=z, p=q, v=np.zeros((6, 8)), a=np.zeros((6, 8)), j=z)
    dwell = seg.stretched(0.5)
    p, v, a, _ = dwell.evaluate(np.array([0.0, 0.25, 0.5]))
    assert dwell.duration == 0.5
    np.testing.assert_array_equal(p, np.tile(np.arange(6.0), (3, 1)))
    assert not v.any() and not a.any()
    moving = PhaseSegment(duration=0.0, t=z, p=q, v=np.ones((6, 8)), a=np.zeros((6, 8)), j=z)
    with pytest.raises(ValueError, match="not at rest"):
        moving.stretched(0.5)


@pytest.mark.parametrize("dt_ms", ["0", "1e9", "1e-6", "nan", "-4"])
def test_the_control_period_has_a_documented_range(dt_ms, capsys, tmp_path):
    """Regression (issue 14): --dt-ms 0 silently used 4 ms, 1e9 printed a ruckig result code,
    1e-6 tried to allocate 53 GiB. The range is 0.1 to 100 ms, and the error says so."""
    from planner import cli
    assert cli.main(["plan", "experiments/jobs/paper_box.toml", "--out", str(tmp_path / "o"), "--dt-ms", dt_ms]) == 2
    assert "dt: expected a control period of 0.1 to 100 ms, got " in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_trajectory_above_the_sample_limit_is_refused(monkeypatch):
    from planner.errors import TimingError
    from planner.timing import trajectory
    monkeypatch.setattr(trajectory, "MAX_SAMPLES", 1000)
    rep = run_selection(load_job("experiments/jobs/paper_box.toml"))
    from planner.pipeline import time_selection
    with pytest.raises(TimingError, match=r"dt: a .* s trajectory at 4 ms is \d+ samples, above the limit of 1000"):
        time_selection(rep, "ptp")
