"""Distances of the cell against independent truth: brute force for the segment kernel, coal
placed by pinocchio's own forward kinematics for every pair (no broad phase, no numpy frames),
hand-computed distances at the home pose, and the motion bound against measured motion."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.cell import build_cell
from planner.cell.check import distances, motion_bounds, segment_distances
from planner.job import parse_job, resolve_robot

OBSTACLES = [
    {"name": "pillar", "shape": "box", "size_mm": [100, 100, 800], "xyz_mm": [400, 300, 400], "rpy_deg": [0, 0, 20]},
    {"name": "ball", "shape": "sphere", "radius_mm": 50, "xyz_mm": [0, 500, 500]},
    {"name": "pipe", "shape": "cylinder", "radius_mm": 50, "length_mm": 400, "xyz_mm": [-400, 0, 500], "rpy_deg": [30, 0, 0]},
    {"name": "table", "shape": "box", "size_mm": [600, 1000, 20], "xyz_mm": [600, 0, 150], "frame": "base"},
]


def make_job(robot="lai6r", obstacles=OBSTACLES, **kw):
    return parse_job({"robot": robot, "tool": {"length_mm": 100, "radius_mm": 15},
                      "work_frame": {"xyz_mm": [10, -20, 30], "rpy_deg": [0, 0, 5]},
                      "waypoints": [{"xyz_mm": [400, 0, 500], "rpy_deg": [0, 180, 0]}], "obstacles": obstacles, **kw})


def cell_of(robot="lai6r", **kw):
    job = make_job(robot, **kw)
    return job, build_cell(job, resolve_robot(job))


# --------------------------------------------------------------------------- the segment kernel
vec = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3)


@settings(max_examples=120, deadline=None)
@given(vec, vec, vec, vec, st.sampled_from(["both", "first point", "second point", "points", "parallel"]))
def test_segment_distance_is_the_minimum_over_both_segments(p1, q1, p2, q2, kind):
    p1, q1, p2, q2 = (np.array(x) for x in (p1, q1, p2, q2))
    if kind in ("first point", "points"):
        q1 = p1.copy()
    if kind in ("second point", "points"):
        q2 = p2.copy()
    if kind == "parallel":
        q2 = p2 + 0.7 * (q1 - p1)
    d = float(segment_distances(p1, q1, p2, q2))
    n = 401
    s = np.linspace(0, 1, n)
    A, B = p1 + np.outer(s, q1 - p1), p2 + np.outer(s, q2 - p2)
    brute = float(np.sqrt(((A[:, None] - B[None]) ** 2).sum(-1)).min())
    # the grid's minimum is above the true one by at most half a grid step on each segment
    slack = (np.linalg.norm(q1 - p1) + np.linalg.norm(q2 - p2)) / (2 * (n - 1))
    assert brute - slack - 1e-12 <= d <= brute + 1e-12


# --------------------------------------------------------------------------- every pair, independently
def _pinocchio_link_frames(robot, q):
    """The URDF link frames from pinocchio's own forward kinematics (independent of the cell's numpy chain)."""
    import pinocchio as pin

    from kinematics.pinocchio_model import build_model, pinocchio_q
    model, _ = build_model(robot)
    data = model.createData()
    pin.forwardKinematics(model, data, pinocchio_q(robot, q))
    return [np.eye(4)] + [np.array(data.oMi[j].homogeneous) for j in range(1, 7)]


@pytest.mark.parametrize("name", ["lai6r", "ur5e", "fanuc_crx10ia"])
def test_every_pair_distance_equals_coal_placed_by_pinocchio(name):
    import coal
    job, cell = cell_of(name, self_collision=True)
    robot = cell.robot
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.lower, robot.upper, (12, 6))
    exact = distances(cell, q, refine_below=np.inf).d
    bound = distances(cell, q).d
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-10           # coal's default (1e-6) leaves ~2e-6 m between curved shapes
    shapes = cell.shapes + cell.obstacles
    for n in range(len(q)):
        F = _pinocchio_link_frames(robot, q[n])
        for p, (a, b) in enumerate(cell.pairs):
            Ta = F[shapes[a].frame] @ shapes[a].T
            Tb = shapes[b].T if b >= cell.R else F[shapes[b].frame] @ shapes[b].T
            res.clear()
            d = coal.distance(shapes[a].geometry(), coal.Transform3s(Ta[:3, :3], Ta[:3, 3]), shapes[b].geometry(),
                              coal.Transform3s(Tb[:3, :3], Tb[:3, 3]), req, res)
            if d >= 0:      # (an overlap's depth is coal's own estimate for some shape pairs)
                assert exact[n, p] == pytest.approx(d, abs=1e-7), (n, cell.pair_names(p))
    # the broad phase is a lower bound everywhere and exact below its threshold
    assert (bound <= exact + 1e-9).all()
    below = bound < cell.clearance + 0.05
    np.testing.assert_allclose(bound[below], exact[below], atol=1e-9)


def test_home_pose_distances_by_hand():
    """lai6r at home with its 10 mm tool: the TCP at (574, 0, 975.5) mm, the tool (a cylinder of
    radius 10 from the flange at x = 564 mm) along +x; a ball of radius 50 centred 200 mm ahead of
    the TCP: the tool's end face is 150 mm from it; the last capsule (link5, radius 40) ends its
    cap at the flange face x = 564 mm: 160 mm; the forearm by the point-to-segment formula."""
    job = parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": [{"xyz_mm": [400, 0, 500], "rpy_deg": [0, 180, 0]}],
                     "obstacles": [{"name": "ball", "shape": "sphere", "radius_mm": 50, "xyz_mm": [774, 0, 975.5],
                                    "frame": "base"}]})
    cell = build_cell(job, resolve_robot(job))
    D = distances(cell, np.zeros((1, 6)), refine_below=np.inf).d[0]
    got = {cell.pair_names(p): D[p] for p in range(len(cell.pairs))}
    assert got[("tool", "ball")] == pytest.approx(0.150, abs=1e-9)
    assert got[("link5", "ball")] == pytest.approx(0.160, abs=1e-9)
    # the forearm (link3: J3 at (0, 0, 855.5) -> the wrist at (494, 0, 975.5), radius 45): the
    # point-segment distance of the ball's centre minus both radii
    from kinematics.pinocchio_model import urdf_link_frames
    F = urdf_link_frames(cell.robot, np.zeros((1, 6)))[0]
    a, b = F[3, :3, 3], F[4, :3, 3]
    c = np.array([0.774, 0.0, 0.9755])
    t = np.clip((c - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    assert got[("link3", "ball")] == pytest.approx(np.linalg.norm(a + t * (b - a) - c) - 0.045 - 0.050, abs=1e-9)


def test_obstacle_frames_work_and_base():
    """An obstacle in the work frame sits at T_base_work @ its pose; in the base frame as given."""
    job, cell = cell_of()
    T_bw = job.work_frame.matrix()
    pillar = next(s for s in cell.obstacles if s.name == "pillar")
    table = next(s for s in cell.obstacles if s.name == "table")
    c, s = math.cos(math.radians(25)), math.sin(math.radians(25))       # 5 deg (work) + 20 deg (its own)
    np.testing.assert_allclose(pillar.T[:3, :3], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(pillar.T[:3, 3], (T_bw @ [0.4, 0.3, 0.4, 1])[:3], atol=1e-12)
    np.testing.assert_allclose(table.T[:3, 3], [0.6, 0.0, 0.15], atol=1e-12)


# --------------------------------------------------------------------------- the motion bound
@pytest.mark.parametrize("name", ["lai6r", "ur5e", "fanuc_crx10ia"])
def test_motion_bound_holds_for_measured_motion(name):
    """No point of any shape moves farther along a straight joint move than the bound says
    (obstacle pairs: the shape's own path; link pairs: the motion relative to the other link),
    measured by FK at 400 points of the move on the shapes' capsule end points."""
    job, cell = cell_of(name, self_collision=True)
    robot = cell.robot
    rng = np.random.default_rng(5)
    qa = rng.uniform(robot.lower, robot.upper, (20, 6))
    qb = np.clip(qa + rng.normal(0, 0.6, (20, 6)), robot.lower, robot.upper)
    m = motion_bounds(cell, qa, qb)
    s = np.linspace(0, 1, 400)
    for e in range(len(qa)):
        F = cell.link_frames(qa[e] + s[:, None] * (qb[e] - qa[e]))
        for p, (a, b) in enumerate(cell.pairs):
            sa = cell.shapes[a]
            pts = np.array([sa.p0, sa.p1])
            if b >= cell.R:
                w = np.einsum("nij,kj->nki", F[:, sa.frame, :3, :3], pts) + F[:, sa.frame, None, :3, 3]
            else:           # in the frame of the link nearer the base
                lo, hi = sorted((a, b), key=lambda k: cell.frame_of[k])
                sh = cell.shapes[hi]
                pts = np.array([sh.p0, sh.p1])
                rel = np.linalg.inv(F[:, cell.frame_of[lo]]) @ F[:, sh.frame]
                w = np.einsum("nij,kj->nki", rel[:, :3, :3], pts) + rel[:, None, :3, 3]
            path = np.linalg.norm(np.diff(w, axis=0), axis=-1).sum(axis=0).max()
            assert path <= m[e, p] * (1 + 1e-9) + 1e-12, (e, cell.pair_names(p), path, m[e, p])
