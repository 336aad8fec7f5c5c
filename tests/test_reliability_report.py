"""Issue 25, data in HTML is data: hostile names and table values reach a report's page as text:
no live ``javascript:`` link, no script run, and the page still draws (headless Chromium)."""

import json
import os

import pytest

pytest.importorskip("plotly")
pytest.importorskip("jinja2")

from _cli import call  # noqa: E402
from ebcage.report.html import data_json, read_data, render_page  # noqa: E402
from test_report_browser import CHROMEDRIVER, CHROMIUM, assert_clean, browser, open_page  # noqa: E402,F401

pytestmark = pytest.mark.skipif(not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)),
                                reason="needs Debian's chromium and chromedriver")

HOSTILE = ["<!--", "</script><script>window.pwned = 1</script>", "<script>window.pwned = 2</script>",
           "<img src=x onerror=\"window.pwned=3\">", "\u2028\u2029", "a & b > c", "<b>bold</b>"]
LINKS = ["javascript:window.pwned=4", " javascript:window.pwned=5", "JaVaScRiPt:window.pwned=6",
         "java\tscript:window.pwned=7", "data:text/html,<script>window.pwned=8</script>", "//evil.invalid/x",
         "http://evil.invalid/x"]


def test_inlined_json_has_no_markup_characters():
    data = {"kind": "scene", "title": "t", "names": HOSTILE}
    text = data_json(data)
    assert not any(c in text for c in "<>&\u2028\u2029")
    assert json.loads(text) == data  # the escapes are JSON's own: any parser reads them back
    assert read_data(render_page(data))["names"] == HOSTILE


def _no_live_links(driver, page):
    hrefs = driver.execute_script("return Array.from(document.querySelectorAll('a')).map(a => a.href)")
    assert all(h.startswith(("file:", "#")) or h == "" for h in hrefs), hrefs
    assert driver.execute_script("return window.pwned") is None
    assert driver.execute_script("return document.querySelectorAll('[onerror], [onload]').length") == 0
    # the page's own scripts only (the data element's text holds no "<script": it is escaped)
    assert driver.execute_script("return document.scripts.length") == page.read_text().count("<script")


def test_a_hostile_batch_page_draws_and_runs_nothing(browser, tmp_path):  # noqa: F811
    jobs = [{"_id": i, "job_id": name, "status": "done", "part": name, "gripper": name, "best_energy": 0.5,
             "_report": link, "_result": link} for i, (name, link) in enumerate(zip(HOSTILE, LINKS))]
    data = {"kind": "batch", "title": "<!--", "version": "x", "subtitle": "<!--", "provenance": {},
            "problems": HOSTILE[:2], "columns": ["job_id", "status", "part", "gripper", "best_energy"], "grid": [],
            "jobs": jobs, "trends": [], "failures": [],
            "heatmap": {"parts": HOSTILE, "grippers": HOSTILE[:1], "values": [[0.5]] * len(HOSTILE)}}
    page = tmp_path / "batch.html"
    page.write_text(render_page(data))
    open_page(browser, page)
    assert_clean(browser)
    _no_live_links(browser, page)
    from selenium.webdriver.common.by import By
    rows = browser.find_elements(By.CSS_SELECTOR, "#jobs tbody tr")
    assert len(rows) == len(HOSTILE)
    assert browser.find_elements(By.CSS_SELECTOR, "#jobs tbody a") == []  # not one of the links is relative
    shown = browser.find_element(By.ID, "jobs").text
    assert "</script><script>window.pwned = 1</script>" in shown and "<!--" in shown  # shown as written
    ticks = browser.execute_script("return Array.from(document.querySelectorAll('#heatmap .ytick text'))"
                                   ".map(t => t.textContent)")
    assert "<b>bold</b>" in ticks


def test_a_batch_folder_with_a_javascript_result_path(browser, tmp_path):  # noqa: F811
    batch = pytest.importorskip("ebcage.batch")
    pa = pytest.importorskip("pyarrow")
    from concurrent.futures import ThreadPoolExecutor

    import pyarrow.parquet as pq
    spec = {"name": "<!--", "parts": ["tri1"], "grippers": ["parallel-jaw:opening=0.14"], "potentials": ["gravity"],
            "options": {"samples": 10000}}
    with ThreadPoolExecutor(1) as ex:
        batch.run(spec, ex, out=tmp_path / "results", threads=1)
    t = pq.read_table(tmp_path / "results" / "jobs.parquet")
    i = t.schema.get_field_index("result_path")
    t = t.set_column(i, "result_path", pa.array(["javascript:window.pwned=1"] * len(t), type=pa.string()))
    pq.write_table(t, tmp_path / "results" / "jobs.parquet")
    out = tmp_path / "results" / "report.html"  # beside the table: the relative path is the bare value
    res = call("report", tmp_path / "results", "--out", out)  # in this process: the page is the point
    assert res.returncode == 0, res.stderr
    assert [j.get("_result") for j in read_data(out.read_text())["jobs"]] == [None]  # no link made of it
    open_page(browser, out)
    assert_clean(browser)
    _no_live_links(browser, out)


def test_a_run_report_of_a_scene_named_like_markup(browser, tmp_path):  # noqa: F811
    from ebcage import synthesize
    from ebcage.library import compose_scene
    for k, name in enumerate(["<!--", "</script><script>window.pwned=1</script>\u2028"]):
        scene = compose_scene("tri1", "parallel-jaw:opening=0.14", "gravity", name=name)
        path = synthesize(scene, samples=10_000, seed=0).report(tmp_path / f"r{k}.html")
        open_page(browser, path)
        assert_clean(browser)
        assert browser.execute_script("return window.ebcage.data.scene.name") == name
        _no_live_links(browser, path)
