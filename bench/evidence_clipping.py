"""The evidence behind the clipping reason's rules (README, "Verdicts and reasons": clipping).

Quantised magnetometer spheres (field radius r counts, noise sigma counts, 5 % random soft iron,
an offset of 0.2 r per axis), 20 seeds per row: how often clean readings are called clipped, and
how often readings whose every axis is clipped at 95 % of its extent (2.5 % of the readings
beyond each rail) are. Asserts nothing; prints a table.

    python bench/evidence_clipping.py     # about a minute
"""
from __future__ import annotations

import numpy as np

import trical

SEEDS = 20


def sphere_readings(rng: np.random.Generator, n: int, r: float, sigma: float, rail: float = 0.0) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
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


def main() -> None:
    print(f"| r (counts) | N | sigma (counts) | clean, called clipped | rails at 95 %, found |")
    print("|---|---|---|---|---|")
    for r in (15, 30, 50, 100, 300, 1000):
        for n in (300, 3000):
            for sigma in (0.3, 1.0):
                print(f"| {r} | {n} | {sigma} | {clipped_fraction(r, n, sigma, 0):.2f} | "
                      f"{clipped_fraction(r, n, sigma, 0.95):.2f} |", flush=True)


if __name__ == "__main__":
    main()
