"""The trajectory as an MCAP log for Foxglove that replays as the cell would run: joint states,
every link frame as ``/tf``, the TCP pose, the waypoint targets, the programmed lines against the
travelled TCP path, the URDF (on a topic and as an attachment), the job and the plan summary.

Channels (JSON message encoding, ``jsonschema`` schemas; schema texts are package data in
``planner/outputs/schemas/``, see :data:`SCHEMA_FILES`):

``/joint_states``       ``sixr.JointState`` (this project's schema): ``timestamp``, ``name`` [6],
                        ``position`` [6] rad, ``velocity`` [6] rad/s; one per sample.
``/tf``                 ``foxglove.FrameTransforms``: the URDF's 8 link frames
                        (:func:`kinematics.pinocchio_model.urdf_link_frames`), each relative to its
                        parent (``base`` -> ``base_link`` -> ``link1`` -> ... -> ``link6`` -> ``tcp``),
                        so the URDF's links follow them; one per sample.
``/tcp``                ``foxglove.PoseInFrame``: the TCP in ``base``; one per sample.
``/waypoints``          ``foxglove.PosesInFrame``: the targets in ``base``; once, at the start time.
``/tcp_path``           ``foxglove.SceneUpdate``: one entity ``tcp_path`` in ``base`` with the
                        programmed linear moves (``tcp_lines``, one ``LINE_LIST``, blue) and the
                        travelled TCP path (a ``LINE_STRIP`` through every sample, green); once,
                        at the start time.
``/robot_description``  ``std_msgs/String`` (``{"data": <URDF>}``); once, at the start time.
``/cell``               ``foxglove.SceneUpdate`` (a job with a cell only): one entity per obstacle,
                        in ``base``, and one for the tool's collision shape, in ``link6`` (the
                        ``/tf`` frame it moves with); once, at the start time
                        (:func:`cell_update`).

Times: log time = publish time = message ``timestamp`` = ``start_time_ns + round(t * 1e9)`` ns
(strictly increasing per channel); the one-shot channels, the ``robot.urdf`` attachment
(``application/xml``) and its create time are at ``start_time_ns``. Metadata records ``job``
and ``plan`` (each ``{"json": <JSON text>}``); ``plan`` carries ``start_time_ns`` and
``start_time`` (ISO 8601, UTC, ns).

The URDF in the log (what Foxglove's 3D panel reads). Foxglove's open-source 3D panel,
foxglove/studio ``packages/studio-base/src/panels/ThreeDeeRender/renderables/Urdfs.ts`` (commit
8dbf9a65e21951d70d7d1b3a1287eb40ed1129b6: ``TOPIC_NAME``, ``getSubscriptions``,
``#handleRobotDescription``, ``#loadTransforms``), subscribes to the topic named
``/robot_description`` whatever its schema, reads the message's ``data`` string as URDF, adds the
joints' origins as transforms at time 0 (a frame's history is looked up by time,
``transforms/CoordinateFrame.ts`` ``findClosestTransforms``, so the ``/tf`` samples after it win)
and draws each link's visuals on the frame named after the link: the ``/tf`` samples move them. Its
own fixture (``.../ThreeDeeRender/stories/Urdfs.stories.tsx``, commit a574dd62a76682b6fe207d4b3afd778c98ab913f)
publishes ``{data: URDF}`` on ``/robot_description`` with schema name ``std_msgs/String``, the name
later versions of the file (e.g. the fork HaoguangYang/foxglove-opensource, ``URDF_TOPIC_SCHEMAS``)
also accept for a URDF layer whose source is a topic; the current app has that source too
(``BaseRendererUrdfLayerSettings.source_type = "topic"`` in foxglove/foxglove-sdk
``python/foxglove-sdk/python/foxglove/layouts/__init__.py``, commit
ca8a1ced73b2737d03e2e3f282b57359a1a4cb72). A JSON-encoded channel is decoded with ``JSON.parse``
and keeps its schema name (foxglove/studio ``packages/mcap-support/src/parseChannel.ts``). Our URDF
draws with cylinders only: no mesh file to resolve. In that panel the URDF topic and SceneUpdate
topics start hidden (``DEFAULT_SETTINGS.visible = false`` in ``Urdfs.ts`` and
``SceneEntities.ts``): open the file, show ``/robot_description`` and ``/tcp_path`` in the 3D
panel's topic list, display frame ``base``. No file is added by hand.

Schemas: ``foxglove.*.json`` are Foxglove's JSON schemas, verbatim from foxglove/foxglove-sdk
``schemas/jsonschema/`` at commit ca8a1ced73b2737d03e2e3f282b57359a1a4cb72 (MIT; the same
definitions as npm ``@foxglove/schemas`` 2.1.0 but for one description), written minified into
the file; ``planner/outputs/schemas/README.md`` records the provenance and hashes.
"""

