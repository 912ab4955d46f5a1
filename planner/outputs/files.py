"""The outputs of a plan, written to disk: the program's files, the trajectory CSV, the MCAP log,
the joint plot and ``plan.json`` (:func:`write_outputs`), all or nothing; a set of files made
elsewhere (a batch worker's, :func:`write_file_set`) the same way.

Where outputs may go is checked before any work (:func:`check_out_dir`, :func:`check_out_file`):
an existing file where a folder is wanted, a path under a file, or a folder the process cannot
create entries in is an :class:`OutputError` naming the option, the path and the reason, and the
check itself leaves nothing behind. The write test is a real one (a temporary folder made and
removed in the nearest existing ancestor), since ``os.access`` says yes to root on a read-only
file system or ``/sys``.

:func:`safe_folder_name` is the one rule that turns a job's name into a folder name (``sixr
batch``'s folders, ``sixr plan``'s default ``out/<name>``): a name is never a path.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

from ..errors import UserError
from ..model import Plan, plan_summary

#: longest folder name :func:`safe_folder_name` makes (leaves room for ``__<profile>`` and the
#: temporary sibling's ``.<name>.XXXXXXXX`` within the usual 255-byte limit of a name)
MAX_FOLDER_NAME = 100

#: names Windows reserves for devices, whatever the extension (``CON``, ``con.txt``, ``LPT1.x``)
WINDOWS_RESERVED = frozenset({"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(1, 10)),
                              *(f"LPT{i}" for i in range(1, 10))})

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")


class OutputError(UserError):
    """An output path the process cannot write: ``option`` (``--out``, ``--csv``), the path and
    why."""

    def __init__(self, option: str, path, reason: str):
        self.option, self.path, self.reason = option, str(path), reason
        super().__init__(f"{option}: {str(path)!r}: {reason}")


def safe_folder_name(name: str) -> str:
    """A job's (or a profile's) name as one folder name that stays inside its parent on every
    system: every character outside ``A-Z a-z 0-9 . _ -`` (path separators, NUL, control
    characters, spaces, non-ASCII) becomes ``_``; leading and trailing dots are dropped (``..``,
    ``.`` and hidden names; Windows drops trailing dots itself); an empty result is ``job``; a
    Windows device name (``CON``, ``nul.txt``, ``COM1``...) gets a leading ``_``; a result longer
    than :data:`MAX_FOLDER_NAME` keeps its first 91 characters and adds ``-`` and 8 hex digits
    of the SHA-256 of the whole name, so that long names stay distinct.

    >>> safe_folder_name("../../x"), safe_folder_name("/abs"), safe_folder_name("CON")
    ('_.._x', '_abs', '_CON')
    """
    s = _UNSAFE.sub("_", name).strip(".")
    if not s:
        s = "job"
    if s.split(".")[0].upper() in WINDOWS_RESERVED:
        s = "_" + s
    if len(s) > MAX_FOLDER_NAME:
        s = s[:MAX_FOLDER_NAME - 9] + "-" + hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return s


def _existing_ancestor(p: Path, option: str, path) -> Path:
    """The nearest ancestor of ``p`` that exists; an :class:`OutputError` if it is not a folder."""
    anc = p
    try:
        while not anc.exists():
            anc = anc.parent
    except OSError as exc:          # a component we may not even look into
        raise OutputError(option, path, f"cannot look into {str(anc)!r}: {exc.strerror}") from None
    if not anc.is_dir():
        raise OutputError(option, path, f"{str(anc)!r} is a file, not a folder")
    return anc


def _probe(anc: Path, option: str, path) -> None:
    """Make and remove a temporary folder in ``anc``: the folder is writable, or an OutputError."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".sixr-probe.", dir=anc))
    except OSError as exc:
        raise OutputError(option, path, f"cannot write in {str(anc)!r}: {exc.strerror}") from None


def check_out_dir(path, option: str = "out_dir") -> Path:
    """``path`` can be (or become) an output folder: not an existing file, not under a file, and
    its nearest existing ancestor writable. Writes nothing; returns it as a Path."""
    p = Path(path)
    try:
        is_file = p.exists() and not p.is_dir()
    except OSError as exc:
        raise OutputError(option, path, exc.strerror or str(exc)) from None
    if is_file:
        raise OutputError(option, path, "an existing file, expected a folder")
    _probe(_existing_ancestor(p, option, path), option, path)
    return p


def check_out_file(path, option: str = "path") -> Path:
    """``path`` can be written as a file: not an existing folder, not under a file, its folder
    (or the nearest existing ancestor) writable. Writes nothing; returns it as a Path."""
    p = Path(path)
    if p.is_dir():
        raise OutputError(option, path, "an existing folder, expected a file name")
    _probe(_existing_ancestor(p.parent, option, path), option, path)
    return p


def _commit(tmp: Path, out: Path, durable: bool) -> list[Path]:
    """Move every file of the temporary folder ``tmp`` (a sibling of ``out``) into ``out``: one
    rename when ``out`` does not exist yet, else file by file; ``tmp`` is gone afterwards."""
    names = sorted(x.name for x in tmp.iterdir())
    if durable:
        from ..atomic import fsync_path
        for n in names:
            fsync_path(tmp / n)
    if not out.exists():
        os.replace(tmp, out)          # one rename: the whole set appears at once
    else:
        for n in names:
            os.replace(tmp / n, out / n)
        shutil.rmtree(tmp, ignore_errors=True)
    if durable:
        from ..atomic import fsync_path
        fsync_path(out)
        fsync_path(out.parent)
    return [out / n for n in names]


