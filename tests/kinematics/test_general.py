"""The ``general`` solver class (kinematics/solvers/general.py): every solution of 6R arms with
J2 || J3 and J5 meeting J6, whatever the wrist offset, tested against outside truth:

* the closed-form classes, on the library robots they own (spherical wrists, Universal
  Robots), which are members of this class too: the same solution sets, and on the spherical
  arms the same labels (the general class computes its labels from each solution's geometry);
* a dense multi-start numerical solver (``_multistart.py``: damped least squares from 300
  random starts, FK only): every solution it finds is ours;
* ik-geo (Elias & Wen's Rust implementation, its 1-D search for two intersecting axes): every
  solution it finds is ours;
* round trips from random joints on every library robot of the class and on chains with
  every freedom of the class (hypothesis).

The conformance suite (test_ik_solvers.py) runs over this class too, with ``GeneralCases``
below; ``TEST_CHAINS`` are the chains it adds to the library robots.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kinematics
import robots
from _multistart import margins, multistart
from conftest import ROBOT_NAMES, load, wrap
from kinematics.labels import BRANCH_LABELS
from kinematics.solution import solution_error
from kinematics.solvers import REGISTRY, solver_for
from kinematics.solvers.general import GENERAL, K, general_defect
from kinematics.transforms import rot_x, rot_y, rot_z
from test_parallel3 import ChainRobot

POS_TOL = 1e-9
ROT_TOL = 1e-9

#: The library robots the general class owns (solver_for picks it).
OWN = [n for n in ROBOT_NAMES if solver_for(load(n).chain) is GENERAL]
#: The library robots of the closed-form classes (members of this class too).
CLOSED = {n: solver_for(load(n).chain) for n in ROBOT_NAMES if solver_for(load(n).chain) is not GENERAL}


def offset_chain():
    """Not a real arm: every freedom of the class at once (a1, a3, a4, a6 and b2..b6 non-zero,
    alpha2 = 180 deg, alpha3 and alpha4 away from 90, alpha5 negative, a J3 coupled to J2,
    joint signs, D-H offsets, a rotated base frame and a tool with a rotation)."""
    T0, Tt = np.eye(4), np.eye(4)
    T0[:3, :3], T0[:3, 3] = rot_z(-0.4) @ rot_y(-0.1), [0.05, 0.1, 0.2]
    Tt[:3, :3], Tt[:3, 3] = rot_x(0.3), [0.02, -0.01, 0.12]
    M = np.diag([1.0, -1.0, 1.0, -1.0, 1.0, 1.0])
    M[2, 1] = -1.0
    return kinematics.Chain.create("offset_everything", b=[0.3, 0.04, -0.07, 0.42, 0.09, 0.08],
                                   theta_offset=[0.2, -np.pi / 2, 0.1, 0.0, 0.3, -0.5],
                                   a=[0.08, 0.45, 0.06, 0.03, 0.0, 0.02],
                                   alpha=[-np.pi / 2, np.pi, np.radians(-75), np.radians(80), np.radians(-95), 0.4],
                                   T_base_0=T0, T_flange_tcp=Tt, joint_map=M, lower=np.full(6, -2 * np.pi),
                                   upper=np.full(6, 2 * np.pi))


#: The chains the conformance suite adds to the library robots for this class.
TEST_CHAINS = [ChainRobot(offset_chain())]


def singular_poses(robot):
    """``(what, chain, T, q_ref, flag)`` for the conformance suite: the arm stretched (beta = 0,
    the two elbow branches meet: the end of a branch inside the search) and folded (beta = pi);
    ``flag`` None (the class holds no joint at these: both are ordinary roots at a branch's end)."""
    ch = robot.chain
    rng = np.random.default_rng(5)
    out = []
    for what, beta in (("arm stretched (beta = 0)", 0.0), ("arm folded (beta = 180 deg)", math.pi)):
        q = rng.uniform(-1.5, 1.5, 6)
        th = ch.to_dh(q)
        C = _class_numbers(ch)
        c4, s4 = math.cos(th[3]), math.sin(th[3])
        P3y = C["a4"] * s4 - C["b5"] * C["sa4"] * c4
        P3z = C["b4"] + C["b5"] * C["ca4"]
        vx = C["a3"] + C["a4"] * c4 + C["b5"] * C["sa4"] * s4
        vy = C["sig2"] * (C["ca3"] * P3y - C["sa3"] * P3z)
        psi = math.atan2(vy, vx)
        th[2] = C["sig2"] * (beta - psi)
        q = ch.from_dh(th)
        out.append((what, ch, kinematics.fk(ch, q), None, None))
    return out


def _class_numbers(ch):
    return {"a3": ch.a[2], "a4": ch.a[3], "b4": ch.b[3], "b5": ch.b[4], "ca3": math.cos(ch.alpha[2]),
            "sa3": math.sin(ch.alpha[2]), "ca4": math.cos(ch.alpha[3]), "sa4": math.sin(ch.alpha[3]),
            "sig2": 1.0 if math.cos(ch.alpha[1]) > 0 else -1.0}


def _sets_equal(a, b, tol=1e-7):
    if len(a) != len(b):
        return False
    if not len(a):
        return True
    d = np.abs(wrap(a[:, None, :] - b[None, :, :])).max(-1)
    return bool((d.min(1) < tol).all() and (d.min(0) < tol).all())


# ------------------------------------------------------------------ the class
def test_registered_last_and_owns_the_offset_wrist_arms():
    assert list(REGISTRY) == ["spherical", "parallel3", "general"]
    assert {"lai6r_b80", "fanuc_crx5ia", "fanuc_crx10ia", "fanuc_crx10ia_l"} <= set(OWN)
    for r in TEST_CHAINS:
        assert solver_for(r.chain) is GENERAL


@pytest.mark.parametrize("change, message", [
    (("alpha", 1, 0.3), "alpha2 = 17.1887 deg, expected 0 or 180 (J2 parallel to J3)"),
    (("a", 4, 0.01), "a5 = 0.01 m, expected 0 (J5 meeting J6)"),
    (("alpha", 4, 0.0), "alpha5 = 0 deg, expected |sin alpha5| >= 1e-06"),
    (("alpha", 0, 0.0), "alpha1 = 0 deg, expected |sin alpha1| >= 1e-06"),
    (("a", 1, 0.0), "a2 = 0 m, expected non-zero"),
])
def test_refusals_name_the_parameter_and_value(change, message):
    ch = load("lai6r_b80").chain
    key, i, val = change
    rows = {k: np.array(getattr(ch, k)) for k in ("b", "a", "alpha")}
    rows[key][i] = val
    bad = kinematics.Chain.create("bad", rows["b"], ch.theta_offset, rows["a"], rows["alpha"])
    assert general_defect(bad) == message
    assert GENERAL.accepts(bad) == "the general class needs J2 parallel to J3 and J5 meeting J6: " + message


# ------------------------------------------------------------------ against the closed forms
@pytest.mark.parametrize("name", sorted(CLOSED))
def test_solution_sets_equal_the_closed_form_class(name):
    """On every library robot of a closed-form class: the same solutions (within 1e-7 rad); on
    the spherical arms the same label for each (the closed forms' labels are their branches)."""
    r = load(name)
    rng = np.random.default_rng(21)
    q = rng.uniform(r.lower, r.upper, (300, 6))
    T = kinematics.fk(r, q)
    g, c = GENERAL.solve(r.chain, T), CLOSED[name].solve(r.chain, T)
    same_labels = CLOSED[name].name == "spherical"
    for i in range(len(q)):
        a, b = g.q[i][g.valid[i]], c.q[i][c.valid[i]]
        assert _sets_equal(a, b), (i, len(a), len(b))
        if same_labels:
            j = np.abs(wrap(a[:, None] - b[None])).max(-1).argmin(1)
            assert (g.label_index[i][g.valid[i]] == np.flatnonzero(c.valid[i])[j]).all(), i


# ------------------------------------------------------------------ against outside solvers
@pytest.mark.slow          # 6-8 s an arm: the slowest checks of the default run (issue 17 stop's --durations)
@pytest.mark.parametrize("name", OWN[:2] + ["offset_everything"])
def test_every_solution_of_a_dense_multistart_is_ours(name):
    """No solution missed that 300 random starts of damped least squares find (20 poses; the
    closing figures of issue 15 have 400 poses of lai6r_b80 and 1,000 per robot of
    experiments/roundtrip_general.py --multistart)."""
    ch = TEST_CHAINS[0].chain if name == "offset_everything" else load(name).chain
    rng = np.random.default_rng(8)
    q = rng.uniform(-np.pi, np.pi, (20, 6))
    T = kinematics.fk(ch, ch.from_dh(q))
    sol = GENERAL.solve(ch, T)
    found = 0
    for i in range(len(q)):
        ms = multistart(ch, T[i], starts=300, seed=i)
        ours = ch.to_dh(sol.q[i][sol.valid[i]])
        d = np.abs(wrap(ours[:, None, :] - ms[None])).max(-1)
        assert (d.min(0) < 1e-6).all(), (i, len(ms), len(ours))
        found += len(ms)
    assert found >= 2 * len(q)


def ikgeo_robot(chain):
    """The chain as ik-geo's product of exponentials (axes and offsets at zero D-H angles) with
    its decomposition for J5 meeting J6 (``two_intersecting``: a 1-D search)."""
    ik_geo = pytest.importorskip("ik_geo")
    F = kinematics.fk_frames(chain, chain.from_dh(np.zeros(6)))
    h = [F[i, :3, 2].tolist() for i in range(6)]
    o = [F[i, :3, 3] for i in range(6)] + [F[7, :3, 3]]
    p = [o[0].tolist()] + [(o[i] - o[i - 1]).tolist() for i in range(1, 7)]
    return ik_geo.Robot.two_intersecting(h, p), F[7, :3, :3]


@pytest.mark.parametrize("name", OWN)
def test_every_solution_ikgeo_finds_is_ours(name):
    ch = load(name).chain
    rob, R0 = ikgeo_robot(ch)
    rng = np.random.default_rng(4)
    q = rng.uniform(-np.pi, np.pi, (100, 6))
    T = kinematics.fk(ch, ch.from_dh(q))
    sol = GENERAL.solve(ch, T)
    theirs_total = ours_total = 0
    for i in range(len(q)):
        out = [qq for qq, _ls in rob.get_ik((T[i, :3, :3] @ R0.T).T.tolist(), T[i, :3, 3].tolist())
               if all(map(math.isfinite, qq))]
        th = np.array(out).reshape(-1, 6)
        if len(th):
            err = np.abs(kinematics.fk(ch, ch.from_dh(th)) - T[i]).max((-1, -2))
            th = th[err < 1e-9]
        ours = ch.to_dh(sol.q[i][sol.valid[i]])
        if len(th):
            d = np.abs(wrap(ours[:, None, :] - th[None])).max(-1)
            assert (d.min(0) < 1e-6).all(), i
        theirs_total += len(th)
        ours_total += len(ours)
    # ik-geo 0.1.2's search finds few of them on these arms (on lai6r_b80 about 1 in 40 of ours,
    # on the CRX none): the dense multi-start above is the test that counts; this one checks that
    # ik-geo knows no solution we miss
    assert ours_total >= theirs_total


# ------------------------------------------------------------------ round trips and counts
@pytest.mark.parametrize("name", OWN)
def test_round_trips_and_solution_counts(name):
    """2,000 random joint vectors per robot: every solution reaches the pose within 1e-9, the
    generating joints are among them where the Jacobian is not near-singular, at most 16, an
    even count away from singularities (solutions come in pairs around the circle of theta4),
    and some pose has more than 8 (the offset wrist's extra solutions)."""
    r = load(name)
    rng = np.random.default_rng(99)
    q = rng.uniform(r.lower, r.upper, (2000, 6))
    T = kinematics.fk(r, q)
    sol = kinematics.ik(r, T, check=True)
    assert sol.K == K == 16
    dp, dr = solution_error(r, sol, T)
    assert np.nanmax(dp) <= POS_TOL and np.nanmax(dr) <= ROT_TOL
    sig, el, u = margins(r, q)
    regular = (sig > 1e-3) & (el > 1e-3) & (u > 1e-3)
    d = np.abs(wrap(sol.q - q[:, None, :])).max(-1)
    best = np.nanmin(np.where(np.isnan(d), np.inf, d), axis=1)
    assert (best[regular] < 1e-7).all(), best[regular].max()
    n = sol.valid.sum(axis=1)
    assert n.max() <= 16 and (n[regular] % 2 == 0).all()
    assert (n > 8).any()
    lab = sol.label_index
    assert ((lab >= 0) == sol.valid).all() and lab.max() <= 7


def general_chains():
    """Random chains of the class: any twists alpha3, alpha4, alpha5 (|sin| >= 0.2), alpha1
    +-90 or skew, alpha2 0 or 180, random lengths and offsets."""
    ang = st.floats(-math.pi, math.pi).filter(lambda x: abs(math.sin(x)) >= 0.2)
    length = st.floats(-0.3, 0.3)
    return st.tuples(ang, st.sampled_from([0.0, math.pi]), ang, ang, ang,
                     st.lists(length, min_size=6, max_size=6), st.lists(length, min_size=4, max_size=4),
                     st.floats(0.2, 0.6))


@settings(max_examples=40, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(c=general_chains(), seed=st.integers(0, 2 ** 16))
def test_property_random_chains_of_the_class_round_trip(c, seed):
    al1, al2, al3, al4, al5, b, a, a2 = c
    ch = kinematics.Chain.create("random_general", b=b, theta_offset=np.zeros(6), a=[a[0], a2, a[1], a[2], 0.0, a[3]],
                                 alpha=[al1, al2, al3, al4, al5, 0.3])
    assert GENERAL.accepts(ch) is None
    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, (20, 6))
    T = kinematics.fk(ch, q)
    sol = GENERAL.solve(ch, T)
    dp, dr = solution_error(ch, sol, T)
    assert np.nanmax(dp) <= POS_TOL and np.nanmax(dr) <= ROT_TOL
    sig, el, u = margins(ch, q)
    regular = (sig > 1e-2) & (el > 1e-2) & (u > 1e-2)
    d = np.abs(wrap(sol.q - q[:, None, :])).max(-1)
    best = np.nanmin(np.where(np.isnan(d), np.inf, d), axis=1)
    assert (best[regular] < 1e-7).all(), best[regular].max()


# ------------------------------------------------------------------ the rest of the contract
def test_unreachable_poses_have_no_branch_and_a_reason():
    r = load("lai6r_b80")
    far, inside = np.eye(4), np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.5]
    inside[:3, 3] = [0.0, 0.0, 0.36]
    sol = GENERAL.solve(r.chain, np.stack([far, inside]))
    assert not sol.valid.any() and np.isnan(sol.q).all()
    assert sol.status_name(0) == "beyond_reach" and sol.reach_excess_m[0] > 1.0
    assert sol.reason((0,)).startswith("beyond reach by")


