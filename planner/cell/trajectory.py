"""The cell against a timed trajectory: the first sample piece that comes too close, and the
least clearance of each move (what ``plan.json`` and the page report).

The trajectory's samples are checked as the polyline through them (:func:`planner.cell.check.check_path`:
at the samples and between them, with the advancement's guarantee along each straight piece);
how far the time law's own curve departs from that polyline between two samples is its
interpolation error (a 4 ms sample of a joint at 3 rad/s^2 departs from its chord by
a dt^2 / 8 = 6e-6 rad).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .check import check_path, distances


@dataclass(frozen=True)
class Hit:
    """The first piece of a sampled path that is not proven clear: between samples ``sample``
    and ``sample + 1``; the pair found too close (names; ``("(not proven)", "")`` when the
    advancement ran out of steps) and its distance there (m)."""

    sample: int
    pair: tuple
    distance: float

    def describe(self) -> str:
        from . import describe
        if self.pair[0] == "(not proven)":
            return "clearance not proven within the advancement's step limit"
        return describe(self.pair, self.distance)


def first_hit(cell, Q: np.ndarray) -> Hit | None:
    """The first piece of the sampled joint path ``Q`` (n, 6) that comes within the clearance,
    or None when the whole path is proven clear."""
    res = check_path(cell, Q)
    if res.ok.all():
        return None
    k = int(np.argmin(res.ok))
    p = int(res.pair[k])
    return Hit(sample=k, pair=cell.pair_names(p) if p >= 0 else ("(not proven)", ""), distance=float(res.dist[k]))


@dataclass(frozen=True)
class MoveClearance:
    """The least distance between anything checked during one move, at its samples (exact, by
    coal where it matters: :func:`move_clearances`), the pair and when (s from the start)."""

    move: int
    min_m: float
    pair: tuple
    t_s: float


def move_clearances(cell, t: np.ndarray, q: np.ndarray, durations: np.ndarray) -> list[MoveClearance]:
    """Each move's least pair distance over its samples, exact: the bounds of every (sample,
    pair) first, then coal's distance for every entry whose bound is below the best exact value
    found (a branch and bound: the minimum is exact, every other entry is proven no closer)."""
    if len(cell.pairs) == 0:
        return []
    D = distances(cell, q).d                           # exact below the clearance + the band
    ends = np.concatenate([[0.0], np.cumsum(durations)])
    move_of = np.clip(np.searchsorted(ends, t, side="right") - 1, 0, len(durations) - 1)
    frames = None
    out = []
    for i in range(len(durations)):
        rows = np.flatnonzero(move_of == i)
        if rows.size == 0:
            continue
        sub = D[rows]
        exact = np.zeros(sub.shape, dtype=bool)
        exact[:] = (sub < cell.clearance + 0.05) | cell.exact_pairs[None, :]
        while True:
            best = np.where(exact, sub, np.inf).min()
            todo = (~exact) & (sub < best)
            if not todo.any():
                break
            r, c = np.nonzero(todo)
            take = np.argsort(sub[r, c])[:64]           # the smallest bounds first
            r, c = r[take], c[take]
            if frames is None:
                frames = cell.link_frames(q)[:, cell.frame_of]
            sub[r, c] = cell.exact_distances(frames[rows], r, c)
            exact[r, c] = True
        k = np.unravel_index(int(np.argmin(np.where(exact, sub, np.inf))), sub.shape)
        out.append(MoveClearance(move=i, min_m=float(sub[k]), pair=cell.pair_names(int(k[1])), t_s=float(t[rows[k[0]]])))
    return out
