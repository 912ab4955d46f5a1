"""A Syntec MOVL whose every number is correctly rounded to Fig. 17's 4 decimals must read back:
the three Z-Y-X angles, each up to h = 5e-5 deg off, turn the rotation by up to
h * sqrt(3 + 2 |sin pitch|) (1.12e-4 deg), above PARSE_TOL_DEG = 1e-4 deg, and the parse-back
refused such programs ("move N reads back as LinearMove(...)"; issue 17). The check now holds the
written angles to the tolerance one by one, as it holds the joints and the positions, when the turn
alone exceeds it; a wrong angle is still refused. Expected values: the job's numbers rounded by
hand, rotations and their turn computed here from the Z-Y-X definition, the angles read from the
text with this file's own pattern."""

import math
import re

import numpy as np
import pytest

from planner.job import parse_job
from planner.pipeline import plan
from planner.post import PARSE_TOL_DEG, LinearMove, PostError, Program, emit_checked, get_dialect

H = 5e-5        # half a unit of Fig. 17's 4th decimal, deg

#: a job that failed its own parse-back before the fix (found by planning random MOVL jobs)
JOB = {"name": "movl_turn", "robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": [
    {"xyz_mm": [300.0, 0.0, 700.0], "rpy_deg": [-15.579849661349664, -71.5552100013606, 51.68139924614871],
     "fj": 50, "pl": 0},
    {"xyz_mm": [272.8119496713856, 37.11249967106107, 687.3506691237279],
     "rpy_deg": [-0.39654774805784554, -74.0101616015918, 37.54395309679847], "motion": "movl", "fl_mm_s": 100,
     "pl": 0}]}
_MOVL = re.compile(r"^MOVL X=(\S+) Y=(\S+) Z=(\S+) A=(\S+) B=(\S+) C=(\S+) FL\S+ PL\d+;$", re.M)


def _rot(rpy_deg):
    """R = Rz(yaw) Ry(pitch) Rx(roll), written out."""
    r, p, y = np.radians(rpy_deg)
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _turn_deg(a, b):
    """The angle between two rotations from the chord ||Ra - Rb||_F = 2 sqrt(2) sin(angle / 2) (exact for small angles)."""
    return math.degrees(2.0 * math.asin(min(1.0, float(np.linalg.norm(_rot(a) - _rot(b))) / math.sqrt(8.0))))


def _wrap(d):
    return (d + 180.0) % 360.0 - 180.0


def test_the_job_that_failed_reads_back():
    text = plan(parse_job(JOB), dialect="syntec").program_files["program.nc"]
    # the target's numbers rounded by hand to 4 decimals, trailing zeros dropped (Fig. 17)
    assert "MOVL X=272.8119 Y=37.1125 Z=687.3507 A=-0.3965 B=-74.0102 C=37.544 FL100 PL0;" in text.splitlines()
    planned, written = JOB["waypoints"][1]["rpy_deg"], (-0.3965, -74.0102, 37.544)
    assert all(abs(w - p) <= H for w, p in zip(written, planned))       # every angle correctly rounded
    turn = _turn_deg(planned, written)
    assert PARSE_TOL_DEG < turn <= H * math.sqrt(3 + 2 * abs(math.sin(math.radians(planned[1]))))  # 1.01e-4 deg
    back = get_dialect("syntec").parse(text)[1]
    assert back.rpy_deg == written and back.xyz_mm == (272.8119, 37.1125, 687.3507)


def _targets(rng, n):
    """Random orientations (uniform quaternions, a quarter of them within 0.2 deg of gimbal lock,
    pitch +-90) and positions, unrounded."""
    out = []
    for k in range(n):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        w, x, y, z = q
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        rpy = [math.degrees(math.atan2(R[2, 1], R[2, 2])), math.degrees(math.asin(max(-1.0, min(1.0, -R[2, 0])))),
               math.degrees(math.atan2(R[1, 0], R[0, 0]))]
        if k % 4 == 0:
            rpy[1] = float(rng.choice([-1, 1]) * rng.uniform(89.8, 90.0))
        out.append((tuple(float(v) for v in rng.uniform(-1500, 1500, 3)), tuple(rpy)))
    return out


