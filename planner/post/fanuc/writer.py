"""The FANUC writer: a :class:`planner.post.Program` as an ASCII ``.ls`` TP program, the frame
selections and their values in remarks, the motions with their CONFIG, speeds or planned times,
and the named positions (the facts and the format: :mod:`planner.post.fanuc`)."""

from __future__ import annotations

import math
import textwrap

import numpy as np

from .. import (FRAME_TOL_M, FRAME_TOL_RAD, Frames, JointMove, LinearMove, PostError, Program, checked_frames,
                planned_joints)
from .._numbers import fixed, fixed_text, identifier, mm_deg_of_transform, name_part, numbered
from .config import configuration
from .syntax import (CONFIG_REMARK, FEED_REMARK, FRAME_HEAD, PLACEHOLDER_CONFIG, POSITION_COMMENT_CHARS, SEC_MAX_S,
                     SEC_STEP_S, reads_as_data)

#: CREATE and MODIFIED of every program: fixed, so that a job gives a byte-identical file
LS_DATE = "DATE 24-01-01  TIME 00:00:00"
#: decimals of the frame values in the remark lines (package docstring, Numbers)
FRAME_DECIMALS = 9
#: a position's value lines, each number ``f"{fixed(v, 6):>14}"`` once :func:`fixed_text` has passed
_J123 = "\tJ1=%14.6f deg,\tJ2=%14.6f deg,\tJ3=%14.6f deg,"
_J456 = "\tJ4=%14.6f deg,\tJ5=%14.6f deg,\tJ6=%14.6f deg"
_XYZ = "\tX =%14.6f  mm,\tY =%14.6f  mm,\tZ =%14.6f  mm,"
_WPR = "\tW =%14.6f deg,\tP =%14.6f deg,\tR =%14.6f deg"
#: longest remark text after the ``!``
REMARK_CHARS = 32


def config_text(config: tuple) -> str:
    """``'N U T, 0, 0, 0'`` of a configuration tuple."""
    f, u, t, t1, t4, t6 = config
    return f"'{f} {u} {t}, {t1}, {t4}, {t6}'"


def sec_text(duration_s: float, i: int) -> str:
    """The TP ``sec`` value of a planned duration: rounded *up* to 0.1 s (at least 0.1 s), one
    decimal, ``2.464`` -> ``"2.5"`` (package docstring, Timed moves)."""
    d = float(duration_s)
    if not math.isfinite(d) or d < 0.0:
        raise PostError(f"fanuc: move {i}: duration {duration_s!r} s is not a time")
    tenths = max(1, math.ceil(round(d / SEC_STEP_S, 6)))    # snap float noise (4 ms multiples) first
    if tenths * SEC_STEP_S > SEC_MAX_S + 1e-9:
        raise PostError(f"fanuc: move {i}: duration {d:g} s is above the TP's {SEC_MAX_S:g} sec")
    return f"{tenths // 10}.{tenths % 10}"


def position_name(name: str | None, k: int) -> str:
    """The comment of P[k]: ``name`` with anything but letters, digits and ``_`` as ``_``, at most
    :data:`POSITION_COMMENT_CHARS`; ``WP<k>`` when there is no name (package docstring, Named positions)."""
    return name_part(name)[:POSITION_COMMENT_CHARS] or f"WP{k}"


def position_names(moves) -> list[str]:
    """One unique comment per position (a move's ``name`` if it has one, else ``WP<k>``): a repeated
    one gets ``_2``, ``_3``, ... inside the 16 characters."""
    out, seen = [], set()
    for k, m in enumerate(moves, 1):
        base = position_name(getattr(m, "name", None), k)
        s, n = base, 1
        while s in seen:
            n += 1
            s = numbered(base, n, POSITION_COMMENT_CHARS)
        seen.add(s)
        out.append(s)
    return out


def _f(x: float) -> str:
    return fixed(x, 6)


