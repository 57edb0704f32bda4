"""A calibration as the parameters autopilots read: ArduPilot's COMPASS_* and PX4's CAL_MAG0_* /
CAL_ACC0_*.

trical's calibration (input units u, output magnitude ``field``)::

    calibrated = field * M (y - b)                 y raw, M symmetric 1/u, b in u

Each autopilot applies its own formula to readings in its own unit. With c the autopilot's
unit per input unit (c = 10 mG per uT, ...) and y_ap = c y the reading it sees:

ArduPilot (``AP_Compass_Backend::correct_field``, libraries/AP_Compass/AP_Compass_Backend.cpp)::

    mag += offsets                                 COMPASS_OFS_X/Y/Z, milligauss, ADDED
    mag = mat * mag                                mat = [[DIA_X ODI_X ODI_Y]
                                                          [ODI_X DIA_Y ODI_Z]
                                                          [ODI_Y ODI_Z DIA_Z]]
    => COMPASS_OFS = -c b,  mat = R M,  R = fitted field magnitude in u (diagonals near 1:
       the corrected field keeps the strength, in mG, as ArduPilot's own calibrator does)

(COMPASS_SCALE, when the firmware has it, multiplies after the offsets: it must stay 1 or 0;
motor compensation is not touched.)

PX4 (``calibration::Magnetometer::Correct``, src/lib/sensor_calibration/Magnetometer.hpp;
parameters read in Magnetometer.cpp)::

    corrected = rotation * (scale * (data - offset))   data in gauss
    offset = CAL_MAG0_{X,Y,Z}OFF (gauss, SUBTRACTED)
    scale = [[XSCALE XODIAG YODIAG] [XODIAG YSCALE ZODIAG] [YODIAG ZODIAG ZSCALE]]
    => OFF = c b,  scale = R M

PX4 accelerometer (``calibration::Accelerometer::Correct``, Accelerometer.hpp)::

    corrected = rotation * ((data - thermal_offset - offset) .* scale)   data in m/s^2, a
                                                  scale per axis only; thermal_offset 0 unless
                                                  PX4's thermal calibration is on
    => CAL_ACC0_{X,Y,Z}OFF = c b,  CAL_ACC0_{X,Y,Z}SCALE = g M_ii / c, g = 9.80665 m/s^2

PX4 has no off-diagonal accelerometer terms: a calibration whose M has off-diagonal entries
is refused, unless ``lossy`` drops them; the loss is then stated as the largest relative error
of the corrected reading over all directions, sigma_max((D - M) M^-1) (D the diagonal of M).

The rotation parameters (CAL_MAG0_ROT, board orientation) and the device ids are not written:
a calibration does not know how the sensor is mounted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, List, Optional, Tuple

import numpy as np

from .export import line_text

if TYPE_CHECKING:  # pragma: no cover
    from .calibration import Calibration

__all__ = ["ExportError", "InputUnitError", "RangeError", "STANDARD_GRAVITY", "UNIT_SCALE", "ardupilot_params", "px4_params", "params_text"]

STANDARD_GRAVITY = 9.80665  # m/s^2 (PX4's CONSTANTS_ONE_G)

#: (sensor, unit) -> value of one input unit in the autopilot's unit (mG for ArduPilot's
#: compass, gauss for PX4's, m/s^2 for PX4's accelerometer); MotionCal's Raw units included
UNIT_SCALE = {
    "mG": {"uT": 10.0, "mG": 1.0, "gauss": 1000.0, "nT": 0.01, "0.1 uT": 1.0},
    "gauss": {"uT": 0.01, "mG": 0.001, "gauss": 1.0, "nT": 1e-5, "0.1 uT": 0.001},
    "m/s^2": {"m/s^2": 1.0, "g": STANDARD_GRAVITY, "1/8192 g": STANDARD_GRAVITY / 8192.0},
}


class ExportError(ValueError):
    """A calibration the format cannot express; the message says why and what to do."""


class InputUnitError(ExportError):
    """The input_unit given is not one the format knows, or contradicts the calibration's (the
    caller's usage: the CLI exits 2)."""


