"""The KUKA writer: a :class:`planner.post.Program` as a KRL module, the ``.src`` (init, frames,
motion parameters, motions) and the ``.dat`` (the targets, with Status and Turn); the names, the
numbers and the frames as KRL writes them (the facts and the format: :mod:`planner.post.kuka`)."""

from __future__ import annotations

import math

import numpy as np

from .. import Frames, JointMove, LinearMove, PostError, Program, checked_frames, planned_joints
from .._numbers import fixed, fixed_text, identifier, name_part, shortest
from .config import status_turn
from .motion import MOTION_DIGITS, MOTION_REALS, motion_params

#: the longest KRL identifier (DEF, DEFDAT and data names)
KRL_NAME_CHARS = 24
#: decimals of the frames' mm and degrees (5e-10 mm, 9e-12 rad: inside 1e-6 mm / 1e-9 rad)
FRAME_DECIMALS = 9
#: below this cos(B) (B within 1e-12 rad of +-90 deg, gimbal lock) A takes the whole turn about z
#: and C = 0; the angles are then exact to this many rad (the threshold of ``matrix_to_rpy``)
GIMBAL_COS_B = 1e-12


#: an E6AXIS's six axes, ``fixed(v, 6)`` each once :func:`fixed_text` (6 decimals) has passed
_E6AXIS = ", ".join(f"A{a} %.6f" for a in range(1, 7))


def _f(x: float) -> str:
    return fixed(x, 6)


def _f9(x: float) -> str:
    return fixed(x, FRAME_DECIMALS)


def _short(x: float) -> str:
    return shortest(x, trim="0")


def krl_name(name: str) -> str:
    """A KRL identifier (letters, digits, _; not starting with a digit; at most 24 characters)."""
    return identifier(name, KRL_NAME_CHARS, letter_first=False)


def _int_percent(x: float, what: str, i: int) -> int:
    if not float(x).is_integer() or not 1 <= x <= 100:
        raise PostError(f"kuka: move {i}: {what} {x:g} is not an integer percent 1..100 (KRL INT)")
    return int(x)


def matrix_to_kuka_abc(R) -> tuple[float, float, float]:
    r"""KUKA's A, B, C (degrees) of a rotation ``R`` (3, 3): the Z-Y'-X'' angles of
    :math:`R = R_z(A)\, R_y(B)\, R_x(C)`, i.e. the yaw, pitch and roll of
    :func:`kinematics.transforms.matrix_to_rpy` (every angle an atan2: exact to rounding next to
    B = +-90 deg; at gimbal lock, ``cos B < GIMBAL_COS_B``, A takes the whole turn and C = 0).

    References: RoboDK/RoboDK-API ``Python/robodk/robomath.py`` ``KUKA_2_Pose`` (the matrix).
    """
    from kinematics.transforms import matrix_to_rpy
    c, b, a = np.degrees(matrix_to_rpy(np.asarray(R, dtype=float)))
    return float(a), float(min(max(b, -90.0), 90.0)), float(c)      # degrees(pi/2) can exceed 90 by rounding


def krl_frame(T) -> str:
    """``{X .., Y .., Z .., A .., B .., C ..}`` of a (4, 4) transform in metres (mm, degrees, 9 decimals)."""
    T = np.asarray(T, dtype=float)
    vals = [*(T[:3, 3] * 1000.0), *matrix_to_kuka_abc(T[:3, :3])]
    return "{" + ", ".join(f"{k} {_f9(v)}" for k, v in zip("XYZABC", vals)) + "}"


def _motion_real(x: float) -> str:
    """A motion parameter's REAL: ``MOTION_DIGITS`` significant digits, shortest form (``200.0``)."""
    return _short(float(f"{float(x):.{MOTION_DIGITS}g}"))


def _motion_lines(params: dict | None) -> list[str]:
    """The init's lines stating ``params`` (:func:`motion_params`); none for None."""
    if params is None:
        return []
    return (["; motion parameters of the plan (robot file [cartesian]); BAS(#INITMOV) is not called",
             f"$ORI_TYPE = {params['ORI_TYPE']}"]
            + [f"${k} = {_motion_real(params[k])}" for k in MOTION_REALS]
            + [f"$ACC_AXIS[{a}] = {params[f'ACC_AXIS[{a}]']}" for a in range(1, 7)])


