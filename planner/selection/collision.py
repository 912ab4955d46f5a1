"""Selection in a cell: candidates that collide are dropped, and the optimum is taken over moves
proven free, exactly.

**Candidates** (:func:`filter_candidates`): every candidate of every rung is checked at its
configuration (:meth:`planner.cell.Cell.check_configs`); those closer than the clearance to
anything checked are dropped, with what they hit kept (:class:`Dropped`). A waypoint whose every
candidate collides fails with each configuration tried and what it hits.

**Moves** (:func:`select_in_cell`): the ladder graph has tens of thousands of moves (the paper
job: ~19,000), each of which the guaranteed check (:func:`planner.cell.check.check_motions`)
proves in a few steps, but not all at once within a plan's time. So the DP runs lazily (the
lazy shortest path of Bohlin and Kavraki's Lazy PRM, 2000): it finds the optimum over the moves
not yet refused, the moves of that path that were not yet checked are checked, and any that
collides is refused (infinite cost) together with the other moves into its end candidate and
out of its start candidate, which are checked at once in one batch (they share an end, so they
often share the obstacle); then it runs again. When every move of the optimum has been proven
free, the optimum is exact: every path has a cost at least the DP's over a graph that contains
every free move, and this path is free. A MOVJ is checked along its straight joint line (what
a synchronised MOVJ does), a MOVL along the joint path of its IK samples
(:class:`planner.selection.movl.Segment`).

**Soft clearance**: the profile's ``clearance`` weight adds
:func:`planner.selection.costs.clearance_penalty` at each candidate (a node term, named
``clearance`` in the breakdown).

A job where no sequence is free is infeasible, with the waypoint where the last free path
ended and, for each configuration of the move into it, what it hits and where.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from kinematics.labels import BRANCH_LABELS

from ..cell import describe

from .candidates import Candidates
from .costs import clearance_penalty
from .select import Selection, SelectionStatus, select, start_side

#: the most DP rounds of one selection: each round refuses at least one move, and in practice a
#: few rounds suffice (tests/selection/test_collision.py); past it the selection says so
MAX_ROUNDS = 200


@dataclass
class Dropped:
    """A candidate dropped by the cell: its waypoint, configuration label, joints (rad) and what
    it hits (the pair's names and distance, m)."""

    waypoint: int
    label: str
    q: np.ndarray
    hit: tuple
    distance: float


@dataclass
class CellReport:
    """What the cell did in one selection (for the plan's report and error messages)."""

    dropped: list = field(default_factory=list)           # Dropped candidates
    refused: dict = field(default_factory=dict)           # move i -> {(b, a): (pair names, distance m, s)}
    proven: dict = field(default_factory=dict)            # move i -> {(b, a): least distance bound along it (m)}
    rounds: int = 0
    checked_moves: int = 0
    notes: list = field(default_factory=list)


def _where(job, i: int) -> str:
    name = job.waypoints[i].name
    return f"waypoints[{i}]" + (f" ({name})" if name else "")


def filter_candidates(job, cell, cands: Candidates, profile=None) -> tuple[Candidates, CellReport, dict]:
    """The candidates that keep the clearance, what was dropped, and each kept candidate's least
    distance (rung index -> (K,) m) for the soft clearance term."""
    rep = CellReport(notes=list(cell.notes))
    thr = None
    if profile is not None and profile.clearance > 0:     # the penalty needs exact distances up to its threshold
        thr = cell.clearance + max(0.05, profile.clearance_threshold_mm / 1000.0)
    rungs, failed, dist = [], list(cands.failed), {}
    flat = cands.flat
    off = flat["offsets"]
    every = cell.check_configs(flat["q"].reshape(-1, 6), thr)      # every rung in one batch
    for i, r in enumerate(cands.rungs):
        if len(r.q) == 0:
            rungs.append(r)
            continue
        keep = every.ok[off[i]:off[i + 1]]
        pair, dmin = every.pair[off[i]:off[i + 1]], every.min_dist[off[i]:off[i + 1]]
        for k in np.flatnonzero(~keep):
            rep.dropped.append(Dropped(i, BRANCH_LABELS[int(r.branch[k])].short, r.q[k], cell.pair_names(int(pair[k])),
                                       float(dmin[k])))
        if not keep.all():
            r = _subset(r, keep)
        rungs.append(r)
        dist[i] = dmin[keep]
        if len(r.q) == 0:
            tried = _by_label([d for d in rep.dropped if d.waypoint == i], cell)
            failed.append((i, f"{_where(job, i)}: every configuration collides (clearance_mm = {job.clearance_mm:g}): "
                              f"{tried}"))
    failed.sort(key=lambda x: x[0])
    return Candidates(rungs=rungs, failed=failed), rep, dist


def _subset(r, keep: np.ndarray):
    """A rung with only the candidates ``keep`` (its per-candidate arrays sliced)."""
    per = {f.name: getattr(r, f.name)[keep] for f in dataclasses.fields(r)
           if f.name != "T_base_tcp" and getattr(r, f.name) is not None}
    return dataclasses.replace(r, **per)


def _by_label(drops: list, cell) -> str:
    """Each configuration label's closest hit: ``'UNF: link3 and pillar overlap (12.0 mm deep); ...'``."""
    best: dict[str, Dropped] = {}
    for d in drops:
        if d.label not in best or d.distance < best[d.label].distance:
            best[d.label] = d
    return "; ".join(f"{lab}: {describe(d.hit, d.distance)}" for lab, d in best.items())


def check_start(job, cell, q_start: np.ndarray) -> None:
    """The start configuration itself keeps the clearance (else a JobError naming what it hits)."""
    from ..errors import JobError
    chk = cell.check_configs(q_start[None])
    if not chk.ok[0]:
        field_ = "start_deg" if job.start_deg is not None else "robot"
        raise JobError([(field_, f"the start configuration is within the clearance (clearance_mm = "
                                 f"{job.clearance_mm:g}): {cell.describe(int(chk.pair[0]), float(chk.min_dist[0]))}")])


def select_in_cell(job, robot, cell, cands: Candidates, profile, q_start: np.ndarray, fj: np.ndarray,
                   segments: dict, movl_extra, node_dist: dict, report: CellReport,
                   home: np.ndarray | None = None) -> Selection:
    """The exact optimum over the moves proven free (the module docstring): ``movl_extra(i, prev,
    rung)`` is the linear moves' edge term (or None), ``node_dist`` the candidates' least
    distances (:func:`filter_candidates`). ``home``: the program returns there after the last
    waypoint (the job's ``[return_home]``): that move is proven too, for the last waypoint's
    candidate, in the same lazy way (a last candidate whose return collides is refused). It is
    checked to the whole home configuration; the program writes only the axes that change
    (``planner.post.program.return_home_move``), which differ from it by under 0.05 deg, and the
    timed trajectory's own check covers the move as programmed."""
    from ..cell.check import check_motions, check_path
    refused: dict[int, dict] = report.refused
    proven: dict[int, dict] = report.proven
    start = start_side(robot, q_start)
    penal = {i: clearance_penalty(profile, d, cell.clearance)[:, None] for i, d in node_dist.items()} \
        if profile.clearance > 0 else {}
    line_verdict: dict[tuple[int, int], tuple] = {}     # (move, start candidate) -> a linear move's verdict

    def q_of(i: int, k: int) -> np.ndarray:
        return start.q[0] if i < 0 else cands.rungs[i].q[k]

    def movl_path(i: int, a: int) -> np.ndarray | None:
        """The joint path of linear move i from candidate a of rung i - 1 (its IK samples)."""
        br = start.branch[0] if i == 0 else cands.rungs[i - 1].branch[a]
        followed = segments[i].path_from(q_of(i - 1, a), int(br))
        return None if followed is None else followed[1]

    last = len(cands.rungs) - 1
    no_return: dict[int, tuple] = {}           # last candidate -> what its return home hits
    return_ok: set[int] = set()

    def extra(i, prev, rung):
        out = {}
        m = movl_extra(i, prev, rung) if movl_extra is not None else None
        if isinstance(m, dict):        # named terms (the cycle-time profile's, planner/selection/cycle_time.py)
            out.update(m)
        elif m is not None:
            out["movl"] = m
        if i == last and no_return:
            col = np.zeros((len(rung.q), 1))
            col[list(no_return)] = np.inf
            out["return home"] = col
        bad = refused.get(i)
        if bad:
            # prev is the whole previous rung in the recursion, one candidate in the breakdown
            Ka = len(prev.q)
            M = np.zeros((len(rung.q), Ka))
            if Ka == (1 if i == 0 else len(cands.rungs[i - 1].q)):
                for (b, a) in bad:
                    M[b, a] = np.inf
            else:
                a_of = _match(prev.q, cands.rungs[i - 1].q if i else start.q)
                for (b, a) in bad:
                    if a == a_of:
                        M[b, 0] = np.inf
            out["collision"] = M
        if i in penal:
            out["clearance"] = penal[i]
        return out or None

    def check(moves: list[tuple[int, int, int]]) -> None:
        """Prove or refuse moves (i, b, a), batched: the MOVJ ones in one advancement."""
        todo = [(i, b, a) for i, b, a in moves if (b, a) not in refused.get(i, {}) and (b, a) not in proven.get(i, {})]
        if not todo:
            return
        report.checked_moves += len(todo)
        movj = [(i, b, a) for i, b, a in todo if i not in segments]
        if movj:
            qa = np.array([q_of(i - 1, a) for i, b, a in movj])
            qb = np.array([q_of(i, b) for i, b, a in movj])
            res = check_motions(cell, qa, qb)
            for k, (i, b, a) in enumerate(movj):
                _record(cell, refused, proven, i, b, a, bool(res.ok[k]), int(res.pair[k]), float(res.dist[k]),
                        float(res.s[k]), float(res.min_bound[k]))
        for i, b, a in todo:
            if i not in segments:
                continue
            # a linear move's joint path depends on its start only: one check serves every end
            key = (i, a)
            if key not in line_verdict:
                Q = movl_path(i, a)
                if Q is None:   # the linear move's own term refuses it (inf): nothing to prove
                    line_verdict[key] = (True, -1, np.nan, np.nan, np.inf)
                else:
                    res = check_path(cell, Q)
                    ok = bool(res.ok.all())
                    bad = int(np.argmin(res.ok)) if not ok else 0
                    line_verdict[key] = (ok, int(res.pair[bad]), float(res.dist[bad]),
                                         (bad + (0.0 if np.isnan(res.s[bad]) else float(res.s[bad]))) / max(len(Q) - 1, 1),
                                         float(res.min_bound.min()))
            _record(cell, refused, proven, i, b, a, *line_verdict[key])

    sel = None
    for rnd in range(MAX_ROUNDS):
        report.rounds = rnd + 1
        sel = select(robot, cands, profile, q_start, fj, edge_extra=extra)
        if sel.status != "ok":
            break
        idx = sel.index
        path = [(i, int(idx[i]), 0 if i == 0 else int(idx[i - 1])) for i in range(len(idx))]
        new = [(i, b, a) for i, b, a in path if (b, a) not in proven.get(i, {})]
        if not new:
            b = int(idx[-1])
            if home is None or b in return_ok:
                return sel
            res = check_motions(cell, cands.rungs[last].q[b][None], home[None])
            report.checked_moves += 1
            if res.ok[0]:
                return_ok.add(b)
                return sel
            p = int(res.pair[0])
            no_return[b] = (cell.pair_names(p) if p >= 0 else ("(not proven)", ""), float(res.dist[0]), float(res.s[0]))
            continue
        check(new)
        hits = [(i, b, a) for i, b, a in new if (b, a) in refused.get(i, {})]
        for i, b, a in hits:        # the neighbourhood of each refused move, in one batch
            Ka = 1 if i == 0 else len(cands.rungs[i - 1].q)
            Kb = len(cands.rungs[i].q)
            check([(i, b, x) for x in range(Ka)] + [(i, y, a) for y in range(Kb)])
    assert sel is not None
    if sel.status == "ok":          # rounds exhausted with a path not proven
        sel = dataclasses.replace(sel, status=SelectionStatus.INFEASIBLE, failed=[
            (0, f"the cell: no collision-free sequence proven within {MAX_ROUNDS} rounds of the selection "
                f"({report.checked_moves:,} moves checked)")])
        return sel
    if sel.status == SelectionStatus.INFEASIBLE and sel.failed:
        i = sel.failed[0][0]
        bad = refused.get(i, {})
        if i == last and no_return and len(no_return) == len(cands.rungs[last].q):
            tried = {BRANCH_LABELS[int(cands.rungs[last].branch[b])].short: v for b, v in no_return.items()}
            sel.failed = [(i, f"{_where(job, i)}: the return home collides from every configuration of it "
                              f"(clearance_mm = {job.clearance_mm:g}): " + "; ".join(
                                  f"from {lab}: {describe(n, d)} at {100 * s_:.1f} % of the move"
                                  for lab, (n, d, s_) in sorted(tried.items())))] + sel.failed[1:]
        elif bad:
            sel.failed = [(i, f"{_where(job, i)}: no collision-free move reaches it (clearance_mm = "
                              f"{job.clearance_mm:g}): {_describe_refused(cands, start, i, bad)}")] + sel.failed[1:]
    return sel


def _match(q1: np.ndarray, rung_q: np.ndarray) -> int:
    """Which row of ``rung_q`` the single configuration ``q1`` (1, 6) is."""
    return int(np.argmin(np.abs(rung_q - q1[0]).max(axis=1)))


def _record(cell, refused, proven, i, b, a, ok, pair, dist, s, min_bound) -> None:
    if ok:
        proven.setdefault(i, {})[(b, a)] = min_bound
    else:
        names = cell.pair_names(pair) if pair >= 0 else ("(not proven)", "")
        refused.setdefault(i, {})[(b, a)] = (names, dist, s)


def _describe_refused(cands, start, i: int, bad: dict) -> str:
    """Per configuration label of the move's end: what the refused moves into it hit, and where."""
    rung = cands.rungs[i]
    seen: dict[str, tuple] = {}
    for (b, a), (names, dist, s) in bad.items():
        lab = BRANCH_LABELS[int(rung.branch[b])].short
        if lab not in seen or (np.isfinite(dist) and dist < seen[lab][1]):
            seen[lab] = (names, dist, s)
    parts = []
    for lab, (names, dist, s) in sorted(seen.items()):
        if names[0] == "(not proven)":
            parts.append(f"to {lab}: clearance not proven within the advancement's step limit")
        else:
            parts.append(f"to {lab}: {describe(names, dist)} at {100 * s:.1f} % of the move")
    return "; ".join(parts)
