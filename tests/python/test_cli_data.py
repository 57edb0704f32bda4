"""``trical calibrate`` on every real recording in ../shared/data that holds accelerometer or
magnetometer columns, and what "the calibrated error is far below the raw one" means for each.

The error is the RMS of |calibrated| / field - 1 (before: of the raw readings scaled by their
mean magnitude, DESIGN.md). How far below the raw error a calibration can get depends on the
recording, not only on trical: noise sets a floor, and readings taken while the sensor moves
(an accelerometer measures motion as well as gravity) keep an error no calibration removes.
So each case states its own bar and why. Where a recording has static parts that are known
(labels, or static intervals found by its authors), the bar is checked on those, with the
calibration computed by the command on the whole file as a user would run it.

Every case runs the command in a subprocess, writes the JSON, and loads it back.
"""

import json

import numpy as np
import pytest

import trical
from conftest import run_trical
from trical.io import read_readings


def calibrate_file(tmp_path, path, sensor, columns=None, *extra):
    params = tmp_path / "params.json"
    args = ["calibrate", path, "--sensor", sensor, "--output", params, *extra]
    if columns:
        args += ["--columns", columns]
    r = run_trical(*args)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    print(r.stdout)  # shown with pytest -s: the summary of each file
    cal = trical.Calibration.load(params)
    before = cal.metrics["magnitude_rms_before"]
    after = cal.metrics["magnitude_rms_after"]
    assert f"before {100 * before:.3g} %" in r.stdout and f"after {100 * after:.3g} %" in r.stdout
    assert cal.converged
    return cal, before, after, r.stdout


def rms_before(y):
    m = np.linalg.norm(y, axis=1)
    return float(np.sqrt(np.mean((m / m.mean() - 1) ** 2)))


def rms_after(cal, y):
    m = np.linalg.norm(cal.apply(y), axis=1) / cal.field
    return float(np.sqrt(np.mean((m - 1) ** 2)))


def noise_floor(cal, y):
    """The white noise in |calibrated| / field, from successive differences: rotation changes
    the calibrated magnitude little between neighbouring readings, noise changes it fully."""
    m = np.linalg.norm(cal.apply(y), axis=1) / cal.field
    return float(np.sqrt(np.mean(np.diff(m) ** 2) / 2))


# ---------------------------------------------------------------------------- ckexplorer

def test_ckexplorer_acc(shared_data, tmp_path):
    # Slow tumbling, already in g and nearly calibrated: the raw error (1.6 %) is mostly an
    # offset of about 0.02 g. Far below = under a third of it; the provenance's own 9-parameter
    # fit reaches 0.40 %, the floor set by noise and the gentle motion.
    cal, before, after, _ = calibrate_file(tmp_path, shared_data / "ckexplorer_acc" / "acc_log.csv",
                                           "accel")
    assert 0.012 < before < 0.02
    assert after < before / 3
    assert after < 0.0045
    np.testing.assert_allclose(cal.offset, [-0.021, 0.009, 0.015], atol=0.003)  # PROVENANCE.md


def test_ckexplorer_accmag_mag(shared_data, tmp_path):
    # A large hard-iron offset (the raw magnitude spreads by 112 %): the raw error is ~32 %.
    # Far below = 15x smaller at least; the provenance's fit reaches 1.25 %.
    cal, before, after, _ = calibrate_file(tmp_path, shared_data / "ckexplorer_accmag" / "acc_mag_log.csv",
                                           "mag", "mx,my,mz")
    assert before > 0.25
    assert after < before / 15
    assert after < 0.014
    np.testing.assert_allclose(cal.offset, [0.150, 0.387, -0.058], atol=0.01)  # sphere-fit center


def test_ckexplorer_accmag_acc(shared_data, tmp_path):
    # Handheld continuous motion: the accelerometer measures the hand's acceleration as well as
    # gravity (|a| from 0.55 to 1.38 g), and the repository treats this accelerometer as
    # already calibrated. No calibration can bring the error far below the raw one here: what
    # is checked is that trical finds the near-identity calibration and makes nothing worse.
    cal, before, after, _ = calibrate_file(tmp_path, shared_data / "ckexplorer_accmag" / "acc_mag_log.csv",
                                           "accel", "ax,ay,az")
    assert after <= before
    assert np.abs(cal.matrix - np.eye(3)).max() < 0.01
    assert np.abs(cal.offset).max() < 0.01


# ---------------------------------------------------------------------------- imucal

IMUCAL_STATIC = ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a")


def test_imucal_annotated(shared_data, tmp_path):
    # Six static poses plus three 360-degree turns (gyro calibration) during which the
    # accelerometer also sees centripetal and hand acceleration. Over the whole file the error
    # only drops from 3.9 % to 3.3 %: the turns (5-8 % each) dominate. On the labelled static
    # poses, the same calibration brings 2.2 % to about 0.4 %: far below = 4x smaller there.
    path = shared_data / "imucal_annotated_raw" / "annotated_session.csv"
    cal, before, after, out = calibrate_file(tmp_path, path, "accel", "acc_x,acc_y,acc_z")
    assert "acc_x (#2), acc_y (#3), acc_z (#4)" in out
    assert after < before
    s = read_readings(str(path), "acc_x,acc_y,acc_z")
    labels = np.array(s.table.column_text(0))
    static = np.isin(labels, IMUCAL_STATIC)
    assert static.sum() == 5596  # PROVENANCE.md
    y = s.data[static]
    assert rms_before(y) > 0.018
    assert rms_after(cal, y) < rms_before(y) / 4
    # imucal's own Ferraris calibration of this file (another tool, not ground truth) has the
    # offset (-6.0, -48.3, -29.0) counts; the pose means are known to about 0.3 counts, and
    # the two models differ, so they agree to a few counts only.
    ref = json.loads((path.parent / "example_cal_reference.json").read_text())
    np.testing.assert_allclose(cal.offset, ref["b_a"], atol=3.0)


