"""Reading sensor logs (trical.io): the formats of the real files, and every error message."""

import io
import sys

import numpy as np
import pytest

from trical.columns import ColumnQuestion, parse_columns
from trical.io import read_readings
from trical.table import InputFileError, read_table


def write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def rows(n, fmt="{},{},{}", start=0):
    return "".join(fmt.format(i + 0.5, -i, 2 * i) + "\n" for i in range(start, start + n))


# ---------------------------------------------------------------------------- formats

def test_plain_csv_with_header(tmp_path):
    s = read_readings(write(tmp_path, "ax,ay,az\n" + rows(5)))
    assert s.names == ("ax", "ay", "az")
    assert s.indices == (0, 1, 2)
    np.testing.assert_array_equal(s.data[1], [1.5, -1, 2])
    assert s.line_numbers.tolist() == [2, 3, 4, 5, 6]


def test_preamble_lines_are_skipped(tmp_path):
    # the shape of suarez_mpu6050_multipos: 2-field metadata, then a 6-field header
    text = "Fs,100\nLogging Type,0\nInitialization time,36.5\nWaiting time,3\nax,ay,az,gx,gy,gz\n"
    text += rows(4, "{},{},{},1,2,3")
    t = read_table(write(tmp_path, text))
    assert t.names == ["ax", "ay", "az", "gx", "gy", "gz"]
    assert t.skipped == [1, 2, 3, 4]
    s = read_readings(write(tmp_path, text), "gx,gy,gz")
    np.testing.assert_array_equal(s.data, np.tile([1.0, 2, 3], (4, 1)))
    assert s.line_numbers[0] == 6


def test_preamble_with_the_data_field_count(tmp_path):
    # a 3-field preamble line before a 3-column header: still preamble
    text = "Fs,50.00,Hz\nmx,my,mz\n" + rows(6)
    s = read_readings(write(tmp_path, text))
    assert s.names == ("mx", "my", "mz")
    assert s.data.shape == (6, 3)


def test_comments_and_blank_lines(tmp_path):
    text = "# recorded 2024-01-01\n\nx y z\n# a comment inside\n" + rows(3, "{} {} {}") + "\n\n"
    s = read_readings(write(tmp_path, text))
    assert s.names == ("x", "y", "z")
    assert s.data.shape == (3, 3)
    assert s.table.delimiter is None


def test_whitespace_and_tabs(tmp_path):
    s = read_readings(write(tmp_path, rows(4, "  {}\t {}   {}  ")))
    assert s.data.shape == (4, 3)
    s = read_readings(write(tmp_path, "a\tb\tc\n" + rows(4, "{}\t{}\t{}")))
    assert s.names == ("a", "b", "c")


def test_semicolons_and_trailing_separator(tmp_path):
    s = read_readings(write(tmp_path, "a;b;c;\n" + rows(3, "{};{};{};")))
    assert s.names == ("a", "b", "c") and s.data.shape == (3, 3)


def test_no_header_names_are_indices(tmp_path):
    s = read_readings(write(tmp_path, rows(5, "{},{},{},7")), "1,2,3")
    assert s.table.names is None
    assert s.names == ("1", "2", "3")
    np.testing.assert_array_equal(s.data[:, 2], 7.0)


def test_label_column_is_ignored(tmp_path):
    # imucal's shape: a text label first, then a counter, then the axes
    text = "part,samples,acc_x,acc_y,acc_z\n"
    text += "".join(f"x_p,{i},{i}.5,-{i},{2 * i}\n" for i in range(6))
    t = read_table(write(tmp_path, text))
    assert t.numeric == [1, 2, 3, 4]
    s = read_readings(write(tmp_path, text))  # default: the first three numeric columns that
    assert s.names == ("acc_x", "acc_y", "acc_z")  # are not a counter (named "samples")
    s = read_readings(write(tmp_path, text), "acc_x,acc_y,acc_z")
    assert s.indices == (2, 3, 4)


def test_columns_by_name_case_insensitive_and_by_index(tmp_path):
    path = write(tmp_path, "Ax,Ay,Az,Mx,My,Mz\n" + rows(3, "{},{},{},4,5,6"))
    assert read_readings(path, "mx,my,mz").indices == (3, 4, 5)
    assert read_readings(path, "3,4,5").indices == (3, 4, 5)
    assert read_readings(path, ["Mz", 0, "1"]).indices == (5, 0, 1)  # any order, mixed


