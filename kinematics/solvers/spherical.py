"""Closed-form, all-solution inverse kinematics for 6R arms with a spherical wrist: the
``spherical`` solver class (:class:`SphericalWrist`, registered in :mod:`kinematics.solvers`),
batched here and for one pose in :mod:`.spherical_single`.

Generalises the paper's derivation (eqs. 21-57, written for ``a1 = 0`` and no lateral offset)
to the whole class handled by :attr:`Chain.spherical_wrist_defect`: a shoulder offset ``a1``,
an elbow offset ``a3``, a lateral offset ``b2 + b3`` (Puma 560) and any signs of the twists.

Decoupling (paper section 3): the wrist centre ``w`` depends on theta1..3 only.

1. ``T' = T_base_0^-1 T_base_tcp T_flange_tcp^-1 (Trans(a6) Rx(alpha6))^-1`` and
   ``w = p' - b6 z'`` (paper eq. 23 with the tool folded in).
2. theta1 (paper eq. 24 plus the lateral offset ``e = -sin(alpha1) (b2 + b3)``): in the frame
   turned by theta1 the wrist centre is at ``(u, e)`` with ``u = +-sqrt(rho^2 - e^2)``, so
   ``theta1 = atan2(w_y, w_x) - atan2(e, u)``.
3. theta3 (paper eqs. 32-34): in the J2 plane the wrist centre is
   ``(X, Y) = a2 (c2, s2) + L (cos(theta23 + phi), sin(theta23 + phi))`` with
   ``X = u - a1``, ``Y = sin(alpha1) (w_z - b1)``, ``L = hypot(a3, b4)`` and
   ``phi = atan2(-sin(alpha3) b4, a3)``; ``gamma = theta3 + phi = +-acos((r^2 - a2^2 - L^2) / (2 a2 L))``.
4. theta2 (paper eqs. 39-41): ``theta2 = atan2(Y, X) - atan2(L sin gamma, a2 + L cos gamma)``.
5. theta4..6 (paper eqs. 54-57): ``M = R_0_3^T R' = Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5) Rz(t6)``;
   with ``s4 = sin(alpha4)``, ``s5 = sin(alpha5)``: ``M_13 = s5 c4 s(t5)``, ``M_23 = s5 s4 s(t5)``,
   ``M_33 = -s4 s5 c(t5)``. theta6 is taken from the whole residual rotation
   ``(Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5))^T M``, so it stays exact when theta4 had to be chosen.
   The flipped wrist is ``(t4 + pi, -t5, t6 + pi)`` (paper eqs. 58-59).

Every cosine and sine the later steps need comes from the arguments of the atan2 calls, not
from ``cos``/``sin`` of the angles: per pose the batched solver evaluates 18 ``arctan2`` and 2
``arccos`` and no ``sin``/``cos`` (numpy's float64 ``sin``/``cos`` are not vectorised on the
builds measured, 11-16 ns per element against 2.6-5 ns for ``arctan2``). On the project's 2-core
box numpy's ``arctan2`` calls the C library's at 21-34 ns per element: the 18 ``arctan2`` and 2
``arccos`` alone were 56% of a batched ``ik()`` call's CPU time after issue 17's restructuring.

Singularities (never NaN, never a silent jump):

* wrist, ``|sin theta5| < WRIST_SINGULAR_SIN`` (theta5 = 0 or +-180 deg): theta4 is held at
  the reference ``q_ref`` (default 0; pass the previous waypoint's joints), theta5 is set to the
  singularity itself (exactly 0 or 180 deg, from the sign of ``cos theta5``), theta6 takes the
  rest; the flipped branch holds ``theta4_ref + 180 deg``. The reported ``sin_theta5`` stays the
  computed ``|sin theta5|`` (round-off at an exact singularity, see the tolerance's comment).
* shoulder, wrist centre on the J1 axis (``rho < SHOULDER_SINGULAR_M`` and no lateral
  offset): theta1 = the reference for ``left``, reference + 180 deg for ``right``.
* elbow, arm stretched or folded: the ``acos`` argument is clamped within ``REACH_TOL_M``;
  both elbow branches then coincide.

References: Y.-L. Lai, "A fast task planning system for 6R articulated robots based on inverse
kinematics", eqs. (21)-(59); M. Brandstoetter et al. (2014), "An analytical solution of the
inverse kinematics problem of industrial serial manipulators with an ortho-parallel basis and a
spherical wrist" (the same class, other parameterisation).
"""

from __future__ import annotations

import math
import struct
import threading
from functools import lru_cache

import numpy as np

from .. import accel
from ..codegen import by_value
from ..chain import Chain
from ..errors import ChainError, KinematicsError
from ..fk import fk_check_single
from ..joint_map import TWO_PI, JointMap, limit_joint, wrap_pm_pi
from ..labels import BRANCH_LABELS
from ..solution import IKSolution, pose_status, pose_status_single
from ..tolerances import ORTHONORMAL_TOL, REACH_TOL_M, SHOULDER_SINGULAR_M, WRIST_SINGULAR_SIN
from ..transforms import check_pose_single, check_rotations, invert_transform
from ._chunks import batch_inputs, chunk_rows, for_chunks, single_refs, solver_constants
from .spherical_kernel import NB, NF, guard_params, params as kernel_params
from .spherical_single import frame_prime, ik_single, ik_single_batched

#: One pose's joints (8 x 6 float64) and flags (valid, within: 8 bools each) as bytes, native
#: byte order, the flags at offset 384.
_PACK_ONE = struct.Struct("=48d16?")

