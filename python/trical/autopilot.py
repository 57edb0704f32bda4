"""A calibration as the parameters autopilots read: ArduPilot's COMPASS_* / INS_ACC* and PX4's
CAL_MAGn_* / CAL_ACCn_*, in the frame and with the checks of the autopilot that applies them.

trical's calibration (input units u, output magnitude ``field``)::

    calibrated = field * M (y - b)                 y raw, M symmetric 1/u, b in u

Each autopilot applies its own formula to readings in its own unit. With c the autopilot's
unit per input unit (c = 10 mG per uT, ...), y_ap = c y the reading it sees and R_f the fitted
field magnitude (``field_magnitude``, u: the corrected field keeps its strength, as the
autopilots' own calibrators do, diagonals near 1):

ArduPilot compass (``AP_Compass_Backend::rotate_field`` then ``correct_field``,
libraries/AP_Compass/AP_Compass_Backend.cpp)::

    mag = R_o mag                  the driver's rotation, then COMPASS_ORIENTn (an external
                                   compass) or AHRS_ORIENTATION (an internal one)
    mag += offsets                 COMPASS_OFSn_X/Y/Z, milligauss, ADDED
    mag *= COMPASS_SCALEn          only inside 0.8-1.3 or 1/1.5-1.5 (Compass::have_scale_factor)
    mag = mat * mag                mat = [[DIA_X ODI_X ODI_Y] [ODI_X DIA_Y ODI_Z] [ODI_Y ODI_Z DIA_Z]]
    mag += motor offset            COMPASS_MOTn times throttle or current (not written here)

    so, for readings y in the frame before R_o (the board's axes as its driver gives them):
    COMPASS_OFS = -c R_o b,  mat = R_f R_o M R_o^T  (b' = R b, M' = R M R^T), COMPASS_SCALE 1

The rotation R_o is ArduPilot's ``enum Rotation`` (libraries/AP_Math/rotations.h) as
``Vector3::rotate`` applies it: v' = Rz(yaw) Ry(pitch) Rx(roll) v for the rotation named
ROLL_r_PITCH_p_YAW_y (ROTATION_ROLL_90_PITCH_68_YAW_293 is roll 90, pitch 68.8, yaw 293.3).

ArduPilot's pre-arm checks (``AP_Arming::compass_checks``, libraries/AP_Arming/AP_Arming.cpp)
refuse to arm when |COMPASS_OFS| > COMPASS_OFFS_MAX (1800 mG by default,
AP_COMPASS_OFFSETS_MAX_DEFAULT in AP_Compass.cpp) and when the corrected field's length is
outside AP_ARMING_COMPASS_MAGFIELD_MIN..MAX, 185-875 mG: :func:`ardupilot_export` says so.

ArduPilot accelerometer (``AP_InertialSensor_Backend::_rotate_and_correct_accel``,
libraries/AP_InertialSensor/AP_InertialSensor_Backend.cpp)::

    accel = R_s accel              the driver's rotation of the chip on the board
    accel -= INS_ACCOFFS           m/s^2, per axis
    accel *= INS_ACCSCAL           per axis
    accel = R_board accel          AHRS_ORIENTATION, after the calibration: it does not enter
    => INS_ACCOFFS = c b,  INS_ACCSCAL = g M_ii / c, g = 9.80665 m/s^2

ArduPilot's own accelerometer calibration accepts |offset| <= 9.80665 m/s^2 per axis and
scales 0.8-1.2 (``AccelCalibrator::accept_result``, libraries/AP_AccelCal/AccelCalibrator.cpp).

PX4 magnetometer (``calibration::Magnetometer::Correct``, src/lib/sensor_calibration/
Magnetometer.hpp; the parameters read in Magnetometer.cpp ``ParametersUpdate``)::

    corrected = rotation * (scale * (data - offset))   data in gauss, rotation (CAL_MAGn_ROT,
                                                       board rotation) after the calibration
    offset = CAL_MAGn_{X,Y,Z}OFF (gauss, SUBTRACTED)
    scale = [[XSCALE XODIAG YODIAG] [XODIAG YSCALE ZODIAG] [YODIAG ZODIAG ZSCALE]]
    => OFF = c b,  scale = R_f M

PX4 accelerometer (``calibration::Accelerometer::Correct``, Accelerometer.hpp)::

    corrected = rotation * ((data - thermal_offset - offset) .* scale)   m/s^2, per axis
    => CAL_ACCn_{X,Y,Z}OFF = c b,  CAL_ACCn_{X,Y,Z}SCALE = g M_ii / c

PX4 applies CAL_MAGn_* only to the sensor whose device id equals CAL_MAGn_ID (it searches
CAL_MAG0_ID..CAL_MAG3_ID, ``FindCalibrationIndex`` in Utilities.cpp; none: "uncalibrated"), and
its setters (``set_offset``, ``set_scale``, ``set_offdiagonal``) keep the value they hold, the
default 0 or 1 after a boot, unless the new vector differs from it by more than 0.01 (0.005
gauss for the magnetometer offset in recent PX4): :func:`px4_export` says where a value falls
below that and what it costs.

Neither autopilot has off-diagonal accelerometer terms: a calibration whose M has some is
refused, unless ``lossy`` drops them; the loss is then stated as the largest relative error of
the corrected reading over all directions, sigma_max((D - M) M^-1) (D the diagonal of M).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from .units import implausible_field

if TYPE_CHECKING:  # pragma: no cover
    from .result import Calibration

__all__ = ["ExportError", "InputUnitError", "InstanceError", "DeviceIdError", "OrientationError", "RangeError",
           "Export", "Param", "STANDARD_GRAVITY",
           "UNIT_SCALE", "ROTATIONS", "MAV_PARAM_TYPE", "rotation", "ardupilot_export", "px4_export",
           "ARDUPILOT_OFFSETS_MAX", "ARDUPILOT_FIELD_RANGE", "PX4_THRESHOLDS"]

STANDARD_GRAVITY = 9.80665  # m/s^2 (PX4's CONSTANTS_ONE_G, ArduPilot's GRAVITY_MSS)

#: (sensor, unit) -> value of one input unit in the autopilot's unit (mG for ArduPilot's
#: compass, gauss for PX4's, m/s^2 for the accelerometers); MotionCal's Raw units included
UNIT_SCALE = {
    "mG": {"uT": 10.0, "mG": 1.0, "gauss": 1000.0, "nT": 0.01, "0.1 uT": 1.0},
    "gauss": {"uT": 0.01, "mG": 0.001, "gauss": 1.0, "nT": 1e-5, "0.1 uT": 0.001},
    "uT": {"uT": 1.0, "mG": 0.1, "gauss": 100.0, "nT": 0.001, "0.1 uT": 0.1},
    "m/s^2": {"m/s^2": 1.0, "g": STANDARD_GRAVITY, "1/8192 g": STANDARD_GRAVITY / 8192.0},
}

#: MAVLink's MAV_PARAM_TYPE of the parameters written (QGroundControl's .params checks it)
MAV_PARAM_TYPE = {"int8": 2, "int32": 6, "real32": 9}

#: ArduPilot's default COMPASS_OFFS_MAX (AP_COMPASS_OFFSETS_MAX_DEFAULT), mG
ARDUPILOT_OFFSETS_MAX = 1800.0
#: AP_ARMING_COMPASS_MAGFIELD_MIN, _MAX (AP_Arming.cpp), mG
ARDUPILOT_FIELD_RANGE = (185.0, 875.0)
#: PX4's setters keep the value they hold unless the new vector differs by more than this:
#: (recent, older) per vector
PX4_THRESHOLDS = {"mag offset": (0.005, 0.01), "mag scale": (0.01, 0.01), "mag offdiagonal": (0.01, 0.01),
                  "accel offset": (0.01, 0.01), "accel scale": (0.01, 0.01)}

#: ArduPilot's enum Rotation (libraries/AP_Math/rotations.h): number -> name (without ROTATION_)
ROTATIONS: Dict[int, str] = {
    0: "NONE", 1: "YAW_45", 2: "YAW_90", 3: "YAW_135", 4: "YAW_180", 5: "YAW_225", 6: "YAW_270",
    7: "YAW_315", 8: "ROLL_180", 9: "ROLL_180_YAW_45", 10: "ROLL_180_YAW_90", 11: "ROLL_180_YAW_135",
    12: "PITCH_180", 13: "ROLL_180_YAW_225", 14: "ROLL_180_YAW_270", 15: "ROLL_180_YAW_315",
    16: "ROLL_90", 17: "ROLL_90_YAW_45", 18: "ROLL_90_YAW_90", 19: "ROLL_90_YAW_135", 20: "ROLL_270",
    21: "ROLL_270_YAW_45", 22: "ROLL_270_YAW_90", 23: "ROLL_270_YAW_135", 24: "PITCH_90",
    25: "PITCH_270", 26: "PITCH_180_YAW_90", 27: "PITCH_180_YAW_270", 28: "ROLL_90_PITCH_90",
    29: "ROLL_180_PITCH_90", 30: "ROLL_270_PITCH_90", 31: "ROLL_90_PITCH_180", 32: "ROLL_270_PITCH_180",
    33: "ROLL_90_PITCH_270", 34: "ROLL_180_PITCH_270", 35: "ROLL_270_PITCH_270",
    36: "ROLL_90_PITCH_180_YAW_90", 37: "ROLL_90_YAW_270", 38: "ROLL_90_PITCH_68_YAW_293",
    39: "PITCH_315", 40: "ROLL_90_PITCH_315", 41: "PITCH_7", 42: "ROLL_45", 43: "ROLL_315",
}
#: the enum's custom rotations (COMPASS_CUS_ROLL/PIT/YAW, AHRS_CUSTOM_*): not expressible by name
CUSTOM_ROTATIONS = {100: "CUSTOM_OLD", 101: "CUSTOM_1", 102: "CUSTOM_2"}
#: ROTATION_ROLL_90_PITCH_68_YAW_293 is "actually roll 90, pitch 68.8, yaw 293.3" (rotations.h)
_EXACT_ANGLES = {38: (90.0, 68.8, 293.3)}


class ExportError(ValueError):
    """A calibration the format cannot express, or that the autopilot would refuse with
    ``strict``; the message says why and what to do (the CLI exits 3)."""


class InputUnitError(ExportError):
    """The input_unit given is not one the format knows, or contradicts the calibration's (the
    caller's usage: the CLI exits 2, naming ``option``)."""

    option = "--input-unit"


