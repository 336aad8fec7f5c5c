"""`ebcage studio` in a real browser (issue 26): the studio is started by the test as a process
(`python -m ebcage studio ... --port 0 --no-browser`, 127.0.0.1 only, stopped at the end), and
Debian's headless Chromium, driven by Selenium through Debian's chromedriver, edits the page.

Moving a slider changes the certified energy to what `ebcage synth` reports for the same scene
and options; setting the pose through the page's fields and dragging the part give `analyze`'s
bound there; a scene saved from the page loads back; a bad value shows the CLI's message beside
its field; no console error, and every request the browser makes goes to 127.0.0.1.  The
screenshot is copied to docs/studio.png when EBCAGE_UPDATE_DOCS=1."""

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import urlparse

import pytest

from _browser import CHROMEDRIVER, CHROMIUM, chrome

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)),
                       reason="needs Debian's chromium and chromedriver (apt-get install chromium chromium-driver)"),
]
webdriver = pytest.importorskip("selenium.webdriver")
pytest.importorskip("starlette")
pytest.importorskip("uvicorn")

from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

from ebcage import analyze  # noqa: E402
from ebcage.cli import main  # noqa: E402
from ebcage.library import compose_scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PART, GRIPPER, POTENTIAL = "hex", "parallel-jaw:opening=0.11", "gravity"
RUN = ["--samples", "4000", "--seed", "3"]
WAIT = 240  # generous: other jobs share the cores; nothing here asserts on time


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    """The studio process on a free port: (url, its working folder)."""
    folder = tmp_path_factory.mktemp("studio")
    cmd = [sys.executable, "-m", "ebcage", "studio", "--object", PART, "--gripper", GRIPPER, "--potential",
           POTENTIAL, *RUN, "--pose", "0", "0.02", "0.5235988", "--port", "0", "--no-browser"]
    proc = subprocess.Popen(cmd, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert m, (line, proc.stderr.read() if proc.poll() is not None else "")
        yield m.group(0), folder
    finally:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


@pytest.fixture(scope="module")
def browser():
    with chrome("1500,1150", exclude=["127.0.0.1"], files=False, offline=False, performance=True) as driver:
        yield driver


def wait_done(driver):
    """Wait for the answer to the page's newest request to be complete; returns its messages."""
    WebDriverWait(driver, WAIT).until(lambda d: d.execute_script(
        "const s = window.studio; return s && s.last.done && s.last.done.id === s.S.id"))
    return json.loads(driver.execute_script("return JSON.stringify(window.studio.last)"))


def request_id(driver):
    return driver.execute_script("return window.studio.S.id")


def set_field(driver, field_id, value):
    el = driver.find_element(By.ID, field_id)
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", el)
    el.clear()
    el.send_keys(value + Keys.TAB)  # leaving the field fires its change event


def assert_clean(driver):
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []
    assert driver.execute_script("return window.studio.errors") == []
    hosts = set()
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg["method"] in ("Network.requestWillBeSent", "Network.webSocketCreated"):
            url = msg["params"].get("request", {}).get("url") or msg["params"].get("url")
            if url and not url.startswith(("data:", "blob:")):
                hosts.add(urlparse(url).hostname)
    assert hosts == {"127.0.0.1"}


def synth_best(tmp_path, gripper, extra=()):
    out = tmp_path / f"synth-{len(list(tmp_path.iterdir()))}.json"
    assert main(["synth", "--object", PART, "--gripper", gripper, "--potential", POTENTIAL, *RUN, "--quiet",
                 "--out", str(out), *extra]) == 0
    return json.loads(out.read_text())["cages"]


def test_slider_pose_drag_save_load_and_errors(studio, browser, tmp_path, capsys):
    url, folder = studio
    browser.get(url)
    first = wait_done(browser)
    assert first["done"]["complete"] is True
    assert [m for m in browser.execute_script("return window.studio.messages")][:3] == ["fields", "scene", "slices"]
    assert browser.find_element(By.ID, "gripper").get_attribute("value") == GRIPPER
    before = first["complex"]["cages"][0]["energy"]
    # the potential's fields: the parameters its spec grammar lists (gravity: g)
    assert [o.get_attribute("value") for o in browser.find_elements(
        By.CSS_SELECTOR, "#potential-add-option option")][1:] == ["g"]

    # move the opening slider: the certified energy changes to what `ebcage synth` reports
    slider = browser.find_element(By.ID, "s-gripper-opening")
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'})", slider)
    for _ in range(6):
        slider.send_keys(Keys.ARROW_RIGHT)
    WebDriverWait(browser, WAIT).until(
        lambda d: d.find_element(By.ID, "gripper").get_attribute("value") != GRIPPER)
    after = wait_done(browser)
    spec = browser.find_element(By.ID, "gripper").get_attribute("value")
    assert spec.startswith("parallel-jaw:opening=") and float(spec.split("=")[1]) > 0.11
    cages = after["complex"]["cages"]
    assert cages[0]["energy"] != before
    want = synth_best(tmp_path, spec)
    assert len(cages) == len(want)
    for got, c in zip(cages, want):
        if not got["complete"]:
            assert got["energy"] == pytest.approx(c["energy"], rel=1e-7)
    assert cages[0]["energy"] == pytest.approx(want[0]["energy"], rel=1e-7)
    shown = float(browser.find_element(By.ID, "best").text)
    assert shown == pytest.approx(want[0]["energy"], rel=1e-5)
    scene = compose_scene(PART, spec, POTENTIAL)
    # every panel drawn: the screenshot of the docs
    for div in ("scene-fig", "cspace", "diagram", "escape"):
        assert browser.execute_script(f"return document.querySelectorAll('#{div} .main-svg .trace').length") > 0
    shot = tmp_path / "studio.png"
    browser.execute_script("window.scrollTo(0, 0)")
    browser.save_screenshot(str(shot))
    assert shot.stat().st_size > 10_000
    if os.environ.get("EBCAGE_UPDATE_DOCS") == "1":
        shutil.copyfile(shot, ROOT / "docs" / "studio.png")

    # the pose through the page's fields: the readout is analyze's bound there
    pose = [round(v, 6) + 0.0 for v in cages[0]["pose"]]
    pose[1] = round(pose[1] + 0.003, 6)
    for name, v in zip(("x", "y", "theta"), pose):
        set_field(browser, f"f-pose-{name}", repr(v))
    WebDriverWait(browser, WAIT).until(lambda d: d.execute_script(
        "return window.studio.S.state.pose.map(Number)") == pytest.approx(pose, abs=1e-12))
    at = wait_done(browser)
    a = analyze(scene, pose, samples=4000, seed=3, upper=False)
    if a.collision_free:
        assert at["complex"]["pose"]["lower"] == pytest.approx(a.lower, rel=1e-9)
        assert at["pose"]["pose"]["lower"] <= a.lower
    else:
        assert at["complex"]["pose"]["free"] is False
        assert browser.find_element(By.ID, "pose-bound").text == "in collision"

    # drag the part in the scene figure: the pose moves with it, and the bound is analyze's there
    shape = browser.find_element(By.CSS_SELECTOR, "#scene-fig .shapelayer path")
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'})", shape)
    old = list(at["scene"]["pose"])
    ActionChains(browser).move_to_element(shape).click_and_hold().move_by_offset(6, 3).move_by_offset(6, 3) \
        .release().perform()
    WebDriverWait(browser, WAIT).until(lambda d: json.loads(d.execute_script(
        "return JSON.stringify(window.studio.S.pose)"))[0] != old[0])
    dragged = wait_done(browser)
    moved = dragged["scene"]["pose"]
    assert moved[0] > old[0] and moved[2] == pytest.approx(old[2])  # dragged to the right, not turned
    a = analyze(scene, moved, samples=4000, seed=3, upper=False)
    assert dragged["complex"]["pose"]["free"] == a.collision_free
    if a.collision_free:
        assert dragged["complex"]["pose"]["lower"] == pytest.approx(a.lower, rel=1e-9)

    # save the scene and load it back: the same spec, the same certified cages
    set_field(browser, "save-path", "design.json")
    browser.find_element(By.CSS_SELECTOR, 'button[data-save="scene"]').click()
    WebDriverWait(browser, WAIT).until(lambda d: d.execute_script("return document.body.dataset.saved"))
    saved = folder / "design.json"
    assert json.loads(saved.read_text())["source"]["gripper"]["library"] == spec
    browser.find_element(By.CSS_SELECTOR, 'button[data-save="scene"]').click()  # again: refused, not clobbered
    WebDriverWait(browser, WAIT).until(lambda d: "exists" in d.find_element(
        By.CSS_SELECTOR, '.err[data-for="save"]').text)
    set_field(browser, "gripper", "zymark")
    wait_done(browser)
    rid = request_id(browser)
    set_field(browser, "load-path", "design.json")
    browser.find_element(By.ID, "load").click()
    WebDriverWait(browser, WAIT).until(lambda d: request_id(d) > rid)
    loaded = wait_done(browser)
    assert browser.find_element(By.ID, "gripper").get_attribute("value") == spec
    assert browser.find_element(By.ID, "s-gripper-opening")  # the library spec's sliders are back
    assert [c["energy"] for c in loaded["complex"]["cages"]] == [c["energy"] for c in cages]

    # a bad value beside its field: the CLI's own message
    set_field(browser, "f-gripper-opening", "-0.2")
    wait_done(browser)
    err = browser.find_element(By.CSS_SELECTOR, '.err[data-for="gripper.opening"]').text
    capsys.readouterr()
    assert main(["synth", "--object", PART, "--gripper", "parallel-jaw:opening=-0.2", "--quiet"]) == 2
    assert capsys.readouterr().err.strip() == f"ebcage: error: {err}"
    assert "f-gripper-opening" in [e.get_attribute("id") for e in browser.find_elements(By.CSS_SELECTOR, "input.bad")]
    set_field(browser, "f-gripper-opening", "0.12")
    wait_done(browser)
    assert browser.find_element(By.CSS_SELECTOR, '.err[data-for="gripper.opening"]').text == ""

    # a URDF gripper: a field per option its spec gives, a menu of the ones its loader takes
    if importlib.util.find_spec("yourdfpy") is not None:
        from test_studio_server import HAND
        (folder / "hand.urdf").write_text(HAND)
        set_field(browser, "gripper", "hand.urdf:opening=0.12,height=0.01")
        urdf = wait_done(browser)
        assert urdf["fields"]["errors"] == {} and urdf["complex"]["cages"]
        assert browser.find_element(By.ID, "f-gripper-opening").get_attribute("value") == "0.12"
        menu = [o.get_attribute("value") for o in browser.find_elements(By.CSS_SELECTOR, "#gripper-add-option option")]
        assert {"closure", "joints", "plane"} <= set(menu)
        set_field(browser, "gripper", spec)
        wait_done(browser)

    # the panels are drawn, the readouts filled
    for div in ("scene-fig", "cspace", "diagram"):
        assert browser.execute_script(f"return document.querySelectorAll('#{div} .main-svg .trace').length") > 0
    assert "%" in browser.find_element(By.ID, "success").text
    # the figure of what is on screen, as a PNG written by the server
    set_field(browser, "save-path", "figure.png")
    browser.find_element(By.CSS_SELECTOR, 'button[data-save="png"]').click()
    WebDriverWait(browser, WAIT).until(lambda d: (d.execute_script("return document.body.dataset.saved") or "")
                                       .endswith("figure.png"))
    assert (folder / "figure.png").read_bytes()[:4] == b"\x89PNG"
    browser.find_element(By.ID, "play").click()
    time.sleep(0.5)
    assert_clean(browser)
