"""The second probe of the hostile-input classes (issue 25's closing probe) found four defects the
first round's fixes left: each test here failed before its fix."""

import json
import subprocess
import sys

import numpy as np
import pytest

import trical
from conftest import run_trical, synthetic


def _quoted_thousands(path, n=120):
    """A spreadsheet's CSV: every field quoted, the numbers with thousands separators."""
    y = synthetic(n=n, sigma=0.001, seed=5)[0] * 30000 + [1000, 2000, -500]
    rows = ["mx,my,mz"] + [",".join(f'"{v:,.2f}"' for v in r) for r in y]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_quoted_fields_with_thousands_separators_name_them(tmp_path):
    """Before: "5 numbers where the data rows have 6 (is the line cut short?)" (calibrate, apply),
    "6 numeric columns and no header row names them" (capture)."""
    log = _quoted_thousands(tmp_path / "eu.csv")
    for args in (["calibrate", log, "--sensor", "mag"],
                 ["capture", "--port", "-", "--sensor", "mag", "--log", tmp_path / "cap.log"]):
        r = run_trical(*args, stdin=log.read_text() if args[0] == "capture" else None)
        errors = [x for x in r.stderr.splitlines() if x.startswith("trical: error:")]
        assert r.returncode == 2 and len(errors) == 1 and "thousands separators" in errors[0], r.stderr


@pytest.mark.parametrize("kind", ["zeros", "random"])
def test_capture_of_an_endless_binary_input_stops_with_its_cause(tmp_path, kind):
    """Before: on /dev/zero or /dev/urandom it never stopped (the log grew by 1.5 GB a minute); now
    it stops after 1 MiB. 8 MiB of seeded bytes stand for the endless device (from /dev/urandom,
    short printable lines now and then formed a table of their own: a flaky test)."""
    log = tmp_path / "cap.log"
    data = bytes(8 << 20) if kind == "zeros" else np.random.default_rng(11).bytes(8 << 20)
    source = tmp_path / "binary.bin"
    source.write_bytes(data)
    with open(source, "rb") as stdin:
        r = subprocess.run([sys.executable, "-m", "trical", "capture", "--port", "-", "--log", str(log)],
                           stdin=stdin, capture_output=True, text=True, timeout=120)
    errors = [x for x in r.stderr.splitlines() if x.startswith("trical: error:")]
    assert r.returncode == 2 and len(errors) == 1, r.stderr
    assert "binary" in errors[0] or "not sensor data" in errors[0], errors[0]
    assert log.stat().st_size < 4 << 20


def _calibration_dict():
    y = synthetic(n=300, sigma=0.002, seed=6)[0]
    return trical.calibrate(y, sensor="mag", units="uT").to_dict()


def test_a_count_beyond_any_recording_is_refused():
    """Before: metrics.samples = 10**400 was accepted (and exported with exit 0)."""
    d = _calibration_dict()
    d["metrics"]["samples"] = 10**400
    with pytest.raises(ValueError, match="beyond any count"):
        trical.Calibration.from_dict(d)


def test_a_file_without_a_verdict_says_so_in_the_export(tmp_path):
    """Before: '# ... verdict None, readings in uT' in the exported file, no warning."""
    d = _calibration_dict()
    d.pop("verdict", None)
    d["reasons"] = []
    params = tmp_path / "old.json"
    params.write_text(json.dumps(d))
    r = run_trical("export", params, "--format", "ardupilot")
    assert r.returncode == 0, r.stderr
    assert "verdict None" not in r.stdout and "verdict not recorded" in r.stdout
    assert "records no verdict" in r.stderr


def test_a_newline_in_a_file_name_stays_on_its_summary_line(tmp_path):
    """Before: the input's name broke the summary's 'input:' line in two."""
    y = synthetic(n=300, sigma=0.002, seed=7)[0] * 50
    log = tmp_path / "a\nb.csv"
    np.savetxt(log, y, delimiter=",", header="mx,my,mz", comments="")
    r = run_trical("calibrate", log, "--sensor", "mag", "--units", "uT")
    assert r.returncode == 0, r.stderr
    line = next(x for x in r.stdout.splitlines() if x.startswith("  input:"))
    assert "a\\nb.csv, columns mx" in line, line
