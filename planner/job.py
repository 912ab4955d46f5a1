"""The job: robot, tool, work frame, start configuration and waypoints (one pydantic model).

Read from TOML or JSON (:func:`load_job`), or built from a dict (:func:`parse_job`, what the
HTTP service uses). Units at this boundary are the trade's: millimetres and degrees, with the
unit in every name. :func:`targets` turns the waypoints into base-frame poses (SI).

Frames: the waypoints are TCP poses in the **work** frame; ``work_frame`` is the pose of the
work frame in the robot **base** frame (the paper: Cartesian targets in work coordinates,
joints in machine coordinates), so ``T_base_tcp = T_base_work @ T_work_tcp``.

Every validation problem is reported at once, each with its location in the paper's style:
``waypoints[3].noa: vectors are not orthonormal (|n.o| = 0.02)``.

Limits of the input (each refused with the field, what was given and the limit):

- numbers are numbers: ``true`` is not 1 and ``"220"`` is not 220 (``waypoints[0].xyz_mm[0]:
  expected a number (mm), got true``), and finite: NaN, inf and 1e400 (which TOML and JSON read
  as inf) are refused with the field and the index; a flag (``clamp_feed``) is true or false;
- texts: a name (the job's, a waypoint's, a weight profile's, the profile chosen) at most
  :data:`MAX_NAME_CHARS` (200) characters on one line (no control characters: a name is
  written into the NC program's comments), the robot (a library name or a path to its file)
  at most :data:`MAX_PATH_CHARS` (4,096, Linux's PATH_MAX), a weight profile's description at
  most :data:`MAX_TEXT_CHARS` (2,000);
- lists: vectors have their exact length (3, 4, 6), at most :data:`MAX_PROFILES` (64) weight
  profiles, at most ``limits.max_waypoints`` waypoints (default :data:`MAX_WAYPOINTS`);
- the text of a job file: nesting, duplicate keys and integer length as in
  :mod:`planner.jobtext` (at most 32 levels; a duplicate JSON key is refused, not the last kept).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, Strict, ValidationError,
                      ValidationInfo, field_validator, model_serializer, model_validator)
from pydantic_core import PydanticCustomError

from kinematics.tolerances import ORTHONORMAL_TOL

from .errors import JobError

#: Default limit on the number of waypoints in one job (``limits.max_waypoints`` overrides).
MAX_WAYPOINTS = 100_000

#: the longest name: the job's, a waypoint's, a weight profile's (characters)
MAX_NAME_CHARS = 200
#: the longest robot: a library name or a path to a robot file (Linux's PATH_MAX)
MAX_PATH_CHARS = 4096
#: the longest free text: a weight profile's description (characters)
MAX_TEXT_CHARS = 2000
#: the most weight profiles one job may define
MAX_PROFILES = 64


def show(v: Any) -> str:
    """A given value as a message shows it: JSON's words for true/false/null, a long text by
    its length and its start, a table or an array by its kind (never the whole of it)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, str):
        return repr(v) if len(v) <= 60 else f"a text of {len(v):,} characters ({v[:20]!r}...)"
    if isinstance(v, float) and math.isinf(v):
        return f"{v!r} (a number beyond +-1.8e308, such as 1e400, reads as inf)"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, (list, tuple)):
        return f"an array of {len(v)}"
    if isinstance(v, int) and abs(v) > 10 ** 30:
        return f"an integer of {len(str(abs(v)))} digits"
    return repr(v)


