"""The Syntec reader: the NC text of Fig. 17 back into moves and the frames of its comment,
strictly (the format: :mod:`planner.post.syntec`)."""

from __future__ import annotations

import re

from .. import Frames, JointMove, LinearMove, PostError
from .._numbers import transform_of_mm_deg

_NUMF = r"(-?\d+(?:\.\d*)?(?:e[-+]?\d+)?)"
_FRAME = re.compile(r"^// (tool \(flange -> TCP\)|work frame \(base -> work\)): X=" + _NUMF + r" Y=" + _NUMF
                    + r" Z=" + _NUMF + r" A=" + _NUMF + r" B=" + _NUMF + r" C=" + _NUMF + r"$")
_MOVJ = re.compile(r"^MOVJ((?:\s+C[1-6]=-?\d+\.\d+)+)\s+FJ(\d+(?:\.\d+)?)\s+PL(\d+);$")
#: a MOVJ of the six axes in order (what the writer writes for most moves): read without the
#: general MOVJ's per-axis pass, to the same move
_MOVJ6 = re.compile(r"^MOVJ" + "".join(rf"\s+C{a}=(-?\d+\.\d+)" for a in range(1, 7))
                    + r"\s+FJ(\d+(?:\.\d+)?)\s+PL(\d+);$")
_AXIS = re.compile(r"C([1-6])=(-?\d+\.\d+)")
_MOVL = re.compile(r"^MOVL\s+X=(-?\d+\.\d+)\s+Y=(-?\d+\.\d+)\s+Z=(-?\d+\.\d+)\s+A=(-?\d+\.\d+)\s+B=(-?\d+\.\d+)"
                   r"\s+C=(-?\d+\.\d+)\s+FL(\d+(?:\.\d+)?)\s+PL(\d+);$")


def parse(text: str) -> list:
    """The moves of the program ``text``: a line that is not ``G90;``, a MOVJ, a MOVL, ``M30;``
    or a comment, a move before ``G90;``, text after ``M30;`` or no ``M30;`` is a
    :class:`PostError` with the line number."""
    moves: list[JointMove | LinearMove] = []
    started = ended = False
    movj6, movj, movl, nan = _MOVJ6.match, _MOVJ.match, _MOVL.match, float("nan")
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if started and not ended:
            m = movj6(line)
            if m:
                g = m.groups()
                moves.append(JointMove((float(g[0]), float(g[1]), float(g[2]), float(g[3]), float(g[4]), float(g[5])),
                                       float(g[6]), int(g[7]), None))
                continue
        if not line or line.startswith("//"):
            continue
        if ended:
            raise PostError(f"syntec line {n}: text after M30: {line!r}")
        if line == "G90;":
            started = True
            continue
        if line == "M30;":
            ended = True
            continue
        if not started:
            raise PostError(f"syntec line {n}: expected G90; first, got {line!r}")
        m = movj(line)
        if m:
            vals = {int(k): float(v) for k, v in _AXIS.findall(m.group(1))}
            axes = tuple(sorted(k - 1 for k in vals))
            joints = tuple(vals.get(a + 1, nan) for a in range(6))
            moves.append(JointMove(joints, float(m.group(2)), int(m.group(3)), None if len(axes) == 6 else axes))
            continue
        m = movl(line)
        if m:
            v = [float(x) for x in m.groups()]
            moves.append(LinearMove(tuple(v[0:3]), tuple(v[3:6]), v[6], int(v[7])))  # type: ignore[arg-type]  # 3 values each: mypy types tuple() as tuple[float, ...]
            continue
        raise PostError(f"syntec line {n}: not a G90/MOVJ/MOVL/M30 line: {line!r}")
    if not ended:
        raise PostError("syntec: the program does not end with M30;")
    return moves


def parse_frames(text: str) -> Frames | None:
    """The tool and work frame of the program's comment (None when it states none)."""
    got, what = {}, {}
    for n, raw in enumerate(text.splitlines(), 1):
        m = _FRAME.match(raw.strip())
        if m:
            key = "tool" if m.group(1).startswith("tool") else "work"
            if key in got:
                raise PostError(f"syntec line {n}: the {m.group(1)} is stated twice")
            v = [float(x) for x in m.groups()[1:]]
            got[key], what[key] = transform_of_mm_deg(v[:3], v[3:]), m.group(1)
    if not got:
        return None
    if len(got) != 2:
        raise PostError(f"syntec: the program states its {', '.join(what.values())} only")
    return Frames(T_flange_tcp=got["tool"], T_base_work=got["work"])
