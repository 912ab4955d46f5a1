"""Branch selection: DP equals brute force exactly; the paper job; pins, approach sampling, MOVL."""

import itertools

import numpy as np
import pytest

import kinematics
import paper_data as P
from conftest import load
from planner.selection import candidates as C
from planner.job import load_job, parse_job
from planner.pipeline import run_selection
from planner.selection.select import path_cost, select
from planner.selection.weights import PROFILES, Profile

NOA = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}


def random_job_candidates(name, W, seed, keep=5):
    """Reachable random targets (FK of random joints), their candidates cut to `keep` per rung."""
    r = load(name, 0.0)
    rng = np.random.default_rng(seed)
    q = rng.uniform(r.lower, r.upper, (W, 6))
    T = kinematics.fk(r, q)
    wps = [{"xyz_mm": list(T[i, :3, 3] * 1000), "quat_wxyz": list(kinematics.transforms.matrix_to_quat(T[i, :3, :3])),
            "fj": float(rng.uniform(10, 100))} for i in range(W)]
    job = parse_job({"robot": name, "tool": {"length_mm": 0}, "waypoints": wps})
    from planner.job import resolve_robot, targets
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


ALL_TERMS = Profile("all", joint_weights=(3, 2.5, 2, 1, 0.5, 0.25), time=2.0, wrist=1.0, wrist_threshold_deg=40,
                    wrist_cross=0.7, shoulder=1.0, shoulder_threshold_mm=300, elbow=1.0, elbow_threshold=0.5,
                    limit=1.0, limit_threshold_deg=60, config_change=0.3)


@pytest.mark.parametrize("name", ["lai6r", "kuka_kr6_r700_sixx", "abb_irb2400", "puma560", "staubli_tx40"])
@pytest.mark.parametrize("W", [3, 4, 5])
@pytest.mark.parametrize("profile", ["uniform", "paper", "time", "singularity-averse", "all"])
def test_dp_equals_brute_force(name, W, profile):
    robot, cands, fj = random_job_candidates(name, W, seed=W * 31 + len(name), keep=5 if W < 5 else 4)
    prof = ALL_TERMS if profile == "all" else PROFILES[profile]
    sel = select(robot, cands, prof, robot.home, fj)
    assert sel.status == "ok"
    costs = {combo: path_cost(robot, cands, prof, robot.home, fj, combo)
             for combo in itertools.product(*[range(len(r)) for r in cands.rungs])}
    best_cost = min(costs.values())
    assert sel.cost == pytest.approx(best_cost, rel=1e-12, abs=1e-12)
    assert costs[tuple(int(i) for i in sel.index)] == pytest.approx(best_cost, rel=1e-12, abs=1e-12)
    optima = [c for c, v in costs.items() if v <= best_cost + 1e-12 * max(1.0, best_cost)]
    if len(optima) == 1:   # (the time profile has genuine ties: max_j |dq_j| / v_j)
        assert tuple(sel.index) == optima[0]
    assert sum(sel.breakdown.values()) == pytest.approx(sel.cost, rel=1e-12)


def test_max_step_is_a_hard_constraint():
    robot, cands, fj = random_job_candidates("lai6r", 4, seed=3, keep=6)
    loose = select(robot, cands, PROFILES["uniform"], robot.home, fj)
    lim = np.degrees(np.abs(np.diff(np.vstack([robot.home, loose.q]), axis=0)).max(axis=0)) * 0.999
    tight = Profile("tight", max_step_deg=tuple(float(x) for x in lim))
    sel = select(robot, cands, tight, robot.home, fj)
    if sel.status == "ok":
        steps = np.degrees(np.abs(np.diff(np.vstack([robot.home, sel.q]), axis=0)))
        assert np.all(steps <= lim + 1e-9) and sel.cost >= loose.cost
    else:
        assert sel.status == "infeasible" and "max_step_deg" in sel.failed[0][1]
    tiny = Profile("tiny", max_step_deg=(0.01,) * 6)
    sel = select(robot, cands, tiny, robot.home, fj)
    assert sel.status == "infeasible" and sel.failed[0][0] == 0


