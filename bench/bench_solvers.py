"""Every solver side by side on synthetic data with known truth (issue 4).

    python bench/bench_solvers.py                 # the full run, writes BENCHMARKS.md
    python bench/bench_solvers.py --quick         # a smaller grid, prints only

Prints tables; asserts nothing about time. Times are wall-clock on a shared
machine: compare solvers within one run (ratios), not across runs.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import trical  # noqa: E402
from reference import reference_fit  # noqa: E402
from synthetic import (COVERAGES, calibration_error, directions, make_sensor, noise_floor,  # noqa: E402
                       readings)

SOLVERS = ("paper", "quartic", "ellipsoid", "gn", "ml", "scipy", "scipy-fd")
FAST = ("ellipsoid", "gn", "ml")
FRESH = 20000  # fresh readings for the RMS on new data


def run_solver(name: str, y: np.ndarray, sensor: str, descent_cap: int) -> dict:
    """One fit; time is the best of as many repeats as fit in 0.2 s, at most 50 (on a shared
    machine the minimum is the least disturbed run; every solver gets the same budget)."""
    best = np.inf
    out = None
    deadline = time.perf_counter() + 0.2
    for _ in range(50):
        t0 = time.perf_counter()
        try:
            if name.startswith("scipy"):
                fit = reference_fit(y, sensor, analytic_jacobian=(name == "scipy"))
                out = {"matrix": fit["matrix"], "offset": fit["offset"], "iterations": fit["iterations"],
                       "converged": True}
            else:
                caps = {"max_iterations": descent_cap} if name in ("paper", "quartic") else {}
                cal = trical.calibrate(y, sensor=sensor, method=name, **caps)
                out = {"matrix": cal.matrix, "offset": cal.offset, "iterations": cal.iterations,
                       "converged": cal.converged}
        except (trical.InputError, trical.CalibrationError) as err:
            return {"failed": str(err)}
        best = min(best, time.perf_counter() - t0)
        if time.perf_counter() > deadline:
            break
    out["time_s"] = best
    return out


def median(values):
    values = [v for v in values if v is not None]
    return float(np.median(values)) if values else float("nan")


# Time ratios a / b, each from one data set on which both ran (side by side in this run).
RATIOS = (("scipy", "gn"), ("scipy-fd", "gn"), ("gn", "ellipsoid"), ("paper", "gn"), ("ml", "gn"))


def time_ratios(cell, per_solver):
    """cell plus, for each pair of RATIOS, the median over data sets of time(a) / time(b)."""
    out = dict(cell)
    for a, b in RATIOS:
        if a in per_solver and b in per_solver:
            out[f"{a}/{b}"] = median([ra["time_s"] / rb["time_s"] for ra, rb in zip(per_solver[a], per_solver[b])
                                      if "failed" not in ra and "failed" not in rb])
    return out


def accuracy_grid(sizes, seeds, descent_caps, noises=(0.001, 0.01), coverages=tuple(COVERAGES)):
    """Rows (one per cell and solver, medians over seeds) and time-ratio rows (one per cell)."""
    rows, ratio_rows = [], []
    for kind in ("accel", "mag"):
        for cov in coverages:
            for sigma in noises:
                for n in sizes:
                    per_solver = {s: [] for s in SOLVERS}
                    for seed in range(seeds[n]):
                        rng = np.random.default_rng([n, seed, int(sigma * 1e4), list(COVERAGES).index(cov), int(kind == "mag")])
                        sensor = make_sensor(kind, rng)
                        dirs = directions(rng, n, COVERAGES[cov])
                        y = readings(sensor, dirs, sigma, rng)
                        fresh_dirs = directions(rng, FRESH, COVERAGES[cov])
                        fresh = readings(sensor, fresh_dirs, sigma, rng)
                        floor = noise_floor(sensor, fresh_dirs, sigma)
                        for s in SOLVERS:
                            r = run_solver(s, y, kind, descent_caps.get(n, 100000))
                            if "failed" in r:
                                per_solver[s].append(r)
                                continue
                            e_m, e_b = calibration_error(r["matrix"], r["offset"], sensor)
                            cal = (fresh - r["offset"]) @ r["matrix"].T
                            rms = float(np.sqrt(np.mean((np.linalg.norm(cal, axis=1) - 1) ** 2)))
                            r.update(err_m=e_m, err_b=e_b, rms_over_floor=rms / floor)
                            per_solver[s].append(r)
                    for s in SOLVERS:
                        ok = [r for r in per_solver[s] if "failed" not in r]
                        rows.append({
                            "sensor": kind, "coverage": cov, "sigma": sigma, "n": n, "solver": s,
                            "runs": len(per_solver[s]), "failed": len(per_solver[s]) - len(ok),
                            "not_converged": sum(1 for r in ok if not r["converged"]),
                            "iterations": median([r["iterations"] for r in ok]),
                            "time_ms": median([1e3 * r["time_s"] for r in ok]),
                            "err_m": median([r["err_m"] for r in ok]),
                            "err_b": median([r["err_b"] for r in ok]),
                            "rms_over_floor": median([r["rms_over_floor"] for r in ok]),
                        })
                        print(_row(rows[-1]), flush=True)
                    ratio_rows.append(time_ratios({"sensor": kind, "coverage": cov, "sigma": sigma, "n": n},
                                                  per_solver))
    return rows, ratio_rows


def _row(r):
    return (f"| {r['sensor']} | {r['coverage']} | {100 * r['sigma']:g} % | {r['n']} | {r['solver']} | "
            f"{r['iterations']:.0f} | {r['time_ms']:.3g} | {r['err_m']:.2e} | {r['err_b']:.2e} | "
            f"{r['rms_over_floor']:.3f} | {r['failed']}/{r['runs']} | {r['not_converged']} |")


HEADER = ("| sensor | coverage | noise | N | solver | iterations | time (ms) | matrix error | offset error "
          "(field) | fresh RMS / floor | failed | not converged |\n|---|---|---|---|---|---|---|---|---|---|---|---|")


def fig3_claim(n=300, datasets=5, sigma=0.01):
    """Paper Fig. 3: iterations and time of `paper` vs `quartic` to the same cost target."""
    lines = []
    for kind in ("accel", "mag"):
        for d in range(datasets):
            rng = np.random.default_rng([77, d, int(kind == "mag")])
            sensor = make_sensor(kind, rng)
            y = readings(sensor, directions(rng, n), sigma, rng)
            cals = {m: trical.calibrate(y, sensor=kind, method=m, trace=True) for m in ("paper", "quartic")}
            # J and J0 along each run: paper's own trace is J, quartic's own is J0.
            curves = {("paper", "J"): cals["paper"].cost_trace, ("paper", "J0"): cals["paper"].cost_other_trace,
                      ("quartic", "J0"): cals["quartic"].cost_trace, ("quartic", "J"): cals["quartic"].cost_other_trace}
            for f in ("J", "J0"):
                # A target both runs reach: the larger of the two minima, plus 0.1 %.
                target = max(np.nanmin(curves[("paper", f)]), np.nanmin(curves[("quartic", f)])) * 1.001
                reach = {}
                for m in ("paper", "quartic"):
                    k = int(np.argmax(curves[(m, f)] <= target))
                    per_it = cals[m].elapsed_s / max(cals[m].iterations, 1)
                    reach[m] = (k, k * per_it)
                lines.append(f"| {kind} | {d} | {f} | {reach['paper'][0]} | {reach['quartic'][0]} | "
                             f"{reach['quartic'][0] / max(reach['paper'][0], 1):.2f} | {1e3 * reach['paper'][1]:.1f} | "
                             f"{1e3 * reach['quartic'][1]:.1f} | {reach['quartic'][1] / max(reach['paper'][1], 1e-12):.2f} |")
                print(lines[-1], flush=True)
    head = ("| sensor | data set | cost evaluated | paper iterations | quartic iterations | ratio | paper time (ms) "
            "| quartic time (ms) | time ratio |\n|---|---|---|---|---|---|---|---|---|")
    return head + "\n" + "\n".join(lines)


def large_n(n=1_000_000, sigma=0.01):
    rows, ratio_rows = [], []
    for kind in ("accel", "mag"):
        rng = np.random.default_rng([n, int(kind == "mag")])
        sensor = make_sensor(kind, rng)
        y = readings(sensor, directions(rng, n), sigma, rng)
        per_solver = {}
        for s in FAST:
            r = run_solver(s, y, kind, 100000)
            per_solver[s] = [r]
            e_m, e_b = calibration_error(r["matrix"], r["offset"], sensor)
            rows.append({"sensor": kind, "coverage": "full", "sigma": sigma, "n": n, "solver": s, "runs": 1,
                         "failed": 0, "not_converged": int(not r["converged"]), "iterations": r["iterations"],
                         "time_ms": 1e3 * r["time_s"], "err_m": e_m, "err_b": e_b, "rms_over_floor": float("nan")})
            print(_row(rows[-1]), flush=True)
        ratio_rows.append(time_ratios({"sensor": kind, "coverage": "full", "sigma": sigma, "n": n}, per_solver))
    return rows, ratio_rows


def _ratio_row(r):
    cells = " | ".join("" if f"{a}/{b}" not in r else f"{r[f'{a}/{b}']:.3g}" for a, b in RATIOS)
    return f"| {r['sensor']} | {r['coverage']} | {100 * r['sigma']:g} % | {r['n']} | {cells} |"


RATIO_HEADER = ("| sensor | coverage | noise | N | " + " | ".join(f"{a} / {b}" for a, b in RATIOS) + " |\n|"
                + "---|" * (4 + len(RATIOS)))


def slopes(rows):
    out = []
    for kind in ("accel", "mag"):
        for s in SOLVERS:
            # N >= 300: below that, fixed per-call costs (Python, setup) hide the growth.
            pts = [(r["n"], r["time_ms"]) for r in rows if r["sensor"] == kind and r["solver"] == s
                   and r["coverage"] == "full" and r["sigma"] == 0.01 and r["n"] >= 300
                   and np.isfinite(r["time_ms"])]
            if len(pts) >= 2:
                n, t = np.array(pts).T
                slope = np.polyfit(np.log10(n), np.log10(t), 1)[0]
                out.append(f"| {kind} | {s} | {int(n.min())}..{int(n.max())} | {slope:.2f} |")
    return "| sensor | solver | N range | slope of log time vs log N |\n|---|---|---|---|\n" + "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small grid (N = 30, 300), one seed, print only")
    ap.add_argument("--output", default=None, help="write the tables to this Markdown file (default BENCHMARKS.md "
                    "for the full run)")
    args = ap.parse_args(argv)
    started = time.perf_counter()
    if args.quick:
        sizes, seeds, caps = (30, 300), {30: 1, 300: 1}, {}
    else:
        sizes = (30, 300, 3000, 30000)
        seeds = {30: 5, 300: 5, 3000: 3, 30000: 1}
        caps = {30000: 20000}  # gradient descent needs ~N iterations; capped here to keep the run under an hour
    print(HEADER)
    rows, ratio_rows = accuracy_grid(sizes, seeds, caps)
    if not args.quick:
        more, more_ratios = large_n()
        rows += more
        ratio_rows += more_ratios
    ratio_table = RATIO_HEADER + "\n" + "\n".join(_ratio_row(r) for r in ratio_rows)
    print(ratio_table)
    fig3 = fig3_claim(datasets=2 if args.quick else 5)
    slope_table = slopes(rows)
    print(slope_table)
    output = args.output or (None if args.quick else os.path.join(os.path.dirname(__file__), "..", "BENCHMARKS.md"))
    if output:
        with open(output, "w") as f:
            f.write(render(rows, ratio_table, fig3, slope_table, sizes, seeds, caps, time.perf_counter() - started))
        with open(os.path.splitext(output)[0] + ".json", "w") as f:
            json.dump({"rows": rows, "time_ratios": ratio_rows}, f, indent=0)
        print(f"wrote {output}")


def render(rows, ratio_table, fig3, slope_table, sizes, seeds, caps, elapsed):
    uname = platform.uname()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?") \
        if os.path.exists("/proc/cpuinfo") else platform.processor()
    grid = "\n".join(_row(r) for r in rows)
    return f"""# Benchmarks

