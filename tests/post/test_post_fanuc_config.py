"""Fanuc CONFIG on every Cartesian position (issue 12, items 2 and 5): the letters from the
geometry agree with the planner's labels through the module's table on every library robot,
the turn numbers select the 2*pi variant, planned jobs pass the controller model, and a CONFIG
changed by hand is refused naming the move."""

import math
import re
import zlib
from pathlib import Path

import numpy as np
import pytest

import kinematics
import robots
from kinematics.labels import BRANCH_LABELS
from kinematics.transforms import matrix_to_rpy
from planner.job import load_job, parse_job
from planner.pipeline import plan, run_selection
from planner.post import LinearMove, PostError, emit_checked
from planner.post.fanuc import CONFIG_REMARK, DIALECT as FANUC, Fanuc, turn_number
from planner.post.program import program_from_selection
from planner.timing.ptp import TimingError
from conftest import SPHERICAL  # noqa: E402

GOLDEN = Path(__file__).resolve().parent / "golden"


def _kappa(chain) -> float:
    """The wrist row's condition of the module's table."""
    sg = lambda x: math.copysign(1.0, x)   # noqa: E731
    return -sg(chain.b[3]) * sg(math.sin(chain.alpha[0])) * sg(math.sin(chain.alpha[3])) * sg(math.sin(chain.alpha[4]))


def _table(label, chain) -> tuple[str, str, str]:
    """planner label -> (flip, up, front) letters, the module docstring's table."""
    left = label.shoulder == "left"
    up = (label.elbow == "up") == left
    noflip = (label.wrist == "noflip") == (_kappa(chain) < 0)
    return ("N" if noflip else "F", "U" if up else "D", "T" if left else "B")


