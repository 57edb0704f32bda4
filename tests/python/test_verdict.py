"""Judging a calibration (DESIGN.md): translation invariance, reduced models, uncertainty, and
the verdict with its reasons, each triggered by a case built for it beside a near miss.

Evidence, not regression values: the truths are synthetic (known T, h, directions) and the
z-score test compares the reported standard errors with the spread over seeded repetitions.
"""

import json

import numpy as np
import pytest

import trical
from conftest import run_trical

from synthetic import directions, six_poses, yaw_only  # bench/synthetic.py, the evidence script's generators


def polar(A):
    U, s, Vt = np.linalg.svd(A)
    return Vt.T @ np.diag(s) @ Vt


def sensor_truth(rng, kind):
    T = np.eye(3) + rng.uniform(-0.05, 0.05, (3, 3))
    h = rng.uniform(-0.3, 0.3, 3)
    if kind == "mag":
        T = T @ np.diag([1.2, 0.9, 1.0])
        h = 5 * h
    return T, h


def readings(rng, T, h, n_dirs, sigma):
    return n_dirs @ T.T + h + sigma * rng.standard_normal(n_dirs.shape)


def codes(cal, refusing=None):
    return {r.code for r in cal.reasons if refusing is None or r.refuses == refusing}


# ----------------------------------------------------------------- translation invariance


@pytest.mark.parametrize("sensor", ["accel", "mag"])
@pytest.mark.parametrize("method", ["paper", "quartic", "ellipsoid", "gn", "ml"])
def test_translation_invariance(sensor, method):
    """calibrate(y + c) == calibrate(y) with offset b + c, for an offset 14x the field (a raw
    ADC). The sphere-fit centre moves with the data, so the scaled problem is the same up to
    the rounding of y + c: relative 1e-9 (double, |c| / field = 14; descents stop on a relative
    decrease of 100 eps, whose position moves by about sqrt of that, 1e-6 of the noise)."""
    rng = np.random.default_rng(3)
    T, h = sensor_truth(rng, sensor)
    n = 60 if method in ("paper", "quartic") else 400
    y = readings(rng, T, h, directions(rng, n), 0.005) * 1000
    c = np.array([14000.0, -9000.0, 5000.0])
    kw = dict(sensor=sensor, method=method, model="full", force=True)
    a = trical.calibrate(y, **kw)
    b = trical.calibrate(y + c, **kw)
    tol = 1e-6 if method in ("paper", "quartic") else 1e-9
    np.testing.assert_allclose(b.matrix, a.matrix, rtol=0, atol=tol * np.abs(a.matrix).max())
    np.testing.assert_allclose(b.offset - c, a.offset, rtol=0, atol=tol * 1000 * 14)
    assert a.verdict == b.verdict and codes(a) == codes(b)


def test_raw_adc_accelerometer_is_calibrated():
    """Offset 14x the field, readings in counts (an unsigned ADC): calibrated, not refused."""
    rng = np.random.default_rng(9)
    T, h = sensor_truth(rng, "accel")
    y = np.round(readings(rng, T, h, directions(rng, 300), 0.005) * 1000 + 14000)
    cal = trical.calibrate(y, sensor="accel")
    assert cal.verdict == "good" and cal.model == "full", cal.reasons
    assert cal.metrics["magnitude_rms_after"] < 0.007  # noise 0.5 % (+ rounding of 1 count)


def test_mpu6050_static_means_shifted_by_half_a_g(shared_data):
    """The MPU-6050's ten static means and the same shifted by +0.5 g on every axis calibrate
    alike: offsets differ by the shift, matrices agree to rounding."""
    from trical.io import read_readings

    path = shared_data / "suarez_mpu6050_multipos" / "example_data_calibration.csv"
    y = read_readings(str(path)).data
    starts, ends = np.loadtxt(path.parent / "reference_static_intervals.csv", delimiter=",").astype(int)
    means = np.array([y[a:b + 1].mean(axis=0) for a, b in zip(starts, ends)])
    shift = 0.5 * 16384  # +-2 g range: 16384 counts per g
    a = trical.calibrate(means, sensor="accel", force=True)
    b = trical.calibrate(means + shift, sensor="accel", force=True)
    np.testing.assert_allclose(b.matrix, a.matrix, rtol=0, atol=1e-9 * np.abs(a.matrix).max())
    np.testing.assert_allclose(b.offset - shift, a.offset, rtol=0, atol=1e-6 * 16384)
    assert a.model == b.model and a.verdict == b.verdict
    assert a.metrics["magnitude_rms_after"] < 0.01 * a.metrics["magnitude_rms_before"] + 1e-3


