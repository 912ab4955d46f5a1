"""The service against its clients (planner/service/middleware.py, `sixr serve`): slow senders
against a real uvicorn server (the header and body deadlines, 408 JSON), the bearer token, the
Host check, the security headers, the page under its CSP in Chromium with and without a token,
and what `sixr serve` prints when it starts."""

import json
import os
import socket
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from planner import cli
from planner.service import create_app
from planner.service.middleware import DEFAULT_BODY_TIMEOUT_S, DEFAULT_HEADER_TIMEOUT_S, allowed_hosts
from planner.service.store import DEFAULT_KEEP_DAYS
from serving import serve

ROOT = Path(__file__).resolve().parents[2]
JOB = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())
TOKEN = "s3cret-token-for-tests-0123456789"


def _read_answer(sock: socket.socket, timeout_s: float) -> tuple[bytes, float]:
    """Everything the server sends until it closes the connection, and when it closed (s)."""
    sock.settimeout(timeout_s)
    t0, data = time.monotonic(), b""
    while True:
        try:
            chunk = sock.recv(65536)
        except socket.timeout:
            raise AssertionError(f"the server kept the connection open for {timeout_s} s; got {data!r}") from None
        if not chunk:
            return data, time.monotonic() - t0
        data += chunk


def _status_and_json(raw: bytes) -> tuple[int, dict]:
    head, _, body = raw.partition(b"\r\n\r\n")
    return int(head.split()[1]), json.loads(body)


def _trickle(sock: socket.socket, data: bytes, every_s: float, until_s: float) -> None:
    """Send ``data`` byte by byte, one every ``every_s``, for at most ``until_s`` (or until the
    server closes)."""
    t0 = time.monotonic()
    for b in data:
        if time.monotonic() - t0 > until_s:
            return
        try:
            sock.send(bytes([b]))
        except OSError:        # the server closed it
            return
        time.sleep(every_s)


@pytest.fixture(scope="module")
def slow_server(tmp_path_factory):
    with serve(tmp_path_factory.mktemp("slow") / "d", ["--header-timeout-s", "1", "--body-timeout-s", "1",
                                                        "--keep-alive-s", "1"]) as srv:
        yield srv


def test_headers_sent_byte_by_byte_are_cut_at_the_deadline(slow_server):
    head = f"GET /v1/health HTTP/1.1\r\nHost: 127.0.0.1:{slow_server.port}\r\nX-Pad: {'a' * 200}\r\n\r\n".encode()
    with socket.create_connection(("127.0.0.1", slow_server.port)) as s:
        t0 = time.monotonic()
        _trickle(s, head, 0.05, 3.0)         # 230 bytes at 20/s: 11 s if it were let through
        raw, _ = _read_answer(s, 5.0)
        took = time.monotonic() - t0
    status, body = _status_and_json(raw)
    assert status == 408 and body == {"detail": "request headers: not received within 1 s"}
    assert 0.9 < took < 4.0, took


def test_a_connection_that_sends_nothing_is_closed(slow_server):
    with socket.create_connection(("127.0.0.1", slow_server.port)) as s:
        raw, took = _read_answer(s, 5.0)
    assert _status_and_json(raw)[0] == 408 and 0.9 < took < 3.0, took


def test_a_body_sent_byte_by_byte_is_408_json_and_the_service_goes_on(slow_server):
    import httpx
    body = json.dumps({"robot": "lai6r", "joints_deg": [0] * 6}).encode()
    head = (f"POST /v1/fk HTTP/1.1\r\nHost: 127.0.0.1:{slow_server.port}\r\ncontent-type: application/json\r\n"
            f"content-length: {len(body)}\r\n\r\n").encode()
    with socket.create_connection(("127.0.0.1", slow_server.port)) as s:
        s.sendall(head)
        t0 = time.monotonic()
        _trickle(s, body, 0.1, 2.0)
        assert httpx.get(f"{slow_server.url}/v1/health", timeout=2).status_code == 200   # others are answered
        raw, _ = _read_answer(s, 5.0)
        took = time.monotonic() - t0
    status, d = _status_and_json(raw)
    assert status == 408 and d["detail"].startswith("request body: not received within 1 s (") and took < 4.0
    assert b"x-content-type-options: nosniff" in raw.lower()


def test_fast_requests_and_kept_alive_connections_still_work(slow_server):
    """The deadlines cut slow senders only: a request sent at once on a kept-alive connection is
    answered, twice; an idle kept-alive connection is closed after --keep-alive-s."""
    req = f"GET /v1/health HTTP/1.1\r\nHost: 127.0.0.1:{slow_server.port}\r\n\r\n".encode()
    with socket.create_connection(("127.0.0.1", slow_server.port)) as s:
        s.settimeout(5)
        for _ in range(2):
            s.sendall(req)
            time.sleep(0.3)
            got = s.recv(65536)
            assert got.startswith(b"HTTP/1.1 200") and b'"status":"ok"' in got
        raw, took = _read_answer(s, 5.0)     # idle: closed by the keep-alive time-out, without a 408
    assert raw == b"" and took < 3.0


