"""The page in a real browser (headless Chromium): a dropped recording gives the CLI's calibration,
verdict, reasons, numbers, summary and files; the page's reader and exports give the CLI's on the
whole corpus (tests/web/corpus.py); the column question; keyboard use and labels; the size budget."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import WEB, b64, drop, FILE_JS
import corpus



def wait_done(driver, count, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if (driver.execute_script("return window.tricalPage.done || 0") or 0) >= count:
            return
        time.sleep(0.02)
    raise AssertionError("the page did not finish: " + driver.find_element("id", "status").text)


@pytest.fixture(scope="module")
def cli(tmp_path_factory):
    """The CLI's outcome of every corpus file, made once."""
    folder = tmp_path_factory.mktemp("corpus")
    items = corpus.corpus(folder)
    return [(p, s, corpus.cli_outcome(p, s, folder / f"out{i}")) for i, (p, s) in enumerate(items)]


def run_in_page(driver, path, sensor, columns=None):
    return driver.execute_script(FILE_JS + """
const bytes2 = bytes;
const out = window.tricalPage.runBytes(arguments[0], bytes2, arguments[2], arguments[3]);
return {summary: out.summary, json: out.json, header: out.header, error: out.error, exit: out.exit};
""", Path(path).name, b64(path), sensor, columns)


@pytest.mark.parametrize("name,sensor", [("ckexplorer_accmag/acc_mag_log.csv", "mag"),
                                         ("ckexplorer_acc/acc_log.csv", "accel"),
                                         ("suarez_qmc5883l_mag/filtered_raw_data.csv", "mag")])
def test_dropped_recording_shows_the_clis_calibration(page, tmp_path, name, sensor):
    path = corpus.DATA / name
    want = corpus.cli_outcome(str(path), sensor, tmp_path)
    assert want["exit"] == 0
    params = json.loads(want["json"])
    page.find_element("id", "sensor").send_keys(sensor)  # the select, by keyboard
    assert page.execute_script("return document.getElementById('sensor').value") == sensor
    drop(page, path)
    wait_done(page, 1)
    # what the page shows: the verdict, every reason's code and message, M and b to every bit
    assert page.find_element("id", "verdict").text == params["verdict"].upper()
    reasons = page.execute_script(
        "return [...document.querySelectorAll('#reasons li[data-code]')].map(li => [li.dataset.code, li.lastChild.textContent])")
    assert reasons == [[x["code"], x["message"]] for x in params["reasons"]]
    shown = page.execute_script(
        "return [...document.querySelectorAll('#numbers-body tr')].map(tr => [...tr.querySelectorAll('td[data-value]')].map(td => Number(td.dataset.value)))")
    assert shown[:3] == params["matrix"]
    assert shown[3] == params["offset"]
    # the summary as the CLI prints it, line for line (the input line names the file as the CLI was given it)
    assert page.find_element("id", "summary").get_attribute("textContent") == want["stdout"]
    # the files, byte for byte
    last = page.execute_script("const l = window.tricalPage.last; return {json: l.json, header: l.header}")
    assert last["json"] == want["json"]
    assert last["header"] == want["header"]
    ms = page.execute_script("return window.tricalPage.timing")
    assert ms is not None and ms > 0  # measured, not asserted (bench/web_page.py prints it)


def test_the_page_reads_and_exports_every_corpus_file_as_the_cli(page, cli):
    """Golden: the page's reader (web/reader.js on the C scanner), calibration words (verdict.js) and
    files (result.js: JSON v1, C header) against the CLI's on every file of the corpus: the summary
    (columns, rows, skipped lines, rate, verdict, reasons, numbers), the files byte for byte, the
    message of a file or calibration refused."""
    for path, sensor, want in cli:
        got = run_in_page(page, path, sensor)
        where = f"{Path(path).name} --sensor {sensor}"
        assert got["exit"] == want["exit"], (where, got["error"], want["message"])
        if want["exit"] == 0 or got["summary"]:
            assert got["summary"] == want["stdout"], where
        assert got["json"] == want["json"], where
        assert got["header"] == want["header"], where
        if want["exit"] != 0:
            assert "trical: error: " + got["error"] == want["message"], where


