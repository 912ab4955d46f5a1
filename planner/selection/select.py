"""Branch selection: the best sequence of configurations, exactly, by dynamic programming.

The ladder graph has one rung per waypoint (its candidates) after a rung of one, the start
configuration. A path picks one candidate per rung; its cost is the sum of the node terms of
the chosen candidates and the edge terms of the moves between them (:mod:`planner.selection.costs`).
The minimum over all paths is found exactly by the Viterbi recursion

.. math::
    A_0(b) = N_0(b) + E_0(s, b), \\qquad
    A_i(b) = N_i(b) + \\min_a \\left(A_{i-1}(a) + E_i(a, b)\\right)

keeping only the back-pointers (memory O(waypoints x candidates)); each rung-to-rung cost
matrix is computed vectorised, in blocks of whole rows of at most :data:`EDGE_BLOCK` entries, so
that memory stays bounded for large rungs (the work still grows as the product of the two rung
sizes: :data:`planner.selection.candidates.MAX_CANDIDATES` bounds each rung).

Ties: ``np.argmin`` takes the first minimum, so among paths of exactly equal cost the one with
the lower candidate index wins at each rung (walking back from the end): candidates are ordered
by approach sample, then IK branch (the paper's Table 6 order: up before down, left before
right, noflip before flip), then joint values ascending. The same job gives the same path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

import kinematics
from kinematics.labels import BRANCH_LABELS

from .candidates import Candidates
from .costs import EDGE_TERMS, NODE_TERMS, Context, Side, crosses_pi_multiple, theta5_dh
from .weights import Profile

#: Moves whose end points are within this many degrees of theta5 = 0/180 are near-singular.
NEAR_SINGULAR_DEG = 5.0

#: Most entries of one move's (Kb, Ka) cost matrix computed at once. A move between larger
#: rungs is computed in blocks of whole rows (candidates of the later rung): the min-plus step
#: ``min_a (A(a) + E(a, b))`` of each row depends on that row only, so the result is the same
#: bit for bit, and the recursion's peak memory stays ~8 bytes x EDGE_BLOCK x (active edge
#: terms + 2) whatever the rung sizes (~8 MB per term). Smaller rung pairs (the common case:
#: 64 x 64 is 4,096 entries) are one block, as before.
EDGE_BLOCK = 1 << 20


class SelectionStatus(StrEnum):
    """How a selection ended; a ``str`` (``status == "ok"``, JSON ``"ok"``) with its meaning in
    :attr:`message`."""

    OK = "ok"
    UNREACHABLE = "unreachable"
    INFEASIBLE = "infeasible"

    @property
    def message(self) -> str:
        return {"ok": "a configuration sequence was chosen",
                "unreachable": "a waypoint has no candidate configuration (see failed)",
                "infeasible": "every configuration sequence violates a hard constraint (see failed)"}[self.value]


@dataclass
class Selection:
    """The chosen configuration per waypoint and what it costs.

    Attributes
    ----------
    status : SelectionStatus
        ``"ok"``, ``"unreachable"`` (a waypoint has no candidate: see ``failed``) or
        ``"infeasible"`` (every path violates a hard constraint: see ``failed``).
    q : (W, 6)
        Chosen controller joints, rad (NaN when not ok).
    index : (W,) int
        Index of the chosen candidate in each rung.
    labels : list of Label
    cost : float
        Total cost.
    breakdown : dict
        Cost per term (name -> total).
    motion_per_joint_deg : (6,)
        sum |dq_j| over the path, degrees (from the start configuration).
    motion_cost_per_joint : (6,)
        The motion term split by joint: ``motion * w_j * sum |dq_j|``.
    min_sin_theta5 : float
        Smallest |sin theta5| met along the path: at the waypoints, and 0 when a MOVJ passes
        theta5 = 0/180 deg on the way (the start configuration itself is not counted).
    label_changes : list of (waypoint index, from label, to label)
    warnings : list of str
    failed : list of (waypoint index, reason)
    """

    status: SelectionStatus
    q: np.ndarray
    index: np.ndarray
    labels: list
    cost: float
    breakdown: dict
    motion_per_joint_deg: np.ndarray
    motion_cost_per_joint: np.ndarray
    largest_move_deg: float
    min_sin_theta5: float
    theta5_crossings: list
    label_changes: list
    warnings: list
    profile: Profile
    failed: list = field(default_factory=list)


def start_side(robot, q_start: np.ndarray) -> Side:
    """The start configuration as a rung of one (its branch found by IK of its own pose)."""
    sol = kinematics.ik(robot, kinematics.fk(robot, q_start), q_ref=q_start)
    d = np.abs((sol.q - q_start + math.pi) % (2 * math.pi) - math.pi).max(axis=-1)
    k = int(np.nanargmin(np.where(np.isnan(d), np.inf, d)))
    margin = float(np.minimum(q_start - robot.lower, robot.upper - q_start).min())
    return Side(q=q_start[None], branch=np.array([int(sol.label_index[k])]), sin_theta5=np.array([sol.sin_theta5[k]]),
                shoulder_m=np.array([sol.shoulder_m[k]]), elbow=np.array([sol.elbow[k]]), limit_margin=np.array([margin]))


def _active(profile: Profile):
    nodes = [(n, f) for n, f, on in NODE_TERMS if on(profile)]
    edges = [(n, f) for n, f, on in EDGE_TERMS if on(profile)]
    return nodes, edges


def _node_costs(ctx, nodes, cands) -> tuple[dict, np.ndarray]:
    """Every active node term on every rung in one vectorised call per term: the terms over all
    candidates concatenated (name -> (sum K,)) and the rung bounds into them."""
    flat = cands.flat
    if not nodes:
        return {}, flat["offsets"]
    cat = Side(*(flat[f] for f in _FIELDS))
    return {n: f(ctx, cat) for n, f in nodes}, flat["offsets"]


def _edge_terms(ctx, edges, a: Side, b: Side, i: int, extra=None) -> dict:
    """Every active edge term of the move into rung ``i``: name -> (Kb, Ka); ``extra``: the
    caller's terms of that move (:func:`select`'s ``edge_extra``), each (Kb, Ka) or (Kb, 1)."""
    mats = {n: f(ctx, a, b, i) for n, f in edges}
    if extra is not None:
        mats.update(extra)
    return mats


def _extra_terms(edge_extra, i: int, prev: Side, rung: Side) -> dict | None:
    """``edge_extra``'s terms of move ``i`` as a dict (a bare matrix is the linear move's, ``movl``)."""
    if edge_extra is None:
        return None
    ex = edge_extra(i, prev, rung)
    if ex is None or isinstance(ex, dict):
        return ex or None
    return {"movl": ex}


def _rows(s: Side, lo: int, hi: int) -> Side:
    """Candidates ``lo:hi`` of a rung, as a side (views)."""
    return Side(*(getattr(s, f)[lo:hi] for f in _FIELDS))


def _blocks(Kb: int, Ka: int, block: int) -> list[tuple[int, int]]:
    """Row ranges of a (Kb, Ka) move computed at once: whole rows, at most ``block`` entries
    (at least one row)."""
    step = max(1, block // max(Ka, 1))
    return [(lo, min(Kb, lo + step)) for lo in range(0, Kb, step)]


def make_context(robot, profile: Profile, fj: np.ndarray) -> Context:
    ch = robot.chain
    return Context(robot=robot, profile=profile, fj=np.asarray(fj, dtype=float),
                   theta5_offset=float(ch.theta_offset[4]), theta5_sign=float(ch.joint_map[4, 4]))


def select(robot, cands: Candidates, profile: Profile, q_start: np.ndarray, fj: np.ndarray,
           edge_extra=None, *, block: int = EDGE_BLOCK) -> Selection:
    """The exact minimum-cost path through the candidates.

    Parameters
    ----------
    cands : Candidates
        From :func:`planner.selection.candidates.build`.
    profile : Profile
    q_start : (6,)
        Start configuration (rad).
    fj : (W,)
        Joint feed percent of each waypoint's move (the time term uses it).
    edge_extra : callable, optional
        ``edge_extra(i, prev_side, rung)`` -> None, a (Kb, Ka) matrix (the MOVL segments: inf
        where a linear move cannot keep its configuration; named ``movl`` in the breakdown) or
        a dict of named terms, each (Kb, Ka) or (Kb, 1) (a node term of the rung), added to
        move ``i``'s edge cost (the cell's refused moves and clearance cost,
        :mod:`planner.selection.collision`).
    block : int
        Most entries of one move's cost matrix computed at once (:data:`EDGE_BLOCK`); the
        result does not depend on it.

    The recursion carries only the total; the chosen path's breakdown by term is evaluated
    afterwards, pairwise along the path (:func:`_breakdown`).
    """
    W = len(cands.rungs)
    if cands.failed:
        return _failed(SelectionStatus.UNREACHABLE, W, profile, cands.failed)
    ctx = make_context(robot, profile, fj)
    nodes, edges = _active(profile)
    start = start_side(robot, np.asarray(q_start, dtype=float))
    node_terms, nb = _node_costs(ctx, nodes, cands)
    if not nodes and [n for n, _ in edges] == ["motion"] and edge_extra is None:
        # the common profiles (paper, uniform): one weighted-L1 term. The same recursion without
        # the term dispatch, ~25% less time per rung; the brute-force tests cover both loops.
        back, acc = _motion_only_recursion(ctx, start, cands, block)
    else:
        hard = profile.max_step_deg is not None or edge_extra is not None   # only these can make a cost inf
        back, acc, stuck = _recursion(ctx, edges, node_terms, nb, start, cands, edge_extra, hard, block)
        if stuck is not None:
            return _failed(SelectionStatus.INFEASIBLE, W, profile,
                           [(stuck, f"waypoints[{stuck}]: no candidate can be reached from the previous waypoint "
                                    f"within the hard constraints (max_step_deg, or a linear move's configuration)")])
    # walk back
    idx = np.empty(W, dtype=np.int64)
    idx[-1] = int(np.argmin(acc))
    for i in range(W - 1, 0, -1):
        idx[i - 1] = back[i][idx[i]]
    cost = float(acc[idx[-1]])
    breakdown = _breakdown(ctx, nodes, edges, node_terms, nb, start, cands, idx, edge_extra)
    return _summarise(ctx, start, cands, idx, cost, breakdown)


def _recursion(ctx, edges, node_terms, nb, start: Side, cands, edge_extra, hard: bool, block: int):
    """The Viterbi recursion over any set of terms: back-pointers, the final costs, and the rung
    where every cost became infinite (a hard constraint), or None. Each move's (Kb, Ka) costs
    are computed in blocks of whole rows of at most ``block`` entries (:data:`EDGE_BLOCK`)."""
    node_total = sum(node_terms.values()) if node_terms else None
    back = []
    prev: Side = start
    acc = np.zeros(1)
    aranges: dict[int, np.ndarray] = {}
    for i, s in enumerate(cands.rungs):   # a Rung has every attribute the terms read
        extra = _extra_terms(edge_extra, i, prev, s)
        Kb = len(s.q)
        parts = _blocks(Kb, len(prev.q), block)
        arg = np.empty(Kb, dtype=np.int32)
        best = np.empty(Kb)
        for lo, hi in parts:
            part = s if len(parts) == 1 else _rows(s, lo, hi)
            mats = _edge_terms(ctx, edges, prev, part, i, None if extra is None else
                               {k: v[lo:hi] for k, v in extra.items()})
            if len(mats) == 1:
                total = next(iter(mats.values()))
                total += acc                           # in place: the block is this move's own
            elif mats:
                total = sum(mats.values()) + acc
            else:
                total = np.broadcast_to(acc, (hi - lo, len(prev.q)))
            a = np.argmin(total, axis=1)
            rows = aranges.get(len(a))
            if rows is None:
                rows = aranges[len(a)] = np.arange(len(a))
            arg[lo:hi] = a
            best[lo:hi] = total[rows, a]
        acc = best if node_total is None else best + node_total[nb[i]:nb[i + 1]]
        back.append(arg)
        prev = s
        if hard and not np.isfinite(acc).any():
            return back, acc, i
    return back, acc, None


def _motion_only_recursion(ctx, start: Side, cands, block: int) -> tuple[list, np.ndarray]:
    """The Viterbi recursion for ``motion * sum_j w_j |dq_j|`` alone (see :func:`select`), in
    blocks of rows like :func:`_recursion`."""
    from .costs import _cdist
    w = ctx.profile.motion * np.asarray(ctx.profile.joint_weights)
    flat = cands.flat
    qw = flat["q"] * w                        # every rung's scaled joints at once; rungs are views
    off = flat["offsets"].tolist()
    prev = start.q * w
    acc = np.zeros(1)
    back = []
    rows: dict[int, np.ndarray] = {}
    for i in range(len(off) - 1):
        qb = qw[off[i]:off[i + 1]]
        parts = _blocks(len(qb), len(prev), block)
        arg = np.empty(len(qb), dtype=np.int64)
        best = np.empty(len(qb))
        for lo, hi in parts:
            total = _cdist(qb[lo:hi], prev, "cityblock")
            total += acc
            a = total.argmin(axis=1)
            r = rows.get(len(a))
            if r is None:
                r = rows[len(a)] = np.arange(len(a))
            arg[lo:hi] = a
            best[lo:hi] = total[r, a]
        acc = best
        back.append(arg)
        prev = qb
    return back, acc


_FIELDS = ("q", "branch", "sin_theta5", "shoulder_m", "elbow", "limit_margin")


def _path_side(start: Side, cands, idx) -> Side:
    """The chosen path, start included, as one side of len(idx) + 1 rows (one gather per field)."""
    flat = cands.flat
    rows = flat["offsets"][:-1] + idx
    return Side(*(np.concatenate([getattr(start, f), flat[f][rows]]) for f in _FIELDS))


def _breakdown(ctx, nodes, edges, node_terms, nb, start, cands, idx, edge_extra) -> dict:
    """Each term's total along the chosen path: the edge terms evaluated pairwise on the path's
    consecutive configurations, the node terms read at the chosen candidates."""
    path = _path_side(start, cands, idx)
    n = len(idx)
    a = Side(*(getattr(path, f)[:n] for f in _FIELDS))
    b = Side(*(getattr(path, f)[1:] for f in _FIELDS))
    moves = np.arange(n)
    out = {}
    for name, _ in nodes:
        out[name] = float(node_terms[name][nb[:-1] + idx].sum())
    for name, f in edges:
        out[name] = float(f(ctx, a, b, moves, pair=True).sum())
    if edge_extra is not None:
        for i in range(n):
            prev = Side(*(getattr(a, f)[i:i + 1] for f in _FIELDS))
            for name, m in (_extra_terms(edge_extra, i, prev, cands.rungs[i]) or {}).items():
                out[name] = out.get(name, 0.0) + float(m[idx[i], 0])
    return out


def _failed(status, W, profile, failed) -> Selection:
    return Selection(status=status, q=np.full((W, 6), np.nan), index=np.full(W, -1), labels=[], cost=math.inf,
                     breakdown={}, motion_per_joint_deg=np.full(6, np.nan), motion_cost_per_joint=np.full(6, np.nan),
                     largest_move_deg=math.nan,
                     min_sin_theta5=math.nan, theta5_crossings=[], label_changes=[], warnings=[], profile=profile,
                     failed=list(failed))


def _pick(s: Side, k: int) -> Side:
    return Side(q=s.q[k:k + 1], branch=s.branch[k:k + 1], sin_theta5=s.sin_theta5[k:k + 1],
                shoulder_m=s.shoulder_m[k:k + 1], elbow=s.elbow[k:k + 1], limit_margin=s.limit_margin[k:k + 1])


def _summarise(ctx, start, cands, idx, total, breakdown) -> Selection:
    flat = cands.flat
    rows = flat["offsets"][:-1] + idx
    q = flat["q"][rows].reshape(-1, 6)
    branch = flat["branch"][rows].tolist()
    sin5 = flat["sin_theta5"][rows].tolist()
    path = np.vstack([start.q, q])
    dq = np.diff(path, axis=0)
    motion = np.degrees(np.abs(dq).sum(axis=0))
    labels = [BRANCH_LABELS[k] for k in branch]
    start_label = BRANCH_LABELS[int(start.branch[0])]
    changes = []
    i: int | np.integer    # a waypoint index: from enumerate, then from np.flatnonzero
    for i, lab in enumerate(labels):
        before = labels[i - 1] if i else start_label
        if lab != before:
            changes.append((i, before.short, lab.short))
    # theta5 along each MOVJ (linear in joint space): min |sin| and crossings of 0 / 180 deg
    # (the start itself is not counted: a home pose with theta5 = 0 is common and harmless at rest)
    t5 = theta5_dh(ctx, path)
    crossings = [int(i) for i in np.flatnonzero(crosses_pi_multiple(t5[:-1], t5[1:]))]
    min_s5 = 0.0 if crossings else float(np.abs(np.sin(t5[1:])).min())
    warnings = []
    near = math.sin(math.radians(NEAR_SINGULAR_DEG))
    for i in np.flatnonzero(np.array(sin5) < near):
        warnings.append(f"waypoints[{i}]: near the wrist singularity (|theta5| within "
                        f"{math.degrees(math.asin(min(1.0, sin5[i]))):.3f} deg of 0/180)")
    for i in crossings:
        warnings.append(f"waypoints[{i}]: the move to it passes theta5 = 0/180 deg (wrist singularity) on the way")
    return Selection(status=SelectionStatus.OK, q=q, index=idx, labels=labels, cost=total, breakdown=breakdown,
                     motion_per_joint_deg=motion,
                     motion_cost_per_joint=ctx.profile.motion * np.asarray(ctx.profile.joint_weights) * np.abs(dq).sum(axis=0),
                     largest_move_deg=float(np.degrees(np.abs(dq).max())),
                     min_sin_theta5=min_s5, theta5_crossings=crossings, label_changes=changes, warnings=warnings,
                     profile=ctx.profile)


def path_cost(robot, cands: Candidates, profile: Profile, q_start, fj, idx) -> float:
    """Cost of a given path (candidate index per rung) under the same terms: for brute force."""
    ctx = make_context(robot, profile, fj)
    nodes, edges = _active(profile)
    prev = start_side(robot, np.asarray(q_start, dtype=float))
    total = 0.0
    for i, (r, k) in enumerate(zip(cands.rungs, idx)):
        c = _pick(r, int(k))
        total += sum(float(m[0, 0]) for m in _edge_terms(ctx, edges, prev, c, i).values())
        one = Candidates(rungs=[c])  # type: ignore[list-item]  # a Side as a rung: _node_costs reads only Side's fields
        total += sum(float(v[0]) for v in _node_costs(ctx, nodes, one)[0].values())
        prev = c
    return total
