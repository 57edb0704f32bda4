"""The ``trical`` command: exit codes and their messages, output files, apply, --help.

Every test here runs the command as a user does, in a subprocess (``python -m trical``),
and checks that an error is one line on stderr with no traceback.
"""

import json
import os

import numpy as np
import pytest

import trical
from conftest import EXAMPLES_DATA, run_trical, synthetic
from trical.io import read_readings

MAG_EXAMPLE = EXAMPLES_DATA / "suarez_qmc5883l_mag" / "filtered_raw_data.csv"
ACC_EXAMPLE = EXAMPLES_DATA / "ckexplorer_acc" / "acc_log.csv"


def write_csv(path, data, header="x,y,z", fmt="%.10g"):
    lines = [header] if header else []
    lines += [",".join(fmt % v for v in row) for row in data]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def mag_csv(tmp_path):
    """400 synthetic magnetometer readings (uT, noise 0.5 %) with a header row."""
    y, _, _ = synthetic(n=400, sensor="mag", sigma=0.005, seed=3)
    return write_csv(tmp_path / "mag.csv", y, header="mx,my,mz")


def one_line_error(result, code, *needles):
    """Check the exit status and that stderr is one line holding every needle."""
    assert result.returncode == code, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    err = result.stderr.strip()
    assert err and len(err.splitlines()) == 1, result.stderr
    for needle in needles:
        assert needle in err, (needle, err)
    return err


# ---------------------------------------------------------------------------- exit 0

def test_calibrate_prints_the_summary(mag_csv, tmp_path):
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--input-unit", "uT",
                   "--output", tmp_path / "p.json")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    out = r.stdout
    for needle in ("magnetometer", f"method {trical.DEFAULT_METHOD}", "400 readings", "mag.csv", "mx (#0), my (#1), mz (#2)",
                   "offset b [uT]", "matrix M [field per uT]", "before", "after", "converged",
                   "iterations", "condition number"):
        assert needle in out, (needle, out)
    cal = trical.Calibration.load(tmp_path / "p.json")
    assert cal.sensor == "mag" and cal.method == trical.DEFAULT_METHOD and cal.input_unit == "uT"
    # the summary shows what the file holds
    assert f"{cal.offset[0]:.6g}" in out
    assert f"{100 * cal.metrics['magnitude_rms_before']:.3g} %" in out


def test_summary_with_a_field_prints_field_times_m(mag_csv):
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--field", "48",
                   "--output-unit", "uT", "--input-unit", "counts")
    assert r.returncode == 0, r.stderr
    assert "field * M [uT per counts]" in r.stdout
    assert "field = 48 uT" in r.stdout


def test_every_method_from_the_command_line(mag_csv):
    for method in trical.METHODS:
        r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--method", method)
        assert r.returncode == 0, (method, r.stderr)
        assert f"method {method}" in r.stdout


def test_canonical_upper(mag_csv, tmp_path):
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--canonical", "upper",
                   "-o", tmp_path / "u.json")
    assert r.returncode == 0, r.stderr
    cal = trical.Calibration.load(tmp_path / "u.json")
    assert cal.canonical == "upper_triangular"
    assert np.allclose(np.tril(cal.matrix, -1), 0.0)


def test_stdin(mag_csv):
    r = run_trical("calibrate", "-", "--sensor", "mag", stdin=mag_csv.read_text())
    assert r.returncode == 0, r.stderr
    assert "<stdin>" in r.stdout and "400 readings" in r.stdout


def test_json_to_stdout(mag_csv, tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", "-", cwd=work)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["format"] == "trical-calibration"
    assert "magnetometer" in r.stderr and "Traceback" not in r.stderr
    assert os.listdir(work) == []  # no file named "-"


def test_header_file(mag_csv, tmp_path):
    h = tmp_path / "mag_cal.h"
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--header", h, "--prefix", "magcal",
                   "-o", tmp_path / "p.json")
    assert r.returncode == 0, r.stderr
    text = h.read_text()
    assert "magcal_matrix" in text and "magcal_offset" in text
    cal = trical.Calibration.load(tmp_path / "p.json")
    assert text == cal.to_c_header("magcal")


