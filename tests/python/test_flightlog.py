"""Flight logs in: small ArduPilot DataFlash and PX4 ULog files written by the tests
(tests/python/flightlogs.py, from the formats' documentation), read through pymavlink and pyulog
(the extra trical[flightlogs]), the autopilot's calibration undone, calibrated end to end and
exported; the export applied with the autopilot's code (transcribed in test_export.py)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import trical
from synthetic import directions
from trical import autopilot, flightlog, paramfiles
from flightlogs import dataflash_log, ulog
from test_export import ardupilot_correct_field

pytest.importorskip("pymavlink", reason="the extra trical[flightlogs] (tests/run.sh installs it with the test extra)")
pytest.importorskip("pyulog", reason="the extra trical[flightlogs] (tests/run.sh installs it with the test extra)")


def trical_cli(*args):
    return subprocess.run([sys.executable, "-m", "trical", *args], capture_output=True, text=True)


def truth(n=1500, field=480.0, seed=0, noise=1.5):
    """Raw readings in the sensor's frame (mG) of a soft- and hard-iron compass, and the truth."""
    rng = np.random.default_rng(seed)
    T = field * (np.eye(3) + np.array([[0.06, 0.02, -0.01], [0.02, -0.04, 0.03], [-0.01, 0.03, 0.02]]))
    h = np.array([120.0, -80.0, 200.0])
    d = directions(rng, n)
    return d @ T.T + h + noise * rng.standard_normal((n, 3)), d, T, h


def noise_floor(y, d, T, h, r):
    """RMS error of the true symmetric calibration (R T^-1's polar factor) on the noisy readings:
    what no calibration of these readings can beat."""
    u, _, vt = np.linalg.svd(np.linalg.inv(T))
    q = (u @ vt).T
    p = q @ np.linalg.inv(T)
    return np.sqrt(np.mean(np.linalg.norm((y - h) @ p.T @ r.T - d @ (r @ q).T, axis=1) ** 2))


OLD = {"COMPASS_EXTERNAL": 1, "COMPASS_ORIENT": 8, "AHRS_ORIENTATION": 0, "COMPASS_OFS_X": -50.0, "COMPASS_OFS_Y": 30.0,
       "COMPASS_OFS_Z": -100.0, "COMPASS_DIA_X": 1.02, "COMPASS_DIA_Y": 0.98, "COMPASS_DIA_Z": 1.01,
       "COMPASS_ODI_X": 0.01, "COMPASS_ODI_Y": -0.02, "COMPASS_ODI_Z": 0.005, "COMPASS_SCALE": 1.0}


def ardupilot_logged(y_sensor, params, mot, change_at=None, change=None):
    """What ArduPilot logs as MagX-Z: rotate_field (ROLL_180, COMPASS_ORIENT 8) and correct_field
    (transcribed, float32) with the parameters in force, the motor offsets added after the matrix."""
    out = ardupilot_correct_field(y_sensor, params, rot=8).astype(float) + mot
    if change_at is not None:
        later = ardupilot_correct_field(y_sensor, {**params, **change}, rot=8).astype(float) + mot
        out[change_at:] = later[change_at:]
    return out


