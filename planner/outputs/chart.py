"""Line charts drawn with Pillow: the plots of :mod:`planner.outputs.plots` (the joint plot of
every ``sixr plan``, the weight-profile plot of ``sixr compare-weights --plot``).

Why not matplotlib (issue 17, the cold ``sixr plan``; figures on the project's 2-core box, paper
job, 1,999 samples): matplotlib's import is 0.23 s even lean (0.4 s plain) and drawing the joint
plot's three panels 0.21 s more, together above the whole command's budget of 0.35 s; Pillow's
import is 0.01-0.05 s and this chart draws and encodes the joint plot in about 0.1 s (the profile
plot: 0.13 s against matplotlib's 1.0 s). matplotlib writes its PNGs through Pillow anyway. What
this module draws is the small part of a plotting library the two plots use: panels, "nice"
ticks (:func:`nice_ticks`, matplotlib's rule) or given ones with turned labels, grid, lines in
matplotlib's line styles (:data:`DASHES`) with round markers, full-height marks, a legend,
labels, titles.

Rendering: everything is drawn ``SCALE`` times larger and reduced by a box filter at the end
(:meth:`PIL.Image.Image.reduce`), Pillow's lines and text being drawn without anti-aliasing
otherwise. A line of more samples than ``4 x`` its panel's width in drawn pixels is drawn through
each pixel column's minimum and maximum (:func:`column_envelope`): the same ink, the extremes
kept, for a plan of any length. Text is DejaVu Sans, matplotlib's font, read from its installed file
without importing it (:func:`font_file`), else Pillow's default font at a size
(:func:`PIL.ImageFont.load_default`: Aileron, ASCII mostly); where FreeType is missing, Pillow's
fixed-size bitmap font, drawn at its own size. Layouts are fixed (no text is
measured to place the panels), so the same data gives the same PNG, byte for byte, in any process.

:meth:`Chart.panel` returns each panel's pixel box and data limits (:class:`Panel`), which the
tests use to find the drawn curves in the image.
"""

from __future__ import annotations

import functools
import math
import threading
from dataclasses import dataclass

import numpy as np

from ..atomic import atomic_path

#: drawn this many times larger, then reduced (anti-aliasing)
SCALE = 2
#: matplotlib's default colour cycle ("tab10"), so the joints keep the colours users know
TAB10 = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
         (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))
#: the text sizes the charts use, output pixels (ticks and axis labels, legend, marks and turned
#: labels, panel titles, figure titles)
FONT_SIZES = (13, 11, 10, 14, 16)
INK = (0, 0, 0)
GRID = (222, 222, 222)          # black at 30 % on white: matplotlib's grid(alpha=0.3) of the old plot
MARK = (191, 191, 191)          # the moves' ends ("0.75" grey)


