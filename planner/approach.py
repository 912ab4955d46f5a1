"""Approach and retract moves: a job whose waypoints give ``approach_mm`` / ``retract_mm`` as a
job of plain waypoints (issue 16, item 5), and the user's words for what the stages after it say.

A waypoint ``w`` (index ``i``) with ``approach_mm = d_a`` and ``retract_mm = d_r`` becomes up to
three waypoints, in this order:

- ``"<name> approach"``: the approach point ``T_work_tcp @ Trans(d_a * axis)`` (``axis``:
  ``approach_axis`` in the TCP frame, default ``[0, 0, -1]``, back along the tool axis), with
  the target's orientation, ``w``'s ``motion``, ``fj``, ``duration_s`` and ``pin``;
- ``"<name>"``: the target itself, ``movl`` at the approach feed (``approach_fl_mm_s``, else
  ``fl_mm_s``, else the job's), PL 0 (an exact stop at the target);
- ``"<name> retract"``: ``T_work_tcp @ Trans(d_r * axis)``, ``movl`` at the retract feed.

(unnamed: ``"waypoints[i] approach"`` ...). The lines keep the target's orientation, so they are
pure translations: in the ``fixed`` time law, whose quintic's peak speed is 1.875 times the
mean, each line takes ``1.875 * length / feed`` (its peak TCP speed is its feed) when ``w`` gives
a ``duration_s``. The PL of a generated move is ``w``'s where it and the next move are both
linear (a corner the dialect may blend), else 0: a linear move starts and ends at rest
(:func:`planner.timing.limits.effective_pl`), and a warning for a PL the user did not write
would say nothing. ``pin`` applies to all three; the selection keeps one configuration for the
group anyway, since a linear move keeps its IK branch (:mod:`planner.selection.movl`).

:func:`restate` and :func:`restated` put the expanded job's ``waypoints[k]`` back in the user's
terms: ``waypoints[2] (approach of 'pick')``, ``waypoints[2].approach_fl_mm_s``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from .job import Job, Waypoint

#: the approach axis when the waypoint gives none: -z of the TCP (back along the tool)
DEFAULT_AXIS = (0.0, 0.0, -1.0)
#: the roles of an expanded waypoint
ROLES = ("approach", "target", "retract")
#: peak / mean speed of the fixed time law's quintic s(u) = 10u^3 - 15u^4 + 6u^5 (s'(1/2) = 15/8)
QUINTIC_PEAK = 1.875
#: the fields the expansion adds, none of which an expanded waypoint keeps
FIELDS = ("approach_mm", "retract_mm", "approach_axis", "approach_fl_mm_s", "retract_fl_mm_s")


class Origin(NamedTuple):
    """Where an expanded waypoint comes from: the user's waypoint index and its role."""

    waypoint: int
    role: str          # one of ROLES


def has_moves(job: Job) -> bool:
    """The job has a waypoint with an approach or a retract."""
    return any(w.approach_mm is not None or w.retract_mm is not None for w in job.waypoints)


def axis_of(wp: Waypoint) -> np.ndarray:
    """The waypoint's approach axis, (3,) unit vector in the TCP frame."""
    a = np.array(wp.approach_axis if wp.approach_axis is not None else DEFAULT_AXIS, dtype=float)
    return a / np.linalg.norm(a)


def offset_xyz_mm(wp: Waypoint, distance_mm: float) -> list[float]:
    """The position (work frame, mm) of ``T_work_tcp @ Trans(distance_mm * axis)``."""
    R = wp.rotation()
    if R is None:               # the job refuses approach_mm / retract_mm on approach-only waypoints
        raise ValueError("an approach or retract needs the waypoint's full orientation")
    p = np.array(wp.xyz_mm, dtype=float) + R @ (distance_mm * axis_of(wp))
    return [float(x) for x in p]


def _named(wp: Waypoint, i: int, role: str) -> str:
    from .job import MAX_NAME_CHARS
    tail = f" {role}"
    base = wp.name or f"waypoints[{i}]"
    return base[:MAX_NAME_CHARS - len(tail)] + tail


