"""The yaw model (issue 23, item 4; C: src/yaw.c): a vehicle that turns about its vertical only,
against a synthetic truth (bench/synthetic.py vehicle_log: a symmetric T, so that the truth is in the
canonical form; numpy computes the true heading error independently of the core), with auto's choice,
the refusals, the files and the command line.

Evidence (the issue's done-when; bench/evidence_yaw.py prints the full table): over seeded logs, the
tilt-compensated heading error of the yaw model's calibration at level (where the horizontal terms
count) is within 1.5x of a full-sphere calibration of the same sensor with as many readings, and its
heading estimate over the log's own tilts is within 1.5x of the truth there. Tolerances: 30 sets give
the RMS over sets to about 15 % (one set's error is a draw of a chi distribution with a few degrees
of freedom, and a few sets with poorly placed tilts dominate); 100 sets measured 0.87-1.47x at level
and estimates 0.86-0.93x of the truth over tilted logs' attitudes (1.66x, conservative, for a level
log: below).
"""

import json

import numpy as np
import pytest

import trical
from conftest import run_trical, synthetic  # noqa: F401  (synthetic: bench/ is on the path)
import synthetic as bench_synthetic

DIP = 64.0


def vehicle(seed, tilt, n=400, dip=DIP, **kw):
    rng = np.random.default_rng(seed)
    sensor = bench_synthetic.symmetric_sensor(rng)
    return rng, sensor, bench_synthetic.vehicle_log(rng, sensor, n, tilt, dip, **kw)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.parametrize("tilt", [0.0, 10.0])
def test_heading_error_against_a_full_sphere(tilt):
    """At level (the horizontal terms: the issue's comparison) within 1.5x of a full sphere's; over the
    log's own tilts, where the vertical coupling only the tilts show counts too, the heading estimate
    within 1.5x of the true error (the user is told what to expect)."""
    level_yaw, level_sphere, tilted_yaw, estimate = [], [], [], []
    for seed in range(30):
        rng, sensor, log = vehicle(4000 + seed, tilt)
        cal = trical.calibrate(log.mag, sensor="mag", model="yaw", up=log.up, dip_deg=DIP)
        sphere = trical.calibrate(bench_synthetic.readings(sensor, bench_synthetic.directions(rng, 400), 0.005, rng),
                                  sensor="mag")
        level = bench_synthetic.vehicle_attitudes(rng, 1000, 0.0, turns=3.0)
        level_yaw.append(rms(bench_synthetic.heading_errors(cal.matrix, cal.offset, sensor, level, DIP)))
        level_sphere.append(rms(bench_synthetic.heading_errors(sphere.matrix, sphere.offset, sensor, level, DIP)))
        tilted = bench_synthetic.vehicle_attitudes(rng, 1000, tilt, turns=3.0)
        tilted_yaw.append(rms(bench_synthetic.heading_errors(cal.matrix, cal.offset, sensor, tilted, DIP)))
        estimate.append(cal.heading["calibration_deg"])
    ratio = rms(level_yaw) / rms(level_sphere)
    assert ratio <= 1.5, f"at level the yaw model's heading error is {ratio:.2f}x a full sphere's"
    honesty = rms(estimate) / rms(tilted_yaw)
    # A level log cannot tell the vertical axis' coupling from a tilt of the magnetometer against the
    # accelerometer (d, held near 0 by its prior): the estimate carries that prior, and the synthetic
    # sensor has no such tilt, so there it is conservative (100 sets: 1.66x; tilted logs 0.86-0.93x).
    high = 2.0 if tilt == 0 else 1.5
    assert 1 / 1.5 <= honesty <= high, f"heading estimate {honesty:.2f}x the true error"


