"""The service's runtime (issue 14): time-outs that stop a worker's work, light routes that
answer while every worker plans, synchronous plans ahead of queued jobs, refusals that store
nothing. Heavy plans are slow by construction (many waypoints), never by a sleep; the time-outs
are fractions of a second so that the tests stay fast."""

from __future__ import annotations

import os
import sqlite3
import time
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

import bench_timing  # noqa: E402
from planner.service import create_app  # noqa: E402
from serving import alive, children  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
JOB = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())
HEAVY = bench_timing.grid_job(3000)     # ~0.3 s of planning, a few seconds with its files (issue 17's speed)
HEAVIER = bench_timing.grid_job(8000)   # several seconds


@pytest.fixture
def make_client():
    clients = []

    def make(data, **kw):
        c = TestClient(create_app(data, **kw))
        clients.append(c.__enter__())
        return c
    yield make
    for c in clients:
        c.__exit__(None, None, None)


def wait_job(c, jid: str, timeout_s: float = 60.0, until=("done", "failed")) -> dict:
    deadline = time.time() + timeout_s
    while True:
        st = c.get(f"/v1/jobs/{jid}").json()
        if st["status"] in until or time.time() > deadline:
            return st
        time.sleep(0.02)


def warm(c, *, sync: bool = True) -> None:
    """The paper job planned once, so that the worker is started and warm: synchronously (its
    start-up inside the default 60 s plan time-out), or as a job (``sync=False``: a job's time-out
    counts from the moment a worker takes it, the start-up outside) for an app with a short
    plan time-out."""
    if sync:
        assert c.post("/v1/plan", json={"job": JOB}).status_code == 200
    else:
        assert wait_job(c, c.post("/v1/jobs", json={"job": JOB}).json()["id"])["status"] == "done"


def workers_of_this_process() -> list[int]:
    out = []
    for pid in children(os.getpid()):
        try:
            cmd = (Path("/proc") / str(pid) / "cmdline").read_bytes()
        except OSError:
            continue
        if b"multiprocessing" in cmd and b"resource_tracker" not in cmd and alive(pid):
            out.append(pid)
    return out


def rows(data: Path) -> int:
    db = sqlite3.connect(data / "jobs.sqlite")
    try:
        return db.execute("SELECT count(*) FROM jobs").fetchone()[0]
    finally:
        db.close()


def test_a_sync_plan_past_its_timeout_stops_its_worker(tmp_path, make_client):
    c = make_client(tmp_path / "d", workers=1, plan_timeout_s=0.6)
    warm(c, sync=False)
    (before,) = workers_of_this_process()
    t0 = time.perf_counter()
    r = c.post("/v1/plan", json={"job": HEAVIER})     # (HEAVY's sync plan now takes 0.7-1.2 s: too near 0.6)
    took = time.perf_counter() - t0
    assert r.status_code == 504 and r.json()["detail"] == \
        "plan time-out: longer than 0.6 s (plan_timeout_s); its worker was stopped"
    assert took < 0.6 + 2.5, took             # answered at the deadline, not when the plan would end
    deadline = time.time() + 3
    while alive(before) and time.time() < deadline:
        time.sleep(0.05)
    assert not alive(before), "the worker of the timed-out plan was stopped"
    warm(c, sync=False)                        # its replacement plans
    (after,) = workers_of_this_process()
    assert after != before
    assert c.post("/v1/plan", json={"job": JOB}).status_code == 200


def test_an_async_job_past_its_timeout_fails_and_its_worker_is_replaced(tmp_path, make_client):
    c = make_client(tmp_path / "d", workers=1, job_timeout_s=0.5)
    warm(c)
    (before,) = workers_of_this_process()
    jid = c.post("/v1/jobs", json={"job": HEAVY}).json()["id"]
    st = wait_job(c, jid, timeout_s=20)
    assert st["status"] == "failed"
    assert st["error"] == "job time-out: it ran longer than 0.5 s (job_timeout_s); its worker was stopped"
    assert not (tmp_path / "d" / "jobs" / jid).exists()    # no partial files left
    assert not alive(before)
    warm(c)                                                 # the next job runs on the new worker


def test_light_routes_answer_while_both_workers_plan(tmp_path, make_client):
    """Two long plans hold both workers; health, robots, fk and ik each answer within 1 s."""
    c = make_client(tmp_path / "d", workers=2, job_workers=2, job_timeout_s=8)
    ids = [c.post("/v1/jobs", json={"job": HEAVIER}).json()["id"] for _ in range(2)]
    for jid in ids:   # both taken by a worker and reporting stages
        assert wait_job(c, jid, timeout_s=30, until=("running", "done", "failed"))["status"] == "running"
    light = [("GET", "/v1/health", None), ("GET", "/v1/robots", None),
             ("POST", "/v1/fk", {"robot": "lai6r", "joints_deg": [0, -30, 20, 0, 40, 0]}),
             ("POST", "/v1/ik", {"robot": "lai6r", "tool_mm": 10, "xyz_mm": [220, 0, 830],
                                 "noa": [0, 0, 1, 0, -1, 0, 1, 0, 0]})]
    worst = {}
    for _ in range(3):
        for method, path, body in light:
            t0 = time.perf_counter()
            r = c.request(method, path, json=body)
            worst[path] = max(worst.get(path, 0.0), time.perf_counter() - t0)
            assert r.status_code == 200, (path, r.text)
    assert [c.get(f"/v1/jobs/{j}").json()["status"] for j in ids] == ["running", "running"], "measured while both planned"
    assert max(worst.values()) < 1.0, worst


