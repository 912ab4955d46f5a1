"""The URDF's collision elements against the cell: pinocchio reads the URDF we write (its own
parser, frames and coal distances) and must find, per link and obstacle, the distances that
:func:`planner.cell.check.distances` computes from our capsules (an independent check of the
link frames, the capsule conventions and the distances), and every link carries as many
``<collision>`` elements as it has shapes."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import robots
from kinematics.pinocchio_model import pinocchio_q, urdf
from planner.cell import LINKS, arm_shapes, build_cell, urdf_collision
from planner.cell.check import distances
from planner.job import parse_job

pin = pytest.importorskip("pinocchio")
coal = pytest.importorskip("coal")

#: lai6r (the paper's arm), ur5e (three parallel axes, negative a), a coupled J2/J3 arm
ROBOTS = ["lai6r", "ur5e", "fanuc_crx10ia", "abb_irb2400"]


def _rot(rpy_deg):
    r, p, y = np.radians(rpy_deg)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


def _reach_scale(robot):
    return float(np.abs(robot.chain.a).sum() + np.abs(robot.chain.b[1:]).sum())   # m


@pytest.mark.parametrize("name", ROBOTS)
def test_pinocchio_on_the_urdf_finds_the_cells_distances(name):
    s = _reach_scale(robots.load(name))
    job_obs, pin_obs = _obstacles_scaled(s)
    job = parse_job({"name": "t", "robot": name, "self_collision": False, "obstacles": job_obs,
                     "tool": {"length_mm": 120.0, "radius_mm": 25.0},
                     "waypoints": [{"name": "a", "xyz_mm": [400.0, 0.0, 400.0], "rpy_deg": [0.0, 90.0, 0.0]}]})
    robot = robots.load(name, tool_length_mm=120.0)
    cell = build_cell(job, robot)
    text = urdf(robot, collision=urdf_collision(robot, tool_radius_mm=25.0))
    model = pin.buildModelFromXML(text)
    gmodel = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
    n_arm = len(gmodel.geometryObjects)
    for oname, T, g in pin_obs:
        gmodel.addGeometryObject(pin.GeometryObject(oname, 0, pin.SE3(T[:3, :3], T[:3, 3]), g))
    gmodel.addAllCollisionPairs()
    link_of = [model.frames[o.parentFrame].name if k < n_arm else o.name for k, o in enumerate(gmodel.geometryObjects)]
    for k in reversed(range(len(gmodel.collisionPairs))):     # pairs of one link say nothing
        cp = gmodel.collisionPairs[k]
        if link_of[cp.first] == link_of[cp.second]:
            gmodel.removeCollisionPair(cp)
    gdata = gmodel.createData()
    for req in gdata.distanceRequests:     # GJK to well below the 1e-6 m compared
        req.gjk_tolerance = 1e-10
    data = model.createData()
    # the cell's pairs by (link, obstacle): the tool moves with link6
    group = {}
    for p, (a, b) in enumerate(cell.pairs):
        link = LINKS[cell.shapes[a].frame]
        group.setdefault((link, cell.names[b]), []).append(p)
    assert {lk for lk, _ in group} == set(LINKS[1:])      # base_link-obstacle: checked once at build
    obs_names = [o for o, _, _ in pin_obs]
    q = np.random.default_rng(16).uniform(robot.lower, robot.upper, (50, 6))
    D = distances(cell, q, refine_below=np.inf).d
    compared = 0
    for i in range(len(q)):
        qp = q[i] if robot.chain.is_diagonal_map else pinocchio_q(robot, q[i])
        pin.computeDistances(model, data, gmodel, gdata, qp)
        best = {}
        for k, cp in enumerate(gmodel.collisionPairs):
            la, lb = link_of[cp.first], link_of[cp.second]
            if lb not in obs_names or la in obs_names:
                la, lb = lb, la
            if lb not in obs_names or la == "base_link":
                continue
            d = gdata.distanceResults[k].min_distance
            best[(la, lb)] = min(best.get((la, lb), np.inf), d)
        assert set(best) == set(group)
        for key, ps in group.items():
            ours = D[i, ps].min()
            if best[key] > 1e-9:           # apart: the union's distance is the capsules' own
                assert ours == pytest.approx(best[key], abs=1e-6), (name, i, key)
                compared += 1
            else:                          # meeting: both say so (depths of a union and a capsule differ)
                assert ours <= 1e-6, (name, i, key, ours, best[key])
    assert compared > 50 * len(group) // 2


def _obstacles_scaled(s):
    """:func:`_obstacles` at the arm's reach scale ``s`` (m): positions are fractions of it."""
    def mm(v):
        return [float(x) * s * 1000.0 for x in v]
    job = [
        {"name": "box", "shape": "box", "size_mm": mm([0.12, 0.08, 0.15]), "xyz_mm": mm([0.45, 0.30, 0.20]),
         "rpy_deg": [10.0, 20.0, 30.0], "frame": "base"},
        {"name": "ball", "shape": "sphere", "radius_mm": mm([0.05])[0], "xyz_mm": mm([-0.25, -0.40, 0.45]), "frame": "base"},
        {"name": "post", "shape": "cylinder", "radius_mm": mm([0.04])[0], "length_mm": mm([0.3])[0],
         "xyz_mm": mm([0.15, -0.50, 0.15]), "rpy_deg": [40.0, -15.0, 0.0], "frame": "base"},
    ]
    out = []
    for ob in job:
        T = np.eye(4)
        T[:3, :3] = _rot(ob.get("rpy_deg", [0.0, 0.0, 0.0]))
        T[:3, 3] = np.array(ob["xyz_mm"]) / 1000.0
        if ob["shape"] == "box":
            g = coal.Box(*(np.array(ob["size_mm"]) / 1000.0))
        elif ob["shape"] == "sphere":
            g = coal.Sphere(ob["radius_mm"] / 1000.0)
        else:
            g = coal.Cylinder(ob["radius_mm"] / 1000.0, ob["length_mm"] / 1000.0)
        out.append((ob["name"], T, g))
    return job, out


@pytest.mark.parametrize("name", robots.names())
def test_urdf_collision_elements_per_link_match_the_shapes(name):
    """A capsule is a cylinder and two spheres (URDF 1.0 has no capsule), every other shape one
    element; pinocchio's parser reads as many geometries per link."""
    robot = robots.load(name)
    shapes, _, _ = arm_shapes(robot, tool_radius_mm=15.0)
    want = {link: 0 for link in LINKS}
    for s in shapes:
        want[LINKS[s.frame]] += 3 if s.kind == "capsule" else 1
    text = urdf(robot, collision=urdf_collision(robot, tool_radius_mm=15.0))
    root = ET.fromstring(text)
    got = {link.get("name"): len(link.findall("collision")) for link in root.findall("link")}
    assert got.pop("tcp") == 0
    assert got == want
    model = pin.buildModelFromXML(text)
    gmodel = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION)
    per = {link: 0 for link in LINKS}
    for o in gmodel.geometryObjects:
        per[model.frames[o.parentFrame].name] += 1
    assert per == want
    # without collision shapes the URDF has none, and its visual geometry is the same
    plain = urdf(robot)
    assert "<collision" not in plain
    assert [ln for ln in text.splitlines() if "<collision" not in ln] == plain.splitlines()