# ------------------------------------------------------------------------- uncertainty


@pytest.mark.parametrize("sensor, method, cap", [("accel", "gn", 180), ("accel", "gn", 120),
                                                 ("mag", "ml", 180), ("mag", "ml", 120)])
def test_standard_errors_match_the_spread(sensor, method, cap):
    """Over 200 seeded data sets (N = 300, 1 % noise), the RMS of (estimate - truth) / standard
    error lies in [0.8, 1.25] for each of the 12 entries of M and b. With 200 draws the RMS of
    unit normals has a standard deviation of 1/sqrt(400) = 0.05: the interval is +-4 of those
    around 1, allowing the ~10 % that a linearised covariance may be off at 1 % noise."""
    rng0 = np.random.default_rng(42)
    T, h = sensor_truth(rng0, sensor)
    M_true = polar(np.linalg.inv(T))
    z = []
    for k in range(200):
        rng = np.random.default_rng(k)
        y = readings(rng, T, h, directions(rng, 300, cap), 0.01)
        cal = trical.calibrate(y, sensor=sensor, method=method, model="full", force=True)
        z.append(np.concatenate([((cal.matrix - M_true) / cal.uncertainty_matrix).ravel(),
                                 (cal.offset - h) / cal.uncertainty_offset]))
    rms = np.sqrt(np.mean(np.square(z), axis=0))
    assert np.all((rms >= 0.8) & (rms <= 1.25)), np.round(rms, 3)


def _sym_sqrt(S):
    w, V = np.linalg.eigh(S)
    return (V * np.sqrt(w)) @ V.T


def _upper(A):
    """R of A = Q R with a positive diagonal."""
    Q, R = np.linalg.qr(A)
    return np.diag(np.sign(np.diag(R))) @ R


@pytest.mark.parametrize("canonical", ["symmetric", "upper_triangular"])
@pytest.mark.parametrize("sensor", ["accel", "mag"])
def test_standard_errors_equal_a_propagation_written_here(sensor, canonical):
    """The core's closed-form standard errors (uncertainty.c) against an oracle in numpy, at the
    core's solution: r_k = |A (y_k - b)| - 1 in A symmetric (6 parameters) and b, Cov = sigma^2
    (J^T J)^-1 with sigma^2 = sum r^2 / (N - 9), carried to the canonical M by central
    differences of A -> M (M = A, or R of A = Q R). The same quantity in other coordinates, so
    equal to rounding and the differences' error: 1e-5 relative."""
    rng = np.random.default_rng(7)
    T, h = sensor_truth(rng, sensor)
    y = readings(rng, T, h, directions(rng, 300, 120), 0.01)
    cal = trical.calibrate(y, sensor=sensor, method="gn", model="full", canonical=canonical, force=True)
    A = cal.matrix if canonical == "symmetric" else _sym_sqrt(cal.matrix.T @ cal.matrix)
    b = cal.offset
    d = y - b
    w = d @ A.T
    norm = np.linalg.norm(w, axis=1)
    u = w / norm[:, None]
    pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
    J = np.column_stack([u[:, i] * d[:, j] + (u[:, j] * d[:, i] if i != j else 0) for i, j in pairs] +
                        [-(u @ A)[:, i] for i in range(3)])
    r = norm - 1
    cov = np.sum(r ** 2) / (len(y) - 9) * np.linalg.inv(J.T @ J)

    def outputs(p):
        S = np.zeros((3, 3))
        for (i, j), v in zip(pairs, p[:6]):
            S[i, j] = S[j, i] = v
        M = S if canonical == "symmetric" else _upper(S)
        return np.concatenate([M.ravel(), p[6:]])

    p0 = np.concatenate([[A[i, j] for i, j in pairs], b])
    G = np.empty((12, 9))
    for k in range(9):
        step = 1e-6 * max(abs(p0[k]), 1e-3 * np.max(np.abs(p0[:6])))
        e = np.zeros(9)
        e[k] = step
        G[:, k] = (outputs(p0 + e) - outputs(p0 - e)) / (2 * step)
    se = np.sqrt(np.diag(G @ cov @ G.T))
    want = np.concatenate([cal.uncertainty_matrix.ravel(), cal.uncertainty_offset])
    structural_zero = se < 1e-12 * np.max(se)  # the upper form's entries below its diagonal
    assert np.all(want[structural_zero] == 0)
    np.testing.assert_allclose(want[~structural_zero], se[~structural_zero], rtol=1e-5)