def test_default_columns_skip_a_counter(tmp_path):
    y, _, _ = synthetic(n=200, sensor="accel", sigma=0.003, seed=5)
    data = np.column_stack([np.arange(len(y)), y])
    path = write_csv(tmp_path / "log.csv", data, header="samples,ax,ay,az")
    r = run_trical("calibrate", path, "--sensor", "accel", "--columns", "ax,ay,az")
    assert r.returncode == 0 and r.stderr == ""
    # named axes are found by name, a named counter is never a default column
    r = run_trical("calibrate", path, "--sensor", "accel")
    assert r.returncode == 0 and r.stderr == "" and "ax (#1), ay (#2), az (#3)" in r.stdout
    # without a header: a column that only increases (an Arduino's millis, an index) is skipped,
    # and the summary says so; the calibration is the named columns' one
    named = trical.calibrate(y, sensor="accel")
    for counter in (np.arange(len(y)), 1000 + 20 * np.arange(len(y)) + (np.arange(len(y)) % 3)):
        path = write_csv(tmp_path / "log.csv", np.column_stack([counter, y]), header="")
        r = run_trical("calibrate", path, "--sensor", "accel", "--output", tmp_path / "c.json")
        assert r.returncode == 0, r.stderr
        assert "1, 2, 3 (0-based; the file has no header row) of 4 numeric columns: the first three that are not counters by default" in r.stdout
        assert "column 0 only increases: a counter or time stamp, skipped" in r.stdout
        got = trical.Calibration.load(tmp_path / "c.json")
        np.testing.assert_allclose(got.offset, named.offset, rtol=1e-6)  # the CSV's printed digits
    # a header whose counter has a name trical does not know: skipped all the same
    path = write_csv(tmp_path / "log.csv", data, header="tick,a,b,c")
    r = run_trical("calibrate", path, "--sensor", "accel")
    assert r.returncode == 0 and "a (#1), b (#2), c (#3)" in r.stdout and "column tick only increases" in r.stdout
    # an axis that goes up and down is never taken for one
    path = write_csv(tmp_path / "log.csv", data[:, [1, 2, 3, 0]], header="")
    r = run_trical("calibrate", path, "--sensor", "accel")
    assert "0, 1, 2 (0-based" in r.stdout and "only increases" not in r.stdout


# ---------------------------------------------------------------------------- exit 2

def test_missing_file(tmp_path):
    one_line_error(run_trical("calibrate", tmp_path / "nope.csv", "--sensor", "mag"), 2,
                   "nope.csv", "no such file")