def test_the_column_question_is_asked_and_answered(page, tmp_path):
    logshapes = corpus.logshapes

    path = logshapes.serial_print(str(tmp_path))
    want = corpus.cli_outcome(path, "mag", tmp_path / "q")
    assert want["exit"] == 2 and "which are the magnetometer's x, y, z?" in want["message"]
    drop(page, path)
    wait_done(page, 1)
    assert not page.execute_script("return document.getElementById('question').hidden")
    assert page.find_element("id", "question-text").text == want["message"].removeprefix("trical: error: ")
    choice = page.find_element("id", "question-choice")
    assert page.switch_to.active_element == choice  # the question takes the focus
    choice.send_keys("columns 3, 4, 5")
    page.find_element("id", "question-use").click()
    wait_done(page, 2)
    chosen = corpus.cli_outcome_with(path, "mag", tmp_path / "q2", ["--columns", "3,4,5"])
    last = page.execute_script("return window.tricalPage.last.json")
    assert last == chosen["json"]


def test_every_control_has_a_label_and_the_keyboard_reaches_it(page):
    unlabelled = page.execute_script("""
const controls = [...document.querySelectorAll('input, select, button, canvas[tabindex]')];
return controls.filter(c => {
  if (c.getAttribute('aria-label')) return false;
  if (c.labels && c.labels.length && [...c.labels].some(l => l.textContent.trim())) return false;
  if (c.tagName === 'BUTTON' && c.textContent.trim()) return false;
  return true;
}).map(c => c.id || c.outerHTML.slice(0, 60));
""")
    assert unlabelled == []
    # Tab goes through the controls in order, the hidden ones left out
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    page.execute_script("document.activeElement && document.activeElement.blur()")
    seen = []
    for _ in range(30):
        ActionChains(page).send_keys(Keys.TAB).perform()
        seen.append(page.execute_script("return document.activeElement.id"))
    for wanted in ("sensor", "columns", "file", "baud", "until-good", "connect", "sphere"):
        assert wanted in seen, (wanted, seen)
    # the view turns with the arrow keys
    sphere = page.find_element("id", "sphere")
    yaw = page.execute_script("return window.tricalPage.view.yaw")
    sphere.send_keys(Keys.ARROW_RIGHT)
    assert page.execute_script("return window.tricalPage.view.yaw") > yaw


def test_a_file_chosen_with_the_file_input(page):
    path = corpus.DATA / "ckexplorer_acc" / "acc_log.csv"
    page.find_element("id", "sensor").send_keys("accel")
    page.find_element("id", "file").send_keys(str(path))
    wait_done(page, 1)
    assert page.find_element("id", "verdict").text == "GOOD"


def test_page_and_wasm_fit_the_budget(browser, server):
    """Page + wasm at most 200 KB transferred, as the browser counts it: the transferSize (bytes on the
    wire, headers included) of the page and of every file it loads, from Python's http.server, which
    compresses nothing, with the cache off (bench/web_page.py prints each file's)."""
    browser.execute_cdp_cmd("Network.enable", {})
    browser.execute_cdp_cmd("Network.setCacheDisabled", {"cacheDisabled": True})
    try:
        browser.get(server)
        for _ in range(400):
            if browser.execute_script("return !!(window.tricalPage && window.tricalPage.ready)"):
                break
            time.sleep(0.05)
        sent = dict(browser.execute_script(
            "return performance.getEntriesByType('navigation').concat(performance.getEntriesByType('resource'))"
            ".map((e) => [e.name.split('/').pop() || 'index.html', e.transferSize])"))
    finally:
        browser.execute_cdp_cmd("Network.setCacheDisabled", {"cacheDisabled": False})
    on_disk = {p.name for p in (WEB / "dist").iterdir()}
    assert set(sent) == on_disk, sent  # every file the page has is loaded, and nothing else
    assert all(n > 0 for n in sent.values()), sent  # none from a cache
    assert sum(sent.values()) <= 200 * 1024, sent


#: A fake Web Serial port: navigator.serial.requestPort() gives a port whose readable stream delivers the
#: recording's bytes in chunks (arguments[1], base64), chunk bytes every ms milliseconds; what the page
#: writes to it is kept (window.fakeSerialWritten).
FAKE_SERIAL_JS = """
const bin = atob(arguments[0]);
const bytes = new Uint8Array(bin.length);
for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
const chunk = arguments[1], ms = arguments[2];
window.fakeSerialWritten = [];
window.fakeSerialOpened = null;
const port = {
  async open(options) { window.fakeSerialOpened = options; },
  async close() {},
  readable: new ReadableStream({
    start(controller) { this.k = 0; },
    async pull(controller) {
      await new Promise(r => setTimeout(r, ms));
      if (this.k >= bytes.length) { controller.close(); return; }
      controller.enqueue(bytes.slice(this.k, this.k + chunk));
      this.k += chunk;
    },
  }),
  writable: new WritableStream({ write(c) { window.fakeSerialWritten.push(Array.from(c)); } }),
};
Object.defineProperty(navigator, 'serial', { configurable: true, value: { requestPort: async () => port } });
"""