def test_labels_are_each_solutions_own_and_the_paper_order_holds():
    """Each solution's label from its geometry: on lai6r_b80 near the paper's home pose the
    solution next to the zero joints is Up-Left-NoFlip, like lai6r's branch 0."""
    r = load("lai6r_b80")
    q = np.radians([5.0, 10.0, -20.0, 15.0, 30.0, 5.0])
    sol = kinematics.ik(r, kinematics.fk(r, q))
    d = np.abs(wrap(sol.q - q)).max(-1)
    k = int(np.nanargmin(d))
    assert d[k] < 1e-9 and sol.label((), k) == BRANCH_LABELS[0]
    labs = [sol.label((), j) for j in np.flatnonzero(sol.valid)]
    assert {lab.wrist for lab in labs} == {"noflip", "flip"}


def test_the_library_files_are_this_class():
    for name in ("lai6r_b80", "fanuc_crx10ia"):
        assert robots.load(name).chain.spherical_wrist_defect is not None
        assert general_defect(load(name).chain) is None


def _wrist_point_on_the_j1_axis(ch, seed):
    """Joints that put the wrist point (frame 5's origin) exactly on the J1 axis: theta2..4
    moved by Gauss-Newton from random joints until its distance from the axis is round-off."""
    th = np.random.default_rng(seed).uniform(-1, 1, 6)

    def w(th):
        return kinematics.fk_frames(ch, ch.from_dh(th))[5, :3, 3] - ch.T_base_0[:3, 3]

    for _ in range(50):
        J = np.empty((2, 3))
        for j, jj in enumerate((1, 2, 3)):
            d = np.zeros(6)
            d[jj] = 1e-7
            J[:, j] = (w(th + d)[:2] - w(th - d)[:2]) / 2e-7
        th[[1, 2, 3]] -= np.linalg.lstsq(J, w(th)[:2], rcond=None)[0]
    assert np.hypot(*w(th)[:2]) < 1e-14
    return ch.from_dh(th)


