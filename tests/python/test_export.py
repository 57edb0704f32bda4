"""trical export: the ArduPilot and PX4 parameters, each applied with that autopilot's own code
(written out here from its source, run in float32 as the autopilot runs it) to readings, against
Calibration.apply; the rotated compass; the pre-arm checks and PX4's thresholds; the files.

The independent references, transcribed from the autopilots' sources (not from trical):
- ArduPilot ``Vector3<T>::rotate`` (libraries/AP_Math/vector3.cpp): the component formulas of
  each rotation case, below as ``AP_ROTATE``;
- ``AP_Compass_Backend::rotate_field`` + ``correct_field`` (AP_Compass_Backend.cpp): rotate,
  ``mag += offsets``, ``mag *= scale_factor``, ``mag = mat * mag``;
- ``AP_InertialSensor_Backend::_rotate_and_correct_accel``: ``accel -= offset; accel.x *= scale.x``;
- PX4 ``calibration::Magnetometer::Correct``: ``_scale * (data - _offset)`` and
  ``Accelerometer::Correct``: ``(data - _offset).emult(_scale)``.

The exported text is parsed back by the file readers (what a ground station would load), so
the tests cover the printing too. Tolerance 2e-6 of the field: the values are float32 (what the
autopilots store: 6e-8 relative each) and the autopilots' arithmetic is float32 (a few 1e-7 of
the largest term; the offsets are at most a few fields here); a wrong sign, a transposed matrix,
a rotation applied the wrong way or a unit factor makes errors of order 1.
"""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import trical
from synthetic import directions
from trical import autopilot, paramfiles

TOL = 2e-6
GOLDEN = Path(__file__).parent / "golden"
f32 = np.float32


def mag_cal(unit="uT", field=48.0, canonical="symmetric", seed=0, offset=60.0):
    rng = np.random.default_rng(seed)
    T = field * (np.eye(3) + 0.08 * rng.standard_normal((3, 3)))
    h = rng.uniform(-offset, offset, 3) * field / 48.0
    y = directions(rng, 2000) @ T.T + h + 0.2 * field / 48.0 * rng.standard_normal((2000, 3))
    return trical.calibrate(y, sensor="mag", input_unit=unit, canonical=canonical), y


def accel_cal(model, unit="g", seed=1):
    rng = np.random.default_rng(seed)
    T = np.diag([1.02, 0.97, 1.01]) + (0.02 * rng.standard_normal((3, 3)) if model == "full" else 0)
    h = np.array([0.03, -0.02, 0.05])
    y = directions(rng, 2000) @ T.T + h + 0.002 * rng.standard_normal((2000, 3))
    return trical.calibrate(y, sensor="accel", model=model, input_unit=unit), y


def text_of(cal, fmt, **kw):
    return paramfiles.export_file(cal, fmt, **kw)


def read(text, fmt):
    """NAME -> value through the reader of the format's layout."""
    layout = paramfiles.FORMATS[fmt][1]
    if layout == "qgc":
        return {k: v[0] for k, v in paramfiles.read_qgc(text).items()}
    return paramfiles.read_parm(text) if layout == "parm" else paramfiles.read_shell(text)


# ---- ArduPilot's code, transcribed (float32) --------------------------------------------

H = f32(0.70710678118654757)
#: Vector3<T>::rotate, case by case (vector3.cpp): (x, y, z) -> rotated, in float32
AP_ROTATE = {
    0: lambda x, y, z: (x, y, z),
    2: lambda x, y, z: (-y, x, z),                                  # YAW_90
    1: lambda x, y, z: (H * (x - y), H * (x + y), z),                # YAW_45
    6: lambda x, y, z: (y, -x, z),                                  # YAW_270
    8: lambda x, y, z: (x, -y, -z),                                 # ROLL_180
    10: lambda x, y, z: (y, x, -z),                                 # ROLL_180_YAW_90
    16: lambda x, y, z: (x, -z, y),                                 # ROLL_90
    18: lambda x, y, z: (z, x, y),                                  # ROLL_90_YAW_90: (x,-z,y) then yaw 90
    23: lambda x, y, z: (-H * (x + z), H * (x - z), -y),            # ROLL_270_YAW_135: (x,z,-y) then yaw 135
    25: lambda x, y, z: (-z, y, x),                                 # PITCH_270
    38: lambda x, y, z: (f32(0.143039) * x + f32(0.368776) * y + f32(-0.918446) * z,   # ROLL_90_PITCH_68_YAW_293
                         f32(-0.332133) * x + f32(-0.856289) * y + f32(-0.395546) * z,
                         f32(-0.932324) * x + f32(0.361625) * y + f32(0.0) * z),
}


