"""What selecting by the real cycle time saves, and what it costs to plan.

Run: ``python experiments/compare_cycle_time.py [--waypoints 50] [--jobs 3] [--repeat 3] [--quick]``.

For the paper's job (``experiments/jobs/paper_box.toml``) and seeded random jobs (``--jobs``
per robot, default 3; ``--robots``, default lai6r, ur5e, fanuc_crx10ia; ``--waypoints``
reachable targets, default 50, each the forward kinematics of a random joint vector inside the
limits, MOVJ at a random FJ of 30..100, PL 10, with a return home at FJ 100), the selection under three profiles: ``cycle-time`` (each
move's real rest-to-rest duration, :mod:`planner.selection.cycle_time`), ``time`` (the proxy
max_j |dq_j| / (v_j fj / 100)) and ``uniform`` (total joint motion). Per job and profile:

- ``rest s``: the selected path's cycle with an exact stop at every waypoint (what ``cycle-time``
  minimises), each move timed by the ptp time law (``planner.timing.time_path``, PL 0), the
  return home included;
- ``plan s``: the planned trajectory's cycle (``planner.pipeline.plan``, ptp mode, the job's PL:
  the moves blend at PL 10);
- ``x uniform``: both as ratios against ``uniform``'s;
- ``select``: the selection's wall time, best of ``--repeat`` runs, and its ratio against
  ``uniform``'s in the same run (the machine is shared: only the ratios compare).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT.parent))

import kinematics  # noqa: E402
import robots  # noqa: E402
from planner.job import load_job, parse_job  # noqa: E402
from planner.pipeline import plan, run_selection  # noqa: E402
from planner.timing import time_path  # noqa: E402

PROFILES = ("cycle-time", "time", "uniform")


def random_job(name: str, W: int, seed: int):
    """``W`` reachable waypoints of robot ``name``: FK of random joints inside the limits."""
    r = robots.load(name, tool_length_mm=0.0)          # the job's tool (length 0)
    rng = np.random.default_rng(seed)
    q = rng.uniform(r.lower, r.upper, (W, 6))
    T = kinematics.fk(r, q)
    wps = [{"xyz_mm": [float(x) for x in T[i, :3, 3] * 1000],
            "quat_wxyz": [float(x) for x in kinematics.transforms.matrix_to_quat(T[i, :3, :3])],
            "fj": float(rng.integers(30, 101)), "pl": 10} for i in range(W)]
    return parse_job({"name": f"random_{name}_{W}_s{seed}", "robot": name, "tool": {"length_mm": 0}, "waypoints": wps,
                      "return_home": {"fj": 100, "pl": 10}})


def rest_to_rest(rep) -> float:
    """The selected path's cycle with exact stops (time_path, PL 0) and the return home."""
    job = rep.job
    q = np.vstack([rep.q_start, rep.selection.q])
    fj = [w.fj for w in job.waypoints]
    if job.return_home is not None:
        q = np.vstack([q, rep.q_start])
        fj.append(min(job.return_home.fj, 100.0))
    return float(time_path(rep.robot, q, np.array(fj), np.zeros(len(fj), int)).durations.sum())


