"""PNG plots, drawn by matplotlib's Agg canvas directly (imported only here, on first use).

No ``pyplot``: a :class:`matplotlib.figure.Figure` on a
:class:`matplotlib.backends.backend_agg.FigureCanvasAgg` draws the same figure without pyplot's
import (its backend machinery, colormaps and styles: about half of matplotlib's import) and
without touching the process's global backend or figure registry. The per-waypoint marks are one
collection per panel rather than one artist per waypoint, so a long job does not draw thousands
of artists.
"""

from __future__ import annotations

import numpy as np

from ..atomic import atomic_path


def _figure(**kw):
    """A new figure on its own Agg canvas (matplotlib imported here, on first use)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def warm() -> None:
    """Import the drawing and load its font, without drawing anything that is kept (the plot
    worker's start, :mod:`planner.outputs.plot_worker`)."""
    import io
    fig = _figure(figsize=(1, 1))
    fig.text(0.5, 0.5, "0")
    fig.savefig(io.BytesIO(), dpi=10, format="png")


def _save(fig, path) -> None:
    """Write the figure as PNG through a temporary file renamed into place."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")


def plot_profiles(reports, path) -> None:
    """Joint paths (deg) per weight profile, one panel per joint, waypoints on the x axis."""
    ok = [r for r in reports if r.selection.status == "ok"]
    names = reports[0].robot.joint_names
    fig = _figure(figsize=(13, 6.5))
    axes = fig.subplots(2, 3, sharex=True)
    x = np.arange(len(reports[0].job.waypoints) + 1)
    labels = ["start"] + [wp.name or str(i + 1) for i, wp in enumerate(reports[0].job.waypoints)]
    styles = ["-", "--", ":", "-."]
    for j, ax in enumerate(axes.flat):
        for n, rep in enumerate(ok):   # identical paths stay visible: wide solid under thin dashed
            joints = np.degrees(np.vstack([rep.q_start, rep.selection.q]))
            ax.plot(x, joints[:, j], marker="o", ms=3, lw=max(1.0, 3.5 - 0.6 * n), ls=styles[n % 4],
                    label=rep.profile.name)
        ax.set_title(names[j])
        ax.grid(alpha=0.3)
        ax.set_ylabel("deg")
        if j >= 3:
            ax.set_xticks(x if len(x) <= 20 else x[:: max(1, len(x) // 10)])
            if len(x) <= 20:
                ax.set_xticklabels(labels, rotation=45, ha="right", fontsize=7)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(f"{reports[0].job.name}: joint paths per weight profile ({reports[0].robot.title})")
    fig.tight_layout()
    _save(fig, path)


#: the joint plot's margins and gap (figure fractions): what ``tight_layout`` gave on the paper job
#: and on random jobs (left 0.076, right 0.986, bottom 0.065, top 0.907, hspace 0.083-0.091), a
#: little wider on the left for longer tick labels; fixed, since ``tight_layout`` costs a third of
#: the drawing (it lays out every text once more)
JOINTS_MARGINS = {"left": 0.08, "right": 0.986, "bottom": 0.065, "top": 0.907, "hspace": 0.09}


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


def joints_panels():
    """The joint plot's figure and its three empty panels (angles, velocities, TCP speed): the
    part of :func:`draw_joints` that needs no data, which the plot worker builds while it waits
    for the plan (:mod:`planner.outputs.plot_worker`; the same figure either way)."""
    fig = _figure(figsize=(11, 9))
    return fig, tuple(fig.subplots(3, 1, sharex=True, height_ratios=[3, 2, 2]))


def draw_joints(d: dict, path, panels=None) -> None:
    """The joint plot of :func:`joints_data`'s ``d`` as a PNG at ``path`` (:func:`joints_png`),
    on ``panels`` (a fresh :func:`joints_panels`, used once) or on new ones."""
    t = d["t"]
    fig, (ax1, ax2, ax3) = panels if panels is not None else joints_panels()
    for j, name in enumerate(d["joint_names"]):
        ax1.plot(t, d["q_deg"][:, j], lw=1.4, label=name)
        ax2.plot(t, d["qd_deg_s"][:, j], lw=1.2, label=name)
    ax3.plot(t, d["tcp_mm_s"], lw=1.3, color="0.15", label="TCP speed")
    if d["feeds"]:                  # every linear move's feed over its duration: one collection
        f, t0, t1 = (np.array(c) for c in zip(*d["feeds"]))
        ax3.hlines(f, t0, t1, colors="tab:red", linestyles="--", lw=1.2, label="programmed feed (MOVL)")
    tw, labels = d["t_ends"], d["labels"]
    for ax in (ax1, ax2, ax3):      # the moves' ends: one collection per panel, full height
        ax.vlines(tw, 0.0, 1.0, transform=ax.get_xaxis_transform(), colors="0.75", lw=0.8, zorder=0)
    if len(tw) <= 40:
        top = ax1.get_ylim()[1]
        for k, tk in enumerate(tw):
            ax1.annotate(labels[k], (tk, top), fontsize=7, ha="center", va="bottom")
    ax1.set_ylabel("joint angle (deg)")
    ax2.set_ylabel("joint velocity (deg/s)")
    ax3.set_ylabel("TCP speed (mm/s)")
    ax3.set_xlabel("time (s)")
    ax1.legend(ncol=6, fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.04))
    ax3.legend(fontsize=8, loc="upper right")
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3)
    fig.suptitle(d["title"], y=0.995)
    fig.subplots_adjust(**JOINTS_MARGINS)
    _save(fig, path)
