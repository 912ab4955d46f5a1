"""JSON texts of many messages of one shape at once, their numbers in fixed point, with numpy.

Why this exists: the MCAP log (:mod:`planner.outputs.mcap_log`) holds three JSON messages per
trajectory sample, 81 numbers a sample, 10^3 to 10^4 samples a plan. Built as dicts and given to
:func:`json.dumps`, every float goes through ``repr`` one at a time in Python (~0.5-1 us a
number), which would be most of the writer's time. Here a message's shape is written once as a
JSON skeleton whose numbers are placeholders (:func:`slots`), and a block of M messages is
rendered at once into an (M, L) byte matrix by numpy, every column of the block in one pass and
four digits per table look-up: ~3.5x faster than ``json.dumps`` of the
same ``/tf`` messages (58 numbers each, 1024 at a time: ~26 against ~95 us a message on a
shared 2-core x86-64, CPython 3.11, numpy 2.4). ``experiments/bench_mcap.py`` times the whole
writer built on it against Foxglove's SDK, which would drop JSON for protobuf.

The text is the same bytes for the same values, in any run (the MCAP log's byte-for-byte test
relies on it), and valid JSON by construction (the literal pieces come from ``json.dumps`` of the
skeleton). Numbers are fixed point with :data:`FRACTION_DIGITS` decimals (absolute error
<= 0.5e-15 plus one rounding of the fraction; never ``-0.000...``), integers as integers, each
right-aligned in a column as wide as the block's widest and padded with leading spaces (JSON
whitespace), e.g. ``"x":   -0.012...``.

API: :func:`slots` (placeholders for a skeleton), :class:`Layout` (a skeleton, rendered a block
at a time), :func:`fixed_field` and :func:`int_field` (one column of numbers as text).
"""

from __future__ import annotations

import json
import re

import numpy as np

#: Decimals of every non-integer number.
FRACTION_DIGITS = 15
_SLOT = re.compile(r'"@([if])(\d+)@"')


def slots(start: int, n: int, kind: str = "f") -> list:
    """Placeholders for columns ``start .. start + n - 1`` of a :class:`Layout`'s values:
    ``kind`` ``"f"`` renders the column in fixed point, ``"i"`` as integers."""
    return [f"@{kind}{start + i}@" for i in range(n)]


class Layout:
    """A JSON message shape: literal JSON pieces between numeric slots. ``skeleton`` is any
    JSON-able value whose numbers are :func:`slots` strings; slot ``(kind, k)`` takes column
    ``k`` of the values (a column may appear in more than one slot)."""

    def __init__(self, skeleton):
        parts = _SLOT.split(json.dumps(skeleton, separators=(",", ":")))
        self.literals = [np.frombuffer(p.encode(), dtype=np.uint8) for p in parts[0::3]]
        self.slots = [(kind, int(k)) for kind, k in zip(parts[1::3], parts[2::3])]

    def render(self, values: np.ndarray) -> np.ndarray:
        """``values`` (M, K): one row per message; integer columns hold whole numbers. Returns
        the (M, L) uint8 matrix of the messages' bytes.

        Every fixed-point column of the block is rendered in one pass over the (M, columns)
        matrix (:func:`fixed_fields`), the integer columns in another (:func:`int_fields`), not
        one numpy pass per column: the same bytes as :func:`fixed_field` / :func:`int_field`
        column by column (:meth:`render_by_column`, the reference the tests hold it to), in
        about a tenth of the numpy calls (a ``/tf`` message has 56 number columns)."""
        if values.shape[0] == 0:
            return self.render_by_column(values)
        kinds: dict[int, str] = {}
        for kind, k in self.slots:              # a column's first slot says its kind, as by column
            kinds.setdefault(k, kind)
        cols: dict[int, np.ndarray] = {}
        for kind, fields in (("f", fixed_fields), ("i", int_fields)):
            ks = sorted(k for k, kd in kinds.items() if kd == kind)
            if ks:
                cols.update(zip(ks, fields(values[:, ks])))
        return self._assemble(values.shape[0], cols)

    def render_by_column(self, values: np.ndarray) -> np.ndarray:
        """:meth:`render` one column at a time (:func:`fixed_field`, :func:`int_field`): the
        reference of the one-pass rendering, the same bytes."""
        cols = {}
        for kind, k in self.slots:
            if k not in cols:
                cols[k] = int_field(values[:, k]) if kind == "i" else fixed_field(values[:, k])
        return self._assemble(values.shape[0], cols)

    def _assemble(self, M: int, cols: dict) -> np.ndarray:
        """The literals and the slots' column texts (``cols``: column -> (M, W) uint8) side by side."""
        L = sum(len(a) for a in self.literals) + sum(cols[k].shape[1] for _, k in self.slots)
        out = np.empty((M, L), dtype=np.uint8)
        pos = 0
        for i, lit in enumerate(self.literals):
            out[:, pos:pos + len(lit)] = lit
            pos += len(lit)
            if i < len(self.slots):
                c = cols[self.slots[i][1]]
                out[:, pos:pos + c.shape[1]] = c
                pos += c.shape[1]
        return out


_SPACE, _MINUS, _DOT, _ZERO = (ord(c) for c in " -.0")


