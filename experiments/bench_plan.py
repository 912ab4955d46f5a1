"""Benchmark of the whole pipeline, every figure against a baseline timed in the same run.

1. Cold processes (best of N): ``python -c pass`` and ``python -c "import numpy"`` (the
   baselines), ``sixr --help`` and ``sixr plan`` of the paper job (experiments/jobs/paper_box.toml,
   every output written), as ``python -m planner.cli``.
2. ``sixr plan`` of the paper job phase by phase, in a cold process of its own (``--phases-child``):
   the command's imports, the job load, the selection split into targets, candidates (IK, 2*pi
   variants) and the DP (each with the lazy imports it triggers: scipy for ``costs._cdist``), the
   time law, the program (writer and parse-back), and each output file
   (:func:`planner.outputs.files.write_outputs`'s ``seconds``), then the summary printed.
3. In-process ``plan()`` (no I/O) of a grid job of 10 / 100 / 1,000 / 10,000 waypoints, each size
   in a fresh process (``--scale-child``): best time, the time per waypoint against the
   10-waypoint plan's, the stages, the process's peak RSS over its state before the plan, and the
   tracemalloc peak (in another fresh process, since tracing slows the plan). The same-run
   yardstick: batched forward kinematics (``kinematics.fk``, plain numpy) of as many poses.
4. The outputs of those plans (``--outputs-child``, a fresh process a size: 100 / 1,000 / 10,000
   waypoints, ``--quick`` 10 / 100), each file against its baseline in the same run: the MCAP log
   against mcap-python's own ``Writer`` writing the same messages (``write_mcap(...,
   library_writer=True)``: the same bytes, checked), the CSV against ``np.savetxt`` of the same
   numbers (the same text, checked), plan.json against the C JSON encoder on the same data (what
   its layout costs: export.json_lines), and the joint plot's PNG (no baseline: its time per sample).

Byte code: the cold processes run with Python's byte code cache on (a private
``PYTHONPYCACHEPREFIX`` folder, filled by one untimed run first), as an installed ``sixr`` runs;
an environment with ``PYTHONDONTWRITEBYTECODE`` set (this machine's) would otherwise compile every
module of the project from source in every process (~0.15-0.2 s of a cold ``sixr plan``). The
``sixr plan`` row is also timed as the environment is (``--bytecode as-is`` times only that way).

Run: ``python experiments/bench_plan.py [--quick] [--bytecode cached|as-is] [--cold-reps N] [--no-scale]``
(``--quick``: 10 / 100 / 200 waypoints, one repetition, for the tests; ``--cold-reps``: best of N
cold runs; ``--no-scale``: the cold rows only).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
PAPER = ROOT / "jobs" / "paper_box.toml"


CPU = {}     # command label -> best CPU seconds (user + system, the process and what it waited for)


ENV: dict | None = None     # the cold processes' environment (None: this process's; see main)


def cold(args: list[str], reps: int = 3, label: str | None = None, env: dict | None = None) -> float:
    """Best wall time of ``reps`` runs of ``args``; the best CPU time goes to ``CPU[label]``. On a
    machine shared with other work the CPU time is the steadier figure (it does not count waiting
    for a core), the wall time the one a user sees (it counts a second core's help)."""
    import resource
    best, best_cpu = float("inf"), float("inf")
    for _ in range(reps):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        res = subprocess.run(args, capture_output=True, text=True, env=env if env is not None else ENV)
        best = min(best, time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        best_cpu = min(best_cpu, r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
        if res.returncode != 0:
            raise SystemExit(f"{' '.join(args)} failed: {res.stderr}")
    CPU[label or " ".join(args)] = best_cpu
    return best


def _timed(mod, name: str, acc: dict, key: str) -> None:
    """Replace ``mod.name`` by a wrapper adding its wall time to ``acc[key]`` (measurement only)."""
    fn = getattr(mod, name)

    def wrapper(*a, **kw):
        t0 = time.perf_counter()
        try:
            return fn(*a, **kw)
        finally:
            acc[key] = acc.get(key, 0.0) + time.perf_counter() - t0
    setattr(mod, name, wrapper)


def phases_child(job_path: str, out: str) -> None:
    """One cold ``sixr plan JOB --out OUT`` (planner.cli.main), phase by phase; prints JSON."""
    t_start = time.perf_counter()
    ph: dict = {}
    t = t_start

    def lap(name: str) -> None:
        nonlocal t
        now = time.perf_counter()
        ph[name], t = now - t, now
    import planner.cli as cli
    if hasattr(cli, "_pydantic_plugins_off"):
        cli._pydantic_plugins_off()                 # what cli.main does first
    lap("imports: planner.cli")
    import numpy  # noqa: F401
    lap("imports: numpy")
    import pydantic  # noqa: F401
    from pydantic import BaseModel  # noqa: F401
    lap("imports: pydantic")
    import planner.job  # noqa: F401
    lap("imports: planner.job (its models built)")
    import planner.model  # noqa: F401  (what cmd_plan imports on entry)
    import planner.outputs.files as files
    import planner.pipeline as pipeline
    lap("imports: the rest (pipeline, kinematics, robots)")
    import kinematics
    from planner.selection import candidates
    sub: dict = {}
    _timed(cli, "_load_job", sub, "load")
    _timed(pipeline, "targets", sub, "targets")
    _timed(candidates, "build", sub, "candidates")
    _timed(kinematics, "ik", sub, "ik")
    _timed(pipeline, "select", sub, "dp")
    got: dict = {}
    plan_fn, write_fn = pipeline.plan, files.write_outputs

    def plan(*a, **kw):
        p = plan_fn(*a, **kw)
        got["plan"] = p
        return p

    import inspect
    per_file = "seconds" in inspect.signature(write_fn).parameters      # (not in the code before issue 17)

    def write_outputs(*a, **kw):
        sec: dict = {}
        t0 = time.perf_counter()
        r = write_fn(*a, seconds=sec, **kw) if per_file else write_fn(*a, **kw)
        got["write_total"] = time.perf_counter() - t0
        got["write"] = sec if per_file else {"(all files)": got["write_total"]}
        return r
    pipeline.plan, files.write_outputs = plan, write_outputs
    t0 = time.perf_counter()
    with open(os.devnull, "w") as null:
        stdout, sys.stdout = sys.stdout, null
        try:
            rc = cli.main(["plan", job_path, "--out", out])
        finally:
            sys.stdout = stdout
    t_main = time.perf_counter() - t0
    if rc != 0:
        raise SystemExit(f"sixr plan failed ({rc})")
    st = got["plan"].stage_seconds
    ph["job load (TOML, validation)"] = sub["load"]
    ph["select: targets"] = sub["targets"]
    ph["select: candidates (IK)"] = sub["ik"]
    ph["select: candidates (rest)"] = sub["candidates"] - sub["ik"]
    ph["select: DP (with scipy's import)"] = sub["dp"]
    ph["select: rest"] = st["select"] - sub["targets"] - sub["candidates"] - sub["dp"]
    ph["timing (time law, verify)"] = st["timing"]
    ph["program (writer, parse-back)"] = st["program"]
    for name, s in got["write"].items():
        ph[f"output {name}"] = s
    accounted = sub["load"] + sum(st.values()) + got["write_total"]
    ph["rest of the command (checks, summary)"] = t_main - accounted
    ph["in-process total"] = time.perf_counter() - t_start
    print(json.dumps(ph))


def scale_child(n: int, reps: int, trace: bool) -> None:
    """plan() of grid_job(n) after a warm-up plan; prints JSON (time, stages, RSS or tracemalloc peak)."""
    import resource

    import numpy as np
    from bench_timing import grid_job

    import kinematics
    from planner.job import parse_job
    from planner.pipeline import plan
    plan(parse_job(grid_job(10)))           # imports and caches
    job = parse_job(grid_job(n))
    out: dict = {"n": n}
    if trace:
        import tracemalloc
        tracemalloc.start()
        plan(job)
        out["tracemalloc_peak_mb"] = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    else:
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        best = float("inf")
        for _ in range(reps):
            t0 = time.perf_counter()
            p = plan(job)
            dt = time.perf_counter() - t0
            if dt < best:
                best, out["stages"] = dt, p.stage_seconds
        out["s"] = best
        out["rss_over_start_mb"] = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024
        out["samples"] = int(len(p.trajectory.t))
        robot = p.selection.robot
        q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (n, 6))
        fk = float("inf")
        for _ in range(5):
            t0 = time.perf_counter()
            kinematics.fk(robot, q)
            fk = min(fk, time.perf_counter() - t0)
        out["fk_s"] = fk
    print(json.dumps(out))


def outputs_child(n: int) -> None:
    """Each output file of plan(grid_job(n)) against its baseline (module docstring, 4.); prints JSON."""
    import io

    import numpy as np
    from bench_timing import grid_job

    from planner.job import parse_job
    from planner.outputs import export, plots
    from planner.outputs.files import programmed_lines
    from planner.outputs.mcap_log import write_mcap
    from planner.pipeline import plan
    p = plan(parse_job(grid_job(n)))
    robot, traj = p.selection.robot, p.trajectory
    out: dict = {"n": n, "samples": int(len(traj.t))}
    clock = time.perf_counter
    with tempfile.TemporaryDirectory() as d:
        kw = dict(job=p.selection.user_job.model_dump(mode="json"), T_targets=p.selection.T_base_tcp,
                  summary={"bench": 1}, start_time_ns=p.created_ns, tcp_lines=programmed_lines(traj))
        got = {}
        for lib in (False, True):
            path = Path(d) / f"{lib}.mcap"
            t0 = clock()
            write_mcap(path, robot, traj, library_writer=lib, **kw)
            got[lib] = (clock() - t0, path.read_bytes())
        out["mcap"] = (got[False][0], got[True][0], got[False][1] == got[True][1], len(got[False][1]))
        t0 = clock()
        text = export.trajectory_csv(robot, traj)
        t_csv = clock() - t0
        data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)
        buf = io.StringIO()
        t0 = clock()
        np.savetxt(buf, data, fmt="%.10g", delimiter=",")
        t_save = clock() - t0
        out["csv"] = (t_csv, t_save, text.split("\n", 1)[1] == buf.getvalue(), len(text))
        t0 = clock()
        pj = export.plan_json(p)
        t_json = clock() - t0
        obj = json.loads(pj)
        t0 = clock()
        json.dumps(obj, allow_nan=False)
        out["plan.json"] = (t_json, clock() - t0, True, len(pj))
        t0 = clock()
        plots.joints_png(p, Path(d) / "joints.png")
        out["joints.png"] = (clock() - t0, None, True, (Path(d) / "joints.png").stat().st_size)
    print(json.dumps(out))


def child(args: list[str]) -> dict:
    res = subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, env=ENV)
    if res.returncode != 0:
        raise SystemExit(f"bench_plan.py {' '.join(args)} failed: {res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--phases-child", nargs=2, metavar=("JOB", "OUT"), help=argparse.SUPPRESS)
    ap.add_argument("--scale-child", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--outputs-child", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--reps", type=int, default=3, help=argparse.SUPPRESS)
    ap.add_argument("--trace", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--cold-reps", type=int, default=None,
                    help="repetitions of each cold process and of the phase-by-phase run (default 5, --quick 2)")
    ap.add_argument("--no-scale", action="store_true", help="leave out the in-process plan() rows (the cold ones only)")
    ap.add_argument("--bytecode", choices=("cached", "as-is"), default="cached",
                    help="cold processes with a byte code cache (default, as an installed sixr runs) or in this "
                         "environment as it is (PYTHONDONTWRITEBYTECODE kept)")
    a = ap.parse_args(argv)
    if a.phases_child:
        phases_child(*a.phases_child)
        return 0
    if a.scale_child is not None:
        scale_child(a.scale_child, a.reps, a.trace)
        return 0
    if a.outputs_child is not None:
        outputs_child(a.outputs_child)
        return 0
    import numpy as np
    global ENV
    py = sys.executable
    reps = a.cold_reps or (2 if a.quick else 5)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, CPython {platform.python_version()}, numpy {np.__version__}; "
          f"every time is the best of {reps} in this run")
    as_is = dict(os.environ)
    pycache = tempfile.TemporaryDirectory(prefix="bench-plan-pyc.")
    if a.bytecode == "cached":
        ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        ENV["PYTHONPYCACHEPREFIX"] = pycache.name
        with tempfile.TemporaryDirectory() as d:          # fill the cache: one untimed run
            subprocess.run([py, "-m", "planner.cli", "plan", str(PAPER), "--out", f"{d}/o"], env=ENV, capture_output=True)
            subprocess.run([py, "-c", "import planner.outputs.plot_worker, planner.outputs.plots; "
                            "planner.outputs.plots.warm()"], env=ENV, capture_output=True)
    print("byte code: " + ("cached (a private PYTHONPYCACHEPREFIX, filled first)" if a.bytecode == "cached" else
                           "as this environment has it") +
          (f"; PYTHONDONTWRITEBYTECODE is set here: every process compiles the project's modules" if
           os.environ.get("PYTHONDONTWRITEBYTECODE") else ""))
    L = ("python -c pass (baseline)", "python -c 'import numpy'", "sixr --help", "sixr plan paper_box (all outputs)",
         "  PNG by the plot worker (forced)", "  PNG drawn in-process (forced)",
         "  no byte code cache (env as is)")
    base = cold([py, "-c", "pass"], reps, L[0])
    npy = cold([py, "-c", "import numpy"], reps, L[1])
    helpt = cold([py, "-m", "planner.cli", "--help"], reps, L[2])
    import importlib.util
    rows = [(L[0], base), (L[1], npy), (L[2], helpt)]
    with tempfile.TemporaryDirectory() as d:
        rows.append((L[3], cold([py, "-m", "planner.cli", "plan", str(PAPER), "--out", f"{d}/o"], reps, L[3])))
        if a.bytecode == "cached" and as_is.get("PYTHONDONTWRITEBYTECODE"):
            rows.append((L[6], cold([py, "-m", "planner.cli", "plan", str(PAPER), "--out", f"{d}/n"], reps, L[6],
                                    env=as_is)))
        if importlib.util.find_spec("planner.outputs.plot_worker") is not None:
            from planner.outputs.plot_worker import second_core_free
            print(f"(the plot worker: {'used' if second_core_free() else 'not used'} by sixr plan at this load, "
                  f"{os.getloadavg()[0]:.1f}; both ways forced below)")
            # the same command with the PNG drawn by the plot worker, and in the planning process
            for k, free in ((4, "True"), (5, "False")):
                forced = (f"import sys; from planner.outputs import plot_worker as w; w.second_core_free = lambda: {free}; "
                          "from planner.cli import main; sys.exit(main(sys.argv[1:]))")
                rows.append((L[k], cold([py, "-c", forced, "plan", str(PAPER), "--out", f"{d}/f{k}"], reps, L[k])))
        runs = [child(["--phases-child", str(PAPER), f"{d}/p{k}"]) for k in range(reps)]
    cb, cn = CPU[L[0]], CPU[L[1]]
    print(f"\n{'cold process':<34} {'wall s':>8} {'vs python':>10} {'vs numpy':>9} {'CPU s':>8} {'vs python':>10} {'vs numpy':>9}")
    for label, t in rows:
        c = CPU[label]
        print(f"{label:<34} {t:>8.3f} {t / base:>9.1f}x {t / npy:>8.2f}x {c:>8.3f} {c / cb:>9.1f}x {c / cn:>8.2f}x")

    ph = min(runs, key=lambda r: r["in-process total"])
    each = {k: min(r.get(k, float("inf")) for r in runs) for k in ph}
    print(f"\n`sixr plan paper_box` phase by phase (the fastest of {reps} cold runs, and each phase's best over them; "
          f"after the interpreter's start):")
    print(f"{'phase':<50} {'ms':>8} {'vs python':>10} {'best ms':>8} {'vs python':>10}")
    for k, v in ph.items():
        print(f"{k:<50} {v * 1e3:>8.1f} {v / base:>9.2f}x {each[k] * 1e3:>8.1f} {each[k] / base:>9.2f}x")

    sizes = () if a.no_scale else (10, 100, 200) if a.quick else (10, 100, 1000, 10000)
    if sizes:
        print(f"\n{'in-process plan()':<18} {'s':>8} {'ms/wp':>7} {'vs 10 wp':>9} {'select':>7} {'timing':>7} {'program':>8} "
              f"{'samples':>8} {'RSS+ MB':>8} {'trace MB':>9} {'FK n s':>8} {'vs FK':>7}")
    per10 = None
    for n in sizes:
        r = child(["--scale-child", str(n), "--reps", str(1 if a.quick or n >= 10000 else 3)])
        tr = child(["--scale-child", str(n), "--trace"])
        per = r["s"] / n
        per10 = per10 or per
        s = r["stages"]
        print(f"grid {n:<13} {r['s']:>8.3f} {per * 1e3:>7.2f} {per / per10:>8.2f}x {s['select']:>7.3f} {s['timing']:>7.3f} "
              f"{s['program']:>8.3f} {r['samples']:>8} {r['rss_over_start_mb']:>8.0f} {tr['tracemalloc_peak_mb']:>9.0f} "
              f"{r['fk_s']:>8.4f} {r['s'] / r['fk_s']:>6.0f}x")
    out_sizes = () if a.no_scale else (10, 100) if a.quick else (100, 1000, 10000)
    if out_sizes:
        base_of = {"mcap": "mcap-python's Writer", "csv": "np.savetxt", "plan.json": "C encoder, no layout",
                   "joints.png": "-"}
        print(f"\n{'outputs of plan()':<24} {'samples':>8} {'s':>8} {'baseline s':>11} {'ratio':>7} {'same':>5} "
              f"{'MB':>7} {'us/sample':>10}  baseline")
    for n in out_sizes:
        r = child(["--outputs-child", str(n)])
        for name in ("mcap", "csv", "plan.json", "joints.png"):
            t, b, same, size = r[name]
            ratio = f"{t / b:>6.2f}x" if b else f"{'-':>7}"
            print(f"grid {n:<5} {name:<13} {r['samples']:>8} {t:>8.3f} {(b if b else float('nan')):>11.3f} {ratio} "
                  f"{'yes' if same else 'NO':>5} {size / 1e6:>7.1f} {t / r['samples'] * 1e6:>10.2f}  {base_of[name]}")
    pycache.cleanup()
    print("\ntargets (issue 17): cold `sixr plan` of the paper job <= 0.35 s with every output; plan() of 10,000 "
          "waypoints <= 0.8 s and <= 100 MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
