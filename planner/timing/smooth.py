"""``smooth`` time law: time-optimal motion along a smooth joint path through the selected
configurations, with toppra (joint velocity and acceleration limits, and joint torque limits
from pinocchio's inverse dynamics when the robot file has inertial data).

The path is a clamped cubic spline through the waypoints (zero velocity at both ends),
parameterised by cumulative joint-space distance. Known toppra pitfalls (measured here),
handled here:

* a cubic spline overshoots the waypoints' range (0.1-0.2 rad seen): the spline is checked
  densely against the joint limits and, where it leaves them, the straight segment's midpoint is
  inserted as an extra knot (up to ``MAX_DENSIFY`` rounds) before giving up with an error;
* the re-sampled result exceeds the limits by a few percent (``ParametrizeConstAccel``: 1-5 %
  acceleration, 0.5 % velocity; torque <= 0.6 % with the interpolation scheme): the limits
  handed to toppra are scaled by ``MARGINS[k]`` and the verifier decides; on a violation the
  next, tighter margin is tried.

The smooth path passes every waypoint exactly, at a time between two samples in general (it
does not stop there): like a blend, ``waypoint_sample`` is the sample closest to it. All moves
use the lowest FJ of the job (one continuous time law; documented limitation).
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import TimingError
from .limits import move_limits
from .trajectory import SmoothSegment, Trajectory, const_accel_eval  # noqa: F401  (SmoothSegment: its home was here)
from .verify import TrajectoryViolation

#: limit scale factors tried in turn until the verifier accepts the trajectory
MARGINS = (0.97, 0.93, 0.85, 0.7)
#: rounds of knot insertion against spline overshoot
MAX_DENSIFY = 4
#: grid points per path segment (between two knots) given to toppra
GRID_PER_SEGMENT = 12


def _torque_constraint(inv_dyn, tau_lim: np.ndarray, cache: dict):
    """toppra's ``JointTorqueConstraint`` (interpolation scheme, no friction) with its inverse
    dynamics for all grid points in three batched calls instead of three calls a point, and its
    coefficients kept in ``cache`` for the next margin on the same path and grid (only the torque
    limit changes). The same coefficients as toppra's bit for bit (a test holds it to it)."""
    import toppra.constraint as constraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    class BatchedJointTorque(constraint.JointTorqueConstraint):
        def compute_constraint_params(self, path, gridpoints):
            if path.dof != self.get_dof():
                raise ValueError(f"Wrong dimension: constraint dof ({self.get_dof()}) not equal to path dof "
                                 f"({path.dof})")
            key = (id(path), np.asarray(gridpoints).tobytes())
            if cache.get("key") != key:
                p, ps, pss = path.eval(gridpoints), path.evald(gridpoints), path.evaldd(gridpoints)
                zero = np.zeros_like(p)
                c = inv_dyn(p, zero, zero)
                a = inv_dyn(p, zero, ps) - c
                b = inv_dyn(p, ps, pss) - c
                for i in range(self.dof):      # toppra adds the dry friction (0 here) the same way
                    c[:, i] += self.fs_coef[i] * np.sign(ps[:, i])
                cache.clear()
                cache.update(key=key, abc=(a, b, c), path=path)
            a, b, c = (x.copy() for x in cache["abc"])
            dof = self.dof
            F = np.zeros((dof * 2, dof))
            g = np.zeros(dof * 2)
            g[0:dof] = self.tau_lim[:, 1]
            g[dof:] = -self.tau_lim[:, 0]
            F[0:dof, :] = np.eye(dof)
            F[dof:, :] = -np.eye(dof)
            return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints, identical=True)

    return BatchedJointTorque(inv_dyn, np.column_stack([-tau_lim, tau_lim]), np.zeros(len(tau_lim)),
                              discretization_scheme=constraint.DiscretizationType.Interpolation)


def _spline(knots: np.ndarray):
    import toppra as ta
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
    return ta.SplineInterpolator(s, knots, bc_type="clamped"), s


def _within_limits_path(robot, q_path: np.ndarray):
    """Knots (waypoints plus inserted midpoints) whose spline stays inside the joint limits, and
    the index of each waypoint among the knots."""
    knots = [q for q in q_path]
    is_wp = [True] * len(knots)
    for _ in range(MAX_DENSIFY + 1):
        K = np.array(knots)
        path, s = _spline(K)
        # 40 points a segment, every segment in one evaluation of the spline
        ss = np.concatenate([np.linspace(s[i], s[i + 1], 40) for i in range(len(K) - 1)])
        qs = path(ss)
        out = ((qs < robot.lower - 1e-9) | (qs > robot.upper + 1e-9)).reshape(len(K) - 1, 40 * 6).any(axis=1)
        bad_segments = [int(i) for i in np.flatnonzero(out)]
        if not bad_segments:
            return K, np.flatnonzero(is_wp), path, s
        for i in reversed(bad_segments):
            knots.insert(i + 1, 0.5 * (knots[i] + knots[i + 1]))
            is_wp.insert(i + 1, False)
    raise TimingError(f"smooth: the spline through the waypoints leaves the joint limits even after {MAX_DENSIFY} rounds "
                      f"of knot insertion; use mode 'ptp'")