def _integer(v: Any) -> Any:
    """An integer given in a job: a bool or a text is not one (10.0 is, as the int type says)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (isinstance(v, float) and not math.isfinite(v)):
        raise PydanticCustomError("integer_type", "expected an integer, got {got}", {"got": show(v)})
    return v


# The number and text types are pydantic's own strict checks, run in its core (no Python call
# per number); problems() says their refusals in the job's words.
#: a number: an int or a float, never a bool or a text (strict); finite by the models' config
Number = Annotated[float, Strict()]
#: an integer: never a bool or a text (10.0 is one, as pydantic's int says)
Int = Annotated[int, BeforeValidator(_integer)]
_ONE_LINE = r"^[^\x00-\x1f\x7f]*$"
#: a name: one line (no control characters) of at most MAX_NAME_CHARS characters
Name = Annotated[str, Strict(), Field(max_length=MAX_NAME_CHARS, pattern=_ONE_LINE)]
#: true or false, nothing else (not 1, not "yes")
Flag = Annotated[bool, Strict()]
#: a robot: a library name or a path to a robot file
RobotRef = Annotated[str, Strict(), Field(max_length=MAX_PATH_CHARS, pattern=_ONE_LINE)]

Vec3 = Annotated[list[Number], Field(min_length=3, max_length=3)]
Vec4 = Annotated[list[Number], Field(min_length=4, max_length=4)]
Vec6 = Annotated[list[Number], Field(min_length=6, max_length=6)]

#: a unit vector, quaternion or orthonormal frame given in a job is accepted to this: the same
#: bound as every input rotation of the kinematics (kinematics.tolerances.ORTHONORMAL_TOL)
ORTHO_TOL = ORTHONORMAL_TOL


def _dot(u, v) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Noa(_Model):
    """The paper's normal, orientation and approach vectors: the columns of the rotation."""

    n: Vec3
    o: Vec3
    a: Vec3

    @model_validator(mode="after")
    def _orthonormal(self):
        # plain floats, not numpy: three 3-vectors per waypoint, where numpy's per-call
        # overhead made this check most of a small job's parse time
        vs = {"n": self.n, "o": self.o, "a": self.a}
        for k, v in vs.items():
            nv = math.sqrt(_dot(v, v))
            if abs(nv - 1.0) > ORTHO_TOL:
                raise ValueError(f"{k} is not a unit vector (|{k}| = {nv:.6g})")
        for p, q in (("n", "o"), ("n", "a"), ("o", "a")):
            d = abs(_dot(vs[p], vs[q]))
            if d > ORTHO_TOL:
                raise ValueError(f"vectors are not orthonormal (|{p}.{q}| = {d:.3g})")
        (n1, n2, n3), (o1, o2, o3) = self.n, self.o
        if _dot((n2 * o3 - n3 * o2, n3 * o1 - n1 * o3, n1 * o2 - n2 * o1), self.a) < 0:
            raise ValueError("n x o = -a: a left-handed frame; expected n x o = a")
        return self

    def matrix(self) -> np.ndarray:
        return np.column_stack([self.n, self.o, self.a]).astype(float)


def orientation_problem(rpy_deg, quat_wxyz) -> str | None:
    """What is wrong with an optional orientation given as ``rpy_deg`` or ``quat_wxyz`` (both
    given, or not a unit quaternion), or None."""
    if rpy_deg is not None and quat_wxyz is not None:
        return "give at most one of rpy_deg, quat_wxyz"
    if quat_wxyz is not None:
        nq = float(np.linalg.norm(quat_wxyz))
        if abs(nq - 1.0) > ORTHO_TOL:
            return f"quat_wxyz is not a unit quaternion (norm {nq:.9g})"
    return None


class Pose(_Model):
    """A frame given as position (mm) and orientation (one of rpy_deg, quat_wxyz; default identity)."""

    xyz_mm: Vec3 = [0.0, 0.0, 0.0]
    rpy_deg: Vec3 | None = None
    quat_wxyz: Vec4 | None = None

    @model_validator(mode="after")
    def _one_orientation(self):
        why = orientation_problem(self.rpy_deg, self.quat_wxyz)
        if why:
            raise ValueError(why)
        return self

    def matrix(self) -> np.ndarray:
        from kinematics.transforms import make_transform, quat_to_matrix, rpy_to_matrix
        if self.quat_wxyz is not None:
            R = quat_to_matrix(self.quat_wxyz)
        elif self.rpy_deg is not None:
            R = rpy_to_matrix(np.radians(self.rpy_deg))
        else:
            R = np.eye(3)
        return make_transform(R, np.array(self.xyz_mm) / 1000.0)


class Tool(_Model):
    """The tool: a length along the flange z (mm), or a full flange-to-TCP transform."""

    length_mm: Number | None = Field(None, ge=0.0, description="tool length along the flange z, mm (>= 0)")
    xyz_mm: Vec3 | None = None
    rpy_deg: Vec3 | None = None
    quat_wxyz: Vec4 | None = None
    mass_kg: Number | None = Field(None, gt=0.0, description="the tool's mass, kg (the programs' load data)")
    radius_mm: Number | None = Field(None, gt=0.0, description="collision shape: a cylinder of this radius from the flange "
                                                              "to the TCP, mm (default 10 mm; planner/cell)")
    mesh: RobotRef | None = Field(None, description="collision shape: a mesh file (STL, OBJ, DAE) in the flange frame, "
                                                    "coordinates in mm (x mesh_scale), instead of the cylinder")
    mesh_scale: Number = Field(1.0, gt=0.0, description="factor from the mesh file's coordinates to mm")
    cog_mm: Vec3 | None = Field(None, description="the tool's centre of gravity in the flange frame, mm (with mass_kg)")

    @model_validator(mode="after")
    def _one_form(self):
        full = self.xyz_mm is not None or self.rpy_deg is not None or self.quat_wxyz is not None
        if self.length_mm is not None and full:
            raise ValueError("give either length_mm or a transform (xyz_mm with rpy_deg or quat_wxyz), not both")
        if self.rpy_deg is not None and self.quat_wxyz is not None:
            raise ValueError("give at most one of rpy_deg, quat_wxyz")
        if self.radius_mm is not None and self.mesh is not None:
            raise ValueError("give the tool's collision shape as radius_mm (a cylinder) or mesh, not both")
        if (self.mass_kg is None) != (self.cog_mm is None):
            raise ValueError("give the tool's load as mass_kg with cog_mm (its centre of gravity), or neither")
        return self

    def T_flange_tcp(self) -> np.ndarray | None:
        if self.length_mm is not None or not (self.xyz_mm or self.rpy_deg or self.quat_wxyz):
            return None
        return Pose(xyz_mm=self.xyz_mm or [0.0, 0.0, 0.0], rpy_deg=self.rpy_deg, quat_wxyz=self.quat_wxyz).matrix()