def ardupilot_correct_field(raw_mg, p, rot=0, k=""):
    """rotate_field (COMPASS_ORIENT) then correct_field, float32, on (N, 3) readings in mG."""
    v = raw_mg.astype(f32)
    x, y, z = AP_ROTATE[rot](v[:, 0], v[:, 1], v[:, 2])
    mag = np.column_stack([x, y, z]).astype(f32)
    mag = mag + np.array([p[f"COMPASS_OFS{k}_{a}"] for a in "XYZ"], dtype=f32)
    scale = f32(p[f"COMPASS_SCALE{k}"])
    if 1 / 1.5 <= scale <= 1.5:  # Compass::have_scale_factor
        mag = mag * scale
    d = [p[f"COMPASS_DIA{k}_{a}"] for a in "XYZ"]
    o = [p[f"COMPASS_ODI{k}_{a}"] for a in "XYZ"]
    mat = np.array([[d[0], o[0], o[1]], [o[0], d[1], o[2]], [o[1], o[2], d[2]]], dtype=f32)
    return np.column_stack([mag[:, 0] * mat[i, 0] + mag[:, 1] * mat[i, 1] + mag[:, 2] * mat[i, 2]
                            for i in range(3)]).astype(f32)


@pytest.mark.parametrize("fmt", ["ardupilot", "ardupilot-qgc"])
@pytest.mark.parametrize("unit,scale,field", [("uT", 10.0, 48.0), ("gauss", 1000.0, 0.48), ("0.1 uT", 1.0, 480.0)])
def test_ardupilot_formula_reproduces_apply(fmt, unit, scale, field):
    cal, y = mag_cal(unit, field)
    text, exp = text_of(cal, fmt)
    p = read(text, fmt)
    out = ardupilot_correct_field(scale * y, p)
    field_mg = scale * cal.field_magnitude    # ArduPilot's output keeps the field's strength, in mG
    ref = cal.apply(y) / cal.field
    err = np.max(np.abs(out / field_mg - ref))
    assert err < TOL, err
    assert p["COMPASS_SCALE"] == 1.0
    assert any("assumed mounted unrotated" in n for n in exp.notes)  # no orientation given: said


@pytest.mark.parametrize("rot", sorted(AP_ROTATE))
def test_rotated_compass_export_matches_ardupilot(rot):
    """A compass mounted rotated: ArduPilot rotates each reading (COMPASS_ORIENT) before it applies
    COMPASS_OFS and the matrix; the export with --orientation gives the body-frame field
    R_o * calibrated. The unrotated export (the old behaviour) is off by about the field's size
    for a rotation that is not NONE (regression of the issue's finding: 1.5-1.6 field units; here
    more than 0.3 of the field, the offsets being 1-1.2 fields)."""
    cal, y = mag_cal("uT", 48.0, seed=3)
    number, name, r = autopilot.rotation(rot)
    text, exp = text_of(cal, "ardupilot", orientation=str(rot))
    out = ardupilot_correct_field(10.0 * y, read(text, "ardupilot"), rot)
    want = (cal.apply(y) / cal.field) @ r.T
    err = np.max(np.abs(out / (10.0 * cal.field_magnitude) - want))
    assert err < TOL, (name, err)
    if rot != 0:
        naive = ardupilot_correct_field(10.0 * y, read(text_of(cal, "ardupilot")[0], "ardupilot"), rot)
        naive_err = np.max(np.linalg.norm(naive / (10.0 * cal.field_magnitude) - want, axis=1))
        assert naive_err > 0.3, naive_err