class InstanceError(InputUnitError):
    """An instance the autopilot has no parameters for (usage: exit 2)."""

    option = "--instance"


class DeviceIdError(InputUnitError):
    """A device id that is not a 32-bit number (usage: exit 2)."""

    option = "--device-id"


class RangeError(ExportError):
    """A parameter beyond the range of the float32 the autopilot stores it in (a calibration file
    with absurd values: usage, the CLI exits 2)."""


class OrientationError(InputUnitError):
    """An orientation that is not one of ArduPilot's, or that contradicts the parameter file or
    the calibration's readings (usage: exit 2)."""

    option = "--orientation"


@dataclass(frozen=True)
class Param:
    """One parameter as the autopilot stores it: name, value and MAVLink type."""

    name: str
    value: Union[float, int]
    type: int = MAV_PARAM_TYPE["real32"]


@dataclass
class Export:
    """The parameters of one sensor for one autopilot, and what the user must know."""

    autopilot: str               # "ardupilot" or "px4"
    sensor: str                  # "mag" or "accel"
    params: List[Param]
    applies: str                 # the autopilot's formula, one line
    notes: List[str] = field(default_factory=list)     # what was assumed, what is left to do by hand
    warnings: List[str] = field(default_factory=list)  # where the autopilot would refuse, ignore or lose
    loss: Optional[str] = None   # what --lossy dropped


