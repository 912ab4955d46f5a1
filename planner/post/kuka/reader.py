"""The KUKA reader: a KRL module's ``.src`` and ``.dat`` back into moves, frames and motion
parameters, strictly, every error naming its line (the facts and the format:
:mod:`planner.post.kuka`)."""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import numpy as np

from .. import Frames, JointMove, LinearMove, PostError, Program
from .._numbers import transform_of_mm_deg
from .motion import MOTION_REL_TOL, ORI_TYPES, motion_params

_NUM = r"-?\d+\.\d+"
_DEF = re.compile(r"^DEF [A-Za-z_][A-Za-z0-9_]*\(\)$")
_VEL_AXIS = re.compile(r"^\$VEL_AXIS\[([1-6])\] = (\d+)$")
_CPTP = re.compile(r"^\$APO\.CPTP = (\d+)$")
_VEL_CP = re.compile(r"^\$VEL\.CP = (\d+\.\d+)$")
_CDIS = re.compile(r"^\$APO\.CDIS = (\d+)\.0$")
_E6AXIS_BODY = ", ".join(f"A{a} ({_NUM})" for a in range(1, 7))
_E6POS_BODY = ", ".join(f"{k} ({_NUM})" for k in "XYZABC") + r"(?:, S (\d+), T (\d+))?"
_E6AXIS = re.compile(r"^\{" + _E6AXIS_BODY + r"\}$")              # a .dat declaration's aggregate
_E6POS = re.compile(r"^\{" + _E6POS_BODY + r"\}$")
_PTP = re.compile(r"^PTP \{E6AXIS: " + _E6AXIS_BODY + r"\}( C_PTP)?$")   # inline targets
_LIN = re.compile(r"^LIN \{E6POS: " + _E6POS_BODY + r"\}( C_DIS)?$")
_NAMED = re.compile(r"^(PTP|LIN) ([A-Za-z_][A-Za-z0-9_]*)( C_PTP| C_DIS)?$")
_FRAME_VAR = re.compile(r"^\$(TOOL|BASE) = \{" + ", ".join(f"{k} ({_NUM})" for k in "XYZABC") + r"\}$")
_LOAD_M = re.compile(r"^\$LOAD\.M = (\d+\.\d+)$")
_LOAD_CM = re.compile(r"^\$LOAD\.CM = \{" + ", ".join(f"{k} ({_NUM})" for k in "XYZ")
                      + r", A 0\.0, B 0\.0, C 0\.0\}$")
_NUMBERS = re.compile(r"^; job tool_number (\d+), frame_number (\d+): \$TOOL/\$BASE are assigned below, "
                      r"TOOL_DATA/BASE_DATA are not used$")
_FRAME_WHAT = {"numbers": "tool/frame number comment", "TOOL": "$TOOL", "BASE": "$BASE",
               "LOAD.M": "$LOAD.M", "LOAD.CM": "$LOAD.CM"}
_ORI_TYPE = re.compile(r"^\$ORI_TYPE = (#[A-Z]+)$")
_MOTION_REAL = re.compile(r"^\$(VEL\.ORI1|VEL\.ORI2|ACC\.CP|ACC\.ORI1|ACC\.ORI2) = (\d+(?:\.\d+)?)$")
_ACC_AXIS = re.compile(r"^\$ACC_AXIS\[([1-6])\] = (\d+)$")
_DEFDAT = re.compile(r"^DEFDAT ([A-Za-z_][A-Za-z0-9_]*)$")
_DECL = re.compile(r"^DECL (E6AXIS|E6POS) ([A-Za-z_][A-Za-z0-9_]*) ?= ?(\{.*\})$")


def kuka_frame_matrix(x_mm: float, y_mm: float, z_mm: float, a_deg: float, b_deg: float, c_deg: float) -> np.ndarray:
    """The (4, 4) transform (metres) of a KRL ``FRAME {X, Y, Z, A, B, C}`` (mm, degrees):
    ``Trans(X, Y, Z) Rz(A) Ry(B) Rx(C)``."""
    return transform_of_mm_deg((x_mm, y_mm, z_mm), (c_deg, b_deg, a_deg))


@dataclass(frozen=True)
class _Ref:
    """A motion that names its target (``PTP XP1``): resolved from the ``.dat`` by :func:`parse`."""

    line: int
    kind: str              # "PTP" | "LIN"
    name: str
    speed: float           # $VEL_AXIS percent (PTP) or $VEL.CP m/s (LIN)
    pl: int


@dataclass
class _Read:
    """What :func:`_read` found: the moves, and the frame and motion parameter lines with
    their line numbers."""

    name: str              # the DEF's
    moves: list            # JointMove / LinearMove (inline targets) and _Ref (named ones)
    frames: dict           # key -> (line number, values)
    motion: dict           # "ORI_TYPE", "VEL.ORI1", ..., "ACC_AXIS[i]" -> (line number, value)
    first_motion: int | None
    end_line: int