class Pin(_Model):
    """Labels the user insists on at a waypoint (any subset)."""

    shoulder: Literal["left", "right"] | None = None
    elbow: Literal["up", "down"] | None = None
    wrist: Literal["noflip", "flip"] | None = None


#: the waypoint's approach and retract fields (planner/approach.py)
_APPROACH_FIELDS = ("approach_mm", "retract_mm", "approach_axis", "approach_fl_mm_s", "retract_fl_mm_s")


class Waypoint(_Model):
    """One target: TCP position (mm) and exactly one orientation, in the work frame.

    ``approach_mm`` / ``retract_mm`` (> 0, with a full orientation): the tool comes in to the
    target, and leaves it, on a straight line along ``approach_axis`` (a unit vector in the TCP
    frame, default ``[0, 0, -1]``: the approach point is ``T_work_tcp @ Trans(approach_mm * axis)``,
    back along the tool axis), as MOVL moves at ``approach_fl_mm_s`` / ``retract_fl_mm_s``
    (default ``fl_mm_s``, else the job's). The move into the approach point is the waypoint's
    ``motion`` with its ``fj``; the target is an exact stop; the retract ends with the waypoint's
    ``pl``. :func:`planner.approach.expand` makes them plain waypoints.
    """

    name: Name | None = Field(None, description=f"at most {MAX_NAME_CHARS} characters, one line")
    xyz_mm: Vec3
    noa: Noa | None = None
    rpy_deg: Vec3 | None = None
    quat_wxyz: Vec4 | None = None
    approach: Vec3 | None = Field(None, description="tool z axis only; the rotation about it is free")
    motion: Literal["movj", "movl"] = "movj"
    fj: Number = Field(50.0, gt=0.0, le=100.0, description="joint feed, percent of the robot's joint speeds")
    fl_mm_s: Number | None = Field(None, gt=0.0, description="linear feed for movl, mm/s")
    pl: Int = Field(10, ge=0, le=100, description="blending level (0 = stop exactly)")
    duration_s: Number | None = Field(None, gt=0.0, description="duration of the move into it, for the 'fixed' time law")
    pin: Pin | None = None
    # approach and retract (planner/approach.py expands them into plain waypoints); declared
    # after the orientation so that their checks see it
    approach_mm: Number | None = Field(None, gt=0.0, description="come in to the target along the approach axis "
                                                                 "from this far (mm): a MOVL into the target")
    retract_mm: Number | None = Field(None, gt=0.0, description="leave the target along the approach axis this far "
                                                                "(mm): a MOVL out of it")
    approach_axis: Vec3 | None = Field(None, description="the unit vector in the TCP frame the approach point lies "
                                                         "along from the target (default [0, 0, -1]: back along the "
                                                         "tool axis); the retract goes out along it too")
    approach_fl_mm_s: Number | None = Field(None, gt=0.0, description="linear feed of the approach move, mm/s "
                                                                      "(default: fl_mm_s, else the job's)")
    retract_fl_mm_s: Number | None = Field(None, gt=0.0, description="linear feed of the retract move, mm/s "
                                                                     "(default: fl_mm_s, else the job's)")

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        """The approach fields are left out of a dump where they are not given: a job without
        approaches dumps (plan.json, the MCAP log) as it did before they existed."""
        d = handler(self)
        if isinstance(d, dict):
            for k in _APPROACH_FIELDS:
                if k in d and d[k] is None:
                    del d[k]
        return d

    @field_validator("approach_mm", "retract_mm")
    @classmethod
    def _full_orientation(cls, v, info: ValidationInfo):
        d = info.data
        if v is not None and d.get("approach") is not None and all(d.get(k) is None for k in ("noa", "rpy_deg", "quat_wxyz")):
            raise ValueError("needs a full orientation (noa, rpy_deg or quat_wxyz), not approach only: the line "
                             "runs along the TCP's axes and keeps the target's orientation")
        return v

    @field_validator("approach_axis")
    @classmethod
    def _unit_axis(cls, v, info: ValidationInfo):
        if v is None:
            return v
        na = math.sqrt(_dot(v, v))
        if abs(na - 1.0) > ORTHO_TOL:
            raise ValueError(f"not a unit vector (|a| = {na:.9g})")
        d = info.data
        if "approach_mm" in d and "retract_mm" in d and d["approach_mm"] is None and d["retract_mm"] is None:
            raise ValueError("given without approach_mm or retract_mm (it is the direction of their line)")
        return v

    @field_validator("approach_fl_mm_s", "retract_fl_mm_s")
    @classmethod
    def _feed_of_a_move(cls, v, info: ValidationInfo):
        move = "approach_mm" if info.field_name == "approach_fl_mm_s" else "retract_mm"
        if v is not None and move in info.data and info.data[move] is None:
            raise ValueError(f"given without {move} (it is the feed of that move)")
        return v

    @model_validator(mode="after")
    def _one_orientation(self):
        given = [k for k in ("noa", "rpy_deg", "quat_wxyz", "approach") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one orientation: noa, rpy_deg, quat_wxyz or approach"
                             + (f" (got {', '.join(given)})" if given else " (got none)"))
        if self.quat_wxyz is not None:
            nq = float(np.linalg.norm(self.quat_wxyz))
            if abs(nq - 1.0) > ORTHO_TOL:
                raise ValueError(f"quat_wxyz is not a unit quaternion (norm {nq:.9g})")
        if self.approach is not None:
            na = float(np.linalg.norm(self.approach))
            if abs(na - 1.0) > ORTHO_TOL:
                raise ValueError(f"approach is not a unit vector (|a| = {na:.9g})")
        return self

    def rotation(self) -> np.ndarray | None:
        """Rotation of the TCP in the work frame; None for an ``approach``-only waypoint."""
        from kinematics.transforms import quat_to_matrix, rpy_to_matrix
        if self.noa is not None:
            return self.noa.matrix()
        if self.rpy_deg is not None:
            return rpy_to_matrix(np.radians(self.rpy_deg))
        if self.quat_wxyz is not None:
            return quat_to_matrix(self.quat_wxyz)
        return None