_NOT_SPHERICAL = "closed-form IK needs a spherical wrist with parallel J2/J3"

#: Poses per chunk of the batched solver: the temporaries stay in cache (a chunk of ~10k poses
#: ran ~3x faster than one array of a million).
CHUNK = 8192

#: With the compiled kernels on, a batch of at least this many poses is still solved by numpy
#: where numpy's arctan2 and arccos are its own SIMD code (:func:`kinematics.accel.numpy_trig_is_libm`
#: false: x86-64 with AVX-512). Measured on the project's AMD EPYC box (lai6r, one thread,
#: alternating in one run: experiments/bench_kinematics.py's batch-size table): numpy 0.25 us a
#: pose at 8,192 poses against the kernel's 0.72 (libm's scalar atan2); the kernel 0.52x numpy's
#: time at 256 poses, 0.90x at 512 and 1.55x at 1,024 (numpy's ~200 us per call dominates
#: below). The crossover lies between 512 and 1,024; at 512 the kernel is still 10% faster,
#: within the run-to-run spread. Where numpy's are libm's, the kernel is as fast or faster at
#: every size (0.79 against 0.82 us a pose) and scales on threads (1.93x against 1.56x), so it
#: solves every batch.
COMPILED_MAX_POSES = 512


class IKConstants:
    """Chain constants of the solver, derived once per chain; immutable: a class with slots,
    read as fast as a dataclass and defined at import in a fraction of a frozen one's time."""

    RL: np.ndarray      # rotation of T_base_0^-1
    pL: np.ndarray
    RK: np.ndarray      # rotation of K = T_flange_tcp^-1 (Trans(a6) Rx(alpha6))^-1
    pK: np.ndarray
    identity_left: bool
    identity_right_rot: bool
    a1: float
    a2: float
    b1: float
    b6: float
    e: float            # lateral offset in the J1-turned frame
    sa1: float
    L: float
    cphi: float
    sphi: float
    phi: float
    sa3: float
    s4: float
    s5: float
    reach_max: float
    reach_min: float
    RL_list: list
    pL_list: list
    RK_list: list
    pK_list: list

    __slots__ = tuple(__annotations__)

    def __init__(self, **values) -> None:
        if values.keys() != set(self.__slots__):
            raise TypeError(f"IKConstants: expected the fields {', '.join(self.__slots__)}, got {', '.join(values)}")
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def __setattr__(self, name, value):
        raise AttributeError(f"IKConstants is frozen: cannot set {name}")


def _sgn(x: float) -> float:
    return 1.0 if x > 0 else -1.0


@lru_cache(maxsize=128)
def ik_constants(chain: Chain) -> IKConstants:
    defect = chain.spherical_wrist_defect
    if defect is not None:
        raise ChainError(f"chain {chain.name!r}: {_NOT_SPHERICAL}: {defect}")
    L0 = invert_transform(chain.T_base_0)
    tail = np.eye(4)
    tail[0, 3] = chain.a[5]
    ca6, sa6 = math.cos(chain.alpha[5]), math.sin(chain.alpha[5])
    tail[1:3, 1:3] = [[ca6, -sa6], [sa6, ca6]]
    K = invert_transform(chain.T_flange_tcp) @ invert_transform(tail)
    sa1, sa3 = _sgn(math.sin(chain.alpha[0])), _sgn(math.sin(chain.alpha[2]))
    a2 = float(chain.a[1])
    a3, b4 = float(chain.a[2]), float(chain.b[3])
    L = math.hypot(a3, b4)
    phi = math.atan2(-sa3 * b4, a3)
    consts = IKConstants(
        RL=L0[:3, :3].copy(), pL=L0[:3, 3].copy(), RK=K[:3, :3].copy(), pK=K[:3, 3].copy(),
        identity_left=bool(np.array_equal(L0[:3, :3], np.eye(3))),
        identity_right_rot=bool(np.array_equal(K[:3, :3], np.eye(3))),
        a1=float(chain.a[0]), a2=a2, b1=float(chain.b[0]), b6=float(chain.b[5]),
        e=-sa1 * float(chain.b[1] + chain.b[2]), sa1=sa1, L=L,
        cphi=math.cos(phi), sphi=math.sin(phi), phi=phi, sa3=sa3,
        s4=_sgn(math.sin(chain.alpha[3])), s5=_sgn(math.sin(chain.alpha[4])),
        reach_max=a2 + L, reach_min=abs(a2 - L),
        RL_list=L0[:3, :3].tolist(), pL_list=L0[:3, 3].tolist(), RK_list=K[:3, :3].tolist(), pK_list=K[:3, 3].tolist(),
    )
    return consts


