"""Distances between the arm and the cell, at configurations and along motions, with a guarantee.

**At a configuration** (:func:`distances`): for every checked pair of shapes, a lower bound of
their distance in numpy over all configurations at once, in three levels, each only for the
pairs the one before left below the refinement threshold: (1) every pair: the distance of the
two shapes' bounding spheres, and for an obstacle the gap between the axis-aligned boxes around
the two (the larger; a wall 3 m long has a useless sphere and a tight box); (2) the
segment-to-segment distance of the two bounding capsules minus their radii (exact for two
capsules or spheres: the capsules *are* the shapes); (3) coal's exact distance
(``coal.distance``, GJK at 1e-9 m).
So every value below the threshold is the true distance, and every value above it a true lower
bound: a configuration is in collision exactly when some pair is closer than the clearance.

**Along a motion** (:func:`check_motions`): conservative advancement (Mirtich 1996; the method
of coal's own continuous collision and of FCL's ``conservativeAdvancement``). Along a straight
joint-space move ``q(s) = qa + s (qb - qa)``, ``s`` in [0, 1], no point of a shape moves farther
than ``m = sum_j R_jk |dtheta_j|``: the velocity of a point is ``sum_j dtheta_j z_j x (p - o_j)``
and ``|p - o_j| <= R_jk``, a bound of the distance of any point of shape k from joint j's
origin ``o_j`` (on its axis) valid at every configuration (the lengths of the links between, by
the triangle inequality, plus the shape's own extent: ``Cell.motion_radius``). So if a pair is
at distance ``d`` at ``s``,
it stays at least the clearance ``c`` apart on ``[s, s + (d - c) / m]``, and the check advances
by the smallest such step over the pairs. For a link and a fixed obstacle ``m`` is the link's
bound over every joint that moves it; for two links only the joints between them count (the
joints before both move the two rigidly together), with the farther link's radii. It declares a collision where some
pair comes within ``c + CA_TOL_M`` (so a move that passes within 0.5 mm above the clearance may
be refused; none that comes closer than the clearance passes), and refuses a move it has not
proven after :data:`MAX_CA_STEPS` steps. No sample spacing is involved: a plate of any
thickness between two configurations is found (tests/cell/test_motion.py). Before advancing,
:data:`REFUTE_SAMPLES` exact samples of every move are checked in one batch: a move with one
within the clearance is refused there at once (a sample decides a refusal, never a proof).

A sampled path (the IK samples of a linear move, the samples of the timed trajectory) is
checked as the polyline through its samples, with the same bound, span by span
(:func:`check_path`). How far the controller's path departs from that polyline between two
samples is the interpolation's own error, not covered here: a joint at acceleration ``a``
leaves the chord between samples ``dt`` apart by at most ``a dt^2 / 8`` (6e-6 rad at 3 rad/s^2
and 4 ms; a MOVL's IK samples are 1 mm / 0.5 deg apart on the line).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: a move is refused where a pair comes within the clearance plus this (m): the advancement's
#: least step is then CA_TOL_M / (the move's largest point motion), so the number of steps is bounded
CA_TOL_M = 5e-4
#: the most advancement steps of one move before it is refused as not proven clear
MAX_CA_STEPS = 4000
#: pairs whose broad-phase bound is below the clearance plus this (m) get coal's exact distance
REFINE_BAND_M = 0.05
#: exact samples of each move checked first (:func:`check_motions`): a move with one within the
#: clearance is refused at once, the advancement only has to prove the others
REFUTE_SAMPLES = 7


def segment_distances(p1, q1, p2, q2) -> np.ndarray:
    """Distance between segments ``p1 -> q1`` and ``p2 -> q2`` (arrays (..., 3), broadcast);
    Ericson, Real-Time Collision Detection, 5.1.9 (closest points of two segments), with the
    degenerate cases (a segment of no length) handled."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = (d1 * d1).sum(-1)
    e = (d2 * d2).sum(-1)
    f = (d2 * r).sum(-1)
    c = (d1 * r).sum(-1)
    b = (d1 * d2).sum(-1)
    pa, pe = a > 0.0, e > 0.0                 # which segments have a length
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = a * e - b * b
        # both segments: the closest points of the lines, clamped to the first, then the second
        s = np.where(denom > 1e-12 * a * e, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
        t = np.clip(t, 0.0, 1.0)
        # the second is a point: the first's closest point to it; the first is a point: the second's
        s = np.where(pe, s, np.clip(-c / a, 0.0, 1.0))
        t = np.where(pe, t, 0.0)
        s = np.where(pa, s, 0.0)
        t = np.where(pa, t, np.where(pe, np.clip(f / e, 0.0, 1.0), 0.0))
    diff = (p1 + d1 * s[..., None]) - (p2 + d2 * t[..., None])
    return np.sqrt((diff * diff).sum(-1))


@dataclass
class Distances:
    """Pair distances at N configurations: ``d`` (N, P) m (exact below the threshold the caller
    gave, a lower bound above it) and the link frames used (N, 7, 4, 4: ``base_link``..``link6``)."""

    d: np.ndarray
    frames: np.ndarray


def distances(cell, q: np.ndarray, refine_below=None, *, exact: bool = True) -> Distances:
    """Every checked pair's distance at controller joints ``q`` (N, 6) (see the module docstring);
    exact where below ``refine_below`` (a number, or an (N, P) array: per configuration and pair;
    default: the clearance plus :data:`REFINE_BAND_M`). ``exact=False``: the numpy levels only
    (the caller refines what it needs: :meth:`planner.cell.Cell.check_configs`)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    N = len(q)
    thr = cell.clearance + REFINE_BAND_M if refine_below is None else refine_below
    F = cell.link_frames(q)                                # (N, 7, 4, 4)
    Fs = F[:, cell.frame_of]                               # (N, R, 4, 4)
    R_, t_ = Fs[..., :3, :3], Fs[..., :3, 3]
    a = np.einsum("nrij,rj->nri", R_, cell.p0) + t_
    b = np.einsum("nrij,rj->nri", R_, cell.p1) + t_
    pa, pb = cell.pairs[:, 0], cell.pairs[:, 1]
    R = cell.R
    env = cell.env_pairs                                   # pairs whose second shape is an obstacle
    # level 1, every pair: the bounding spheres of the two capsules, and for an obstacle the gap
    # between the axis-aligned boxes (the larger: both are lower bounds)
    rad = cell.radius
    ca = 0.5 * (a + b)
    ra = 0.5 * np.linalg.norm(b - a, axis=-1) + rad[None, :R]           # (N, R)
    cen = np.concatenate([ca, np.broadcast_to(cell.obs_centre, (N, len(cell.obstacles), 3))], axis=1)
    rr = np.concatenate([ra, np.broadcast_to(cell.obs_sphere, (N, len(cell.obstacles)))], axis=1)
    diff = cen[:, pa] - cen[:, pb]
    d = np.sqrt((diff * diff).sum(-1)) - rr[:, pa] - rr[:, pb]
    if env.any():
        ea = pa[env]
        lo = np.minimum(a[:, ea], b[:, ea]) - rad[ea][:, None]
        hi = np.maximum(a[:, ea], b[:, ea]) + rad[ea][:, None]
        io = pb[env] - R
        gap = np.maximum(np.maximum(cell.obs_lo[io] - hi, lo - cell.obs_hi[io]), 0.0)
        g = np.sqrt((gap * gap).sum(-1))
        d[:, env] = np.maximum(d[:, env], g)
    # level 2, the pairs whose bound is below the threshold: the bounding capsules' distance
    # (the shapes' own for capsules and spheres); an overlap's depth is kept, not the boxes' 0
    near = d < thr
    rows, cols = np.nonzero(near)
    if rows.size:
        i, k = pa[cols], pb[cols]
        A = np.concatenate([a, np.broadcast_to(cell.obs_p0, (N, len(cell.obstacles), 3))], axis=1)
        B = np.concatenate([b, np.broadcast_to(cell.obs_p1, (N, len(cell.obstacles), 3))], axis=1)
        seg = segment_distances(A[rows, i], B[rows, i], A[rows, k], B[rows, k]) - rad[i] - rad[k]
        lvl1 = d[rows, cols]
        keep_box = env[cols] & (lvl1 > 0) & (lvl1 > seg)   # the boxes' gap is the better bound
        d[rows, cols] = np.where(keep_box, lvl1, seg)
    # level 3: coal's exact distance where the bound is still below the threshold
    if exact:
        rows, cols = np.nonzero((d < thr) & ~cell.exact_pairs)
    else:
        rows = cols = np.zeros(0, dtype=np.intp)
    if len(rows):
        d[rows, cols] = cell.exact_distances(Fs, rows, cols)
    return Distances(d=d, frames=F)


@dataclass
class MotionCheck:
    """The result of :func:`check_motions` for E moves.

    Attributes
    ----------
    ok : (E,) bool
        Proven to keep the clearance on the whole move.
    s : (E,) float
        Where a refused move was refused (fraction of the move, 0..1); NaN when ok.
    pair : (E,) int
        The pair found too close there (index into ``cell.pairs``); -1 when ok or unproven.
    dist : (E,) float
        That pair's distance there (m); NaN when ok.
    min_bound : (E,) float
        The least distance bound met along the move (a lower bound of its clearance, m).
    steps : int
        Advancement steps taken (the longest move's).
    """

    ok: np.ndarray
    s: np.ndarray
    pair: np.ndarray
    dist: np.ndarray
    min_bound: np.ndarray
    steps: int


def motion_bounds(cell, qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """(E, P): how far, at most, the shapes of each pair move relative to each other along each
    straight joint move ``qa -> qb`` (m; the module docstring's ``m``)."""
    dth = np.abs((np.asarray(qb, dtype=float) - np.asarray(qa, dtype=float)) @ cell.robot.chain.joint_map.T)
    return dth @ cell.pair_motion_radius


def check_motions(cell, qa: np.ndarray, qb: np.ndarray, max_steps: int = MAX_CA_STEPS) -> MotionCheck:
    """Conservative advancement along E straight joint moves ``qa[e] -> qb[e]`` at once (see the
    module docstring)."""
    qa = np.atleast_2d(np.asarray(qa, dtype=float))
    qb = np.atleast_2d(np.asarray(qb, dtype=float))
    E = len(qa)
    c = cell.clearance
    m = motion_bounds(cell, qa, qb)
    dq = qb - qa
    s = np.zeros(E)
    ok = np.zeros(E, dtype=bool)
    s_hit = np.full(E, np.nan)
    pair = np.full(E, -1)
    dist = np.full(E, np.nan)
    min_bound = np.full(E, np.inf)
    active = np.arange(E)
    steps = 0
    # refute first: a few exact samples of every move in one batch; a move with a sample within
    # the clearance is refused there without advancing to it (advancement then only proves)
    if E and len(cell.pairs):
        u = np.arange(1, REFUTE_SAMPLES + 1) / (REFUTE_SAMPLES + 1)
        Dr = distances(cell, (qa[:, None] + u[None, :, None] * dq[:, None]).reshape(-1, 6), c).d
        Dr = Dr.reshape(E, len(u), -1)
        close = Dr.min(axis=2) < c                                     # (E, samples): exact below c
        bad = close.any(axis=1)
        if bad.any():
            e = np.flatnonzero(bad)
            j = np.argmax(close[e], axis=1)                              # the first close sample
            k = np.argmin(Dr[e, j], axis=1)
            s_hit[e], pair[e], dist[e] = u[j], k, Dr[e, j, k]
            min_bound[e] = Dr[e, j, k]
            active = np.flatnonzero(~bad)
    while active.size and steps < max_steps:
        steps += 1
        # coal refines only the pairs whose bound would stop the step short of the move's end
        # (within the band): the others cannot shorten it
        ma = m[active]
        need = c + CA_TOL_M + np.minimum(ma * (1.0 - s[active, None]), REFINE_BAND_M)
        D = distances(cell, qa[active] + s[active, None] * dq[active], need).d
        min_bound[active] = np.minimum(min_bound[active], D.min(axis=1) if D.shape[1] else np.inf)
        close = D < c + CA_TOL_M
        hit = close.any(axis=1)
        if hit.any():
            h = active[hit]
            k = np.argmin(D[hit], axis=1)
            s_hit[h], pair[h], dist[h] = s[h], k, D[hit, k]
        with np.errstate(divide="ignore"):
            step = np.where(ma > 0, (D - c) / ma, np.inf).min(axis=1) if D.shape[1] else np.full(len(active), np.inf)
        s_new = s[active] + step
        done = ~hit & (s_new >= 1.0)
        ok[active[done]] = True
        keep = ~hit & ~done
        s[active[keep]] = s_new[keep]
        active = active[keep]
    # the moves still active after max_steps are not proven: refused (pair -1)
    s_hit[active] = s[active]
    return MotionCheck(ok=ok, s=np.where(ok, np.nan, s_hit), pair=pair, dist=dist, min_bound=min_bound, steps=steps)


#: the longest span of samples :func:`check_path` tries to prove at once (halved where it cannot)
PATH_SPAN = 64


def check_path(cell, Q: np.ndarray, max_steps: int = MAX_CA_STEPS) -> MotionCheck:
    """The polyline through the joint samples ``Q`` (n, 6), piece by piece (n - 1 moves; the
    result is per piece).

    Spans of many samples are proven at once: along the polyline, no point of a pair moves
    relative to the other farther than the sum ``M`` of its pieces' bounds
    (:func:`motion_bounds`), so a span whose end samples are ``D_l`` and ``D_r`` apart is clear
    when ``(D_l - c) + (D_r - c) >= M`` for every pair (each end covers the part of the span
    within its margin). Spans of :data:`PATH_SPAN` samples are tried first, and those that do not
    pass are halved (one batched distance call per level); a single piece that does not pass goes
    to :func:`check_motions`. A sample within the clearance (+ the tolerance) is a hit there."""
    Q = np.asarray(Q, dtype=float)
    n = len(Q)
    if n < 2:
        return check_motions(cell, Q, Q, max_steps)
    c = cell.clearance
    P = len(cell.pairs)
    E = n - 1
    ok = np.zeros(E, dtype=bool)
    s_hit, pair, dist = np.full(E, np.nan), np.full(E, -1), np.full(E, np.nan)
    min_bound = np.full(E, np.inf)
    if P == 0:
        return MotionCheck(ok=np.ones(E, dtype=bool), s=s_hit, pair=pair, dist=dist, min_bound=min_bound, steps=0)
    M = np.vstack([np.zeros((1, P)), np.cumsum(motion_bounds(cell, Q[:-1], Q[1:]), axis=0)])     # (n, P)
    D = np.full((n, P), np.nan)
    spans = [(lo, min(lo + PATH_SPAN, E)) for lo in range(0, E, PATH_SPAN)]
    steps = 0
    while spans:
        steps += 1
        ends = np.array(sorted({k for lo, hi in spans for k in (lo, hi)}))
        todo = ends[np.isnan(D[ends, 0])]
        if todo.size:
            # coal refines the pairs whose bound would not cover the widest span they end
            width = np.zeros(n)
            for lo, hi in spans:
                width[lo] = max(width[lo], hi - lo)
                width[hi] = max(width[hi], hi - lo)
            span_m = np.array([M[min(k + int(width[k]), E)] - M[max(k - int(width[k]), 0)] for k in todo])
            D[todo] = distances(cell, Q[todo], c + CA_TOL_M + np.minimum(span_m, REFINE_BAND_M)).d
        nxt = []
        single = []
        for lo, hi in spans:
            dl, dr = D[lo], D[hi]
            for k, dk in ((lo, dl), (hi, dr)):
                if (dk < c + CA_TOL_M).any():           # a sample too close: both pieces it joins are hit
                    p = int(np.argmin(dk))
                    for e, at in ((k - 1, 1.0), (k, 0.0)):
                        if 0 <= e < E and np.isnan(s_hit[e]):
                            s_hit[e], pair[e], dist[e] = at, p, float(dk[p])
            decided = ~np.isnan(s_hit[lo:hi])
            if decided.all():
                continue
            if decided.any():                           # the span holds a hit: the rest is proven apart
                mid = (lo + hi) // 2
                nxt += [(lo, mid), (mid, hi)]
                continue
            margin = (dl - c) + (dr - c) - (M[hi] - M[lo])
            if (margin >= 0).all():
                ok[lo:hi] = True
                min_bound[lo:hi] = float(((dl + dr - (M[hi] - M[lo])) / 2).min())
            elif hi - lo == 1:
                single.append(lo)
            else:
                mid = (lo + hi) // 2
                nxt += [(lo, mid), (mid, hi)]
        if single:
            idx = np.array(single)
            res = check_motions(cell, Q[idx], Q[idx + 1], max_steps)
            ok[idx], s_hit[idx], pair[idx], dist[idx], min_bound[idx] = res.ok, res.s, res.pair, res.dist, res.min_bound
            steps += res.steps
        spans = nxt
    return MotionCheck(ok=ok, s=np.where(ok, np.nan, s_hit), pair=pair, dist=dist, min_bound=min_bound, steps=steps)
