"""The browser page end to end: Playwright drives Debian's Chromium (headless) against a real
``sixr serve`` process. One server, browser and page for the module (about a minute in all).

Skipped, with the reason, when /usr/bin/chromium or playwright is missing, unless
SIXR_REQUIRE_BROWSER=1 (what .ci/run sets): then they fail.
"""

import io
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

import paper_data as P
import screenshots as shots
from serving import serve

ROOT = Path(__file__).resolve().parents[2]
JOB = tomllib.loads((ROOT / "experiments/jobs/paper_box.toml").read_text())
NOA = [0, 0, 1, 0, -1, 0, 1, 0, 0]
#: the browser checks (a Chromium and the page, about 60 s) run in the slow step (pyproject.toml)
pytestmark = pytest.mark.slow


def _missing() -> str | None:
    if not Path(shots.CHROMIUM).exists():
        return f"{shots.CHROMIUM} is missing (apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is missing (pip install -e '.[test]')"
    return None


_why = _missing()
if _why:
    if os.environ.get("SIXR_REQUIRE_BROWSER") == "1":
        raise RuntimeError(f"SIXR_REQUIRE_BROWSER=1 but {_why}")
    pytest.skip(_why, allow_module_level=True)

import httpx  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with serve(tmp_path_factory.mktemp("web") / "data") as srv:
        yield srv.url


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as pw:
        b = shots.launch(pw)
        yield b
        b.close()


@pytest.fixture(scope="module")
def page(browser, server):
    """One page for the module (the tests share it; those that need the planned paper job ask for
    the ``planned`` fixture)."""
    pg = shots.open_page(browser, server)
    yield pg
    assert not pg.js_errors, pg.js_errors
    pg.close()


def _job_model(d):
    from planner.job import parse_job
    return parse_job(d).model_dump()


def test_page_and_assets_are_served_without_a_cdn(server):
    html = httpx.get(server + "/").text
    assert '<script type="importmap">' in html and "http" not in html.split("<body>")[0].replace("http-equiv", "")
    for path in ("/web/vendor/three/build/three.module.js", "/web/vendor/three/build/three.core.js",
                 "/web/vendor/urdf-loader/src/URDFLoader.js", "/web/js/main.js", "/web/style.css"):
        assert httpx.get(server + path).status_code == 200, path


@pytest.fixture(scope="module")
def planned(page):
    """The paper job typed into the table and planned (once for the module; the tests that need
    it ask for it, so each of them also runs alone)."""
    shots.enter_job(page, JOB)
    entered = shots.state(page)
    shots.plan(page)
    return entered


def test_enter_the_paper_job_through_the_table_and_plan(page, server, planned):
    assert _job_model(planned["job"]) == _job_model(JOB)     # the table held exactly the paper's job
    nc = page.locator("#nc").inner_text()
    first_move = next(line for line in nc.splitlines() if line.startswith("MOVJ"))
    assert first_move.startswith("MOVJ C1=0.0 C2=-45.0281"), first_move
    api = httpx.post(server + "/v1/plan", json={"job": JOB}, timeout=60).json()
    assert nc.strip() == api["program"].strip()           # the planner's own text, through the API
    assert shots.state(page)["duration"] == pytest.approx(api["summary"]["cycle_time_s"])


def test_download_links_resolve(page, server, planned):
    for k, magic in (("program", b"// paper_box"), ("mcap", b"\x89MCAP0\r\n"), ("csv", b"t_s,q1_deg"), ("plot", b"\x89PNG")):
        href = page.get_attribute(f"#dl-{k}", "href")
        r = httpx.get(server + href, timeout=60)
        assert r.status_code == 200 and r.content.startswith(magic), (k, r.status_code, r.content[:20])
        assert page.get_attribute(f"#dl-{k}", "download")
    assert page.get_attribute("#dl-program", "download") == "program.nc"     # the controller's file name
    assert page.is_hidden("#dl-data")                                        # Syntec: one file


def test_time_slider_moves_the_arm_along_the_plan(page, server, planned):
    csv = httpx.get(server + page.get_attribute("#dl-csv", "href")).text.strip().splitlines()
    rows = np.array([[float(x) for x in line.split(",")] for line in csv[1:]])
    page.focus("#time")
    page.keyboard.press("End")
    end = shots.state(page)
    np.testing.assert_allclose(end["arm"]["joints_deg"], rows[-1, 1:7], atol=1e-9)
    np.testing.assert_allclose(end["arm"]["tcp_m"], rows[-1, 13:16] / 1000, atol=1e-6)
    # the return home is the last move: the page's plan ends at the start configuration, at rest
    np.testing.assert_allclose(end["arm"]["joints_deg"], planned["job"].get("start_deg", [0, 0, 0, 0, 0, 0]), atol=1e-9)
    assert end["tcp_speed_mm_s"] == pytest.approx(0.0, abs=1e-6)
    page.keyboard.press("Home")
    for _ in range(200):
        page.keyboard.press("ArrowRight")
    mid = shots.state(page)
    assert 0 < mid["time"] < end["time"]
    k = np.searchsorted(rows[:, 0], mid["time"])
    f = (mid["time"] - rows[k - 1, 0]) / (rows[k, 0] - rows[k - 1, 0])
    np.testing.assert_allclose(mid["arm"]["joints_deg"], (1 - f) * rows[k - 1, 1:7] + f * rows[k, 1:7], atol=1e-9)
    assert mid["tcp_speed_mm_s"] == pytest.approx((1 - f) * rows[k - 1, 16] + f * rows[k, 16], abs=1e-6)
    assert rows[:, 16].max() > 100                              # the TCP-speed plot has a real curve to show
    assert not np.allclose(mid["arm"]["joints_deg"], end["arm"]["joints_deg"])
    assert "t = " in page.locator("#time-label").inner_text()


