"""Joint limits of a move, and what FJ and PL mean: one place for both mappings.

FJ (joint feed, percent) is a time stretch: the motion is the same, slower. At override
``s = fj / 100`` a trajectory needs ``v * s``, ``a * s^2`` and ``j * s^3`` of the robot's
limits, so the limits of a move at FJ s are ``(v_max s, a_max s^2, j_max s^3)``. (Scaling all
three linearly would change the motion's shape with the feed.)

PL (blending level, 0..100) is a fraction of the available velocity kept through a waypoint:
``pl = 0`` stops exactly; ``pl = p`` lets each joint pass the waypoint with at most ``p`` percent
of the smaller of its mean speeds on the two adjacent moves (0 where the joint reverses), and
never more than it can still stop from inside either move (``v^2 <= 2 a |dq|``). See
:func:`planner.timing.ptp.passing_velocities`.

A linear move (MOVL) starts and ends at rest: the waypoint before it and its own waypoint are
exact stops whatever their PL (:func:`effective_pl`), in the trajectory and in the program alike,
with one exception: a corner between two linear moves in a dialect whose PL is the blend
distance in mm (KUKA ``C_DIS``, ABB zones, URScript ``r``; ``Dialect.linear_blend``) is blended
inside that zone (:mod:`.blend`). A joint move into or out of a linear move, and linear corners
of Syntec (whose PL semantics for MOVL the paper does not give) and Fanuc (``CNT`` is not a
distance), stop: a program that blends where the trajectory stops would not run as planned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import TimingError


@dataclass(frozen=True)
class MoveLimits:
    vel: np.ndarray   # (6,) rad/s
    acc: np.ndarray   # (6,) rad/s^2
    jerk: np.ndarray  # (6,) rad/s^3


def limit_arrays(limits, fields=("vel", "acc", "jerk")) -> tuple:
    """``np.array([getattr(x, f) for x in limits])`` (W, 6) for each of ``fields``, the same
    arrays, from one row per distinct limits object (a plan has one per feed: stacking 200 rows
    three times over cost 0.2-0.4 ms of a 9 ms blended ptp law of 200 moves)."""
    slot: dict[int, int] = {}
    distinct: list[MoveLimits] = []
    rows = []
    for x in limits:
        k = slot.get(id(x))
        if k is None:
            k = slot[id(x)] = len(distinct)
            distinct.append(x)
        rows.append(k)
    take = np.array(rows, dtype=np.intp)
    return tuple(np.array([getattr(x, f) for x in distinct])[take] for f in fields)


def move_limits(robot, fj: float) -> MoveLimits:
    """Limits of one move at joint feed ``fj`` percent (0 < fj <= 100)."""
    if not 0.0 < fj <= 100.0:
        raise TimingError(f"fj: expected 0 < fj <= 100 percent, got {fj!r}")
    s = fj / 100.0
    return MoveLimits(vel=np.asarray(robot.max_vel) * s, acc=np.asarray(robot.max_acc) * s * s,
                      jerk=np.asarray(robot.max_jerk) * s ** 3)


def effective_pl(pl, linear_moves, corners=()) -> np.ndarray:
    """The PL of each move as it is timed and programmed: ``pl`` (W,) with 0 at the end of
    every linear move and of the move before it (module docstring), except at ``corners``
    (waypoint indices between two linear moves that blend, :mod:`.blend`). ``linear_moves``:
    the indices of the linear moves."""
    out = np.array(pl, dtype=int)
    for i in linear_moves:
        for k in (i, i - 1):
            if k >= 0 and k not in corners:
                out[k] = 0
    return out


def pl_fraction(pl: int) -> float:
    """The fraction of the available passing velocity a PL level keeps (module docstring)."""
    if not 0 <= pl <= 100:
        raise TimingError(f"pl: expected 0..100, got {pl!r}")
    return pl / 100.0