def tp_name(name: str) -> str:
    """A TP program name: upper-case letters, digits, _; a letter first; at most 36 characters."""
    return identifier(name, 36, upper=True)


def _term(pl: int, i: int) -> str:
    if not float(pl).is_integer() or not 0 <= pl <= 100:
        raise PostError(f"fanuc: move {i}: pl {pl} is not a CNT value 0..100")
    return "FINE" if pl == 0 else f"CNT{int(pl)}"


def _frame_numbers(frames: Frames | None) -> tuple[int, int]:
    """(UFRAME_NUM, UTOOL_NUM) of a program: its frames' numbers, or the Frames defaults."""
    if frames is None:
        return Frames.frame_number, Frames.tool_number
    checked_frames("fanuc", frames)
    return int(frames.frame_number), int(frames.tool_number)


def _frame_remarks(frames: Frames, frame_no: int, tool_no: int) -> list[str]:
    lines = []
    for kind, number, T in (("UTOOL", tool_no, frames.T_flange_tcp), ("UFRAME", frame_no, frames.T_base_work)):
        v = mm_deg_of_transform(T)       # X, Y, Z (mm), W, P, R (deg); validated with its Frames by _frame_numbers
        if number == 0:   # the fixed frame: World (UFRAME 0) or the faceplate (UTOOL 0)
            from kinematics.transforms import rotation_angle_between
            T = np.asarray(T, dtype=float)
            off_m, off_rad = float(np.linalg.norm(T[:3, 3])), float(rotation_angle_between(np.eye(3), T[:3, :3]))
            if off_m > FRAME_TOL_M or off_rad > FRAME_TOL_RAD:
                raise PostError(f"fanuc: {kind} 0 is the controller's fixed frame; the plan's is "
                                f"{off_m * 1e3:.6g} mm / {off_rad:.3g} rad from it (give a {kind.lower()} number >= 1)")
        lines.append(f"!{kind}[{number}]: {FRAME_HEAD[kind]}")
        lines += [f"!{k} = {fixed(x, FRAME_DECIMALS):>16} {'mm' if k in 'XYZ' else 'deg'}" for k, x in zip("XYZWPR", v)]
    for ln in lines:
        if len(ln) - 1 > REMARK_CHARS:
            raise PostError(f"fanuc: the frame remark {ln!r} is longer than {REMARK_CHARS} characters")
    return lines


def _configs(program: Program) -> dict | None:
    """Move index -> CONFIG of every linear move (None: the program has no robot; placeholders)."""
    if program.robot is None:
        return None
    out = {}
    for i, m in enumerate(program.moves):
        if isinstance(m, LinearMove):
            q = planned_joints("fanuc", i, m)
            if q is None:
                raise PostError(f"fanuc: move {i}: a linear move of a program with a robot needs its six planned "
                                f"joints for its CONFIG, got {m.joints_deg}")
            out[i] = configuration(program.robot, q)
    return out