class SphericalWrist:
    """The spherical-wrist solver class (the module docstring): 8 branches, labels of Table 6.

    Stateless; the constants of a chain are derived once and kept on the chain. Implements
    :class:`kinematics.solvers.Solver`.
    """

    name = "spherical"
    labels = BRANCH_LABELS
    K = 8

    def accepts(self, chain: Chain) -> str | None:
        """Why this class does not handle ``chain``, or None if it does."""
        defect = chain.spherical_wrist_defect
        if defect is not None:
            return f"{_NOT_SPHERICAL}: {defect}"
        M = chain.joint_map
        if any(M[j, i] != 0 for j in range(3, 6) for i in range(j)):
            return "joint coupling is supported on J2 and J3 only"
        return None

    def solve(self, chain: Chain, T_base_tcp, q_ref=None, *, workers: int = 1) -> IKSolution:
        """Every branch of each pose, batched: ``T_base_tcp`` (..., 4, 4), ``q_ref`` (6,) or
        (..., 6) controller joints for the free joints at a singularity (default the zero
        joints), ``workers`` threads over chunks of :data:`CHUNK` poses."""
        C, JM = _constants(chain)
        Tf, shape, n, theta_ref = batch_inputs(chain, T_base_tcp, q_ref)
        compiled = _compiled(chain, C, JM)
        if compiled is not None and (n < COMPILED_MAX_POSES or accel.numpy_trig_is_libm()):
            return _solve_compiled(chain, compiled, Tf, shape, n, theta_ref, workers)

        # Batch-last buffers: every row a contiguous run of poses, so that each numpy loop is long.
        # The public arrays are transposed views of them: q (n, 8, 6), valid (n, 8), ...
        qb = np.empty((6, 8, n))
        validb = np.empty((8, n), dtype=bool)
        withinb = np.empty((8, n), dtype=bool)
        # the chunk solver's views: branch k = 4 elbow + 2 shoulder + wrist as three axes
        q5, valid4, within4 = qb.reshape(6, 2, 2, 2, n), validb.reshape(2, 2, 2, n), withinb.reshape(2, 2, 2, n)
        sin5b = np.empty((2, 2, n))
        elbowb = np.empty((2, n))
        shoulderb = np.empty(n)
        wsingb = np.empty((2, 2, n), dtype=bool)
        ssingb = np.empty(n, dtype=bool)
        excess = np.empty(n)
        deficit = np.empty(n)

        def run(start: int) -> None:
            sl, rows, tr = chunk_rows(Tf, theta_ref, start, CHUNK, shape, _work(min(n - start, CHUNK))[2])
            _solve_chunk(C, JM, rows, tr, q5[..., sl], valid4[..., sl], within4[..., sl], sin5b[..., sl],
                         elbowb[:, sl], shoulderb[sl], wsingb[..., sl], ssingb[sl], excess[sl], deficit[sl])

        for_chunks(n, CHUNK, workers, run)

        q = qb.transpose(2, 1, 0)
        valid = validb.T
        within = withinb.T
        status = pose_status(valid, within, deficit)

        def rs(a):
            return a.reshape(shape + a.shape[1:])

        return IKSolution(chain=chain, shape=shape, q=rs(q), valid=rs(valid), within=rs(within), status=rs(status),
                          excess=rs(excess), deficit=rs(deficit),
                          sin5=rs(sin5b.transpose(2, 0, 1)[..., None]),
                          elbow=rs(elbowb.T[:, None, :, None]),
                          shoulder=rs(shoulderb[:, None, None, None]),
                          wsing=rs(wsingb.transpose(2, 0, 1)[..., None]),
                          ssing=rs(ssingb[:, None, None, None]))

    def solve_one(self, chain: Chain, T_base_tcp: np.ndarray, q_ref=None) -> IKSolution:
        """One pose, a (4, 4) array, through the scalar twin (:mod:`.spherical_single`): the
        result of :meth:`solve` for that pose, without numpy's cost per call on small arrays.
        With the compiled kernels on, a chain solved before goes straight to the compiled
        solver its first call prepared (``_compiled``), past the lookups of :meth:`_one` (0.4-0.5
        us of a 5.6 us call: measured): the same call of the same kernel."""
        if q_ref is None and accel.active():
            d = chain.__dict__
            P, consts = d.get("_ik_spherical_kernel"), d.get("_ik_spherical")
            if P and consts is not None:
                off = consts[1].offset_list
                out = _one_compiled(chain, P, T_base_tcp, None, off[0], off[3], False)
                if out is not None:
                    return out[0]
        return self._one(ik_single, chain, T_base_tcp, q_ref, False)[0]

    def solve_one_batched(self, chain: Chain, T_base_tcp: np.ndarray, q_ref=None) -> IKSolution:
        """One pose, a (4, 4) array, with the batched solver's arithmetic in plain floats
        (:func:`.spherical_single.ik_single_batched`): ``solve(chain, T[None], q_ref)`` for that
        pose exactly, at the scalar path's speed."""
        return self._one(ik_single_batched, chain, T_base_tcp, q_ref, False)[0]

    def solve_one_checked(self, chain: Chain, T_base_tcp: np.ndarray, q_ref=None) -> tuple[IKSolution, list[bool]]:
        """:meth:`solve_one_batched` and the FK guard's flag of each branch
        (:func:`kinematics.fk.fk_check_single`, True where the branch reaches the pose or does
        not exist), computed on the solver's own lists of floats (the values of the solution's
        arrays): ``kinematics.ik(..., check=True)`` of one pose, which invalidates the misses."""
        return self._one(ik_single_batched, chain, T_base_tcp, q_ref, True)

    def _one(self, kernel, chain: Chain, T_base_tcp: np.ndarray, q_ref, check: bool):
        C, JM = _constants(chain)
        compiled = _compiled(chain, C, JM)
        if compiled is not None and q_ref is None:   # the pose checked in the kernel (its refs are the offsets)
            out = _one_compiled(chain, compiled, T_base_tcp, None, JM.offset_list[0], JM.offset_list[3], check)
            if out is not None:
                return out
        Tl = T_base_tcp.tolist()
        defect = check_pose_single(Tl, "T_base_tcp", ORTHONORMAL_TOL)
        if defect is not None:
            raise KinematicsError(defect)
        if q_ref is None:   # single_refs' default, the D-H offsets
            ref1, ref4 = JM.offset_list[0], JM.offset_list[3]
        else:
            ref1, ref4 = single_refs(chain, JM, q_ref, (0, 3))
        if compiled is not None:     # the batched solver's floats, compiled (what check=True has always given)
            out = _one_compiled(chain, compiled, T_base_tcp, Tl, ref1, ref4, check)
            if out is not None:
                return out
        q, valid, within, sin5, elbow, shoulder, wsing, ssing, excess, deficit = kernel(C, JM, Tl, ref1, ref4)
        ok = fk_check_single(chain, q, valid, Tl) if check else None
        status = pose_status_single(valid, within, deficit)
        # the joints and the flags packed into one buffer in one call (4x fewer instructions than
        # np.array(list) for 48 floats), the arrays views of it (np.ndarray on the buffer: one
        # call each): the same dtypes, shapes and values as np.array of each; the singularity
        # measures stay lists until asked for (IKSolution._expand)
        buf = bytearray(_PACK_ONE.size)
        _PACK_ONE.pack_into(buf, 0, *q, *valid, *within)
        flags = np.ndarray((2, 8), np.bool_, buf, 384)
        return IKSolution.one_pose(chain, np.ndarray((8, 6), np.float64, buf), flags[0], flags[1], np.int64(status),
                                   np.float64(excess), np.float64(deficit), (sin5, (2, 2, 1)),
                                   (elbow, (1, 2, 1)), (shoulder, (1, 1, 1)), (wsing, (2, 2, 1)), (ssing, (1, 1, 1))), ok


