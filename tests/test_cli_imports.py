"""A cold `sixr plan` of the paper job (point-to-point moves, no cell) imports none of the heavy
libraries it does not use: toppra, casadi, pinocchio, coal, scipy, numba (issue 17's cold start)."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "experiments" / "jobs" / "paper_box.toml"
HEAVY = ("toppra", "casadi", "pinocchio", "coal", "hppfcl", "scipy", "numba", "llvmlite")


def test_a_ptp_plan_imports_no_heavy_library(tmp_path):
    code = ("import contextlib, io, json, sys\n"
            "from planner.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = main(['plan', {str(PAPER)!r}, '--out', {str(tmp_path / 'o')!r}])\n"
            f"print(json.dumps([rc, sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})]))\n")
    # as a user runs it: the compiled kernels not asked for (SIXR_ACCEL=1 would load numba, on purpose)
    env = {k: v for k, v in os.environ.items() if k != "SIXR_ACCEL"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env)
    assert res.returncode == 0, res.stderr
    rc, heavy = json.loads(res.stdout.strip().splitlines()[-1])
    assert rc == 0 and heavy == []
    assert (tmp_path / "o" / "joints.png").exists() and (tmp_path / "o" / "trajectory.mcap").exists()


def test_a_plan_runs_without_the_cyclic_collector_and_gives_it_back(tmp_path):
    """sixr plan holds cyclic garbage collection off while it runs (none of the collections its
    imports would set off), and an in-process caller gets the collector back as it was."""
    code = ("import contextlib, gc, io, json\n"
            "import planner.pipeline as P\n"
            "seen = []\n"
            "orig = P.plan\n"
            "def spy(*a, **k):\n"
            "    seen.append(gc.isenabled())\n"
            "    return orig(*a, **k)\n"
            "P.plan = spy\n"
            "from planner.cli import main\n"
            "after = []\n"
            "for before in (True, False):\n"
            "    (gc.enable if before else gc.disable)()\n"
            "    with contextlib.redirect_stdout(io.StringIO()):\n"
            f"        rc = main(['plan', {str(PAPER)!r}, '--out', {str(tmp_path / 'o')!r}])\n"
            "    after.append([rc, gc.isenabled()])\n"
            "print(json.dumps([seen, after]))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    seen, after = json.loads(res.stdout.strip().splitlines()[-1])
    assert seen == [False, False]
    assert after == [[0, True], [0, False]]


def test_the_plot_worker_starts_before_the_kinematics_are_imported(tmp_path):
    """The helper that draws the joint plot is started first (its imports overlap the planner's):
    no kinematics, no pydantic, no job models in the process when it is spawned."""
    code = ("import contextlib, io, json, sys\n"
            "import planner.outputs.plot_worker as W\n"
            "W.second_core_free = lambda: True\n"
            "seen = []\n"
            "orig = W.PlotWorker.__init__\n"
            "def spy(self):\n"
            "    seen.append(sorted(m for m in ('numpy', 'kinematics', 'pydantic', 'planner.job') if m in sys.modules))\n"
            "    orig(self)\n"
            "W.PlotWorker.__init__ = spy\n"
            "from planner.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = main(['plan', {str(PAPER)!r}, '--out', {str(tmp_path / 'o')!r}])\n"
            "print(json.dumps([rc, seen]))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    rc, seen = json.loads(res.stdout.strip().splitlines()[-1])
    assert rc == 0 and seen == [[]]


def test_the_command_entry_freezes_the_objects_left_and_main_does_not(tmp_path):
    """planner.cli.entry (the `sixr` script, `python -m planner.cli`) hands gc.freeze the objects
    left at the end of the command, so that the interpreter's shutdown does not traverse them;
    main (in-process callers) leaves none frozen. An error of the input still exits 2 with its
    message; any other exception is not swallowed."""
    import tomllib
    assert tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]["sixr"] == "planner.cli:entry"
    code = ("import contextlib, gc, io, json, sys\n"
            "from planner import cli\n"
            "out = []\n"
            f"sys.argv = ['sixr', 'plan', {str(PAPER)!r}, '--out', {str(tmp_path / 'o')!r}]\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    out.append([cli.main(sys.argv[1:]), gc.get_freeze_count()])\n"
            "    out.append([cli.entry(), gc.get_freeze_count() > 10000])\n"
            "print(json.dumps(out))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout.strip().splitlines()[-1]) == [[0, 0], [0, True]]
    bad = tmp_path / "bad.toml"
    bad.write_text("[job]\nname = 1\n")
    res = subprocess.run([sys.executable, "-m", "planner.cli", "plan", str(bad), "--out", str(tmp_path / "b")],
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 2 and res.stderr.startswith("sixr: error: ") and "Traceback" not in res.stderr
    assert not (tmp_path / "b").exists()
    code = ("import sys\n"
            "from planner import cli\n"
            "def boom(args):\n"
            "    raise KeyError('not the input')\n"
            "cli.cmd_plan = boom\n"
            "sys.exit(cli.main(['plan', 'x.toml']))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 1 and "KeyError: 'not the input'" in res.stderr


def test_the_collector_comes_back_without_a_collection_over_the_command(tmp_path):
    """After sixr plan (in-process, the collector on before), the command's objects are in the
    oldest generation: the young generation is empty, so the collector's first run does not
    traverse all of them; nothing is left frozen (none of the command's objects join a caller's frozen ones)."""
    code = ("import contextlib, gc, io, json\n"
            "from planner.cli import main\n"
            "out = []\n"
            "for freeze_first in (False, True):\n"
            "    if freeze_first:\n"
            "        gc.freeze()\n"
            "    frozen = gc.get_freeze_count()\n"
            "    with contextlib.redirect_stdout(io.StringIO()):\n"
            f"        rc = main(['plan', {str(PAPER)!r}, '--out', {str(tmp_path / 'o')!r}])\n"
            "    out.append([rc, gc.isenabled(), None if freeze_first else gc.get_count()[0] < 700,\n"
            "                gc.get_freeze_count() <= frozen, frozen > 0])\n"
            "print(json.dumps(out))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout.strip().splitlines()[-1]) == [[0, True, True, True, False], [0, True, None, True, True]]
