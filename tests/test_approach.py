"""Approach and retract moves per waypoint (issue 16, item 5): the job's fields and their
errors, the expansion into plain waypoints (poses computed here by hand from the waypoint's
xyz, orientation and axis), a plan of the paper job with approaches and retracts on lai6r, the
program of every dialect read back from its text, the trajectory's TCP on the approach line at
its feed, a job in metres, and the selection's one configuration per group."""

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import kinematics
from planner.approach import Origin, expand
from planner.errors import JobError
from planner.job import parse_job
from planner.outputs.export import plan_json
from planner.pipeline import plan, run_selection
from planner.post import DIALECTS, JointMove, LinearMove, get_dialect, parse_files

PAPER = Path("experiments/jobs/paper_box.toml")
NOA = {"n": [0.0, 0.0, 1.0], "o": [0.0, -1.0, 0.0], "a": [1.0, 0.0, 0.0]}
R_NOA = np.column_stack([NOA["n"], NOA["o"], NOA["a"]])     # the paper job's TCP rotation (tool along +x)
#: the oblique approach axis of waypoint 2 in the TCP frame: 0.6 o - 0.8 a in the work frame
AXIS = [0.0, 0.6, -0.8]


def paper_dict(units_m: bool = False) -> dict:
    """The paper job with approaches and retracts: waypoint 2 ("3 right") approach 50 mm along
    an oblique axis and retract 30 mm at its own feeds, waypoint 4 ("5 left") approach 50 mm, waypoint 5
    ("6 down") retract 30 mm at its fl_mm_s; the return home at FJ100 (what every dialect can state)."""
    d = tomllib.loads(PAPER.read_text())
    d["return_home"] = {"fj": 100, "pl": 10}
    w = d["waypoints"]
    w[2].update(approach_mm=50.0, retract_mm=30.0, approach_axis=AXIS, approach_fl_mm_s=80.0, retract_fl_mm_s=40.0)
    w[4].update(approach_mm=50.0)
    w[5].update(retract_mm=30.0, fl_mm_s=60.0)
    if units_m:
        d["units"] = "m"
        d["tool"] = {"length_mm": d["tool"]["length_mm"] / 1000}
        for x in w:
            x["xyz_mm"] = [v / 1000 for v in x["xyz_mm"]]
            for k in ("approach_mm", "retract_mm", "approach_fl_mm_s", "retract_fl_mm_s", "fl_mm_s"):
                if k in x:
                    x[k] = x[k] / 1000
    return d


#: the expanded job by hand: (user's waypoint, role, motion, feed mm/s or None (the job's), PL)
EXPECTED = [(0, "target", "movj", None, 10), (1, "target", "movj", None, 10),
            (2, "approach", "movj", None, 0), (2, "target", "movl", 80.0, 0), (2, "retract", "movl", 40.0, 0),
            (3, "target", "movj", None, 10),
            (4, "approach", "movj", None, 0), (4, "target", "movl", None, 0),
            (5, "target", "movj", 60.0, 0), (5, "retract", "movl", 60.0, 0),
            (6, "target", "movj", None, 10), (7, "target", "movj", None, 10)]


def hand_point(xyz, R, axis, d):
    """T_work_tcp @ Trans(d * axis): the target's position plus d along the axis, turned into the work frame."""
    return np.asarray(xyz, float) + np.asarray(R, float) @ (d * np.asarray(axis, float))


def expected_points(d: dict) -> dict:
    """(user's waypoint, role) -> the position (mm, work frame) computed here from the job's dict."""
    out = {}
    for i, w in enumerate(d["waypoints"]):
        axis = w.get("approach_axis", [0.0, 0.0, -1.0])
        out[(i, "target")] = np.array(w["xyz_mm"], float)
        if "approach_mm" in w:
            out[(i, "approach")] = hand_point(w["xyz_mm"], R_NOA, axis, w["approach_mm"])
        if "retract_mm" in w:
            out[(i, "retract")] = hand_point(w["xyz_mm"], R_NOA, axis, w["retract_mm"])
    return out


@pytest.fixture(scope="module")
def paper_plan():
    return plan(parse_job(paper_dict()))


