"""The magnetometer aligned to the accelerometer (trical.align, ``trical align``): against the
known mounting of synthetic paired logs (bench/synthetic.py paired_log; numpy computes the truth in
the calibrated frames), the honesty of its standard errors, its refusals, and the command line."""

import json
import shutil
import subprocess

import numpy as np
import pytest

import synthetic
import trical
from conftest import run_trical


def calibrated_pair(log):
    poses = trical.detect_static(log.accel, rate=log.rate)
    acc = trical.calibrate(poses.means, sensor="accel", force=True)
    mag = trical.calibrate(log.mag, sensor="mag", force=True)
    return acc, mag


def rotation_error_deg(estimate, truth):
    D = truth @ estimate.T
    return np.degrees(np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]]) / 2)


def test_the_rotation_and_its_standard_errors_against_the_truth():
    """36 seeded logs (12, 16 and 24 poses, 0.5-5 degrees): the rotation error about each axis
    within 2 of its standard errors in at least 90 % of the 108 axis values (95.4 % for honest
    normal errors; 90 % is 3 binomial standard errors below it), and the RMS of error over standard
    error within 0.8-1.25 (the issue's bounds; its sampling error on 108 values is about 7 %).
    bench/evidence_align.py runs 200 sets: 95.5 % within, RMS 1.01."""
    z, zd = [], []
    for poses in (12, 16, 24):
        for seed in range(12):
            rng = np.random.default_rng([seed, poses])
            log = synthetic.paired_log(rng, poses, rng.uniform(0.5, 5.0), dip_deg=rng.uniform(20, 75))
            acc, mag = calibrated_pair(log)
            a = trical.align(log.accel, log.mag, acc, mag, rate=log.rate)
            assert a.determined and a.poses == poses
            z.extend(rotation_error_deg(a.rotation, synthetic.calibrated_mounting(log)) / np.array(a.rotation_se_deg))
            zd.append((a.dip_deg - log.dip_deg) / a.dip_se_deg)
            # R is a proper rotation, and its angle what R says
            assert np.allclose(a.rotation @ a.rotation.T, np.eye(3), atol=1e-12) and np.linalg.det(a.rotation) > 0
            assert a.angle_deg == pytest.approx(np.degrees(np.arccos((np.trace(a.rotation) - 1) / 2)), abs=1e-6)
    z, zd = np.array(z), np.array(zd)
    assert np.mean(np.abs(z) <= 2) >= 0.90, np.mean(np.abs(z) <= 2)
    assert 0.8 <= np.sqrt(np.mean(z ** 2)) <= 1.25, np.sqrt(np.mean(z ** 2))
    assert 0.8 <= np.sqrt(np.mean(zd ** 2)) <= 1.25, np.sqrt(np.mean(zd ** 2))


def test_a_quarter_turn_mounting_is_found():
    """A compass module turned 90 degrees (and 3 more about another axis) is found from its start
    among the 24 axis-to-axis rotations, to its standard errors."""
    rng = np.random.default_rng(3)
    log = synthetic.paired_log(rng, 16, 0.0)
    turn = synthetic.rotation_about([0, 0, 1], 90) @ synthetic.rotation_about([1, 0, 0], 3)
    log = synthetic.PairedLog(log.accel, ((log.mag - log.mag_sensor.h) @ np.linalg.inv(log.mag_sensor.T).T
                                          @ turn @ log.mag_sensor.T.T) + log.mag_sensor.h,
                              log.rate, log.accel_sensor, log.mag_sensor, log.mounting @ turn, log.dip_deg, log.still)
    acc, mag = calibrated_pair(log)
    a = trical.align(log.accel, log.mag, acc, mag, rate=log.rate)
    e = rotation_error_deg(a.rotation, synthetic.calibrated_mounting(log))
    assert np.all(np.abs(e) <= 4 * np.array(a.rotation_se_deg)), (e, a.rotation_se_deg)
    assert 85 < a.angle_deg < 95


def test_refusals_name_their_cause():
    rng = np.random.default_rng(4)
    log = synthetic.paired_log(rng, 4, 2.0)
    acc, mag = calibrated_pair(synthetic.paired_log(np.random.default_rng(5), 16, 2.0))
    with pytest.raises(trical.InputError, match="4 still poses of the accelerometer, at least 5"):
        trical.align(log.accel, log.mag, acc, mag, rate=log.rate)
    log = synthetic.paired_log(rng, 5, 2.0)
    a = trical.align(log.accel, log.mag, acc, mag, rate=log.rate)
    assert not a.determined and a.cause == "few_poses" and "at least 6 wanted" in a.message
    with pytest.raises(trical.InputError, match="calibration of the mag, not of the accel"):
        trical.align(log.accel, log.mag, mag, mag, rate=log.rate)
    with pytest.raises(trical.InputError, match="accel has"):
        trical.align(log.accel, log.mag[:-1], acc, mag, rate=log.rate)
    with pytest.raises(ValueError, match="rate"):
        trical.align(log.accel, log.mag, acc, mag, rate=0)


def write_log(path, log):
    t = np.arange(log.accel.shape[0]) / log.rate
    np.savetxt(path, np.column_stack([t, log.accel, log.mag]), delimiter=",", header="t,ax,ay,az,mx,my,mz",
               comments="", fmt="%.9g")