def test_standard_errors_are_honest():
    """The offset's errors over their standard errors (z) across seeds: RMS near 1 (60 values: the RMS of
    honest z errs by about 1 / sqrt(120) = 9 %; the widened variance makes it a little conservative)."""
    z = []
    for seed in range(20):
        _, sensor, log = vehicle(5000 + seed, 8.0)
        cal = trical.calibrate(log.mag, sensor="mag", model="yaw", up=log.up, dip_deg=DIP)
        z.extend((cal.offset - sensor.h) / cal.uncertainty_offset)
    assert 0.7 <= rms(z) <= 1.3, f"offset z RMS {rms(z):.2f}"


def test_noise_free_recovers_the_truth():
    _, sensor, log = vehicle(11, 8.0, sigma=0.0, sigma_up=0.0)
    cal = trical.calibrate(log.mag, sensor="mag", model="yaw", up=log.up, dip_deg=DIP)
    np.testing.assert_allclose(cal.matrix, np.linalg.inv(sensor.T), atol=1e-7)
    np.testing.assert_allclose(cal.offset, sensor.h, atol=1e-7)
    assert cal.canonical == "yaw"
    assert cal.yaw["vertical_calibrated"]


def test_auto_picks_yaw_for_a_yaw_only_log_and_the_sphere_otherwise():
    rng, sensor, log = vehicle(12, 6.0)
    cal = trical.calibrate(log.mag, sensor="mag", up=log.up, dip_deg=DIP)
    assert cal.model == "yaw" and cal.verdict == "usable"
    assert [r.code for r in cal.reasons] == ["yaw_only"]
    assert "not for the device tumbled" in cal.reasons[0].message
    # the same sensor tumbled, with its accelerometer's up everywhere: the sphere's models
    y = bench_synthetic.readings(sensor, bench_synthetic.directions(rng, 400), 0.005, rng)
    up = rng.normal(size=(400, 3))
    assert trical.calibrate(y, sensor="mag", up=up, dip_deg=DIP).model == "full"
    # without the yaw model's inputs a yaw-only log is refused as it was: planar
    with pytest.raises(trical.RefusedError) as e:
        trical.calibrate(log.mag[:, :], sensor="mag", model="full")
    assert "planar" in [r.code for r in e.value.reasons]


def test_refusals_name_the_cause():
    _, _, half = vehicle(13, 5.0, turns=0.45)
    with pytest.raises(trical.RefusedError) as e:
        trical.calibrate(half.mag, sensor="mag", up=half.up, dip_deg=DIP)
    refusing = [r for r in e.value.reasons if r.refuses]
    assert [r.code for r in refusing] == ["coverage"] and "whole circle" in refusing[0].message
    # a hard-iron step half way (a motor switched on): not one sensor state
    _, _, log = vehicle(14, 6.0, n=600, turns=4.0)
    mag = log.mag.copy()
    mag[300:, 0] += 0.05
    cal = trical.calibrate(mag, sensor="mag", model="yaw", up=log.up, dip_deg=DIP, force=True)
    assert "inconsistent" in [r.code for r in cal.reasons]


def test_two_sensor_states_are_named_inconsistent():
    """Two recordings in one file (the second half another state: offsets 10 % of the field and gains
    10 % apart): the yaw model's standard errors, widened by the misfit, can read as undetermined, and
    the refusal then names inconsistent too (bench/evidence_yaw_trust.py: 49 of 50 two-state logs and
    50 of 50 hard-iron steps carry it; before, 12 of each were refused as undetermined alone)."""
    named = undetermined = 0
    for seed in range(12):
        rng, sensor, log = vehicle(700 + seed, 4.0, n=600, turns=4.0)
        other_T = sensor.T @ np.diag(rng.uniform(0.9, 1.1, 3))
        other_h = sensor.h + 0.1 * rng.standard_normal(3) * np.linalg.norm(sensor.T, 2)
        field = (log.mag - sensor.h) @ np.linalg.inv(sensor.T).T
        mag = log.mag.copy()
        mag[300:] = field[300:] @ other_T.T + other_h
        cal = trical.calibrate(mag, sensor="mag", model="yaw", up=log.up, dip_deg=DIP, force=True)
        codes = [r.code for r in cal.reasons]
        named += "inconsistent" in codes
        undetermined += "undetermined" in codes
    assert named >= 11, named
    assert undetermined >= 1  # the case the rule is for occurs among these


