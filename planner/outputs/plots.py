"""PNG plots, drawn with Pillow by :mod:`planner.outputs.chart`: the joint plot of every plan
(:func:`joints_png`) and the joint paths per weight profile of ``sixr compare-weights --plot``
(:func:`plot_profiles`).

Both were matplotlib figures; the joint plot is on the cold path of every ``sixr plan`` and of
the service's jobs, where matplotlib's import and drawing (0.45 s) were most of a cold plan, and
the profile plot took 1.0 s of a ``compare-weights --plot`` (import, layout, drawing). They keep
the figures' sizes, layouts, colours and line styles (the figures are in
:mod:`planner.outputs.chart`).
"""

from __future__ import annotations

import numpy as np


def warm() -> None:
    """Import the drawing, its PNG writer and its fonts, without drawing anything that is kept
    (the plot worker's start, :mod:`planner.outputs.plot_worker`). ``PIL.Image.preinit`` imports
    Pillow's five common format plugins, which its first ``save`` would otherwise import (9 ms)."""
    from PIL import Image

    from .chart import Chart
    Image.preinit()
    Chart(1, 1).warm()


#: the profile plot: its size (output pixels: the 13 x 6.5 inch figure at 110 dpi it was under
#: matplotlib) and its margins and gaps (output pixels, what matplotlib's tight_layout gave)
PROFILES_SIZE = (1430, 715)
PROFILES_BOX = {"left": 92, "right": 1414, "top": 75, "bottom": 642, "wgap": 88, "hgap": 58}
#: at most this many waypoints are labelled by name on the x axis (else every tenth, by number)
PROFILES_NAMED = 20


def profiles_boxes() -> list[tuple[float, float, float, float]]:
    """The profile plot's six panel boxes, output pixels ``(left, top, right, bottom)``, row by row."""
    m = PROFILES_BOX
    w = (m["right"] - m["left"] - 2 * m["wgap"]) / 3
    h = (m["bottom"] - m["top"] - m["hgap"]) / 2
    return [(m["left"] + c * (w + m["wgap"]), m["top"] + r * (h + m["hgap"]),
             m["left"] + c * (w + m["wgap"]) + w, m["top"] + r * (h + m["hgap"]) + h) for r in range(2) for c in range(3)]


