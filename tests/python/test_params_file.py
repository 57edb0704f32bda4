"""The parameters file read as a whole (types, finite values, a verdict its reasons agree with,
standard errors and counts not negative, M invertible with a positive determinant; at most
MAX_FILE_BYTES read), every failure a ValueError in Python and exit 2 on the command line; the
texts that reach a generated file (C header, .parm, PX4 script, CSV) one line each; values
beyond the range of what is written refused.
"""

import json
import math

import numpy as np
import pytest

import trical
from trical import persistence
from trical.export import line_text
from conftest import run_trical, synthetic
from test_cli import mag_csv, one_line_error  # noqa: F401 (fixture)


@pytest.fixture(scope="module")
def good():
    """A parameters file's content: a magnetometer in uT, verdict good."""
    y = synthetic(n=400, sigma=0.005, seed=11)[0]
    cal = trical.calibrate(y, units="uT")
    assert cal.verdict == "good"
    return cal.to_dict()


def _changed(d, change):
    d = json.loads(json.dumps(d))
    change(d)
    return d


def _usable(d):
    d["verdict"] = "usable"
    d["reasons"] = [{"code": "coverage", "message": "turn it", "refuses": False}]


BAD = [
    # a verdict its reasons contradict
    (lambda d: d.update(reasons=[{"code": "undetermined", "message": "m", "refuses": True}]), "verdict (good)"),
    (lambda d: d.update(reasons=[{"code": "coverage", "message": "m", "refuses": False}]), "verdict (good)"),
    (lambda d: (_usable(d), d["reasons"][0].update(refuses=True)), "verdict (usable)"),
    (lambda d: d.update(verdict="usable"), "verdict (usable)"),
    (lambda d: d.update(verdict="refused"), "verdict (refused)"),
    (lambda d: (_usable(d), d["reasons"][0].update(refuses="no")), "refuses"),
    (lambda d: (_usable(d), d["reasons"][0].update(code="bogus")), "bogus"),
    # numbers
    (lambda d: d["uncertainty"]["matrix"][1].__setitem__(1, -1e-6), "uncertainty.matrix[1][1]"),
    (lambda d: d["uncertainty"]["offset"].__setitem__(0, -0.1), "uncertainty.offset[0]"),
    (lambda d: d.update(matrix=[[-x for x in row] for row in d["matrix"]]), "reflection"),
    (lambda d: d["matrix"][0].__setitem__(0, 10 ** 400), "too large"),
    (lambda d: d.update(field=10 ** 400), "too large"),
    (lambda d: d["metrics"].update(magnitude_rms_after=10 ** 400), "too large"),
    (lambda d: d.update(field_magnitude=-5.0), "field_magnitude"),
    (lambda d: d.update(clipped=10 ** 6), "more than the 400 readings"),
    (lambda d: d.update(rejected=-1), "rejected"),
    (lambda d: d.update(robust="no"), "robust"),
    (lambda d: d["metrics"].update(unique_samples=401), "metrics.unique_samples"),
    # nested shapes and types
    (lambda d: d["coverage"].update(gap_direction=5), "coverage.gap_direction"),
    (lambda d: d["coverage"].update(gap_direction=["a", 0, 1]), "coverage.gap_direction"),
    (lambda d: d["coverage"].update(fraction=1.5), "coverage.fraction"),
    (lambda d: d["coverage"].update(cells_hit=500), "coverage.cells_hit"),
    (lambda d: d.update(consistency={"parts": 4}), "consistency"),
    (lambda d: d.update(consistency={"parts": 4, "part": 9, "first_reading": 0, "last_reading": 9,
                                     "disagreement": 0.0, "offset": [0, 0, 0], "gain": [0, 0, 0]}), "part 9 of 4"),
    (lambda d: d["settings"].update(lambda_=float("nan")), "settings.lambda_"),
    (lambda d: d.update(trical_version=5), "trical_version"),
    (lambda d: d["solver"].update(prescale_scale=-1.0), "solver.prescale_scale"),
]


