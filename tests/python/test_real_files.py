"""Real files read right, or a clear question (issue 19; and the reader's items of the hostile
input issue): every failure found on public recordings, on a file of that shape written here
(tests/python/logshapes.py), through the command a user runs."""

import json
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

import logshapes as L
import trical
from conftest import REPO, run_trical
from trical.capture import Capture
from trical.columns import ColumnQuestion
from trical.live import LineReader
from trical.table import MAX_LINE_BYTES, InputFileError, read_table
from test_cli import one_line_error


def warnings_of(result):
    return [line for line in result.stderr.splitlines() if line.startswith("trical: warning: ")]


# ---------------------------------------------------------------------------- columns by meaning

@pytest.mark.parametrize("gyro", [False, True])
def test_headerless_sensor_prints_are_a_question(tmp_path, gyro):
    """ax, ay, az, mx, my, mz (and with gx, gy, gz) without a header: the magnetometer's columns
    were the accelerometer's, silently (exit 0, a JSON). Now exit 2, listing each triple, its
    magnitude statistics and the --columns that chooses it; nothing written."""
    path = L.serial_print(tmp_path, gyro=gyro)
    out = tmp_path / "mag.json"
    err = one_line_error(run_trical("calibrate", path, "--sensor", "mag", "--output", out), 2,
                         "no header row names them", "which are the magnetometer's x, y, z?",
                         "--columns 0,1,2", "--columns 3,4,5", "mean |reading|")
    assert ("--columns 6,7,8" in err) == gyro and not out.exists()
    acc, mag = L.mag_and_accel(600)
    assert f"mean |reading| {np.linalg.norm(acc, axis=1).mean():.4g}" in err
    r = run_trical("calibrate", path, "--sensor", "mag", "--columns", "6,7,8" if gyro else "3,4,5", "--output", out)
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(trical.read_readings(path, "6,7,8" if gyro else "3,4,5").data, mag)
    with pytest.raises(ColumnQuestion):  # the Python API asks the same question
        trical.read_readings(path, sensor="accel")


def test_a_header_that_names_only_the_other_sensor(tmp_path):
    path = tmp_path / "acc.csv"
    acc, _ = L.mag_and_accel(300)
    np.savetxt(path, acc, delimiter=",", header="ax,ay,az", comments="", fmt="%.0f")
    one_line_error(run_trical("calibrate", path, "--sensor", "mag"), 2,
                   "names no magnetometer columns (accelerometer: ax, ay, az)", "--columns")


@pytest.mark.parametrize("labels", [False, True])
def test_pose_statistics_use_the_means(tmp_path, labels):
    """x_true (g), x_mean (g), x_std (g), ...: x_true, x_mean and x_std were taken as the three
    axes; with a label column of signed values (+X UP) the file was 'mostly not sensor data'."""
    path, means = L.pose_statistics(tmp_path, labels=labels)
    r = trical.read_readings(path, sensor="accel")
    assert r.names == ("x_mean (g)", "y_mean (g)", "z_mean (g)") and r.columns.chosen_by == "names"
    np.testing.assert_array_equal(r.data, means)
    res = run_trical("calibrate", path, "--sensor", "accel", "--units", "g", "--model", "diagonal",
                     "--output", tmp_path / "p.json")
    assert res.returncode == 0, res.stderr
    assert "columns x_mean (g) (#%d), y_mean (g) (#%d), z_mean (g) (#%d)" % r.indices in res.stdout
    cal = trical.Calibration.load(tmp_path / "p.json")
    # 12 means with 0.0005 g of noise: one standard error of the offset is 0.0002 g; 0.002 g is
    # about 10 of them (x_true, x_mean, x_std as the axes are off by a whole g)
    np.testing.assert_allclose(cal.offset, L.POSE_OFFSET, atol=2e-3)


def test_signed_label_words_in_whitespace_rows(tmp_path):
    path, means = L.labelled_poses_whitespace(tmp_path)
    r = trical.read_readings(path, sensor="accel")
    assert r.table.ncols == 4 and r.skipped == 0
    np.testing.assert_array_equal(r.data, means)


