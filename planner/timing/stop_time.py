"""Rest-to-rest durations of phase-synchronised ruckig moves in closed form.

ruckig's rest-to-rest phase-synchronised duration is the largest of the joints' own
time-optimal rest-to-rest times (phase synchronisation scales the limiting joint's profile to
the others; where that would break a limit, ruckig falls back to time synchronisation at the
same duration), and a joint's time-optimal time under velocity, acceleration and jerk limits
has a closed form (:func:`joint_stop_times`). It matched ruckig's continuous duration to 5e-16
relative on 60,000 random moves of four robots at three feeds (tests/selection/test_cycle_time.py
checks 18,000 on every run). The time laws stretch a rest-to-rest move to whole control periods
(:func:`planner.timing.ptp.ruckig_segment`), so the closed form gives the stretched duration
exactly except where the continuous duration lies within rounding of where the period count
changes (:data:`BOUNDARY_REL`): those moves are for ruckig itself to time. Used by the ptp law's
passing velocities (:func:`planner.timing.ptp.stop_durations`) and the ``cycle-time`` selection
(:mod:`planner.selection.cycle_time`).
"""

from __future__ import annotations

import numpy as np

#: a move whose continuous duration ``T`` lies within ``BOUNDARY_REL * T / dt`` (+ 1e-12) control
#: periods of where the period count changes (``T / dt = n + 1e-9``) is timed by ruckig itself:
#: the closed form agrees with ruckig to 5e-16 relative on random moves (tested to 1e-14), so
#: only such a move could round to another count. A move of exactly n periods, 1e-9 periods
#: from the change, is decided by the closed form up to n ~ 1e4 (common: round limits, moves of
#: 180 deg)
BOUNDARY_REL = 1e-13
#: the slack of the stretch to whole periods, ``ceil(T / dt - CEIL_SLACK)``: ruckig_segment's own
#: (planner/timing/ptp.py ``_whole_periods`` uses this one, so the closed form cannot drift from it)
CEIL_SLACK = 1e-9


def joint_stop_times(d: np.ndarray, v: np.ndarray, a: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Time-optimal rest-to-rest duration (s) of one joint over the distance ``|d|`` (rad) under
    velocity, acceleration and jerk limits ``v, a, j`` (broadcast).

    The profile ramps the velocity up to its peak ``vp`` and down again (symmetric), cruising
    at ``v`` when the distance allows. A ramp to ``vp`` lasts :math:`\\tau(v_p) = v_p / a + a / j`
    when :math:`v_p \\ge a^2 / j` (the acceleration limit is reached), else
    :math:`2 \\sqrt{v_p / j}`, and the two ramps cover :math:`v_p \\tau(v_p)`. Hence

    .. math::
        T = \\begin{cases}
        \\tau(v) + d / v & d \\ge v \\tau(v) \\\\
        2 (v_p / a + a / j),\\ v_p = \\tfrac{a}{2}\\left(\\sqrt{a^2/j^2 + 4 d / a} - a / j\\right)
            & 2 a^3 / j^2 \\le d < v \\tau(v) \\\\
        4 \\sqrt[3]{d / (2 j)} & d < \\min(2 a^3 / j^2, v \\tau(v))
        \\end{cases}

    References: the seven-phase jerk-limited profile of Berscheid and Kroeger, "Jerk-limited
    Real-time Trajectory Generation with Arbitrary Target States", RSS 2021 (ruckig), for a
    start and target at rest.
    """
    d = np.abs(np.asarray(d, dtype=float))
    a_j = a / j
    tau_v = np.where(v >= a * a_j, v / a + a_j, 2.0 * np.sqrt(v / j))
    with np.errstate(divide="ignore", invalid="ignore"):
        cruise = tau_v + d / v
        vp = 0.5 * a * (np.sqrt(a_j * a_j + 4.0 * d / a) - a_j)
        ramp = 2.0 * (vp / a + a_j)
        jerk_only = 4.0 * np.cbrt(d / (2.0 * j))
    short = np.where(d >= 2.0 * a * a_j * a_j, ramp, jerk_only)
    return np.where(d >= v * tau_v, cruise, short)


def stretched_stop_durations(d: np.ndarray, v: np.ndarray, a: np.ndarray, j: np.ndarray, dt: float):
    """The whole-period durations (N,) s of rest-to-rest moves of joint distances ``d`` (N, n) rad
    under limits ``v, a, j`` (broadcast to d), as :func:`planner.timing.ptp.ruckig_segment`
    stretches them (``k dt``, ``k = ceil(T / dt - 1e-9)``; a move of zero length keeps 0), and
    a mask (N,) of the moves the closed form cannot decide: a joint within rounding of a change of
    its period count (:data:`BOUNDARY_REL`) and within a period of the move's largest, or a move
    of at most one period (:func:`tiny_moves`)."""
    t = joint_stop_times(d, v, a, j)
    x = t / dt - CEIL_SLACK
    k = np.ceil(x)
    g = np.where(k > 0, k * dt, t)           # ruckig_segment's stretch: k periods (a zero move: T)
    out = g.max(axis=1)                      # g is non-decreasing: max_j g(T_j) = g(max_j T_j)
    near = np.abs(x - np.rint(x)) < BOUNDARY_REL * np.abs(x) + 1e-12
    amb = (near & (g > out[:, None] - 1.5 * dt)).any(axis=1) | tiny_moves(out, dt)
    return out, amb


def tiny_moves(durations: np.ndarray, dt: float) -> np.ndarray:
    """Where closed-form stretched durations are at most one period but not zero: moves of at most
    2 j dt^3 (2.5e-7 rad at 125 rad/s^3 and 4 ms). ruckig times a move of 1e-15 rad or less as
    zero (measured: 1e-15 -> 0 s, 1e-14 -> 1.4e-5 s), where the closed form gives a period;
    ruckig decides these (they are rare: near-identical configurations)."""
    return (durations > 0) & (durations <= dt)