def test_stdin(monkeypatch):
    data = ("mx,my,mz\n" + rows(4)).encode()
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data)))
    s = read_readings("-")
    assert s.source == "<stdin>" and s.data.shape == (4, 3)


def test_utf8_bom_and_crlf(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbfx,y,z\r\n1,2,3\r\n4,5,6\r\n")
    s = read_readings(str(path))
    assert s.names == ("x", "y", "z") and s.data.tolist() == [[1, 2, 3], [4, 5, 6]]


def test_scientific_notation(tmp_path):
    s = read_readings(write(tmp_path, "-5.2e-01,2.6E+00,9.78e0\n1e3,-2e-3,+4\n"))
    np.testing.assert_array_equal(s.data, [[-0.52, 2.6, 9.78], [1000, -0.002, 4]])


# ---------------------------------------------------------------------------- errors

def message(excinfo):
    text = str(excinfo.value)
    assert "\n" not in text
    return text


def test_missing_file(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(str(tmp_path / "nope.csv"))
    assert "no such file" in message(e) and "nope.csv" in message(e)


def test_directory(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(str(tmp_path))
    assert "directory" in message(e)


@pytest.mark.parametrize("text", ["", "\n\n  \n", "# only a comment\n"])
def test_empty(tmp_path, text):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, text))
    assert "empty" in message(e)


def test_header_only(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, "mx,my,mz\n"))
    assert "no numeric data rows" in message(e)


def test_binary(tmp_path):
    path = tmp_path / "b.bin"
    path.write_bytes(bytes(range(256)))
    with pytest.raises(InputFileError) as e:
        read_readings(str(path))
    assert "not a text file" in message(e)


def test_two_columns(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, "a,b\n1,2\n3,4\n"))
    assert "2 numeric columns (a, b); 3 are needed" in message(e)


def test_two_numeric_columns_and_a_label(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, "name,a,b\nx,1,2\ny,3,4\n"))
    assert "2 numeric columns (a, b)" in message(e)


def test_unknown_column_lists_the_available_ones(tmp_path):
    path = write(tmp_path, "ax,ay,az,gx\n" + rows(3, "{},{},{},0"))
    with pytest.raises(InputFileError) as e:
        read_readings(path, "mx,my,mz")
    assert "no column named 'mx'; available: ax, ay, az, gx" in message(e)


def test_unknown_column_without_header(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, rows(3)), "x,y,z")
    assert "no header row" in message(e) and "0-2" in message(e)


def test_index_out_of_range(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, rows(3)), "0,1,7")
    assert "column index 7 is out of range" in message(e) and "3 columns" in message(e)


@pytest.mark.parametrize("spec", ["a,b", "a,b,c,d", "a,,c", ""])
def test_columns_needs_three(spec):
    with pytest.raises(InputFileError) as e:
        parse_columns(spec)
    assert "exactly three" in message(e)


def test_same_column_twice(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, "a,b,c\n" + rows(3)), "a,b,a")
    assert "same column twice" in message(e)


def test_text_where_a_number_should_be(tmp_path):
    text = "mx,my,mz\n" + rows(10) + "1.0,oops,3\n" + rows(10)
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, text))
    assert "line 12: 'oops' is not a number (column my)" in message(e)


def test_damaged_first_row_is_not_taken_for_a_header(tmp_path):
    text = "x,y,z\nabc,2,3\n" + rows(3)
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, text))
    assert "line 2: 'abc' is not a number (column x)" in message(e)


def test_empty_field(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, "a,b,c\n1,2,3\n4,,6\n7,8,9\n"))
    assert "line 3: empty field (column b)" in message(e)


def test_a_line_cut_short_is_skipped_and_reported(tmp_path):
    """A serial capture whose cable was pulled mid-line, or whose buffer overran once."""
    s = read_readings(write(tmp_path, "a,b,c\n" + rows(5) + "1,2"))  # the last line, no newline
    assert s.data.shape == (5, 3) and s.table.cut == [7] and 7 in s.table.skipped
    assert "1 of them data rows cut short (line 7)" in s.describe_reading()
    text = "a,b,c\n" + rows(150) + "1,2\n" + rows(100) + "4,5,6,7\n" + rows(50)
    s = read_readings(write(tmp_path, text))
    assert s.data.shape == (300, 3) and s.table.cut == [152, 253]


def test_many_lines_cut_short_are_an_error(tmp_path):
    """More than 1 % of the data rows: damage, not a pulled cable."""
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, "a,b,c\n" + rows(5) + "1,2\n" + rows(2) + "3\n"))
    assert "line 7: 2 fields where the data rows have 3" in message(e) and "2 such lines" in message(e)
    with pytest.raises(InputFileError):
        read_readings(write(tmp_path, "a,b,c\n" + "".join(rows(50) + "1,2\n" for _ in range(4))))


