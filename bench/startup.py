"""How long ``trical`` takes from its start to its first line of output, with a warm cache.

    python bench/startup.py [--runs N]

Runs each command N times (default 9) after one run that warms the file cache, each in a new
process (``python -m trical`` with the Python running this script), and prints the median and
the fastest time from the process's start to its first line on standard output:

- ``trical --version``: the interpreter, numpy, click and trical's own modules;
- ``trical calibrate FILE --sensor mag``: that, reading a 300-reading CSV, a calibration and the
  summary's first line (the summary is printed once the calibration is done).

It also prints the modules of ``trical.cli``'s import that take longest (``python -X
importtime``), and whether matplotlib or pyserial is among them (they should not be: only
``trical report`` and ``trical capture --port DEVICE`` need them). Asserts nothing about time.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import directions  # noqa: E402


def first_line_seconds(args):
    """Seconds from starting ``python -m trical ARGS`` to its first line on standard output."""
    start = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "trical", *args], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    p.stdout.readline()
    seconds = time.perf_counter() - start
    p.stdout.read()
    p.wait()
    return seconds


def import_times():
    """(module, cumulative microseconds) of ``import trical.cli``, the slowest first."""
    r = subprocess.run([sys.executable, "-X", "importtime", "-c", "import trical.cli"], capture_output=True, text=True)
    rows = []
    for line in r.stderr.splitlines():
        fields = [f.strip() for f in line[len("import time:"):].split("|")]
        if line.startswith("import time:") and len(fields) == 3 and fields[1].isdigit():  # not the header
            rows.append((fields[2], int(fields[1])))
    return sorted(rows, key=lambda r: -r[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=9)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    y = directions(rng, 300) @ np.diag([48.0, 44.0, 52.0]) + [12.5, -31.0, 7.25] + 0.2 * rng.standard_normal((300, 3))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "mag.csv")
        np.savetxt(path, y, delimiter=",", header="mx,my,mz", comments="", fmt="%.4f")
        for name, cmd in (("trical --version", ["--version"]),
                          ("trical calibrate mag.csv --sensor mag (300 readings)", ["calibrate", path, "--sensor", "mag"])):
            first_line_seconds(cmd)  # warm the cache
            times = sorted(first_line_seconds(cmd) for _ in range(args.runs))
            print(f"{name}: first line after {times[len(times) // 2]:.3f} s (median of {args.runs}), "
                  f"fastest {times[0]:.3f} s")
    rows = import_times()
    heavy = [m for m in ("matplotlib", "serial") if any(name == m for name, _ in rows)]
    print("import trical.cli, slowest modules (cumulative ms): "
          + ", ".join(f"{name} {us / 1000:.0f}" for name, us in rows[:6]))
    print(f"matplotlib or pyserial imported by trical.cli: {', '.join(heavy) if heavy else 'neither'}")


if __name__ == "__main__":
    main()