def test_ardupilot_log_end_to_end(tmp_path):
    """A compass mounted ROLL_180 under an old, wrong calibration, a parameter changed in flight,
    motor offsets: the log's MAG fields are undone to the body-frame readings (within the log's
    whole-milligauss rounding), calibrated, exported without a rotation, and ArduPilot's code
    with the new parameters gives the true body-frame field (within the noise)."""
    y, d, T, h = truth()
    n = y.shape[0]
    mot = np.column_stack([np.linspace(0, 6, n), np.linspace(0, -4, n), np.zeros(n)])
    change = {"COMPASS_OFS_X": -20.0}
    logged = ardupilot_logged(y, OLD, mot, change_at=700, change=change)
    path = tmp_path / "flight.bin"
    dataflash_log(path, logged, OLD, changes=[(700, "COMPASS_OFS_X", -20.0)], mot=mot)

    r_o = autopilot.rotation(8)[2]
    samples = flightlog.read_flight_log(str(path), "mag")
    assert samples.data.shape == (n, 3) and samples.log["parameter_changes"] == 1
    # whole-mG logging, through mat^-1 (|mat^-1| ~ 1): at most about 1 mG per axis
    assert np.max(np.abs(samples.data - y @ r_o.T)) < 1.5

    r = trical_cli("calibrate", str(path), "--sensor", "mag", "--output", str(tmp_path / "mag.json"))
    assert r.returncode == 0, r.stderr
    assert "ArduPilot DataFlash MAG messages of compass 0, calibration undone" in r.stdout
    saved = json.loads((tmp_path / "mag.json").read_text())
    assert saved["input_unit"] == "mG" and saved["input"]["log"]["autopilot"] == "ardupilot"
    assert saved["verdict"] == "good", saved["reasons"]

    r = trical_cli("export", str(tmp_path / "mag.json"), "--format", "ardupilot", "--output", str(tmp_path / "c.parm"))
    assert r.returncode == 0 and "ArduPilot's own" in r.stderr, r.stderr
    new = {**OLD, **paramfiles.read_parm((tmp_path / "c.parm").read_text())}
    out = ardupilot_correct_field(y, new, rot=8).astype(float)
    cal = trical.Calibration.load(tmp_path / "mag.json")
    # the symmetric calibration maps direction d to Q d (Q the rotation of T^-1's polar factor: the
    # readings fix M only up to a rotation); ArduPilot's output is then R_o Q d, in the body frame
    u, _, vt = np.linalg.svd(np.linalg.inv(T))
    body = d @ (r_o @ (u @ vt).T).T
    err = np.linalg.norm(out / cal.field_magnitude - body, axis=1)
    old = ardupilot_correct_field(y, OLD, rot=8).astype(float)
    old_err = np.linalg.norm(old / np.median(np.linalg.norm(old, axis=1)) - body, axis=1)
    # the floor: the true calibration applied to the same noisy readings (noise 1.5 mG per axis of
    # 480 mG: 0.54 % as a vector); the log's whole-mG rounding and the fit may add 10 %
    rms = np.sqrt(np.mean(err ** 2))
    assert rms < 1.1 * noise_floor(y, d, T, h, r_o), (rms, noise_floor(y, d, T, h, r_o))
    assert np.sqrt(np.mean(old_err ** 2)) > 10 * rms
    # its readings are ArduPilot's body frame already: a rotation on top is refused
    r = trical_cli("export", str(tmp_path / "mag.json"), "--format", "ardupilot", "--orientation", "ROLL_180")
    assert r.returncode == 2 and "twice" in r.stderr


def test_ardupilot_log_refusals(tmp_path):
    y, _, _, _ = truth(n=200)
    good = tmp_path / "ok.bin"
    dataflash_log(good, ardupilot_logged(y, OLD, np.zeros_like(y)), OLD)
    cases = [(["calibrate", str(good), "--sensor", "mag", "--instance", "1"], "no MAG messages of compass instance 1 "
              "in this DataFlash log (logged: 0)"),
             (["calibrate", str(good), "--sensor", "accel"], "its accelerometer readings (IMU) are not read yet"),
             (["calibrate", str(good), "--sensor", "mag", "--columns", "0,1,2"], "--columns is not for a flight log"),
             (["calibrate", str(good), "--sensor", "mag", "--units", "uT"], "logs its readings in mG")]
    for args, message in cases:
        r = trical_cli(*args)
        assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, (args, r.stderr)
    truncated = tmp_path / "cut.bin"
    truncated.write_bytes(good.read_bytes()[:150])   # the formats and a few parameters: no MAG message
    r = trical_cli("calibrate", str(truncated), "--sensor", "mag")
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    csv = tmp_path / "x.csv"
    csv.write_text("mx,my,mz\n" + "\n".join(f"{a},{b},{c}" for a, b, c in y) + "\n")
    r = trical_cli("calibrate", str(csv), "--sensor", "mag", "--instance", "1")
    assert r.returncode == 2 and "--instance is for flight logs" in r.stderr


def test_ardupilot_offsets_that_are_not_the_compass_are_refused(tmp_path):
    """The logged OfsX-Z are the offsets in force: parameters that disagree belong to another
    compass (the priority changed), and undoing with them would be wrong: refused, exit 2."""
    y, _, _, _ = truth(n=200)
    logged = ardupilot_logged(y, OLD, np.zeros_like(y))
    path = tmp_path / "other.bin"
    dataflash_log(path, logged, OLD)
    blob = bytearray(path.read_bytes())
    # rewrite the logged PARM COMPASS_OFS_X value (-50) to 400: the MAG messages still log OfsX -50
    name = b"COMPASS_OFS_X".ljust(16, b"\0")
    at = blob.index(name) + 16
    blob[at:at + 4] = np.float32(400.0).tobytes()
    path.write_bytes(bytes(blob))
    r = trical_cli("calibrate", str(path), "--sensor", "mag")
    assert r.returncode == 2 and "not this compass's" in r.stderr, r.stderr


