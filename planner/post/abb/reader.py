"""The ABB reader: a RAPID module back into moves and frames, strictly: every declaration, target,
speed, zone, ConfL and move checked as the writer writes it, every error naming its line (the
facts and the format: :mod:`planner.post.abb`)."""

from __future__ import annotations

import dataclasses
import functools
import math
import re

import numpy as np

from .. import Frames, JointMove, LinearMove, PostError
from .._numbers import rpy_deg_of_matrix
from .syntax import NO_EXTAX, RAPID_RESERVED_WORDS

_NUM = r"-?\d+(?:\.\d+)?"
_NAME = r"[A-Za-z][A-Za-z0-9_]*"
_MODULE = re.compile(r"^MODULE [A-Za-z][A-Za-z0-9_]*$")
_SPEED = re.compile(rf"^CONST speeddata (v[A-Za-z0-9_]+) := \[({_NUM}), ({_NUM}), 5000, 1000\];$")
_ZONE = re.compile(rf"^CONST zonedata (zpl\d+) := \[FALSE, (\d+), ({_NUM}), ({_NUM}), ({_NUM}), ({_NUM}), ({_NUM})\];$")
# the speed data, then the optional \T:=<s> (the manual's ``v500 \T:=5,``; also with a comma first,
# ``v10, \T:=...``, as the ROS-Industrial driver writes it), the zone, the tool, \WObj
_MOVE_TAIL = (rf", (v[A-Za-z0-9_]+)(?:,? ?\\T:=({_NUM}))?, (fine|zpl\d+), ({_NAME})"
              rf"(?: ?\\WObj:=({_NAME}))?;$")
# the target: a name the module declares (``MoveL p2_corner, ...``) or an aggregate written inline
# (``MoveL [[x,y,z],...], ...``), checked alike (:func:`_read`)
_TARGET = rf"(\[.*\]|{_NAME})"
_ABSJ = re.compile(r"^MoveAbsJ " + _TARGET + _MOVE_TAIL)
_MOVEL = re.compile(r"^MoveL " + _TARGET + _MOVE_TAIL)
_CONF = re.compile(r"^Conf([LJ]) \\(On|Off);$")
# declarations: the storage class and name, then the aggregate with its whitespace removed
_DECL = re.compile(rf"^(?:(?:LOCAL|TASK)\s+)?(PERS|CONST|VAR)\s+(tooldata|wobjdata|robtarget|jointtarget)\s+"
                   rf"({_NAME})\s*:=\s*(.*);$", re.IGNORECASE)
_N = r"(-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)"
_POSE = r"\[\[" + ",".join([_N] * 3) + r"\],\[" + ",".join([_N] * 4) + r"\]\]"
_TOOLV = re.compile(r"^\[(TRUE|FALSE)," + _POSE + r",\[" + _N + r",\[" + ",".join([_N] * 3) + r"\],\["
                    + ",".join([_N] * 4) + r"\]," + ",".join([_N] * 3) + r"\]\]$")
_WOBJV = re.compile(r'^\[(TRUE|FALSE),(TRUE|FALSE),"([^"]*)",' + _POSE + "," + _POSE + r"\]$")
# target aggregates, whitespace removed: robax (deg), or trans, rot, robconf; no external axes
_JOINTV = re.compile(r"^\[\[" + ",".join([_N] * 6) + r"\]," + re.escape(NO_EXTAX) + r"\]$")
_ROBV = re.compile(r"^\[\[" + ",".join([_N] * 3) + r"\],\[" + ",".join([_N] * 4) + r"\],\["
                   + ",".join([r"(-?\d+)"] * 4) + r"\]," + re.escape(NO_EXTAX) + r"\]$")


def parse(text: str) -> list:
    """The module's moves (targets resolved, package docstring)."""
    return list(_read(text)[0])


def parse_frames(text: str) -> Frames:
    """The tooldata and wobjdata the module declares, as :class:`Frames` (``T_base_work`` =
    uframe @ oframe); a module without them is a :class:`PostError`."""
    fr = _read(text)[1]
    return dataclasses.replace(fr, T_flange_tcp=fr.T_flange_tcp.copy(), T_base_work=fr.T_base_work.copy())


