"""The robot library: every file loads with sources; the loader names file, key and value."""

import numpy as np
import pytest

import kinematics
import robots
from conftest import load
from kinematics.ik import solver_class

REQUIRED = {"lai6r", "kuka_kr6_r700_sixx", "abb_irb2400", "abb_irb1200", "fanuc_r2000ib", "staubli_tx40", "puma560",
            "ur3e", "ur5e", "ur10e", "ur16e"}
#: The robots of the spherical class (spherical wrist, parallel J2/J3).
SPHERICAL = {"lai6r", "kuka_kr6_r700_sixx", "abb_irb2400", "abb_irb1200", "fanuc_r2000ib", "staubli_tx40", "puma560"}

# Flange positions (mm, tool 0) at each robot's home, worked out by hand from the published
# dimensions (not from our FK): e.g. KR6 R700 sixx at A2 = -90, A3 = +90: x = a1 + b4 + b6 =
# 25 + 365 + 80, z = 400 + 315 + 35; IRB 2400/10 at all zeros: x = 100 + 705 + 135, z = 615 + 705 + 135.
HOME_FLANGE_MM = {
    "kuka_kr6_r700_sixx": (470.0, 0.0, 750.0),
    "abb_irb2400": (940.0, 0.0, 1455.0),
    "abb_irb1200": (533.0, 0.0, 889.0),
    "fanuc_r2000ib": (1807.0, 0.0, 1970.0),
    "lai6r": (564.0, 0.0, 975.5),
}


def test_library_names():
    assert REQUIRED <= set(robots.names())


def test_every_file_loads_with_sources(robot):
    if robot.name in SPHERICAL:
        assert robot.chain.spherical_wrist_defect is None and solver_class(robot) == "spherical"
    assert all(isinstance(v, str) and v.strip() for v in robot.sources.values())
    for key in ["robot", "base", "tool"] + [f"dh[{i}]" for i in range(6)] + [f"joints[{i}]" for i in range(6)]:
        assert key in robot.sources, key
    assert np.all(robot.lower <= robot.home) and np.all(robot.home <= robot.upper)
    assert np.all(robot.max_vel > 0) and np.all(robot.max_acc > 0) and np.all(robot.max_jerk > 0)


@pytest.mark.parametrize("name", sorted(HOME_FLANGE_MM))
def test_home_flange_position(name):
    r = load(name, 0.0)
    np.testing.assert_allclose(kinematics.fk(r, r.home)[:3, 3] * 1000, HOME_FLANGE_MM[name], atol=1e-6)


@pytest.mark.parametrize("name", ["fanuc_r2000ib", "abb_irb2400"])
def test_coupled_j3_is_measured_from_the_horizontal(name):
    """With the J2/J3 coupling, moving J2 alone keeps the forearm's direction in space."""
    r = load(name)
    dirs = []
    for j2 in np.radians([-20.0, 0.0, 25.0]):
        F = kinematics.fk_frames(r, np.array([0, j2, 0, 0, 0, 0]))
        dirs.append(F[4, :3, 3] - F[3, :3, 3])   # elbow (frame 3) -> wrist centre
    for d in dirs[1:]:
        np.testing.assert_allclose(d / np.linalg.norm(d), dirs[0] / np.linalg.norm(dirs[0]), atol=1e-12)


def test_uncoupled_j3_follows_j2():
    r = load("kuka_kr6_r700_sixx")
    F0 = kinematics.fk_frames(r, np.radians([0, -90, 90, 0, 0, 0]))
    F1 = kinematics.fk_frames(r, np.radians([0, -70, 90, 0, 0, 0]))
    d0, d1 = F0[4, :3, 3] - F0[3, :3, 3], F1[4, :3, 3] - F1[3, :3, 3]
    assert np.degrees(np.arccos(d0 @ d1 / np.linalg.norm(d0) / np.linalg.norm(d1))) == pytest.approx(20.0, abs=1e-9)