class ReturnHome(_Model):
    """A final move back to the start configuration (the paper's last line
    ``MOVJ C2=0.0 C3=0.0 C5=0.0 FJ200 PL10;``): only the axes that change are written. It is a
    move of the trajectory like any other (timed, logged, in the cycle time); a feed above
    100 % is timed at the arm's own limits, and the plan says so."""

    fj: Number = Field(100.0, gt=0.0, le=200.0, description="joint feed of the return move, percent (Syntec allows 200)")
    pl: Int = Field(10, ge=0, le=100)


class Sampling(_Model):
    approach_step_deg: Number = Field(5.0, gt=0.0, le=90.0, description="step about the tool axis for approach-only waypoints")
    movl_step_mm: Number = Field(1.0, gt=0.0, description="Cartesian interpolation step of movl segments")
    movl_step_deg: Number = Field(0.5, gt=0.0, description="orientation interpolation step of movl segments")


class Obstacle(_Model):
    """A fixed object of the cell (:mod:`planner.cell`): a box, cylinder, sphere or mesh at a
    pose in the work frame (default) or the robot base frame. Sizes are full lengths: a box's
    edges along its own x, y, z (``size_mm``), a cylinder's ``length_mm`` along its z with
    ``radius_mm``, a sphere's ``radius_mm``; all centred on ``xyz_mm``. A mesh is in its file's
    coordinates in mm (times ``scale``), placed by the pose."""

    name: Name = Field(description="unique among the obstacles; every message about it uses it")
    shape: Literal["box", "cylinder", "sphere", "mesh"]
    size_mm: Vec3 | None = Field(None, description="box: full edge lengths along its x, y, z, mm")
    radius_mm: Number | None = Field(None, gt=0.0, description="cylinder, sphere: radius, mm")
    length_mm: Number | None = Field(None, gt=0.0, description="cylinder: full length along its z, mm")
    file: RobotRef | None = Field(None, description="mesh: the file (STL, OBJ, DAE), relative to the job file")
    scale: Number = Field(1.0, gt=0.0, description="mesh: factor from the file's coordinates to mm")
    xyz_mm: Vec3 = Field([0.0, 0.0, 0.0], description="the centre (box, cylinder, sphere) or the mesh origin, mm")
    rpy_deg: Vec3 | None = None
    quat_wxyz: Vec4 | None = None
    frame: Literal["work", "base"] = Field("work", description="the frame of xyz_mm and the rotation")
    allowed_contacts: list[Literal["base_link", "link1", "link2", "link3", "link4", "link5", "link6", "tool"]] = Field(
        default_factory=list, max_length=8, description="links that may touch it (e.g. ['tool'] for the part a gripper holds)")

    @model_validator(mode="after")
    def _sized(self):
        need = {"box": ("size_mm",), "cylinder": ("radius_mm", "length_mm"), "sphere": ("radius_mm",),
                "mesh": ("file",)}[self.shape]
        given = [k for k in ("size_mm", "radius_mm", "length_mm", "file") if getattr(self, k) is not None]
        missing = [k for k in need if getattr(self, k) is None]
        extra = [k for k in given if k not in need]
        if missing or extra:
            raise ValueError(f"{self.name!r}: a {self.shape} takes {' and '.join(need)}"
                             + (f"; missing {', '.join(missing)}" if missing else "")
                             + (f"; {', '.join(extra)} is not for a {self.shape}" if extra else ""))
        if self.size_mm is not None:
            for k, v in enumerate(self.size_mm):
                if not v > 0:
                    raise ValueError(f"{self.name!r}: size_mm[{k}]: expected > 0 mm, got {show(v)}")
        why = orientation_problem(self.rpy_deg, self.quat_wxyz)
        if why:
            raise ValueError(f"{self.name!r}: {why}")
        return self

    def matrix(self) -> np.ndarray:
        """The pose in its frame (m)."""
        return Pose(xyz_mm=self.xyz_mm, rpy_deg=self.rpy_deg, quat_wxyz=self.quat_wxyz).matrix()


