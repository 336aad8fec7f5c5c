"""The report in a real browser (issue 16): Debian's headless Chromium driven by Selenium through
Debian's chromedriver (no selenium-manager download), started and stopped here, with the network
blocked.  The report of the demo result must render every figure without a JavaScript error,
make no network request, react to the theta slider with the exact slice, link diagram points to
cages, stay under 5 MB and open quickly.  The screenshot is kept in the test's tmp dir and
copied to docs/report.png when EBCAGE_UPDATE_DOCS=1."""

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import shapely

from _browser import CHROMEDRIVER, CHROMIUM, chrome

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)),
                       reason="needs Debian's chromium and chromedriver (apt-get install chromium chromium-driver)"),
]
webdriver = pytest.importorskip("selenium.webdriver")
pytest.importorskip("plotly")

from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

from ebcage import synthesize  # noqa: E402
from ebcage.library import scenes  # noqa: E402
from ebcage.report import cspace  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def browser():
    with chrome("1400,1750") as driver:
        yield driver


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The demo's run (`make demo`: the cup, 200,000 samples, seed 0) and its report, with the
    escape path of the best cage."""
    d = tmp_path_factory.mktemp("report")
    res = synthesize(scenes.load("cup"), samples=200_000, seed=0)
    path = res.report(d / "cup-report.html", escape_paths=1)
    return res, path


def open_page(driver, path: Path) -> dict:
    driver.get_log("browser")  # drop what earlier pages logged
    driver.get(path.resolve().as_uri())
    WebDriverWait(driver, 60).until(lambda d: d.execute_script("return document.body.dataset.ready"))
    assert driver.execute_script("return document.body.dataset.ready") == "1", \
        driver.execute_script("return window.ebcage.errors")
    return driver.execute_script(
        "const n = performance.getEntriesByType('navigation')[0];"
        "const p = performance.getEntriesByName('ebcage-plotly-loaded')[0];"
        "return {load: n.loadEventEnd, interactive: n.domInteractive, ready: window.ebcage.readyAt,"
        "        plotly: p ? p.startTime : null};")


def assert_clean(driver):
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []
    assert driver.execute_script("return window.ebcage.errors") == []
    urls = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert [u for u in urls if u.startswith(("http:", "https:", "ws:", "wss:"))] == []


def wait_highlight(driver, rank) -> None:
    WebDriverWait(driver, 10).until(lambda d: d.execute_script("return document.body.dataset.highlight") == str(rank))


def trace(driver, div: str, name: str) -> dict:
    return driver.execute_script(
        "const t = document.getElementById(arguments[0]).data.find(t => t.name === arguments[1]);"
        "return t ? {x: t.x, y: t.y} : null;", div, name)


def rings_area(x, y) -> float:
    """Area of the rings of a plotly fill trace (null-separated), signed rings summed."""
    total, ring = 0.0, []
    for a, b in list(zip(x, y)) + [(None, None)]:
        if a is None:
            if len(ring) >= 3:
                r = np.asarray(ring)
                total += 0.5 * np.sum(r[:, 0] * np.roll(r[:, 1], -1) - np.roll(r[:, 0], -1) * r[:, 1])
            ring = []
        else:
            ring.append((a, b))
    return total


def test_demo_report_renders_offline_fast_and_reacts(browser, demo):
    res, path = demo
    size = path.stat().st_size
    times = open_page(browser, path)
    print(f"\nreport of the demo: {size / 1e6:.2f} MB; load event at {times['load']:.0f} ms, "
          f"all figures drawn at {times['ready']:.0f} ms after navigation start "
          f"(plotly.js parsed and run by {times['plotly']:.0f} ms)")
    assert size < 5_000_000
    # generous: the target is < 2 s (about 0.5-2 s measured on this 2-core machine when quiet), but the
    # test must not fail because other jobs share the cores (11 s were seen at a load average of 19)
    assert times["ready"] < 30_000
    assert_clean(browser)
    # every figure rendered: plotly's SVG with its traces, the heat map of the diagram drawn
    for div in ("scene", "diagram", "cspace", "timings", "escape"):
        n = browser.execute_script(f"return document.querySelectorAll('#{div} .main-svg .trace').length")
        assert n > 0, div
    assert browser.execute_script("return document.querySelectorAll('#diagram .hm image').length") == 2
    assert len(browser.find_elements(By.CSS_SELECTOR, "#cages tbody tr")) == len(res.cages)

    # the theta slider: one step moves the slice, and what is drawn is the exact collision region
    slider = browser.find_element(By.ID, "theta")
    k0 = int(slider.get_attribute("value"))
    before = trace(browser, "cspace", "collision")
    slider.send_keys(Keys.ARROW_RIGHT)
    WebDriverWait(browser, 10).until(lambda d: d.find_element(By.ID, "cspace").get_attribute("data-slice") != str(k0))
    k1 = int(browser.find_element(By.ID, "cspace").get_attribute("data-slice"))
    assert k1 == (k0 + 1) % 72
    after = trace(browser, "cspace", "collision")
    assert after["x"] != before["x"]
    theta1 = 2 * np.pi * k1 / 72
    exact = cspace.collision_region(res.scene, theta1).intersection(shapely.box(*cspace.view_box(res.scene)))
    assert rings_area(after["x"], after["y"]) == pytest.approx(exact.area, rel=2e-3)
    assert_clean(browser)

    # hovering the reported pair of cage #1 in the diagram lights the cage up in the scene
    assert browser.execute_script("return document.body.dataset.highlight") is None
    assert hover_point(browser, "diagram", "reported", 0) == 1
    wait_highlight(browser, "1")
    hl = trace(browser, "scene", "highlight")
    np.testing.assert_allclose(np.c_[hl["x"], hl["y"]][:-1], res.scene.object_at(res.cages[0].pose), atol=1e-5)
    assert_clean(browser)

    shot = path.with_suffix(".png")
    browser.execute_script("window.scrollTo(0, 0)")
    browser.save_screenshot(str(shot))
    assert shot.stat().st_size > 10_000
    if os.environ.get("EBCAGE_UPDATE_DOCS") == "1":
        shutil.copyfile(shot, ROOT / "docs" / "report.png")


POINTS_JS = """
    const groups = document.querySelectorAll('#' + arguments[0] + ' .scatterlayer .trace');
    const g = Array.from(groups).find(g => g.__data__ && g.__data__[0].trace.name === arguments[1]);
    return Array.from(g.querySelectorAll('path.point'));"""


def most_isolated(driver, div: str, name: str):
    """The drawn marker of trace ``name`` farthest from the others: (index, distance in px)."""
    points = driver.execute_script(POINTS_JS, div, name)
    centres = np.array([[r["x"] + r["width"] / 2, r["y"] + r["height"] / 2] for r in
                        (driver.execute_script("return arguments[0].getBoundingClientRect()", p) for p in points)])
    if len(centres) == 1:
        return 0, np.inf
    d = np.hypot(*(centres[:, None, :] - centres[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    i = int(np.argmax(d.min(1)))
    return i, float(d[i].min())


def hover_point(driver, div: str, name: str, index: int, click: bool = False) -> int:
    """Move the real mouse onto the drawn marker ``index`` of trace ``name`` (the SVG element
    plotly rendered for it), click it if asked; returns the cage rank plotly reports hovering."""
    el = driver.find_element(By.ID, div)
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'})", el)
    point = driver.execute_script(POINTS_JS, div, name)[index]
    chain = ActionChains(driver).move_to_element(point).move_by_offset(1, 0).move_by_offset(-1, 0)
    (chain.click() if click else chain).perform()
    WebDriverWait(driver, 10).until(lambda d: d.execute_script(
        "const h = document.getElementById(arguments[0])._hoverdata; return h && h.length > 0", div))
    return driver.execute_script("return document.getElementById(arguments[0])._hoverdata[0].customdata", div)


def test_diagram_and_scene_are_linked_both_ways(browser, tmp_path):
    """A scene with complete and finite cages: hovering a reported pair in the diagram lights its
    cage up in the scene and the table, and clicking a cage's marker in the scene lights its pair."""
    from ebcage.library import compose_scene
    res = synthesize(compose_scene("hex", "four-disc:ring_radius=0.085", "gravity"), samples=30_000, seed=0)
    assert len(res.cages) >= 2
    path = res.report(tmp_path / "hex.html", slices=36)
    open_page(browser, path)
    ranks = browser.execute_script("return document.getElementById('diagram').data"
                                   ".find(t => t.name === 'reported').customdata")
    i, gap = most_isolated(browser, "diagram", "reported")
    hovered = hover_point(browser, "diagram", "reported", i)
    if gap > 12:  # markers are 10 px wide: an isolated one is the one under the mouse
        assert hovered == ranks[i]
    wait_highlight(browser, str(hovered))
    c = res.cages[hovered - 1]
    hl = trace(browser, "scene", "highlight")
    np.testing.assert_allclose(np.c_[hl["x"], hl["y"]][:-1], res.scene.object_at(c.pose), atol=1e-5)
    dh = trace(browser, "diagram", "highlight")
    assert dh["x"] == [pytest.approx(c.death, rel=1e-6)]
    row = browser.find_element(By.CSS_SELECTOR, "#cages tbody tr.hl")
    assert row.get_attribute("data-id") == str(hovered)
    # the other way: clicking a cage's marker in the scene lights its diagram point
    names = browser.execute_script("return document.getElementById('scene').data.map(t => t.name)")
    # a marker of a cage the complex found (the slices' own cages have no pair in its diagram)
    marker = "cages" if any(not c.complete and c.found_by == "complex" for c in res.cages) else "complete cages"
    i, gap = most_isolated(browser, "scene", marker)
    ranks = browser.execute_script("return document.getElementById('scene').data[arguments[0]].customdata",
                                   names.index(marker))
    clicked = hover_point(browser, "scene", marker, i, click=True)
    if gap > 12:
        assert clicked == ranks[i]
    wait_highlight(browser, str(clicked))
    c = res.cages[clicked - 1]
    assert c.found_by == "complex"
    dh = trace(browser, "diagram", "highlight")
    assert dh["x"] == [pytest.approx(c.death, rel=1e-6)]
    if not c.complete:   # a complete void's point is drawn on the +inf row
        assert dh["y"] == [pytest.approx(c.birth, rel=1e-6)]
    # the slice follows the highlighted cage's angle
    k = int(browser.find_element(By.ID, "cspace").get_attribute("data-slice"))
    assert abs(((c.pose[2] - 2 * np.pi * k / 36) + np.pi) % (2 * np.pi) - np.pi) <= np.pi / 36 + 1e-9
    assert_clean(browser)


