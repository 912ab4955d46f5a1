"""A pinocchio model and URDF text built from the same :class:`~kinematics.chain.Chain`.

Used as an independent oracle for FK (tests), and later for Jacobians and inverse dynamics.
The D-H row ``A_i = Trans(0,0,b_i) Rz(theta_i) Trans(a_i,0,0) Rx(alpha_i)`` is split so that
joint ``i`` is a revolute joint about its own z axis, placed at
``Trans(a_{i-1},0,0) Rx(alpha_{i-1}) Trans(0,0,b_i) Rz(theta_offset_i)`` in its parent (the
first at ``T_base_0 Trans(0,0,b_1) Rz(theta_offset_1)``). The model's configuration is the
D-H joint variable ``theta - theta_offset = M q`` (``M`` = ``chain.joint_map``); use
:func:`pinocchio_q` to map controller joints. pinocchio is imported only here.
"""

from __future__ import annotations

import math

import numpy as np

from .chain import Chain
from .fk import chain_of
from .tolerances import MIN_SEGMENT_M
from .transforms import matrix_to_rpy


def _xml_escape(text: str, quote: bool = False) -> str:
    """``xml.sax.saxutils.escape(text)`` (``&``, ``<``, ``>``; with ``quote`` also ``"``), without
    its import: xml.sax.saxutils imports urllib.request, http.client and ssl, 20-37 ms of every
    cold plan that writes an MCAP log (tested against it)."""
    text = text.replace("&", "&amp;").replace(">", "&gt;").replace("<", "&lt;")
    return text.replace('"', "&quot;") if quote else text


def _rz(t: float) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(t), math.sin(t)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def _rx(t: float) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(t), math.sin(t)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def _tr(x: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[0, 3], T[2, 3] = x, z
    return T


def joint_placements(chain: Chain) -> tuple[list[np.ndarray], np.ndarray]:
    """Placements of joints 1..6 in their parent frames, and of the TCP in the last joint frame."""
    out = []
    prev_tail = chain.T_base_0
    for i in range(6):
        out.append(prev_tail @ _tr(z=chain.b[i]) @ _rz(chain.theta_offset[i]))
        prev_tail = _tr(x=chain.a[i]) @ _rx(chain.alpha[i])
    return out, prev_tail @ chain.T_flange_tcp


def link_inertia_in_joint_frame(chain: Chain, i: int, link) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, COM (3,) and inertia about the COM (3, 3) of link ``i`` in joint ``i``'s frame.

    The robot file gives them in D-H frame ``i``, which is the joint frame (after ``Rz(q)``)
    times ``Trans(a_i,0,0) Rx(alpha_i)``.
    """
    tail = _tr(x=chain.a[i]) @ _rx(chain.alpha[i])
    com = tail[:3, :3] @ np.array(link.com_m) + tail[:3, 3]
    I = link.inertia_kg_m2
    Ic = np.array([[I[0], I[3], I[4]], [I[3], I[1], I[5]], [I[4], I[5], I[2]]])
    return float(link.mass_kg), com, tail[:3, :3] @ Ic @ tail[:3, :3].T


#: The frames of :func:`urdf_link_frames`, and the parent of each (the tree of the URDF).
URDF_FRAME_NAMES = ("base_link", "link1", "link2", "link3", "link4", "link5", "link6", "tcp")
URDF_FRAME_PARENTS = ("base", "base_link", "link1", "link2", "link3", "link4", "link5", "link6")


def urdf_link_frames(robot, q, placements=None) -> np.ndarray:
    """Base-frame poses of the URDF's links for controller joints ``q`` (M, 6): (M, 8, 4, 4) in
    :data:`URDF_FRAME_NAMES` order (``base_link`` is the base itself). Link i is its joint's
    frame: the parent link times the joint placement times ``Rz((M q)_i)``; numpy only, the same
    chain as :func:`urdf` (tests check it against pinocchio's model of that URDF).
    ``placements``: :func:`joint_placements` of the chain, when the caller keeps them (many calls)."""
    chain = chain_of(robot)
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    n = len(q)
    placements, T_last_tcp = joint_placements(chain) if placements is None else placements
    qv = q @ chain.joint_map.T
    out = np.empty((n, 8, 4, 4))
    out[:, 0] = np.eye(4)
    T = np.broadcast_to(np.eye(4), (n, 4, 4))
    c, s_ = np.cos(qv), np.sin(qv)
    for i in range(6):
        Rz = np.zeros((n, 4, 4))
        Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1] = c[:, i], -s_[:, i], s_[:, i], c[:, i]
        Rz[:, 2, 2] = Rz[:, 3, 3] = 1.0
        T = T @ placements[i] @ Rz
        out[:, i + 1] = T
    out[:, 7] = T @ T_last_tcp
    return out


def pinocchio_q(robot, q) -> np.ndarray:
    """Controller joints -> the model's configuration (the D-H joint variables)."""
    chain = chain_of(robot)
    return np.asarray(q, dtype=np.float64) @ chain.joint_map.T


def build_model(robot):
    """``(model, tcp_frame_id)``: a ``pinocchio.Model`` of the chain with a ``tcp`` frame.

    Link inertias come from ``robot.inertia`` when the robot file has them (in each D-H link
    frame, converted to the joint frame); otherwise each link gets a small placeholder
    inertia so that dynamics calls do not fail (FK does not use it).
    """
    import pinocchio as pin

    chain = chain_of(robot)
    inertia = getattr(robot, "inertia", None)
    model = pin.Model()
    model.name = chain.name
    placements, T_last_tcp = joint_placements(chain)
    parent = 0
    for i in range(6):
        M = placements[i]
        jid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(M[:3, :3], M[:3, 3]), f"joint{i + 1}",
                             np.array([1e3]), np.array([1e3]), np.array([-1e3]), np.array([1e3]))
        if inertia is not None:
            mass, com, Ij = link_inertia_in_joint_frame(chain, i, inertia[i])
            model.appendBodyToJoint(jid, pin.Inertia(mass, com, Ij), pin.SE3.Identity())
        else:
            model.appendBodyToJoint(jid, pin.Inertia(1e-3, np.zeros(3), 1e-6 * np.eye(3)), pin.SE3.Identity())
        parent = jid
    fid = model.addFrame(pin.Frame("tcp", parent, 0, pin.SE3(T_last_tcp[:3, :3], T_last_tcp[:3, 3]), pin.FrameType.OP_FRAME))
    return model, fid


def pinocchio_fk(robot, q, model=None, fid=None) -> np.ndarray:
    """``T_base_tcp`` from pinocchio for one controller joint vector (the oracle for tests)."""
    import pinocchio as pin

    if model is None:
        model, fid = build_model(robot)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pinocchio_q(robot, q))
    return np.array(data.oMf[fid].homogeneous)


