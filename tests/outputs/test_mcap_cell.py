"""The cell in the MCAP log (``/cell``, a ``foxglove.SceneUpdate``): a job with obstacles, planned
and written by the pipeline, read back with the ``mcap`` library; each obstacle's primitive pose
and size against the job's numbers worked out here by hand (mm -> m, roll-pitch-yaw -> a
quaternion by the half-angle product formula, the work frame applied), the tool's cylinder against
forward kinematics of the flange and the TCP; the message validates against Foxglove's schema."""

import base64
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import kinematics
import robots
from kinematics.pinocchio_model import urdf_link_frames
from kinematics.transforms import quat_to_matrix
from planner.job import parse_job
from planner.outputs.files import write_outputs
from planner.outputs.mcap_log import OBSTACLE_RGBAS, TOOL_RGBA, load_schema
from planner.outputs.mcap_read import read_mcap
from planner.pipeline import plan

ROOT = Path(__file__).resolve().parents[2]
WORK_XYZ_MM, WORK_RPY_DEG = [10.0, 20.0, 0.0], [0.0, 0.0, 30.0]
TOOL_RADIUS_MM = 14.0
#: an ASCII STL tetrahedron (mm); the job scales it by MESH_SCALE
STL = """solid tet
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 50 0
  vertex 50 0 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 50 0 0
  vertex 0 0 50
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 50
  vertex 0 50 0
 endloop
endfacet
facet normal 1 1 1
 outer loop
  vertex 50 0 0
  vertex 0 50 0
  vertex 0 0 50
 endloop
endfacet
endsolid tet
"""
MESH_SCALE = 2.0


def _obstacles(stl: Path) -> list:
    return [
        {"name": "table", "shape": "box", "size_mm": [300.0, 600.0, 40.0], "xyz_mm": [550.0, 0.0, 300.0],
         "rpy_deg": [0.0, 0.0, 20.0]},
        {"name": "pillar", "shape": "cylinder", "radius_mm": 60.0, "length_mm": 900.0, "xyz_mm": [0.0, 600.0, 450.0],
         "rpy_deg": [10.0, 20.0, 30.0]},
        {"name": "ball", "shape": "sphere", "radius_mm": 80.0, "xyz_mm": [-400.0, -300.0, 900.0], "frame": "base"},
        {"name": "bracket", "shape": "mesh", "file": str(stl), "scale": MESH_SCALE, "xyz_mm": [-300.0, 400.0, 100.0],
         "quat_wxyz": [math.cos(0.3), 0.0, math.sin(0.3), 0.0], "frame": "base"},
    ]


@pytest.fixture(scope="module")
def cell_log(tmp_path_factory):
    d = tmp_path_factory.mktemp("cell")
    stl = d / "bracket.stl"
    stl.write_text(STL)
    job = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())
    job["work_frame"] = {"xyz_mm": WORK_XYZ_MM, "rpy_deg": WORK_RPY_DEG}
    job["tool"]["radius_mm"] = TOOL_RADIUS_MM
    job["obstacles"] = _obstacles(stl)
    p = plan(parse_job(job))
    write_outputs(p, d / "out", png=False, csv=False)
    return job, read_mcap(d / "out" / "trajectory.mcap"), stl


# --- by hand --------------------------------------------------------------------------------------