# ------------------------------------------------------------------------------ models


def test_six_poses_auto_takes_diagonal_and_full_is_undetermined():
    """Six static faces, 200 noisy readings each: the cross-coupling is seen only through
    the noise (reading_se about 1), so full is refused as undetermined, and auto takes the
    diagonal model, which recovers the per-axis scales and offsets to the noise."""
    rng = np.random.default_rng(6)
    T = np.diag([1.03, 0.97, 1.01])
    h = np.array([0.02, -0.03, 0.01])
    y = readings(rng, T, h, six_poses(rng, 200), 0.003)
    with pytest.raises(trical.RefusedError) as e:
        trical.calibrate(y, sensor="accel", model="full")
    assert "undetermined" in {r.code for r in e.value.reasons if r.refuses}
    assert e.value.calibration.metrics["reading_se"] > 0.7
    # The core's record says which test fired (one constraint a pose), and the message quotes it.
    message = next(r.message for r in e.value.reasons if r.code == "undetermined")
    assert message.startswith("6 static poses for the full model's 9 parameters"), message
    cal = trical.calibrate(y, sensor="accel")
    assert cal.model == "diagonal" and cal.verdict == "good", cal.reasons
    # 1200 readings at 0.3 % noise: se of a scale ~ 0.003 / sqrt(200): 5 se = 1e-3
    np.testing.assert_allclose(np.diag(cal.matrix), 1 / np.diag(T), atol=1.2e-3)
    np.testing.assert_allclose(cal.offset, h, atol=1.2e-3)
    assert np.count_nonzero(cal.matrix - np.diag(np.diag(cal.matrix))) == 0


@pytest.mark.parametrize("model", ["diagonal", "offset"])
@pytest.mark.parametrize("method", ["gn", "ml", "ellipsoid"])
def test_reduced_models_recover_their_truth(model, method):
    rng = np.random.default_rng(11)
    T = np.diag([1.1, 0.9, 1.0]) if model == "diagonal" else 1.05 * np.eye(3)
    h = np.array([0.4, -0.2, 0.1])
    y = readings(rng, T, h, directions(rng, 2000), 0.01)
    cal = trical.calibrate(y, sensor="mag", method=method, model=model)
    assert cal.model == model
    # 2000 readings at 1 %: standard errors ~ 0.01 * sqrt(5 / 2000) = 5e-4; 6 se
    np.testing.assert_allclose(cal.matrix, np.linalg.inv(T), atol=3e-3)
    np.testing.assert_allclose(cal.offset, h, atol=3e-3)


# ------------------------------------------------------------------------ the reasons


def test_blob_is_refused_and_a_120_degree_cap_is_not():
    rng = np.random.default_rng(1)
    T, h = sensor_truth(rng, "mag")
    blob = readings(rng, T, h, directions(rng, 2000, 10), 0.01)
    with pytest.raises(trical.RefusedError) as e:
        trical.calibrate(blob, sensor="mag")
    assert {r.code for r in e.value.reasons if r.refuses} & {"undetermined", "coverage", "collapsed"}
    cap = readings(rng, T, h, directions(rng, 2000, 120), 0.01)
    cal = trical.calibrate(cap, sensor="mag")
    assert cal.verdict != "refused" and cal.model == "full"


def test_nothing_refused_on_caps_of_120_degrees_and_full_spheres():
    """100 seeded 120-degree caps and 100 full spheres, both sensors' defaults, N from 30 to
    3000 and noise 0.1-2 %: no refusal (the first rule's other half)."""
    refused = []
    for seed in range(100):
        rng = np.random.default_rng(1000 + seed)
        sensor = "accel" if seed % 2 else "mag"
        T, h = sensor_truth(rng, sensor)
        for cap in (120, 180):
            n = int(rng.choice([30, 100, 300, 3000]))
            sigma = float(rng.choice([0.001, 0.005, 0.01, 0.02]))
            y = readings(rng, T, h, directions(rng, n, cap), sigma) * 1000
            cal = trical.calibrate(y, sensor=sensor, force=True)
            if cal.verdict == "refused":
                refused.append((seed, sensor, cap, n, sigma, [r.code for r in cal.reasons]))
    assert not refused, refused


