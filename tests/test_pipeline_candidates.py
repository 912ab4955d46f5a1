"""plan() drops the candidates once the path is chosen (issue 17: 48 MB of a 10,000-waypoint
plan's 130); what the later stages and the outputs read of them lives on in the selection
(``branch``, ``sin_theta5``, ``candidate_counts``). These tests hold those fields to the
candidates themselves (a report of :func:`run_selection` keeps them), the branch also to the
IK of the chosen configuration's own pose, and a plan's outputs to what the candidates say."""

import math

import numpy as np
import pytest

import kinematics
from kinematics.labels import BRANCH_LABELS
from planner.job import load_job, parse_job
from planner.outputs.report import selection_dict, selection_table
from planner.pipeline import plan, run_selection, time_selection

NOA = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}


def mixed_job() -> dict:
    """Full orientations, approach-only waypoints (sampled about the tool axis) and pins."""
    rng = np.random.default_rng(5)
    wps = []
    for i in range(9):
        wp = {"xyz_mm": [float(rng.uniform(230, 300)), float(rng.uniform(-120, 120)), float(rng.uniform(760, 880))]}
        if i % 3 == 2:
            wp["approach"] = [1.0, 0.0, 0.0]
        else:
            wp["noa"] = NOA
        if i % 4 == 1:
            wp["pin"] = {"elbow": "up"}
        wps.append(wp)
    return {"name": "mix", "robot": "lai6r", "tool": {"length_mm": 10}, "sampling": {"approach_step_deg": 30},
            "waypoints": wps}


def linear_job() -> dict:
    """Joint and linear moves (the time law reads the chosen branch of each linear move)."""
    wps = [{"xyz_mm": [270.0, y, z], "noa": NOA, **({"motion": "movl", "fl_mm_s": 100.0} if k % 2 else {})}
           for k, (y, z) in enumerate([(-80.0, 800.0), (-20.0, 820.0), (40.0, 840.0), (90.0, 800.0), (0.0, 780.0)])]
    return {"name": "lin", "robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": wps}


JOBS = {"paper": lambda: load_job("experiments/jobs/paper_box.toml"), "mixed": lambda: parse_job(mixed_job()),
        "linear": lambda: parse_job(linear_job())}


def _ik_branch(robot, q: np.ndarray) -> int:
    """The label of the IK solution of ``q``'s own pose that is ``q`` (2*pi turns alike)."""
    sol = kinematics.ik(robot, kinematics.fk(robot, q), q_ref=q)
    d = np.abs((sol.q - q + math.pi) % (2 * math.pi) - math.pi).max(axis=-1)
    k = int(np.nanargmin(np.where(np.isnan(d), np.inf, d)))
    assert d[k] < 1e-7
    return int(sol.label_index[k])


@pytest.mark.parametrize("name", sorted(JOBS))
def test_the_selection_keeps_what_is_read_of_the_candidates(name):
    rep = run_selection(JOBS[name]())
    sel = rep.selection
    assert sel.status == "ok" and rep.candidates is not None
    rungs = rep.candidates.rungs
    assert sel.candidate_counts.tolist() == [len(r.q) for r in rungs]
    for i, r in enumerate(rungs):
        k = int(sel.index[i])
        assert int(sel.branch[i]) == int(r.branch[k])
        assert float(sel.sin_theta5[i]) == float(r.sin_theta5[k])       # the same number, not a recomputation
        assert BRANCH_LABELS[int(sel.branch[i])] == sel.labels[i]
        assert int(sel.branch[i]) == _ik_branch(rep.robot, sel.q[i])
        # |sin theta5| of the chosen joints themselves (D-H theta5 = offset + sign * q5)
        ch = rep.robot.chain
        theta5 = float(ch.theta_offset[4]) + float(ch.joint_map[4, 4]) * float(sel.q[i, 4])
        assert float(sel.sin_theta5[i]) == pytest.approx(abs(math.sin(theta5)), abs=1e-9)


