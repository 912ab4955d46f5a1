"""The routes that answer their views as a JSONResponse themselves (skipping FastAPI's
jsonable_encoder: planner/service/routes/robots.py): the views are plain JSON data, and each
HTTP body is byte for byte what FastAPI's own path (jsonable_encoder, then its JSONResponse)
makes of the same view."""

from __future__ import annotations

import enum
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fastapi")
from fastapi.encoders import jsonable_encoder  # noqa: E402
from fastapi.testclient import TestClient  # noqa: E402

import kinematics  # noqa: E402
import robots  # noqa: E402
from kinematics.transforms import matrix_to_quat  # noqa: E402
from planner import views  # noqa: E402
from planner.service import create_app  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
JOB = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())


def plain(x, where="answer") -> None:
    """``x`` is made of dicts with str keys, lists, str, int, float, bool and None only (exact
    types: no tuples, numpy scalars or float subclasses, which the encoder would change; a
    StrEnum is a str whose JSON text is its value either way)."""
    t = type(x)
    if t is dict:
        for k, v in x.items():
            assert type(k) is str, f"{where}: key {k!r}"
            plain(v, f"{where}.{k}")
    elif t is list:
        for i, v in enumerate(x):
            plain(v, f"{where}[{i}]")
    elif isinstance(x, enum.StrEnum):
        assert str.__str__(x) == x.value, f"{where}: {x!r}"
    else:
        assert t in (str, int, float, bool, type(None)), f"{where}: {t.__name__} {x!r}"


def fastapi_body(view) -> bytes:
    """What FastAPI sends for a route returning ``view`` (no response model): the encoder, then
    Starlette's JSONResponse rendering."""
    return json.dumps(jsonable_encoder(view), ensure_ascii=False, allow_nan=False, indent=None,
                      separators=(",", ":")).encode("utf-8")


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(tmp_path_factory.mktemp("j") / "d")) as c:
        yield c


@pytest.mark.parametrize("name", ["lai6r", "ur5e", "kuka_kr6_r700_sixx"])
def test_ik_fk_robot_bodies_are_fastapis_bytes(client, name):
    robot = robots.load(name)
    rng = np.random.default_rng(5)
    for q in rng.uniform(robot.lower, robot.upper, (6, 6)):
        T = kinematics.fk(robot, q)
        body = {"robot": name, "xyz_mm": (T[:3, 3] * 1e3).tolist(), "quat_wxyz": matrix_to_quat(T[:3, :3]).tolist()}
        for extra in ({}, {"all_branches": True}, {"tool_mm": 42.0, "q_ref_deg": [10, 0, 0, 20, 0, 0]}):
            r = client.post("/v1/ik", json=body | extra)
            assert r.status_code == 200, r.text
            tooled = robot if "tool_mm" not in extra else robots.load(name, tool_length_mm=42.0)
            Tq = views.target_matrix(body["xyz_mm"], quat_wxyz=body["quat_wxyz"])
            ref = None if "q_ref_deg" not in extra else extra["q_ref_deg"]
            view = views.mark_collisions(views.ik_view(tooled, Tq, ref, all_branches=bool(extra.get("all_branches"))), None)
            plain(view)
            assert r.content == fastapi_body(view)
        r = client.post("/v1/fk", json={"robot": name, "joints_deg": np.degrees(q).tolist()})
        view = views.fk_view(robot, np.degrees(q).tolist())
        plain(view)
        assert r.status_code == 200 and r.content == fastapi_body(view)
    r = client.get(f"/v1/robots/{name}")
    view = views.robot_view(robot)
    plain(view)
    assert r.status_code == 200 and r.content == fastapi_body(view)


def test_cell_and_compare_bodies_are_fastapis_bytes(client):
    from planner.service import work
    from planner.service.models import CellRequest
    obstacles = [{"name": "post", "shape": "box", "size_mm": [100, 100, 600], "xyz_mm": [400, 300, 300]}]
    req = {"robot": "lai6r", "obstacles": obstacles}
    r = client.post("/v1/cell", json=req)
    assert r.status_code == 200, r.text
    view = views.cell_view(robots.load("lai6r"), **CellRequest.model_validate(req).cell_fields())
    plain(view)
    assert r.content == fastapi_body(view)
    r = client.post("/v1/compare-weights", json={"job": JOB, "profiles": ["paper", "uniform"]})
    assert r.status_code == 200, r.text
    view = work.compare_job(JOB, ["paper", "uniform"])
    plain(view)
    assert r.content == fastapi_body(view)
