"""kinematics.accel, the compiled kernels' policy: off unless asked for, never imported by the CLI's
cold path, on in the service's workers, a clear error when asked for without numba; and whole
plans with the kernels on equal to the numpy plans, byte for byte (the kernels themselves:
tests/selection/test_select_accel.py)."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import NUMPY_TRIG_IS_LIBM, ROOT, same_angles, without_kernel
from kinematics import accel

PY = sys.executable


def run(code: str, **env) -> subprocess.CompletedProcess:
    e = {k: v for k, v in os.environ.items() if k != accel.ENV}
    e.update(env)
    return subprocess.run([PY, "-c", code], capture_output=True, text=True, env=e, cwd=ROOT, timeout=300)


@pytest.mark.parametrize("raw, want", [("1", True), ("on", True), (" YES ", True), ("true", True), ("0", False),
                                       ("off", False), ("No", False), ("false", False), ("", None)])
def test_setting_reads_on_and_off(monkeypatch, raw, want):
    monkeypatch.setenv(accel.ENV, raw)
    assert accel.setting() is want


def test_a_malformed_setting_is_a_user_error_naming_the_variable(monkeypatch):
    monkeypatch.setenv(accel.ENV, "maybe")
    with pytest.raises(accel.AccelError, match=r"SIXR_ACCEL='maybe': expected 1 or 0"):
        accel.setting()
    from kinematics.errors import UserError
    assert issubclass(accel.AccelError, UserError)       # the CLI's exit status 2, the service's 4xx


def test_the_cli_plans_without_numba_unless_asked():
    """``sixr plan`` of the paper job (every output) never imports numba: the cold path keeps
    its budget. With SIXR_ACCEL=1 the same command plans with the kernels (and imports it)."""
    code = ("import sys, tempfile\nfrom planner.cli import main\n"
            "rc = main(['plan', 'experiments/jobs/paper_box.toml', '--out', tempfile.mkdtemp()])\n"
            "print(rc, 'numba' in sys.modules)")
    off = run(code)
    assert off.returncode == 0, off.stderr
    assert off.stdout.split()[-2:] == ["0", "False"]
    on = run(code, SIXR_ACCEL="1")
    assert on.returncode == 0, on.stderr
    assert on.stdout.split()[-2:] == ["0", "True"]


def test_asking_for_the_kernels_without_numba_names_the_extra():
    """numba missing (its import fails): SIXR_ACCEL=1 makes ``sixr plan`` refuse with exit 2 and
    the extra to install; the service's workers (enable(required=False)) stay on numpy; serve's
    description says why."""
    block = "import sys; sys.modules['numba'] = None\n"
    r = run(block + "from planner.cli import main\nraise SystemExit(main(['plan', 'experiments/jobs/paper_box.toml', "
                    "'--out', __import__('tempfile').mkdtemp()]))", SIXR_ACCEL="1")
    assert r.returncode == 2, r.stderr
    assert "numba is not installed" in r.stderr and "pip install 'sixr-planner[fast]'" in r.stderr
    r = run(block + "from kinematics import accel\nprint(accel.enable(required=False), accel.active(), '|', accel.describe())")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("False False | numpy (compiled kernels off: numba is not installed")


@pytest.mark.parametrize("raw, on", [(None, True), ("0", False), ("1", True)])
def test_service_workers_turn_the_kernels_on_as_they_warm_up(raw, on):
    code = ("import sys\nfrom planner.service.work import init_worker\nfrom kinematics import accel\ninit_worker()\n"
            "print(accel.active(), 'numba' in sys.modules)")
    r = run(code, **({} if raw is None else {accel.ENV: raw}))
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [str(on), str(on)]


def test_serve_refuses_a_malformed_setting(tmp_path):
    r = subprocess.run([PY, "-m", "planner.cli", "serve", "--data", str(tmp_path / "d"), "--port", "0"],
                       capture_output=True, text=True, cwd=ROOT, timeout=120,
                       env={**os.environ, accel.ENV: "sometimes"})
    assert r.returncode == 2
    assert "SIXR_ACCEL='sometimes': expected 1 or 0" in r.stderr


@pytest.mark.parametrize("job", ["paper", "grid"])
def test_plans_with_the_kernels_equal_the_numpy_plans(kernels, job, tmp_path, monkeypatch):
    """The paper job and a 600-waypoint grid job planned with the kernels off and on: the same
    selection and samples bit for bit, the same files byte for byte (plan.json but its stages'
    wall times). Where numpy's trigonometry is not libm's (conftest.NUMPY_TRIG_IS_LIBM), the
    compiled IK's angles are a few ulp off numpy's: the plan with every kernel then has the same
    selected candidates and program text and its numbers within a tolerance, and the plan with
    every kernel but the IK is held bit for bit."""
    from bench_timing import grid_job

    from planner.job import load_job, parse_job
    from planner.outputs.files import write_outputs
    from planner.pipeline import plan
    j = load_job(str(ROOT / "experiments/jobs/paper_box.toml")) if job == "paper" else parse_job(grid_job(600))
    kernels(False)
    a = plan(j)
    kernels(True)
    b = plan(j)
    if not NUMPY_TRIG_IS_LIBM:
        sa, sb = a.selection.selection, b.selection.selection
        np.testing.assert_array_equal(sa.index, sb.index)
        assert same_angles(sa.q, sb.q) and sa.cost == pytest.approx(sb.cost, rel=1e-12)
        assert a.trajectory.t.tobytes() == b.trajectory.t.tobytes()
        for f in ("q", "qd", "qdd"):
            np.testing.assert_allclose(getattr(b.trajectory, f), getattr(a.trajectory, f), rtol=0, atol=1e-10)
        assert a.program_files == b.program_files
        without_kernel(monkeypatch, "spherical_ik")
        b = plan(j)
    sa, sb = a.selection.selection, b.selection.selection
    assert sa.cost == sb.cost and sa.breakdown == sb.breakdown
    np.testing.assert_array_equal(sa.index, sb.index)
    assert sa.q.tobytes() == sb.q.tobytes()
    assert a.trajectory.q.tobytes() == b.trajectory.q.tobytes() and a.trajectory.t.tobytes() == b.trajectory.t.tobytes()
    b = dataclasses.replace(b, created_ns=a.created_ns)      # the log's wall clock of t = 0
    write_outputs(a, tmp_path / "a", png=False)
    write_outputs(b, tmp_path / "b", png=False)
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "b").iterdir())
    for name in names:
        x, y = ((tmp_path / d / name).read_bytes() for d in "ab")
        if name == "plan.json":              # but the stages' wall times
            x, y = ({k: v for k, v in json.loads(z).items() if k != "stage_seconds"} for z in (x, y))
        assert x == y, name


def test_a_kernel_that_fails_to_build_leaves_the_numpy_paths(monkeypatch):
    """numba or LLVM refusing a kernel on some machine: the service's enable(required=False)
    stays off with the reason kept (the workers still start and plan on numpy); enable() raises
    an AccelError naming it. The kernels already loaded stay as they were."""
    was = accel.active()
    monkeypatch.delenv(accel.ENV, raising=False)     # (the suite's SIXR_ACCEL=0 would keep enable() from trying)

    def broken(numba):
        raise RuntimeError("no target for this CPU")
    monkeypatch.setitem(accel.KERNELS, "broken", broken)
    try:
        assert accel.enable(required=False) is False
        assert not accel.active() and "RuntimeError: no target for this CPU" in accel.why_off()
        with pytest.raises(accel.AccelError, match="'broken' failed to build"):
            accel.enable()
        assert not accel.active()
    finally:
        monkeypatch.delitem(accel.KERNELS, "broken")
        (accel.enable if was else accel.disable)()


@pytest.mark.parametrize("raw, want", [("0", "numpy (SIXR_ACCEL=0)"), (None, "compiled")])
def test_health_says_what_each_worker_computes_with(monkeypatch, tmp_path, raw, want):
    """GET /v1/health reports each planner worker's path as the worker said when it became
    ready: the compiled kernels (the default with numba installed) or numpy and why."""
    import tomllib

    from fastapi.testclient import TestClient

    from planner.service import create_app
    if raw is None:
        monkeypatch.delenv(accel.ENV, raising=False)
    else:
        monkeypatch.setenv(accel.ENV, raw)
    job = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())
    with TestClient(create_app(tmp_path / "d", workers=2)) as c:
        assert c.post("/v1/plan", json={"job": job}).status_code == 200      # (the workers are ready)
        health = c.get("/v1/health").json()
    assert health["status"] == "ok" and len(health["kernels"]) == 2
    assert want in health["kernels"] and set(health["kernels"]) <= {want, None}   # (None: a worker not started yet)
