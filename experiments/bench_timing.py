"""Benchmark of the time laws: cycle time and planning time of the paper job and of a
200-waypoint job in every mode, against stopping at every waypoint (the baseline) in the same run.

Modes: ``ptp`` stop at every point (pl = 0), ``ptp`` blended with the heuristic passing
velocities and with the casadi-optimised ones (pl of the job, or 50 for the generated job),
``smooth`` (toppra, with torque limits when the robot has inertial data). Every trajectory is
verified (planner.timing.verify) inside the timed call. Planning time is the best of 3.

The issue 17 rows (:func:`speed_rows`) time the laws against their bare engines on the same
points in the same run: ``time_ptp`` against a plain ruckig loop, smooth mode with torque limits
against plain toppra with the same constraints.

Run: ``python experiments/bench_timing.py [--quick]`` (``--quick``: a 40-waypoint job instead of
200, for the test suite).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent

from planner.job import load_job, parse_job  # noqa: E402
from planner.pipeline import run_selection  # noqa: E402
from planner.timing import time_path  # noqa: E402


def grid_job(n: int) -> dict:
    """n waypoints zig-zagging over a 200 x 200 mm face in front of lai6r, the paper's tool axis."""
    noa = {"n": [0, 0, 1], "o": [0, -1, 0], "a": [1, 0, 0]}
    side = int(np.ceil(np.sqrt(n)))
    pts = []
    for r in range(side):
        ys = np.linspace(-100, 100, side)
        for y in (ys if r % 2 == 0 else ys[::-1]):
            pts.append([270.0, float(y), 780.0 + 120.0 * r / max(1, side - 1)])
    return {"name": f"grid{n}", "robot": "lai6r", "tool": {"length_mm": 10},
            "waypoints": [{"xyz_mm": p, "noa": noa, "fj": 80, "pl": 50} for p in pts[:n]]}


def best(fn, reps=3):
    out, tb = None, float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        tb = min(tb, time.perf_counter() - t0)
    return out, tb


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    n_big = 40 if args.quick else 200
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, CPython {platform.python_version()}, numpy {np.__version__}")
    jobs = [("paper_box", load_job(ROOT / "jobs" / "paper_box.toml")), (f"grid{n_big}", parse_job(grid_job(n_big)))]
    import toppra  # noqa: F401  (imported once, outside the timings: ~1 s, it pulls in matplotlib)
    print(f"\n{'job':<10} {'mode':<22} {'cycle s':>9} {'vs stop':>8} {'plan ms':>9} {'vs stop':>8}  notes")
    worse = []
    for name, job in jobs:
        rep = run_selection(job, "paper")
        path = np.vstack([rep.q_start, rep.selection.q])
        fj = np.array([w.fj for w in job.waypoints], float)
        pl = np.array([w.pl for w in job.waypoints])
        rows = [("ptp stop", dict(pl=np.zeros_like(pl))), ("ptp blend heuristic", dict(pl=pl, blend="heuristic")),
                ("ptp blend casadi", dict(pl=pl, blend="optimal")), ("smooth (toppra)", dict(pl=pl, mode="smooth"))]
        base = None
        res = {}
        for label, kw in rows:
            kw = dict(kw)
            plv = kw.pop("pl")
            tr, t_plan = best(lambda plv=plv, kw=kw: time_path(rep.robot, path, fj, plv, **kw), 1 if "smooth" in label else 3)
            if base is None:
                base = (tr.duration, t_plan)
            res[label] = tr.duration
            note = "; ".join(tr.notes)[:60]
            print(f"{name:<10} {label:<22} {tr.duration:>9.3f} {tr.duration / base[0]:>7.3f}x {t_plan * 1e3:>9.1f} "
                  f"{t_plan / base[1]:>7.1f}x  {note}")
        if res["ptp blend casadi"] > res["ptp blend heuristic"] + 1e-12:
            worse.append(name)
    # casadi never slower than the heuristic, on random jobs across robots too
    import robots
    rng = np.random.default_rng(1)
    tried = 0
    for rname in ("kuka_kr6_r700_sixx", "abb_irb1200", "staubli_tx40", "puma560"):
        r = robots.load(rname)
        for _ in range(1 if args.quick else 3):
            qp = np.clip(np.cumsum(rng.normal(0, 0.3, (12, 6)), axis=0) + r.home, r.lower * 0.9, r.upper * 0.9)
            f = rng.uniform(30, 100, 11)
            p = rng.choice([10, 50, 100], 11)
            h = time_path(r, qp, f, p, blend="heuristic").duration
            o = time_path(r, qp, f, p, blend="optimal").duration
            tried += 1
            if o > h + 1e-12:
                worse.append(f"{rname} random")
    print(f"\ncasadi-optimised blending slower than the heuristic on: {worse or 'no job'} "
          f"({len(jobs) + tried} jobs tried; the optimised velocities are kept only when ruckig's cycle is not longer)")
    linear_rows(n_big)
    speed_rows(n_big)
    return 0