@pytest.mark.parametrize("bad", ["nan", "NaN", "inf", "-Infinity"])
def test_nonfinite(tmp_path, bad):
    text = "a,b,c\n" + rows(4) + f"1,{bad},3\n" + rows(4)
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, text))
    assert f"line 6: {bad} in column b" in message(e) and "finite" in message(e)


def test_nonfinite_in_an_unused_column_is_fine(tmp_path):
    s = read_readings(write(tmp_path, "a,b,c,d\n1,2,3,nan\n4,5,6,7\n"), "a,b,c")
    assert s.data.shape == (2, 3)


def test_first_error_in_file_order(tmp_path):
    # the error reported is the earliest line, whichever column it is in
    text = "a,b,c\n" + rows(3) + "1,2,x\n" + "y,2,3\n"
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, text))
    assert "line 5:" in message(e)


# ---------------------------------------------------------------------------- real logs

from trical.columns import sensor_columns  # noqa: E402

import trical  # noqa: E402


def pio_capture(poses=20, rows_per_pose=6, crlf=False, bom=False):
    """A PlatformIO serial-monitor capture: the monitor's banner, a sketch's banner, then per
    pose a prompt, a blank line and a block of whitespace-separated readings. Returns
    (text, data, data line numbers, non-data non-blank line numbers)."""
    lines = ["--- Terminal on /dev/ttyUSB0 | 115200 8-N-1",
             "--- Available filters and text transformations: colorize, debug, default, direct",
             "--- More details at https://bit.ly/pio-monitor-filters",
             "--- Quit: Ctrl+C | Menu: Ctrl+T | Help: Ctrl+T followed by Ctrl+H",
             "",
             "MPU6050 found at 0x68, range +-2 g",
             "Accelerometer calibration: 20 poses"]
    data, data_lines, other = [], [], [1, 2, 3, 4, 6, 7]
    rng = np.random.default_rng(0)
    for p in range(poses):
        lines.append(f">>> Pose {p + 1}/{poses}: Type key when ready...")
        other.append(len(lines))
        lines.append("")
        d = rng.normal(size=3)
        d = np.round(16384 * d / np.linalg.norm(d))
        for _ in range(rows_per_pose):
            y = d + rng.integers(-60, 60, size=3)
            lines.append(f"{int(y[0])}\t{int(y[1])}\t{int(y[2])}")
            data.append(y)
            data_lines.append(len(lines))
        lines.append("----")
        other.append(len(lines))
    nl = "\r\n" if crlf else "\n"
    text = nl.join(lines) + nl
    return ("\ufeff" if bom else "") + text, np.array(data), data_lines, other


def test_serial_monitor_capture(tmp_path):
    # the prompts between the blocks used to stop the reader at the first one
    text, data, data_lines, other = pio_capture()
    r = trical.read_readings(write(tmp_path, text))
    np.testing.assert_array_equal(r.data, data)
    assert r.line_numbers.tolist() == data_lines
    assert r.table.skipped == other and r.skipped == len(other)
    assert r.table.skipped_summary().startswith(f"skipped {len(other)} non-data lines (lines 1, 2, 3")
    assert f"skipped {len(other)} non-data lines" in r.describe_reading()


def test_serial_monitor_capture_bom_crlf(tmp_path):
    text, data, data_lines, other = pio_capture(crlf=True, bom=True)
    path = tmp_path / "capture.txt"
    path.write_bytes(text.encode("utf-8"))
    r = trical.read_readings(str(path))
    np.testing.assert_array_equal(r.data, data)
    assert r.line_numbers.tolist() == data_lines and r.table.skipped == other


def test_python_tuple_rows(tmp_path):
    # print((accel, mag)) in a Python logger: rows of two tuples, six numbers, not "2 numeric columns"
    rows_ = [((i, -i, 2 * i + 0.5), (100 + i, -200, 300.25)) for i in range(6)]
    path = write(tmp_path, "# accel then mag\n" + "".join(f"{r}\n" for r in rows_))
    t = read_table(path)
    assert t.layout == "tuple" and t.ncols == 6 and t.names is None
    with pytest.raises(ColumnQuestion):  # two triples, nothing names them: which?
        trical.read_readings(path)
    r = trical.read_readings(path, "0,1,2")
    np.testing.assert_array_equal(r.data, [a for a, _ in rows_])
    m = trical.read_readings(path, "3,4,5")
    np.testing.assert_array_equal(m.data, [b for _, b in rows_])