def test_configuration_table_is_table6_and_a_click_shows_the_ghost(page, server, planned):
    page.click('#wps tr[data-wp="0"] td:first-child')
    shots.wait_idle(page)
    api = httpx.post(server + "/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": [220, 0, 830], "noa": NOA,
                                             "all_branches": True}).json()
    rows = page.locator("#cfgs tbody tr")
    assert rows.count() == 8 == len(api["branches"])     # the paper's Table 6: 8 branches at this pose
    shown = [rows.nth(i).locator("td").nth(1).inner_text() for i in range(rows.count())]
    assert shown == [b["labels"]["short"] for b in api["branches"]]     # the label as the API gives it
    short = {"up": "U", "down": "D", "left": "L", "right": "R", "noflip": "N", "flip": "F"}
    assert shown == [short[e] + short[s] + short[w] for _, _, (e, s, w) in P.TABLE6]
    assert rows.nth(0).locator("td").nth(1).get_attribute("title") == "shoulder left, elbow up, wrist noflip"
    for i, (_, paper_deg, _) in enumerate(P.TABLE6):   # joint columns against the paper (J5: the b5 erratum)
        got = [float(rows.nth(i).locator("td").nth(2 + j).inner_text()) for j in range(6)]
        assert np.all(np.abs(np.array(got) - paper_deg) <= [1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-3]), (i, got)
        np.testing.assert_allclose(got, api["branches"][i]["joints_deg"], rtol=0, atol=5.001e-5)   # shown to 4 decimals
        flags = rows.nth(i).locator("td").nth(11).inner_text()
        assert ("≈ wrist" in flags) == (abs(paper_deg[4]) < 5.0), (i, flags)   # theta5 0.13 deg at U-L-N/F
    assert not shots.state(page)["ghost"]["visible"]
    rows.nth(2).click()
    st = shots.state(page)
    assert st["ghost"]["visible"] and st["picked"] == 2
    np.testing.assert_allclose(st["ghost"]["joints_deg"], api["branches"][2]["joints_deg"], atol=1e-12)
    np.testing.assert_allclose(st["ghost"]["tcp_m"], np.array([220, 0, 830]) / 1000, atol=1e-6)   # the ghost reaches the target
    assert "picked" in rows.nth(2).get_attribute("class")


def _table_rows(page, answer) -> list:
    """The page's own configurations table (js/configs.js) shown with ``answer`` (a /v1/ik
    answer): per row its branch cell, its label cell and its number of cells."""
    return page.evaluate("""async (answer) => {
      const { ConfigTable } = await import('/web/js/configs.js');
      const table = document.createElement('table');
      const tbody = table.createTBody();
      const t = new ConfigTable(tbody, document.createElement('div'), { onPick: () => {}, chosenEl: document.createElement('div') });
      t.show(answer);
      return [...tbody.rows].map((r) => [r.cells[0].textContent, r.cells[1].textContent, r.cells.length]);
    }""", answer)


def test_configuration_table_lists_every_branch_it_is_given(page, server, planned):
    """As many rows as the answer's ``branches`` (a future solver class gives up to 16 per pose),
    numbered by their branch, each label as the answer gives it: the page's own table class fed
    the real /v1/ik answer of the paper's pose with a second set of 8 branches after it (the
    same rows, branch 9..16, labels ULN2 ...)."""
    api = httpx.post(server + "/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": [220, 0, 830], "noa": NOA,
                                             "all_branches": True}).json()
    k = len(api["branches"])
    more = api["branches"] + [dict(b, branch=b["branch"] + k, labels=dict(b["labels"], short=b["labels"]["short"] + "2"))
                              for b in api["branches"]]
    shown = _table_rows(page, {**api, "branches": more})
    assert len(shown) == 16 == len(more)
    assert [s[0] for s in shown] == [str(b["branch"] + 1) for b in more]
    assert [s[1] for s in shown] == [b["labels"]["short"] for b in more]
    assert {s[2] for s in shown} == {12}


