"""FK against pinocchio (an independent implementation) for every library robot."""

import numpy as np
import pytest

import kinematics
from conftest import ROBOT_NAMES, load
from kinematics.pinocchio_model import build_model, pinocchio_fk, pinocchio_q, urdf

pin = pytest.importorskip("pinocchio")


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_fk_matches_pinocchio(name):
    r = load(name)
    model, fid = build_model(r)
    q = np.random.default_rng(99).uniform(r.lower, r.upper, (300, 6))
    ours = kinematics.fk(r, q)
    for i in range(len(q)):
        np.testing.assert_allclose(pinocchio_fk(r, q[i], model, fid), ours[i], atol=1e-12)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_urdf_parses_and_matches(name):
    r = load(name)
    text = urdf(r)
    model = pin.buildModelFromXML(text)
    data = model.createData()
    fid = model.getFrameId("tcp")
    assert model.nq == 6
    q = np.random.default_rng(5).uniform(r.lower, r.upper, (100, 6))
    ours = kinematics.fk(r, q)
    for i in range(len(q)):
        # URDF joint values: controller joints for diagonal maps (axis +-z), D-H variables when coupled
        qu = q[i] if r.chain.is_diagonal_map else pinocchio_q(r, q[i])
        pin.framesForwardKinematics(model, data, qu)
        np.testing.assert_allclose(data.oMf[fid].homogeneous, ours[i], atol=1e-10)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_urdf_limits_admit_every_legal_configuration(name):
    """The URDF's <limit> is in its own joint variable: every configuration inside the controller
    limits maps inside it (coupled robots too), and the box corners reach its ends."""
    import itertools
    import xml.etree.ElementTree as ET
    r = load(name)
    root = ET.fromstring(urdf(r))
    lims = np.array([[float(root.find(f"joint[@name='joint{i + 1}']/limit").get(k)) for k in ("lower", "upper")]
                     for i in range(6)])
    M = np.eye(6) if r.chain.is_diagonal_map else r.chain.joint_map
    corners = np.array(list(itertools.product(*zip(r.lower, r.upper))))
    q = np.vstack([corners, np.random.default_rng(2).uniform(r.lower, r.upper, (2000, 6))])
    qu = q @ M.T
    assert np.all(qu >= lims[:, 0] - 1e-9) and np.all(qu <= lims[:, 1] + 1e-9)
    np.testing.assert_allclose(qu[: len(corners)].min(axis=0), lims[:, 0], atol=1e-9)
    np.testing.assert_allclose(qu[: len(corners)].max(axis=0), lims[:, 1], atol=1e-9)
    if r.chain.is_diagonal_map:
        np.testing.assert_allclose(lims, np.column_stack([r.lower, r.upper]), atol=1e-11)