@pytest.mark.parametrize("fmt", ["[{}, {}, {}]", "[ {}  {}  {}]", "({};{};{})", "{{x: {}, y: {}, z: {}}}"])
def test_bracket_rows(tmp_path, fmt):
    vals = [(i + 0.5, -i, 1e-3 * i) for i in range(7)]
    r = trical.read_readings(write(tmp_path, "".join(fmt.format(*v) + "\n" for v in vals)))
    np.testing.assert_array_equal(r.data, vals)


@pytest.mark.parametrize("fmt, names", [
    ("Mx {} My {} Mz {}", ("Mx", "My", "Mz")),
    ("mag_x={}, mag_y={}, mag_z={}", ("mag_x", "mag_y", "mag_z")),
    ("X: {}  Y: {}  Z: {}", ("X", "Y", "Z")),
])
def test_key_value_rows(tmp_path, fmt, names):
    vals = [(144 + i, -270 - i, 415.5) for i in range(8)]
    text = "Magnetometer ready\n" + "".join(fmt.format(*v) + "\n" for v in vals)
    r = trical.read_readings(write(tmp_path, text), sensor="mag")
    assert r.table.layout == "key-value"
    assert r.names == names
    np.testing.assert_array_equal(r.data, vals)
    assert r.skipped == 1


def test_key_value_with_exponents(tmp_path):
    # the "e" of 1e-3 is not a key
    r = trical.read_readings(write(tmp_path, "".join(f"ax {i}e-3 ay 2.5E+1 az -1e0\n" for i in range(5))))
    assert r.names == ("ax", "ay", "az") and r.data[2].tolist() == [2e-3, 25.0, -1.0]


def test_mostly_not_data_is_refused(tmp_path):
    text = "Welcome to the logger\nPress a key\n1,2,3\nThe sensor is warming up\nPlease wait\nok\n"
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, text))
    assert "mostly not sensor data: 1 of 6 lines are data rows like line 3" in message(e)
    assert "line 4 is not: 'The sensor is warming up'" in message(e)


def test_short_line_before_the_data_is_preamble(tmp_path):
    # a capture that starts mid-line: the first, partial row is skipped, not an error
    s = read_readings(write(tmp_path, "23,-10\n" + rows(5)))
    assert s.data.shape == (5, 3) and s.table.skipped == [1]


@pytest.mark.parametrize("header, sensor, expected", [
    ("acc_x [m/s^2],acc_y [m/s^2],acc_z [m/s^2],mag_x [uT],mag_y [uT],mag_z [uT]", "mag", (3, 4, 5)),
    ("acc_x [m/s^2],acc_y [m/s^2],acc_z [m/s^2],mag_x [uT],mag_y [uT],mag_z [uT]", "accel", (0, 1, 2)),
    ("MagX,MagY,MagZ,AccX,AccY,AccZ", "accel", (3, 4, 5)),
    ("t,ax,ay,az,gx,gy,gz,mx,my,mz", "mag", (7, 8, 9)),
    ("time,accelerometer_x,accelerometer_y,accelerometer_z", "accel", (1, 2, 3)),
])
def test_sensor_columns_by_name(tmp_path, header, sensor, expected):
    n = len(header.split(","))
    text = header + "\n" + "".join(",".join(str(i + j) for j in range(n)) + "\n" for i in range(5))
    r = trical.read_readings(write(tmp_path, text), sensor=sensor)
    assert r.indices == expected


def test_sensor_columns_need_all_three_once():
    assert sensor_columns(["ax", "ay"], "accel") is None
    assert sensor_columns(["ax", "ay", "az", "ax"], "accel") is None  # x twice
    assert sensor_columns(["ax", "ay", "az", "acc_x"], "accel") == [0, 1, 2]  # acc_x alone is no triple
    assert sensor_columns(["gyr_x", "gyr_y", "gyr_z"], "gyro") == [0, 1, 2]
    assert sensor_columns(None, "mag") is None


def test_gyro_columns_come_with_the_accelerometer(tmp_path):
    text = "ax,ay,az,gx,gy,gz\n" + rows(6, "{},{},{},1,2,3")
    r = trical.read_readings(write(tmp_path, text), sensor="accel")
    assert r.gyro_indices == (3, 4, 5)
    np.testing.assert_array_equal(r.gyro, np.tile([1.0, 2, 3], (6, 1)))
    assert trical.read_readings(write(tmp_path, text)).gyro is None  # only with sensor="accel"


