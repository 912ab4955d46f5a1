"""Linear moves (MOVL): the segment into a ``movl`` waypoint is a straight line in Cartesian
space (position linear, orientation slerp), sampled every ``sampling.movl_step_mm`` /
``movl_step_deg``, with IK at every sample. A linear move keeps its configuration: the graph may
only connect candidates of the same IK branch, and only when that branch's joint path, followed
continuously from the start candidate, stays valid, inside the limits, away from the wrist
singularity and free of jumps, and ends exactly at the end candidate.

What stops a branch is reported with the distance along the segment where it happens.

For a solver class whose branch slots have no fixed meaning from pose to pose (the
``general`` class, :mod:`kinematics.solvers.general`) the solutions of successive samples are
joined into paths by continuity (each path takes the nearest solution of the next sample,
closest pairs first, :func:`_track`), the path of a start candidate is the one that starts at
its joints (mod 2*pi), and an end candidate is reached when the path arrives at its joints:
the same rule, without the slot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import kinematics
from kinematics.labels import BRANCH_LABELS
from kinematics.transforms import make_transform, matrix_to_quat, quat_to_matrix

#: |sin theta5| below this along a linear move is a wrist-singularity hit (0.57 deg).
MOVL_WRIST_SIN = 1e-2
#: a joint moving more than this between two samples is a jump (a singularity passed nearby)
MOVL_JUMP_RAD = math.radians(10.0)
#: the followed path must arrive at the end candidate to this tolerance (rad)
ARRIVE_TOL_RAD = 1e-6


def slerp(q0: np.ndarray, q1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) spherical interpolation, shortest arc: (len(t), 4)."""
    d = float(q0 @ q1)
    if d < 0:
        q1, d = -q1, -d
    if d > 1 - 1e-12:
        out = q0[None] + t[:, None] * (q1 - q0)[None]
        return out / np.linalg.norm(out, axis=1, keepdims=True)
    th = math.acos(d)
    s = math.sin(th)
    return (np.sin((1 - t) * th)[:, None] * q0 + np.sin(t * th)[:, None] * q1) / s


def rotation_angle(T0: np.ndarray, T1: np.ndarray) -> float:
    """The angle of the rotation from ``T0`` to ``T1`` (rad, 0..pi): what the slerp turns
    (:func:`kinematics.transforms.rotation_angle_between`, accurate near zero)."""
    from kinematics.transforms import rotation_angle_between
    return float(rotation_angle_between(T0[:3, :3], T1[:3, :3]))


def line_poses(T0: np.ndarray, T1: np.ndarray, u, quats=None) -> np.ndarray:
    """Poses of the linear move T0 -> T1 at path parameters ``u`` (m,) in [0, 1]: position
    linear, orientation slerp (the one interpolation of a linear move, planning and timing).
    ``quats``: the two orientations as (w, x, y, z), when the caller has them already."""
    u = np.asarray(u, dtype=float)
    qa, qb = quats if quats is not None else (matrix_to_quat(T0[:3, :3]), matrix_to_quat(T1[:3, :3]))
    p = T0[:3, 3][None] + u[:, None] * (T1[:3, 3] - T0[:3, 3])[None]
    return make_transform(quat_to_matrix(slerp(qa, qb, u)), p)