def test_cli_align_writes_both_calibrations_the_rotation_and_a_header(tmp_path):
    log = synthetic.paired_log(np.random.default_rng(6), 16, 2.5, dip_deg=64)
    write_log(tmp_path / "imu.csv", log)
    out, hdr = tmp_path / "joint.json", tmp_path / "imu_cal.h"
    r = run_trical("align", tmp_path / "imu.csv", "--output", out, "--header", hdr, "--prefix", "imu_cal")
    assert r.returncode == 0, r.stderr
    assert "alignment DETERMINED" in r.stdout and "dip:" in r.stdout
    d = json.loads(out.read_text())
    assert d["format"] == "trical-alignment" and d["version"] == 1
    assert d["accel"]["sensor"] == "accel" and d["mag"]["sensor"] == "mag"
    al = d["alignment"]
    R = np.array(al["rotation"])
    e = rotation_error_deg(R, synthetic.calibrated_mounting(log))
    assert np.all(np.abs(e) <= 4 * np.array(al["rotation_se_deg"]))
    assert al["dip_deg"] == pytest.approx(64, abs=4 * al["dip_se_deg"])
    text = hdr.read_text()
    assert "imu_cal_mag_to_accel[3][3]" in text and "imu_cal_mag_matrix_aligned[3][3]" in text
    assert "imu_cal_accel_matrix[3][3]" in text and "imu_cal_mag_offset[3]" in text
    if shutil.which("cc"):
        subprocess.run(["cc", "-fsyntax-only", "-Wall", "-Werror", "-x", "c", str(hdr)], check=True)
    # The same bits again (deterministic).
    r2 = run_trical("align", tmp_path / "imu.csv", "--output", tmp_path / "again.json")
    assert r2.returncode == 0 and (tmp_path / "again.json").read_text() == out.read_text()


def test_cli_align_refuses_an_undetermined_rotation_and_writes_nothing(tmp_path):
    log = synthetic.paired_log(np.random.default_rng(7), 5, 2.0)
    write_log(tmp_path / "few.csv", log)
    acc = trical.calibrate(trical.detect_static(
        synthetic.paired_log(np.random.default_rng(8), 16, 2.0).accel, rate=100).means, sensor="accel")
    acc = trical.Calibration(sensor="accel", method=acc.method, canonical=acc.canonical, matrix=acc.matrix,
                             offset=acc.offset)
    acc.save(tmp_path / "acc.json")
    out = tmp_path / "joint.json"
    r = run_trical("align", tmp_path / "few.csv", "--accel-params", tmp_path / "acc.json", "--output", out)
    assert r.returncode == 3, r.stderr
    assert "alignment not determined" in r.stderr and "5 still poses, at least 6 wanted" in r.stderr
    assert not out.exists()
    r = run_trical("align", tmp_path / "few.csv", "--accel-params", tmp_path / "acc.json", "--output", out, "--force")
    assert r.returncode == 3 and out.exists() and json.loads(out.read_text())["alignment"]["cause"] == "few_poses"


def test_cli_align_usage(tmp_path):
    log = synthetic.paired_log(np.random.default_rng(9), 8, 2.0)
    write_log(tmp_path / "imu.csv", log)
    r = run_trical("align", "-")
    assert r.returncode == 2 and "INPUT must be a file" in r.stderr
    mag = trical.calibrate(log.mag, sensor="mag")
    mag.save(tmp_path / "mag.json")
    r = run_trical("align", tmp_path / "imu.csv", "--accel-params", tmp_path / "mag.json")
    assert r.returncode == 2 and "not of the accelerometer" in r.stderr
    r = run_trical("align", tmp_path / "imu.csv", "--header", tmp_path / "x.h", "--prefix", "9x")
    assert r.returncode == 2 and "C identifier" in r.stderr


def test_the_pairing_keeps_the_lines_both_sensors_have(tmp_path, capsys):
    """A line one sensor's columns lack (the reader refuses a damaged number, so this is a reader's
    choice, not a file's) drops from both, with a warning; too few shared lines are exit 2."""
    from trical.cli.common import paired
    from trical.cli.common import CLIError
    from trical.io import read_readings

    log = synthetic.paired_log(np.random.default_rng(6), 8, 2.5)
    write_log(tmp_path / "imu.csv", log)
    acc = read_readings(str(tmp_path / "imu.csv"), None, sensor="accel")
    mag = read_readings(str(tmp_path / "imu.csv"), None, sensor="mag")
    keep = np.ones(mag.data.shape[0], dtype=bool)
    keep[500] = False
    a, m = paired(acc, mag.subset(keep), "align")
    assert a.data.shape[0] == m.data.shape[0] == log.mag.shape[0] - 1
    assert np.array_equal(a.line_numbers, m.line_numbers) and 501 + 1 not in a.line_numbers.tolist()
    assert "1 line holds one sensor's readings only" in capsys.readouterr().err
    with pytest.raises(CLIError, match="on only"):
        paired(acc, mag.subset(np.arange(mag.data.shape[0]) < 100), "align")


def test_cli_align_messages_name_its_own_options(tmp_path):
    """The reader's messages name --accel-columns / --mag-columns in `trical align`, not --columns."""
    (tmp_path / "acc_only.csv").write_text("ax,ay,az\n" + "".join(f"{k},{k + 1},{k * 2}\n" for k in range(50)))
    r = run_trical("align", tmp_path / "acc_only.csv", "--rate", "100")
    assert r.returncode == 2 and "--mag-columns chooses columns" in r.stderr and "--sensor" not in r.stderr
    r = run_trical("align", tmp_path / "acc_only.csv", "--rate", "100", "--accel-columns", "ax,ay")
    assert r.returncode == 2 and "--accel-columns needs exactly three" in r.stderr
