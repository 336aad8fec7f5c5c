"""The report's layout in a real browser (issue 27): Debian's headless Chromium through Selenium
and Debian's chromedriver, started and stopped here, the network blocked.  At 1280, 1600 and
1920 px wide no text of the page overlaps another (bounding rectangles of every text node from
the DOM, plotly's SVG text included), nothing is logged to the console as an error, the axes say
their units, and the page prints to PDF (print CSS); for a run report (a crowded scene of nine
cages) and for batch reports with and without a grid."""

import base64
import os
from concurrent.futures import ThreadPoolExecutor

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
pytest.importorskip("pyarrow")

from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402

import ebcage  # noqa: E402
from ebcage.importing import compose_scene  # noqa: E402

WIDTHS = (1280, 1600, 1920)

# Every non-empty text node that is drawn: its line boxes (HTML) or its element's box (SVG).
TEXT_BOXES = """
const out = [];
const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
let id = 0;
while (walker.nextNode()) {
  const node = walker.currentNode, el = node.parentElement;
  id += 1;
  if (!el || !node.textContent.trim() || el.closest('script, style, [hidden], option, select')) continue;
  const cs = getComputedStyle(el);
  if (cs.visibility === 'hidden' || cs.display === 'none' || el.closest('.hoverlayer')) continue;
  let o = el, shown = true;
  while (o && o !== document.body) {
    if (parseFloat(getComputedStyle(o).opacity) === 0) shown = false;
    o = o.parentElement;
  }
  if (!shown) continue;
  let rects;
  if (el instanceof SVGElement) rects = [el.getBoundingClientRect()];
  else { const r = document.createRange(); r.selectNodeContents(node); rects = Array.from(r.getClientRects()); }
  for (const b of rects) {
    if (b.width > 0.5 && b.height > 0.5)
      out.push({id: id, text: node.textContent.trim().slice(0, 50), x0: b.left + scrollX, y0: b.top + scrollY,
                x1: b.right + scrollX, y1: b.bottom + scrollY});
  }
}
return out;
"""


def overlapping_texts(driver, tol: float = 1.0):
    """The pairs of boxes of different texts that overlap by more than ``tol`` px, in the order
    of the pairs (i, j > i); each box against all later ones at once (numpy)."""
    boxes = driver.execute_script(TEXT_BOXES)
    ids = np.array([b["id"] for b in boxes])
    x0, y0, x1, y1 = (np.array([b[k] for b in boxes], dtype=float) for k in ("x0", "y0", "x1", "y1"))
    out = []
    for i, a in enumerate(boxes):
        j = slice(i + 1, None)
        apart = (x0[i] >= x1[j] - tol) | (x0[j] >= x1[i] - tol) | (y0[i] >= y1[j] - tol) | (y0[j] >= y1[i] - tol)
        for k in np.flatnonzero(~apart & (ids[j] != ids[i])):  # two lines of one text are not a pair
            out.append(f"{a['text']!r} overlaps {boxes[i + 1 + k]['text']!r}")
    return out, boxes


@pytest.fixture(scope="module")
def browser():
    with chrome("1280,900", extra=["--hide-scrollbars"]) as driver:
        yield driver


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """A run report of nine cages side by side under a long name, and two batch reports."""
    from ebcage.batch.run import run
    from ebcage.report.batch import batch_report
    d = tmp_path_factory.mktemp("layout")
    teeth = [shapely.box(-0.09 + 0.02 * k, 0.0, -0.085 + 0.02 * k, 0.03) for k in range(10)]
    comb = shapely.union_all([shapely.box(-0.09, -0.01, 0.095, 0.0)] + teeth)
    part = d / "a_long_part_name_from_the_cad_export_revision_17.wkt"
    part.write_text(shapely.Point(0, 0).buffer(0.006, 8).wkt)
    scene = compose_scene(str(part), comb, "gravity")
    res = ebcage.synthesize(scene, samples=30_000, seed=1)
    out = {"run": res.report(d / "comb.html", slices=12)}
    for name, grid in (("plain", {}), ("grid", {"gripper.opening": [0.12, 0.14]})):
        spec = {"name": name, "seed": 3, "parts": [str(part), "hex"],
                "grippers": ["parallel-jaw"], "potentials": ["gravity"], "grid": grid,
                "options": {"samples": 6000, "filtration": "sharp"}}
        with ThreadPoolExecutor(1) as ex:
            run(spec, ex, out=d / name, isolate=False)
        out[name] = batch_report(d / name, d / f"{name}.html")[0]
    return out