def _branch_of(rob, q):
    """The IK branch whose solution is ``q`` (None near a singularity, where branches meet)."""
    sol = kinematics.ik(rob, kinematics.fk(rob, q), q_ref=q)
    qs = np.where(np.isnan(sol.q), 1e9, sol.q)
    d = np.abs((qs - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
    k = int(np.argmin(d))
    if d[k] > 1e-7 or np.sort(d)[1] < 1e-6 or sol.sin_theta5[k] < 1e-3 or sol.elbow[k] < 1e-3 or sol.shoulder_m[k] < 1e-3:
        return None
    return k


def test_turn_numbers():
    assert [turn_number(a) for a in (0.0, 179.999, -179.999, 180.0, -180.0, 539.9, 540.0, -539.9, -540.0, 360.0)] == \
        [0, 0, 0, 1, -1, 1, 2, -1, -2, 1]


def test_the_controller_example_of_this_arm():
    """onerobotics.com, "The Perils of Six-Axis Robots": an R-2000iB/165F at X 1500, Y 0, Z 360,
    W 135, P -45, R 0 (World) is J5 = -51.975 in NUT 000 and +51.975 in FUT 000. Our robot file
    reproduces the pose with a 55 mm tool and World 670 mm above its base."""
    rob = robots.load("fanuc_r2000ib", tool_length_mm=55.0)
    for q_deg, want in (([7.962, -5.284, -36.250, 77.661, -51.975, -79.273], ("N", "U", "T", 0, 0, 0)),
                        ([7.962, -5.284, -36.250, -102.339, 51.975, 100.727], ("F", "U", "T", 0, 0, 0))):
        T = kinematics.fk(rob, np.radians(q_deg))
        np.testing.assert_allclose(T[:3, 3] * 1000 - [0, 0, 670], [1500, 0, 360], atol=0.02)
        np.testing.assert_allclose(np.degrees(matrix_to_rpy(T[:3, :3])), [135, -45, 0], atol=1e-3)
        assert FANUC.configuration(rob, np.radians(q_deg)) == want


@pytest.mark.parametrize("name", SPHERICAL)
def test_the_label_table_agrees_with_the_geometry(name):
    """For random in-limit joints the letters from the geometry are the planner's labels of that
    IK solution through the table, every branch is seen, and the 8 branches have 8 CONFIGs."""
    rob = robots.load(name)
    rng = np.random.default_rng(zlib.crc32(name.encode()))    # not hash(): str hashes change per process
    seen = set()
    for _ in range(400):
        q = rob.lower + (rob.upper - rob.lower) * rng.uniform(0, 1, 6)
        k = _branch_of(rob, q)
        if k is None:
            continue
        seen.add(k)
        cfg = FANUC.configuration(rob, q)
        assert cfg[:3] == _table(BRANCH_LABELS[k], rob.chain), (name, np.degrees(q).round(3), BRANCH_LABELS[k])
        qd = np.degrees(q)
        assert cfg[3:] == (turn_number(qd[0]), turn_number(qd[3]), turn_number(qd[5]))
        sol = kinematics.ik(rob, kinematics.fk(rob, q), q_ref=q)
        letters = {FANUC.configuration(rob, sol.q[j])[:3] for j in range(8) if sol.valid[j]}
        assert len(letters) == int(sol.valid.sum())     # the letters tell the branches apart
        if name == "fanuc_r2000ib":                     # FANUC's own convention: F when J5 > 0
            assert (cfg[0] == "F") == (q[4] > 0)
    assert len(seen) == 8


def test_turn_numbers_select_the_variant():
    rob = robots.load("fanuc_r2000ib")
    q = np.radians([10.0, 5.0, -10.0, 100.0, -30.0, 170.0])
    base = FANUC.configuration(rob, q)
    for j, col in ((3, 4), (5, 5)):
        for k in (-1, 1):
            qq = q.copy()
            qq[j] += k * 2 * np.pi
            cfg = FANUC.configuration(rob, qq)
            assert cfg[:3] == base[:3] and cfg[col] == base[col] + k


def _job(rob, name, rng):
    """A MOVJ to FK of random in-limit joints (the start), then three MOVLs by a few cm and degrees;
    lai6r's J5 kept within +-150 deg (CONFIG has no J5 turn: see test_a_j5_turn_cannot_be_written)."""
    lo, hi = rob.lower.copy(), rob.upper.copy()
    span = hi - lo
    q0 = lo + span * rng.uniform(0.12, 0.88, 6)
    if name == "lai6r":
        q0[4] = np.radians(rng.uniform(-150, 150))
    T0 = kinematics.fk(rob, q0)
    wps = []
    for i in range(4):
        T = T0.copy()
        T[:3, 3] += np.array([0.03, -0.02, 0.025]) * i * (rng.uniform(0.5, 1.0))
        c, s = math.cos(math.radians(3 * i)), math.sin(math.radians(3 * i))
        T[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ T0[:3, :3]
        quat = kinematics.transforms.matrix_to_quat(T[:3, :3])
        wp = {"xyz_mm": (T[:3, 3] * 1000).tolist(), "quat_wxyz": (quat / np.linalg.norm(quat)).tolist(), "pl": 0}
        wps.append({**wp, "fj": int(rng.integers(10, 101))} if i == 0 else
                   {**wp, "motion": "movl", "fl_mm_s": int(rng.integers(20, 400))})
    # the start a few degrees away from the first waypoint (a MOVJ of zero length trips a
    # ZeroDivisionError in planner/timing/trajectory.py PhaseSegment.stretched: reported, not ours)
    start = np.clip(q0 + np.radians(4.0), lo, hi)
    return parse_job({"name": f"cfg_{name}", "robot": name, "start_deg": np.degrees(start).tolist(), "waypoints": wps})


@pytest.mark.parametrize("name", SPHERICAL)
def test_planned_jobs_pass_the_controller_model(name):
    rob = robots.load(name)
    rng = np.random.default_rng(len(name) * 7919)
    done, configs = 0, set()
    for _ in range(30):
        job = _job(rob, name, rng)
        if run_selection(job).selection.status != "ok":
            continue
        try:
            p = plan(job, dialect="fanuc")          # emit_checked ran the controller model
        except TimingError:                         # ruckig refusing a joint move: the time law's, reported
            continue
        back = FANUC.parse(p.program_text)
        lins = [m for m in back if isinstance(m, LinearMove)]
        assert len(lins) == 3 and all(m.config is not None for m in lins)
        assert CONFIG_REMARK[1:] in p.program_text
        configs |= {m.config for m in lins}
        done += 1
        if done == 4:
            break
    assert done >= 3, f"{name}: only {done} random jobs planned"
    assert len({c[:3] for c in configs}) >= 2, configs     # several configurations


@pytest.fixture(scope="module")
def planned():
    rob = robots.load("fanuc_r2000ib")
    rng = np.random.default_rng(5)
    for _ in range(30):
        job = _job(rob, "fanuc_r2000ib", rng)
        rep = run_selection(job)
        if rep.selection.status == "ok":
            return program_from_selection(rep)
    pytest.fail("no planned fanuc job")


class _Edited(Fanuc):
    """The Fanuc dialect whose text is changed by hand after writing (the controller model reads it)."""

    def __init__(self, old, new):
        self.old, self.new = old, new

    def emit(self, program):
        text = super().emit(program)
        assert self.old in text
        return text.replace(self.old, self.new, 1)


def _edits(cfg):
    f, u, t, t1, t4, t6 = cfg
    other = {"N": "F", "F": "N", "U": "D", "D": "U", "T": "B", "B": "T"}
    yield f"'{other[f]} {u} {t}, {t1}, {t4}, {t6}'"
    yield f"'{f} {other[u]} {t}, {t1}, {t4}, {t6}'"
    yield f"'{f} {u} {other[t]}, {t1}, {t4}, {t6}'"
    yield f"'{f} {u} {t}, {t1 + 1}, {t4}, {t6}'"
    yield f"'{f} {u} {t}, {t1}, {t4 - 1}, {t6}'"
    yield f"'{f} {u} {t}, {t1}, {t4}, {t6 + 1}'"


def test_a_config_changed_by_hand_is_refused(planned):
    text = emit_checked(FANUC, planned)
    i = 2                                          # the second MOVL
    cfg = FANUC.configuration(planned.robot, np.radians(planned.moves[i].joints_deg))
    k = re.search(rf"^P\[{i + 1}(:\"[^\"]*\")?\]\{{", text, re.M).start()     # named or not
    written = text[k:].split("CONFIG : ", 1)[1].split(",\n", 1)[0]
    assert written == f"'{cfg[0]} {cfg[1]} {cfg[2]}, {cfg[3]}, {cfg[4]}, {cfg[5]}'"
    head = text[k:k + text[k:].index("CONFIG : ")]
    for new in _edits(cfg):
        with pytest.raises(PostError, match=rf"^fanuc: move {i}: "):
            emit_checked(_Edited(head + "CONFIG : " + written, head + "CONFIG : " + new), planned)


def test_the_remark_removed_leaves_the_placeholder_unchecked_and_others_checked(planned):
    text = FANUC.emit(planned)
    bare = text.replace(f"{CONFIG_REMARK} ;", "!removed ;")
    back = FANUC.parse(bare)
    for m, want in zip(back, planned.moves):
        if isinstance(m, LinearMove):
            cfg = FANUC.configuration(planned.robot, np.radians(want.joints_deg))
            assert m.config == (None if cfg == ("N", "U", "T", 0, 0, 0) else cfg)


def test_a_malformed_config_is_a_parse_error(planned):
    text = FANUC.emit(planned)
    bad = text.replace("CONFIG : '", "CONFIG : 'X", 1)
    with pytest.raises(PostError, match=r"^fanuc line \d+: expected 'UF : <n>, UT : <m>,' \(and CONFIG"):
        FANUC.parse(bad)


def test_a_linear_move_without_planned_joints_in_a_program_with_a_robot_is_refused(planned):
    from dataclasses import replace
    moves = list(planned.moves)
    moves[1] = replace(moves[1], joints_deg=None)
    with pytest.raises(PostError, match=r"^fanuc: move 1: a linear move of a program with a robot needs its six"):
        FANUC.emit(replace(planned, moves=moves))


def test_a_j5_turn_cannot_be_written():
    """lai6r's J5 spans +-200 deg: at J5 = 170 deg the target is also reached at -190 deg with the
    same CONFIG (FANUC has no J5 turn number): the controller would choose, a PostError."""
    from planner.post import Program
    rob = robots.load("lai6r", tool_length_mm=10.0)
    q = np.radians([10.0, -20.0, -30.0, 40.0, 170.0, 20.0])
    T = kinematics.fk(rob, q)
    rpy = np.degrees(matrix_to_rpy(T[:3, :3]))
    prog = program_from_selection(run_selection(load_job("experiments/jobs/paper_box.toml"), "paper"))
    lin = LinearMove(tuple(T[:3, 3] * 1000), tuple(rpy), 100.0, 0, joints_deg=tuple(np.degrees(q)))
    with pytest.raises(PostError, match=r"^fanuc: move 0: 2 solutions of its target share the written configuration"):
        emit_checked(FANUC, Program("j5", [lin], frames=prog.frames.__class__(
            T_flange_tcp=rob.chain.T_flange_tcp, T_base_work=np.eye(4)), robot=rob))


def test_the_paper_job_golden_is_unchanged():
    """Joint moves only: no CONFIG, no remark; the committed file still matches."""
    rep = run_selection(load_job("experiments/jobs/paper_box.toml"), "paper")
    text = emit_checked(FANUC, program_from_selection(rep, return_home_fj=100, final_stop=FANUC.final_exact_stop))
    assert CONFIG_REMARK not in text
    assert text == (GOLDEN / "paper_box.fanuc.ls").read_text()