# ---------------------------------------------------------------------------- rotations

def _angles(number: int) -> Tuple[float, float, float]:
    if number in _EXACT_ANGLES:
        return _EXACT_ANGLES[number]
    name = ROTATIONS[number]
    angles = {"ROLL": 0.0, "PITCH": 0.0, "YAW": 0.0}
    for axis, degrees in re.findall(r"(ROLL|PITCH|YAW)_(\d+)", name):
        angles[axis] = float(degrees)
    return angles["ROLL"], angles["PITCH"], angles["YAW"]


def rotation_matrix(number: int) -> np.ndarray:
    """The matrix of ArduPilot's rotation ``number``: v' = R v as Vector3::rotate applies it,
    R = Rz(yaw) Ry(pitch) Rx(roll); entries that are 0 or +-1 exactly are made so."""
    roll, pitch, yaw = np.radians(_angles(number))
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    r = rz @ ry @ rx
    r[np.abs(r) < 1e-15] = 0.0
    return r


def rotation(spec: Union[str, int]) -> Tuple[int, str, np.ndarray]:
    """(number, name, matrix) of an ArduPilot rotation given by number (``2``) or name
    (``YAW_90``, ``ROTATION_YAW_90``, ``Yaw90`` as Mission Planner lists them); OrientationError
    for another."""
    text = str(spec).strip()
    number: Optional[int] = None
    if re.fullmatch(r"[0-9]+", text):
        number = int(text)
    else:
        key = re.sub(r"[^A-Z0-9]", "", text.upper().removeprefix("ROTATION_"))
        for n, name in ROTATIONS.items():
            if name.replace("_", "") == key:
                number = n
        for n, name in CUSTOM_ROTATIONS.items():
            if name.replace("_", "") == key:
                number = n
    if number is not None and number in CUSTOM_ROTATIONS:
        raise OrientationError(f"orientation {text}: ArduPilot's custom rotation ({CUSTOM_ROTATIONS[number]}, the "
                               "angles in COMPASS_CUS_ROLL/PIT/YAW or AHRS_CUSTOM_*) is not supported: give one of "
                               "the named rotations (trical export --help lists them)")
    if number is None or number not in ROTATIONS:
        raise OrientationError(f"orientation {text!r} is not one of ArduPilot's rotations (0-43 or a name such as "
                               f"NONE, YAW_90, ROLL_180, PITCH_270, ROLL_90_YAW_90: libraries/AP_Math/rotations.h)")
    return number, ROTATIONS[number], rotation_matrix(number)


