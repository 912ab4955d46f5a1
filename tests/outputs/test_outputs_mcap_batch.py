"""The batch MCAP writer (planner.outputs.mcap_batch.BatchWriter) writes the same file, byte for
byte, as mcap-python's own Writer given the same records one message at a time (LibraryWriter,
the reference path, run here): the paper job's log (and one with a cell), and random files whose
chunks end anywhere (mid-row, after a single message, after a schema that alone fills a chunk),
with metadata and attachments between the messages. The files read back with mcap's reader and
its CRC checks."""

import dataclasses
import io
import tomllib
from pathlib import Path

import numpy as np
import pytest

from planner.job import load_job, parse_job
from planner.outputs.mcap_batch import BatchWriter, LibraryWriter
from planner.outputs.mcap_log import cell_shapes, mcap_plan_summary, write_mcap
from planner.outputs.files import programmed_lines
from planner.pipeline import plan

ROOT = Path(__file__).resolve().parents[2]
START_NS = 1_767_225_600_123_456_789


def _both(tmp_path, p, **extra):
    """The plan's log written by write_mcap both ways; returns the two files' bytes."""
    robot, traj = p.selection.robot, p.trajectory
    summary = mcap_plan_summary(robot, traj, extra={"cycle_time_s": float(traj.t[-1])})
    kw = dict(job=p.selection.user_job.model_dump(mode="json"), T_targets=p.selection.T_base_tcp, summary=summary,
              start_time_ns=START_NS, tcp_lines=programmed_lines(traj), **extra)
    out = []
    for lib in (False, True):
        path = tmp_path / f"{'library' if lib else 'batch'}.mcap"
        write_mcap(path, robot, traj, library_writer=lib, **kw)
        out.append(path.read_bytes())
    return out


def test_the_paper_log_is_the_librarys_byte_for_byte(tmp_path):
    p = plan(load_job(ROOT / "experiments/jobs/paper_box.toml"))
    batch, library = _both(tmp_path, p)
    assert len(batch) > 500_000 and batch == library


def test_a_log_with_a_cell_and_a_short_trajectory_is_the_librarys(tmp_path):
    job = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())
    job["tool"]["radius_mm"] = 20.0
    job["obstacles"] = [{"name": "table", "shape": "box", "size_mm": [300.0, 600.0, 40.0], "xyz_mm": [550.0, 0.0, 300.0]},
                        {"name": "ball", "shape": "sphere", "radius_mm": 80.0, "xyz_mm": [-400.0, -300.0, 900.0]}]
    p = plan(parse_job(job))
    batch, library = _both(tmp_path, p, cell=cell_shapes(p.selection.cell))
    assert batch == library
    short = dataclasses.replace(p.trajectory, t=p.trajectory.t[:3], q=p.trajectory.q[:3], qd=p.trajectory.qd[:3])
    batch, library = _both(tmp_path, dataclasses.replace(p, trajectory=short))
    assert batch == library


def _script(rng):
    """A random sequence of writer calls: schemas (one may alone be larger than a chunk),
    channels, single messages, blocks of rows on several channels with random lengths, times
    (not sorted), publish times and sequences, metadata and attachments in between."""
    calls = [("start", dict(profile=str(rng.integers(100)), library="lib é"))]
    n_schemas = int(rng.integers(1, 4))
    for s in range(n_schemas):
        size = int(rng.choice([10, 300, 5000]))
        calls.append(("register_schema", dict(name=f"s{s}", encoding="jsonschema", data=bytes(rng.integers(0, 256, size, dtype=np.uint8)))))
    n_channels = int(rng.integers(1, 6))
    for c in range(n_channels):
        meta = {"k": "v" * int(rng.integers(0, 4))} if rng.random() < 0.3 else {}
        calls.append(("register_channel", dict(topic=f"/t{c}", message_encoding="json", schema_id=int(rng.integers(0, n_schemas + 1)),
                                               metadata=meta)))
    for _ in range(int(rng.integers(1, 8))):
        r = rng.random()
        if r < 0.3:
            calls.append(("add_message", dict(channel_id=int(rng.integers(1, n_channels + 1)), log_time=int(rng.integers(0, 10**12)),
                                              data=bytes(rng.integers(0, 256, int(rng.integers(0, 3000)), dtype=np.uint8)),
                                              publish_time=int(rng.integers(0, 10**12)), sequence=int(rng.integers(0, 2**32)))))
        elif r < 0.8:
            n = int(rng.integers(1, 400))
            K = int(rng.integers(1, n_channels + 1))
            cids = [int(c) for c in rng.permutation(np.arange(1, n_channels + 1))[:K]]
            datas = [rng.integers(0, 256, (n, int(rng.integers(0, 700))), dtype=np.uint8) for _ in range(K)]
            log = rng.integers(0, 10**15, n) if rng.random() < 0.5 else np.sort(rng.integers(0, 10**15, n))
            kw = dict(channel_ids=cids, log_times=log, datas=datas)
            if rng.random() < 0.5:
                kw["publish_times"] = rng.integers(0, 2**62, n)
            if rng.random() < 0.5:
                kw["sequences"] = rng.integers(0, 2**32, n)
            calls.append(("add_messages", kw))
        elif r < 0.9:
            calls.append(("add_metadata", dict(name=f"m{int(rng.integers(10))}", data={"json": "x" * int(rng.integers(0, 50)), "é": "ü"})))
        else:
            calls.append(("add_attachment", dict(create_time=int(rng.integers(0, 10**12)), log_time=int(rng.integers(0, 10**12)),
                                                 name="a.urdf", media_type="application/xml",
                                                 data=bytes(rng.integers(0, 256, int(rng.integers(0, 2000)), dtype=np.uint8)))))
    calls.append(("finish", {}))
    return calls