def test_rotation_table():
    """Every rotation of ArduPilot's enum: a proper rotation; numbers, names (with or without
    ROTATION_, Mission Planner's "Roll180Yaw90") and the custom ones refused by name."""
    assert sorted(autopilot.ROTATIONS) == list(range(44))
    for n in autopilot.ROTATIONS:
        _, _, r = autopilot.rotation(n)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(r), 1)
    assert autopilot.rotation("ROTATION_ROLL_180_YAW_90")[0] == 10
    assert autopilot.rotation("Roll180Yaw90")[0] == 10 and autopilot.rotation(" 38 ")[0] == 38
    for bad in ("100", "CUSTOM_1", "44", "SIDEWAYS", "-1"):
        with pytest.raises(autopilot.OrientationError):
            autopilot.rotation(bad)
    # the transcribed cases agree with the table (a check of the transcription as much as of trical)
    v = np.random.default_rng(0).standard_normal((5, 3))
    for n, f in AP_ROTATE.items():
        got = np.column_stack(f(*v.T.astype(f32)))
        assert np.allclose(got, v @ autopilot.rotation(n)[2].T, atol=2e-6), n


def test_ardupilot_params_file_gives_the_orientation(tmp_path):
    cal, _ = mag_cal("uT")
    by_option = text_of(cal, "ardupilot", orientation="ROLL_180")[0].splitlines()[-10:]
    external = {"COMPASS_EXTERNAL": 1, "COMPASS_ORIENT": 8, "AHRS_ORIENTATION": 0}
    assert text_of(cal, "ardupilot", vehicle=external)[0].splitlines()[-10:] == by_option
    internal = {"COMPASS_EXTERNAL": 0, "COMPASS_ORIENT": 0, "AHRS_ORIENTATION": 8}
    assert text_of(cal, "ardupilot", vehicle=internal)[0].splitlines()[-10:] == by_option
    with pytest.raises(autopilot.OrientationError, match="disagree"):
        text_of(cal, "ardupilot", vehicle=external, orientation="YAW_90")
    with pytest.raises(autopilot.OrientationError, match="COMPASS_EXTERNAL"):
        text_of(cal, "ardupilot", vehicle={"AHRS_ORIENTATION": 0})
    # the second compass reads COMPASS_EXTERN2 / COMPASS_ORIENT2 and writes COMPASS_OFS2_*
    text, _ = text_of(cal, "ardupilot", instance=1, vehicle={"COMPASS_EXTERN2": 1, "COMPASS_ORIENT2": 8})
    p = paramfiles.read_parm(text)
    assert "COMPASS_OFS2_X" in p and "COMPASS_OFS_X" not in p
    assert [p[k] for k in ("COMPASS_OFS2_X", "COMPASS_DIA2_Z")] == \
        [paramfiles.read_parm("\n".join(by_option))[k] for k in ("COMPASS_OFS_X", "COMPASS_DIA_Z")]


def test_ardupilot_prearm_checks():
    """|COMPASS_OFS| above COMPASS_OFFS_MAX and a field outside 185-875 mG are warned about, with
    the pre-arm message ArduPilot prints."""
    big, _ = mag_cal("uT", 48.0, offset=300.0, seed=5)   # offsets up to 3000 mG
    exp = text_of(big, "ardupilot")[1]
    length = np.linalg.norm(10 * np.asarray(big.offset))
    assert length > 1800 and any("Compass offsets too high" in w for w in exp.warnings)
    assert not text_of(big, "ardupilot", vehicle={"COMPASS_OFFS_MAX": 4000, "COMPASS_EXTERNAL": 0,
                                                   "AHRS_ORIENTATION": 0})[1].warnings
    weak, _ = mag_cal("uT", 17.0, seed=6)                # 170 mG: plausible raw, below ArduPilot's 185
    assert any("Check mag field" in w for w in text_of(weak, "ardupilot")[1].warnings)
    ok, _ = mag_cal("uT", 48.0)
    assert text_of(ok, "ardupilot")[1].warnings == []


def test_ardupilot_accelerometer_matches_ins_correction():
    cal, y = accel_cal("diagonal")
    text, exp = text_of(cal, "ardupilot")
    p = paramfiles.read_parm(text)
    acc = (f32(9.80665) * y.astype(f32)) - np.array([p[f"INS_ACCOFFS_{a}"] for a in "XYZ"], dtype=f32)
    acc = acc * np.array([p[f"INS_ACCSCAL_{a}"] for a in "XYZ"], dtype=f32)  # accel.x *= accel_scale.x
    err = np.max(np.abs(acc / 9.80665 - cal.apply(y) / cal.field))
    assert err < TOL, err
    full, _ = accel_cal("full")
    with pytest.raises(autopilot.ExportError, match="off-diagonal"):
        text_of(full, "ardupilot")
    assert "LOSSY" in text_of(full, "ardupilot", lossy=True)[0]