def test_axes_in_xyz_order_by_their_names(tmp_path):
    """time,seconds_elapsed,z,y,x was used in file order: the JSON's x offset was the sensor's
    z. Now x, y, z by name, the mapping in the JSON and the C header, and apply uses it."""
    path, mag = L.phone_log(tmp_path)
    r = trical.read_readings(path, sensor="mag")
    assert r.indices == (4, 3, 2) and r.names == ("x", "y", "z")
    np.testing.assert_array_equal(r.data, np.round(mag, 4))
    params, header = tmp_path / "p.json", tmp_path / "p.h"
    res = run_trical("calibrate", path, "--sensor", "mag", "--output", params, "--header", header)
    assert res.returncode == 0, res.stderr
    assert "columns x (#4), y (#3), z (#2), put in x, y, z order by their names" in res.stdout
    cal = trical.Calibration.load(params)
    # noise 0.3 % of the field (0.14 uT) over 1500 readings: one standard error of the offset
    # is about 0.007 uT; 0.05 uT is 7 of them (the axes swapped would be off by 20 uT)
    np.testing.assert_allclose(cal.offset, [12.5, -31.0, 7.25], atol=0.05)
    d = json.loads(params.read_text())
    assert d["input"] == {"columns": [{"axis": "x", "index": 4, "name": "x"}, {"axis": "y", "index": 3, "name": "y"},
                                      {"axis": "z", "index": 2, "name": "z"}], "chosen_by": "names"}
    text = header.read_text()
    assert "raw[0] = x: column x #4, raw[1] = y: column y #3, raw[2] = z: column z #2 of the log" in text
    assert "not the file's order" in text
    res = run_trical("apply", params, path)
    assert res.returncode == 0, res.stderr
    out = np.loadtxt(res.stdout.splitlines()[2:], delimiter=",")
    np.testing.assert_array_equal(out, cal.apply(r.data))
    assert "columns x (#4), y (#3), z (#2) as x, y, z" in res.stdout.splitlines()[0]


def test_apply_says_why_it_cannot_use_the_calibrations_columns(tmp_path):
    path, mag = L.phone_log(tmp_path)
    params = tmp_path / "p.json"
    assert run_trical("calibrate", path, "--sensor", "mag", "--output", params).returncode == 0
    other = tmp_path / "other.csv"
    np.savetxt(other, mag, delimiter=",", header="mx,my,mz", comments="")
    one_line_error(run_trical("apply", params, other), 2, "no column named 'x'", "calibrated from x, y, z",
                   "give --columns")
    assert run_trical("apply", params, other, "--columns", "mx,my,mz").returncode == 0
    bare = tmp_path / "bare.csv"
    np.savetxt(bare, mag, delimiter=",")
    one_line_error(run_trical("apply", params, bare), 2, "has no header row", "give --columns")
    # a calibration of a headerless file: its indices
    six = L.serial_print(tmp_path)
    assert run_trical("calibrate", six, "--sensor", "mag", "--columns", "3,4,5", "--output", params).returncode == 0
    assert json.loads(params.read_text())["input"]["columns"][0] == {"axis": "x", "index": 3, "name": None}
    res = run_trical("apply", params, six)
    assert res.returncode == 0, res.stderr
    np.testing.assert_array_equal(np.loadtxt(res.stdout.splitlines()[2:], delimiter=","),
                                  trical.Calibration.load(params).apply(L.mag_and_accel(600)[1]))


def test_the_input_mapping_is_validated_on_load(tmp_path):
    path, _ = L.phone_log(tmp_path)
    params = tmp_path / "p.json"
    assert run_trical("calibrate", path, "--sensor", "mag", "--output", params).returncode == 0
    d = json.loads(params.read_text())
    d["input"]["columns"][1]["axis"] = "z"
    with pytest.raises(ValueError, match="'input' column y"):
        trical.Calibration.from_dict(d)
    d["input"] = {"columns": [], "chosen_by": "names"}
    with pytest.raises(ValueError, match="'input' must be"):
        trical.Calibration.from_dict(d)
    del d["input"]  # the key is optional: no mapping
    assert trical.Calibration.from_dict(d).input_columns is None


# ---------------------------------------------------------------------------- time

def test_nanosecond_stamps_give_the_rate(tmp_path):
    """Phone stamps in ns since the epoch gave 0.1 Hz and still intervals of 2 readings."""
    path, _ = L.phone_log(tmp_path)
    r = trical.read_readings(path, sensor="mag")
    assert r.timing.unit == "ns" and r.timing.unit_from == "epoch"
    assert r.rate == pytest.approx(100.0, rel=0.01) and not r.warnings
    np.testing.assert_allclose(r.time[-1], r.table.values[-1, 1], atol=1e-6)  # seconds_elapsed
    res = run_trical("poses", path, "--sensor", "mag")
    assert res.returncode == 0 and "blocks of 50 readings" in res.stdout, res.stdout
    assert "rate 100.1 Hz from time column time (ns since the epoch" in res.stdout


