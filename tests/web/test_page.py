"""The page in a real browser (headless Chromium): a dropped recording gives the CLI's calibration,
verdict, reasons, numbers, summary and files; the page's reader and exports give the CLI's on the
whole corpus (tests/web/corpus.py); the column question; keyboard use and labels; the size budget."""

from __future__ import annotations

import json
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


def test_a_decimal_comma_file_is_refused_naming_the_cli(page, tmp_path):
    logshapes = corpus.logshapes

    path = logshapes.european_csv(str(tmp_path))[0]
    got = run_in_page(page, path, "mag")
    assert got["exit"] == 2
    assert "decimal comma" in got["error"] and "trical calibrate" in got["error"]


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


def test_page_and_wasm_fit_the_budget(wasm):
    files = [p for p in WEB.iterdir() if p.is_file() and p.suffix in (".html", ".js", ".css", ".wasm")]
    total = sum(p.stat().st_size for p in files)
    assert total <= 200 * 1024, {p.name: p.stat().st_size for p in files}