def test_the_deadline_defaults_are_the_documented_ones():
    s = cli.build_parser().parse_args(["serve"])
    assert (s.header_timeout_s, s.body_timeout_s, s.keep_days, s.keep_alive_s) == (
        DEFAULT_HEADER_TIMEOUT_S, DEFAULT_BODY_TIMEOUT_S, DEFAULT_KEEP_DAYS, 5.0)


@pytest.fixture
def guarded(tmp_path):
    app = create_app(tmp_path / "d", token=TOKEN, hosts=allowed_hosts("127.0.0.1", 8000))
    with TestClient(app, base_url="http://127.0.0.1:8000", raise_server_exceptions=False) as c:
        yield c


BEARER = {"authorization": f"Bearer {TOKEN}"}


def test_the_token_is_needed_on_every_route_but_health(guarded):
    c = guarded
    assert c.get("/v1/health").status_code == 200
    for method, path, body in [("GET", "/v1/robots", None), ("GET", "/", None), ("GET", "/web/js/main.js", None),
                               ("GET", "/openapi.json", None), ("POST", "/v1/plan", {"job": JOB}),
                               ("POST", "/v1/fk", {"robot": "lai6r", "joints_deg": [0] * 6}),
                               ("DELETE", "/v1/jobs/x", None)]:
        for headers in ({}, {"authorization": "Bearer wrong-token-wrong-token"}, {"authorization": TOKEN}):
            r = c.request(method, path, json=body, headers=headers)
            assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer", (method, path, headers)
            assert r.json()["detail"].startswith("Authorization: "), r.text
    assert c.get("/v1/robots", headers=BEARER).status_code == 200
    r = c.post("/v1/plan", json={"job": JOB}, headers=BEARER)
    assert r.status_code == 200
    assert c.get(r.json()["artifacts"]["program"], headers=BEARER).text == r.json()["program"]


def test_the_page_takes_the_token_once_and_keeps_it_in_a_strict_cookie(guarded):
    c = guarded
    r = c.get("/?token=not-the-token-at-all", follow_redirects=False)
    assert r.status_code == 401 and "set-cookie" not in r.headers
    r = c.get(f"/?token={TOKEN}", follow_redirects=False)
    assert r.status_code == 303 and r.headers["location"] == "/"
    cookie = r.headers["set-cookie"]
    assert cookie.startswith("sixr_token=") and "HttpOnly" in cookie and "SameSite=strict" in cookie and "Path=/" in cookie
    assert c.get("/").status_code == 200                         # the cookie now rides along
    assert c.post("/v1/fk", json={"robot": "lai6r", "joints_deg": [0] * 6}).status_code == 200


def test_the_host_header_must_be_this_service(guarded):
    c = guarded
    for host in ("127.0.0.1:8000", "localhost:8000", "[::1]:8000", "LOCALHOST:8000"):
        assert c.get("/v1/health", headers={"host": host}).status_code == 200, host
    for host in ("evil.example:8000", "127.0.0.1:8001", "127.0.0.1", "localhost.evil.example:8000", ""):
        r = c.get("/v1/health", headers={"host": host})
        assert r.status_code == 400 and r.json()["detail"].startswith(f"Host header: {host.lower()!r} is not"), host
        assert r.headers["x-frame-options"] == "DENY"


def test_allowed_hosts():
    assert allowed_hosts("10.1.2.3", 8080, ("cell7.example",)) == {
        "localhost:8080", "127.0.0.1:8080", "[::1]:8080", "10.1.2.3:8080", "cell7.example:8080"}
    assert "localhost" in allowed_hosts("127.0.0.1", 80) and "[fe80::1]:9" in allowed_hosts("fe80::1", 9)
    assert f"{socket.gethostname().lower()}:8000" in allowed_hosts("0.0.0.0", 8000)


def test_every_answer_has_the_security_headers_and_the_page_its_csp(tmp_path):
    with TestClient(create_app(tmp_path / "d", max_body_bytes=1000), raise_server_exceptions=False) as c:
        answers = [c.get("/v1/health"), c.get("/v1/robots/nope"), c.post("/v1/fk", json={}),
                   c.post("/v1/plan", json={"job": JOB}), c.get("/web/js/main.js"), c.get("/docs"), c.get("/")]
        assert [r.status_code for r in answers] == [200, 404, 422, 413, 200, 200, 200]
        for r in answers:
            assert r.headers["x-content-type-options"] == "nosniff" and r.headers["x-frame-options"] == "DENY"
        csp = answers[-1].headers["content-security-policy"]
        assert "script-src 'self' 'sha256-" in csp and "frame-ancestors 'none'" in csp and "unsafe" not in csp
        assert all("content-security-policy" not in r.headers for r in answers[:-1])   # /docs loads Swagger UI's CDN