def _compiled(chain: Chain, C: IKConstants, JM: JointMap):
    """``(solve_rows, solve_one, solve_one_checked, cf, ci, gc)`` of the compiled chunk solver
    (:mod:`.spherical_kernel`) when the compiled kernels are on (:mod:`kinematics.accel`) and
    cover the chain, else None (the numpy and scalar paths run)."""
    kern = accel.kernel("spherical_ik")
    if kern is None:
        return None
    P = chain.__dict__.get("_ik_spherical_kernel")
    if P is None:     # once per set of chain numbers (a new chain with the same tool reuses them)
        params, gc = by_value("spherical kernel", chain, lambda c: (kernel_params(C, JM), guard_params(c)))
        P = (*kern, params[0], params[1], gc) if params is not None and gc is not None else ()
        object.__setattr__(chain, "_ik_spherical_kernel", P)   # a cache on the frozen chain
    return P or None


def _solve_compiled(chain, compiled, Tf, shape, n, theta_ref, workers) -> IKSolution:
    """:meth:`SphericalWrist.solve` by the compiled chunk solver: the same rotation check per
    chunk (an error names the pose), the chunks on ``workers`` threads (the kernel releases the
    GIL), the same arrays as the numpy solver (views of one row per pose)."""
    solve_rows, _, _, cf, ci, _ = compiled
    if not Tf.flags.c_contiguous:
        Tf = np.ascontiguousarray(Tf)
    fo = np.empty((n, NF))
    bo = np.empty((n, NB), dtype=bool)
    status = np.empty(n, dtype=np.int64)      # pose_status's values and dtype, from the kernel
    one = theta_ref.shape[1] == 1

    def run(start: int) -> None:
        sl = slice(start, min(n, start + CHUNK))
        if solve_rows(cf, ci, Tf[sl], theta_ref if one else theta_ref[:, sl], ORTHONORMAL_TOL, fo[sl], bo[sl], status[sl]):
            check_rotations(Tf[sl], start, shape)   # a pose the kernel's check refused: this names it and raises

    for_chunks(n, CHUNK, workers, run)
    valid, within, deficit = bo[:, :8], bo[:, 8:16], fo[:, 56]

    def rs(a):
        return a.reshape(shape + a.shape[1:])

    return IKSolution(chain=chain, shape=shape, q=rs(fo[:, :48].reshape(n, 8, 6)), valid=rs(valid), within=rs(within),
                      status=rs(status), excess=rs(fo[:, 55]), deficit=rs(deficit),
                      sin5=rs(fo[:, 48:52].reshape(n, 2, 2, 1)), elbow=rs(fo[:, 52:54].reshape(n, 1, 2, 1)),
                      shoulder=rs(fo[:, 54].reshape(n, 1, 1, 1)), wsing=rs(bo[:, 16:20].reshape(n, 2, 2, 1)),
                      ssing=rs(bo[:, 20].reshape(n, 1, 1, 1)))


