"""The UR reader: a URScript function back into moves and frames, strictly: the frames before the
first motion and once, every movej's acceleration its feed's, every movel in the work frame the
script states, every error naming its line (the facts and the format: :mod:`planner.post.ur`)."""

from __future__ import annotations

import functools
import math
import re
from typing import Any

from .. import Frames, JointMove, LinearMove, PostError
from .._numbers import rpy_deg_of_matrix
from .syntax import MOVEL_A_M_S2, NOMINAL_A_RAD_S2, NOMINAL_V_RAD_S, WORK, matrix_of_rotvec, transform_of_pose

_NUM = r"-?\d+(?:\.\d+)?"
_POSE = r"p\[" + ", ".join([f"({_NUM})"] * 6) + r"\]"
_TAIL = rf", a=({_NUM}), v=({_NUM})(?:, t=({_NUM}))?, r=({_NUM})\)$"   # t= only with --timing plan
_DEF = re.compile(r"^def [A-Za-z][A-Za-z0-9_]*\(\):$")
_MOVEJ = re.compile(r"^movej\(\[" + ", ".join([f"({_NUM})"] * 6) + r"\]" + _TAIL)
_MOVEL = re.compile(r"^movel\(" + _POSE + _TAIL)
_MOVEL_WORK = re.compile(rf"^movel\(pose_trans\({WORK}, " + _POSE + r"\)" + _TAIL)
_SET_TCP = re.compile(r"^set_tcp\(" + _POSE + r"\)$")
_SET_PAYLOAD = re.compile(rf"^set_payload\(({_NUM}), \[({_NUM}), ({_NUM}), ({_NUM})\]\)$")
_WORK = re.compile(rf"^{WORK} = " + _POSE + r"$")


def _pl(r: float, n: int) -> int:
    pl = round(r * 1000)
    if abs(r * 1000 - pl) > 1e-9 or not 0 <= pl <= 100:
        raise PostError(f"ur line {n}: blend radius r={r} m is not a whole pl in 0..100 mm")
    return int(pl)


def _t(t: str | None, n: int) -> float | None:
    """The move time a ``t=`` states (s); None without one or with t=0, which the manual reads
    as "not specified" (a and v time the move). A negative t is a PostError."""
    if t is None:
        return None
    v = float(t)
    if v < 0:
        raise PostError(f"ur line {n}: t={t} s: a move time cannot be negative")
    return v if v > 0 else None


@functools.lru_cache(maxsize=1)
def _read(text: str) -> tuple[list, dict, int]:
    """Moves, frame statements ``{"tcp"|"payload"|"work": (line, values)}`` and the line
    that needs the frames (the first motion, else ``end``). Strict: a frame statement
    after the first motion or stated twice, a ``pose_trans(work, ..)`` without ``work``
    or a plain movel with it, is a :class:`PostError` naming the line. The last text's reading is
    kept (the parse-back reads the moves, then the frames of the same text); its callers hand out
    copies."""
    moves = []
    frames: dict = {}
    first_motion = end_line = 0
    started = ended = False
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if ended:
            raise PostError(f"ur line {n}: text after end: {line!r}")
        if not started:
            if not _DEF.match(line):
                raise PostError(f"ur line {n}: expected def <name>(): first, got {line!r}")
            started = True
            continue
        if line == "end":
            ended, end_line = True, n
            continue
        for key, rx, what in (("tcp", _SET_TCP, "set_tcp"), ("payload", _SET_PAYLOAD, "set_payload"),
                              ("work", _WORK, f"the work frame {WORK} = p[..]")):
            if m := rx.match(line):
                if first_motion:
                    raise PostError(f"ur line {n}: {what} after the first motion (line {first_motion}): "
                                    f"the moves before it would run with other frames")
                if key in frames:
                    raise PostError(f"ur line {n}: {what} stated twice (first on line {frames[key][0]})")
                frames[key] = (n, [float(v) for v in m.groups()])
                break
        else:
            moves.append(_motion(line, n, "work" in frames))
            first_motion = first_motion or n
    if not ended:
        raise PostError("ur: the program does not end with end")
    return moves, frames, first_motion or end_line


def _motion(line: str, n: int, have_work: bool):
    g: list[Any]    # a match's number groups: their text, then their values
    if m := _MOVEJ.match(line):
        *g, t, r = m.groups()
        g = [float(v) for v in g]
        fj = g[7] * 100 / NOMINAL_V_RAD_S
        if abs(g[6] - fj * NOMINAL_A_RAD_S2 / 100) > 1e-9 * max(1.0, g[6]):
            raise PostError(f"ur line {n}: a={g[6]} is not the acceleration of fj {fj:g} (v={g[7]})")
        return JointMove(tuple(math.degrees(v) for v in g[:6]), fj, _pl(float(r), n),
                         duration_s=_t(t, n))
    m_work, m_base = _MOVEL_WORK.match(line), _MOVEL.match(line)
    if m_work and not have_work:
        raise PostError(f"ur line {n}: pose_trans({WORK}, ..) before {WORK} = p[..] is stated")
    if m_base and have_work:
        raise PostError(f"ur line {n}: a movel target without pose_trans({WORK}, ..) in a program that states "
                        f"its work frame: it would be read in the base frame")
    if m := m_work or m_base:
        *g, t, r = m.groups()
        g = [float(v) for v in g]
        if g[6] != MOVEL_A_M_S2:
            raise PostError(f"ur line {n}: movel a={g[6]}, expected {MOVEL_A_M_S2}")
        return LinearMove(tuple(c * 1000.0 for c in g[:3]), rpy_deg_of_matrix(matrix_of_rotvec(g[3:6])),
                          g[7] * 1000.0, _pl(float(r), n), duration_s=_t(t, n))
    raise PostError(f"ur line {n}: not a def/set_tcp/set_payload/{WORK}/movej/movel/end line: {line!r}")


def parse(text: str) -> list:
    """The moves; a movel's target in the work frame (the ``p[..]`` of ``pose_trans(work, ..)``)."""
    return list(_read(text)[0])


def parse_frames(text: str) -> Frames | None:
    """The tool (``set_tcp``), the work frame (``work``) and the payload (``set_payload``, if
    any) the script states before its first motion; None when it states neither tool nor
    work frame. One without the other is a :class:`PostError` naming the first motion's line."""
    _, fr, need = _read(text)
    if "tcp" not in fr and "work" not in fr:
        if "payload" in fr:
            raise PostError(f"ur line {fr['payload'][0]}: set_payload without set_tcp and {WORK}")
        return None
    for key, what in (("tcp", "set_tcp(p[..])"), ("work", f"{WORK} = p[..] (the work frame)")):
        if key not in fr:
            raise PostError(f"ur line {need}: no {what} before the first motion")
    mass = cog = None
    if "payload" in fr:
        v = fr["payload"][1]
        mass, cog = v[0], tuple(c * 1000.0 for c in v[1:])
    return Frames(T_flange_tcp=transform_of_pose(fr["tcp"][1]), T_base_work=transform_of_pose(fr["work"][1]),
                  tool_mass_kg=mass, tool_cog_mm=cog)