def test_asymmetric_j3_limits_irb1200():
    r = load("abb_irb1200")
    assert np.degrees(r.lower[2]) == pytest.approx(-200.0) and np.degrees(r.upper[2]) == pytest.approx(70.0)
    # a solution whose J3 wraps to +100 deg must come back as -260 ... which is outside; one at
    # -150 stays; variants never leave [-200, 70]
    rng = np.random.default_rng(4)
    q = rng.uniform(r.lower, r.upper, (200, 6))
    sol = kinematics.ik(r, kinematics.fk(r, q))
    j3 = sol.q[..., 2][sol.within_limits]
    assert j3.min() >= r.lower[2] - 1e-9 and j3.max() <= r.upper[2] + 1e-9
    assert (j3 < -np.pi).any()  # the shift into the limits below -180 deg is exercised


def test_tool_length_and_transform():
    r0 = robots.load("lai6r", tool_length_mm=0)
    r100 = robots.load("lai6r", tool_length_mm=100)
    assert r100.tool_length_m == pytest.approx(0.1)
    d = kinematics.fk(r100, np.zeros(6))[:3, 3] - kinematics.fk(r0, np.zeros(6))[:3, 3]
    np.testing.assert_allclose(d, [0.1, 0, 0], atol=1e-15)
    T = np.eye(4)
    T[:3, 3] = [0.01, 0.0, 0.05]
    rt = robots.load("lai6r", T_flange_tcp=T)
    assert rt.tool_length_m is None
    q = np.radians([10, -20, 30, 40, -50, 60])
    np.testing.assert_allclose(kinematics.fk(rt, q), kinematics.fk_flange(rt, q) @ T, atol=1e-15)
    sol = kinematics.ik(rt, kinematics.fk(rt, q))
    assert np.nanmin(np.abs((sol.q - q + np.pi) % (2 * np.pi) - np.pi).max(-1)) < 1e-9


def _write(tmp_path, text, name="r.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


LAI = (robots.DATA_DIR / "lai6r.toml").read_text()


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace('alpha_deg = 0.0\nsource = "paper Table 3, row 2/3"', 'alpha_deg = 0.0\nsorce = "x"', 1),
     r"dh\[1\]: unknown key\(s\) sorce"),
    (lambda s: s.replace("name = \"J2\"\nsign = 1", "name = \"J2\"\nsign = 2", 1), r"joints\[1\].sign: expected 1 or -1, got 2"),
    (lambda s: s.replace("min_deg = -120.0", "min_deg = 130.0", 1), r"joints\[1\].min_deg: min_deg 130.0 must be below max_deg 120.0"),
    (lambda s: s.replace("b_mm = 494.0", 'b_mm = "494"', 1), r"dh\[3\].b_mm: expected a finite number, got '494'"),
    (lambda s: s.replace('source = "paper Table 3, row 3/4"', 'source = ""', 1), r"dh\[2\].source: every group of numbers needs"),
    (lambda s: s.replace("[tool]\ndefault_length_mm = 10.0", "[tool]\nlength = 10.0", 1), r"tool: unknown key\(s\) length"),
    (lambda s: s.replace("max_vel_deg_s = 180.0", "max_vel_deg_s = -1.0", 1), r"joints\[0\].max_vel_deg_s: expected > 0, got -1.0"),
    (lambda s: s.replace("joints_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "joints_deg = [0.0, 0.0, 100.0, 0.0, 0.0, 0.0]"),
     r"home.joints_deg\[2\]: 100 deg is outside the limits of J3 \[-270, 90\]"),
    (lambda s: s + "\n[[dh]]\nb_mm = 0.0\ntheta_offset_deg = 0.0\na_mm = 0.0\nalpha_deg = 0.0\nsource = \"x\"\n", r"dh: expected 6 \[\[dh\]\] rows"),
    (lambda s: s.replace('[base]', 'base = 3\n[base_x]', 1), r"unknown key|expected a table"),
])
def test_loader_errors_name_file_key_value(tmp_path, edit, match):
    p = _write(tmp_path, edit(LAI))
    with pytest.raises(robots.RobotFileError, match=match) as exc:
        robots.load(p)
    assert str(p) in str(exc.value)


def test_unknown_robot_lists_library():
    with pytest.raises(robots.RobotFileError, match="not in the library.*lai6r"):
        robots.load("no_such_robot")
    with pytest.raises(robots.RobotFileError, match="not valid TOML"):
        robots.load(_write_tmp("x = [", "broken.toml"))


