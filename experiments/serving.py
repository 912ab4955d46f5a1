"""A real `sixr serve` process for the experiments and the tests (not a script): start it on a
free loopback port, wait for /v1/health, stop it; and its child processes from /proc (the
planning workers), with their CPU time."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Server:
    url: str          # http://127.0.0.1:PORT
    port: int
    proc: subprocess.Popen


@contextlib.contextmanager
def serve(data_dir: Path, args=(), *, port: int | None = None, timeout_s: float = 30.0):
    """``sixr serve --data DATA_DIR [args]`` on ``port`` (default: a free one); yields a
    :class:`Server` once /v1/health answers; stops it (SIGTERM, then SIGKILL) on exit, unless the
    caller already did."""
    import httpx
    port = port or free_port()
    proc = subprocess.Popen([sys.executable, "-m", "planner.cli", "serve", "--port", str(port), "--data", str(data_dir),
                             *args], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + timeout_s
        while True:
            try:
                if httpx.get(f"{url}/v1/health", timeout=0.5).status_code == 200:
                    break
            except httpx.HTTPError:
                if proc.poll() is not None:
                    raise RuntimeError(f"sixr serve exited: {proc.stderr.read().decode()}") from None
                if time.time() > deadline:
                    raise RuntimeError(f"sixr serve did not answer within {timeout_s:g} s") from None
                time.sleep(0.1)
        yield Server(url, port, proc)
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)
        proc.stderr.close()


def children(pid: int) -> list[int]:
    """Direct children of ``pid``."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d.name))
    return out


def alive(pid: int) -> bool:
    """The process exists and is not a zombie."""
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def cpu_s(pid: int) -> float:
    """User + system CPU time of a process, s (0 when it is gone)."""
    try:
        f = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")
