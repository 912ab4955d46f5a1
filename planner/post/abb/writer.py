"""The ABB writer: a :class:`planner.post.Program` as one RAPID module, the tool and work object,
the speed and zone data, one named target per move with its confdata, and the moves with their
planned times (the facts and the format: :mod:`planner.post.abb`)."""

from __future__ import annotations

import math
import re

import numpy as np

from .. import Frames, JointMove, LinearMove, PostError, Program, checked_frames, planned_joints
from .._numbers import fixed, fixed_text, numbered, quat_of_rpy_deg, shortest
from .config import confdata, wrist_singular
from .syntax import NO_EXTAX, RAPID_NAME_CHARS, RAPID_RESERVED_WORDS, rapid_name

#: the tool load written when the job gives none: a stated nominal, kg (package docstring)
DEFAULT_TOOL_MASS_KG = 1.0
#: decimals of the frames' quaternions (12: ~1e-12 rad) and of mm (6: 1e-6 mm)
_QUAT_DECIMALS, _MM_DECIMALS = 12, 6
#: decimals of a move's time ``\T`` (s): round-off <= 5e-7 s, inside ``Abb.DURATION_TOL_S`` = 1e-6 s
_DURATION_DECIMALS = 6
#: a jointtarget's six axes, ``fixed(v, 6)`` each once :func:`fixed_text` (6 decimals) has passed
_JOINTS = ",".join(["%.6f"] * 6)
#: a robtarget's position (``fixed(v, 6)``) and quaternion (``fixed(v, 12)``), with :func:`fixed_text`
_XYZ, _QUAT = ",".join(["%.6f"] * 3), ",".join(["%.12f"] * 4)
#: the name of the return home's jointtarget (a JointMove with ``only_axes`` and no name)
HOME_TARGET = "jhome"


def _f(x: float, nd: int = 6) -> str:
    return fixed(x, nd)


def _short(x: float) -> str:
    return shortest(x, trim="-")


def _identifier_part(name: str | None) -> str:
    """``name`` as the tail of a RAPID identifier: accents dropped (``ü`` -> ``u``), every run of
    other characters but letters, digits and ``_`` one ``_``, no ``_`` at either end; ``""`` for
    None or a name with nothing left."""
    import unicodedata
    s = unicodedata.normalize("NFKD", str(name or "")).encode("ascii", "ignore").decode("ascii")
    return re.sub(r"[^A-Za-z0-9_]+", "_", s).strip("_")


def target_name(move, k: int) -> str:
    """The RAPID name of move ``k``'s target (k = 1, 2, ... its place in the program), before
    :func:`target_names` makes the names of a module unique: ``jpos<k>`` (a jointtarget, the
    FlexPendant's default name of one) or ``p<k>`` (a robtarget, the pendant's ``p10``), then
    ``_<name>`` with the move's name (:func:`_identifier_part`; a name that starts with the move's
    number, as the paper job's ``1 start``, does not repeat it: ``jpos1_start``), cut to
    :data:`RAPID_NAME_CHARS`; the return home (a JointMove with ``only_axes`` and no name) is
    :data:`HOME_TARGET`."""
    if isinstance(move, JointMove) and move.only_axes is not None and move.name is None:
        return HOME_TARGET
    base = f"{'jpos' if isinstance(move, JointMove) else 'p'}{k}"
    tail = _identifier_part(getattr(move, "name", None))
    if tail == str(k) or tail.startswith(f"{k}_"):
        tail = tail[len(str(k)):].lstrip("_")
    return f"{base}_{tail}"[:RAPID_NAME_CHARS].rstrip("_") if tail else base


def target_names(moves, taken=()) -> list[str]:
    """One RAPID name per move (:func:`target_name`), unique in the module without regard to case
    and none of ``taken`` (the module's other names): the ``jpos<k>`` / ``p<k>`` prefix, which the
    cut never reaches, already differs for every move; a name that still repeats (two return homes,
    the module's own name) gets ``_2``, ``_3``, ... inside the 32 characters, never another move's
    name."""
    bases = [target_name(m, k) for k, m in enumerate(moves, 1)]
    others = {b.lower() for b in bases}
    used = {t.lower() for t in taken} | {w.lower() for w in RAPID_RESERVED_WORDS}
    out = []
    for base in bases:
        s, n = base, 1
        while s.lower() in used or (n > 1 and s.lower() in others):
            n += 1
            s = numbered(base, n, RAPID_NAME_CHARS)
        used.add(s.lower())
        out.append(s)
    return out


def _name_of(prefix: str, x: float) -> str:
    return prefix + _short(x).replace(".", "_")


def _time_arg(i: int, m) -> str:
    """`` \\T:=<s>`` of a move with a planned duration (:data:`_DURATION_DECIMALS` decimals), ``""``
    without one (the move is timed by its speed data, as before)."""
    if m.duration_s is None:
        return ""
    t = float(m.duration_s)
    if not (math.isfinite(t) and t > 0):
        raise PostError(f"abb: move {i}: planned duration {m.duration_s!r} s; \\T needs a time > 0")
    text = _f(t, _DURATION_DECIMALS)
    if not float(text) > 0:
        raise PostError(f"abb: move {i}: planned duration {t!r} s is below the {_DURATION_DECIMALS} decimals \\T "
                        f"is written with")
    return f" \\T:={text}"


