"""Writes yaw_turns.csv: a synthetic log of a vehicle that turns about its vertical only (bench/
synthetic.py vehicle_log, seed 2027): 1200 readings at 50 Hz over three turns, rolling and pitching
slowly by up to 6 degrees; a magnetometer with soft iron (a symmetric T) and hard iron, in uT for a
field of 48 uT dipping 64 degrees; the accelerometer's up in m/s^2. Run from the repository:
python examples/data/synthetic_vehicle/make_log.py"""
import sys
from pathlib import Path

import numpy as np

here = Path(__file__).resolve().parent
sys.path.insert(0, str(here.parents[2] / "bench"))
import synthetic  # noqa: E402

FIELD_UT, G = 48.0, 9.80665
rng = np.random.default_rng(2027)
sensor = synthetic.symmetric_sensor(rng)
log = synthetic.vehicle_log(rng, sensor, 1200, 6.0, dip_deg=64.0, turns=3.0)
t = np.arange(log.mag.shape[0]) / 50.0
np.savetxt(here / "yaw_turns.csv", np.column_stack([t, G * log.up, FIELD_UT * log.mag]), delimiter=",",
           header="t,ax,ay,az,mx,my,mz", comments="", fmt="%.6g")
truth = np.linalg.inv(sensor.T) / FIELD_UT
print(f"wrote {here / 'yaw_turns.csv'}: {t.size} readings; true M (field per uT):\n{np.round(truth, 6)}\n"
      f"true b (uT): {np.round(FIELD_UT * sensor.h, 3)}")