from __future__ import annotations

import functools
import json
import math
import operator
from datetime import datetime, timedelta, timezone
from importlib import resources

import numpy as np

from kinematics.pinocchio_model import URDF_FRAME_NAMES as FRAME_NAMES
from kinematics.pinocchio_model import URDF_FRAME_PARENTS as FRAME_PARENTS
from kinematics.pinocchio_model import urdf_link_frames
from kinematics.transforms import matrix_to_quat

from ..atomic import atomic_path
from .fixed_json import Layout, slots

# /tf carries the URDF's links (base_link, link1..link6, tcp), each relative to its parent, so
# Foxglove's 3D panel can hang the robot's URDF (on /robot_description) on them and show it moving.
BASE_FRAME = "base"

# --- channels and schemas -------------------------------------------------------------------------

#: topic -> schema name, in the order the channels are registered.
CHANNELS = {
    "/joint_states": "sixr.JointState",
    "/tf": "foxglove.FrameTransforms",
    "/tcp": "foxglove.PoseInFrame",
    "/waypoints": "foxglove.PosesInFrame",
    "/tcp_path": "foxglove.SceneUpdate",
    "/robot_description": "std_msgs/String",
    "/cell": "foxglove.SceneUpdate",
}

#: schema name -> its JSON schema file in ``planner/outputs/schemas/`` (package data).
SCHEMA_FILES = {
    "sixr.JointState": "sixr.JointState.json",
    "foxglove.FrameTransforms": "foxglove.FrameTransforms.json",
    "foxglove.PoseInFrame": "foxglove.PoseInFrame.json",
    "foxglove.PosesInFrame": "foxglove.PosesInFrame.json",
    "foxglove.SceneUpdate": "foxglove.SceneUpdate.json",
    "std_msgs/String": "std_msgs.String.json",
}


@functools.cache
def load_schema(name: str) -> dict:
    """The JSON schema (a dict) of schema ``name`` (a key of :data:`SCHEMA_FILES`)."""
    try:
        fname = SCHEMA_FILES[name]
    except KeyError:
        raise ValueError(f"no schema named {name!r}; known: {sorted(SCHEMA_FILES)}") from None
    return json.loads(resources.files(__package__).joinpath("schemas", fname).read_text(encoding="utf-8"))


def schema_bytes(name: str) -> bytes:
    """The schema record's data: the schema file's JSON, minified (the same schema, fewer bytes)."""
    return json.dumps(load_schema(name), separators=(",", ":"), ensure_ascii=False).encode()


#: ``/tcp_path`` drawing: colours (r, g, b, a in [0, 1]) and on-screen widths (px; the lines are
#: ``scale_invariant``). The programmed lines are wider, so the travelled path shows on top of them.
PROGRAMMED_RGBA = (0.12, 0.56, 1.0, 1.0)
TRAVELLED_RGBA = (0.1, 0.85, 0.35, 1.0)
PROGRAMMED_WIDTH_PX = 6.0
TRAVELLED_WIDTH_PX = 2.0
#: ``foxglove.LineType`` values (foxglove.SceneUpdate.json, ``LinePrimitive.type``).
LINE_STRIP, LINE_LIST = 0, 2
#: The ``/tcp_path`` entity's id.
TCP_PATH_ID = "tcp_path"

