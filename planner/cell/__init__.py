"""The cell: collision shapes of the arm, its tool and the obstacles, and the checks that use them.

Used by the candidates, the selection and the verifier through small functions
(:meth:`Cell.check_configs`, :func:`planner.cell.check.check_motions`,
:func:`planner.cell.check.check_path`); never by the program writers. The shapes and their
conventions are :mod:`planner.cell.shapes`'; the distances and the guarantee along motions
:mod:`planner.cell.check`'s.

**The arm.** Each URDF link (``base_link``, ``link1``..``link6``; the frames of
:func:`kinematics.pinocchio_model.urdf_link_frames`) carries a capsule along each of its drawn
segments (joint origin to the next joint origin, :func:`kinematics.pinocchio_model.visual_segments`)
with the link's radius from the robot file's ``[collision] radius_mm`` (a sphere where a link
has no segment: a joint housing), or the mesh the file names for it. The last segment, which
ends at the flange, ends its capsule's cap at the flange face (its segment stops one radius
short), so that nothing of the arm but the tool reaches past the flange; ``link6`` without a
segment of its own is the flange, held by that cap, and has no shape. A robot file without ``[collision]`` gets
every radius estimated as the drawing's (:func:`kinematics.pinocchio_model.segment_radius`),
and the plan says so.

**The tool** (``tool`` in messages, moving with ``link6``): the job's ``tool.mesh`` in the flange
frame, else a cylinder from the flange to the TCP of ``tool.radius_mm`` (default
:data:`DEFAULT_TOOL_RADIUS_MM`); none when the TCP is the flange.

**Pairs checked.** Every arm shape against every obstacle, except the links an obstacle lists in
its ``allowed_contacts``. Every two arm shapes, except: shapes of one link; adjacent links
(``link i`` and ``link i+1``, ``link6`` and ``tool``); the robot file's ``allowed_contacts``; and
the pairs closer than the clearance at the robot's home configuration (MoveIt's "default"
collisions: capsules that meet at a joint touch in every pose, so the pair can say nothing).
``base_link`` does not move: its distance to each obstacle is checked once, when the cell is
built, and an obstacle within the clearance of it is an error.

**Clearance.** ``clearance_mm`` of the job (default 10 mm): every checked pair is kept at least
that far apart, at the waypoints and along every move (:mod:`planner.cell.check`).

**When the cell is active.** When the job has obstacles, or says ``self_collision = true``; a
job without obstacles is planned as before (no self-collision check) unless it asks for one.
``self_collision = false`` with obstacles checks the arm against the obstacles only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .shapes import Shape, make_shape, segment_shape

#: the tool's cylinder radius when the job gives none (mm)
DEFAULT_TOOL_RADIUS_MM = 10.0
#: coal's GJK tolerance for the exact distances (m): its default, 1e-6, leaves errors of up to
#: ~2e-6 m between curved shapes (a capsule and a cylinder; tests/cell/test_urdf_collision.py)
GJK_TOLERANCE_M = 1e-9
#: the link names, in URDF frame order (index = frame)
LINKS = ("base_link", "link1", "link2", "link3", "link4", "link5", "link6")


@dataclass(frozen=True)
class ConfigCheck:
    """:meth:`Cell.check_configs` of N configurations: ``ok`` (N,) (every pair at least the
    clearance apart), ``min_dist`` (N,) the least pair distance (m; exact when below the
    refinement threshold, else a lower bound), ``pair`` (N,) which pair (-1: no pair is checked)."""

    ok: np.ndarray
    min_dist: np.ndarray
    pair: np.ndarray


class Cell:
    """The collision model of one job on one robot (build it with :func:`build_cell`).

    Attributes
    ----------
    robot : robots.RobotSpec
    shapes : list of Shape
        The arm's shapes (links and tool), in frames 0..6.
    obstacles : list of Shape
        The obstacles, in the robot base frame (frame -1).
    clearance : float
        m.
    pairs : (P, 2) int
        Checked pairs: indices into ``shapes + obstacles`` (the second of an environment pair
        is an obstacle).
    notes : list of str
        What the plan should say (estimated radii, pairs left out at home).
    """

    def __init__(self, robot, shapes: list[Shape], obstacles: list[Shape], clearance: float,
                 allowed: frozenset, notes: list[str], self_pairs: bool = True):
        from kinematics.pinocchio_model import joint_placements
        self.robot = robot
        self.shapes = shapes
        self.obstacles = obstacles
        self.clearance = float(clearance)
        self.notes = list(notes)
        self.R = len(shapes)
        self.frame_of = np.array([s.frame for s in shapes], dtype=int)
        self.p0 = np.array([s.p0 for s in shapes]).reshape(-1, 3)
        self.p1 = np.array([s.p1 for s in shapes]).reshape(-1, 3)
        obs_T = [s.T for s in obstacles]
        self.obs_p0 = np.array([s.p0 for s in obstacles]).reshape(-1, 3)
        self.obs_p1 = np.array([s.p1 for s in obstacles]).reshape(-1, 3)
        # each obstacle's bounding sphere (about its capsule's middle) for the first level of the broad phase
        self.obs_centre = 0.5 * (self.obs_p0 + self.obs_p1)
        self.obs_sphere = 0.5 * np.linalg.norm(self.obs_p1 - self.obs_p0, axis=1) + np.array(
            [s.radius for s in obstacles], dtype=float)
        boxes = [_aabb(s) for s in obstacles]
        self.obs_lo = np.array([lo for lo, _ in boxes]).reshape(-1, 3)
        self.obs_hi = np.array([hi for _, hi in boxes]).reshape(-1, 3)
        self.radius = np.array([s.radius for s in shapes + obstacles], dtype=float)
        self.names = [s.name for s in shapes + obstacles]
        self._geoms = [s.geometry() for s in shapes + obstacles]
        self._obs_T = obs_T
        self._shape_T = np.array([s.T for s in shapes]).reshape(-1, 4, 4)
        self._coal: tuple | None = None    # coal's request, result and the obstacles' transforms, on first use
        # motion radii: joint j (0-based) moves the shapes on frames >= j + 1
        self._placements = joint_placements(robot.chain)
        placements = self._placements[0]
        hop = np.array([np.linalg.norm(P[:3, 3]) for P in placements])      # frame m -> m + 1 origin
        ext = np.maximum(np.linalg.norm(self.p0, axis=1), np.linalg.norm(self.p1, axis=1)) + self.radius[:self.R]
        mr = np.zeros((6, self.R))
        for k, f in enumerate(self.frame_of):
            for j in range(min(f, 6)):
                mr[j, k] = hop[j + 1:f].sum() + ext[k]
        self.motion_radius = mr
        # the pairs
        pairs = []
        link_of = [_link_index(s.name) for s in shapes]
        for i in range(self.R if self_pairs else 0):
            for k in range(i + 1, self.R):
                a, b = link_of[i], link_of[k]
                if a == b or abs(a - b) <= 1 or tuple(sorted((shapes[i].name, shapes[k].name))) in allowed:
                    continue
                pairs.append((i, k))
        for o, ob in enumerate(obstacles):
            for i, s in enumerate(shapes):
                if s.name not in ob.allowed:
                    pairs.append((i, self.R + o))
        self._set_pairs(np.array(pairs, dtype=int).reshape(-1, 2))

    def _set_pairs(self, pairs: np.ndarray) -> None:
        self.pairs = pairs
        self.env_pairs = pairs[:, 1] >= self.R
        # (6, P): pair p's motion bound per unit of joint j (planner.cell.check.motion_bounds):
        # a link and an obstacle, every joint that moves the link; two links (frames fa <= fb),
        # the joints between them only (joint j + 1 moves frames >= j + 1), with the farther's radii
        pm = np.zeros((6, len(pairs)))
        for p, (a, b) in enumerate(pairs):
            if b >= self.R:
                pm[:, p] = self.motion_radius[:, a]
            else:
                lo, hi = sorted((a, b), key=lambda k: self.frame_of[k])
                for j in range(self.frame_of[lo], self.frame_of[hi]):
                    pm[j, p] = self.motion_radius[j, hi]
        self.pair_motion_radius = pm
        ex = np.array([s.exact for s in self.shapes + self.obstacles], dtype=bool)
        self.exact_pairs = ex[pairs[:, 0]] & ex[pairs[:, 1]] if len(pairs) else np.zeros(0, dtype=bool)

    def link_frames(self, q: np.ndarray) -> np.ndarray:
        """Base-frame poses of ``base_link``, ``link1``..``link6`` at controller joints ``q`` (N, 6):
        (N, 7, 4, 4): :func:`kinematics.pinocchio_model.urdf_link_frames` with the placements
        computed once."""
        from kinematics.pinocchio_model import urdf_link_frames
        return urdf_link_frames(self.robot, q, self._placements)[:, :7]

    def pair_names(self, p: int) -> tuple[str, str]:
        a, b = self.pairs[p]
        return self.names[a], self.names[b]

    def describe(self, p: int, d: float) -> str:
        """:func:`describe` of pair ``p`` at distance ``d`` (m)."""
        return describe(self.pair_names(p), d)

    def exact_distances(self, Fs: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """coal's distance of pairs ``cols`` at configurations ``rows`` (``Fs``: the shapes'
        link frames (N, R, 4, 4)); the shapes' poses are computed as one batch, the loop only
        calls coal."""
        import coal
        if self._coal is None:
            req = coal.DistanceRequest()
            req.gjk_tolerance = GJK_TOLERANCE_M
            self._coal = (req, coal.DistanceResult(), [coal.Transform3s(T[:3, :3], T[:3, 3]) for T in self._obs_T])
        req, res, obs_tf = self._coal
        R = self.R
        ia, ib = self.pairs[cols, 0], self.pairs[cols, 1]
        TA = Fs[rows, ia] @ self._shape_T[ia]
        env = ib >= R
        TB = np.empty_like(TA)
        TB[~env] = Fs[rows[~env], ib[~env]] @ self._shape_T[ib[~env]]
        RA, tA = np.ascontiguousarray(TA[:, :3, :3]), np.ascontiguousarray(TA[:, :3, 3])
        RB, tB = np.ascontiguousarray(TB[:, :3, :3]), np.ascontiguousarray(TB[:, :3, 3])
        geoms, tf, dist = self._geoms, coal.Transform3s, coal.distance
        out = np.empty(len(rows))
        for k, (a, b, e) in enumerate(zip(ia.tolist(), ib.tolist(), env.tolist())):
            res.clear()
            out[k] = dist(geoms[a], tf(RA[k], tA[k]), geoms[b], obs_tf[b - R] if e else tf(RB[k], tB[k]), req, res)
        return out

    def check_configs(self, q: np.ndarray, refine_below: float | None = None) -> ConfigCheck:
        """Each configuration's least pair distance and whether it keeps the clearance.

        With the default ``refine_below`` (the clearance: all the decision needs) a configuration
        is decided by its first pair proven closer than the clearance (capsule pairs from the
        numpy levels; otherwise coal on its pairs below the clearance, nearest bound first, until
        one is): ``min_dist``/``pair`` then name that pair (its exact distance), and for a
        configuration that keeps the clearance its least bound. With a larger ``refine_below``
        every distance below it is exact."""
        from .check import distances
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = len(q)
        if len(self.pairs) == 0:
            return ConfigCheck(ok=np.ones(n, dtype=bool), min_dist=np.full(n, np.inf), pair=np.full(n, -1))
        M = self.robot.chain.joint_map
        if n > 1 and np.array_equal(M, np.round(M)):
            # the geometry repeats every 2*pi of each joint (an integer joint map keeps D-H angles
            # 2*pi apart): the candidates' 2*pi equivalents are one pose, checked once
            key = np.round(np.mod(q, 2.0 * np.pi) * 1e9)
            key[key == np.round(2.0 * np.pi * 1e9)] = 0.0
            _, first, back = np.unique(key, axis=0, return_index=True, return_inverse=True)
            if len(first) < n:
                one = self.check_configs(q[first], refine_below)
                back = back.reshape(-1)
                return ConfigCheck(ok=one.ok[back], min_dist=one.min_dist[back], pair=one.pair[back])
        c = self.clearance
        if refine_below is not None and refine_below > c:
            D = distances(self, q, refine_below).d
        else:
            dist = distances(self, q, c, exact=False)
            D = dist.d
            Fs = dist.frames[:, self.frame_of]
            # open: below the clearance on a bound only (not exact)
            open_ = (D < c) & ~self.exact_pairs
            undecided = ~((D < c) & self.exact_pairs).any(axis=1) & open_.any(axis=1)
            while undecided.any():
                rows = np.flatnonzero(undecided)
                cols = np.argmin(np.where(open_[rows], D[rows], np.inf), axis=1)
                D[rows, cols] = self.exact_distances(Fs, rows, cols)
                open_[rows, cols] = False
                undecided[rows] = (D[rows, cols] >= c) & open_[rows].any(axis=1)
        k = np.argmin(D, axis=1)
        dmin = D[np.arange(n), k]
        return ConfigCheck(ok=dmin >= c, min_dist=dmin, pair=k)


def describe(names: tuple, d: float) -> str:
    """``'link3 and pillar 4.2 mm apart'``, or ``'link3 and pillar overlap (3.0 mm deep)'``: a pair
    of shapes (names) at distance ``d`` (m), as every message of the cell says it."""
    a, b = names
    return f"{a} and {b} overlap ({-d * 1e3:.1f} mm deep)" if d < 0 else f"{a} and {b} {d * 1e3:.1f} mm apart"


def _link_index(name: str) -> int:
    return LINKS.index(name) if name in LINKS else 7      # the tool: after link6


def _aabb(s: Shape) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned box around a shape in the base frame (obstacles: frame -1)."""
    T = s.T
    R, t = T[:3, :3], T[:3, 3]
    if s.kind == "box":
        half = np.abs(R) @ (np.asarray(s.dims) / 2.0)
        return t - half, t + half
    if s.kind == "sphere":
        return t - s.dims[0], t + s.dims[0]
    if s.kind in ("cylinder", "capsule"):
        r, h = s.dims[0], s.dims[1] / 2.0
        z = R[:, 2]
        ext = np.abs(z) * (h + (r if s.kind == "capsule" else 0.0)) + r * np.sqrt(np.clip(1.0 - z * z, 0.0, 1.0))
        return t - ext, t + ext
    from .shapes import load_mesh
    assert s.mesh is not None               # the only other kind
    _, v = load_mesh(s.mesh, s.dims[0])
    w = v @ R.T + t
    return w.min(axis=0), w.max(axis=0)


