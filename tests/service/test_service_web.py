"""The endpoints the browser page uses (planner/service/web.py, the /v1/ik flags), via TestClient."""

import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

import paper_data as P  # noqa: E402
from planner.service import create_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NOA = [0, 0, 1, 0, -1, 0, 1, 0, 0]


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    return TestClient(create_app(tmp_path_factory.mktemp("d")))


def test_page_and_static_files(client):
    r = client.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html") and "importmap" in r.text
    assert client.get("/web/js/main.js").status_code == 200
    assert client.get("/web/vendor/three/build/three.module.js").status_code == 200
    assert client.get("/web/nope.js").status_code == 404
    assert "/" not in client.get("/openapi.json").json()["paths"]


def test_urdf_endpoint_matches_the_kinematics(client):
    import robots
    from kinematics.pinocchio_model import urdf
    r = client.get("/v1/robots/lai6r/urdf", params={"tool_mm": 10})
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/xml")
    from planner.cell import urdf_collision
    r10 = robots.load("lai6r", tool_length_mm=10)
    assert r.text == urdf(r10, collision=urdf_collision(r10))     # the arm's shapes and the default tool
    tcp = ET.fromstring(r.text).find("joint[@name='tcp_joint']/origin").get("xyz")
    assert float(tcp.split()[2]) == pytest.approx(0.01)      # link6 is at the flange (b6): the 10 mm tool
    assert client.get("/v1/robots/nope/urdf").status_code == 404


def test_robot_view_joint_maps(client):
    lai = client.get("/v1/robots/lai6r").json()
    assert lai["urdf_joint_map"] == np.eye(6).tolist() and lai["joint_map"] == np.eye(6).tolist()
    assert lai["joint_names"] == ["J1", "J2", "J3", "J4", "J5", "J6"]
    assert client.get("/v1/robots/kuka_kr6_r700_sixx").json()["joint_names"] == ["A1", "A2", "A3", "A4", "A5", "A6"]   # the page's headings
    fan = client.get("/v1/robots/fanuc_r2000ib").json()
    assert fan["joint_map"][2][1:3] == [-1.0, -1.0] and fan["urdf_joint_map"] == fan["joint_map"]   # coupled J2/J3


def test_profiles_dialects_import(client):
    names = [p["name"] for p in client.get("/v1/profiles").json()]
    assert names[:2] == ["paper", "uniform"] and "time" in names
    assert client.get("/v1/dialects").json() == ["syntec", "kuka", "abb", "fanuc", "ur"]
    text = (ROOT / "experiments/jobs/paper_box.toml").read_text()
    assert client.post("/v1/job-import", json={"text": text}).json()["job"] == tomllib.loads(text)
    r = client.post("/v1/job-import", json={"text": "robot = [", "format": "toml"})
    assert r.status_code == 422 and r.json()["detail"].startswith("import: cannot parse the TOML text")
    r = client.post("/v1/job-import", json={"text": "[1, 2]", "format": "json"})
    assert r.status_code == 422 and "top level" in r.json()["detail"]


def test_ik_default_answer_is_unchanged_and_all_branches_adds_table6(client):
    body = {"robot": "lai6r", "tool_mm": 10, "xyz_mm": [220, 0, 830], "noa": NOA}
    plain = client.post("/v1/ik", json=body).json()
    full = client.post("/v1/ik", json={**body, "all_branches": True}).json()
    assert "branches" not in plain and full["solutions"] == plain["solutions"]     # every branch is in limits here
    rows = full["branches"]
    assert [b["branch"] for b in rows] == list(range(8))
    short = {"up": "U", "down": "D", "left": "L", "right": "R", "noflip": "N", "flip": "F"}
    assert [b["labels"]["short"] for b in rows] == [short[e] + short[s] + short[w] for _, _, (e, s, w) in P.TABLE6]
    for b, (_, paper_deg, _) in zip(rows, P.TABLE6):
        assert np.all(np.abs(np.array(b["joints_deg"]) - paper_deg) <= [1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-3])
        assert b["within_limits"] and b["outside_limits"] == []
    assert sum(b["variants"] for b in rows) == len(plain["solutions"])