#: the most obstacles of one job (with its cell file)
MAX_OBSTACLES = 1000


def obstacle_name_problems(obstacles) -> list[tuple[str, str]]:
    """(location, message) for each obstacle whose name an earlier one has (names are unique:
    every message about an obstacle names it)."""
    seen: dict[str, int] = {}
    errs = []
    for k, ob in enumerate(obstacles):
        if ob.name in seen:
            errs.append((f"obstacles[{k}].name", f"{ob.name!r} is also the name of obstacles[{seen[ob.name]}] "
                                                 f"(names are unique: messages name the obstacle)"))
        seen.setdefault(ob.name, k)
    return errs


class Limits(_Model):
    max_waypoints: Int = Field(MAX_WAYPOINTS, gt=0)


def _weight_texts(table: dict) -> dict:
    """A weight profile's texts are bounded here (``base`` a name, ``description`` a text; their
    other checks, and every other key's, are planner/selection/weights.py's)."""
    for key, limit in (("base", MAX_NAME_CHARS), ("description", MAX_TEXT_CHARS)):
        v = table.get(key)
        if isinstance(v, str) and len(v) > limit:
            raise PydanticCustomError("text_long", "{key}: {n} characters, above the limit of {limit}",
                                      {"key": key, "n": f"{len(v):,}", "limit": f"{limit:,}"})
    for key in ("joint_weights", "max_step_deg"):
        v = table.get(key)
        if isinstance(v, list) and len(v) != 6:
            raise PydanticCustomError("list_length", "{key}: expected 6 numbers, got {got}", {"key": key, "got": show(v)})
    return table


#: a user's weight profile (``[weights.NAME]``): its keys are checked by planner/selection/weights.py
WeightTable = Annotated[dict[str, Any], AfterValidator(_weight_texts)]


class Job(_Model):
    """A whole job. See ``experiments/jobs/paper_box.toml`` for an example."""

    name: Name = Field("job", description=f"at most {MAX_NAME_CHARS} characters, one line (it heads the program)")
    units: Literal["mm", "m"] = Field("mm", description="the unit of the job's lengths as given; 'm': every *_mm "
                                                        "length (and fl_mm_s) is in metres, converted to mm on "
                                                        "reading (the model then says units = 'mm', converted_from "
                                                        "= 'm')")
    converted_from: Literal["m"] | None = Field(None, description="set when the job was given in metres: its lengths "
                                                                  "here are the given ones x 1000")
    robot: RobotRef = Field(description=f"a library name, or a path to a robot TOML (at most {MAX_PATH_CHARS} characters)")
    tool: Tool = Tool()
    work_frame: Pose = Pose()
    start_deg: Vec6 | None = Field(None, description="start configuration, controller joints (default: the robot's home)")
    profile: Name | None = Field(None, description="weight profile name (planner/selection/weights.py or [weights.NAME] here)")
    weights: dict[Name, WeightTable] = Field(default_factory=dict, max_length=MAX_PROFILES,
                                             description=f"user-defined weight profiles (at most {MAX_PROFILES}; "
                                                         "their keys: planner/selection/weights.py)")
    return_home: ReturnHome | None = Field(None, description="append a return to the start configuration")
    fl_mm_s: Number = Field(100.0, gt=0.0, description="linear feed of movl waypoints that give no fl_mm_s, mm/s")
    clamp_feed: Flag = Field(False, description="a feed above the robot's max TCP speed is lowered to it (with a "
                                                "warning) instead of being an error")
    sampling: Sampling = Sampling()
    limits: Limits = Limits()
    obstacles: list[Obstacle] = Field(default_factory=list, max_length=MAX_OBSTACLES,
                                      description="the fixed objects of the cell (planner/cell); a job file's "
                                                  "cell = \"cell.toml\" puts that file's [[obstacles]] first")
    self_collision: Flag | None = Field(None, description="check the arm against itself (default: when the job has "
                                                          "obstacles; planner/cell)")
    clearance_mm: Number = Field(10.0, ge=0.0, description="the least distance kept between the arm (links, tool) "
                                                           "and the obstacles, and between non-adjacent links, mm")
    waypoints: list[Waypoint] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_obstacles(self):
        errs = obstacle_name_problems(self.obstacles)
        if errs:
            raise ValueError(f"{errs[0][0]}: {errs[0][1]}")
        return self


