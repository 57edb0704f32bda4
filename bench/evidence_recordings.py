"""The verdict on every shared recording (../shared/data, when it is there), as the command line gives
it: verdict, model, reasons, and the measures behind the whole-log judgment (issue 18: none of the
recordings may change class without a reason). A second table checks `inconsistent` against the
data themselves: each time quarter's own calibration applied to the other three quarters, beside
the whole log's calibration on the same readings (a log of one state leaves both alike; a log
whose state changed leaves the quarter's worse). It runs with an older trical too (the getattr
calls read fields that release did not have). Asserts nothing.

    python bench/evidence_recordings.py
"""
from __future__ import annotations

import os

import numpy as np

import trical
from trical.io import read_readings

SHARED = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared", "data")

#: (file, sensor, columns, units, rate in Hz: the motion measure's blocks are 0.5 s)
RECORDINGS = (
    ("ckexplorer_acc/acc_log.csv", "accel", None, "g", 100.0),
    ("ckexplorer_accmag/acc_mag_log.csv", "accel", "ax,ay,az", "g", 100.0),
    ("ckexplorer_accmag/acc_mag_log.csv", "mag", "mx,my,mz", "gauss", 100.0),
    ("imucal_annotated_raw/annotated_session.csv", "accel", "acc_x,acc_y,acc_z", None, 204.8),
    ("suarez_mpu6050_multipos/example_data_calibration.csv", "accel", None, None, 100.0),
    ("suarez_mpu6050_multipos/reference_calibrated_accel_avg_data.csv", "accel", None, "m/s^2", None),
    ("suarez_qmc5883l_mag/filtered_raw_data.csv", "mag", None, None, 50.0),
    ("suarez_qmc5883l_mag/noisy_raw_data.csv", "mag", None, None, 50.0),
)


def main():
    if not os.path.isdir(SHARED):
        print(f"no shared recordings at {SHARED}")
        return
    print(f"trical {trical.__version__}\n")
    print("| recording | sensor | verdict | model | reasons | after | robust: rejected | parts disagree by | "
          "lag-1 rho | motion (x noise / beyond) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for rel, kind, cols, units, rate in RECORDINGS:
        y = read_readings(os.path.join(SHARED, rel), cols).data
        kw = {"motion_window": int(rate / 2)} if rate else {}
        cal = trical.calibrate(y, sensor=kind, units=units, force=True, **kw)
        m = cal.metrics
        cons = m.get("consistency")
        print(f"| {rel} | {kind} | {cal.verdict} | {cal.model} | {', '.join(r.code for r in cal.reasons) or '-'} "
              f"| {100 * m['magnitude_rms_after']:.3g} % | {getattr(cal, 'rejected', 0) if getattr(cal, 'robust', False) else '-'} "
              f"| {'-' if cons is None else f'{100 * cons:.2g} %'} | {m.get('autocorrelation', float('nan')):.2f} "
              f"| {m.get('motion', float('nan')):.3g} / {100 * m.get('motion_rms', float('nan')):.2g} % |")

    print("\n| recording | sensor | quarter: its own calibration / the whole log's, on the other three quarters |")
    print("|---|---|---|")
    for rel, kind, cols, units, rate in RECORDINGS:
        y = read_readings(os.path.join(SHARED, rel), cols).data
        if len(y) < 400:
            continue
        kw = {"motion_window": int(rate / 2)} if rate else {}
        whole = trical.calibrate(y, sensor=kind, units=units, force=True, **kw)
        cells = []
        for i, q in enumerate(np.array_split(np.arange(len(y)), 4)):
            rest = np.setdiff1d(np.arange(len(y)), q)
            try:
                own = trical.calibrate(y[q], sensor=kind, units=units, force=True, **kw)
            except (trical.InputError, trical.CalibrationError):   # a quarter in a plane
                cells.append(f"{i + 1}: cannot calibrate")
                continue
            if own.verdict == "refused":
                cells.append(f"{i + 1}: refused ({', '.join(r.code for r in own.reasons)})")
                continue
            cells.append(f"{i + 1}: {100 * _magnitude_rms(own.apply(y[rest]), own.field):.3g} / "
                         f"{100 * _magnitude_rms(whole.apply(y[rest]), whole.field):.3g} %")
        print(f"| {rel} | {kind} | {'; '.join(cells)} |")


def _magnitude_rms(calibrated, field):
    """RMS of |calibrated| / field - 1 over the readings."""
    return float(np.sqrt(np.mean((np.linalg.norm(calibrated, axis=1) / field - 1.0) ** 2)))


if __name__ == "__main__":
    main()
