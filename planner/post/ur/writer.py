"""The UR writer: a :class:`planner.post.Program` as one URScript function, the tool, the payload
and the work frame, then a movej per joint move and a movel per linear move with its speed, blend
radius and planned time (the facts and the format: :mod:`planner.post.ur`)."""

from __future__ import annotations

import math

import numpy as np

from .. import Frames, JointMove, LinearMove, PostError, Program, checked_frames
from .._numbers import fixed, fixed_text, identifier, matrix_of_rpy_deg, shortest
from .syntax import MOVEL_A_M_S2, NOMINAL_A_RAD_S2, NOMINAL_V_RAD_S, WORK, pose_of_transform, rotvec_of_matrix

#: decimals of lengths (m) and joint angles (rad), and of rotation vectors (rad)
LENGTH_DECIMALS, ROTVEC_DECIMALS = 10, 12
#: decimals of a stated move time t= (s): 1e-6 s, half of it the most a written time is off
DURATION_DECIMALS = 6

#: a movej's six joints (rad), ``fixed(v, LENGTH_DECIMALS)`` each once :func:`fixed_text` has passed
_Q = ", ".join([f"%.{LENGTH_DECIMALS}f"] * 6)

_NO_FRAMES = "no tool and work frame given: the cell's active TCP applies and the movel targets are in the base frame"
_FRAMES_SAY = (f"set_tcp = the tool (flange -> TCP), {WORK} = the work frame (base -> work); "
               f"movel targets: pose_trans({WORK}, TCP in {WORK})")
_NO_PAYLOAD = "no set_payload: the job gives no tool mass, the installation's payload and centre of gravity apply"


def _f(x: float, nd: int = LENGTH_DECIMALS) -> str:
    return fixed(x, nd)


def _short(x: float) -> str:
    return shortest(x, trim="0")


def script_name(name: str) -> str:
    """A URScript function name (a letter first, then letters, digits, _)."""
    return identifier(name)


def rotvec_of_rpy_deg(rpy_deg) -> np.ndarray:
    return rotvec_of_matrix(matrix_of_rpy_deg(rpy_deg))


def _pose_text(T) -> str:
    x, y, z, rx, ry, rz = pose_of_transform(T)
    return (f"p[{', '.join(_f(c) for c in (x, y, z))}, "
            f"{', '.join(_f(c, ROTVEC_DECIMALS) for c in (rx, ry, rz))}]")


def _blend(pl, i: int) -> str:
    if not float(pl).is_integer() or not 0 <= pl <= 100:
        raise PostError(f"ur: move {i}: pl {pl} is not an integer in 0..100")
    return _short(int(pl) / 1000.0)


def _time(duration_s, i: int) -> str:
    """``, t=<s>`` of a move with a planned duration (``--timing plan``), else nothing. t must
    be positive as written: the manual's t=0 is "time not specified" (the controller would time
    the move by a and v)."""
    if duration_s is None:
        return ""
    t = float(duration_s)
    s = fixed(t, DURATION_DECIMALS) if math.isfinite(t) else "nan"
    if not (math.isfinite(t) and float(s) > 0):
        raise PostError(f"ur: move {i}: duration {duration_s!r} s does not write as a positive t= "
                        f"({DURATION_DECIMALS} decimals): t=0 would leave the move to a and v")
    return f", t={s}"


def _frame_lines(fr: Frames) -> list[str]:
    """The set_tcp / set_payload / work lines of a program's frames (validated)."""
    checked_frames("ur", fr)
    lines = [f"# {_FRAMES_SAY}", f"set_tcp({_pose_text(fr.T_flange_tcp)})"]
    if fr.tool_mass_kg is None:
        if fr.tool_cog_mm is not None:
            raise PostError(f"ur: tool centre of gravity {fr.tool_cog_mm} mm given without the tool's mass")
        lines.append(f"# {_NO_PAYLOAD}")
    else:
        m = float(fr.tool_mass_kg)
        if not (math.isfinite(m) and m >= 0):
            raise PostError(f"ur: tool mass {fr.tool_mass_kg!r} kg: expected a finite mass >= 0")
        if fr.tool_cog_mm is None or len(fr.tool_cog_mm) != 3 or not all(math.isfinite(c) for c in fr.tool_cog_mm):
            raise PostError(f"ur: tool mass {m:g} kg needs its centre of gravity (three finite mm in the flange "
                            f"frame) for set_payload, got {fr.tool_cog_mm!r}")
        lines.append(f"set_payload({_short(m)}, [{', '.join(_f(c / 1000.0) for c in fr.tool_cog_mm)}])")
    lines.append(f"{WORK} = {_pose_text(fr.T_base_work)}")
    return lines


def emit(program: Program) -> str:
    """The script's text (:mod:`planner.post.ur`: frames, payload, movej/movel, timing)."""
    lines = [f"def {script_name(program.name)}():"]
    lines += [f"  # {c}" for c in program.comments]
    framed = program.frames is not None
    lines += [f"  {ln}" for ln in (_frame_lines(program.frames) if framed else [f"# {_NO_FRAMES}"])]  # type: ignore[arg-type]  # framed: frames is not None
    joint_av: dict = {}          # fj -> the movej's a and v
    for i, m in enumerate(program.moves):
        if isinstance(m, JointMove):
            if len(m.joints_deg) != 6 or not all(map(math.isfinite, m.joints_deg)):
                raise PostError(f"ur: move {i}: needs six finite joint values, got {m.joints_deg}")
            if not m.fj > 0:
                raise PostError(f"ur: move {i}: fj {m.fj} must be positive")
            j = m.joints_deg
            q = fixed_text(_Q % (math.radians(j[0]), math.radians(j[1]), math.radians(j[2]), math.radians(j[3]),
                                 math.radians(j[4]), math.radians(j[5])), LENGTH_DECIMALS)
            av = joint_av.get(m.fj)
            if av is None:           # functions of fj: once per feed
                av = joint_av[m.fj] = (_short(m.fj * NOMINAL_A_RAD_S2 / 100), _short(m.fj * NOMINAL_V_RAD_S / 100))
            lines.append(f"  movej([{q}], a={av[0]}, v={av[1]}{_time(m.duration_s, i)}, r={_blend(m.pl, i)})")
        elif isinstance(m, LinearMove):
            if not m.fl_mm_s > 0:
                raise PostError(f"ur: move {i}: fl {m.fl_mm_s} mm/s must be positive")
            if not all(math.isfinite(c) for c in (*m.xyz_mm, *m.rpy_deg)):
                raise PostError(f"ur: move {i}: needs a finite target, got {m.xyz_mm} mm, {m.rpy_deg} deg")
            xyz = ", ".join(_f(c / 1000.0) for c in m.xyz_mm)
            rv = ", ".join(_f(c, ROTVEC_DECIMALS) for c in rotvec_of_rpy_deg(m.rpy_deg))
            target = f"pose_trans({WORK}, p[{xyz}, {rv}])" if framed else f"p[{xyz}, {rv}]"
            lines.append(f"  movel({target}, a={_short(MOVEL_A_M_S2)}, v={_short(m.fl_mm_s / 1000.0)}"
                         f"{_time(m.duration_s, i)}, r={_blend(m.pl, i)})")
        else:
            raise PostError(f"ur: cannot emit {type(m).__name__}")
    lines.append("end")
    return "\n".join(lines) + "\n"