def test_empty_file(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    one_line_error(run_trical("calibrate", tmp_path / "empty.csv", "--sensor", "mag"), 2,
                   "empty.csv", "empty file")


def test_two_columns(tmp_path):
    path = write_csv(tmp_path / "two.csv", np.random.default_rng(0).normal(size=(50, 2)), "a,b")
    one_line_error(run_trical("calibrate", path, "--sensor", "mag"), 2,
                   "2 numeric columns (a, b); 3 are needed")


def test_unknown_column_name(mag_csv):
    one_line_error(run_trical("calibrate", mag_csv, "--sensor", "mag", "--columns", "ax,ay,az"), 2,
                   "no column named 'ax'; available: mx, my, mz")


def test_column_index_out_of_range(mag_csv):
    one_line_error(run_trical("calibrate", mag_csv, "--sensor", "mag", "--columns", "0,1,3"), 2,
                   "column index 3 is out of range", "indices 0-2")


def test_text_where_numbers_should_be(mag_csv, tmp_path):
    lines = mag_csv.read_text().splitlines()
    lines[100] = lines[100].split(",")[0] + ",12.5x,3"  # line 101 of the file
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    one_line_error(run_trical("calibrate", bad, "--sensor", "mag"), 2,
                   "bad.csv, line 101: '12.5x' is not a number (column my)")


def test_too_few_rows(tmp_path):
    y, _, _ = synthetic(n=3, sensor="mag", seed=1)
    path = write_csv(tmp_path / "few.csv", y)
    one_line_error(run_trical("calibrate", path, "--sensor", "mag"), 2,
                   "3 readings; at least 4 are needed (the offset model's parameters")


def test_nan_values(mag_csv, tmp_path):
    lines = mag_csv.read_text().splitlines()
    lines[7] = "1.0,nan,2.0"  # line 8
    bad = tmp_path / "nan.csv"
    bad.write_text("\n".join(lines) + "\n")
    one_line_error(run_trical("calibrate", bad, "--sensor", "mag"), 2,
                   "line 8: nan in column my", "finite")


def test_inf_values(mag_csv, tmp_path):
    lines = mag_csv.read_text().splitlines()
    lines[20] = "inf,1,2"
    bad = tmp_path / "inf.csv"
    bad.write_text("\n".join(lines) + "\n")
    one_line_error(run_trical("calibrate", bad, "--sensor", "mag"), 2, "line 21: inf in column mx")


def test_a_directory_as_input(tmp_path):
    one_line_error(run_trical("calibrate", tmp_path, "--sensor", "mag"), 2, "is a directory")


@pytest.mark.parametrize("args, needle", [
    ([], "Missing argument 'INPUT'"),
    (["data.csv"], "Missing option '--sensor'"),
    (["data.csv", "--sensor", "gyro"], "Invalid value for '--sensor'"),
    (["data.csv", "--sensor", "mag", "--method", "newton"], "Invalid value for '--method'"),
    (["data.csv", "--sensor", "mag", "--field", "-9.8"], "must be a positive finite number"),
    (["data.csv", "--sensor", "mag", "--field", "nan"], "must be a positive finite number"),
    (["data.csv", "--sensor", "mag", "--bogus"], "No such option"),  # click 8.1: "No such option: --bogus"; 8.2+: "No such option '--bogus'"
    (["data.csv", "--sensor", "mag", "--columns", "a,b"], "exactly three"),
    (["data.csv", "--sensor", "mag", "--header", "x.h", "--prefix", "1x"], "C identifier"),
])
def test_bad_usage(tmp_path, mag_csv, args, needle):
    args = [str(mag_csv) if a == "data.csv" else a for a in args]
    err = one_line_error(run_trical("calibrate", *args, cwd=tmp_path), 2, needle)
    assert "--help" in err or "exactly three" in needle


def test_unknown_command():
    one_line_error(run_trical("calibrat"), 2, "No such command 'calibrat'")


def test_output_folder_missing(mag_csv, tmp_path):
    one_line_error(run_trical("calibrate", mag_csv, "--sensor", "mag",
                              "-o", tmp_path / "no" / "p.json"), 2, "does not exist")


# ---------------------------------------------------------------------------- exit 3

def test_refused_readings_from_one_direction(tmp_path):
    # every reading points (nearly) the same way: the orientations do not determine M
    rng = np.random.default_rng(2)
    y = np.array([0.0, 0.0, 48.0]) + 0.05 * rng.normal(size=(200, 3))
    path = write_csv(tmp_path / "flat.csv", y)
    out = tmp_path / "p.json"
    err = one_line_error(run_trical("calibrate", path, "--sensor", "mag", "-o", out,
                                    "--header", tmp_path / "p.h"), 3)
    assert err.startswith("trical: error: calibration refused:") or \
        err.startswith("trical: error: calibration failed:"), err
    assert "orientations" in err
    assert not out.exists() and not (tmp_path / "p.h").exists()  # nothing half-written
    assert os.listdir(tmp_path) == ["flat.csv"]                   # no temporary files left


def test_failure_leaves_an_existing_output_untouched(tmp_path):
    y = np.array([0.0, 0.0, 1.0]) + 1e-3 * np.random.default_rng(4).normal(size=(100, 3))
    path = write_csv(tmp_path / "flat.csv", y)
    out = tmp_path / "p.json"
    out.write_text("old")
    r = run_trical("calibrate", path, "--sensor", "accel", "-o", out)
    assert r.returncode == 3 and "Traceback" not in r.stderr
    assert out.read_text() == "old"


# ---------------------------------------------------------------------------- apply

def read_apply_output(text):
    lines = text.splitlines()
    assert lines[0].startswith("# trical apply:")
    body = np.array([[float(v) for v in ln.split(",")] for ln in lines[2:]])
    return lines[1].split(","), body


def test_apply_equals_calibration_apply(mag_csv, tmp_path):
    params = tmp_path / "p.json"
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--field", "48", "--output-unit", "uT",
                   "-o", params)
    assert r.returncode == 0, r.stderr
    r = run_trical("apply", params, mag_csv)
    assert r.returncode == 0, r.stderr
    names, out = read_apply_output(r.stdout)
    assert names == ["mx_cal [uT]", "my_cal [uT]", "mz_cal [uT]"]
    cal = trical.Calibration.load(params)
    expected = cal.apply(read_readings(str(mag_csv)).data)
    np.testing.assert_array_equal(out, expected)  # bit for bit: values are written in full
    assert abs(np.linalg.norm(out, axis=1).mean() - 48) < 0.5


