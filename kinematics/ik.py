"""Inverse kinematics of any supported 6R chain: :func:`ik`, the one entry point.

:func:`ik` picks the solver class of the chain (the first in
:data:`kinematics.solvers.REGISTRY` that accepts it, as :func:`kinematics.solvers.solver_for`; once
per chain), sends one pose given as a (4, 4) array to the solver's single-pose path and
anything else to its batched path, and with ``check=True`` verifies every solution by forward
kinematics. The result is an :class:`~kinematics.solution.IKSolution` whatever the class.

The class is decided per chain, never at load time: a robot file loads, and FK, the URDF and
the pinocchio model work, for any valid 6R chain. :func:`solver_class` names the class that
handles a chain (None when no registered solver does) and :func:`no_solver_reason` says why
none does; :func:`ik` on such a chain raises a :class:`~kinematics.errors.ChainError` (a user
error: exit status 2 in the CLI, 422 in the service) with that reason.
"""

from __future__ import annotations

import numpy as np

from .chain import Chain
from .fk import chain_of
from .fk import fk_check as _fk_check
from .solution import IKSolution, pose_status, solution_error
from .errors import ChainError
from .solvers import REGISTRY, Solver
from .status import BEYOND_REACH, INSIDE_MIN_RADIUS, OK, OUTSIDE_LIMITS, STATUS_NAMES, IKStatus


def ik(robot, T_base_tcp, *, q_ref=None, check: bool = False, workers: int = 1) -> IKSolution:
    """Every IK solution of each pose.

    Parameters
    ----------
    robot : robots.RobotSpec or Chain
        A chain that a registered solver class accepts (:func:`solver_class`; the spherical
        class: a spherical wrist with parallel J2/J3, see :attr:`Chain.spherical_wrist_defect`).
    T_base_tcp : array_like, (..., 4, 4)
        Target TCP poses in the robot base frame, metres. Rotations must be orthonormal to
        ``ORTHONORMAL_TOL``.
    q_ref : array_like, (6,) or (..., 6), optional
        Controller joints used where the pose leaves a joint free (theta4 at the wrist
        singularity, theta1 at the shoulder singularity). Default all zeros.
    check : bool
        Re-run FK on every solution and invalidate any that misses the pose by more than
        ``CHECK_POS_TOL_M`` / ``CHECK_ROT_TOL_RAD`` (none should; this is a guard).
    workers : int
        Threads over chunks of poses (numpy releases the GIL inside its loops).

    Returns
    -------
    IKSolution
        Fixed shape ``(..., 8, 6)``; see its attributes.

    Raises
    ------
    ChainError
        No solver class handles the chain: the message names the robot, each class's failed
        test (:func:`no_solver_reason`) and says that no solver handles it yet.
    KinematicsError
        Invalid input: shapes, NaN or inf, a rotation that is not orthonormal.
    """
    chain = robot.chain if hasattr(robot, "chain") else robot
    solver = chain.__dict__.get("_ik_solver") if isinstance(chain, Chain) else None
    if solver is None:
        chain = chain_of(robot)
        solver = _solver(chain)
        if solver is None:
            raise ChainError(no_solver_reason(chain))
        object.__setattr__(chain, "_ik_solver", solver)   # a cache on the frozen chain, like cached_property
    if isinstance(T_base_tcp, np.ndarray) and T_base_tcp.shape == (4, 4):
        if not check:
            return solver.solve_one(chain, T_base_tcp, q_ref)
        # with the check, one pose has always had the batched solver's result: a solver whose
        # scalar path reproduces it exactly (solve_one_checked, with the scalar FK guard's
        # flags) gives it without numpy
        one = getattr(solver, "solve_one_checked", None)
        if one is not None and (q_ref is None or np.shape(q_ref) == (6,)):
            sol, ok = one(chain, T_base_tcp, q_ref)
            if not all(ok):
                _invalidate_misses_single(sol, ok)
            return sol
    sol = solver.solve(chain, T_base_tcp, q_ref, workers=workers)
    if check:
        _invalidate_misses(chain, sol, np.asarray(T_base_tcp, dtype=np.float64))
    return sol


