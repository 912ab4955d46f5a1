"""`sixr` turns pydantic's plugins off (pydantic's documented PYDANTIC_DISABLE_PLUGINS), unless
the user keeps them (SIXR_PYDANTIC_PLUGINS=1) or set the switch themselves: checked with a real
plugin, an installed distribution (a dist-info with a ``pydantic`` entry point) that logs every
validator pydantic builds."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "experiments" / "jobs" / "paper_box.toml"

PLUGIN = '''
import os


class Probe:
    def new_schema_validator(self, schema, schema_type, schema_type_path, schema_kind, config, plugin_settings):
        with open(os.environ["SIXR_PROBE_LOG"], "a") as f:
            f.write(getattr(schema_type, "__name__", str(schema_type)) + "\\n")
        return None, None, None


plugin = Probe()
'''


@pytest.fixture
def plugin_path(tmp_path):
    site = tmp_path / "site"
    (site / "sixr_probe_plugin-0.1.dist-info").mkdir(parents=True)
    (site / "sixr_probe_plugin.py").write_text(PLUGIN)
    (site / "sixr_probe_plugin-0.1.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: sixr-probe-plugin\nVersion: 0.1\n")
    (site / "sixr_probe_plugin-0.1.dist-info" / "entry_points.txt").write_text(
        "[pydantic]\nprobe = sixr_probe_plugin:plugin\n")
    return site


def _select(site: Path, log: Path, **env) -> list[str]:
    e = {k: v for k, v in os.environ.items() if k not in ("PYDANTIC_DISABLE_PLUGINS", "SIXR_PYDANTIC_PLUGINS")}
    e.update(PYTHONPATH=os.pathsep.join([str(site), str(ROOT)]), SIXR_PROBE_LOG=str(log), **env)
    res = subprocess.run([sys.executable, "-m", "planner.cli", "select", str(PAPER)], capture_output=True,
                         text=True, env=e, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    return log.read_text().split() if log.exists() else []


def test_the_probe_plugin_is_seen_by_pydantic_itself(plugin_path, tmp_path):
    """The oracle: outside sixr's main, pydantic loads the probe and it sees the job model built."""
    log = tmp_path / "log"
    e = {k: v for k, v in os.environ.items() if k != "PYDANTIC_DISABLE_PLUGINS"}
    e.update(PYTHONPATH=os.pathsep.join([str(plugin_path), str(ROOT)]), SIXR_PROBE_LOG=str(log))
    res = subprocess.run([sys.executable, "-c", "import planner.job"], capture_output=True, text=True, env=e)
    assert res.returncode == 0, res.stderr
    assert "Job" in log.read_text().split()


def test_sixr_turns_plugins_off(plugin_path, tmp_path):
    assert _select(plugin_path, tmp_path / "log") == []


def test_sixr_keeps_plugins_when_asked(plugin_path, tmp_path):
    assert "Job" in _select(plugin_path, tmp_path / "log", SIXR_PYDANTIC_PLUGINS="1")


def test_a_users_own_switch_is_left_as_it_is(plugin_path, tmp_path):
    """PYDANTIC_DISABLE_PLUGINS naming another plugin: sixr does not widen it to all."""
    assert "Job" in _select(plugin_path, tmp_path / "log", PYDANTIC_DISABLE_PLUGINS="some-other-plugin")