# ---------------------------------------------------------------------------- shared rules

def unit_scale(cal: "Calibration", target: str, input_unit: Optional[str]) -> float:
    """The autopilot's unit per input unit, from the calibration's input_unit (or input_unit
    where the calibration names no physical unit); refuses an implausible field in it."""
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
            f"the readings' unit is {unit!r}: the board applies these values to readings in "
            f"{target}, so the unit must be one of {', '.join(table)} (give it with --input-unit, or "
            f"calibrate with --units)")
    if cal.field_magnitude is not None:
        why = implausible_field(table[unit] * cal.field_magnitude, target, cal.sensor)
        if why is not None:
            raise ExportError(
                f"the fitted field is {cal.field_magnitude:.4g} {unit} ({why}): the readings are not in {unit}, "
                f"and the board would apply these offsets to readings in {target}; calibrate with the "
                f"readings' true unit (--units)")
    return table[unit]


def symmetric_matrix(cal: "Calibration", who: str) -> np.ndarray:
    """M, checked symmetric (ArduPilot's, PX4's and MotionCal's matrices are)."""
    m = np.asarray(cal.matrix, dtype=float)
    if not np.allclose(m, m.T, rtol=0, atol=1e-12 * np.abs(m).max()):
        if cal.canonical == "yaw":
            raise ExportError(f"{who} takes a symmetric matrix, and this yaw-model calibration's vertical row holds "
                              "the tilt between the magnetometer and the accelerometer its log's tilts showed, which "
                              f"{who} cannot take (set the compass orientation instead)")
        raise ExportError(f"{who} takes a symmetric matrix and this calibration's is {cal.canonical}: "
                          f"calibrate with --canonical symmetric")
    return 0.5 * (m + m.T)


def field_magnitude(cal: "Calibration") -> float:
    """R_f, the fitted field in input units."""
    if cal.field_magnitude is None or not np.isfinite(cal.field_magnitude) or cal.field_magnitude <= 0:
        raise ExportError("the calibration has no fitted field magnitude (written by an older trical): "
                          "calibrate again")
    return float(cal.field_magnitude)


def diagonal_accel(cal: "Calibration", who: str, params: str, lossy: bool) -> Tuple[np.ndarray, Optional[str]]:
    """The diagonal of an accelerometer's M, and the loss stated when lossy dropped the rest."""
    m = np.asarray(cal.matrix, dtype=float)
    d = np.diag(np.diag(m))
    if not np.any(m != d):
        return np.diag(m), None
    worst = float(np.linalg.norm((d - m) @ np.linalg.inv(m), 2))
    if not lossy:
        raise ExportError(
            f"{who} has no off-diagonal accelerometer terms ({params} is one scale per axis) and "
            f"this calibration's cross-coupling changes a reading by up to {100 * worst:.3g} %: "
            f"calibrate with --model diagonal, or export with --lossy to drop it")
    return np.diag(m), (f"the off-diagonal terms of M were dropped: the corrected reading is off by up to "
                        f"{100 * worst:.3g} % of its magnitude (sigma_max((D - M) M^-1))")


