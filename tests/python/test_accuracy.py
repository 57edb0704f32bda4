"""Accuracy of the second-order solvers against an independent reference and the truth.

The reference is scipy.optimize.least_squares on the `gn` cost, written with numpy/scipy
only (bench/reference.py shares no code with trical). Accuracy is judged the way a user
sees it: the RMS of |calibrated| - 1 on fresh readings of the same synthetic sensor.
"""
import numpy as np
import pytest

import trical
from reference import reference_fit  # bench/ (on the path: conftest.py)
from synthetic import calibration_error, directions, make_sensor, noise_floor, readings

SIGMA = 0.01
N = 300
FRESH = 20000
SEEDS = range(5)


def fresh_rms(M, b, fresh):
    cal = (fresh - b) @ M.T
    return float(np.sqrt(np.mean((np.linalg.norm(cal, axis=1) - 1) ** 2)))


def scenario(kind, cap_deg, seed):
    rng = np.random.default_rng([2024, seed, int(cap_deg), kind == "mag"])
    sensor = make_sensor(kind, rng)
    y = readings(sensor, directions(rng, N, cap_deg), SIGMA, rng)
    fresh_dirs = directions(rng, FRESH, cap_deg)
    return sensor, y, readings(sensor, fresh_dirs, SIGMA, rng), noise_floor(sensor, fresh_dirs, SIGMA)


@pytest.mark.parametrize("kind", ["accel", "mag"])
@pytest.mark.parametrize("cap_deg", [180.0, 120.0])
@pytest.mark.parametrize("method", ["gn", "ml"])
def test_within_five_percent_of_scipy_reference(kind, cap_deg, method):
    """Mean fresh RMS over 5 seeds within 5 % of the reference's.

    Why 5 % can be asked of a mean over 5 data sets: with N = 300 a fitted calibration sits
    at about sigma sqrt(1 + 9/N) = 1.015 sigma on fresh data; estimators that reach the
    attainable accuracy differ there by the spread of the excess 0.015 sigma between data sets,
    i.e. at the per-mille level, and the 20000 fresh readings fix each RMS to about
    1/sqrt(2 * 20000) = 0.5 %. A solver that stopped early or converged elsewhere (a few % in
    the matrix) misses the band.
    """
    ours, ref = [], []
    for seed in SEEDS:
        sensor, y, fresh, _ = scenario(kind, cap_deg, seed)
        cal = trical.calibrate(y, sensor=kind, method=method)
        fit = reference_fit(y, kind)
        ours.append(fresh_rms(cal.matrix, cal.offset, fresh))
        ref.append(fresh_rms(fit["matrix"], fit["offset"], fresh))
    ratio = np.mean(ours) / np.mean(ref)
    assert abs(ratio - 1) <= 0.05, f"{method}: fresh RMS {np.mean(ours):.5f} vs reference {np.mean(ref):.5f}"


def test_gn_equals_reference_minimum():
    """`gn` and the reference minimize the same cost: run to working precision (no
    standard-error stop), the same calibration, up to the reference's tolerances (1e-12)
    times the conditioning, far below the noise (1e-2)."""
    for seed in SEEDS:
        sensor, y, _, _ = scenario("mag", 180.0, seed)
        cal = trical.calibrate(y, sensor="mag", method="gn", step_tolerance=0)
        fit = reference_fit(y, "mag")
        np.testing.assert_allclose(cal.matrix, fit["matrix"], rtol=0, atol=1e-7 * np.abs(fit["matrix"]).max())
        np.testing.assert_allclose(cal.offset, fit["offset"], rtol=0, atol=1e-7 * np.abs(fit["offset"]).max())


@pytest.mark.parametrize("kind", ["accel", "mag"])
def test_gn_default_stop_is_within_a_thousandth_of_a_standard_error(kind):
    """By default `gn` stops once its next step would move the parameters by less than
    1e-3 standard errors (step_tolerance). Measured with the reference's Jacobian at the
    reference's minimum, in the reference's parametrization (the same symmetric gauge):
    sqrt(dq^T J^T J dq / sigma^2), sigma^2 = cost / (N - 9). The distance left is about the
    step not taken, at most step / (1 - rho) for a convergence rate rho < 1/2: below 2e-3."""
    distances = []
    for seed in SEEDS:
        sensor, y, _, _ = scenario(kind, 180.0, seed)
        cal = trical.calibrate(y, sensor=kind, method="gn")
        fit = reference_fit(y, kind)
        H = cal.matrix * fit["scale"]
        v = H @ (cal.offset - fit["center"]) / fit["scale"]
        q = np.array([H[0, 0], H[1, 1], H[2, 2], H[0, 1], H[0, 2], H[1, 2], *v])
        dq, J = q - fit["q"], fit["jacobian"]
        distances.append(float(np.sqrt(dq @ (J.T @ J) @ dq / (fit["cost"] / (len(y) - 9)))))
    assert max(distances) <= 2e-3, distances


def test_ml_beats_gn_on_a_90_degree_cap():
    """Directions within 90 degrees of one axis, noise on the raw readings: the
    maximum-likelihood estimate is the better one. Over the benchmark's seeds ml's matrix
    error is 0.14-0.45 of gn's at N >= 2000; a mean over 5 seeds at N = 2000 must be below
    0.7 of gn's (the worst group of 5 seeds measured was 0.45)."""
    err = {"gn": [], "ml": []}
    for seed in SEEDS:
        rng = np.random.default_rng([90, seed])
        sensor = make_sensor("mag", rng)
        y = readings(sensor, directions(rng, 2000, 90.0), SIGMA, rng)
        for method in err:
            cal = trical.calibrate(y, sensor="mag", method=method)
            err[method].append(calibration_error(cal.matrix, cal.offset, sensor)[0])
    assert np.mean(err["ml"]) < 0.7 * np.mean(err["gn"]), err


@pytest.mark.parametrize("method", trical.METHODS)
def test_every_method_reaches_the_noise_floor_on_the_sphere(method):
    """Full sphere, N = 300, 1 % noise: every method within 10 % of sigma sqrt(1 + 9/N)
    relative to the floor the true calibration leaves (NOTES.md); the paper's descent included."""
    sensor, y, fresh, floor = scenario("mag", 180.0, 0)
    cal = trical.calibrate(y, sensor="mag", method=method)
    ratio = fresh_rms(cal.matrix, cal.offset, fresh) / floor
    assert ratio <= 1.1 * np.sqrt(1 + 9 / N), ratio