def expand(job: Job) -> tuple[Job, tuple[Origin, ...]]:
    """The job with every approach and retract as plain waypoints (module docstring), and the
    origin of each of its waypoints. A job without any is returned as it is (the same object)."""
    if not has_moves(job):
        return job, tuple(Origin(i, "target") for i in range(len(job.waypoints)))
    clear = dict.fromkeys(FIELDS)
    wps: list = []
    origin: list[Origin] = []
    for i, w in enumerate(job.waypoints):
        if w.approach_mm is None and w.retract_mm is None:
            wps.append(w)
            origin.append(Origin(i, "target"))
            continue
        fl = w.fl_mm_s       # None: the job's, as for any movl (move_settings names the job's field then)
        if w.approach_mm is not None:
            wps.append(w.model_copy(update={**clear, "name": _named(w, i, "approach"),
                                            "xyz_mm": offset_xyz_mm(w, w.approach_mm)}))
            origin.append(Origin(i, "approach"))
            fa = w.approach_fl_mm_s if w.approach_fl_mm_s is not None else fl
            wps.append(w.model_copy(update={**clear, "motion": "movl", "fl_mm_s": fa, "pl": 0,
                                            "duration_s": _line_duration(job, w, w.approach_mm, fa)}))
            origin.append(Origin(i, "target"))
        else:
            wps.append(w.model_copy(update={**clear, "pl": 0}))
            origin.append(Origin(i, "target"))
        if w.retract_mm is not None:
            fr = w.retract_fl_mm_s if w.retract_fl_mm_s is not None else fl
            wps.append(w.model_copy(update={**clear, "name": _named(w, i, "retract"), "motion": "movl",
                                            "xyz_mm": offset_xyz_mm(w, w.retract_mm), "fl_mm_s": fr, "pl": w.pl,
                                            "duration_s": _line_duration(job, w, w.retract_mm, fr)}))
            origin.append(Origin(i, "retract"))
    # a generated move's PL only where it and the next are linear (module docstring)
    for k, o in enumerate(origin):
        if o.role == "target" and job.waypoints[o.waypoint].approach_mm is None and \
                job.waypoints[o.waypoint].retract_mm is None:
            continue             # the user's own waypoint: its PL as written
        if wps[k].pl and not (wps[k].motion == "movl" and k + 1 < len(wps) and wps[k + 1].motion == "movl"):
            wps[k] = wps[k].model_copy(update={"pl": 0})
    return job.model_copy(update={"waypoints": wps}), tuple(origin)


def _line_duration(job: Job, w: Waypoint, length_mm: float, feed_mm_s: float | None) -> float | None:
    if w.duration_s is None:
        return None
    fl = feed_mm_s if feed_mm_s is not None else job.fl_mm_s
    return QUINTIC_PEAK * length_mm / fl


# ------------------------------------------------------------------------- the user's words
def where(source: Job, o: Origin) -> str:
    """The user's words for an expanded waypoint: ``waypoints[2]``, ``waypoints[2] (approach of 'pick')``."""
    if o.role == "target":
        return f"waypoints[{o.waypoint}]"
    name = source.waypoints[o.waypoint].name
    return f"waypoints[{o.waypoint}] ({o.role}" + (f" of {name!r})" if name else ")")


#: a field of an expanded waypoint -> the user's field, per role (the others are the waypoint's own)
_FIELD_OF = {("approach", "xyz_mm"): "approach_mm", ("retract", "xyz_mm"): "retract_mm"}
#: a feed of an expanded linear move -> the user's field that gave it, per role
_FEED_OF = {"target": "approach_fl_mm_s", "retract": "retract_fl_mm_s"}
_INDEX = re.compile(r"waypoints\[(\d+)\]((?:\.\w+)?)")
_TEXT = re.compile(r"waypoints\[(\d+)\]")


