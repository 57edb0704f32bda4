"""The alignment's evidence: on synthetic paired logs of an accelerometer and a magnetometer with a
known mounting rotation (bench/synthetic.py paired_log), is the estimated rotation within 2 standard
errors of the truth, and are its standard errors honest (the RMS of the errors over the standard
errors, z, near 1)?

Each set: `poses` still attitudes at random, held 1.5 s, joined by 1 s moves with 0.3 g of dynamic
acceleration; each sensor with its own scale, cross-coupling, offset (the magnetometer: soft iron
and hard iron up to 3x the field); the magnetometer turned 0.5-5 degrees about a random axis. The
accelerometer is calibrated from its still poses (trical.detect_static, then trical.calibrate), the
magnetometer from every reading, then trical.align. "Within 2 standard errors": the rotation error
about each axis at most 2 of its standard errors (95.4 % of them for honest normal errors; the
three axes' errors are correlated, so the share of sets with all three within is lower and is
shown beside it). The truth in the calibrated frames is U_a^T R U_m (synthetic.calibrated_mounting).

    python bench/evidence_align.py [--seeds 20]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import synthetic  # noqa: E402

import trical  # noqa: E402


#: name: (poses, sigma of the accelerometer and of the magnetometer, per unit field)
FAMILIES = {
    "8 poses": (8, 0.003, 0.005),
    "12 poses": (12, 0.003, 0.005),
    "24 poses": (24, 0.003, 0.005),
    "12 poses, 3x noise": (12, 0.009, 0.015),
    "24 poses, low noise": (24, 0.001, 0.002),
}


def rotation_error_deg(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """The small rotation taking the estimate to the truth, about x, y, z (degrees)."""
    D = truth @ estimate.T
    return np.degrees(np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]]) / 2)


def one_set(family: str, seed: int):
    poses, sa, sm = FAMILIES[family]
    rng = np.random.default_rng([seed, list(FAMILIES).index(family)])
    log = synthetic.paired_log(rng, poses, rng.uniform(0.5, 5.0), dip_deg=rng.uniform(20, 75), sigma_accel=sa,
                               sigma_mag=sm)
    still = trical.detect_static(log.accel, rate=log.rate)
    acc = trical.calibrate(still.means, sensor="accel", force=True)
    mag = trical.calibrate(log.mag, sensor="mag", force=True)
    a = trical.align(log.accel, log.mag, acc, mag, rate=log.rate)
    e = rotation_error_deg(a.rotation, synthetic.calibrated_mounting(log))
    z = e / np.asarray(a.rotation_se_deg)
    z_dip = (a.dip_deg - log.dip_deg) / a.dip_se_deg
    return a, z, z_dip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args()
    print("| family | sets | rotation within 2 SE (axes) | all three axes | dip within 2 SE | z RMS (rotation) | "
          "z RMS (dip) | angle SE (median, deg) | determined |")
    print("|---|---|---|---|---|---|---|---|---|")
    all_z, all_zd, all_sets = [], [], 0
    for family in FAMILIES:
        zs, zd, ses, det, sets = [], [], [], 0, 0
        for seed in range(args.seeds):
            a, z, z_dip = one_set(family, seed)
            zs.extend(z)
            zd.append(z_dip)
            sets += bool(np.all(np.abs(z) <= 2))
            ses.append(a.angle_se_deg)
            det += a.determined
        all_z.extend(zs)
        all_zd.extend(zd)
        all_sets += sets
        zs, zd = np.array(zs), np.array(zd)
        print(f"| {family} | {args.seeds} | {np.mean(np.abs(zs) <= 2):.1%} | {sets / args.seeds:.0%} | "
              f"{np.mean(np.abs(zd) <= 2):.0%} | {np.sqrt(np.mean(zs ** 2)):.2f} | {np.sqrt(np.mean(zd ** 2)):.2f} | "
              f"{np.median(ses):.3f} | {det}/{args.seeds} |")
    z, zd = np.array(all_z), np.array(all_zd)
    print(f"| all | {len(zd)} | {np.mean(np.abs(z) <= 2):.1%} | {all_sets / len(zd):.0%} | {np.mean(np.abs(zd) <= 2):.0%} | "
          f"{np.sqrt(np.mean(z ** 2)):.2f} | {np.sqrt(np.mean(zd ** 2)):.2f} | | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