def emit(program: Program, name_positions: bool = True) -> str:
    """The ``.ls`` text (:mod:`planner.post.fanuc`); ``name_positions``: every position named
    (:attr:`planner.post.fanuc.Fanuc.name_positions`)."""
    frame_no, tool_no = _frame_numbers(program.frames)
    configs = _configs(program)
    mn = [f"UFRAME_NUM={frame_no}", f"UTOOL_NUM={tool_no}"]
    if program.frames is not None:
        mn += _frame_remarks(program.frames, frame_no, tool_no)
    if configs:
        mn.append(CONFIG_REMARK)
    for c in program.comments:
        parts = [f"!{part}" for part in textwrap.wrap(c.replace(";", ","), REMARK_CHARS)]
        if any(reads_as_data(p) for p in parts):   # not data
            parts = [f"! {part}" for part in textwrap.wrap(c.replace(";", ","), REMARK_CHARS - 1)]
        mn += parts
    ufut = f"UF : {frame_no}, UT : {tool_no},"
    names = position_names(program.moves) if name_positions else None
    pos: list[list[str]] = []
    p: float | list[str]    # the pitch of a target (deg), then the lines of a position
    for i, m in enumerate(program.moves):
        k = len(pos) + 1
        ref, head = (f"P[{k}]", f"P[{k}]{{") if names is None else \
            (f"P[{k}:{names[i]}]", f'P[{k}:"{names[i]}"]{{')
        if isinstance(m, JointMove):
            if len(m.joints_deg) != 6 or not all(map(math.isfinite, m.joints_deg)):
                raise PostError(f"fanuc: move {i}: needs six finite joint values, got {m.joints_deg}")
            if not float(m.fj).is_integer() or not 1 <= m.fj <= 100:
                raise PostError(f"fanuc: move {i}: fj {m.fj:g} is not an integer percent 1..100 "
                                "(the TP joint speed)")
            if m.duration_s is None:
                mn.append(f"J {ref} {int(m.fj)}% {_term(m.pl, i)}")
            else:
                mn += [f"{FEED_REMARK}{int(m.fj)}%", f"J {ref} {sec_text(m.duration_s, i)}sec {_term(m.pl, i)}"]
            j = tuple(float(v) for v in m.joints_deg)
            pos.append([head, "   GP1:", "\t" + ufut, fixed_text(_J123 % j[:3], 6, padded=True),
                        fixed_text(_J456 % j[3:], 6, padded=True), "};"])
        elif isinstance(m, LinearMove):
            if not float(m.fl_mm_s).is_integer() or not m.fl_mm_s >= 1:
                raise PostError(f"fanuc: move {i}: fl {m.fl_mm_s:g} mm/s is not a positive integer (TP mm/sec)")
            if m.duration_s is None:
                mn.append(f"L {ref} {int(m.fl_mm_s)}mm/sec {_term(m.pl, i)}")
            else:
                mn += [f"{FEED_REMARK}{int(m.fl_mm_s)}mm/sec",
                       f"L {ref} {sec_text(m.duration_s, i)}sec {_term(m.pl, i)}"]
            (x, y, z), (w, p, r) = m.xyz_mm, m.rpy_deg
            cfg = config_text(configs[i] if configs is not None else PLACEHOLDER_CONFIG)
            pos.append([head, "   GP1:", f"\t{ufut}\t\tCONFIG : {cfg},",
                        fixed_text(_XYZ % (float(x), float(y), float(z)), 6, padded=True),
                        fixed_text(_WPR % (float(w), float(p), float(r)), 6, padded=True), "};"])
        else:
            raise PostError(f"fanuc: cannot emit {type(m).__name__}")
    lines = [f"/PROG  {tp_name(program.name)}", "/ATTR", "OWNER\t\t= MNEDITOR;", 'COMMENT\t\t= "sixr-planner";',
             "PROG_SIZE\t= 0;", f"CREATE\t\t= {LS_DATE};", f"MODIFIED\t= {LS_DATE};", "FILE_NAME\t= ;",
             "VERSION\t\t= 0;", f"LINE_COUNT\t= {len(mn)};", "MEMORY_SIZE\t= 0;", "PROTECT\t\t= READ_WRITE;",
             "TCD:  STACK_SIZE\t= 0,", "      TASK_PRIORITY\t= 50,", "      TIME_SLICE\t= 0,",
             "      BUSY_LAMP_OFF\t= 0,", "      ABORT_REQUEST\t= 0,", "      PAUSE_REQUEST\t= 0;",
             "DEFAULT_GROUP\t= 1,*,*,*,*;", "CONTROL_CODE\t= 00000000 00000000;", "/MN"]
    for n, body in enumerate(mn, 1):
        lines.append(f"{n:>4}:{body}    ;" if body[:2] in ("J ", "L ") else f"{n:>4}:  {body} ;")
    lines.append("/POS")
    for p in pos:
        lines += p
    lines.append("/END")
    return "\n".join(lines) + "\n"
