"""The documentation site (issue 23): it builds in strict mode, offline, from the code's own
parser, docstrings and import contract; every public name has a docstring; and the built site
works in a real browser opened from disk with the network blocked (Debian's headless Chromium
driven by Selenium, as tests/test_report_browser.py does).

The build itself is run once, into a temporary folder, by the ``site`` fixture.
"""

from __future__ import annotations

import html.parser
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import List

import pytest

from _browser import CHROMEDRIVER, CHROMIUM, chrome

ROOT = Path(__file__).resolve().parents[1]


def _hooks():
    spec = importlib.util.spec_from_file_location("docs_hooks", ROOT / "scripts" / "docs_hooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


hooks = _hooks()


# --- what the hooks write from the code ---------------------------------------------------

def test_cli_reference_shows_every_command_and_option() -> None:
    import argparse

    from ebcage.cli import build_parser
    page = hooks.cli_markdown()
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert len(sub.choices) >= 10
    for name, parser in sub.choices.items():
        section = page.split(f"## ebcage {name}\n", 1)[1].split("\n## ", 1)[0]
        for action in parser._actions:
            if action.help == argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
                continue
            for flag in action.option_strings:
                assert re.search(rf"`{re.escape(flag)}\b", section), f"ebcage {name}: {flag} is not in the reference"
            if action.default not in (None, False, argparse.SUPPRESS) and action.help and "%(default)" in action.help:
                assert str(action.default) in section


def test_architecture_drawing_is_the_contract() -> None:
    """The drawing has every room of the import-linter contract, in its order, and the page's
    table of rooms names each of them."""
    contract = hooks.contract()
    svg = hooks.architecture_svg()
    names = re.findall(r'text-anchor="middle">([^<|]+)</text>', svg)
    expected = [n.strip().strip("()").strip().removeprefix("ebcage.")
                for layer in contract["layers"] for n in re.split(r"[|:]", layer)]
    assert names == expected
    bars = sum(layer.count("|") for layer in contract["layers"])  # independent siblings, marked apart
    assert len(re.findall(r'fill="#c62828"', svg)) == bars
    page = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    missing = [n for n in expected if not re.search(rf"`{re.escape(n.split('.')[0])}[`/]", page)]
    assert not missing, f"docs/architecture.md does not describe the rooms {missing}"


def test_every_module_of_the_package_is_in_the_api_reference() -> None:
    import pkgutil

    import ebcage
    documented = set(hooks.public_modules())
    for m in pkgutil.walk_packages(ebcage.__path__, "ebcage."):
        parts = m.name.split(".")
        if any(p.startswith("_") for p in parts[1:]) or parts[1] in hooks.NOT_IN_API:
            continue
        assert m.name in documented, f"{m.name} is missing from the API reference"


def test_every_public_name_has_a_docstring() -> None:
    """Every public module, class, function, method and property that the API reference shows
    (names in ``__all__`` where a module has one; what the module defines otherwise)."""
    griffe = pytest.importorskip("griffe")
    package = griffe.load("ebcage", search_paths=[str(ROOT / "src")], docstring_parser="numpy",
                          allow_inspection=False)
    missing: List[str] = []

    def members(obj):
        exports = obj.exports if obj.is_module else None
        for name, m in obj.members.items():
            if name.startswith("_"):
                continue
            if m.is_alias:  # an imported name: public where the module exports it
                if exports is None or name not in exports:
                    continue
                m = m.final_target
            elif exports is not None and name not in exports:
                continue
            if not m.is_module:
                yield m

    def walk(obj) -> None:
        for m in members(obj):
            if m.is_attribute and "property" not in m.labels:
                continue  # fields: described in their class's docstring
            if not (m.docstring and m.docstring.value.strip()):
                missing.append(m.path)
            if m.is_class:
                walk(m)

    modules = hooks.public_modules()
    assert len(modules) > 40
    for name in modules:
        mod = package if name == "ebcage" else package[name.removeprefix("ebcage.")]
        if not (mod.docstring and mod.docstring.value.strip()):
            missing.append(name)
        walk(mod)
    assert not sorted(set(missing)), f"public names without a docstring: {sorted(set(missing))}"


def test_every_guide_page_is_in_the_nav() -> None:
    import yaml
    config = yaml.load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"), Loader=yaml.BaseLoader)
    config = hooks.on_config({"nav": config["nav"]})
    placed = set(hooks._nav_files(config["nav"]))
    pages = {p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")}
    assert pages <= placed, f"pages in no menu: {sorted(pages - placed)}"


# --- the built site ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built in strict mode (a warning fails it) into a temporary folder, offline."""
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    out = tmp_path_factory.mktemp("site")
    # without any network where the machine allows it (a network namespace of its own: no interface
    # but a down loopback), so a plugin that fetched something would fail the build
    import shutil
    isolate = ["unshare", "-n"] if shutil.which("unshare") and subprocess.run(
        ["unshare", "-n", "true"], capture_output=True).returncode == 0 else []
    build = [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "--site-dir", str(out)]
    p = subprocess.run([*isolate, *build], cwd=ROOT, capture_output=True, text=True,
                       env=dict(os.environ, NO_MKDOCS_2_WARNING="1"), timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    return out


class _Assets(html.parser.HTMLParser):
    """The resources a page loads (not the links it offers): scripts, styles, icons, images, frames."""

    def __init__(self) -> None:
        super().__init__()
        self.urls: List[str] = []

    def handle_starttag(self, tag, attrs) -> None:
        a = dict(attrs)
        if tag in ("script", "img", "iframe", "source", "audio", "video", "embed") and a.get("src"):
            self.urls.append(a["src"])
        if tag == "link" and a.get("href") and set((a.get("rel") or "").split()) - {"canonical", "alternate"}:
            self.urls.append(a["href"])
        if tag == "object" and a.get("data"):
            self.urls.append(a["data"])


@pytest.mark.slow
def test_the_built_site_fetches_nothing_from_the_network(site: Path) -> None:
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 20
    remote = []
    for page in pages:
        parser = _Assets()
        parser.feed(page.read_text(encoding="utf-8"))
        remote += [f"{page.relative_to(site)}: {u}" for u in parser.urls if re.match(r"(https?:)?//", u)]
    for css in site.rglob("*.css"):
        remote += [f"{css.relative_to(site)}: {u}" for u in re.findall(r"url\(\s*['\"]?((?:https?:)?//[^)'\"]+)",
                                                                          css.read_text(encoding="utf-8"))]
    assert not remote, f"resources from the network: {remote[:10]}"
    assert (site / "reference" / "cli.html").exists() and (site / "images" / "architecture.svg").exists()
    assert "ebcage synth" in (site / "reference" / "cli.html").read_text(encoding="utf-8")


# --- the built site in a browser -----------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    if not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)):
        pytest.skip("needs Debian's chromium and chromedriver (apt-get install chromium chromium-driver)")
    pytest.importorskip("selenium.webdriver")
    with chrome("1400,1000", exclude=["localhost", "127.0.0.1"], performance=True) as driver:
        yield driver


def _requests(driver) -> List[str]:
    """The URLs the browser asked for since the last call (from Chromium's performance log)."""
    import json
    urls = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg["method"] == "Network.requestWillBeSent":
            urls.append(msg["params"]["request"]["url"])
    return urls


def _check_page(driver, what: str) -> None:
    from selenium.webdriver.support.ui import WebDriverWait
    WebDriverWait(driver, 60).until(lambda d: d.execute_script("return document.readyState") == "complete")
    broken = driver.execute_script(
        "return Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)")
    assert not broken, f"{what}: images that did not load: {broken}"
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert not errors, f"{what}: console errors: {errors}"
    local = re.compile(r"(file:|data:|blob:|https?://(127\.0\.0\.1|localhost)[:/])")
    away = [u for u in _requests(driver) if not local.match(u)]
    assert not away, f"{what}: requests that leave the machine: {away}"


@pytest.mark.slow
@pytest.mark.skipif(not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)),
                    reason="needs Debian's chromium and chromedriver (apt-get install chromium chromium-driver)")
def test_the_site_in_a_browser(site: Path, browser) -> None:
    """Open the built site from disk, follow the navigation to three pages (a tutorial with its
    figure, the generated command-line reference, the architecture drawing): every image loads,
    nothing is logged as an error, nothing is asked of the network."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
    browser.get((site / "index.html").as_uri())
    _check_page(browser, "the home page")
    assert browser.execute_script("return document.images.length") >= 1
    for label, path, content in [("Your first cage", "tutorials/first-cage.html", "certified lower bound"),
                                 ("Command line", "reference/cli.html", "ebcage synth"),
                                 ("Architecture", "architecture.html", "import-linter")]:
        link = next(a for a in browser.find_elements(By.CSS_SELECTOR, "nav.md-nav--primary a.md-nav__link")
                    if a.get_attribute("textContent").strip() == label)
        browser.execute_script("arguments[0].click()", link)  # a collapsed section's link is not visible
        WebDriverWait(browser, 30).until(lambda d: d.current_url.endswith(path))
        _check_page(browser, label)
        assert content in browser.find_element(By.TAG_NAME, "article").get_attribute("textContent")
        if label != "Command line":
            assert browser.execute_script("return document.querySelectorAll('article img').length") >= 1
    # opened from disk the page offers no search (Chromium runs no web worker from file://) ...
    assert not browser.find_elements(By.CSS_SELECTOR, "input.md-search__input")


@pytest.fixture()
def served(site: Path):
    """The site served on 127.0.0.1 (a free port) for the length of one test."""
    import functools
    import http.server
    import threading
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(site))
    handler.log_message = lambda *args: None  # type: ignore[assignment]
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join()


@pytest.mark.slow
@pytest.mark.skipif(not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)),
                    reason="needs Debian's chromium and chromedriver (apt-get install chromium chromium-driver)")
def test_the_served_site_searches_offline(served: str, browser) -> None:
    """... served (here on 127.0.0.1), search runs in the browser from the site's own index."""
    # the network stays off but for 127.0.0.1: names resolve to nothing (--host-resolver-rules) and
    # every request the page makes is checked; Chromium's offline mode would refuse 127.0.0.1 too
    browser.execute_cdp_cmd("Network.emulateNetworkConditions", {"offline": False, "latency": 0,
                                                                 "downloadThroughput": -1, "uploadThroughput": -1})
    try:
        _search(browser, served)
    finally:
        browser.execute_cdp_cmd("Network.emulateNetworkConditions", {"offline": True, "latency": 0,
                                                                     "downloadThroughput": 0, "uploadThroughput": 0})


def _search(browser, served: str) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
    browser.get(f"{served}/index.html")
    _check_page(browser, "the served home page")
    browser.execute_script("const t = document.getElementById('__search'); t.checked = true;"
                           "t.dispatchEvent(new Event('change'))")
    box = WebDriverWait(browser, 30).until(lambda d: d.find_element(By.CSS_SELECTOR, "input.md-search__input"))
    WebDriverWait(browser, 30).until(lambda d: box.is_displayed())
    box.send_keys("persistence")
    WebDriverWait(browser, 30).until(lambda d: d.find_elements(By.CSS_SELECTOR, ".md-search-result__item"))
    hits = browser.find_elements(By.CSS_SELECTOR, ".md-search-result__item a")
    assert any("method.html" in (h.get_attribute("href") or "") for h in hits)
    _check_page(browser, "the search")


# --- hand-written pages that repeat what the code defines -----------------------------------

def test_getting_started_names_every_extra() -> None:
    try:
        import tomllib
    except ImportError:  # Python < 3.11
        import tomli as tomllib  # type: ignore[no-redef]
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"]
    page = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    missing = [e for e in extras if f"`{e}`" not in page]
    assert not missing, f"docs/getting-started.md does not name the extras {missing}"


def test_synth_options_page_states_the_parsers_defaults() -> None:
    """The hand-written table of docs/how-to/synth-options.md ends each row with the defaults of its
    options, "(200000)" or "(0, 0.4)" for two; the numbers and choices must be the parser's."""
    import argparse

    from ebcage.cli import build_parser
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    actions = {flag: a for a in sub.choices["synth"]._actions for flag in a.option_strings}
    page = (ROOT / "docs" / "how-to" / "synth-options.md").read_text(encoding="utf-8")
    checked = 0
    for cells in re.findall(r"^\| (`--.+?) \| (.+) \|$", page, re.M):
        flags = re.findall(r"`(--[\w-]+)", cells[0])
        stated = re.search(r"\(([^()]*)\)\s*$", cells[1])
        if not stated:
            continue
        values = [v.strip() for v in stated.group(1).split(",")]
        if len(values) != len(flags):  # defaults given in the text, one by one
            continue
        for flag, value in zip(flags, values):
            action = actions[flag]
            said = f"{flag}: the page says {value}, the parser {action.default}"
            if re.fullmatch(r"[-+]?\d[\d.e+-]*", value):
                assert float(value) == float(action.default), said
                checked += 1
            elif action.choices and value in action.choices:
                assert value == action.default, said
                checked += 1
    assert checked >= 10
