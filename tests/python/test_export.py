"""trical export: the ArduPilot and PX4 parameters, each applied with that autopilot's own formula
(written out here from its source, AP_Compass_Backend::correct_field and PX4's
calibration::Magnetometer/Accelerometer::Correct) to readings, against Calibration.apply.

The exported text is parsed back (what the autopilot would load), so the test covers the
printing too. Tolerance 1e-6 relative to the field: the values are printed with 9 significant
digits (5e-9 relative each, float32's own resolution is 6e-8), and the offsets are at most a
few fields here; a wrong sign, a transposed matrix or a unit factor makes errors of order 1.
"""

import subprocess
import sys

import numpy as np
import pytest

import trical
from trical import autopilot

TOL = 1e-6


def directions(rng, n):
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def mag_cal(unit="uT", field=48.0, canonical="symmetric", seed=0):
    rng = np.random.default_rng(seed)
    T = field * (np.eye(3) + 0.08 * rng.standard_normal((3, 3)))
    h = rng.uniform(-60, 60, 3)
    y = directions(rng, 2000) @ T.T + h + 0.2 * rng.standard_normal((2000, 3))
    return trical.calibrate(y, sensor="mag", input_unit=unit, canonical=canonical), y


def accel_cal(model, unit="g", seed=1):
    rng = np.random.default_rng(seed)
    T = np.diag([1.02, 0.97, 1.01]) + (0.02 * rng.standard_normal((3, 3)) if model == "full" else 0)
    h = np.array([0.03, -0.02, 0.05])
    y = directions(rng, 2000) @ T.T + h + 0.002 * rng.standard_normal((2000, 3))
    return trical.calibrate(y, sensor="accel", model=model, input_unit=unit), y


def parse(text, prefix=""):
    values = {}
    for line in text.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        parts = line.split()
        if prefix:
            assert parts[:2] == prefix.split()
            parts = parts[2:]
        values[parts[0]] = float(parts[1])
    return values


@pytest.mark.parametrize("unit,scale", [("uT", 10.0), ("gauss", 1000.0), ("0.1 uT", 1.0)])
def test_ardupilot_formula_reproduces_apply(unit, scale):
    cal, y = mag_cal(unit)
    text, loss = autopilot.params_text(cal, "ardupilot")
    assert loss is None
    p = parse(text)
    ofs = np.array([p["COMPASS_OFS_X"], p["COMPASS_OFS_Y"], p["COMPASS_OFS_Z"]])
    d = [p["COMPASS_DIA_X"], p["COMPASS_DIA_Y"], p["COMPASS_DIA_Z"]]
    o = [p["COMPASS_ODI_X"], p["COMPASS_ODI_Y"], p["COMPASS_ODI_Z"]]
    mat = np.array([[d[0], o[0], o[1]], [o[0], d[1], o[2]], [o[1], o[2], d[2]]])
    raw_mg = scale * y                        # what ArduPilot's driver hands correct_field
    out = (raw_mg + ofs) @ mat.T              # mag += offsets; mag = mat * mag
    field_mg = scale * cal.field_magnitude    # ArduPilot's output keeps the field's strength, in mG
    ref = cal.apply(y) / cal.field
    err = np.max(np.abs(out / field_mg - ref))
    assert err < TOL, err
    assert p["COMPASS_SCALE"] == 1.0
    assert np.all(np.abs(np.diag(mat) - 1) < 0.5)  # diagonals near 1, ArduPilot's sanity range


@pytest.mark.parametrize("unit,scale", [("uT", 0.01), ("mG", 0.001)])
def test_px4_mag_formula_reproduces_apply(unit, scale):
    cal, y = mag_cal(unit, field=48.0 if unit == "uT" else 480.0)
    text, _ = autopilot.params_text(cal, "px4")
    p = parse(text, "param set")
    off = np.array([p[f"CAL_MAG0_{a}OFF"] for a in "XYZ"])
    s = [p[f"CAL_MAG0_{a}SCALE"] for a in "XYZ"]
    od = [p[f"CAL_MAG0_{a}ODIAG"] for a in "XYZ"]
    S = np.array([[s[0], od[0], od[1]], [od[0], s[1], od[2]], [od[1], od[2], s[2]]])
    out = (scale * y - off) @ S.T            # _scale * (data - _offset), rotation none
    ref = cal.apply(y) / cal.field
    err = np.max(np.abs(out / (scale * cal.field_magnitude) - ref))
    assert err < TOL, err