def test_a_board_on_a_fake_serial_port_reaches_good_and_stops(page, tmp_path):
    from selenium.webdriver.support.ui import Select

    path = corpus.DATA / "ckexplorer_accmag" / "acc_mag_log.csv"
    page.execute_script(FAKE_SERIAL_JS, b64(path), 500, 5)  # about 100 kB/s: some 25 updates before the end
    Select(page.find_element("id", "sensor")).select_by_value("mag")
    Select(page.find_element("id", "baud")).select_by_visible_text("57600")
    # before: the coverage view is empty (no cell filled)
    empty = hit_pixels(page)
    assert empty == 0
    page.find_element("id", "connect").click()
    end = time.monotonic() + 60
    while time.monotonic() < end and not page.find_element("id", "connect").is_enabled() is True:
        time.sleep(0.1)
    while time.monotonic() < end and page.execute_script("return document.getElementById('connect').disabled"):
        time.sleep(0.1)
    text = page.find_element("id", "live-status").text
    assert "settled" in text, text
    assert page.execute_script("return window.fakeSerialOpened.baudRate") == 57600
    assert page.find_element("id", "verdict").text == "GOOD"
    seen = page.execute_script("return window.tricalPage.core.streamSeen()")
    print("live: settled after", seen, "readings")
    assert 0 < seen < 12000  # stopped before the recording's end
    # the coverage view: the cells hit are drawn filled (both hemispheres: most of the 106)
    cells = page.execute_script("return window.tricalPage.view.hit.size")
    assert cells >= 90
    filled = hit_pixels(page)
    assert filled > 3000, filled
    words = page.find_element("id", "coverage-words").text
    assert words.startswith("coverage: ") and "equal-area cells" in words
    # the raw log holds every byte received so far, in order
    raw = page.execute_script("""
return window.tricalPage.capture.rawLog().text();""")
    assert Path(path).read_text().startswith(raw) and len(raw) >= 1000
    page.execute_script(CAPTURE_DOWNLOADS_JS)
    page.find_element("id", "raw-log").click()
    files = dict(page.execute_async_script("Promise.all(window.downloads).then(arguments[arguments.length - 1])"))
    assert files == {"trical-capture.log": raw}
    # the same C stream as Python's: the first `seen` readings into trical.StreamCalibrator give the
    # live calibration's numbers to the last bit (the stream keeps what it keeps whatever the timing)
    from trical.io import read_readings
    from trical.stream import StreamCalibrator

    stream = StreamCalibrator("mag")
    stream.add(read_readings(str(path), sensor="mag").data[:seen])
    cal = stream.calibrate(force=True)
    live = page.execute_script("const c = window.tricalPage.capture.calibration; return [c.matrix, c.offset, c.verdict]")
    assert live == [cal.matrix.tolist(), cal.offset.tolist(), cal.verdict]
    # the live calibration's summary is shown, its JSON v1 downloadable
    assert page.find_element("id", "summary").get_attribute("textContent").startswith("trical: magnetometer (mag) calibration")


def hit_pixels(page) -> int:
    """Pixels of the coverage view's screenshot in the colour of a cell hit (web/view.js HIT)."""
    import io

    png = page.find_element("id", "sphere").screenshot_as_png
    try:
        from PIL import Image
    except ImportError:  # matplotlib ships one: read the PNG with it
        import matplotlib.image as mpimg

        img = mpimg.imread(io.BytesIO(png), format="png")
        rgb = (img[..., :3] * 255).round().astype(int)
    else:
        import numpy as np

        rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    import numpy as np

    hit = np.array([46, 125, 50])
    return int((np.abs(rgb - hit).sum(axis=-1) <= 6).sum())


EXPORT_JS = FILE_JS + """
const p = window.tricalPage;
const out = p.runBytes(arguments[0], bytes, arguments[2], null, arguments[3]);
const res = {json: out.json, error: out.error, exports: {}};
if (out.calibration && !out.error) {
  for (const f of arguments[4]) {
    try { res.exports[f] = {text: p.exportFile(out.calibration, f, 'params.json')[0]}; }
    catch (e) { res.exports[f] = {error: e.message}; }
  }
  try { res.packet = {hex: Array.from(p.packet(out.calibration), b => b.toString(16).padStart(2, '0')).join('')}; }
  catch (e) { res.packet = {error: e.message}; }
}
return res;
"""