def test_uneven_stamps_give_the_rate_the_readings_came_at(tmp_path):
    """Readings stamped in bursts (3 ms apart, 4 per 52 ms): the median step gave 333 Hz."""
    path = L.bursty_serial_log(tmp_path)
    r = trical.read_readings(path, sensor="accel")
    assert r.rate == pytest.approx(77.0, rel=0.01)
    assert r.timing.uneven and "unevenly spaced" in r.warnings[0]
    res = run_trical("poses", path)
    assert res.returncode == 0 and "76.92 Hz, blocks of 38 readings" in res.stdout
    assert any("unevenly spaced" in w and "--rate overrides it" in w for w in warnings_of(res))
    res = run_trical("poses", path, "--rate", "80")
    assert "rate 80 Hz from --rate; the file's 76.92 Hz from time column ms" in res.stdout
    assert warnings_of(res) == []


def test_a_rate_outside_what_sensors_log_is_warned(tmp_path):
    path = L.microsecond_log(tmp_path)  # named time_ms, counting microseconds
    res = run_trical("calibrate", path, "--sensor", "accel")
    assert res.returncode == 0, res.stderr
    assert "rate 0.1 Hz from time column time_ms (ms" in res.stdout
    assert any("outside what sensors log (0.5 Hz-10 kHz)" in w for w in warnings_of(res))
    path = L.microsecond_log(tmp_path, name="t.csv", header="t")  # unnamed unit: by its steps
    assert trical.read_readings(path).rate == pytest.approx(100.0)


# ---------------------------------------------------------------------------- formats

@pytest.mark.parametrize("ros2", [False, True])
def test_rostopic_echo_records(tmp_path, ros2):
    path, tesla = L.rostopic_echo_mag(tmp_path, ros2=ros2)
    r = trical.read_readings(path, sensor="mag")
    assert r.names == ("magnetic_field.x", "magnetic_field.y", "magnetic_field.z")
    np.testing.assert_array_equal(r.data, tesla)
    assert r.rate == pytest.approx(50.0) and r.table.records == "ROS echo"
    assert r.line_numbers[0] == 2 and r.skipped == 0
    res = run_trical("calibrate", path, "--sensor", "mag")
    assert res.returncode == 0, res.stderr
    assert "400 records (ROS echo)" in res.stdout


def test_ros2_imu_echo(tmp_path):
    path, acc = L.ros2_echo_imu(tmp_path)
    r = trical.read_readings(path, sensor="accel")
    assert r.names == ("linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z")
    np.testing.assert_array_equal(r.data, acc)
    assert r.gyro_indices is not None and [r.table.names[j] for j in r.gyro_indices] == [
        "angular_velocity.x", "angular_velocity.y", "angular_velocity.z"]
    assert r.rate == pytest.approx(100.0)


def test_motioncal_calibration_lines_are_skipped_by_name(tmp_path):
    """Cal2: lines (nine numbers, as many as a Raw: line) were read as readings: 1515 of 1500."""
    path, mag = L.motioncal_print(tmp_path)
    r = trical.read_readings(path, sensor="mag")
    np.testing.assert_array_equal(r.data, mag)
    assert r.table.labels == {"Cal1": 15, "Cal2": 15}
    res = run_trical("calibrate", path, "--sensor", "mag")
    assert res.returncode == 0 and "1500 readings" in res.stdout
    assert "skipped 30 non-data lines (15 Cal1:, 15 Cal2: lines;" in res.stdout


def test_a_capture_log_with_binary_bytes_is_read(tmp_path):
    """NUL and 0xFF bytes at connect and once in the middle made the whole log 'not a text file'."""
    path = L.capture_log_with_binary(tmp_path)
    res = run_trical("calibrate", path, "--sensor", "mag")
    assert res.returncode == 0, res.stderr
    assert "799 readings" in res.stdout and "3 damaged lines skipped (binary bytes: lines 1, 2, 404)" in res.stdout
    _, mag = L.mag_and_accel(800, seed=13)
    np.testing.assert_array_equal(trical.read_readings(path).data, np.delete(mag, 400, axis=0))
    # binary as a real share of the file is refused all the same
    (tmp_path / "b.bin").write_bytes(np.random.default_rng(0).bytes(5000))
    one_line_error(run_trical("calibrate", tmp_path / "b.bin", "--sensor", "mag"), 2, "not a text file")


