"""Writes imu_log.csv: a synthetic log of an accelerometer and a magnetometer on one board
(bench/synthetic.py paired_log, seed 2026): 12 still poses held 1.5 s, joined by 1 s moves with
0.3 g of shake, at 100 Hz; the magnetometer turned 2.5 degrees from the accelerometer; the field
dipping 64 degrees. Run from the repository: python examples/data/synthetic_imu/make_log.py"""
import sys
from pathlib import Path

import numpy as np

here = Path(__file__).resolve().parent
sys.path.insert(0, str(here.parents[2] / "bench"))
import synthetic  # noqa: E402

log = synthetic.paired_log(np.random.default_rng(2026), 12, 2.5, dip_deg=64.0)
t = np.arange(log.accel.shape[0]) / log.rate
np.savetxt(here / "imu_log.csv", np.column_stack([t, log.accel, log.mag]), delimiter=",",
           header="t,ax,ay,az,mx,my,mz", comments="", fmt="%.6g")
R = synthetic.calibrated_mounting(log)
print(f"wrote {here / 'imu_log.csv'}: {t.size} readings; the calibrated frames differ by "
      f"{np.degrees(np.arccos((np.trace(R) - 1) / 2)):.3f} degrees")