def test_autopilot_files_and_the_packet_are_the_clis(page, tmp_path):
    """Golden: with --units, the page's JSON, the four autopilot files (`trical export --format F`) and
    MotionCal's packet (`trical send`) against the CLI's, byte for byte, and the CLI's refusals."""
    for i, (path, sensor, units) in enumerate(corpus.with_units(tmp_path)):
        want = corpus.cli_outcome_with(path, sensor, tmp_path / f"u{i}", ["--units", units])
        where = f"{Path(path).name} --sensor {sensor} --units {units}"
        got = page.execute_script(EXPORT_JS, Path(path).name, b64(path), sensor, units, corpus.EXPORT_FORMATS)
        assert got["json"] == want["json"], where
        if want["exit"] != 0:
            assert "trical: error: " + got["error"] == want["message"], where
            continue
        exports = corpus.cli_exports(tmp_path / f"u{i}" / "params.json")
        for f in corpus.EXPORT_FORMATS:
            w, g = exports[f], got["exports"][f]
            if w["exit"] == 0:
                assert g.get("text") == w["text"], (where, f, g.get("error"))
            else:
                assert f"trical: error: params.json: cannot export as {f}: " + g.get("error", "") == w["message"], (where, f)
        if "hex" in exports["packet"]:
            assert got["packet"] == exports["packet"], where
        else:
            assert got["packet"]["error"] == exports["packet"]["error"], where


def test_send_to_board_writes_the_packet_of_trical_send(page, tmp_path):
    from selenium.webdriver.support.ui import Select
    import base64

    path = corpus.logshapes.phone_log(str(tmp_path))
    path = path if isinstance(path, str) else path[0]
    want = corpus.cli_outcome_with(path, "mag", tmp_path / "s", ["--units", "uT"])
    expected = corpus.cli_exports(tmp_path / "s" / "params.json")["packet"]["hex"]
    # the board's echo as the sketches print it (Cal1: 3 decimals, Cal2: 4): what it stored
    from trical.result import Calibration
    from trical.send import packet

    cal1, cal2 = packet(Calibration.load(str(tmp_path / "s" / "params.json"))).expected()
    echo = base64.b64encode(("Booting\r\nCal1:" + ",".join(f"{v:.3f}" for v in cal1) + "\r\nCal2:"
                             + ",".join(f"{v:.4f}" for v in cal2) + "\r\n").encode()).decode()
    Select(page.find_element("id", "sensor")).select_by_value("mag")
    Select(page.find_element("id", "units")).select_by_value("uT")
    drop(page, path)
    wait_done(page, 1)
    assert page.execute_script("return window.tricalPage.last.json") == want["json"]
    page.execute_script(FAKE_SERIAL_JS, echo, 64, 5)
    page.find_element("id", "send").click()
    end = time.monotonic() + 20
    while time.monotonic() < end and "stored" not in page.find_element("id", "send-status").text:
        time.sleep(0.05)
    written = page.execute_script("return window.fakeSerialWritten.flat().map(b => b.toString(16).padStart(2, '0')).join('')")
    assert written == expected
    status = page.find_element("id", "send-status").text
    assert status.startswith("stored: the board's echo agrees with what was sent (1 packet") and "Cal2:" in status


def test_the_page_works_offline_once_loaded(page):
    """Once loaded, nothing more is fetched: a file dropped with the network off calibrates."""
    page.set_network_conditions(offline=True, latency=0, download_throughput=0, upload_throughput=0)
    try:
        page.execute_script("window.fetchesAfterLoad = 0; const f = window.fetch; window.fetch = (...a) => { window.fetchesAfterLoad++; return f(...a); };")
        drop(page, corpus.DATA / "ckexplorer_accmag" / "acc_mag_log.csv")
        wait_done(page, 1)
        assert page.find_element("id", "verdict").text in ("GOOD", "USABLE")
        assert page.execute_script("return window.fetchesAfterLoad") == 0
    finally:
        page.set_network_conditions(offline=False, latency=0, download_throughput=-1, upload_throughput=-1)


