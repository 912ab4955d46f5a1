"""The guarantee along moves: a thin plate that samples miss is found (tunnelling), and the
advancement's verdicts agree with a dense sampling of each move (exact distances)."""

import math

import numpy as np
import pytest

from planner.cell import build_cell
from planner.cell.check import check_motions, check_path, distances
from planner.job import parse_job, resolve_robot


def _cell(obstacles, clearance_mm=5.0, self_collision=False, tool_mm=10.0):
    job = parse_job({"robot": "lai6r", "tool": {"length_mm": tool_mm}, "clearance_mm": clearance_mm,
                     "self_collision": self_collision,
                     "waypoints": [{"xyz_mm": [400, 0, 500], "rpy_deg": [0, 180, 0]}], "obstacles": obstacles})
    return build_cell(job, resolve_robot(job))


def test_a_thin_plate_between_samples_is_found():
    """J1 turns 90 deg from home: a 60 mm tool, 564-624 mm from the J1 axis, sweeps a quarter
    circle. A 1 mm plate standing radially at 47.5 deg, only where the tool passes (593-607 mm
    out, +-10 mm about the TCP's height), lies between the 5-degree samples: at every sample the
    tool is about 26 - 10 - 0.5 = 15 mm away (so a sampled check at 5 deg passes), but the tool
    sweeps through it."""
    ang = math.radians(47.5)
    r, z = 0.600, 0.9755
    plate = {"name": "plate", "shape": "box", "size_mm": [14, 1, 20], "frame": "base",
             "xyz_mm": [r * 1000 * math.cos(ang), r * 1000 * math.sin(ang), z * 1000], "rpy_deg": [0, 0, 47.5]}
    cell = _cell([plate], tool_mm=60.0)
    qa, qb = np.zeros(6), np.radians([90, 0, 0, 0, 0, 0])
    samples = qa + np.linspace(0, 1, 19)[:, None] * (qb - qa)          # every 5 deg of J1
    at = distances(cell, samples, refine_below=np.inf).d.min(axis=1)
    assert at.min() > cell.clearance + 0.010                           # every sample is well clear
    res = check_motions(cell, qa[None], qb[None])
    assert not res.ok[0]
    assert cell.pair_names(int(res.pair[0])) == ("tool", "plate")
    assert 0.45 < res.s[0] < 0.55                                      # found before the plate (47.5 / 90 = 0.53)
    # the same move the other way round (J1 from 0 to -90 deg) is clear: the check is not merely afraid
    assert check_motions(cell, qa[None], -qb[None]).ok[0]


def test_verdicts_agree_with_dense_sampling():
    """Random moves in a cluttered cell (and the arm against itself): a move the advancement
    proves clear has every one of 600 samples at least the clearance away (exact distances);
    a refused one has a sample within the clearance plus the advancement's tolerance, or comes
    within 0.5 mm of it (the tolerance band)."""
    obstacles = [
        {"name": "pillar", "shape": "box", "size_mm": [100, 100, 800], "xyz_mm": [400, 300, 400]},
        {"name": "ball", "shape": "sphere", "radius_mm": 80, "xyz_mm": [300, -300, 800]},
        {"name": "pipe", "shape": "cylinder", "radius_mm": 40, "length_mm": 600, "xyz_mm": [-300, 0, 900],
         "rpy_deg": [90, 0, 0]},
    ]
    cell = _cell(obstacles, clearance_mm=10.0, self_collision=True)
    robot = cell.robot
    rng = np.random.default_rng(11)
    qa = rng.uniform(robot.lower * 0.6, robot.upper * 0.6, (40, 6))
    qb = np.clip(qa + rng.normal(0, 0.5, (40, 6)), robot.lower, robot.upper)
    res = check_motions(cell, qa, qb)
    s = np.linspace(0, 1, 600)
    seen = {True: 0, False: 0}
    for e in range(len(qa)):
        d = distances(cell, qa[e] + s[:, None] * (qb[e] - qa[e])).d.min(axis=1)
        if res.ok[e]:
            assert d.min() >= cell.clearance - 1e-12, e
        else:
            assert d.min() < cell.clearance + 5e-4 + 2e-3, e          # 600 samples: the minimum between them
        seen[bool(res.ok[e])] += 1
    assert seen[True] >= 5 and seen[False] >= 5                       # both verdicts were exercised