def best_time(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run(jobs, repeat: int) -> list[dict]:
    rows = []
    for job in jobs:
        res = {}
        for name in PROFILES:
            sel_s, rep = best_time(lambda: run_selection(job, name), repeat)
            if rep.selection.status != "ok":
                res[name] = {"error": rep.selection.status}
                continue
            p = plan(job, profile=name, mode="ptp")
            res[name] = {"select_s": sel_s, "rest_s": rest_to_rest(rep),
                         "plan_s": float(p.trajectory.durations.sum()), "cost": rep.selection.cost}
        rows.append({"job": job.name, "robot": job.robot if isinstance(job.robot, str) else "?",
                     "W": len(job.waypoints), "res": res})
    return rows


def table(rows) -> str:
    head = (f"{'job':<22} {'profile':<11} {'rest s':>8} {'x uni':>6} {'plan s':>8} {'x uni':>6} "
            f"{'select ms':>9} {'x uni':>6}")
    out = [head, "-" * len(head)]
    for r in rows:
        u = r["res"].get("uniform", {})
        for name in PROFILES:
            x = r["res"][name]
            if "error" in x or "error" in u:
                out.append(f"{r['job']:<22} {name:<11} {x.get('error', 'uniform failed')}")
                continue
            out.append(f"{r['job']:<22} {name:<11} {x['rest_s']:8.3f} {x['rest_s'] / u['rest_s']:6.3f} "
                       f"{x['plan_s']:8.3f} {x['plan_s'] / u['plan_s']:6.3f} {x['select_s'] * 1e3:9.1f} "
                       f"{x['select_s'] / u['select_s']:6.2f}")
    return "\n".join(out)


def _pct(x: float) -> float:
    """A saving in percent, a float-rounding tie (|x| < 1e-9 %) shown as 0."""
    return 0.0 if abs(x) < 1e-9 else x


def summary(rows) -> str:
    """cycle-time against time and uniform: the saving per job (1 - ratio), rest-to-rest and planned."""
    out = []
    for r in rows:
        c = r["res"]["cycle-time"]
        if "error" in c:
            continue
        parts = []
        for other in ("time", "uniform"):
            o = r["res"][other]
            if "error" in o:
                continue
            parts.append(f"vs {other}: rest {_pct(100 * (1 - c['rest_s'] / o['rest_s'])):+.1f} %, "
                         f"plan {_pct(100 * (1 - c['plan_s'] / o['plan_s'])):+.1f} %")
        out.append(f"{r['job']}: cycle-time saves " + "; ".join(parts))
    robots_ = sorted({r["robot"] for r in rows if r["job"].startswith("random_")})
    for name in robots_:
        mine = [r["res"] for r in rows if r["job"].startswith("random_") and r["robot"] == name
                and all("error" not in r["res"][p] for p in PROFILES)]
        if not mine:
            continue
        parts = []
        for other in ("time", "uniform"):
            for key, word in (("rest_s", "rest"), ("plan_s", "plan")):
                sv = [_pct(100 * (1 - x["cycle-time"][key] / x[other][key])) for x in mine]
                parts.append(f"{word} vs {other} {np.mean(sv):+.1f} % ({min(sv):+.1f}..{max(sv):+.1f})")
        cost = [x["cycle-time"]["select_s"] / x["uniform"]["select_s"] for x in mine]
        out.append(f"{name}, {len(mine)} random jobs: mean saving " + ", ".join(parts) +
                   f"; selection {np.mean(cost):.1f}x uniform's")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", default="lai6r,ur5e,fanuc_crx10ia")
    ap.add_argument("--waypoints", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=3, help="selection timings: best of this many runs")
    ap.add_argument("--seed", type=int, default=17, help="the first random job's seed")
    ap.add_argument("--jobs", type=int, default=3, help="random jobs per robot (seeds seed, seed + 1, ...)")
    ap.add_argument("--quick", action="store_true", help="8 waypoints, one job per robot, one run (the suite's smoke run)")
    args = ap.parse_args(argv)
    W, repeat, n_jobs = (8, 1, 1) if args.quick else (args.waypoints, args.repeat, args.jobs)
    jobs = [load_job(str(ROOT / "jobs" / "paper_box.toml"))]
    jobs += [random_job(n.strip(), W, args.seed + k) for n in args.robots.split(",") if n.strip() for k in range(n_jobs)]
    run_selection(jobs[0], "cycle-time")          # imports (ruckig, scipy) before any timing
    rows = run(jobs, repeat)
    print(f"cycle time by profile; ratios against 'uniform' in the same run; selection best of {repeat}")
    print(table(rows))
    print()
    print(summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