def log_source(cal: "Calibration") -> Optional[Mapping[str, object]]:
    """The flight log the calibration's readings came from (its "input"'s "log"), or None."""
    return None if cal.input_columns is None else cal.input_columns.get("log")  # type: ignore[return-value]


def _vector(names: List[str], values: np.ndarray) -> List[Param]:
    return [Param(n, float(v)) for n, v in zip(names, values)]


# ---------------------------------------------------------------------------- ArduPilot

def _ardupilot_names(sensor: str, instance: int) -> Dict[str, List[str]]:
    k = "" if instance == 0 else str(instance + 1)
    if sensor == "mag":
        return {"offset": [f"COMPASS_OFS{k}_{a}" for a in "XYZ"], "diagonal": [f"COMPASS_DIA{k}_{a}" for a in "XYZ"],
                "offdiagonal": [f"COMPASS_ODI{k}_{a}" for a in "XYZ"], "scale": [f"COMPASS_SCALE{k}"],
                "external": [f"COMPASS_EXTERN{k}" if k else "COMPASS_EXTERNAL"],
                "orient": [f"COMPASS_ORIENT{k}"]}
    return {"offset": [f"INS_ACC{k}OFFS_{a}" for a in "XYZ"], "scale": [f"INS_ACC{k}SCAL_{a}" for a in "XYZ"]}


def _ardupilot_orientation(cal: "Calibration", orientation: Optional[Union[str, int]], instance: int,
                           vehicle: Optional[Mapping[str, float]], notes: List[str]) -> np.ndarray:
    """R_o, the rotation ArduPilot applies before COMPASS_OFS (see the module docstring)."""
    names = _ardupilot_names("mag", instance)
    chosen = None if orientation is None else rotation(orientation)
    log = log_source(cal)
    if log is not None and log.get("autopilot") == "ardupilot":
        if chosen is not None and chosen[0] != 0:
            raise OrientationError(
                f"the calibration's readings come from ArduPilot's log ({log.get('message')}), already rotated by "
                f"{names['orient'][0]} or AHRS_ORIENTATION into the frame COMPASS_OFS is applied in: --orientation "
                "would rotate them twice (leave it out)")
        notes.append(f"the readings are ArduPilot's own (its log's {log.get('message')} messages, rotated into the "
                     "body frame already): written as they are")
        return np.eye(3)
    from_file = None
    if vehicle is not None:
        ext_name, orient_name = names["external"][0], names["orient"][0]
        if ext_name not in vehicle:
            raise OrientationError(f"--params has no {ext_name} (whether compass {instance + 1} is external, which "
                                   f"decides between {orient_name} and AHRS_ORIENTATION): give --orientation")
        which = orient_name if vehicle[ext_name] != 0 else "AHRS_ORIENTATION"
        if which not in vehicle:
            raise OrientationError(f"--params has no {which} (the compass's rotation): give --orientation")
        value = vehicle[which]
        if value != int(value):
            raise OrientationError(f"--params: {which} is {value:g}, not a rotation number")
        from_file = rotation(int(value)), which
    if chosen is not None and from_file is not None and chosen[0] != from_file[0][0]:
        raise OrientationError(f"--orientation {chosen[1]} ({chosen[0]}) and the parameter file's {from_file[1]} "
                               f"{from_file[0][1]} ({from_file[0][0]}) disagree: give one")
    if chosen is None and from_file is None:
        notes.append("no --orientation or --params: the compass is assumed mounted unrotated (COMPASS_ORIENT or "
                     "AHRS_ORIENTATION 0, NONE); for a rotated one ArduPilot applies these values in its "
                     "rotated frame: export with --orientation NAME|NUMBER or --params FILE")
        return np.eye(3)
    number, name, r = chosen if chosen is not None else from_file[0]  # type: ignore[index]
    source = "--orientation" if chosen is not None else f"{from_file[1]} in --params"  # type: ignore[index]
    notes.append(f"rotated into the frame ArduPilot applies them in: {name} ({number}, from {source}); "
                 "b' = R b, M' = R M R^T")
    return r