def _plain_ruckig(robot, dt: float):
    """The plain loops' ruckig objects (one Ruckig, input with phase synchronisation, trajectory),
    ruckig's DurationDiscretization and the robot's velocity, acceleration and jerk limits."""
    from ruckig import DurationDiscretization, InputParameter, Ruckig, Synchronization
    from ruckig import Trajectory as RTrajectory
    otg, inp, tr = Ruckig(6, dt), InputParameter(6), RTrajectory(6)
    inp.synchronization = Synchronization.Phase
    limits = tuple(np.asarray(x) for x in (robot.max_vel, robot.max_acc, robot.max_jerk))
    return otg, inp, tr, DurationDiscretization, limits


def plain_ruckig_loop(robot, path: np.ndarray, fj: np.ndarray, dt: float) -> float:
    """The floor a ptp time law can reach: one Ruckig object, one rest-to-rest phase-synchronised
    ``calculate`` per move on the same points and limits, nothing else (no profiles read, no
    sampling, no verification). Returns the sum of the durations."""
    otg, inp, tr, modes, (vel, acc, jerk) = _plain_ruckig(robot, dt)
    inp.duration_discretization = modes.Continuous
    zero = [0.0] * 6
    total = 0.0
    for i in range(len(path) - 1):
        s = fj[i] / 100.0
        inp.current_position, inp.target_position = path[i].tolist(), path[i + 1].tolist()
        inp.current_velocity = inp.current_acceleration = inp.target_velocity = inp.target_acceleration = zero
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = (vel * s).tolist(), (acc * s * s).tolist(), \
            (jerk * s ** 3).tolist()
        otg.calculate(inp, tr)
        total += tr.duration
    return total


def plain_ruckig_passing_loop(robot, path: np.ndarray, v: np.ndarray, fj: np.ndarray, dt: float) -> float:
    """:func:`plain_ruckig_loop` through given passing velocities ``v`` (W + 1, 6): what a blended
    ptp law cannot do without, each move from ``v[i]`` to ``v[i + 1]`` with ruckig's discrete
    duration where it does not start and end at rest (as :func:`planner.timing.ptp.time_ptp`
    times it), nothing else. Returns the sum of the durations."""
    otg, inp, tr, modes, (vel, acc, jerk) = _plain_ruckig(robot, dt)
    zero = [0.0] * 6
    total = 0.0
    for i in range(len(path) - 1):
        s = fj[i] / 100.0
        inp.current_position, inp.target_position = path[i].tolist(), path[i + 1].tolist()
        inp.current_velocity, inp.target_velocity = v[i].tolist(), v[i + 1].tolist()
        inp.current_acceleration = inp.target_acceleration = zero
        inp.duration_discretization = modes.Discrete if v[i].any() or v[i + 1].any() else modes.Continuous
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = (vel * s).tolist(), (acc * s * s).tolist(), \
            (jerk * s ** 3).tolist()
        otg.calculate(inp, tr)
        total += tr.duration
    return total