#: Colours (URDF ``rgba``) of the visual geometry: links, joint housings, the tool (flange -> TCP).
VISUAL_COLOURS = {"sixr_link": "0.91 0.56 0.16 1", "sixr_joint": "0.25 0.27 0.3 1", "sixr_tool": "0.55 0.62 0.7 1"}


def visual_segments(chain: Chain) -> dict[str, list[tuple[np.ndarray, np.ndarray, str]]]:
    """The straight segments drawn for each URDF link, ``{link: [(p0, p1, kind), ...]}`` with the
    end points in that link's own frame (m) and ``kind`` ``"link"`` or ``"tool"``.

    ``base_link`` runs from the base origin to joint 1; link ``i`` from its joint's origin to the
    next joint's origin (the placement of joint ``i + 1`` in link ``i``); ``link6`` from joint 6 to the
    flange, then the tool from the flange to the TCP. Segments shorter than :data:`MIN_SEGMENT_M`
    are left out. The end points are therefore the successive :func:`urdf_link_frames` origins.
    """
    placements, T_last_tcp = joint_placements(chain)
    zero = np.zeros(3)
    out: dict[str, list] = {"base_link": [(zero, placements[0][:3, 3], "link")]}
    for i in range(5):
        out[f"link{i + 1}"] = [(zero, placements[i + 1][:3, 3], "link")]
    T_last_flange = _tr(x=chain.a[5]) @ _rx(chain.alpha[5])
    out["link6"] = [(zero, T_last_flange[:3, 3], "link"), (T_last_flange[:3, 3], T_last_tcp[:3, 3], "tool")]
    return {k: [(np.array(p0, dtype=float), np.array(p1, dtype=float), kind) for p0, p1, kind in v
                if np.linalg.norm(np.subtract(p1, p0)) > MIN_SEGMENT_M] for k, v in out.items()}


def segment_radius(chain: Chain) -> float:
    """Cylinder radius (m) for the drawing: 4 % of the longest D-H offset, within [15, 60] mm."""
    longest = float(max(np.max(np.abs(chain.a)), np.max(np.abs(chain.b))))
    return float(np.clip(0.04 * longest, 0.015, 0.06))