def test_paper_job_uniform_is_no_worse_than_table5():
    job = load_job("experiments/jobs/paper_box.toml")
    rep = run_selection(job, "uniform")
    sel = rep.selection
    assert sel.status == "ok"
    # the paper's Table 5 path is among the candidates, row by row
    table5 = np.radians(np.array(P.TABLE5_DEG, dtype=float))
    for i, rung in enumerate(rep.candidates.rungs):
        tol = np.radians(P.TOL_DEG_POS1_THETA5 if i in (0, 7) else P.TOL_DEG)
        assert np.any(np.all(np.abs(rung.q - table5[i]) <= tol, axis=1)), i
    ours = np.abs(np.diff(np.vstack([rep.q_start, sel.q]), axis=0)).sum()
    paper = np.abs(np.diff(np.vstack([rep.q_start, table5]), axis=0)).sum()
    assert ours <= paper + 1e-9
    assert sel.cost == pytest.approx(ours)
    assert sel.motion_cost_per_joint.sum() == pytest.approx(sel.breakdown["motion"])
    # deterministic
    again = run_selection(job, "uniform").selection
    np.testing.assert_array_equal(again.q, sel.q)


def test_pins_are_respected_and_impossible_pins_reported():
    job = parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": [
        {"xyz_mm": [220, 0, 830], "noa": NOA, "pin": {"elbow": "down", "wrist": "flip"}},
        {"xyz_mm": [270, 0, 830], "noa": NOA, "pin": {"shoulder": "right"}}]})
    sel = run_selection(job, "uniform").selection
    assert sel.status == "ok"
    assert (sel.labels[0].elbow, sel.labels[0].wrist) == ("down", "flip") and sel.labels[1].shoulder == "right"
    # at (400, 0, 300) the elbow-down branches of lai6r are all outside the joint limits
    job = parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": [
        {"xyz_mm": [400, 0, 300], "noa": NOA, "pin": {"shoulder": "right", "elbow": "down"}}]})
    sel = run_selection(job, "uniform").selection
    assert sel.status == "unreachable"
    assert sel.failed[0][1] == "waypoints[0]: no configuration matches the pinned labels (shoulder=right, elbow=down)"


def test_unreachable_waypoint_named():
    job = parse_job({"robot": "lai6r", "waypoints": [{"xyz_mm": [220, 0, 830], "noa": NOA},
                                                     {"name": "far", "xyz_mm": [3000, 0, 0], "noa": NOA}]})
    sel = run_selection(job).selection
    assert sel.status == "unreachable" and sel.failed[0][0] == 1
    assert sel.failed[0][1].startswith("waypoints[1] (far): beyond reach by")


def test_approach_only_waypoint_is_sampled():
    job = parse_job({"robot": "kuka_kr6_r700_sixx", "sampling": {"approach_step_deg": 10}, "waypoints": [
        {"xyz_mm": [450, 100, 300], "approach": [0, 0, -1]}, {"xyz_mm": [450, -100, 300], "approach": [0, 0, -1]}]})
    rep = run_selection(job, "uniform")
    sel = rep.selection
    assert sel.status == "ok"
    rung = rep.candidates.rungs[0]
    assert len(np.unique(rung.sample)) == 36 and rung.T_base_tcp.shape == (36, 4, 4)
    T = kinematics.fk(rep.robot, sel.q)
    np.testing.assert_allclose(T[:, :3, 2], [[0, 0, -1]] * 2, atol=1e-9)
    np.testing.assert_allclose(T[:, :3, 3] * 1000, [[450, 100, 300], [450, -100, 300]], atol=1e-6)
    # a fixed-orientation job at the sampled optimum's orientation can't be cheaper: free rotation helps
    fixed = parse_job({"robot": "kuka_kr6_r700_sixx", "waypoints": [
        {"xyz_mm": [450, 100, 300], "rpy_deg": [180, 0, 0]}, {"xyz_mm": [450, -100, 300], "rpy_deg": [180, 0, 0]}]})
    assert run_selection(fixed, "uniform").selection.cost >= sel.cost - 1e-9