def test_a_sync_plan_goes_ahead_of_queued_jobs(tmp_path, make_client):
    c = make_client(tmp_path / "d", workers=1, queue_limit=64)
    warm(c)
    queued = [c.post("/v1/jobs", json={"job": JOB}).json()["id"] for _ in range(10)]
    r = c.post("/v1/plan", json={"job": JOB})
    assert r.status_code == 200
    states = [c.get(f"/v1/jobs/{j}").json()["status"] for j in queued]
    assert states.count("queued") >= 7, states   # it did not wait for them
    assert all(wait_job(c, j)["status"] == "done" for j in queued)   # and they all ran after it


def test_a_refused_job_stores_nothing_and_a_cancelled_one_leaves_its_lane(tmp_path, make_client):
    data = tmp_path / "d"
    c = make_client(data, workers=1, queue_limit=1, job_timeout_s=4)
    warm(c)
    # (HEAVIER: a job that outlasts its 4 s limit; HEAVY's plan and files now take about that long)
    first = c.post("/v1/jobs", json={"job": HEAVIER}).json()["id"]
    assert wait_job(c, first, until=("running",))["status"] == "running"
    second = c.post("/v1/jobs", json={"job": JOB}).json()["id"]     # waits: one may wait
    r = c.post("/v1/jobs", json={"job": JOB})
    assert r.status_code == 503 and "queue_limit" in r.json()["detail"] and r.headers["retry-after"] == "1"
    assert rows(data) == 3                                          # the warm-up, first, second: no row for the refused
    assert c.delete(f"/v1/jobs/{second}").status_code == 200         # cancelled: its place in the lane is free again
    third = c.post("/v1/jobs", json={"job": JOB})
    assert third.status_code == 202
    assert wait_job(c, first)["error"].startswith("job time-out")   # ended by its own limit, after ~4 s
    assert wait_job(c, third.json()["id"])["status"] == "done"


def test_a_worker_killed_mid_job_fails_that_job_only(tmp_path, make_client):
    import signal
    c = make_client(tmp_path / "d", workers=1, queue_limit=8, job_timeout_s=60)
    warm(c)
    first = c.post("/v1/jobs", json={"job": HEAVY}).json()["id"]
    rest = [c.post("/v1/jobs", json={"job": JOB}).json()["id"] for _ in range(2)]
    assert wait_job(c, first, until=("running",))["status"] == "running"
    (w,) = workers_of_this_process()
    os.kill(w, signal.SIGKILL)
    st = wait_job(c, first)
    assert st["status"] == "failed" and st["error"].startswith("a planner worker process died (exit code -9)")
    assert [wait_job(c, j)["status"] for j in rest] == ["done", "done"]


def test_timeouts_must_be_positive(tmp_path):
    for kw, name in (({"plan_timeout_s": 0}, "plan_timeout_s"), ({"job_timeout_s": -1}, "job_timeout_s")):
        with pytest.raises(ValueError, match=name):
            create_app(tmp_path / "d", **kw)


def test_a_job_whose_end_the_store_cannot_take_is_not_left_running(tmp_path, make_client, monkeypatch):
    """A full disk when a job ends: the store refuses its record (SQLite's own error), the job
    answers failed with the reason (never "running" for ever), and the row is written on the
    store's next record once space is back."""
    data = tmp_path / "data"
    c = make_client(data)
    store = c.app.state.store
    full = sqlite3.OperationalError("database or disk is full")

    def refuse(*_a, **_k):
        raise full
    monkeypatch.setattr(store, "finish", refuse)
    monkeypatch.setattr(store, "fail", refuse)
    jid = c.post("/v1/jobs", json={"job": JOB}).json()["id"]
    st = wait_job(c, jid)
    assert st["status"] == "failed" and "database or disk is full" in st["error"], st
    db = sqlite3.connect(data / "jobs.sqlite")
    try:
        assert db.execute("SELECT status FROM jobs WHERE id=?", (jid,)).fetchone()[0] in ("queued", "running")
        monkeypatch.undo()                                 # space is back
        assert wait_job(c, c.post("/v1/jobs", json={"job": JOB}).json()["id"])["status"] == "done"
        status, error = db.execute("SELECT status, error FROM jobs WHERE id=?", (jid,)).fetchone()
    finally:
        db.close()
    assert status == "failed" and "database or disk is full" in error
    assert c.get(f"/v1/jobs/{jid}").json()["status"] == "failed"


def test_a_warmed_worker_freezes_its_imports_out_of_the_collections():
    """init_worker ends with gc.freeze(): the objects of the imports are in the permanent
    generation (full collections skip them), and a plan still runs after it."""
    import subprocess
    import sys
    code = ("import gc; from planner.service.work import init_worker; init_worker(); n = gc.get_freeze_count(); "
            "import bench_timing; from planner.job import parse_job; from planner.pipeline import plan; "
            "plan(parse_job(bench_timing.grid_job(20))); print(n)")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "experiments")]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.split()[-1]) > 10_000          # numpy, pydantic, ruckig... (about 10^5 objects)