def test_compressed_scene_page_renders(browser, tmp_path):
    """A scene whose slices are large (a star among four discs): the page inflates its gzipped data
    in the browser; the slider still shows the exact slice."""
    from ebcage.library import compose_scene
    from ebcage.report import scene_report
    scene = compose_scene("star", "four-disc", "gravity")
    path = scene_report(scene, tmp_path / "star.html", slices=72)
    assert 'type="application/gzip+base64"' in path.read_text()
    open_page(browser, path)
    assert_clean(browser)
    slider = browser.find_element(By.ID, "theta")
    for _ in range(5):
        slider.send_keys(Keys.ARROW_RIGHT)
    WebDriverWait(browser, 10).until(lambda d: d.find_element(By.ID, "cspace").get_attribute("data-slice") == "5")
    shown = trace(browser, "cspace", "collision")
    exact = cspace.collision_region(scene, 2 * np.pi * 5 / 72).intersection(shapely.box(*cspace.view_box(scene)))
    assert rings_area(shown["x"], shown["y"]) == pytest.approx(exact.area, rel=2e-3)
    assert_clean(browser)


def test_batch_report_renders(browser, tmp_path):
    batch = pytest.importorskip("ebcage.batch")
    pytest.importorskip("pyarrow")
    from concurrent.futures import ThreadPoolExecutor

    from ebcage.report.batch import batch_report
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    spec = {"name": "browser", "parts": ["tri1", str(bad)], "grippers": ["parallel-jaw"], "potentials": ["gravity"],
            "grid": {"gripper.opening": [0.13, 0.16]}, "options": {"samples": 40000}}
    with ThreadPoolExecutor(1) as ex:
        batch.run(spec, ex, out=tmp_path / "results", threads=1)
    out = tmp_path / "batch.html"
    batch_report(tmp_path / "results", out, job_reports=True)
    open_page(browser, out)
    assert_clean(browser)
    assert browser.execute_script("return document.querySelectorAll('#heatmap .hm image').length") > 0
    assert browser.execute_script("return document.querySelectorAll('#trends .main-svg .trace').length") == 2
    rows = browser.find_elements(By.CSS_SELECTOR, "#jobs tbody tr")
    assert len(rows) == 4 and len(browser.find_elements(By.CSS_SELECTOR, "#jobs tbody tr.failed")) == 2
    assert "2 of 4" in browser.find_element(By.ID, "problems").text
    # sorting by best energy puts the failed jobs (no energy) last, the finished ones in order
    browser.find_element(By.CSS_SELECTOR, '#jobs th[data-key="best_energy"]').click()
    data = json.loads(browser.execute_script("return JSON.stringify(window.ebcage.data.jobs)"))
    col = browser.execute_script("return Array.from(document.querySelectorAll('#jobs th')).map(h => h.dataset.key)")
    j = col.index("best_energy")
    cells = [r.find_elements(By.TAG_NAME, "td")[j].text
             for r in browser.find_elements(By.CSS_SELECTOR, "#jobs tbody tr")]
    energies = sorted(float(r["best_energy"]) for r in data if r["status"] == "done")
    assert [float(c) for c in cells[:2]] == pytest.approx(energies, rel=1e-4) and cells[2:] == ["", ""]
    # a job's link opens its own report
    link = browser.find_element(By.CSS_SELECTOR, "#jobs tbody a")
    link.click()
    WebDriverWait(browser, 60).until(lambda d: d.execute_script("return document.body.dataset.ready"))
    assert browser.execute_script("return window.ebcage.data.kind") == "run"
    assert_clean(browser)