def _segment_pose(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, float]:
    """Pose of a URDF cylinder (centred, along its z) that spans ``p0 -> p1``, and its length."""
    d = p1 - p0
    length = float(np.linalg.norm(d))
    z = d / length
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = ref - (ref @ z) * z
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = (p0 + p1) / 2.0
    return T, length


def urdf_limits(chain: Chain) -> tuple[np.ndarray, np.ndarray]:
    """Limits of the URDF's joint values (rad): the controller limits where the URDF value is
    the controller joint (diagonal map); for coupled joints, whose URDF value is a D-H variable
    ``(M q)_i``, the range it spans over the controller limit box (the tightest interval that
    still admits every legal configuration, so a viewer that clamps draws the arm right)."""
    if chain.is_diagonal_map:
        return np.array(chain.lower), np.array(chain.upper)
    M = chain.joint_map
    a, b = M * chain.lower, M * chain.upper     # (6, 6): row i, joint j
    return np.minimum(a, b).sum(axis=1), np.maximum(a, b).sum(axis=1)


#: the collision shape kinds :func:`urdf` writes (``planner.cell.shapes.KINDS``)
COLLISION_KINDS = ("capsule", "sphere", "cylinder", "box", "mesh")


def _collision_elements(link: str, shapes: list, origin) -> list[str]:
    """``<collision>`` elements of one link's shapes ``(kind, T_link_shape, dims, mesh)`` (m):
    a capsule is a ``<cylinder>`` of its segment and a ``<sphere>`` at each end (URDF 1.0 has
    no capsule; the union is the capsule); the others are URDF's own geometry."""
    out = []
    for k, (kind, T, dims, mesh) in enumerate(shapes):
        T = np.asarray(T, dtype=float)
        if kind == "capsule":
            r, L = dims
            geoms = [(T, f'<cylinder radius="{r:.12g}" length="{L:.12g}"/>')]
            for end, z in (("a", -L / 2.0), ("b", L / 2.0)):
                Te = T.copy()
                Te[:3, 3] = T[:3, :3] @ np.array([0.0, 0.0, z]) + T[:3, 3]
                geoms.append((Te, f'<sphere radius="{r:.12g}"/>'))
        elif kind == "sphere":
            geoms = [(T, f'<sphere radius="{dims[0]:.12g}"/>')]
        elif kind == "cylinder":
            geoms = [(T, f'<cylinder radius="{dims[0]:.12g}" length="{dims[1]:.12g}"/>')]
        elif kind == "box":
            geoms = [(T, f'<box size="{dims[0]:.12g} {dims[1]:.12g} {dims[2]:.12g}"/>')]
        elif kind == "mesh":
            s = f"{dims[0]:.12g}"
            geoms = [(T, f'<mesh filename="{_xml_escape(str(mesh), quote=True)}" scale="{s} {s} {s}"/>')]
        else:
            raise ValueError(f"collision shape {k} of {link}: unknown kind {kind!r} (known: {', '.join(COLLISION_KINDS)})")
        for j, (Tg, g) in enumerate(geoms):
            out.append(f'    <collision name="{link}_{kind}{k}_{j}">{origin(Tg)}<geometry>{g}</geometry></collision>')
    return out