#: ``/cell`` drawing: the obstacles translucent (a palette, cycled, so neighbours differ), the
#: tool opaque in a colour of its own (r, g, b, a in [0, 1]).
OBSTACLE_RGBAS = ((0.96, 0.49, 0.0, 0.45), (0.55, 0.43, 0.39, 0.45), (0.0, 0.59, 0.53, 0.45),
                  (0.85, 0.11, 0.38, 0.45), (0.4, 0.23, 0.72, 0.45), (0.5, 0.55, 0.6, 0.45))
TOOL_RGBA = (0.98, 0.75, 0.18, 0.9)
#: mesh file suffix -> the media type of a ``ModelPrimitive``; STL is embedded (``data``), any
#: other format is referenced by a ``file://`` url (its textures and units stay the file's).
MESH_MEDIA_TYPES = {".stl": "model/stl", ".obj": "model/obj", ".dae": "model/vnd.collada+xml",
                    ".glb": "model/gltf-binary", ".gltf": "model/gltf+json"}

# --- message layouts -----------------------------------------------------------------------------
# A per-sample message is a JSON skeleton whose numbers are slots, rendered a block of samples at
# a time by :mod:`planner.outputs.fixed_json` (fixed point, FRACTION_DIGITS decimals).

_BLOCK = 1024                                   # samples rendered at once


def _stamp(i: int) -> dict:
    sec, nsec = slots(i, 2, "i")
    return {"sec": sec, "nsec": nsec}


def _pose(i: int) -> dict:
    x, y, z, qx, qy, qz, qw = slots(i, 7)
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


def _joint_state_layout(names) -> Layout:
    # row: sec, nsec, q[6], qd[6]
    return Layout({"timestamp": _stamp(0), "name": [str(n) for n in names],
                   "position": slots(2, 6), "velocity": slots(8, 6)})


def _tf_layout() -> Layout:
    # row: sec, nsec, then per frame x, y, z, qx, qy, qz, qw
    tfs = []
    for k, (parent, child) in enumerate(zip(FRAME_PARENTS, FRAME_NAMES)):
        x, y, z, qx, qy, qz, qw = slots(2 + 7 * k, 7)
        tfs.append({"timestamp": _stamp(0), "parent_frame_id": parent, "child_frame_id": child,
                    "translation": {"x": x, "y": y, "z": z}, "rotation": {"x": qx, "y": qy, "z": qz, "w": qw}})
    return Layout({"transforms": tfs})


def _tcp_layout() -> Layout:
    # row: sec, nsec, x, y, z, qx, qy, qz, qw
    return Layout({"timestamp": _stamp(0), "frame_id": BASE_FRAME, "pose": _pose(2)})


def _pose_rows(T: np.ndarray) -> np.ndarray:
    """(..., 4, 4) -> (..., 7): x, y, z, qx, qy, qz, qw (Foxglove's quaternion order)."""
    q = matrix_to_quat(T[..., :3, :3])
    return np.concatenate([T[..., :3, 3], q[..., 1:], q[..., :1]], axis=-1)


def _tcp_rows(robot, q: np.ndarray) -> np.ndarray:
    """The ``/tcp`` rows (M, 7: the TCP in base, :func:`_pose_rows`) of the joints ``q`` (M, 6),
    :data:`_BLOCK` samples at a time (why: :func:`_tf_rows`)."""
    out = np.empty((len(q), 7))
    for b0 in range(0, len(q), _BLOCK):
        out[b0:b0 + _BLOCK] = _pose_rows(urdf_link_frames(robot, q[b0:b0 + _BLOCK])[:, -1])
    return out


def _tf_rows(robot, q: np.ndarray) -> np.ndarray:
    """The ``/tf`` rows (B, 56) of a block of joints ``q`` (B, 6): each URDF link frame relative
    to its parent (:func:`relative_frames`, :func:`_pose_rows`). The writer computes them a
    block at a time as it renders the block, and the ``/tcp`` rows (which the ``/tcp_path``
    message, written first, needs for every sample) the same way beforehand: the same numbers as
    one call over every sample (each sample's own arithmetic; tested), without the (M, 8, 4, 4)
    frames, their relative poses and the rows of every sample at once (2.5 kB a sample: 0.75 GB
    for a 10,000-waypoint plan's 296,000 samples), and in the cache (1.7x faster at 78,000)."""
    return _pose_rows(relative_frames(urdf_link_frames(robot, q))).reshape(len(q), 8 * 7)