@pytest.mark.parametrize("fmt", ["px4", "px4-qgc"])
@pytest.mark.parametrize("unit,scale", [("uT", 0.01), ("mG", 0.001)])
def test_px4_mag_formula_reproduces_apply(fmt, unit, scale):
    cal, y = mag_cal(unit, field=48.0 if unit == "uT" else 480.0)
    p = read(text_of(cal, fmt)[0], fmt)
    off = np.array([p[f"CAL_MAG0_{a}OFF"] for a in "XYZ"], dtype=f32)
    s = [p[f"CAL_MAG0_{a}SCALE"] for a in "XYZ"]
    od = [p[f"CAL_MAG0_{a}ODIAG"] for a in "XYZ"]
    S = np.array([[s[0], od[0], od[1]], [od[0], s[1], od[2]], [od[1], od[2], s[2]]], dtype=f32)
    out = (f32(scale) * y.astype(f32) - off) @ S.T   # _scale * (data - _offset), rotation none
    err = np.max(np.abs(out / (scale * cal.field_magnitude) - cal.apply(y) / cal.field))
    assert err < TOL, err


def test_px4_accel_diagonal_is_exact_and_full_is_refused_or_lossy():
    cal, y = accel_cal("diagonal")
    p = read(text_of(cal, "px4")[0], "px4")
    off = np.array([p[f"CAL_ACC0_{a}OFF"] for a in "XYZ"], dtype=f32)
    sc = np.array([p[f"CAL_ACC0_{a}SCALE"] for a in "XYZ"], dtype=f32)
    out = (f32(9.80665) * y.astype(f32) - off) * sc           # (data - _offset).emult(_scale)
    err = np.max(np.abs(out / 9.80665 - cal.apply(y) / cal.field))
    assert err < TOL, err

    full, y = accel_cal("full")
    with pytest.raises(autopilot.ExportError, match="off-diagonal"):
        text_of(full, "px4")
    text, exp = text_of(full, "px4", lossy=True)
    printed = exp.loss.split("up to ")[1].split(" %")[0]
    # printed to 3 significant digits: the worst case is within half its last digit
    bound = (float(printed) + 0.5 * 10.0 ** (math.floor(math.log10(float(printed))) - 2)) / 100
    p = read(text, "px4")
    off = np.array([p[f"CAL_ACC0_{a}OFF"] for a in "XYZ"])
    sc = np.array([p[f"CAL_ACC0_{a}SCALE"] for a in "XYZ"])
    out = (9.80665 * y - off) * sc / 9.80665
    ref = full.apply(y) / full.field
    rel = np.linalg.norm(out - ref, axis=1) / np.linalg.norm(ref, axis=1)
    # the stated loss is the worst case over directions: the readings reach close to it, never beyond
    assert rel.max() <= bound * 1.001 and rel.max() > 0.5 * bound, (rel.max(), bound)


def test_px4_device_id_and_instance():
    cal, _ = mag_cal("uT")
    text, exp = text_of(cal, "px4-qgc")
    assert "CAL_MAG0_ID" not in paramfiles.read_qgc(text) and "param show CAL_MAG0_ID" in " ".join(exp.notes)
    q = paramfiles.read_qgc(text_of(cal, "px4-qgc", device_id=396825, instance=2)[0])
    assert q["CAL_MAG2_ID"] == (396825.0, 6, 1, 1) and q["CAL_MAG2_XOFF"][1] == 9 and "CAL_MAG0_XOFF" not in q
    # an id above 2^31 is stored as the INT32 parameter holds it
    assert paramfiles.read_shell(text_of(cal, "px4", device_id=2 ** 32 - 5)[0])["CAL_MAG0_ID"] == -5
    # from the vehicle's parameter file
    assert paramfiles.read_shell(text_of(cal, "px4", vehicle={"CAL_MAG0_ID": 73225})[0])["CAL_MAG0_ID"] == 73225
    with pytest.raises(autopilot.InputUnitError):
        text_of(cal, "px4", instance=4)
    with pytest.raises(autopilot.InputUnitError):
        text_of(cal, "ardupilot", instance=3)