def test_yaw_only_is_planar_and_the_near_miss_is_not():
    rng = np.random.default_rng(2)
    T, h = sensor_truth(rng, "mag")
    y = readings(rng, T, h, yaw_only(rng, 2000, 3), 0.01)
    cal = trical.calibrate(y, sensor="mag", model="full", force=True)
    assert cal.verdict == "refused" and "planar" in codes(cal, refusing=True)
    auto = trical.calibrate(y, sensor="mag", force=True)  # no smaller model is determined either
    assert auto.verdict == "refused" and "planar" in codes(auto, refusing=True)
    near = readings(rng, T, h, yaw_only(rng, 2000, 45, inclination_deg=0), 0.01)
    cal = trical.calibrate(near, sensor="mag")
    assert "planar" not in codes(cal) and cal.verdict != "refused"


def test_sliding_log_is_refused():
    """A magnetometer that barely turned (3-degree blob) behind a hard-iron offset 2x the field:
    the calibration that once came out 56x worse than raw is refused."""
    rng = np.random.default_rng(4)
    T, h = sensor_truth(rng, "mag")
    y = readings(rng, T, np.array([2.0, -1.0, 0.5]), directions(rng, 3000, 3), 0.01) * 400
    for method in ("ml", "gn"):
        with pytest.raises(trical.RefusedError):
            trical.calibrate(y, sensor="mag", method=method)


def test_outliers_are_flagged_and_clean_data_are_not():
    rng = np.random.default_rng(5)
    T, h = sensor_truth(rng, "mag")
    y = readings(rng, T, h, directions(rng, 3000), 0.01)
    assert "outliers" not in codes(trical.calibrate(y, sensor="mag"))
    bad = y.copy()
    idx = rng.choice(len(y), 60, replace=False)  # 2 %, moved by half the field
    bad[idx] += 0.5 * rng.standard_normal((60, 3))
    cal = trical.calibrate(bad, sensor="mag", force=True)
    assert "outliers" in codes(cal) and cal.verdict != "good"
    # by default the heavy tails brought the robust fit: the moved readings have weight 0, said so (not
    # all 60: a reading moved along the sphere's surface changes |reading| little and keeps its weight)
    assert cal.robust and 40 <= cal.rejected <= 65
    message = [r.message for r in cal.reasons if r.code == "outliers"][0]
    assert "gave" in message and "weight 0" in message and "--robust" not in message
    plain = trical.calibrate(bad, sensor="mag", force=True, robust=False)
    message = [r.message for r in plain.reasons if r.code == "outliers"][0]
    assert "heavy-tailed" in message and "--robust" in message  # the remedy, where the method has it
    quartic = trical.calibrate(bad, sensor="mag", method="quartic", force=True, robust=False)
    assert all("--robust" not in r.message for r in quartic.reasons)


def test_clipping_at_int16_rails():
    rng = np.random.default_rng(7)
    T, h = sensor_truth(rng, "accel")
    y = readings(rng, T, h, directions(rng, 3000), 0.005)
    fine = np.round(y * 30000)
    assert "clipping" not in codes(trical.calibrate(fine, sensor="accel"))
    clipped = np.clip(np.round(y * 34000), -32768, 32767)  # a few % beyond the rails
    cal = trical.calibrate(clipped, sensor="accel", force=True, robust=False)
    assert "clipping" in codes(cal) and cal.clipped > 0 and cal.verdict != "good"
    assert "--robust" in [r.message for r in cal.reasons if r.code == "clipping"][0]
    for robust in (True, None):  # forced, and by default (the rails ask for it)
        kw = {} if robust is None else {"robust": robust}
        cal = trical.calibrate(clipped, sensor="accel", force=True, **kw)
        assert cal.robust and "clipping" in codes(cal) and cal.verdict != "good"
        assert all("--robust" not in r.message for r in cal.reasons)