@pytest.mark.parametrize("name", ["lai6r_b80", "fanuc_crx10ia", "offset_everything"])
def test_wrist_point_exactly_on_the_j1_axis(name):
    """theta1 is then fixed by the wrist offset, not by the wrist point (the search runs over
    theta1, module docstring): every solution a 1,500-start multi-start finds, the generating
    joints among them, each exact."""
    ch = TEST_CHAINS[0].chain if name == "offset_everything" else load(name).chain
    if name == "offset_everything":   # its base frame is not at the J1 axis's foot: use the D-H frame 0
        ch = kinematics.Chain.create("offset0", b=ch.b, theta_offset=ch.theta_offset, a=ch.a, alpha=ch.alpha,
                                     joint_map=ch.joint_map, lower=ch.lower, upper=ch.upper)
    q = _wrist_point_on_the_j1_axis(ch, 3)
    T = kinematics.fk(ch, q)
    sol = GENERAL.solve(ch, T)
    dp, dr = solution_error(ch, sol, T)
    assert np.nanmax(dp) <= POS_TOL and np.nanmax(dr) <= ROT_TOL
    ours = ch.to_dh(sol.q[sol.valid])
    assert np.abs(wrap(ours - ch.to_dh(q))).max(-1).min() < 1e-9
    ms = multistart(ch, T, starts=1500, seed=2)
    d = np.abs(wrap(ours[:, None, :] - ms[None])).max(-1)
    assert len(ms) >= 2 and (d.min(0) < 1e-6).all()


