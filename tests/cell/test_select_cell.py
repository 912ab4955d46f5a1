"""Selection in hand-built cells where the collision-free answer is known: a ball at the elbow
rules out elbow-up at some waypoints, a pillar in the J1 sweep between two waypoints, a table
the tool would touch, the wrist folded onto the upper arm; the lazy DP against an eager one that
checks every move; the timed trajectory whose blend cuts into an obstacle."""

import numpy as np
import pytest

from kinematics.pinocchio_model import urdf_link_frames
from planner import pipeline
from planner.cell import build_cell
from planner.cell.check import check_motions, distances
from planner.errors import JobError
from planner.job import load_job, parse_job
from planner.selection.select import select

PAPER = load_job("experiments/jobs/paper_box.toml").model_dump(exclude_none=True)


def with_cell(obstacles, **kw):
    return parse_job({**PAPER, "obstacles": obstacles, **kw})


@pytest.fixture(scope="module")
def free():
    """The paper job's selection without a cell."""
    return pipeline.run_selection(parse_job(PAPER))


def _dense_clear(cell, q_path, n=300):
    """Every one of n samples of every straight move of ``q_path`` keeps the clearance (exact distances)."""
    s = np.linspace(0, 1, n)
    for a, b in zip(q_path[:-1], q_path[1:]):
        if distances(cell, a + s[:, None] * (b - a)).d.min() < cell.clearance - 1e-12:
            return False
    return True


def test_a_ball_at_the_elbow_rules_out_elbow_up(free):
    """A ball at the elbow of the free optimum's first configuration (ULN): every elbow-up
    candidate of that waypoint comes within the clearance (dropped, with what it hits), the
    elbow-down ones stay; the selection takes elbow-down there, costs more, and every move of
    it is clear when sampled densely."""
    F = urdf_link_frames(free.robot, free.selection.q[:1])[0]
    elbow = F[3, :3, 3] * 1000.0
    job = with_cell([{"name": "lamp", "shape": "sphere", "radius_mm": 40, "xyz_mm": list(elbow)}], self_collision=False)
    rep = pipeline.run_selection(job)
    sel, cr = rep.selection, rep.cell_report
    assert sel.status == "ok"
    dropped0 = {d.label for d in cr.dropped if d.waypoint == 0}
    assert dropped0 and all(lab[0] == "U" for lab in dropped0)
    assert all(d.hit == ("link2", "lamp") for d in cr.dropped if d.waypoint == 0)
    assert {r.label(k).short[0] for r in rep.candidates.rungs[:1] for k in range(len(r.q))} == {"D"}
    assert sel.labels[0].elbow == "down" and free.selection.labels[0].elbow == "up"
    assert sel.cost > free.selection.cost
    assert _dense_clear(rep.cell, np.vstack([rep.q_start, sel.q]))


def _start_at_first(free) -> dict:
    """The job's start: the free optimum's first configuration (the arm tucked behind the box)."""
    return {"start_deg": [float(x) for x in np.degrees(free.selection.q[0])]}


def _pillar_in_move_4(free):
    """A slim pillar (r 10 mm, 40 mm tall) standing where the tool passes half way through move 4
    of the free optimum (J1 from -27.8 to +27.8 deg, the TCP crossing y = 0 at x ~ 295 mm): the
    first of a grid of places about the mid-move TCP that meets the mid-move configuration and
    keeps 30 mm clear of every waypoint configuration of the free path."""
    q = free.selection.q
    F = urdf_link_frames(free.robot, ((q[3] + q[4]) / 2)[None])[0]
    tcp = F[7, :3, 3] * 1000.0
    mid = ((q[3] + q[4]) / 2)[None]
    for dz in (10, 20, 0, -10, 30):
        for dx in (0, 5, -5, 10):
            pillar = {"name": "pillar", "shape": "cylinder", "radius_mm": 10, "length_mm": 40,
                      "xyz_mm": [tcp[0] + dx, 0.0, tcp[2] + dz + 20]}
            cell = build_cell(with_cell([pillar], self_collision=False, clearance_mm=30.0), free.robot)
            if cell.check_configs(q).ok.all() and not cell.check_configs(mid, refine_below=np.inf).min_dist[0] > 0:
                return pillar
    raise AssertionError("no place for the pillar")


