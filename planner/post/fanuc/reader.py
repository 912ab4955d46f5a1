"""The FANUC reader: an ``.ls`` TP program back into moves and frames, strictly: sections, line
numbers, LINE_COUNT, selections, remarks and positions checked as the writer writes them, every
error naming its line (the facts and the format: :mod:`planner.post.fanuc`)."""

from __future__ import annotations

import functools
import re

from .. import Frames, JointMove, LinearMove, PostError
from .._numbers import transform_of_mm_deg
from .syntax import (CONFIG_REMARK, FEED, FRAME_HEAD, HEAD, NUM, PLACEHOLDER_CONFIG, POSITION_COMMENT_CHARS, SEC_MAX_S,
                     SEC_MIN_S, VALUE)

#: a position reference in a motion line: ``P[3]``, ``P[3:WP3]`` or ``P[3:"WP3"]``
_PREF = r'P\[(\d+)(?::(?:"([^"\]]{1,16})"|([^"\]]{1,16})))?\]'
_MN = re.compile(r"^\s*(\d+):(.*);$")
_J = re.compile(r"^J " + _PREF + r" (?:(\d+)%|(\d*\.\d|\d+)sec) (FINE|CNT\d+)\s*$")
_L = re.compile(r"^L " + _PREF + r" (?:(\d+)mm/sec|(\d*\.\d|\d+)sec) (FINE|CNT\d+)\s*$")
_SELECT = re.compile(r"^(UFRAME_NUM|UTOOL_NUM)=(\d+)$")
_UFUT = re.compile(r"^UF : (\d+), UT : (\d+),(.*)$")
_CONFIG = re.compile(r"^\s+CONFIG : '([NF]) ([UD]) ([TB]), (-?\d+), (-?\d+), (-?\d+)',$")
_JPOS = tuple(re.compile(r"^" + r",\s*".join(rf"J{a}=\s*({NUM}) deg" for a in axes) + tail + r"$")
              for axes, tail in (((1, 2, 3), ","), ((4, 5, 6), "")))
_XYZ = re.compile(r"^" + r",\s*".join(rf"{k} =\s*({NUM})  mm" for k in "XYZ") + r",$")
_WPR = re.compile(r"^" + r",\s*".join(rf"{k} =\s*({NUM}) deg" for k in "WPR") + r"$")


def parse(text: str) -> list:
    """The moves of the ``.ls`` text, strictly (every error names its line)."""
    return list(_read(text)[0])


def parse_frames(text: str) -> Frames | None:
    """The tool and user frame the remark lines state, with the selected numbers (None: the
    program states no frame values). A program that states one frame and not the other, or
    whose remarks, selections and positions disagree, is a :class:`PostError`."""
    _, selected, blocks = _read(text)
    if not blocks:
        return None
    for kind, other in (("UTOOL", "UFRAME"), ("UFRAME", "UTOOL")):
        if other not in blocks:
            raise PostError(f"fanuc line {blocks[kind][0]}: the program states {kind}[{blocks[kind][1]}] "
                            f"but no {other} values")
    return Frames(T_flange_tcp=blocks["UTOOL"][2].copy(), T_base_work=blocks["UFRAME"][2].copy(),
                  tool_number=selected["UTOOL_NUM"][1], frame_number=selected["UFRAME_NUM"][1])