# ------------------------------------------------------------------------------- loading
def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part == "[key]":       # pydantic's mark of a dict's key (the key itself is the part before)
            out += " (the key)"
        else:
            s = str(part)
            out += ("." if out else "") + (s if len(s) <= 60 else f"{s[:20]}...({len(s):,} characters)")
    return out


def _clean_msg(msg: str) -> str:
    return msg[len("Value error, "):] if msg.startswith("Value error, ") else msg


#: pydantic's words -> the job's, by error type ({unit}: from the field's name, {n}: the length given)
_WORDS = {"float_type": "expected a number{unit}", "finite_number": "expected a finite number{unit}",
          "string_type": "expected text", "bool_type": "expected true or false", "int_from_float": "expected an integer",
          "string_too_long": "{n} characters, above the limit of {max_length:,}",
          "string_pattern_mismatch": "expected one line of printable text (no control characters)"}
#: the error types whose message already shows the value given (or its length)
_SHOWS_VALUE = {"integer_type", "text_long", "list_length", "string_too_long"}
#: the unit a field's name ends with, for the words of a number's refusal
_UNITS = (("_mm_s", "mm/s"), ("_deg", "degrees"), ("_mm", "mm"), ("_kg", "kg"), ("_s", "seconds"))


def _unit(loc: tuple) -> str:
    name = next((x for x in reversed(loc) if isinstance(x, str)), "")
    return next((f" ({u})" for suffix, u in _UNITS if name.endswith(suffix)), "")


def problems(errors: list, drop: int = 0) -> list[tuple[str, str]]:
    """Pydantic's errors (``ValidationError.errors()``) as (location, message) pairs in the job's
    words: dotted paths with indices, the value given (:func:`show`: never a whole long text),
    validator names left out; ``drop`` leading parts of each location are left out too
    (FastAPI's ``body``)."""
    errs = []
    for e in errors:
        loc = _loc(tuple(x for x in e["loc"][drop:] if not (isinstance(x, str) and x.startswith("function-"))))
        msg = _clean_msg(e["msg"])
        inp = e.get("input")
        if e["type"] in _WORDS:
            msg = _WORDS[e["type"]].format(unit=_unit(e["loc"]), n=f"{len(inp):,}" if isinstance(inp, str) else "?",
                                           **(e.get("ctx") or {}))
        if e["type"] not in _SHOWS_VALUE and isinstance(inp, (int, float, str, bool)):
            msg += f", got {show(inp)}"
        errs.append((loc, msg))
    return errs


#: the length fields a job in metres (``units = "m"``) gives in metres: (path, key) per table
_LENGTHS = ((("work_frame",), "xyz_mm"), (("tool",), "xyz_mm"), (("tool",), "length_mm"), (("tool",), "radius_mm"),
            (("tool",), "cog_mm"), (("sampling",), "movl_step_mm"), ((), "fl_mm_s"), ((), "clearance_mm"))
_OB_LENGTHS = ("size_mm", "radius_mm", "length_mm", "xyz_mm")
_WP_LENGTHS = ("xyz_mm", "fl_mm_s", "approach_mm", "retract_mm", "approach_fl_mm_s", "retract_fl_mm_s")


def _from_metres(data: dict) -> dict:
    """A job given in metres (``units = "m"``) with its lengths in millimetres (the model's unit)."""
    out = dict(data)
    out["units"], out["converted_from"] = "mm", "m"     # an echo of the model reads back without scaling again

    def one(x):
        if not isinstance(x, (int, float)) or isinstance(x, bool):
            return x            # not a number: the model names it
        try:
            return float(x) * 1000.0
        except OverflowError:   # an int beyond a double: the model refuses it as not finite
            return x

    def scaled(v):
        return [one(x) for x in v] if isinstance(v, list) else one(v)
    table: Any    # a table of the job document (a dict of anything), or None where the path has none
    for path, key in _LENGTHS:
        table = out
        for p in path:
            if not isinstance(table.get(p), dict):
                table = None
                break
            table[p] = dict(table[p])
            table = table[p]
        if table is not None and key in table:
            table[key] = scaled(table[key])
    if isinstance(out.get("obstacles"), list):
        out["obstacles"] = [{**o, **{k: scaled(o[k]) for k in _OB_LENGTHS if k in o}} if isinstance(o, dict) else o
                            for o in out["obstacles"]]
    if isinstance(out.get("waypoints"), list):
        out["waypoints"] = [{**w, **{k: scaled(w[k]) for k in _WP_LENGTHS if k in w}} if isinstance(w, dict) else w
                            for w in out["waypoints"]]
    return out


