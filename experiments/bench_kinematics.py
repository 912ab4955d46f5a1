"""Benchmark of the kinematics core: batched IK and FK throughput, single-pose latency, and
pinocchio's FK per call as the baseline measured in the same run; then one row per IK solver
class (``spherical`` on ``--robot``, ``parallel3`` on a UR5e built from Universal Robots'
published D-H table), batched poses/s and single-pose latency of the solver itself, against
ik-geo (PyPI ``ik-geo``, Rust, one ``get_ik`` call per pose from Python) in the same run; the
issue 15 targets are parallel3 within 2x of the spherical class's rate, and ``general`` (on
``lai6r_b80``, the paper's arm as printed, against ik-geo's 1-D search ``two_intersecting``) at
least as fast per pose as ik-geo. The general class is timed on fewer poses (it is ~400x slower
per pose than the closed forms) and ik-geo's search on fewer still.

Issue 17 rows (``speed`` lines): the single-pose ``kinematics.ik`` call; the computation of a
``/v1/ik`` answer (``kinematics.ik(T, check=True)`` + ``kinematics.variants``, what
``planner.views.ik_view`` calls, and the whole ``ik_view`` beside it); the batched rate on one
thread and with ``workers=2`` (their ratio, wall clock), and the batched rate of one thread in CPU time
(``time.process_time``) as a ratio to batched FK of as many poses, with and without the FK guard (the row to
compare on a shared machine); each against a plain numpy call timed in the same
run (``np.add`` of two 6-vectors) and pinocchio's FK per call. ``--opw PATH`` times a local
opw_kinematics benchmark binary in the same run (``PATH N`` must solve N random poses with all
solutions and print the elapsed seconds as the last number of its output); without it that row
says skipped. ``experiments/opw_bench.cpp`` is such a binary (its header says how to build it;
compare it with ``--robot kuka_kr6_r700_sixx``, the arm it solves).

The single-pose rows alone: ``--single`` (CPU time, ``time.process_time``, best of N, each row
also as a ratio to ``np.add`` of two 6-vectors timed in the same run; the ``/v1/ik`` computation
split into ``ik(T, check=True)``, ``variants`` and the FK guard; the same on a new chain per
call, as the endpoint builds one per request that gives a tool; and beside it the whole
``ik_view`` and the endpoint's work in process (the request model, the route function, the
JSON body as FastAPI builds it; no HTTP), to show the share of what it does around the
computation). ``--single --base-tree DIR`` runs these rows
alternately on the tree at DIR (e.g. ``git archive bc7fba8 | tar -x -C /tmp/ik-base``) and on this
one, ``--rounds`` times each in fresh processes, and prints the best of each and old / new.

Run: ``python experiments/bench_kinematics.py [--quick] [--robot NAME] [--opw PATH]``, or
``python experiments/bench_kinematics.py --single [--robot NAME[,NAME...]] [--base-tree DIR] [--rounds N]`` (with ``SIXR_ACCEL=1``: this tree's rows with the compiled kernels, ``kinematics.accel``). Prints a table; each
figure is the best of several repetitions (absolute times drift here by up to 2x, ratios
against the same-run baseline do not). ``--quick`` uses small sizes (the test suite runs it).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time

import numpy as np

import kinematics
import robots
from kinematics.pinocchio_model import build_model, pinocchio_q


def best_time(fn, reps: int, clock=time.perf_counter) -> float:
    fn()
    best = float("inf")
    for _ in range(reps):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="small sizes, for the test suite")
    ap.add_argument("--robot", default="lai6r")
    ap.add_argument("--opw", metavar="PATH", help="an opw_kinematics benchmark binary: `PATH N` solves N poses "
                    "and prints the elapsed seconds last (timed in the same run; skipped without it)")
    ap.add_argument("--single", action="store_true", help="only the single-pose rows of issue 17 (CPU time)")
    ap.add_argument("--base-tree", metavar="DIR", help="with --single: also time the tree at DIR, alternating")
    ap.add_argument("--rounds", type=int, default=3, help="with --base-tree: processes per tree (default 3)")
    ap.add_argument("--machine", action="store_true", help=argparse.SUPPRESS)   # --single's rows as numbers
    args = ap.parse_args(argv)
    if args.single:
        return single_main(args)
    robot = robots.load(args.robot)
    rng = np.random.default_rng(0)
    sizes = [2_000] if args.quick else [10_000, 100_000, 1_000_000]
    reps = 2 if args.quick else 5

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} "
          f"{platform.python_version()}, numpy {np.__version__}; robot {robot.name}")

    import pinocchio as pin
    model, fid = build_model(robot)
    data = model.createData()
    q1 = pinocchio_q(robot, rng.uniform(robot.lower, robot.upper))
    n_pin = 2_000 if args.quick else 20_000

    def pin_loop():
        for _ in range(n_pin):
            pin.framesForwardKinematics(model, data, q1)
    t_pin = best_time(pin_loop, reps) / n_pin

    rows = []
    for n in sizes:
        q = rng.uniform(robot.lower, robot.upper, (n, 6))
        T = kinematics.fk(robot, q)
        t_fk = best_time(lambda q=q: kinematics.fk(robot, q), reps)
        t_ik = best_time(lambda T=T: kinematics.ik(robot, T), reps)
        t_ik2 = best_time(lambda T=T: kinematics.ik(robot, T, workers=2), reps)
        t_ikc = best_time(lambda T=T: kinematics.ik(robot, T, check=True), max(1, reps // 2))
        rows.append((n, n / t_fk, n / t_ik, n / t_ik2, n / t_ikc, t_ik / n))

    T1 = kinematics.fk(robot, rng.uniform(robot.lower, robot.upper))
    n_single = 200 if args.quick else 5_000

    def single():
        for _ in range(n_single):
            kinematics.ik(robot, T1)
    t_single = best_time(single, reps) / n_single
    q_single = rng.uniform(robot.lower, robot.upper)

    def single_fk():
        for _ in range(n_single):
            kinematics.fk(robot, q_single)
    t_single_fk = best_time(single_fk, reps) / n_single

    print(f"\nbaseline: pinocchio framesForwardKinematics, one call from Python: {t_pin * 1e6:.2f} us")
    print(f"\n{'poses':>10} {'FK poses/s':>12} {'IK poses/s':>12} {'IK 2 thr':>12} {'IK+check':>12}"
          f" {'IK us/pose':>11} {'IK pose vs pin FK call':>23}")
    for n, fk_r, ik_r, ik2_r, ikc_r, us in rows:
        print(f"{n:>10} {fk_r:>12.3g} {ik_r:>12.3g} {ik2_r:>12.3g} {ikc_r:>12.3g} {us * 1e6:>11.3f} {t_pin / us:>22.1f}x")
    print(f"\nsingle-pose ik() call: {t_single * 1e6:.2f} us  ({t_single / t_pin:.1f}x one pinocchio FK call)")
    print(f"single-pose fk() call: {t_single_fk * 1e6:.2f} us  ({t_single_fk / t_pin:.1f}x one pinocchio FK call)")
    print("IK counts all 8 branches per pose; 'IK+check' re-runs FK on each of the 8 solutions.")
    speed_rows(robot, rng, t_pin, rows, reps, args)
    kernel_rows(robot, rng, reps, args.quick)
    class_rows(robot, rng, 2_000 if args.quick else 100_000, reps, 200 if args.quick else 2_000)
    return 0


def speed_rows(robot, rng, t_pin, rows, reps, args):
    """Issue 17's rows, each as a ratio to a plain numpy call (and to pinocchio's FK call) timed
    in this run: single-pose ik, the /v1/ik computation, batched one thread vs workers=2, opw."""
    from planner.views import ik_view
    a6 = np.zeros(6)
    n_np = 20_000

    def np_loop():
        for _ in range(n_np):
            np.add(a6, a6)
    t_np = best_time(np_loop, reps) / n_np
    Ts = kinematics.fk(robot, rng.uniform(robot.lower, robot.upper, (20, 6)))   # several poses: variant counts differ
    m = 5 if args.quick else 100

    def per_pose(fn, m=m):
        def loop():
            for _ in range(m):
                for T in Ts:
                    fn(T)
        return best_time(loop, reps) / (m * len(Ts))

    def v1_ik(T):
        sol = kinematics.ik(robot, T, check=True)
        kinematics.variants(robot, sol)
    t_ik1 = per_pose(lambda T: kinematics.ik(robot, T))
    t_v1 = per_pose(v1_ik, max(1, m // 10))
    t_view = per_pose(lambda T: ik_view(robot, T), max(1, m // 20))
    nvar = np.mean([len(kinematics.variants(robot, kinematics.ik(robot, T, check=True))) for T in Ts])
    print(f"\nspeed (issue 17), best of {reps}; baseline np.add(6-vector) {t_np * 1e6:.3f} us, pinocchio FK call "
          f"{t_pin * 1e6:.3f} us (same run):")
    print(f"{'row':>44} {'us':>10} {'x np.add':>9} {'x pin FK':>9}")
    for what, t in (("single-pose ik(T)", t_ik1), ("/v1/ik computation: ik(T, check) + variants", t_v1),
                    ("planner.views.ik_view (the whole answer)", t_view)):
        print(f"{what:>44} {t * 1e6:>10.2f} {t / t_np:>9.1f} {t / t_pin:>9.1f}")
    print(f"({len(Ts)} random poses, {nvar:.1f} in-limit variants per pose on average)")
    n, _, ik_r, ik2_r, _, _ = rows[-1]
    print(f"batched IK, {n} poses: one thread {ik_r:.3g} poses/s, workers=2 {ik2_r:.3g} poses/s, "
          f"ratio {ik2_r / ik_r:.2f} (wall clock: other load on the machine lowers it)")
    # CPU time (process_time) of one thread, against batched FK of as many poses in this run:
    # the row to compare between trees and machines when the machine is shared
    qn = rng.uniform(robot.lower, robot.upper, (n, 6))
    Tn = kinematics.fk(robot, qn)
    t_fk_c = best_time(lambda: kinematics.fk(robot, qn), reps, time.process_time) / n
    t_ik_c = best_time(lambda: kinematics.ik(robot, Tn), reps, time.process_time) / n
    t_ikc_c = best_time(lambda: kinematics.ik(robot, Tn, check=True), max(1, reps // 2), time.process_time) / n
    print(f"batched IK, {n} poses, CPU time of one thread: ik {t_ik_c * 1e9:.0f} ns/pose = {t_ik_c / t_fk_c:.2f}x "
          f"batched fk of as many poses ({t_fk_c * 1e9:.0f} ns/pose); ik(check=True) {t_ikc_c * 1e9:.0f} ns/pose = "
          f"{t_ikc_c / t_fk_c:.2f}x")
    if not args.opw:
        print("opw_kinematics: skipped (no --opw PATH)")
        return
    import re
    import subprocess
    t0 = time.perf_counter()
    res = subprocess.run([args.opw, str(n)], capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    nums = re.findall(r"[-+]?\d*\.?\d+(?:[eE][-+]?\d+)?", res.stdout)
    t_opw = float(nums[-1]) if nums else wall
    print(f"opw_kinematics ({args.opw}, {n} poses): {n / t_opw:.3g} poses/s by its own clock (process wall "
          f"{wall:.3f} s); ours one thread / opw: {ik_r / (n / t_opw):.2f}")


def kernel_rows(robot, rng, reps: int, quick: bool) -> None:
    """The compiled kernels (``kinematics.accel``, numba) against the numpy and scalar paths in
    this run, alternating, on the same poses: the single-pose ik, the /v1/ik computation, and
    the batched IK on one thread and two (wall clock) and in CPU time; the answers compared
    bit for bit (the kernels' claim); then the compiled batch solver forced against numpy's by
    batch size (what ``spherical.COMPILED_MAX_POSES`` is chosen by). Skipped without numba."""
    from kinematics import accel
    if not accel.installed():
        print("\ncompiled kernels: skipped (numba is not installed: pip install 'sixr-planner[fast]')")
        return
    was = accel.active()
    t0 = time.perf_counter()
    accel.enable()
    t_enable = time.perf_counter() - t0
    n = 2_000 if quick else 200_000
    T = kinematics.fk(robot, rng.uniform(robot.lower, robot.upper, (n, 6)))
    Ts = T[:20]
    m = 5 if quick else 200

    def per_pose(fn, m):
        def loop():
            for _ in range(m):
                for T1 in Ts:
                    fn(T1)
        return loop

    def v1(T1):
        kinematics.variants(robot, kinematics.ik(robot, T1, check=True))

    from kinematics.solvers import spherical

    def forced(workers, X=T):
        """The batch ``X`` by the compiled solver whatever its size (spherical.COMPILED_MAX_POSES)."""
        def run():
            keep, spherical.COMPILED_MAX_POSES = spherical.COMPILED_MAX_POSES, 1 << 62
            try:
                kinematics.ik(robot, X, workers=workers)
            finally:
                spherical.COMPILED_MAX_POSES = keep
        return run
    cases = (("single-pose ik(T)", per_pose(lambda T1: kinematics.ik(robot, T1), m), m * len(Ts), time.perf_counter),
             ("/v1/ik computation: ik(T, check) + variants", per_pose(v1, max(1, m // 10)), max(1, m // 10) * len(Ts),
              time.perf_counter),
             (f"batched ik, {n} poses, one thread", lambda: kinematics.ik(robot, T), n, time.perf_counter),
             (f"batched ik, {n} poses, workers=2 (wall)", lambda: kinematics.ik(robot, T, workers=2), n,
              time.perf_counter),
             (f"batched ik, {n} poses, CPU time", lambda: kinematics.ik(robot, T), n, time.process_time),
             ("the same, one thread, compiled forced", forced(1), n, time.perf_counter),
             ("the same, workers=2, compiled forced", forced(2), n, time.perf_counter))
    best = {}
    for _ in range(2):                      # alternating: kernels off, on, off, on
        for on in (False, True):
            (accel.enable if on else accel.disable)()
            for what, fn, count, clock in cases:
                t = best_time(fn, reps, clock) / count
                best[what, on] = min(best.get((what, on), math.inf), t)
    accel.disable()
    a = kinematics.ik(robot, T, check=True)
    accel.enable()
    b = kinematics.ik(robot, T, check=True)
    same = all(np.asarray(getattr(a, f)).tobytes() == np.asarray(getattr(b, f)).tobytes()
               for f in ("q", "valid", "within_limits", "status", "reach_excess_m", "inner_deficit_m", "sin_theta5"))
    print(f"\ncompiled kernels (kinematics.accel, numba; enable() {t_enable:.2f} s in this process), best of {reps} "
          f"x 2 rounds, alternating:")
    print(f"{'row':>44} {'numpy us':>10} {'kernels us':>11} {'kernels/numpy':>14}")
    for what, _, _, _ in cases:
        t0, t1 = best[what, False], best[what, True]
        print(f"{what:>44} {t0 * 1e6:>10.3f} {t1 * 1e6:>11.3f} {t1 / t0:>13.2f}x")
    print(f"batched answers (ik check=True, {n} poses) the same bytes with and without the kernels: {same}")
    print(f"numpy's arctan2/arccos are libm's here: {accel.numpy_trig_is_libm()} (where not, numpy's SIMD code solves "
          f"batches of {spherical.COMPILED_MAX_POSES} poses or more with the kernels on; 'compiled forced' times the "
          f"kernel there)")
    # what spherical.COMPILED_MAX_POSES is chosen by: the compiled solver against numpy's by batch size
    sizes = [k for k in (1, 8, 64, 256, 512, 1024, 8192) if k <= n]
    per = {}
    for _ in range(2):                      # alternating: numpy, compiled, numpy, compiled
        for on in (False, True):
            (accel.enable if on else accel.disable)()
            for k in sizes:
                X = T[:k]
                fn = forced(1, X) if on else (lambda X=X: kinematics.ik(robot, X))
                rounds = max(1, 4096 // k)
                t = best_time(lambda: [fn() for _ in range(rounds)], reps) / (rounds * k)
                per[k, on] = min(per.get((k, on), math.inf), t)
    (accel.enable if was else accel.disable)()
    print("batched ik by batch size, us a pose (one thread; the compiled solver forced at every size):")
    print(f"{'poses':>8} {'numpy':>9} {'compiled':>9} {'compiled/numpy':>15}")
    for k in sizes:
        print(f"{k:>8} {per[k, False] * 1e6:>9.3f} {per[k, True] * 1e6:>9.3f} {per[k, True] / per[k, False]:>14.2f}x")


#: The single-pose rows (--single): key, what the row times.
SINGLE_ROWS = (("ik", "single-pose ik(T) (sixr ik)"),
               ("v1", "/v1/ik computation: ik(T, check) + variants"),
               ("check", "  of which ik(T, check=True)"),
               ("guard", "  of which the FK guard (fk_check_single)"),
               ("variants", "  of which variants(robot, sol)"),
               ("fresh", "the same, a new chain per call (with_tool)"),
               ("with_tool", "  of which RobotSpec.with_tool alone"),
               ("view", "planner.views.ik_view (answer as a dict)"),
               ("http", "/v1/ik endpoint: model + route + JSON body"))


def single_rows(robot, quick: bool) -> dict[str, float]:
    """Seconds of CPU time per pose of each of :data:`SINGLE_ROWS` and of ``np.add`` of two
    6-vectors (key ``np``), best of several repetitions over 20 random poses in the limits."""
    from planner.views import ik_view
    try:                                    # SIXR_ACCEL=1: the compiled kernels, loaded before the timing
        from kinematics import accel
        if accel.setting():
            accel.enable()
    except ImportError:                     # (a base tree from before them)
        pass
    clock = time.process_time
    reps = 3 if quick else 15
    rng = np.random.default_rng(0)
    Ts = [T.copy() for T in kinematics.fk(robot, rng.uniform(robot.lower, robot.upper, (20, 6)))]
    sols = [kinematics.ik(robot, T, check=True) for T in Ts]
    a6 = np.zeros(6)

    def per_pose(fn, m):
        def loop():
            for _ in range(m):
                for i in range(len(Ts)):
                    fn(i)
        return best_time(loop, reps, clock) / (m * len(Ts))

    from kinematics.fk import fk_check_single

    def guard(i):
        fk_check_single(robot.chain, sols[i].q.reshape(-1).tolist(), sols[i].valid.tolist(), Ts[i].tolist())

    m = 1 if quick else 5
    out = {"np": best_time(lambda: [np.add(a6, a6) for _ in range(2000)], reps, clock) / 2000,
           "ik": per_pose(lambda i: kinematics.ik(robot, Ts[i]), m),
           "v1": per_pose(lambda i: kinematics.variants(robot, kinematics.ik(robot, Ts[i], check=True)), m),
           "check": per_pose(lambda i: kinematics.ik(robot, Ts[i], check=True), m),
           "guard": per_pose(guard, m),
           "variants": per_pose(lambda i: kinematics.variants(robot, sols[i]), m),
           "view": per_pose(lambda i: ik_view(robot, Ts[i]), 1)}
    # the endpoint builds a new chain per request that gives a tool (library_robot -> with_tool)
    tool = dict(tool_length_mm=robot.tool_length_m * 1e3) if robot.tool_length_m is not None else \
        dict(T_flange_tcp=robot.chain.T_flange_tcp)

    def fresh(i):
        r = robot.with_tool(**tool)
        kinematics.variants(r, kinematics.ik(r, Ts[i], check=True))
    out["fresh"] = per_pose(fresh, m)
    out["with_tool"] = per_pose(lambda i: robot.with_tool(**tool), m)
    try:
        from fastapi.encoders import jsonable_encoder
        from fastapi.responses import JSONResponse

        from kinematics.transforms import matrix_to_quat
        from planner.service.models import IkRequest
        from planner.service.routes.robots import ik as ik_route
        from planner.views import tool_mm
    except ImportError:   # the service's extras not installed
        out["http"] = float("nan")
        return out
    bodies = [{"robot": robot.name, "tool_mm": tool_mm(robot), "xyz_mm": (T[:3, 3] * 1e3).tolist(),
               "quat_wxyz": matrix_to_quat(T[:3, :3]).tolist()} for T in Ts]

    def endpoint(i):   # what FastAPI runs for the route: the model, the route function, the JSON body
        r = ik_route(IkRequest.model_validate(bodies[i]))   # a Response is sent as it is, a dict encoded first
        return r.body if isinstance(r, JSONResponse) else JSONResponse(jsonable_encoder(r)).body
    out["http"] = per_pose(endpoint, 1)
    return out


def single_main(args) -> int:
    """``--single``: the single-pose rows of this tree, or alternately of ``--base-tree`` and this."""
    import json
    import subprocess
    names = args.robot.split(",")
    if args.machine:
        print(json.dumps({n: single_rows(robots.load(n), args.quick) for n in names}))
        return 0
    if not args.base_tree:
        trees = {"this tree": None}
    else:
        trees = {"base": os.path.abspath(args.base_tree), "this tree": None}
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    best: dict = {}
    for _ in range(args.rounds if args.base_tree else 1):
        for label, tree in trees.items():
            env = dict(os.environ, PYTHONPATH=os.pathsep.join([tree or here, os.environ.get("PYTHONPATH", "")]))
            cmd = [sys.executable, os.path.abspath(__file__), "--single", "--machine", "--robot", args.robot]
            if args.quick:
                cmd.append("--quick")
            res = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tree or here)
            if res.returncode:
                raise SystemExit(f"{' '.join(cmd)} (PYTHONPATH={tree or here}) failed:\n{res.stderr}")
            for n, rows in json.loads(res.stdout.strip().splitlines()[-1]).items():
                cur = best.setdefault((label, n), rows)
                for k, v in rows.items():
                    cur[k] = min(cur[k], v)
    print(f"single-pose rows (issue 17): CPU time per pose, best of {args.rounds if args.base_tree else 1} processes x "
          f"repetitions; each also / np.add of two 6-vectors in the same process")
    for n in names:
        print(f"\n{n}:")
        head = "".join(f" {lab + ' us':>12} {'x np.add':>9}" for lab in trees)
        print(f"{'row':>46}{head}" + (f" {'base / this':>12}" if args.base_tree else ""))
        for key, what in SINGLE_ROWS:
            line = f"{what:>46}"
            for label in trees:
                r = best[(label, n)]
                line += f" {r[key] * 1e6:>12.2f} {r[key] / r['np']:>9.1f}"
            if args.base_tree:
                b, t = best[("base", n)], best[("this tree", n)]
                line += f" {(b[key] / b['np']) / (t[key] / t['np']):>11.2f}x"
            print(line)
        print(f"{'np.add(6-vector) us':>46}" + "".join(f" {best[(lab, n)]['np'] * 1e6:>12.3f} {'':>9}" for lab in trees))
    return 0


#: UR5e, Universal Robots' D-H table ("DH Parameters for calculations of kinematics and dynamics",
#: universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-kinematics-and-dynamics/).
UR5E_DH = dict(b=[0.1625, 0, 0, 0.1333, 0.0997, 0.0996], a=[0, -0.425, -0.3922, 0, 0, 0],
               alpha=[np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0])


def ikgeo_for(chain, kind):
    """ik-geo's robot for ``chain`` (axes h and offsets p at zero D-H angles) and the tool's
    rotation there; None when ik-geo is not installed."""
    try:
        import ik_geo
    except ImportError:
        return None
    F = kinematics.fk_frames(chain, chain.from_dh(np.zeros(6)))
    h = [F[i, :3, 2].tolist() for i in range(6)]
    o = [F[i, :3, 3] for i in range(6)] + [F[7, :3, 3]]
    p = [o[0].tolist()] + [(o[i] - o[i - 1]).tolist() for i in range(1, 7)]
    return getattr(ik_geo.Robot, kind)(h, p), F[7, :3, :3]


def class_rows(robot, rng, n, reps, n_single):
    """One row per solver class: the solver's batched rate, its single-pose latency and ik-geo's."""
    from kinematics.solvers import REGISTRY, solver_for
    ur5e = kinematics.Chain.create("ur5e (UR D-H table)", theta_offset=np.zeros(6), lower=np.full(6, -2 * np.pi),
                                   upper=np.full(6, 2 * np.pi), **UR5E_DH)
    cases = [(robot.chain, "spherical_two_parallel", n, n), (ur5e, "three_parallel_two_intersecting", n, n),
             (robots.load("lai6r_b80").chain, "two_intersecting", max(200, n // 20), max(50, n // 200))]
    rows = []
    for chain, kind, n, n_geo in cases:
        solver = solver_for(chain)
        q = rng.uniform(chain.lower, chain.upper, (n, 6))
        T = kinematics.fk(chain, q)
        t_b = best_time(lambda: solver.solve(chain, T), reps) / n
        t_nv = (best_time(lambda: solver.solve(chain, T, verify=False), reps) / n
                if solver.name == "parallel3" else float("nan"))
        T1 = T[0]
        n1 = n_single if solver.name != "general" else max(20, n_single // 20)
        t_1 = best_time(lambda: [solver.solve_one(chain, T1) for _ in range(n1)], reps) / n1
        geo = ikgeo_for(chain, kind)
        t_g = float("nan")
        if geo is not None:
            rob, R0 = geo
            args = [((T[i, :3, :3] @ R0.T).T.tolist(), T[i, :3, 3].tolist()) for i in range(min(n_geo, 20_000))]
            t_g = best_time(lambda: [rob.get_ik(R, t) for R, t in args], max(1, reps // 2)) / len(args)
        rows.append((solver.name, chain.name, t_b, t_nv, t_1, t_g, kind, n, min(n_geo, 20_000)))
    base = rows[0][2]
    print("\nper solver class (batched, one thread; ik-geo one get_ik call per pose):")
    print(f"{'class':>10} {'robot':>22} {'poses':>7} {'poses/s':>10} {'us/pose':>9} {'no FK chk':>10} {'1 pose us':>10}"
          f" {'ik-geo us':>10} {'(poses)':>7} {'vs ik-geo':>10} {'time vs spherical':>18} {'(no FK chk)':>12}")
    for name, rname, t_b, t_nv, t_1, t_g, kind, n_b, n_g in rows:
        nv = f"{t_nv * 1e6:>10.3f}" if t_nv == t_nv else f"{'-':>10}"
        nvr = f"{t_nv / base:>11.2f}x" if t_nv == t_nv else f"{'-':>12}"
        print(f"{name:>10} {rname:>22} {n_b:>7} {1 / t_b:>10.3g} {t_b * 1e6:>9.3f} {nv} {t_1 * 1e6:>10.1f}"
              f" {t_g * 1e6:>10.2f} {n_g:>7} {t_g / t_b:>9.2f}x {t_b / base:>17.2f}x {nvr}")
    print("spherical's solve has no FK check (kinematics.ik(check=True) adds one, the 'IK+check' column above); "
          "parallel3's and general's check every branch,\n'no FK chk' without it (solve(..., verify=False)); 'vs ik-geo': ik-geo's time per pose / ours; "
          f"ik-geo decompositions: {', '.join(r[6] for r in rows)}; registry: {', '.join(REGISTRY)}")


if __name__ == "__main__":
    sys.exit(main())
