"""The cell in the endpoints the page uses (via TestClient): ``POST /v1/ik`` marks the
configurations that break the clearance with what they hit, against geometry worked out here
(a sphere beside one configuration's elbow, from FK and the robot file's link radius; another
configuration far from it by a bound on every link); ``POST /v1/cell`` gives the obstacles in the
base frame (the work frame applied by hand) and the tool's cylinder in ``link6``."""

import math

import numpy as np
import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

import robots  # noqa: E402
from kinematics.pinocchio_model import urdf_link_frames  # noqa: E402

NOA = [0, 0, 1, 0, -1, 0, 1, 0, 0]
BODY = {"robot": "lai6r", "tool_mm": 10, "xyz_mm": [220, 0, 830], "noa": NOA, "all_branches": True}
BALL_MM = 30.0
GAP_MM = 4.0            # the ball's surface from link2's capsule: inside the default 10 mm clearance


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    from planner.service import create_app
    with TestClient(create_app(tmp_path_factory.mktemp("cell") / "data")) as c:
        yield c


def _seg_dist(c, a, b):
    d = b - a
    t = 0.0 if not d @ d else float(np.clip((c - a) @ d / (d @ d), 0.0, 1.0))
    return float(np.linalg.norm(c - (a + t * d)))


def test_a_sphere_beside_an_elbow_marks_that_configuration_only(client):
    rob = robots.load("lai6r", tool_length_mm=10)
    plain = client.post("/v1/ik", json=BODY).json()
    assert "clearance_mm" not in plain and all("collision" not in b for b in plain["branches"] + plain["solutions"])
    first = plain["branches"][0]
    F = urdf_link_frames(rob, np.radians(first["joints_deg"])[None])[0]
    elbow = F[3, :3, 3]                        # link3's origin: on the elbow axis, where link2's capsule ends
    # this arm at this pose lies in the base's x-z plane: a ball offset along y is nearest the elbow itself
    assert np.allclose(F[:, 1, 3], 0.0, atol=1e-9)
    r2 = float(rob.collision.radius_m[2]) * 1000.0      # link2's radius from lai6r.toml [collision]
    r3 = float(rob.collision.radius_m[3]) * 1000.0
    assert r2 > r3
    centre = elbow * 1000.0 + [0.0, BALL_MM + r2 + GAP_MM, 0.0]
    ball = {"name": "ball", "shape": "sphere", "radius_mm": BALL_MM, "xyz_mm": centre.tolist(), "frame": "base"}
    ans = client.post("/v1/ik", json={**BODY, "obstacles": [ball], "self_collision": False})
    assert ans.status_code == 200, ans.text
    d = ans.json()
    assert d["clearance_mm"] == 10.0
    rows = d["branches"]
    assert [r["joints_deg"] for r in rows] == [r["joints_deg"] for r in plain["branches"]]
    c = centre / 1000.0
    # a bound on every link's capsule: within max(|a|, ..) of the chords between the URDF frame
    # origins (each hop is one D-H a or b, or an L of an a and a b: its corner lies within the
    # shorter leg of the chord), plus the largest link radius
    ch = rob.chain
    corner = max(min(abs(ch.a[i]), abs(ch.b[i + 1])) for i in range(5))
    reach = float(rob.collision.radius_m.max()) + corner
    marked = far = 0
    for row in rows:
        Fr = urdf_link_frames(rob, np.radians(row["joints_deg"])[None])[0]
        if np.allclose(Fr[3, :3, 3], elbow, atol=1e-9):            # this elbow: the ball is 4 mm off link2
            assert row["collision"] is not None, row
            assert row["collision"]["hits"] == ["link2", "ball"]
            assert row["collision"]["distance_mm"] == pytest.approx(GAP_MM, abs=1e-6)
            marked += 1
        else:
            o = Fr[:, :3, 3]
            gap = min(_seg_dist(c, o[k], o[k + 1]) for k in range(len(o) - 1)) - BALL_MM / 1000.0 - reach
            assert gap > 0.010, (row["labels"], gap)                  # every link farther than the clearance
            assert row["collision"] is None, row
            far += 1
    assert marked >= 1 and far >= 1
    # the solutions (2*pi variants) carry the same marks as their branch
    by_branch = {r["branch"]: r["collision"] for r in rows}
    for sol in d["solutions"]:
        mark = by_branch[sol["branch"]]
        assert (sol["collision"] is None) == (mark is None), sol
        if mark is not None:
            assert sol["collision"]["hits"] == mark["hits"]
            assert sol["collision"]["distance_mm"] == pytest.approx(mark["distance_mm"], abs=1e-9)
    # link3 when link2 may touch the ball: its radius is smaller, the gap larger (19 mm: marked
    # under a 25 mm clearance)
    ans = client.post("/v1/ik", json={**BODY, "self_collision": False, "clearance_mm": 25.0,
                                      "obstacles": [{**ball, "allowed_contacts": ["link2"]}]}).json()
    hit = ans["branches"][first["branch"]]["collision"]
    assert hit["hits"] == ["link3", "ball"] and hit["distance_mm"] == pytest.approx(r2 + GAP_MM - r3, abs=1e-6)
    # a clearance below the gap: no mark
    ans = client.post("/v1/ik", json={**BODY, "self_collision": False, "clearance_mm": GAP_MM - 0.5,
                                      "obstacles": [ball]}).json()
    assert all(r["collision"] is None for r in ans["branches"])