class RangeError(ExportError):
    """A parameter beyond the range of the float the autopilot stores it in (a calibration file
    with absurd values: the CLI exits 2)."""


#: The largest float32, the type of ArduPilot's and PX4's parameters.
FLOAT_MAX = float(np.finfo(np.float32).max)


def _in_range(params: List[Tuple[str, float]]) -> List[Tuple[str, float]]:
    for name, value in params:
        if not abs(value) <= FLOAT_MAX:
            raise RangeError(f"{name} would be {value:.9g}, beyond the autopilot's float parameters "
                             f"({FLOAT_MAX:.3g}): the calibration's matrix or offset is not a sensor's")
    return params


def _scale(cal: "Calibration", target: str, input_unit: Optional[str]) -> float:
    table = UNIT_SCALE[target]
    # A physical unit recorded at calibration is what the offset is in; "counts" and "input
    # units" say no physical unit, so input_unit names one.
    if input_unit is not None and cal.input_unit in table and input_unit != cal.input_unit:
        raise InputUnitError(
            f"the calibration's readings are in {cal.input_unit} (its input_unit), not {input_unit}: "
            f"the offset is in {cal.input_unit}; give no input unit (or calibrate again with --units)")
    unit = input_unit or cal.input_unit
    if input_unit is not None and unit not in table:
        raise InputUnitError(f"unknown input unit {unit!r} for {target}: one of {', '.join(table)}")
    if unit not in table:
        raise ExportError(
            f"the readings' unit is {unit!r}: the autopilot applies these parameters to readings in "
            f"{target}, so the unit must be one of {', '.join(table)} (give it with --input-unit, or "
            f"calibrate with --units)")
    return table[unit]


def _symmetric(cal: "Calibration", fmt: str) -> np.ndarray:
    m = np.asarray(cal.matrix, dtype=float)
    if not np.allclose(m, m.T, rtol=0, atol=1e-12 * np.abs(m).max()):
        raise ExportError(f"{fmt} takes a symmetric matrix and this calibration's is {cal.canonical}: "
                          f"calibrate with --canonical symmetric")
    return 0.5 * (m + m.T)


def _field_magnitude(cal: "Calibration") -> float:
    if cal.field_magnitude is None or not np.isfinite(cal.field_magnitude) or cal.field_magnitude <= 0:
        raise ExportError("the calibration has no fitted field magnitude (written by an older trical): "
                          "calibrate again")
    return float(cal.field_magnitude)


def ardupilot_params(cal: "Calibration", input_unit: Optional[str] = None) -> List[Tuple[str, float]]:
    """COMPASS_OFS_*, COMPASS_DIA_*, COMPASS_ODI_* (and COMPASS_SCALE 1) of a magnetometer."""
    if cal.sensor != "mag":
        raise ExportError("the ardupilot format writes the compass (COMPASS_*); for an accelerometer "
                          "use --format px4, json or c")
    c = _scale(cal, "mG", input_unit)
    mat = _field_magnitude(cal) * _symmetric(cal, "ArduPilot")
    ofs = -c * np.asarray(cal.offset, dtype=float)
    return ([(f"COMPASS_OFS_{a}", float(v)) for a, v in zip("XYZ", ofs)]
            + [(f"COMPASS_DIA_{a}", float(mat[i, i])) for i, a in enumerate("XYZ")]
            + [("COMPASS_ODI_X", float(mat[0, 1])), ("COMPASS_ODI_Y", float(mat[0, 2])),
               ("COMPASS_ODI_Z", float(mat[1, 2])), ("COMPASS_SCALE", 1.0)])


