"""How long trical.read_readings takes on a 10^6-row CSV, beside numpy's own C reader.

    python bench/bench_read.py [--rows N]

Writes a CSV of N rows (header ax,ay,az; 3 numbers of 7-9 characters each) to a temporary
folder and reads it with np.loadtxt (C, but knows the format: delimiter and header given)
and with trical.read_readings (finds the data rows, the header and the columns itself), best
of 3 each, interleaved, and prints both times and their ratio. The same file with 2 % prompt
lines between the rows is timed too (np.loadtxt cannot read it). Asserts nothing about time.
"""

import argparse
import os
import tempfile
import time

import numpy as np

import trical


def best_of(fn, repeats=3):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=10**6)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    x = rng.normal(size=(args.rows, 3)) * 1000
    with tempfile.TemporaryDirectory() as tmp:
        clean = os.path.join(tmp, "clean.csv")
        np.savetxt(clean, x, delimiter=",", fmt="%.3f", header="ax,ay,az", comments="")
        noisy = os.path.join(tmp, "prompts.csv")
        with open(clean) as src, open(noisy, "w") as dst:
            for k, line in enumerate(src):
                if k % 50 == 1:
                    dst.write(">>> Type key when ready...\n")
                dst.write(line)
        mb = os.path.getsize(clean) / 1e6
        t_np = best_of(lambda: np.loadtxt(clean, delimiter=",", skiprows=1))
        t_tr = best_of(lambda: trical.read_readings(clean))
        t_tr_noisy = best_of(lambda: trical.read_readings(noisy))
        r = trical.read_readings(noisy)
        assert r.data.shape == (args.rows, 3)
    print(f"{args.rows} rows, {mb:.1f} MB")
    print(f"  np.loadtxt (format given)          {t_np:6.2f} s   1.00")
    print(f"  trical.read_readings               {t_tr:6.2f} s   {t_tr / t_np:.2f}")
    print(f"  trical.read_readings, 2 % prompts  {t_tr_noisy:6.2f} s   {t_tr_noisy / t_np:.2f}"
          f"   (skipped {r.skipped} lines)")


if __name__ == "__main__":
    main()