@pytest.mark.parametrize("change, words", BAD)
def test_from_dict_refuses_what_does_not_hold_together(good, change, words):
    """ValueError, never OverflowError or TypeError (Calibration.from_dict's docstring)."""
    with pytest.raises(ValueError) as e:
        trical.Calibration.from_dict(_changed(good, change))
    assert words in str(e.value)


@pytest.mark.parametrize("change, words", BAD[:8] + BAD[9:12])
@pytest.mark.parametrize("fmt", ["c", "ardupilot", "px4", "json"])
def test_export_refuses_them_exit_2(good, tmp_path, change, words, fmt):
    """A file saying good beside a refusing reason was exported to C, ArduPilot and PX4; negative
    standard errors, a reflection, "refuses": "no" were accepted."""
    p = tmp_path / "p.json"
    p.write_text(json.dumps(_changed(good, change)))
    out = tmp_path / "out"
    one_line_error(run_trical("export", p, "--format", fmt, "--output", out), 2, "not a trical calibration file")
    assert not out.exists()


def test_the_valid_files_still_load(good, tmp_path):
    for change in (lambda d: None, _usable,
                   lambda d: d.update(verdict="refused", reasons=[{"code": "planar", "message": "m", "refuses": True}]),
                   lambda d: d["uncertainty"]["matrix"][0].__setitem__(1, None)):
        d = _changed(good, change)
        assert trical.Calibration.from_dict(d).to_dict()["verdict"] == d["verdict"]


@pytest.mark.parametrize("text", ['{"format": "trical-calibration", "version": 1, "field": NaN}',
                                  '{"format": "trical-calibration", "version": 1, "field": Infinity}',
                                  '{"format": "trical-calibration", "version": 1, "x": -Infinity}'])
def test_non_standard_json_constants_are_refused(tmp_path, text):
    p = tmp_path / "p.json"
    p.write_text(text)
    with pytest.raises(ValueError, match="not a JSON number"):
        trical.Calibration.load(p)


@pytest.mark.parametrize("where", ["settings", "coverage"])
def test_export_json_with_nan_exits_2(good, tmp_path, where):
    """NaN in settings or coverage (Python's json reads it): export --format json died on writing
    it (exit 1)."""
    d = json.loads(json.dumps(good))
    d[where]["fraction" if where == "coverage" else "lambda_"] = math.nan
    p = tmp_path / "p.json"
    p.write_text(json.dumps(d))  # writes NaN
    one_line_error(run_trical("export", p, "--format", "json"), 2, "NaN")


def test_export_c_with_a_value_beyond_float_exits_2(good, tmp_path):
    """A finite offset beyond a C float: exit 1 before (calibrate --header gives 2)."""
    p = tmp_path / "p.json"
    p.write_text(json.dumps(_changed(good, lambda d: d["offset"].__setitem__(0, 1e39))))
    one_line_error(run_trical("export", p, "--format", "c", "--output", tmp_path / "h.h"), 2, "C float")
    assert not (tmp_path / "h.h").exists()


@pytest.mark.parametrize("fmt, change", [
    ("ardupilot", lambda d: d.update(matrix=[[x * 1e300 for x in row] for row in d["matrix"]])),
    ("px4", lambda d: d.update(matrix=[[x * 1e300 for x in row] for row in d["matrix"]])),
    ("ardupilot", lambda d: d.update(offset=[1e306, 0.0, 0.0])),
    ("px4", lambda d: d.update(offset=[1e306, 0.0, 0.0])),
])
def test_export_refuses_values_beyond_the_autopilots_floats(good, tmp_path, fmt, change):
    """A finite but huge matrix or offset: COMPASS_DIA_X inf, param set ...XSCALE inf, exit 0."""
    p = tmp_path / "p.json"
    p.write_text(json.dumps(_changed(good, change)))
    out = tmp_path / "out"
    r = run_trical("export", p, "--format", fmt, "--output", out)
    one_line_error(r, 2, "beyond the autopilot's float")
    assert not out.exists()