def plain_toppra(robot, path: np.ndarray, fj: np.ndarray):
    """toppra alone on the smooth law's problem: the same spline, grid, velocity, acceleration and
    torque limits (first margin), torques from pinocchio's RNEA one point at a time, as toppra's
    own examples do; no re-sampling, no verification."""
    import pinocchio as pin
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    from kinematics.pinocchio_model import build_model
    from planner.timing.limits import move_limits
    from planner.timing.smooth import GRID_PER_SEGMENT, MARGINS, _within_limits_path
    _, _, spline, s = _within_limits_path(robot, path)
    grid = np.unique(np.concatenate([np.linspace(s[i], s[i + 1], GRID_PER_SEGMENT + 1) for i in range(len(s) - 1)]))
    lim, m = move_limits(robot, float(np.min(fj))), MARGINS[0]
    model, _ = build_model(robot)
    data = model.createData()
    M = np.asarray(robot.chain.joint_map)
    tl = np.asarray(robot.max_torque) * m
    interp = constraint.DiscretizationType.Interpolation
    cons = [constraint.JointVelocityConstraint(np.column_stack([-lim.vel, lim.vel]) * m),
            constraint.JointAccelerationConstraint(np.column_stack([-lim.acc, lim.acc]) * m, discretization_scheme=interp),
            constraint.JointTorqueConstraint(lambda q, qd, qdd: M.T @ pin.rnea(model, data, M @ q, M @ qd, M @ qdd),
                                             np.column_stack([-tl, tl]), np.zeros(6), discretization_scheme=interp)]
    out = algo.TOPPRA(cons, spline, gridpoints=grid, parametrizer="ParametrizeConstAccel").compute_trajectory(0.0, 0.0)
    return out.duration


def paired(fn, base, reps: int):
    """Best time of ``fn`` and of ``base`` over ``reps`` rounds, the two run one after the other in
    each round (so both see the same load on a shared machine)."""
    t_fn = t_base = float("inf")
    out = None
    for _ in range(reps):
        t0 = time.perf_counter()
        base()
        t1 = time.perf_counter()
        out = fn()
        t2 = time.perf_counter()
        t_base, t_fn = min(t_base, t1 - t0), min(t_fn, t2 - t1)
    return out, t_fn, t_base


