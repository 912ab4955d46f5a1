"""The joint plot on panels built before the data (what the plot worker does while the plan is
made) is the plot drawn on new panels, byte for byte, whatever was drawn in between."""

from pathlib import Path

from planner.job import load_job
from planner.outputs import plots
from planner.pipeline import plan

JOB = Path(__file__).resolve().parents[2] / "experiments" / "jobs" / "paper_box.toml"


def test_prebuilt_panels_draw_the_same_png(tmp_path):
    p = plan(load_job(JOB))
    data = plots.joints_data(p)
    plots.warm()
    panels = plots.joints_panels()                # as the worker: before the data, after warm()
    plots.draw_joints(data, tmp_path / "between.png")         # another figure drawn in between
    plots.draw_joints(data, tmp_path / "prebuilt.png", panels)
    plots.joints_png(p, tmp_path / "fresh.png")
    fresh = (tmp_path / "fresh.png").read_bytes()
    assert fresh[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "prebuilt.png").read_bytes() == fresh
    assert (tmp_path / "between.png").read_bytes() == fresh