def test_apply_to_a_file_and_read_back(mag_csv, tmp_path):
    params = tmp_path / "p.json"
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "-o", params).returncode == 0
    out_csv = tmp_path / "cal.csv"
    r = run_trical("apply", params, mag_csv, "--output", out_csv)
    assert r.returncode == 0 and r.stdout == "", r.stderr
    back = read_readings(str(out_csv))  # the output is itself a readable input
    assert back.names == ("mx_cal [field]", "my_cal [field]", "mz_cal [field]")
    cal = trical.Calibration.load(params)
    np.testing.assert_array_equal(back.data, cal.apply(read_readings(str(mag_csv)).data))


def test_apply_with_columns_and_stdin(tmp_path, mag_csv):
    y = read_readings(str(mag_csv)).data
    data = np.column_stack([np.arange(len(y)), y, np.ones(len(y))])
    other = write_csv(tmp_path / "other.csv", data, header="t,bx,by,bz,flag")
    params = tmp_path / "p.json"
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "-o", params).returncode == 0
    r = run_trical("apply", params, "-", "--columns", "bx,by,bz", stdin=other.read_text())
    assert r.returncode == 0, r.stderr
    names, out = read_apply_output(r.stdout)
    assert names[0] == "bx_cal [field]"
    np.testing.assert_array_equal(out, trical.Calibration.load(params).apply(data[:, 1:4]))


def test_apply_errors(tmp_path, mag_csv):
    one_line_error(run_trical("apply", tmp_path / "none.json", mag_csv), 2, "none.json", "no such file")
    (tmp_path / "bad.json").write_text("{not json")
    one_line_error(run_trical("apply", tmp_path / "bad.json", mag_csv), 2, "bad.json", "invalid JSON")
    params = tmp_path / "p.json"
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "-o", params).returncode == 0
    d = json.loads(params.read_text())
    d["version"] = 2
    (tmp_path / "v2.json").write_text(json.dumps(d))
    one_line_error(run_trical("apply", tmp_path / "v2.json", mag_csv), 2, "version 2 is not supported")
    one_line_error(run_trical("apply", params, tmp_path / "none.csv"), 2, "none.csv", "no such file")
    out = tmp_path / "out.csv"
    one_line_error(run_trical("apply", params, mag_csv, "--columns", "a,b,c", "-o", out), 2,
                   "no column named 'a'")
    assert not out.exists()


# ---------------------------------------------------------------------------- help

@pytest.mark.parametrize("command", [[], ["calibrate"], ["apply"], ["report"]])
def test_help(command):
    r = run_trical(*command, "--help")
    assert r.returncode == 0 and r.stderr == ""
    assert "Usage: trical" in r.stdout
    assert "Example" in r.stdout


def test_every_option_explains_itself_with_an_example():
    import click

    from trical.cli import cli

    for name, command in cli.commands.items():
        assert "Example" in command.help, name
        for param in command.params:
            if isinstance(param, click.Option) and param.name != "help":
                assert param.help and "Example: --" in param.help, (name, param.name)


def test_bare_command_prints_help():
    r = run_trical()
    assert r.returncode == 0
    assert "calibrate" in r.stdout and "apply" in r.stdout and "report" in r.stdout


def test_version():
    r = run_trical("--version")
    assert r.returncode == 0 and trical.__version__ in r.stdout


# ---------------------------------------------------------------------------- in-process

def test_main_returns_the_exit_status(tmp_path, capsys):
    from trical.cli import main

    assert main(["calibrate", str(tmp_path / "x.csv"), "--sensor", "mag"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_bundled_examples_exist():
    for path in (MAG_EXAMPLE, ACC_EXAMPLE):
        assert path.is_file(), path
        assert (path.parent / "LICENSE").is_file() and (path.parent / "PROVENANCE.md").is_file()