@functools.lru_cache(maxsize=1)
def _read(text: str) -> _Read:
    """Every line, strictly (:meth:`parse`); frame lines only before the first motion, once each.
    The last text's reading is kept (the same text is read three times in a row: the motion
    parameters' check, the moves and the frames); its callers only read it."""
    moves: list[JointMove | LinearMove | _Ref] = []
    frames: dict = {}
    motion: dict = {}
    name = ""
    started = ended = False
    first_motion = None
    end_line = 0
    vel_axis: dict[int, int] = {}
    ptp_speeds: set[int | None] | None = None     # {$VEL_AXIS[1..6]} as the next PTP sees them (None: to compute)
    cptp = vel_cp = cdis = None

    def stated(store: dict, key: str, what: str, kind: str, n: int, value) -> None:
        """One statement of the init (a frame, the load, a motion parameter): before the first
        motion, and once."""
        if first_motion is not None:
            raise PostError(f"kuka line {n}: {what} after the first motion (line {first_motion}): "
                            f"the program states its {kind} in the init, before it moves")
        if key in store:
            raise PostError(f"kuka line {n}: {what} stated twice (first on line {store[key][0]})")
        store[key] = (n, value)

    def frame(key: str, n: int, values) -> None:
        stated(frames, key, _FRAME_WHAT[key], "frames", n, values)

    def motion_param(key: str, n: int, value) -> None:
        stated(motion, key, f"${key}", "motion parameters", n, value)

    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if started and not ended and (m := _NUMBERS.match(line)):
            frame("numbers", n, (int(m.group(1)), int(m.group(2))))
            continue
        if not line or line.startswith(";"):
            continue
        if ended:
            raise PostError(f"kuka line {n}: text after END: {line!r}")
        if not started:
            if not _DEF.match(line):
                raise PostError(f"kuka line {n}: expected DEF <name>() first, got {line!r}")
            name = line[4:-2]
            started = True
            continue
        if line == "END":
            ended = True
            end_line = n
            continue
        if line[:4] not in ("PTP ", "LIN "):     # an init statement (none starts so)
            if m := _VEL_AXIS.match(line):
                vel_axis[int(m.group(1))] = int(m.group(2))
                ptp_speeds = None
            elif m := _CPTP.match(line):
                cptp = int(m.group(1))
            elif m := _VEL_CP.match(line):
                vel_cp = float(m.group(1))
            elif m := _CDIS.match(line):
                cdis = int(m.group(1))
            elif m := _FRAME_VAR.match(line):
                frame(m.group(1), n, tuple(map(float, m.groups()[1:])))
            elif m := _LOAD_M.match(line):
                frame("LOAD.M", n, float(m.group(1)))
            elif m := _LOAD_CM.match(line):
                frame("LOAD.CM", n, tuple(map(float, m.groups())))
            elif m := _ORI_TYPE.match(line):
                if m.group(1) not in ORI_TYPES:
                    raise PostError(f"kuka line {n}: $ORI_TYPE {m.group(1)} is not one of {', '.join(ORI_TYPES)}")
                motion_param("ORI_TYPE", n, m.group(1))
            elif m := _MOTION_REAL.match(line):
                v = float(m.group(2))
                if not v > 0:
                    raise PostError(f"kuka line {n}: ${m.group(1)} {m.group(2)} must be > 0")
                motion_param(m.group(1), n, v)
            elif m := _ACC_AXIS.match(line):
                pct = int(m.group(2))
                if not 1 <= pct <= 100:
                    raise PostError(f"kuka line {n}: $ACC_AXIS[{m.group(1)}] = {pct} is not an INT percent 1..100")
                motion_param(f"ACC_AXIS[{m.group(1)}]", n, pct)
            else:
                raise PostError(f"kuka line {n}: not a DEF/$TOOL/$BASE/$LOAD/$ORI_TYPE/$VEL/$ACC/$ACC_AXIS/$VEL_AXIS/"
                                f"$APO/PTP/LIN/END line: {line!r}")
            continue
        if (m := _PTP.match(line)) or (m := _LIN.match(line)) or (m := _NAMED.match(line)):
            kind = line[:3]
            pl: int
            tail = m.group(m.re.groups)                      # " C_PTP" / " C_DIS" / None, the last group
            if tail is not None and tail != (" C_PTP" if kind == "PTP" else " C_DIS"):
                raise PostError(f"kuka line {n}: {kind} with{tail}: the program approximates a PTP with C_PTP "
                                "and a LIN with C_DIS")
            if kind == "PTP":
                if ptp_speeds is None:
                    ptp_speeds = {vel_axis.get(a) for a in range(1, 7)}
                speeds = set(ptp_speeds)
                if len(speeds) != 1 or None in speeds:
                    raise PostError(f"kuka line {n}: PTP with $VEL_AXIS[1..6] not all set to one value: {vel_axis}")
                if tail and cptp is None:
                    raise PostError(f"kuka line {n}: C_PTP before any $APO.CPTP")
                speed, pl = float(speeds.pop()), cptp if tail else 0  # type: ignore[arg-type, assignment]  # None refused above: mypy cannot narrow a set's items or cptp by tail
            else:
                if vel_cp is None:
                    raise PostError(f"kuka line {n}: LIN before any $VEL.CP")
                if tail and cdis is None:
                    raise PostError(f"kuka line {n}: C_DIS before any $APO.CDIS")
                speed, pl = vel_cp, cdis if tail else 0  # type: ignore[assignment]  # cdis is not None when tail (refused above)
            if m.re is _NAMED:
                moves.append(_Ref(n, kind, m.group(2), speed, pl))
            elif kind == "PTP":
                moves.append(JointMove(tuple(map(float, m.groups()[:6])), speed, pl))
            else:
                moves.append(_linear(m, f"kuka line {n}", speed, pl))
            first_motion = first_motion or n
        else:
            raise PostError(f"kuka line {n}: not a DEF/$TOOL/$BASE/$LOAD/$ORI_TYPE/$VEL/$ACC/$ACC_AXIS/$VEL_AXIS/"
                            f"$APO/PTP/LIN/END line: {line!r}")
    if not ended:
        raise PostError("kuka: the program does not end with END")
    if ("LOAD.M" in frames) != ("LOAD.CM" in frames):
        have, miss = ("LOAD.M", "LOAD.CM") if "LOAD.M" in frames else ("LOAD.CM", "LOAD.M")
        raise PostError(f"kuka line {frames[have][0]}: {_FRAME_WHAT[have]} without "
                        f"{_FRAME_WHAT[miss]}")
    return _Read(name, moves, frames, motion, first_motion, end_line)


