"""Branch selection: the best sequence of configurations, exactly, by dynamic programming.

The ladder graph has one rung per waypoint (its candidates) after a rung of one, the start
configuration. A path picks one candidate per rung; its cost is the sum of the node terms of
the chosen candidates and the edge terms of the moves between them (:mod:`planner.selection.costs`).
The minimum over all paths is found exactly by the Viterbi recursion

.. math::
    A_0(b) = N_0(b) + E_0(s, b), \\qquad
    A_i(b) = N_i(b) + \\min_a \\left(A_{i-1}(a) + E_i(a, b)\\right)

keeping only the back-pointers (uint8 or uint16, W x K bytes or twice that). The edge terms of
many moves are computed at once, in batches of consecutive rungs of at most
:data:`BATCH_ENTRIES` entries together ((B, Kb, Ka) arrays, short rungs padded with candidates
of cost inf); only the min-plus step runs rung by rung, four numpy calls per rung. A move between
large rungs is a batch of its own, computed in blocks of whole rows, so memory stays bounded
whatever the rung sizes (the work still grows as the product of the two rung sizes:
:data:`planner.selection.candidates.MAX_CANDIDATES` bounds each rung). Every entry is the same
floating-point sum as a move computed alone, so the result does not depend on the batches.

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
from kinematics import accel
from kinematics.labels import BRANCH_LABELS

from .candidates import Candidates
from .costs import EDGE_TERMS, NODE_TERMS, READS, SHORT_ROWS, Context, Scratch, Side, crosses_pi_multiple, theta5_dh
from .weights import Profile

#: Moves whose end points are within this many degrees of theta5 = 0/180 are near-singular.
NEAR_SINGULAR_DEG = 5.0

#: Most entries of one move's (Kb, Ka) cost matrix computed at once (an upper bound on the
#: batches of :data:`BATCH_ENTRIES`, too). A move between larger rungs is computed in blocks of
#: whole rows (candidates of the later rung): the min-plus step ``min_a (A(a) + E(a, b))`` of each
#: row depends on that row only, so the result is the same bit for bit.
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
    branch : (W,) int
        The chosen candidates' ``branch`` (their label's index in
        :data:`kinematics.labels.BRANCH_LABELS`; -1 when not ok).
    sin_theta5 : (W,)
        The chosen candidates' ``sin_theta5`` (NaN when not ok).
    candidate_counts : (W,) int
        How many candidates each rung had (what the path was chosen among). With these three,
        what the outputs read of the candidates survives them: :func:`planner.pipeline.plan`
        drops the candidates once the path is chosen (issue 17).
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
    branch: np.ndarray
    sin_theta5: np.ndarray
    candidate_counts: np.ndarray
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


def _extra_terms(edge_extra, i: int, prev: Side, rung: Side) -> dict | None:
    """``edge_extra``'s terms of move ``i`` as a dict (a bare matrix is the linear move's, ``movl``)."""
    if edge_extra is None:
        return None
    ex = edge_extra(i, prev, rung)
    if ex is None or isinstance(ex, dict):
        return ex or None
    return {"movl": ex}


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
        :mod:`planner.selection.collision`). Called once per move, in order, with the previous
        rung itself (the start side for move 0), and not after the move where every cost
        became infinite.
    block : int
        Most entries of one move's cost matrix computed at once (:data:`EDGE_BLOCK`); the
        result does not depend on it.

    The recursion carries only the total; the chosen path's breakdown by term is evaluated
    afterwards, pairwise along the path (:func:`_breakdown`).
    """
    W = len(cands.rungs)
    counts = np.array([len(r.q) for r in cands.rungs], dtype=np.int64)
    if cands.failed:
        return _failed(SelectionStatus.UNREACHABLE, counts, profile, cands.failed)
    ctx = make_context(robot, profile, fj)
    nodes, edges = _active(profile)
    start = start_side(robot, np.asarray(q_start, dtype=float))
    hard = profile.max_step_deg is not None or edge_extra is not None   # only these can make a cost inf
    flat = cands.__dict__.get("flat")          # the rungs' gathered fields, when build() made them (not computed here)
    back, acc, stuck = _recursion(ctx, edges, nodes, start, cands.rungs, edge_extra, hard, block, flat)
    if stuck is not None:
        return _failed(SelectionStatus.INFEASIBLE, counts, profile,
                       [(stuck, f"waypoints[{stuck}]: no candidate can be reached from the previous waypoint "
                                f"within the hard constraints (max_step_deg, or a linear move's configuration)")])
    idx = _walk_back(back, int(np.argmin(acc)), W)
    cost = float(acc[idx[-1]])
    need = _FIELDS if edge_extra is not None else \
        {"q", "branch", "sin_theta5"} | {f for n, _ in nodes + edges for f in READS[n]}
    path = _path_side(start, cands.rungs, idx, need, flat)
    breakdown = _breakdown(ctx, nodes, edges, path, cands, idx, edge_extra)
    return _summarise(ctx, path, idx, cost, breakdown, counts)