def _frame_lines(fr: Frames) -> list[str]:
    """The init's lines stating ``fr`` (package docstring); invalid frames are a PostError."""
    checked_frames("kuka", fr)
    lines = [f"; job tool_number {fr.tool_number}, frame_number {fr.frame_number}: "
             "$TOOL/$BASE are assigned below, TOOL_DATA/BASE_DATA are not used",
             f"$TOOL = {krl_frame(fr.T_flange_tcp)}",
             f"$BASE = {krl_frame(fr.T_base_work)}"]
    if fr.tool_mass_kg is not None:
        m = float(fr.tool_mass_kg)
        if not math.isfinite(m) or m < 0:
            raise PostError(f"kuka: frames.tool_mass_kg {fr.tool_mass_kg!r} is not a finite mass >= 0 kg")
        if fr.tool_cog_mm is None:
            raise PostError(f"kuka: frames.tool_mass_kg {m:g} kg without tool_cog_mm: $LOAD.CM needs the "
                            "tool's centre of mass (flange frame, mm)")
        cog = [float(v) for v in fr.tool_cog_mm]
        if len(cog) != 3 or not all(math.isfinite(v) for v in cog):
            raise PostError(f"kuka: frames.tool_cog_mm {fr.tool_cog_mm!r} is not three finite mm values")
        lines += [f"$LOAD.M = {_f9(m)}",
                  "$LOAD.CM = {" + ", ".join(f"{k} {_f9(v)}" for k, v in zip("XYZ", cog))
                  + ", A 0.0, B 0.0, C 0.0}"]
    return lines


def target_names(moves) -> list[str]:
    """The ``.dat`` name of each move's target: ``XP<k>`` (k = 1, 2, ... the move's place, as
    KUKA's inline forms name points ``XP1``), ``XP<k>_<NAME>`` when the move has a name (the
    waypoint's, as a KRL identifier, upper case, without a leading ``<k>_`` it already has), at
    most 24 characters. Unique without a
    counter: the ``XP<k>`` prefix (never cut) differs for every move, case-insensitively too."""
    out = []
    for k, m in enumerate(moves, 1):
        base = f"XP{k}"
        nm = name_part(getattr(m, "name", None)).upper()
        nm = nm.removeprefix(f"{k}_")       # "1 start" at move 1: XP1_START (as the ABB names), not XP1_1_START
        out.append(f"{base}_{nm}"[:KRL_NAME_CHARS] if nm else base)
    return out


def _status_turn_of(program: Program, i: int, m: LinearMove, start) -> tuple[int, int] | None:
    """S and T of a linear move's planned joints (None: the move has none, or the program no
    robot); a LIN whose S differs from its start's (``start``: the previous move's joints in
    degrees, None when unknown) is refused (package docstring: the controller keeps S on a LIN)."""
    q = planned_joints("kuka", i, m)
    if q is None or program.robot is None:
        return None
    st = status_turn(program.robot, q)
    if start is not None:
        s0 = status_turn(program.robot, np.radians(np.asarray(start, dtype=float)))[0]
        if s0 != st[0]:
            raise PostError(f"kuka: move {i}: LIN from Status S {s0} to a target with S {st[0]}: the controller "
                            "keeps the start's Status along a LIN, so it would not arrive in the planned "
                            "configuration (the line crosses a singularity); make it a joint move")
    return st


