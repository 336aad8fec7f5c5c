"""Headless Chromium for the browser tests (Debian's chromium and chromedriver), shared by the
report, report-layout, studio and docs-site tests: each says only what differs."""

from __future__ import annotations

import contextlib
from typing import Iterator, Sequence

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


@contextlib.contextmanager
def chrome(window: str, exclude: Sequence[str] = ("localhost",), files: bool = True, offline: bool = True,
           performance: bool = False, extra: Sequence[str] = ()) -> Iterator[object]:
    """A headless Chromium of ``window`` size whose host names resolve nowhere but ``exclude``,
    with file:// pages allowed to read files (``files``), the network emulated offline
    (``offline``) and the performance log kept (``performance``, for the requests it made).
    """
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    rules = "MAP * ~NOTFOUND" + "".join(f", EXCLUDE {host}" for host in exclude)
    args = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", f"--window-size={window}",
            f"--host-resolver-rules={rules}", "--no-first-run", "--disable-background-networking",
            "--disable-component-update"]
    args += ["--allow-file-access-from-files"] if files else []
    for a in [*args, *extra]:
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", **({"performance": "ALL"} if performance else {})})
    driver = webdriver.Chrome(service=Service(executable_path=CHROMEDRIVER), options=opts)
    try:
        if offline:
            driver.execute_cdp_cmd("Network.enable", {})
            offline_now = {"offline": True, "latency": 0, "downloadThroughput": 0, "uploadThroughput": 0}
            driver.execute_cdp_cmd("Network.emulateNetworkConditions", offline_now)
        yield driver
    finally:
        driver.quit()
