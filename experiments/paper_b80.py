"""The paper's job (experiments/jobs/paper_box.toml, Table 4) planned on the arm as the paper
prints it (``lai6r_b80``: b5 = 80 mm, an offset wrist, the general IK class) and on the arm
the paper's own numbers need (``lai6r``: b5 = 0, spherical wrist): how the offset changes the
solutions per waypoint, the chosen joints and labels, the motion and the cycle time.

Run: ``python experiments/paper_b80.py [--profile NAME] [--out DIR]``. Prints, per waypoint, the
number of IK solutions and of candidates (in-limit, with 2*pi equivalents) on each arm, the
chosen configuration's label and joints on each arm and their difference, then the totals
(joint motion, configuration changes, cycle time). With ``--out`` both plans' outputs (program,
plan.json, CSV, MCAP, PNG) are written under DIR/lai6r and DIR/lai6r_b80: every plan passes the
pipeline's own checks (the time law's verifier, the program's parse-back) before it is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import kinematics
from planner.job import load_job, targets
from planner.pipeline import plan

JOB = Path(__file__).resolve().parent / "jobs" / "paper_box.toml"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--profile", default="paper")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    base = load_job(JOB)
    plans = {}
    for name in ("lai6r", "lai6r_b80"):
        job = base.model_copy(update={"robot": name})
        plans[name] = plan(job, profile=args.profile)
        if args.out is not None:
            from planner.outputs.files import write_outputs
            write_outputs(plans[name], args.out / name)
    a, b = plans["lai6r"], plans["lai6r_b80"]
    T, _ = targets(base)
    print(f"paper job ({len(base.waypoints)} waypoints, profile {args.profile}) on lai6r (b5 = 0) and lai6r_b80 (b5 = 80)")
    print(f"\n{'wp':>3} {'name':<12} {'IK sol.':>8} {'cand.':>9} {'label':>9}   joints lai6r_b80 (deg)"
          f"{'':<22} {'max |dq| vs lai6r':>18}")
    for i, wp in enumerate(base.waypoints):
        counts, cands = [], []
        for p in (a, b):
            sol = kinematics.ik(p.selection.robot, T[i])
            counts.append(int(sol.valid.sum()))
            cands.append(int(p.selection.selection.candidate_counts[i]))
        la, lb = a.selection.selection.labels[i].short, b.selection.selection.labels[i].short
        qa, qb = np.degrees(a.selection.selection.q[i]), np.degrees(b.selection.selection.q[i])
        print(f"{i:>3} {(wp.name or '')[:12]:<12} {counts[0]:>3}/{counts[1]:<4} {cands[0]:>4}/{cands[1]:<4} "
              f"{la:>4}/{lb:<4}   {' '.join(f'{x:8.2f}' for x in qb)}   {np.abs(qb - qa).max():>12.2f}")
    print()
    for name, p in plans.items():
        s = p.selection.selection
        motion = float(np.degrees(np.abs(np.diff(np.vstack([p.selection.q_start, s.q]), axis=0)).sum()))
        print(f"{name:>10}: joint motion {motion:8.1f} deg, {len(s.label_changes)} configuration changes, "
              f"cycle time {p.trajectory.duration:.3f} s, {len(s.warnings)} warnings")
    return 0


if __name__ == "__main__":
    sys.exit(main())
