"""The trajectory CSV's rows (planner/outputs/export.py csv_rows) are numpy's savetxt text with
fmt="%.10g", byte for byte, on random data and the edges (signed zero, tiny and huge numbers,
integers, non-finite values)."""

import io

import numpy as np

from planner.outputs.export import csv_rows


def _savetxt(data):
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", fmt="%.10g")
    return buf.getvalue()


def test_csv_rows_are_savetxts_text():
    rng = np.random.default_rng(3)
    edge = np.array([0.0, -0.0, 1e-300, -1e300, 123456789012.0, 0.1, 2.5, -7.0, 1e16, np.nan, np.inf, -np.inf])
    for shape in ((1, 1), (1, 23), (7, 3), (1999, 23), (50, 12)):
        data = rng.normal(size=shape) * 10.0 ** rng.uniform(-12, 12, shape)
        data.ravel()[: min(data.size, edge.size)] = edge[: min(data.size, edge.size)]
        assert csv_rows(data) == _savetxt(data), shape
    assert csv_rows(np.zeros((0, 23))) == _savetxt(np.zeros((0, 23)))


def test_the_csv_in_blocks_is_one_call_over_every_sample(tmp_path, monkeypatch):
    """The trajectory CSV computed and written a block of samples at a time (several blocks and a
    partial one) is the text of one batched call over every sample, and the file is that text."""
    from pathlib import Path

    import kinematics
    from kinematics.transforms import matrix_to_quat
    from planner.job import load_job
    from planner.outputs import export
    from planner.pipeline import plan
    p = plan(load_job(Path(__file__).resolve().parents[2] / "experiments" / "jobs" / "paper_box.toml"))
    robot, traj = p.selection.robot, p.trajectory
    monkeypatch.setattr(export, "CSV_BLOCK", 700)             # the paper job's 1,999 samples: 3 blocks
    T = kinematics.fk(robot, traj.q)
    data = np.column_stack([traj.t, np.degrees(traj.q), np.degrees(traj.qd), T[:, :3, 3] * 1000.0,
                            export.tcp_speeds(robot, traj) * 1000.0, matrix_to_quat(T[:, :3, :3])])
    want = ",".join(export.CSV_HEADER) + "\n" + _savetxt(data)
    assert len(traj.t) > 2 * 700 and export.trajectory_csv(robot, traj) == want
    with open(tmp_path / "t.csv", "w") as f:
        export.write_trajectory_csv(f, robot, traj)
    assert (tmp_path / "t.csv").read_text() == want