class Restater:
    """Rewrites the expanded job's ``waypoints[k]`` in texts and error locations as the user's waypoint."""

    def __init__(self, source: Job, job: Job, origin: tuple[Origin, ...]):
        self.source, self.job, self.origin = source, job, origin
        self.active = job is not source

    def _field(self, o: Origin, field: str) -> str:
        w = self.source.waypoints[o.waypoint]
        if field == "fl_mm_s" and o.role in _FEED_OF:
            given = w.approach_fl_mm_s if o.role == "target" else w.retract_fl_mm_s
            return _FEED_OF[o.role] if given is not None else field     # else the waypoint's own fl_mm_s
        return _FIELD_OF.get((o.role, field), field)

    def text(self, s: str) -> str:
        """``s`` with every expanded ``waypoints[k]`` (and the candidates' `` (name)`` after it) in the user's words."""
        if not self.active:
            return s

        out, at = [], 0
        for m in _TEXT.finditer(s):
            k = int(m.group(1))
            if m.start() < at or k >= len(self.origin):
                continue
            o, end = self.origin[k], m.end()
            name = self.job.waypoints[k].name
            if name and s.startswith(f" ({name})", end):     # the candidates stage's "waypoints[k] (name)"
                end += len(name) + 3
                user = self.source.waypoints[o.waypoint].name
                say = where(self.source, o) + (f" ({user})" if o.role == "target" and user else "")
            else:
                say = where(self.source, o)
            out += [s[at:m.start()], say]
            at = end
        return "".join(out) + s[at:]

    def location(self, loc: str) -> tuple[str, Origin | None]:
        """An error location ``waypoints[k].field`` as the user's, with the origin it names (None:
        not an expanded waypoint's)."""
        m = _INDEX.match(loc) if self.active else None
        if m is None or int(m.group(1)) >= len(self.origin):
            return loc, None
        o = self.origin[int(m.group(1))]
        field = m.group(2)[1:]
        return f"waypoints[{o.waypoint}]" + (f".{self._field(o, field)}" if field else "") + loc[m.end():], o

    def errors(self, errs: list[tuple[str, str]]) -> list[tuple[str, str]]:
        """(location, message) pairs in the user's words: an approach's or a retract's message
        starts with the move's name unless it names it already; pairs that become the same are one."""
        out: list[tuple[str, str]] = []
        seen = set()
        for loc, msg in errs:
            user, o = self.location(loc)
            msg = self.text(msg)
            if (user, msg) in seen:        # the same problem of the user's field, said of another move of the group
                continue
            seen.add((user, msg))
            if o is not None and o.role != "target" and where(self.source, o) not in msg:
                msg = f"{where(self.source, o)}: {msg}"
            out.append((user, msg))
        return out

    def exception(self, exc: Exception) -> Exception | None:
        """``exc`` restated (a new exception of its type), or None when it says nothing to restate."""
        from .errors import JobError
        if not self.active:
            return None
        if isinstance(exc, JobError):
            errs = self.errors(exc.errors)
            return None if errs == exc.errors else JobError(errs, exc.source)
        if len(exc.args) == 1 and isinstance(exc.args[0], str):
            text = self.text(exc.args[0])
            if text == exc.args[0]:
                return None
            new = type(exc).__new__(type(exc))
            new.__dict__.update(exc.__dict__)
            new.args = (text,)
            return new
        return None


@contextmanager
def restated(r: Restater | None) -> Iterator[None]:
    """Re-raise a planning error from inside in the user's words (:meth:`Restater.exception`)."""
    from .errors import PlanningError
    try:
        yield
    except PlanningError as exc:
        if r is None or getattr(exc, "restated", False):     # said once: an outer stage's restating keeps it
            raise
        new = r.exception(exc)
        if new is None:
            exc.restated = True   # type: ignore[attr-defined]  # a mark on the exception, for the outer stages
            raise
        new.restated = True   # type: ignore[attr-defined]
        raise new from None


def restater(rep) -> Restater | None:
    """The :class:`Restater` of a :class:`planner.model.SelectionReport` (None: its job was not expanded)."""
    src = getattr(rep, "source_job", None)
    if src is None or src is rep.job:
        return None
    return Restater(src, rep.job, rep.origin)


def origin_dict(rep, k: int) -> dict:
    """The origin of expanded waypoint ``k`` of a report, as plan.json says it."""
    o = rep.origin[k] if getattr(rep, "origin", None) is not None else Origin(k, "target")
    return {"waypoint": int(o.waypoint), "role": o.role}
