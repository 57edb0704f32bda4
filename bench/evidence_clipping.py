"""The evidence behind the clipping reason's rules (README, "Clipping").

1. Quantised magnetometer spheres (field radius r counts, noise sigma counts, 5 % random soft
   iron, an offset of 0.2 r per axis), 20 seeds per row: how often clean readings are called
   clipped, and how often readings whose every axis is clipped at 95 % of its extent (2.5 % of
   the readings beyond each rail) are.
2. Few readings, one axis clipped at one side (noise 0.5 count), 10 seeds per row: rails found,
   and how many calibrations still came out good.
3. Six static accelerometer poses (50 readings each, tilted at random by about 3-20 degrees),
   quantised, 20 seeds per row: how often they are called clipped.
Asserts nothing; prints tables.

    python bench/evidence_clipping.py     # a few seconds
"""
from __future__ import annotations

import os
import sys

import numpy as np

import trical

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import directions, six_poses  # noqa: E402

SEEDS = 20


def sphere_readings(rng: np.random.Generator, n: int, r: float, sigma: float, rail: float = 0.0) -> np.ndarray:
    v = directions(rng, n)
    A = np.eye(3) + 0.05 * rng.normal(size=(3, 3))
    b = 0.2 * r * rng.normal(size=3)
    y = v @ (A * r).T + b + rng.normal(scale=sigma, size=(n, 3))
    if rail:  # each axis' rails at rail times its extent
        extent = r * np.linalg.norm(A, axis=1)
        y = np.clip(y, np.round(b - rail * extent), np.round(b + rail * extent))
    return np.round(y)


def clipped_fraction(r: float, n: int, sigma: float, rail: float) -> float:
    hits = 0
    for seed in range(SEEDS):
        rng = np.random.default_rng(1000 * seed + n + int(r))
        cal = trical.calibrate(sphere_readings(rng, n, r, sigma, rail), sensor="mag", force=True)
        hits += cal.clipped > 0
    return hits / SEEDS


def one_rail(r: float, n: int, rail: float, seeds: int = 10):
    """(rails found, calibrations good) of n readings whose x axis is clipped at rail times its extent."""
    found = good = 0
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        v = rng.normal(size=(n, 3))
        v /= np.linalg.norm(v, axis=1)[:, None]
        A = np.eye(3) + 0.05 * rng.normal(size=(3, 3))
        b = 0.2 * r * rng.normal(size=3)
        y = v @ (A * r).T + b + rng.normal(scale=0.5, size=(n, 3))
        if rail:
            y[:, 0] = np.minimum(y[:, 0], np.round(b[0] + rail * r * np.linalg.norm(A[0])))
        cal = trical.calibrate(np.round(y), sensor="mag", force=True)
        found += cal.clipped > 0
        good += cal.verdict == "good"
    return found, good


def poses_clipped(counts: int, tilt_deg: float, seeds: int = 20) -> int:
    hits = 0
    for seed in range(seeds):
        rng = np.random.default_rng(seed + 100 * int(tilt_deg) + counts)
        d = six_poses(rng, 50, tilt_deg)
        T = np.eye(3) + 0.02 * rng.normal(size=(3, 3))
        h = 0.05 * rng.normal(size=3)
        y = np.round((d @ T.T + h + 0.003 * rng.normal(size=d.shape)) * counts)
        hits += trical.calibrate(y, sensor="accel", force=True).clipped > 0
    return hits


def main() -> None:
    print(f"| r (counts) | N | sigma (counts) | clean, called clipped | rails at 95 %, found |")
    print("|---|---|---|---|---|")
    for r in (15, 30, 50, 100, 300, 1000):
        for n in (300, 3000):
            for sigma in (0.3, 1.0):
                print(f"| {r} | {n} | {sigma} | {clipped_fraction(r, n, sigma, 0):.2f} | "
                      f"{clipped_fraction(r, n, sigma, 0.95):.2f} |", flush=True)
    print("\n| r (counts) | N | x rail at | rails found (of 10) | good (of 10) |")
    print("|---|---|---|---|---|")
    for r in (30, 100, 1000):
        for n in (50, 300):
            for rail in (0.0, 0.8, 0.9, 0.95):
                found, good = one_rail(r, n, rail)
                print(f"| {r} | {n} | {rail or '-'} | {found} | {good} |", flush=True)
    print("\n| counts per g | tilt (deg) | six poses called clipped (of 20) |")
    print("|---|---|---|")
    for counts in (30, 100, 300, 1000):
        for tilt in (3, 10, 20):
            print(f"| {counts} | {tilt} | {poses_clipped(counts, tilt)} |", flush=True)


if __name__ == "__main__":
    main()