CAPTURE_DOWNLOADS_JS = """
window.downloads = [];
HTMLAnchorElement.prototype.click = function () {
  const a = this;
  window.downloads.push(fetch(a.href).then(r => r.text()).then(t => [a.download, t]));
};
"""


def test_the_download_buttons_give_the_clis_files(page, tmp_path):
    from selenium.webdriver.support.ui import Select

    path = corpus.DATA / "ckexplorer_accmag" / "acc_mag_log.csv"
    want = corpus.cli_outcome_with(str(path), "mag", tmp_path, ["--units", "gauss"])
    exports = corpus.cli_exports(tmp_path / "params.json")
    Select(page.find_element("id", "units")).select_by_value("gauss")
    drop(page, path)
    wait_done(page, 1)
    page.execute_script(CAPTURE_DOWNLOADS_JS)
    page.find_element("id", "save-json").click()
    page.find_element("id", "save-header").click()
    Select(page.find_element("id", "autopilot")).select_by_value("px4-qgc")
    page.find_element("id", "save-autopilot").click()
    files = dict(page.execute_async_script("Promise.all(window.downloads).then(arguments[arguments.length - 1])"))
    assert files == {"params.json": want["json"], "trical_mag.h": want["header"], "px4.params": exports["px4-qgc"]["text"]}
    assert page.find_element("id", "status").text.startswith("note: CAL_MAG0_ID is not written")


def test_a_motioncal_sketch_on_the_serial_port(page, tmp_path):
    """MotionCal's print (Raw: lines, Cal1:/Cal2: among them) read live: its nine columns named, the
    magnetometer's taken, the Cal lines skipped, the unit Raw: says (0.1 uT) the input unit, as
    trical capture does; the readings the same as Python's LineReader makes of the bytes."""
    from selenium.webdriver.support.ui import Select

    path = corpus.logshapes.motioncal_print(str(tmp_path))
    path = path if isinstance(path, str) else path[0]
    page.execute_script(FAKE_SERIAL_JS, b64(path), 700, 2)
    page.find_element("id", "until-good").click()  # off: read to the end
    Select(page.find_element("id", "sensor")).select_by_value("mag")
    page.find_element("id", "connect").click()
    end = time.monotonic() + 60
    time.sleep(0.2)
    while time.monotonic() < end and page.execute_script("return document.getElementById('connect').disabled"):
        time.sleep(0.1)
    r = page.execute_script("const c = window.tricalPage.capture; return [c.reader.readings, c.reader.skipped, "
                            "c.calibration.input_unit, c.calibration.input_columns.columns.map(x => x.name)]")
    from trical.live import LineReader

    reader = LineReader(sensor="mag")
    y = reader.feed_bytes(Path(path).read_bytes())
    y2 = reader.finish()
    assert r == [y.shape[0] + y2.shape[0], reader.skipped, "0.1 uT", ["mx", "my", "mz"]]


def test_a_decimal_comma_board_and_a_ros_echo_on_the_serial_port(page, tmp_path):
    """Live, what the file reader reads is read the same way: a decimal-comma CSV (with '.' between
    thousands) gives the readings Python's LineReader makes of the bytes, and a ROS echo is refused as
    trical capture refuses it (a file's format: save it and calibrate the file)."""
    from selenium.webdriver.support.ui import Select
    from trical.live import LineReader

    euro = corpus.logshapes.european_csv(str(tmp_path), thousands=True)[0]
    echo = corpus.logshapes.rostopic_echo_mag(str(tmp_path))[0]
    page.find_element("id", "until-good").click()  # off: read to the end
    for path, sensor in ((euro, "accel"), (echo, "mag")):
        page.execute_script(FAKE_SERIAL_JS, b64(path), 700, 2)
        Select(page.find_element("id", "sensor")).select_by_value(sensor)
        page.find_element("id", "connect").click()
        end = time.monotonic() + 60
        time.sleep(0.2)
        while time.monotonic() < end and page.execute_script("return document.getElementById('connect').disabled"):
            time.sleep(0.1)
        status = page.find_element("id", "live-status").text
        if path == euro:
            reader = LineReader(sensor="accel")
            want = reader.feed_bytes(Path(path).read_bytes()).shape[0] + reader.finish().shape[0]
            assert want == 500 and page.execute_script("return window.tricalPage.capture.reader.readings") == want, status
        else:
            assert "ROS echo records are read from a file" in status, status