def test_px4_accel_diagonal_is_exact_and_full_is_refused_or_lossy():
    cal, y = accel_cal("diagonal")
    p = parse(autopilot.params_text(cal, "px4")[0], "param set")
    off = np.array([p[f"CAL_ACC0_{a}OFF"] for a in "XYZ"])
    sc = np.array([p[f"CAL_ACC0_{a}SCALE"] for a in "XYZ"])
    out = (9.80665 * y - off) * sc           # (data - _offset).emult(_scale), data in m/s^2
    err = np.max(np.abs(out / 9.80665 - cal.apply(y) / cal.field))
    assert err < TOL, err

    full, y = accel_cal("full")
    with pytest.raises(autopilot.ExportError, match="off-diagonal"):
        autopilot.params_text(full, "px4")
    text, loss = autopilot.params_text(full, "px4", lossy=True)
    bound = float(loss.split("up to ")[1].split(" %")[0]) / 100
    p = parse(text, "param set")
    off = np.array([p[f"CAL_ACC0_{a}OFF"] for a in "XYZ"])
    sc = np.array([p[f"CAL_ACC0_{a}SCALE"] for a in "XYZ"])
    out = (9.80665 * y - off) * sc / 9.80665
    ref = full.apply(y) / full.field
    rel = np.linalg.norm(out - ref, axis=1) / np.linalg.norm(ref, axis=1)
    # the stated loss is the worst case over directions: the readings reach close to it, never beyond
    assert rel.max() <= bound * 1.001 and rel.max() > 0.5 * bound, (rel.max(), bound)


def test_refusals():
    cal, _ = mag_cal("counts")
    with pytest.raises(autopilot.ExportError, match="unit"):
        autopilot.params_text(cal, "ardupilot")
    assert autopilot.params_text(cal, "ardupilot", input_unit="uT")[0]
    ut, _ = mag_cal("uT")  # a recorded physical unit is what the offset is in: not overridden
    with pytest.raises(autopilot.InputUnitError, match="readings are in uT"):
        autopilot.params_text(ut, "px4", input_unit="mG")
    assert autopilot.params_text(ut, "px4", input_unit="uT")[0] == autopilot.params_text(ut, "px4")[0]
    with pytest.raises(autopilot.InputUnitError, match="unknown input unit"):
        autopilot.params_text(cal, "px4", input_unit="furlongs")
    upper, _ = mag_cal("uT", canonical="upper_triangular")
    with pytest.raises(autopilot.ExportError, match="symmetric"):
        autopilot.params_text(upper, "px4")
    acc, _ = accel_cal("diagonal")
    with pytest.raises(autopilot.ExportError, match="compass"):
        autopilot.params_text(acc, "ardupilot")


def trical_cli(*args):
    return subprocess.run([sys.executable, "-m", "trical", *args], capture_output=True, text=True)


def test_cli_export(tmp_path):
    cal, _ = mag_cal("uT")
    params = tmp_path / "mag.json"
    cal.save(params)
    r = trical_cli("export", str(params), "--format", "ardupilot", "--output", str(tmp_path / "c.parm"))
    assert r.returncode == 0, r.stderr
    assert parse((tmp_path / "c.parm").read_text())["COMPASS_SCALE"] == 1.0
    r = trical_cli("export", str(params), "--format", "json")
    assert r.returncode == 0 and trical.Calibration.from_dict(__import__("json").loads(r.stdout)).matrix.tolist() == cal.matrix.tolist()
    r = trical_cli("export", str(params), "--format", "c", "--prefix", "mag_cal")
    assert r.returncode == 0 and r.stdout == cal.to_c_header("mag_cal")
    acc, _ = accel_cal("full")
    acc.save(tmp_path / "acc.json")
    r = trical_cli("export", str(tmp_path / "acc.json"), "--format", "px4")
    assert r.returncode == 3 and "off-diagonal" in r.stderr and "Traceback" not in r.stderr
    r = trical_cli("export", str(tmp_path / "acc.json"), "--format", "px4", "--lossy")
    assert r.returncode == 0 and "dropped" in r.stderr and "LOSSY" in r.stdout
    r = trical_cli("export", str(tmp_path / "missing.json"), "--format", "px4")
    assert r.returncode == 2
    refused = trical.Calibration.from_dict({**cal.to_dict(), "verdict": "refused", "reasons": [
        {"code": "coverage", "message": "the directions point one way", "refuses": True}]})
    refused.save(tmp_path / "refused.json")
    for fmt in ("px4", "ardupilot", "c"):  # what a device applies: not from a refused calibration
        r = trical_cli("export", str(tmp_path / "refused.json"), "--format", fmt, "--output", str(tmp_path / "x"))
        assert r.returncode == 3 and "refused" in r.stderr and not (tmp_path / "x").exists()
        r = trical_cli("export", str(tmp_path / "refused.json"), "--format", fmt, "--force", "--output", str(tmp_path / "x"))
        assert r.returncode == 3 and (tmp_path / "x").exists()
        (tmp_path / "x").unlink()
    assert trical_cli("export", str(tmp_path / "refused.json"), "--format", "json").returncode == 0
    singular = {**cal.to_dict(), "matrix": [[0.0] * 3] * 3}
    (tmp_path / "sing.json").write_text(__import__("json").dumps(singular))
    r = trical_cli("export", str(tmp_path / "sing.json"), "--format", "ardupilot")
    assert r.returncode == 2 and "singular" in r.stderr
    for unit in ("mG", "furlongs"):  # contradicts the recorded uT / unknown: usage, one line
        r = trical_cli("export", str(params), "--format", "px4", "--input-unit", unit)
        assert r.returncode == 2 and "--input-unit" in r.stderr and len(r.stderr.strip().splitlines()) == 1