def load(driver, path, width):
    driver.set_window_size(width, 1000)
    driver.get_log("browser")
    driver.get(path.resolve().as_uri())
    WebDriverWait(driver, 60).until(lambda d: d.execute_script("return document.body.dataset.ready"))
    assert driver.execute_script("return document.body.dataset.ready") == "1", \
        driver.execute_script("return window.ebcage.errors")
    driver.execute_script("window.dispatchEvent(new Event('resize'))")  # plotly's responsive relayout
    driver.execute_script("return new Promise(r => setTimeout(r, 400))")


def console_errors(driver):
    return [e["message"] for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("page", ["run", "plain", "grid"])
def test_no_text_overlaps_and_no_console_error(browser, pages, page, width):
    load(browser, pages[page], width)
    bad, boxes = overlapping_texts(browser)
    assert len(boxes) > 50   # the measure sees the page's texts, plotly's included
    assert not bad, f"{page} at {width} px: " + "; ".join(bad[:8])
    assert console_errors(browser) == []
    scroll = browser.execute_script("return document.documentElement.scrollWidth")
    assert scroll <= width   # nothing wider than the window


def test_run_report_axes_have_units(browser, pages):
    load(browser, pages["run"], 1600)
    titles = browser.execute_script(
        "const out = {}; for (const id of ['scene', 'cspace', 'diagram']) {"
        "  const L = document.getElementById(id).layout; out[id] = [L.xaxis.title.text, L.yaxis.title.text]; }"
        "return out;")
    for div, (x, y) in titles.items():
        assert x.endswith("(m)") and y.endswith("(m)") if div != "diagram" else x.endswith("(J)") and y.endswith("(J)")
    # the complete voids' row is named on the diagram's axis, not left to read as a finite birth
    ticks = browser.execute_script("return document.getElementById('diagram').layout.yaxis.ticktext || []")
    assert "+inf" in ticks


def test_batch_report_without_grid_has_no_empty_trend_menu(browser, pages):
    load(browser, pages["plain"], 1280)
    assert browser.execute_script("return document.getElementById('trend-param').hidden") is True
    assert "No grid parameter" in browser.execute_script("return document.getElementById('trends').textContent")
    names = browser.execute_script("return Array.from(document.querySelectorAll('#jobs tbody tr td:nth-child(4)'))"
                                   ".map(td => td.textContent)")
    assert names and not any("/" in n for n in names)   # file stems, not paths
    load(browser, pages["grid"], 1280)
    assert browser.execute_script("return document.getElementById('trend-param').options.length") == 1
    title = browser.execute_script("return document.getElementById('trends').layout.xaxis.title.text")
    assert title == "gripper.opening (m)"


@pytest.mark.parametrize("page", ["run", "grid"])
def test_prints_to_pdf(browser, pages, page):
    load(browser, pages[page], 1280)
    pdf = base64.b64decode(browser.execute_cdp_cmd("Page.printToPDF", {"printBackground": False,
                                                                       "preferCSSPageSize": True})["data"])
    assert pdf.startswith(b"%PDF") and len(pdf) > 20_000
    # as printed: A4 landscape is about 1030 CSS px wide; the figures are redrawn to it, no text
    # overlaps, no toolbar or slider is printed, and nothing runs off the page
    browser.execute_cdp_cmd("Emulation.setEmulatedMedia", {"media": "print"})
    try:
        browser.set_window_size(1030, 1000)
        browser.execute_script("window.ebcage.resizeFigures(); return new Promise(r => setTimeout(r, 600))")
        bad, _ = overlapping_texts(browser)
        assert not bad, "; ".join(bad[:8])
        shown = browser.execute_script(
            "return Array.from(document.querySelectorAll('.modebar-container, .slider input, #trend-param'))"
            ".filter(e => getComputedStyle(e).display !== 'none').length")
        assert shown == 0
        right = browser.execute_script(
            "return Math.max(...Array.from(document.querySelectorAll('.fig, table'))"
            ".filter(e => e.offsetParent !== null).map(e => e.getBoundingClientRect().right))")
        assert right <= 1030
        assert console_errors(browser) == []
    finally:
        browser.execute_cdp_cmd("Emulation.setEmulatedMedia", {"media": ""})