def _sibling_tmp(out: Path) -> Path:
    from ..atomic import current_umask
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    os.chmod(tmp, 0o777 & ~current_umask())   # mkdtemp makes 0700
    return tmp


def write_file_set(files: Mapping[str, bytes], out_dir, *, durable: bool = False) -> list[Path]:
    """Write ``files`` (file name -> bytes) into ``out_dir`` all or nothing, as
    :func:`write_outputs` does. Every name must be a plain file name (no folder part, not ``.``
    or ``..``): a ValueError otherwise, before anything is written."""
    for n in files:
        if not n or n in (".", "..") or "/" in n or "\\" in n or "\0" in n:
            raise ValueError(f"write_file_set: {n!r} is not a plain file name")
    out = Path(out_dir)
    tmp = _sibling_tmp(out)
    try:
        for n, data in files.items():
            (tmp / n).write_bytes(data)
        return _commit(tmp, out, durable)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def programmed_lines(traj) -> list:
    """The programmed linear moves of a trajectory as base-frame ``(p0, p1)`` pairs, m (the
    MCAP log's ``/tcp_path``)."""
    return [(seg.line.T0[:3, 3], seg.line.T1[:3, 3]) for seg in traj.segments if hasattr(seg, "line")]


#: a plan of this many samples or more has its CSV written by the plot worker too (when one draws
#: the PNG), beside the MCAP log written here: the CSV's text costs ~10 us a sample (2.5-3 s of a
#: 10,000-waypoint plan's 296,000), the PNG there ~3.6; below, the helper would be the last to
#: finish (the paper job: PNG 0.1 s there, CSV 13 ms here)
CSV_BY_WORKER = 50_000


def write_outputs(p: Plan, out_dir, *, png: bool = True, mcap: bool = True, csv: bool = True,
                  durable: bool = False, seconds: dict | None = None, plotter=None) -> list:
    """Write every output into ``out_dir`` atomically: all files are built in a temporary
    directory beside it first, then renamed into place; on any error nothing is left behind.
    ``durable`` also flushes the files and the folders to the disk (fsync) before returning, for
    a caller that then reports them as done (the service). ``seconds``, when given, receives the
    wall time of each file (file name -> s, its imports included; ``commit``: the renames), for
    the benchmarks. ``plotter``: a :class:`planner.outputs.plot_worker.PlotWorker` that draws the
    PNG in its own process while the other files are written, and writes the CSV too for a plan
    of :data:`CSV_BY_WORKER` samples or more (the same files; when it is not running, they are
    written here). Returns the written paths."""
    import time
    clock = time.perf_counter
    t = clock()

    def lap(name: str) -> None:
        nonlocal t
        now = clock()
        if seconds is not None:
            seconds[name] = seconds.get(name, 0.0) + now - t
        t = now

    from . import export
    out = Path(out_dir)
    tmp = _sibling_tmp(out)
    try:
        by_worker = png and plotter is not None and plotter.ready()
        csv_by_worker = by_worker and csv and len(p.trajectory.t) >= CSV_BY_WORKER
        if by_worker:
            from .plots import joints_data
            plotter.draw(joints_data(p), tmp / "joints.png",
                         csv=(export.csv_array(p.selection.robot, p.trajectory), tmp / "trajectory.csv")
                         if csv_by_worker else None)
            lap("joints.png (handed over)" + (" and trajectory.csv" if csv_by_worker else ""))
        for name, text in p.program_files.items():
            (tmp / name).write_text(text)
            lap(name)
        if csv and not csv_by_worker:
            with open(tmp / "trajectory.csv", "w") as f:
                export.write_trajectory_csv(f, p.selection.robot, p.trajectory)
            lap("trajectory.csv")
        if mcap:
            from .mcap_log import cell_shapes, mcap_plan_summary, write_mcap
            s = plan_summary(p)
            summary = mcap_plan_summary(p.selection.robot, p.trajectory,
                                        extra={"cycle_time_s": s.cycle_time_s, "profile": s.profile})
            write_mcap(tmp / "trajectory.mcap", p.selection.robot, p.trajectory, job=p.selection.user_job.model_dump(mode="json"),
                       T_targets=p.selection.T_base_tcp, summary=summary,
                       start_time_ns=p.created_ns, tcp_lines=programmed_lines(p.trajectory),
                       cell=None if p.selection.cell is None else cell_shapes(p.selection.cell))
            lap("trajectory.mcap")
        (tmp / "plan.json").write_text(export.plan_json(p))
        lap("plan.json")
        if by_worker:           # last: every other file is written while the helper draws
            plotter.wait()
            lap("joints.png (waited for)" + (" and trajectory.csv" if csv_by_worker else ""))
        elif png:
            from .plots import joints_png
            joints_png(p, tmp / "joints.png")
            lap("joints.png")
        done = _commit(tmp, out, durable)
        lap("commit")
        return done
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