def test_imucal_default_columns_are_the_named_accelerometer(shared_data):
    # The first numeric column is the counter "samples"; the header names acc_x, acc_y, acc_z
    # (and gyr_x..z): --sensor accel picks the accelerometer's columns by name, no warning.
    r = run_trical("calibrate", shared_data / "imucal_annotated_raw" / "annotated_session.csv",
                   "--sensor", "accel")
    assert "Traceback" not in r.stderr
    assert r.returncode == 0, r.stderr
    assert "acc_x (#2), acc_y (#3), acc_z (#4)" in r.stdout
    assert "only increases" not in r.stdout


# ---------------------------------------------------------------------------- suarez

def test_suarez_mpu6050_multipos(shared_data, tmp_path):
    # A multi-position log: ten static intervals joined by moves (|y| from 7800 to 32400
    # counts while moving). Over the whole file the error halves (7.8 % -> 3.9 %); the moves
    # keep it there. On the means of the ten static intervals (as found by the recording's
    # authors), whose raw magnitudes differ by 7 % RMS, the calibration leaves about 0.5 %:
    # far below = 8x smaller.
    path = shared_data / "suarez_mpu6050_multipos" / "example_data_calibration.csv"
    cal, before, after, out = calibrate_file(tmp_path, path, "accel")
    assert "ax (#0), ay (#1), az (#2)" in out and "10245 readings" in out  # preamble skipped
    assert after < before / 1.5
    y = read_readings(str(path)).data
    starts, ends = np.loadtxt(path.parent / "reference_static_intervals.csv", delimiter=",").astype(int)
    means = np.array([y[a:b + 1].mean(axis=0) for a, b in zip(starts, ends)])
    assert rms_before(means) > 0.05
    assert rms_after(cal, means) < rms_before(means) / 8


def test_mpu6050_static_poses_get_the_diagonal_model(shared_data, tmp_path):
    """The static readings alone (ten poses, 3464 of 4635 readings in the first): the full
    model's weakest parameters are determined no better than pure noise would (reading_se > 1;
    forced, it is refused as undetermined), so auto takes the diagonal model, says why, and the
    error falls more than 5x with either solver."""
    path = shared_data / "suarez_mpu6050_multipos" / "example_data_calibration.csv"
    y = read_readings(str(path)).data
    starts, ends = np.loadtxt(path.parent / "reference_static_intervals.csv", delimiter=",").astype(int)
    static = tmp_path / "static.csv"
    np.savetxt(static, np.concatenate([y[a:b + 1] for a, b in zip(starts, ends)]), delimiter=",",
               header="ax,ay,az", comments="")
    r = run_trical("calibrate", static, "--sensor", "accel", "--method", "ml")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert "model diagonal" in r.stdout and "auto: the readings do not determine the larger models" in r.stdout
    r = run_trical("calibrate", static, "--sensor", "accel", "--model", "full")
    assert r.returncode == 3 and "undetermined" in r.stdout and "calibration refused" in r.stderr
    cal, before, after, out = calibrate_file(tmp_path, static, "accel")
    assert "method gn" in out and after < before / 5


@pytest.mark.parametrize("name", ["noisy_raw_data.csv", "filtered_raw_data.csv"])
def test_suarez_qmc5883l(shared_data, tmp_path, name):
    # Strong soft iron (axis radii about 1081, 743, 1604 counts) behind a large offset, and
    # high noise. "noisy": the noise alone is about 6 % of the field (from successive
    # differences), so 9 % -> 6.2 % is all any calibration can do (the recording's own
    # reference reaches 6.2 % too): far below = within 15 % of the noise floor, and at least
    # 25 % below the raw error. "filtered": less noise, far below = 3x smaller.
    path = shared_data / "suarez_qmc5883l_mag" / name
    cal, before, after, out = calibrate_file(tmp_path, path, "mag")
    assert "mx (#0), my (#1), mz (#2)" in out
    y = read_readings(str(path)).data
    floor = noise_floor(cal, y)
    if name.startswith("noisy"):
        assert after < 0.75 * before
        assert after < 1.15 * floor
    else:
        assert after < before / 3
    assert after < 0.065
    # The reference (Dorveaux's method, fitted on noisy_raw_data) maps onto the unit sphere
    # with m = A raw + B; its implied offset -A^-1 B must be close to ours.
    # The reference was fitted on noisy_raw_data; filtered_raw_data is another recording whose
    # offset differs by about 35 counts (the radius is about 1200 counts).
    p = np.loadtxt(path.parent / "reference_params_mag.csv")
    A, B = p[:9].reshape(3, 3), p[9:]
    atol = 10 if name.startswith("noisy") else 60
    np.testing.assert_allclose(cal.offset, -np.linalg.solve(A, B), atol=atol)