def px4_setter(held, new, threshold):
    """PX4's set_offset / set_scale / set_offdiagonal: the new vector only when it differs from
    the held one by more than the threshold (Vector3f(_offset - offset).longerThan(0.01f))."""
    return new if np.linalg.norm(np.asarray(held) - np.asarray(new)) > threshold else np.asarray(held)


def test_px4_thresholds_warn_and_state_the_loss():
    """A near-identity magnetometer calibration: PX4 keeps its defaults for the vectors within
    its thresholds. The warning states what that costs; applying PX4's setter logic (from a boot:
    offset 0, scale 1, off-diagonals 0) to the exported values loses exactly that much."""
    rng = np.random.default_rng(9)
    T = 48.0 * np.array([[1.004, 0.001, 0.0], [0.001, 0.997, 0.002], [0.0, 0.002, 1.003]])
    y = directions(rng, 3000) @ T.T + np.array([0.2, -0.15, 0.1]) + 0.02 * rng.standard_normal((3000, 3))
    cal = trical.calibrate(y, sensor="mag", input_unit="uT")
    text, exp = text_of(cal, "px4")
    assert len(exp.warnings) >= 2, exp.warnings
    p = read(text, "px4")
    off = np.array([p[f"CAL_MAG0_{a}OFF"] for a in "XYZ"])
    s = np.array([p[f"CAL_MAG0_{a}SCALE"] for a in "XYZ"])
    od = np.array([p[f"CAL_MAG0_{a}ODIAG"] for a in "XYZ"])
    off_px4 = px4_setter(np.zeros(3), off, 0.005)
    s_px4 = px4_setter(np.ones(3), s, 0.01)
    od_px4 = px4_setter(np.zeros(3), od, 0.01)
    S = np.array([[s_px4[0], od_px4[0], od_px4[1]], [od_px4[0], s_px4[1], od_px4[2]], [od_px4[1], od_px4[2], s_px4[2]]])
    out = (0.01 * y - off_px4) @ S.T / (0.01 * cal.field_magnitude)
    ref = cal.apply(y) / cal.field
    actual = np.max(np.linalg.norm(out - ref, axis=1))
    stated = sum(float(re.search(r"up to ([0-9.e-]+) %", w).group(1)) / 100 for w in exp.warnings)
    # the per-vector losses add up (to first order) to at most the stated sum; the readings reach most of it
    assert 0.3 * stated < actual <= 1.05 * stated, (actual, stated)
    assert actual > 0.004  # the 0.5-1.1 % the issue names: lost silently before
    # against the vehicle's current values (--params): the values it holds already lose nothing;
    # a vehicle holding PX4's defaults is the boot case again
    assert text_of(cal, "px4", vehicle=dict(p))[1].warnings == []
    defaults = {**{f"CAL_MAG0_{a}OFF": 0.0 for a in "XYZ"}, **{f"CAL_MAG0_{a}SCALE": 1.0 for a in "XYZ"}}
    held = text_of(cal, "px4", vehicle=defaults)[1].warnings
    assert len(held) == len(exp.warnings) and all("current values" in w for w in held)


# ---- the files: golden files of the documented layouts, and the readers ------------------

def fixed_calibration(sensor="mag"):
    """A calibration with fixed numbers (the golden files do not depend on a solver's last bits)."""
    cal, _ = mag_cal("uT") if sensor == "mag" else accel_cal("diagonal")
    d = cal.to_dict()
    if sensor == "mag":
        d.update(matrix=[[0.0205, 0.0004, -0.0002], [0.0004, 0.0212, 0.0003], [-0.0002, 0.0003, 0.0198]],
                 offset=[12.5, -31.0, 7.25], field_magnitude=48.25)
    else:
        d.update(matrix=[[0.98, 0.0, 0.0], [0.0, 1.03, 0.0], [0.0, 0.0, 0.99]], offset=[0.03, -0.02, 0.05],
                 field_magnitude=1.0)
    d.update(trical_version="golden", verdict="good", reasons=[])
    return trical.Calibration.from_dict(d)