def arm_shapes(robot, tool_radius_mm: float | None = None, tool_mesh: str | None = None,
               tool_mesh_scale_mm: float = 1.0) -> tuple[list[Shape], frozenset, list[str]]:
    """The arm's shapes (links and tool), the robot file's allowed pairs and the notes (an
    estimated radius). Tool mesh coordinates are in mm (times ``tool_mesh_scale_mm``)."""
    from pathlib import Path

    from kinematics.pinocchio_model import _rx, _tr, segment_radius, visual_segments
    chain = robot.chain
    notes = []
    spec = getattr(robot, "collision", None)
    if spec is None:
        r = segment_radius(chain)
        radii = np.full(7, r)
        meshes: dict = {}
        allowed: frozenset = frozenset()
        notes.append(f"{robot.name} has no [collision] table: every link's capsule radius is estimated at "
                     f"{r * 1e3:.0f} mm (the drawing's); give the arm's own radii in its robot file")
    else:
        radii, meshes, allowed = spec.radius_m, dict(spec.meshes), spec.allowed
    segs = visual_segments(chain)
    T_l6_flange = _tr(x=chain.a[5]) @ _rx(chain.alpha[5])
    # the last drawn segment ends at the flange: its cap is kept behind the flange face
    last = max((f for f, link in enumerate(LINKS) if any(k == "link" for *_, k in segs.get(link, []))), default=None)
    shapes = []
    for f, link in enumerate(LINKS):
        if link in meshes:
            path, scale = meshes[link]
            shapes.append(make_shape(link, "mesh", f, np.eye(4), (scale,), mesh=Path(path)))
            continue
        own = [(p0, p1) for p0, p1, kind in segs.get(link, []) if kind == "link"]
        r = float(radii[f])
        if not own:
            if f == 6:          # link6 without a segment is the flange itself: the last segment's end holds it
                continue
            own = [(np.zeros(3), np.zeros(3))]
        for k, (p0, p1) in enumerate(own):
            if f == last and k == len(own) - 1:
                L = float(np.linalg.norm(p1 - p0))
                p1 = p0 + (p1 - p0) * (max(L - r, 0.0) / L)
            shapes.append(segment_shape(link, f, p0, p1, r))
    if tool_mesh is not None:
        shapes.append(make_shape("tool", "mesh", 6, T_l6_flange, (tool_mesh_scale_mm / 1000.0,), mesh=Path(tool_mesh)))
    else:
        T_l6_tcp = T_l6_flange @ chain.T_flange_tcp
        a, b = T_l6_flange[:3, 3], T_l6_tcp[:3, 3]
        if np.linalg.norm(b - a) > 1e-6:
            r = (tool_radius_mm if tool_radius_mm is not None else DEFAULT_TOOL_RADIUS_MM) / 1000.0
            from .shapes import axis_pose
            shapes.append(make_shape("tool", "cylinder", 6, axis_pose(a, b), (r, float(np.linalg.norm(b - a)))))
    return shapes, allowed, notes