def test_self_collision_alone_is_a_cell(client):
    ans = client.post("/v1/ik", json={**BODY, "self_collision": True}).json()
    assert ans["clearance_mm"] == 10.0 and all("collision" in r for r in ans["branches"] + ans["solutions"])


def test_bad_cell_fields_name_the_field(client):
    cases = [
        ([{"name": "b", "shape": "box", "size_mm": [1, 2, 3], "xyz_mm": [0, 0, 3000]},
          {"name": "b", "shape": "sphere", "radius_mm": 3, "xyz_mm": [0, 0, 3000]}], "obstacles[1].name: 'b' is also"),
        ([{"name": "m", "shape": "mesh", "file": "/no/such/file.stl"}], "obstacles[0].file: 'm': mesh file"),
        ([{"name": "b", "shape": "box", "radius_mm": 3}], "obstacles[0]: 'b': a box takes size_mm"),
        ([{"name": "b", "shape": "sphere", "radius_mm": 50, "frame": "base"}], "obstacles[0]: 'b' is within the clearance"),
    ]
    for obstacles, start in cases:
        r = client.post("/v1/ik", json={**BODY, "obstacles": obstacles})
        assert r.status_code == 422 and r.json()["detail"].startswith(start), r.text
    r = client.post("/v1/ik", json={**BODY, "clearance_mm": -1, "self_collision": True})
    assert r.status_code == 422 and r.json()["detail"].startswith("clearance_mm:"), r.text


def test_the_cell_endpoint_draws_the_obstacles_in_base_and_the_tool_in_link6(client):
    wf, yaw = [100.0, -50.0, 20.0], 30.0
    box = {"name": "box", "shape": "box", "size_mm": [100, 200, 300], "xyz_mm": [400, 10, 0], "rpy_deg": [0, 0, 20]}
    cyl = {"name": "post", "shape": "cylinder", "radius_mm": 40, "length_mm": 500, "xyz_mm": [-300, 300, 250],
           "frame": "base"}
    r = client.post("/v1/cell", json={"robot": "lai6r", "tool": {"length_mm": 150, "radius_mm": 25},
                                      "work_frame": {"xyz_mm": wf, "rpy_deg": [0, 0, yaw]}, "obstacles": [box, cyl]})
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["active"] and d["clearance_mm"] == 10.0
    b, p = d["obstacles"]
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    x, y, z = box["xyz_mm"]
    assert b["frame"] == "base" and b["kind"] == "box" and b["dims_m"] == pytest.approx([0.1, 0.2, 0.3], abs=1e-15)
    np.testing.assert_allclose(np.array(b["T"])[:3, 3], np.array([c * x - s * y + wf[0], s * x + c * y + wf[1], z + wf[2]]) / 1000,
                               rtol=0, atol=1e-12)
    t = math.radians(yaw + 20.0)                # the work frame's yaw and the box's own, about one z axis
    np.testing.assert_allclose(np.array(b["T"])[:3, :3], [[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]],
                               rtol=0, atol=1e-12)
    assert p["frame"] == "base" and p["kind"] == "cylinder" and p["dims_m"] == pytest.approx([0.04, 0.5], abs=1e-15)
    np.testing.assert_allclose(p["T"], [[1, 0, 0, -0.3], [0, 1, 0, 0.3], [0, 0, 1, 0.25], [0, 0, 0, 1]], rtol=0, atol=1e-12)
    tool = d["tool"]
    assert tool["frame"] == "link6" and tool["kind"] == "cylinder" and tool["dims_m"] == pytest.approx([0.025, 0.15], abs=1e-15)
    # put on link6 of FK, the cylinder runs from the flange to the TCP
    q = np.radians([20.0, -10.0, 30.0, 40.0, -50.0, 60.0])
    rob = robots.load("lai6r", tool_length_mm=150)
    import kinematics
    T = urdf_link_frames(rob, q[None])[0, 6] @ np.array(tool["T"])
    flange, tcp = kinematics.fk(robots.load("lai6r", tool_length_mm=0), q)[:3, 3], kinematics.fk(rob, q)[:3, 3]
    np.testing.assert_allclose(T[:3, 3], (flange + tcp) / 2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(T[:3, 2], (tcp - flange) / 0.15, rtol=0, atol=1e-9)
    # no obstacles: not active, the tool still drawn
    d = client.post("/v1/cell", json={"robot": "lai6r", "tool_mm": 10}).json()
    assert not d["active"] and d["obstacles"] == [] and d["tool"]["dims_m"] == pytest.approx([0.01, 0.01])
