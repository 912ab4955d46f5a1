"""The HTTP service end to end through TestClient (and one real uvicorn process)."""

import json
import threading
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

import paper_data as P  # noqa: E402
from planner.service import create_app  # noqa: E402
from planner.service.store import JobStore  # noqa: E402
from serving import alive, children, serve  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
JOB = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())


def _wait(client, jid: str, timeout_s: float = 10.0) -> dict:
    """Poll a job until it is done or failed."""
    deadline = time.time() + timeout_s
    while True:
        st = client.get(f"/v1/jobs/{jid}").json()
        if st["status"] in ("done", "failed") or time.time() > deadline:
            return st
        time.sleep(0.05)


@pytest.fixture
def client(tmp_path):
    with TestClient(create_app(tmp_path / "data")) as c:   # one event loop and the app's lifespan
        yield c


@pytest.fixture
def make_client():
    """Clients of apps with their own limits, each entered (lifespan, one event loop) and closed."""
    clients = []

    def make(*args, **kw):
        c = TestClient(create_app(*args, **kw))
        clients.append(c.__enter__())
        return c
    yield make
    for c in clients:
        c.__exit__(None, None, None)


def test_openapi_file_is_in_sync(tmp_path):
    served = create_app(tmp_path / "d").openapi()
    committed = json.loads((ROOT / "planner/service/openapi.json").read_text())
    assert served == committed, "regenerate planner/service/openapi.json (see README)"


def test_robots_fk_ik(client):
    assert client.get("/v1/health").json()["status"] == "ok"
    names = {r["name"] for r in client.get("/v1/robots").json()}
    assert {"lai6r", "puma560"} <= names
    r = client.get("/v1/robots/lai6r").json()
    assert r["limits_deg"][2] == [-270.0, 90.0] and r["dh"][4]["b_mm"] == 0.0
    d = client.post("/v1/fk", json={"robot": "lai6r", "tool_mm": 10, "joints_deg": [0] * 6}).json()
    np.testing.assert_allclose(d["xyz_mm"], P.HOME_XYZ_MM, atol=1e-9)
    d = client.post("/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": [220, 0, 830],
                                    "noa": [0, 0, 1, 0, -1, 0, 1, 0, 0]}).json()
    for _, paper_deg, _labels in P.TABLE6:
        tol = np.array([1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-3])
        assert any(np.all(np.abs(np.array(s["joints_deg"]) - paper_deg) <= tol) for s in d["solutions"])


def test_errors_carry_the_cli_text(client):
    r = client.post("/v1/ik", json={"robot": "lai6r", "xyz_mm": [1, 2, 3], "noa": [1, 0, 0, 0, 1, 0, 0.1, 0, 1]})
    assert r.status_code == 422 and r.json()["detail"] == "noa.a: not a unit vector (|a| = 1.00498756)"
    r = client.get("/v1/robots/nope")
    assert r.status_code == 404 and "not in the library" in r.json()["detail"]
    r = client.post("/v1/fk", json={"robot": str(ROOT / "robots/data/lai6r.toml"), "joints_deg": [0] * 6})
    assert r.status_code == 404   # a path on the server is never read
    bad = json.loads(json.dumps(JOB))
    bad["waypoints"][3]["noa"] = {"n": [1, 0, 0], "o": [0.02, float(np.sqrt(1 - 0.02 ** 2)), 0], "a": [0, 0, 1]}
    r = client.post("/v1/plan", json={"job": bad})
    assert r.status_code == 422 and r.json()["detail"] == "waypoints[3].noa: vectors are not orthonormal (|n.o| = 0.02)"
    far = {"robot": "lai6r", "waypoints": [{"xyz_mm": [3000, 0, 0], "rpy_deg": [0, 0, 0]}]}
    r = client.post("/v1/plan", json={"job": far})
    assert r.status_code == 422 and "beyond reach by" in r.json()["detail"]
    r = client.post("/v1/plan", json={"job": {**JOB, "robot": "/etc/passwd.toml"}})
    assert r.status_code == 404 and "library robot names only" in r.json()["detail"]


def test_limits_body_waypoints(tmp_path, make_client):
    c = make_client(tmp_path / "d", max_body_bytes=500)
    r = c.post("/v1/plan", json={"job": JOB})
    assert r.status_code == 413 and "exceed the limit of 500" in r.json()["detail"]
    c = make_client(tmp_path / "e", max_waypoints=5)
    r = c.post("/v1/plan", json={"job": JOB})
    assert r.status_code == 413 and "8 waypoints exceed the service limit of 5" in r.json()["detail"]