# ----------------------------------------------------------------------- the fields and their errors
def test_fields_parse_with_their_defaults():
    job = parse_job(paper_dict())
    w = job.waypoints
    assert (w[2].approach_mm, w[2].retract_mm, w[2].approach_axis) == (50.0, 30.0, AXIS)
    assert (w[2].approach_fl_mm_s, w[2].retract_fl_mm_s) == (80.0, 40.0)
    assert (w[4].approach_mm, w[4].retract_mm, w[4].approach_axis, w[4].approach_fl_mm_s) == (50.0, None, None, None)
    assert all(x.approach_mm is None and x.retract_mm is None for x in (w[0], w[1], w[3], w[6], w[7]))


def _errors(mod: dict, i: int = 1, orientation: dict | None = None) -> list:
    d = tomllib.loads(PAPER.read_text())
    if orientation is not None:
        d["waypoints"][i].pop("noa")
        d["waypoints"][i].update(orientation)
    d["waypoints"][i].update(mod)
    with pytest.raises(JobError) as exc:
        parse_job(d)
    return exc.value.errors


@pytest.mark.parametrize("mod, loc, words", [
    ({"approach_mm": 0.0}, "waypoints[3].approach_mm", "greater than 0"),
    ({"retract_mm": -5.0}, "waypoints[3].retract_mm", "greater than 0"),
    ({"approach_mm": True}, "waypoints[3].approach_mm", "expected a number (mm), got true"),
    ({"approach_mm": "50"}, "waypoints[3].approach_mm", "expected a number (mm), got '50'"),
    ({"approach_mm": 50.0, "approach_axis": [0.0, 0.0, -0.5]}, "waypoints[3].approach_axis",
     "not a unit vector (|a| = 0.5)"),
    ({"approach_mm": 50.0, "approach_axis": [0.0, 0.0]}, "waypoints[3].approach_axis", "at least 3"),
    ({"approach_mm": 50.0, "approach_axis": [0.0, 0.0, math.nan]}, "waypoints[3].approach_axis[2]", "finite"),
    ({"approach_axis": [0.0, 0.0, -1.0]}, "waypoints[3].approach_axis", "without approach_mm or retract_mm"),
    ({"approach_fl_mm_s": 50.0}, "waypoints[3].approach_fl_mm_s", "without approach_mm"),
    ({"retract_mm": 20.0, "approach_fl_mm_s": 50.0}, "waypoints[3].approach_fl_mm_s", "without approach_mm"),
    ({"approach_mm": 20.0, "retract_fl_mm_s": 50.0}, "waypoints[3].retract_fl_mm_s", "without retract_mm"),
    ({"approach_mm": 20.0, "approach_fl_mm_s": 0.0}, "waypoints[3].approach_fl_mm_s", "greater than 0"),
    ({"retract_mm": 20.0, "retract_fl_mm_s": -1.0}, "waypoints[3].retract_fl_mm_s", "greater than 0"),
    ({"approach_mm": 20.0, "approach_distance": 3}, "waypoints[3].approach_distance", "Extra inputs"),
])
def test_each_error_names_the_field_and_index(mod, loc, words):
    errs = _errors(mod, 3)
    assert len(errs) == 1, errs
    assert errs[0][0] == loc and words in errs[0][1], errs


def test_approach_needs_a_full_orientation():
    for key in ("approach_mm", "retract_mm"):
        errs = _errors({key: 40.0}, 2, orientation={"approach": [1.0, 0.0, 0.0]})
        assert errs == [(f"waypoints[2].{key}", "needs a full orientation (noa, rpy_deg or quat_wxyz), not approach "
                         "only: the line runs along the TCP's axes and keeps the target's orientation, got 40.0")]
    # no orientation at all: the orientation's own error, not a second one about the approach
    errs = _errors({"approach_mm": 40.0}, 2, orientation={})
    assert [loc for loc, _ in errs] == ["waypoints[2]"] and "exactly one orientation" in errs[0][1]


def test_every_problem_at_once():
    d = tomllib.loads(PAPER.read_text())
    d["waypoints"][1].update(approach_mm=-1.0)
    d["waypoints"][5].update(retract_mm=10.0, approach_axis=[1.0, 1.0, 0.0])
    with pytest.raises(JobError) as exc:
        parse_job(d)
    assert [loc for loc, _ in exc.value.errors] == ["waypoints[1].approach_mm", "waypoints[5].approach_axis"]
    assert "|a| = 1.41421356" in exc.value.errors[1][1]