def test_a_pillar_in_the_j1_sweep(free):
    """Moves 3 -> 4 of the free optimum swing J1 from -27.8 to +27.8 deg. A slim pillar in the
    way half through, clear of the start and of every waypoint, refuses that move; the
    selection goes another way, proven and densely sampled clear, at a higher cost."""
    q = free.selection.q
    job = with_cell([_pillar_in_move_4(free)], self_collision=False, **_start_at_first(free))
    rep = pipeline.run_selection(job)
    cell, sel = rep.cell, rep.selection
    # the pillar is clear of every waypoint configuration of the free path, but not of its move 4
    assert cell.check_configs(q).ok.all()
    assert not check_motions(cell, q[3][None], q[4][None]).ok[0]
    assert sel.status == "ok"
    assert not np.allclose(sel.q, q)
    free_cost = pipeline.run_selection(parse_job({**PAPER, **_start_at_first(free)})).selection.cost
    assert sel.cost > free_cost
    assert _dense_clear(cell, np.vstack([rep.q_start, sel.q]))
    assert sum(len(v) for v in rep.cell_report.refused.values()) >= 1


def test_a_table_the_tool_would_touch_is_an_error_naming_the_waypoint(free):
    """A plate 2 mm in front of the TCP at waypoint 2 (the tool points along +x): every
    configuration reaching it puts the tool within the 10 mm clearance: the error names the
    waypoint, each configuration tried and that it is the tool against the table."""
    table = {"name": "table", "shape": "box", "size_mm": [4, 100, 60], "xyz_mm": [270 + 2 + 2, 0, 830]}
    with pytest.raises(JobError) as e:
        pipeline.plan(with_cell([table], self_collision=False, **_start_at_first(free)))
    msg = str(e.value)
    assert "waypoints[1] (2 forward): every configuration collides (clearance_mm = 10)" in msg
    for lab in ("ULN", "ULF"):
        assert f"{lab}: tool and table 2.0 mm apart" in msg
    for lab in ("DLN", "DRF"):          # elbow down, the forearm (or the tool) meets the plate too
        assert f"{lab}: link3 and table overlap" in msg or f"{lab}: tool and table 2.0 mm apart" in msg


def test_the_table_is_allowed_to_touch_the_tool(free):
    """The same table with allowed_contacts = ["tool"]: the tool may touch it, the plan goes through."""
    table = {"name": "table", "shape": "box", "size_mm": [4, 100, 60], "xyz_mm": [274, 0, 830],
             "allowed_contacts": ["tool"]}
    rep = pipeline.run_selection(with_cell([table], self_collision=False, waypoints=PAPER["waypoints"][:2],
                                           **_start_at_first(free)))
    assert rep.selection.status == "ok"