def time_smooth(robot, q_path: np.ndarray, fj, dt: float = 0.004, torque: bool | None = None, verify_fn=None) -> Trajectory:
    """Time-optimal smooth trajectory through ``q_path`` (start + waypoints).

    ``torque``: use joint torque limits (default: when the robot file has inertia and torques).
    ``verify_fn(traj)`` decides whether a margin is accepted (the caller's verifier).
    """
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    logging.getLogger("toppra").setLevel(logging.WARNING)
    q_path = np.asarray(q_path, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(q_path, axis=0), axis=1) > 1e-12])
    if not keep[1:].any():
        raise TimingError("smooth: every waypoint equals the start: nothing to move")
    pts = q_path[keep]
    knots, wp_knot, path, s = _within_limits_path(robot, pts)
    lim = move_limits(robot, float(np.min(fj)))
    use_torque = (torque if torque is not None else (robot.max_torque is not None and robot.inertia is not None))
    inv_dyn = None
    if use_torque:
        from .dynamics import InverseDynamics
        if robot.max_torque is None:
            raise TimingError(f"smooth: robot {robot.name!r} has no max_torque_nm in its file")
        inv_dyn = InverseDynamics(robot)
    grid = np.unique(np.concatenate([np.linspace(s[i], s[i + 1], GRID_PER_SEGMENT + 1) for i in range(len(s) - 1)]))
    last_error = None
    torque_cache: dict = {}      # the torque coefficients of this path and grid, for every margin
    for margin in MARGINS:
        cons = [constraint.JointVelocityConstraint(np.column_stack([-lim.vel, lim.vel]) * margin),
                constraint.JointAccelerationConstraint(np.column_stack([-lim.acc, lim.acc]) * margin,
                                                       discretization_scheme=constraint.DiscretizationType.Interpolation)]
        if inv_dyn is not None:
            tl = np.asarray(robot.max_torque) * margin
            cons.append(_torque_constraint(inv_dyn, tl, torque_cache))
        inst = algo.TOPPRA(cons, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        out = inst.compute_trajectory(0.0, 0.0)
        if out is None:
            raise TimingError(f"smooth: toppra could not parameterise the path ({inst.problem_data.return_code})")
        traj = _sample(out, inst, s, wp_knot, keep, len(q_path) - 1, dt)
        if verify_fn is None:
            return traj
        try:
            verify_fn(traj)
            if margin != MARGINS[0]:
                traj.notes.append(f"smooth: limits scaled to {margin:.0%} for toppra to pass the verifier")
            return traj
        except TrajectoryViolation as exc:   # try a tighter margin
            last_error = exc
    raise TimingError(f"smooth: no margin in {MARGINS} passed the verifier: {last_error}")


def _sample(out, inst, s_knots, wp_knot, keep, W: int, dt: float) -> Trajectory:
    """Samples at the control period; waypoint times from the path velocities at the grid."""
    grid = np.asarray(inst.problem_data.gridpoints)
    sd = np.asarray(inst.problem_data.sd_vec)
    # constant path acceleration between grid points: dt_k = 2 ds / (sd_k + sd_k+1)
    dts = 2.0 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-12)
    t_grid = np.concatenate([[0.0], np.cumsum(dts)])
    T = float(out.duration)
    n = int(np.floor(T / dt + 1e-9))
    t = np.arange(n + 1) * dt
    if T - t[-1] > 1e-9:
        t = np.append(t, T)
    q, qd, qdd = const_accel_eval(out, t)
    # time of each kept waypoint, then of every waypoint (a repeated one shares its time)
    t_knot = np.interp(s_knots[wp_knot], grid, t_grid)
    t_wp_kept = t_knot[1:]
    kept_idx = np.cumsum(keep[1:]) - 1          # for each waypoint, its kept index
    t_wp = t_wp_kept[np.maximum(kept_idx, 0)]
    t_wp[-1] = T
    wp = np.array([int(np.argmin(np.abs(t - tw))) for tw in t_wp], dtype=np.int64)
    starts = np.concatenate([[0.0], t_wp[:-1]])
    durations = np.diff(np.concatenate([[0.0], t_wp]))
    segs = [SmoothSegment(out, float(starts[i]), float(durations[i])) for i in range(W)]
    return Trajectory(t=t, q=q, qd=qd, qdd=qdd, jerk=None, waypoint_sample=wp, durations=durations, mode="smooth",
                      dt=dt, segments=segs, segment_start=starts)