def _linear(m: re.Match, where: str, vel_cp: float, pl: int) -> LinearMove:
    """The LinearMove of an E6POS match (X, Y, Z, A, B, C, S, T groups first) at ``where``."""
    x, y, z, a, b, c = (float(v) for v in m.groups()[:6])
    config = None
    if m.group(7) is not None:
        config = (int(m.group(7)), int(m.group(8)))
        if config[0] > 7 or config[1] > 63:
            raise PostError(f"{where}: S {config[0]}, T {config[1]}: Status is 3 bits (0..7) and "
                            "Turn 6 bits (0..63)")
    return LinearMove((x, y, z), (c, b, a), vel_cp * 1000.0, pl, config=config)


def parse_data(data: str) -> tuple[str, dict]:
    """The ``.dat``, strictly: ``(its DEFDAT name, {NAME (upper case): (line, type, aggregate
    text)})``; a name declared twice (KRL names are case-insensitive) or any other line is a
    :class:`PostError` with the line number."""
    name: str | None
    decls: dict[str, tuple[int, str, str]]
    name, decls, ended = None, {}, False
    for n, raw in enumerate(data.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if ended:
            raise PostError(f"kuka .dat line {n}: text after ENDDAT: {line!r}")
        if name is None:
            if not (m := _DEFDAT.match(line)):
                raise PostError(f"kuka .dat line {n}: expected DEFDAT <name> first, got {line!r}")
            name = m.group(1)
        elif line == "ENDDAT":
            ended = True
        elif m := _DECL.match(line):
            key = m.group(2).upper()
            if key in decls:
                raise PostError(f"kuka .dat line {n}: {m.group(2)} declared twice (first on line {decls[key][0]})")
            decls[key] = (n, m.group(1), m.group(3))
        else:
            raise PostError(f"kuka .dat line {n}: not a DECL E6AXIS/E6POS line: {line!r}")
    if not ended:
        raise PostError("kuka .dat: the data list does not end with ENDDAT")
    return name, decls  # type: ignore[return-value]  # a str: ENDDAT is read only after DEFDAT set the name


def parse(text: str, data: str | None = None) -> list:
    """The moves of the ``.src`` ``text``, their named targets resolved from the ``.dat``
    ``data`` (:func:`parse_data`; its DEFDAT name must be the DEF's). A target written inline
    (``PTP {E6AXIS: ..}``, ``LIN {E6POS: ..}``) needs no ``.dat``; a named one without it, or
    not declared in it, or declared with the other type, is a :class:`PostError` naming the line."""
    r = _read(text)
    decls = None
    if data is not None:
        dat_name, decls = parse_data(data)
        if dat_name.upper() != r.name.upper():
            raise PostError(f"kuka .dat: DEFDAT {dat_name} does not belong to DEF {r.name}() (the names must match)")
    moves = []
    for mv in r.moves:
        if not isinstance(mv, _Ref):
            moves.append(mv)
            continue
        if decls is None:
            raise PostError(f"kuka line {mv.line}: {mv.kind} {mv.name} names a target of the program's .dat, "
                            "which was not given")
        if mv.name.upper() not in decls:
            raise PostError(f"kuka line {mv.line}: {mv.kind} {mv.name}: no DECL of {mv.name} in the .dat")
        dn, typ, agg = decls[mv.name.upper()]
        want = "E6AXIS" if mv.kind == "PTP" else "E6POS"
        if typ != want:
            raise PostError(f"kuka line {mv.line}: {mv.kind} {mv.name}: the .dat declares it {typ} (line {dn}), "
                            f"the plan's {mv.kind} targets are {want}")
        if mv.kind == "PTP":
            if not (m := _E6AXIS.match(agg)):
                raise PostError(f"kuka .dat line {dn}: not an E6AXIS aggregate the planner writes: {agg!r}")
            moves.append(JointMove(tuple(map(float, m.groups())), mv.speed, mv.pl))
        else:
            if not (m := _E6POS.match(agg)):
                raise PostError(f"kuka .dat line {dn}: not an E6POS aggregate the planner writes: {agg!r}")
            moves.append(_linear(m, f"kuka .dat line {dn}", mv.speed, mv.pl))
    return moves


def parse_motion_params(text: str) -> dict:
    """The motion parameters the program's init states (package docstring, "Motion
    parameters"), strictly read: ``{"ORI_TYPE": "#VAR", "VEL.ORI1": 200.0, ...,
    "ACC_AXIS[1]": 100, ...}``, only the keys the text has (empty for a hand-made program)."""
    return {k: v for k, (_, v) in _read(text).motion.items()}


def check_motion_params(text: str, program: Program) -> None:
    """The read-back of the motion parameters: when ``program`` has a robot with a
    ``[cartesian]`` table, the text must state every one of :func:`motion_params` before its
    first motion, with the plan's value (REALs to ``MOTION_REL_TOL`` relative, ``$ORI_TYPE``
    and ``$ACC_AXIS`` exactly); a missing or different one is a :class:`PostError` naming
    the line of the first motion (or of ``END``), or the line that states it. Without such
    a robot there is nothing to check."""
    want = motion_params(program.robot)
    if want is None:
        return
    r = _read(text)
    missing = [f"${k}" for k in want if k not in r.motion]
    if missing:
        at = r.first_motion if r.first_motion is not None else r.end_line
        where = "the first motion" if r.first_motion is not None else "END"
        raise PostError(f"kuka line {at}: {where} with no {', '.join(missing)} before it: without BAS(#INITMOV) "
                        "the controller would keep the previous program's values; the program must state "
                        "the plan's motion parameters in the init")
    for k, w in want.items():
        n, got = r.motion[k]
        if k == "ORI_TYPE":
            if got != w:
                raise PostError(f"kuka line {n}: $ORI_TYPE = {got}: the plan interpolates the orientation from the "
                                f"start's to the target's ({w}); #CONSTANT keeps the start's, #JOINT moves the "
                                "wrist axes")
        elif isinstance(w, int):
            if got != w:
                raise PostError(f"kuka line {n}: ${k} = {got}, the plan's is {w}")
        elif abs(got - w) > MOTION_REL_TOL * abs(w):
            raise PostError(f"kuka line {n}: ${k} = {got:g}, the plan's is {w:g} (robot file [cartesian])")


def parse_frames(text: str) -> Frames:
    """The tool and work frame the program's init states (package docstring), strictly: a
    program without ``$TOOL`` or ``$BASE`` before its first motion is a :class:`PostError`
    naming the line of that motion (or of ``END``)."""
    r = _read(text)
    missing = [_FRAME_WHAT[k] for k in ("TOOL", "BASE") if k not in r.frames]
    if missing:
        at = r.first_motion if r.first_motion is not None else r.end_line
        where = "the first motion" if r.first_motion is not None else "END"
        raise PostError(f"kuka line {at}: {where} with no {' and no '.join(missing)} before it: the program "
                        "must state its tool and base in the init")
    tool_no, frame_no = r.frames.get("numbers", (0, (1, 1)))[1]
    mass = r.frames["LOAD.M"][1] if "LOAD.M" in r.frames else None
    cog = r.frames["LOAD.CM"][1] if "LOAD.CM" in r.frames else None
    return Frames(T_flange_tcp=kuka_frame_matrix(*r.frames["TOOL"][1]),
                  T_base_work=kuka_frame_matrix(*r.frames["BASE"][1]),
                  tool_number=tool_no, frame_number=frame_no, tool_mass_kg=mass, tool_cog_mm=cog)