@pytest.mark.parametrize("counts", [30, 100, 300])
def test_a_coarse_sensor_is_not_clipping(counts):
    """Tens to hundreds of counts per unit field (a 10-bit accelerometer, a 14-bit magnetometer):
    several readings share each axis' extreme value by chance, and six static poses pile theirs
    there, but no rail cut anything off. Regression for the 1 %-of-the-range band alone, which
    called 20-100 % of these spheres clipped (README, "clipping")."""
    rng = np.random.default_rng(counts)
    for seed in range(5):
        T, h = sensor_truth(rng, "mag")
        y = np.round(readings(rng, T, h, directions(rng, 3000), 0.5 / counts) * counts)
        cal = trical.calibrate(y, sensor="mag")
        assert cal.clipped == 0 and "clipping" not in codes(cal), (seed, cal.reasons)
    T, h = sensor_truth(rng, "accel")
    poses = np.round(readings(rng, T, h, six_poses(rng, 200), 1.0 / counts) * counts)
    cal = trical.calibrate(poses, sensor="accel")
    assert cal.clipped == 0 and "clipping" not in codes(cal)


def test_the_rails_of_a_coarse_sensor_are_clipping():
    """The same sensor at 100 counts per field, whose rails sit at 95 % of each axis' extent
    (2.5 % of the readings beyond each): the rails are found, though every extreme is a pile."""
    rng = np.random.default_rng(11)
    for seed in range(5):
        T, h = sensor_truth(rng, "mag")
        y = readings(rng, T, h, directions(rng, 3000), 0.005) * 100
        extent = np.linalg.norm(T, axis=1) * 100
        lo, hi = np.round(100 * h - 0.95 * extent), np.round(100 * h + 0.95 * extent)
        cal = trical.calibrate(np.clip(np.round(y), lo, hi), sensor="mag", force=True)
        assert cal.clipped > 0 and "clipping" in codes(cal) and cal.verdict != "good", seed


def static_poses(rng, T, h, k, per=300, sigma=0.002):
    return np.repeat(directions(rng, k), per, axis=0) @ T.T + h + sigma * rng.standard_normal((k * per, 3))


def test_fewer_static_poses_than_parameters_never_give_the_full_model():
    """Eight still poses are eight constraints for the full model's nine parameters: what fits them
    is undetermined, however small the noise makes its standard errors (a pose: directions within
    5 degrees). The oracle: from seven or eight poses a full model comes out refused, never good or
    usable. Twelve poses determine it: the full model, good or usable, never refused."""
    rng = np.random.default_rng(31)
    for seed in range(10):
        T, h = sensor_truth(rng, "accel")
        for k in (7, 8):
            cal = trical.calibrate(static_poses(rng, T, h, k), sensor="accel", force=True)
            assert cal.model != "full" or cal.verdict == "refused", (seed, k, cal.verdict)
        cal = trical.calibrate(static_poses(rng, T, h, 12), sensor="accel", force=True)
        assert cal.model == "full" and cal.verdict != "refused", (seed, cal.model, cal.reasons)


def test_an_accelerometer_log_on_part_of_the_sphere_is_pointed_to_ml():
    rng = np.random.default_rng(22)
    T, h = sensor_truth(rng, "accel")
    y = readings(rng, T, h, directions(rng, 1000, 75), 0.01)
    message = [r.message for r in trical.calibrate(y, sensor="accel", method="gn", force=True).reasons
               if r.code == "coverage"][0]
    assert "--method ml" in message
    assert all("--method ml" not in r.message for r in trical.calibrate(y, sensor="accel", method="ml").reasons)


def test_units_mismatch_is_flagged():
    rng = np.random.default_rng(8)
    T, h = sensor_truth(rng, "mag")
    y = readings(rng, T, h, directions(rng, 2000), 0.01)
    ok = trical.calibrate(y * 48, sensor="mag", units="uT")  # 48 uT: plausible
    assert "field_implausible" not in codes(ok) and ok.input_unit == "uT"
    bad = trical.calibrate(y * 480, sensor="mag", units="uT")  # the readings were in mG
    assert "field_implausible" in codes(bad) and bad.verdict == "usable"
    assert "check --units" in [r for r in bad.reasons if r.code == "field_implausible"][0].message
    with pytest.raises(ValueError, match="magnetometer"):
        trical.calibrate(y, sensor="accel", units="uT")