def test_units_m_converts_the_lengths_and_feeds():
    mm, m = parse_job(paper_dict()), parse_job(paper_dict(units_m=True))
    assert m.converted_from == "m"
    for a, b in zip(mm.waypoints, m.waypoints):
        for k in ("xyz_mm", "approach_mm", "retract_mm", "approach_fl_mm_s", "retract_fl_mm_s", "fl_mm_s"):
            assert getattr(b, k) == pytest.approx(getattr(a, k)), k
        assert b.approach_axis == a.approach_axis       # a direction, not a length


# ----------------------------------------------------------------------- the expansion
def test_a_job_without_approaches_is_the_same_object():
    job = parse_job(tomllib.loads(PAPER.read_text()))
    ex, origin = expand(job)
    assert ex is job and origin == tuple(Origin(i, "target") for i in range(8))
    rep = run_selection(job)
    assert rep.job is job and rep.source_job is None and rep.user_job is job


def test_expansion_count_order_names_poses_feeds():
    d = paper_dict()
    job = parse_job(d)
    ex, origin = expand(job)
    assert [(o.waypoint, o.role) for o in origin] == [(i, r) for i, r, *_ in EXPECTED]
    assert [(w.motion, w.fl_mm_s, w.pl) for w in ex.waypoints] == [tuple(e[2:]) for e in EXPECTED]
    names = [w.name for w in ex.waypoints]
    assert names[2:5] == ["3 right approach", "3 right", "3 right retract"]
    assert names[6:8] == ["5 left approach", "5 left"] and names[8:10] == ["6 down", "6 down retract"]
    pts = expected_points(d)
    # waypoint 2 by hand: the oblique axis is 0.6 o - 0.8 a = (-0.8, -0.6, 0) in the work frame
    np.testing.assert_allclose(pts[(2, "approach")], [270 - 40.0, -100 - 30.0, 830.0])
    np.testing.assert_allclose(pts[(2, "retract")], [270 - 24.0, -100 - 18.0, 830.0])
    np.testing.assert_allclose(pts[(4, "approach")], [270 - 50.0, 100.0, 880.0])     # back along the tool (+x)
    for w, o in zip(ex.waypoints, origin):
        np.testing.assert_allclose(w.xyz_mm, pts[(o.waypoint, o.role)], atol=1e-12)
        assert w.noa == job.waypoints[o.waypoint].noa and w.fj == job.waypoints[o.waypoint].fj
        assert all(getattr(w, k) is None for k in ("approach_mm", "retract_mm", "approach_axis"))
    assert ex.waypoints[0] is job.waypoints[0]          # the plain waypoints as they are
    assert job.waypoints[2].approach_mm == 50.0          # the user's job is not changed


def test_expansion_with_rpy_unnamed_pins_and_durations():
    """A waypoint given by rpy_deg, unnamed, pinned, with a duration (the fixed law)."""
    rpy = [30.0, -20.0, 60.0]
    job = parse_job({"robot": "lai6r", "waypoints": [
        {"xyz_mm": [300.0, 50.0, 700.0], "rpy_deg": rpy, "approach_mm": 40.0, "retract_mm": 25.0,
         "approach_axis": [1.0, 0.0, 0.0], "pin": {"elbow": "up"}, "duration_s": 2.0, "pl": 20, "motion": "movl"},
        {"xyz_mm": [300.0, 0.0, 700.0], "rpy_deg": rpy, "motion": "movl", "duration_s": 1.0}]})
    ex, origin = expand(job)
    r, p, y = np.radians(rpy)
    Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    Rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    x_tcp = (Rz @ Ry @ Rx)[:, 0]         # the TCP's x axis in the work frame
    assert [w.name for w in ex.waypoints] == ["waypoints[0] approach", None, "waypoints[0] retract", None]
    np.testing.assert_allclose(ex.waypoints[0].xyz_mm, np.array([300.0, 50.0, 700.0]) + 40.0 * x_tcp, atol=1e-12)
    np.testing.assert_allclose(ex.waypoints[2].xyz_mm, np.array([300.0, 50.0, 700.0]) + 25.0 * x_tcp, atol=1e-12)
    assert all(w.pin == job.waypoints[0].pin for w in ex.waypoints[:3]) and ex.waypoints[3].pin is None
    assert [w.motion for w in ex.waypoints] == ["movl"] * 4
    # the approach corner between two linear moves keeps the user's PL (the dialect may blend it); so
    # does the retract, followed by a linear move; the target stops
    assert [w.pl for w in ex.waypoints] == [20, 0, 20, 10]
    # fixed law: the lines at the quintic whose peak speed is the feed (the job's 100 mm/s)
    assert [w.duration_s for w in ex.waypoints] == [2.0, pytest.approx(1.875 * 40 / 100),
                                                    pytest.approx(1.875 * 25 / 100), 1.0]