def relative_frames(F: np.ndarray) -> np.ndarray:
    """Each frame of ``F`` (M, 8, 4, 4) (base-frame poses in FRAME_NAMES order) relative to its
    parent of :data:`FRAME_PARENTS`: ``inv(T_base_parent) @ T_base_child``."""
    R, p = F[..., :3, :3], F[..., :3, 3]
    rel = np.empty_like(F)
    rel[:, 0] = F[:, 0]
    RpT = np.swapaxes(R[:, :-1], -1, -2)
    rel[:, 1:, :3, :3] = RpT @ R[:, 1:]
    rel[:, 1:, :3, 3] = (RpT @ (p[:, 1:] - p[:, :-1])[..., None])[..., 0]
    rel[:, 1:, 3, :3] = 0.0
    rel[:, 1:, 3, 3] = 1.0
    return rel


#: MCAP log times are unsigned 64-bit ns; the writer keeps them within int64.
MAX_TIME_NS = 2**63 - 1


def _start_ns(start_time_ns) -> int:
    if isinstance(start_time_ns, (bool, np.bool_)):
        raise TypeError(f"write_mcap: start_time_ns must be an integer (ns since the Unix epoch), got {start_time_ns!r}")
    try:
        s = operator.index(start_time_ns)
    except TypeError:
        raise TypeError(f"write_mcap: start_time_ns must be an integer (ns since the Unix epoch), "
                        f"got {type(start_time_ns).__name__} {start_time_ns!r}") from None
    if not 0 <= s <= MAX_TIME_NS:
        raise ValueError(f"write_mcap: start_time_ns = {s} is outside [0, {MAX_TIME_NS}]")
    return s


def _time_ns(t: np.ndarray, start: int) -> np.ndarray:
    ns = np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
    if len(ns) and (ns[0] < 0 or np.any(np.diff(ns) <= 0)):
        raise ValueError("write_mcap: sample times must be >= 0 and strictly increasing at 1 ns resolution")
    if len(ns) and int(ns[-1]) > MAX_TIME_NS - start:
        raise ValueError(f"write_mcap: start_time_ns + the last sample time = {start} + {int(ns[-1])} ns "
                         f"exceeds {MAX_TIME_NS} ns")
    return ns + start


def iso_utc(ns: int) -> str:
    """``ns`` since the Unix epoch as ISO 8601 UTC with nanoseconds, e.g.
    ``2026-01-01T00:00:00.123456789Z``."""
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return f"{datetime(1970, 1, 1, tzinfo=timezone.utc) + timedelta(seconds=sec):%Y-%m-%dT%H:%M:%S}.{nsec:09d}Z"


def _check_finite(name: str, a: np.ndarray) -> None:
    if not np.all(np.isfinite(a)):
        raise ValueError(f"write_mcap: {name} has non-finite values")


def _tcp_line_array(tcp_lines) -> np.ndarray:
    """``tcp_lines`` (a sequence of ``(p0, p1)`` pairs of (3,) positions) as an (L, 2, 3) array."""
    out = []
    for k, pair in enumerate(tcp_lines):
        a = np.asarray(pair, dtype=float)
        if a.shape != (2, 3):
            raise ValueError(f"write_mcap: tcp_lines[{k}] must be a pair (p0, p1) of (3,) positions in m, "
                             f"got shape {a.shape}")
        _check_finite(f"tcp_lines[{k}]", a)
        out.append(a)
    return np.array(out).reshape(-1, 2, 3)


def _json_default(x):
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        x = x.item()
        if isinstance(x, float) and not math.isfinite(x):
            return None
        return x
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _dumps(obj) -> str:
    return json.dumps(obj, default=_json_default, allow_nan=False)


def _stamp_of(ns: int) -> dict:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def _points(xyz: np.ndarray) -> list:
    return [{"x": x, "y": y, "z": z} for x, y, z in np.asarray(xyz, dtype=float).reshape(-1, 3).tolist()]


