"""The evidence behind the whole-log judgment (README, "Judging a calibration"; issue 18).

For each family of bench/families.py (seeded synthetic logs with a known truth: steps, drifts, two
boards, gain steps, local distortion, analog rails and compression, hand-held motion, and the clean
kinds that must not be refused: strong soft iron, unequal gains, mostly-still logs, coarse
quantisation, repeats, spikes, six pose means), calibrates every set with trical's defaults and
prints: the verdicts, the median and worst true error (RMS vector error over the sphere, % of the
field), the noise-limited error (the clean counterpart's), false goods (good with a true error above
twice the noise-limited one and above 1 %), false refusals (a clean set refused), and the reasons
seen. Asserts nothing.

    python bench/evidence_trust.py               # 20 seeds a family, about two minutes
    python bench/evidence_trust.py --seeds 50 --family step
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from collections import Counter

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import families as fam  # noqa: E402

import trical  # noqa: E402


def judge(log, **kw):
    """(verdict, reasons, M, b) of trical's default calibration, or ('error', ...)."""
    try:
        y = kw.pop("y", log.y)
        # the readings' rate: the motion measure's blocks are 0.5 s, as the command line sets them
        cal = trical.calibrate(y, sensor=log.kind, force=True, motion_window=int(fam.RATE_HZ / 2),
                               **{**log.calibrate, **kw})
    except (trical.InputError, trical.CalibrationError) as e:
        return "error", (type(e).__name__,), None, None
    return cal.verdict, tuple(r.code for r in cal.reasons), cal.matrix * log.field, cal.offset / log.field


def run_family(name, make, seeds):
    verdicts, reasons = Counter(), Counter()
    errors, noise_errors, false_good, false_refused, same_as_clean = [], [], 0, 0, 0
    corrupt = log = None
    t0 = time.perf_counter()
    for seed in range(seeds):
        log = make(np.random.default_rng(seed))
        corrupt = log.corrupt
        verdict, codes, M, b = judge(log)
        verdicts[verdict] += 1
        for c in codes:
            reasons[c] += 1
        if M is None:
            if not log.corrupt:
                false_refused += 1
            continue
        states = [fam.unscaled(s, log.field) for s in log.states]
        err = fam.worst_error(M, b, states)
        errors.append(err)
        floor, cv = err, verdict
        if log.clean is not None and log.clean is not log.y:
            cv, ccodes, cM, cb = judge(log, y=log.clean)
            cv = (cv, ccodes)
            if cM is not None:
                floor = fam.true_error(cM, cb, dataclasses.replace(states[log.clean_state], f=None))
            same_as_clean += cv == (verdict, codes)
            cv = cv[0]
        noise_errors.append(floor)
        if log.same_as_clean:  # the same information: judged as the clean counterpart is
            false_good += verdict == "good" and cv != "good"
            false_refused += verdict == "refused" and cv != "refused"
            continue
        if verdict == "good" and err > max(2 * floor, 0.01):
            false_good += 1
        if verdict == "refused" and not log.corrupt:
            false_refused += 1
    e = np.array(errors) * 100 if errors else np.array([np.nan])
    f = np.array(noise_errors) * 100 if noise_errors else np.array([np.nan])
    v = "/".join(str(verdicts[k]) for k in ("good", "usable", "refused")) + (
        f" (+{verdicts['error']} errors)" if verdicts["error"] else "") + (
        f", {same_as_clean} judged as without repeats" if log.same_as_clean else "")
    top = ", ".join(f"{c} {n}" for c, n in reasons.most_common(4)) or "-"
    print(f"| {name} | {'corrupt' if corrupt else 'clean'} | {seeds} | {v} | {np.median(e):.2f} / {e.max():.2f} "
          f"| {np.median(f):.2f} | {false_good} | {false_refused} | {top} | {time.perf_counter() - t0:.1f} |",
          flush=True)
    return false_good, false_refused


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--family", default="", help="only the families whose name contains this text")
    args = ap.parse_args()
    print(f"trical {trical.__version__}; {args.seeds} seeds a family; errors in % of the field\n")
    print("| family | kind | sets | good/usable/refused | true error median / worst | noise-limited median "
          "| false goods | false refusals | reasons (sets) | s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    total_fg = total_fr = 0
    for name, make in fam.FAMILIES:
        if args.family in name:
            fg, fr = run_family(name, make, args.seeds)
            total_fg += fg
            total_fr += fr
    print(f"\nfalse goods {total_fg}, false refusals {total_fr}")


if __name__ == "__main__":
    main()