def test_apply_refuses_calibrated_values_beyond_float64(good, mag_csv, tmp_path):
    """apply wrote inf,-inf,inf rows, exit 0."""
    p = tmp_path / "p.json"
    p.write_text(json.dumps(_changed(good, lambda d: d.update(matrix=[[x * 1e300 for x in row] for row in d["matrix"]],
                                                               field=1e10))))
    out = tmp_path / "out.csv"
    one_line_error(run_trical("apply", p, mag_csv, "--output", out), 2, "beyond float64's range")
    assert not out.exists()
    cal = trical.Calibration.from_dict(json.loads(p.read_text()))
    with pytest.raises(ValueError, match="beyond float64's range"):
        cal.apply(np.array([[1e3, 0.0, 0.0]]))


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_params_file_that_never_ends_is_refused(mag_csv, device):
    """/dev/zero or /dev/urandom as PARAMS.json ran out of memory: at most MAX_FILE_BYTES are read."""
    one_line_error(run_trical("apply", device, mag_csv, timeout=60), 2, "not a trical")
    one_line_error(run_trical("export", device, "--format", "json", timeout=60), 2, "not a trical")
    with pytest.raises(ValueError, match="more than 1024 KiB|not UTF-8"):
        trical.Calibration.load(device)


def test_a_large_params_file_is_refused(good, tmp_path):
    p = tmp_path / "big.json"
    p.write_text(json.dumps({**good, "padding": "x" * persistence.MAX_FILE_BYTES}))
    with pytest.raises(ValueError, match="more than 1024 KiB"):
        trical.Calibration.load(p)


# ---------------------------------------------------------------- texts that reach a generated file

HOSTILE = "3.0\nparam set SYS_AUTOSTART 0\r\nCOMPASS_USE 0\u2028*/ #define X"


def _generated(good, tmp_path, name):
    d = _changed(good, lambda d: d.update(trical_version=HOSTILE))
    p = tmp_path / name
    p.write_text(json.dumps(d))
    return p


@pytest.mark.parametrize("fmt", ["ardupilot", "px4", "c"])
def test_a_newline_in_the_version_or_the_file_name_stays_in_its_comment(good, tmp_path, fmt):
    """A newline in trical_version or in PARAMS' name became a live line of the .parm or the PX4
    script (param set SYS_AUTOSTART 0)."""
    p = _generated(good, tmp_path, "evil\nparam set SYS_AUTOSTART 0\n.json")
    r = run_trical("export", p, "--format", fmt)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert not any(x.startswith(("param set SYS", "COMPASS_USE", "#define X")) for x in lines)
    if fmt == "c":
        body = r.stdout[r.stdout.index("*/"):]  # after the first comment: C code only
        assert "SYS_AUTOSTART" not in body
    else:
        assert all(x.startswith("#") or x.startswith("param set CAL_") or x.startswith("COMPASS_") for x in lines)
        assert "\\nparam set SYS_AUTOSTART 0" in r.stdout


def test_apply_and_poses_csv_keep_texts_on_their_line(good, mag_csv, tmp_path):
    d = _changed(good, lambda d: d.update(output_unit="uT\n1,2,3"))
    p = tmp_path / "p.json"
    p.write_text(json.dumps(d))
    evil = tmp_path / "in\n9,9,9.csv"
    evil.write_bytes(mag_csv.read_bytes())
    r = run_trical("apply", p, evil)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 2 + 400 and lines[0].startswith("# trical apply") and "\\n9,9,9" in lines[0]
    assert lines[1].count("\\n1") == 3 and lines[1].startswith('"')  # quoted: the unit holds a comma
    r = run_trical("poses", evil, "--sensor", "mag", "--rate", "100", "--output", "-")
    assert r.returncode == 0 and r.stdout.splitlines()[1].startswith("x,y,z"), r.stderr


def test_line_text():
    assert line_text("a\nb\r\u2028c\x1bd\te µT C:\\data") == "a\\nb\\r\\u2028c\\x1bd\\te µT C:\\data"