def ardupilot_export(cal: "Calibration", input_unit: Optional[str] = None,
                     orientation: Optional[Union[str, int]] = None, instance: Optional[int] = None,
                     lossy: bool = False, vehicle: Optional[Mapping[str, float]] = None) -> Export:
    """ArduPilot's compass (COMPASS_OFS/DIA/ODI/SCALE of compass ``instance`` 0-2) or
    accelerometer (INS_ACCOFFS/ACCSCAL) parameters, with its pre-arm checks as warnings.

    ``orientation``: ArduPilot's rotation (number or name) of the compass; ``vehicle``: the
    vehicle's parameters (read from a parameter file), for the orientation, COMPASS_OFFS_MAX."""
    log = log_source(cal)
    if instance is None:  # the log's compass, else the first
        instance = int(log["instance"]) if log is not None and log.get("autopilot") == "ardupilot" else 0  # type: ignore[arg-type]
    if not 0 <= instance <= 2:
        raise InstanceError(f"ArduPilot has compasses and accelerometers 0-2, not {instance}")
    names = _ardupilot_names(cal.sensor, instance)
    notes: List[str] = []
    warnings: List[str] = []
    if cal.sensor == "accel":
        if orientation is not None:
            rotation(orientation)
            notes.append("ArduPilot applies AHRS_ORIENTATION after INS_ACCOFFS/INS_ACCSCAL (in the sensor's frame): "
                         "the orientation does not change them")
        c = unit_scale(cal, "m/s^2", input_unit)
        diag, loss = diagonal_accel(cal, "ArduPilot", "INS_ACCSCAL", lossy)
        ofs = c * np.asarray(cal.offset, dtype=float)
        scale = STANDARD_GRAVITY * diag / c
        for a, o, s in zip("XYZ", ofs, scale):
            if abs(o) > STANDARD_GRAVITY or not 0.8 <= s <= 1.2:
                warnings.append(f"INS_ACC axis {a}: offset {o:.4g} m/s^2, scale {s:.4g}: outside what ArduPilot's own "
                                "accelerometer calibration accepts (|offset| <= 9.80665 m/s^2, scale 0.8-1.2; "
                                "AccelCalibrator::accept_result): check the unit and the sensor")
        notes.append(f"ArduPilot applies INS_ACC* to the accelerometer whose id is INS_ACC{'' if instance == 0 else instance + 1}"
                     "_ID: load them onto the vehicle the readings came from, the IMU unchanged")
        return Export("ardupilot", "accel", _vector(names["offset"], ofs) + _vector(names["scale"], scale),
                      "acc = (raw_m/s^2 - INS_ACCOFFS) .* INS_ACCSCAL (per axis), then AHRS_ORIENTATION",
                      notes, warnings, loss)
    c = unit_scale(cal, "mG", input_unit)
    r = _ardupilot_orientation(cal, orientation, instance, vehicle, notes)
    mat = field_magnitude(cal) * (r @ symmetric_matrix(cal, "ArduPilot") @ r.T)
    mat = 0.5 * (mat + mat.T)
    ofs = -c * (r @ np.asarray(cal.offset, dtype=float))
    offs_max = ARDUPILOT_OFFSETS_MAX if vehicle is None else float(vehicle.get("COMPASS_OFFS_MAX", ARDUPILOT_OFFSETS_MAX))
    length = float(np.linalg.norm(ofs))
    if length > offs_max:
        warnings.append(f"|COMPASS_OFS| is {length:.0f} mG, above COMPASS_OFFS_MAX {offs_max:.0f} mG: ArduPilot's pre-arm "
                        "check refuses to arm (\"Compass offsets too high\", AP_Arming::compass_checks); move the "
                        "compass away from iron and currents, or raise COMPASS_OFFS_MAX if the offset is real")
    fld = c * field_magnitude(cal)
    lo, hi = ARDUPILOT_FIELD_RANGE
    if not lo <= fld <= hi:
        warnings.append(f"the corrected field is {fld:.0f} mG, outside {lo:.0f}-{hi:.0f} mG: ArduPilot's pre-arm check "
                        "refuses to arm (\"Check mag field\", AP_Arming::compass_checks)")
    notes.append(f"ArduPilot applies COMPASS_OFS{'' if instance == 0 else instance + 1}_* to the compass whose id is "
                 f"COMPASS_DEV_ID{'' if instance == 0 else instance + 1}: load them onto the vehicle the readings "
                 "came from, compass order unchanged; motor compensation (COMPASS_MOT*) is not touched")
    params = (_vector(names["offset"], ofs) + _vector(names["diagonal"], np.diag(mat))
              + _vector(names["offdiagonal"], [mat[0, 1], mat[0, 2], mat[1, 2]]) + [Param(names["scale"][0], 1.0)])
    return Export("ardupilot", "mag", params,
                  "mag = mat * (R raw_mG + COMPASS_OFS), mat = [[DIA_X ODI_X ODI_Y] [ODI_X DIA_Y ODI_Z] "
                  "[ODI_Y ODI_Z DIA_Z]]", notes, warnings, None)