def _one_compiled(chain, compiled, T, Tl, ref1: float, ref4: float, check: bool):
    """One pose by the compiled solver: ``(IKSolution, FK guard flags or None)``, the batched
    solver's result for the pose; None when the kernel's check of the pose refuses it and the
    caller's (:func:`~kinematics.transforms.check_pose_single`, which names the defect) is still
    to run (``Tl`` None: it has not run yet)."""
    _, solve_one, solve_checked, cf, ci, gc = compiled
    if T.dtype != np.float64 or not T.flags.c_contiguous:
        T = np.ascontiguousarray(T, dtype=np.float64)
    fo = np.empty((14, 6))          # the row of NF values (joints fo[:8], the measures), then per branch
    if check:                       # valid, within, the singularity flags, the FK guard's flags
        bo = np.empty((4, 8), dtype=bool)
        status = solve_checked(cf, ci, gc, T, ref1, ref4, ORTHONORMAL_TOL, fo, bo)
    else:
        bo = np.empty((3, 8), dtype=bool)
        status = solve_one(cf, ci, T, ref1, ref4, ORTHONORMAL_TOL, fo, bo)
    if status < 0:
        return None
    q, valid = fo[:8], bo[0]
    ok = bo[3].tolist() if check else None
    m, m2 = fo[8:10].tolist()       # the measures as the scalar path gives them: lists, expanded when asked
    f = bo[2].tolist()
    sol = IKSolution.one_pose(chain, q, valid, bo[1], _STATUS[status] if status < len(_STATUS) else np.int64(status),
                              np.float64(m2[1]), np.float64(m2[2]), (m[:4], (2, 2, 1)), (m[4:6], (1, 2, 1)),
                              (m2[0], (1, 1, 1)), (f[:4], (2, 2, 1)), (f[4], (1, 1, 1)))
    # the per-branch measures (8, 3) for the compiled variants (kinematics.variants), left as the
    # kernel's rows (4, 6) of them (a view; reshape(-1, 3) where they are read)
    sol.__dict__["_branch_measures"] = fo[10:]
    return sol, ok


#: the statuses as the numpy scalars the batched solver's one-pose answer holds (immutable: shared)
_STATUS = tuple(np.int64(k) for k in range(8))


def _constants(chain: Chain) -> tuple[IKConstants, JointMap]:
    """The solver's constants and joint map of ``chain``, cached on the frozen chain."""
    return solver_constants(chain, "_ik_spherical", ik_constants)


#: The solver instance :mod:`kinematics.solvers` registers.
SPHERICAL = SphericalWrist()


_WORK = threading.local()