@pytest.mark.parametrize("thousands", [False, True])
def test_european_csv(tmp_path, thousands):
    """'1,25;-3,5' (a European spreadsheet's CSV) was read as six columns and refused."""
    path, acc = L.european_csv(tmp_path, thousands=thousands)
    r = trical.read_readings(path, sensor="accel")
    assert r.table.decimal == "," and r.names == ("ax", "ay", "az")
    np.testing.assert_array_equal(r.data, acc)
    res = run_trical("calibrate", path, "--sensor", "accel")
    assert res.returncode == 0 and "decimal comma" in res.stdout, res.stderr


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-be"])
def test_a_utf16_capture_reads_as_its_utf8(tmp_path, encoding):
    """PowerShell's `>` writes UTF-16 with a byte-order mark; the first 64 KiB's binary guard refused
    it as 'not a text file' (its ASCII's every other byte is 0) before the UTF-16 was decoded."""
    path, acc = L.european_csv(tmp_path, n=3000)  # more than 64 KiB as UTF-16
    text = Path(path).read_text()
    wide = tmp_path / "wide.csv"
    wide.write_bytes(("\ufeff" if encoding == "utf-16-be" else "").encode(encoding) + text.replace("\n", "\r\n").encode(encoding))
    assert wide.read_bytes()[:2] in (b"\xff\xfe", b"\xfe\xff") and wide.stat().st_size > 65536
    np.testing.assert_array_equal(trical.read_readings(str(wide), sensor="accel").data, acc)
    res = run_trical("calibrate", wide, "--sensor", "accel")
    assert res.returncode == 0 and "3000 rows; decimal comma" in res.stdout, res.stderr
    # a character of two UTF-16 units cut in two by the first 64 KiB the binary guard judges
    cut = tmp_path / "cut.csv"
    cut.write_bytes("\ufeff#{}\U0001F600\n{}".format("x" * 32765, text).encode("utf-16-le"))
    assert cut.read_bytes()[65534:65538].decode("utf-16-le") == "\U0001F600"
    np.testing.assert_array_equal(trical.read_readings(str(cut), sensor="accel").data, acc)
    # UTF-16 that is not text (noise after 0xFF 0xFE) is still binary, refused from its first 64 KiB
    (tmp_path / "noise.bin").write_bytes(b"\xff\xfe" + np.random.default_rng(1).bytes(5000))
    one_line_error(run_trical("calibrate", tmp_path / "noise.bin", "--sensor", "mag"), 2, "not a text file")


def test_european_csv_with_a_dot_is_refused_with_the_cause(tmp_path):
    path = tmp_path / "mixed.csv"
    path.write_text("ax;ay;az\n" + "".join(f"{i},5;-2,25;9,75\n" for i in range(20)) + "1.5,25;2,5;3,5\n")
    with pytest.raises(InputFileError, match=r"line 22: '1.5,25' has a '.' in a file whose decimal point is ','"):
        read_table(str(path))


def test_thousands_separators_are_refused_with_the_cause(tmp_path):
    path, _ = L.us_thousands_csv(tmp_path)
    one_line_error(run_trical("calibrate", path, "--sensor", "accel"), 2,
                   "the numbers have thousands separators", "',' also separates the fields")
    one_line_error(run_trical("calibrate", L.us_thousands_whitespace(tmp_path), "--sensor", "accel"), 2,
                   "the numbers have thousands separators")