# ----------------------------------------------------------------------- the plan on lai6r
def group_indices(origin, i):
    return [k for k, o in enumerate(origin) if o.waypoint == i]


def test_the_group_keeps_one_configuration(paper_plan):
    rep = paper_plan.selection
    sel = rep.selection
    assert rep.user_job.waypoints[2].approach_mm == 50.0 and len(rep.job.waypoints) == 12
    for i in (2, 4, 5):
        ks = group_indices(rep.origin, i)
        assert len(ks) == (3 if i == 2 else 2)
        assert len({sel.labels[k].short for k in ks}) == 1, [sel.labels[k].short for k in ks]
        assert len({int(sel.branch[k]) for k in ks}) == 1
        # each label from the configuration itself: IK of its own FK, the branch it sits on
        for k in ks:
            sol = kinematics.ik(rep.robot, kinematics.fk(rep.robot, sel.q[k]), q_ref=sel.q[k])
            d = np.abs((sol.q - sel.q[k] + math.pi) % (2 * math.pi) - math.pi).max(axis=-1)   # 2*pi turns alike
            b = int(np.nanargmin(d))
            assert d[b] < 1e-6
            assert sol.labels[b].short == sel.labels[ks[0]].short


def test_the_selected_joints_reach_the_hand_points(paper_plan):
    rep = paper_plan.selection
    pts = expected_points(paper_dict())
    T = kinematics.fk(rep.robot, rep.selection.q)        # work frame = base frame in the paper job
    for k, o in enumerate(rep.origin):
        np.testing.assert_allclose(T[k, :3, 3] * 1000, pts[(o.waypoint, o.role)], atol=1e-6)
        np.testing.assert_allclose(T[k, :3, :3], R_NOA, atol=1e-9)


def test_plan_json_lists_the_moves_with_their_origin(paper_plan):
    d = json.loads(plan_json(paper_plan))
    assert d["job"]["waypoints"][2]["approach_mm"] == 50.0 and len(d["job"]["waypoints"]) == 8   # the user's job
    rows = d["selection"]["waypoints"]
    assert [(r["origin"]["waypoint"], r["origin"]["role"]) for r in rows] == [(i, r) for i, r, *_ in EXPECTED]
    moves = d["timing"]["moves"]
    assert [m["origin"] for m in moves[:12]] == [r["origin"] for r in rows] and moves[12]["origin"] is None
    assert moves[2]["to"] == "waypoints[2] (approach of '3 right')" and moves[3]["to"] == "waypoints[2]"
    assert moves[3]["motion"] == "movl" and moves[3]["feed_mm_s"] == pytest.approx(80.0)
    assert moves[4]["to"] == "waypoints[2] (retract of '3 right')" and moves[4]["feed_mm_s"] == pytest.approx(40.0)
    assert moves[12]["to"] == "return home"
    # the job of plan.json plans again to the same program (the expansion is not written back)
    assert plan(parse_job(d["job"])).program_text == paper_plan.program_text


# ----------------------------------------------------------------------- the programs, read from their text
def _plan_for(name):
    return plan(parse_job(paper_dict()), dialect=name)