def test_movl_keeps_configuration_and_reports_where_it_stops():
    wps = [{"xyz_mm": [270, -100, 830], "noa": NOA}, {"xyz_mm": [270, 100, 830], "noa": NOA, "motion": "movl"}]
    rep = run_selection(parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": wps}), "uniform")
    sel = rep.selection
    assert sel.status == "ok" and sel.labels[0] == sel.labels[1]
    assert sum(sel.breakdown.values()) == pytest.approx(sel.cost, rel=1e-12) and sel.breakdown["movl"] >= 0
    seg = rep.segments[1]
    k = int(rep.candidates.rungs[1].branch[sel.index[1]])
    assert seg.ok[k]
    # the straight line passes y = 0 where theta5 is ~4 deg for the up-left arm: the followed path is
    # continuous and every sample reaches the line
    path = seg.paths[k] + (sel.q[0] - seg.paths[k, 0])
    np.testing.assert_allclose(path[-1], sel.q[1], atol=1e-6)
    Ts, s = __import__("planner.selection.movl", fromlist=["interpolate"]).interpolate(rep.T_base_tcp[0], rep.T_base_tcp[1], 1.0, 0.5)
    np.testing.assert_allclose(kinematics.fk(rep.robot, path)[:, :3, 3], Ts[:, :3, 3], atol=1e-9)
    assert s[-1] == pytest.approx(200.0)
    # a linear move through the wrist singularity with the wrist pinned to its side: stops, says where
    wps = [{"xyz_mm": [220, 0, 830], "noa": NOA, "pin": {"elbow": "up", "shoulder": "left"}},
           {"xyz_mm": [320, 0, 830], "noa": NOA, "motion": "movl", "pin": {"elbow": "up", "shoulder": "left"}}]
    sel = run_selection(parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": wps}), "uniform").selection
    assert sel.status == "infeasible"
    assert "linear move from waypoints[0] cannot keep a configuration" in sel.failed[0][1]
    assert "ULN: wrist singularity (|theta5| < 0.6 deg) at 0.0 mm" in sel.failed[0][1]


def test_movl_needs_full_orientations():
    from planner.errors import JobError
    job = parse_job({"robot": "lai6r", "waypoints": [{"xyz_mm": [270, 0, 830], "approach": [1, 0, 0]},
                                                     {"xyz_mm": [270, 50, 830], "noa": NOA, "motion": "movl"}]})
    with pytest.raises(JobError, match=r"waypoints\[1\].motion: movl needs a full orientation at its start"):
        run_selection(job)


def test_ties_break_to_the_lower_index():
    """Two identical candidates: the first is taken (documented rule)."""
    robot, cands, fj = random_job_candidates("lai6r", 3, seed=9, keep=3)
    dup = []
    for r in cands.rungs:
        dup.append(C.Rung(q=np.vstack([r.q, r.q]), branch=np.concatenate([r.branch, r.branch]),
                          sample=np.concatenate([r.sample, r.sample]), sin_theta5=np.concatenate([r.sin_theta5, r.sin_theta5]),
                          shoulder_m=np.concatenate([r.shoulder_m, r.shoulder_m]), elbow=np.concatenate([r.elbow, r.elbow]),
                          limit_margin=np.concatenate([r.limit_margin, r.limit_margin]), T_base_tcp=r.T_base_tcp))
    a = select(robot, cands, PROFILES["uniform"], robot.home, fj)
    b = select(robot, C.Candidates(rungs=dup), PROFILES["uniform"], robot.home, fj)
    np.testing.assert_array_equal(a.index, b.index)


def test_breakdown_sums_to_cost_with_movl_in_the_middle():
    """Regression: the movl term appearing at one rung only must not drop the other terms' shares."""
    wps = [{"xyz_mm": [270, -100, 880], "noa": NOA}, {"xyz_mm": [270, -100, 830], "noa": NOA},
           {"xyz_mm": [270, 100, 830], "noa": NOA, "motion": "movl"}, {"xyz_mm": [220, 0, 830], "noa": NOA}]
    job = parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": wps})
    for prof in ("uniform", "singularity-averse"):
        sel = run_selection(job, prof).selection
        assert sel.status == "ok"
        assert sum(sel.breakdown.values()) == pytest.approx(sel.cost, rel=1e-12)
        assert sel.breakdown["motion"] > 0


# ----------------------------------------------------------------------------- large rungs (issue 14)
def random_ladder(robot, W, K, seed):
    """Random candidates inside the limits (any branch id, singularity measures in (0.05, 1))."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower, robot.upper, (W, K, 6))
    br = rng.integers(0, 8, (W, K))
    m = rng.uniform(0.05, 1.0, (4, W, K))
    z = np.zeros(K, dtype=int)
    return C.Candidates(rungs=[C.Rung(q=q[i], branch=br[i], sample=z, sin_theta5=m[0, i], shoulder_m=m[1, i], elbow=m[2, i],
                                      limit_margin=m[3, i], T_base_tcp=np.zeros((1, 4, 4))) for i in range(W)])


@pytest.mark.parametrize("profile", ["uniform", "singularity-averse", "time", "all", "max_step"])
def test_blocked_recursion_equals_the_whole_matrices(profile):
    """Rungs larger than the block: the recursion in blocks of rows chooses the same indices with
    the same cost, bit for bit, as with each move's matrices whole (block larger than any move)."""
    from planner.selection.select import EDGE_BLOCK
    robot = load("kuka_kr6_r700_sixx", 0.0)
    prof = {"all": ALL_TERMS, "max_step": Profile("step", max_step_deg=(120.0,) * 6, wrist=1.0)}.get(profile) \
        or PROFILES[profile]
    K = 1100                                  # 1100 x 1100 moves: above the default block
    assert K * K > EDGE_BLOCK
    cands = random_ladder(robot, 4, K, seed=len(profile))
    fj = np.linspace(20, 100, 4)
    whole = select(robot, cands, prof, robot.home, fj, block=1 << 62)
    for block in (EDGE_BLOCK, 777, 1):        # default, rows of a few candidates, one row at a time
        part = select(robot, cands, prof, robot.home, fj, block=block)
        assert part.status == whole.status == "ok"
        np.testing.assert_array_equal(part.index, whole.index)
        assert part.cost == whole.cost and part.breakdown == whole.breakdown


def test_blocked_recursion_reports_the_same_infeasible_rung():
    robot = load("lai6r", 0.0)
    cands = random_ladder(robot, 3, 60, seed=1)
    tiny = Profile("tiny", max_step_deg=(0.01,) * 6)
    whole = select(robot, cands, tiny, robot.home, np.full(3, 100.0), block=1 << 62)
    part = select(robot, cands, tiny, robot.home, np.full(3, 100.0), block=100)
    assert whole.status == part.status == "infeasible" and whole.failed == part.failed


def test_blocked_recursion_bounds_the_peak_memory():
    """Two rungs of 3,000: the whole (3000, 3000) matrices of singularity-averse take ~0.36 GB
    (5 terms); in blocks the peak stays below 100 MB."""
    import tracemalloc
    robot = load("lai6r", 0.0)
    cands = random_ladder(robot, 2, 3000, seed=2)
    prof = PROFILES["singularity-averse"]
    select(robot, cands, prof, robot.home, np.full(2, 100.0))      # scipy imported, caches warm
    tracemalloc.start()
    try:
        sel = select(robot, cands, prof, robot.home, np.full(2, 100.0))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert sel.status == "ok"
    assert peak < 100e6, peak


def _approach_job(name, step, n_approach=1):
    wps = [{"xyz_mm": [450, -100, 300], "rpy_deg": [180, 0, 0]}]
    wps += [{"name": f"probe{i}", "xyz_mm": [450, 100 - 10 * i, 300], "approach": [0, 0, -1]} for i in range(n_approach)]
    return parse_job({"robot": name, "sampling": {"approach_step_deg": step}, "waypoints": wps})


def test_candidates_per_waypoint_are_bounded_before_ik():
    """approach_step_deg = 0.1: 3600 samples x 8 branches, refused from the sampling parameters alone
    (before any IK), naming each approach-only waypoint, the count, the limit and the step that fits."""
    import tracemalloc
    from planner.errors import JobError
    job = _approach_job("kuka_kr6_r700_sixx", 0.1, n_approach=20)
    tracemalloc.start()
    try:
        with pytest.raises(JobError) as exc:
            run_selection(job, "uniform")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6, peak
    text = str(exc.value)
    assert len(exc.value.errors) == 20 and "waypoints[0]" not in text
    assert exc.value.errors[0][0] == "waypoints[1] (probe0)" and exc.value.errors[-1][0] == "waypoints[20] (probe19)"
    msg = exc.value.errors[0][1]
    assert f"up to {8 * 3600:,} candidates" in msg and f"limit of {C.MAX_CANDIDATES:,} per waypoint" in msg
    assert "sampling.approach_step_deg = 0.1 deg" in msg and "approach_step_deg >= 0.58" in msg
    assert 8 * C.n_samples(0.58) <= C.MAX_CANDIDATES < 8 * C.n_samples(0.57)


def test_candidates_per_waypoint_are_bounded_after_ik_with_the_2pi_equivalents():
    """lai6r's wide joints give up to 32 candidates per sample: at 2.5 deg (144 samples, 1152 by the
    branches alone) the counted candidates exceed the limit, refused before they are expanded; the
    suggested step fits."""
    from planner.errors import JobError
    job = parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "sampling": {"approach_step_deg": 2.5},
                     "waypoints": [{"name": "probe", "xyz_mm": [300, 50, 600], "approach": [1, 0, 0]}]})
    with pytest.raises(JobError) as exc:
        run_selection(job, "uniform")
    (where, msg), = exc.value.errors
    assert where == "waypoints[0] (probe)"
    count = int(msg.split(" give ")[1].split(" candidates")[0].replace(",", ""))
    assert count > C.MAX_CANDIDATES and f"limit of {C.MAX_CANDIDATES:,}" in msg
    step = float(msg.split("approach_step_deg >= ")[1].split(" ")[0])
    fits = parse_job({**job.model_dump(exclude_none=True), "sampling": {"approach_step_deg": step}})
    rep = run_selection(fits, "uniform")
    assert rep.selection.status == "ok" and 0 < len(rep.candidates.rungs[0]) <= C.MAX_CANDIDATES


