"""The plots' Pillow charts (planner.outputs.chart): ticks as matplotlib's MaxNLocator places
them, the column envelope against a per-column loop, dashes against their pattern, and the PNGs
read back: each curve's pixels where its data map, the panels' frames where they are said to be,
a long plan's thinned line with the ink of the full one, the profile plot's marks at the
waypoints; neither plot imports matplotlib."""

import threading

import numpy as np
import pytest
from PIL import Image

from planner.outputs import chart, plots


@pytest.mark.parametrize("seed", range(4))
def test_ticks_are_matplotlibs(seed):
    from matplotlib.ticker import MaxNLocator
    rng = np.random.default_rng(seed)
    for _ in range(250):
        lo = float(rng.uniform(-1, 1) * 10.0 ** rng.integers(-3, 5))
        hi = lo + float(10.0 ** rng.uniform(-3, 5))
        most = int(rng.integers(1, 10))
        ref = MaxNLocator(nbins=most, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
        span = hi - lo
        ref = ref[(ref >= lo - 1e-10 * span) & (ref <= hi + 1e-10 * span)]    # what an axis draws of them
        got = chart.nice_ticks(lo, hi, most)
        tol = 1e-9 * span + 1e-12 * max(abs(lo), abs(hi))
        assert len(got) == len(ref) and np.allclose(got, ref, rtol=0, atol=tol), (lo, hi, most, got, ref)


def test_tick_labels():
    assert chart.tick_labels(np.array([-150.0, -100.0, -50.0, 0.0, 50.0])) == ["-150", "-100", "-50", "0", "50"]
    assert chart.tick_labels(np.array([0.0, 2.5, 5.0])) == ["0.0", "2.5", "5.0"]
    assert chart.tick_labels(np.array([-0.05, 0.0, 0.05])) == ["-0.05", "0.00", "0.05"]
    assert chart.tick_labels(np.arange(3) * 0.1 - 0.1) == ["-0.1", "0.0", "0.1"]      # -1.4e-17 is 0
    assert chart.tick_labels(np.array([7.0])) == ["7"]


def test_data_limits():
    assert chart.data_limits(0.0, 10.0) == (-0.5, 10.5)
    assert chart.data_limits(3.0, 3.0) == (2.0, 4.0)
    assert chart.data_limits(100.0, 100.0) == (95.0, 105.0)


@pytest.mark.parametrize("seed", range(3))
def test_column_envelope_keeps_each_columns_extremes_in_order(seed):
    rng = np.random.default_rng(seed)
    n, columns = 5000, 97
    x = np.sort(rng.uniform(0.0, 3.0, n))
    y = np.cumsum(rng.normal(size=n))
    y[rng.integers(0, n, 20)] += 50.0            # spikes: the extremes must survive
    xe, ye = chart.column_envelope(x, y, 0.0, 3.0, columns)
    want_x, want_y = [], []
    for c in range(columns):                      # the plain loop: each column's samples in order
        k = np.flatnonzero(np.clip((x / 3.0 * columns).astype(int), 0, columns - 1) == c)
        if len(k) == 0:
            continue
        i_min, i_max = k[np.argmin(y[k])], k[np.argmax(y[k])]
        want_x += [(c + 0.5) * 3.0 / columns] * 2
        want_y += [y[i_min], y[i_max]] if i_min <= i_max else [y[i_max], y[i_min]]
    assert np.allclose(xe, want_x, rtol=0, atol=1e-12)
    assert np.array_equal(ye, np.array(want_y))


def _synthetic(n: int = 3000, freq: float = 1.0) -> dict:
    t = np.linspace(0.0, 4.0, n)
    q = 80.0 * np.sin(freq * 2.0 * np.pi * t / 4.0) + 10.0
    qd = np.gradient(q, t)
    return {"t": t, "q_deg": q[:, None], "qd_deg_s": qd[:, None], "tcp_mm_s": np.abs(qd) * 3.0,
            "joint_names": ["J1"], "feeds": [(150.0, 1.0, 2.0)], "t_ends": np.array([1.0, 2.0, 4.0]),
            "labels": ["0", "1", "home"], "title": "synthetic"}


def _near(img: np.ndarray, color, tol: float = 70.0) -> np.ndarray:
    return np.linalg.norm(img.astype(float) - np.array(color, dtype=float), axis=2) < tol


def test_each_curve_is_drawn_where_its_data_map(tmp_path):
    d = _synthetic()
    panels = plots.draw_joints(d, tmp_path / "j.png")
    img = np.asarray(Image.open(tmp_path / "j.png").convert("RGB"))
    assert img.shape == (plots.JOINTS_SIZE[1], plots.JOINTS_SIZE[0], 3)
    for p, y, color in ((panels[0], d["q_deg"][:, 0], chart.TAB10[0]), (panels[1], d["qd_deg_s"][:, 0], chart.TAB10[0]),
                        (panels[2], d["tcp_mm_s"], (38, 38, 38))):
        l, t, r, b = p.box
        assert p.ylim[0] < y.min() and y.max() < p.ylim[1]
        hit = _near(img, color)
        checked = 0
        for col in range(int(l) + 60, int(r) - (260 if p is panels[2] else 60), 37):   # away from the ends, the legend
            tc = p.xlim[0] + (col + 0.5 - l) / (r - l) * (p.xlim[1] - p.xlim[0])
            slope = abs(np.interp(tc + 1e-3, d["t"], y) - np.interp(tc - 1e-3, d["t"], y)) / 2e-3
            if slope * (p.xlim[1] - p.xlim[0]) / (r - l) > 2.0 * (p.ylim[1] - p.ylim[0]) / (b - t):
                continue                                          # steeper than 2 px a column: a long stroke
            rows = np.flatnonzero(hit[int(t) + 2:int(b) - 1, col]) + int(t) + 2
            _, want = p.px(tc, np.interp(tc, d["t"], y))
            assert len(rows), (p.box, col)
            assert abs(rows.mean() + 0.5 - float(want)) < 1.5, (p.box, col, rows, want)
            checked += 1
        assert checked >= 10
    # the feed: red dashes at 150 mm/s between 1 s and 2 s, none outside
    p = panels[2]
    red = _near(img, chart.TAB10[3], 60.0)
    (x0, x1), (yf, _) = p.px([1.0, 2.0], [150.0, 150.0])
    row = red[int(round(float(yf) - 0.5)) - 1:int(round(float(yf) - 0.5)) + 2].any(axis=0)
    inside = row[int(x0) + 2:int(x1) - 2]
    assert 0.55 < inside.mean() < 0.9          # dashes: 3.7 on, 1.6 off (matplotlib's "--")
    assert not row[int(p.box[0]) + 2:int(x0) - 3].any()


def test_the_frames_are_where_the_panels_say(tmp_path):
    panels = plots.draw_joints(_synthetic(), tmp_path / "j.png")
    img = np.asarray(Image.open(tmp_path / "j.png").convert("L")).astype(int)
    for p in panels:
        l, t, r, b = (int(v) for v in p.box)
        assert (l, t, r, b) == p.box
        for row in (t, b):          # a dark line along the top and the bottom edges
            assert (img[row, l + 5:r - 5] < 60).mean() > 0.97, (p.box, row)
            assert (img[row + (3 if row == t else -3), l + 5:r - 5] > 60).mean() > 0.5     # inside: not a thick line
        for col in (l, r):
            assert (img[t + 5:b - 5, col] < 60).mean() > 0.97, (p.box, col)
    assert [p.box[1] < q.box[1] for p, q in zip(panels, panels[1:])] == [True, True]


def test_a_long_plan_is_drawn_with_the_ink_of_its_full_line(tmp_path, monkeypatch):
    d = _synthetic(n=120_000, freq=40.0)            # more samples than 4 a drawn pixel column
    top = plots.draw_joints(d, tmp_path / "thin.png")[0]
    real = chart.column_envelope
    monkeypatch.setattr(chart, "column_envelope", lambda x, y, *a: (x, y))    # every sample drawn
    plots.draw_joints(d, tmp_path / "full.png")
    monkeypatch.setattr(chart, "column_envelope", real)
    a = _near(np.asarray(Image.open(tmp_path / "thin.png").convert("RGB")), chart.TAB10[0])
    b = _near(np.asarray(Image.open(tmp_path / "full.png").convert("RGB")), chart.TAB10[0])
    l, t, r, bot = (int(v) for v in top.box)
    a, b = a[t + 2:bot - 1, l + 2:r - 1], b[t + 2:bot - 1, l + 2:r - 1]      # the top panel's inside
    cols = b.any(axis=0) & a.any(axis=0)
    assert cols.mean() > 0.85 and (a.any(axis=0) == b.any(axis=0)).mean() > 0.99
    rows = np.arange(a.shape[0])[:, None]

    def extent(m):                                  # each column's topmost and lowest inked row
        return np.where(m, rows, 10**6).min(axis=0)[cols], np.where(m, rows, -1).max(axis=0)[cols]
    (ta, ba), (tb, bb) = extent(a), extent(b)
    assert np.mean(np.abs(ta - tb) <= 2) > 0.98 and np.mean(np.abs(ba - bb) <= 2) > 0.98


def test_bad_data_is_refused_before_a_file_is_written(tmp_path):
    d = dict(_synthetic(), q_deg=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="draw_joints: expected t"):
        plots.draw_joints(d, tmp_path / "j.png")
    assert list(tmp_path.iterdir()) == []


def test_dashes_follow_their_pattern():
    pts = np.array([[0.0, 0.0], [27.0, 36.0], [27.0, 96.0]])           # 45 then 60 long
    pieces = chart._dashed(pts, [7.0, 3.0])
    lengths = [float(np.hypot(*np.diff(pc, axis=0).T).sum()) for pc in pieces]
    assert len(pieces) == 11                                            # dashes start at 0, 10, ..., 100
    assert np.allclose(lengths, [7.0] * 10 + [5.0], atol=1e-9)          # the last one cut at the end, 105
    assert len(pieces[4]) == 3 and np.allclose(pieces[4][1], [27.0, 36.0])   # 40..47 turns the corner at 45
    assert np.allclose(pieces[5][0], [27.0, 41.0])                                # 50: 5 up the second leg
    for pc in pieces:                            # every point on the polyline
        on_first = np.isclose(pc[:, 1], pc[:, 0] * 4 / 3) & (pc[:, 0] <= 27 + 1e-9)
        on_second = np.isclose(pc[:, 0], 27.0) & (pc[:, 1] >= 36 - 1e-9)
        assert (on_first | on_second).all()


def test_the_profile_plot_marks_each_waypoint_where_its_joints_map(tmp_path):
    from pathlib import Path

    from planner.job import load_job
    from planner.pipeline import run_selection
    job = load_job(Path(__file__).resolve().parents[2] / "experiments" / "jobs" / "paper_box.toml")
    reps = [run_selection(job, name) for name in ("paper", "wrist-averse")]
    panels = plots.plot_profiles(reps, tmp_path / "p.png")
    img = np.asarray(Image.open(tmp_path / "p.png").convert("RGB"))
    assert img.shape == (plots.PROFILES_SIZE[1], plots.PROFILES_SIZE[0], 3) and len(panels) == 6
    last = reps[-1]                                  # drawn last: its marks are on top
    q = np.degrees(np.vstack([last.q_start, last.selection.q]))
    hit = _near(img, chart.TAB10[1], 60.0)
    for j, p in enumerate(panels):
        X, Y = p.px(np.arange(len(q)), q[:, j])
        for k, (x, y) in enumerate(zip(X, Y)):
            if k == 0 and j == 0:
                continue                             # under the legend
            r, c = int(round(float(y))), int(round(float(x)))
            box = hit[r - 2:r + 2, c - 2:c + 2]      # the 4 x 4 pixels around the point
            assert box.mean() > 0.6, (j, k, x, y)    # the mark's core, 4.6 px across


def test_neither_plot_imports_matplotlib(tmp_path):
    import json
    import subprocess
    import sys
    from pathlib import Path
    code = ("import json, sys\n"
            "from planner.job import load_job\n"
            "from planner.outputs import plots\n"
            "from planner.pipeline import plan, run_selection\n"
            "p = plan(load_job('experiments/jobs/paper_box.toml'))\n"
            f"plots.joints_png(p, {str(tmp_path / 'j.png')!r})\n"
            f"plots.plot_profiles([run_selection(p.selection.job, n) for n in ('paper', 'uniform')], {str(tmp_path / 'p.png')!r})\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=Path(__file__).resolve().parents[2], timeout=300)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout.strip().splitlines()[-1]) == []
    assert (tmp_path / "j.png").read_bytes()[:8] == (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_without_freetype_the_plots_use_the_bitmap_font(tmp_path, monkeypatch):
    """A Pillow built without FreeType cannot size its default font (load_default(size) raises
    ImportError; load_default() is the bitmap font): the charts fall back to it, drawn at its own
    size, and still write both PNGs."""
    from pathlib import Path

    from PIL import ImageFont

    from planner.job import load_job
    from planner.pipeline import run_selection

    def no_freetype(size=None):
        if size is not None:
            raise ImportError("The _imagingft C module is not installed")
        return ImageFont.load_default_imagefont()

    def no_truetype(*a, **k):
        raise ImportError("The _imagingft C module is not installed")
    monkeypatch.setattr(ImageFont, "load_default", no_freetype)
    monkeypatch.setattr(ImageFont, "truetype", no_truetype)
    monkeypatch.setattr(chart, "_FONTS", threading.local())     # none of the fonts loaded before
    plots.draw_joints(_synthetic(), tmp_path / "j.png")
    job = load_job(Path(__file__).resolve().parents[2] / "experiments" / "jobs" / "paper_box.toml")
    plots.plot_profiles([run_selection(job, "paper")], tmp_path / "p.png")
    for name in ("j.png", "p.png"):
        img = np.asarray(Image.open(tmp_path / name).convert("L"))
        assert img.shape[0] > 500 and (img < 100).mean() > 0.002     # frames, curves and text drawn
    c = chart.Chart(10, 10)
    assert c.text_width("0123456789") > 40         # the bitmap font's 6 px a digit in the output, not half


def test_the_charts_font_draws_the_letters_of_job_names(tmp_path, monkeypatch):
    """DejaVu Sans (matplotlib's font file, found without importing matplotlib) draws letters
    beyond ASCII that job and waypoint names hold (not the box of a missing glyph); without the
    file the charts use Pillow's default font and still draw."""
    path = chart.font_file()
    assert path is not None and path.endswith("DejaVuSans.ttf")
    f = chart.Chart(10, 10).font(13)
    box = bytes(f.getmask("\U000e0000"))            # a code point no font has: the missing-glyph box
    for letter in ("A", "\u00c4", "\u03a9", "\u0416"):  # A, A-umlaut, Omega, Cyrillic Zhe
        assert bytes(f.getmask(letter)) != box, letter
    monkeypatch.setattr(chart, "font_file", lambda: None)
    monkeypatch.setattr(chart, "_FONTS", threading.local())
    plots.draw_joints(_synthetic(), tmp_path / "j.png")
    assert (tmp_path / "j.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fonts_are_loaded_once_per_thread_for_every_chart(monkeypatch):
    """warm() loads the fonts for the charts drawn later in the thread (the plot worker warms
    before the plan arrives); another thread loads its own (a FreeType face is not shared)."""
    from PIL import ImageFont
    monkeypatch.setattr(chart, "_FONTS", threading.local())
    loads = []
    real = ImageFont.truetype
    monkeypatch.setattr(ImageFont, "truetype", lambda *a, **k: loads.append(a) or real(*a, **k))
    chart.Chart(1, 1).warm()
    assert len(loads) == len(chart.FONT_SIZES)
    c = chart.Chart(10, 10)
    assert c.font(13) is chart.Chart(1, 1).font(13) and len(loads) == len(chart.FONT_SIZES)
    other = []
    t = threading.Thread(target=lambda: other.append(chart.Chart(1, 1).font(13)))
    t.start()
    t.join()
    assert other[0] is not c.font(13) and len(loads) == len(chart.FONT_SIZES) + 1
