"""Reading sensor logs (trical.io): the formats of the real files, and every error message."""

import io
import sys

import numpy as np
import pytest

from trical.io import InputFileError, parse_columns, read_samples, read_table


def write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def rows(n, fmt="{},{},{}", start=0):
    return "".join(fmt.format(i + 0.5, -i, 2 * i) + "\n" for i in range(start, start + n))


# ---------------------------------------------------------------------------- formats

def test_plain_csv_with_header(tmp_path):
    s = read_samples(write(tmp_path, "ax,ay,az\n" + rows(5)))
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
    s = read_samples(write(tmp_path, text), "gx,gy,gz")
    np.testing.assert_array_equal(s.data, np.tile([1.0, 2, 3], (4, 1)))
    assert s.line_numbers[0] == 6


def test_preamble_with_the_data_field_count(tmp_path):
    # a 3-field preamble line before a 3-column header: still preamble
    text = "Fs,50.00,Hz\nmx,my,mz\n" + rows(6)
    s = read_samples(write(tmp_path, text))
    assert s.names == ("mx", "my", "mz")
    assert s.data.shape == (6, 3)


def test_comments_and_blank_lines(tmp_path):
    text = "# recorded 2024-01-01\n\nx y z\n# a comment inside\n" + rows(3, "{} {} {}") + "\n\n"
    s = read_samples(write(tmp_path, text))
    assert s.names == ("x", "y", "z")
    assert s.data.shape == (3, 3)
    assert s.table.delimiter is None


def test_whitespace_and_tabs(tmp_path):
    s = read_samples(write(tmp_path, rows(4, "  {}\t {}   {}  ")))
    assert s.data.shape == (4, 3)
    s = read_samples(write(tmp_path, "a\tb\tc\n" + rows(4, "{}\t{}\t{}")))
    assert s.names == ("a", "b", "c")


def test_semicolons_and_trailing_separator(tmp_path):
    s = read_samples(write(tmp_path, "a;b;c;\n" + rows(3, "{};{};{};")))
    assert s.names == ("a", "b", "c") and s.data.shape == (3, 3)


def test_no_header_names_are_indices(tmp_path):
    s = read_samples(write(tmp_path, rows(5, "{},{},{},7")), "1,2,3")
    assert s.table.names is None
    assert s.names == ("1", "2", "3")
    np.testing.assert_array_equal(s.data[:, 2], 7.0)


def test_label_column_is_ignored(tmp_path):
    # imucal's shape: a text label first, then a counter, then the axes
    text = "part,samples,acc_x,acc_y,acc_z\n"
    text += "".join(f"x_p,{i},{i}.5,-{i},{2 * i}\n" for i in range(6))
    t = read_table(write(tmp_path, text))
    assert t.numeric == [1, 2, 3, 4]
    s = read_samples(write(tmp_path, text))  # default: the first three numeric columns that
    assert s.names == ("acc_x", "acc_y", "acc_z")  # are not a counter (named "samples")
    s = read_samples(write(tmp_path, text), "acc_x,acc_y,acc_z")
    assert s.indices == (2, 3, 4)


def test_columns_by_name_case_insensitive_and_by_index(tmp_path):
    path = write(tmp_path, "Ax,Ay,Az,Mx,My,Mz\n" + rows(3, "{},{},{},4,5,6"))
    assert read_samples(path, "mx,my,mz").indices == (3, 4, 5)
    assert read_samples(path, "3,4,5").indices == (3, 4, 5)
    assert read_samples(path, ["Mz", 0, "1"]).indices == (5, 0, 1)  # any order, mixed


def test_stdin(monkeypatch):
    data = ("mx,my,mz\n" + rows(4)).encode()
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data)))
    s = read_samples("-")
    assert s.source == "<stdin>" and s.data.shape == (4, 3)