def test_ik_flags_near_wrist_singular_branches_as_the_planner_warns(client):
    from planner.selection.select import NEAR_SINGULAR_DEG
    d = client.post("/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": [220, 0, 830], "noa": NOA,
                                    "all_branches": True}).json()
    for b in d["branches"] + d["solutions"]:
        t5 = abs(b["joints_deg"][4]) % 180
        assert b["singular"]["near_wrist"] == (min(t5, 180 - t5) < NEAR_SINGULAR_DEG), b
    assert sum(b["singular"]["near_wrist"] for b in d["branches"]) == 2   # U-L-N and U-L-F: theta5 = +-0.13 deg


def test_ik_all_branches_lists_out_of_limit_branches_with_their_joints(client):
    import robots
    body = {"robot": "puma560", "xyz_mm": [400, 200, 300], "rpy_deg": [0, 180, 0]}
    plain = client.post("/v1/ik", json=body).json()
    full = client.post("/v1/ik", json={**body, "all_branches": True}).json()
    assert full["solutions"][:len(plain["solutions"])] == plain["solutions"]
    extra = full["solutions"][len(plain["solutions"]):]
    assert extra and all(not s["within_limits"] and s["outside_limits"] for s in extra)
    r = robots.load("puma560")
    for s in extra:
        q = np.radians(s["joints_deg"])
        outside = [j for j in range(6) if not r.lower[j] - 1e-9 <= q[j] <= r.upper[j] + 1e-9]
        assert s["outside_limits"] == outside
    assert {b["branch"] for b in full["branches"] if not b["within_limits"]} == {s["branch"] for s in extra}


def test_ik_in_the_work_frame_equals_the_base_frame_target(client):
    import kinematics
    import robots
    from kinematics.transforms import rpy_to_matrix
    wf = {"xyz_mm": [100, -50, 200], "rpy_deg": [0, 0, 30]}
    T_bw = np.eye(4)
    T_bw[:3, :3], T_bw[:3, 3] = rpy_to_matrix(np.radians(wf["rpy_deg"])), np.array(wf["xyz_mm"]) / 1000
    T_wt = np.eye(4)
    T_wt[:3, :3], T_wt[:3, 3] = np.array(NOA).reshape(3, 3).T, [0.15, 0.02, 0.6]
    T_bt = T_bw @ T_wt
    local = client.post("/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": [150, 20, 600], "noa": NOA, "work_frame": wf,
                                        "all_branches": True}).json()
    base = client.post("/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": (T_bt[:3, 3] * 1000).tolist(),
                                       "noa": T_bt[:3, :3].T.ravel().tolist(), "all_branches": True}).json()
    assert len(local["branches"]) == len(base["branches"]) > 0
    np.testing.assert_allclose([b["joints_deg"] for b in local["branches"]], [b["joints_deg"] for b in base["branches"]], atol=1e-7)
    r = robots.load("lai6r", tool_length_mm=10)
    for b in local["branches"]:
        np.testing.assert_allclose(kinematics.fk(r, np.radians(b["joints_deg"])), T_bt, atol=1e-9)
    bad = client.post("/v1/ik", json={"robot": "lai6r", "xyz_mm": [1, 2, 3], "noa": NOA, "work_frame": {"xyz_mm": [1, 2]}})
    assert bad.status_code == 422 and bad.json()["detail"].startswith("work_frame.xyz_mm: ")