def _write_tmp(text, name):
    import tempfile
    from pathlib import Path
    d = Path(tempfile.mkdtemp())
    p = d / name
    p.write_text(text)
    return p


def test_spec_is_frozen():
    import dataclasses
    r = load("lai6r")
    with pytest.raises(ValueError, match="read-only"):
        r.chain.b[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.name = "x"


def test_load_reparses_a_changed_file(tmp_path):
    """The parse cache is keyed by path, mtime and size: an edited file is read again."""
    import os
    src = (robots.DATA_DIR / "lai6r.toml").read_text()
    p = tmp_path / "arm.toml"
    p.write_text(src)
    a = robots.load(p)
    assert robots.load(p) is a                    # unchanged file: the same immutable spec
    p.write_text(src.replace('title = "', 'title = "edited '))
    os.utime(p, ns=(1, 1))                        # a new mtime even within the clock's resolution
    b = robots.load(p)
    assert b is not a and b.title.startswith("edited ")
    assert robots.load(p, tool_length_mm=50).tool_length_m == 0.05 and b.tool_length_m != 0.05


def test_tooled_specs_are_kept_until_the_file_changes(tmp_path):
    """A tooled spec (a length or a transform) is made once per tool and file state; an edited
    file gives new ones; another tool another spec. names() is a fresh list each call."""
    import os
    src = (robots.DATA_DIR / "lai6r.toml").read_text()
    p = tmp_path / "arm.toml"
    p.write_text(src)
    T = np.eye(4)
    T[2, 3] = 0.12
    a, t = robots.load(p, tool_length_mm=50), robots.load(p, T_flange_tcp=T)
    assert robots.load(p, tool_length_mm=50) is a and robots.load(p, T_flange_tcp=T.copy()) is t
    assert robots.load(p, tool_length_mm=60) is not a and robots.load(p, tool_length_mm=60).tool_length_m == 0.06
    p.write_text(src.replace('title = "', 'title = "edited '))
    os.utime(p, ns=(2, 2))
    b = robots.load(p, tool_length_mm=50)
    assert b is not a and b.title.startswith("edited ") and b.tool_length_m == 0.05
    names = robots.names()
    names.append("x")
    assert "x" not in robots.names()


def test_cached_spec_is_read_only():
    r = robots.load("lai6r")
    with pytest.raises(TypeError):
        r.sources["robot"] = "x"
    with pytest.raises(ValueError):
        r.max_vel[0] = 1.0


# ----------------------------------------------------------------------------- [cartesian]
def _with_cartesian(text: str, body: str | None) -> str:
    """The robot file ``text`` with its [cartesian] table replaced by ``body`` (None: removed)."""
    import re
    pat = re.compile(r"^\[cartesian\]\n(?:.*\n)*?source = .*\n", re.M)
    assert len(pat.findall(text)) == 1, "expected exactly one [cartesian] table ending in its source line"
    return pat.sub("" if body is None else "[cartesian]\n" + body.strip("\n") + "\n", text)


CART_OK = """max_speed_mm_s = 1500.0
max_acc_mm_s2 = 2500.0
max_jerk_mm_s3 = 25000.0
max_rot_speed_deg_s = 180.0
source = "test values"
"""


def test_every_library_robot_has_cartesian_limits(robot):
    """Every library file has a [cartesian] table, read back in SI units, with its source."""
    import math
    import tomllib
    cart = robot.cartesian
    assert isinstance(cart, robots.CartesianLimits)
    raw = tomllib.loads(robot.path.read_text())["cartesian"]
    assert cart.max_speed == pytest.approx(raw["max_speed_mm_s"] / 1000.0, rel=1e-15)
    assert cart.max_acc == pytest.approx(raw["max_acc_mm_s2"] / 1000.0, rel=1e-15)
    assert cart.max_jerk == pytest.approx(raw["max_jerk_mm_s3"] / 1000.0, rel=1e-15)
    assert cart.max_rot_speed == pytest.approx(math.radians(raw["max_rot_speed_deg_s"]), rel=1e-15)
    for v in (cart.max_speed, cart.max_acc, cart.max_jerk, cart.max_rot_speed):
        assert math.isfinite(v) and v > 0
    assert cart.source.strip() and robot.sources["cartesian"] == cart.source
    # plausible for an industrial arm in SI: 0.1..10 m/s, 0.5..50 m/s^2, full acceleration within 1 s
    assert 0.1 <= cart.max_speed <= 10.0 and 0.5 <= cart.max_acc <= 50.0 and cart.max_jerk >= cart.max_acc


def test_cartesian_table_si_conversion(tmp_path):
    p = _write(tmp_path, _with_cartesian(LAI, CART_OK))
    cart = robots.load(p).cartesian
    assert cart == robots.CartesianLimits(max_speed=1.5, max_acc=2.5, max_jerk=25.0, max_rot_speed=np.pi, source="test values")
    assert robots.load(p).sources["cartesian"] == "test values"


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace("max_speed_mm_s = 1500.0", "max_speed_mm_s = 0.0"), r"cartesian\.max_speed_mm_s: expected > 0, got 0\.0"),
    (lambda s: s.replace("max_acc_mm_s2 = 2500.0", "max_acc_mm_s2 = -2500.0"), r"cartesian\.max_acc_mm_s2: expected > 0, got -2500\.0"),
    (lambda s: s.replace("max_jerk_mm_s3 = 25000.0", "max_jerk_mm_s3 = nan"), r"cartesian\.max_jerk_mm_s3: expected a finite number, got nan"),
    (lambda s: s.replace("max_jerk_mm_s3 = 25000.0", 'max_jerk_mm_s3 = "nan"'), r"cartesian\.max_jerk_mm_s3: expected a finite number, got 'nan'"),
    (lambda s: s.replace("max_rot_speed_deg_s = 180.0", "max_rot_speed_deg_s = inf"), r"cartesian\.max_rot_speed_deg_s: expected a finite number, got inf"),
    (lambda s: s.replace("max_rot_speed_deg_s = 180.0", "max_rot_speed_deg_s = true"), r"cartesian\.max_rot_speed_deg_s: expected a finite number, got True"),
    (lambda s: s + "max_speed = 2.0\n", r"cartesian: unknown key\(s\) max_speed \(allowed: "),
    (lambda s: s.replace('source = "test values"\n', ""), r"cartesian: missing key\(s\) source"),
    (lambda s: s.replace('source = "test values"', 'source = "  "'), r"cartesian\.source: every group of numbers needs a non-empty source"),
    (lambda s: s.replace("max_acc_mm_s2 = 2500.0\n", ""), r"cartesian: missing key\(s\) max_acc_mm_s2"),
])
def test_cartesian_errors_name_file_key_value(tmp_path, edit, match):
    p = _write(tmp_path, _with_cartesian(LAI, edit(CART_OK)))
    with pytest.raises(robots.RobotFileError, match=match) as exc:
        robots.load(p)
    assert str(p) in str(exc.value)