def unit_warnings(job: Job) -> list[str]:
    """Likely unit mistakes of a job given in millimetres: every waypoint within 10 mm
    of the work origin (metres typed as mm?), or a tool shorter than 1 mm that is rotated."""
    if job.converted_from is not None:
        return []
    out = []
    far = max(math.sqrt(_dot(w.xyz_mm, w.xyz_mm)) for w in job.waypoints)
    if far < 10.0:
        out.append(f"waypoints: every waypoint is within {far:.3g} mm of the work origin: were they given in metres? "
                   f"(lengths are mm; say units = \"m\" for a job in metres)")
    t = job.tool
    if t.xyz_mm is not None and (t.rpy_deg is not None or t.quat_wxyz is not None):
        rotated = (t.rpy_deg is not None and any(abs(a) > 1e-9 for a in t.rpy_deg)) or \
            (t.quat_wxyz is not None and abs(abs(t.quat_wxyz[0]) - 1.0) > 1e-12)
        if rotated and math.sqrt(_dot(t.xyz_mm, t.xyz_mm)) < 1.0:
            out.append(f"tool.xyz_mm: a rotated tool {math.sqrt(_dot(t.xyz_mm, t.xyz_mm)):.3g} mm from the flange: was "
                       f"it given in metres? (lengths are mm)")
    return out


def parse_job(data: dict, *, source: str | None = None) -> Job:
    """Validate a job given as a dict (from TOML, JSON or HTTP). Raises :class:`JobError`.
    A job with ``units = "m"`` gives its lengths in metres; they are converted to millimetres."""
    if not isinstance(data, dict):
        raise JobError([("", f"expected a table/object at the top level, got {type(data).__name__}")], source)
    if "cell" in data:
        raise JobError([("cell", "a cell file is read with a job file (sixr plan, sixr batch), relative to it; here "
                                 "give its obstacles in the job's own [[obstacles]]")], source)
    if data.get("units") == "m":
        data = _from_metres(data)
    wps = data.get("waypoints")
    lim = data.get("limits", {}) if isinstance(data.get("limits", {}), dict) else {}
    max_wp = lim.get("max_waypoints", MAX_WAYPOINTS)
    if isinstance(wps, list) and isinstance(max_wp, int) and len(wps) > max_wp:
        raise JobError([("waypoints", f"{len(wps)} waypoints exceed the limit of {max_wp} (limits.max_waypoints)")], source)
    try:
        job = Job.model_validate(data)
    except ValidationError as exc:
        raise JobError(problems(exc.errors(include_url=False)), source) from None
    from .selection.weights import get_profile
    errs = _mesh_problems(job)
    for name in job.weights:    # the job's own profiles, checked now (not first when a plan selects)
        try:
            get_profile(name, job.weights)
        except JobError as exc:
            errs += exc.errors
    if errs:
        raise JobError(errs, source)
    return job


def _mesh_problems(job: Job) -> list[tuple[str, str]]:
    """Every mesh file of the job (obstacles, the tool) exists and loads (coal's reader)."""
    files = [(f"obstacles[{k}].file", f"{ob.name!r}: ", ob.file, ob.scale) for k, ob in enumerate(job.obstacles)
             if ob.file is not None]
    if job.tool.mesh is not None:
        files.append(("tool.mesh", "", job.tool.mesh, job.tool.mesh_scale))
    if not files:
        return []
    from .cell.shapes import load_mesh
    errs = []
    for where, who, f, scale in files:
        try:
            load_mesh(Path(f), scale / 1000.0)
        except ValueError as exc:
            errs.append((where, f"{who}{exc}"))
    return errs


def load_job(path: str | Path) -> Job:
    """Read a job from a ``.toml`` or ``.json`` file (UTF-8; nesting, duplicate keys and
    integers bounded as :mod:`planner.jobtext` says)."""
    from .jobtext import loads
    p = Path(path)
    if not p.is_file():
        raise JobError([("", f"job file {str(p)!r} does not exist")])
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise JobError([("", f"cannot parse: not UTF-8 text ({exc})")], str(p)) from None
    data = loads(text, "json" if p.suffix == ".json" else "toml", str(p))
    if isinstance(data, dict):
        # a relative robot path is relative to the job file
        if isinstance(data.get("robot"), str) and data["robot"].endswith(".toml"):
            data["robot"] = _relative_to(p, data["robot"])
        _resolve_files(data, p)
        if isinstance(data.get("cell"), str):
            cell = data.pop("cell")
            data["obstacles"] = _cell_obstacles(p, cell) + list(data.get("obstacles") or [])
    return parse_job(data, source=str(p))