def plot_profiles(reports, path) -> list:
    """Joint paths (deg) per weight profile, one panel per joint, waypoints on the x axis: the
    profiles that selected a path, each a line style, the widest first, so that identical paths
    stay visible (wide solid under thin dashed). Returns the six :class:`planner.outputs.chart.Panel`."""
    from .chart import TAB10, Chart
    ok = [r for r in reports if r.selection.status == "ok"]
    names = reports[0].robot.joint_names
    x = np.arange(len(reports[0].job.waypoints) + 1, dtype=float)
    labels = ["start"] + [wp.name or str(i + 1) for i, wp in enumerate(reports[0].job.waypoints)]
    named = len(x) <= PROFILES_NAMED
    ticks = x if named else x[:: max(1, len(x) // 10)]
    # profile n's colour, width (px: 3.5 pt less 0.6 pt a profile, at least 1 pt, at 110 dpi), line style, marker
    looks = [(TAB10[n % 10], max(1.0, 3.5 - 0.6 * n) * 110 / 72, ("-", "--", ":", "-.")[n % 4], 4.6) for n in range(len(ok))]
    paths = [np.degrees(np.vstack([rep.q_start, rep.selection.q])) for rep in ok]
    span = (x[0] - 0.05 * max(1.0, x[-1]), x[-1] + 0.05 * max(1.0, x[-1]))
    c = Chart(*PROFILES_SIZE)
    panels = []
    for j, box in enumerate(profiles_boxes()):
        ys = np.concatenate([q[:, j] for q in paths]) if paths else np.zeros(1)
        bottom = j >= 3
        p = c.panel(box, span, (ys.min(), ys.max()), xlabels=bottom, ylabel="deg", title=str(names[j]),
                    xticks=ticks, xticklabels=(labels if named else [str(int(v)) for v in ticks]),
                    label_angle=45.0 if (bottom and named) else 0.0)
        for q, (color, width, style, marker) in zip(paths, looks):
            c.line(p, x, q[:, j], color, width, style, marker)
        panels.append(p)
    if ok:
        c.legend(panels[0].box[0] + 6, panels[0].box[1] + 6, [(rep.profile.name, *look) for rep, look in zip(ok, looks)],
                 anchor="lt", columns=1)
    c.text(PROFILES_SIZE[0] / 2, 12, f"{reports[0].job.name}: joint paths per weight profile ({reports[0].robot.title})",
           px=16, anchor="ct")
    c.save(path)
    return panels


#: the joint plot: its size (output pixels: the 11 x 9 inch figure at 110 dpi it was under
#: matplotlib), its margins (figure fractions) and the gap between panels (a fraction of their mean
#: height), the panels' height ratios
JOINTS_SIZE = (1210, 990)
JOINTS_MARGINS = {"left": 0.08, "right": 0.986, "bottom": 0.065, "top": 0.907, "hspace": 0.09}
JOINTS_RATIOS = (3, 2, 2)


def joints_data(plan) -> dict:
    """What :func:`draw_joints` plots of a plan, as plain values (arrays, lists, strings), so that
    another process can draw it (:mod:`planner.outputs.plot_worker`): the sample times (s), the
    joints (deg), the joint velocities (deg/s), the TCP speed (mm/s), each linear move's feed
    (mm/s) with its start and end (s), the moves' end times and labels, the title."""
    from .export import move_rows, tcp_speeds
    traj, robot = plan.trajectory, plan.selection.robot
    feeds = [(row["feed_mm_s"], row["start_s"], row["start_s"] + row["duration_s"]) for row in move_rows(plan)
             if "feed_mm_s" in row]
    tw = traj.t[traj.waypoint_sample]
    labels = [m.replace("waypoints[", "").replace("]", "") if m != "return home" else "home" for m in traj.moves] \
        if len(traj.moves) == len(tw) else [str(k) for k in range(len(tw))]
    return {"t": np.asarray(traj.t), "q_deg": np.degrees(traj.q), "qd_deg_s": np.degrees(traj.qd),
            "tcp_mm_s": tcp_speeds(robot, traj) * 1000.0, "joint_names": [str(n) for n in robot.joint_names],
            "feeds": feeds, "t_ends": np.asarray(tw), "labels": labels,
            "title": f"{plan.selection.job.name}: {traj.mode}, cycle {traj.duration:.3f} s"}


def joints_png(plan, path) -> None:
    """Joint angles over time with the moves' ends marked (the paper's Figs. 19/23/27), joint
    velocities below, and the TCP speed with each linear move's programmed feed."""
    draw_joints(joints_data(plan), path)


def joints_boxes() -> list[tuple[float, float, float, float]]:
    """The joint plot's three panel boxes, output pixels ``(left, top, right, bottom)``, from
    :data:`JOINTS_SIZE`, :data:`JOINTS_MARGINS` and :data:`JOINTS_RATIOS`."""
    (W, H), m = JOINTS_SIZE, JOINTS_MARGINS
    left, right, top, bottom = m["left"] * W, m["right"] * W, (1 - m["top"]) * H, (1 - m["bottom"]) * H
    n = len(JOINTS_RATIOS)
    mean = (bottom - top) / (n + (n - 1) * m["hspace"])
    gap, unit = m["hspace"] * mean, n * mean / sum(JOINTS_RATIOS)
    boxes, y = [], top
    for r in JOINTS_RATIOS:
        boxes.append((left, y, right, y + r * unit))
        y += r * unit + gap
    return boxes


def joints_canvas():
    """A blank canvas of the joint plot's size (:class:`planner.outputs.chart.Chart`): the part of
    :func:`draw_joints` that needs no data (its 2x image allocated and filled, 10-15 ms), which
    the plot worker makes while it waits for the plan (the same PNG either way)."""
    from .chart import Chart
    return Chart(*JOINTS_SIZE)


def draw_joints(d: dict, path, canvas=None) -> list:
    """The joint plot of :func:`joints_data`'s ``d`` as a PNG at ``path`` (:func:`joints_png`),
    drawn with :mod:`planner.outputs.chart` on ``canvas`` (a fresh :func:`joints_canvas`, used
    once) or on a new one. Returns the three :class:`planner.outputs.chart.Panel` (angles,
    velocities, TCP speed): where each data value was drawn."""
    from .chart import TAB10
    t = np.asarray(d["t"], dtype=float)
    q, qd, v = (np.asarray(d[k], dtype=float) for k in ("q_deg", "qd_deg_s", "tcp_mm_s"))
    names, feeds, tw = d["joint_names"], d["feeds"], np.asarray(d["t_ends"], dtype=float)
    if t.ndim != 1 or len(t) == 0 or q.shape != (len(t), len(names)) or qd.shape != q.shape or v.shape != t.shape:
        raise ValueError(f"draw_joints: expected t (M,), q_deg and qd_deg_s (M, {len(names)}), tcp_mm_s (M,); "
                         f"got {t.shape}, {q.shape}, {qd.shape}, {v.shape}")
    span = (float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1.0)
    xlim = (span[0] - 0.05 * (span[1] - span[0]), span[1] + 0.05 * (span[1] - span[0]))
    speed = np.concatenate([v, [f[0] for f in feeds]]) if feeds else v
    c = canvas if canvas is not None else joints_canvas()
    b1, b2, b3 = joints_boxes()
    p1 = c.panel(b1, xlim, (q.min(), q.max()), xlabels=False, ylabel="joint angle (deg)", marks=tw)
    p2 = c.panel(b2, xlim, (qd.min(), qd.max()), xlabels=False, ylabel="joint velocity (deg/s)", marks=tw)
    p3 = c.panel(b3, xlim, (speed.min(), speed.max()), xlabels=True, ylabel="TCP speed (mm/s)",
                 xlabel="time (s)", marks=tw)
    # (colour, width px, line style, marker) of the joints' angles, the TCP speed, the feeds: lines and legends
    joint_looks = [(TAB10[j % 10], 1.8, "-", 0.0) for j in range(len(names))]
    speed_look, feed_look = ((38, 38, 38), 1.7, "-", 0.0), (TAB10[3], 1.6, "--", 0.0)
    for j, look in enumerate(joint_looks):
        c.line(p1, t, q[:, j], *look)
        c.line(p2, t, qd[:, j], look[0], 1.6)
    c.line(p3, t, v, *speed_look)
    for f, t0, t1 in feeds:         # every linear move's feed over its duration
        c.line(p3, np.array([t0, t1]), np.array([f, f]), *feed_look)
    if len(tw) <= 40:               # the moves' labels above the top panel
        X, _ = p1.px(tw, np.zeros(len(tw)))
        for k, x in enumerate(X):
            c.text(float(x), b1[1] - 2, str(d["labels"][k]), px=10, anchor="cb")
    c.legend((b1[0] + b1[2]) / 2, b1[1] - 16, [(n, *look) for n, look in zip(names, joint_looks)], anchor="cb")
    c.legend(b3[2] - 6, b3[1] + 6, [("TCP speed", *speed_look)] + ([("programmed feed (MOVL)", *feed_look)] if feeds else []),
             anchor="rt", columns=1)
    c.text(JOINTS_SIZE[0] / 2, 12, d["title"], px=16, anchor="ct")
    c.save(path)
    return [p1, p2, p3]
