"""Robust estimation (src/weights.c) against plain least squares, on clean and contaminated data.

For each solver (ellipsoid, gn, ml) and sensor (mag, accel; full sphere, N readings, noise 1 %
of the field), a fraction of the readings (0, 1, 2, 5, 10 %) is replaced by gross outliers, in
equal thirds: all-zero rows (a dropped I2C read), a saturated axis (the reading's first axis at
the ADC's rail, 4 fields below the offset: an HMC5883L overflow), and disturbances (the true
reading scaled by 1.5 to 4: a magnet, a steel desk). Accuracy is the RMS of |calibrated| - 1 on
FRESH clean readings of the same sensor over the RMS the true calibration leaves there (1 = the
noise floor), the median over the seeds (force=True: refused calibrations are measured too, and
counted); time is the best of REPEATS runs, median over seeds.
Both robust=0 and robust=1 run on the same data in the same process, side by side.

    python bench/bench_robust.py [--seeds 5] [--n 2000]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import trical
from synthetic import directions, make_sensor, noise_floor, readings

FRESH = 20000
REPEATS = 5
FRACTIONS = (0.0, 0.01, 0.02, 0.05, 0.10)
SOLVERS = ("ellipsoid", "gn", "ml")


def contaminate(y: np.ndarray, sensor, fraction: float, rng: np.random.Generator) -> np.ndarray:
    y = y.copy()
    n = len(y)
    m = int(round(fraction * n))
    if m == 0:
        return y
    idx = rng.permutation(n)[:m]
    kinds = np.arange(m) % 3
    zero, rail, disturb = idx[kinds == 0], idx[kinds == 1], idx[kinds == 2]
    y[zero] = 0.0
    y[rail, 0] = sensor.h[0] - 4.0
    y[disturb] = sensor.h + (y[disturb] - sensor.h) * rng.uniform(1.5, 4.0, (len(disturb), 1))
    return y


def fit(y, kind, method, robust):
    best, cal, err = np.inf, None, None
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        try:
            cal = trical.calibrate(y, sensor=kind, method=method, robust=robust, force=True)
        except (trical.InputError, trical.CalibrationError) as e:
            err = str(e).splitlines()[0][:40]
            break
        best = min(best, time.perf_counter() - t0)
    return cal, best, err


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--n", type=int, default=2000)
    args = ap.parse_args(argv)
    print(f"N = {args.n}, noise 1 % of the field, full sphere, {args.seeds} seeds; accuracy = fresh RMS / noise floor "
          "(median), time in ms (median of the best of 5); rejected = readings of weight 0 (median)\n")
    print("| sensor | solver | outliers | plain accuracy | robust accuracy | plain ms | robust ms | time ratio | "
          "rejected | plain failed + refused | robust failed + refused |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for kind in ("mag", "accel"):
        for method in SOLVERS:
            for frac in FRACTIONS:
                acc = {0: [], 1: []}
                tms = {0: [], 1: []}
                failed = {0: 0, 1: 0}
                refused = {0: 0, 1: 0}
                rejected = []
                for seed in range(args.seeds):
                    rng = np.random.default_rng(1000 * seed + 7)
                    sensor = make_sensor(kind, rng)
                    y = readings(sensor, directions(rng, args.n), 0.01, rng)
                    y = contaminate(y, sensor, frac, rng)
                    fd = directions(rng, FRESH)
                    fresh = readings(sensor, fd, 0.01, rng)
                    floor = noise_floor(sensor, fd, 0.01)
                    for robust in (0, 1):
                        cal, t, err = fit(y, kind, method, robust)
                        if cal is None:
                            failed[robust] += 1
                            continue
                        out = (fresh - cal.offset) @ cal.matrix.T
                        acc[robust].append(float(np.sqrt(np.mean((np.linalg.norm(out, axis=1) - 1) ** 2))) / floor)
                        tms[robust].append(1e3 * t)
                        refused[robust] += cal.verdict == "refused"
                        if robust:
                            rejected.append(cal.rejected)

                def med(v):
                    return f"{np.median(v):.4g}" if v else "-"

                ratio = (f"{np.median(tms[1]) / np.median(tms[0]):.2f}" if tms[0] and tms[1] else "-")
                print(f"| {kind} | {method} | {100 * frac:g} % | {med(acc[0])} | {med(acc[1])} | {med(tms[0])} | "
                      f"{med(tms[1])} | {ratio} | {med(rejected)} | {failed[0]} + {refused[0]} | {failed[1]} + {refused[1]} |", flush=True)


if __name__ == "__main__":
    main()