def interpolate(T0: np.ndarray, T1: np.ndarray, step_mm: float, step_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples of the straight segment T0 -> T1 (both included, uniform in the path parameter)
    and their distance along it (mm)."""
    dist_mm = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3])) * 1000.0
    ang_deg = math.degrees(rotation_angle(T0, T1))
    n = max(1, math.ceil(dist_mm / step_mm), math.ceil(ang_deg / step_deg))
    t = np.linspace(0.0, 1.0, n + 1)
    return line_poses(T0, T1, t), t * dist_mm


@dataclass
class Segment:
    """One linear move: each branch's followed joint path, or why it stops."""

    waypoint: int
    paths: np.ndarray                  # (8, S, 6) unwrapped joint paths from sample 0
    ok: np.ndarray                     # (8,) the branch can make the whole move
    stops: dict = field(default_factory=dict)   # branch -> (reason, distance mm)
    length_mm: float = 0.0
    tracked: bool = False              # paths joined by continuity (the general class), not slots
    labels: np.ndarray | None = None   # (K,) label index of each path's start (tracked paths)

    def label(self, k: int):
        return BRANCH_LABELS[int(self.labels[k]) if self.labels is not None else k]

    def describe(self) -> str:
        parts = [f"{self.label(k).short}: {why} at {d:.1f} mm" for k, (why, d) in sorted(self.stops.items())]
        return "; ".join(parts)

    def path_for(self, q_start: np.ndarray, branch: int) -> int | None:
        """The path a move from joints ``q_start`` (of IK branch or label ``branch``) follows:
        the branch itself, or for tracked paths the one that starts at ``q_start`` (mod 2*pi;
        None when none does)."""
        if not self.tracked:
            return int(branch)
        d = np.abs((self.paths[:, 0] - q_start + math.pi) % (2 * math.pi) - math.pi).max(axis=1)
        hit = np.flatnonzero((d < ARRIVE_TOL_RAD) & self.ok)
        if hit.size == 0:
            hit = np.flatnonzero(d < ARRIVE_TOL_RAD)
        return int(hit[0]) if hit.size else None


    def path_from(self, q_start: np.ndarray, branch: int) -> tuple[int, np.ndarray] | None:
        """The joint path a move from joints ``q_start`` (of IK branch or label ``branch``)
        follows (:meth:`path_for`) and that path shifted to start exactly at ``q_start`` (its
        2*pi equivalent): ``(k, (S, 6))``, or None when no path starts there."""
        k = self.path_for(q_start, branch)
        return None if k is None else (k, self.paths[k] + (q_start - self.paths[k, 0]))


def _track(q: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solutions of successive samples joined into continuous paths: ``q`` (S, K, 6) and
    ``valid`` (S, K) reordered so that slot k of sample s+1 is the solution nearest to slot k
    of sample s (wrapped joint distance, closest pairs first); the permutation (S, K)."""
    S, K = valid.shape
    perm = np.tile(np.arange(K), (S, 1))
    for s in range(1, S):
        prev = q[s - 1, perm[s - 1]]
        pv = valid[s - 1, perm[s - 1]]
        d = np.abs((q[s][None, :, :] - prev[:, None, :] + math.pi) % (2 * math.pi) - math.pi).max(axis=2)
        d[~pv] = np.inf
        d[:, ~valid[s]] = np.inf
        order = np.argsort(d, axis=None)
        row = np.full(K, -1)
        used = np.zeros(K, dtype=bool)
        for flat in order:
            a, b = divmod(int(flat), K)
            if not np.isfinite(d[a, b]):
                break
            if row[a] < 0 and not used[b]:
                row[a] = b
                used[b] = True
        free = iter(np.flatnonzero(~used))
        for a in range(K):
            if row[a] < 0:
                row[a] = next(free)
        perm[s] = row
    idx = np.arange(S)[:, None]
    return q[idx, perm], valid[idx, perm], perm


def follow(robot, T_from: np.ndarray, T_to: np.ndarray, step_mm: float, step_deg: float, q_ref, waypoint: int) -> Segment:
    """IK along the segment and each branch followed continuously from its start value."""
    Ts, s_mm = interpolate(T_from, T_to, step_mm, step_deg)
    sol = kinematics.ik(robot, Ts, q_ref=q_ref, check=True)
    K = sol.K
    tracked = not sol.fixed_slots
    qs, vs, s5s, labels = sol.q, sol.valid, sol.sin_theta5, None
    if tracked:
        qs, vs, perm = _track(sol.q, sol.valid)
        s5s = np.take_along_axis(sol.sin_theta5, perm, axis=1)
        labels = sol.label_index[0]
    q = np.transpose(qs, (1, 0, 2))                          # (K, S, 6)
    valid = vs.T                                             # (K, S)
    s5 = s5s.T
    paths = np.unwrap(np.where(np.isnan(q), 0.0, q), axis=1)
    ok = np.ones(K, dtype=bool)
    stops = {}
    for k in range(K):
        if tracked and not valid[k, 0]:
            ok[k] = False            # no solution starts this path: nothing to report
            continue
        checks = [
            (~valid[k], "unreachable (beyond reach or inside the minimum radius)"),
            (s5[k] < MOVL_WRIST_SIN, "wrist singularity (|theta5| < 0.6 deg)"),
        ]
        step = np.abs(np.diff(paths[k], axis=0)).max(axis=1)
        jump = np.concatenate([[False], step > MOVL_JUMP_RAD])
        checks.append((jump, "joint jump of more than 10 deg between samples (singularity nearby)"))
        first = None
        for mask, why in checks:
            hit = np.flatnonzero(mask)
            if hit.size and (first is None or hit[0] < first[1]):
                first = (why, int(hit[0]))
        if first is not None:
            ok[k] = False
            stops[k] = (first[0], float(s_mm[first[1]]))
    return Segment(waypoint=waypoint, paths=paths, ok=ok, stops=stops, length_mm=float(s_mm[-1]), tracked=tracked,
                   labels=labels)


def edge_matrix(robot, seg: Segment, q_prev: np.ndarray, br_prev: np.ndarray, q_cur: np.ndarray, br_cur: np.ndarray,
                joint_weights, motion_weight: float, report: dict | None = None) -> np.ndarray:
    """Extra edge cost of the linear move between every candidate pair, (Kb, Ka) like every edge
    term: inf where the move cannot keep its configuration, else the followed path's weighted
    length minus the straight joint distance (the motion term already counts that).
    ``report`` collects limit hits."""
    Ka, Kb = len(q_prev), len(q_cur)
    out = np.full((Kb, Ka), np.inf)
    w = np.asarray(joint_weights, dtype=float)
    lo, hi = robot.lower - 1e-9, robot.upper + 1e-9
    s_mm = np.linspace(0.0, seg.length_mm, seg.paths.shape[1])
    for a in range(Ka):
        followed = seg.path_from(q_prev[a], int(br_prev[a]))
        if followed is None or not seg.ok[followed[0]]:
            continue
        k, path = followed
        outside = (path < lo) | (path > hi)
        if outside.any():
            if report is not None:
                i, j = np.argwhere(outside)[0]
                report.setdefault(k, (f"{robot.joint_names[j]} limit", float(s_mm[i])))
            continue
        arrive = np.abs(q_cur - path[-1]).max(axis=1) < ARRIVE_TOL_RAD
        same = np.flatnonzero(arrive if seg.tracked else (br_cur == k) & arrive)
        if same.size:
            length = float(np.abs(np.diff(path, axis=0)).sum(axis=0) @ w)
            straight = np.abs(q_cur[same] - q_prev[a]) @ w
            out[same, a] = motion_weight * np.maximum(length - straight, 0.0)
    return out