@functools.lru_cache(maxsize=1)
def _read(text: str):
    """(moves, {"UFRAME_NUM"/"UTOOL_NUM": (line, number)}, {"UTOOL"/"UFRAME": (line, number, T)}).
    The last text's reading is kept (the parse-back reads the moves, then the frames of the same
    text); its callers hand out copies."""
    lines = text.splitlines()
    sections: dict[str, int] = {}
    for n, raw in enumerate(lines, 1):
        if raw.startswith("/"):
            key = raw.split()[0]
            if key in sections or key not in ("/PROG", "/ATTR", "/MN", "/POS", "/END"):
                raise PostError(f"fanuc line {n}: unexpected section {raw!r}")
            sections[key] = n
    order: list[int] = [sections.get(k) for k in ("/PROG", "/ATTR", "/MN", "/POS", "/END")]  # type: ignore[misc]  # the next line refuses None: mypy cannot narrow a list's items
    if None in order or order != sorted(order) or order[0] != 1:
        raise PostError("fanuc: expected the sections /PROG, /ATTR, /MN, /POS, /END in that order")
    if any(ln.strip() for ln in lines[order[4]:]):
        raise PostError(f"fanuc line {order[4] + 1}: text after /END")
    if not re.match(r"^/PROG  [A-Z][A-Z0-9_]*$", lines[0]):
        raise PostError(f"fanuc line 1: not a /PROG <NAME> line: {lines[0]!r}")
    line_count = None
    for n in range(order[1] + 1, order[2]):
        if m := re.match(r"^LINE_COUNT\s*= (\d+);$", lines[n - 1]):
            line_count = int(m.group(1))
    # /MN: numbered lines: the two frame selections, remarks (frame values among them), J/L motions
    body = []
    for expect, n in enumerate(range(order[2] + 1, order[3]), 1):
        m = _MN.match(lines[n - 1])
        if not m or int(m.group(1)) != expect:
            raise PostError(f"fanuc line {n}: expected /MN line {expect}: {lines[n - 1]!r}")
        body.append((n, m.group(2).strip()))
    if line_count != len(body):
        raise PostError(f"fanuc: LINE_COUNT is {line_count}, /MN has {len(body)} lines")
    calls: list[tuple] = []   # (line number, kind, P index, feed, pl, duration s or None, name or None)
    selected: dict[str, tuple[int, int]] = {}
    heads = []      # (index in body, line number, kind, number)
    claimed = None  # line of CONFIG_REMARK: every CONFIG is the plan's (else a placeholder is none)
    feed = None     # (line, kind, feed) of a feed remark: the next line is its sec motion
    for idx, (n, ln) in enumerate(body):
        mf = FEED.match(ln)
        if feed is not None and not (_J.match(ln) or _L.match(ln)):
            raise PostError(f"fanuc line {feed[0]}: the feed remark is not followed by a sec motion "
                            f"(line {n}: {lines[n - 1]!r})")
        if mf:
            feed = (n, "J" if mf.group(1) is not None else "L", float(mf.group(1) or mf.group(2)))
            continue
        if ms := _SELECT.match(ln):
            if ms.group(1) in selected:
                raise PostError(f"fanuc line {n}: {ms.group(1)} selected twice (first on line "
                                f"{selected[ms.group(1)][0]})")
            if calls:
                raise PostError(f"fanuc line {n}: {ms.group(1)} after the first motion (line {calls[0][0]})")
            selected[ms.group(1)] = (n, int(ms.group(2)))
            continue
        if ln.startswith("!"):
            if ln == CONFIG_REMARK:
                if claimed is not None:
                    raise PostError(f"fanuc line {n}: {CONFIG_REMARK!r} twice (first on line {claimed})")
                claimed = n
            if mh := HEAD.match(ln):
                heads.append((idx, n, mh.group(1), int(mh.group(2)), mh.group(3)))
            continue
        mj, ml = _J.match(ln), _L.match(ln)
        if not (mj or ml):
            raise PostError(f"fanuc line {n}: not a frame selection, a remark or a J/L motion: {lines[n - 1]!r}")
        kind = "J" if mj else "L"
        k, quoted, bare, speed, sec, term = (mj or ml).groups()  # type: ignore[union-attr]  # one matched (refused above): mypy cannot narrow an `or`
        pname = quoted if quoted is not None else bare
        pl = 0 if term == "FINE" else int(term[3:])
        if term != "FINE" and (pl > 100 or term != f"CNT{pl}"):
            raise PostError(f"fanuc line {n}: termination {term} is not FINE or CNT0..100")
        duration = None
        if sec is None:
            if feed is not None:
                raise PostError(f"fanuc line {feed[0]}: a feed remark before a motion that states its feed "
                                f"(line {n})")
            speed = float(speed)
        else:
            duration = float(sec)
            if not SEC_MIN_S <= duration <= SEC_MAX_S:
                raise PostError(f"fanuc line {n}: {sec}sec is outside the TP's {SEC_MIN_S:g}..{SEC_MAX_S:g} sec")
            if feed is not None and feed[1] != kind:
                raise PostError(f"fanuc line {feed[0]}: a {'%' if feed[1] == 'J' else 'mm/sec'} feed remark "
                                f"before an {kind} motion (line {n})")
            speed = feed[2] if feed is not None else 0.0     # 0: the text states no feed
        feed = None
        calls.append((n, kind, int(k), speed, pl, duration, pname))
    if feed is not None:
        raise PostError(f"fanuc line {feed[0]}: the feed remark is not followed by a sec motion")
    for key, form in (("UFRAME_NUM", "UFRAME_NUM=<n> ;"), ("UTOOL_NUM", "UTOOL_NUM=<m> ;")):
        if key not in selected:
            raise PostError(f"fanuc line {order[2]}: /MN selects no {key} (expected {form} before the first motion)")
    blocks = _frame_blocks(body, heads, selected)
    # /POS: P[k]{ GP1: UF, UT, then joints (2 lines) or CONFIG + X Y Z / W P R }
    ufut = (selected["UFRAME_NUM"][1], selected["UTOOL_NUM"][1])
    points: dict[int, tuple] = {}
    pnames: dict[int, tuple] = {}   # P index -> (line of its P[k]{, comment or None)
    pbody = [(n, lines[n - 1].strip()) for n in range(order[3] + 1, order[4])]
    i = 0
    while i < len(pbody):
        n, ln = pbody[i]
        m = re.match(r'^P\[(\d+)(?::"([^"\]]*)")?\]\{$', ln)
        if not m:
            raise PostError(f"fanuc line {n}: expected P[k]{{ or P[k:\"<comment>\"]{{ opening a position: {ln!r}")
        k = int(m.group(1))
        if k in points:
            raise PostError(f"fanuc line {n}: P[{k}] defined twice")
        if m.group(2) is not None and not 1 <= len(m.group(2)) <= POSITION_COMMENT_CHARS:
            raise PostError(f"fanuc line {n}: the comment of P[{k}] is {len(m.group(2))} characters, not "
                            f"1..{POSITION_COMMENT_CHARS}: {m.group(2)!r}")
        pnames[k] = (n, m.group(2))
        chunk = pbody[i + 1:i + 6]
        if len(chunk) < 5 or chunk[0][1] != "GP1:" or chunk[4][1] != "};":
            raise PostError(f"fanuc line {n}: P[{k}] is not GP1 + three lines + }};")
        (n2, uf), (n3, a), (n4, b) = chunk[1], chunk[2], chunk[3]
        mu = _UFUT.match(uf)
        if not mu:
            raise PostError(f"fanuc line {n2}: expected 'UF : <n>, UT : <m>,' (and CONFIG for a Cartesian P): {uf!r}")
        if (int(mu.group(1)), int(mu.group(2))) != ufut:
            raise PostError(f"fanuc line {n2}: P[{k}] is UF : {mu.group(1)}, UT : {mu.group(2)}; the program "
                            f"selects UFRAME_NUM={ufut[0]} (line {selected['UFRAME_NUM'][0]}) and "
                            f"UTOOL_NUM={ufut[1]} (line {selected['UTOOL_NUM'][0]})")
        if mu.group(3) == "":
            ma, mb = _JPOS[0].match(a), _JPOS[1].match(b)
            if not (ma and mb):
                raise PostError(f"fanuc line {n3 if not ma else n4}: not J1..J6 joint values: {(a if not ma else b)!r}")
            points[k] = ("J", tuple(map(float, ma.groups() + mb.groups())))
        elif mc := _CONFIG.match(mu.group(3)):
            ma, mb = _XYZ.match(a), _WPR.match(b)
            if not (ma and mb):
                raise PostError(f"fanuc line {n3 if not ma else n4}: not X Y Z / W P R values: {(a if not ma else b)!r}")
            g = mc.groups()
            cfg: tuple | None = (g[0], g[1], g[2], int(g[3]), int(g[4]), int(g[5]))
            if claimed is None and cfg == PLACEHOLDER_CONFIG:   # a program without a plan: nothing stated
                cfg = None
            points[k] = ("L", tuple(map(float, ma.groups())), tuple(map(float, mb.groups())), cfg)
        else:
            raise PostError(f"fanuc line {n2}: expected 'UF : <n>, UT : <m>,' (and CONFIG '<F|N> <U|D> <T|B>, t1, t4, t6' "
                             f"for a Cartesian P): {uf!r}")
        i += 6
    moves: list[JointMove | LinearMove]
    moves, used = [], set()
    for n, kind, k, speed, pl, duration, pname in calls:
        if k not in points:
            raise PostError(f"fanuc line {n}: P[{k}] is not in /POS")
        if pname != pnames[k][1]:
            say = lambda v: "no name" if v is None else f"the name {v!r}"   # noqa: E731
            raise PostError(f"fanuc line {n}: P[{k}] has {say(pname)} here and {say(pnames[k][1])} in /POS "
                            f"(line {pnames[k][0]})")
        if k in used:
            raise PostError(f"fanuc line {n}: P[{k}] used twice")
        used.add(k)
        p = points[k]
        if p[0] != kind:
            raise PostError(f"fanuc line {n}: {kind} motion to a {'joint' if p[0] == 'J' else 'Cartesian'} P[{k}]")
        if kind == "J":
            moves.append(JointMove(p[1], speed, pl, duration_s=duration))
        else:
            moves.append(LinearMove(p[1], p[2], speed, pl, config=p[3], duration_s=duration))
    if set(points) != used:
        raise PostError(f"fanuc: /POS defines unused positions {sorted(set(points) - used)}")
    return moves, selected, blocks