def test_ros_echo_rows_are_python_records_as_rows(page):
    """web/records.js against python/trical/records.py on echoes the corpus's do not hold: a record with
    other fields, strings and lists left out, a ROS 2 stamp, nanoseconds that are not digits, a blank
    record, a last record without its ---, numbers as Python's float() reads them, and texts that are
    not echoes."""
    from trical.records import records_as_rows

    record = ("header:\n  stamp:\n    sec: 17\n    nanosec: 5000\n  frame_id: \"mag\"\nmagnetic_field:\n"
              "  x: 1_000.5\n  y: -2e-05\n  z: .5\nmagnetic_field_covariance: [0.0, 0.0]\n")
    texts = [
        record + "---\n" + record + "---\n" + record,                    # the last without its ---
        record + "---\n\n---\n" + record.replace("z: .5", "w: 3") + "---\n" + record + "---\n",
        "a:\n  secs: 1\n  nsecs: x1\nv: inf\n---\na:\n  secs: 2\n  nsecs: 7\nv: nan\n---\n",
        "x: 1\n- 2\n---\nx: 3\n---\n",
        "x: 1\nplain text line\nmore text\n---\nx: 2\n---\n",          # not an echo: too little structure
        "x: 1\n---\n",                                                  # one separator
        "x: 1.5\xa0\n---\nx: 2.5\n---\n",                            # a no-break space: not float()'s blank
    ]
    got = page.execute_async_script("""
const done = arguments[arguments.length - 1];
import('./records.js').then((m) => done(arguments[0].map((t) => m.recordsAsRows(t))));
""", texts)
    want = [None if r is None else r.decode("latin-1") for r in (records_as_rows(t.encode("latin-1")) for t in texts)]
    assert want[0] is not None and want[-2] is None and want[-3] is None  # the texts test what they say
    assert got == want


OPTIONS_JS = FILE_JS + """
const p = window.tricalPage;
const out = p.runBytes(arguments[0], bytes, arguments[2], null, null, arguments[3]);
return {summary: out.summary, json: out.json, header: out.header, error: out.error, exit: out.exit};
"""


def test_calibration_options_are_the_clis(page, tmp_path):
    """Golden: `trical calibrate` with --method, --model, --robust/--no-robust, --heading-dip, --canonical
    and --force against the page with the same options: the exit status, the summary, the files byte for
    byte and the message of a refusal (a solver that cannot be robust; a refused verdict kept with --force)."""
    import math
    import random

    rng = random.Random(1)
    cap = tmp_path / "cap20.csv"  # directions within 20 degrees of +z: the verdict refuses
    cap.write_text("mx,my,mz\n" + "".join(
        f"{30 + 40 * math.sin(t) * math.cos(f):.3f},{-10 + 40 * math.sin(t) * math.sin(f):.3f},{5 + 40 * math.cos(t):.3f}\n"
        for t, f in ((math.radians(20) * math.sqrt(rng.random()), 6.283 * rng.random()) for _ in range(400))))
    mag, acc = str(corpus.DATA / "suarez_qmc5883l_mag/filtered_raw_data.csv"), str(corpus.DATA / "ckexplorer_acc/acc_log.csv")
    both = str(corpus.DATA / "ckexplorer_accmag/acc_mag_log.csv")
    cases = [
        (mag, "mag", {"method": "gn", "model": "diagonal", "robust": False, "headingDip": -45},
         ["--method", "gn", "--model", "diagonal", "--no-robust", "--heading-dip", "-45"]),
        (acc, "accel", {"method": "ml", "model": "offset", "canonical": "upper_triangular"},
         ["--method", "ml", "--model", "offset", "--canonical", "upper_triangular"]),
        (both, "mag", {"canonical": "upper_triangular", "robust": True, "headingDip": 30},
         ["--canonical", "upper_triangular", "--robust", "--heading-dip", "30"]),
        (acc, "accel", {"method": "ellipsoid", "model": "full"}, ["--method", "ellipsoid", "--model", "full"]),
        (acc, "accel", {"method": "paper", "robust": True}, ["--method", "paper", "--robust"]),
        (str(cap), "mag", {"force": True}, ["--force"]),
        (str(cap), "mag", {}, []),
    ]
    wants = []
    for i, (path, sensor, options, flags) in enumerate(cases):
        want = corpus.cli_outcome_with(path, sensor, tmp_path / f"o{i}", flags)
        wants.append(want)
        got = page.execute_script(OPTIONS_JS, Path(path).name, b64(path), sensor, options)
        where = f"{Path(path).name} --sensor {sensor} {' '.join(flags)}"
        assert got["exit"] == want["exit"], (where, got["error"], want["message"])
        assert got["summary"] == want["stdout"], where
        assert got["json"] == want["json"], where
        assert got["header"] == want["header"], where
        if want["exit"] != 0:
            assert "trical: error: " + got["error"] == want["message"], where
    # the cases are what they say: an option combination refused as usage, a refused verdict written with
    # --force (exit 3) and not without it
    assert wants[4]["exit"] == 2 and "robust estimation is not available" in wants[4]["message"]
    assert wants[5]["exit"] == 3 and json.loads(wants[5]["json"])["verdict"] == "refused"
    assert wants[6]["exit"] == 3 and wants[6]["json"] is None


