"""The yaw model's evidence: on synthetic yaw-only logs of a vehicle tilted by 0-10 degrees (bench/
synthetic.py vehicle_log), is the tilt-compensated heading error of its calibration within 1.5x of a
full-sphere calibration of the same sensor, and is its heading estimate honest?

Each set: a magnetometer with soft iron (axis ratio up to 2, a symmetric T: no rotation the symmetric
form leaves out, so that a heading error is the calibration's, not the gauge's) and hard iron up to 3x
the field, noise 0.5 % of the field; the accelerometer's up with 0.3 % noise. The yaw log: 400 readings
over two turns, rolling and pitching slowly by up to the family's tilt (trical.calibrate with
model="yaw", up=, dip_deg= the true dip). The sphere: 400 readings of the same sensor uniform over
every orientation (trical.calibrate, its defaults). Both judged over the same 2 000 attitudes of the
vehicle (every heading): the RMS of the true heading error of noise-free
readings, levelled with the true up: at level (where only the horizontal terms count: the issue's
"a full-sphere calibration of the same sensor's horizontal terms") and over the vehicle's own tilts
(where the vertical axis' coupling, which only the log's tilts show, counts too). One set's error is
one draw of a calibration's error, so the ratio compared is that of the expected errors: the RMS over
the sets of the yaw model's over the sphere's. "estimate": the RMS over the sets of the yaw model's
heading.calibration_deg (its calibration's share over the log's attitudes: the true error here has
no noise) over the RMS of its true error there.

    python bench/evidence_yaw.py [--seeds 20]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import synthetic  # noqa: E402

import trical  # noqa: E402

#: name: (tilt amplitude of the log, degrees; dip, degrees; the magnetometer's misalignment, degrees)
FAMILIES = {
    "level (0 degrees)": (0.0, 64.0, 0.0),
    "5 degrees": (5.0, 64.0, 0.0),
    "10 degrees": (10.0, 64.0, 0.0),
    "10 degrees, dip 40": (10.0, 40.0, 0.0),
    "10 degrees, south (dip -60)": (10.0, -60.0, 0.0),
    "5 degrees, misaligned 2": (5.0, 64.0, 2.0),
    "10 degrees, misaligned 2": (10.0, 64.0, 2.0),
}


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def one_set(seed: int, tilt: float, dip: float, misalignment: float = 0.0, n: int = 400) -> dict:
    rng = np.random.default_rng(seed)
    sensor = synthetic.symmetric_sensor(rng)
    log = synthetic.vehicle_log(rng, sensor, n, tilt, dip, misalignment_deg=misalignment)
    yaw = trical.calibrate(log.mag, sensor="mag", model="yaw", up=log.up, dip_deg=dip)
    sphere = trical.calibrate(synthetic.readings(sensor, synthetic.directions(rng, n), 0.005, rng), sensor="mag")
    out = {"verdict": yaw.verdict, "estimate": yaw.heading["calibration_deg"]}
    for where, t in (("level", 0.0), ("tilted", tilt)):
        test = synthetic.vehicle_attitudes(rng, 2000, t, turns=3.0)
        out[f"yaw {where}"] = rms(synthetic.heading_errors(yaw.matrix, yaw.offset, sensor, test, dip, log.mounting))
        out[f"sphere {where}"] = rms(synthetic.heading_errors(sphere.matrix, sphere.offset, sensor, test, dip,
                                                              log.mounting))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args(argv)
    print("heading error, degrees RMS over the attitudes and the sets: at level (the horizontal terms), and over the "
          "log's own tilts")
    print(f"{'family':30s} {'yaw':>6s} {'sphere':>6s} {'ratio':>6s} | {'yaw':>6s} {'sphere':>6s} {'ratio':>6s} "
          f"{'estimate':>8s} {'verdicts':>9s}")
    for name, (tilt, dip, misalignment) in FAMILIES.items():
        sets = [one_set(1000 + s, tilt, dip, misalignment) for s in range(args.seeds)]
        col = {k: np.array([x[k] for x in sets]) for k in sets[0] if k != "verdict"}
        verdicts = sorted({x["verdict"] for x in sets})
        cells = []
        for where in ("level", "tilted"):
            y, sp = rms(col[f"yaw {where}"]), rms(col[f"sphere {where}"])
            cells.append(f"{y:6.3f} {sp:6.3f} {y / sp:6.2f}")
        print(f"{name:30s} {cells[0]} | {cells[1]} {rms(col['estimate']) / rms(col['yaw tilted']):8.2f} "
              f"{','.join(verdicts):>9s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