@pytest.mark.parametrize("name", DIALECTS)
def test_program_text_has_the_approach_and_retract_moves(name):
    p = _plan_for(name)
    d = get_dialect(name)
    files = {f.rsplit(".", 1)[1]: text for f, text in p.program_files.items()}
    moves = parse_files(d, files)
    assert len(moves) == 13                                       # 12 expanded waypoints and the return home
    kinds = ["L" if isinstance(m, LinearMove) else "J" for m in moves]
    assert "".join(kinds) == "JJJLLJJLJLJJJ"
    fr = d.parse_frames(files[d.extension]) if d.states_frames else None
    T_base_work = fr.T_base_work if fr is not None else np.eye(4)      # the paper job's work frame is the base
    robot = p.selection.robot
    if fr is not None:        # the tool the text states is the job's 10 mm
        np.testing.assert_allclose(fr.T_flange_tcp[:3, 3], [0, 0, 0.010], atol=1e-9)
    pts = expected_points(paper_dict())

    def where_mm(m):
        """The TCP position in the work frame that the text commands (mm)."""
        if isinstance(m, LinearMove):
            return np.array(m.xyz_mm)
        T = np.linalg.inv(T_base_work) @ kinematics.fk(robot, np.radians(m.joints_deg))
        return T[:3, 3] * 1000

    for k, (i, role, *_) in enumerate(EXPECTED):
        np.testing.assert_allclose(where_mm(moves[k]), pts[(i, role)], atol=2e-3, err_msg=f"{name} move {k}")
    # (a LIN target with A1 = 0 exactly, on y = 0 here, is one KUKA's S/T cannot tell from A1 = 360
    # on lai6r's +-360 deg A1: the retracts are off y = 0)
    # the approach point is the target + 50 mm along the axis, the retract + 30 mm, from the text alone
    R_axis = R_NOA @ np.array(AXIS)
    np.testing.assert_allclose(where_mm(moves[2]) - where_mm(moves[3]), 50.0 * R_axis, atol=2e-3)
    np.testing.assert_allclose(where_mm(moves[4]) - where_mm(moves[3]), 30.0 * R_axis, atol=2e-3)
    np.testing.assert_allclose(where_mm(moves[6]) - where_mm(moves[7]), [-50.0, 0, 0], atol=2e-3)
    np.testing.assert_allclose(where_mm(moves[9]) - where_mm(moves[8]), [-30.0, 0, 0], atol=2e-3)
    assert [moves[k].fl_mm_s for k in (3, 4, 7, 9)] == [80.0, 40.0, 100.0, 60.0]
    assert moves[3].pl == 0 and moves[7].pl == 0                   # an exact stop at each target


# ----------------------------------------------------------------------- the trajectory on the line
def test_the_trajectory_follows_the_approach_line_at_its_feed(paper_plan):
    rep, traj = paper_plan.selection, paper_plan.trajectory
    pts = expected_points(paper_dict())
    feeds = {3: 80.0, 4: 40.0, 7: 100.0, 9: 60.0}                 # move index -> its feed (mm/s)
    for k, feed in feeds.items():
        o = rep.origin[k]
        a = pts[(o.waypoint, "approach")] if o.role == "target" else pts[(o.waypoint, "target")]
        b = pts[(o.waypoint, o.role)]
        t0, t1 = traj.segment_start[k], traj.segment_start[k] + traj.durations[k]
        s = (traj.t >= t0 - 1e-9) & (traj.t <= t1 + 1e-9)
        assert s.sum() > 10
        p = kinematics.fk(rep.robot, traj.q[s])[:, :3, 3] * 1000
        u = (b - a) / np.linalg.norm(b - a)
        along = (p - a) @ u
        off = np.linalg.norm((p - a) - along[:, None] * u, axis=1)
        assert off.max() < 0.1, (k, off.max())                                 # on the line within 0.1 mm
        assert along.min() > -0.1 and along.max() < np.linalg.norm(b - a) + 0.1   # on the segment
        np.testing.assert_allclose(p[0], a, atol=0.1)
        np.testing.assert_allclose(p[-1], b, atol=0.1)
        v = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.diff(traj.t[s])
        assert v.max() <= feed * 1.01, (k, v.max(), feed)
        assert v.max() > 0.5 * feed          # it is timed at its feed, not crawling
        # the orientation stays the target's along the line
        R = kinematics.fk(rep.robot, traj.q[s])[:, :3, :3]
        assert np.abs(R - R_NOA).max() < 1e-6


def test_a_job_in_metres_plans_the_same_moves(paper_plan):
    p = plan(parse_job(paper_dict(units_m=True)))
    np.testing.assert_allclose(p.selection.selection.q, paper_plan.selection.selection.q, atol=1e-9)
    assert p.program_text == paper_plan.program_text


# ----------------------------------------------------------------------- the user's words
def test_an_unreachable_approach_point_names_the_users_waypoint():
    d = paper_dict()
    d["waypoints"][4]["approach_mm"] = 3000.0
    rep = run_selection(parse_job(d))
    assert rep.selection.status != "ok"
    (k, why), = rep.selection.failed
    assert rep.origin[k] == (4, "approach")
    assert why.startswith("waypoints[4] (approach of '5 left'): beyond reach"), why
    with pytest.raises(JobError, match=r"waypoints\[4\] \(approach of '5 left'\): beyond reach"):
        plan(parse_job(d))


