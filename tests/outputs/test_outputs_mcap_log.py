"""MCAP log of a trajectory: read back with the mcap reader, every message equals the trajectory
(joints) and forward kinematics (TCP, every link frame, the travelled path); times start at the
given wall-clock start; the programmed lines, the URDF topic, metadata and attachment are there;
every message validates against its schema, and the Foxglove schema files are Foxglove's; a
failing write leaves nothing behind."""

import dataclasses
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kinematics
from conftest import NUMPY_TRIG_IS_LIBM
from kinematics.transforms import quat_to_matrix
from planner.job import load_job
from planner.pipeline import run_selection, time_selection
from planner.outputs.mcap_log import (CHANNELS, FRAME_NAMES, FRAME_PARENTS, LINE_LIST, LINE_STRIP, PROGRAMMED_RGBA,
                                      SCHEMA_FILES, TRAVELLED_RGBA, iso_utc, load_schema, mcap_plan_summary,
                                      write_mcap)
from planner.outputs.mcap_read import read_mcap

ROOT = Path(__file__).resolve().parents[2]
SCHEMA_DIR = ROOT / "planner" / "outputs" / "schemas"
SAMPLED = ("/joint_states", "/tf", "/tcp")                  # one message per sample
ONCE = ("/waypoints", "/tcp_path", "/robot_description")    # one message, at the start time
START_NS = 1_767_225_600_123_456_789                        # 2026-01-01T00:00:00.123456789Z

#: sha256 of planner/outputs/schemas/foxglove.*.json as copied from foxglove/foxglove-sdk
#: schemas/jsonschema/ at commit ca8a1ced73b2737d03e2e3f282b57359a1a4cb72 (planner/outputs/schemas/README.md)
FOXGLOVE_SCHEMA_SHA256 = {
    "foxglove.FrameTransforms.json": "95a598789fd7e5a588448cd527fce6a90830a64613ed0daa514a954f7c597099",
    "foxglove.PoseInFrame.json": "608bb6dfe9fc59cd285b71756304b9ed27a412f9612031d88e81b9821d213d42",
    "foxglove.PosesInFrame.json": "84cdef3a262e2d9749c945f85632e5008f4ecc0215a78d9cf3502ae1809a83eb",
    "foxglove.SceneUpdate.json": "d06db9b671fee79f44bade5853a76e4ac3dce1902b6f619a241c802b7d06d138",
}
FOXGLOVE_SCHEMAS = [n for n in SCHEMA_FILES if n.startswith("foxglove.")]


@pytest.fixture(scope="module")
def paper():
    rep = run_selection(load_job("experiments/jobs/paper_box.toml"), "paper")
    return rep, time_selection(rep, "ptp")


def programmed_lines(rep):
    """Stand-in programmed linear moves: target to target, (p0, p1) in base, m."""
    p = rep.T_base_tcp[:, :3, 3]
    return [(p[i], p[i + 1]) for i in range(len(p) - 1)]


@pytest.fixture(scope="module")
def log(paper, tmp_path_factory):
    rep, tr = paper
    path = tmp_path_factory.mktemp("mcap") / "trajectory.mcap"
    summary = mcap_plan_summary(rep.robot, tr, extra={"cycle_time_s": tr.duration, "profile": rep.profile.name})
    write_mcap(path, rep.robot, tr, job=rep.job.model_dump(mode="json"), T_targets=rep.T_base_tcp, summary=summary,
               start_time_ns=START_NS, tcp_lines=programmed_lines(rep))
    return read_mcap(path)


def _T(pose):
    """A foxglove Pose / FrameTransform (position or translation, orientation or rotation) as 4x4."""
    p = pose.get("position", pose.get("translation"))
    r = pose.get("orientation", pose.get("rotation"))
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix([r["w"], r["x"], r["y"], r["z"]])
    T[:3, 3] = [p["x"], p["y"], p["z"]]
    return T


def _ns(stamp):
    return stamp["sec"] * 1_000_000_000 + stamp["nsec"]


def _xyz(points):
    return np.array([[p["x"], p["y"], p["z"]] for p in points])


