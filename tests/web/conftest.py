"""The browser tests' fixtures: the page built (web/build.sh: web/dist), served by Python's
http.server on a free port, and Debian's headless Chromium driven by chromium-driver through selenium
(no driver download: the paths are given). Skipped, saying why, where clang's wasm32 target,
Chromium, selenium or rjsmin is missing (.ci/run installs them)."""

from __future__ import annotations

import base64
import functools
import http.server
import os
import shutil
import subprocess
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WEB = ROOT / "web"
CHROMIUM = os.environ.get("TRICAL_CHROMIUM", shutil.which("chromium") or shutil.which("chromium-browser") or "")
CHROMEDRIVER = os.environ.get("TRICAL_CHROMEDRIVER", shutil.which("chromedriver") or "")


@pytest.fixture(scope="session")
def wasm() -> Path:
    if os.environ.get("TRICAL_WEB_BUILT") and (WEB / "dist" / "trical.wasm.gz").exists():
        return WEB / "dist"  # tests/web/run.sh has just built it
    result = subprocess.run(["bash", str(WEB / "build.sh")], capture_output=True, text=True)
    if result.returncode != 0:
        pytest.skip(f"web/build.sh failed (clang-14, lld-14, wasi-libc, libclang-rt-14-dev-wasm32, rjsmin?): {result.stderr.strip()[-300:]}")
    return WEB / "dist"


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # noqa: D401 (no request log in the test output)
        pass


@pytest.fixture(scope="session")
def server(wasm):
    handler = functools.partial(_Quiet, directory=str(WEB / "dist"))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()


@pytest.fixture(scope="session")
def browser():
    webdriver = pytest.importorskip("selenium.webdriver")
    if not CHROMIUM or not CHROMEDRIVER:
        pytest.skip("no chromium / chromedriver (apt-get install chromium chromium-driver)")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu", "--window-size=1200,1600",
                "--force-device-scale-factor=1"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_script_timeout(120)
    yield driver
    driver.quit()


@pytest.fixture()
def page(browser, server):
    """The page loaded afresh, trical.wasm ready."""
    browser.get(server)
    for _ in range(400):
        if browser.execute_script("return !!(window.tricalPage && window.tricalPage.ready)"):
            break
        time.sleep(0.05)
    else:
        raise AssertionError("the page did not become ready: " + browser.find_element("id", "status").text)
    return browser


def b64(path) -> str:
    return base64.b64encode(Path(path).read_bytes()).decode("ascii")


#: JS that makes a File of base64 bytes (arguments[0] name, arguments[1] bytes)
FILE_JS = """
const bin = atob(arguments[1]);
const bytes = new Uint8Array(bin.length);
for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
const file = new File([bytes], arguments[0], {type: 'text/csv'});
"""


def drop(driver, path, name=None) -> None:
    """Drop the file on the page's drop zone (a real drop event with a DataTransfer holding it)."""
    driver.execute_script(FILE_JS + """
const dt = new DataTransfer();
dt.items.add(file);
const zone = document.getElementById('drop');
zone.dispatchEvent(new DragEvent('dragover', {dataTransfer: dt, bubbles: true, cancelable: true}));
zone.dispatchEvent(new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));
""", name or Path(path).name, b64(path))