def railed(log, sensor, rng, pile, at=0.6, counts=None):
    """log's magnetometer with raw x stopped at `at` of its swing from the middle: an ADC's rail (a pile of
    readings exactly at it) or an analog stage's (the ADC's noise after it); counts: quantised to 1 /
    counts of the field."""
    exact = bench_synthetic.readings(sensor, bench_synthetic.field_in_board(log.attitudes, DIP) @ log.mounting, 0.0, rng)
    e = log.mag - exact
    limit = (exact[:, 0].min() + exact[:, 0].max()) / 2 + at * (exact[:, 0].max() - exact[:, 0].min()) / 2
    mag = log.mag.copy()
    mag[:, 0] = np.minimum(exact[:, 0] + e[:, 0], limit) if pile else np.minimum(exact[:, 0], limit) + e[:, 0]
    return mag if counts is None else np.round(mag * counts) / counts


def test_rails_are_named():
    """The clipping tests on a yaw log (clipping.c trical_clipping_yaw): a rail that cuts raw x at 60 % of
    its swing, with a pile (an ADC, fine or coarse) and without (an analog stage), is named `clipping`,
    its cause in its message; the same logs unclipped, and coarse ones, are not. Evidence (bench/
    evidence_yaw_trust.py, 50 sets a family, rails at 50-90 % of the swing): piles 50 of 50, fine and
    coarse; analog rails 46 of 50 (the others only graze the readings); no clean set of 200 flagged. At 60 %
    every set here is expected to be named; one miss in ten is allowed the analog rail."""
    analog = 0
    for seed in range(10):
        rng, sensor, log = vehicle(500 + seed, 4.0, n=600, turns=4.0)
        for pile, counts in ((True, None), (True, 80), (False, None)):
            cal = trical.calibrate(railed(log, sensor, rng, pile, counts=counts), sensor="mag", model="yaw", up=log.up,
                                   dip_deg=DIP, force=True)
            said = [r.message for r in cal.reasons if r.code == "clipping"]
            if pile:
                assert said and "sit at an axis' extreme value" in said[0], (seed, counts, cal.reasons)
            else:
                analog += bool(said) and "stop short" in said[0]
        for mag in (log.mag, np.round(log.mag * 80) / 80):
            cal = trical.calibrate(mag, sensor="mag", model="yaw", up=log.up, dip_deg=DIP, force=True)
            assert "clipping" not in [r.code for r in cal.reasons], seed
        # an overflow marker among a coarse sensor's readings: a value half a field beyond them, no rail
        marked = np.round(log.mag * 80) / 80
        marked[100::100, 0] = marked[:, 0].max() + 0.5
        cal = trical.calibrate(marked, sensor="mag", model="yaw", up=log.up, dip_deg=DIP, force=True)
        assert "clipping" in [r.code for r in cal.reasons], seed
    assert analog >= 9


def test_bad_inputs():
    _, _, log = vehicle(15, 5.0)
    with pytest.raises(ValueError, match="needs up"):
        trical.calibrate(log.mag, sensor="mag", model="yaw")
    with pytest.raises(ValueError, match="go together"):
        trical.calibrate(log.mag, sensor="mag", up=log.up)
    with pytest.raises(ValueError, match="dip_deg"):
        trical.calibrate(log.mag, sensor="mag", up=log.up, dip_deg=85)
    with pytest.raises(ValueError, match="one row per reading"):
        trical.calibrate(log.mag, sensor="mag", up=log.up[:-1], dip_deg=DIP)
    with pytest.raises(ValueError, match="magnetometer"):
        trical.calibrate(log.mag, sensor="accel", up=log.up, dip_deg=DIP)
    with pytest.raises(trical.InputError, match="do not share one up"):
        trical.calibrate(log.mag, sensor="mag", model="yaw", up=np.random.default_rng(1).normal(size=log.up.shape),
                         dip_deg=DIP)
    up = log.up.copy()
    up[7] = 0
    with pytest.raises(ValueError, match="row 7"):
        trical.calibrate(log.mag, sensor="mag", up=up, dip_deg=DIP)