def test_channels_schemas_and_times(paper, log):
    _, tr = paper
    M = len(tr.t)
    ns = START_NS + np.rint(tr.t * 1e9).astype(np.int64)
    assert set(log["messages"]) == set(CHANNELS) - {"/cell"}      # no cell in the paper job (tests/outputs/test_mcap_cell.py)
    for topic, name in CHANNELS.items():
        if topic not in log["messages"]:
            continue
        sch = log["schemas"][topic]
        assert sch["name"] == name and sch["encoding"] == "jsonschema"
        assert json.loads(sch["data"]) == load_schema(name) and load_schema(name)["title"] == name
        assert log["message_encodings"][topic] == "json"
    for topic in SAMPLED:
        lt = np.array(log["log_times"][topic])
        assert len(log["messages"][topic]) == M
        assert lt.dtype.kind == "i" and np.all(np.diff(lt) > 0)
        np.testing.assert_array_equal(lt, ns)
        np.testing.assert_array_equal(log["publish_times"][topic], ns)
    assert ns[0] == START_NS
    for topic in ONCE:
        assert log["log_times"][topic] == log["publish_times"][topic] == [START_NS], topic
    # the message timestamps carry the same time
    for topic in ("/joint_states", "/tcp"):
        assert [_ns(m["timestamp"]) for m in log["messages"][topic]] == ns.tolist()
    for m, t in zip(log["messages"]["/tf"], ns):
        assert all(_ns(x["timestamp"]) == t for x in m["transforms"])
    assert _ns(log["messages"]["/waypoints"][0]["timestamp"]) == START_NS
    assert _ns(log["messages"]["/tcp_path"][0]["entities"][0]["timestamp"]) == START_NS


def test_default_start_time_is_the_epoch(paper, tmp_path):
    rep, tr = paper
    write_mcap(tmp_path / "a.mcap", rep.robot, tr)
    log = read_mcap(tmp_path / "a.mcap")
    ns = np.rint(tr.t * 1e9).astype(np.int64)
    np.testing.assert_array_equal(log["log_times"]["/tf"], ns)
    assert log["log_times"]["/tcp_path"] == [0] and log["attachments"]["robot.urdf"]["log_time"] == 0
    assert "/waypoints" not in log["messages"]          # no job, no targets
    plan = json.loads(log["metadata"]["plan"]["json"])
    assert plan["start_time_ns"] == 0 and plan["start_time"] == "1970-01-01T00:00:00.000000000Z"