def test_plan_sync_and_async_lifecycle(client):
    r = client.post("/v1/plan", json={"job": JOB})
    assert r.status_code == 200
    d = r.json()
    assert next(ln for ln in d["program"].splitlines() if not ln.startswith("//")) == "G90;"
    assert [ln for ln in d["program"].splitlines() if ln.startswith("MOV")][0].startswith("MOVJ C1=0.0 C2=-45.0281")
    # the synchronous answer wrote no file: its program and plan.json are in the store, the rest
    # renders on first GET
    art = Path(client.app.state.store.get(d["id"])["artifact_dir"])
    assert not art.exists()
    plan_doc = client.get(d["artifacts"]["plan"])
    assert plan_doc.headers["content-type"] == "application/json" and "plan.json" in plan_doc.headers["content-disposition"]
    assert plan_doc.json()["selection"]["waypoints"][0]["joints_deg"][1] == pytest.approx(-45.0281, abs=1e-4)
    assert not art.exists()
    assert client.get(d["artifacts"]["csv"]).text.startswith("t_s,q1_deg")
    assert client.get(d["artifacts"]["plot"]).content[:4] == b"\x89PNG"
    assert client.get(d["artifacts"]["mcap"]).content[:8] == b"\x89MCAP0\r\n"
    assert client.get(d["artifacts"]["program"]).text == d["program"]
    no_home = {k: v for k, v in JOB.items() if k != "return_home"}   # KRL has no 200 % joint speed
    r = client.post("/v1/jobs", json={"job": no_home, "dialect": "kuka"})
    assert r.status_code == 202
    jid = r.json()["id"]
    st = _wait(client, jid)
    assert st["status"] == "done", st
    assert "DEF " in client.get(f"/v1/jobs/{jid}/artifacts/program").text
    assert client.get(f"/v1/jobs/{jid}/artifacts/mcap").status_code == 200
    assert client.delete(f"/v1/jobs/{jid}").json()["deleted"] is True
    assert client.get(f"/v1/jobs/{jid}").status_code == 404


def test_program_files_download_under_the_controllers_names(client):
    """Issue 12, item 3: a KRL program is NAME.src and NAME.dat, both downloadable under those
    names (sync from the store, async from the files); a one-file dialect has no data link."""
    no_home = {**{k: v for k, v in JOB.items() if k != "return_home"}, "name": "Box job"}
    r = client.post("/v1/plan", json={"job": no_home, "dialect": "kuka"})
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["summary"]["program_files"] == ["Box_job.src", "Box_job.dat"] and d["summary"]["program_file"] == "Box_job.src"
    src, dat = client.get(d["artifacts"]["program"]), client.get(d["artifacts"]["data"])
    assert src.text == d["program"] and src.text.startswith("DEF Box_job()") and "PTP XP1_START" in src.text
    assert dat.text.startswith("DEFDAT Box_job\n") and "DECL E6AXIS XP1_START={" in dat.text
    assert 'filename="Box_job.src"' in src.headers["content-disposition"]
    assert 'filename="Box_job.dat"' in dat.headers["content-disposition"]
    from planner.post.kuka import Kuka
    assert len(Kuka().parse(src.text, dat.text)) == 8                     # the pair reads back
    jid = client.post("/v1/jobs", json={"job": no_home, "dialect": "kuka"}).json()["id"]
    st = _wait(client, jid)
    assert st["status"] == "done", st
    assert client.get(st["artifacts"]["data"]).text == dat.text
    assert 'filename="Box_job.dat"' in client.get(st["artifacts"]["data"]).headers["content-disposition"]
    # one file: no data link, and asking for it says why
    d = client.post("/v1/plan", json={"job": JOB, "dialect": "syntec"}).json()
    assert "data" not in d["artifacts"] and d["summary"]["program_files"] == ["program.nc"]
    r = client.get(f"/v1/jobs/{d['id']}/artifacts/data")
    assert r.status_code == 404 and "the syntec program is one file, program.nc" in r.json()["detail"]


def test_plan_timing_over_http_states_the_planned_durations(client):
    """``timing = "plan"`` is the CLI's --timing plan: an ABB program states each move's time."""
    body = {"job": JOB, "dialect": "abb"}
    feeds = client.post("/v1/plan", json=body).json()["program"]
    timed = client.post("/v1/plan", json={**body, "timing": "plan"}).json()["program"]
    moves = [ln for ln in timed.splitlines() if ln.lstrip().startswith("Move")]
    assert "\\T:=" not in feeds and len(moves) == 9 and all("\\T:=" in ln for ln in moves)
    r = client.post("/v1/plan", json={**body, "timing": "fast"})
    assert r.status_code == 422 and "timing" in r.text


