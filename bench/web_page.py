"""The browser page's budget (issue 24): the bytes of page + trical.wasm.gz (as python -m http.server
sends them, and as a server that gzips would), and the time from dropping a log of 20 000 readings to its
calibration on screen, in Debian's headless Chromium (the test browser). Prints; asserts nothing.

    python bench/web_page.py            (after web/build.sh; needs chromium, chromium-driver, selenium)

The log is the bundled magnetometer recording's first 20 000 readings
(examples/data/suarez_qmc5883l_mag). "First" is the first drop on a freshly loaded page (the wasm
compiled, nothing else warm); the later drops on the same page show the warm time. The time is the
page's own (window.tricalPage.timing: performance.now() from the drop event to the frame after the
result was laid out), also split into reading and calibrating.
"""

from __future__ import annotations

import base64
import functools
import gzip
import http.server
import shutil
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WEB = ROOT / "web"
sys.path.insert(0, str(ROOT / "tests" / "web"))


def sizes() -> None:
    """The bytes of each file the page loads, as Python's http.server sends them (uncompressed; the
    wasm is gzip'd by web/build.sh), and as a server that gzips them would."""
    files = sorted((WEB / "dist").iterdir())
    raw = sum(p.stat().st_size for p in files)
    packed = sum(len(gzip.compress(p.read_bytes(), 9)) if p.suffix != ".gz" else p.stat().st_size for p in files)
    print("page + wasm, as sent by python -m http.server / by a server that gzips:")
    for p in files:
        gz = len(gzip.compress(p.read_bytes(), 9)) if p.suffix != ".gz" else p.stat().st_size
        print(f"  {p.name:15s} {p.stat().st_size:7d} B   {gz:6d} B")
    print(f"  total           {raw:7d} B   {packed:6d} B   (budget 204800 B transferred)")


def log_of(n: int) -> bytes:
    lines = (ROOT / "examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv").read_bytes().split(b"\n")
    return b"\n".join(lines[:3 + n]) + b"\n"  # the two preamble lines, the header, n readings


def main() -> None:
    subprocess.run(["bash", str(WEB / "build.sh")], check=True)
    sizes()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    handler = functools.partial(Quiet, directory=str(WEB / "dist"))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{httpd.server_address[1]}/"
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver") or "/usr/bin/chromedriver"), options=options)
    data = base64.b64encode(log_of(20000)).decode("ascii")
    # the File is made first (its bytes decoded from base64, whose garbage is not the page's), then
    # dropped a second later in a call of its own, as a person's drop comes after the page is there
    file_js = """
const bin = atob(arguments[0]);
const bytes = new Uint8Array(bin.length);
for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
window.benchFile = new File([bytes], 'mag20000.csv', {type: 'text/csv'});
"""
    drop_js = """
const dt = new DataTransfer();
dt.items.add(window.benchFile);
document.getElementById('drop').dispatchEvent(new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));
"""
    split_js = """
const p = window.tricalPage, bytes = p.lastFile.bytes;
let t0 = performance.now();
const out = p.runBytes('mag20000.csv', bytes, 'mag', null);
return [performance.now() - t0, out.calibration.elapsed_s * 1000];
"""
    try:
        driver.execute_cdp_cmd("Network.enable", {})
        driver.execute_cdp_cmd("Network.setCacheDisabled", {"cacheDisabled": True})
        driver.get(url)
        while not driver.execute_script("return !!(window.tricalPage && window.tricalPage.ready)"):
            time.sleep(0.02)
        sent = driver.execute_script("return performance.getEntriesByType('navigation')"
                                     ".concat(performance.getEntriesByType('resource'))"
                                     ".map((e) => [e.name.split('/').pop() || 'index.html', e.transferSize])")
        driver.execute_cdp_cmd("Network.setCacheDisabled", {"cacheDisabled": False})
        print(f"  transferred, as the browser counts it (headers included, cache off): "
              f"{sum(n for _, n in sent)} B in {len(sent)} responses")
        firsts, warm = [], []
        for _ in range(5):
            driver.get(url)
            while not driver.execute_script("return !!(window.tricalPage && window.tricalPage.ready)"):
                time.sleep(0.02)
            driver.execute_script(file_js, data)
            time.sleep(1.0)
            for k in range(4):
                driver.execute_script(drop_js)
                while (driver.execute_script("return window.tricalPage.done || 0") or 0) < k + 1:
                    time.sleep(0.005)
                ms = driver.execute_script("return window.tricalPage.timing")
                (firsts if k == 0 else warm).append(ms)
        total, calib = driver.execute_script(split_js)
        verdict = driver.find_element("id", "verdict").text
    finally:
        driver.quit()
        httpd.shutdown()
    print(f"drop to result, 20000 readings (verdict {verdict}), headless Chromium:")
    print(f"  first drop on a fresh page: median {statistics.median(firsts):.0f} ms "
          f"(of {len(firsts)}: {', '.join(f'{x:.0f}' for x in firsts)})")
    print(f"  later drops:                median {statistics.median(warm):.0f} ms")
    print(f"  of a warm run's {total:.0f} ms: calibration (trical_calibrate in wasm) {calib:.0f} ms, "
          f"the rest reading, judging's words, summary, JSON, header")


if __name__ == "__main__":
    main()