@functools.lru_cache(maxsize=1)
def _read(text: str) -> tuple[list, Frames]:
    """Every move and the declared frames, strictly (the package docstring). The last text's
    reading is kept (the parse-back reads the moves, then the frames of the same text); the
    public functions hand out copies of it."""
    from kinematics.errors import KinematicsError
    from kinematics.transforms import make_transform, quat_to_matrix
    moves: list[JointMove | LinearMove] = []
    state = "start"          # start -> module -> proc -> endproc -> end
    speeds: dict[str, tuple[float, float]] = {}
    zones: dict[str, int] = {}
    decl: dict[str, tuple[str, int, dict]] = {}     # tooldata / wobjdata -> (name, line, values)
    targets: dict[str, tuple[str, str, int, tuple]] = {}   # lower-case name -> (type, name, line, value)
    names: dict[str, tuple[str, str, int]] = {}     # every declared data name, lower case -> (type, name, line)
    confl = None             # the ConfL state: None (not stated), "On", "Off"

    def zone_of(name: str, n: int) -> int:
        if name == "fine":
            return 0
        if name not in zones:
            raise PostError(f"abb line {n}: zonedata {name} is not declared in the module")
        return zones[name]

    def time_of(text_s: str | None, n: int) -> float | None:
        if text_s is None:
            return None
        t = float(text_s)
        if not t > 0:
            raise PostError(f"abb line {n}: \\T:={text_s}: a move's time must be > 0 s")
        return t

    def speed_of(name: str, n: int) -> tuple[float, float]:
        if name not in speeds:
            raise PostError(f"abb line {n}: speeddata {name} is not declared in the module")
        return speeds[name]

    def rot(q, n: int, what: str) -> np.ndarray:
        try:
            return quat_to_matrix(q)
        except KinematicsError as e:  # a quaternion that is not unit
            raise PostError(f"abb line {n}: {what}: {e}") from None

    def pose(v, n: int, what: str) -> np.ndarray:
        return make_transform(rot(v[3:7], n, what), np.array(v[0:3]) / 1000.0)

    def uses(kind: str, name: str | None, n: int, move: str) -> None:
        if kind == "wobjdata" and name is None:
            raise PostError(f"abb line {n}: {move} without \\WObj: its target would be in the world frame "
                            f"(wobj0), not in the declared work object")
        if kind not in decl:
            raise PostError(f"abb line {n}: {move} uses {kind} {name}, which the module does not declare")
        if name != decl[kind][0]:
            raise PostError(f"abb line {n}: {move} uses {kind} {name}, the module declares {decl[kind][0]}")

    def named(kind: str, name: str, n: int) -> None:
        """Register a declared name; a target's name that another declaration has (RAPID does
        not tell upper from lower case) is a PostError."""
        prev = names.get(name.lower())
        if prev is not None and "target" in kind + prev[0]:
            case = " (RAPID does not tell upper from lower case)" if prev[1] != name else ""
            raise PostError(f"abb line {n}: {kind} {name} is declared twice: line {prev[2]} declares {prev[0]} "
                            f"{prev[1]}{case}")
        names.setdefault(name.lower(), (kind, name, n))

    def target_value(kind: str, text_v: str, n: int, what: str, line: str) -> tuple:
        """A jointtarget's joints (deg), or a robtarget's (xyz mm, R, confdata), from its
        aggregate, declared or inline: the same checks for both (package docstring, Targets)."""
        v = re.sub(r"\s+", "", text_v)
        if kind == "jointtarget":
            t = _JOINTV.match(v)
            if not t:
                raise PostError(f"abb line {n}: {what} is not a jointtarget [[j1,..,j6],[9E+09 x 6]] (six robot "
                                f"axes in degrees, no external axes): {line!r}")
            j = tuple(map(float, t.groups()))
            if not all(math.isfinite(x) for x in j):
                raise PostError(f"abb line {n}: {what}: joint values {list(j)} are not finite")
            return j
        t = _ROBV.match(v)
        if not t:
            raise PostError(f"abb line {n}: {what} is not a robtarget [[x,y,z],[q1,q2,q3,q4],[cf1,cf4,cf6,cfx],"
                            f"[9E+09 x 6]] (no external axes): {line!r}")
        g = t.groups()
        xyzq = [float(x) for x in g[:7]]
        if not all(math.isfinite(x) for x in xyzq):
            raise PostError(f"abb line {n}: {what}: position or orientation {xyzq} not finite")
        cf = tuple(int(x) for x in g[7:11])
        if not 0 <= cf[3] <= 7:
            raise PostError(f"abb line {n}: {what}: confdata {list(cf)}: cfx {cf[3]} is not a configuration 0..7")
        return tuple(xyzq[:3]), rot(xyzq[3:7], n, what), cf

    def target_of(kind: str, text_t: str, n: int, move: str, line: str) -> tuple:
        """The value of a move's target: inline, or the declaration its name refers to."""
        if text_t.startswith("["):
            return target_value(kind, text_t, n, f"{move} target", line)
        t = targets.get(text_t.lower())
        if t is None:
            raise PostError(f"abb line {n}: {move} {text_t}: the module declares no {kind} {text_t}")
        if t[0] != kind:
            raise PostError(f"abb line {n}: {move} {text_t}: {t[1]} is a {t[0]} (line {t[2]}); {move} moves to a "
                            f"{kind}")
        return t[3]

    def declaration(m: re.Match, n: int, line: str) -> None:
        storage, kind, name, value = m.group(1).upper(), m.group(2).lower(), m.group(3), m.group(4)
        if kind in ("jointtarget", "robtarget"):
            if storage != "CONST":
                raise PostError(f"abb line {n}: {kind} {name} is {storage}; a target is a constant (CONST), which "
                                "no program can change")
            if name.upper() in RAPID_RESERVED_WORDS:
                raise PostError(f"abb line {n}: {kind} {name}: {name} is a RAPID reserved word, not a name")
            named(kind, name, n)
            targets[name.lower()] = (kind, name, n, target_value(kind, value, n, f"{kind} {name}", line))
            return
        if storage != "PERS":
            raise PostError(f"abb line {n}: {kind} {name} is {storage}; tool and work object data are persistents (PERS)")
        if kind in decl:
            raise PostError(f"abb line {n}: a second {kind} ({name}); the module declares {decl[kind][0]} "
                            f"on line {decl[kind][1]}")
        named(kind, name, n)
        v = re.sub(r"\s+", "", value)
        if kind == "tooldata":
            t = _TOOLV.match(v)
            if not t:
                raise PostError(f"abb line {n}: tooldata {name} is not [robhold, [[x,y,z],[q1..q4]], "
                                f"[mass, [cx,cy,cz], [aom q1..q4], ix, iy, iz]]: {line!r}")
            g = [float(x) for x in t.groups()[1:]]
            if t.group(1) != "TRUE":
                raise PostError(f"abb line {n}: tooldata {name}: robhold FALSE (a stationary tool); "
                                "the plan's tool is held by the robot")
            mass, cog, aom, inertia = g[7], g[8:11], g[11:15], g[15:18]
            if not mass > 0:
                raise PostError(f"abb line {n}: tooldata {name}: tload.mass {t.group(9)} kg; a robot-held tool "
                                "needs a load > 0 kg")
            rot(aom, n, f"tooldata {name} tload.aom")
            if min(inertia) < 0:
                raise PostError(f"abb line {n}: tooldata {name}: a negative moment of inertia {inertia}")
            decl[kind] = (name, n, {"T": pose(g[0:7], n, f"tooldata {name} tframe"), "mass": mass,
                                    "cog": tuple(cog)})
        else:
            w = _WOBJV.match(v)
            if not w:
                raise PostError(f"abb line {n}: wobjdata {name} is not [robhold, ufprog, ufmec, uframe, oframe]: "
                                f"{line!r}")
            if (w.group(1), w.group(2), w.group(3)) != ("FALSE", "TRUE", ""):
                raise PostError(f"abb line {n}: wobjdata {name}: robhold {w.group(1)}, ufprog {w.group(2)}, "
                                f"ufmec {w.group(3)!r}; the plan's work frame is a fixed user frame "
                                "(FALSE, TRUE, \"\")")
            g = [float(x) for x in w.groups()[3:]]
            decl[kind] = (name, n, {"T": pose(g[0:7], n, f"wobjdata {name} uframe")
                                    @ pose(g[7:14], n, f"wobjdata {name} oframe")})

    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("!"):
            continue
        if state == "start":
            if not _MODULE.match(line):
                raise PostError(f"abb line {n}: expected MODULE <name> first, got {line!r}")
            state = "module"
        elif state == "module":
            if m := _SPEED.match(line):
                named("speeddata", m.group(1), n)
                speeds[m.group(1)] = (float(m.group(2)), float(m.group(3)))
            elif m := _ZONE.match(line):
                p = int(m.group(2))
                want = [p * 3 / 2, p * 3 / 2, p * 3 / 20, p * 3 / 2, p * 3 / 20]
                got = [float(v) for v in m.groups()[2:]]
                if m.group(1) != f"zpl{p}" or p < 1 or any(abs(a - b) > 1e-9 for a, b in zip(want, got)):
                    raise PostError(f"abb line {n}: zonedata {m.group(1)} is not the zone of pl {p}: {line!r}")
                named("zonedata", m.group(1), n)
                zones[m.group(1)] = p
            elif m := _DECL.match(line):
                declaration(m, n, line)
            elif line == "PROC main()":
                state = "proc"
            else:
                raise PostError(f"abb line {n}: not a tooldata/wobjdata/speeddata/zonedata/jointtarget/robtarget "
                                f"declaration or PROC main(): {line!r}")
        elif state == "proc":
            if line == "ENDPROC":
                state = "endproc"
            elif m := _CONF.match(line):
                if m.group(1) == "L":        # ConfJ governs MoveJ, which the module does not contain
                    confl = m.group(2)
            elif m := _ABSJ.match(line):
                target, sp, t_s, zone, tool_name, wobj_name = m.groups()
                uses("tooldata", tool_name, n, "MoveAbsJ")
                if wobj_name is not None:
                    uses("wobjdata", wobj_name, n, "MoveAbsJ")
                joints = target_of("jointtarget", target, n, "MoveAbsJ", line)
                v_tcp, v_ori = speed_of(sp, n)
                fj = v_tcp / 50
                if abs(v_ori - 5 * fj) > 1e-9 * max(1.0, v_ori):
                    raise PostError(f"abb line {n}: speeddata {sp} is not a joint feed (v_ori != v_tcp/10)")
                moves.append(JointMove(joints, fj, zone_of(zone, n), duration_s=time_of(t_s, n)))
            elif m := _MOVEL.match(line):
                target, sp, t_s, zone, tool_name, wobj_name = m.groups()
                uses("tooldata", tool_name, n, "MoveL")
                uses("wobjdata", wobj_name, n, "MoveL")
                if confl is None:
                    raise PostError(f"abb line {n}: MoveL before any ConfL: the module does not say whether the "
                                    "controller checks its configuration (ConfL \\On) or not (ConfL \\Off)")
                xyz, R, cf = target_of("robtarget", target, n, "MoveL", line)
                v_tcp, v_ori = speed_of(sp, n)
                if v_ori != 500:
                    raise PostError(f"abb line {n}: speeddata {sp} is not a linear feed (v_ori != 500)")
                moves.append(LinearMove(xyz, rpy_deg_of_matrix(R), v_tcp, zone_of(zone, n),
                                        config=cf if confl == "On" else None, duration_s=time_of(t_s, n)))
            else:
                raise PostError(f"abb line {n}: not a MoveAbsJ/MoveL/ConfL/ConfJ/ENDPROC line: {line!r}")
        elif state == "endproc":
            if line != "ENDMODULE":
                raise PostError(f"abb line {n}: expected ENDMODULE after ENDPROC, got {line!r}")
            state = "end"
        else:
            raise PostError(f"abb line {n}: text after ENDMODULE: {line!r}")
    if state != "end":
        raise PostError("abb: the program does not end with ENDPROC and ENDMODULE")
    missing = [k for k in ("tooldata", "wobjdata") if k not in decl]
    if missing:
        raise PostError(f"abb: the module declares no {' and no '.join(missing)} (the plan's tool and work frame)")
    (tname, _, tool), (wname, _, work) = decl["tooldata"], decl["wobjdata"]
    tm, wm = re.fullmatch(r"tool_plan(\d+)", tname), re.fullmatch(r"wobj_plan(\d+)", wname)
    frames = Frames(T_flange_tcp=tool["T"], T_base_work=work["T"],
                    tool_number=int(tm.group(1)) if tm else 1, frame_number=int(wm.group(1)) if wm else 1,
                    tool_mass_kg=tool["mass"], tool_cog_mm=tool["cog"])
    return moves, frames
