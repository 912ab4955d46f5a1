"""The cell in the job: [[obstacles]] validation (each error names the obstacle), cell files,
meshes (a cube as an STL file measures like the box), units, and the HTTP face."""

import json

import numpy as np
import pytest

from planner.cell import build_cell
from planner.cell.check import distances
from planner.errors import JobError
from planner.job import load_job, parse_job, resolve_robot

WP = [{"xyz_mm": [400, 0, 500], "rpy_deg": [0, 180, 0]}]


def job_with(obstacles, **kw):
    return parse_job({"robot": "lai6r", "waypoints": WP, "obstacles": obstacles, **kw})


def errors_of(obstacles, **kw) -> list:
    with pytest.raises(JobError) as e:
        job_with(obstacles, **kw)
    return e.value.errors


@pytest.mark.parametrize("ob, where, words", [
    ({"name": "b", "shape": "box"}, "obstacles[0]", "'b': a box takes size_mm; missing size_mm"),
    ({"name": "b", "shape": "box", "size_mm": [100, 0, 50]}, "obstacles[0]", "'b': size_mm[1]: expected > 0 mm, got 0.0"),
    ({"name": "b", "shape": "box", "size_mm": [1, 1, 1], "radius_mm": 3}, "obstacles[0]", "radius_mm is not for a box"),
    ({"name": "c", "shape": "cylinder", "radius_mm": 5}, "obstacles[0]", "'c': a cylinder takes radius_mm and length_mm; missing length_mm"),
    ({"name": "s", "shape": "sphere", "radius_mm": -1}, "obstacles[0].radius_mm", "greater than 0"),
    ({"name": "s", "shape": "sphere", "radius_mm": 5, "xyz_mm": [0, float("nan"), 0]}, "obstacles[0].xyz_mm[1]", "finite"),
    ({"name": "s", "shape": "cone", "radius_mm": 5}, "obstacles[0].shape", "'box', 'cylinder', 'sphere' or 'mesh'"),
    ({"name": "s", "shape": "sphere", "radius_mm": 5, "frame": "tool"}, "obstacles[0].frame", "'work' or 'base'"),
    ({"name": "s", "shape": "sphere", "radius_mm": 5, "quat_wxyz": [1, 1, 0, 0]}, "obstacles[0]", "'s': quat_wxyz is not a unit"),
    ({"name": "s", "shape": "sphere", "radius_mm": 5, "allowed_contacts": ["gripper"]}, "obstacles[0].allowed_contacts[0]",
     "'tool'"),
    ({"shape": "sphere", "radius_mm": 5}, "obstacles[0].name", "Field required"),
    ({"name": "m", "shape": "mesh", "file": "/nonexistent/part.stl"}, "obstacles[0].file", "'m': mesh file '/nonexistent/part.stl' does not exist"),
])
def test_an_obstacle_error_names_the_obstacle(ob, where, words):
    errs = errors_of([ob])
    assert any(loc == where and words in msg for loc, msg in errs), errs


def test_obstacle_names_are_unique():
    errs = errors_of([{"name": "p", "shape": "sphere", "radius_mm": 5}, {"name": "p", "shape": "sphere", "radius_mm": 9}])
    assert any("obstacles[1].name: 'p' is also the name of obstacles[0]" in msg for _, msg in errs), errs


def test_clearance_and_tool_shape_fields():
    assert job_with([]).clearance_mm == 10.0
    assert any(loc == "clearance_mm" for loc, _ in errors_of([], clearance_mm=-1))
    with pytest.raises(JobError, match="tool: .*radius_mm .* or mesh, not both"):
        parse_job({"robot": "lai6r", "waypoints": WP, "tool": {"length_mm": 50, "radius_mm": 5, "mesh": "x.stl"}})


def _cube_stl(path, edge_mm: float) -> None:
    """An ASCII STL cube of ``edge_mm`` centred on its origin (12 triangles), written by hand."""
    h = edge_mm / 2
    v = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4),
             (1, 5, 7), (1, 7, 3)]
    lines = ["solid cube"]
    for a, b, c in faces:
        n = np.cross(v[b] - v[a], v[c] - v[a])
        n = n / np.linalg.norm(n)
        lines += [f"facet normal {n[0]} {n[1]} {n[2]}", "outer loop"] + [f"vertex {p[0]} {p[1]} {p[2]}" for p in (v[a], v[b], v[c])] \
            + ["endloop", "endfacet"]
    lines.append("endsolid cube")
    path.write_text("\n".join(lines) + "\n")


def test_a_mesh_obstacle_measures_like_the_box_it_is(tmp_path):
    """A 200 mm cube given as an STL file (mm) and as a box at the same pose: every pair's
    distance agrees at random configurations (coal's mesh and box algorithms, 1e-6 m)."""
    _cube_stl(tmp_path / "cube.stl", 200.0)
    pose = {"xyz_mm": [350, 250, 450], "rpy_deg": [10, 20, 30]}
    as_box = job_with([{"name": "cube", "shape": "box", "size_mm": [200, 200, 200], **pose}], self_collision=False)
    as_mesh = job_with([{"name": "cube", "shape": "mesh", "file": str(tmp_path / "cube.stl"), **pose}], self_collision=False)
    robot = resolve_robot(as_box)
    cb, cm = build_cell(as_box, robot), build_cell(as_mesh, robot)
    q = np.random.default_rng(2).uniform(robot.lower, robot.upper, (30, 6))
    db, dm = distances(cb, q, refine_below=np.inf).d, distances(cm, q, refine_below=np.inf).d
    apart = (db > 1e-3) & (dm > 1e-3)
    np.testing.assert_allclose(dm[apart], db[apart], atol=1e-6)
    assert ((db <= 0) == (dm <= 1e-9)).all()          # they overlap at the same configurations


