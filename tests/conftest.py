import os
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
# The suite runs the numpy paths, the reference (the service's workers would otherwise load the
# compiled kernels, ~1 s of CPU and ~100 MB each time one starts); the kernels are tested against
# them in their own tests (tests/test_accel.py, tests/selection/test_select_accel.py), which
# turn them on. SIXR_ACCEL=1 pytest runs the whole suite with the kernels on.
os.environ.setdefault("SIXR_ACCEL", "0")
sys.path.insert(0, str(ROOT / "experiments"))

import robots  # noqa: E402
from kinematics.accel import numpy_trig_is_libm  # noqa: E402
from kinematics.ik import solver_class  # noqa: E402

ROBOT_NAMES = robots.names()


@lru_cache(maxsize=None)
def load(name: str, tool_mm: float | None = None):
    return robots.load(name, tool_length_mm=tool_mm)


#: The library robots that a registered IK solver handles (``kinematics.ik.solver_class``): tests
#: that need IK run over these; FK-only tests (loading, FK, pinocchio, URDF) over ROBOT_NAMES.
SOLVABLE = [n for n in ROBOT_NAMES if solver_class(load(n)) is not None]
#: The library robots of the spherical-wrist class: tests of that class's own definitions (its
#: Table 6 labels, its singularity policy, the vendors' configuration data defined on that
#: geometry: ABB cf, KUKA Status/Turn, Fanuc CONFIG) run over these; the other classes test
#: their own (tests/kinematics/test_parallel3.py).
SPHERICAL = [n for n in SOLVABLE if solver_class(load(n)) == "spherical"]


#: numpy 2 computes arctan2, arccos and arcsin of contiguous float64 arrays with its own SIMD
#: code on x86-64 CPUs with AVX-512 (its SVML-derived loops), which differs from the C library's
#: by an ulp or so in 8-10% of the values (measured on the project's AMD EPYC box, numpy 2.4.6);
#: elsewhere they are libm's (kinematics.accel.numpy_trig_is_libm). The compiled IK calls libm:
#: its angles equal the numpy solver's bit for bit where this is True, and to IK_KERNEL_ATOL rad
#: otherwise (measured: at most 1.8e-15 on every spherical library robot; every other field of
#: the answer the same bytes).
NUMPY_TRIG_IS_LIBM = numpy_trig_is_libm()
IK_KERNEL_ATOL = 1e-14


def same_angles(a, b, atol: float = IK_KERNEL_ATOL) -> bool:
    """Joint angles of the compiled and the numpy IK (or what follows from them): the same
    bytes where numpy's trigonometry is libm's (NUMPY_TRIG_IS_LIBM), else the same dtype, shape
    and NaNs and within ``atol``."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if NUMPY_TRIG_IS_LIBM:
        return a.tobytes() == b.tobytes()
    nan = np.isnan(a)
    return bool(np.array_equal(nan, np.isnan(b)) and np.all(np.abs(a[~nan] - b[~nan]) <= atol))


def without_kernel(monkeypatch, name: str) -> None:
    """The compiled kernel ``name`` off (its numpy path runs) while the others follow the
    switch: for holding a whole plan bit for bit to the numpy plan where the IK's angles
    are not (NUMPY_TRIG_IS_LIBM)."""
    from kinematics import accel
    real = accel.kernel
    monkeypatch.setattr(accel, "kernel", lambda n: None if n == name else real(n))


@pytest.fixture
def kernels():
    """``switch(on)``: the compiled kernels (kinematics.accel) on or off for this test, as it
    needs them; the state it found is restored after it (the suite runs with them off)."""
    from kinematics import accel
    was = accel.active()

    def switch(on: bool) -> None:
        (accel.enable if on else accel.disable)()
    yield switch
    switch(was)


@pytest.fixture(scope="module")
def paper_path():
    """The paper job's path as the paper profile selects it: (robot, joints (W + 1, 6) from the
    start, fj (W,), pl (W,)), for the time-law tests."""
    from planner.job import load_job
    from planner.pipeline import run_selection
    rep = run_selection(load_job(str(ROOT / "experiments/jobs/paper_box.toml")), "paper")
    path = np.vstack([rep.q_start, rep.selection.q])
    fj = np.array([w.fj for w in rep.job.waypoints], float)
    pl = np.array([w.pl for w in rep.job.waypoints])
    return rep.robot, path, fj, pl


@pytest.fixture(params=ROBOT_NAMES)
def robot(request):
    """Every library robot (FK-only tests)."""
    return load(request.param)


@pytest.fixture(params=SOLVABLE)
def solvable_robot(request):
    """Every library robot that has an IK solver."""
    return load(request.param)


@pytest.fixture(params=SPHERICAL)
def spherical_robot(request):
    """Every library robot of the spherical-wrist class."""
    return load(request.param)


#: lai6r's row 2 (J2 parallel to J3), for :func:`unsolvable_robot_file`
_LAI_ROW2 = "theta_offset_deg = -90.0\na_mm = 500.0\nalpha_deg = 0.0"


def unsolvable_robot_file(folder, name: str = "my_skew"):
    """A valid 6R robot file that no IK solver class handles: lai6r with J3 skewed against J2
    (alpha2 = 30 deg, no class allows it), named ``name`` in ``folder``; FK works for it."""
    text = (robots.DATA_DIR / "lai6r.toml").read_text()
    assert text.count(_LAI_ROW2) == 1
    text = text.replace(_LAI_ROW2, _LAI_ROW2.replace("alpha_deg = 0.0", "alpha_deg = 30.0")).replace(
        'name = "lai6r"', f'name = "{name}"', 1)
    p = folder / f"{name}.toml"
    p.write_text(text)
    return p


def wrap(x):
    """Angle difference folded to [-pi, pi)."""
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


# --- the bad-input catalogue's fixtures (tests/hardening) ---------------------------------------
# The bad-input catalogue (issue 14) lives in tests/hardening/: every module there is a table of
# inputs a careful tester tried, each case asserting the answer (the CLI's exit status or the HTTP
# status), the field the message names, and that nothing was written. ``pytest tests/hardening``
# runs the catalogue. (These fixtures live here, not in a tests/hardening/conftest.py: test
# modules import this file as ``conftest``, and a second conftest.py would take that name.)
#
# * ``sixr(*argv)`` runs the CLI in this process and returns ``(status, stdout, stderr)``; a
#   traceback (any exception out of ``main``) fails the case, since a bad input must be answered.
# * ``files_under(path)`` lists every file below ``path`` (sorted, relative), for "nothing written".
# * ``client`` is a TestClient of a fresh service (its own data directory, lifespan entered) that
#   answers server errors as 500s instead of raising them, as a real client would see them
#   (a test module's own ``client`` fixture takes precedence over this one).


@pytest.fixture
def sixr(capsys):
    from planner import cli

    def run(*argv: str) -> tuple[int, str, str]:
        try:
            status = cli.main([str(a) for a in argv])
        except SystemExit as exc:          # argparse's own refusals exit 2 with usage text
            status = int(exc.code or 0)
        out = capsys.readouterr()
        return status, out.out, out.err
    return run


@pytest.fixture
def files_under():
    def ls(path) -> list[str]:
        p = Path(path)
        return sorted(str(f.relative_to(p)) for f in p.rglob("*") if f.is_file()) if p.exists() else []
    return ls


@pytest.fixture
def client(tmp_path):
    from fastapi.testclient import TestClient

    from planner.service import create_app
    with TestClient(create_app(tmp_path / "data"), raise_server_exceptions=False) as c:
        yield c
