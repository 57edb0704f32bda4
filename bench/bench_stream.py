"""The stream calibrator's accuracy against calibrating every reading, and against thinning a
buffer of the same size by arrival (first come) or at random.

Each data set: a synthetic magnetometer (bench/synthetic.py: soft iron up to 2:1, hard iron up to
3x the field), 5000 readings, 1 % noise. Accuracy is the RMS of |calibrated| - 1 on 20000 fresh
readings over the true calibration's (the noise floor). Three recordings: directions uniform on the
sphere; a user who dwelt: 80 % of the readings within 25 degrees of one direction; and an offset
drifting by 10 % of the field over the recording (fresh readings are of its middle state: a subset
of the latest readings calibrates the end state, 5 % away).
Prints a table; asserts nothing.

    python bench/bench_stream.py
"""
from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synthetic as syn  # noqa: E402

import trical  # noqa: E402
from trical import _trical  # noqa: E402


def fresh(cal, sensor, sigma):
    rng = np.random.default_rng(12345)
    n = syn.directions(rng, 20000)
    e = sigma * rng.standard_normal(n.shape)
    y = n @ sensor.T.T + sensor.h + e
    floor = np.sqrt(np.mean((np.linalg.norm((n @ sensor.T.T + e) @ sensor.M_true.T, axis=1) - 1) ** 2))
    return float(np.sqrt(np.mean((np.linalg.norm(cal.apply(y), axis=1) - 1) ** 2)) / floor)


def main():
    sigma, seeds = 0.01, 20
    # the capacity of a 4 KiB stream in the float build (12 bytes a reading, its cell and its key), and
    # the Python default
    float_capacity = int((_trical.STREAM_DEFAULT_BYTES - _trical.STREAM_STATE_BYTES) // 15)
    print(f"{seeds} sensors, 5000 readings, noise {sigma:.0%}; RMS on fresh readings / noise floor (mean, max)\n")
    print("| recording | all readings | stream 4 KiB float (%d) | random %d | first come %d | StreamCalibrator default, double (%d) |"
          % (float_capacity, float_capacity, float_capacity, trical.StreamCalibrator("mag").capacity))
    print("|---|---|---|---|---|---|")
    for name, dwell, drift in (("uniform sphere", 0.0, 0.0), ("80 % dwelt in 25 degrees", 0.8, 0.0),
                               ("offset drifting 10 % of the field", 0.0, 0.1)):
        rows = {k: [] for k in ("all", "stream", "random", "first", "stream_d")}
        for seed in range(seeds):
            rng = np.random.default_rng(seed)
            s = syn.make_sensor("mag", rng)
            k = int(dwell * 5000)
            n = np.vstack([syn.directions(rng, k, 25) @ syn.random_rotation(rng).T, syn.directions(rng, 5000 - k)])
            n = n[rng.permutation(5000)] if dwell == 0 else n  # the dwelling comes first
            y = syn.readings(s, n, sigma, rng)
            if drift:  # the offset moves linearly over the recording: fresh readings are of its middle
                y += np.linspace(-0.5, 0.5, 5000)[:, None] * drift * syn.random_rotation(rng)[0]
            rows["all"].append(fresh(trical.calibrate(y, sensor="mag"), s, sigma))
            sc = trical.StreamCalibrator("mag", capacity=float_capacity).add(y)
            rows["stream"].append(fresh(sc.calibrate(force=True), s, sigma))
            idx = np.sort(rng.choice(5000, float_capacity, replace=False))
            rows["random"].append(fresh(trical.calibrate(y[idx], sensor="mag", force=True), s, sigma))
            try:
                rows["first"].append(fresh(trical.calibrate(y[:float_capacity], sensor="mag", force=True), s, sigma))
            except trical.CalibrationError:
                rows["first"].append(np.inf)
            rows["stream_d"].append(fresh(trical.StreamCalibrator("mag").add(y).calibrate(force=True), s, sigma))
        cell = lambda v: f"{np.mean(v):.4g} ({np.max(v):.4g})"  # noqa: E731
        print(f"| {name} | {cell(rows['all'])} | {cell(rows['stream'])} | {cell(rows['random'])} | "
              f"{cell(rows['first'])} | {cell(rows['stream_d'])} |")


if __name__ == "__main__":
    main()