def test_cartesian_must_be_a_table(tmp_path):
    p = _write(tmp_path, _with_cartesian(LAI, None).replace('title = "', 'cartesian = 2000.0\ntitle = "', 1))
    with pytest.raises(robots.RobotFileError, match=r"cartesian: expected a table, got float"):
        robots.load(p)


def test_file_without_cartesian_loads_with_none(tmp_path):
    """The table is optional for user files: no table -> cartesian is None (MOVL cannot be timed)."""
    p = _write(tmp_path, _with_cartesian(LAI, None))
    r = robots.load(p)
    assert r.cartesian is None and "cartesian" not in r.sources
    assert r.with_tool(tool_length_mm=50).cartesian is None


@pytest.mark.parametrize("name", sorted(REQUIRED))
def test_another_tool_keeps_cartesian(name):
    base = robots.load(name)
    T = np.eye(4)
    T[:3, 3] = [0.01, 0.0, 0.2]
    for r in (robots.load(name, tool_length_mm=123.0), robots.load(name, T_flange_tcp=T),
              base.with_tool(tool_length_mm=5.0)):
        assert r.cartesian == base.cartesian and r.cartesian is not None
        assert r.sources["cartesian"] == base.sources["cartesian"]


def test_cartesian_limits_are_frozen_and_exported():
    import dataclasses
    assert "CartesianLimits" in robots.__all__
    with pytest.raises(dataclasses.FrozenInstanceError):
        robots.load("lai6r").cartesian.max_speed = 1.0