def test_a_path_is_checked_piece_by_piece():
    """check_path over a polyline refuses exactly the piece that crosses the plate."""
    ang = math.radians(47.5)
    plate = {"name": "plate", "shape": "box", "size_mm": [14, 1, 20], "frame": "base",
             "xyz_mm": [600 * math.cos(ang), 600 * math.sin(ang), 975.5], "rpy_deg": [0, 0, 47.5]}
    cell = _cell([plate], tool_mm=60.0)
    Q = np.zeros((4, 6))
    Q[:, 0] = np.radians([0, 30, 60, 90])
    res = check_path(cell, Q)
    assert res.ok.tolist() == [True, False, True]


@pytest.mark.parametrize("clearance_mm", [0.0, 30.0])
def test_the_clearance_is_kept_along_the_move(clearance_mm):
    """A ball beside the J1 sweep at 20 mm from the tool's path: clear at clearance 0, refused at 30 mm."""
    ball = {"name": "ball", "shape": "sphere", "radius_mm": 20, "frame": "base",
            "xyz_mm": [0.0, 574 + 20 + 20, 975.5]}      # on the TCP's circle's radius, 40 mm beyond it at 90 deg
    cell = _cell([ball], clearance_mm=clearance_mm)
    res = check_motions(cell, np.zeros((1, 6)), np.radians([[90, 0, 0, 0, 0, 0]]))
    assert bool(res.ok[0]) == (clearance_mm < 20)
    if res.ok[0]:       # at the end of the move the tool's end is 40 - 20 = 20 mm from the ball
        assert 0.0 < res.min_bound[0] <= 0.020 + 1e-9
    else:
        assert cell.pair_names(int(res.pair[0])) == ("tool", "ball") and res.dist[0] < 0.030 + 5e-4


def test_a_path_is_proven_where_dense_samples_are_clear():
    """check_path's verdict per piece on random polylines in a cluttered cell: every piece it
    proves is clear at 100 samples (exact distances), every piece it refuses comes within the
    clearance plus the tolerance at one of them or at its ends; and the pieces of one polyline
    are decided the same as by check_motions piece by piece, except within the tolerance band."""
    obstacles = [
        {"name": "pillar", "shape": "box", "size_mm": [100, 100, 800], "xyz_mm": [400, 300, 400]},
        {"name": "ball", "shape": "sphere", "radius_mm": 80, "xyz_mm": [300, -300, 800]},
        {"name": "wall", "shape": "box", "size_mm": [3000, 20, 2000], "xyz_mm": [0, 700, 1000]},
    ]
    cell = _cell(obstacles, clearance_mm=10.0, self_collision=True)
    robot = cell.robot
    rng = np.random.default_rng(4)
    for _ in range(2):
        q0 = rng.uniform(robot.lower * 0.5, robot.upper * 0.5)
        Q = q0 + np.cumsum(rng.normal(0, 0.02, (200, 6)), axis=0)
        res = check_path(cell, Q)
        one = check_motions(cell, Q[:-1], Q[1:])
        s = np.linspace(0, 1, 100)
        for e in range(len(Q) - 1):
            d = distances(cell, Q[e] + s[:, None] * (Q[e + 1] - Q[e])).d.min(axis=1)
            if res.ok[e]:
                assert d.min() >= cell.clearance - 1e-12, e
            else:
                assert d.min() < cell.clearance + 5e-4 + 1e-3, e
            if res.ok[e] != one.ok[e]:
                assert d.min() < cell.clearance + 5e-4 + 1e-3, e
        assert 0 < res.ok.sum() < len(Q) - 1 or res.ok.all()