def nice_ticks(lo: float, hi: float, most: int = 9) -> np.ndarray:
    """The round values inside ``[lo, hi]`` that matplotlib's ``MaxNLocator(nbins=most,
    steps=[1, 2, 2.5, 5, 10])`` puts there (its ``_raw_ticks``): the step is 1, 2, 2.5 or 5 times
    a power of ten, the smallest not below ``(hi - lo) / most``, or a smaller one when that one
    leaves fewer than two ticks inside."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return np.array([lo])
    raw = (hi - lo) / most
    scale = 10.0 ** math.floor(math.log10(raw))
    steps = [m * scale for m in (0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0)]
    first = next((k for k, st in enumerate(steps) if st >= raw), len(steps) - 1)
    eps = 1e-10 * (hi - lo)
    for step in steps[first::-1]:
        ticks = np.arange(math.ceil((lo - eps) / step), math.floor((hi + eps) / step) + 1) * step
        if len(ticks) >= 2:
            break
    return ticks


def tick_labels(ticks: np.ndarray) -> list[str]:
    """The ticks as text with as many decimals as their step needs (``0``, ``2.5``, ``0.05``),
    ``-`` before negative values (Pillow's fonts, the fallbacks, have no minus sign) and ``0``
    for a rounded zero."""
    if len(ticks) < 2:
        return [_num(float(v), 0) for v in ticks]
    step = float(ticks[1] - ticks[0])
    dec = 0
    while dec < 12 and abs(round(step * 10 ** dec) - step * 10 ** dec) > 1e-6 * 10 ** dec * abs(step):
        dec += 1
    return [_num(float(v), dec) for v in ticks]


def _num(v: float, dec: int) -> str:
    s = f"{abs(v):.{dec}f}"
    return s if v >= 0 or float(s) == 0.0 else "-" + s


def data_limits(lo: float, hi: float, margin: float = 0.05) -> tuple[float, float]:
    """``[lo, hi]`` widened by ``margin`` of its span on each side (matplotlib's autoscale
    margins); a flat range gets +-1 around its value (+-5 % of it when that is larger)."""
    if hi - lo <= 1e-12 * max(1.0, abs(lo), abs(hi)):
        half = max(1.0, 0.05 * abs(lo))
        return lo - half, hi + half
    pad = margin * (hi - lo)
    return lo - pad, hi + pad


def column_envelope(x: np.ndarray, y: np.ndarray, x0: float, x1: float, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """A polyline through ``(x, y)`` (``x`` ascending) thinned to each pixel column's minimum and
    maximum: ``columns`` columns over ``[x0, x1]``, two points a column that holds samples (the
    minimum and the maximum, in the order they occur). Drawn at the width of a column, it covers
    the pixels the full line covers, its extremes included."""
    col = np.clip(((x - x0) / (x1 - x0) * columns).astype(np.int64), 0, columns - 1)
    starts = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
    lo = np.minimum.reduceat(y, starts)
    hi = np.maximum.reduceat(y, starts)
    xc = x0 + (col[starts] + 0.5) * (x1 - x0) / columns
    # which of the two comes first in each column: the first occurrence of the minimum or of the maximum
    seg = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(y)]))
    first_min = _first_index(y == lo[seg], seg, len(starts))
    first_max = _first_index(y == hi[seg], seg, len(starts))
    a = np.where(first_min <= first_max, lo, hi)
    b = np.where(first_min <= first_max, hi, lo)
    return np.repeat(xc, 2), np.column_stack([a, b]).ravel()


def _first_index(hit: np.ndarray, seg: np.ndarray, n: int) -> np.ndarray:
    out = np.full(n, np.iinfo(np.int64).max)
    idx = np.flatnonzero(hit)
    np.minimum.at(out, seg[idx], idx)
    return out


@dataclass(frozen=True)
class Panel:
    """One plot area: its box in the output image's whole pixels ``(left, top, right, bottom)``
    (the frame is drawn on those rows and columns) and the data limits at its edges (``x`` left
    to right, ``y`` bottom to top)."""
    box: tuple[float, float, float, float]
    xlim: tuple[float, float]
    ylim: tuple[float, float]

    def px(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Data coordinates to output-image pixels (floats; the centre of pixel ``(i, j)`` is ``i + 0.5``)."""
        l, t, r, b = self.box
        xs = l + (np.asarray(x, dtype=float) - self.xlim[0]) / (self.xlim[1] - self.xlim[0]) * (r - l)
        ys = b - (np.asarray(y, dtype=float) - self.ylim[0]) / (self.ylim[1] - self.ylim[0]) * (b - t)
        return xs, ys


@functools.lru_cache(maxsize=1)
def font_file() -> str | None:
    """DejaVu Sans, matplotlib's own font file, found without importing matplotlib (installed as
    toppra's dependency): it has Latin, Greek and Cyrillic letters (job and waypoint names such as
    "Zelle Ä"), which Pillow's default font (Aileron, ASCII mostly) draws as boxes; None when it
    is not there."""
    import importlib.util
    import os
    try:
        spec = importlib.util.find_spec("matplotlib")
    except (ImportError, ValueError):
        return None
    for folder in (spec.submodule_search_locations or []) if spec is not None else []:
        path = os.path.join(folder, "mpl-data", "fonts", "ttf", "DejaVuSans.ttf")
        if os.path.isfile(path):
            return path
    return None


#: the loaded fonts of this thread, by (drawn size, font file): :meth:`Chart.font`
_FONTS = threading.local()

#: matplotlib's dash patterns ("lines.dashed_pattern" and the others), in line widths
DASHES = {"-": None, "--": (3.7, 1.6), ":": (1.0, 1.65), "-.": (6.4, 1.6, 1.0, 1.6)}
#: more points than this on a line: no markers (a mark per point would be a blot)
MAX_MARKERS = 400


class Chart:
    """A figure of ``width`` x ``height`` output pixels, drawn at :data:`SCALE` and reduced when
    saved (module docstring). Sizes given to the methods are output pixels."""

    def __init__(self, width: int, height: int) -> None:
        from PIL import Image, ImageDraw
        self.size = (width, height)
        self.image = Image.new("RGB", (width * SCALE, height * SCALE), (255, 255, 255))
        self.draw = ImageDraw.Draw(self.image)

    def font(self, px: float):
        """The charts' font at ``px`` output pixels: DejaVu Sans (:func:`font_file`) when it is
        there, else Pillow's default font. Loaded once per size and thread (1-2 ms each; a
        FreeType face is not shared between threads), for every chart drawn there."""
        key = (round(px * SCALE), font_file())
        fonts = _FONTS.__dict__.setdefault("by_key", {})
        if key not in fonts:
            from PIL import ImageFont
            size, path = key
            try:
                fonts[key] = ImageFont.truetype(path, size) if path else ImageFont.load_default(size=size)
            except (ImportError, OSError):      # a Pillow built without FreeType: its bitmap font
                fonts[key] = ImageFont.load_default()
        return fonts[key]

    def warm(self) -> None:
        """Load the fonts the charts use, for the charts drawn later in this thread."""
        for px in FONT_SIZES:
            self.font(px)

    def _grow(self, font) -> int:
        """How many drawn pixels one of the font's pixels takes: :data:`SCALE` for a sized
        (FreeType) font, loaded at the drawn size; a fixed-size bitmap font (a Pillow without
        FreeType) is drawn at its own size and enlarged, so that it keeps it in the output."""
        return 1 if hasattr(font, "size") else SCALE

    def text_width(self, s: str, px: float = 13) -> float:
        """The ink width of ``s`` at ``px``, output pixels."""
        f = self.font(px)
        l, _, r, _ = self.draw.textbbox((0, 0), s, font=f)
        return (r - l) * self._grow(f) / SCALE

    def text(self, x: float, y: float, s: str, px: float = 13, anchor: str = "lt", fill=INK, angle: float = 0.0) -> None:
        """Text at ``(x, y)`` (output pixels): ``anchor`` is two letters, horizontal ``l``/``c``/``r``
        and vertical ``t``/``m``/``b``, for the ink box of the text (of the turned text's box when
        ``angle``, degrees anticlockwise, is not 0: matplotlib's default rotation mode)."""
        f = self.font(px)
        l, t, r, b = self.draw.textbbox((0, 0), s, font=f)
        grow = self._grow(f)
        if angle == 0.0 and grow == 1:
            X, Y = x * SCALE, y * SCALE
            X -= {"l": l, "c": (l + r) / 2, "r": r}[anchor[0]]
            Y -= {"t": t, "m": (t + b) / 2, "b": b}[anchor[1]]
            self.draw.text((X, Y), s, font=f, fill=fill)
            return
        from PIL import Image, ImageDraw
        mask = Image.new("L", (int(r - l) + 2, int(b - t) + 2), 0)
        ImageDraw.Draw(mask).text((1 - l, 1 - t), s, font=f, fill=255)
        if grow > 1:
            mask = mask.resize((mask.width * grow, mask.height * grow), Image.Resampling.NEAREST)
        if angle:
            mask = mask.rotate(angle, resample=Image.Resampling.BICUBIC, expand=True)
        X = x * SCALE - {"l": 0, "c": mask.width / 2, "r": mask.width}[anchor[0]]
        Y = y * SCALE - {"t": 0, "m": mask.height / 2, "b": mask.height}[anchor[1]]
        X, Y = round(X), round(Y)
        self.image.paste(fill, (X, Y, X + mask.width, Y + mask.height), mask)

    def panel(self, box, x: tuple[float, float], y: tuple[float, float], *, xlabels: bool, ylabel: str,
              xlabel: str | None = None, marks=(), title: str | None = None, xticks=None, xticklabels=None,
              label_angle: float = 0.0) -> Panel:
        """A panel at ``box`` (output pixels) over data ranges ``x`` (drawn as given) and ``y``
        (:func:`data_limits` margins added): grid at the ticks, ``marks`` (x values: full-height
        grey lines), the frame, ticks outside, their labels (the x ones when ``xlabels``; at
        ``xticks`` with ``xticklabels``, turned ``label_angle`` degrees, when given, else at
        :func:`nice_ticks`), the labels of the axes and the ``title`` above. Returns the
        :class:`Panel` to draw into."""
        l, t, r, b = (float(round(v)) for v in box)           # whole pixels: a crisp frame
        p = Panel((l, t, r, b), (float(x[0]), float(x[1])), data_limits(float(y[0]), float(y[1])))
        # as many intervals as labels fit (matplotlib's tick space: 3 font sizes a tick along x, 2 along y)
        xt = nice_ticks(*p.xlim, most=min(9, max(1, int((r - l) / 45)))) if xticks is None else np.asarray(xticks, float)
        yt = nice_ticks(*p.ylim, most=min(9, max(1, int((b - t) / 30))))
        xs, _ = p.px(xt, np.zeros_like(xt))
        _, ys = p.px(np.zeros_like(yt), yt)
        S, d = SCALE, self.draw
        for X in xs:
            d.line([(X * S, t * S), (X * S, b * S)], fill=GRID, width=S)
        for Y in ys:
            d.line([(l * S, Y * S), (r * S, Y * S)], fill=GRID, width=S)
        if len(marks):
            mx, _ = p.px(np.asarray(marks, dtype=float), np.zeros(len(marks)))
            for X in mx:
                d.line([(X * S, t * S), (X * S, b * S)], fill=MARK, width=round(1.2 * S))
        d.rectangle([l * S, t * S, r * S + S - 1, b * S + S - 1], outline=INK, width=S)    # output rows t and b
        xl = tick_labels(xt) if xticklabels is None else [str(v) for v in xticklabels]
        for X, s in zip(xs, xl):
            d.line([(X * S, b * S), (X * S, (b + 5) * S)], fill=INK, width=S)
            if xlabels and label_angle:
                self.text(X + 4, b + 8, s, px=10, anchor="rt", angle=label_angle)
            elif xlabels:
                self.text(X, b + 8, s, anchor="ct")
        yl = tick_labels(yt)
        for Y, s in zip(ys, yl):
            d.line([((l - 5) * S, Y * S), (l * S, Y * S)], fill=INK, width=S)
            self.text(l - 8, Y, s, anchor="rm")
        widest = max((self.text_width(s) for s in yl), default=0.0)
        self.text(l - 8 - widest - 10, (t + b) / 2, ylabel, anchor="rm", angle=90.0)
        if xlabel:
            self.text((l + r) / 2, b + 30, xlabel, anchor="ct")
        if title:
            self.text((l + r) / 2, t - 6, title, px=14, anchor="cb")
        return p

    def line(self, p: Panel, x: np.ndarray, y: np.ndarray, color, width: float, style: str = "-",
             marker: float = 0.0) -> None:
        """A polyline of data ``(x, y)`` in panel ``p``, ``width`` output pixels wide, ``style`` one
        of :data:`DASHES` (its pattern scaled by the width, as matplotlib's), with filled circles
        of diameter ``marker`` at the points (none when 0, or beyond :data:`MAX_MARKERS` points).
        A line of more than 4 samples a drawn pixel column is thinned to :func:`column_envelope`
        and drawn solid, without markers."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        columns = int(round((p.box[2] - p.box[0]) * SCALE))
        if len(x) > 4 * columns:
            x, y = column_envelope(x, y, p.xlim[0], p.xlim[1], columns)
            style, marker = "-", 0.0
        self._stroke(*p.px(x, y), color, width, style, marker)

    def _stroke(self, X: np.ndarray, Y: np.ndarray, color, width: float, style: str, marker: float) -> None:
        """:meth:`line` in output pixels."""
        pts = np.column_stack([X, Y]) * SCALE
        dash = DASHES[style]
        w = max(1, round(width * SCALE))
        for piece in ([pts] if dash is None else _dashed(pts, [v * width * SCALE for v in dash])):
            flat = piece.ravel().tolist()
            self.draw.line(flat if len(flat) > 2 else flat * 2, fill=color, width=w, joint="curve")
        if marker and len(pts) <= MAX_MARKERS:
            rad = marker * SCALE / 2
            for u, v in pts.tolist():
                self.draw.ellipse([u - rad, v - rad, u + rad, v + rad], fill=color)

    def legend(self, x: float, y: float, entries, *, anchor: str = "ct", columns: int | None = None,
               px: float = 11) -> None:
        """A framed legend of ``entries`` (``(label, color, width, style, marker)``, as
        :meth:`line` takes them) in ``columns`` columns (all in one row by default); ``anchor``
        as :meth:`text`, for the legend's box."""
        n = len(entries)
        cols = columns or n
        rows = math.ceil(n / cols)
        cell = max(self.text_width(e[0], px) for e in entries) + 40
        row_h = px + 8
        W, H = cols * cell + 8, rows * row_h + 8
        L = x - {"l": 0, "c": W / 2, "r": W}[anchor[0]]
        T = y - {"t": 0, "m": H / 2, "b": H}[anchor[1]]
        S = SCALE
        self.draw.rectangle([L * S, T * S, (L + W) * S, (T + H) * S], fill=(255, 255, 255), outline=(204, 204, 204),
                            width=S)
        for k, (label, color, width, style, marker) in enumerate(entries):
            cx, cy = L + 6 + (k % cols) * cell, T + 4 + (k // cols) * row_h + row_h / 2
            self._stroke(np.array([cx, cx + 26.0]), np.array([cy, cy]), color, width, style, marker)
            self.text(cx + 32, cy, label, px=px, anchor="lm")

    def save(self, path) -> None:
        """The figure reduced to its size, as PNG, through a temporary file renamed into place."""
        img = self.image.reduce(SCALE) if SCALE > 1 else self.image
        with atomic_path(path) as tmp:
            img.save(tmp, format="PNG", compress_level=1)     # 27 ms against 49 at 6, 82 kB against 64


def _dashed(pts: np.ndarray, pattern: list[float]) -> list[np.ndarray]:
    """The pieces of the polyline ``pts`` (m, 2) that a dash ``pattern`` (on, off, on, off, ...
    lengths along the line, in its units) inks, starting with a dash at its first point."""
    seg = np.diff(pts, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(length)])
    period = float(sum(pattern))
    if cum[-1] <= 0.0 or period <= 0.0:
        return [pts]
    # every dash's start and end along the line
    starts_in = np.cumsum([0.0] + list(pattern))[:-1][0::2]
    ons = np.asarray(pattern[0::2])
    k = np.arange(int(cum[-1] // period) + 1)[:, None] * period
    a = (k + starts_in[None, :]).ravel()
    e = np.minimum((k + starts_in[None, :] + ons[None, :]).ravel(), cum[-1])
    keep = a < cum[-1]
    out = []
    for s0, s1 in zip(a[keep].tolist(), e[keep].tolist()):
        inner = np.flatnonzero((cum > s0) & (cum < s1))
        where = np.concatenate([[s0], cum[inner], [s1]])
        out.append(np.column_stack([np.interp(where, cum, pts[:, 0]), np.interp(where, cum, pts[:, 1])]))
    return out