def test_an_unreachable_selection_counts_its_candidates():
    job = mixed_job()
    job["waypoints"][4] = {"xyz_mm": [2000.0, 0.0, 800.0], "noa": NOA}       # beyond reach
    rep = run_selection(parse_job(job))
    sel = rep.selection
    assert sel.status == "unreachable"
    assert sel.candidate_counts.tolist() == [len(r.q) for r in rep.candidates.rungs]
    assert sel.candidate_counts[4] == 0 and (sel.candidate_counts[:4] > 0).all()
    assert (sel.branch == -1).all() and np.isnan(sel.sin_theta5).all()


@pytest.mark.parametrize("trim", [False, True])
@pytest.mark.parametrize("name", sorted(JOBS))
def test_a_plan_drops_the_candidates_and_says_what_they_said(name, trim, monkeypatch):
    """The plan's report has no candidates; its plan.json rows and selection table give each
    waypoint's candidate count and the chosen candidate's sin(theta5) as the candidates do (a
    report of run_selection, which keeps them), and its trajectory is the one timed from that
    report, bit for bit; with the freed heap given back to the system (``trim``, as a large plan
    does) or not."""
    import planner.pipeline as pipeline
    if trim:
        monkeypatch.setattr(pipeline, "TRIM_CANDIDATES", 0)
    job = JOBS[name]()
    p = plan(job)
    rep = run_selection(job)
    assert p.selection.candidates is None and rep.candidates is not None
    sel = rep.selection
    kept = p.selection.selection
    for f in ("q", "index", "branch", "sin_theta5", "candidate_counts", "motion_per_joint_deg", "motion_cost_per_joint"):
        a, b = getattr(kept, f), getattr(sel, f)
        assert a.dtype == b.dtype and np.array_equal(a, b), f
    assert kept.labels == sel.labels and np.array_equal(p.selection.T_base_tcp, rep.T_base_tcp)
    assert (kept.cost, kept.breakdown, kept.warnings) == (sel.cost, sel.breakdown, sel.warnings)
    rows = selection_dict(p.selection)["waypoints"]
    for i, row in enumerate(rows):
        r = rep.candidates.rungs[i]
        assert row["candidates"] == len(r.q)
        assert row["sin_theta5"] == float(r.sin_theta5[sel.index[i]])
    table = selection_table(p.selection).splitlines()
    for i, r in enumerate(rep.candidates.rungs):
        assert table[3 + i].split()[-1] == str(len(r.q))
    rh = job.return_home
    traj = time_selection(rep, return_home_fj=rh.fj if rh is not None else None,
                          return_home_pl=rh.pl if rh is not None else 10, dialect=p.dialect)
    for f in ("t", "q", "qd", "qdd", "jerk"):
        assert np.array_equal(getattr(p.trajectory, f), getattr(traj, f)), f


def test_the_heap_trim_is_glibcs_or_nothing(monkeypatch):
    """malloc_trim(0) on Linux (the C library's; a process without it: nothing), nothing elsewhere;
    the memory in use keeps its values."""
    import planner.pipeline as pipeline
    a = np.arange(1 << 20, dtype=float)
    b = a.copy()
    pipeline._trim_heap()
    assert np.array_equal(a, b)
    monkeypatch.setattr("sys.platform", "darwin")
    import ctypes
    monkeypatch.setattr(ctypes, "CDLL", lambda *_: (_ for _ in ()).throw(AssertionError("not on darwin")))
    pipeline._trim_heap()


@pytest.mark.parametrize("threshold, trims", [(0, ["select", "timing"]), (10**9, [])])
def test_a_large_plan_gives_the_heap_back_after_the_selection_and_after_the_time_law(threshold, trims, monkeypatch):
    """The two trims of a large plan (planner.pipeline._large): after the selection's candidates
    are dropped and after the time law, before the program stage; none for a small plan. The
    figures that decided them are in _large's docstring (peak RSS, measured)."""
    import planner.pipeline as pipeline
    monkeypatch.setattr(pipeline, "TRIM_CANDIDATES", threshold)
    seen, stage = [], []
    monkeypatch.setattr(pipeline, "_trim_heap", lambda: seen.append(stage[-1]))
    plan(JOBS[sorted(JOBS)[0]](), on_stage=stage.append)
    assert seen == trims
