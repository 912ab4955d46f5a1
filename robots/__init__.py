"""The robot library: one TOML file per robot in ``robots/data/``.

``robots.load(name_or_path, tool_length_mm=...)`` validates a file and returns a frozen
:class:`RobotSpec`; ``robots.names()`` lists the library. Loading accepts any valid 6R chain in
the D-H form (six rows, finite numbers, a valid joint map and limits): the IK solver class is
not checked here but per robot by :func:`kinematics.ik.solver_class`, so forward kinematics,
the URDF and the pinocchio model work for every robot that loads. The file format is documented in
``robots/README.md``; every number carries a ``source``.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from kinematics.chain import Chain
from kinematics.errors import ChainError, KinematicsError, UserError
from kinematics.transforms import make_transform, rpy_to_matrix, trans_z

DATA_DIR = Path(__file__).resolve().parent / "data"


class RobotFileError(UserError):
    """A robot file that cannot be used; the message names the file, the key and the value."""


class RobotNotFoundError(RobotFileError):
    """A robot name that is neither in the library nor a file."""


@dataclass(frozen=True)
class LinkInertia:
    """Inertial data of one moving link (frame of D-H row ``i``), SI units."""

    mass_kg: float
    com_m: tuple[float, float, float]            # in the link's D-H frame
    inertia_kg_m2: tuple[float, ...]             # ixx, iyy, izz, ixy, ixz, iyz about the COM
    source: str


@dataclass(frozen=True)
class CartesianLimits:
    """TCP limits of linear moves (MOVL), SI units: the controller's own Cartesian limits.

    A linear move is timed along its Cartesian line at its programmed feed, capped at
    ``max_speed``, with the path acceleration and jerk limited to ``max_acc`` and ``max_jerk``;
    the orientation (rotation about the TCP) changes at no more than ``max_rot_speed``.

    Attributes
    ----------
    max_speed : float
        TCP path speed, m/s (file: ``max_speed_mm_s``).
    max_acc : float
        TCP path acceleration, m/s^2 (file: ``max_acc_mm_s2``).
    max_jerk : float
        TCP path jerk, m/s^3 (file: ``max_jerk_mm_s3``).
    max_rot_speed : float
        Orientation speed about the TCP, rad/s (file: ``max_rot_speed_deg_s``).
    source : str
        Where the numbers come from, or ``estimate: ...`` and why.
    """

    max_speed: float
    max_acc: float
    max_jerk: float
    max_rot_speed: float
    source: str


@dataclass(frozen=True)
class Datasheet:
    """The maker's published figures (the file's optional ``[datasheet]`` table), which
    ``sixr robot check`` (:mod:`robots.check`) compares with the file's kinematics.

    Attributes
    ----------
    reach_mm : float or None
        The maker's reach, mm.
    reach_of : {"wrist", "flange"} or None
        What the reach is measured to: the wrist point (KUKA's point P, ABB's axis 5, Fanuc's J5
        axis: from the J1 axis) or the flange centre (from the J1 axis). Given with ``reach_mm``.
    home_tcp_mm : (x, y, z) or None
        The TCP at ``[home]`` with the default tool, robot base frame, mm.
    source : str
        Where the numbers come from (data sheet name, edition, page).
    """

    reach_mm: float | None
    reach_of: str | None
    home_tcp_mm: tuple[float, float, float] | None
    source: str


#: The links that carry collision shapes, in the order of ``[collision] radius_mm`` (the URDF's link names).
COLLISION_LINKS = ("base_link", "link1", "link2", "link3", "link4", "link5", "link6")


@dataclass(frozen=True)
class CollisionSpec:
    """The arm's collision geometry (the file's ``[collision]`` table; :mod:`planner.cell` builds
    the shapes from it).

    Attributes
    ----------
    radius_m : (7,) array
        Capsule radius of each link of :data:`COLLISION_LINKS`, m (file: ``radius_mm``). The
        capsules run along the link's drawn segments (``kinematics.pinocchio_model.visual_segments``:
        joint origin to the next joint origin); a link without a segment is a sphere at its origin.
    allowed : frozenset of (str, str)
        Link pairs never checked against each other (file: ``allowed_contacts``), each sorted.
        Adjacent links are never checked either (:mod:`planner.cell` adds them).
    meshes : mapping link -> (path, scale)
        Links whose shape is a mesh file (file: ``[collision.meshes]``, a path relative to the
        robot file and an optional scale to metres) instead of the capsule.
    source : str
        Where the radii come from, or ``estimate: ...`` and why.
    """

    radius_m: np.ndarray
    allowed: frozenset
    meshes: Mapping[str, tuple[Path, float]]
    source: str


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """A validated robot: the chain with its tool, limits and provenance.

    Attributes
    ----------
    chain : kinematics.Chain
        D-H chain with the tool applied (``chain.T_flange_tcp``) and controller joint limits.
    max_vel, max_acc, max_jerk : (6,) arrays
        Joint limits in rad/s, rad/s^2, rad/s^3 (controller joints).
    max_torque : (6,) array or None
        Joint torque limits, N m (controller joints), when the file gives them.
    home : (6,) array
        The controller's home joints, rad.
    tool_length_m : float or None
        Tool length along the flange z, when the tool was given as a length.
    inertia : tuple of LinkInertia, or None
    sources : mapping (read-only)
        Where each group of numbers comes from (``"dh[2]"``, ``"joints[0]"``, ``"cartesian"``, ...).
    cartesian : CartesianLimits or None
        TCP limits of linear moves (the file's ``[cartesian]`` table). None when the file has no
        table: linear moves (MOVL) of that robot cannot be timed, and the planner says so.
    datasheet : Datasheet or None
        The maker's published figures (the file's ``[datasheet]`` table), for ``sixr robot check``.
    collision : CollisionSpec or None
        The collision geometry (the file's ``[collision]`` table); None when the file has none
        (:mod:`planner.cell` then estimates the radii and says so).
    """

    name: str
    title: str
    path: Path
    chain: Chain
    max_vel: np.ndarray
    max_acc: np.ndarray
    max_jerk: np.ndarray
    max_torque: np.ndarray | None
    home: np.ndarray
    tool_length_m: float | None
    default_tool_length_m: float
    inertia: tuple[LinkInertia, ...] | None
    sources: Mapping[str, str] = field(repr=False)
    cartesian: CartesianLimits | None = None
    datasheet: Datasheet | None = None
    collision: CollisionSpec | None = None

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.chain.joint_names

    @property
    def lower(self) -> np.ndarray:
        return self.chain.lower

    @property
    def upper(self) -> np.ndarray:
        return self.chain.upper

    def with_tool(self, *, tool_length_mm: float | None = None, T_flange_tcp=None) -> "RobotSpec":
        """The same robot with another tool (a length along the flange z, or a 4x4 in metres).

        Everything else (limits, ``cartesian``, inertia, sources) is kept: ``dataclasses.replace``
        copies every field but the chain and the tool length.
        """
        from dataclasses import replace
        if (tool_length_mm is None) == (T_flange_tcp is None):
            raise ValueError("with_tool: give exactly one of tool_length_mm or T_flange_tcp")
        if tool_length_mm is not None:
            L = _finite(tool_length_mm, "tool_length_mm") / 1000.0
            if L < 0:
                raise ValueError(f"tool_length_mm: expected a tool length >= 0 mm (along the flange z), "
                                 f"got {float(tool_length_mm):g}")
            return replace(self, chain=self.chain.with_tool(length_m=L), tool_length_m=L)
        return replace(self, chain=self.chain.with_tool(T_flange_tcp), tool_length_m=None)


def _finite(x, what: str) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected a number, got {x!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{what}: expected a finite number, got {x!r}")
    return v


def names() -> list[str]:
    """Names of the robots in the library, sorted (read again when the folder's mtime changes:
    a file added, removed or renamed; a service asks on every request)."""
    mtime = DATA_DIR.stat().st_mtime_ns
    if _NAMES[0] != mtime:
        _NAMES[:] = [mtime, sorted(p.stem for p in DATA_DIR.glob("*.toml"))]
    return list(_NAMES[1])


_NAMES: list = [None, []]   # [the folder's mtime, its names]


def resolve(name_or_path: str | Path) -> Path:
    """Library name or file path -> the TOML path (error lists the library when not found). A
    library name is the library's robot even where a file of that name is in the working
    directory (the service takes names only, and must never read such a file)."""
    p = Path(name_or_path)
    if isinstance(name_or_path, str) and p.name == name_or_path and (DATA_DIR / f"{name_or_path}.toml").is_file():
        return DATA_DIR / f"{name_or_path}.toml"
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise RobotFileError(f"robot file {str(p)!r} does not exist")
        return p
    cand = DATA_DIR / f"{name_or_path}.toml"
    if not cand.is_file():
        raise RobotNotFoundError(f"robot {str(name_or_path)!r} is not in the library (known: {', '.join(names())}) and is not a file")
    return cand


def load(name_or_path: str | Path, *, tool_length_mm: float | None = None, T_flange_tcp=None) -> RobotSpec:
    """Load and validate a robot.

    Parameters
    ----------
    name_or_path : str or Path
        A library name (``robots.names()``) or a path to a TOML file.
    tool_length_mm : float, optional
        Tool length along the flange z axis, mm. Default: the file's ``tool.default_length_mm``.
    T_flange_tcp : (4, 4) array, optional
        A full tool transform in metres instead of a length.
    """
    path = resolve(name_or_path)
    spec, key = _load_file(path)
    if tool_length_mm is not None or T_flange_tcp is not None:
        try:        # the tool's numbers as a key (a tool that is not numbers goes to with_tool's refusal)
            tkey = (key, tool_length_mm, None if T_flange_tcp is None else np.asarray(T_flange_tcp, dtype=float).tobytes())
        except (TypeError, ValueError):
            tkey = None
        tooled = _CACHE.get(tkey) if tkey is not None else None
        if tooled is None:
            try:
                tooled = spec.with_tool(tool_length_mm=tool_length_mm, T_flange_tcp=T_flange_tcp)
            except (ValueError, KinematicsError) as exc:
                raise RobotFileError(f"{path}: tool: {exc}") from None
            if tkey is not None:
                _keep(tkey, tooled)
        return tooled
    return spec


#: Parsed files by (absolute path, mtime_ns, size), and their tooled specs by (that key, the
#: tool's length, the tool's transform's bytes): a spec is immutable (frozen dataclasses,
#: read-only arrays), so one parse, or one tooled chain, serves every later load until the file
#: changes. The planner loads its robot once per plan, and parsing is ~1 ms, a tenth of a small
#: plan; the service loads one per request, with the request's tool (~0.1 ms a tooled chain).
_CACHE: dict[tuple, RobotSpec] = {}
_CACHE_MAX = 256


def _keep(key: tuple, spec: RobotSpec) -> None:
    if len(_CACHE) >= _CACHE_MAX:
        _CACHE.clear()
    _CACHE[key] = spec


def _load_file(path: Path) -> tuple[RobotSpec, tuple]:
    """The file's spec and its cache key."""
    st = path.stat()
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    spec = _CACHE.get(key)
    if spec is None:
        try:
            with open(path, "rb") as fh:
                doc = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise RobotFileError(f"{path}: not valid TOML: {exc}") from None
        spec = _parse(doc, path)
        _keep(key, spec)
    return spec, key


# ----------------------------------------------------------------------------- parsing
_TOP = {"name", "title", "source", "base", "dh", "joints", "tool", "home", "inertia", "cartesian", "datasheet", "collision",
        "notes"}
_BASE = {"xyz_mm", "rpy_deg", "source"}
_DH = {"b_mm", "theta_offset_deg", "a_mm", "alpha_deg", "source"}
_JOINT = {"name", "sign", "min_deg", "max_deg", "max_vel_deg_s", "max_acc_deg_s2", "max_jerk_deg_s3", "max_torque_nm",
          "couple", "source"}
_TOOL = {"default_length_mm", "source"}
_HOME = {"joints_deg", "source"}
_INERTIA = {"mass_kg", "com_mm", "inertia_kg_m2", "source"}
_CARTESIAN = {"max_speed_mm_s", "max_acc_mm_s2", "max_jerk_mm_s3", "max_rot_speed_deg_s", "source"}
_DATASHEET = {"reach_mm", "reach_of", "home_tcp_mm", "source"}
_COLLISION = {"radius_mm", "allowed_contacts", "meshes", "source"}
#: what a data sheet's reach is measured to (robots.check compares each with its own maximum)
REACH_OF = ("wrist", "flange")


class _Ctx:
    def __init__(self, path: Path):
        self.path = path

    def err(self, key: str, msg: str) -> RobotFileError:
        return RobotFileError(f"{self.path}: {key}: {msg}")

    def keys(self, tbl: dict, where: str, allowed: set[str], required: set[str]) -> None:
        if not isinstance(tbl, dict):
            raise self.err(where, f"expected a table, got {type(tbl).__name__}")
        unknown = sorted(set(tbl) - allowed)
        if unknown:
            raise self.err(where, f"unknown key(s) {', '.join(unknown)} (allowed: {', '.join(sorted(allowed))})")
        missing = sorted(required - set(tbl))
        if missing:
            raise self.err(where, f"missing key(s) {', '.join(missing)}")
        if "source" in allowed and not (isinstance(tbl.get("source"), str) and tbl["source"].strip()):
            raise self.err(f"{where}.source", "every group of numbers needs a non-empty source string")

    def num(self, tbl: dict, where: str, key: str, *, positive: bool = False, nonneg: bool = False) -> float:
        v = tbl[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.err(f"{where}.{key}", f"expected a finite number, got {v!r}")
        if positive and not v > 0:
            raise self.err(f"{where}.{key}", f"expected > 0, got {v!r}")
        if nonneg and v < 0:
            raise self.err(f"{where}.{key}", f"expected >= 0, got {v!r}")
        return float(v)

    def vec(self, tbl: dict, where: str, key: str, n: int) -> list[float]:
        v = tbl[key]
        if not isinstance(v, list) or len(v) != n:
            raise self.err(f"{where}.{key}", f"expected a list of {n} numbers, got {v!r}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise self.err(f"{where}.{key}[{i}]", f"expected a finite number, got {x!r}")
            out.append(float(x))
        return out


def _parse(doc: dict, path: Path) -> RobotSpec:
    c = _Ctx(path)
    c.keys(doc, "(top level)", _TOP, {"name", "title", "source", "base", "dh", "joints", "tool"})
    name = doc["name"]
    if not isinstance(name, str) or not name:
        raise c.err("name", f"expected a non-empty string, got {name!r}")
    if path.parent == DATA_DIR and name != path.stem:
        raise c.err("name", f"{name!r} must equal the file name {path.stem!r}")
    sources: dict[str, str] = {"robot": doc["source"]}

    base = doc["base"]
    c.keys(base, "base", _BASE, {"xyz_mm", "source"})
    xyz = np.array(c.vec(base, "base", "xyz_mm", 3)) / 1000.0
    rpy = np.radians(c.vec(base, "base", "rpy_deg", 3)) if "rpy_deg" in base else np.zeros(3)
    T_base_0 = make_transform(rpy_to_matrix(rpy), xyz)
    sources["base"] = base["source"]

    rows = doc["dh"]
    if not isinstance(rows, list) or len(rows) != 6:
        raise c.err("dh", f"expected 6 [[dh]] rows (joints 1..6), got {len(rows) if isinstance(rows, list) else rows!r}")
    b, off, a, alpha = [], [], [], []
    for i, row in enumerate(rows):
        w = f"dh[{i}]"
        c.keys(row, w, _DH, _DH)
        b.append(c.num(row, w, "b_mm") / 1000.0)
        off.append(math.radians(c.num(row, w, "theta_offset_deg")))
        a.append(c.num(row, w, "a_mm") / 1000.0)
        alpha.append(math.radians(c.num(row, w, "alpha_deg")))
        sources[w] = row["source"]

    joints = doc["joints"]
    if not isinstance(joints, list) or len(joints) != 6:
        raise c.err("joints", f"expected 6 [[joints]] entries, got {len(joints) if isinstance(joints, list) else joints!r}")
    M = np.zeros((6, 6))
    lo, hi, vel, acc, jerk, torque, jn = [], [], [], [], [], [], []
    for i, j in enumerate(joints):
        w = f"joints[{i}]"
        c.keys(j, w, _JOINT, _JOINT - {"couple", "max_torque_nm"})
        if not isinstance(j["name"], str) or not j["name"]:
            raise c.err(f"{w}.name", f"expected a non-empty string, got {j['name']!r}")
        jn.append(j["name"])
        if j["sign"] not in (1, -1) or isinstance(j["sign"], bool):
            raise c.err(f"{w}.sign", f"expected 1 or -1, got {j['sign']!r}")
        M[i, i] = j["sign"]
        if "couple" in j:
            cp = j["couple"]
            if not isinstance(cp, dict) or set(cp) != {"joint", "factor"}:
                raise c.err(f"{w}.couple", f"expected {{ joint = J, factor = +-1 }}, got {cp!r}")
            jj, f = cp["joint"], cp["factor"]
            if not isinstance(jj, int) or not 1 <= jj <= i:
                raise c.err(f"{w}.couple.joint", f"expected an earlier joint number 1..{i}, got {jj!r}")
            if f not in (1, -1) or isinstance(f, bool):
                raise c.err(f"{w}.couple.factor", f"expected 1 or -1, got {f!r}")
            M[i, jj - 1] = f
        mn, mx = c.num(j, w, "min_deg"), c.num(j, w, "max_deg")
        if not mn < mx:
            raise c.err(f"{w}.min_deg", f"min_deg {mn} must be below max_deg {mx}")
        lo.append(math.radians(mn))
        hi.append(math.radians(mx))
        vel.append(math.radians(c.num(j, w, "max_vel_deg_s", positive=True)))
        acc.append(math.radians(c.num(j, w, "max_acc_deg_s2", positive=True)))
        jerk.append(math.radians(c.num(j, w, "max_jerk_deg_s3", positive=True)))
        torque.append(c.num(j, w, "max_torque_nm", positive=True) if "max_torque_nm" in j else math.nan)
        sources[w] = j["source"]

    tool = doc["tool"]
    c.keys(tool, "tool", _TOOL, _TOOL)
    tool_len = c.num(tool, "tool", "default_length_mm") / 1000.0
    sources["tool"] = tool["source"]

    try:
        chain = Chain.create(name, b, off, a, alpha, T_base_0=T_base_0, T_flange_tcp=trans_z(tool_len),
                             joint_map=M, lower=lo, upper=hi, joint_names=jn)
    except (ChainError, KinematicsError) as exc:
        raise c.err("dh", str(exc)) from None
    # No kinematic class is required here: any valid 6R chain loads (FK, URDF, pinocchio). The
    # IK solver class is decided per robot (kinematics.ik.solver_class); IK of a chain no solver
    # handles raises a ChainError naming the robot and the failed class tests.

    home = np.zeros(6)
    if "home" in doc:
        c.keys(doc["home"], "home", _HOME, _HOME)
        home = np.radians(c.vec(doc["home"], "home", "joints_deg", 6))
        sources["home"] = doc["home"]["source"]
        for i in range(6):
            if not lo[i] - 1e-12 <= home[i] <= hi[i] + 1e-12:
                raise c.err(f"home.joints_deg[{i}]", f"{math.degrees(home[i]):g} deg is outside the limits of {jn[i]} [{math.degrees(lo[i]):g}, {math.degrees(hi[i]):g}]")

    inertia = None
    if "inertia" in doc:
        links = doc["inertia"]
        if not isinstance(links, list) or len(links) != 6:
            raise c.err("inertia", "expected 6 [[inertia]] entries (links 1..6)")
        inertia_list = []
        for i, l in enumerate(links):
            w = f"inertia[{i}]"
            c.keys(l, w, _INERTIA, _INERTIA)
            m = c.num(l, w, "mass_kg", positive=True)
            com = tuple(x / 1000.0 for x in c.vec(l, w, "com_mm", 3))
            I = tuple(c.vec(l, w, "inertia_kg_m2", 6))
            Im = np.array([[I[0], I[3], I[4]], [I[3], I[1], I[5]], [I[4], I[5], I[2]]])
            if np.linalg.eigvalsh(Im).min() <= 0:
                raise c.err(f"{w}.inertia_kg_m2", f"inertia tensor {I} is not positive definite")
            inertia_list.append(LinkInertia(m, com, I, l["source"]))  # type: ignore[arg-type]  # com: 3 values (c.vec), mypy types tuple() as tuple[float, ...]
        inertia = tuple(inertia_list)

    cartesian = None
    if "cartesian" in doc:
        cart = doc["cartesian"]
        c.keys(cart, "cartesian", _CARTESIAN, _CARTESIAN)
        cartesian = CartesianLimits(
            max_speed=c.num(cart, "cartesian", "max_speed_mm_s", positive=True) / 1000.0,
            max_acc=c.num(cart, "cartesian", "max_acc_mm_s2", positive=True) / 1000.0,
            max_jerk=c.num(cart, "cartesian", "max_jerk_mm_s3", positive=True) / 1000.0,
            max_rot_speed=math.radians(c.num(cart, "cartesian", "max_rot_speed_deg_s", positive=True)),
            source=cart["source"])
        sources["cartesian"] = cart["source"]

    datasheet = _datasheet(c, doc["datasheet"]) if "datasheet" in doc else None
    if datasheet is not None:
        sources["datasheet"] = datasheet.source

    collision = _collision(c, doc["collision"], path) if "collision" in doc else None
    if collision is not None:
        sources["collision"] = collision.source

    vel_a, acc_a, jerk_a = (np.array(x) for x in (vel, acc, jerk))
    tq = np.array(torque)
    if np.isnan(tq).any() and not np.isnan(tq).all():
        raise c.err("joints", "max_torque_nm: give it for every joint or for none")
    torque_a = None if np.isnan(tq).all() else tq
    for arr in (vel_a, acc_a, jerk_a, home) + ((torque_a,) if torque_a is not None else ()):
        arr.setflags(write=False)
    return RobotSpec(name=name, title=str(doc["title"]), path=path, chain=chain, max_vel=vel_a, max_acc=acc_a,
                     max_jerk=jerk_a, max_torque=torque_a, home=home, tool_length_m=tool_len, default_tool_length_m=tool_len,
                     inertia=inertia, sources=MappingProxyType(sources), cartesian=cartesian,
                     datasheet=datasheet, collision=collision)


def _datasheet(c: _Ctx, tbl) -> Datasheet:
    """The ``[datasheet]`` table: ``source`` and at least one figure; ``reach_mm`` and ``reach_of``
    together."""
    c.keys(tbl, "datasheet", _DATASHEET, {"source"})
    if "reach_mm" not in tbl and "home_tcp_mm" not in tbl:
        raise c.err("datasheet", "give at least one figure: reach_mm (with reach_of) or home_tcp_mm")
    reach = reach_of = None
    if ("reach_mm" in tbl) != ("reach_of" in tbl):
        raise c.err("datasheet", "reach_mm and reach_of go together (reach_of: what the reach is measured to)")
    if "reach_mm" in tbl:
        reach = c.num(tbl, "datasheet", "reach_mm", positive=True)
        reach_of = tbl["reach_of"]
        if reach_of not in REACH_OF:
            raise c.err("datasheet.reach_of", f"expected one of {', '.join(map(repr, REACH_OF))}, got {reach_of!r}")
    home = tuple(c.vec(tbl, "datasheet", "home_tcp_mm", 3)) if "home_tcp_mm" in tbl else None
    return Datasheet(reach_mm=reach, reach_of=reach_of, home_tcp_mm=home, source=tbl["source"])  # type: ignore[arg-type]  # 3 values (c.vec)


def _collision(c: _Ctx, tbl, path: Path) -> CollisionSpec:
    """The ``[collision]`` table: ``radius_mm`` (one per link of :data:`COLLISION_LINKS`, > 0),
    optional ``allowed_contacts`` (pairs of those link names) and ``[collision.meshes]``
    (link -> ``{file, scale}`` or a path; files relative to the robot file, existing)."""
    c.keys(tbl, "collision", _COLLISION, {"radius_mm", "source"})
    radii = c.vec(tbl, "collision", "radius_mm", len(COLLISION_LINKS))
    for k, r in enumerate(radii):
        if not r > 0:
            raise c.err(f"collision.radius_mm[{k}]", f"the radius of {COLLISION_LINKS[k]}: expected > 0 mm, got {r!r}")
    allowed = set()
    pairs = tbl.get("allowed_contacts", [])
    if not isinstance(pairs, list):
        raise c.err("collision.allowed_contacts", f"expected a list of [link, link] pairs, got {pairs!r}")
    names = COLLISION_LINKS + ("tool",)
    for k, pair in enumerate(pairs):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(x, str) for x in pair)):
            raise c.err(f"collision.allowed_contacts[{k}]", f"expected a pair of link names, got {pair!r}")
        for x in pair:
            if x not in names:
                raise c.err(f"collision.allowed_contacts[{k}]", f"unknown link {x!r} (links: {', '.join(names)})")
        if pair[0] == pair[1]:
            raise c.err(f"collision.allowed_contacts[{k}]", f"a link with itself ({pair[0]!r})")
        allowed.add(tuple(sorted(pair)))
    meshes = {}
    mtbl = tbl.get("meshes", {})
    if not isinstance(mtbl, dict):
        raise c.err("collision.meshes", f"expected a table of link = {{file, scale}}, got {mtbl!r}")
    for link, m in mtbl.items():
        w = f"collision.meshes.{link}"
        if link not in COLLISION_LINKS:
            raise c.err(w, f"unknown link (links: {', '.join(COLLISION_LINKS)})")
        if isinstance(m, str):
            m = {"file": m}
        c.keys(m, w, {"file", "scale"}, {"file"})
        if not isinstance(m["file"], str) or not m["file"]:
            raise c.err(f"{w}.file", f"expected a path, got {m['file']!r}")
        f = Path(m["file"])
        f = f if f.is_absolute() else (path.parent / f).resolve()
        if not f.is_file():
            raise c.err(f"{w}.file", f"mesh file {str(f)!r} does not exist")
        scale = c.num(m, w, "scale", positive=True) if "scale" in m else 1.0
        meshes[link] = (f, scale)
    radius_m = np.array(radii) / 1000.0
    radius_m.setflags(write=False)
    return CollisionSpec(radius_m=radius_m, allowed=frozenset(allowed), meshes=MappingProxyType(meshes), source=tbl["source"])


__all__ = ["load", "names", "resolve", "RobotSpec", "RobotFileError", "LinkInertia", "CartesianLimits", "Datasheet",
           "CollisionSpec", "COLLISION_LINKS",
           "REACH_OF", "DATA_DIR"]