def test_failed_async_job_reports_why(client):
    r = client.post("/v1/jobs", json={"job": JOB, "dialect": "fanuc"})   # FJ200 return home: Fanuc has no 200 %
    st = _wait(client, r.json()["id"])
    assert st["status"] == "failed" and "fanuc" in st["error"] and "return_home.fj: FJ200" in st["error"]


def test_queue_full_answers_503(tmp_path, make_client):
    import bench_timing
    c = make_client(tmp_path / "d", workers=1, queue_limit=0)
    first = c.post("/v1/jobs", json={"job": bench_timing.grid_job(300)})   # holds the only slot for a while
    assert first.status_code == 202
    r = c.post("/v1/jobs", json={"job": JOB})
    assert r.status_code == 503 and r.headers["retry-after"] == "1" and "queue full" in r.json()["detail"]
    r = c.post("/v1/plan", json={"job": JOB})
    assert r.status_code == 503
    st = _wait(c, first.json()["id"], timeout_s=60)
    assert st["status"] == "done"
    assert c.post("/v1/plan", json={"job": JOB}).status_code == 200   # the slot came back


def test_restart_reports_interrupted_jobs_as_failed(tmp_path):
    store = JobStore(tmp_path / "d")
    running, queued = store.create({"x": 1}), store.create({"x": 2})
    store.start(running)
    done = store.create({"x": 3})
    store.finish(done, {"ok": True}, tmp_path)
    store.close()                              # the service stopped (a kill: see below)
    store2 = JobStore(tmp_path / "d")          # what a restarted service sees
    assert store2.get(running)["status"] == "failed" and "interrupted" in store2.get(running)["error"]
    assert store2.get(queued)["status"] == "failed"
    assert store2.get(done)["status"] == "done" and store2.get(done)["summary"] == {"ok": True}


def _gone(pids, timeout_s: float) -> bool:
    deadline = time.time() + timeout_s
    while any(alive(p) for p in pids):
        if time.time() > deadline:
            return False
        time.sleep(0.1)
    return True


def _many_clients_at_once(base: str, n_sync: int = 24, n_async: int = 6) -> None:
    """Synchronous plans and asynchronous jobs from many clients at once: every request is
    answered (200/202, or 503 when the queue is full), every accepted job ends done, and every
    synchronous answer is the paper job's program."""
    import asyncio

    import httpx

    async def run():
        async with httpx.AsyncClient(timeout=60) as cl:
            sync = [cl.post(f"{base}/plan", json={"job": JOB}) for _ in range(n_sync)]
            jobs = [cl.post(f"{base}/jobs", json={"job": JOB}) for _ in range(n_async)]
            answers = await asyncio.gather(*sync, *jobs)
            assert all(r.status_code in (200, 202, 503) for r in answers), [r.text for r in answers]
            ok = [r.json() for r in answers[:n_sync] if r.status_code == 200]
            assert len({d["id"] for d in ok}) == len(ok) and len(ok) >= 8
            assert all(d["program"] == ok[0]["program"] for d in ok)
            ids = [r.json()["id"] for r in answers[n_sync:] if r.status_code == 202]
            for _ in range(600):
                states = [(await cl.get(f"{base}/jobs/{j}")).json()["status"] for j in ids]
                if all(st in ("done", "failed") for st in states):
                    break
                await asyncio.sleep(0.05)
            assert states == ["done"] * len(ids)
            for d in ok:   # each synchronous job is stored, done
                assert (await cl.get(f"{base}/jobs/{d['id']}")).json()["status"] == "done"
    asyncio.run(run())


@pytest.mark.slow      # a real uvicorn process and its workers: ~12-25 s, in the slow step
def test_real_uvicorn_process(tmp_path):
    import httpx
    with serve(tmp_path / "d") as srv:
        r = httpx.post(f"{srv.url}/v1/plan", json={"job": JOB}, timeout=30)
        assert r.status_code == 200 and "MOVJ" in r.json()["program"]
        _many_clients_at_once(f"{srv.url}/v1")
        workers = children(srv.proc.pid)
        assert workers, "planning ran in worker processes"
        srv.proc.terminate()
        srv.proc.wait(10)
    assert srv.proc.returncode in (0, -15)   # uvicorn re-raises the SIGTERM it handled
    assert _gone(workers, 10), "a graceful stop leaves no worker behind"