def test_random_orientations_read_back_and_are_the_plans_to_the_rounding():
    rng = np.random.default_rng(1712)
    targets = _targets(rng, 3000)
    prog = Program("turns", [LinearMove(xyz, rpy, 100.0, 0) for xyz, rpy in targets])
    text = emit_checked(get_dialect("syntec"), prog)      # refused some of these before the fix
    rows = [[float(v) for v in m.groups()] for m in _MOVL.finditer(text)]
    assert len(rows) == len(targets)
    worst = 0.0
    for (xyz, rpy), row in zip(targets, rows):
        assert max(abs(a - b) for a, b in zip(xyz, row[:3])) <= H + 1e-9
        assert max(abs(_wrap(a - b)) for a, b in zip(rpy, row[3:])) <= H + 1e-9
        turn = _turn_deg(rpy, row[3:])
        assert turn <= H * math.sqrt(3 + 2 * abs(math.sin(math.radians(rpy[1])))) + 1e-9
        worst = max(worst, turn)
    assert worst > PARSE_TOL_DEG          # the sweep holds targets the turn alone refused


class _Edited(type(get_dialect("syntec"))):
    """The Syntec dialect with one text edit after emitting."""

    def __init__(self, old, new):
        self.old, self.new = old, new

    def emit(self, program):
        text = super().emit(program)
        assert text.count(self.old) == 1
        return text.replace(self.old, self.new)


@pytest.mark.parametrize("old, new", [("A=10.0 ", "A=10.0002 "), ("B=20.0 ", "B=19.9998 "), ("C=30.0 ", "C=30.0002 ")])
def test_a_wrong_angle_is_still_refused(old, new):
    prog = Program("p", [LinearMove((100.0, 0.0, 500.0), (10.0, 20.0, 30.0), 100.0, 0)])
    emit_checked(get_dialect("syntec"), prog)
    with pytest.raises(PostError, match="move 0 reads back as"):
        emit_checked(_Edited(old, new), prog)


def test_the_same_rotation_in_other_angles_reads_back():
    # (roll + 180, 180 - pitch, yaw + 180) and a yaw 360 deg away are the same rotation
    prog = Program("p", [LinearMove((100.0, 0.0, 500.0), (10.0, 20.0, 30.0), 100.0, 0)])
    assert _turn_deg((10.0, 20.0, 30.0), (190.0, 160.0, 210.0)) < 1e-9
    emit_checked(_Edited("A=10.0 B=20.0 C=30.0 ", "A=190.0 B=160.0 C=210.0 "), prog)
    emit_checked(_Edited("C=30.0 ", "C=-330.0 "), prog)


def test_the_batched_turns_are_the_move_by_move_turns():
    from planner.post import JointMove, _turn_deg, _turns_deg
    rng = np.random.default_rng(1713)
    want = [LinearMove((0.0, 0.0, 0.0), tuple(rng.uniform(-360, 360, 3)), 100.0, 0) if k % 3 else
            JointMove((0.0,) * 6, 50.0, 0) for k in range(600)]
    got = [m if isinstance(m, JointMove) else
           LinearMove(m.xyz_mm, tuple(a + rng.normal(0, 1e-4) for a in m.rpy_deg), 100.0, 0) for m in want]
    turns = _turns_deg(want, got)
    assert sorted(turns) == [k for k in range(600) if k % 3]
    assert max(abs(turns[k] - _turn_deg(want[k].rpy_deg, got[k].rpy_deg)) for k in turns) < 1e-12
    # an orientation that is not three finite numbers: none batched, the move-by-move check raises in its place
    got[1] = LinearMove((0.0, 0.0, 0.0), (float("nan"), 0.0, 0.0), 100.0, 0)
    assert _turns_deg(want, got) == {}
