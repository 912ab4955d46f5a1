"""The Syntec writer: a :class:`planner.post.Program` as the NC text of Fig. 17, its numbers in
the paper's format and the plan's tool and work frame in its comment (the facts and the format:
:mod:`planner.post.syntec`)."""

from __future__ import annotations

from .. import JointMove, LinearMove, PostError, Program
from .._numbers import fig17 as fmt
from .._numbers import F4, fig17_text, mm_deg_of_transform, shortest

#: what the frame comment lines state (``// tool (flange -> TCP): X=.. ..``)
_FRAME_WHAT = {"tool": "tool (flange -> TCP)", "work": "work frame (base -> work)"}


def fmt_feed(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else fmt(x)


def _frame_words(T) -> str:
    return " ".join(f"{k}={shortest(v)}" for k, v in zip("XYZABC", mm_deg_of_transform(T)))


#: a MOVJ of every axis, one axis of a MOVJ of some, a MOVL: their numbers printed :data:`F4`
#: (:func:`fig17_text` makes them Fig. 17's)
_MOVJ6 = f"MOVJ C1={F4} C2={F4} C3={F4} C4={F4} C5={F4} C6={F4} FJ%s PL%s;"
_AXIS = f"C%s={F4}"
_MOVL = f"MOVL X={F4} Y={F4} Z={F4} A={F4} B={F4} C={F4} FL%s PL%s;"


def emit(program: Program) -> str:
    """The program's text (module docstring of :mod:`planner.post.syntec`). The move lines are
    printed :data:`F4` and given Fig. 17's form at once (:func:`fig17_text`): the same text as
    :func:`fmt` per number, several times faster."""
    lines = [f"// {c}" for c in program.comments]
    if program.frames is not None:
        lines.append(f"// {_FRAME_WHAT['tool']}: {_frame_words(program.frames.T_flange_tcp)}")
        lines.append(f"// {_FRAME_WHAT['work']}: {_frame_words(program.frames.T_base_work)}")
    lines.append("G90;")
    body = []
    feeds: dict = {}        # feed -> its text (a program repeats a few feeds)
    for m in program.moves:
        if isinstance(m, JointMove):
            j = m.joints_deg
            f = feeds.get(m.fj)
            if f is None:
                f = feeds[m.fj] = fmt_feed(m.fj)
            if m.only_axes is None:
                body.append(_MOVJ6 % (float(j[0]), float(j[1]), float(j[2]), float(j[3]), float(j[4]), float(j[5]),
                                      f, m.pl))
            else:
                words = " ".join([_AXIS % (a + 1, float(j[a])) for a in m.only_axes])
                body.append(f"MOVJ {words} FJ{f} PL{m.pl};")
        elif isinstance(m, LinearMove):
            x, y, z = m.xyz_mm
            a, b, c = m.rpy_deg
            body.append(_MOVL % (float(x), float(y), float(z), float(a), float(b), float(c), fmt_feed(m.fl_mm_s), m.pl))
        else:
            raise PostError(f"syntec: cannot emit {type(m).__name__}")
    body.append("M30;")
    return "\n".join(lines) + "\n" + fig17_text("\n".join(body)) + "\n"