def test_parameters_file_round_trip(tmp_path):
    _, _, log = vehicle(16, 6.0)
    cal = trical.calibrate(log.mag, sensor="mag", up=log.up, dip_deg=DIP)
    path = tmp_path / "yaw.json"
    cal.save(path)
    d = json.loads(path.read_text())
    assert d["model"] == "yaw" and set(d["yaw"]) == {"dip_deg", "tilt_deg", "tilt_rms_deg", "vertical_calibrated",
                                                    "arc_gap_deg", "up"}
    back = trical.Calibration.load(path)
    assert back.model == "yaw" and back.yaw["dip_deg"] == DIP
    np.testing.assert_array_equal(back.matrix, cal.matrix)
    d["model"] = "full"
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="'yaw'"):
        trical.Calibration.load(path)


def write_vehicle_csv(path, log, field=48.0, g=9.80665):
    rows = np.column_stack([np.arange(len(log.mag)) * 0.02, g * log.up, field * log.mag])
    np.savetxt(path, rows, delimiter=",", header="t,ax,ay,az,mx,my,mz", comments="", fmt="%.6g")


def test_cli(tmp_path):
    _, _, log = vehicle(17, 6.0, n=600)
    csv = tmp_path / "turns.csv"
    write_vehicle_csv(csv, log)
    out = tmp_path / "p.json"
    p = run_trical("calibrate", csv, "--sensor", "mag", "--columns", "mx,my,mz", "--up-columns", "ax,ay,az",
                   "--heading-dip", "64", "--units", "uT", "-o", out)
    assert p.returncode == 0, p.stderr
    assert "model yaw" in p.stdout and "model:  yaw: turns about the vertical (up: +z)" in p.stdout
    assert json.loads(out.read_text())["model"] == "yaw"
    p = run_trical("calibrate", csv, "--sensor", "mag", "--columns", "mx,my,mz", "--model", "yaw")
    assert p.returncode == 2 and "--up-columns" in p.stderr and "Traceback" not in p.stderr
    p = run_trical("calibrate", csv, "--sensor", "mag", "--columns", "mx,my,mz", "--up-columns", "ax,ay,az")
    assert p.returncode == 2 and "dip" in p.stderr
    p = run_trical("calibrate", csv, "--sensor", "mag", "--columns", "mx,my,mz", "--up-columns", "ax,ay,mz",
                   "--heading-dip", "64")
    assert p.returncode == 2 and "overlap" in p.stderr
    p = run_trical("calibrate", csv, "--sensor", "mag", "--columns", "mx,my,mz", "--level", "+z", "--up-columns",
                   "ax,ay,az", "--heading-dip", "64")
    assert p.returncode == 2 and "give one" in p.stderr
    p = run_trical("calibrate", "-", "--sensor", "mag", "--columns", "mx,my,mz", "--up-columns", "ax,ay,az",
                   "--heading-dip", "64", stdin=csv.read_text())
    assert p.returncode == 2 and "'-'" in p.stderr
    # a level device without an accelerometer, southern hemisphere
    _, _, level = vehicle(18, 0.0, n=600, dip=-55.0)
    write_vehicle_csv(csv, level)
    p = run_trical("calibrate", csv, "--sensor", "mag", "--columns", "mx,my,mz", "--level", "+z", "--heading-dip",
                   "-55")
    assert p.returncode == 0, p.stderr
    assert "taken as the horizontal's" in p.stdout