@pytest.mark.parametrize("name", ["lai6r", "kuka_kr6_r700_sixx", "fanuc_r2000ib", "abb_irb1200", "lai6r_b80",
                                  "fanuc_crx10ia",
                                  pytest.param("ur5e", marks=pytest.mark.xfail(strict=True, reason=(
                                      "known limit (issue 15 note): every UR joint spans +-360 deg, 64 2*pi "
                                      "equivalents per solution x 72 samples x 8 = 87,112 candidates, above the "
                                      "per-waypoint limit; a per-step edge limit would plan it (1.4 s, 44 MB "
                                      "measured between two full-orientation waypoints)")))])
def test_default_approach_step_is_within_the_limit(name):
    r = load(name, 0.0)
    q = (r.lower + r.upper) / 4
    T = kinematics.fk(r, q)
    job = parse_job({"robot": name, "tool": {"length_mm": 0}, "waypoints": [
        {"xyz_mm": list(T[:3, 3] * 1000), "approach": list(T[:3, 2])}]})
    rep = run_selection(job, "uniform")
    assert rep.selection.status == "ok" and len(rep.candidates.rungs[0]) <= C.MAX_CANDIDATES


def test_candidates_of_a_mixed_job_reach_their_targets_with_their_pins_and_samples():
    """candidates.build gathers every waypoint's rows at once (issue 17): on a job mixing full
    orientations, approach-only waypoints and pins, every candidate reaches its own waypoint's
    pose (FK), sample ``k`` is the k-th rotation about the tool axis, the pins hold, and each
    rung has every 2*pi variant inside the limits of the FK-checked IK solutions that pass its
    pins (counted by brute force over the shifts)."""
    import math

    from planner.job import resolve_robot, start_joints, targets
    from kinematics.labels import BRANCH_LABELS
    rng = np.random.default_rng(11)
    wps = []
    for i in range(12):
        wp = {"xyz_mm": [float(rng.uniform(230, 300)), float(rng.uniform(-120, 120)), float(rng.uniform(760, 880))]}
        if i % 3 == 2:
            wp["approach"] = [1.0, 0.0, 0.0]
        else:
            wp["noa"] = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}
        if i % 4 == 1:
            wp["pin"] = {"elbow": "up"}
        wps.append(wp)
    job = parse_job({"name": "mix", "robot": "lai6r", "tool": {"length_mm": 10}, "sampling": {"approach_step_deg": 30},
                     "waypoints": wps})
    robot = resolve_robot(job)
    T, has_rot = targets(job)
    cands = C.build(job, robot, T, has_rot, start_joints(job, robot))
    assert not cands.failed
    for i, (rung, wp) in enumerate(zip(cands.rungs, job.waypoints)):
        S = 1 if has_rot[i] else C.n_samples(30)
        assert len(rung.T_base_tcp) == S and np.allclose(rung.T_base_tcp, C.sample_about_z(T[i], 30 if S > 1 else 360))
        assert len(rung) > 0 and set(np.unique(rung.sample)) <= set(range(S))
        reach = kinematics.fk(robot, rung.q)
        assert np.allclose(reach, rung.T_base_tcp[rung.sample], atol=1e-9)
        if wp.pin is not None:
            assert all(BRANCH_LABELS[int(b)].elbow == "up" for b in rung.branch)
        # brute force: the in-limit 2*pi shifts of each FK-checked solution that passes the pins
        sol = kinematics.ik(robot, rung.T_base_tcp, q_ref=start_joints(job, robot), check=True)
        want = 0
        for s in range(S):
            for k in range(sol.q.shape[1]):
                if not sol.within_limits[s, k] or (wp.pin is not None and BRANCH_LABELS[int(sol.label_index[s, k])].elbow != "up"):
                    continue
                per_joint = [sum(1 for m in range(-3, 4)
                                 if robot.lower[j] - 1e-9 <= sol.q[s, k, j] + 2 * math.pi * m <= robot.upper[j] + 1e-9)
                             for j in range(6)]
                want += math.prod(per_joint)
        assert len(rung) == want, i