# ----------------------------------------------------------------------------- the recursion
#: Most (to, from) entries of the moves computed together in one batch of consecutive rungs
#: (B moves of Kb x Ka entries each, B * Kb * Ka at most this, and at most ``block``): the edge
#: terms of the batch are evaluated at once, (B, Kb, Ka) arrays of 0.5 MB that stay in the
#: cache; only the min-plus step ``min_a (A(a) + E(a, b))`` runs rung by rung (four numpy calls
#: per rung, five with node terms: add, argmin, the row offsets, the gather of the minima).
#: Measured (uniform profile, same run, 2**13 / 2**14 / 2**15 / 2**16 entries): 5k x 64 1.28 /
#: 1.15 / 1.0 / 0.81, 50k x 16 1.48 / 1.28 / 1.0 / 1.16 (the per-batch overhead below, the
#: cache above): rungs of fewer than :data:`~planner.selection.costs.SHORT_ROWS` candidates
#: take half of it. Again with the reused buffers (process time, best of 3 x 3 rounds, 2**15 /
#: 2**16 / 2**17 / 2**18): 10k x 64 0.465 / 0.405 / 0.383 / 0.371 s, 100k x 16 1.09 / 1.17 /
#: 1.16 / 1.10 s, the 10,000-waypoint grid job (rungs of 32-48) 0.245 / 0.235 / 0.241 / 0.257 s:
#: kept at 2**16, the best on the grid job.
BATCH_ENTRIES = 1 << 16


