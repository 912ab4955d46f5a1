"""What the dialects print alike: numbers (fixed decimals, the shortest round-trip digits, the
paper's Fig. 17 format), orientations (Z-Y-X degrees, quaternions, transforms in mm and degrees)
and identifiers. A dialect's own formats stay in its package (:mod:`planner.post.kuka`, ...)."""

from __future__ import annotations

import re
from typing import Literal

import numpy as np


def fixed(x: float, nd: int) -> str:
    """``nd`` decimals, never a negative zero (``-0.000000`` -> ``0.000000``)."""
    s = "%.*f" % (nd, float(x))
    return s[1:] if s[0] == "-" and not s.strip("-0.") else s      # "-0.000" strips to "", "-0.001" does not


def shortest(x: float, trim: Literal["k", ".", "0", "-"] = "0") -> str:
    """The shortest digits that read back to the same float (numpy's positional format,
    ``numpy.format_float_positional(x, unique=True, trim=trim)``), never a negative zero; ``trim``
    as numpy's ("0": keep ``.0``, "-": drop it, "." and "k": keep the point). Built from
    ``repr(x)``, whose digits are the same (the shortest round-trip digits, the nearest of them;
    tests/post/test_post_numbers_batched.py compares the two on random bit patterns), written
    out without an exponent: a tenth of numpy's cost."""
    r = repr(float(x))
    if "e" in r:
        mant, _, e = r.partition("e")
        sign = "-" if mant[0] == "-" else ""
        ip, _, fp = mant.lstrip("-").partition(".")
        digits, point = ip + fp, len(ip) + int(e)
        if point <= 0:
            r = f"{sign}0.{'0' * -point}{digits}"
        elif point >= len(digits):
            r = f"{sign}{digits}{'0' * (point - len(digits))}.0"
        else:
            r = f"{sign}{digits[:point]}.{digits[point:]}"
    elif r[-1] in "fn":          # inf, -inf, nan: numpy's words too
        return r
    if r.endswith(".0") and trim != "0":
        r = r[:-1] if trim in ".k" else r[:-2]
    return r[1:] if r[0] == "-" and float(r) == 0 else r


def _shortest_numpy(x: float, trim: Literal["k", ".", "0", "-"] = "0") -> str:
    """:func:`shortest` by numpy (the definition; the tests hold :func:`shortest` to it)."""
    s = np.format_float_positional(float(x), unique=True, trim=trim)
    return s[1:] if s.startswith("-") and float(s) == 0 else s


def fig17(x: float) -> str:
    """A number as the paper's Fig. 17 (the Syntec NC) prints it: at most 4 decimals, trailing
    zeros dropped, at least one decimal; never ``-0.0``."""
    s = f"{round(float(x), 4):.4f}".rstrip("0")
    if s.endswith("."):
        s += "0"
    return "0.0" if s in ("-0.0", "0.0") else s


#: how a writer prints a number for :func:`fig17_text`: four decimals and an end mark
F4 = "%.4f\x00"


def fig17_text(text: str) -> str:
    """``text`` whose numbers were all printed :data:`F4` (``"%.4f"`` and the end mark ``\\x00``;
    a line of a program the writer builds, never a comment) with each number as :func:`fig17`
    prints it, in a few passes over the whole text instead of a call per number. ``"%.4f" % x`` is
    ``f"{round(x, 4):.4f}"`` (both round the exact binary value once, half to even); the mark
    tells the four decimals' end, so that plain replacements drop the trailing zeros: ``.0000``
    becomes ``.0`` (kept apart by a second mark; ``-0.0000`` becomes ``0.0``), then three, two
    and one trailing zeros go (``.d000``, ``.dX00``, ``.ddX0`` with X not 0: what is left never ends
    in a 0 but ``.0``)."""
    return (text.replace("-0.0000\x00", "0.0\x01").replace(".0000\x00", ".0\x01")
            .replace("000\x00", "").replace("00\x00", "").replace("0\x00", "")
            .replace("\x00", "").replace("\x01", ""))