def test_pinocchio_jacobian_agrees_with_finite_differences_of_our_fk():
    r = load("kuka_kr6_r700_sixx")
    model, fid = build_model(r)
    data = model.createData()
    q = np.radians([10, -80, 100, 20, 40, -30])
    qp = pinocchio_q(r, q)
    J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED) @ r.chain.joint_map
    h = 1e-7
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        dp = (kinematics.fk(r, q + dq)[:3, 3] - kinematics.fk(r, q - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(J[:3, j], dp, atol=1e-6)


def test_inertia_frames_agree_with_our_fk(tmp_path):
    """With inertial data, pinocchio's whole-robot COM equals the mass-weighted COM placed with our
    FK link frames (checks the D-H-frame -> joint-frame conversion), in the model and the URDF."""
    import robots
    text = (robots.DATA_DIR / "lai6r.toml").read_text().split("# Inertial model")[0]   # our own inertia below
    rng = np.random.default_rng(3)
    masses = rng.uniform(1, 10, 6)
    coms = rng.uniform(-0.1, 0.1, (6, 3))
    for m, c in zip(masses, coms):
        text += (f"\n[[inertia]]\nmass_kg = {m}\ncom_mm = [{c[0] * 1000}, {c[1] * 1000}, {c[2] * 1000}]\n"
                 f"inertia_kg_m2 = [0.02, 0.03, 0.04, 0.001, 0.0, 0.002]\nsource = \"test\"\n")
    p = tmp_path / "lai6r_inertia.toml"
    p.write_text(text.replace('name = "lai6r"', 'name = "lai6r_inertia"'))
    r = robots.load(p)
    model, fid = build_model(r)
    data = model.createData()
    umodel = pin.buildModelFromXML(urdf(r))
    udata = umodel.createData()
    assert pin.computeTotalMass(model) == pytest.approx(masses.sum())
    for q in rng.uniform(r.lower, r.upper, (20, 6)):
        F = kinematics.fk_frames(r, q)
        com = sum(m * (F[i + 1, :3, :3] @ c + F[i + 1, :3, 3]) for i, (m, c) in enumerate(zip(masses, coms))) / masses.sum()
        np.testing.assert_allclose(pin.centerOfMass(model, data, pinocchio_q(r, q)), com, atol=1e-12)
        np.testing.assert_allclose(pin.centerOfMass(umodel, udata, q), com, atol=1e-8)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_urdf_link_frames_equal_pinocchio_on_the_urdf(name):
    """The frames the MCAP log publishes are the URDF's own links (so Foxglove can show the URDF)."""
    from kinematics.pinocchio_model import URDF_FRAME_NAMES, urdf_link_frames
    r = load(name)
    model = pin.buildModelFromXML(urdf(r))
    data = model.createData()
    q = np.random.default_rng(6).uniform(r.lower, r.upper, (20, 6))
    F = urdf_link_frames(r, q)
    for k in range(len(q)):
        pin.framesForwardKinematics(model, data, q[k] if r.chain.is_diagonal_map else pinocchio_q(r, q[k]))
        for j, name_ in enumerate(URDF_FRAME_NAMES):
            np.testing.assert_allclose(F[k, j], data.oMf[model.getFrameId(name_)].homogeneous, atol=1e-9)


def _rpy(r, p, y):
    """URDF's rpy (fixed axes X, Y, Z: R = Rz(y) Ry(p) Rx(r)), written out here independently."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_urdf_visual_cylinders_join_the_link_origins(name):
    """Each link's visual cylinders run from its origin to the next link's origin (link6: joint 6 ->
    flange -> TCP), so a viewer draws the arm where the kinematics puts it (to 1e-9 m)."""
    import xml.etree.ElementTree as ET

    from kinematics.pinocchio_model import MIN_SEGMENT_M, URDF_FRAME_NAMES, urdf_link_frames
    r = load(name)
    root = ET.fromstring(urdf(r))
    q = np.random.default_rng(8).uniform(r.lower, r.upper, (10, 6))
    F = urdf_link_frames(r, q)
    for j, link in enumerate(URDF_FRAME_NAMES[:-1]):
        node = root.find(f"link[@name='{link}']")
        ends = []
        for vis in node.findall("visual"):
            if vis.get("name").endswith("_axis"):
                continue
            o, cyl = vis.find("origin"), vis.find("geometry/cylinder")
            xyz = np.array(o.get("xyz").split(), float)
            R = _rpy(*np.array(o.get("rpy").split(), float))
            half = R[:, 2] * float(cyl.get("length")) / 2
            ends.append((xyz - half, xyz + half))
        for k in range(len(q)):
            o_here, o_next = F[k, j, :3, 3], F[k, j + 1, :3, 3]
            world = [tuple(F[k, j, :3, :3] @ p + o_here for p in pair) for pair in ends]
            if not world:
                assert np.linalg.norm(o_next - o_here) <= MIN_SEGMENT_M, link
                continue
            np.testing.assert_allclose(world[0][0], o_here, rtol=0, atol=1e-9, err_msg=link)
            np.testing.assert_allclose(world[-1][1], o_next, rtol=0, atol=1e-9, err_msg=link)
            for a, b in zip(world, world[1:]):
                np.testing.assert_allclose(a[1], b[0], rtol=0, atol=1e-9, err_msg=link)


def test_urdf_escape_equals_saxutils_and_imports_no_ssl():
    """The URDF's escape is xml.sax.saxutils.escape's (with the quote entity where the URDF asks
    it), and the module no longer imports xml.sax (its urllib/http/ssl import chain)."""
    import random
    import subprocess
    import sys
    from xml.sax.saxutils import escape

    from kinematics.pinocchio_model import _xml_escape
    rng = random.Random(4)
    for _ in range(2000):
        s = "".join(rng.choice('ab&<>"\' ;#x&amp;') for _ in range(rng.randint(0, 12)))
        assert _xml_escape(s) == escape(s)
        assert _xml_escape(s, quote=True) == escape(s, {'"': "&quot;"})
    code = "import sys, kinematics.pinocchio_model; print(sorted(m for m in ('ssl', 'xml.sax', 'http.client') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
