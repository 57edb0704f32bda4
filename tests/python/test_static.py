"""Static-pose detection (trical.detect_static, the C core's src/static.c), ``trical poses`` and
``trical calibrate --static``: on synthetic logs with known still intervals, and on the labelled
recordings in ../shared/data (imucal's annotated session, the MPU-6050 multi-position log).

Which numbers are evidence: the synthetic truth (intervals, directions) and numpy's mean and
standard deviation of the detected ranges are independent of trical; imucal's labels are
hand annotations; the MPU-6050 interval list is another detector's output (the recording
authors'), so there the test asks for containment, not equal boundaries (see below).
"""

import json

import numpy as np
import pytest

import trical
from conftest import EXAMPLES_DATA, run_trical
from synthetic import directions

RATE = 100.0
COUNTS = 16384.0
SIGMA = 50.0


def synthetic_log(seed=3, poses=6, pose_s=3.0, move_s=1.5, push_g=0.3):
    """Poses of pose_s seconds joined by moves of move_s (raised-cosine turn plus a half-sine
    push of push_g), white noise SIGMA counts per axis. Returns (readings, gyro, intervals,
    directions); intervals are (start, end) reading indices, end exclusive."""
    rng = np.random.default_rng(seed)
    dirs = []
    while len(dirs) < poses:
        d = directions(rng, 1)[0]
        if not dirs or d @ dirs[-1] < 0.7:
            dirs.append(d)
    n_pose, n_move = int(pose_s * RATE), int(move_s * RATE)
    acc, gyr, intervals = [], [], []
    k = 0
    for p, d in enumerate(dirs):
        acc.append(np.tile(COUNTS * d, (n_pose, 1)))
        gyr.append(np.zeros((n_pose, 3)))
        intervals.append((k, k + n_pose))
        k += n_pose
        if p + 1 < poses:
            u = np.arange(1, n_move + 1)[:, None] / (n_move + 1)
            w = 0.5 - 0.5 * np.cos(np.pi * u)
            path = (1 - w) * d + w * dirs[p + 1]
            path /= np.linalg.norm(path, axis=1)[:, None]
            acc.append(COUNTS * (path + push_g * np.sin(np.pi * u) * np.array([1.0, 0.5, 0.5])))
            gyr.append(3000.0 * np.sin(np.pi * u) * np.ones((1, 3)))
            k += n_move
    acc = np.concatenate(acc) + SIGMA * rng.normal(size=(k, 3))
    gyr = np.concatenate(gyr) + 10.0 * rng.normal(size=(k, 3))
    return acc, gyr, intervals, np.array(dirs)


# ---------------------------------------------------------------------------- synthetic