class _PointList:
    """Points (M, 3) that :func:`_json_text` writes as the list of ``{"x", "y", "z"}`` objects
    they stand for, without building M dicts (the travelled path has one point a sample)."""

    __slots__ = ("xyz",)

    def __init__(self, xyz) -> None:
        self.xyz = np.asarray(xyz, dtype=float).reshape(-1, 3)

    def text(self) -> str:
        """What ``json.dumps(_points(xyz))`` writes: its separators, ``repr`` of each float."""
        return "[" + ", ".join(map(_POINT.__mod__, map(tuple, self.xyz.tolist()))) + "]"


_POINT = '{"x": %r, "y": %r, "z": %r}'


def _json_text(obj) -> str:
    """``json.dumps(obj)`` of data whose :class:`_PointList` values stand for their lists: each
    is written as a marker string first, then the marker replaced by its text."""
    lists: list[_PointList] = []

    def mark(x):
        if isinstance(x, _PointList):
            lists.append(x)
            return f"\0sixr-points-{len(lists) - 1}\0"
        raise TypeError(f"not JSON serialisable: {type(x).__name__}")
    text = json.dumps(obj, default=mark)
    for k, pl in enumerate(lists):
        text = text.replace(f'"\\u0000sixr-points-{k}\\u0000"', pl.text(), 1)
    return text


def _line(kind: int, points, rgba, width_px: float) -> dict:
    r, g, b, a = rgba
    return {"type": kind, "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                                   "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
            "thickness": width_px, "scale_invariant": True, "points": points,
            "color": {"r": r, "g": g, "b": b, "a": a}, "colors": [], "indices": []}


def tcp_path_update(stamp_ns: int, lines: np.ndarray, tcp_xyz: np.ndarray, points=_points) -> dict:
    """The ``/tcp_path`` ``foxglove.SceneUpdate``: one entity in ``base`` holding the programmed
    lines ``lines`` (L, 2, 3) as one ``LINE_LIST`` (left out when L = 0) and the travelled path
    ``tcp_xyz`` (M, 3) as a ``LINE_STRIP``, positions in m. ``points`` makes each primitive's
    points of an (n, 3) array (the list of ``{"x", "y", "z"}``; :func:`tcp_path_json` passes
    :class:`_PointList`)."""
    prims = []
    if len(lines):
        prims.append(_line(LINE_LIST, points(lines), PROGRAMMED_RGBA, PROGRAMMED_WIDTH_PX))
    prims.append(_line(LINE_STRIP, points(tcp_xyz), TRAVELLED_RGBA, TRAVELLED_WIDTH_PX))
    entity = {"timestamp": _stamp_of(stamp_ns), "frame_id": BASE_FRAME, "id": TCP_PATH_ID,
              "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": True,
              "metadata": [{"key": "programmed", "value": f"{len(lines)} linear moves (LINE_LIST)"},
                           {"key": "travelled", "value": f"{len(tcp_xyz)} TCP samples (LINE_STRIP)"}],
              "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": prims, "triangles": [],
              "texts": [], "models": []}
    return {"deletions": [], "entities": [entity]}


def tcp_path_json(stamp_ns: int, lines: np.ndarray, tcp_xyz: np.ndarray) -> str:
    """``json.dumps(tcp_path_update(stamp_ns, lines, tcp_xyz))``, the same text, with the points
    written straight into it (:func:`_json_text`: 0.1 s against 0.44 s at 78,000 samples)."""
    return _json_text(tcp_path_update(stamp_ns, lines, tcp_xyz, points=_PointList))


def _rgba(rgba) -> dict:
    r, g, b, a = rgba
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def _pose_of(T: np.ndarray) -> dict:
    x, y, z, qx, qy, qz, qw = _pose_rows(np.asarray(T, dtype=float)).tolist()
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}


def _vec(x: float, y: float, z: float) -> dict:
    return {"x": float(x), "y": float(y), "z": float(z)}


def _shape_frame(frame: int) -> str:
    """A shape's frame (-1: the robot base, 0..6: ``base_link``..``link6``) as a ``/tf`` frame id."""
    if frame == -1:
        return BASE_FRAME
    if not 0 <= frame <= 6:
        raise ValueError(f"write_mcap: a cell shape's frame must be -1 (base) or 0..6 (base_link..link6), got {frame}")
    return FRAME_NAMES[frame]


