"""Benchmark of the cell (issue 16): collision checks per second of the arm against a
20-obstacle cell, against pinocchio's own ``computeCollisions`` / ``computeDistances`` loop over
the same shapes and pairs in the same run, and the paper job planned in that cell against the
same job without a cell.

The cell (experiments/jobs/workshop_cell.toml, :func:`paper_cell`): the paper's box job
(experiments/jobs/paper_box.toml) in a workshop: a floor (the base stands on it: ``allowed_contacts = ["base_link"]``), the fixture
box in front (the paper's targets surround it), a table, four fence panels, four pillars, a
cable tray overhead, two shelves, a tool stand, a lamp, a barrel, a camera and a conveyor
guard: 20 obstacles, boxes, cylinders and spheres, none of them in the way of the free plan
except where noted in the output. Self-collision on (the default with obstacles).

Rows:

* ``checks``: N random configurations (inside the limits) checked against every pair:
  ``Cell.check_configs`` (the numpy broad phase, coal where a bound is below the clearance) and
  ``planner.cell.check.distances`` with every pair exact, against pinocchio's
  ``computeCollisions`` and ``computeDistances`` looped over the configurations (C++ for the
  pairs, one Python call per configuration) on a ``GeometryModel`` holding exactly the cell's
  shapes and pairs. The verdicts are compared (they must agree where no pair is within 1e-6 m
  of the clearance... pinocchio's collision is at zero distance, so the comparison runs at
  clearance 0).
* ``moves``: conservative advancement of M random straight moves (the guaranteed check) in moves
  per second.
* ``plan``: ``planner.pipeline.plan`` of the paper job (best of R), without a cell and in the
  cell, and the ratio (the issue's target: under 5x); the stages' times.

Run: ``python experiments/bench_collision.py [--quick]`` (the suite runs ``--quick``).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from planner import pipeline  # noqa: E402
from planner.cell import build_cell  # noqa: E402
from planner.cell.check import check_motions, distances  # noqa: E402
from planner.job import load_job, parse_job  # noqa: E402


CELL_FILE = ROOT / "experiments" / "jobs" / "workshop_cell.toml"


def paper_cell() -> list[dict]:
    """The 20 obstacles of the benchmark cell (experiments/jobs/workshop_cell.toml)."""
    import tomllib
    return tomllib.loads(CELL_FILE.read_text())["obstacles"]


def _pinocchio_geometry(cell):
    """A pinocchio model of the arm and a GeometryModel with exactly the cell's shapes (the
    same coal geometries at the same placements, obstacles on the universe) and pairs."""
    import pinocchio as pin

    from kinematics.pinocchio_model import build_model
    model, _ = build_model(cell.robot)
    gm = pin.GeometryModel()
    for k, s in enumerate(cell.shapes + cell.obstacles):
        parent = 0 if s.frame <= 0 else s.frame          # joint i moves URDF link i
        T = s.T
        gm.addGeometryObject(pin.GeometryObject(f"{s.name}#{k}", parent, pin.SE3(T[:3, :3], T[:3, 3]), s.geometry()))
    for a, b in cell.pairs:
        gm.addCollisionPair(pin.CollisionPair(int(a), int(b)))
    return pin, model, gm


def bench_checks(cell, n: int) -> list[tuple]:
    from kinematics.pinocchio_model import pinocchio_q
    pin, model, gm = _pinocchio_geometry(cell)
    data, gd = model.createData(), gm.createData()
    robot = cell.robot
    q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (n, 6))
    pq = pinocchio_q(robot, q)
    rows = []
    t = time.perf_counter()
    ours = cell.check_configs(q)
    t_ours = time.perf_counter() - t
    t = time.perf_counter()
    exact = distances(cell, q, refine_below=np.inf).d
    t_exact = time.perf_counter() - t
    t = time.perf_counter()
    hit = np.array([pin.computeCollisions(model, data, gm, gd, pq[k], False) for k in range(n)])
    t_pc = time.perf_counter() - t
    t = time.perf_counter()
    pd = np.empty((n, len(cell.pairs)))
    for k in range(n):
        pin.computeDistances(model, data, gm, gd, pq[k])
        pd[k] = [r.min_distance for r in gd.distanceResults]
    t_pd = time.perf_counter() - t
    zero = cell.check_configs(q, refine_below=1e-12)      # our verdict at clearance 0, as pinocchio's
    ours0 = ~(distances(cell, q, 1e-9).d <= 0).any(axis=1)
    agree = float(np.mean(ours0 == ~hit))
    apart = (exact > 1e-4) & (pd > 1e-4)
    err = float(np.abs(exact - pd)[apart].max()) if apart.any() else float("nan")
    rows += [("pinocchio computeCollisions loop", n / t_pc, 1.0),
             ("check_configs (clearance, bounds + coal)", n / t_ours, t_pc / t_ours),
             ("pinocchio computeDistances loop", n / t_pd, t_pc / t_pd),
             ("distances, every pair exact (coal)", n / t_exact, t_pc / t_exact)]
    del zero
    return rows, agree, err, float(np.mean(ours.ok))


def bench_moves(cell, m: int) -> tuple[float, float, int]:
    robot = cell.robot
    rng = np.random.default_rng(1)
    qa = rng.uniform(robot.lower * 0.5, robot.upper * 0.5, (m, 6))
    qb = np.clip(qa + rng.normal(0, 0.3, (m, 6)), robot.lower, robot.upper)
    t = time.perf_counter()
    res = check_motions(cell, qa, qb)
    return m / (time.perf_counter() - t), float(res.ok.mean()), res.steps


def best_plan(job, reps: int):
    best, stages = np.inf, None
    for _ in range(reps):
        t = time.perf_counter()
        p = pipeline.plan(job)
        dt = time.perf_counter() - t
        if dt < best:
            best, stages, plan = dt, p.stage_seconds, p
    return best, stages, plan


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (the test suite)")
    args = ap.parse_args(argv)
    n, m, reps = (200, 50, 2) if args.quick else (3000, 500, 7)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}")
    paper = load_job(ROOT / "experiments" / "jobs" / "paper_box.toml").model_dump(exclude_none=True)
    free_job = parse_job(paper)
    cell_job = parse_job({**paper, "obstacles": paper_cell()})
    robot = pipeline.check_plannable(cell_job)
    cell = build_cell(cell_job, robot)
    print(f"cell: {len(cell.obstacles)} obstacles, {cell.R} arm shapes, {len(cell.pairs)} pairs checked "
          f"({int(sum(cell.env_pairs))} arm-obstacle, {int(sum(~cell.env_pairs))} self)")
    rows, agree, err, free = bench_checks(cell, n)
    print(f"\nchecks of {n} random configurations ({100 * free:.0f} % keep the {cell.clearance * 1e3:g} mm clearance):")
    print(f"  {'what':44s} {'configs/s':>12s} {'x pinocchio computeCollisions':>30s}")
    for what, rate, ratio in rows:
        print(f"  {what:44s} {rate:12.0f} {ratio:30.2f}")
    print(f"  verdicts at clearance 0 agree with pinocchio's on {100 * agree:.2f} % of the configurations; "
          f"distances of pairs apart differ by at most {err:.1e} m")
    rate, ok, steps = bench_moves(cell, m)
    print(f"\nmoves: {m} random straight moves by conservative advancement: {rate:.0f} moves/s "
          f"({100 * ok:.0f} % proven clear, {steps} steps for the longest)")
    pipeline.plan(free_job)
    pipeline.plan(cell_job)                      # warm: imports, first calls
    t_free, s_free, _ = best_plan(free_job, reps)
    t_cell, s_cell, p = best_plan(cell_job, reps)
    cr = p.selection.cell_report
    print(f"\nplan of the paper job (best of {reps}):")
    print(f"  {'':12s} {'total ms':>9s} {'select':>8s} {'timing':>8s} {'program':>8s}")
    for what, t, s in (("no cell", t_free, s_free), ("20 obstacles", t_cell, s_cell)):
        print(f"  {what:12s} {t * 1e3:9.1f} {s['select'] * 1e3:8.1f} {s['timing'] * 1e3:8.1f} {s['program'] * 1e3:8.1f}")
    print(f"  ratio {t_cell / t_free:.2f}x (target < 5x); the cell dropped {len(cr.dropped)} candidates, checked "
          f"{cr.checked_moves} moves in {cr.rounds} selection rounds, refused "
          f"{sum(len(v) for v in cr.refused.values())}; the same path as without the cell: "
          f"{bool(np.allclose(p.selection.selection.q, pipeline.run_selection(free_job).selection.q))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