GOLDEN_CASES = [("ardupilot-parm", "mag", {"orientation": "ROLL_180"}, "ardupilot_mag.parm"),
                ("ardupilot-qgc", "mag", {"orientation": "YAW_90", "system_id": 3}, "ardupilot_mag.params"),
                ("ardupilot-parm", "accel", {}, "ardupilot_accel.parm"),
                ("px4-shell", "mag", {"device_id": 396825}, "px4_mag.sh"),
                ("px4-qgc", "mag", {"device_id": 396825, "instance": 1}, "px4_mag.params"),
                ("px4-qgc", "accel", {"device_id": 1310988}, "px4_accel.params")]

#: each layout's data lines, as its documentation gives them (not trical's writer)
LAYOUT = {"parm": re.compile(r"[A-Z][A-Z0-9_]{0,15},-?[0-9.]+(e[-+][0-9]+)?"),
          "shell": re.compile(r"param set [A-Z][A-Z0-9_]{0,15} -?[0-9.]+(e[-+][0-9]+)?"),
          "qgc": re.compile(r"[0-9]+\t[0-9]+\t[A-Z][A-Z0-9_]{0,15}\t-?[0-9.]+(e[-+][0-9]+)?\t(6|9)")}


@pytest.mark.parametrize("fmt,sensor,kw,name", GOLDEN_CASES)
def test_golden_files(fmt, sensor, kw, name):
    """Regression check against the files in tests/python/golden (reviewed by hand against the
    layouts' documentation), and every line against the documented layout: data lines of the
    form above (names at most 16 characters, MAVLink's limit), comments starting with '#'."""
    text, _ = text_of(fixed_calibration(sensor), fmt, source="cal.json", **kw)
    layout = paramfiles.FORMATS[fmt][1]
    for line in text.splitlines():
        assert line.startswith("#") or LAYOUT[layout].fullmatch(line), line
    if layout == "qgc":
        assert text.startswith(f"# Onboard parameters for Vehicle {kw.get('system_id', 1)}\n")
        assert "\n# Vehicle-Id Component-Id Name Value Type\n" in text
        assert all(line.split("\t")[0] == str(kw.get("system_id", 1)) for line in text.splitlines() if "\t" in line)
    assert text == (GOLDEN / name).read_text(), f"{name} changed: review it, then rewrite the golden file"


@pytest.mark.parametrize("fmt", sorted(paramfiles.FORMATS))
def test_round_trip_through_the_readers(fmt):
    """Every value read back from each format is the float32 the autopilot stores, exactly; its
    error against trical's double value is float32's rounding (at most 6e-8 relative)."""
    cal = fixed_calibration("mag")
    text, exp = text_of(cal, fmt, **({"device_id": 396825} if fmt.startswith("px4") else {}))
    back = read(text, fmt)
    assert list(back) == [p.name for p in exp.params]
    worst = 0.0
    for p in exp.params:
        assert np.float32(back[p.name]) == np.float32(p.value), p
        if p.value:
            worst = max(worst, abs(back[p.name] - p.value) / abs(p.value))
    assert worst <= 2 ** -24, worst
    assert paramfiles.read_text(text, "x") == back  # the layout is recognised


def test_readers_refuse_what_is_not_the_layout():
    with pytest.raises(paramfiles.ParamFileError, match="line 2"):
        paramfiles.read_parm("A,1\nB 1 2\n")
    with pytest.raises(paramfiles.ParamFileError, match="five tab-separated"):
        paramfiles.read_qgc("1\t1\tA\t1\n")
    with pytest.raises(paramfiles.ParamFileError, match="not a number"):
        paramfiles.read_shell("param set A x1\n")
    # Mission Planner's own files: comma-separated, and MAVProxy's padded "NAME  VALUE"
    assert paramfiles.read_text("# saved\nCOMPASS_ORIENT,8\nAHRS_ORIENTATION   0.000000\n", "x") == \
        {"COMPASS_ORIENT": 8.0, "AHRS_ORIENTATION": 0.0}


# ---- the command line --------------------------------------------------------------------