def shape_entity(stamp_ns: int, shape, rgba) -> dict:
    """One ``foxglove.SceneEntity`` drawing ``shape`` (a :class:`planner.cell.shapes.Shape`: its
    ``name``, ``kind``, ``frame``, pose ``T`` (m) and ``dims``) in its frame, in Foxglove's
    conventions: a box a ``CubePrimitive`` (size = the full edges), a cylinder a
    ``CylinderPrimitive`` (size = (2r, 2r, length), centred, along its z), a sphere a
    ``SpherePrimitive`` (size = the diameter on each axis), a capsule its cylinder and two end
    spheres, a mesh a ``ModelPrimitive`` (scale = the shape's, file units to m; STL embedded,
    other formats by ``file://`` url). Its id is the shape's name."""
    prims: dict[str, list] = {"cubes": [], "spheres": [], "cylinders": [], "models": []}
    T = np.asarray(shape.T, dtype=float)
    col = _rgba(rgba)
    kind, dims = shape.kind, [float(x) for x in shape.dims]
    if kind == "box":
        prims["cubes"].append({"pose": _pose_of(T), "size": _vec(*dims), "color": col})
    elif kind == "sphere":
        d = 2.0 * dims[0]
        prims["spheres"].append({"pose": _pose_of(T), "size": _vec(d, d, d), "color": col})
    elif kind in ("cylinder", "capsule"):
        r, length = dims
        prims["cylinders"].append({"pose": _pose_of(T), "size": _vec(2 * r, 2 * r, length), "bottom_scale": 1.0,
                                   "top_scale": 1.0, "color": col})
        if kind == "capsule":
            for end in (-0.5 * length, 0.5 * length):
                Te = T.copy()
                Te[:3, 3] = T[:3, 3] + T[:3, 2] * end
                prims["spheres"].append({"pose": _pose_of(Te), "size": _vec(2 * r, 2 * r, 2 * r), "color": col})
    elif kind == "mesh":
        from pathlib import Path
        path = Path(shape.mesh).resolve()
        media = MESH_MEDIA_TYPES.get(path.suffix.lower(), "")
        embed = media == "model/stl"
        data = ""
        if embed:
            import base64
            data = base64.b64encode(path.read_bytes()).decode("ascii")
        s = dims[0]
        prims["models"].append({"pose": _pose_of(T), "scale": _vec(s, s, s), "color": col, "override_color": True,
                                "url": "" if embed else path.as_uri(), "media_type": media, "data": data})
    else:
        raise ValueError(f"write_mcap: cell shape {shape.name!r} has an unknown kind {kind!r}")
    meta = [{"key": "kind", "value": kind},
            {"key": "dims_m", "value": " ".join(f"{x:.9g}" for x in dims)}]
    if kind == "mesh":
        meta.append({"key": "file", "value": str(shape.mesh)})
    return {"timestamp": _stamp_of(stamp_ns), "frame_id": _shape_frame(int(shape.frame)), "id": str(shape.name),
            "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": True, "metadata": meta,
            "arrows": [], "lines": [], "triangles": [], "texts": [], **prims}


def cell_update(stamp_ns: int, shapes) -> dict:
    """The ``/cell`` ``foxglove.SceneUpdate``: one entity per shape of ``shapes`` (obstacles in
    the robot base frame, ``frame == -1``, translucent in :data:`OBSTACLE_RGBAS` cycled; arm
    shapes, e.g. the tool, in their link's frame, :data:`TOOL_RGBA`), by :func:`shape_entity`."""
    out, k = [], 0
    for s in shapes:
        if int(s.frame) == -1:
            rgba = OBSTACLE_RGBAS[k % len(OBSTACLE_RGBAS)]
            k += 1
        else:
            rgba = TOOL_RGBA
        out.append(shape_entity(stamp_ns, s, rgba))
    return {"deletions": [], "entities": out}


def cell_shapes(cell) -> list:
    """The shapes of a :class:`planner.cell.Cell` that the ``/cell`` topic draws: its obstacles,
    then the tool's collision shape when it has one (the links are the URDF's to draw)."""
    return list(cell.obstacles) + [s for s in cell.shapes if s.name == "tool"]