def test_a_robot_file_in_the_working_directory_is_never_read(tmp_path, monkeypatch):
    """A bare name that is a file in the service's working directory, and a library name beside a
    file of that name: neither file is opened (its keys never show in an answer)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "secret").write_text('api_key = "TOPSECRET"\n[[[broken\n')
    (tmp_path / "puma560").write_text('api_key = "TOPSECRET"\n[[[broken\n')
    with TestClient(create_app(tmp_path / "d"), raise_server_exceptions=False) as c:
        for r in (c.post("/v1/fk", json={"robot": "secret", "joints_deg": [0] * 6}), c.get("/v1/robots/secret"),
                  c.get("/v1/robots/secret/urdf"), c.post("/v1/plan", json={"job": {**JOB, "robot": "secret"}}),
                  c.post("/v1/jobs", json={"job": {**JOB, "robot": "secret"}}),
                  c.post("/v1/compare-weights", json={"job": {**JOB, "robot": "secret"}})):
            assert r.status_code == 404 and "TOPSECRET" not in r.text and "api_key" not in r.text, r.text
            assert "library robot names only" in r.json()["detail"]
        r = c.post("/v1/fk", json={"robot": "puma560", "joints_deg": [0] * 6})
        assert r.status_code == 200 and "TOPSECRET" not in r.text      # the library's PUMA, not the file
        assert c.get("/v1/robots/puma560").json()["name"] == "puma560"
        job = {**JOB, "robot": "puma560", "waypoints": JOB["waypoints"][:1]}
        assert "TOPSECRET" not in c.post("/v1/plan", json={"job": job}).text


def test_serve_prints_where_the_page_the_docs_and_the_data_are(tmp_path):
    import httpx
    proc = subprocess.Popen([sys.executable, "-m", "planner.cli", "serve", "--port", "0", "--data", str(tmp_path / "d")],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = [proc.stdout.readline() for _ in range(3)]
        page = lines[0].split("the page", 1)[1].split()[0]
        assert page.startswith("http://127.0.0.1:") and page.endswith("/"), lines
        assert lines[1].split()[:3] == ["API", "docs", page + "docs"], lines
        assert lines[2].split()[:2] == ["data", str(tmp_path / "d")] and "kept 30 days" in lines[2], lines
        for _ in range(100):
            try:
                assert httpx.get(page + "v1/health", timeout=1).status_code == 200
                break
            except httpx.HTTPError:
                time.sleep(0.1)
        assert httpx.get(page + "docs", timeout=5).status_code == 200
    finally:
        proc.terminate()
        proc.wait(20)
        proc.stdout.close()
        proc.stderr.close()


def test_serve_help_says_there_is_no_authentication(capsys):
    with pytest.raises(SystemExit):
        cli.main(["serve", "--help"])
    out = capsys.readouterr().out
    assert "NO user authentication" in out and "--token" in out and "--insecure" in out and "--backup" in out


def _chromium() -> str | None:
    import screenshots as shots
    if not Path(shots.CHROMIUM).exists():
        return f"{shots.CHROMIUM} is missing"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is missing"
    return None


@pytest.mark.slow      # a browser, ~15 s each on the CI machine: the slow step runs it (with test_web.py)
@pytest.mark.skipif(_chromium() is not None and os.environ.get("SIXR_REQUIRE_BROWSER") != "1", reason=str(_chromium()))
@pytest.mark.parametrize("token", [None, TOKEN])
def test_the_page_runs_under_its_csp(tmp_path, token):
    """Chromium without bypassing the CSP: the page's modules load (the robot list fills, the 3D
    view draws), no CSP violation is reported; with a token, opening /?token=TOKEN is enough."""
    import screenshots as shots
    from playwright.sync_api import sync_playwright
    with serve(tmp_path / "d", ["--token", token] if token else []) as srv, sync_playwright() as pw:
        browser = shots.launch(pw)
        try:
            page = browser.new_page()
            console, errors = [], []
            page.on("console", lambda m: console.append(m.text))
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(srv.url + (f"/?token={token}" if token else "/"))
            page.locator("#robot option[value=lai6r]").wait_for(state="attached", timeout=30_000)
            page.locator("#view canvas").wait_for(state="attached", timeout=30_000)
            assert page.url == srv.url + "/"                       # the token left the address bar
            page.click("#wp-add")                                  # a waypoint row: its inputs, the IK call
            page.locator("#wps tbody tr input.fj").last.wait_for(state="attached", timeout=10_000)
            time.sleep(1.0)
            assert not errors, errors
            assert not [m for m in console if "Content Security Policy" in m or "Refused" in m], console
        finally:
            browser.close()