def test_a_feed_above_the_arm_names_the_users_field():
    d = paper_dict()
    d["waypoints"][2]["approach_fl_mm_s"] = 5000.0
    d["waypoints"][2]["retract_fl_mm_s"] = 6000.0
    with pytest.raises(JobError) as exc:
        plan(parse_job(d))
    errs = exc.value.errors
    assert [loc for loc, _ in errs] == ["waypoints[2].approach_fl_mm_s", "waypoints[2].retract_fl_mm_s"]
    assert "5000 mm/s is above the max TCP speed" in errs[0][1] and "at waypoints[2];" in errs[0][1]
    assert "at waypoints[2] (retract of '3 right');" in errs[1][1]


def test_fixed_law_times_the_lines_and_names_missing_durations():
    d = paper_dict()
    with pytest.raises(JobError) as exc:
        plan(parse_job(d), mode="fixed")
    assert [loc for loc, _ in exc.value.errors] == [f"waypoints[{i}].duration_s" for i in range(8)]   # one per user waypoint
    for w in d["waypoints"]:
        w["duration_s"] = 3.0
    p = plan(parse_job(d), mode="fixed")
    # the lines: 1.875 x length / feed, in whole control periods
    want = [1.875 * 50 / 80, 1.875 * 30 / 40, 1.875 * 50 / 100, 1.875 * 30 / 60]
    got = [p.trajectory.durations[k] for k in (3, 4, 7, 9)]
    assert np.all(np.array(got) >= want) and np.all(np.array(got) - want < p.trajectory.dt + 1e-9)


def test_every_output_file_is_written(paper_plan, tmp_path):
    """``sixr plan``'s files for a job with approaches: the log carries the user's job, the CSV
    every sample, the plot its moves."""
    from planner.outputs.files import write_outputs
    from planner.outputs.mcap_read import read_mcap
    names = {f.name for f in write_outputs(paper_plan, tmp_path / "out")}
    assert {"plan.json", "trajectory.csv", "trajectory.mcap", "joints.png", "program.nc"} <= names
    log = read_mcap(tmp_path / "out" / "trajectory.mcap")
    assert len(log["messages"]["/joint_states"]) == len(paper_plan.trajectory.t)
    job = json.loads(log["metadata"]["job"]["json"])
    assert len(job["waypoints"]) == 8 and job["waypoints"][2]["approach_mm"] == 50.0     # the job as given
    text = (tmp_path / "out" / "program.nc").read_text()
    assert text.count("MOVL") == 4 and "// waypoints[2] (retract of '3 right')" not in text   # both feeds given


def test_the_dump_leaves_out_approach_fields_not_given():
    """A job without approaches dumps as before the fields existed (plan.json, the MCAP log's
    recorded bytes); one with them dumps what it gives and reads back equal."""
    plain = parse_job(tomllib.loads(PAPER.read_text()))
    assert not {"approach_mm", "retract_mm", "approach_axis", "approach_fl_mm_s", "retract_fl_mm_s"} & \
        set(plain.model_dump(mode="json")["waypoints"][0])
    job = parse_job(paper_dict())
    d = json.loads(job.model_dump_json())
    assert d["waypoints"][4]["approach_mm"] == 50.0 and "retract_mm" not in d["waypoints"][4]
    assert parse_job(d) == job


def test_an_unnamed_waypoints_approach_is_named_by_its_index():
    d = {"robot": "lai6r", "waypoints": [
        {"xyz_mm": [300.0, 0.0, 700.0], "rpy_deg": [0.0, 180.0, 0.0]},
        {"xyz_mm": [300.0, 100.0, 700.0], "rpy_deg": [0.0, 180.0, 0.0], "approach_mm": 3000.0, "name": ""}]}
    rep = run_selection(parse_job(d))
    # the candidates stage says "waypoints[1] (waypoints[1] approach)": the user reads one name
    (_, why), = rep.selection.failed
    assert why.startswith("waypoints[1] (approach): beyond reach by ") and why.count("waypoints") == 1, why
    assert [w.name for w in rep.job.waypoints] == [None, "waypoints[1] approach", ""]