def mcap_plan_summary(robot, traj, *, report=None, extra: dict | None = None) -> dict:
    """The ``plan`` metadata record of the MCAP log as the pipeline fills it: ``robot``'s name and
    joint names, ``traj``'s mode, sample period, cycle time, sample count, move durations, the
    sample of each waypoint and its notes; ``report`` (a :class:`planner.pipeline.SelectionReport`,
    optional) adds the selection (:func:`planner.outputs.report.selection_dict`); ``extra`` is merged over
    the lot. A JSON-able dict for :func:`write_mcap`'s ``summary`` (which adds the start time).

    The caller's summary builder for this log, until a project-wide plan summary replaces it."""
    out = {"robot": getattr(robot, "name", None), "joint_names": [str(n) for n in robot.joint_names],
           "mode": getattr(traj, "mode", None), "dt_s": float(traj.dt), "cycle_time_s": float(traj.t[-1]),
           "samples": int(len(traj.t)), "durations_s": [float(x) for x in traj.durations],
           "waypoint_sample": [int(x) for x in traj.waypoint_sample],
           "notes": list(getattr(traj, "notes", []))}
    if report is not None:
        from .report import selection_dict
        out["selection"] = selection_dict(report)
    if extra:
        out.update(extra)
    return out


# --- writer --------------------------------------------------------------------------------------


def urdf_collision_of(robot, job: dict | str | None = None) -> list:
    """The URDF's collision shapes (:func:`planner.cell.urdf_collision`): the arm's, and the tool
    the job gives (``tool.radius_mm`` or ``tool.mesh``; else the default tool cylinder)."""
    import json

    from ..cell import urdf_collision
    data = json.loads(job) if isinstance(job, str) else job
    tool = (data.get("tool") if isinstance(data, dict) else None) or {}
    return urdf_collision(robot, tool.get("radius_mm"), tool.get("mesh"), tool.get("mesh_scale") or 1.0)