def _work(m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The chunk solver's buffers for ``m`` poses, all contiguous, carved from one buffer kept
    per thread between calls (6 MB for CHUNK poses): per shoulder (13, 2, m), per arm branch
    (13, 4, m), and the poses' rows (16, m) (:func:`._chunks.chunk_rows`). Fresh ones cost their
    page faults, more than the arithmetic on them (8,192 poses in one call: 1.7-2.2 us per pose
    against 1.03 us)."""
    flat = getattr(_WORK, "flat", None)
    if flat is None or flat.size < 94 * m:
        flat = _WORK.flat = np.empty(94 * max(m, CHUNK))
    return flat[:26 * m].reshape(13, 2, m), flat[26 * m:78 * m].reshape(13, 4, m), flat[78 * m:94 * m].reshape(16, m)


def _sign_rows(sa1: float) -> tuple[slice, slice]:
    """The rows of a per-arm-branch block (2 elbow x 2 shoulder, m), flattened to (4, m), where
    ``sin(gamma) = +|sin gamma|`` and where it is ``-|sin gamma|``, each pair in shoulder order.
    Elbow up <=> sign(sin gamma) * shoulder_sign == -sin(alpha1) (kinematics.labels): for
    ``sin(alpha1) > 0`` the + rows are (down, left), (up, right) = rows 2, 1, else rows 0, 3."""
    rows_21, rows_03 = slice(2, 0, -1), slice(0, 4, 3)
    return (rows_21, rows_03) if sa1 > 0 else (rows_03, rows_21)


def _shift_where(q: np.ndarray, mask: np.ndarray, step: float, scratch: np.ndarray | None = None) -> None:
    """``q + step`` where ``mask``, ``q`` elsewhere, in place and bit for bit, with plain
    arithmetic (numpy's masked ``where=`` loops cost ~5x a pass): ``q - w`` with ``w = -step``
    there and ``+0.0`` elsewhere (``q - 0.0`` is ``q``, signed zeros included; ``q - (-s)`` is
    ``q + s``). ``scratch``: a buffer of ``q``'s shape for ``w``."""
    w = np.multiply(mask, step, out=scratch)
    np.subtract(0.0, w, out=w)
    np.subtract(q, w, out=q)


def _wrap_into(d: np.ndarray, bounds, out: np.ndarray, scratch: np.ndarray | None = None) -> None:
    """:func:`kinematics.joint_map.map_joint`'s wrap of ``d`` into ``out`` (which may be ``d``):
    the same arithmetic, each conditional shift applied in place where its condition holds
    (``scratch``: a buffer of ``out``'s shape)."""
    if bounds is not None and -3 * math.pi < bounds[0] and bounds[1] <= 3 * math.pi:
        if out is not d:
            np.copyto(out, d)
        if bounds[1] > math.pi:
            mask = out > math.pi
            if mask.any():
                _shift_where(out, mask, -TWO_PI, scratch)
        if bounds[0] <= -math.pi:
            mask = out <= -math.pi
            if mask.any():
                _shift_where(out, mask, TWO_PI, scratch)
    else:
        t = d - math.pi
        t *= 1.0 / TWO_PI
        np.ceil(t, out=t)
        t *= TWO_PI
        np.subtract(d, t, out=out)


def _limit_into(JM: JointMap, j: int, q: np.ndarray, scratch: np.ndarray | None = None):
    """:func:`kinematics.joint_map.limit_joint` of ``q`` in place: the inside mask, or None
    when every value is inside (``scratch``: a buffer of ``q``'s shape)."""
    kind = JM.kind[j]
    if kind == 0:
        return None
    lo, hi = JM.lo[j], JM.hi[j]
    if kind == 2:
        above = q > hi
        below = q < lo                                # both of the unshifted values, as np.where's
        if above.any():
            _shift_where(q, above, -TWO_PI, scratch)
        if below.any():
            _shift_where(q, below, TWO_PI, scratch)
    elif kind == 3:
        shifted, ok = limit_joint(JM, j, q)
        np.copyto(q, shifted)
        return ok
    inside = q >= lo
    inside &= q <= hi
    return inside


def _solve_chunk(C: IKConstants, JM: JointMap, A, theta_ref, q_out, valid_out, within_out, sin5_out, elbow_out,
                 shoulder_out, wsing_out, ssing_out, excess_out, deficit_out) -> None:
    """The batched solver for one chunk of ``m`` poses, given as their batch-last rows ``A``
    (16, m) (row ``4 i + j`` is ``T[:, i, j]``, :func:`._chunks.chunk_rows`). Per-pose values
    are (m,), per shoulder (2, m), per arm branch (2 elbow, 2 shoulder, m) or that flattened to
    (4, m); the outputs, written in place: ``q_out`` (6, 2, 2, 2, m) (joint, elbow, shoulder,
    wrist), ``valid_out`` and ``within_out`` (2, 2, 2, m), ``sin5_out`` and ``wsing_out``
    (2, 2, m), ``elbow_out`` (2, m), the others (m,).

    Every ufunc writes into a buffer (``out=``), reused once its value is dead, and a value the
    branches share is computed once per shoulder: the elbows' ``+-|sin gamma|`` terms enter as one
    product, added or subtracted (``x + (-y)`` is ``x - y`` exactly, and a product with a factor
    negated is the product negated exactly). So each float is the one the expressions in the
    comments give, which :func:`.spherical_single.ik_single_batched` evaluates for one pose."""
    m = A.shape[1]
    mul, add, sub, neg = np.multiply, np.add, np.subtract, np.negative
    # --- step 1: T' = L T K; only its x and z axes and origin are needed
    rx, rz, (wx, wy, wz) = frame_prime(C, [A[0], A[4], A[8]], [A[1], A[5], A[9]], [A[2], A[6], A[10]],
                                       [A[3], A[7], A[11]])

    U, B, _ = _work(m)            # per-shoulder (13, 2, m) and per-arm-branch (13, 4, m) buffers, reused as values die
    B3 = B.reshape(13, 2, 2, m)   # the same, (elbow, shoulder, m): per-shoulder values broadcast over elbows
    P, M = _sign_rows(C.sa1)      # rows with sin(gamma) = +|sin gamma| and -|sin gamma|

    # --- step 2: theta1; shoulder axis: left u >= 0, right u < 0  -> (2, m)
    rho2 = wx * wx
    rho2 += wy * wy                                   # wx^2 + wy^2
    u2 = rho2 - C.e * C.e
    has_shoulder = u2 >= -2.0 * REACH_TOL_M * max(abs(C.e), 1.0)
    u_abs = np.maximum(u2, 0.0, out=shoulder_out)
    np.sqrt(u_abs, out=u_abs)
    u = U[0]                                          # (u_abs, -u_abs)
    u[0] = u_abs
    neg(u_abs, out=u[1])
    num_c = mul(u, wx, out=U[1])
    num_s = mul(u, wy, out=U[2])
    if C.e:
        num_c += C.e * wy
        num_s -= C.e * wx
    theta1 = np.arctan2(num_s, num_c, out=U[3])
    shoulder_sing = np.less(rho2, SHOULDER_SINGULAR_M ** 2, out=ssing_out)
    with np.errstate(invalid="ignore", divide="ignore"):   # rho2 = 0 (shoulder singular) rows are replaced below
        inv_rho2 = np.divide(1.0, rho2, out=u2)
        C1 = mul(num_c, inv_rho2, out=U[4])
        S1 = mul(num_s, inv_rho2, out=U[5])
    if shoulder_sing.any():
        ref1 = np.broadcast_to(theta_ref[0], (m,))
        t1 = np.stack([ref1, ref1 + math.pi])
        np.copyto(theta1, t1, where=shoulder_sing)
        np.copyto(C1, np.cos(t1), where=shoulder_sing)
        np.copyto(S1, np.sin(t1), where=shoulder_sing)

    # --- step 3: theta3 in the J2 plane, per shoulder branch (2, m)
    X = sub(u, C.a1, out=U[6]) if C.a1 else u
    Y = wz - C.b1
    Y *= C.sa1                                        # sa1 (wz - b1)
    r2 = mul(X, X, out=U[7])
    r2 += Y * Y                                       # X^2 + Y^2
    cg = sub(r2, C.a2 * C.a2 + C.L * C.L, out=U[8])
    cg *= 1.0 / (2.0 * C.a2 * C.L)                    # (r2 - (a2^2 + L^2)) (1 / (2 a2 L))
    r = np.sqrt(r2, out=U[9])
    beyond = sub(r, C.reach_max, out=U[10])
    inside = sub(C.reach_min, r, out=r)
    reach_ok = beyond <= REACH_TOL_M
    reach_ok &= inside <= REACH_TOL_M
    reach_ok &= has_shoulder
    np.clip(cg, -1.0, 1.0, out=cg)
    g_abs = np.arccos(cg, out=U[11])
    sg_abs = mul(cg, cg, out=elbow_out)
    sub(1.0, sg_abs, out=sg_abs)
    np.maximum(sg_abs, 0.0, out=sg_abs)
    np.sqrt(sg_abs, out=sg_abs)                       # sqrt(max(1 - cg^2, 0))
    theta3 = B[0]                                     # gamma - phi, gamma = +-g_abs
    sub(g_abs, C.phi, out=theta3[P])
    neg(g_abs, out=theta3[M])
    sub(theta3[M], C.phi, out=theta3[M])

    # --- step 4: theta2 (4, m), with L sin(gamma) = +-ks
    kc = mul(cg, C.L, out=cg)
    kc += C.a2                                        # a2 + L cg
    Xkc = mul(X, kc, out=U[1])
    Ykc = mul(kc, Y, out=U[2])
    ks = mul(sg_abs, C.L, out=U[11])                  # L |sin gamma|
    Xks = mul(X, ks, out=U[12])
    Yks = mul(ks, Y, out=kc)
    num_c2 = B[1]                                     # X kc + Y L sin(gamma)
    add(Xkc, Yks, out=num_c2[P])
    sub(Xkc, Yks, out=num_c2[M])
    num_s2 = B[2]                                     # Y kc - X L sin(gamma)
    sub(Ykc, Xks, out=num_s2[P])
    add(Ykc, Xks, out=num_s2[M])
    theta2 = np.arctan2(num_s2, num_c2, out=B[3])
    with np.errstate(invalid="ignore", divide="ignore"):
        a2r = np.divide(C.a2, r2, out=r2)
    # direction elbow -> wrist = (cos, sin)(theta2 + gamma); turn by -phi for theta23
    dx, dy = B3[1], B3[2]                             # in num_c2's and num_s2's buffers
    mul(a2r, dx, out=dx)
    sub(X, dx, out=dx)
    dx *= 1.0 / C.L                                   # (X - a2r num_c2) (1 / L)
    mul(a2r, dy, out=dy)
    sub(Y, dy, out=dy)
    dy *= 1.0 / C.L                                   # (Y - a2r num_s2) (1 / L)
    C23 = mul(dx, C.cphi, out=B3[4])
    C23 += mul(dy, C.sphi, out=B3[5])                 # dx cphi + dy sphi
    S23 = mul(dy, C.cphi, out=dy)
    S23 -= mul(dx, C.sphi, out=dx)                    # dy cphi - dx sphi

    # --- step 5: wrist. M columns 1 and 3 = R_0_3^T x', R_0_3^T z': Rz(theta1)^T and Rx(alpha1)^T,
    # (x, sa1 z, -sa1 y), per shoulder; then Rz(theta23)^T and Rx(alpha3)^T, (x, sa3 z, -sa3 y)
    def first_half(r, v1x, v1y):
        mul(C1, r[0], out=v1x)
        v1x += mul(S1, r[1], out=v1y)                 # C1 r0 + S1 r1
        mul(C1, r[1], out=v1y)
        v1y -= mul(S1, r[0], out=U[0])                # C1 r1 - S1 r0
        return v1x, v1y, (r[2] if C.sa1 > 0 else -r[2])   # sa1 r2

    def second_half(v1x, v2y, v3x, v3y, tmp):
        mul(C23, v1x, out=v3x)
        v3x += mul(S23, v2y, out=tmp)                 # C23 v1x + S23 v2y
        mul(C23, v2y, out=v3y)
        v3y -= mul(S23, v1x, out=tmp)                 # C23 v2y - S23 v1x
        return v3x, v3y

    v1x_x, v1y_x, v2y_x = first_half(rx, U[1], U[2])
    v1x_z, v1y_z, v2y_z = first_half(rz, U[11], U[12])
    M11, v3y_x = second_half(v1x_x, v2y_x, B3[6], B3[7], B3[1])    # M31 = -sa3 v3y_x
    M13, v3y_z = second_half(v1x_z, v2y_z, B3[8], B3[9], B3[1])    # M33 = -sa3 v3y_z
    k3 = -C.sa3 * C.sa1
    M21 = v1y_x if k3 > 0 else neg(v1y_x, out=v1y_x)   # k3 v1y_x, per shoulder
    M23 = v1y_z if k3 > 0 else neg(v1y_z, out=v1y_z)   # k3 v1y_z
    S5 = mul(M13, M13, out=B3[1])
    S5 += mul(M23, M23, out=U[7])
    np.sqrt(S5, out=S5)                               # sqrt(M13^2 + M23^2) >= 0: the noflip branch
    # C5 = (-s4 s5) M33 = ((-s4 s5) (-sa3)) v3y_z, one sign
    C5 = v3y_z if (-C.s4 * C.s5) * -C.sa3 > 0 else neg(v3y_z, out=v3y_z)
    theta5 = np.arctan2(S5, C5, out=B3[2])
    wsing = np.less(S5, WRIST_SINGULAR_SIN, out=wsing_out)
    theta4 = B3[4]                                    # atan2(s5 M23, s5 M13)
    if C.s5 > 0:
        np.arctan2(M23, M13, out=theta4)
    else:
        np.arctan2(neg(M23, out=U[0]), neg(M13, out=B3[5]), out=theta4)
    with np.errstate(invalid="ignore", divide="ignore"):   # S5 = 0 rows are replaced below
        k5 = np.divide(C.s5, S5, out=B3[5])
        C4 = mul(M13, k5, out=B3[10])
        S4 = mul(M23, k5, out=k5)
    S5w = S5
    if wsing.any():
        ref4 = np.broadcast_to(theta_ref[3], (m,))
        np.copyto(theta4, ref4, where=wsing)
        np.copyto(C4, np.cos(ref4), where=wsing)
        np.copyto(S4, np.sin(ref4), where=wsing)
        # theta5 snaps to the singularity itself (0 or pi): the pose then misses its target by at
        # most |sin theta5| whatever theta4 is (kinematics.tolerances.WRIST_SINGULAR_SIN)
        np.copyto(C5, np.where(C5 < 0.0, -1.0, 1.0), where=wsing)
        np.copyto(theta5, np.where(C5 < 0.0, math.pi, 0.0), where=wsing)
        S5w = np.where(wsing, 0.0, S5)
    num_s6 = mul(S4, M11, out=B3[11])
    num_s6 -= mul(C4, M21, out=B3[12])                # S4 M11 - C4 M21
    if C.s4 * C.s5 < 0:
        neg(num_s6, out=num_s6)                       # (s4 s5)(S4 M11 - C4 M21)
    num_c6 = mul(C4, M11, out=C4)
    num_c6 += mul(S4, M21, out=S4)
    num_c6 *= C5                                      # C5 (C4 M11 + S4 M21)
    term = mul(S5w, v3y_x, out=v3y_x)                 # s4 S5w M31 = (s4 (-sa3)) S5w v3y_x
    if C.s4 * -C.sa3 > 0:
        num_c6 += term
    else:
        num_c6 -= term
    theta6 = np.arctan2(num_s6, num_c6, out=M11)

    # --- controller joints, wrapped and shifted into the limits, written per (joint, branch)
    arm = [theta1.reshape(1, 2, m), theta2.reshape(2, 2, m), theta3.reshape(2, 2, m)]
    # ranges of the raw D-H angles: atan2 in [-pi, pi]; theta3 = gamma - phi
    raw = [(-math.pi, math.pi), (-math.pi, math.pi), (-math.pi - C.phi, math.pi - C.phi)]
    arm_in = np.empty((2, 2, m), dtype=bool)
    arm_in[...] = reach_ok
    qs: list = [None] * 3
    for j in range(3):
        off, sg = float(JM.offset[j]), float(JM.sign[j])
        d = arm[j]                                    # its buffer is dead after this: mapped in place
        if off:
            sub(d, off, out=d)
        bounds: list[float] | None = sorted((sg * (raw[j][0] - off), sg * (raw[j][1] - off)))
        for (jj, i, f) in JM.couple:
            if jj == j:   # theta_j = off + s_j q_j + f q_i
                sub(d, f * qs[i], out=d)
                bounds = None
        if sg < 0:
            neg(d, out=d)
        scratch = B3[12] if j else U[0].reshape(1, 2, m)
        _wrap_into(d, bounds, d, scratch)
        inj = _limit_into(JM, j, d, scratch)
        qs[j] = d
        q_out[j][...] = d[:, :, None]
        if inj is not None:
            arm_in &= inj
    # wrist: the noflip values through the general map; the flipped ones derived from them,
    # theta4/theta6 + pi -> q +- pi, theta5 -> -theta5 (paper eqs. 58-59)
    wa, wb = within_out[:, :, 0], within_out[:, :, 1]
    le0 = np.empty((2, 2, m), dtype=bool)
    wa[...] = arm_in
    wb[...] = arm_in
    for j, d in zip((3, 4, 5), (theta4, theta5, theta6)):
        off, sg = float(JM.offset[j]), float(JM.sign[j])
        if off:
            sub(d, off, out=d)
        if sg < 0:
            neg(d, out=d)
        lo_b, hi_b = sorted((sg * (-math.pi - off), sg * (math.pi - off)))
        qa, qb = q_out[j][:, :, 0], q_out[j][:, :, 1]
        scratch = B3[12]
        _wrap_into(d, (lo_b, hi_b), qa, scratch)
        ina = _limit_into(JM, j, qa, scratch)
        if j == 4:
            neg(d, out=d)
            if off:
                sub(d, 2.0 * sg * off, out=d)        # s(-theta5 - off) = -q - 2 s off
            _wrap_into(d, (-hi_b - 2.0 * sg * off, -lo_b - 2.0 * sg * off), qb, scratch)
        elif JM.kind[j] <= 1:   # np.where(qa > 0, qa - pi, qa + pi) = qa - (pi or pi - 2 pi = -pi, exactly)
            w = np.less_equal(qa, 0.0, out=le0)
            w = np.multiply(w, TWO_PI, out=qb)
            sub(math.pi, w, out=w)
            sub(qa, w, out=qb)
        else:
            np.copyto(qb, wrap_pm_pi(qa))
        inb = _limit_into(JM, j, qb, scratch)
        if ina is not None:
            wa &= ina
        if inb is not None:
            wb &= inb
    valid_out[...] = reach_ok[:, None, :]
    unreachable = None if reach_ok.all() else ~reach_ok
    if unreachable is not None:
        np.copyto(q_out, np.nan, where=unreachable[:, None, :])
    sin5_out[...] = S5
    if unreachable is not None:
        np.copyto(sin5_out, np.nan, where=unreachable)
    # reach diagnostics: how far beyond the outer sphere (best branch), how deep inside the
    # inner region (the lateral-offset cylinder, or the elbow's inner sphere in any branch)
    np.minimum(beyond[0], beyond[1], out=excess_out)
    np.maximum(inside[0], inside[1], out=deficit_out)
    if not has_shoulder.all():
        np.copyto(deficit_out, abs(C.e) - np.sqrt(rho2), where=~has_shoulder)


__all__ = ["SphericalWrist", "SPHERICAL", "IKConstants", "ik_constants", "CHUNK"]