def test_the_wrist_folded_onto_the_upper_arm():
    """J3 folds the forearm back over the upper arm: at theta3 = -250 deg the wrist housing
    (link4, a 40 mm sphere at the wrist centre) comes within the clearance of the upper arm
    (link2, 60 mm, J2 -> J3); the distance is the point-to-segment distance of the wrist centre
    to the upper arm's axis minus both radii, computed here from the link frames alone."""
    job = parse_job({"robot": "lai6r", "tool": {"length_mm": 10}, "self_collision": True,
                     "waypoints": [{"xyz_mm": [400, 0, 500], "rpy_deg": [0, 180, 0]}]})
    from planner.job import resolve_robot
    cell = build_cell(job, resolve_robot(job))
    names = [cell.pair_names(p) for p in range(len(cell.pairs))]
    p = names.index(("link2", "link4"))
    for th3, folded in ((-250.0, True), (0.0, False)):
        q = np.radians([[0, 0, th3, 0, 0, 0]])
        F = urdf_link_frames(cell.robot, q)[0]
        a, b, w = F[2, :3, 3], F[3, :3, 3], F[4, :3, 3]
        t = np.clip((w - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        by_hand = np.linalg.norm(a + t * (b - a) - w) - 0.060 - 0.040
        d = distances(cell, q, refine_below=np.inf).d[0]
        assert d[p] == pytest.approx(by_hand, abs=1e-12)
        chk = cell.check_configs(q)
        assert bool(chk.ok[0]) != folded
        if folded:
            assert by_hand < cell.clearance


def _small_robot(tmp_path):
    """lai6r with J1, J4 and J6 limited to +-180 deg: 8 candidates or fewer per waypoint (for the eager DP)."""
    import robots
    text = (robots.DATA_DIR / "lai6r.toml").read_text()
    for j in ("J1", "J4", "J6"):
        head = f'name = "{j}"\nsign = 1\n'
        k = text.index(head) + len(head)
        end = text.index("max_vel_deg_s", k)
        text = text[:k] + "min_deg = -180.0\nmax_deg = 180.0\n" + text[end:]
    text = text.replace('name = "lai6r"', 'name = "lai6r_small"', 1)
    p = tmp_path / "lai6r_small.toml"
    p.write_text(text)
    return str(p)


def test_lazy_selection_equals_the_eager_one(tmp_path, free):
    """The lazy DP's optimum equals the DP over the graph with every move checked up front (the
    same free optimum, the same cost), in a cell where the free optimum collides."""
    obstacles = [_pillar_in_move_4(free),
                 {"name": "box", "shape": "box", "size_mm": [200, 200, 50], "xyz_mm": [-300, 0, 1150]}]
    job = parse_job({**PAPER, "robot": _small_robot(tmp_path), "obstacles": obstacles, "waypoints": PAPER["waypoints"][:6],
                     **_start_at_first(free)})
    rep = pipeline.run_selection(job)
    assert rep.selection.status == "ok"
    cands, cell = rep.candidates, rep.cell
    # eager: every move of the graph checked
    bad = {}
    prev_q = rep.q_start[None]
    for i, r in enumerate(cands.rungs):
        qa = np.repeat(prev_q, len(r.q), axis=0)
        qb = np.tile(r.q, (len(prev_q), 1))
        ok = check_motions(cell, qa, qb).ok.reshape(len(prev_q), len(r.q)).T       # (Kb, Ka)
        bad[i] = np.where(ok, 0.0, np.inf)
        prev_q = r.q
    fj = np.array([w.fj for w in job.waypoints], dtype=float)
    eager = select(rep.robot, cands, rep.profile, rep.q_start, fj, edge_extra=lambda i, prev, rung: (
        {"collision": bad[i]} if len(prev.q) == bad[i].shape[1] else
        {"collision": bad[i][:, [int(np.argmin(np.abs((cands.rungs[i - 1].q if i else rep.q_start[None]) - prev.q[0]).max(1)))]]}))
    assert eager.status == "ok"
    assert rep.selection.cost == pytest.approx(eager.cost, rel=1e-12)
    np.testing.assert_array_equal(rep.selection.index, eager.index)
    assert sum(np.isinf(b).sum() for b in bad.values()) > 0          # the cell did refuse moves


def test_a_start_inside_an_obstacle_is_an_error():
    with pytest.raises(JobError, match=r"robot: the start configuration is within the clearance .*link2 and post"):
        pipeline.run_selection(with_cell([{"name": "post", "shape": "sphere", "radius_mm": 30,
                                           "xyz_mm": [0, 0, 600], "frame": "base"}], self_collision=False))


def test_an_obstacle_at_the_base_is_an_error_naming_it():
    with pytest.raises(JobError, match=r"obstacles\[1\]: 'stool' is within the clearance of the robot's base"):
        pipeline.run_selection(with_cell([{"name": "far", "shape": "sphere", "radius_mm": 10, "xyz_mm": [-1500, 0, 0]},
                                          {"name": "stool", "shape": "box", "size_mm": [100, 100, 100],
                                           "xyz_mm": [100, 0, 50], "frame": "base"}]))


def _cage():
    """Four plates 8 mm around the middle 60 % of lai6r's forearm at home (J3 at (0, 0, 855.5),
    the wrist at (494, 0, 975.5) mm, radius 45 mm): above and below it in the arm's plane, and
    on both sides."""
    u = np.array([494.0, 0.0, 120.0]) / np.hypot(494.0, 120.0)
    n = np.array([-120.0, 0.0, 494.0]) / np.hypot(494.0, 120.0)
    c = np.array([247.0, 0.0, 915.5])
    pitch = -np.degrees(np.arctan2(120.0, 494.0))
    L = 0.6 * np.hypot(494.0, 120.0)
    gap = 45.0 + 8.0 + 2.0          # radius + 8 mm + half the plate
    plates = [("top", c + gap * n, [L, 200, 4]), ("bottom", c - gap * n, [L, 200, 4]),
              ("left", c + gap * np.array([0, 1, 0]), [L, 4, 200]), ("right", c - gap * np.array([0, 1, 0]), [L, 4, 200])]
    return [{"name": f"cage {k}", "shape": "box", "size_mm": size, "xyz_mm": list(p), "rpy_deg": [0, pitch, 0],
             "frame": "base"} for k, p, size in plates]


def test_no_collision_free_sequence_names_the_waypoint_and_what_each_move_hits():
    """The arm starts at home inside a cage of four plates 8 mm around its forearm (clearance
    5 mm): the start keeps the clearance, a waypoint to the side (tool down at (0, 450, 600) mm)
    has free configurations, and every move from home to them hits the cage: infeasible at
    waypoints[0], naming what the moves hit."""
    job = with_cell(_cage(), self_collision=False, clearance_mm=5.0,
                    waypoints=[{"name": "side", "xyz_mm": [0, 450, 600], "rpy_deg": [0, 180, 0]}])
    rep = pipeline.run_selection(job)
    assert len(rep.candidates.rungs[0].q) > 0 and rep.cell.check_configs(rep.q_start[None]).ok[0]
    assert rep.selection.status == "infeasible"
    (i, why), *_ = rep.selection.failed
    assert i == 0
    assert why.startswith("waypoints[0] (side): no collision-free move reaches it (clearance_mm = 5): to ")
    assert "link3 and cage" in why and "% of the move" in why
    with pytest.raises(JobError, match=r"waypoints\[0\] \(side\): no collision-free move reaches it"):
        pipeline.plan(job)


def test_a_blend_that_cuts_into_an_obstacle_becomes_a_stop():
    """From a start at (400, -250, 700) mm up to (400, 0, 950), passed with PL100 (a blend whose
    TCP leaves the straight joint moves by ~32 mm), and down to (400, 250, 700), the tool along +x.
    A ball just ahead of the tool where the blended TCP passes, clear of both straight moves
    (proven), is hit by the blend: the trajectory is timed again with an exact stop there, a note
    says so, and the program states PL0 for that waypoint (read from its text)."""
    import kinematics
    from planner.cell.trajectory import first_hit
    noa = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}
    first = pipeline.run_selection(parse_job({"robot": "lai6r", "tool": {"length_mm": 10},
                                              "waypoints": [{"xyz_mm": [400, -250, 700], "noa": noa}]}))
    wps = [{"xyz_mm": [400, 0, 950], "noa": noa, "pl": 100, "fj": 100},
           {"xyz_mm": [400, 250, 700], "noa": noa, "pl": 0, "fj": 100}]
    base = {"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": wps,
            "start_deg": [float(x) for x in np.degrees(first.selection.q[0])]}
    p0 = pipeline.plan(parse_job(base))
    assert p0.trajectory.pl[0] == 100
    Q = np.vstack([p0.selection.q_start, p0.selection.selection.q])
    s = np.linspace(0, 1, 400)
    straight = kinematics.fk(p0.selection.robot, np.concatenate([Q[i] + s[:, None] * (Q[i + 1] - Q[i]) for i in range(2)]))
    T = kinematics.fk(p0.selection.robot, p0.trajectory.q)
    dev = np.sqrt(((T[:, None, :3, 3] - straight[None, :, :3, 3]) ** 2).sum(-1)).min(axis=1)
    k = int(np.argmax(dev))
    assert dev[k] > 0.025
    ahead = T[k, :3, 3] + 0.004 * T[k, :3, 2]         # 4 mm ahead of the TCP: a 5 mm ball reaches 1 mm into the tool
    ball = {"name": "ball", "shape": "sphere", "radius_mm": 5, "frame": "base", "xyz_mm": list(ahead * 1000.0)}
    job = parse_job({**base, "obstacles": [ball], "self_collision": False, "clearance_mm": 2.0})
    p = pipeline.plan(job)
    rep = p.selection
    assert np.allclose(rep.selection.q, p0.selection.selection.q)         # the same configurations
    assert check_motions(rep.cell, Q[:-1], Q[1:]).ok.all()                 # both straight moves are clear
    assert first_hit(rep.cell, p0.trajectory.q).pair == ("tool", "ball")   # the blended one is not
    assert p.trajectory.pl[0] == 0
    assert any("waypoints[0]: PL becomes an exact stop (PL0)" in n and "tool and ball" in n for n in p.trajectory.notes)
    assert [ln.split("PL")[-1].rstrip(";") for ln in p.program_text.splitlines() if ln.startswith("MOVJ")][:2] == ["0", "0"]
    assert first_hit(rep.cell, p.trajectory.q) is None


def test_the_return_home_is_proven_too():
    """The paper job's first five waypoints with its [return_home]. A ball where the tool passes
    on the way home from the free optimum's last configuration, clear of every waypoint
    configuration and of every move between them: the selection does not end in that
    configuration (its return would hit the ball), and the whole timed trajectory, the return
    included, is clear."""
    import kinematics
    from planner.cell.trajectory import first_hit
    five = {**PAPER, "waypoints": PAPER["waypoints"][:5]}
    free = pipeline.run_selection(parse_job(five))
    q = free.selection.q
    path = np.vstack([free.q_start, q])
    for f in np.linspace(0.2, 0.8, 13):
        T = kinematics.fk(free.robot, q[-1] + f * (free.q_start - q[-1]))
        ball = {"name": "ball", "shape": "sphere", "radius_mm": 6, "frame": "base",
                "xyz_mm": list((T[:3, 3] + 0.004 * T[:3, 2]) * 1000.0)}
        job = parse_job({**five, "obstacles": [ball], "self_collision": False, "clearance_mm": 5.0})
        cell = build_cell(job, free.robot)
        if check_motions(cell, path[:-1], path[1:]).ok.all() and not check_motions(cell, q[-1][None], free.q_start[None]).ok[0]:
            break
    else:
        raise AssertionError("no place for the ball")
    p = pipeline.plan(job)
    rep = p.selection
    assert not np.allclose(rep.selection.q[-1], q[-1])
    assert check_motions(rep.cell, rep.selection.q[-1][None], rep.q_start[None]).ok[0]
    assert first_hit(rep.cell, p.trajectory.q) is None
    assert p.trajectory.moves[-1] == "return home"


def test_a_linear_approach_through_a_plate_is_refused():
    """The first waypoint approached sideways on a 60 mm line (approach_axis [0, 1, 0] of the
    TCP: a MOVL the tool sweeps across): a 2 mm plate half way along the line, only as wide as
    the tool, is 19 mm from the tool at both ends of the line but in its way between them: every
    configuration's linear move crosses it (infeasible at the target, naming the plate); the
    same plate 30 mm past the approach point is no obstacle."""
    from kinematics.transforms import matrix_to_rpy
    wp0 = PAPER["waypoints"][0]
    T = parse_job(PAPER).waypoints[0]
    R = T.rotation()
    target = np.array(wp0["xyz_mm"], dtype=float)
    side = R @ [0.0, 1.0, 0.0]                          # the TCP's y in the work frame
    centre = target + 30.0 * side - 5.0 * R[:, 2]       # half way, 5 mm back from the TCP along the tool
    plate = {"name": "plate", "shape": "box", "size_mm": [2, 10, 8], "xyz_mm": list(centre),
             "rpy_deg": list(np.degrees(matrix_to_rpy(np.column_stack([side, np.cross(R[:, 2], side), R[:, 2]]))))}
    wps = [{**wp0, "approach_mm": 60, "approach_axis": [0, 1, 0]}]
    base = {**PAPER, "waypoints": wps, "self_collision": False, "clearance_mm": 2.0}
    rep = pipeline.run_selection(parse_job({**base, "obstacles": [plate]}))
    assert rep.selection.status == "infeasible"
    assert "no collision-free move reaches it" in rep.selection.failed[0][1] and "plate" in rep.selection.failed[0][1]
    beyond = {**plate, "xyz_mm": list(centre + 60.0 * side)}       # 30 mm past the approach point
    assert pipeline.run_selection(parse_job({**base, "obstacles": [beyond]})).selection.status == "ok"


def test_the_soft_clearance_term_prefers_room(free):
    """A ball 40 mm behind the elbow of the free optimum's first configuration: clear (the
    10 mm clearance holds), so the plain profile keeps that configuration; a profile with a
    clearance weight moves away from it, and its breakdown's clearance term equals the penalty
    of the chosen candidates' distances, computed here from the distances alone."""
    from planner.selection.costs import clearance_penalty
    from planner.selection.weights import get_profile
    F = urdf_link_frames(free.robot, free.selection.q[:1])[0]
    ball = {"name": "ball", "shape": "sphere", "radius_mm": 20, "xyz_mm": list(F[3, :3, 3] * 1000.0 + [-(60 + 20 + 40), 0, 0])}
    plain = pipeline.run_selection(with_cell([ball], self_collision=False))
    assert np.allclose(plain.selection.q[0], free.selection.q[0])
    weights = {"roomy": {"base": "paper", "clearance": 50.0, "clearance_threshold_mm": 200.0}}
    rep = pipeline.run_selection(with_cell([ball], self_collision=False, weights=weights, profile="roomy"))
    sel = rep.selection
    assert sel.status == "ok" and not np.allclose(sel.q[0], free.selection.q[0])
    d = rep.cell.check_configs(sel.q, refine_below=np.inf).min_dist
    prof = get_profile("roomy", weights)
    assert sel.breakdown["clearance"] == pytest.approx(float(clearance_penalty(prof, d, rep.cell.clearance).sum()), rel=1e-9)
    assert d[0] > plain.cell.check_configs(plain.selection.q[:1], refine_below=np.inf).min_dist[0]