def fixed_text(text: str, nd: int, padded: bool = False) -> str:
    """``text`` whose numbers were all printed ``"%.<nd>f"`` (the same ``nd`` for all; none right
    after a digit or before one) with each as ``fixed(x, nd)`` prints it: its negative zeros
    (``-0.000000``) without the sign, in one pass. ``padded``: the numbers were printed
    right-aligned in fields wider than a negative zero (``"%14.6f"``, as ``f"{fixed(x, 6):>14}"``),
    so the sign becomes a space."""
    zero = "0." + "0" * nd if nd else "0"
    return text.replace("-" + zero, (" " if padded else "") + zero)


def matrix_of_rpy_deg(rpy_deg) -> np.ndarray:
    """The rotation (3, 3) of Z-Y-X roll, pitch, yaw in degrees (``R = Rz(yaw) Ry(pitch) Rx(roll)``)."""
    from kinematics.transforms import rpy_to_matrix
    return rpy_to_matrix(np.radians(np.asarray(rpy_deg, dtype=float)))


def quat_of_rpy_deg(rpy_deg) -> np.ndarray:
    """The unit quaternion (w, x, y, z), w >= 0, of Z-Y-X roll, pitch, yaw in degrees."""
    from kinematics.transforms import matrix_to_quat
    return matrix_to_quat(matrix_of_rpy_deg(rpy_deg))


def rpy_deg_of_matrix(R) -> tuple[float, float, float]:
    """Z-Y-X degrees of a rotation read from a program (a few 1e-12 off): entries near -1, 0, 1
    snapped first, so an axis-aligned pose reads back as ``matrix_to_rpy`` gives it for the
    exact matrix (the gimbal-lock branch, the sign of +-180)."""
    from kinematics.transforms import matrix_to_rpy
    R = np.array(R, dtype=float)
    for v in (-1.0, 0.0, 1.0):
        R[np.abs(R - v) < 1e-10] = v
    return tuple(float(a) for a in np.degrees(matrix_to_rpy(R)))  # type: ignore[return-value]  # 3 angles: mypy types tuple() of an iterable as tuple[float, ...]


def transform_of_mm_deg(xyz_mm, rpy_deg) -> np.ndarray:
    """The (4, 4) transform, metres, of a position in mm and Z-Y-X roll, pitch, yaw in degrees."""
    from kinematics.transforms import make_transform
    return make_transform(matrix_of_rpy_deg(rpy_deg), np.asarray(xyz_mm, dtype=float) / 1000.0)


def mm_deg_of_transform(T) -> list[float]:
    """``[x, y, z, roll, pitch, yaw]`` of a (4, 4) transform in metres: mm and Z-Y-X degrees."""
    from kinematics.transforms import matrix_to_rpy
    T = np.asarray(T, dtype=float)
    return [*(T[:3, 3] * 1000.0), *np.degrees(matrix_to_rpy(T[:3, :3]))]


def identifier(name: str, max_chars: int | None = None, *, letter_first: bool = True, upper: bool = False) -> str:
    """``name`` as a program identifier: every character but ASCII letters, digits and ``_`` a
    ``_`` (``prog`` for an empty name); ``p`` before it when its first character is not a letter
    (``letter_first``), or only when it is a digit (``letter_first=False``: a ``_`` may lead);
    in upper case with ``upper``; at most ``max_chars`` characters (None: any length)."""
    s = re.sub(r"[^A-Za-z0-9_]", "_", name.upper() if upper else name) or "prog"
    if (not s[0].isalpha()) if letter_first else s[0].isdigit():
        s = "p" + s
    return (s.upper() if upper else s)[:max_chars]


def name_part(name: str | None) -> str:
    """``name`` as a part of an identifier: every character but ASCII letters, digits and ``_`` a
    ``_``, none at either end; ``""`` for None."""
    if not name:
        return ""
    return re.sub(r"[^A-Za-z0-9_]", "_", str(name or "")).strip("_")


def numbered(base: str, n: int, max_chars: int) -> str:
    """``base`` with ``_<n>`` after it, cut so that the whole is at most ``max_chars`` characters
    (the number is never cut): the n-th of several names that would repeat."""
    return f"{base[:max_chars - len(str(n)) - 1]}_{n}"