def px4_params(cal: "Calibration", input_unit: Optional[str] = None, index: int = 0,
               lossy: bool = False) -> Tuple[List[Tuple[str, float]], Optional[str]]:
    """(parameters, the loss stated or None) of CAL_MAG<i>_* or CAL_ACC<i>_*."""
    b = np.asarray(cal.offset, dtype=float)
    if cal.sensor == "mag":
        c = _scale(cal, "gauss", input_unit)
        s = _field_magnitude(cal) * _symmetric(cal, "PX4")
        p = f"CAL_MAG{index}_"
        return ([(f"{p}{a}OFF", float(c * v)) for a, v in zip("XYZ", b)]
                + [(f"{p}{a}SCALE", float(s[i, i])) for i, a in enumerate("XYZ")]
                + [(f"{p}XODIAG", float(s[0, 1])), (f"{p}YODIAG", float(s[0, 2])),
                   (f"{p}ZODIAG", float(s[1, 2]))], None)
    c = _scale(cal, "m/s^2", input_unit)
    m = np.asarray(cal.matrix, dtype=float)
    d = np.diag(np.diag(m))
    loss = None
    if np.any(m != d):
        worst = float(np.linalg.norm((d - m) @ np.linalg.inv(m), 2))
        if not lossy:
            raise ExportError(
                f"PX4 has no off-diagonal accelerometer terms (CAL_ACC0_*SCALE is one scale per axis) and "
                f"this calibration's cross-coupling changes a reading by up to {100 * worst:.3g} %: "
                f"calibrate with --model diagonal, or export with --lossy to drop it")
        loss = (f"the off-diagonal terms of M were dropped: the corrected reading is off by up to "
                f"{100 * worst:.3g} % of its magnitude (sigma_max((D - M) M^-1))")
    p = f"CAL_ACC{index}_"
    scale = STANDARD_GRAVITY * np.diag(m) / c
    return ([(f"{p}{a}OFF", float(c * v)) for a, v in zip("XYZ", b)]
            + [(f"{p}{a}SCALE", float(v)) for a, v in zip("XYZ", scale)], loss)


def params_text(cal: "Calibration", fmt: str, input_unit: Optional[str] = None, lossy: bool = False,
                source: str = "") -> Tuple[str, Optional[str]]:
    """(file text, loss or None): ArduPilot a .parm file (NAME VALUE, '#' comments: Mission
    Planner and MAVProxy load it), PX4 an nsh script of 'param set NAME VALUE' lines."""
    unit = input_unit or cal.input_unit
    version = f" {line_text(cal.trical_version)}" if cal.trical_version else ""
    head = [f"# trical{version} {cal.sensor} calibration"
            + (f" from {line_text(source)}" if source else "")
            + f", verdict {cal.verdict}, readings in {line_text(unit)}"]
    if fmt == "ardupilot":
        params, loss = _in_range(ardupilot_params(cal, input_unit)), None
        head.append("# ArduPilot applies: mag = mat * (raw_mG + COMPASS_OFS), "
                    "mat = [[DIA_X ODI_X ODI_Y] [ODI_X DIA_Y ODI_Z] [ODI_Y ODI_Z DIA_Z]]")
        lines = [f"{name} {value:.9g}" for name, value in params]
    elif fmt == "px4":
        params, loss = px4_params(cal, input_unit, lossy=lossy)
        params = _in_range(params)
        if cal.sensor == "mag":
            head.append("# PX4 applies: mag = S * (raw_gauss - OFF), "
                        "S = [[XSCALE XODIAG YODIAG] [XODIAG YSCALE ZODIAG] [YODIAG ZODIAG ZSCALE]]")
        else:
            head.append("# PX4 applies: acc = (raw_m/s^2 - OFF) .* SCALE (per axis)")
        if loss:
            head.append(f"# LOSSY: {loss}")
        lines = [f"param set {name} {value:.9g}" for name, value in params]
    else:  # pragma: no cover (the CLI's choice)
        raise ValueError(f"unknown format {fmt!r}")
    return "\n".join(head + lines) + "\n", loss
