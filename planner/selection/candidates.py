"""Candidates: every joint configuration that reaches each waypoint.

Per waypoint (a *rung* of the ladder graph): every closed-form IK solution (FK-checked) and
each of its 2*pi equivalents inside the joint limits, with labels and singularity measures. An
``approach``-only waypoint (tool axis given, rotation about it free) is sampled about the tool
axis every ``sampling.approach_step_deg`` and every sample's solutions join the rung.

A waypoint with no candidate is reported with the reason (beyond reach by N mm, inside the
minimum radius, every branch outside the limits, or no configuration matches the pinned
labels), not raised.

Limit (issue 14): a waypoint has at most :data:`MAX_CANDIDATES` candidates (5,000), since the
DP's work on a move is the product of the two rungs' sizes. It is checked twice, before any large
array exists: before IK from the sampling parameters (``round(360 / approach_step_deg)``
samples x 8 IK branches), and after IK from the count of in-limit solutions and their 2*pi
equivalents (counted, not yet expanded). Past it, :class:`~planner.errors.JobError` names the
waypoint (index and name), the count, the limit and the ``approach_step_deg`` that would fit.
At the default step (5 deg, 72 samples) the library robots give 300-2,300 candidates per
approach-only waypoint (up to 32 per sample: 8 branches x the 2*pi equivalents of J4/J6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

import kinematics
from kinematics.labels import BRANCH_LABELS
from kinematics.variants import expand_variants

from ..errors import JobError
from ..job import Job
from .costs import Side

#: Most candidates of one waypoint (see the module docstring). Chosen by measurement
#: (``experiments/bench_select.py --pair``, 2-core Xeon): one move between two rungs of 5,000
#: took 0.17 s with the one-term profiles (paper, uniform) and 1.3 s with singularity-averse
#: (5 terms), 17-68 MB peak in blocks (0.2-1.0 GB as whole matrices, before issue 14); the
#: time grows with the square of the count. At the default approach step the library robots
#: stay below 2,304.
MAX_CANDIDATES = 5000

@dataclass(frozen=True, eq=False)
class Rung(Side):
    """The candidates of one waypoint: a :class:`~planner.selection.costs.Side` (the in-limit joint
    vectors of :class:`kinematics.variants.Variants` with their limit margins), ordered by
    approach sample, branch, then joint values, and where each came from.

    Attributes
    ----------
    sample : (K,) int
        Which sample about the tool axis (0 for a fully specified orientation).
    T_base_tcp : (S, 4, 4)
        The target pose of each sample.
    """

    sample: np.ndarray
    T_base_tcp: np.ndarray

    def label(self, i: int):
        return BRANCH_LABELS[int(self.branch[i])]


@dataclass(frozen=True, eq=False)
class Candidates:
    rungs: list[Rung]
    failed: list[tuple[int, str]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed

    @cached_property
    def flat(self) -> dict:
        """Every rung's fields concatenated (``q`` (sum K, 6), ...) and ``offsets`` (W + 1,):
        candidate k of rung i is row ``offsets[i] + k``. Built once, for gathers over the path."""
        out = {f: np.concatenate([getattr(r, f) for r in self.rungs]) if self.rungs else np.zeros((0,))
               for f in ("q", "branch", "sin_theta5", "shoulder_m", "elbow", "limit_margin")}
        out["offsets"] = np.cumsum([0] + [len(r.q) for r in self.rungs])
        return out


def _pin_mask(job: Job, i: int, branch: np.ndarray) -> np.ndarray:
    pin = job.waypoints[i].pin
    m = np.ones(branch.shape, dtype=bool)
    if pin is None:
        return m
    allowed = [k for k, lab in enumerate(BRANCH_LABELS)       # the labels own the branch order
               if all(want is None or getattr(lab, part) == want
                      for part, want in (("shoulder", pin.shoulder), ("elbow", pin.elbow), ("wrist", pin.wrist)))]
    return np.isin(branch, allowed)


def n_samples(step_deg: float) -> int:
    """How many rotations about the tool axis :func:`sample_about_z` makes at ``step_deg``."""
    return max(1, int(round(360.0 / step_deg)))


def sample_about_z(T: np.ndarray, step_deg: float) -> np.ndarray:
    """Rotations of pose ``T`` about its own z axis every ``step_deg``: (S, 4, 4)."""
    S = n_samples(step_deg)
    ang = np.arange(S) * (2 * math.pi / S)
    Rz = np.zeros((S, 4, 4))
    Rz[:, 0, 0] = Rz[:, 1, 1] = np.cos(ang)
    Rz[:, 0, 1] = -np.sin(ang)
    Rz[:, 1, 0] = np.sin(ang)
    Rz[:, 2, 2] = Rz[:, 3, 3] = 1.0
    return T[None] @ Rz


def build(job: Job, robot, T_base_tcp: np.ndarray, has_rotation: np.ndarray, q_ref: np.ndarray) -> Candidates:
    """Candidates of every waypoint.

    Parameters
    ----------
    T_base_tcp : (W, 4, 4)
        Targets from :func:`planner.job.targets`.
    has_rotation : (W,) bool
        False for approach-only waypoints (sampled about the tool axis).
    q_ref : (6,)
        Reference joints for free joints at singularities (the start configuration).
    """
    W = T_base_tcp.shape[0]
    check_samples(job, has_rotation, kinematics.ik_branches(robot))
    # all poses of all waypoints in one batched IK call: a full orientation is one pose (sample
    # 0), an approach-only waypoint its samples about the tool axis, in waypoint order
    has_rotation = np.asarray(has_rotation, dtype=bool)
    counts = np.where(has_rotation, 1, n_samples(job.sampling.approach_step_deg))
    first = np.cumsum(counts) - counts           # each waypoint's first pose
    owner_a = np.repeat(np.arange(W), counts)
    samp_a = np.arange(len(owner_a)) - first[owner_a]
    P = np.empty((len(owner_a), 4, 4))
    P[first[has_rotation]] = T_base_tcp[has_rotation]
    for i in np.flatnonzero(~has_rotation).tolist():
        P[first[i]:first[i] + counts[i]] = sample_about_z(T_base_tcp[i], job.sampling.approach_step_deg)
    sol = kinematics.ik(robot, P, q_ref=q_ref, check=True)
    q = np.where(np.isnan(sol.q), 0.0, sol.q).reshape(-1, 6)
    within = sol.within_limits.reshape(-1)
    _check_counts(job, robot, q, within, owner_a, W)
    rows, qs = expand_variants(robot, q, within)
    K = sol.K
    pose_of = rows // K
    br = sol.label_index.reshape(-1)[rows]      # the label (= the branch for the closed-form classes)
    wp_of = owner_a[pose_of]
    sin5 = sol.sin_theta5.reshape(-1)[rows]
    shoulder = sol.shoulder_m.reshape(-1)[rows]
    elbow = sol.elbow.reshape(-1)[rows]
    margin = _limit_margin(robot, qs)
    bounds = np.searchsorted(wp_of, np.arange(W + 1))
    pose_bounds = np.searchsorted(owner_a, np.arange(W + 1))
    # the pinned labels of every waypoint at once, then one gather of every field: each rung
    # is a slice of the kept rows (same rows, same order as waypoint by waypoint)
    keep = np.ones(len(rows), dtype=bool)
    for i, wp in enumerate(job.waypoints):
        if wp.pin is not None:
            a, b = int(bounds[i]), int(bounds[i + 1])
            keep[a:b] = _pin_mask(job, i, br[a:b])
    if keep.all():                                # no pin removed anything: every row, no gather
        kept = bounds
        q_k, br_k, samp_k = qs, br, samp_a[pose_of]
        sin5_k, shoulder_k, elbow_k, margin_k = sin5, shoulder, elbow, margin
    else:
        sl = np.flatnonzero(keep)
        kept = np.searchsorted(sl, bounds)        # rung i is kept rows kept[i]:kept[i + 1]
        q_k, br_k, samp_k = qs[sl], br[sl], samp_a[pose_of[sl]]
        sin5_k, shoulder_k, elbow_k, margin_k = sin5[sl], shoulder[sl], elbow[sl], margin[sl]
    rungs: list[Rung] = []
    failed: list[tuple[int, str]] = []
    kl, pl = kept.tolist(), pose_bounds.tolist()   # plain ints: slicing by numpy scalars is slower
    for i in range(W):
        a, b = kl[i], kl[i + 1]
        rung = Rung(q=q_k[a:b], branch=br_k[a:b], sample=samp_k[a:b], sin_theta5=sin5_k[a:b],
                    shoulder_m=shoulder_k[a:b], elbow=elbow_k[a:b], limit_margin=margin_k[a:b],
                    T_base_tcp=P[pl[i]:pl[i + 1]])
        rungs.append(rung)
        if b == a:
            failed.append((i, _why(job, i, sol, pl[i], pl[i + 1], bool(bounds[i + 1] > bounds[i]))))
    out = Candidates(rungs=rungs, failed=failed)
    if W:       # the rungs are consecutive slices of the gathered fields: those are ``flat``, not a copy of them
        out.__dict__["flat"] = {"q": q_k, "branch": br_k, "sin_theta5": sin5_k, "shoulder_m": shoulder_k, "elbow": elbow_k,
                                "limit_margin": margin_k, "offsets": kept}
    return out


def _limit_margin(robot, qs: np.ndarray) -> np.ndarray:
    """``np.minimum(qs - lower, upper - qs).min(axis=1)``, (K,): the smallest distance of any
    joint to its limit, computed column by column (the same differences and the same minimum;
    numpy's loops over rows of 6 joints are several times slower)."""
    lower, upper = np.asarray(robot.lower, dtype=float).tolist(), np.asarray(robot.upper, dtype=float).tolist()
    out = np.empty(len(qs))
    tmp = np.empty(len(qs))
    for j in range(qs.shape[1]):
        col = qs[:, j]
        d = np.subtract(col, lower[j], out=out if j == 0 else tmp)
        np.minimum(d, np.subtract(upper[j], col), out=d)
        if j:
            np.minimum(out, d, out=out)
    return out


def _where(job: Job, i: int) -> str:
    name = job.waypoints[i].name
    return f"waypoints[{i}]" + (f" ({name})" if name else "")


def _fitting_step(samples: int, count: int) -> str:
    """The approach step (deg, rounded up to 0.01) at which ``count`` candidates from ``samples``
    samples would scale down to :data:`MAX_CANDIDATES`."""
    fit = max(1, samples * MAX_CANDIDATES // count)
    return f"{math.ceil(36000.0 / fit) / 100:g}"


def check_samples(job: Job, has_rotation: np.ndarray, branches: int = 8) -> None:
    """Before IK: samples x ``branches`` IK branches (the solver class's slots,
    :func:`kinematics.ik.solver_branches`) of each approach-only waypoint within the limit (also
    run by the service on a request's job, so that an asynchronous job is refused before it is queued)."""
    step = job.sampling.approach_step_deg
    S = n_samples(step)
    count = branches * S
    if count <= MAX_CANDIDATES:
        return
    errs = [(_where(job, int(i)), f"approach only, sampled every sampling.approach_step_deg = {step:g} deg: {S} samples "
                             f"about the tool axis x {branches} IK branches = up to {count:,} candidates, above the limit of "
                             f"{MAX_CANDIDATES:,} per waypoint; use approach_step_deg >= {_fitting_step(S, count)} "
                             f"or give the waypoint a full orientation")
            for i in np.flatnonzero(~np.asarray(has_rotation, dtype=bool))]
    if errs:
        raise JobError(errs)


def _check_counts(job: Job, robot, q: np.ndarray, within: np.ndarray, owner: np.ndarray, W: int) -> None:
    """After IK, before expanding: each waypoint's in-limit solutions and their 2*pi
    equivalents (counted as :func:`kinematics.variants.expand_variants` expands them) within
    the limit."""
    from kinematics.tolerances import LIMIT_TOL_RAD
    lo = np.asarray(robot.lower) - LIMIT_TOL_RAD
    hi = np.asarray(robot.upper) + LIMIT_TOL_RAD
    two_pi = 2.0 * math.pi
    n = np.maximum(np.floor((hi - q) / two_pi) - np.ceil((lo - q) / two_pi) + 1.0, 0.0).prod(axis=1)
    counts = np.bincount(owner[np.arange(len(q)) // (len(q) // len(owner))], weights=np.where(within, n, 0.0), minlength=W)
    bad = np.flatnonzero(counts > MAX_CANDIDATES)
    if bad.size == 0:
        return
    step = job.sampling.approach_step_deg
    S = n_samples(step)
    errs = []
    for i in bad:
        c = int(counts[i])
        if (owner == i).sum() > 1:
            fix = f"use approach_step_deg >= {_fitting_step(S, c)} or give the waypoint a full orientation"
            how = f"{S} samples about the tool axis every sampling.approach_step_deg = {step:g} deg give"
        else:
            fix = "narrow the joint limits of the wide joints"
            how = "its IK solutions give"
        errs.append((_where(job, int(i)), f"{how} {c:,} candidates (IK solutions and their 2*pi equivalents "
                                          f"within the joint limits), above the limit of {MAX_CANDIDATES:,} per "
                                          f"waypoint; {fix}"))
    raise JobError(errs)


def _why(job: Job, i: int, sol, p0: int, p1: int, had_any: bool) -> str:
    where = _where(job, i)
    if had_any:
        pin = job.waypoints[i].pin
        want = ", ".join(f"{k}={v}" for k, v in pin.model_dump().items() if v is not None) if pin else ""
        return f"{where}: no configuration matches the pinned labels ({want})"
    # for a sampled tool axis, report the sample that came closest (least beyond reach)
    best = min(range(p0, p1), key=lambda p: float(sol.reach_excess_m[p]))
    extra = f" (best of {p1 - p0} samples about the tool axis)" if p1 - p0 > 1 else ""
    return f"{where}: {sol.reason((best,))}{extra}"