def test_joint_states_equal_the_trajectory(paper, log):
    rep, tr = paper
    msgs = log["messages"]["/joint_states"]
    assert all(m["name"] == list(rep.robot.joint_names) for m in msgs)
    np.testing.assert_allclose([m["position"] for m in msgs], tr.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose([m["velocity"] for m in msgs], tr.qd, rtol=0, atol=1e-12)


def test_tcp_and_tf_equal_forward_kinematics(paper, log):
    rep, tr = paper
    T_tcp = kinematics.fk(rep.robot, tr.q)
    got = np.array([_T(m["pose"]) for m in log["messages"]["/tcp"]])
    assert all(m["frame_id"] == "base" for m in log["messages"]["/tcp"])
    np.testing.assert_allclose(got, T_tcp, rtol=0, atol=1e-9)

    from kinematics.pinocchio_model import urdf_link_frames
    F = urdf_link_frames(rep.robot, tr.q)
    np.testing.assert_allclose(F[:, -1], T_tcp, atol=1e-12)
    for i, m in enumerate(log["messages"]["/tf"]):
        tfs = m["transforms"]
        assert [x["parent_frame_id"] for x in tfs] == list(FRAME_PARENTS)
        assert [x["child_frame_id"] for x in tfs] == list(FRAME_NAMES)
        T = np.eye(4)
        chain = []
        for x in tfs:                     # each relative to the previous frame: compose down the chain
            T = T @ _T(x)
            chain.append(T)
        np.testing.assert_allclose(chain, F[i], rtol=0, atol=1e-9)


def test_waypoints_are_the_targets(paper, log):
    rep, _ = paper
    (m,) = log["messages"]["/waypoints"]
    assert m["frame_id"] == "base"
    np.testing.assert_allclose([_T(p) for p in m["poses"]], rep.T_base_tcp, rtol=0, atol=1e-12)


def test_tcp_path_has_the_programmed_lines_and_the_travelled_path(paper, log):
    rep, tr = paper
    (update,) = log["messages"]["/tcp_path"]
    assert update["deletions"] == []
    (entity,) = update["entities"]
    assert entity["frame_id"] == "base" and entity["frame_locked"] is True
    assert entity["lifetime"] == {"sec": 0, "nsec": 0}          # stays for the whole replay
    programmed, travelled = entity["lines"]
    # the given lines, exactly (JSON carries the shortest round-trip repr of each double)
    assert programmed["type"] == LINE_LIST
    np.testing.assert_array_equal(_xyz(programmed["points"]).reshape(-1, 2, 3), np.array(programmed_lines(rep)))
    # the travelled path is forward kinematics of every sample
    assert travelled["type"] == LINE_STRIP
    np.testing.assert_allclose(_xyz(travelled["points"]), kinematics.fk(rep.robot, tr.q)[:, :3, 3], rtol=0, atol=1e-12)
    colours = [tuple(p["color"][k] for k in "rgba") for p in (programmed, travelled)]
    assert colours == [PROGRAMMED_RGBA, TRAVELLED_RGBA] and colours[0] != colours[1]
    for p in (programmed, travelled):      # identity pose: the points are in base
        assert _T(p["pose"]).tolist() == np.eye(4).tolist() and p["scale_invariant"] and p["thickness"] > 0


def test_tcp_path_without_lines_has_the_travelled_path_only(paper, tmp_path):
    rep, tr = paper
    write_mcap(tmp_path / "a.mcap", rep.robot, tr, tcp_lines=[])
    (update,) = read_mcap(tmp_path / "a.mcap")["messages"]["/tcp_path"]
    (travelled,) = update["entities"][0]["lines"]
    assert travelled["type"] == LINE_STRIP and len(travelled["points"]) == len(tr.t)


def test_robot_description_is_the_urdf(paper, log):
    """What Foxglove's 3D panel loads: ``{"data": <URDF>}`` on ``/robot_description``, whose
    link names are the child frames of ``/tf``."""
    import pinocchio
    from kinematics.pinocchio_model import urdf
    rep, _ = paper
    (m,) = log["messages"]["/robot_description"]
    assert log["schemas"]["/robot_description"]["name"] == "std_msgs/String" and set(m) == {"data"}
    from planner.cell import urdf_collision
    tool = rep.job.tool          # the URDF carries the arm's collision shapes and the job's tool
    want = urdf(rep.robot, collision=urdf_collision(rep.robot, tool.radius_mm, tool.mesh, tool.mesh_scale))
    assert m["data"] == want == log["attachments"]["robot.urdf"]["data"].decode()
    assert m["data"].count("<collision ") > 0
    model = pinocchio.buildModelFromXML(m["data"])
    links = {f.name for f in model.frames if f.type == pinocchio.FrameType.BODY}
    assert set(FRAME_NAMES) <= links | {"tcp"} and model.existFrame("tcp")
    assert "package://" not in m["data"] and "<mesh" not in m["data"]     # nothing for the viewer to fetch


def test_metadata_and_urdf_attachment(paper, log):
    import pinocchio
    rep, tr = paper
    assert json.loads(log["metadata"]["job"]["json"]) == rep.job.model_dump(mode="json")
    plan = json.loads(log["metadata"]["plan"]["json"])
    assert plan["cycle_time_s"] == tr.duration and plan["profile"] == rep.profile.name
    assert plan["samples"] == len(tr.t) and plan["joint_names"] == list(rep.robot.joint_names)
    assert plan["start_time_ns"] == START_NS and plan["start_time"] == "2026-01-01T00:00:00.123456789Z"
    att = log["attachments"]["robot.urdf"]
    assert att["media_type"] == "application/xml" and att["log_time"] == att["create_time"] == START_NS
    model = pinocchio.buildModelFromXML(att["data"].decode())
    assert model.nq == 6 and model.existFrame("tcp")


def test_iso_utc():
    from datetime import datetime, timezone
    assert iso_utc(0) == "1970-01-01T00:00:00.000000000Z"
    assert iso_utc(1_700_000_000_000_000_001) == "2023-11-14T22:13:20.000000001Z"
    ns = 1_767_225_600_987_654_321
    assert datetime.fromisoformat(iso_utc(ns)[:26] + "+00:00") == datetime.fromtimestamp(ns // 1000 / 1e6, timezone.utc)


# --- every message against its schema ---------------------------------------------------------------


def test_every_message_validates_against_its_schema(log):
    """Each message of each channel against the schema its channel names (the Foxglove ones are
    Foxglove's, see the tests below), with a JSON Schema validator in Python."""
    jsonschema_rs = pytest.importorskip("jsonschema_rs", reason="jsonschema-rs (a test dependency) is missing")
    n = 0
    for topic, msgs in log["messages"].items():
        schema = json.loads(log["schemas"][topic]["data"])
        jsonschema_rs.meta.validate(schema)           # the schema itself is a valid JSON Schema
        v = jsonschema_rs.validator_for(schema)
        for i, m in enumerate(msgs):
            errors = [e.message for e in v.iter_errors(m)]
            assert not errors, f"{topic}[{i}]: {errors[:3]}"
            n += 1
    assert n == sum(len(m) for m in log["messages"].values()) > 3 * 1000


def test_a_wrong_message_fails_the_validation(log):
    """The validation has teeth: Foxglove's schemas refuse what Foxglove would misread."""
    jsonschema_rs = pytest.importorskip("jsonschema_rs")
    tf = json.loads(json.dumps(log["messages"]["/tf"][0]))
    tf["transforms"][0]["timestamp"]["nsec"] = 1_000_000_000
    assert not jsonschema_rs.is_valid(load_schema("foxglove.FrameTransforms"), tf)
    path = json.loads(json.dumps(log["messages"]["/tcp_path"][0]))
    path["entities"][0]["lines"][0]["type"] = 7
    assert not jsonschema_rs.is_valid(load_schema("foxglove.SceneUpdate"), path)
    del path["entities"][0]["lines"][0]["type"]
    assert not jsonschema_rs.is_valid(load_schema("foxglove.SceneUpdate"), path)


def test_foxglove_schema_files_are_the_copied_ones():
    """The copies are byte for byte what planner/outputs/schemas/README.md says was copied."""
    assert sorted(FOXGLOVE_SCHEMA_SHA256) == sorted(SCHEMA_FILES[n] for n in FOXGLOVE_SCHEMAS)
    for fname, digest in FOXGLOVE_SCHEMA_SHA256.items():
        assert hashlib.sha256((SCHEMA_DIR / fname).read_bytes()).hexdigest() == digest, fname
        assert digest in (SCHEMA_DIR / "README.md").read_text()
    for name in FOXGLOVE_SCHEMAS:
        assert load_schema(name)["$comment"] == "Generated by https://github.com/foxglove/foxglove-sdk"


def _strip_text(x):
    """A JSON schema without its prose (``description``, ``$comment``)."""
    if isinstance(x, dict):
        return {k: _strip_text(v) for k, v in x.items() if k not in ("description", "$comment")}
    if isinstance(x, list):
        return [_strip_text(v) for v in x]
    return x


def test_foxglove_schema_files_equal_npm_foxglove_schemas():
    """An independent copy: npm ``@foxglove/schemas`` (``require('@foxglove/schemas/jsonschema')``),
    read with node. Skips without node or the package (``npm install --prefix DIR
    @foxglove/schemas@2`` and run with ``NODE_PATH=DIR/node_modules``)."""
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    names = [n.removeprefix("foxglove.") for n in FOXGLOVE_SCHEMAS]
    script = ("let js; try { js = require('@foxglove/schemas/jsonschema'); } catch (e) { process.exit(3); }"
              f"process.stdout.write(JSON.stringify(Object.fromEntries({json.dumps(names)}.map(n => [n, js[n]]))));")
    res = subprocess.run([node, "-e", script], capture_output=True, text=True, timeout=60, cwd=ROOT, env=os.environ)
    if res.returncode == 3:
        pytest.skip("npm @foxglove/schemas is not installed (npm install --prefix DIR @foxglove/schemas@2; NODE_PATH=DIR/node_modules)")
    assert res.returncode == 0, res.stderr
    npm = json.loads(res.stdout)
    for name in FOXGLOVE_SCHEMAS:
        assert _strip_text(npm[name.removeprefix("foxglove.")]) == _strip_text(load_schema(name)), name


def _check_against_proto(js: dict, desc, where: str) -> None:
    """Walk JSON schema ``js`` against protobuf message descriptor ``desc``: the same fields, of
    corresponding types (Foxglove's mapping: time/duration for Timestamp/Duration, enums as
    integer ``oneOf`` consts, bytes as base64 strings)."""
    from google.protobuf.descriptor import FieldDescriptor as FD
    scalar = {FD.TYPE_DOUBLE: "number", FD.TYPE_FLOAT: "number", FD.TYPE_STRING: "string",
              FD.TYPE_BYTES: "string", FD.TYPE_BOOL: "boolean", FD.TYPE_UINT32: "integer",
              FD.TYPE_INT32: "integer", FD.TYPE_FIXED32: "integer", FD.TYPE_UINT64: "integer",
              FD.TYPE_INT64: "integer"}
    assert js["type"] == "object", where
    props = js["properties"]
    assert set(props) == {f.name for f in desc.fields}, where
    for f in desc.fields:
        p, at = props[f.name], f"{where}.{f.name}"
        repeated = f.is_repeated if hasattr(f, "is_repeated") else f.label == FD.LABEL_REPEATED
        if repeated:
            assert p["type"] == "array", at
            p = p["items"]
        if f.type == FD.TYPE_MESSAGE:
            full = f.message_type.full_name
            if full in ("google.protobuf.Timestamp", "google.protobuf.Duration"):
                assert p["title"] == ("time" if full.endswith("Timestamp") else "duration"), at
                assert set(p["properties"]) == {"sec", "nsec"}, at
            else:
                assert p["title"] == full, at
                _check_against_proto(p, f.message_type, at)
        elif f.type == FD.TYPE_ENUM:
            assert {o["const"] for o in p["oneOf"]} == {v.number for v in f.enum_type.values}, at
        else:
            assert p["type"] == scalar[f.type], at
            if f.type == FD.TYPE_BYTES:
                assert p.get("contentEncoding") == "base64", at


def test_foxglove_schema_files_match_foxglove_protobuf_schemas():
    """A second independent source, from PyPI: Foxglove's protobuf definitions of the same
    messages (``foxglove-schemas-protobuf``). Skips when that test dependency is missing."""
    import importlib
    pytest.importorskip("foxglove_schemas_protobuf", reason="foxglove-schemas-protobuf is not installed")
    for name in FOXGLOVE_SCHEMAS:
        short = name.removeprefix("foxglove.")
        msg = getattr(importlib.import_module(f"foxglove_schemas_protobuf.{short}_pb2"), short)
        assert msg.DESCRIPTOR.full_name == name == load_schema(name)["title"]
        _check_against_proto(load_schema(name), msg.DESCRIPTOR, name)


# --- failures -------------------------------------------------------------------------------------


def test_failed_write_leaves_nothing_and_keeps_the_old_file(paper, tmp_path, monkeypatch):
    rep, tr = paper
    path = tmp_path / "trajectory.mcap"
    with pytest.raises(TypeError):                     # not JSON: fails after the messages are written
        write_mcap(path, rep.robot, tr, job=rep.job.model_dump(mode="json"), summary={"bad": object()})
    assert list(tmp_path.iterdir()) == []

    path.write_bytes(b"old")
    from planner.outputs.mcap_batch import BatchWriter
    real, calls = BatchWriter.add_messages, []

    def failing(self, *a, **k):                        # an error in the middle of the messages (the second block)
        calls.append(1)
        if len(calls) > 1:
            raise RuntimeError("disk full")
        return real(self, *a, **k)
    monkeypatch.setattr(BatchWriter, "add_messages", failing)
    with pytest.raises(RuntimeError, match="disk full"):
        write_mcap(path, rep.robot, tr, job=rep.job.model_dump(mode="json"))
    assert [p.name for p in tmp_path.iterdir()] == ["trajectory.mcap"] and path.read_bytes() == b"old"


def test_bad_trajectories_are_refused(paper, tmp_path):
    rep, tr = paper
    q = tr.q.copy()
    q[5, 2] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        write_mcap(tmp_path / "a.mcap", rep.robot, dataclasses.replace(tr, q=q))
    t = tr.t.copy()
    t[3] = t[2]
    with pytest.raises(ValueError, match="strictly increasing"):
        write_mcap(tmp_path / "a.mcap", rep.robot, dataclasses.replace(tr, t=t))
    with pytest.raises(ValueError, match="T_targets"):
        write_mcap(tmp_path / "a.mcap", rep.robot, tr, T_targets=np.eye(4))
    assert list(tmp_path.iterdir()) == []


def test_bad_start_times_and_lines_are_refused(paper, tmp_path):
    rep, tr = paper
    a = tmp_path / "a.mcap"
    for bad, exc, match in ((-1, ValueError, r"start_time_ns = -1 is outside \[0, "),
                            (2**63, ValueError, "outside"),
                            (2**63 - 10, ValueError, "exceeds"),          # the last sample would overflow
                            (1.7e18, TypeError, "must be an integer"),
                            (True, TypeError, "must be an integer"),
                            ("1700000000", TypeError, "must be an integer")):
        with pytest.raises(exc, match=match):
            write_mcap(a, rep.robot, tr, start_time_ns=bad)
    write_mcap(a, rep.robot, tr, start_time_ns=np.int64(5))                # numpy integers are integers
    assert read_mcap(a)["log_times"]["/tf"][0] == 5
    a.unlink()
    p = np.zeros(3)
    with pytest.raises(ValueError, match=r"tcp_lines\[1\] must be a pair"):
        write_mcap(a, rep.robot, tr, tcp_lines=[(p, p + 1), (p, p, p)])
    with pytest.raises(ValueError, match=r"tcp_lines\[0\] must be a pair .* shape \(2, 2\)"):
        write_mcap(a, rep.robot, tr, tcp_lines=[(p[:2], p[:2])])
    with pytest.raises(ValueError, match=r"tcp_lines\[0\] has non-finite"):
        write_mcap(a, rep.robot, tr, tcp_lines=[(p, p + np.nan)])
    assert list(tmp_path.iterdir()) == []


# --- the paper job's log, byte for byte --------------------------------------------------------------

#: sha256 of the paper job's ``trajectory.mcap`` (:func:`planner.outputs.files.write_outputs` of
#: ``plan(experiments/jobs/paper_box.toml)`` with ``created_ns = START_NS``), as written at commit
#: 5bd1456 (before issue 13 split planner/record.py into planner/outputs/). The same in every run
#: (the plan and the writer are deterministic); it moves with any change of the plan, of the
#: writer, or of the zstd compressor (the ``zstandard`` package): confirm such a change is meant
#: (compare the two files decoded, e.g. with read_mcap) before updating it.
#: Issue 16: the URDF carries the collision shapes (decoded: only /robot_description and the
#: robot.urdf attachment differ from the log without them).
PAPER_LOG_SHA256 = "c035d3ef7f471c5bc8c101932db010ff35cc8d6ef472b9ee3bdb1b94dd76093c"


#: numpy's dispatch targets with its own SIMD arctan2 and arccos (x86-64 AVX-512, numpy 1.x and
#: 2.x names), whose floats are an ulp off the C library's: the recorded log is the plan with
#: libm's (conftest.NUMPY_TRIG_IS_LIBM), so on such a CPU it is written with them turned off
NUMPY_SIMD_TRIG = "X86_V4 AVX512_ICL AVX512_SPR AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL"

_WRITE_PAPER_LOG = """
import dataclasses, sys
from kinematics.accel import numpy_trig_is_libm
from planner.job import load_job
from planner.outputs.files import write_outputs
from planner.pipeline import plan
print("libm" if numpy_trig_is_libm() else "simd")
p = dataclasses.replace(plan(load_job("experiments/jobs/paper_box.toml")), created_ns=int(sys.argv[2]))
write_outputs(p, sys.argv[1], png=False, csv=False)
"""


def test_the_paper_jobs_log_is_byte_for_byte_the_recorded_one(tmp_path):
    """The log as recorded, written in a process whose numpy computes with libm's trigonometry
    (this one, or a child with numpy's SIMD arctan2 and arccos turned off where this CPU has them)."""
    env = dict(os.environ)
    if not NUMPY_TRIG_IS_LIBM:
        env["NPY_DISABLE_CPU_FEATURES"] = NUMPY_SIMD_TRIG
    res = subprocess.run([sys.executable, "-c", _WRITE_PAPER_LOG, str(tmp_path / "out"), str(START_NS)], cwd=ROOT,
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    if res.stdout.split()[0] != "libm":
        pytest.skip("numpy's SIMD trigonometry could not be turned off (NPY_DISABLE_CPU_FEATURES) on this CPU")
    data = (tmp_path / "out" / "trajectory.mcap").read_bytes()
    assert hashlib.sha256(data).hexdigest() == PAPER_LOG_SHA256, len(data)


def test_importing_the_writer_is_cheap():
    """planner.outputs.mcap_log loads numpy and the kinematics, not the solvers (pinocchio,
    casadi, toppra, ruckig) nor the mcap library (imported when a file is written)."""
    code = ("import sys, planner.outputs.mcap_log, planner.outputs.mcap_read, planner.outputs.fixed_json; "
            "print(sorted(m for m in ('pinocchio', 'casadi', 'toppra', 'ruckig', 'mcap', 'planner.job', 'planner.outputs.report') "
            "if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


def test_tcp_path_json_is_json_dumps_of_the_update():
    """The /tcp_path message's text written with its points laid straight in
    (mcap_log.tcp_path_json) is json.dumps of the plain SceneUpdate, for any numbers."""
    from planner.outputs.mcap_log import tcp_path_json, tcp_path_update
    rng = np.random.default_rng(7)
    for M, L in ((0, 0), (1, 0), (5, 2), (3000, 17)):
        xyz = rng.normal(size=(M, 3)) * 10.0 ** rng.integers(-8, 4, size=(M, 3))
        if M:
            xyz[0] = [-0.0, 0.0, 1e-300]
        lines = rng.normal(size=(L, 2, 3))
        assert tcp_path_json(123_456_789_012, lines, xyz) == json.dumps(tcp_path_update(123_456_789_012, lines, xyz))


def test_frame_rows_in_blocks_are_one_batched_call():
    """The /tf and /tcp rows computed a block of samples at a time are those of one call over
    every sample, bit for bit (several blocks and a partial one)."""
    import robots
    from kinematics.pinocchio_model import urdf_link_frames
    from planner.outputs import mcap_log
    robot = robots.load("lai6r", tool_length_mm=120.0)
    q = np.random.default_rng(3).uniform(-3, 3, size=(2 * mcap_log._BLOCK + 77, 6))
    B = mcap_log._BLOCK
    tf_rows = np.concatenate([mcap_log._tf_rows(robot, q[b:b + B]) for b in range(0, len(q), B)])
    tcp_rows = mcap_log._tcp_rows(robot, q)
    F = urdf_link_frames(robot, q)
    assert np.array_equal(tf_rows, mcap_log._pose_rows(mcap_log.relative_frames(F)).reshape(len(q), 56))
    assert np.array_equal(tcp_rows, mcap_log._pose_rows(F[:, -1]))
