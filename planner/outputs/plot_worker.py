"""The joint plot drawn by a helper process that imports the drawing while the planner works.

The drawing's import (numpy, Pillow, its fonts) and the drawing itself (0.1-0.15 s together) are
a large part of a cold ``sixr plan`` of a small job, and none of it depends on the plan until the
very end. :class:`PlotWorker` starts ``python -m planner.outputs.plot_worker`` at once (before
the job is read); the child imports the drawing and numpy, then waits on its standard input for
one request: the path of a pickle of ``(data, png_path)`` (:func:`planner.outputs.plots.joints_data`'s
plain values, written to a temporary file, so that a large plan never fills the pipe while the
child is still importing).
It draws with :func:`planner.outputs.plots.draw_joints`, the same code as the in-process
:func:`planner.outputs.plots.joints_png`, so the file is the same, byte for byte. For a long
plan the request also holds the trajectory CSV's numbers, which the helper writes as text
(:data:`planner.outputs.files.CSV_BY_WORKER`: 2.5-3 s of a 10,000-waypoint plan, beside the MCAP
log the planning process writes meanwhile). It answers one line on its standard output, ``ok``
or the error.

:func:`planner.outputs.files.write_outputs` takes a worker (``plotter``): it hands the plot over
first, writes the other files meanwhile and waits for the PNG before it commits the set; a
worker's error fails the set as an in-process error would (nothing is left). A worker that could
not start, or that died, draws nothing: the caller draws in-process instead
(:meth:`PlotWorker.ready`), so the PNG never depends on the helper. ``sixr plan`` starts one only
when a second core is free (:func:`second_core_free`): on a busy machine the helper's own start
(an interpreter and numpy) costs more than the overlap gains.
"""

from __future__ import annotations

import os
import subprocess
import sys

# pickle and tempfile are imported where a plot is handed over (not before the helper starts)


def second_core_free() -> bool:
    """Whether a helper would run beside this process rather than take turns with it: this
    process may run on two CPUs or more and the machine's load (1-minute average) leaves one of
    them idle. The helper costs CPU of its own (an interpreter, numpy: 0.1-0.2 s), which a busy
    machine pays in wall time too; :func:`planner.cli.cmd_plan` draws in-process then. Either way
    the PNG is the same file."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):
        return False
    return cpus >= 2 and load <= cpus - 1


class PlotWorker:
    """A helper process for one joint plot (module docstring). Use as a context manager, or call
    :meth:`close`: an unused worker is stopped."""

    def __init__(self) -> None:
        self._req: str | None = None
        try:
            self.proc: subprocess.Popen | None = subprocess.Popen(
                [sys.executable, "-m", __name__], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                stderr=subprocess.PIPE, text=True)
        except OSError:
            self.proc = None

    def ready(self) -> bool:
        """The helper runs and has no request yet: :meth:`draw` may be called."""
        return self.proc is not None and self.proc.poll() is None and self._req is None

    def draw(self, data: dict, png_path, csv=None) -> None:
        """Hand the plot of ``data`` (:func:`planner.outputs.plots.joints_data`) to the helper, to
        be written at ``png_path``, and ``csv`` when given, ``(numbers, csv_path)``: the
        trajectory CSV of :func:`planner.outputs.export.csv_array`'s numbers, to be written at
        ``csv_path`` (:func:`planner.outputs.export.write_csv_array`). Returns at once
        (:meth:`wait` for the files)."""
        if not self.ready():
            raise RuntimeError("plot worker: not running or already used")
        assert self.proc is not None and self.proc.stdin is not None
        import pickle
        import tempfile
        fd, self._req = tempfile.mkstemp(prefix=".sixr-plot.", suffix=".pkl")
        with os.fdopen(fd, "wb") as f:
            pickle.dump((data, str(png_path), None if csv is None else (csv[0], str(csv[1]))), f,
                        protocol=pickle.HIGHEST_PROTOCOL)
        try:
            self.proc.stdin.write(self._req + "\n")
            self.proc.stdin.flush()           # (communicate() closes it)
        except OSError:         # the helper died: wait() says so
            pass

    def wait(self) -> None:
        """Block until the helper has written its files; a RuntimeError with its message if it failed."""
        if self.proc is None or self._req is None:
            raise RuntimeError("plot worker: no plot was requested")
        try:
            out, err = self.proc.communicate()
        finally:
            self._remove_request()
        answer = out.strip().splitlines()[-1] if out.strip() else ""
        if self.proc.returncode != 0 or answer != "ok":
            raise RuntimeError(f"plot worker failed (exit {self.proc.returncode}): {answer or err.strip()[-2000:]}")

    def close(self) -> None:
        """Stop the helper if it still runs (nothing requested, or an error on the way)."""
        if self.proc is not None and self.proc.returncode is None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.communicate()
        self._remove_request()

    def _remove_request(self) -> None:
        if self._req is not None:
            try:
                os.unlink(self._req)
            except OSError:
                pass

    def __enter__(self) -> PlotWorker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def main() -> int:
    """The helper: import the drawing, read one request path from stdin, draw, answer ``ok``.
    Without cyclic garbage collection: a process that lives for one drawing (its imports
    alone set off collections for nothing)."""
    import gc
    gc.disable()
    import pickle

    from . import plots
    plots.warm()
    canvas = plots.joints_canvas()      # the blank figure needs no data: made while the plan is made
    line = sys.stdin.readline().strip()
    if not line:                # closed without a request
        return 0
    try:
        with open(line, "rb") as f:
            data, png_path, csv = pickle.load(f)
        plots.draw_joints(data, png_path, canvas)
        if csv is not None:             # a long plan's CSV (its numbers computed by the planner)
            from .export import write_csv_array
            numbers, csv_path = csv
            with open(csv_path, "w") as out:
                write_csv_array(out, numbers)
    except Exception as exc:    # reported to the parent, which fails the output set
        print(f"{type(exc).__name__}: {exc}", flush=True)
        return 1
    print("ok", flush=True)
    return 0


if __name__ == "__main__":
    code = main()
    import gc
    gc.freeze()     # the shutdown need not traverse what the drawing imported (planner.cli.entry)
    sys.exit(code)