def test_a_branch_that_exists_between_two_samples_is_found():
    """Regression (a random chain of the class, the joints rounded to 1e-6): the branch of the
    generating joints exists only on 1.2 deg of theta4 (-19.5 to -18.3), between two samples 2
    deg apart, and was missed; the window is found from its margin (stage 4 of the search)."""
    from kinematics.solvers.general import SAMPLES
    ch = kinematics.Chain.create("window", b=[-0.159623, -0.221446, 0.273719, -0.179246, 0.234251, -0.187479],
                                 theta_offset=np.zeros(6), a=[-0.201426, 0.222436, -0.048619, 0.173913, 0.0, -0.167137],
                                 alpha=[2.779401, np.pi, 2.004451, -0.816287, -0.655345, 0.3])
    q = np.array([0.109171, -0.738897, 0.052415, -0.339459, 1.122721, 2.77693])
    T = kinematics.fk(ch, q)
    sol = GENERAL.solve(ch, T)
    assert SAMPLES == 180
    assert np.nanmin(np.abs(wrap(sol.q - q)).max(-1)) < 1e-9
    ms = multistart(ch, T, starts=800, seed=1)
    d = np.abs(wrap(ch.to_dh(sol.q[sol.valid])[:, None, :] - ms[None])).max(-1)
    assert (d.min(0) < 1e-6).all()


def test_a_gap_narrower_than_a_step_inside_a_branch_is_searched_from_both_ends():
    """Regression (pose 91,601 of experiments/roundtrip_general.py on the CRX-10iA): searched
    over theta1, two branches end and start again 0.9 deg apart between two samples 2 deg
    apart, and the roots next to that gap (the generating joints among them) were missed: 10
    solutions found, 12 exist."""
    r = load("fanuc_crx10ia")
    q = np.array([0.9577378374537271, 1.5108150775978428, 3.1324792682690967, 2.8939810801309167,
                  1.0350231562602374, 1.2734340648272529])
    T = kinematics.fk(r, q)
    sol = GENERAL.solve(r.chain, T)
    assert np.nanmin(np.abs(wrap(sol.q - q)).max(-1)) < 1e-9
    ms = multistart(r.chain, T, starts=1000, seed=1)
    assert sol.valid.sum() == len(ms) == 12