def write_mcap(path, robot, traj, *, T_targets=None, job: dict | str | None = None,
               summary: dict | None = None, start_time_ns: int = 0, tcp_lines=None, collision: list | None = None,
               cell=None, library_writer: bool = False) -> None:
    """Write ``traj`` (a :class:`planner.timing.Trajectory` of ``robot``) as an MCAP file at
    ``path``, atomically (a temporary file beside it, renamed on success, removed on error).
    Everything the log holds comes from the arguments; nothing is looked up.

    Parameters
    ----------
    T_targets : (W, 4, 4), optional
        Base-frame targets for ``/waypoints`` (left out when None).
    job : dict or str, optional
        The job as JSON-able data (e.g. ``Job.model_dump(mode="json")``) or as JSON text: the
        ``job`` metadata record (left out when None).
    summary : dict, optional
        JSON-able: the ``plan`` metadata record (:func:`mcap_plan_summary` builds the pipeline's),
        to which the writer adds ``start_time_ns`` and ``start_time`` (the log's own times, over
        any keys of those names).
    start_time_ns : int
        Wall-clock time of the trajectory's ``t = 0``, ns since the Unix epoch (UTC): every log,
        publish and message time is ``start_time_ns + round(t * 1e9)``; the default 0 is 1970.
    tcp_lines : sequence of (p0, p1), optional
        The programmed linear moves, base-frame positions in m ((3,) each), drawn on
        ``/tcp_path`` beside the travelled TCP path.
    collision : list, optional
        The URDF's collision shapes (``kinematics.pinocchio_model.urdf``'s ``collision``);
        default :func:`urdf_collision_of` ``(robot, job)``: the arm's and the job's tool.
    cell : sequence of planner.cell.shapes.Shape, optional
        The cell's shapes to draw on ``/cell`` (:func:`cell_shapes` of a
        :class:`planner.cell.Cell`: the obstacles in the base frame, the tool in ``link6``);
        no ``/cell`` topic when None.
    library_writer : bool
        Write through mcap-python's own ``Writer``, one message at a time
        (:class:`planner.outputs.mcap_batch.LibraryWriter`), rather than a block of samples at a
        time (:class:`planner.outputs.mcap_batch.BatchWriter`, the default): the same bytes, the
        reference the tests hold the default to.
    """
    from .mcap_batch import BatchWriter, LibraryWriter

    start = _start_ns(start_time_ns)
    t = np.asarray(traj.t, dtype=float)
    q, qd = np.asarray(traj.q, dtype=float), np.asarray(traj.qd, dtype=float)
    M = len(t)
    if M == 0 or t.ndim != 1 or q.shape != (M, 6) or qd.shape != (M, 6):
        raise ValueError(f"write_mcap: expected t (M,), q and qd (M, 6); got {t.shape}, {q.shape}, {qd.shape}")
    _check_finite("the trajectory", np.column_stack([t, q, qd]))
    ns = _time_ns(t, start)
    lines = _tcp_line_array(tcp_lines if tcp_lines is not None else [])
    if T_targets is not None:
        T_targets = np.asarray(T_targets, dtype=float)
        if T_targets.ndim != 3 or T_targets.shape[1:] != (4, 4):
            raise ValueError(f"write_mcap: T_targets must be (W, 4, 4), got {T_targets.shape}")
        _check_finite("T_targets", T_targets)

    sec, nsec = np.divmod(ns, 1_000_000_000)
    stamp = np.column_stack([sec, nsec]).astype(float)        # exact: sec < 2**53
    tcp_rows = _tcp_rows(robot, q)
    # each channel's rows of samples b0 .. b1 - 1
    rows = {"/joint_states": (_joint_state_layout(robot.joint_names), lambda b0, b1: (stamp[b0:b1], q[b0:b1], qd[b0:b1])),
            "/tf": (_tf_layout(), lambda b0, b1: (stamp[b0:b1], _tf_rows(robot, q[b0:b1]))),
            "/tcp": (_tcp_layout(), lambda b0, b1: (stamp[b0:b1], tcp_rows[b0:b1]))}

    from kinematics.pinocchio_model import urdf
    urdf_text = urdf(robot, collision=collision if collision is not None else urdf_collision_of(robot, job))
    once = {"/robot_description": {"data": urdf_text},
            "/tcp_path": tcp_path_json(start, lines, tcp_rows[:, :3])}
    if cell is not None:
        once["/cell"] = cell_update(start, cell)
    if T_targets is not None:
        poses = _pose_rows(T_targets).tolist()
        once["/waypoints"] = {"timestamp": _stamp_of(start), "frame_id": BASE_FRAME,
                              "poses": [{"position": {"x": p[0], "y": p[1], "z": p[2]},
                                         "orientation": {"x": p[3], "y": p[4], "z": p[5], "w": p[6]}} for p in poses]}

    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        w = (LibraryWriter if library_writer else BatchWriter)(f)
        w.start(profile="", library="sixr-planner (mcap-python)")
        ch = {}
        for topic, name in CHANNELS.items():
            if topic in rows or topic in once:
                sid = w.register_schema(name=name, encoding="jsonschema", data=schema_bytes(name))
                ch[topic] = w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
        for topic in ("/robot_description", "/waypoints", "/tcp_path", "/cell"):     # at the start time
            if topic in once:
                msg = once[topic]
                w.add_message(ch[topic], log_time=start, data=(msg if isinstance(msg, str) else json.dumps(msg)).encode(),
                              publish_time=start, sequence=0)
        sampled = [ch[topic] for topic in rows]
        for b0 in range(0, M, _BLOCK):             # render a block of samples at a time (cache-sized)
            b1 = min(M, b0 + _BLOCK)               # (the block is part of the text: its numbers' width)
            w.add_messages(sampled, ns[b0:b1], [layout.render(np.column_stack(block(b0, b1)))
                                                for layout, block in rows.values()], sequences=np.arange(b0, b1))
        if job is not None:
            w.add_metadata("job", {"json": job if isinstance(job, str) else _dumps(job)})
        plan = dict(summary or {})
        plan["start_time_ns"] = start            # the log's own times: not to be overridden by the summary
        plan["start_time"] = iso_utc(start)
        w.add_metadata("plan", {"json": _dumps(plan)})
        w.add_attachment(create_time=start, log_time=start, name="robot.urdf", media_type="application/xml",
                         data=urdf_text.encode())
        w.finish()