def urdf(robot, *, name: str | None = None, collision: list | None = None) -> str:
    """URDF text of the chain: links ``base_link``, ``link1..link6``, ``tcp``; joints ``joint1..6``.

    Joint variables are the D-H joint variables (``M q``); with a diagonal ``joint_map`` the
    URDF joint axis is ``z`` or ``-z`` so that the URDF joint value equals the controller's.
    A coupled joint (Fanuc J2/J3) cannot be expressed in URDF; it is written uncoupled (D-H
    variable) and a comment says so; its limits are then the range that variable spans over the
    controller limits (:func:`urdf_limits`), elsewhere the controller limits.

    Visual geometry (for viewers: the browser page, Foxglove): every link carries a cylinder
    from its own origin to the next link's origin (:func:`visual_segments`; ``link6`` also the
    tool from the flange to the TCP) and a short housing along its joint axis. Cylinders are
    centred on their ``<origin>``, whose z axis is the segment direction.

    Collision geometry: ``collision`` is a list of ``(link, kind, T_link_shape, dims[, mesh])``
    (``link`` one of ``base_link``, ``link1``..``link6``; ``kind`` one of
    :data:`COLLISION_KINDS`; ``T_link_shape`` (4, 4) in the link frame, m; ``dims`` as
    ``planner.cell.shapes.Shape.dims``: capsule / cylinder ``(radius, length)`` centred on z,
    sphere ``(radius,)``, box ``(x, y, z)`` full edges, mesh ``(scale,)`` with the file path as
    the fifth item), e.g. ``planner.cell.urdf_collision(robot)``; each becomes ``<collision>``
    elements of its link (a capsule: a cylinder and two spheres, URDF 1.0 having no capsule).
    None (the default) writes no collision elements. The visual geometry is the same either way.
    """
    chain = chain_of(robot)
    robot_name = name or chain.name
    placements, T_last_tcp = joint_placements(chain)
    inertia = getattr(robot, "inertia", None)
    lines = ['<?xml version="1.0"?>', f'<robot name="{_xml_escape(robot_name)}">']
    if not chain.is_diagonal_map:
        lines.append("  <!-- coupled joints: joint values below are D-H variables (joint_map q), not controller values -->")
    for mat, rgba in VISUAL_COLOURS.items():
        lines.append(f'  <material name="{mat}"><color rgba="{rgba}"/></material>')
    segments = visual_segments(chain)
    radius = segment_radius(chain)
    coll: dict[str, list] = {}
    for k, item in enumerate(collision or []):
        link, kind, T, dims = item[:4]
        if link not in URDF_FRAME_NAMES[:7]:
            raise ValueError(f"collision[{k}]: unknown link {link!r} (links: {', '.join(URDF_FRAME_NAMES[:7])})")
        coll.setdefault(link, []).append((kind, T, tuple(float(x) for x in dims), item[4] if len(item) > 4 else None))

    def origin(T):
        rpy = matrix_to_rpy(T[:3, :3])
        return (f'<origin xyz="{T[0, 3]:.12g} {T[1, 3]:.12g} {T[2, 3]:.12g}" '
                f'rpy="{rpy[0]:.12g} {rpy[1]:.12g} {rpy[2]:.12g}"/>')

    def visuals(link: str, with_axis: bool) -> list[str]:
        out = []
        if with_axis:   # a joint housing: a short, wider cylinder along the joint axis (the link frame's z)
            out.append(f'    <visual name="{link}_axis">{origin(np.eye(4))}<geometry><cylinder radius="{1.35 * radius:.6g}" '
                       f'length="{2.8 * radius:.6g}"/></geometry><material name="sixr_joint"/></visual>')
        for k, (p0, p1, kind) in enumerate(segments[link]):
            T, length = _segment_pose(p0, p1)
            r = radius * (0.45 if kind == "tool" else 1.0)
            out.append(f'    <visual name="{link}_{kind}{k}">{origin(T)}<geometry><cylinder radius="{r:.6g}" '
                       f'length="{length:.12g}"/></geometry><material name="sixr_{kind}"/></visual>')
        return out

    lines.append('  <link name="base_link">')
    lines += visuals("base_link", False)
    lines += _collision_elements("base_link", coll.get("base_link", []), origin)
    lines.append("  </link>")
    vel = getattr(robot, "max_vel", np.full(6, 1.0))
    urdf_lo, urdf_hi = urdf_limits(chain)
    for i in range(6):
        link = f"link{i + 1}"
        lines.append(f'  <link name="{link}">')
        if inertia is not None:
            mass, com, Ij = link_inertia_in_joint_frame(chain, i, inertia[i])
            lines.append(f'    <inertial><origin xyz="{com[0]:.9g} {com[1]:.9g} {com[2]:.9g}" rpy="0 0 0"/>'
                         f'<mass value="{mass:.9g}"/><inertia ixx="{Ij[0, 0]:.9g}" ixy="{Ij[0, 1]:.9g}" '
                         f'ixz="{Ij[0, 2]:.9g}" iyy="{Ij[1, 1]:.9g}" iyz="{Ij[1, 2]:.9g}" izz="{Ij[2, 2]:.9g}"/></inertial>')
        lines += visuals(link, True)
        lines += _collision_elements(link, coll.get(link, []), origin)
        lines.append("  </link>")
        parent = "base_link" if i == 0 else f"link{i}"
        sign = float(chain.joint_map[i, i]) if chain.is_diagonal_map else 1.0
        lo, hi = urdf_lo[i], urdf_hi[i]
        lines.append(f'  <joint name="joint{i + 1}" type="revolute"><parent link="{parent}"/><child link="{link}"/>'
                     f'{origin(placements[i])}<axis xyz="0 0 {sign:g}"/>'
                     f'<limit lower="{lo:.12g}" upper="{hi:.12g}" effort="1000" velocity="{float(vel[i]):.9g}"/></joint>')
    lines.append('  <link name="tcp"/>')
    lines.append(f'  <joint name="tcp_joint" type="fixed"><parent link="link6"/><child link="tcp"/>{origin(T_last_tcp)}</joint>')
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