def speed_rows(n: int, reps: int = 7) -> None:
    """Issue 17: the time laws against their bare engines on the grid job's selected path, in the
    same run (best of ``reps``, law and baseline alternating): (a) ``time_ptp`` (pl = 0, and
    blended at the job's pl; sampling included, verification not) against
    :func:`plain_ruckig_loop` (the rest-to-rest loop, for both rows); target <= 5x; and the
    blended one against :func:`plain_ruckig_passing_loop` through its own passing velocities
    (ruckig's share of it). (b) ``time_path(mode="smooth")`` with torque limits (sampling and verification included)
    against :func:`plain_toppra`; target <= 1.3x."""
    from planner.timing.ptp import time_ptp
    rep = run_selection(parse_job(grid_job(n)), "paper")
    robot, path = rep.robot, np.vstack([rep.q_start, rep.selection.q])
    fj = np.array([w.fj for w in rep.job.waypoints], float)
    pl = np.array([w.pl for w in rep.job.waypoints])
    print(f"\n{'issue 17 row (' + str(n) + ' moves)':<44} {'ms':>8} {'baseline ms':>12} {'ratio':>7}  target")
    for label, plv in (("time_ptp pl=0 / plain ruckig loop", np.zeros_like(pl)),
                       ("time_ptp blended / plain ruckig loop", pl)):
        _, t, t_loop = paired(lambda plv=plv: time_ptp(robot, path, fj, plv, 0.004),
                              lambda: plain_ruckig_loop(robot, path, fj, 0.004), reps)
        print(f"{label:<44} {t * 1e3:>8.2f} {t_loop * 1e3:>12.2f} {t / t_loop:>6.1f}x  <= 5x")
    # the blended law against ruckig alone through the same passing velocities (the law's own)
    from planner.timing.limits import move_limits
    from planner.timing.ptp import passing_velocities, stop_durations
    limits = [move_limits(robot, float(f)) for f in fj]
    v = passing_velocities(path, stop_durations(robot, path[:-1], path[1:], fj, 0.004), limits, pl)
    _, t, t_loop = paired(lambda: time_ptp(robot, path, fj, pl, 0.004),
                          lambda: plain_ruckig_passing_loop(robot, path, v, fj, 0.004), reps)
    print(f"{'time_ptp blended / ruckig through its v':<44} {t * 1e3:>8.2f} {t_loop * 1e3:>12.2f} {t / t_loop:>6.1f}x  (ruckig's own share)")
    _kernel_ptp_rows(robot, path, fj, pl, reps)
    tr, t_smooth, t_plain = paired(lambda: time_path(robot, path, fj, pl, mode="smooth"),
                                   lambda: plain_toppra(robot, path, fj), max(2, reps // 2))
    print(f"{'smooth+torque (verified) / plain toppra':<44} {t_smooth * 1e3:>8.2f} {t_plain * 1e3:>12.2f} "
          f"{t_smooth / t_plain:>6.2f}x  <= 1.3x  (cycle {tr.duration:.3f} s)")



def _kernel_ptp_rows(robot, path, fj, pl, reps: int) -> None:
    """The two ptp rows again with the compiled kernels on (``kinematics.accel``: the sampler),
    against the same plain ruckig loop in the same run; skipped without numba, or when they
    are already on (``SIXR_ACCEL=1``: the rows above are then the kernels' own)."""
    from kinematics import accel
    from planner.timing.ptp import time_ptp
    if accel.active() or not accel.installed():
        return
    accel.enable()
    try:
        for label, plv in (("  the same, compiled kernels on (pl=0)", np.zeros_like(pl)),
                           ("  the same, compiled kernels on (blended)", pl)):
            _, t, t_loop = paired(lambda plv=plv: time_ptp(robot, path, fj, plv, 0.004),
                                  lambda: plain_ruckig_loop(robot, path, fj, 0.004), reps)
            print(f"{label:<44} {t * 1e3:>8.2f} {t_loop * 1e3:>12.2f} {t / t_loop:>6.1f}x  <= 5x")
    finally:
        accel.disable()


def linear_rows(n: int) -> None:
    """The timing stage of the grid job with every second move linear (MOVL at 200 mm/s),
    against the same job all MOVJ, in the same run (selection excluded, verification
    included). Target (issue 11): a MOVL move costs at most 3x a MOVJ move."""
    from planner.pipeline import time_selection
    base = grid_job(n)
    mixed = {**base, "name": f"grid{n} half movl",
             "waypoints": [{**w, "motion": "movl", "fl_mm_s": 200.0} if i % 2 else w
                           for i, w in enumerate(base["waypoints"])]}
    reps = {k: run_selection(parse_job(j), "paper") for k, j in (("movj", base), ("movl", mixed))}
    out = {k: best(lambda r=r: time_selection(r, "ptp"), 3) for k, r in reps.items()}
    (tj, t_j), (tl, t_l) = out["movj"], out["movl"]
    per_movj = t_j / n
    n_l = n // 2
    per_movl = (t_l - (n - n_l) * per_movj) / n_l
    print(f"\n{'job':<22} {'moves':>6} {'cycle s':>9} {'timing ms':>10} {'per move ms':>12}")
    print(f"{'grid all MOVJ':<22} {n:>6} {tj.duration:>9.3f} {t_j * 1e3:>10.1f} {per_movj * 1e3:>12.3f}")
    print(f"{'grid half MOVL':<22} {n:>6} {tl.duration:>9.3f} {t_l * 1e3:>10.1f} {t_l / n * 1e3:>12.3f}")
    from planner.outputs.export import tcp_speeds          # forward kinematics of the samples, not the time law
    speed = tcp_speeds(reps["movl"].robot, tl)
    on_lines = np.zeros(len(tl.t), dtype=bool)
    for i in range(1, n, 2):
        on_lines |= (tl.t >= tl.segment_start[i]) & (tl.t <= tl.segment_start[i] + tl.durations[i])
    print(f"one MOVL move costs {per_movl / per_movj:.2f}x one MOVJ move (target <= 3x; the MOVJ moves of the mixed "
          f"job counted at the all-MOVJ job's cost); peak TCP speed on the lines {speed[on_lines].max() * 1e3:.1f} mm/s "
          f"(feed 200)")


if __name__ == "__main__":
    sys.exit(main())
