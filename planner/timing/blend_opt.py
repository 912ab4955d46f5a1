"""Passing velocities chosen by optimisation (casadi + Ipopt), the alternative to the
heuristic of :func:`planner.timing.ptp.passing_velocities`.

Model (per move i, joint j, distance d = |dq_j|, limits v, a of the move, passing speeds u0, u1
along the joint's direction of motion): the minimum time of a velocity/acceleration-limited
1-D move is ``max(T_tri, T_trap)`` with

.. math::
    T_{tri} = (2\\sqrt{a d + (u_0^2 + u_1^2)/2} - u_0 - u_1) / a, \\quad
    T_{trap} = (2v - u_0 - u_1)/a + (d - (2v^2 - u_0^2 - u_1^2)/(2a)) / v

and a synchronised move lasts as long as its slowest joint, so the program minimises
``sum_i T_i`` subject to ``T_i >= T_tri, T_trap`` for every joint, ``0 <= u <= pl/100 * v``,
``u0^2 + u1^2 <= 2 a d`` (each joint can still stop inside the move: without it the chosen
speeds made ruckig's moves slower than stopping, measured), and ``u T <= d`` on both
adjacent moves (no joint passes faster than its mean speed there: the joints stay consistent
with one synchronised move). A joint that reverses or rests
at a waypoint passes it at 0. Jerk is not in the model; ruckig then computes each move exactly
(jerk included) to the chosen target velocities, so the real cycle time is ruckig's, and the
caller keeps these velocities only when ruckig's cycle is not longer than with the heuristic's.
(Capping each move's acceleration at the jerk-reachable ~(d J^2)^(1/3) was tried: worse.)

The PL level bounds the speed here as a fraction of the joint's velocity limit (the heuristic
uses a fraction of the mean speed, :mod:`.limits`): both are documented modes of one PL knob.
"""

from __future__ import annotations

import os

import numpy as np

from .limits import MoveLimits, limit_arrays, pl_fraction


def optimal_passing_velocities(q_path: np.ndarray, limits: list[MoveLimits], pl, warm: np.ndarray | None = None) -> np.ndarray:
    """Velocities (W + 1, 6) at the start, every waypoint and the end (start and end: 0).

    Built as one vectorised SX program (matrix expressions, not a constraint per joint and
    move: the build is then ~10x cheaper for long jobs) and solved with Ipopt.
    """
    os.environ.setdefault("OMP_NUM_THREADS", "1")   # Ipopt/MUMPS threading costs 10x CPU here
    import casadi as ca

    q_path = np.asarray(q_path, dtype=float)
    W = len(q_path) - 1
    out = np.zeros((W + 1, 6))
    if W < 2:
        return out
    dq = np.diff(q_path, axis=0)                          # (W, 6)
    dist = np.abs(dq)
    vel, acc = limit_arrays(limits, ("vel", "acc"))        # (W, 6) each
    # which (waypoint, joint) may pass with a speed: same direction on both sides, pl > 0
    free = np.zeros((W + 1, 6), dtype=bool)
    cap = np.zeros((W + 1, 6))
    frac = np.array([pl_fraction(int(p)) for p in pl])
    free[1:W] = (np.sign(dq[:-1]) * np.sign(dq[1:]) > 0) & (frac[:-1, None] > 0)
    cap[1:W] = frac[:-1, None] * np.minimum(vel[:-1], vel[1:])
    if not free.any():
        return out
    idx = np.argwhere(free)
    n = len(idx)
    x = ca.SX.sym("x", n + W)                            # passing speeds, then move times
    # U: the free speeds in place, structural zeros elsewhere (a dense selection product cost 0.16 s)
    U = ca.SX.zeros(W + 1, 6)
    for k, (i, j) in enumerate(idx):
        U[int(i), int(j)] = x[k]
    T = x[n:]
    u0, u1 = U[:W, :], U[1:, :]
    D, V, A = ca.DM(dist), ca.DM(vel), ca.DM(acc)
    moving = ca.DM((dist > 0).astype(float))
    Tm = ca.repmat(T, 1, 6)
    t_tri = (2 * ca.sqrt(A * D + (u0 ** 2 + u1 ** 2) / 2) - u0 - u1) / A
    t_trap = (2 * V - u0 - u1) / A + (D - (2 * V * V - u0 ** 2 - u1 ** 2) / (2 * A)) / V
    # a joint passes a waypoint no faster than its mean speed over either adjacent move
    # (u T <= d): keeps the joints' speeds consistent with one synchronised move, which the
    # per-joint time model cannot see; without it ruckig's cycle came out 70% longer
    Ui = U[1:W, :]
    mean_in = ca.repmat(T[:W - 1], 1, 6) * Ui - D[:W - 1, :]
    mean_out = ca.repmat(T[1:], 1, 6) * Ui - D[1:, :]
    g = ca.vertcat(ca.vec(moving * (Tm - t_tri)), ca.vec(moving * (Tm - t_trap)), ca.vec(2 * A * D - u0 ** 2 - u1 ** 2),
                   ca.vec(-mean_in), ca.vec(-mean_out))
    ng = g.shape[0]
    nlp = {"x": x, "f": ca.sum1(T), "g": g}
    solver = ca.nlpsol("blend", "ipopt", nlp, {"print_time": False,
                                                "ipopt": {"print_level": 0, "sb": "yes", "max_iter": 500, "tol": 1e-8,
                                                          "hessian_approximation": "limited-memory"}})
    lbx = np.concatenate([np.zeros(n), np.zeros(W)])
    ubx = np.concatenate([cap[free], np.full(W, np.inf)])
    # a feasible start: the heuristic's speeds (or 0) and the stop-to-stop times of the model
    u_start = np.zeros(n) if warm is None else np.minimum(np.abs(warm[free]), cap[free])
    t_start = np.max(2 * np.sqrt(dist / acc) + dist / vel, axis=1)
    res = solver(x0=np.concatenate([u_start, t_start]), lbx=lbx, ubx=ubx, lbg=np.zeros(ng), ubg=np.full(ng, np.inf))
    u = np.asarray(res["x"]).reshape(-1)[:n]
    for k, (i, j) in enumerate(idx):
        # inside the box and the stopping constraint even if Ipopt stopped short
        s_ = float(np.clip(u[k], 0.0, cap[i, j]))
        for m in (i - 1, i):
            s_ = min(s_, float(np.sqrt(max(0.0, 2 * acc[m, j] * dist[m, j]))))
        out[i, j] = np.sign(dq[i - 1, j]) * s_
    return out