@pytest.mark.parametrize("with_gyro", [False, True])
def test_synthetic_intervals_found(with_gyro):
    acc, gyr, truth, dirs = synthetic_log()
    poses = trical.detect_static(acc, RATE, gyr if with_gyro else None)
    assert len(poses) == len(truth)
    for (s, e), ds, de in zip(truth, poses.start, poses.end):
        # blocks of 0.5 s are judged whole: at most one block inside each true boundary, and
        # never more than the first flat 0.1 s of a move (its motion is below the noise there)
        assert s - 10 <= ds <= s + 50 and e - 50 <= de <= e + 10
    # the means: numpy's mean of the same ranges (the oracle of the shifted sums), and the truth
    # within 4 standard errors (SIGMA / sqrt(n) per axis)
    for k in range(len(poses)):
        y = acc[poses.start[k]:poses.end[k]]
        np.testing.assert_allclose(poses.means[k], y.mean(axis=0), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(poses.spreads[k], y.std(axis=0, ddof=1), rtol=1e-9)
        assert np.all(np.abs(poses.means[k] - COUNTS * dirs[k]) < 4 * SIGMA / np.sqrt(len(y)))
    np.testing.assert_array_equal(poses.counts, poses.end - poses.start)
    assert poses.mask().sum() == poses.still_samples
    assert poses.has_motion  # the moves push 0.3 g


def test_synthetic_still_poses_have_no_motion():
    acc, _, truth, _ = synthetic_log()
    still = np.concatenate([acc[s:e] for s, e in truth])  # the moves cut out
    poses = trical.detect_static(still, RATE)
    assert poses.motion < 1.5 < poses.motion_threshold  # |reading| as quiet in every block
    assert len(poses) == len(truth)  # joined at block boundaries: the jump splits them


def test_calibration_from_the_poses_matches_the_truth():
    # six poses determine the nine parameters only together with noise: compare the
    # magnitude error on fresh still readings, not the matrix
    acc, gyr, truth, dirs = synthetic_log(poses=14, seed=5)
    poses = trical.detect_static(acc, RATE, gyr)
    cal_static = trical.calibrate(acc[poses.mask()], sensor="accel")
    cal_truth = trical.calibrate(np.concatenate([acc[s:e] for s, e in truth]), sensor="accel")
    cal_all = trical.calibrate(acc, sensor="accel", robust=False)
    fresh = COUNTS * dirs
    err = lambda c: np.sqrt(np.mean((np.linalg.norm(c.apply(fresh), axis=1) - 1) ** 2))
    # the still intervals hold the truth's readings less the edge blocks: the same error to
    # within the noise of the fit (about SIGMA / COUNTS / sqrt(readings per pose) = 2e-4)
    assert abs(err(cal_static) - err(cal_truth)) < 2e-4
    assert err(cal_all) > 5 * err(cal_static)  # the moves' 0.3 g pushes spoil a plain fit of every row
    # by default the moves' heavy tails bring the robust fit, which leaves most of them out and says so
    default = trical.calibrate(acc, sensor="accel")
    assert default.robust and default.rejected > 0 and default.verdict == "usable"
    assert {r.code for r in default.reasons} >= {"outliers"}


def test_arguments_are_checked():
    acc, _, _, _ = synthetic_log(poses=2)
    with pytest.raises(ValueError, match="rate"):
        trical.detect_static(acc, 0.0)
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        trical.detect_static(acc[:, :2], RATE)
    bad = acc.copy()
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        trical.detect_static(bad, RATE)
    with pytest.raises(ValueError, match="gyro has"):
        trical.detect_static(acc, RATE, acc[:10])
    with pytest.raises(ValueError, match="static-pose detection"):
        trical.detect_static(acc, RATE, accel_factor=0.5)


# ---------------------------------------------------------------------------- real recordings

IMUCAL_STATIC = ("x_p", "x_a", "y_p", "y_a", "z_p", "z_a")


def rms(cal, y):
    m = np.linalg.norm(cal.apply(y), axis=1) / cal.field
    return float(np.sqrt(np.mean((m - 1) ** 2)))


def label_runs(labels):
    change = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    starts, ends = np.r_[0, change], np.r_[change, len(labels)]
    return [(labels[s], s, e) for s, e in zip(starts, ends)]


@pytest.fixture
def imucal(shared_data):
    path = shared_data / "imucal_annotated_raw" / "annotated_session.csv"
    r = trical.read_readings(path, sensor="accel")
    return path, r, np.array(r.table.column_text(0))


@pytest.fixture
def mpu(shared_data):
    path = shared_data / "suarez_mpu6050_multipos" / "example_data_calibration.csv"
    r = trical.read_readings(path, sensor="accel")
    starts, ends = np.loadtxt(path.parent / "reference_static_intervals.csv", delimiter=",").astype(int)
    return path, r, list(zip(starts, ends + 1))  # the file's ends are inclusive


def test_imucal_every_labelled_pose_found(imucal):
    # 204.8 Hz (PROVENANCE.md). Every static label is found by exactly one interval whose
    # boundaries are within 1 s of the label's, and every interval belongs to one static
    # label. (x_p's interval runs 0.76 s into the label x_rot: the board is still there, the
    # turn starts after the label does.)
    _, r, labels = imucal
    rate = 204.8
    poses = trical.detect_static(r.data, rate, r.gyro)
    runs = [run for run in label_runs(labels) if run[0] in IMUCAL_STATIC]
    assert len(poses) == len(runs) == 6
    for s, e in zip(poses.start, poses.end):
        inside = [lab for lab, ls, le in runs if min(e, le) - max(s, ls) > 0.5 * (e - s)]
        assert len(inside) == 1, (s, e)
    for lab, ls, le in runs:
        match = [(s, e) for s, e in zip(poses.start, poses.end) if min(e, le) > max(s, ls)]
        assert len(match) == 1, lab
        s, e = match[0]
        assert abs(s - ls) <= rate and abs(e - le) <= rate, (lab, s, e, ls, le)
    assert poses.has_motion  # the three turns


def test_imucal_static_rows_have_no_motion(imucal):
    _, r, labels = imucal
    static = np.isin(labels, IMUCAL_STATIC)
    poses = trical.detect_static(r.data[static], 204.8, r.gyro[static])
    assert not poses.has_motion


def test_mpu6050_every_reference_interval_found(mpu):
    # 100 Hz. The reference list comes from the recording authors' own detector, whose
    # intervals are often far shorter than the 3 s the board was held (2 to 12 readings for
    # some): so each reference interval must lie inside exactly one detected interval, to
    # within 1 s at either end, and every detected interval must hold one reference interval.
    _, r, ref = mpu
    poses = trical.detect_static(r.data, 100.0, r.gyro)
    assert len(poses) == len(ref) == 10
    for (rs, re_), s, e in zip(ref, poses.start, poses.end):
        assert s <= rs + 100 and e >= re_ - 100, (rs, re_, s, e)
        assert min(e, re_) > max(s, rs)
    assert poses.has_motion


def test_static_calibration_matches_the_labelled_poses(imucal, mpu, tmp_path):
    """``trical calibrate --static`` against the calibration of the labelled static readings
    (imucal: its 6 labelled poses hold 5596 readings; 6 means alone are fewer than the 10
    readings a calibration needs) or the labelled means (MPU-6050: the 10 reference intervals'
    means). Judged on the labelled static readings, where the noise sets the error: within
    10 %. Judged on the labelled means, where the noise is averaged away: far below the
    calibration from every row, which the moves spoil."""
    for path, r, rate, labelled_rows, labelled_means, reference in [
        (imucal[0], imucal[1], 204.8, np.isin(imucal[2], IMUCAL_STATIC),
         np.array([imucal[1].data[imucal[2] == lab].mean(axis=0) for lab in IMUCAL_STATIC]), "rows"),
        (mpu[0], mpu[1], 100.0, np.isin(np.arange(len(mpu[1].data)),
                                        np.concatenate([np.arange(s, e) for s, e in mpu[2]])),
         np.array([mpu[1].data[s:e].mean(axis=0) for s, e in mpu[2]]), "means"),
    ]:
        params = tmp_path / "static.json"
        res = run_trical("calibrate", path, "--sensor", "accel", "--static", "--rate", rate, "-o", params)
        assert res.returncode == 0, res.stderr
        assert "static: " in res.stdout and "warning" not in res.stderr
        cal_static = trical.Calibration.load(params)
        y = r.data
        cal_label = trical.calibrate(y[labelled_rows] if reference == "rows" else labelled_means,
                                     sensor="accel")
        cal_all = trical.calibrate(y, sensor="accel", robust=False)  # every row, plainly: the moves spoil it
        a, b = rms(cal_static, y[labelled_rows]), rms(cal_label, y[labelled_rows])
        assert abs(a - b) <= 0.1 * b, (path.name, a, b)
        assert rms(cal_static, labelled_means) < rms(cal_all, labelled_means) / 3, path.name
        assert trical.calibrate(y, sensor="accel").verdict != "good", path.name  # nor good by default


# ---------------------------------------------------------------------------- command line

MPU_BUNDLED = EXAMPLES_DATA / "suarez_mpu6050_multipos" / "example_data_calibration.csv"


def test_poses_command_lists_the_intervals(tmp_path):
    out = tmp_path / "poses.csv"
    r = run_trical("poses", MPU_BUNDLED, "--rate", 100, "--output", out)
    assert r.returncode == 0, r.stderr
    assert "10 still intervals in 10245 readings" in r.stdout
    assert "skipped 4 non-data lines" in r.stdout and "gyro gx, gy, gz" in r.stdout
    assert "the log moved; calibrate with --static" in r.stdout
    poses = trical.read_readings(out)  # x, y, z first: the file is calibration input
    assert poses.names == ("x", "y", "z") and poses.data.shape == (10, 3)
    found = trical.detect_static(trical.read_readings(MPU_BUNDLED, sensor="accel").data, 100.0,
                                 trical.read_readings(MPU_BUNDLED, sensor="accel").gyro)
    np.testing.assert_array_equal(poses.data, found.means)  # written with full precision
    table = poses.table
    np.testing.assert_array_equal(table.values[:, table.names.index("start")], found.start)


def test_static_needs_a_rate(tmp_path):
    acc, _, _, _ = synthetic_log(poses=3)
    path = tmp_path / "log.csv"
    np.savetxt(path, acc, delimiter=",", header="ax,ay,az", comments="")
    r = run_trical("calibrate", path, "--sensor", "accel", "--static")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "give it with --rate HZ" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    # the bundled MPU-6050 log states its rate in its preamble (Fs,100)
    r = run_trical("calibrate", MPU_BUNDLED, "--sensor", "accel", "--static")
    assert r.returncode == 0 and "100 Hz from line 1" in r.stdout, r.stderr


def test_time_column_gives_the_rate(tmp_path):
    acc, gyr, truth, _ = synthetic_log(poses=3)
    t_ms = 10.0 * np.arange(len(acc))  # 100 Hz in milliseconds
    path = tmp_path / "log.csv"
    np.savetxt(path, np.column_stack([t_ms, acc, gyr]), delimiter=",", fmt="%.6f",
               header="time_ms,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z", comments="")
    r = run_trical("poses", path)
    assert r.returncode == 0, r.stderr
    assert "3 still intervals" in r.stdout and "100 Hz" in r.stdout


def test_motion_warning_without_static(tmp_path):
    # every row: the robust fit (the default, asked for by the moves' heavy tails) leaves the moving
    # readings out and says so, naming motion and --static; a plain fit measures the motion itself
    r = run_trical("calibrate", MPU_BUNDLED, "--sensor", "accel")
    assert r.returncode == 0
    assert "warning: outliers: the robust fit gave" in r.stderr and "taken in motion" in r.stderr
    assert "--static" in r.stderr
    r = run_trical("calibrate", MPU_BUNDLED, "--sensor", "accel", "--no-robust")
    assert r.returncode == 0
    assert "warning: motion: the accelerometer moved while recording" in r.stderr and "--static" in r.stderr
    # a log of still poses: no warning
    acc, _, truth, _ = synthetic_log(poses=12)
    path = tmp_path / "still.csv"
    np.savetxt(path, np.concatenate([acc[s:e] for s, e in truth]), delimiter=",",
               header="ax,ay,az", comments="")
    r = run_trical("calibrate", path, "--sensor", "accel")
    assert r.returncode == 0 and "moved" not in r.stderr, r.stderr


def test_static_with_no_still_interval_is_refused(tmp_path):
    rng = np.random.default_rng(1)
    path = tmp_path / "tumbling.csv"
    np.savetxt(path, COUNTS * directions(rng, 2000), delimiter=",",
               header="ax,ay,az", comments="")
    r = run_trical("calibrate", path, "--sensor", "accel", "--static", "--rate", 100)
    assert r.returncode == 3 and "no still interval" in r.stderr and "--columns" in r.stderr
