"""matplotlib imported lean (planner.outputs.plots.use_lean_matplotlib: no artist set()
signatures or property docs, no 3D toolkit) draws the same profile plot, byte for byte, as a
plain import, each in a fresh process; the library leaves its caller's matplotlib whole unless
asked; the joint plot (Pillow) imports no matplotlib at all."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

DRAW = """
import json, sys
from planner.job import load_job
from planner.outputs import plots
from planner.pipeline import plan, run_selection
if sys.argv[1] == "lean":
    plots.use_lean_matplotlib()
p = plan(load_job("experiments/jobs/paper_box.toml"))
plots.joints_png(p, sys.argv[2] + "/joints.png")
assert "matplotlib" not in sys.modules, "the joint plot imported matplotlib"
job = p.selection.job
plots.plot_profiles([run_selection(job, n) for n in ("paper", "uniform")], sys.argv[2] + "/profiles.png")
import matplotlib.artist, matplotlib.lines, matplotlib.projections
print(json.dumps({"3d": "3d" in matplotlib.projections.get_projection_names(),
                  "set_doc": bool(matplotlib.lines.Line2D.set.__doc__),
                  "kwdoc": bool(matplotlib.artist.kwdoc(matplotlib.lines.Line2D))}))
"""


def _draw(how: str, out: Path) -> dict:
    out.mkdir()
    res = subprocess.run([sys.executable, "-c", DRAW, how, str(out)], capture_output=True, text=True, cwd=ROOT,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_lean_matplotlib_draws_the_same_pngs(tmp_path):
    plain, lean = _draw("plain", tmp_path / "plain"), _draw("lean", tmp_path / "lean")
    assert plain == {"3d": True, "set_doc": True, "kwdoc": True}      # the library alone changes nothing
    assert lean == {"3d": False, "set_doc": False, "kwdoc": False}    # (the lean import did take effect)
    for name in ("profiles.png",):
        a, b = (tmp_path / "plain" / name).read_bytes(), (tmp_path / "lean" / name).read_bytes()
        assert a[:8] == b"\x89PNG\r\n\x1a\n" and a == b, name
