"""The evidence behind the verdict's default thresholds (README, "Verdicts and reasons").

For families of synthetic data sets with known truth, and for the recordings in ../shared/data
when they are there, prints the statistic each threshold acts on (min / median / max over the
seeds) and how often each verdict came out. Asserts nothing; prints tables.

    python bench/evidence_verdict.py            # about a minute
    python bench/evidence_verdict.py --seeds 50 # more seeds per family
"""
from __future__ import annotations

import argparse
import os
import sys
from collections import Counter

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import synthetic as syn  # noqa: E402

import trical  # noqa: E402


def family(name, kind, make, seeds, model="auto"):
    """make(rng) -> unit directions (or raw readings with a 'raw' flag)."""
    stats, verdicts, models = [], Counter(), Counter()
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        sensor = syn.make_sensor(kind, rng)
        y = make(rng, sensor)
        try:
            cal = trical.calibrate(y, sensor=kind, model=model, force=True)
        except (trical.InputError, trical.CalibrationError) as e:
            verdicts["error: " + type(e).__name__] += 1
            continue
        m = cal.metrics
        stats.append((m["reading_se"], m["relative_se"], cal.coverage["gap_deg"], m["planar_ratio"],
                      m["residual_kurtosis"]))
        verdicts[cal.verdict + (":" + ",".join(sorted(r.code for r in cal.reasons)) if cal.reasons else "")] += 1
        models[cal.model] += 1
    s = np.array(stats) if stats else np.full((1, 5), np.nan)
    cols = []
    for j in range(5):
        col = s[:, j][np.isfinite(s[:, j])]
        cols.append("-" if col.size == 0 else f"{col.min():.3g}/{np.median(col):.3g}/{col.max():.3g}")
    print(f"| {name} | {model} | {' | '.join(cols)} | {dict(models)} | {dict(verdicts)} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    n = ap.parse_args().seeds
    print("statistics: min/median/max over seeds; reading_se (max_reading_se 0.7), relative_se "
          "(max_relative_se 0.05), gap_deg (coverage_gap_deg 70), planar_ratio (planar_ratio 0.05), "
          "kurtosis (outlier_kurtosis 10)\n")
    print("| family | model | reading_se | relative_se | gap_deg | planar_ratio | kurtosis | models | verdicts |")
    print("|---|---|---|---|---|---|---|---|---|")

    def cap(deg, N, sigma):
        return lambda rng, s: syn.readings(s, syn.directions(rng, N, deg), sigma, rng) * 1000

    for kind in ("accel", "mag"):
        for deg in (180, 120, 90, 60):
            for N, sigma in ((30, 0.01), (300, 0.01), (3000, 0.01), (300, 0.03)):
                family(f"{kind} cap {deg} deg, N {N}, noise {sigma:.0%}", kind, cap(deg, N, sigma), n)
        for deg in (10, 3):
            family(f"{kind} blob {deg} deg, N 3000, noise 1%", kind, cap(deg, 3000, 0.01), n)
    for per in (20, 200, 2000):
        for sigma in (0.001, 0.01):
            make = (lambda per, sigma: lambda rng, s: syn.readings(s, syn.six_poses(rng, per), sigma, rng))(per, sigma)
            family(f"accel six poses x {per}, noise {sigma:.1%}", "accel", make, n, model="full")
            family(f"accel six poses x {per}, noise {sigma:.1%}", "accel", make, n)
    for wob in (3, 10, 25, 45):
        make = (lambda wob: lambda rng, s: syn.readings(s, syn.yaw_only(rng, 2000, wob), 0.01, rng))(wob)
        family(f"mag yaw only, wobble {wob} deg", "mag", make, n)
    for frac in (0.005, 0.02, 0.05):
        def make(rng, s, frac=frac):
            y = syn.readings(s, syn.directions(rng, 3000), 0.01, rng)
            idx = rng.choice(len(y), int(frac * len(y)), replace=False)
            y[idx] += 0.5 * rng.standard_normal((len(idx), 3))
            return y
        family(f"mag full sphere, {frac:.1%} outliers", "mag", make, n)

    shared = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "data")
    if os.path.isdir(shared):
        from trical.io import read_readings

        print("\n| recording | sensor | verdict | model | reasons | reading_se | kurtosis | before -> after |")
        print("|---|---|---|---|---|---|---|---|")
        for rel, kind, cols, units in (
                ("ckexplorer_acc/acc_log.csv", "accel", None, "g"),
                ("ckexplorer_accmag/acc_mag_log.csv", "accel", "ax,ay,az", "g"),
                ("ckexplorer_accmag/acc_mag_log.csv", "mag", "mx,my,mz", "gauss"),
                ("imucal_annotated_raw/annotated_session.csv", "accel", "acc_x,acc_y,acc_z", None),
                ("suarez_mpu6050_multipos/example_data_calibration.csv", "accel", None, None),
                ("suarez_mpu6050_multipos/reference_calibrated_accel_avg_data.csv", "accel", None, "m/s^2"),
                ("suarez_qmc5883l_mag/filtered_raw_data.csv", "mag", None, None),
                ("suarez_qmc5883l_mag/noisy_raw_data.csv", "mag", None, None)):
            y = read_readings(os.path.join(shared, rel), cols).data
            cal = trical.calibrate(y, sensor=kind, units=units, force=True)
            m = cal.metrics
            print(f"| {rel} | {kind} | {cal.verdict} | {cal.model} | {', '.join(r.code for r in cal.reasons) or '-'} "
                  f"| {m['reading_se']:.3g} | {m['residual_kurtosis']:.3g} | {100 * m['magnitude_rms_before']:.3g} % -> "
                  f"{100 * m['magnitude_rms_after']:.3g} % |")


if __name__ == "__main__":
    main()