def _solver(chain: Chain) -> Solver | None:
    """The first registered solver that accepts ``chain`` (the order of ``REGISTRY``), or None."""
    for solver in REGISTRY.values():
        if solver.accepts(chain) is None:
            return solver
    return None


def solver_class(robot) -> str | None:
    """The name of the solver class (a key of :data:`kinematics.solvers.REGISTRY`, e.g.
    ``"spherical"``) that :func:`ik` uses for ``robot`` (a RobotSpec or Chain), or None when no
    registered solver handles its chain (:func:`no_solver_reason` says why)."""
    chain = chain_of(robot)
    cached = chain.__dict__.get("_ik_solver")
    solver = cached if cached is not None else _solver(chain)
    return None if solver is None else solver.name


def ik_branches(robot) -> int:
    """How many branch slots :func:`ik` returns per pose for ``robot`` (``IKSolution.K``): 8
    for the closed-form classes, 16 for the general class; 8 when no solver handles the chain
    (:func:`ik` then refuses it)."""
    chain = chain_of(robot)
    cached = chain.__dict__.get("_ik_solver")
    solver = cached if cached is not None else _solver(chain)
    return 8 if solver is None else int(solver.K)


def no_solver_reason(robot) -> str | None:
    """None when a registered solver handles ``robot``'s chain; otherwise the message of the
    ChainError that :func:`ik` raises: the robot's name, each class's test that failed (the
    parameter and its value) and that no solver handles the chain yet, while FK works."""
    chain = chain_of(robot)
    reasons = []
    for solver in REGISTRY.values():
        why = solver.accepts(chain)
        if why is None:
            return None
        reasons.append(f"{solver.name}: {why}")
    return (f"robot {chain.name!r}: no IK solver handles this chain yet ({'; '.join(reasons)}); "
            f"forward kinematics, the URDF and the pinocchio model work for it, IK and planning do not")


def _invalidate_misses_single(sol: IKSolution, ok: list[bool]) -> None:
    """:func:`_invalidate_misses` for one pose (batch shape ()): ``ok`` the flags of the scalar
    FK guard (:func:`kinematics.fk.fk_check_single`) of its branches."""
    miss = sol.valid & ~np.array(ok)   # never, unless a solver is wrong (as the batched guard)
    sol.valid = sol.valid & ~miss
    sol.within_limits = sol.within_limits & ~miss
    q = sol.q.copy()
    q[miss] = np.nan
    sol.q = q
    sol.status = np.int64(pose_status(sol.valid, sol.within_limits, sol.inner_deficit_m))


def _invalidate_misses(chain: Chain, sol: IKSolution, T: np.ndarray) -> None:
    """The FK guard: branches whose joints miss their pose become invalid (q NaN, not within
    the limits) and the statuses follow. ``T`` is the validated (..., 4, 4) target."""
    K = sol.q.shape[-2]
    ok = _fk_check(chain, sol.q.reshape(-1, K, 6), sol.valid.reshape(-1, K), T.reshape(-1, 4, 4))
    miss = sol.valid & ~ok.reshape(sol.valid.shape)
    if miss.any():   # never, unless a solver is wrong: then only the missing branches change
        sol.valid &= ~miss
        sol.within_limits &= ~miss
        sol.q[miss] = np.nan
        sol.status = pose_status(sol.valid, sol.within_limits, sol.inner_deficit_m)


__all__ = ["ik", "solver_class", "ik_branches", "no_solver_reason", "IKSolution", "solution_error", "IKStatus", "OK", "BEYOND_REACH", "INSIDE_MIN_RADIUS",
           "OUTSIDE_LIMITS", "STATUS_NAMES"]
