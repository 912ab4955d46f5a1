"""What the dialects print alike: numbers (fixed decimals, the shortest round-trip digits, the
paper's Fig. 17 format), orientations (Z-Y-X degrees, quaternions, transforms in mm and degrees)
and identifiers. A dialect's own formats stay in its package (:mod:`planner.post.kuka`, ...)."""

from __future__ import annotations

import re
from typing import Literal

import numpy as np


def fixed(x: float, nd: int) -> str:
    """``nd`` decimals, never a negative zero (``-0.000000`` -> ``0.000000``)."""
    s = f"{float(x):.{nd}f}"
    return s[1:] if s.startswith("-") and float(s) == 0 else s


def shortest(x: float, trim: Literal["k", ".", "0", "-"] = "0") -> str:
    """The shortest digits that read back to the same float (numpy's positional format), never a
    negative zero; ``trim`` as in :func:`numpy.format_float_positional` ("0": keep ``.0``, "-": drop it)."""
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


def fixed6_text(text: str) -> str:
    """``text`` whose numbers were printed ``"%.6f"`` (none right after a digit or before one)
    with each as ``fixed(x, 6)`` prints it: its negative zeros ``-0.000000`` as ``0.000000``."""
    return text.replace("-0.000000", "0.000000")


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
    return re.sub(r"[^A-Za-z0-9_]", "_", str(name or "")).strip("_")


def numbered(base: str, n: int, max_chars: int) -> str:
    """``base`` with ``_<n>`` after it, cut so that the whole is at most ``max_chars`` characters
    (the number is never cut): the n-th of several names that would repeat."""
    return f"{base[:max_chars - len(str(n)) - 1]}_{n}"