def urdf_collision(robot, tool_radius_mm: float | None = None, tool_mesh: str | None = None,
                   tool_mesh_scale_mm: float = 1.0) -> list[tuple]:
    """The arm's collision shapes (:func:`arm_shapes`, the tool on ``link6``) as the plain tuples
    ``(link, kind, T_link_shape, dims, mesh)`` that :func:`kinematics.pinocchio_model.urdf` writes as
    ``<collision>`` elements: the URDF then carries exactly the shapes the cell checks."""
    shapes, _, _ = arm_shapes(robot, tool_radius_mm, tool_mesh, tool_mesh_scale_mm)
    return [(LINKS[s.frame], s.kind, s.T, s.dims, None if s.mesh is None else str(s.mesh)) for s in shapes]


def obstacle_shapes(job) -> list[Shape]:
    """The job's obstacles as shapes in the robot base frame (m)."""
    from pathlib import Path
    T_base_work = job.work_frame.matrix()
    out = []
    for ob in job.obstacles:
        T = ob.matrix()
        if ob.frame == "work":
            T = T_base_work @ T
        if ob.shape == "box":
            dims: tuple = tuple(x / 1000.0 for x in ob.size_mm)
        elif ob.shape == "cylinder":
            dims = (ob.radius_mm / 1000.0, ob.length_mm / 1000.0)
        elif ob.shape == "sphere":
            dims = (ob.radius_mm / 1000.0,)
        else:
            dims = (ob.scale / 1000.0,)
        out.append(make_shape(ob.name, ob.shape, -1, T, dims, mesh=Path(ob.file) if ob.file else None,
                              allowed=frozenset(ob.allowed_contacts)))
    return out