def _relative_to(doc: Path, path: str) -> str:
    rp = Path(path)
    return str(rp if rp.is_absolute() else (doc.parent / rp).resolve())


def _resolve_files(data: dict, doc: Path) -> None:
    """The mesh files of a job or cell document (obstacles' ``file``, the tool's ``mesh``),
    made relative to the document's folder (in place)."""
    if isinstance(data.get("obstacles"), list):
        data["obstacles"] = [{**o, "file": _relative_to(doc, o["file"])} if isinstance(o, dict) and isinstance(o.get("file"), str)
                             else o for o in data["obstacles"]]
    tool = data.get("tool")
    if isinstance(tool, dict) and isinstance(tool.get("mesh"), str):
        data["tool"] = {**tool, "mesh": _relative_to(doc, tool["mesh"])}


class _CellFile(_Model):
    """A cell file: the ``[[obstacles]]`` that many jobs share (``cell = "cell.toml"`` in a job)."""

    obstacles: list[Obstacle] = Field(default_factory=list, max_length=MAX_OBSTACLES)


def _cell_obstacles(job_path: Path, cell: str) -> list:
    """The obstacles of a job's cell file (validated on their own, so that a message names the
    cell file and the obstacle's index in it), as plain dicts with their mesh files resolved."""
    from .jobtext import loads
    cp = Path(_relative_to(job_path, cell))
    if not cp.is_file():
        raise JobError([("cell", f"cell file {str(cp)!r} does not exist")], str(job_path))
    try:
        text = cp.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise JobError([("", f"cannot parse: not UTF-8 text ({exc})")], str(cp)) from None
    data = loads(text, "json" if cp.suffix == ".json" else "toml", str(cp))
    if not isinstance(data, dict):
        raise JobError([("", "expected a table/object with [[obstacles]] at the top level")], str(cp))
    if data.get("units") == "m":
        data = {k: v for k, v in _from_metres(data).items() if k not in ("units", "converted_from")}
    _resolve_files(data, cp)
    try:
        _CellFile.model_validate(data)
    except ValidationError as exc:
        raise JobError(problems(exc.errors(include_url=False)), str(cp)) from None
    return list(data.get("obstacles") or [])


# ------------------------------------------------------------------------------- resolving
def resolve_robot(job: Job):
    """The job's robot with its tool (``robots.RobotSpec``)."""
    import robots
    try:
        T = job.tool.T_flange_tcp()
        if T is not None:
            return robots.load(job.robot, T_flange_tcp=T)
        return robots.load(job.robot, tool_length_mm=job.tool.length_mm)
    except ValueError as exc:
        raise JobError([("robot", str(exc))]) from None


def start_joints(job: Job, robot) -> np.ndarray:
    """The start configuration (rad, controller joints), inside the limits."""
    if job.start_deg is None:
        return np.array(robot.home)
    q = np.radians(job.start_deg)
    for j in range(6):
        if not robot.lower[j] - 1e-9 <= q[j] <= robot.upper[j] + 1e-9:
            raise JobError([(f"start_deg[{j}]", f"{job.start_deg[j]:g} deg is outside the limits of "
                             f"{robot.joint_names[j]} [{math.degrees(robot.lower[j]):g}, {math.degrees(robot.upper[j]):g}]")])
    return q


def targets(job: Job) -> tuple[np.ndarray, np.ndarray]:
    """Base-frame TCP targets: ``(T_base_tcp (W, 4, 4), has_rotation (W,) bool)``.

    For an ``approach``-only waypoint the rotation is one with the given tool z axis (the
    candidates stage samples the free rotation about it).
    """
    T_base_work = job.work_frame.matrix()
    wps = job.waypoints
    W = len(wps)
    T = np.zeros((W, 4, 4))
    has_rot = np.ones(W, dtype=bool)
    noa = [(i, wp.noa) for i, wp in enumerate(wps) if wp.noa is not None]
    if noa:       # the n-o-a columns of every such waypoint at once (Noa.matrix, batched)
        T[[i for i, _ in noa], :3, :3] = np.array([(v.n, v.o, v.a) for _, v in noa], dtype=np.float64).transpose(0, 2, 1)
    for i, wp in enumerate(wps):
        if wp.noa is not None:
            continue
        R = wp.rotation()
        if R is None:
            R = frame_with_z(np.array(wp.approach, dtype=float))
            has_rot[i] = False
        T[i, :3, :3] = R
    if W:
        T[:, :3, 3] = np.array([wp.xyz_mm for wp in wps], dtype=float) / 1000.0
    T[:, 3, 3] = 1.0
    return T_base_work @ T, has_rot


def frame_with_z(a: np.ndarray) -> np.ndarray:
    """A deterministic right-handed rotation whose third column is the unit vector ``a``."""
    a = a / np.linalg.norm(a)
    ref = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = ref - (ref @ a) * a
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(a, x), a])