def _pose_text(T) -> str:
    """A RAPID pose ``[[x,y,z],[q1,q2,q3,q4]]`` of a (4, 4) transform in metres: mm, and the
    quaternion (w, x, y, z) = (q1, q2, q3, q4) with w >= 0."""
    from kinematics.transforms import matrix_to_quat
    T = np.asarray(T, dtype=float)
    xyz = ",".join(_f(v * 1000.0, _MM_DECIMALS) for v in T[:3, 3])
    q = ",".join(_f(v, _QUAT_DECIMALS) for v in matrix_to_quat(T[:3, :3]))
    return f"[[{xyz}],[{q}]]"


def tool_names(frames: Frames) -> tuple[str, str]:
    """The module's tooldata and wobjdata names for the plan's tool and frame numbers (validated
    by :func:`_checked_frames`)."""
    return f"tool_plan{int(frames.tool_number)}", f"wobj_plan{int(frames.frame_number)}"


def _tool_load(frames: Frames, T_flange_tcp: np.ndarray) -> tuple[float, np.ndarray, bool]:
    """(mass kg, centre of gravity mm in the wrist frame, True if the default was used)."""
    default = frames.tool_mass_kg is None
    mass = DEFAULT_TOOL_MASS_KG if default else frames.tool_mass_kg
    if not (isinstance(mass, (int, float, np.floating)) and math.isfinite(mass) and mass > 0):
        raise PostError(f"abb: frames.tool_mass_kg is {mass!r}: RAPID needs a tool load > 0 kg for a robot-held tool")
    if frames.tool_cog_mm is None:
        cog = np.asarray(T_flange_tcp)[:3, 3] * 1000.0 / 2.0     # the midpoint of flange -> TCP
    else:
        cog = np.asarray(frames.tool_cog_mm, dtype=float)
        if cog.shape != (3,) or not np.all(np.isfinite(cog)):
            raise PostError(f"abb: frames.tool_cog_mm must be three finite numbers (mm), got {frames.tool_cog_mm!r}")
    return float(mass), cog, default


def _checked_frames(program: Program) -> tuple[Frames, bool]:
    """The program's frames (identity when it has none), validated (:func:`checked_frames`)."""
    fr = program.frames
    stated = fr is not None
    if fr is None:
        fr = Frames(T_flange_tcp=np.eye(4), T_base_work=np.eye(4))
    return checked_frames("abb", fr), stated


def _linear_confdata(program: Program, i: int, m: LinearMove) -> tuple[int, int, int, int] | None:
    """The confdata of a linear move's planned joints (None: the move has none, or the
    program no robot); a target at the wrist singularity is refused (package docstring)."""
    q = planned_joints("abb", i, m)
    if q is None or program.robot is None:
        return None
    cf = confdata(program.robot, q)
    if wrist_singular(program.robot, q):
        raise PostError(f"abb: move {i}: MoveL target at the wrist singularity (axis 5 at "
                        f"{float(m.joints_deg[4]):.6f} deg): axes 4 and 6 then turn together and every split of "  # type: ignore[index]  # not None: planned_joints gave q
                        f"their sum has the confdata {list(cf)}, so the controller, not the plan, would choose "
                        f"them; move the target off the singularity or make it a joint move")
    return cf


