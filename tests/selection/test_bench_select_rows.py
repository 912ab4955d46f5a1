"""experiments/bench_select.py ``--rows ... --no-baselines`` (issue 17: comparing two trees of the code
in one session): it runs, prints one line per ladder and profile, and its cost is the one a
plain-Python Viterbi finds on the same seeded ladder (the script's own baseline, run here)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import robots
from planner.selection.select import make_context, start_side
from planner.selection.weights import get_profile

SCRIPT = Path(__file__).resolve().parents[2] / "experiments" / "bench_select.py"


def _module():
    spec = importlib.util.spec_from_file_location("bench_select_for_test", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("profile", ["uniform", "paper"])
def test_select_only_rows_print_the_optimum(profile):
    res = subprocess.run([sys.executable, str(SCRIPT), "--rows", "40x9", "--profiles", profile, "--no-baselines"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    lines = [ln.split() for ln in res.stdout.splitlines() if ln.strip().startswith("40 ")]
    assert len(lines) == 1 and lines[0][1:3] == ["9", profile]
    cost = float(lines[0][5])
    bench = _module()
    robot = robots.load("lai6r")
    rng = np.random.default_rng(0)                       # the script's seed and draw order
    q_start = rng.uniform(robot.lower, robot.upper)
    cands = bench.make_ladder(robot, 40, 9, rng)
    ctx = make_context(robot, get_profile(profile), np.full(40, 100.0))
    want = bench.py_viterbi(ctx, start_side(robot, q_start), cands.rungs)
    assert cost == pytest.approx(want, rel=1e-12)
