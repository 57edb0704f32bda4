"""The stream calibrator: bounded memory, a spatially spread subset, coverage at every step,
and accuracy close to calibrating every reading (synthetic truth: the noise floor)."""

import numpy as np
import pytest

import trical
from synthetic import directions
from trical import _trical


def sensor(rng):
    T = np.eye(3) + rng.uniform(-0.05, 0.05, (3, 3))
    return T @ np.diag([1.2, 0.9, 1.0]), rng.uniform(-1, 1, 3)


def fresh_error(cal, T, h, sigma):
    """RMS of |calibrated| - 1 on 20000 fresh readings, over the true calibration's floor."""
    rng = np.random.default_rng(99)
    n = directions(rng, 20000)
    e = sigma * rng.standard_normal(n.shape)
    y = n @ T.T + h + e
    M = np.linalg.inv(T)
    floor = np.sqrt(np.mean((np.linalg.norm((n @ T.T + e) @ M.T, axis=1) - 1) ** 2))
    return np.sqrt(np.mean((np.linalg.norm(cal.apply(y), axis=1) - 1) ** 2)) / floor


def test_memory_is_bounded_and_the_default_is_the_firmware_s():
    """The default keeps what a firmware's 4 KiB holds in float (238 readings: 512 bytes of state, then
    12 bytes a reading, its cell and its 16-bit key), in double here."""
    sc = trical.StreamCalibrator("mag")
    assert sc.capacity == trical.StreamCalibrator.DEFAULT_CAPACITY == 238
    assert sc.memory_bytes == _trical.stream_bytes(238)
    assert _trical.STREAM_DEFAULT_BYTES == 4096 and 512 + 15 * 238 <= 4096 < 512 + 15 * 239
    for bad in (True, 2.5, "300", 2 ** 64, 19):
        with pytest.raises(ValueError):
            trical.StreamCalibrator("mag", capacity=bad)
    assert trical.StreamCalibrator("mag", capacity=np.int64(50)).capacity == 50
    memory = sc.memory_bytes
    rng = np.random.default_rng(0)
    T, h = sensor(rng)
    for _ in range(20):
        sc.add(directions(rng, 1000) @ T.T + h)
    assert sc.memory_bytes == memory and sc.count == sc.capacity and sc.seen == 20000
    assert sc.readings.shape == (sc.capacity, 3)


def test_accuracy_within_5_percent_of_all_readings():
    """Full sphere, 5000 readings, 1 % noise, 10 sensors: the stream's calibration on fresh data
    within 1.05x of the one from all readings on average (both against the true calibration's
    floor: with N readings and 9 parameters the floor is reached to about sqrt(1 + 9/N), 1.033 at
    the double build's 135 readings in 4 KiB; one sensor's ratio scatters with the chi-square of
    its 9 parameters' errors, so only the mean is bounded)."""
    ratios = []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        T, h = sensor(rng)
        y = directions(rng, 5000) @ T.T + h + 0.01 * rng.standard_normal((5000, 3))
        sc = trical.StreamCalibrator("mag")
        for k in range(0, 5000, 7):  # as a device would: a few readings at a time
            sc.add(y[k:k + 7])
        ratios.append(fresh_error(sc.calibrate(), T, h, 0.01) / fresh_error(trical.calibrate(y, sensor="mag"), T, h, 0.01))
    assert np.mean(ratios) <= 1.05, ratios


def test_a_dwelling_user_is_thinned_evenly():
    """90 % of the readings from one 20-degree cap (the user dwelt there), 10 % over the
    sphere: the stream keeps the sphere (coverage near the whole) where first-come keeps the
    cap, and its calibration beats the first-come buffer's on fresh data."""
    rng = np.random.default_rng(5)
    T, h = sensor(rng)
    n = np.vstack([directions(rng, 9000, 20), directions(rng, 1000)])
    y = n @ T.T + h + 0.01 * rng.standard_normal(n.shape)
    sc = trical.StreamCalibrator("mag").add(y)
    assert sc.coverage["fraction"] > 0.9
    stream = fresh_error(sc.calibrate(), T, h, 0.01)
    assert stream < 1.1
    with pytest.raises(trical.RefusedError):
        trical.calibrate(y[:sc.capacity], sensor="mag")  # first-come: a 20-degree blob


def test_coverage_grows_as_the_device_turns():
    rng = np.random.default_rng(6)
    T, h = sensor(rng)
    sc = trical.StreamCalibrator("mag")
    sc.add(directions(rng, 300, 45) @ T.T + h + 0.005 * rng.standard_normal((300, 3)))
    partial = sc.coverage
    sc.add(directions(rng, 3000) @ T.T + h + 0.005 * rng.standard_normal((3000, 3)))
    assert partial["fraction"] < 0.35 < 0.9 < sc.coverage["fraction"]
    assert partial["gap_deg"] > 90 > sc.coverage["gap_deg"]
    assert sc.calibrate().verdict == "good"


def test_deterministic_and_refuses_bad_readings():
    rng = np.random.default_rng(7)
    T, h = sensor(rng)
    y = directions(rng, 3000) @ T.T + h
    a = trical.StreamCalibrator("mag", capacity=200).add(y)
    b = trical.StreamCalibrator("mag", capacity=200)
    for row in y:
        b.add(row)
    assert np.array_equal(a.readings, b.readings)
    bad = y[:5].copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="reading 3"):
        a.add(bad)
    assert a.seen == 3003
    with pytest.raises(ValueError, match="capacity"):
        trical.StreamCalibrator("mag", capacity=5)
    with pytest.raises(ValueError, match="sensor"):
        trical.StreamCalibrator("gyro")


def test_capacity_is_bounded_by_the_cells_counters():
    """Per-cell counts are 16 bits: capacities above 65535 are refused, not wrapped."""
    with pytest.raises(ValueError, match="from 20 to 65535"):
        trical.StreamCalibrator("mag", capacity=70000)
    assert trical.StreamCalibrator("mag", capacity=65535).capacity == 65535
