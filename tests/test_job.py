"""The job model: the paper job loads; bad input names the waypoint, the field and the value."""

import json
import re

import numpy as np
import pytest

import kinematics
from planner.errors import JobError
from planner.job import load_job, parse_job, start_joints, targets
from planner.selection.weights import PROFILES, get_profile

NOA = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}


def job(**over):
    d = {"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": [{"xyz_mm": [220, 0, 830], "noa": NOA}]}
    d.update(over)
    return d


def err(d) -> str:
    with pytest.raises(JobError) as exc:
        parse_job(d)
    return str(exc.value)


def test_paper_job_targets(tmp_path):
    import paper_data as P
    j = load_job("experiments/jobs/paper_box.toml")
    assert len(j.waypoints) == 8 and all(w.fj == 50 and w.pl == 10 and w.motion == "movj" for w in j.waypoints)
    T, has_rot = targets(j)
    assert has_rot.all()
    np.testing.assert_allclose(T[:, :3, 3] * 1000, P.TABLE4_XYZ_MM, atol=1e-12)
    # the same job as JSON
    p = tmp_path / "j.json"
    p.write_text(json.dumps(j.model_dump(mode="json")))
    T2, _ = targets(load_job(p))
    np.testing.assert_array_equal(T, T2)


def test_noa_not_orthonormal_message():
    wps = [{"xyz_mm": [220, 0, 830], "noa": NOA}] * 3 + [
        {"xyz_mm": [1, 2, 3], "noa": {"n": [1, 0, 0], "o": [0.02, float(np.sqrt(1 - 0.02 ** 2)), 0], "a": [0, 0, 1]}}]
    assert err(job(waypoints=wps)) == "waypoints[3].noa: vectors are not orthonormal (|n.o| = 0.02)"


@pytest.mark.parametrize("wp, want", [
    ({"xyz_mm": [1, 2, 3]}, "waypoints[0]: give exactly one orientation: noa, rpy_deg, quat_wxyz or approach (got none)"),
    ({"xyz_mm": [1, 2, 3], "noa": NOA, "rpy_deg": [0, 0, 0]}, "(got noa, rpy_deg)"),
    ({"xyz_mm": [1, 2], "rpy_deg": [0, 0, 0]}, "waypoints[0].xyz_mm: List should have at least 3 items"),
    ({"xyz_mm": [1, 2, "x"], "rpy_deg": [0, 0, 0]}, "waypoints[0].xyz_mm[2]: expected a number (mm), got 'x'"),
    ({"xyz_mm": [1, 2, float("nan")], "rpy_deg": [0, 0, 0]}, "waypoints[0].xyz_mm[2]: expected a finite number (mm), got nan"),
    ({"xyz_mm": [1, 2, 3], "rpy_deg": [0, 0, 0], "fj": 150}, "waypoints[0].fj: Input should be less than or equal to 100, got 150"),
    ({"xyz_mm": [1, 2, 3], "rpy_deg": [0, 0, 0], "pl": -1}, "waypoints[0].pl: Input should be greater than or equal to 0, got -1"),
    ({"xyz_mm": [1, 2, 3], "rpy_deg": [0, 0, 0], "motion": "movc"}, "waypoints[0].motion: Input should be 'movj' or 'movl', got 'movc'"),
    ({"xyz_mm": [1, 2, 3], "quat_wxyz": [1, 1, 0, 0]}, "waypoints[0]: quat_wxyz is not a unit quaternion"),
    ({"xyz_mm": [1, 2, 3], "approach": [0, 0, 2]}, "waypoints[0]: approach is not a unit vector"),
    ({"xyz_mm": [1, 2, 3], "rpy_deg": [0, 0, 0], "pin": {"elbow": "sideways"}}, "waypoints[0].pin.elbow: Input should be 'up' or 'down', got 'sideways'"),
    ({"xyz_mm": [1, 2, 3], "rpy_deg": [0, 0, 0], "colour": "red"}, "waypoints[0].colour: Extra inputs are not permitted"),
])
def test_waypoint_errors(wp, want):
    assert want in err(job(waypoints=[wp]))


def test_every_problem_reported_at_once():
    msg = err(job(waypoints=[{"xyz_mm": [1, 2, 3]}, {"xyz_mm": [1, 2, 3], "rpy_deg": [0, 0, 0], "fj": 0}]))
    assert msg.startswith("2 problems") and "waypoints[0]" in msg and "waypoints[1].fj" in msg


def test_size_limit():
    wps = [{"xyz_mm": [220, 0, 830], "noa": NOA}] * 11
    assert err(job(waypoints=wps, limits={"max_waypoints": 10})) == \
        "waypoints: 11 waypoints exceed the limit of 10 (limits.max_waypoints)"
    assert "at least 1 item" in err(job(waypoints=[]))


def test_robot_tool_start_profile_errors():
    from planner.job import resolve_robot
    with pytest.raises(JobError, match="robot: robot 'nope' is not in the library"):
        resolve_robot(parse_job(job(robot="nope")))
    assert "tool: give either length_mm or a transform" in err(job(tool={"length_mm": 10, "xyz_mm": [0, 0, 1]}))
    j = parse_job(job(start_deg=[0, 0, 100, 0, 0, 0]))
    from planner.job import resolve_robot as rr
    with pytest.raises(JobError, match=r"start_deg\[2\]: 100 deg is outside the limits of J3 \[-270, 90\]"):
        start_joints(j, rr(j))
    with pytest.raises(JobError, match="profile: unknown weight profile 'fast'"):
        get_profile("fast")


