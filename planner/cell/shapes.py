"""Collision shapes: what each one is, where it sits, and the capsule that bounds it.

A :class:`Shape` is a coal geometry (``box``, ``cylinder``, ``sphere``, ``capsule``, ``mesh``)
at a pose ``T`` in its *frame*: one of the URDF link frames of the arm
(:data:`kinematics.pinocchio_model.URDF_FRAME_NAMES`: 0 ``base_link`` (the base itself), 1..6
``link1..link6``) or, for an obstacle, the robot base frame. Conventions are coal's (and
URDF's): a box is centred with full edge lengths along its x, y, z; a cylinder and a capsule are
centred on their z axis with their full length along it (a capsule's length is that of its
segment, the hemispherical ends extend past it by the radius); a sphere is centred; a mesh is
in its file's own coordinates, times ``scale`` (to metres).

Every shape also carries a **bounding capsule** in its frame (segment ``p0 -> p1`` and radius,
possibly of length 0: a sphere) that contains it: the distance between two bounding capsules
is a lower bound of the distance between the shapes (exact for capsules and spheres), which
is what the cell's broad phase computes in numpy before it asks coal for an exact distance
(:mod:`planner.cell.check`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

#: the shape kinds of an obstacle or a tool, and what their size is
KINDS = ("box", "cylinder", "sphere", "capsule", "mesh")


@dataclass(frozen=True, eq=False)
class Shape:
    """One collision shape (see the module docstring).

    Attributes
    ----------
    name : str
        ``base_link``, ``link1``..``link6``, ``tool`` or the obstacle's name: every message about
        the shape uses it.
    kind : str
        One of :data:`KINDS`.
    frame : int
        The URDF link frame it moves with (0..6), or -1 for the robot base frame (an obstacle).
    T : (4, 4)
        Pose of the shape in its frame (m).
    dims : tuple of float
        ``box``: (x, y, z) full edge lengths; ``cylinder`` / ``capsule``: (radius, length);
        ``sphere``: (radius,); ``mesh``: (scale,). Metres.
    mesh : Path or None
        The mesh file (``kind == "mesh"``).
    p0, p1 : (3,)
        The bounding capsule's segment in the shape's frame (m).
    radius : float
        The bounding capsule's radius (m).
    exact : bool
        True when the bounding capsule *is* the shape (a capsule or a sphere): its numpy distance is exact.
    allowed : frozenset of str
        Names of the shapes it may touch (never checked against it).
    """

    name: str
    kind: str
    frame: int
    T: np.ndarray
    dims: tuple
    mesh: Path | None = None
    p0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    p1: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 0.0
    exact: bool = False
    allowed: frozenset = frozenset()

    def geometry(self):
        """The coal geometry (built on each call; :class:`planner.cell.Cell` keeps one per shape)."""
        import coal
        if self.kind == "box":
            return coal.Box(*self.dims)
        if self.kind == "cylinder":
            return coal.Cylinder(*self.dims)
        if self.kind == "capsule":
            return coal.Capsule(*self.dims)
        if self.kind == "sphere":
            return coal.Sphere(self.dims[0])
        assert self.mesh is not None        # a mesh shape has its file
        return load_mesh(self.mesh, self.dims[0])[0]


def load_mesh(path: Path, scale: float):
    """``(coal BVH model, vertices (V, 3) in metres)`` of a mesh file (STL, OBJ, DAE, ... :
    whatever coal's assimp reads). Raises ``ValueError`` naming the file when it cannot be read
    or has no triangles. A plan reads each mesh several times (the job's check, the shape's
    bounds, its box, coal's geometry): the file is read once per version (its path, size and
    modification time), the callers only read the result."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"mesh file {str(p)!r} does not exist")
    st = p.stat()
    return _read_mesh(str(p), float(scale), st.st_size, st.st_mtime_ns)


@lru_cache(maxsize=64)
def _read_mesh(path: str, scale: float, _size: int, _mtime_ns: int):
    import coal
    p = Path(path)
    try:
        model = coal.MeshLoader().load(str(p), np.full(3, float(scale)))
    except Exception as exc:      # coal raises a plain RuntimeError / ValueError from assimp
        text = str(exc)
        why = text.split("message:", 1)[1] if "message:" in text else text
        why = "; ".join(line.strip() for line in why.strip().splitlines()[:2] if line.strip())
        raise ValueError(f"cannot read mesh file {str(p)!r} ({why})") from None
    verts = np.array(model.vertices(), dtype=float).reshape(-1, 3)
    if model.num_tris == 0 or len(verts) == 0:
        raise ValueError(f"mesh file {str(p)!r} has no triangles")
    verts.setflags(write=False)           # shared by every caller of this version of the file
    return model, verts


def _pose(T, p0, p1):
    R, t = T[:3, :3], T[:3, 3]
    return R @ p0 + t, R @ p1 + t


def make_shape(name: str, kind: str, frame: int, T: np.ndarray, dims: tuple, mesh: Path | None = None,
               allowed: frozenset = frozenset()) -> Shape:
    """A :class:`Shape` with its bounding capsule computed from its kind and size."""
    T = np.array(T, dtype=float)
    if kind == "sphere":
        r, a, exact = dims[0], np.zeros(3), True
        p0, p1 = _pose(T, a, a)
    elif kind == "capsule":
        r, h, exact = dims[0], dims[1] / 2.0, True
        p0, p1 = _pose(T, np.array([0, 0, -h]), np.array([0, 0, h]))
    elif kind == "cylinder":        # the capsule of the same axis, radius and segment contains it
        r, h, exact = dims[0], dims[1] / 2.0, False
        p0, p1 = _pose(T, np.array([0, 0, -h]), np.array([0, 0, h]))
    elif kind == "box":             # along its longest edge, the radius of the other two's half-diagonal
        d = np.asarray(dims, dtype=float)
        k = int(np.argmax(d))
        others = [d[j] for j in range(3) if j != k]
        r, exact = 0.5 * math.hypot(*others), False
        e = np.zeros(3)
        e[k] = d[k] / 2.0
        p0, p1 = _pose(T, -e, e)
    elif kind == "mesh":
        if mesh is None:
            raise ValueError(f"{name}: a mesh shape needs its file")
        _, v = load_mesh(mesh, dims[0])
        lo, hi = v.min(axis=0), v.max(axis=0)
        c = (lo + hi) / 2.0
        r, exact = float(np.sqrt(((v - c) ** 2).sum(axis=1)).max()), False
        p0, p1 = _pose(T, c, c)
    else:
        raise ValueError(f"unknown shape kind {kind!r} (known: {', '.join(KINDS)})")
    return Shape(name=name, kind=kind, frame=frame, T=T, dims=tuple(float(x) for x in dims), mesh=mesh,
                 p0=np.asarray(p0, dtype=float), p1=np.asarray(p1, dtype=float), radius=float(r), exact=exact,
                 allowed=frozenset(allowed))


def segment_shape(name: str, frame: int, a: np.ndarray, b: np.ndarray, radius: float) -> Shape:
    """A capsule of ``radius`` along the segment ``a -> b`` of frame ``frame`` (a sphere at ``a``
    when the segment has no length)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = b - a
    L = float(np.linalg.norm(d))
    if L < 1e-9:
        T = np.eye(4)
        T[:3, 3] = a
        return make_shape(name, "sphere", frame, T, (radius,))
    return make_shape(name, "capsule", frame, axis_pose(a, b), (radius, L))


def axis_pose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A pose centred between ``a`` and ``b`` whose z axis points from ``a`` to ``b``."""
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    z = d / np.linalg.norm(d)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = ref - (ref @ z) * z
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = (np.asarray(a, dtype=float) + np.asarray(b, dtype=float)) / 2.0
    return T