def test_export_options_are_the_clis(page, tmp_path):
    """Golden: `trical export --format F` with --orientation (exact and inexact rotations, by number and
    by name), --instance, --device-id (one above 2^31, stored negative), --system-id, --lossy and
    --strict against the page's export with the same options, byte for byte, and the messages of the
    options refused."""
    mag = corpus.DATA / "ckexplorer_accmag/acc_mag_log.csv"
    acc = corpus.DATA / "ckexplorer_acc/acc_log.csv"
    cases = {
        (mag, "mag", "gauss"): [
            ("ardupilot", {"orientation": "ROLL_180"}, ["--orientation", "ROLL_180"]),
            ("ardupilot-qgc", {"orientation": "17", "instance": 1, "systemId": 3}, ["--orientation", "17", "--instance", "1", "--system-id", "3"]),
            ("ardupilot", {"orientation": "Roll90Pitch68Yaw293", "instance": 2}, ["--orientation", "Roll90Pitch68Yaw293", "--instance", "2"]),
            ("ardupilot", {"orientation": "YAW_45", "strict": True}, ["--orientation", "YAW_45", "--strict"]),
            ("px4-qgc", {"deviceId": 396825, "instance": 2, "systemId": 2}, ["--device-id", "396825", "--instance", "2", "--system-id", "2"]),
            ("px4", {"deviceId": 3000000000}, ["--device-id", "3000000000"]),
            ("px4", {"strict": True}, ["--strict"]),
            ("ardupilot", {"orientation": "SIDEWAYS"}, ["--orientation", "SIDEWAYS"]),
            ("ardupilot", {"orientation": "CUSTOM_1"}, ["--orientation", "CUSTOM_1"]),
            ("ardupilot", {"instance": 3}, ["--instance", "3"]),
            ("px4", {"deviceId": 2 ** 32}, ["--device-id", str(2 ** 32)]),
        ],
        (acc, "accel", "g"): [
            ("px4", {"lossy": True, "instance": 1}, ["--lossy", "--instance", "1"]),
            ("ardupilot-qgc", {"lossy": True, "orientation": "YAW_90"}, ["--lossy", "--orientation", "YAW_90"]),
            ("ardupilot", {}, []),
        ],
    }
    js = FILE_JS + """
const p = window.tricalPage;
const out = p.runBytes(arguments[0], bytes, arguments[2], null, arguments[3]);
return arguments[4].map(([f, o]) => { try { return {text: p.exportFile(out.calibration, f, 'params.json', o)[0]}; }
                                      catch (e) { return {error: e.message}; } });
"""
    for k, ((path, sensor, units), runs) in enumerate(cases.items()):
        want = corpus.cli_outcome_with(str(path), sensor, tmp_path / f"e{k}", ["--units", units])
        assert want["exit"] == 0, want["message"]
        got = page.execute_script(js, path.name, b64(path), sensor, units, [[f, o] for f, o, _ in runs])
        for (f, _, flags), g in zip(runs, got):
            r = subprocess.run([sys.executable, "-m", "trical", "export", "params.json", "--format", f, *flags],
                               capture_output=True, text=True, cwd=str(tmp_path / f"e{k}"))
            where = f"{path.name} --format {f} {' '.join(flags)}"
            if r.returncode == 0:
                assert g.get("text") == r.stdout, (where, g.get("error"))
            else:
                said = r.stderr.strip().splitlines()[-1]
                assert "error" in g and said.endswith(g["error"]), (where, said, g)