@pytest.mark.slow      # many clients' plans: ~12-24 s, in the slow step
def test_many_clients_every_job_accounted_for(tmp_path, make_client):
    c = make_client(tmp_path / "d", workers=2, queue_limit=64)
    small = {"robot": "lai6r", "tool": {"length_mm": 10}, "waypoints": JOB["waypoints"][:3]}
    ids, errors = [], []

    def submit():
        r = c.post("/v1/jobs", json={"job": small})
        (ids if r.status_code == 202 else errors).append(r.json().get("id", r.text))
    threads = [threading.Thread(target=submit) for _ in range(12)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(set(ids)) == 12
    deadline = time.time() + 60
    pending = set(ids)
    while pending and time.time() < deadline:
        pending = {j for j in pending if c.get(f"/v1/jobs/{j}").json()["status"] not in ("done", "failed")}
        time.sleep(0.05)
    assert not pending
    assert all(c.get(f"/v1/jobs/{j}").json()["status"] == "done" for j in ids)


def test_fuzzed_requests_never_give_5xx(tmp_path, make_client):
    """Hypothesis over the request shapes of the OpenAPI document: any body is a 2xx or a 4xx."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
    c = make_client(tmp_path / "d")
    num = st.one_of(st.floats(-1e4, 1e4, allow_nan=False), st.integers(-10, 10), st.just("x"), st.none())
    vec = st.lists(num, min_size=0, max_size=10)
    body = st.fixed_dictionaries({}, optional={"robot": st.sampled_from(["lai6r", "puma560", "nope", ""]),
                                               "tool_mm": num, "joints_deg": vec, "xyz_mm": vec, "noa": vec,
                                               "rpy_deg": vec, "quat_wxyz": vec, "q_ref_deg": vec,
                                               "job": st.dictionaries(st.text(max_size=5), num, max_size=3),
                                               "profiles": st.lists(st.sampled_from(["uniform", "nope"]), max_size=2),
                                               "mode": st.sampled_from(["ptp", "smooth", "warp"]),
                                               "dialect": st.sampled_from(["syntec", "ur", "nope"])})

    @settings(max_examples=60, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(path=st.sampled_from(["/v1/fk", "/v1/ik", "/v1/plan", "/v1/jobs"]), b=body)
    def check(path, b):
        r = c.post(path, json=b)
        assert r.status_code < 500, (path, b, r.text)
    check()


def test_restart_after_kill_reports_the_running_job_failed(tmp_path):
    """A real service killed (SIGKILL) while a job runs: after a restart that job is failed, not running."""
    import bench_timing
    import httpx
    data = tmp_path / "d"
    with serve(data, ["--workers", "1"]) as srv:
        big = bench_timing.grid_job(1500)          # long enough to be killed while running
        jid = httpx.post(f"{srv.url}/v1/jobs", json={"job": big}, timeout=10).json()["id"]
        for _ in range(200):
            if httpx.get(f"{srv.url}/v1/jobs/{jid}", timeout=5).json()["status"] == "running":
                break
            time.sleep(0.02)
        workers = children(srv.proc.pid)
        srv.proc.kill()
        srv.proc.wait(10)
        assert workers and _gone(workers, 10), "workers of a killed service exit by themselves"
    with serve(data, ["--workers", "1"], port=srv.port) as again:
        st = httpx.get(f"{again.url}/v1/jobs/{jid}", timeout=5).json()
        assert st["status"] == "failed" and st["error"].startswith("interrupted: the service stopped while the job was")


def test_body_limit_counts_a_chunked_body(make_client, tmp_path):
    c = make_client(tmp_path / "d", max_body_bytes=500)
    body = json.dumps({"job": JOB}).encode()

    def chunks():   # no Content-Length: the body arrives in pieces
        for k in range(0, len(body), 100):
            yield body[k:k + 100]
    r = c.post("/v1/plan", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413 and "above the limit" in r.json()["detail"]
    small = json.dumps({"robot": "lai6r", "joints_deg": [0] * 6}).encode()
    r = c.post("/v1/fk", content=iter([small[:20], small[20:]]), headers={"content-type": "application/json"})
    assert r.status_code == 200


def test_async_job_reports_progress(client):
    import bench_timing
    jid = client.post("/v1/jobs", json={"job": bench_timing.grid_job(300)}).json()["id"]
    seen = set()
    deadline = time.time() + 60
    while time.time() < deadline:
        st = client.get(f"/v1/jobs/{jid}").json()
        seen.add((st["status"], st["progress"]["stage"]))
        assert 0.0 <= st["progress"]["fraction"] <= 1.0
        if st["status"] in ("done", "failed"):
            break
        time.sleep(0.02)
    assert st["status"] == "done" and st["progress"] == {"stage": "done", "fraction": 1.0}
    assert any(status == "running" and stage in ("select", "timing", "program", "outputs") for status, stage in seen), seen


def _spawned_workers(pid: int) -> list[int]:
    """The planning workers among ``pid``'s children (not multiprocessing's resource tracker)."""
    out = []
    for c in children(pid):
        try:
            cmd = (Path("/proc") / str(c) / "cmdline").read_bytes().replace(b"\0", b" ")
        except OSError:
            continue
        if b"multiprocessing" in cmd and b"resource_tracker" not in cmd:
            out.append(c)
    return out


def test_a_dead_worker_restarts_the_pool(client):
    import os
    import signal
    assert client.post("/v1/plan", json={"job": JOB}).status_code == 200
    victims = _spawned_workers(os.getpid())
    assert victims
    for v in victims:
        os.kill(v, signal.SIGKILL)
    assert _gone(victims, 10)
    codes = [client.post("/v1/plan", json={"job": JOB}).status_code for _ in range(3)]
    assert codes[-1] == 200 and set(codes) <= {200, 503}, codes   # at most the first sees the broken pool
    r = client.post("/v1/jobs", json={"job": JOB})
    assert _wait(client, r.json()["id"])["status"] == "done"


def test_graceful_stop_finishes_running_and_cancels_queued_jobs(tmp_path):
    """A stop lets the running job (and the one already handed to the worker's queue) finish and
    records the rest as interrupted, never as queued or running."""
    import bench_timing
    with TestClient(create_app(tmp_path / "d", workers=1)) as c:
        first = c.post("/v1/jobs", json={"job": bench_timing.grid_job(600)}).json()["id"]
        for _ in range(200):
            if c.get(f"/v1/jobs/{first}").json()["status"] == "running":
                break
            time.sleep(0.02)
        queued = [c.post("/v1/jobs", json={"job": JOB}).json()["id"] for _ in range(5)]
    store = JobStore(tmp_path / "d")   # after the stop
    assert store.get(first)["status"] == "done"
    states = [store.get(j) for j in queued]
    assert all(st["status"] == "done" or st["error"] == "interrupted: the service stopped before the job ran"
               for st in states), states
    assert sum(st["status"] == "failed" for st in states) >= 3


def test_a_store_from_before_the_stored_texts_is_migrated(tmp_path):
    import sqlite3
    d = tmp_path / "d"
    d.mkdir()
    db = sqlite3.connect(d / "jobs.sqlite")
    db.executescript("""CREATE TABLE jobs (id TEXT PRIMARY KEY, status TEXT NOT NULL, created REAL NOT NULL, started REAL,
                        finished REAL, error TEXT, request TEXT NOT NULL, summary TEXT, artifact_dir TEXT);
                        INSERT INTO jobs VALUES ('old', 'done', 1, 1, 2, NULL, '{}', '{"ok": true}', '/x');""")
    db.commit()
    db.close()
    store = JobStore(d)
    assert store.get("old")["summary"] == {"ok": True} and store.stored_text("old", "program") is None
    store.record("new", {}, status="done", created=1, started=1, summary={}, program="G90;", plan_json="{}")
    assert store.stored_text("new", "program") == "G90;"


def test_sync_plan_reports_where_its_time_went(client):
    import re
    r = client.post("/v1/plan", json={"job": JOB})
    parts = dict(re.findall(r"(\w+);dur=([0-9.]+)", r.headers["server-timing"]))
    assert set(parts) == {"plan", "queue", "store", "total"}
    v = {k: float(x) for k, x in parts.items()}
    assert 0 < v["plan"] <= v["total"] and v["plan"] + v["queue"] + v["store"] == pytest.approx(v["total"], abs=0.05)


def test_delete_cancels_a_queued_job(tmp_path, make_client):
    import bench_timing
    c = make_client(tmp_path / "d", workers=1)
    first = c.post("/v1/jobs", json={"job": bench_timing.grid_job(1500)}).json()["id"]
    rest = [c.post("/v1/jobs", json={"job": JOB}).json()["id"] for _ in range(3)]
    r = c.delete(f"/v1/jobs/{rest[-1]}")          # still waiting in the service's queue: cancelled
    assert r.status_code == 200 and r.json() == {"id": rest[-1], "deleted": True}
    assert c.get(f"/v1/jobs/{rest[-1]}").status_code == 404
    r = c.delete(f"/v1/jobs/{first}")             # running: it finishes first
    assert r.status_code == 409 and "wait for it to finish" in r.json()["detail"]
    assert _wait(c, first, timeout_s=60)["status"] == "done"
    assert all(_wait(c, j, timeout_s=60)["status"] == "done" for j in rest[:-1])