def emit(program: Program) -> str:
    """The ``.src``: the init and the motions, each naming its target in the ``.dat``
    (:func:`emit_data`). Unchecked: :meth:`planner.post.kuka.Kuka.emit` reads its motion
    parameters back."""
    name = krl_name(program.name)
    names = target_names(program.moves)
    lines = [f"DEF {name}()"]
    lines += [f"; {c}" for c in program.comments]
    if program.frames is not None:
        lines += _frame_lines(program.frames)
    lines += _motion_lines(motion_params(program.robot))
    vel_axis = cptp = vel_cp = cdis = None
    start: tuple[float, ...] | None = None   # the joints (deg) the controller is at before move i, when known
    for i, m in enumerate(program.moves):
        if isinstance(m, JointMove):
            if len(m.joints_deg) != 6 or not all(map(math.isfinite, m.joints_deg)):
                raise PostError(f"kuka: move {i}: needs six finite joint values, got {m.joints_deg}")
            fj = _int_percent(m.fj, "fj", i)
            if not 0 <= m.pl <= 100:
                raise PostError(f"kuka: move {i}: pl {m.pl} outside 0..100")
            if fj != vel_axis:
                lines += [f"$VEL_AXIS[{a}] = {fj}" for a in range(1, 7)]
                vel_axis = fj
            if m.pl > 0:
                pl = _int_percent(m.pl, "pl", i)
                if pl != cptp:
                    lines.append(f"$APO.CPTP = {pl}")
                    cptp = pl
            lines.append(f"PTP {names[i]}" + (" C_PTP" if m.pl > 0 else ""))
            start = m.joints_deg if m.only_axes is None else None
        elif isinstance(m, LinearMove):
            if not 0 < m.fl_mm_s:
                raise PostError(f"kuka: move {i}: fl {m.fl_mm_s} mm/s must be positive")
            if not 0 <= m.pl <= 100:
                raise PostError(f"kuka: move {i}: pl {m.pl} outside 0..100")
            v = _short(m.fl_mm_s / 1000.0)
            if v != vel_cp:
                lines.append(f"$VEL.CP = {v}")
                vel_cp = v
            if m.pl > 0 and m.pl != cdis:
                lines.append(f"$APO.CDIS = {m.pl}.0")
                cdis = m.pl
            _status_turn_of(program, i, m, start)       # refuses a LIN that changes S
            lines.append(f"LIN {names[i]}" + (" C_DIS" if m.pl > 0 else ""))
            start = m.joints_deg
        else:
            raise PostError(f"kuka: cannot emit {type(m).__name__}")
    lines.append("END")
    return "\n".join(lines) + "\n"


def emit_data(program: Program) -> str:
    """The ``.dat``: ``DEFDAT <name>``, one declaration per move's target (package docstring,
    "Files"), ``ENDDAT``."""
    name = krl_name(program.name)
    names = target_names(program.moves)
    lines = [f"DEFDAT {name}", f"; the targets of {name}.src, one per move, written by sixr-planner"]
    for i, m in enumerate(program.moves):
        if isinstance(m, JointMove):
            if len(m.joints_deg) != 6 or not all(map(math.isfinite, m.joints_deg)):
                raise PostError(f"kuka: move {i}: needs six finite joint values, got {m.joints_deg}")
            j = m.joints_deg
            axes = fixed_text(_E6AXIS % (float(j[0]), float(j[1]), float(j[2]), float(j[3]), float(j[4]), float(j[5])),
                              6)
            lines.append(f"DECL E6AXIS {names[i]}={{{axes}}}")
        elif isinstance(m, LinearMove):
            vals = [*m.xyz_mm, *m.rpy_deg]
            if len(vals) != 6 or not all(math.isfinite(float(v)) for v in vals):
                raise PostError(f"kuka: move {i}: needs a finite target, got {m.xyz_mm} mm, {m.rpy_deg} deg")
            # S and T of the planned joints; a LIN that changes S is refused by the .src (:func:`emit`)
            q = planned_joints("kuka", i, m)
            st = None if q is None or program.robot is None else status_turn(program.robot, q)
            (x, y, z), (roll, pitch, yaw) = m.xyz_mm, m.rpy_deg
            status = "" if st is None else f", S {st[0]}, T {st[1]}"
            lines.append(f"DECL E6POS {names[i]}={{X {_f(x)}, Y {_f(y)}, Z {_f(z)}, A {_f(yaw)}, B {_f(pitch)}, "
                         f"C {_f(roll)}{status}}}")
            start = m.joints_deg
        else:
            raise PostError(f"kuka: cannot emit {type(m).__name__}")
    lines.append("ENDDAT")
    return "\n".join(lines) + "\n"