def _run(cls, calls, chunk_size):
    f = io.BytesIO()
    w = cls(f, chunk_size=chunk_size)
    for name, kw in calls:
        getattr(w, name)(**kw)
    return f.getvalue()


@pytest.mark.parametrize("seed", range(60))
def test_random_files_are_the_librarys_byte_for_byte(seed):
    from mcap.reader import make_reader
    rng = np.random.default_rng(seed)
    calls = _script(rng)
    chunk_size = int(rng.choice([1, 200, 4096, 50_000, 1024 * 1024]))
    batch, library = _run(BatchWriter, calls, chunk_size), _run(LibraryWriter, calls, chunk_size)
    assert batch == library
    reader = make_reader(io.BytesIO(batch), validate_crcs=True)         # and mcap reads it back
    n = sum(1 for _ in reader.iter_messages())
    expected = sum(1 if name == "add_message" else len(kw["log_times"]) * len(kw["channel_ids"])
                   for name, kw in calls if name in ("add_message", "add_messages"))
    assert n == expected


def test_a_file_without_messages_is_the_librarys():
    calls = [("start", dict(profile="", library="x")), ("register_schema", dict(name="s", encoding="", data=b"")),
             ("register_channel", dict(topic="/a", message_encoding="json", schema_id=1)),
             ("add_metadata", dict(name="m", data={})), ("finish", {})]
    assert _run(BatchWriter, calls, 100) == _run(LibraryWriter, calls, 100)


def test_bad_blocks_are_refused():
    w = BatchWriter(io.BytesIO())
    with pytest.raises(ValueError, match=r"datas\[1\] must be an \(2, L\) uint8 matrix"):
        w.add_messages([1, 2], [0, 1], [np.zeros((2, 3), np.uint8), np.zeros((3, 3), np.uint8)])
    with pytest.raises(ValueError, match="datas\\[0\\]"):
        w.add_messages([1], [0, 1], [np.zeros((2, 3), np.int64)])
    with pytest.raises(ValueError, match="times must be >= 0"):
        w.add_messages([1], [-1, 1], [np.zeros((2, 3), np.uint8)])
    with pytest.raises(ValueError, match="distinct channels"):
        w.add_messages([1, 1], [0, 1], [np.zeros((2, 3), np.uint8)] * 2)
    with pytest.raises(ValueError, match="one data matrix per channel"):
        w.add_messages([1, 2], [0, 1], [np.zeros((2, 3), np.uint8)])
    with pytest.raises(ValueError, match=r"datas\[0\]"):
        w.add_messages([1], [0, 1], [np.zeros(2, np.uint8)])
    with pytest.raises(ValueError, match="sequences"):
        w.add_messages([1], [0, 1], [np.zeros((2, 3), np.uint8)], sequences=[0, 2**32])


def test_a_failing_compression_fails_the_file_where_it_is_written(monkeypatch):
    """A chunk is compressed on a thread while the next one is laid out: what that compression
    raises comes out of the writer's own call that writes the chunk, not from the thread."""
    from planner.outputs import mcap_batch

    def boom(data):
        raise MemoryError("zstd: out of memory")
    monkeypatch.setattr(mcap_batch, "_zstd_compress", boom)
    w = BatchWriter(io.BytesIO(), chunk_size=10)
    w.start(profile="", library="x")
    sid = w.register_schema(name="s", encoding="", data=b"")
    cid = w.register_channel(topic="/a", message_encoding="json", schema_id=sid)
    w.add_message(cid, log_time=1, data=b"{}" * 20, publish_time=1)      # closes a chunk: compressed on a thread
    with pytest.raises(MemoryError, match="zstd: out of memory"):
        w.add_message(cid, log_time=2, data=b"{}" * 20, publish_time=2)  # the next closes and writes the first
