"""The evidence behind the yaw model's judgment (README, "Vehicles that cannot be tumbled"): seeded
yaw-only logs of a vehicle (bench/synthetic.py vehicle_log: 600 readings over four turns, tilts up to
6 degrees, noise 0.5 % of the field, soft iron with an axis ratio up to 2), clean and corrupted the ways a log stops being one sensor state
or one sensor's truth, each calibrated with model="yaw", up= and dip_deg= the true dip. Prints each
family's verdicts, the reasons seen and, for a corrupted family, the sets that pass with no warning
beyond `yaw_only` (silent: the first rule's failure) and the refusals' causes; for a clean family,
the false refusals and the flags a clean log should not carry. Asserts nothing.

    python bench/evidence_yaw_trust.py              # 20 seeds a family, about a minute
    python bench/evidence_yaw_trust.py --seeds 50 --family rail
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import synthetic  # noqa: E402

import trical  # noqa: E402

N, TURNS, DIP, SIGMA = 600, 4.0, 64.0, 0.005


def base(rng, tilt=(0.0, 6.0), n=N):
    sensor = synthetic.symmetric_sensor(rng)
    log = synthetic.vehicle_log(rng, sensor, n, rng.uniform(*tilt), DIP, sigma=SIGMA, turns=TURNS)
    return sensor, log


def quantised(rng, mag, counts):
    """mag read by an ADC of `counts` (a range) steps a field."""
    step = 1.0 / rng.uniform(*counts)
    return np.round(mag / step) * step


def family_clean(tilt=(0.0, 6.0), counts=None, n=N):
    def make(rng):
        sensor, log = base(rng, tilt, n)
        return (log.mag if counts is None else quantised(rng, log.mag, counts)), log.up
    return make


def hard_iron_step(size=(0.04, 0.30)):
    def make(rng):
        sensor, log = base(rng)
        mag = log.mag.copy()
        d = rng.standard_normal(3)
        mag[N // 2:] += rng.uniform(*size) * d / np.linalg.norm(d) * np.linalg.norm(sensor.T, 2)
        return mag, log.up
    return make


def offset_drift(size=(0.03, 0.20)):
    def make(rng):
        sensor, log = base(rng)
        d = rng.standard_normal(3)
        ramp = np.linspace(0, 1, N)[:, None] * rng.uniform(*size) * d / np.linalg.norm(d)
        return log.mag + ramp * np.linalg.norm(sensor.T, 2), log.up
    return make


def two_states():
    """Two recordings in one file: the second half of another sensor state (offset and gains apart)."""
    def make(rng):
        sensor, log = base(rng)
        other = synthetic.Sensor("mag", sensor.T @ np.diag(rng.uniform(0.9, 1.1, 3)),
                                 sensor.h + 0.1 * rng.standard_normal(3) * np.linalg.norm(sensor.T, 2))
        raw = (log.mag - sensor.h) @ np.linalg.inv(sensor.T).T  # the field (with noise) in the sensor's frame
        mag = log.mag.copy()
        mag[N // 2:] = raw[N // 2:] @ other.T.T + other.h
        return mag, log.up
    return make


def rail(pile: bool, at=(0.5, 0.9), counts=None):
    """A horizontal raw axis (x or y) stops at a fraction `at` of its swing from the middle of its range: an
    ADC's rail (every reading beyond it exactly at it: a pile) or an analog stage's (the ADC's noise after it)."""
    def make(rng):
        sensor, log = base(rng)
        exact = synthetic.readings(sensor, synthetic.field_in_board(log.attitudes, DIP) @ log.mounting, 0.0, rng)
        e = log.mag - exact
        i = int(rng.integers(2))
        side = rng.choice([-1, 1])
        lo, hi = exact[:, i].min(), exact[:, i].max()
        limit = (lo + hi) / 2 + side * rng.uniform(*at) * (hi - lo) / 2
        stop = np.minimum if side > 0 else np.maximum
        mag = log.mag.copy()
        mag[:, i] = stop(exact[:, i] + e[:, i], limit) if pile else stop(exact[:, i], limit) + e[:, i]
        return (mag if counts is None else quantised(rng, mag, counts)), log.up
    return make


def disturbance(size=(0.10, 0.20), span=80):
    def make(rng):
        sensor, log = base(rng)
        mag = log.mag.copy()
        start = int(rng.integers(N // 4, 3 * N // 4 - span))
        d = rng.standard_normal(3)
        bump = np.sin(np.linspace(0, np.pi, span))[:, None] * rng.uniform(*size) * d / np.linalg.norm(d)
        mag[start:start + span] += bump * np.linalg.norm(sensor.T, 2)
        return mag, log.up
    return make


#: (name, corrupt, make)
FAMILIES = [
    ("clean, tilts 0-6 degrees", False, family_clean()),
    ("clean, level (0-1 degrees)", False, family_clean((0.0, 1.0))),
    ("clean, coarse (40-120 counts a field)", False, family_clean(counts=(40, 120))),
    ("clean, 2000 readings", False, family_clean(n=2000)),
    ("hard-iron step 4-30 %", True, hard_iron_step()),
    ("offset drift 3-20 %", True, offset_drift()),
    ("two sensor states (offset and gains)", True, two_states()),
    ("ADC rail on x or y (a pile)", True, rail(True)),
    ("ADC rail on x or y, coarse (40-120 counts a field)", True, rail(True, counts=(40, 120))),
    ("analog rail on x or y (no pile)", True, rail(False)),
    ("a 10-20 % disturbance over 80 readings", True, disturbance()),
]


def judge(mag, up):
    try:
        cal = trical.calibrate(mag, sensor="mag", model="yaw", up=up, dip_deg=DIP, force=True)
    except (trical.InputError, trical.CalibrationError) as e:
        return "error", (type(e).__name__,), ()
    return cal.verdict, tuple(r.code for r in cal.reasons), tuple(r.code for r in cal.reasons if r.refuses)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--family", default="", help="only the families whose name contains this text")
    args = ap.parse_args()
    print(f"trical {trical.__version__}; {args.seeds} seeds a family\n")
    print("| family | kind | good/usable/refused | silent (corrupt, no warning but yaw_only) | refusals' reasons | "
          "reasons (sets) |")
    print("|---|---|---|---|---|---|")
    for name, corrupt, make in FAMILIES:
        if args.family not in name:
            continue
        verdicts, reasons, causes = Counter(), Counter(), Counter()
        silent = 0
        for seed in range(args.seeds):
            verdict, codes, refusing = judge(*make(np.random.default_rng(seed)))
            verdicts[verdict] += 1
            for c in set(codes):
                reasons[c] += 1
            if verdict == "refused":
                causes[" + ".join(refusing) or "-"] += 1
            if corrupt and verdict in ("good", "usable") and all(c.startswith("yaw_only") for c in codes):
                silent += 1
        v = "/".join(str(verdicts[k]) for k in ("good", "usable", "refused")) + (
            f" (+{verdicts['error']} errors)" if verdicts["error"] else "")
        top = ", ".join(f"{c} {n}" for c, n in reasons.most_common(5)) or "-"
        first = ", ".join(f"{c} {n}" for c, n in causes.most_common(3)) or "-"
        print(f"| {name} | {'corrupt' if corrupt else 'clean'} | {v} | {silent if corrupt else '-'} | {first} | {top} |",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