def test_the_table_lists_the_general_class_solutions_of_lai6r_b80(page, server, planned):
    """The offset-wrist arm's real /v1/ik answer at a pose with more than 8 solutions (found
    from random joints by the API itself): every branch a row, each with its own label."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        q = rng.uniform(-150, 150, 6)
        fk = httpx.post(server + "/v1/fk", json={"robot": "lai6r_b80", "joints_deg": q.tolist()}).json()
        api = httpx.post(server + "/v1/ik", json={"robot": "lai6r_b80", "xyz_mm": fk["xyz_mm"],
                                                 "noa": [x for k in "noa" for x in fk["noa"][k]],
                                                 "all_branches": True}).json()
        if len(api["branches"]) > 8:
            break
    assert 8 < len(api["branches"]) <= 16
    shown = _table_rows(page, api)
    assert [s[0] for s in shown] == [str(b["branch"] + 1) for b in api["branches"]]
    assert [s[1] for s in shown] == [b["labels"]["short"] for b in api["branches"]]
    assert len({b["branch"] for b in api["branches"]}) == len(api["branches"])


def test_screenshot_is_not_blank(page, tmp_path, planned):
    from PIL import Image
    png = page.locator("#view").screenshot()
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    colours = len(np.unique(img.reshape(-1, 3), axis=0))
    assert colours > 200 and img.std() > 10, (colours, img.std())
    # the arm (orange links) and the ghost (blue) are both drawn
    orange = (img[..., 0] > 180) & (img[..., 1] > 90) & (img[..., 1] < 170) & (img[..., 2] < 90)
    assert orange.sum() > 500, orange.sum()
    full = shots.write_png(tmp_path / "page.png", page.screenshot())
    assert 0 < full <= shots.MAX_PNG_BYTES


def test_drag_the_gizmo_updates_the_table(page, planned):
    page.click('#wps tr[data-wp="1"] td:first-child')
    shots.wait_idle(page)
    before = shots.state(page)["job"]["waypoints"][1]["xyz_mm"]
    h = page.evaluate("window.sixr.gizmoHandle()")
    (x0, y0), (x1, y1) = h["xArrow"], h["xAxisEnd"]
    d = np.array([x1 - x0, y1 - y0])
    d = d / np.linalg.norm(d) * 60      # 60 px along the x arrow on screen
    page.mouse.move(x0, y0)
    page.mouse.down()
    for k in range(1, 11):
        page.mouse.move(x0 + d[0] * k / 10, y0 + d[1] * k / 10)
    page.mouse.up()
    shots.wait_idle(page)
    after = shots.state(page)["job"]["waypoints"][1]["xyz_mm"]
    assert after[0] > before[0] + 5, (before, after)          # moved along +x by a visible amount
    np.testing.assert_allclose(after[1:], before[1:], atol=1e-6)
    assert float(shots.cell(page, 1, "xyz0").input_value()) == pytest.approx(after[0], abs=1e-6)
    assert shots.state(page)["ik"]["index"] == 1           # the configurations follow the moved target
    np.testing.assert_allclose(
        shots.state(page)["ik"]["answer"]["branches"][0]["joints_deg"],
        httpx.post(page.url.rstrip("/") + "/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": after, "noa": NOA,
                                                           "all_branches": True}).json()["branches"][0]["joints_deg"])


def test_non_orthonormal_noa_is_reported_beside_its_cell(page, planned):
    shots.type_into(shots.cell(page, 3, "orient"), "1 0 0 | 0.02 0.99 x | 0 0 1")      # does not parse: caught here
    shots.plan(page)
    slot = page.locator('#wps tr[data-wp="3"] .err[data-e="orient"]')
    assert slot.inner_text().startswith("noa: expected 9 numbers")
    assert "do not parse" in page.locator('[data-err="waypoints"]').inner_text() and page.locator("#nc").inner_text() == ""
    shots.type_into(shots.cell(page, 3, "orient"), f"1 0 0 | 0.02 {float(np.sqrt(1 - 0.02 ** 2))!r} 0 | 0 0 1")
    shots.plan(page)
    slot = page.locator('#wps tr[data-wp="3"] .err[data-e="orient"]')
    assert slot.inner_text() == "waypoints[3].noa: vectors are not orthonormal (|n.o| = 0.02)"
    assert page.locator("#nc").inner_text() == ""
    assert page.locator("#plan-errors").inner_text() == ""          # not in a general box: beside its field
    shots.type_into(shots.cell(page, 3, "orient"), shots.noa_text(JOB["waypoints"][3]["noa"]))
    shots.type_into(page.locator("#start"), "0 300 0 0 0 0")                    # a job-level field
    shots.plan(page)
    assert page.locator('[data-err="start_deg"]').inner_text().startswith("start_deg[1]: 300 deg is outside the limits")
    assert slot.inner_text() == ""
    page.fill("#start", "")
    page.select_option("#dialect", "fanuc")                 # Fanuc has no FJ200: named beside the return home
    shots.plan(page)
    assert "fanuc" in page.locator('[data-err="return_home"]').inner_text() and page.locator("#nc").inner_text() == ""
    page.select_option("#dialect", "syntec")


@pytest.mark.parametrize("robot", ["lai6r", "fanuc_r2000ib", "abb_irb2400", "ur5e", "lai6r_b80", "fanuc_crx10ia"])
def test_browser_urdf_tcp_equals_the_server_fk(page, server, robot):
    """The independent check that the page draws the right arm: urdf-loader's TCP for random
    controller joints equals the planner's FK (/v1/fk) to 1e-6 m, also on a coupled robot and on the
    UR5e (a chain outside the spherical class: the page draws any robot that loads)."""
    page.select_option("#robot", robot)
    page.wait_for_function(f"window.sixr.state().robot === '{robot}'")
    shots.wait_idle(page)
    info = httpx.get(f"{server}/v1/robots/{robot}").json()
    lo, hi = np.array(info["limits_deg"]).T
    rng = np.random.default_rng(7)
    for q in rng.uniform(lo, hi, (5, 6)):
        T_page = np.array(page.evaluate("q => window.sixr.fkProbe(q)", q.tolist()))
        fk = httpx.post(f"{server}/v1/fk", json={"robot": robot, "tool_mm": info["default_tool_mm"], "joints_deg": q.tolist()}).json()
        np.testing.assert_allclose(T_page[:3, 3], np.array(fk["T_base_tcp"])[:3, 3], rtol=0, atol=1e-6)
        np.testing.assert_allclose(T_page[:3, :3], np.array(fk["T_base_tcp"])[:3, :3], rtol=0, atol=1e-9)
    st = shots.state(page)
    np.testing.assert_allclose(st["arm"]["tcp_m"], np.array(httpx.post(f"{server}/v1/fk", json={
        "robot": robot, "tool_mm": info["default_tool_mm"], "joints_deg": info["home_deg"]}).json()["xyz_mm"]) / 1000, atol=1e-6)


def test_import_a_toml_job(page):
    page.click("#import-open")
    page.fill("#import-text", (ROOT / "experiments/jobs/paper_box.toml").read_text())
    page.click("#import-go")
    page.wait_for_function("window.sixr.state().robot === 'lai6r'")
    shots.wait_idle(page)
    assert _job_model(shots.state(page)["job"]) == _job_model(JOB)
    page.click("#import-open")
    page.fill("#import-text", "robot = [")
    page.click("#import-go")
    page.wait_for_function("document.querySelector('[data-err=\"import\"]').textContent !== ''")
    assert "cannot parse the TOML" in page.locator('[data-err="import"]').inner_text()


def test_an_imported_tool_transform_is_drawn_and_solved_with(page, server):
    """A job whose tool is a flange->TCP transform: the configuration table solves with that tool
    and the ghost drawn from the URDF puts that TCP on the target (the work frame included)."""
    import robots
    import tomllib

    from kinematics.transforms import make_transform, rpy_to_matrix
    tool = {"xyz_mm": [0.0, 30.0, 120.0], "rpy_deg": [0.0, 20.0, 0.0]}
    job = {"name": "tooljob", "robot": "kuka_kr6_r700_sixx", "tool": tool,
           "work_frame": {"xyz_mm": [300.0, 0.0, 200.0], "rpy_deg": [0.0, 0.0, 30.0]},
           "waypoints": [{"xyz_mm": [100.0, 50.0, 150.0], "rpy_deg": [180.0, 0.0, 0.0]}]}
    text = "\n".join(['name = "tooljob"', 'robot = "kuka_kr6_r700_sixx"', "[tool]", "xyz_mm = [0.0, 30.0, 120.0]",
                      "rpy_deg = [0.0, 20.0, 0.0]", "[work_frame]", "xyz_mm = [300.0, 0.0, 200.0]",
                      "rpy_deg = [0.0, 0.0, 30.0]", "[[waypoints]]", "xyz_mm = [100.0, 50.0, 150.0]",
                      "rpy_deg = [180.0, 0.0, 0.0]"])
    assert tomllib.loads(text) == job
    shots.import_text(page, text)
    page.wait_for_function("window.sixr.state().robot === 'kuka_kr6_r700_sixx'")
    page.click('#wps tr[data-wp="0"] td:first-child')
    shots.wait_idle(page)
    st = shots.state(page)
    assert st["ik"]["index"] == 0
    T_flange_tcp = make_transform(rpy_to_matrix(np.radians(tool["rpy_deg"])), np.array(tool["xyz_mm"]) / 1000)
    r = robots.load("kuka_kr6_r700_sixx", T_flange_tcp=T_flange_tcp)
    T_base_work = make_transform(rpy_to_matrix(np.radians([0, 0, 30])), np.array([0.3, 0.0, 0.2]))
    target = T_base_work @ make_transform(rpy_to_matrix(np.radians([180, 0, 0])), np.array([0.1, 0.05, 0.15]))
    import kinematics
    rows = page.locator("#cfgs tbody tr")
    assert rows.count() >= 1
    rows.nth(0).click()
    ghost = shots.state(page)["ghost"]
    np.testing.assert_allclose(kinematics.fk(r, np.radians(ghost["joints_deg"])), target, atol=1e-9)   # solved with the tool
    np.testing.assert_allclose(ghost["tcp_m"], target[:3, 3], atol=1e-6)                                # and drawn with it
    shots.import_text(page, (ROOT / "experiments/jobs/paper_box.toml").read_text())   # back to the paper job
    page.wait_for_function("window.sixr.state().robot === 'lai6r'")
    shots.wait_idle(page)


def test_rotate_the_gizmo_updates_the_orientation(page, planned):
    """Rotate mode: dragging along the ring about the target's own z turns its n and o about a,
    keeps a and the position, and the table shows the new orthonormal frame."""
    page.click('#wps tr[data-wp="2"] td:first-child')
    page.click("#gz-rotate")
    shots.wait_idle(page)
    before = shots.state(page)["job"]["waypoints"][2]
    pts = page.evaluate("window.sixr.gizmoHandle()")["zRing"]
    page.mouse.move(*pts[0])
    page.mouse.down()
    for k in range(1, 21):   # along the ring, 45 -> 75 deg
        seg, f = (0, k / 10) if k <= 10 else (1, (k - 10) / 10)
        page.mouse.move(pts[seg][0] + f * (pts[seg + 1][0] - pts[seg][0]), pts[seg][1] + f * (pts[seg + 1][1] - pts[seg][1]))
    page.mouse.up()
    shots.wait_idle(page)
    page.click("#gz-move")
    after = shots.state(page)["job"]["waypoints"][2]
    np.testing.assert_allclose(after["xyz_mm"], before["xyz_mm"], atol=1e-6)
    R0 = np.column_stack([before["noa"][k] for k in "noa"])
    R1 = np.column_stack([after["noa"][k] for k in "noa"])
    np.testing.assert_allclose(R1.T @ R1, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(R1[:, 2], R0[:, 2], atol=1e-6)                 # a: the axis turned about
    angle = np.degrees(np.arccos(np.clip(R0[:, 0] @ R1[:, 0], -1, 1)))
    assert 5 < angle < 60, angle                                               # n turned by a visible amount
    shots.type_into(shots.cell(page, 2, "orient"), shots.noa_text(JOB["waypoints"][2]["noa"]))   # restore
    shots.wait_idle(page)


def test_a_krl_plan_offers_its_dat_under_the_controllers_name(page, server, planned):
    """KRL is NAME.src + NAME.dat: the page links both, named as the DEF (issue 12, item 3)."""
    page.uncheck("#home")                              # the paper's FJ200 return home is no KRL percent
    page.select_option("#dialect", "kuka")
    shots.plan(page)
    try:
        assert page.get_attribute("#dl-program", "download") == "paper_box.src"
        assert page.is_visible("#dl-data") and page.get_attribute("#dl-data", "download") == "paper_box.dat"
        dat = httpx.get(server + page.get_attribute("#dl-data", "href"), timeout=60)
        assert dat.status_code == 200 and dat.text.startswith("DEFDAT paper_box\n")
        assert "PTP XP1_START" in page.locator("#nc").inner_text()
    finally:
        page.select_option("#dialect", "syntec")
        page.check("#home")
        shots.plan(page)
    assert page.is_hidden("#dl-data")


# ---------------------------------------------------------------- first-user frictions (issue 14)

def _wrap180(d):
    return (np.asarray(d) + 180.0) % 360.0 - 180.0


def test_the_plans_configuration_is_marked_in_the_configurations_table(page, server, planned):
    """After a plan, the configurations table of each waypoint marks the row of the branch the
    selection chose there (class, a drawn check mark with an accessible name, a note with the
    planned joints); an edit makes the plan stale and the mark goes until the next plan."""
    shots.plan(page)
    job = shots.state(page)["job"]
    summary = httpx.post(server + "/v1/plan", json={"job": job}, timeout=60).json()["summary"]
    for i, label in enumerate(summary["labels"]):
        page.click(f'#wps tr[data-wp="{i}"] td:first-child')
        shots.wait_idle(page)
        chosen = page.locator("#cfgs tbody tr.chosen")
        assert chosen.count() == 1, i
        assert chosen.get_attribute("aria-current") == "true"
        mark = chosen.locator('svg[role="img"][aria-label="chosen by the plan"]')
        assert mark.count() == 1 and mark.is_visible()
        assert chosen.locator("td").nth(1).inner_text() == label
        shown = [float(chosen.locator("td").nth(2 + j).inner_text()) for j in range(6)]
        np.testing.assert_allclose(_wrap180(np.array(shown) - summary["joints_deg"][i]), 0, atol=5.001e-5)
        st = shots.state(page)
        assert st["configRows"][st["chosen"]]["labels"]["short"] == label
        assert f"is the plan's configuration at waypoint {i + 1}" in page.locator("#cfg-chosen").inner_text()
    fj = shots.cell(page, 0, "fj")
    old = fj.input_value()
    page.click('#wps tr[data-wp="0"] td:first-child')
    shots.type_into(fj, "77")
    shots.wait_idle(page)
    assert page.locator("#cfgs tbody tr.chosen").count() == 0 and page.locator("#cfg-chosen").inner_text() == ""
    assert page.locator("#nc-info").inner_text().startswith("STALE")
    shots.type_into(fj, old)
    shots.plan(page)
    assert page.locator("#cfgs tbody tr.chosen").count() == 1


def test_joint_names_are_the_robot_files(page, server):
    """KUKA's joints are A1..A6 in its robot file (and the CLI): the page's configuration table
    says so too, in its headings and in the limits column; back on lai6r they are J1..J6."""
    text = "\n".join(['name = "kukajob"', 'robot = "kuka_kr6_r700_sixx"', "[[waypoints]]",
                      "xyz_mm = [400.0, 0.0, 400.0]", "rpy_deg = [180.0, 0.0, 0.0]"])   # 6 of its 8 branches outside the limits
    try:
        shots.import_text(page, text)
        page.wait_for_function("window.sixr.state().robot === 'kuka_kr6_r700_sixx'")
        page.click('#wps tr[data-wp="0"] td:first-child')
        shots.wait_idle(page)
        names = httpx.get(f"{server}/v1/robots/kuka_kr6_r700_sixx").json()["joint_names"]
        assert names == ["A1", "A2", "A3", "A4", "A5", "A6"]
        assert page.locator("#cfgs thead th").all_inner_texts()[2:8] == names
        assert shots.state(page)["joint_names"] == names
        rows = shots.state(page)["configRows"]
        outside = [b for b in rows if not b["within_limits"]]
        assert outside, "the test pose should have a branch outside the limits"
        cells = page.locator("#cfgs tbody tr td:nth-child(9)").all_inner_texts()
        for b, text in zip(rows, cells):
            assert text == ("yes" if b["within_limits"] else f"no ({', '.join(names[j] for j in b['outside_limits'])})")
        shots.plan(page)
        note = page.locator("#cfg-chosen").inner_text()
        assert note.startswith("row 1 (ULN) is the plan's configuration at waypoint 1: A1 ") and "J1" not in note, note
    finally:
        shots.import_text(page, (ROOT / "experiments/jobs/paper_box.toml").read_text())
        page.wait_for_function("window.sixr.state().robot === 'lai6r'")
        shots.wait_idle(page)
    assert page.locator("#cfgs thead th").all_inner_texts()[2:8] == ["J1", "J2", "J3", "J4", "J5", "J6"]


def _ink(img, box, origin):
    """Fraction of dark pixels of ``img`` (RGB array of the page) inside ``box`` (page px)."""
    x0, y0 = int(round(box["x"] - origin[0])), int(round(box["y"] - origin[1]))
    x1, y1 = int(round(box["x"] + box["width"] - origin[0])), int(round(box["y"] + box["height"] - origin[1]))
    sub = img[y0 + 1:y1 - 1, x0 + 1:x1 - 1]
    return float((sub.sum(axis=-1) < 3 * 110).mean())


def test_play_and_pause_are_drawn_icons_with_labels(page, planned):
    """The play button draws a triangle and, while playing, two bars (inline SVG: the U+23F8
    glyph is missing from the fonts and rendered as a box), named by aria-label."""
    from PIL import Image
    shots.plan(page)
    button = page.locator("#play")
    assert button.is_enabled() and button.get_attribute("aria-label") == "play"
    assert page.evaluate("document.getElementById('play').textContent.trim()") == ""   # no glyph to miss
    icon = page.locator("#play svg:visible")
    assert icon.count() == 1 and "icon-play" in icon.get_attribute("class")
    page.locator("#time").focus()
    page.keyboard.press("Home")
    button.click()
    try:
        assert button.get_attribute("aria-label") == "pause"
        icon = page.locator("#play svg:visible")
        assert icon.count() == 1 and "icon-pause" in icon.get_attribute("class")
        b, ib = button.bounding_box(), icon.bounding_box()
        assert ib["width"] >= 10 and ib["height"] >= 10
        assert b["x"] <= ib["x"] and ib["x"] + ib["width"] <= b["x"] + b["width"]
        assert b["y"] <= ib["y"] and ib["y"] + ib["height"] <= b["y"] + b["height"]
        bars = [r.bounding_box() for r in icon.locator("rect").all()]
        png = page.screenshot(clip=b)
        img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
        assert [_ink(img, bar, (b["x"], b["y"])) > 0.8 for bar in bars] == [True, True]   # two solid bars
        mid = int((bars[0]["x"] + bars[0]["width"] + bars[1]["x"]) / 2 - b["x"])            # the column between them
        column = img[int(bars[0]["y"] - b["y"]) + 1:int(bars[0]["y"] + bars[0]["height"] - b["y"]) - 1, mid]
        assert (column.sum(axis=-1) < 3 * 110).mean() < 0.1                                  # is not inked
    finally:
        if button.get_attribute("aria-label") == "pause":
            button.click()
    assert button.get_attribute("aria-label") == "play" and "icon-play" in page.locator("#play svg:visible").get_attribute("class")


def _red_pixels(page, xy, r=9):
    from PIL import Image
    img = np.asarray(Image.open(io.BytesIO(page.screenshot(clip={"x": xy[0] - r, "y": xy[1] - r, "width": 2 * r, "height": 2 * r})))
                     .convert("RGB")).astype(int)
    return int((np.abs(img - [0xd9, 0x30, 0x25]).max(axis=-1) <= 12).sum())   # the marker's 0xd93025 (not the gizmo's, the path's reds)


def test_an_unreachable_waypoint_is_red_and_named(page, planned):
    """A target beyond the arm's reach gets a red marker in the view, a marked row and a message
    naming the waypoint and by how much it is out of reach; fixed, all three go."""
    xyz = JOB["waypoints"][3]["xyz_mm"]
    page.click('#wps tr[data-wp="3"] td:first-child')
    shots.type_into(shots.cell(page, 3, "xyz0"), "800")       # 189 mm beyond, on screen
    shots.type_into(shots.cell(page, 3, "xyz1"), "-800")
    page.click('#wps tr[data-wp="0"] td:first-child')      # the gizmo on another target: waypoint 4's marker shows
    shots.wait_idle(page)
    try:
        row = page.locator('#wps tr[data-wp="3"]')
        assert "unreachable" in (row.get_attribute("class") or "")
        msg = page.locator("#reach-msg").inner_text()
        name = JOB["waypoints"][3].get("name")
        assert msg.startswith(f"waypoint 4{f' ({name})' if name else ''} cannot be reached: beyond reach by "), msg
        assert page.locator("#reach-msg").get_attribute("role") == "status"
        st = shots.state(page)
        assert [u["index"] for u in st["unreachable"]] == [3] and st["unreachable"][0]["status"] == "beyond_reach"
        target = page.evaluate("window.sixr.targetScreen(3)")
        c = target["canvas"]
        assert c["left"] < target["xy"][0] < c["left"] + c["width"] and c["top"] < target["xy"][1] < c["top"] + c["height"]
        assert _red_pixels(page, target["xy"]) >= 8
        other = page.evaluate("window.sixr.targetScreen(5)")
        assert _red_pixels(page, other["xy"]) == 0 and "unreachable" not in (page.locator('#wps tr[data-wp="5"]').get_attribute("class") or "")
    finally:
        shots.type_into(shots.cell(page, 3, "xyz0"), f"{xyz[0]:g}")
        shots.type_into(shots.cell(page, 3, "xyz1"), f"{xyz[1]:g}")
        shots.wait_idle(page)
    assert shots.state(page)["unreachable"] == [] and page.locator("#reach-msg").inner_text() == ""
    assert "unreachable" not in (page.locator('#wps tr[data-wp="3"]').get_attribute("class") or "")
    assert _red_pixels(page, page.evaluate("window.sixr.targetScreen(3)")["xy"]) == 0


def _drag_far_along_x(page, i):
    """Drag waypoint i's gizmo x arrow to the viewport's edge; returns (before, after, st, target, far, mouse end)."""
    page.click(f'#wps tr[data-wp="{i}"] td:first-child')
    shots.wait_idle(page)
    before = shots.state(page)["job"]["waypoints"][i]["xyz_mm"]
    h = page.evaluate("window.sixr.gizmoHandle()")
    (x0, y0), (x1, y1) = h["xArrow"], h["xAxisEnd"]
    d = np.array([x1 - x0, y1 - y0])
    d = d / np.linalg.norm(d)
    vw, vh = shots.VIEWPORT["width"] - 2, shots.VIEWPORT["height"] - 2
    far = min(t for t in (((vw if d[0] > 0 else 1) - x0) / d[0] if d[0] else np.inf,
                          ((vh if d[1] > 0 else 1) - y0) / d[1] if d[1] else np.inf) if t > 0)
    page.mouse.move(x0, y0)
    page.mouse.down()
    for k in range(1, 41):
        page.mouse.move(x0 + d[0] * far * k / 40, y0 + d[1] * far * k / 40)
    page.mouse.up()
    shots.wait_idle(page)
    after = shots.state(page)["job"]["waypoints"][i]["xyz_mm"]
    box = page.locator("#view canvas").bounding_box()
    canvas = {"left": box["x"], "top": box["y"], "width": box["width"], "height": box["height"]}
    return before, after, page.evaluate("window.sixr.gizmoHandle()")["centre"], canvas, far, (x0 + d[0] * far, y0 + d[1] * far)


def _inside(xy, c, margin=0.0):
    return (c["left"] + margin <= xy[0] <= c["left"] + c["width"] - margin
            and c["top"] + margin <= xy[1] <= c["top"] + c["height"] - margin)


@pytest.mark.parametrize("zoom", ["whole arm in view", "zoomed in"])
def test_a_dragged_target_stays_in_the_view_and_the_reach(page, server, planned, zoom):
    """Dragging the gizmo's x arrow far past the canvas edge moves the target only to the edge of
    the robot's reach sphere (the whole arm in view) or of the view (zoomed in), never off-screen;
    the table holds where it stopped. The reach bound: the D-H lengths |a| + |b| and the tool."""
    info = httpx.get(f"{server}/v1/robots/lai6r").json()
    reach_m = (sum(abs(r["a_mm"]) + abs(r["b_mm"]) for r in info["dh"]) + JOB["tool"]["length_mm"]) / 1000
    assert JOB["work_frame"] == {"xyz_mm": [0, 0, 0], "rpy_deg": [0, 0, 0]}           # table xyz = base frame
    if zoom == "zoomed in":
        page.click('#wps tr[data-wp="1"] td:first-child')
        shots.wait_idle(page)
        page.mouse.move(*page.evaluate("window.sixr.gizmoHandle()")["centre"])
        page.mouse.wheel(0, -600)                  # OrbitControls: dolly in
        page.wait_for_timeout(300)
    try:
        before, after, xy, c, far, end = _drag_far_along_x(page, 1)
        assert far > 300 and not _inside(end, c)                                   # the mouse left the canvas
        assert _inside(xy, c), (xy, c)                                             # the target did not
        r = np.linalg.norm(after) / 1000
        assert r <= reach_m + 1e-6                                                 # (to the micrometre)
        if zoom == "zoomed in":
            assert r < reach_m - 0.05 and not _inside(xy, c, margin=0.05 * c["width"])   # stopped by the view's edge
        assert after[0] > before[0] + 10, (before, after)                         # it did move, along x only
        np.testing.assert_allclose(after[1:], before[1:], atol=1e-6)
        assert float(shots.cell(page, 1, "xyz0").input_value()) == pytest.approx(after[0], abs=1e-6)
    finally:
        shots.type_into(shots.cell(page, 1, "xyz0"), f"{JOB['waypoints'][1]['xyz_mm'][0]:g}")
        shots.wait_idle(page)
        if zoom == "zoomed in":
            page.mouse.move(*page.evaluate("window.sixr.gizmoHandle()")["centre"])
            page.mouse.wheel(0, 600)
            page.wait_for_timeout(300)


def test_a_jobs_cell_is_drawn_the_table_marks_collisions_and_the_plan_shows_its_clearance(page, server):
    """A job with obstacles (imported): the scene holds one translucent mesh per obstacle at its
    pose in the base frame (the work frame applied, worked out here) with its size, the tool's
    cylinder rides on link6 between the flange and the TCP (FK); a ball on one branch's elbow
    marks that branch's rows in the configurations table with what it hits; the plan's least
    clearance is the line under the program, as plan.json says."""
    import json

    import kinematics
    import robots
    from kinematics.pinocchio_model import urdf_link_frames
    yaw, wf = 30.0, [10.0, 20.0, 0.0]
    c, s = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
    Rw = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    wp = JOB["waypoints"][0]
    ik = httpx.post(server + "/v1/ik", json={"robot": "lai6r", "tool_mm": 10, "xyz_mm": wp["xyz_mm"], "noa": NOA,
                                            "all_branches": True, "work_frame": {"xyz_mm": wf, "rpy_deg": [0, 0, yaw]}}).json()
    rob = robots.load("lai6r", tool_length_mm=10)
    up = ik["branches"][0]                                       # U-L-N: its elbow gets the ball
    elbow = urdf_link_frames(rob, np.radians(up["joints_deg"])[None])[0, 3, :3, 3]
    obstacles = [
        {"name": "table", "shape": "box", "size_mm": [200.0, 300.0, 40.0], "xyz_mm": [500.0, 0.0, 200.0], "rpy_deg": [0, 0, 20]},
        {"name": "post", "shape": "cylinder", "radius_mm": 50.0, "length_mm": 600.0, "xyz_mm": [-200.0, 500.0, 300.0],
         "frame": "base"},
        {"name": "ball", "shape": "sphere", "radius_mm": 40.0, "xyz_mm": (elbow * 1000).tolist(), "frame": "base"},
    ]
    job = {"name": "celljob", "robot": "lai6r", "tool": {"length_mm": 10.0, "radius_mm": 14.0},
           "work_frame": {"xyz_mm": wf, "rpy_deg": [0, 0, yaw]}, "obstacles": obstacles, "clearance_mm": 10.0,
           "self_collision": False,       # at these targets the down-elbow branches bring link3 within 10 mm of the tool
           "waypoints": [dict(w, fj=50, pl=10) for w in JOB["waypoints"][:3]]}
    shots.import_text(page, json.dumps(job))
    page.wait_for_function("window.sixr.state().job.name === 'celljob' && window.sixr.state().cellDrawn.length === 4")
    page.click('#wps tr[data-wp="0"] td:first-child')
    shots.wait_idle(page)
    st = shots.state(page)
    assert st["job"]["obstacles"] == obstacles and st["job"]["tool"] == job["tool"]      # kept as imported
    drawn = {d["cellName"]: d for d in st["cellDrawn"]}
    assert set(drawn) == {"table", "post", "ball", "tool"}
    # the box: in the work frame, turned by the work frame's yaw and its own
    T = np.array(drawn["table"]["T_world"])
    np.testing.assert_allclose(T[:3, 3], (Rw @ np.array(obstacles[0]["xyz_mm"]) + wf) / 1000, atol=1e-9)
    t = np.radians(yaw + 20)
    np.testing.assert_allclose(T[:3, :3], [[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]], atol=1e-9)
    np.testing.assert_allclose(drawn["table"]["geometry_box"]["max"], [0.1, 0.15, 0.02], atol=1e-9)
    np.testing.assert_allclose(np.array(drawn["post"]["T_world"])[:3, 3], [-0.2, 0.5, 0.3], atol=1e-9)
    np.testing.assert_allclose(drawn["post"]["geometry_box"]["max"], [0.05, 0.05, 0.3], atol=1e-6)     # along z
    np.testing.assert_allclose(np.array(drawn["ball"]["T_world"])[:3, 3], elbow, atol=1e-9)
    np.testing.assert_allclose(drawn["ball"]["geometry_box"]["max"], [0.04] * 3, atol=1e-6)
    assert all(drawn[n]["parent"] == "base" and 0 < drawn[n]["opacity"] < 1 for n in ("table", "post", "ball"))
    tool = drawn["tool"]
    assert tool["parent"] == "link6" and tool["kind"] == "cylinder"
    np.testing.assert_allclose(tool["geometry_box"]["max"], [0.014, 0.014, 0.005], atol=1e-6)
    q = np.radians(st["arm"]["joints_deg"])
    flange, tcp = kinematics.fk(robots.load("lai6r", tool_length_mm=0), q)[:3, 3], kinematics.fk(rob, q)[:3, 3]
    np.testing.assert_allclose(np.array(tool["T_world"])[:3, 3], (flange + tcp) / 2, atol=1e-6)
    # the configurations table: the up-elbow branches hit the ball, no other does
    rows = page.locator("#cfgs tbody tr")
    assert page.is_visible("#cfg-coll") and rows.count() == len(st["configRows"])
    for i, b in enumerate(st["configRows"]):
        same_elbow = np.allclose(urdf_link_frames(rob, np.radians(b["joints_deg"])[None])[0, 3, :3, 3], elbow, atol=1e-9)
        text = rows.nth(i).locator("td").last.inner_text()
        klass = rows.nth(i).get_attribute("class") or ""
        if same_elbow:
            assert b["collision"] and "ball" in b["collision"]["hits"] and "collides" in klass and "ball" in text, (i, b)
        elif b["collision"] is None:
            assert text == "free" and "collides" not in klass, (i, b)
        else:                                   # the arm against itself (self_collision: on with obstacles)
            assert "ball" not in b["collision"]["hits"] and "ball" not in text and "collides" in klass, (i, b)
    assert any("collides" in (rows.nth(i).get_attribute("class") or "") for i in range(rows.count()))
    # the plan's least clearance under the program, as plan.json has it
    shots.plan(page)
    assert not page.locator('[data-err="plan"]').inner_text()
    pj = httpx.get(server + page.get_attribute("#dl-program", "href").rsplit("/", 1)[0] + "/plan", timeout=60).json()
    cell = pj["cell"]
    line = page.locator("#clearance").inner_text()
    assert line.startswith(f"min clearance {cell['min_clearance_mm']:.1f} mm ({'–'.join(cell['min_clearance_pair'])}, "
                           f"move {cell['min_clearance_move'] + 1})"), line
    assert cell["min_clearance_mm"] >= 10.0 - 1e-6
    shots.import_text(page, (ROOT / "experiments/jobs/paper_box.toml").read_text())   # back to the paper job
    page.wait_for_function("window.sixr.state().robot === 'lai6r' && window.sixr.state().job.name === 'paper_box'")
    shots.wait_idle(page)
    assert shots.state(page)["cellDrawn"] == [] or [d["cellName"] for d in shots.state(page)["cellDrawn"]] == ["tool"]