def test_every_file_the_page_loads_is_in_the_repository():
    """Follow the import map and every module's imports from index.html: each file must exist and
    be tracked by git (a .gitignore rule once dropped three.js's build/ folder from the commit, so
    a fresh clone served no three.module.js while the working tree looked fine)."""
    import re
    import shutil
    import subprocess
    web = ROOT / "planner/service/web"
    html = (web / "index.html").read_text()
    imap = json_loads_importmap(html)
    todo = [web / u for u in re.findall(r'(?:src|href)="/web/([^"]+)"', html)]
    todo += [web / v.removeprefix("/web/") for v in imap.values() if not v.endswith("/")]
    seen = set()
    while todo:
        f = todo.pop().resolve()
        if f in seen:
            continue
        seen.add(f)
        assert f.is_file(), f"{f.relative_to(ROOT)}: loaded by the page, missing"
        if f.suffix != ".js":
            continue
        for spec in re.findall(r"""(?:^|\n)\s*import\s[^'"]*?['"]([^'"]+)['"]""", f.read_text()):
            if spec.startswith("."):
                todo.append(f.parent / spec)
            else:
                prefix = max((k for k in imap if spec == k or (k.endswith("/") and spec.startswith(k))), key=len)
                todo.append(web / (imap[prefix] + spec[len(prefix):]).removeprefix("/web/"))
    assert web / "vendor/three/build/three.core.js" in seen and len(seen) > 10
    if shutil.which("git") and (ROOT / ".git").exists():
        rel = [str(f.relative_to(ROOT)) for f in seen]
        tracked = set(subprocess.run(["git", "ls-files", "--", *rel], cwd=ROOT, capture_output=True, text=True,
                                     check=True).stdout.split())
        assert not set(rel) - tracked, f"not tracked by git: {sorted(set(rel) - tracked)}"


def json_loads_importmap(html: str) -> dict:
    import json
    import re
    return json.loads(re.search(r'<script type="importmap">(.*?)</script>', html, re.S).group(1))["imports"]


def test_ik_fk_and_urdf_take_a_tool_transform(client):
    import robots
    from kinematics.transforms import make_transform, rpy_to_matrix
    from kinematics.pinocchio_model import urdf
    tool = {"xyz_mm": [0, 30, 120], "rpy_deg": [0, 20, 0]}
    T = make_transform(rpy_to_matrix(np.radians(tool["rpy_deg"])), np.array(tool["xyz_mm"]) / 1000)
    r = robots.load("kuka_kr6_r700_sixx", T_flange_tcp=T)
    fk = client.post("/v1/fk", json={"robot": r.name, "tool": tool, "joints_deg": [10, -80, 90, 20, 30, 40]}).json()
    import kinematics
    np.testing.assert_allclose(fk["T_base_tcp"], kinematics.fk(r, np.radians([10, -80, 90, 20, 30, 40])), atol=1e-12)
    ik = client.post("/v1/ik", json={"robot": r.name, "tool": tool, "xyz_mm": fk["xyz_mm"],
                                     "noa": fk["noa"]["n"] + fk["noa"]["o"] + fk["noa"]["a"]}).json()
    assert any(np.allclose(s["joints_deg"], [10, -80, 90, 20, 30, 40], atol=1e-6) for s in ik["solutions"])
    u = client.get(f"/v1/robots/{r.name}/urdf", params={"tool_xyz_mm": "0,30,120", "tool_rpy_deg": "0,20,0"})
    from planner.cell import urdf_collision
    assert u.status_code == 200 and u.text == urdf(r, collision=urdf_collision(r))
    bad = client.post("/v1/ik", json={"robot": r.name, "tool": {"length_mm": 5, "rpy_deg": [0, 0, 0]}, "xyz_mm": [1, 2, 3],
                                      "rpy_deg": [0, 0, 0]})
    assert bad.status_code == 422 and bad.json()["detail"].startswith("tool: give either length_mm or a transform")
    both = client.post("/v1/fk", json={"robot": r.name, "tool": tool, "tool_mm": 5, "joints_deg": [0] * 6})
    assert both.status_code == 422 and both.json()["detail"] == "tool: give tool_mm or tool, not both"
    assert client.get(f"/v1/robots/{r.name}/urdf", params={"tool_xyz_mm": "0,x"}).status_code == 422