def _frame_blocks(body, heads, selected) -> dict:
    """Each ``!UTOOL[m]: ...`` / ``!UFRAME[n]: ...`` remark and its six value lines -> (line, number, T)."""
    blocks: dict[str, tuple] = {}
    for idx, n, kind, number, what in heads:
        if what != FRAME_HEAD[kind]:
            raise PostError(f"fanuc line {n}: expected '!{kind}[{number}]: {FRAME_HEAD[kind]}', got {body[idx][1]!r}")
        if kind in blocks:
            raise PostError(f"fanuc line {n}: {kind} values stated twice (first on line {blocks[kind][0]})")
        key = "UTOOL_NUM" if kind == "UTOOL" else "UFRAME_NUM"
        if number != selected[key][1]:
            raise PostError(f"fanuc line {n}: the remark states {kind}[{number}], the program selects "
                            f"{key}={selected[key][1]} (line {selected[key][0]})")
        v = []
        for j, (k, unit) in enumerate(zip("XYZWPR", ("mm",) * 3 + ("deg",) * 3), 1):
            vn, vl = body[idx + j] if idx + j < len(body) else (n, "")
            mv = VALUE.match(vl)
            if not mv or mv.group(1) != k or mv.group(3) != unit:
                raise PostError(f"fanuc line {vn}: expected '!{k} = <value> {unit}' of {kind}[{number}], got {vl!r}")
            v.append(float(mv.group(2)))
        blocks[kind] = (n, number, transform_of_mm_deg(v[:3], v[3:]))
    return blocks
