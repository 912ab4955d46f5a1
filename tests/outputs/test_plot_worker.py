"""The joint plot drawn by the helper process (planner.outputs.plot_worker) is the in-process
one, byte for byte; its failures fail the output set; without it the PNG is drawn in-process;
write_outputs reports each file's time when asked."""

from pathlib import Path

import numpy as np
import pytest

from planner.job import load_job
from planner.outputs import plots
from planner.outputs.files import write_outputs
from planner.outputs.plot_worker import PlotWorker
from planner.pipeline import plan

JOB = Path(__file__).resolve().parents[2] / "experiments" / "jobs" / "paper_box.toml"


@pytest.fixture(scope="module")
def paper_plan():
    return plan(load_job(JOB))


def test_worker_png_is_the_in_process_png_byte_for_byte(paper_plan, tmp_path):
    plots.joints_png(paper_plan, tmp_path / "here.png")
    with PlotWorker() as w:
        assert w.ready()
        files = write_outputs(paper_plan, tmp_path / "o", plotter=w)
        req = w._req
    assert req is not None and not Path(req).exists()        # the request's pickle is removed
    here = (tmp_path / "here.png").read_bytes()
    assert (tmp_path / "o" / "joints.png").read_bytes() == here
    assert here[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(f.name for f in files) == ["joints.png", "plan.json", "program.nc", "trajectory.csv", "trajectory.mcap"]


def test_joints_data_is_what_the_plan_says(paper_plan):
    d = plots.joints_data(paper_plan)
    traj = paper_plan.trajectory
    assert np.array_equal(d["t"], traj.t)
    assert np.allclose(d["q_deg"], traj.q * 180.0 / np.pi, rtol=0, atol=1e-12)
    assert np.allclose(d["qd_deg_s"], traj.qd * 180.0 / np.pi, rtol=0, atol=1e-12)
    # TCP speed from a finite difference of the TCP positions (forward kinematics), independent of tcp_velocity
    import kinematics
    p = kinematics.fk(paper_plan.selection.robot, traj.q)[:, :3, 3] * 1000.0
    fd = np.linalg.norm(np.gradient(p, traj.t, axis=0), axis=1)
    assert np.max(np.abs(fd[2:-2] - d["tcp_mm_s"][2:-2])) < 0.02 * max(1.0, float(fd.max()))
    assert len(d["t_ends"]) == len(d["labels"]) == len(traj.waypoint_sample)
    assert d["labels"][-1] == "home" and d["labels"][0] == "0"
    assert d["feeds"] == []                  # the paper job has no linear move


def test_a_failing_worker_fails_the_set_and_leaves_nothing(paper_plan, tmp_path, monkeypatch):
    bad = dict(plots.joints_data(paper_plan), q_deg=np.zeros((3, 2)))     # cannot be plotted: wrong shape
    monkeypatch.setattr(plots, "joints_data", lambda p: bad)
    with PlotWorker() as w:
        with pytest.raises(RuntimeError, match="plot worker failed"):
            write_outputs(paper_plan, tmp_path / "o", plotter=w)
    assert not (tmp_path / "o").exists()
    assert [x.name for x in tmp_path.iterdir()] == []       # no temporary folder either


def test_a_dead_worker_means_the_png_is_drawn_here(paper_plan, tmp_path):
    w = PlotWorker()
    w.close()                                # stopped before any request
    assert not w.ready()
    write_outputs(paper_plan, tmp_path / "o", plotter=w)
    plots.joints_png(paper_plan, tmp_path / "here.png")
    assert (tmp_path / "o" / "joints.png").read_bytes() == (tmp_path / "here.png").read_bytes()


def test_an_unused_worker_is_stopped():
    with PlotWorker() as w:
        proc = w.proc
    assert proc is not None and proc.returncode is not None


def test_write_outputs_reports_each_files_seconds(paper_plan, tmp_path):
    sec: dict = {}
    write_outputs(paper_plan, tmp_path / "o", seconds=sec)
    assert set(sec) == {"program.nc", "trajectory.csv", "trajectory.mcap", "joints.png", "plan.json", "commit"}
    assert all(v >= 0.0 for v in sec.values())


def test_second_core_free_follows_the_cpus_and_the_load(monkeypatch):
    import os

    from planner.outputs import plot_worker
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.setattr(os, "getloadavg", lambda: (0.4, 0.0, 0.0))
    assert plot_worker.second_core_free()
    monkeypatch.setattr(os, "getloadavg", lambda: (1.5, 0.0, 0.0))      # both cores busy on average
    assert not plot_worker.second_core_free()
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    monkeypatch.setattr(os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert not plot_worker.second_core_free()                            # one CPU: nothing to overlap on


def test_a_canvas_made_before_the_data_draws_the_same_png(paper_plan, tmp_path):
    """The blank canvas the worker makes while it waits (plots.joints_canvas), after warm() and
    with another plot drawn in between, gives the PNG of a fresh one, byte for byte."""
    data = plots.joints_data(paper_plan)
    plots.warm()
    canvas = plots.joints_canvas()
    plots.draw_joints(data, tmp_path / "between.png")
    plots.draw_joints(data, tmp_path / "prebuilt.png", canvas)
    plots.joints_png(paper_plan, tmp_path / "fresh.png")
    fresh = (tmp_path / "fresh.png").read_bytes()
    assert fresh[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "prebuilt.png").read_bytes() == fresh == (tmp_path / "between.png").read_bytes()


def test_a_long_plans_csv_is_written_by_the_worker_the_same(paper_plan, tmp_path, monkeypatch):
    """Above files.CSV_BY_WORKER samples the worker writes the trajectory CSV too: the same text
    as in-process, its time under the hand-over's and the wait's names; a failure there fails
    the set and leaves nothing."""
    from planner.outputs import export, files
    monkeypatch.setattr(files, "CSV_BY_WORKER", 100)           # the paper job's 1,999 samples: by the worker
    sec: dict = {}
    with PlotWorker() as w:
        write_outputs(paper_plan, tmp_path / "o", plotter=w, seconds=sec)
    assert (tmp_path / "o" / "trajectory.csv").read_text() == export.trajectory_csv(paper_plan.selection.robot,
                                                                                    paper_plan.trajectory)
    assert "trajectory.csv" not in sec and "joints.png (handed over) and trajectory.csv" in sec
    monkeypatch.setattr(export, "csv_array", lambda robot, traj: np.zeros(5))       # rows that cannot be written
    with PlotWorker() as w:
        with pytest.raises(RuntimeError, match="plot worker failed"):
            write_outputs(paper_plan, tmp_path / "bad", plotter=w)
    assert not (tmp_path / "bad").exists()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["o"]
