"""The robot file's ``[collision]`` table: each bad entry is refused with its key named."""

import numpy as np
import pytest

import robots
from robots import RobotFileError

LAI = (robots.DATA_DIR / "lai6r.toml").read_text()
TABLE = LAI[LAI.index("[collision]"):]


def _load(tmp_path, table: str, files: dict | None = None):
    for name, text in (files or {}).items():
        (tmp_path / name).write_text(text)
    p = tmp_path / "my_arm.toml"
    p.write_text(LAI[:LAI.index("[collision]")].replace('name = "lai6r"', 'name = "my_arm"', 1) + table)
    return robots.load(p)


def _refused(tmp_path, table, key, *words, files=None):
    with pytest.raises(RobotFileError) as e:
        _load(tmp_path, table, files)
    msg = str(e.value)
    assert key in msg, msg
    for w in words:
        assert w in msg, msg


def test_the_library_table_loads_in_metres(tmp_path):
    r = _load(tmp_path, TABLE)
    np.testing.assert_allclose(r.collision.radius_m, [0.12, 0.1, 0.06, 0.045, 0.04, 0.04, 0.035])
    assert r.collision.allowed == frozenset() and dict(r.collision.meshes) == {}


def test_a_radius_count_other_than_seven_is_refused(tmp_path):
    _refused(tmp_path, TABLE.replace("radius_mm = [120.0, ", "radius_mm = ["), "collision.radius_mm", "7")


@pytest.mark.parametrize("bad", ["0.0", "-5.0"])
def test_a_radius_not_above_zero_is_refused(tmp_path, bad):
    _refused(tmp_path, TABLE.replace("60.0, 45.0", f"{bad}, 45.0", 1), "collision.radius_mm[2]", "link2", "> 0")


def test_an_unknown_link_in_allowed_contacts_is_refused(tmp_path):
    _refused(tmp_path, TABLE + 'allowed_contacts = [["link2", "link4"], ["link3", "elbow"]]\n',
             "collision.allowed_contacts[1]", "'elbow'")


def test_a_link_with_itself_is_refused(tmp_path):
    _refused(tmp_path, TABLE + 'allowed_contacts = [["link3", "link3"]]\n', "collision.allowed_contacts[0]",
             "itself", "'link3'")


def test_allowed_contacts_are_kept_sorted(tmp_path):
    r = _load(tmp_path, TABLE + 'allowed_contacts = [["link4", "link2"], ["tool", "link3"]]\n')
    assert r.collision.allowed == frozenset({("link2", "link4"), ("link3", "tool")})


def test_a_missing_mesh_file_is_refused(tmp_path):
    _refused(tmp_path, TABLE + '\n[collision.meshes]\nlink2 = { file = "meshes/upper_arm.stl", scale = 0.001 }\n',
             "collision.meshes.link2.file", "upper_arm.stl", "does not exist")


def test_a_mesh_of_an_unknown_link_is_refused(tmp_path):
    _refused(tmp_path, TABLE + '\n[collision.meshes]\nforearm = "arm.stl"\n', "collision.meshes.forearm", "unknown link",
             files={"arm.stl": "solid x\nendsolid x\n"})


def test_a_mesh_path_is_relative_to_the_robot_file(tmp_path):
    r = _load(tmp_path, TABLE + '\n[collision.meshes]\nlink2 = { file = "arm.stl", scale = 0.001 }\n',
              files={"arm.stl": "solid x\nendsolid x\n"})
    path, scale = r.collision.meshes["link2"]
    assert path == (tmp_path / "arm.stl").resolve() and scale == 0.001