Produced by `python bench/bench_solvers.py` (raw rows: `BENCHMARKS.json`) on {datetime.date.today()} ({elapsed / 60:.0f} min), on
{uname.system} {uname.machine}, {cpu}, {os.cpu_count()} cores, Python {platform.python_version()},
numpy {np.__version__}, trical {trical.__version__} (double build). Shared machine: read times as ratios
within this run.

Data: synthetic sensors with known truth (`bench/synthetic.py`): y = T n + h + e, e isotropic Gaussian
on the raw reading with sigma a fraction of the field; accelerometer T = I + a few % scale and 1 %
cross-coupling, bias up to 5 %; magnetometer T with soft iron of axis ratio up to 2 in a random
orientation and hard iron up to 3x the field. Coverage: the full sphere, or directions within 120 or
90 degrees of one axis. Seeds per N: {seeds}. Medians over seeds.
Iteration caps for `paper`/`quartic`: {caps or 'the default 100000'}.

Columns: *matrix error* = max |sigma_i(M T) - 1| (0 for a perfect calibration, whatever the
unobservable rotation); *offset error* = |b - h| in units of the field; *fresh RMS / floor* = RMS of
|calibrated| - 1 on {FRESH} fresh readings of the same sensor, over the RMS the true calibration leaves
(sigma sqrt(mean |M^T n|^2)); 1.00 is perfect, sqrt(1 + 9/N) is what a fitted 9-parameter calibration
is expected to reach. *scipy* is `scipy.optimize.least_squares` (MINPACK LM, analytic Jacobian in
vectorised numpy) on the `gn` cost, written independently in `bench/reference.py`; *scipy-fd* is
the same with least_squares' defaults (trust region, finite-difference Jacobian), scipy as most
people call it. Their iterations are function evaluations.

## Every solver

{HEADER}
{grid}

## Time ratios, side by side

Each ratio is time(a) / time(b) on the same data set in this run, the median over the data sets
of the cell (failed runs left out). scipy / gn = how many times faster `gn` is than the
reference; gn / ellipsoid = what `gn` costs over the closed form; paper / gn = `gn`'s speed-up
over the paper's descent (whose runs at N = 30000 stop at the cap).

{ratio_table}

## The paper's Fig. 3 claim: `paper` (J, eq. 11) vs `quartic` (J0, eq. 7)

Same data (N = 300, full sphere, 1 % noise, five data sets per sensor), same scaling, same line
search. Target: 0.1 % above the larger of the two runs' minima of the cost named, so both reach it.
Ratio > 1 means `paper` is faster.

{fig3}

## How time grows with N (full sphere, 1 % noise)

{slope_table}
"""


if __name__ == "__main__":
    main()