def test_utf8_bom_and_crlf(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbfx,y,z\r\n1,2,3\r\n4,5,6\r\n")
    s = read_samples(str(path))
    assert s.names == ("x", "y", "z") and s.data.tolist() == [[1, 2, 3], [4, 5, 6]]


def test_scientific_notation(tmp_path):
    s = read_samples(write(tmp_path, "-5.2e-01,2.6E+00,9.78e0\n1e3,-2e-3,+4\n"))
    np.testing.assert_array_equal(s.data, [[-0.52, 2.6, 9.78], [1000, -0.002, 4]])


# ---------------------------------------------------------------------------- errors

def message(excinfo):
    text = str(excinfo.value)
    assert "\n" not in text
    return text


def test_missing_file(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(str(tmp_path / "nope.csv"))
    assert "no such file" in message(e) and "nope.csv" in message(e)


def test_directory(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(str(tmp_path))
    assert "directory" in message(e)


@pytest.mark.parametrize("text", ["", "\n\n  \n", "# only a comment\n"])
def test_empty(tmp_path, text):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, text))
    assert "empty" in message(e)


def test_header_only(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, "mx,my,mz\n"))
    assert "no numeric data rows" in message(e)


def test_binary(tmp_path):
    path = tmp_path / "b.bin"
    path.write_bytes(bytes(range(256)))
    with pytest.raises(InputFileError) as e:
        read_samples(str(path))
    assert "not a text file" in message(e)


def test_two_columns(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, "a,b\n1,2\n3,4\n"))
    assert "2 numeric columns (a, b); 3 are needed" in message(e)


def test_two_numeric_columns_and_a_label(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, "name,a,b\nx,1,2\ny,3,4\n"))
    assert "2 numeric columns (a, b)" in message(e)


def test_unknown_column_lists_the_available_ones(tmp_path):
    path = write(tmp_path, "ax,ay,az,gx\n" + rows(3, "{},{},{},0"))
    with pytest.raises(InputFileError) as e:
        read_samples(path, "mx,my,mz")
    assert "no column named 'mx'; available: ax, ay, az, gx" in message(e)


def test_unknown_column_without_header(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, rows(3)), "x,y,z")
    assert "no header row" in message(e) and "0-2" in message(e)


def test_index_out_of_range(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, rows(3)), "0,1,7")
    assert "column index 7 is out of range" in message(e) and "3 columns" in message(e)


@pytest.mark.parametrize("spec", ["a,b", "a,b,c,d", "a,,c", ""])
def test_columns_needs_three(spec):
    with pytest.raises(InputFileError) as e:
        parse_columns(spec)
    assert "exactly three" in message(e)


def test_same_column_twice(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, "a,b,c\n" + rows(3)), "a,b,a")
    assert "same column twice" in message(e)


def test_text_where_a_number_should_be(tmp_path):
    text = "mx,my,mz\n" + rows(10) + "1.0,oops,3\n" + rows(10)
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, text))
    assert "line 12: 'oops' is not a number (column my)" in message(e)


def test_damaged_first_row_is_not_taken_for_a_header(tmp_path):
    text = "x,y,z\nabc,2,3\n" + rows(3)
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, text))
    assert "line 2: 'abc' is not a number (column x)" in message(e)


def test_empty_field(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, "a,b,c\n1,2,3\n4,,6\n7,8,9\n"))
    assert "line 3: empty field (column b)" in message(e)


def test_short_line(tmp_path):
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, "a,b,c\n" + rows(5) + "1,2\n"))
    assert "line 7: 2 fields where the data rows have 3" in message(e)


@pytest.mark.parametrize("bad", ["nan", "NaN", "inf", "-Infinity"])
def test_nonfinite(tmp_path, bad):
    text = "a,b,c\n" + rows(4) + f"1,{bad},3\n" + rows(4)
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, text))
    assert f"line 6: {bad} in column b" in message(e) and "finite" in message(e)


def test_nonfinite_in_an_unused_column_is_fine(tmp_path):
    s = read_samples(write(tmp_path, "a,b,c,d\n1,2,3,nan\n4,5,6,7\n"), "a,b,c")
    assert s.data.shape == (2, 3)


def test_first_error_in_file_order(tmp_path):
    # the error reported is the earliest line, whichever column it is in
    text = "a,b,c\n" + rows(3) + "1,2,x\n" + "y,2,3\n"
    with pytest.raises(InputFileError) as e:
        read_samples(write(tmp_path, text))
    assert "line 5:" in message(e)