def cell_active(job) -> bool:
    """Whether the job is planned with its cell (:mod:`planner.cell`'s last paragraph)."""
    return bool(job.obstacles) or bool(getattr(job, "self_collision", None))


def self_checked(job) -> bool:
    """Whether the arm is checked against itself: ``self_collision``, default when the job has obstacles."""
    sc = getattr(job, "self_collision", None)
    return bool(job.obstacles) if sc is None else bool(sc)


def build_cell(job, robot) -> Cell | None:
    """The job's cell on ``robot`` (with the job's tool), or None when the job has none
    (:func:`cell_active`). Raises :class:`planner.errors.JobError` for an obstacle within the
    clearance of the fixed base, naming it."""
    from ..errors import JobError
    if not cell_active(job):
        return None
    t = job.tool
    shapes, allowed, notes = arm_shapes(robot, t.radius_mm, t.mesh, t.mesh_scale)
    cell = Cell(robot, shapes, obstacle_shapes(job), job.clearance_mm / 1000.0, allowed, notes, self_checked(job))
    if not len(cell.pairs):
        return cell
    from .check import distances
    D = distances(cell, np.asarray(robot.home, dtype=float)[None], refine_below=math.inf).d[0]
    base = [k for k in range(cell.R) if cell.shapes[k].frame == 0]
    errs = []
    keep = np.ones(len(cell.pairs), dtype=bool)
    dropped = []
    for p, (a, b) in enumerate(cell.pairs):
        fixed_a = a in base
        if b >= cell.R and fixed_a:           # base_link and an obstacle: fixed, checked now
            keep[p] = False
            if D[p] < cell.clearance:
                o = b - cell.R
                errs.append((f"obstacles[{o}]", f"{cell.names[b]!r} is within the clearance of the robot's base "
                                                f"({cell.describe(p, D[p])}; clearance_mm = {job.clearance_mm:g}): "
                                                f"move it, or lower clearance_mm"))
        elif b < cell.R and D[p] < cell.clearance:   # two arm shapes that meet at home
            keep[p] = False
            dropped.append("-".join(sorted(cell.pair_names(p))))
    if errs:
        raise JobError(errs)
    cell._set_pairs(cell.pairs[keep])
    if dropped:
        cell.notes.append(f"self-collision: {len(dropped)} link pair(s) closer than the clearance at the robot's home "
                          f"are not checked ({', '.join(sorted(set(dropped)))})")
    return cell


__all__ = ["Cell", "ConfigCheck", "describe", "build_cell", "cell_active", "self_checked", "arm_shapes", "urdf_collision", "obstacle_shapes",
           "LINKS",
           "DEFAULT_TOOL_RADIUS_MM"]