def _qmul(a, b):
    """Hamilton product of quaternions (w, x, y, z)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _q_rpy(rpy_deg):
    """Roll-pitch-yaw Z-Y-X (R = Rz(yaw) Ry(pitch) Rx(roll)) as the product of the three
    half-angle quaternions: (w, x, y, z)."""
    r, p, y = (math.radians(v) / 2 for v in rpy_deg)
    qx, qy, qz = [math.cos(r), math.sin(r), 0, 0], [math.cos(p), 0, math.sin(p), 0], [math.cos(y), 0, 0, math.sin(y)]
    return _qmul(_qmul(qz, qy), qx)


def _rotate(q, v):
    """v rotated by the unit quaternion q (w, x, y, z): q v q*."""
    w, x, y, z = q
    return _qmul(_qmul(q, [0.0, *v]), [w, -x, -y, -z])[1:]


def _expected_pose(ob):
    """(position m, quaternion w x y z) of an obstacle of the job in the robot base frame."""
    q = np.array(ob["quat_wxyz"]) if "quat_wxyz" in ob else _q_rpy(ob.get("rpy_deg", [0, 0, 0]))
    p = np.array(ob["xyz_mm"]) / 1000.0
    if ob.get("frame", "work") == "work":
        qw = _q_rpy(WORK_RPY_DEG)
        p = _rotate(qw, p) + np.array(WORK_XYZ_MM) / 1000.0
        q = _qmul(qw, q)
    return p, q


def _pose(pr):
    p, o = pr["position"], pr["orientation"]
    return np.array([p["x"], p["y"], p["z"]]), np.array([o["w"], o["x"], o["y"], o["z"]])


def _size(v):
    return np.array([v["x"], v["y"], v["z"]])


def _same_rotation(q, q_expected):
    assert abs(abs(float(np.dot(q, q_expected))) - 1.0) < 1e-12, (q, q_expected)    # q and -q are one rotation


# --- the tests ------------------------------------------------------------------------------------


def test_cell_topic_is_one_scene_update_at_the_start(cell_log):
    job, log, _ = cell_log
    assert log["schemas"]["/cell"]["name"] == "foxglove.SceneUpdate"
    assert json.loads(log["schemas"]["/cell"]["data"]) == load_schema("foxglove.SceneUpdate")
    (upd,) = log["messages"]["/cell"]
    start = json.loads(log["metadata"]["plan"]["json"])["start_time_ns"]
    assert log["log_times"]["/cell"] == log["publish_times"]["/cell"] == [start]
    ids = [e["id"] for e in upd["entities"]]
    assert ids == [o["name"] for o in job["obstacles"]] + ["tool"]
    for e in upd["entities"]:
        assert e["timestamp"]["sec"] * 1_000_000_000 + e["timestamp"]["nsec"] == start
        assert e["frame_locked"] and e["lifetime"] == {"sec": 0, "nsec": 0}
    tf_children = {t["child_frame_id"] for t in log["messages"]["/tf"][0]["transforms"]}
    tf_parents = {t["parent_frame_id"] for t in log["messages"]["/tf"][0]["transforms"]}
    frames = {e["id"]: e["frame_id"] for e in upd["entities"]}
    assert frames["tool"] == "link6" and "link6" in tf_children
    assert all(frames[o["name"]] == "base" for o in job["obstacles"]) and "base" in tf_parents


def test_each_obstacle_primitive_is_the_jobs_shape(cell_log):
    job, log, stl = cell_log
    ents = {e["id"]: e for e in log["messages"]["/cell"][0]["entities"]}
    for ob in job["obstacles"]:
        e = ents[ob["name"]]
        kinds = {k: len(e[k]) for k in ("cubes", "cylinders", "spheres", "models", "lines", "triangles", "arrows", "texts")}
        want = {"box": "cubes", "cylinder": "cylinders", "sphere": "spheres", "mesh": "models"}[ob["shape"]]
        assert kinds == {k: int(k == want) for k in kinds}, (ob["name"], kinds)
        (prim,) = e[want]
        p, q = _pose(prim["pose"])
        p_exp, q_exp = _expected_pose(ob)
        np.testing.assert_allclose(p, p_exp, rtol=0, atol=1e-12)
        _same_rotation(q, q_exp)
        if ob["shape"] == "box":
            np.testing.assert_allclose(_size(prim["size"]), np.array(ob["size_mm"]) / 1000.0, rtol=0, atol=1e-15)
        elif ob["shape"] == "cylinder":
            r, L = ob["radius_mm"] / 1000.0, ob["length_mm"] / 1000.0
            np.testing.assert_allclose(_size(prim["size"]), [2 * r, 2 * r, L], rtol=0, atol=1e-15)
            assert prim["bottom_scale"] == prim["top_scale"] == 1.0
        elif ob["shape"] == "sphere":
            np.testing.assert_allclose(_size(prim["size"]), [2 * ob["radius_mm"] / 1000.0] * 3, rtol=0, atol=1e-15)
        else:
            np.testing.assert_allclose(_size(prim["scale"]), [MESH_SCALE / 1000.0] * 3, rtol=0, atol=1e-15)
            assert prim["media_type"] == "model/stl" and prim["url"] == ""
            assert base64.b64decode(prim["data"]) == stl.read_bytes()
        c = prim["color"]
        assert 0 < c["a"] < 1, ob["name"]                                    # obstacles are translucent
    colours = [tuple(ents[o["name"]][k][0]["color"].values()) for o, k in
               zip(job["obstacles"], ("cubes", "cylinders", "spheres", "models"))]
    assert len(set(colours)) == len(colours) == 4 and set(colours) <= set(OBSTACLE_RGBAS)


def test_the_tool_cylinder_runs_from_the_flange_to_the_tcp(cell_log):
    """In ``link6``: put on the link6 frame of FK at some joints, the cylinder's axis is the
    segment flange -> TCP of the robot's FK (with no tool, then with the job's 10 mm tool)."""
    job, log, _ = cell_log
    (tool,) = [e for e in log["messages"]["/cell"][0]["entities"] if e["id"] == "tool"]
    (cyl,) = tool["cylinders"]
    assert not tool["cubes"] and not tool["models"]
    length = job["tool"]["length_mm"] / 1000.0
    r = TOOL_RADIUS_MM / 1000.0
    np.testing.assert_allclose(_size(cyl["size"]), [2 * r, 2 * r, length], rtol=0, atol=1e-12)
    c = cyl["color"]
    assert (c["r"], c["g"], c["b"], c["a"]) == TOOL_RGBA
    q = np.radians([10.0, -30.0, 20.0, 40.0, 60.0, -50.0])
    rob = robots.load("lai6r", tool_length_mm=job["tool"]["length_mm"])
    T_base_l6 = urdf_link_frames(rob, q[None])[0, 6]
    p, quat = _pose(cyl["pose"])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = quat_to_matrix(quat), p
    T_base_cyl = T_base_l6 @ T
    flange = kinematics.fk(robots.load("lai6r", tool_length_mm=0.0), q)[:3, 3]
    tcp = kinematics.fk(rob, q)[:3, 3]
    np.testing.assert_allclose(T_base_cyl[:3, 3], (flange + tcp) / 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(T_base_cyl[:3, 2], (tcp - flange) / np.linalg.norm(tcp - flange), rtol=0, atol=1e-9)


def test_the_cell_message_validates_against_foxglove_schema(cell_log):
    jsonschema_rs = pytest.importorskip("jsonschema_rs", reason="jsonschema-rs (a test dependency) is missing")
    _, log, _ = cell_log
    v = jsonschema_rs.validator_for(json.loads(log["schemas"]["/cell"]["data"]))
    (m,) = log["messages"]["/cell"]
    assert not [e.message for e in v.iter_errors(m)]
    bad = json.loads(json.dumps(m))
    del bad["entities"][0]["cubes"][0]["size"]
    assert not v.is_valid(bad)                                                # the validation has teeth


def test_a_job_without_a_cell_has_no_cell_topic(tmp_path):
    job = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())
    p = plan(parse_job(job))
    write_outputs(p, tmp_path / "out", png=False, csv=False)
    assert "/cell" not in read_mcap(tmp_path / "out" / "trajectory.mcap")["messages"]