# ---------------------------------------------------------------------------- PX4

def _device_id(value: object) -> int:
    """A PX4 device id as the INT32 parameter holds it (ids above 2^31 are stored negative)."""
    n = int(value)  # type: ignore[arg-type]
    if not -2 ** 31 <= n < 2 ** 32:
        raise DeviceIdError(f"a device id is a 32-bit number, not {n}")
    return n - 2 ** 32 if n >= 2 ** 31 else n


def _px4_threshold(what: str, new: np.ndarray, held: np.ndarray, lost: float, names: str, held_is: str) -> Optional[str]:
    recent, older = PX4_THRESHOLDS[what]
    change = float(np.linalg.norm(new - held))
    if change > max(recent, older) or lost < 1e-6:  # set, or what is held is what is asked for
        return None
    who = "PX4" if change <= min(recent, older) else "PX4 releases before the 0.005 gauss threshold"
    limit = min(recent, older) if who == "PX4" else max(recent, older)
    return (f"{names} differ from {held_is} by {change:.3g} (vector length), at most {limit:g}: {who} keeps "
            f"{held_is} ({what} setter, src/lib/sensor_calibration), and the corrected reading is off by up to "
            f"{100 * lost:.2g} % of the field")


def px4_export(cal: "Calibration", input_unit: Optional[str] = None, instance: Optional[int] = None,
               device_id: Optional[int] = None, lossy: bool = False,
               vehicle: Optional[Mapping[str, float]] = None) -> Export:
    """PX4's CAL_MAG<instance>_* or CAL_ACC<instance>_* (instance 0-3), with CAL_*_ID when the
    device id is known (``device_id``, the vehicle's parameters, or the flight log the readings
    came from), and PX4's thresholds as warnings (against the vehicle's current values when
    given, else against PX4's defaults, what it holds after a boot)."""
    log = log_source(cal)
    if instance is None:  # the slot the log's parameters held the sensor in, else the first
        slot = log.get("calibration_slot") if log is not None and log.get("autopilot") == "px4" else None
        instance = 0 if slot is None else int(slot)  # type: ignore[arg-type]
    if not 0 <= instance <= 3:
        raise InstanceError(f"PX4 has calibration slots 0-3 (CAL_MAG0..3), not {instance}")
    kind = "MAG" if cal.sensor == "mag" else "ACC"
    p = f"CAL_{kind}{instance}_"
    notes: List[str] = []
    warnings: List[str] = []
    source = "--device-id"
    if device_id is None and vehicle is not None and vehicle.get(f"{p}ID"):
        device_id, source = int(vehicle[f"{p}ID"]), "--params"
    if device_id is None and log is not None and log.get("autopilot") == "px4" and log.get("device_id"):
        device_id, source = int(log["device_id"]), f"the log's {log.get('message')}"  # type: ignore[arg-type]
    params: List[Param] = []
    if device_id is not None:
        params.append(Param(f"{p}ID", _device_id(device_id), MAV_PARAM_TYPE["int32"]))
        notes.append(f"{p}ID {_device_id(device_id)} (from {source}): PX4 applies CAL_{kind}{instance}_* to the sensor "
                     "with this device id")
    else:
        notes.append(f"{p}ID is not written: PX4 applies these values only to the sensor whose device id equals it "
                     f"(else preflight says the sensor is uncalibrated). Read it in the MAVLink console (QGroundControl: "
                     f"Analyze Tools > MAVLink Console) with 'param show {p}ID' (0: never calibrated; then "
                     f"'listener sensor_{'mag' if kind == 'MAG' else 'accel'}' shows the device_id), and export again "
                     "with --device-id N, or --params FILE of the vehicle's saved parameters")
    held = vehicle if vehicle is not None and f"{p}XOFF" in vehicle else None
    held_is = "the vehicle's current values (--params)" if held is not None else "PX4's defaults (what it holds after a boot)"
    b = np.asarray(cal.offset, dtype=float)
    if cal.sensor == "mag":
        c = unit_scale(cal, "gauss", input_unit)
        rf = field_magnitude(cal)
        s = rf * symmetric_matrix(cal, "PX4")
        off = c * b
        diag, odiag = np.diag(s), np.array([s[0, 1], s[0, 2], s[1, 2]])
        params += (_vector([f"{p}{a}OFF" for a in "XYZ"], off) + _vector([f"{p}{a}SCALE" for a in "XYZ"], diag)
                   + _vector([f"{p}{a}ODIAG" for a in "XYZ"], odiag))
        h = (lambda k, d: np.array([float(held.get(f"{p}{a}{k}", d)) for a in "XYZ"])) if held is not None else (
            lambda k, d: np.full(3, d))
        s_inv = np.linalg.inv(s)
        checks = [("mag offset", off, h("OFF", 0.0), float(np.linalg.norm(s @ (off - h("OFF", 0.0)) / c)) / rf,
                   f"{p}X/Y/ZOFF (gauss)")]
        hd, ho = h("SCALE", 1.0), h("ODIAG", 0.0)
        for what, new, old, with_old in (
                ("mag scale", diag, hd, np.diag(hd) + (s - np.diag(diag))),
                ("mag offdiagonal", odiag, ho, np.diag(diag) + np.array([[0, ho[0], ho[1]], [ho[0], 0, ho[2]],
                                                                          [ho[1], ho[2], 0]]))):
            checks.append((what, new, old, float(np.linalg.norm((with_old - s) @ s_inv, 2)),
                           f"{p}X/Y/Z{'SCALE' if what == 'mag scale' else 'ODIAG'}"))
        applies = ("mag = S * (raw_gauss - OFF), S = [[XSCALE XODIAG YODIAG] [XODIAG YSCALE ZODIAG] "
                   "[YODIAG ZODIAG ZSCALE]], then CAL_MAG_ROT / board rotation")
        loss = None
    else:
        c = unit_scale(cal, "m/s^2", input_unit)
        diag, loss = diagonal_accel(cal, "PX4", f"{p}*SCALE", lossy)
        off = c * b
        scale = STANDARD_GRAVITY * diag / c
        params += _vector([f"{p}{a}OFF" for a in "XYZ"], off) + _vector([f"{p}{a}SCALE" for a in "XYZ"], scale)
        h = (lambda k, d: np.array([float(held.get(f"{p}{a}{k}", d)) for a in "XYZ"])) if held is not None else (
            lambda k, d: np.full(3, d))
        ho, hs = h("OFF", 0.0), h("SCALE", 1.0)
        checks = [("accel offset", off, ho, float(np.max(np.abs(scale * (off - ho)))) / STANDARD_GRAVITY,
                   f"{p}X/Y/ZOFF (m/s^2)"),
                  ("accel scale", scale, hs, float(np.max(np.abs(hs / scale - 1))), f"{p}X/Y/ZSCALE")]
        applies = "acc = (raw_m/s^2 - OFF) .* SCALE (per axis), then the rotation"
    for what, new, old, lost, names in checks:
        w = _px4_threshold(what, new, old, lost, names, held_is)
        if w is not None:
            warnings.append(w)
    if held is not None:
        notes.append("compared with the vehicle's current values: PX4 keeps a value within its threshold of the one it "
                     "holds until it reboots (then it compares with its defaults); reboot after loading")
    notes.append(f"instance {instance}: the parameters are CAL_{kind}{instance}_* (--instance 0-3 chooses the slot; PX4 "
                 f"finds the slot whose CAL_{kind}n_ID is the sensor's)")
    return Export("px4", cal.sensor, params, applies, notes, warnings, loss)