@pytest.mark.parametrize("name, step, rate", [
    ("t [s]", 0.01, 100.0), ("time_ms", 5, 200.0), ("micros", 1000, 1000.0),
    ("timestamp", 20, 50.0),  # no unit in the name: steps of 20 are milliseconds
    ("time", 0.004, 250.0),   # steps below 0.5: seconds
])
def test_time_column(tmp_path, name, step, rate):
    text = f"{name},ax,ay,az\n" + "".join(f"{1000 + step * i},{i},{-i},{i * i}\n" for i in range(10))
    r = trical.read_readings(write(tmp_path, text))
    assert r.names == ("ax", "ay", "az")  # the time column is not a default axis
    assert r.time_index == 0 and r.rate == pytest.approx(rate)
    np.testing.assert_allclose(r.time, np.arange(10) / rate, atol=1e-9)
    assert f"rate {rate:.4g} Hz from time column {name} (" in r.describe_reading()


def test_four_or_five_unnamed_columns_are_named_in_the_summary(tmp_path):
    r = trical.read_readings(write(tmp_path, rows(5, "{},{},{},1,2")))
    assert r.indices == (0, 1, 2)
    assert "of 5 numeric columns" in r.describe_columns() and "--columns" in r.describe_columns()


def test_a_failure_names_the_columns_used(tmp_path):
    # the columns given are the accelerometer's (one pose), which cannot give a magnetometer
    # calibration: the message says which columns were used
    from conftest import run_trical, synthetic

    mag, _, _ = synthetic(n=300, sensor="mag", sigma=0.002, seed=3)
    rng = np.random.default_rng(2)
    acc = np.array([0.0, 0.0, 16384.0]) + rng.normal(size=(300, 3))
    gyr = rng.normal(size=(300, 3))
    path = tmp_path / "nine.csv"
    np.savetxt(path, np.column_stack([acc, gyr, mag]), delimiter=",")
    res = run_trical("calibrate", path, "--sensor", "mag", "--columns", "0,1,2")
    assert res.returncode == 3
    assert "columns used: 0, 1, 2 of the numeric columns 0, 1, 2, 3, 4, 5, 6, 7, 8" in res.stderr
    assert "--columns" in res.stderr
    res = run_trical("calibrate", path, "--sensor", "mag", "--columns", "6,7,8")
    assert res.returncode == 0, res.stderr


def test_a_token_that_only_looks_like_a_number(tmp_path):
    # 1.2.3 is one token in the shape of a number; numpy's parser stops at it and the rows are
    # read one by one to say where
    with pytest.raises(InputFileError) as e:
        read_readings(write(tmp_path, "a,b,c\n" + rows(4) + "1.2.3,4,5\n" + rows(3)))
    assert "line 6: '1.2.3' is not a number (column a)" in message(e)


def test_read_readings_is_the_public_reader():
    from trical import io as trical_io

    assert trical.read_readings is trical_io.read_readings
    assert {"read_readings", "Readings", "InputFileError", "detect_static"} <= set(trical.__all__)


@pytest.mark.parametrize("line, rate", [("Fs,100", 100.0), ("Sample rate: 204.8 Hz", 204.8),
                                        ("ODR = 50", 50.0), ("sampling_frequency 25", 25.0)])
def test_rate_from_the_preamble(tmp_path, line, rate):
    r = trical.read_readings(write(tmp_path, f"{line}\nax,ay,az\n" + rows(5)))
    assert r.rate == rate and r.timing.source == f"line 1 ({line})"
    assert f"rate {rate:.4g} Hz from line 1 ({line})" in r.describe_reading()


def test_no_rate_from_other_preamble(tmp_path):
    r = trical.read_readings(write(tmp_path, "Initialization time,36.5\nWaiting time,3\n" + rows(5)))
    assert r.rate is None


def test_line_shapes():
    # the C pass behind the reader: numbers -> 0 (signs and exponents included), words -> a,
    # numbers glued to letters -> x, blank runs -> one space, other bytes kept
    from trical import _trical

    text = b"x_a,-1.5e-3,12.5x, +.5 --\nType 1e5  key\t\t-2\n"
    shapes, numbers = _trical.scan_text(text)
    assert shapes == b"a,0,x, 0 --\na 0 a 0\n"
    assert numbers.split() == [b"-1.5e-3", b"+.5", b"1e5", b"-2"]
    assert len(numbers) == len(text)
