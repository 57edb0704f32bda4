"""`ml` against `gn`, side by side in one run (issue 12).

    python bench/bench_ml.py            # N = 300, 3000, 1e5, 1e6; full sphere and 90-degree cap
    python bench/bench_ml.py --quick    # N = 300, 3000 only

Magnetometer data from bench/synthetic.py (soft iron up to 2:1, hard iron up to 3x the field),
1 % noise. For each data set both methods run through `trical.calibrate` in this process, in
alternation (a round is one gn fit then one ml fit, as many rounds as fit in a budget, at most 50);
a time is the best of its rounds, the ratio ml / gn is taken per data set and the medians over
the data sets are printed. Prints tables; asserts nothing about
time. The matrix error is max |sigma_i(M T) - 1| (0 for a perfect calibration).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import trical  # noqa: E402
from synthetic import COVERAGES, calibration_error, directions, make_sensor, readings  # noqa: E402

SIGMA = 0.01


def best_times(y: np.ndarray, budget_s: float):
    """Both fits and each method's best wall-clock time over up to 50 rounds within budget_s (at
    least one); a round runs gn then ml, so that both see the same load of the shared machine."""
    best = {"gn": np.inf, "ml": np.inf}
    cal = {}
    deadline = time.perf_counter() + budget_s
    for _ in range(50):
        for m in ("gn", "ml"):
            t0 = time.perf_counter()
            cal[m] = trical.calibrate(y, sensor="mag", method=m)
            best[m] = min(best[m], time.perf_counter() - t0)
        if time.perf_counter() > deadline:
            break
    return cal, best


def cell(cov: str, n: int, seeds: int):
    budget = 0.5 if n <= 3000 else 3.0
    rec = {m: {"t": [], "err": [], "it": []} for m in ("gn", "ml")}
    ratios, err_ratios = [], []
    for seed in range(seeds):
        rng = np.random.default_rng([12, n, seed, list(COVERAGES).index(cov)])
        sensor = make_sensor("mag", rng)
        y = readings(sensor, directions(rng, n, COVERAGES[cov]), SIGMA, rng)
        cal, t = best_times(y, budget)
        for m in ("gn", "ml"):
            e_m, _ = calibration_error(cal[m].matrix, cal[m].offset, sensor)
            rec[m]["t"].append(t[m])
            rec[m]["err"].append(e_m)
            rec[m]["it"].append(cal[m].iterations)
        ratios.append(t["ml"] / t["gn"])
        err_ratios.append(rec["ml"]["err"][-1] / rec["gn"]["err"][-1])
    med = {m: {k: float(np.median(v)) for k, v in rec[m].items()} for m in rec}
    return (f"| {cov} | {n} | {seeds} | {1e3 * med['gn']['t']:.3g} | {1e3 * med['ml']['t']:.3g} | "
            f"{np.median(ratios):.2f} | {med['gn']['it']:.0f} | {med['ml']['it']:.0f} | "
            f"{med['gn']['err']:.2e} | {med['ml']['err']:.2e} | {np.median(err_ratios):.2f} |")


HEADER = ("| coverage | N | data sets | gn (ms) | ml (ms) | ml / gn time | gn iterations | ml iterations "
          "(gn's + ml's) | gn matrix error | ml matrix error | ml / gn error |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="N = 300 and 3000 only")
    args = ap.parse_args(argv)
    sizes = {300: 9, 3000: 5} if args.quick else {300: 9, 3000: 5, 100_000: 3, 1_000_000: 1}
    print(HEADER, flush=True)
    for cov in ("full", "cap90"):
        for n, seeds in sizes.items():
            print(cell(cov, n, seeds), flush=True)


if __name__ == "__main__":
    main()