def test_candidates_flat_is_the_concatenation_of_the_rungs():
    """build() hands its gathered fields over as ``Candidates.flat`` (no second copy): they are
    the rungs' fields end to end, with the offsets of each rung, as the concatenation gives them."""
    from planner.job import resolve_robot, start_joints, targets
    job = parse_job({
        "name": "f", "robot": "lai6r", "tool": {"length_mm": 10},
        "waypoints": [{"xyz_mm": [270.0, float(y), 830.0], "noa": {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]},
                       **({"pin": {"wrist": "flip"}} if y > 0 else {})} for y in (-100, -50, 0, 50, 100)]})
    robot = resolve_robot(job)
    T, has_rot = targets(job)
    c = C.build(job, robot, T, has_rot, start_joints(job, robot))
    fresh = C.Candidates(rungs=c.rungs, failed=c.failed).flat     # computed by concatenation
    got = c.flat
    assert set(got) == set(fresh)
    for k in fresh:
        assert got[k].dtype == fresh[k].dtype and np.array_equal(got[k], fresh[k]), k


@pytest.mark.parametrize("pinned", [False, True])
def test_candidates_limit_margin_and_flat_with_and_without_pins(pinned):
    """Each candidate's ``limit_margin`` is the smallest distance of any joint to its limit,
    ``min_j min(q_j - lower_j, upper_j - q_j)`` (here in Python floats, joint by joint), and
    ``flat`` is the rungs end to end, on a job whose pins remove candidates and on one without
    pins (build then hands its rows over without a gather)."""
    from planner.job import resolve_robot, start_joints, targets
    noa = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}
    job = parse_job({"name": "m", "robot": "lai6r", "tool": {"length_mm": 10}, "sampling": {"approach_step_deg": 45},
                     "waypoints": [{"xyz_mm": [270.0, float(y), 830.0], **({"approach": [1.0, 0.0, 0.0]} if y == 0 else {"noa": noa}),
                                    **({"pin": {"elbow": "up"}} if pinned and y > 0 else {})}
                                   for y in (-100, -50, 0, 50, 100)]})
    robot = resolve_robot(job)
    T, has_rot = targets(job)
    c = C.build(job, robot, T, has_rot, start_joints(job, robot))
    assert not c.failed
    lower, upper = [float(x) for x in robot.lower], [float(x) for x in robot.upper]
    for rung in c.rungs:
        want = [min(min(q[j] - lower[j], upper[j] - q[j]) for j in range(6)) for q in rung.q.tolist()]
        assert rung.limit_margin.tolist() == want
    fresh = C.Candidates(rungs=c.rungs, failed=c.failed).flat
    for k in fresh:
        assert c.flat[k].dtype == fresh[k].dtype and np.array_equal(c.flat[k], fresh[k]), k