def _batches(sizes: list[int], budget: int):
    """Consecutive rung ranges ``(lo, hi, Kp)`` whose moves fit ``budget`` entries together, every
    rung of a range (and the one before it) padded to ``Kp`` candidates; a move above the budget is
    a range of its own (its rows are then split, :func:`_rows_of`)."""
    n = len(sizes)
    lo = 0
    prev = 1                              # the start: a rung of one
    short = max(1, budget // 2)           # short rows (costs.pairwise's other layout): half the entries
    while lo < n:
        kp = max(prev, sizes[lo])
        hi = lo + 1
        while hi < n:
            k2 = max(kp, sizes[hi])
            if (hi + 1 - lo) * k2 * k2 > (budget if k2 >= SHORT_ROWS else short):
                break
            kp, hi = k2, hi + 1
        yield lo, hi, kp
        prev = sizes[hi - 1]
        lo = hi


def _stack(rungs, fields, kp: int) -> dict:
    """The ``fields`` of consecutive rungs stacked, (n, kp, ...), short rungs padded with zeros
    (finite: a padded candidate's cost is set to inf by the recursion, never read)."""
    out = {}
    same = all(len(r.q) == kp for r in rungs)
    for f in fields:
        parts = [getattr(r, f) for r in rungs]
        if same:            # (one concatenation: np.stack's own overhead is most of a small batch's)
            out[f] = np.concatenate(parts).reshape((len(parts), kp) + parts[0].shape[1:])
        else:
            arr = np.zeros((len(parts), kp) + parts[0].shape[1:], dtype=parts[0].dtype)
            for k, x in enumerate(parts):
                arr[k, :len(x)] = x
            out[f] = arr
    return out


def _stack_flat(flat: dict, sizes: list[int], r0: int, r1: int, fields, kp: int) -> dict:
    """:func:`_stack` of rungs ``r0 .. r1 - 1`` read from ``Candidates.flat`` (the rungs end to
    end): a view when every rung has ``kp`` candidates, else one gather per field, a short rung
    padded with copies of its last candidate (finite, like the zeros of :func:`_stack`: never read)."""
    off = flat["offsets"]
    a, b = int(off[r0]), int(off[r1])
    n = r1 - r0
    if b - a == n * kp:                     # (every size is at most kp: all equal to it)
        return {f: flat[f][a:b].reshape((n, kp) + flat[f].shape[1:]) for f in fields}
    last = np.asarray(sizes[r0:r1]) - 1
    rows = off[r0:r1, None] + np.minimum(np.arange(kp), last[:, None])
    return {f: flat[f][rows] for f in fields}


def _recursion(ctx, edges, nodes, start: Side, rungs, edge_extra, hard: bool, block: int, flat=None):
    """The Viterbi recursion, in batches of consecutive rungs (:data:`BATCH_ENTRIES`): the
    back-pointers (a list of ``(first rung, (n, Kp) array)``, uint8 or uint16), the final costs,
    and the rung where every cost became infinite (a hard constraint), or None.

    Each entry is computed as before issue 17, term by term in :data:`EDGE_TERMS` order then the
    caller's terms, plus the previous costs, so the result is the same bit for bit whatever the
    batches (padding only adds columns of cost inf, and rows that are never read)."""
    fields = sorted({f for n, _ in edges + nodes for f in READS[n]} | {"q"}, key=_FIELDS.index)
    sizes = [len(r.q) for r in rungs]
    budget = max(1, min(block, BATCH_ENTRIES))
    inf = np.inf
    back: list = []
    acc = np.zeros(1)
    work = Scratch()                        # the batches' (n, Kb, Ka) arrays, reused (see costs.Scratch)
    minplus = accel.kernel("minplus")       # None unless the compiled kernels are on
    for lo, hi, kp in _batches(sizes, budget):
        if lo > 0 and flat is not None:
            st = _stack_flat(flat, sizes, lo - 1, hi, fields, kp)
        else:
            st = _stack([start if lo == 0 else rungs[lo - 1]] + rungs[lo:hi], fields, kp)
        n = hi - lo
        a = _partial(st[f][:-1] if f in st else None for f in _FIELDS)   # the moves' from and to sides
        b = _partial(st[f][1:] if f in st else None for f in _FIELDS)
        node_total: np.ndarray | None = None
        if nodes:
            node_total = sum(f(ctx, b) for _, f in nodes)
        ka = 1 if lo == 0 else sizes[lo - 1]
        if len(acc) != kp:                  # the previous batch's last rung, padded to this batch's
            acc = np.concatenate([acc[:ka], np.full(kp - ka, inf)])
        padded = [k for k in range(n) if sizes[lo + k] != kp]
        if padded:
            if node_total is None:
                node_total = np.zeros((n, kp))
            for k in padded:
                node_total[k, sizes[lo + k]:] = inf
        moves = np.arange(lo, hi)
        accs = np.empty((n, kp))
        arg = np.empty((n, kp), dtype=np.uint8 if kp <= 256 else np.uint16)
        rows = _rows_of(kp, kp, n, block)     # a move alone above the budget: rows of ``block`` entries
        whole = len(rows) == 1
        extras: list = [None] * n
        for r0, r1 in rows:
            part = b if whole else _partial(None if x is None else x[:, r0:r1] for x in _sides(b))
            E = _edge_sum(ctx, edges, a, part, moves, n, r1 - r0, kp, work)
            if whole and edge_extra is None:
                # the hot loop, four numpy calls per rung (five with node terms): the first minimum
                # of each row found by argmin (numpy's vectorised search, several times faster on
                # rows of tens of entries than the min reduction) and its value read back from the
                # row by one gather: the same pointer and the same number as min and argmin
                argi = work.take("argmin", (n, kp), np.intp)
                pos = work.take("argmin.pos", (kp,), np.intp)
                rowstart = np.arange(0, kp * kp, kp)
                add = np.add
                if minplus is not None:     # the same steps compiled (kinematics.accel), one call a batch
                    has = node_total is not None
                    minplus(E, acc, node_total if has else accs, has, argi, accs)
                elif node_total is None:
                    for Ek, ak, fk, out in zip(E, argi, E.reshape(n, kp * kp), accs):
                        Ek += acc
                        Ek.argmin(1, ak)
                        add(ak, rowstart, pos)
                        fk.take(pos, None, out)
                        acc = out
                else:
                    for Ek, ak, fk, out, nk in zip(E, argi, E.reshape(n, kp * kp), accs, node_total):
                        Ek += acc
                        Ek.argmin(1, ak)
                        add(ak, rowstart, pos)
                        fk.take(pos, None, out)
                        out += nk
                        acc = out
                arg[:] = argi
            else:
                for k in range(n):
                    Ek = E[k]
                    if edge_extra is not None:
                        i = lo + k
                        if r0 == 0:
                            extras[k] = _extra_terms(edge_extra, i, rungs[i - 1] if i else start, rungs[i])
                        kb, kap = sizes[i], (len(start.q) if i == 0 else sizes[i - 1])
                        top = min(r1, kb) - r0              # rows of this block that are candidates
                        if extras[k] is not None and top > 0:
                            for m in extras[k].values():
                                Ek[:top, :kap] += m[r0:r0 + top]
                    Ek += acc
                    out = accs[k, r0:r1]
                    np.minimum.reduce(Ek, axis=1, out=out)
                    if node_total is not None:
                        out += node_total[k, r0:r1]
                    if whole:
                        acc = accs[k]
                        if edge_extra is not None and not np.isfinite(acc).any():
                            return back, acc, lo + k          # (no later move asked of edge_extra)
                arg[:, r0:r1] = E.argmin(axis=2)
        acc = accs[-1]
        back.append((lo, arg))
        if hard:
            alive = np.isfinite(accs).any(axis=1)
            if not alive.all():
                return back, acc, lo + int(np.argmin(alive))
    return back, acc[:sizes[-1]], None


def _rows_of(kb: int, ka: int, n: int, block: int) -> list[tuple[int, int]]:
    """Row ranges of a batch's moves computed at once: whole rows, at most ``block`` entries (at
    least one row); a batch of several moves is within the budget whole."""
    if n > 1:
        return [(0, kb)]
    step = max(1, block // max(ka, 1))
    return [(lo, min(kb, lo + step)) for lo in range(0, kb, step)]


def _edge_sum(ctx, edges, a: Side, b: Side, moves, n: int, nb: int, ka: int, work: Scratch) -> np.ndarray:
    """The batch's edge terms summed, (n, nb, ka), in the order of :data:`EDGE_TERMS` (as
    ``sum(...)`` of the terms would: the same floating-point sums as one move at a time), in
    ``work``'s buffer ``"E"`` (valid until the next call)."""
    out = work.take("E", (n, nb, ka))
    if not edges:
        out.fill(0.0)
        return out
    term = None
    for k, (_, f) in enumerate(edges):
        if k == 0:
            m = f(ctx, a, b, moves, out=out, work=work)
        else:
            if term is None:
                term = work.take("term", (n, nb, ka))
            m = f(ctx, a, b, moves, out=term, work=work)
        if k > 0:
            out += m
        elif m is not out:
            np.copyto(out, m)
    return out


_FIELDS = ("q", "branch", "sin_theta5", "shoulder_m", "elbow", "limit_margin")


def _partial(values) -> Side:
    """A side of only the fields the terms read (the others None), from an iterable of the fields
    in :data:`_FIELDS` order: the dataclass types them as arrays, which a partial side is not."""
    return Side(*values)


def _sides(s: Side) -> tuple:
    return tuple(getattr(s, f) for f in _FIELDS)


def _walk_back(back, last: int, W: int) -> np.ndarray:
    """The chosen candidate of every rung from the back-pointers of :func:`_recursion`, from the
    last rung's ``last`` back to the first (each batch's pointers read through a memoryview:
    plain integers, no numpy scalar per rung)."""
    idx = [0] * W
    k = last
    for lo, arg in reversed(back):
        n, kp = arg.shape
        mv = memoryview(arg.reshape(-1))       # format B or H: indexing gives a plain int
        for r in range(n - 1, -1, -1):
            idx[lo + r] = k
            k = mv[r * kp + k]
    return np.array(idx, dtype=np.int64)


def _path_side(start: Side, rungs, idx, fields, flat=None) -> Side:
    """The chosen path, start included, as one side of len(idx) + 1 rows (the ``fields`` only;
    the others None); one gather per field from ``Candidates.flat`` when given."""
    if flat is not None:
        rows = flat["offsets"][:-1] + idx

        def gather(f):
            return np.concatenate([getattr(start, f), flat[f][rows]])
    else:
        il = idx.tolist()

        def gather(f):
            return np.concatenate([getattr(start, f), np.array([getattr(r, f)[k] for r, k in zip(rungs, il)])])
    return _partial(gather(f) if f in fields else None for f in _FIELDS)


def _breakdown(ctx, nodes, edges, path: Side, cands, idx, edge_extra) -> dict:
    """Each term's total along the chosen path: the edge terms evaluated pairwise on the path's
    consecutive configurations, the node terms at the chosen candidates (each term elementwise:
    the same numbers as in the recursion)."""
    n = len(idx)
    a = _partial(None if x is None else x[:n] for x in _sides(path))
    b = _partial(None if x is None else x[1:] for x in _sides(path))
    moves = np.arange(n)
    out = {}
    for name, f in nodes:
        out[name] = float(f(ctx, b).sum())
    for name, f in edges:
        out[name] = float(f(ctx, a, b, moves, pair=True).sum())
    if edge_extra is not None:
        for i in range(n):
            prev = _partial(x[i:i + 1] for x in _sides(a))      # every field: edge_extra reads any
            for name, m in (_extra_terms(edge_extra, i, prev, cands.rungs[i]) or {}).items():
                out[name] = out.get(name, 0.0) + float(m[idx[i], 0])
    return out


def _failed(status, counts: np.ndarray, profile, failed) -> Selection:
    W = len(counts)
    return Selection(status=status, q=np.full((W, 6), np.nan), index=np.full(W, -1), branch=np.full(W, -1),
                     sin_theta5=np.full(W, np.nan), candidate_counts=counts, labels=[], cost=math.inf,
                     breakdown={}, motion_per_joint_deg=np.full(6, np.nan), motion_cost_per_joint=np.full(6, np.nan),
                     largest_move_deg=math.nan,
                     min_sin_theta5=math.nan, theta5_crossings=[], label_changes=[], warnings=[], profile=profile,
                     failed=list(failed))


def _pick(s: Side, k: int) -> Side:
    return Side(q=s.q[k:k + 1], branch=s.branch[k:k + 1], sin_theta5=s.sin_theta5[k:k + 1],
                shoulder_m=s.shoulder_m[k:k + 1], elbow=s.elbow[k:k + 1], limit_margin=s.limit_margin[k:k + 1])


def _summarise(ctx, side: Side, idx, total, breakdown, counts: np.ndarray) -> Selection:
    q = side.q[1:]
    branch = side.branch[1:].tolist()
    sin5 = side.sin_theta5[1:].tolist()
    path = side.q
    dq = np.diff(path, axis=0)
    motion = np.degrees(np.abs(dq).sum(axis=0))
    labels = [BRANCH_LABELS[k] for k in branch]
    # the labels are distinct (one per branch): a label changes where the branch does
    shorts = [lab.short for lab in BRANCH_LABELS]
    br = side.branch.tolist()
    changes = [(i, shorts[br[i]], shorts[br[i + 1]]) for i in np.flatnonzero(side.branch[1:] != side.branch[:-1]).tolist()]
    i: int | np.integer    # a waypoint index: from np.flatnonzero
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
    return Selection(status=SelectionStatus.OK, q=q, index=idx, branch=side.branch[1:], sin_theta5=side.sin_theta5[1:],
                     candidate_counts=counts, labels=labels, cost=total, breakdown=breakdown,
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
        total += sum(float(f(ctx, prev, c, i)[0, 0]) for _, f in edges)
        total += sum(float(f(ctx, c)[0]) for _, f in nodes)
        prev = c
    return total