def test_not_converged_is_usable_not_good():
    rng = np.random.default_rng(9)
    T, h = sensor_truth(rng, "mag")
    y = readings(rng, T, h, directions(rng, 500), 0.01)
    cal = trical.calibrate(y, sensor="mag", method="paper", max_iterations=3, force=True)
    assert not cal.converged and "not_converged" in codes(cal) and cal.verdict != "good"


# -------------------------------------------------------------------------- the command


def test_cli_refused_exits_3_and_writes_nothing_unless_forced(tmp_path):
    rng = np.random.default_rng(10)
    T, h = sensor_truth(rng, "mag")
    path = tmp_path / "blob.csv"
    np.savetxt(path, readings(rng, T, h, directions(rng, 2000, 10), 0.01) * 400, delimiter=",")
    out, header = tmp_path / "p.json", tmp_path / "p.h"
    r = run_trical("calibrate", path, "--sensor", "mag", "--output", out, "--header", header)
    assert r.returncode == 3 and "Traceback" not in r.stderr
    assert "verdict: REFUSED" in r.stdout and "--force" in r.stderr
    assert not out.exists() and not header.exists()
    r = run_trical("calibrate", path, "--sensor", "mag", "--output", out, "--force")
    assert r.returncode == 3 and out.exists()
    d = json.loads(out.read_text())
    assert d["verdict"] == "refused" and all({"code", "message"} <= set(x) for x in d["reasons"])


def test_cli_require_good_and_usable_warnings(tmp_path):
    rng = np.random.default_rng(12)
    T, h = sensor_truth(rng, "accel")
    path = tmp_path / "hemi.csv"
    np.savetxt(path, readings(rng, T, h, directions(rng, 2000, 90), 0.005), delimiter=",")
    r = run_trical("calibrate", path, "--sensor", "accel", "--output", tmp_path / "a.json")
    assert r.returncode == 0 and "verdict: USABLE" in r.stdout
    assert "warning: coverage: no readings within" in r.stderr and "pointing up" in r.stderr
    r = run_trical("calibrate", path, "--sensor", "accel", "--require", "good", "--output", tmp_path / "b.json")
    assert r.returncode == 3 and not (tmp_path / "b.json").exists()


def test_json_carries_the_judgment(tmp_path):
    rng = np.random.default_rng(13)
    T, h = sensor_truth(rng, "mag")
    cal = trical.calibrate(readings(rng, T, h, directions(rng, 1000, 90), 0.01), sensor="mag", units="gauss")
    path = tmp_path / "c.json"
    cal.save(path)
    d = json.loads(path.read_text())
    for key in ("model", "verdict", "reasons", "coverage", "uncertainty", "field_magnitude", "rejected"):
        assert key in d, key
    assert set(d["coverage"]) >= {"fraction", "cells", "missing"} and d["coverage"]["cells"] == 106
    assert np.array(d["uncertainty"]["matrix"]).shape == (3, 3)
    back = trical.Calibration.load(path)
    assert back.verdict == cal.verdict and back.reasons == cal.reasons and back.model == cal.model
    np.testing.assert_array_equal(back.uncertainty_matrix, cal.uncertainty_matrix)
    assert "center" not in d and "scale" not in d  # the prescaling lives under "solver"


def test_motion_is_measured_about_the_centre():
    """A slow tumble of a still accelerometer: its |y - centre| hardly moves within blocks, so a
    raw ADC's offset 14x the field (|y| then moves with every turn) gives no motion reason."""
    rng = np.random.default_rng(14)
    T, h = sensor_truth(rng, "accel")
    t = np.linspace(0, 1, 6000)
    n = np.column_stack([np.cos(6 * np.pi * t) * np.cos(2 * np.pi * t), np.sin(6 * np.pi * t) * np.cos(2 * np.pi * t),
                         np.sin(2 * np.pi * t)])
    y = readings(rng, T, h, n, 0.002)
    a = trical.calibrate(y, sensor="accel")
    b = trical.calibrate(y + 14.0, sensor="accel")
    assert "motion" not in codes(a) and "motion" not in codes(b)
    assert b.metrics["motion"] == pytest.approx(a.metrics["motion"], rel=1e-6)


def test_advice_reads_well_for_a_direction_between_axes():
    from trical.verdict import _turn

    assert _turn("accel", "+z") == "hold the device still with its +z axis pointing up"
    assert "with the direction between +x and -z pointing up" in _turn("accel", "between +x and -z")
