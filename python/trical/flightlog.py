"""Flight logs as calibration input: the readings before the autopilot's own calibration.

ArduPilot DataFlash (``.bin``, read with pymavlink's ``DFReader``): a ``MAG`` message (the
compass's LogStructure.h: TimeUS, I, MagX/Y/Z, OfsX/Y/Z, MOX/Y/Z, milligauss) logs the field after
``AP_Compass_Backend::rotate_field`` and ``correct_field`` (libraries/AP_Compass/
AP_Compass_Backend.cpp)::

    logged = mat * (s * (raw_body + COMPASS_OFS)) + motor_offset
    mat = [[DIA_X ODI_X ODI_Y] [ODI_X DIA_Y ODI_Z] [ODI_Y ODI_Z DIA_Z]] (all-zero DIA: identity)
    s = COMPASS_SCALE when inside 1/1.5-1.5 (Compass::have_scale_factor), else 1
    motor_offset = the logged MOX/Y/Z (COMPASS_MOT times throttle or current)

so ``raw_body = mat^-1 (logged - MO) / s - COMPASS_OFS``, with the parameters in force at that
message (``PARM`` messages, in time order: a parameter changed in flight counts from then on).
Compass instance K's parameters are COMPASS_OFS_*, COMPASS_OFS2_*, COMPASS_OFS3_* for K = 0, 1,
2; the logged OfsX/Y/Z (whole milligauss) are checked against them. raw_body is in the body
frame (COMPASS_ORIENT or AHRS_ORIENTATION applied): the frame ArduPilot applies COMPASS_OFS
in, so the calibration exports without a rotation (the JSON's ``input.log`` says so).

PX4 ULog (``.ulg``, read with pyulog): ``sensor_mag`` (gauss) and ``sensor_accel`` (m/s^2) are
the drivers' readings before the calibration: ``VehicleMagnetometer`` applies
``calibration::Magnetometer::Correct`` (CAL_MAGn_*) to them (src/modules/sensors/
vehicle_magnetometer/VehicleMagnetometer.cpp), ``VehicleAcceleration``/``VehicleIMU`` the
accelerometer's, so they are taken as logged; their ``device_id`` is recorded (and written as
CAL_MAGn_ID by ``trical export --format px4``), and the slot of the logged parameters whose
CAL_MAGn_ID holds it is named. Logs of PX4 before 1.11, whose sensor_mag was calibrated by the
driver (fields x_raw, ...), are refused.

Both parsers are optional extras (``pip install 'trical[flightlogs]'``), imported here when a log
is read.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .io import Readings, read_readings
from .table import InputFileError, Table

__all__ = ["DATAFLASH_MAGIC", "ULOG_MAGIC", "kind_of", "read_flight_log", "ardupilot_raw_field"]

DATAFLASH_MAGIC = bytes([0xA3, 0x95])
ULOG_MAGIC = b"ULog\x01\x12\x35"
_EXTRA = "pip install 'trical[flightlogs]' (in the repository: pip install '.[flightlogs]')"
#: Compass::have_scale_factor's range (AP_Compass_config.h: COMPASS_MIN/MAX_SCALE_FACTOR)
SCALE_FACTOR_RANGE = (1.0 / 1.5, 1.5)


def kind_of(path: str) -> Optional[str]:
    """"dataflash" or "ulog" when the file starts as one (its magic bytes), else None."""
    if path == "-" or not os.path.isfile(path):
        return None
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError:
        return None
    if head.startswith(ULOG_MAGIC):
        return "ulog"
    if head.startswith(DATAFLASH_MAGIC) and len(head) >= 3:
        return "dataflash"
    return None


def _table(path: str, names: List[str], values: np.ndarray, records: str) -> Table:
    n = values.shape[0]
    return Table(source=path, names=names, values=np.ascontiguousarray(values, dtype=np.float64),
                 line_numbers=np.arange(1, n + 1), numeric=list(range(len(names))), delimiter=None,
                 records=records)


def _readings(path: str, sensor: str, t_us: np.ndarray, xyz: np.ndarray, records: str,
              log: Dict[str, Any]) -> Readings:
    prefix = "mag" if sensor == "mag" else "acc"
    table = _table(path, ["time_us", f"{prefix}_x", f"{prefix}_y", f"{prefix}_z"], np.column_stack([t_us, xyz]),
                   records)
    out = read_readings(path, None, sensor, table=table)
    out.log = log
    return out


# ---------------------------------------------------------------------------- ArduPilot

def _suffix(instance: int) -> str:
    return "" if instance == 0 else str(instance + 1)


def ardupilot_raw_field(logged: np.ndarray, motor: np.ndarray, params: Dict[str, float], instance: int) -> np.ndarray:
    """The readings before ``correct_field`` (body frame, mG) of the logged fields (k, 3) and
    motor offsets (k, 3), under the parameters ``params`` (see the module docstring)."""
    k = _suffix(instance)
    try:
        ofs = np.array([params[f"COMPASS_OFS{k}_{a}"] for a in "XYZ"])
    except KeyError as exc:
        raise InputFileError(f"the log has no parameter {exc.args[0]} before its first MAG message of compass "
                             f"{instance}: the calibration in force is not known") from None
    dia = np.array([params.get(f"COMPASS_DIA{k}_{a}", 0.0) for a in "XYZ"])
    if not dia.any():  # correct_field: all-zero diagonals are set to 1
        dia = np.ones(3)
    odi = [params.get(f"COMPASS_ODI{k}_{a}", 0.0) for a in "XYZ"]
    mat = np.array([[dia[0], odi[0], odi[1]], [odi[0], dia[1], odi[2]], [odi[1], odi[2], dia[2]]])
    s = float(params.get(f"COMPASS_SCALE{k}", 0.0))
    if not SCALE_FACTOR_RANGE[0] <= s <= SCALE_FACTOR_RANGE[1]:
        s = 1.0
    return np.linalg.solve(mat, (logged - motor).T).T / s - ofs


def _dataflash(path: str, sensor: str, instance: Optional[int]) -> Readings:
    if sensor != "mag":
        raise InputFileError(f"{path}: an ArduPilot log is read for its compass (MAG messages, --sensor mag); its "
                             "accelerometer readings (IMU) are not read yet: record the accelerometer with "
                             "'trical capture' or a CSV log")
    try:
        from pymavlink import DFReader
    except ImportError:
        raise InputFileError(f"{path}: reading an ArduPilot DataFlash log needs pymavlink: {_EXTRA}") from None
    try:
        log = DFReader.DFReader_binary(path, zero_time_base=True)
    except Exception as exc:  # pymavlink raises what the bytes make it raise
        raise InputFileError(f"{path}: not a readable DataFlash log ({' '.join(str(exc).split())})") from None
    params: Dict[str, float] = {}
    rows: Dict[int, List[Tuple[float, ...]]] = {}
    fields: Dict[int, List[np.ndarray]] = {}
    changes = 0
    seen_mag = False
    seen = set()
    while True:
        try:
            m = log.recv_match(type=["PARM", "MAG"])
        except Exception as exc:
            raise InputFileError(f"{path}: damaged DataFlash log ({' '.join(str(exc).split())})") from None
        if m is None:
            break
        if m.get_type() == "PARM":
            name, value = str(m.Name), float(m.Value)
            if seen_mag and params.get(name) != value and name.startswith("COMPASS_"):
                changes += 1
            params[name] = value
            continue
        seen_mag = True
        k = int(m.I)
        seen.add(k)
        if instance is not None and k != instance:
            continue
        logged = np.array([[m.MagX, m.MagY, m.MagZ]], dtype=float)
        motor = np.array([[m.MOX, m.MOY, m.MOZ]], dtype=float)
        raw = ardupilot_raw_field(logged, motor, params, k)
        ofs_param = np.array([params[f"COMPASS_OFS{_suffix(k)}_{a}"] for a in "XYZ"])
        ofs_logged = np.array([m.OfsX, m.OfsY, m.OfsZ], dtype=float)
        if np.max(np.abs(ofs_logged - ofs_param)) > 1.0:  # logged as whole mG
            raise InputFileError(
                f"{path}: MAG instance {k} logs offsets {ofs_logged.tolist()} mG, and the log's COMPASS_OFS"
                f"{_suffix(k)}_* are {np.round(ofs_param, 1).tolist()}: the parameters are not this compass's (its "
                "priority changed?), so its calibration cannot be undone")
        rows.setdefault(k, []).append((float(m.TimeUS),))
        fields.setdefault(k, []).append(raw[0])
    if not rows:
        which = "" if instance is None else f" of compass instance {instance}"
        logged = f" (logged: {', '.join(map(str, sorted(seen)))})" if seen else ""
        raise InputFileError(f"{path}: no MAG messages{which} in this DataFlash log{logged}")
    if instance is None:
        if len(rows) > 1:
            raise InputFileError(f"{path}: the log has compasses {', '.join(map(str, sorted(rows)))}: choose one "
                                 "with --instance K")
        instance = next(iter(rows))
    t = np.array([r[0] for r in rows[instance]])
    xyz = np.array(fields[instance])
    info = {"autopilot": "ardupilot", "format": "DataFlash", "message": "MAG", "instance": instance,
            "frame": "ArduPilot body frame (COMPASS_ORIENT / AHRS_ORIENTATION applied)", "unit": "mG",
            "undone": "COMPASS_OFS, COMPASS_DIA/ODI, COMPASS_SCALE, logged motor offsets (correct_field)",
            "parameter_changes": changes}
    return _readings(path, "mag", t, xyz, f"ArduPilot DataFlash MAG messages of compass {instance}, calibration "
                     f"undone", info)


# ---------------------------------------------------------------------------- PX4

def _ulog(path: str, sensor: str, instance: Optional[int]) -> Readings:
    try:
        from pyulog import ULog
    except ImportError:
        raise InputFileError(f"{path}: reading a PX4 ULog needs pyulog: {_EXTRA}") from None
    topic = "sensor_mag" if sensor == "mag" else "sensor_accel"
    try:
        ulog = ULog(path, [topic])
    except Exception as exc:  # pyulog raises what the bytes make it raise
        raise InputFileError(f"{path}: not a readable ULog ({' '.join(str(exc).split())})") from None
    data = {d.multi_id: d for d in ulog.data_list if d.name == topic}
    if not data:
        raise InputFileError(f"{path}: no {topic} messages in this ULog (the logger's profile must log it: "
                             "SDLOG_PROFILE with sensor comparison or high rate)")
    if instance is None:
        if len(data) > 1:
            raise InputFileError(f"{path}: the log has {topic} instances {', '.join(map(str, sorted(data)))}: choose "
                                 "one with --instance K")
        instance = next(iter(data))
    if instance not in data:
        raise InputFileError(f"{path}: no {topic} instance {instance} (logged: {', '.join(map(str, sorted(data)))})")
    d = data[instance].data
    if "x_raw" in d or "x" not in d:
        raise InputFileError(f"{path}: this {topic} is of PX4 before 1.11, whose drivers logged calibrated readings: "
                             "record with a newer PX4, or log the raw readings")
    xyz = np.column_stack([d["x"], d["y"], d["z"]]).astype(np.float64)
    ids = np.unique(d["device_id"]) if "device_id" in d else np.array([0])
    if ids.size != 1:
        raise InputFileError(f"{path}: {topic} instance {instance} holds readings of several devices "
                             f"({', '.join(map(str, ids))}): not one sensor")
    device_id = int(ids[0])
    kind = "MAG" if sensor == "mag" else "ACC"
    params = ulog.initial_parameters
    slot = next((n for n in range(4) if int(params.get(f"CAL_{kind}{n}_ID", 0)) == (device_id - 2 ** 32 if device_id
                                                                                     >= 2 ** 31 else device_id)), None)
    info = {"autopilot": "px4", "format": "ULog", "message": topic, "instance": instance, "device_id": device_id,
            "calibration_slot": slot, "unit": "gauss" if sensor == "mag" else "m/s^2",
            "frame": "the driver's (PX4 applies CAL_*_ROT after the calibration)",
            "undone": "nothing: sensor_* are logged before PX4's calibration"}
    records = (f"PX4 ULog {topic} instance {instance}, device {device_id}"
               + (f" (calibrated by CAL_{kind}{slot}_*, not applied to these readings)" if slot is not None else
                  " (no CAL_*_ID of the log holds it: uncalibrated)"))
    return _readings(path, sensor, d["timestamp"].astype(np.float64), xyz, records, info)


def read_flight_log(path: str, sensor: str, instance: Optional[int] = None) -> Readings:
    """The readings of a flight log (:func:`kind_of`) before the autopilot's calibration, as
    :class:`~trical.io.Readings` (``.log``: where they came from, recorded as the JSON's
    ``input.log``). InputFileError with a one-line message otherwise."""
    kind = kind_of(path)
    if kind == "dataflash":
        return _dataflash(path, sensor, instance)
    if kind == "ulog":
        return _ulog(path, sensor, instance)
    raise InputFileError(f"{path}: not an ArduPilot DataFlash (.bin) or PX4 ULog (.ulg) file")