#: the four ASCII digits of 0000 .. 9999, each as the uint32 whose bytes they are (native order)
_LUT4 = (np.arange(10_000)[:, None] // np.array([1000, 100, 10, 1]) % 10 + ord("0")).astype(np.uint8).view(np.uint32).ravel()


def _digits(v: np.ndarray, width: int) -> np.ndarray:
    """Decimal digits (ASCII) of non-negative int64 ``v`` (N,), ``width`` columns, zero-padded
    (the last ``width`` digits). Four digits at a time through a table of uint32 words, written
    as words (scalar divisors, which numpy divides fast): a 15-digit fraction is 4 gathers."""
    G = -(-width // 4)
    words = np.empty((len(v), G), dtype=np.uint32)
    div = 1
    for j in range(G - 1, -1, -1):
        words[:, j] = _LUT4[(v // div) % 10_000 if div > 1 else v % 10_000]
        div *= 10_000
    return words.view(np.uint8).reshape(len(v), 4 * G)[:, 4 * G - width:]


def _int_part(v: np.ndarray, neg: np.ndarray) -> np.ndarray:
    """Right-aligned ``-ddd`` of int64 ``v >= 0`` with sign ``neg``, left-padded with spaces."""
    width = max(1, len(str(int(v.max())))) if len(v) else 1
    d = _digits(v, width)
    nd = 1 + (v[:, None] >= 10 ** np.arange(1, width, dtype=np.int64)).sum(axis=1) if width > 1 \
        else np.ones(len(v), dtype=np.int64)
    out = np.full((len(v), width + 1), _SPACE, dtype=np.uint8)
    col = np.arange(width)[None, :]
    out[:, 1:] = np.where(col >= width - nd[:, None], d, _SPACE)
    rows = np.flatnonzero(neg)
    out[rows, width - nd[rows]] = _MINUS
    return out


def int_field(x: np.ndarray) -> np.ndarray:
    """Whole numbers ``x`` (N,) (floats or ints, rounded to the nearest) as JSON integers: the
    (N, W) uint8 matrix of their text, right-aligned."""
    v = np.rint(x).astype(np.int64)
    return _int_part(np.abs(v), v < 0)


def fixed_field(x: np.ndarray, frac: int = FRACTION_DIGITS) -> np.ndarray:
    """Floats ``x`` (N,), each ``|x| < 2**53``, as JSON numbers with ``frac`` decimals: the
    (N, W) uint8 matrix of their text, right-aligned. Raises ``ValueError`` for a value out of
    that range or not finite."""
    ip, f, neg = _fixed_parts(x, frac)
    head = _int_part(ip, neg)
    out = np.empty((len(x), head.shape[1] + 1 + frac), dtype=np.uint8)
    out[:, :head.shape[1]] = head
    out[:, head.shape[1]] = _DOT
    out[:, head.shape[1] + 1:] = _digits(f, frac)
    return out


def _fixed_parts(x: np.ndarray, frac: int):
    """The integer parts, the ``frac``-digit fractions (rounded, carried) and the signs to print
    of floats ``x`` (any shape, each ``|x| < 2**53``; a ``ValueError`` otherwise): the arithmetic of
    :func:`fixed_field` and :func:`fixed_fields`, element by element."""
    a = np.abs(x)
    if a.size and not a.max() < 2.0 ** 53:
        raise ValueError("write_mcap: a value is too large (or not finite) for the fixed-point text")
    ip = np.floor(a)
    f = np.rint((a - ip) * 10.0 ** frac).astype(np.int64)
    carry = f >= 10 ** frac
    f[carry] = 0
    ip = ip.astype(np.int64) + carry
    neg = (x < 0) & ((ip > 0) | (f > 0))          # no "-0.000..."
    return ip, f, neg


def _widths(ip: np.ndarray) -> list[int]:
    """Each column's integer-part width as :func:`_int_part` takes it for that column alone:
    the digits of its largest value, at least 1."""
    return [max(1, len(str(int(m)))) for m in ip.max(axis=0)]


def _columns(text: np.ndarray, widths: list[int], tail: int) -> list[np.ndarray]:
    """Column ``k`` of ``text`` (M, K, W + 1 + tail): the integer parts are right-aligned in a
    field as wide as the widest column's, so column ``k``'s own text is its last
    ``widths[k] + 1 + tail`` characters (its sign or a space, then its digits)."""
    W = text.shape[2] - 1 - tail
    return [text[:, k, W - w:] for k, w in enumerate(widths)]


def int_fields(x: np.ndarray) -> list[np.ndarray]:
    """:func:`int_field` of every column of ``x`` (M, K) (M >= 1) in one pass: a list of K
    (M, W_k) uint8 matrices, each the bytes :func:`int_field` gives for that column."""
    v = np.rint(x).astype(np.int64)
    a = np.abs(v)
    M, K = a.shape
    text = _int_part(a.ravel(), (v < 0).ravel()).reshape(M, K, -1)
    return _columns(text, _widths(a), 0)


def fixed_fields(x: np.ndarray, frac: int = FRACTION_DIGITS) -> list[np.ndarray]:
    """:func:`fixed_field` of every column of ``x`` (M, K) (M >= 1) in one pass: a list of K
    (M, W_k) uint8 matrices, each the bytes :func:`fixed_field` gives for that column (the same
    arithmetic, element by element; each column's integer part as wide as its own widest)."""
    ip, f, neg = _fixed_parts(x, frac)
    M, K = x.shape
    head = _int_part(ip.ravel(), neg.ravel())
    Wh = head.shape[1]
    text = np.empty((M * K, Wh + 1 + frac), dtype=np.uint8)
    text[:, :Wh] = head
    text[:, Wh] = _DOT
    text[:, Wh + 1:] = _digits(f.ravel(), frac)
    return _columns(text.reshape(M, K, -1), _widths(ip), 1 + frac)
