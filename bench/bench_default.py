"""The default's cost on clean data (issue 18: robust when the evidence asks for it, at most 1.3x the
plain fit), side by side in one run.

For each sensor and size (clean full-sphere logs along a hand's path, bench/families.py, noise
0.5 %), times trical.calibrate with the defaults (robust auto), with robust=False (the plain fit)
and with robust=True (always robust), best of REPEATS runs each, median over the seeds, and prints
the ratios default / plain and robust / plain, with how often the default chose the robust fit.
Asserts nothing.

    python bench/bench_default.py [--seeds 5]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import families as fam  # noqa: E402

import trical  # noqa: E402

REPEATS = 5


def best_time(y, kind, **kw):
    best, cal = np.inf, None
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        cal = trical.calibrate(y, sensor=kind, force=True, motion_window=25, **kw)
        best = min(best, time.perf_counter() - t0)
    return best, cal


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    print(f"trical {trical.__version__}; best of {REPEATS} runs, median over {args.seeds} seeds\n")
    print("| sensor | N | plain ms | default ms | robust ms | default / plain | robust / plain | default chose robust |")
    print("|---|---|---|---|---|---|---|---|")
    for kind in ("mag", "accel"):
        for n in (300, 3000, 30000):
            t = {"plain": [], "default": [], "robust": []}
            chose = 0
            for seed in range(args.seeds):
                y = fam.clean(kind, n=n)(np.random.default_rng(seed)).y
                t["plain"].append(best_time(y, kind, robust=False)[0])
                dt, cal = best_time(y, kind)
                t["default"].append(dt)
                chose += cal.robust
                t["robust"].append(best_time(y, kind, robust=True)[0])
            med = {k: float(np.median(v)) for k, v in t.items()}
            print(f"| {kind} | {n} | {1e3 * med['plain']:.3g} | {1e3 * med['default']:.3g} | {1e3 * med['robust']:.3g} "
                  f"| {med['default'] / med['plain']:.2f} | {med['robust'] / med['plain']:.2f} | {chose} of {args.seeds} |",
                  flush=True)


if __name__ == "__main__":
    main()