def test_bound_vs_samples_figure(browser, tmp_path):
    """Issue 16: an anytime run's report draws the best cage's lower and upper bounds against the
    samples (log x) from its history; a single-pass run's report says how to get the figure instead
    of drawing empty axes; `--convergence` reruns give the single-pass run its points."""
    from ebcage.anytime import synthesize_to_gap
    from ebcage.report import report_file

    res = synthesize_to_gap(scenes.load("v-push"), samples=10_000, seed=0, target_gap=1e-6, max_samples=20_000)
    assert [h["samples"] for h in res.history] == [10_000, 20_000]
    open_page(browser, res.report(tmp_path / "anytime.html", slices=8))
    assert_clean(browser)
    assert browser.execute_script("return document.getElementById('convergence').layout.xaxis.type") == "log"
    assert browser.execute_script("return document.querySelectorAll('#convergence .main-svg .trace').length") == 2
    low = trace(browser, "convergence", "lower (certified)")
    up = trace(browser, "convergence", "upper (escape path)")
    assert low["x"] == [10_000, 20_000]
    assert low["y"] == pytest.approx([h["lower"] for h in res.history], rel=1e-6)
    assert up["y"] == pytest.approx([h["upper"] for h in res.history if h["upper"] is not None], rel=1e-6)
    assert "max samples" in browser.find_element(By.ID, "convergence-hint").text

    single = synthesize(scenes.load("cup"), samples=8_000, seed=1)
    open_page(browser, single.report(tmp_path / "single.html", slices=8))
    assert_clean(browser)
    assert browser.execute_script("return document.getElementById('convergence').hidden") is True
    assert "--convergence K" in browser.find_element(By.ID, "convergence-hint").text
    # hidden figures and rows take no room: no empty axes, no empty escape or simulation panels
    for div in ("convergence", "escape-row", "simulation-row"):
        assert browser.execute_script(f"return getComputedStyle(document.getElementById('{div}')).display") == "none"

    single.to_json(tmp_path / "single.json")
    out = report_file(tmp_path / "single.json", tmp_path / "reruns.html", rerun=False, slices=8, convergence=2)
    open_page(browser, out)
    assert_clean(browser)
    low = trace(browser, "convergence", "lower (certified)")
    assert low["x"][-1] == 8_000 and low["y"][-1] == pytest.approx(single.best.energy, rel=1e-6)
    assert set(low["x"]) <= {2_000, 4_000, 8_000}
    assert "independent runs" in browser.find_element(By.ID, "convergence-hint").text