def emit(program: Program) -> str:
    """The module's text (:mod:`planner.post.abb`: the targets, the frames, the confdata, the timing)."""
    fr, stated = _checked_frames(program)
    tool, wobj = tool_names(fr)
    T_ft = np.asarray(fr.T_flange_tcp, dtype=float)
    mass, cog, default_load = _tool_load(fr, T_ft)
    speeds: dict[str, str] = {}
    zones: dict[str, str] = {}
    module = rapid_name(program.name)
    names = target_names(program.moves, taken=(module, "main", tool, wobj))
    targets = []               # the LOCAL CONST jointtarget / robtarget declarations, one per move
    body = []
    conf = None                # the ConfL state written so far: None, "On" or "Off"
    written = {"On": 0, "Off": 0}   # MoveL with confdata, MoveL without (no planned joints or robot)
    timed = 0                  # moves with a \T (a planned duration)
    fj_names: dict = {}        # fj -> its speeddata's name, fl -> its name (a program repeats a few feeds)
    fl_names: dict = {}
    for i, m in enumerate(program.moves):
        if not isinstance(m, (JointMove, LinearMove)):
            raise PostError(f"abb: cannot emit {type(m).__name__}")
        if not 0 <= m.pl <= 100 or not float(m.pl).is_integer():
            raise PostError(f"abb: move {i}: pl {m.pl} is not an integer in 0..100")
        zone = "fine"
        if m.pl > 0:
            zone = f"zpl{int(m.pl)}"
            if zone not in zones:          # a function of the name: the first move that uses it writes it
                p = int(m.pl)
                zones[zone] = (f"[FALSE, {p}, {_short(p * 3 / 2)}, {_short(p * 3 / 2)}, {_short(p * 3 / 20)}, "
                               f"{_short(p * 3 / 2)}, {_short(p * 3 / 20)}]")
        if isinstance(m, JointMove):
            if len(m.joints_deg) != 6 or not all(map(math.isfinite, m.joints_deg)):
                raise PostError(f"abb: move {i}: needs six finite joint values, got {m.joints_deg}")
            if not m.fj > 0:
                raise PostError(f"abb: move {i}: fj {m.fj} must be positive")
            sp = fj_names.get(m.fj)
            if sp is None:                 # the speed's name and data are functions of fj (shortest digits)
                sp = fj_names[m.fj] = _name_of("vfj", m.fj)
                speeds[sp] = f"[{_short(50 * m.fj)}, {_short(5 * m.fj)}, 5000, 1000]"
            j = fixed_text(_JOINTS % tuple(float(v) for v in m.joints_deg), 6)
            t = _time_arg(i, m)
            timed += bool(t)
            targets.append(f"LOCAL CONST jointtarget {names[i]} := [[{j}],{NO_EXTAX}];")
            body.append(f"MoveAbsJ {names[i]}, {sp}{t}, {zone}, {tool};")
        else:
            if not m.fl_mm_s > 0:
                raise PostError(f"abb: move {i}: fl {m.fl_mm_s} mm/s must be positive")
            cf = _linear_confdata(program, i, m)
            state = "Off" if cf is None else "On"
            cf = (0, 0, 0, 0) if cf is None else cf
            written[state] += 1
            if conf != state:
                body.append(f"ConfL \\{state};")
                conf = state
            sp = fl_names.get(m.fl_mm_s)
            if sp is None:
                sp = fl_names[m.fl_mm_s] = _name_of("vfl", m.fl_mm_s)
                speeds[sp] = f"[{_short(m.fl_mm_s)}, 500, 5000, 1000]"
            xyz = fixed_text(_XYZ % tuple(float(v) for v in m.xyz_mm), 6)
            q = fixed_text(_QUAT % tuple(float(v) for v in quat_of_rpy_deg(m.rpy_deg)), 12)
            cft = ",".join(str(int(c)) for c in cf)
            t = _time_arg(i, m)
            timed += bool(t)
            targets.append(f"LOCAL CONST robtarget {names[i]} := [[{xyz}],[{q}],[{cft}],{NO_EXTAX}];")
            body.append(f"MoveL {names[i]}, {sp}{t}, {zone}, {tool} \\WObj:={wobj};")
    cog_text = ",".join(_f(v, _MM_DECIMALS) for v in cog)
    lines = [f"MODULE {module}"]
    lines += [f"    ! {c}" for c in program.comments]
    if stated:
        lines.append(f"    ! {tool}: the plan's tool (flange -> TCP); {wobj}: its work frame, as a user frame "
                     "in the world frame, which must be the robot base frame")
    else:
        lines.append(f"    ! the plan states no tool and work frame: {tool} is the flange, {wobj} the base frame")
    if default_load:
        lines.append(f"    ! {tool} load: {_short(mass)} kg at [{cog_text}] mm, a nominal (the job gives none): "
                     "identify the tool's load and enter it")
    else:
        lines.append(f"    ! {tool} load: {_short(mass)} kg at [{cog_text}] mm, from the job")
    lines.append(f"    LOCAL PERS tooldata {tool} := [TRUE, {_pose_text(T_ft)}, "
                 f"[{_short(mass)}, [{cog_text}], [1,0,0,0], 0, 0, 0]];")
    lines.append(f"    LOCAL PERS wobjdata {wobj} := [FALSE, TRUE, \"\", {_pose_text(fr.T_base_work)}, "
                 "[[0,0,0],[1,0,0,0]]];")
    lines += [f"    CONST speeddata {k} := {v};" for k, v in speeds.items()]
    lines += [f"    CONST zonedata {k} := {v};" for k, v in zones.items()]
    if written["On"]:
        lines.append("    ! MoveL confdata [cf1,cf4,cf6,cfx] from the planned joints, ConfL \\On: the robot "
                     "reaches each target only in the planned configuration or stops with an error")
    if written["Off"]:
        lines.append(f"    ! {written['Off']} MoveL without planned joints: confdata [0,0,0,0] under ConfL \\Off, "
                     "the controller picks the configuration closest to the current one")
    if timed:
        lines.append(f"    ! {timed} of {len(program.moves)} moves carry \\T:=<s>, the planned duration of the move "
                     "(the plan's trajectory): it replaces the speed data's speeds; run at 100 % speed override "
                     "(the override and VelSet scale it)")
    lines += [f"    {d}" for d in targets]
    lines.append("    PROC main()")
    lines += [f"        {b}" for b in body]
    lines += ["    ENDPROC", "ENDMODULE"]
    return "\n".join(lines) + "\n"