def test_a_line_too_long_is_skipped(tmp_path):
    """A 60 MB line without a line break took 30 s: a line longer than MAX_LINE_BYTES is a
    damaged line (time linear in the input), and the readings after it are read."""
    _, mag = L.mag_and_accel(300)
    path = tmp_path / "long.csv"
    path.write_bytes(b"1,2,3," * (MAX_LINE_BYTES // 2) + b"\n" + b"\n".join(L.csv_lines(mag)) + b"\n")
    r = trical.read_readings(str(path))
    np.testing.assert_array_equal(r.data, mag)
    assert r.table.garbled == {1: f"longer than {MAX_LINE_BYTES} bytes"}
    (tmp_path / "one.csv").write_bytes(b"1,2,3," * (MAX_LINE_BYTES // 2))
    with pytest.raises(InputFileError, match="every line is damaged"):
        read_table(str(tmp_path / "one.csv"))


# ---------------------------------------------------------------------------- live capture

def test_capture_learns_from_the_data_not_its_damaged_first_line():
    """A damaged first data line made every good line after it 'not data' (19 of 3000 read)."""
    _, mag = L.mag_and_accel(3000)
    lines = L.csv_lines(mag)
    lines[1] = b"12,oops,-3"
    reader = LineReader(sensor="mag")
    got = np.vstack([reader.feed(line) for line in lines] + [reader.finish()])
    np.testing.assert_array_equal(got, mag[1:])
    assert reader.damaged == 1 and reader.skipped == 0


@pytest.mark.parametrize("end", [b"\r", b"\r\n", b"\n"])
def test_capture_reads_every_line_end(end):
    """CR-only line ends were an IndexError; a CR LF cut between two chunks is one line end."""
    _, mag = L.mag_and_accel(500)
    data = end.join(L.csv_lines(mag)) + end
    cap = Capture("mag")
    for k in range(0, len(data), 333):  # chunks that cut lines (and CR LF pairs) anywhere
        cap.feed(data[k:k + 333])
    cap.finish()
    assert cap.stream.seen == 500 and cap.reader.readings == 500
    assert cap.reader.lines == 501 and cap.reader.damaged == 0 and cap.reader.skipped == 0


def test_capture_keeps_a_bounded_line():
    """A line that never ends is held up to MAX_LINE_BYTES and counted damaged."""
    _, mag = L.mag_and_accel(100)
    reader = LineReader(sensor="mag")
    chunk = b"1,2,3," * 100_000
    for _ in range(20):  # 12 MB without a line end
        reader.feed_bytes(chunk)
        assert len(reader._partial) <= MAX_LINE_BYTES
    y = reader.feed_bytes(b"\n" + b"\n".join(L.csv_lines(mag)) + b"\n")
    y = np.vstack([y, reader.finish()])
    np.testing.assert_array_equal(y, mag)
    assert reader.damaged == 1


def test_capture_of_a_headerless_six_column_print_asks(tmp_path):
    path = L.serial_print(tmp_path)
    log = tmp_path / "cap.log"
    with open(path, "rb") as fh:
        res = subprocess.run([sys.executable, "-m", "trical", "capture", "--port", "-", "--sensor", "mag",
                              "--log", str(log)], stdin=fh, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    assert "which are the magnetometer's x, y, z?" in res.stderr and f"the log {log} holds every line" in res.stderr


# ---------------------------------------------------------------------------- units

def test_units_and_input_unit_must_agree(tmp_path):
    path = L.raw_counts_csv(tmp_path)
    one_line_error(run_trical("calibrate", path, "--sensor", "mag", "--units", "uT", "--input-unit", "mG"), 2,
                   "units 'uT', input unit 'mG'")
    assert run_trical("calibrate", path, "--sensor", "mag", "--units", "uT", "--input-unit", "uT").returncode == 0
    with pytest.raises(ValueError, match="given twice"):
        trical.calibrate(trical.read_readings(path).data, sensor="mag", units="uT", input_unit="mG")


def test_a_field_the_unit_contradicts_is_not_exported(tmp_path):
    """--input-unit uT on raw counts gave 'good' and COMPASS_OFS_X -61941 with exit 0."""
    path = L.raw_counts_csv(tmp_path)
    params = tmp_path / "p.json"
    res = run_trical("calibrate", path, "--sensor", "mag", "--input-unit", "uT", "--output", params)
    assert res.returncode == 0 and "verdict: USABLE" in res.stdout and "field_implausible" in res.stdout
    for fmt in ("ardupilot", "px4"):
        out = tmp_path / f"p.{fmt}"
        one_line_error(run_trical("export", params, "--format", fmt, "--output", out), 3,
                       "the fitted field is 1175 uT", "the readings are not in uT")
        assert not out.exists()
    assert run_trical("export", params, "--format", "c").returncode == 0  # no unit applied there


# ---------------------------------------------------------------------------- start-up

def test_calibrate_imports_neither_matplotlib_nor_pyserial():
    code = "import sys, trical.cli; print(sorted(m for m in ('matplotlib', 'serial') if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