def trical_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "trical", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_export(tmp_path):
    cal, _ = mag_cal("uT")
    params = tmp_path / "mag.json"
    cal.save(params)
    r = trical_cli("export", str(params), "--format", "ardupilot", "--output", str(tmp_path / "c.parm"))
    assert r.returncode == 0, r.stderr
    assert "assumed mounted unrotated" in r.stderr
    assert paramfiles.read_parm((tmp_path / "c.parm").read_text())["COMPASS_SCALE"] == 1.0
    r = trical_cli("export", str(params), "--format", "json")
    assert r.returncode == 0 and trical.Calibration.from_dict(json.loads(r.stdout)).matrix.tolist() == cal.matrix.tolist()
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
    for fmt in ("px4", "ardupilot", "c", "px4-qgc"):  # what a device applies: not from a refused calibration
        r = trical_cli("export", str(tmp_path / "refused.json"), "--format", fmt, "--output", str(tmp_path / "x"))
        assert r.returncode == 3 and "refused" in r.stderr and not (tmp_path / "x").exists()
        r = trical_cli("export", str(tmp_path / "refused.json"), "--format", fmt, "--force", "--output", str(tmp_path / "x"))
        assert r.returncode == 3 and (tmp_path / "x").exists()
        (tmp_path / "x").unlink()
    assert trical_cli("export", str(tmp_path / "refused.json"), "--format", "json").returncode == 0
    singular = {**cal.to_dict(), "matrix": [[0.0] * 3] * 3}
    (tmp_path / "sing.json").write_text(json.dumps(singular))
    r = trical_cli("export", str(tmp_path / "sing.json"), "--format", "ardupilot")
    assert r.returncode == 2 and "singular" in r.stderr
    for unit in ("mG", "furlongs"):  # contradicts the recorded uT / unknown: usage, one line
        r = trical_cli("export", str(params), "--format", "px4", "--input-unit", unit)
        assert r.returncode == 2 and "--input-unit" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_cli_export_options(tmp_path):
    big, _ = mag_cal("uT", 48.0, offset=300.0, seed=5)
    big.save(tmp_path / "big.json")
    out = tmp_path / "out.params"
    r = trical_cli("export", str(tmp_path / "big.json"), "--format", "ardupilot-qgc", "--output", str(out))
    assert r.returncode == 0 and "Compass offsets too high" in r.stderr and out.exists()
    out.unlink()
    r = trical_cli("export", str(tmp_path / "big.json"), "--format", "ardupilot-qgc", "--strict", "--output", str(out))
    assert r.returncode == 3 and "--strict" in r.stderr and not out.exists()
    (tmp_path / "vehicle.params").write_text("# Onboard parameters for Vehicle 1\n1\t1\tCOMPASS_EXTERNAL\t1\t2\n"
                                            "1\t1\tCOMPASS_ORIENT\t8\t2\n1\t1\tCOMPASS_OFFS_MAX\t4000\t4\n")
    r = trical_cli("export", str(tmp_path / "big.json"), "--format", "ardupilot", "--strict", "--params",
                   str(tmp_path / "vehicle.params"))
    assert r.returncode == 0 and "ROLL_180 (8, from COMPASS_ORIENT in --params)" in r.stderr, r.stderr
    for bad, code in ((["--orientation", "SIDEWAYS"], 2), (["--orientation", "YAW_90", "--format", "px4"], 2),
                      (["--device-id", "5"], 2), (["--params", str(tmp_path / "nope")], 2),
                      (["--system-id", "2"], 2)):
        args = ["export", str(tmp_path / "big.json"), "--format", "ardupilot", *bad]
        r = trical_cli(*args)
        assert r.returncode == code and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, (bad, r.stderr)
    r = trical_cli("export", str(tmp_path / "big.json"), "--format", "px4-qgc", "--device-id", "396825",
                   "--system-id", "2")
    assert r.returncode == 0 and "2\t1\tCAL_MAG0_ID\t396825\t6" in r.stdout
    # a value out of the autopilot's range names its own option (both were said to be --input-unit's)
    for fmt, bad, said in (("ardupilot", ["--instance", "3"], "--instance: ArduPilot has compasses and accelerometers 0-2"),
                           ("px4", ["--device-id", str(2 ** 32)], "--device-id: a device id is a 32-bit number")):
        r = trical_cli("export", str(tmp_path / "big.json"), "--format", fmt, *bad)
        assert r.returncode == 2 and r.stderr.strip() == f"trical: error: {said}, not {bad[1]}", r.stderr