def test_full_tool_transform_and_work_frame():
    j = parse_job(job(tool={"xyz_mm": [0, 0, 10], "rpy_deg": [0, 0, 0]}, work_frame={"xyz_mm": [100, 0, 0], "rpy_deg": [0, 0, 90]}))
    T, _ = targets(j)
    np.testing.assert_allclose(T[0, :3, 3], [0.1, 0.22, 0.83], atol=1e-12)   # work x -> base y, shifted 100 mm
    from planner.job import resolve_robot
    r = resolve_robot(j)
    np.testing.assert_allclose(kinematics.fk(r, np.zeros(6))[:3, 3], [0.574, 0, 0.9755], atol=1e-12)


def test_user_profiles():
    p = get_profile("mine", {"mine": {"base": "paper", "wrist": 2.0, "joint_weights": [1, 1, 1, 2, 2, 2]}})
    assert p.name == "mine" and p.wrist == 2.0 and p.joint_weights == (1, 1, 1, 2, 2, 2) and p.motion == PROFILES["paper"].motion
    with pytest.raises(JobError, match=r"weights.bad.joint_weights: expected 6 numbers >= 0"):
        get_profile("bad", {"bad": {"joint_weights": [1, 2]}})
    with pytest.raises(JobError, match=r"weights.bad: unknown key\(s\) wrsit"):
        get_profile("bad", {"bad": {"wrsit": 1}})
    with pytest.raises(JobError, match=r"weights.bad: needs motion > 0 or time > 0"):
        get_profile("bad", {"bad": {"motion": 0}})
    assert {"paper", "uniform", "wrist-averse", "singularity-averse", "time"} <= set(PROFILES)


def test_readme_job_example_parses_and_plans():
    """The README's job example is a real job (documentation that drifts from code is a bug)."""
    import tomllib
    from pathlib import Path
    from planner.pipeline import run_selection
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    block = text.split("## Job files")[1].split("```toml")[1].split("```")[0]
    j = parse_job(tomllib.loads(block))
    assert j.weights["gentle"]["base"] == "wrist-averse"
    rep = run_selection(j, "gentle")
    assert rep.selection.status == "ok" and rep.profile.joint_weights == (5, 5, 3, 1, 1, 1)


@pytest.mark.parametrize("key, value, expected", [
    ("motion", "lots", "expected a number, got 'lots'"),
    ("wrist", True, "expected a number, got True"),
    ("joint_weights", [1, 1, "x", 1, 1, 1], "expected a list of numbers"),
    ("description", 5, "expected text, got 5"),
])
def test_a_weight_of_the_wrong_type_names_its_field(key, value, expected):
    """Regression (issue 14): a weight given as a string was a traceback on the CLI, 500 over HTTP."""
    from planner.pipeline import run_selection
    d = {"robot": "lai6r", "profile": "mine", "weights": {"mine": {key: value}},
         "waypoints": [{"xyz_mm": [400, 0, 700], "rpy_deg": [0, 180, 0]}]}
    with pytest.raises(JobError, match=rf"^weights\.mine\.{key}: {re.escape(expected)}"):
        run_selection(parse_job(d))     # refused when the job is read (since the catalogue's issue 14 fixes)


def test_a_weight_of_the_wrong_type_is_a_422_over_http(tmp_path):
    from fastapi.testclient import TestClient

    from planner.service import create_app
    with TestClient(create_app(tmp_path / "d")) as c:
        r = c.post("/v1/plan", json={"job": {"robot": "lai6r", "profile": "mine", "weights": {"mine": {"motion": "lots"}},
                                             "waypoints": [{"xyz_mm": [400, 0, 700], "rpy_deg": [0, 180, 0]}]}})
        assert r.status_code == 422 and "weights.mine.motion: expected a number" in r.json()["detail"]


def test_targets_batched_are_each_waypoints_own_pose():
    """targets() builds the n-o-a rotations and the positions of all waypoints at once: each
    pose is the work frame times the waypoint's own rotation (Waypoint.rotation) and position,
    bit for bit, whatever mix of noa, rpy_deg, quat_wxyz and approach the job has."""
    import numpy as np

    from planner.job import frame_with_z, parse_job, targets
    rng = np.random.default_rng(3)
    wps = []
    for i in range(24):
        wp = {"xyz_mm": [float(rng.uniform(200, 300)), int(rng.integers(-100, 100)), float(rng.uniform(700, 900))]}
        k = i % 4
        if k == 0:
            wp["noa"] = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}
        elif k == 1:
            wp["rpy_deg"] = [float(x) for x in rng.uniform(-30, 30, 3)]
        elif k == 2:
            q = rng.normal(size=4)
            wp["quat_wxyz"] = [float(x) for x in q / np.linalg.norm(q)]
        else:
            wp["approach"] = [1.0, 0.0, 0.0]
        wps.append(wp)
    job = parse_job({"name": "mix", "robot": "lai6r", "work_frame": {"xyz_mm": [10, -20, 5], "rpy_deg": [0, 0, 30]},
                     "waypoints": wps})
    T, has_rot = targets(job)
    W = job.work_frame.matrix()
    for i, wp in enumerate(job.waypoints):
        R = wp.rotation()
        assert has_rot[i] == (R is not None)
        Ti = np.eye(4)
        Ti[:3, :3] = R if R is not None else frame_with_z(np.array(wp.approach, dtype=float))
        Ti[:3, 3] = np.array(wp.xyz_mm) / 1000.0
        assert (W @ Ti).tobytes() == T[i].tobytes(), i
