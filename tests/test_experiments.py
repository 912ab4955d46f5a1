"""Every script in experiments/ runs (on a small input) in the suite."""

import subprocess
import sys
from pathlib import Path

import pytest

#: every check here runs a script end to end: the slow step (`pytest -m slow`, pyproject.toml)
pytestmark = pytest.mark.slow


EXP = Path(__file__).resolve().parent.parent / "experiments"


def run(script, *args):
    return subprocess.run([sys.executable, str(EXP / script), *args], capture_output=True, text=True, timeout=600)


def test_reproduce_paper():
    res = run("reproduce_paper.py")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "ALL MATCH" in res.stdout and "largest deviation from Table 6" in res.stdout


def test_bench_kinematics_quick():
    res = run("bench_kinematics.py", "--quick")
    assert res.returncode == 0, res.stderr
    assert "IK poses/s" in res.stdout and "pinocchio" in res.stdout and "   general " in res.stdout
    assert "compiled kernels (kinematics.accel" in res.stdout           # the kernels' rows, same run
    assert "the same bytes with and without the kernels: True" in res.stdout


def test_paper_b80_compares_the_two_arms(tmp_path):
    res = run("paper_b80.py", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert "lai6r_b80: joint motion" in res.stdout and "configuration changes" in res.stdout
    assert (tmp_path / "lai6r_b80" / "program.nc").read_text().startswith("//")


def test_roundtrip_general_quick():
    res = run("roundtrip_general.py", "--n", "300", "--multistart", "2", "--robot", "lai6r_b80")
    assert res.returncode == 0, res.stderr
    assert "lai6r_b80" in res.stdout and "0 missed by the class" in res.stdout


def test_compare_weights():
    res = run("compare_weights.py")
    assert res.returncode == 0, res.stderr
    assert "paper Table 5" in res.stdout and "uniform total motion" in res.stdout


def test_compare_cycle_time_quick():
    res = run("compare_cycle_time.py", "--quick")
    assert res.returncode == 0, res.stderr
    assert "paper_box" in res.stdout and "cycle-time saves vs time" in res.stdout
    assert "random_ur5e_8_s17" in res.stdout and "unreachable" not in res.stdout


def test_bench_select_quick():
    res = run("bench_select.py", "--quick")
    assert res.returncode == 0, res.stderr
    assert "waypoints" in res.stdout
    kernels = res.stdout.split("compiled kernels (kinematics.accel", 1)[1]   # the kernels' rows: the same answers
    rows = [ln for ln in kernels.splitlines() if ln.strip().endswith(("yes", "NO"))]
    assert rows and all(ln.strip().endswith("yes") for ln in rows), kernels


def test_bench_timing_quick():
    res = run("bench_timing.py", "--quick")
    assert res.returncode == 0, res.stderr
    assert "ptp blend casadi" in res.stdout and "smooth (toppra)" in res.stdout
    assert "grid half MOVL" in res.stdout and "one MOVL move costs" in res.stdout
    assert "the same, compiled kernels on (blended)" in res.stdout


def test_bench_linear():
    res = run("bench_linear.py")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "as joint moves (before issue 11)" in res.stdout and "with the timed return home" in res.stdout


def test_bench_mcap_quick():
    res = run("bench_mcap.py", "--quick")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "us/sample" in res.stdout and "json (planner.outputs" in res.stdout


def test_bench_plan_quick():
    res = run("bench_plan.py", "--quick")
    assert res.returncode == 0, res.stderr
    assert "sixr plan paper_box" in res.stdout and "in-process plan()" in res.stdout


def test_bench_service_quick():
    res = run("bench_service.py", "--quick")
    assert res.returncode == 0, res.stderr
    assert "POST /v1/plan paper_box" in res.stdout and "speed-up" in res.stdout


def test_screenshots(tmp_path):
    import pytest
    from pathlib import Path as _P
    if not _P("/usr/bin/chromium").exists() and __import__("os").environ.get("SIXR_REQUIRE_BROWSER") != "1":
        pytest.skip("/usr/bin/chromium is missing (apt-get install chromium)")
    res = run("screenshots.py", "--out", str(tmp_path))
    assert res.returncode == 0, res.stdout + res.stderr
    for name in ("arm_targets.png", "configurations.png", "plan.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:4] == b"\x89PNG" and 20_000 < len(data) <= 300_000, (name, len(data))


def test_every_experiment_script_is_exercised():
    scripts = {p.name for p in EXP.glob("*.py")} - {"paper_data.py", "serving.py"}   # modules, not scripts
    tested = {"reproduce_paper.py", "bench_kinematics.py", "compare_weights.py", "bench_select.py", "bench_timing.py",
              "bench_plan.py", "bench_service.py", "screenshots.py", "bench_mcap.py",
              "bench_linear.py", "import_graph.py", "paper_b80.py", "roundtrip_general.py", "bench_collision.py",
              "compare_cycle_time.py"}
    assert scripts <= tested, f"untested experiment scripts: {sorted(scripts - tested)}"


def test_import_graph_script_prints_the_graph_and_its_cycles():
    import subprocess
    import sys
    out = subprocess.run([sys.executable, str(EXP / "import_graph.py"), "--package", "planner", "--edges"],
                         capture_output=True, text=True, check=True).stdout
    assert "planner.pipeline: " in out and "planner.model: -" in out      # the model imports no stage
    assert out.strip().splitlines()[-1].endswith(" cycles")


def test_bench_collision_quick():
    res = run("bench_collision.py", "--quick")
    assert res.returncode == 0, res.stderr
    assert "x pinocchio computeCollisions" in res.stdout and "agree with pinocchio's on 100.00 %" in res.stdout
    assert "20 obstacles" in res.stdout and "the same path as without the cell: True" in res.stdout