def test_a_mesh_that_does_not_load_is_an_error(tmp_path):
    bad = tmp_path / "bad.stl"
    bad.write_text("not a mesh")
    errs = errors_of([{"name": "junk", "shape": "mesh", "file": str(bad)}])
    assert errs[0][0] == "obstacles[0].file" and errs[0][1].startswith(f"'junk': cannot read mesh file '{bad}'")


def test_a_cell_file_is_read_with_the_job_relative_to_it(tmp_path):
    """``cell = "cells/cell.toml"``: its obstacles come first, its mesh file relative to the
    cell file, the job's own after; an error in the cell file names that file and the index in it."""
    (tmp_path / "cells").mkdir()
    _cube_stl(tmp_path / "cells" / "cube.stl", 100.0)
    (tmp_path / "cells" / "cell.toml").write_text(
        '[[obstacles]]\nname = "fixture"\nshape = "mesh"\nfile = "cube.stl"\nxyz_mm = [600, 0, 100]\n\n'
        '[[obstacles]]\nname = "post"\nshape = "cylinder"\nradius_mm = 40\nlength_mm = 900\nxyz_mm = [-500, 0, 450]\n')
    job_text = ('robot = "lai6r"\ncell = "cells/cell.toml"\n[[obstacles]]\nname = "ball"\nshape = "sphere"\n'
                'radius_mm = 30\nxyz_mm = [0, 600, 800]\n[[waypoints]]\nxyz_mm = [400, 0, 500]\nrpy_deg = [0, 180, 0]\n')
    (tmp_path / "job.toml").write_text(job_text)
    job = load_job(tmp_path / "job.toml")
    assert [o.name for o in job.obstacles] == ["fixture", "post", "ball"]
    assert job.obstacles[0].file == str((tmp_path / "cells" / "cube.stl").resolve())
    (tmp_path / "cells" / "cell.toml").write_text('[[obstacles]]\nname = "bad"\nshape = "box"\nsize_mm = [1, 2]\n')
    with pytest.raises(JobError) as e:
        load_job(tmp_path / "job.toml")
    assert e.value.source.endswith("cell.toml") and e.value.errors[0][0] == "obstacles[0].size_mm"
    (tmp_path / "job.toml").write_text(job_text.replace("cells/cell.toml", "cells/none.toml"))
    with pytest.raises(JobError, match=r"cell: cell file .*none.toml' does not exist"):
        load_job(tmp_path / "job.toml")


def test_a_cell_key_is_refused_where_no_job_file_is():
    with pytest.raises(JobError, match=r"cell: a cell file is read with a job file"):
        parse_job({"robot": "lai6r", "waypoints": WP, "cell": "cell.toml"})


def test_a_job_in_metres_gives_its_obstacles_in_metres():
    mm = job_with([{"name": "b", "shape": "box", "size_mm": [100, 200, 300], "xyz_mm": [400, 0, 100]},
                   {"name": "c", "shape": "cylinder", "radius_mm": 20, "length_mm": 500}], clearance_mm=15,
                  tool={"length_mm": 100, "radius_mm": 12})
    m = job_with([{"name": "b", "shape": "box", "size_mm": [0.1, 0.2, 0.3], "xyz_mm": [0.4, 0, 0.1]},
                  {"name": "c", "shape": "cylinder", "radius_mm": 0.02, "length_mm": 0.5}], clearance_mm=0.015,
                 tool={"length_mm": 0.1, "radius_mm": 0.012}, units="m",
                 waypoints=[{"xyz_mm": [0.4, 0, 0.5], "rpy_deg": [0, 180, 0]}])
    for a, b in zip(mm.obstacles, m.obstacles):
        for key, va in a.model_dump().items():
            vb = getattr(b, key)
            assert (vb == pytest.approx(va, abs=1e-9)) if va is not None and key != "name" and key != "shape" else vb == va
    assert m.clearance_mm == pytest.approx(15) and m.tool.radius_mm == pytest.approx(12)


def test_the_service_plans_a_job_with_obstacles(client):
    """/v1/plan takes the same keys over HTTP; a colliding waypoint is a 422 naming it."""
    from planner.job import load_job as lj
    job = lj("experiments/jobs/paper_box.toml").model_dump(mode="json", exclude_none=True)
    job["obstacles"] = [{"name": "far", "shape": "box", "size_mm": [100, 100, 100], "xyz_mm": [-1500, 0, 0]}]
    r = client.post("/v1/plan", json={"job": job})
    assert r.status_code == 200, r.text
    job["obstacles"] = [{"name": "wall", "shape": "box", "size_mm": [4, 100, 60], "xyz_mm": [274, 0, 830]}]
    job["start_deg"] = [0.0, -45.0, 44.9, 0.0, 0.1, 0.0]
    r = client.post("/v1/plan", json={"job": job})
    assert r.status_code == 422 and "every configuration collides" in r.text and "wall" in r.text