def test_the_option_controls_reach_the_calibration_and_the_export(page, tmp_path):
    """The options set with the page's own controls (the details opened by keyboard-reachable clicks)
    give the CLI's files: `trical calibrate --method gn --model diagonal --no-robust --heading-dip -45`,
    then `trical export --format ardupilot-qgc --orientation ROLL_180 --instance 1 --system-id 4`."""
    from selenium.webdriver.support.ui import Select

    path = corpus.DATA / "ckexplorer_accmag" / "acc_mag_log.csv"
    flags = ["--units", "gauss", "--method", "gn", "--model", "diagonal", "--no-robust", "--heading-dip", "-45"]
    want = corpus.cli_outcome_with(str(path), "mag", tmp_path, flags)
    r = subprocess.run([sys.executable, "-m", "trical", "export", "params.json", "--format", "ardupilot-qgc", "--orientation",
                        "ROLL_180", "--instance", "1", "--system-id", "4"], capture_output=True, text=True, cwd=str(tmp_path))
    assert r.returncode == 0, r.stderr
    Select(page.find_element("id", "units")).select_by_value("gauss")
    page.find_element("css selector", "#options summary").click()
    Select(page.find_element("id", "method")).select_by_value("gn")
    Select(page.find_element("id", "model")).select_by_value("diagonal")
    Select(page.find_element("id", "robust")).select_by_value("off")
    page.find_element("id", "heading-dip").send_keys("-45")
    drop(page, path)
    wait_done(page, 1)
    assert page.execute_script("return window.tricalPage.last.json") == want["json"]
    page.find_element("css selector", "#export-options summary").click()
    page.find_element("id", "orientation").send_keys("ROLL_180")
    page.find_element("id", "instance").send_keys("1")
    page.find_element("id", "system-id").send_keys("4")
    page.execute_script(CAPTURE_DOWNLOADS_JS)
    Select(page.find_element("id", "autopilot")).select_by_value("ardupilot-qgc")
    page.find_element("id", "save-autopilot").click()
    files = dict(page.execute_async_script("Promise.all(window.downloads).then(arguments[arguments.length - 1])"))
    assert files == {"ardupilot.params": r.stdout}
    # an option the export refuses: the CLI's message, nothing downloaded
    page.find_element("id", "orientation").clear()
    page.find_element("id", "orientation").send_keys("SIDEWAYS")
    page.find_element("id", "save-autopilot").click()
    assert page.find_element("id", "status").text == ("trical: error: --orientation: orientation 'SIDEWAYS' is not one of "
                                                      "ArduPilot's rotations (0-43 or a name such as NONE, YAW_90, ROLL_180, "
                                                      "PITCH_270, ROLL_90_YAW_90: libraries/AP_Math/rotations.h)")


def test_live_columns_in_question_are_asked_and_used_on_the_next_connection(page, tmp_path):
    """A board printing six numbers a line without names (two sensors' triples): the live path asks the
    CLI's question instead of guessing, and the answer is the columns of the next connection."""
    from selenium.webdriver.support.ui import Select

    path = corpus.logshapes.serial_print(str(tmp_path))
    want = corpus.cli_outcome(path, "mag", tmp_path / "q")
    assert want["exit"] == 2 and "which are the magnetometer's x, y, z?" in want["message"]
    Select(page.find_element("id", "sensor")).select_by_value("mag")
    page.find_element("id", "until-good").click()  # read to the end
    for connection in range(2):
        page.execute_script(FAKE_SERIAL_JS, b64(path), 2000, 5)
        page.find_element("id", "connect").click()
        end = time.monotonic() + 60
        time.sleep(0.2)
        while time.monotonic() < end and page.execute_script("return document.getElementById('connect').disabled"):
            time.sleep(0.1)
        if connection == 0:
            assert not page.execute_script("return document.getElementById('question').hidden")
            question = page.find_element("id", "question-text").text
            # the CLI's question of the file, on the lines read so far (their statistics, not the whole file's)
            assert question.startswith("<serial>: 6 numeric columns and no header row names them: which are the "
                                       "magnetometer's x, y, z? 0, 1, 2 (mean |reading| ") and question.endswith("--columns 3,4,5")
            assert page.switch_to.active_element == page.find_element("id", "question-choice")
            page.find_element("id", "question-choice").send_keys("columns 3, 4, 5")
            page.find_element("id", "question-use").click()
            assert page.find_element("id", "live-status").text == "columns 3,4,5 (--columns): connect the board again"
            assert page.switch_to.active_element == page.find_element("id", "connect")
    assert page.execute_script("return window.tricalPage.capture.reader.chosen.indices") == [3, 4, 5]
    assert page.execute_script("return window.tricalPage.core.streamSeen()") > 100