def test_px4_ulog_end_to_end(tmp_path):
    """sensor_mag is logged before PX4's calibration: read as it is, its device id recorded; the
    export writes CAL_MAG1_* (the slot whose CAL_MAG1_ID held the device in the log) with
    CAL_MAG1_ID, and PX4's correction of the raw readings gives the true field."""
    y, d, T, h = truth(field=480.0, seed=2)
    gauss = y / 1000.0
    params = {"CAL_MAG0_ID": 123, "CAL_MAG1_ID": 396825, "CAL_MAG1_XOFF": 0.05, "CAL_MAG1_YOFF": 0.0,
              "CAL_MAG1_ZOFF": 0.0, "CAL_MAG1_XSCALE": 1.0, "CAL_MAG1_YSCALE": 1.0, "CAL_MAG1_ZSCALE": 1.0}
    path = tmp_path / "flight.ulg"
    ulog(path, "sensor_mag", gauss, 396825, params)
    r = trical_cli("calibrate", str(path), "--sensor", "mag", "--output", str(tmp_path / "mag.json"))
    assert r.returncode == 0, r.stderr
    assert "device 396825 (calibrated by CAL_MAG1_*" in r.stdout
    saved = json.loads((tmp_path / "mag.json").read_text())
    assert saved["input_unit"] == "gauss" and saved["input"]["log"]["device_id"] == 396825
    r = trical_cli("export", str(tmp_path / "mag.json"), "--format", "px4-qgc")
    assert r.returncode == 0, r.stderr
    q = paramfiles.read_qgc(r.stdout)
    assert q["CAL_MAG1_ID"][:2] == (396825.0, 6) and "CAL_MAG0_XOFF" not in q
    off = np.array([q[f"CAL_MAG1_{a}OFF"][0] for a in "XYZ"])
    s = [q[f"CAL_MAG1_{a}SCALE"][0] for a in "XYZ"]
    od = [q[f"CAL_MAG1_{a}ODIAG"][0] for a in "XYZ"]
    S = np.array([[s[0], od[0], od[1]], [od[0], s[1], od[2]], [od[1], od[2], s[2]]])
    out = (gauss - off) @ S.T
    cal = trical.Calibration.load(tmp_path / "mag.json")
    # the symmetric calibration of the readings: direction d mapped to R_f * Q d, Q the rotation
    # between T^-1 and its polar factor (the readings fix M only up to a rotation)
    u, _, vt = np.linalg.svd(np.linalg.inv(T))
    q_rot = (u @ vt).T
    want = d @ q_rot.T
    err = np.linalg.norm(out / cal.field_magnitude - want, axis=1)
    rms = np.sqrt(np.mean(err ** 2))
    assert rms < 1.1 * noise_floor(y, d, T, h, np.eye(3)), (rms, noise_floor(y, d, T, h, np.eye(3)))


def test_px4_ulog_accelerometer_and_instances(tmp_path):
    rng = np.random.default_rng(4)
    acc = 9.80665 * directions(rng, 600) @ np.diag([1.01, 0.99, 1.02]) + [0.1, -0.2, 0.15]
    path = tmp_path / "acc.ulg"
    ulog(path, "sensor_accel", acc + 0.005 * rng.standard_normal(acc.shape), 1310988, {"CAL_ACC0_ID": 0},
         multi_id=1)
    r = trical_cli("calibrate", str(path), "--sensor", "accel", "--model", "diagonal", "--output", str(tmp_path / "a.json"))
    assert r.returncode == 0, r.stderr
    assert "uncalibrated" in r.stdout
    cal = trical.Calibration.load(tmp_path / "a.json")
    assert cal.input_unit == "m/s^2" and np.allclose(cal.offset, [0.1, -0.2, 0.15], atol=0.01)
    r = trical_cli("calibrate", str(path), "--sensor", "accel", "--instance", "0")
    assert r.returncode == 2 and "no sensor_accel instance 0 (logged: 1)" in r.stderr
    r = trical_cli("calibrate", str(path), "--sensor", "mag")
    assert r.returncode == 2 and "no sensor_mag messages" in r.stderr
