"""The magnetometer aligned to the accelerometer (the C core's src/align.c, trical_align.h).

    import trical
    acc_cal = trical.calibrate(trical.detect_static(acc, rate=100).means, sensor="accel")
    mag_cal = trical.calibrate(mag, sensor="mag")
    a = trical.align(acc, mag, acc_cal, mag_cal, rate=100)   # acc, mag: (N, 3) raw, taken together
    a.rotation            # (3, 3): h_accel = rotation @ mag_cal.apply(raw) / field
    a.angle_deg, a.angle_se_deg, a.dip_deg, a.dip_se_deg, a.determined

Each sensor's calibration fixes its matrix only up to a rotation; the two calibrated frames differ
by the rotation of the board's assembly or of a separate compass module, which a tilt-compensated
heading inherits. At the accelerometer's still poses the angle between gravity and the field is
the same (Kok et al. 2012): that determines the rotation and the dip, with standard errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from . import _trical
from .checks import as_readings
from .errors import CalibrationError, InputError
from .result import Calibration
from .static import static_settings

__all__ = ["Alignment", "align"]


@dataclass(frozen=True)
class Alignment:
    """The rotation from the calibrated magnetometer's frame into the accelerometer's, and the dip."""

    rotation: np.ndarray                      # (3, 3) R: h_accel = R h_mag (both calibrated, unit field)
    angle_deg: float                          # R's rotation angle: the misalignment, degrees
    rotation_se_deg: Tuple[float, float, float]  # one standard error of R about the accelerometer's x, y, z, degrees
    angle_se_deg: float                       # sqrt of the sum of their squares, degrees
    dip_deg: float                            # the field's inclination below the horizontal, degrees
    dip_se_deg: float                         # its standard error, degrees
    misfit_deg: float                         # RMS of the angle between up and the field about its fitted value, degrees
    up_spread: float                          # smallest / largest eigenvalue of the poses' up directions' scatter
    poses: int                                # still poses used
    still_samples: int                        # readings in them
    min_poses: int                            # the setting: fewest poses
    max_angle_se_deg: float                   # the setting: the largest standard error a determined rotation has
    determined: bool                          # enough poses, and the rotation known to max_angle_se_deg
    cause: str                                # "determined", "few_poses", "uncertain" or "parallel" (C's names)

    @property
    def message(self) -> str:
        """One line: what the alignment found, or why it is not determined and what to do."""
        if self.cause == "few_poses":
            return (f"{self.poses} still poses, at least {self.min_poses} wanted: hold the device still for a "
                    f"second in more orientations (faces up and down, edges up)")
        head = (f"the magnetometer is turned {self.angle_deg:.2f} +- {self.angle_se_deg:.2f} degrees from the "
                f"accelerometer; dip {self.dip_deg:.2f} +- {self.dip_se_deg:.2f} degrees, from {self.poses} still poses")
        if self.cause == "parallel":
            return (head + ": not determined (the field lies within 5 degrees of gravity's line, where a rotation "
                    "about it changes nothing the poses show: the same sensor's columns given twice, or a place "
                    "near a magnetic pole)")
        if self.cause == "uncertain":
            return (head + f": not determined (its standard error is above {self.max_angle_se_deg:g} degrees; "
                    f"the poses point too few ways: hold the device still with other faces up)")
        return head

    def to_dict(self) -> dict:
        """The JSON key ``alignment`` (units in the names)."""
        return {"rotation": [[float(x) for x in row] for row in self.rotation],
                "angle_deg": self.angle_deg, "rotation_se_deg": list(self.rotation_se_deg),
                "angle_se_deg": self.angle_se_deg, "dip_deg": self.dip_deg, "dip_se_deg": self.dip_se_deg,
                "misfit_deg": self.misfit_deg, "poses": self.poses, "still_samples": self.still_samples,
                "determined": self.determined, "cause": self.cause}


def _matrix_offset(cal: Calibration, sensor: str) -> np.ndarray:
    if not isinstance(cal, Calibration):
        raise TypeError(f"{sensor}_cal must be a trical.Calibration, not {type(cal).__name__}")
    if cal.sensor != sensor:
        raise InputError(f"{sensor}_cal is a calibration of the {cal.sensor}, not of the {sensor}")
    return np.ascontiguousarray(np.vstack([np.asarray(cal.matrix, dtype=np.float64),
                                           np.asarray(cal.offset, dtype=np.float64)[None, :]]))


def align(accel, mag, accel_cal: Calibration, mag_cal: Calibration, rate: float, *, window: float = 0.5,
          min_duration: float = 1.0, min_poses: Optional[int] = None,
          max_angle_se_deg: Optional[float] = None) -> Alignment:
    """The rotation between the two calibrated frames and the dip, from the accelerometer's still
    poses of a log of both sensors: ``accel`` and ``mag`` (N, 3) raw readings taken at the same
    instants at ``rate`` Hz, ``accel_cal`` and ``mag_cal`` their calibrations. ``window`` and
    ``min_duration`` (seconds) as in :func:`trical.detect_static`; ``min_poses`` (default 6) and
    ``max_angle_se_deg`` (default 1 degree) decide whether the rotation is determined.

    Raises InputError for fewer than 5 still poses, CalibrationError when the poses' up directions
    leave a rotation free (all the same way up).
    """
    acc = as_readings(accel, "accel")
    mg = as_readings(mag, "mag")
    if acc.shape[0] != mg.shape[0]:
        raise InputError(f"accel has {acc.shape[0]} readings, mag {mg.shape[0]}: they must be taken together")
    still = static_settings(acc.shape[0], rate, window=window, min_duration=min_duration)
    settings = _trical.align_default_settings(still["window"])
    if min_poses is not None:
        settings["min_poses"] = int(min_poses)
    if max_angle_se_deg is not None:
        settings["max_angle_se_deg"] = float(max_angle_se_deg)
    try:
        d = _trical.align(acc, mg, _matrix_offset(accel_cal, "accel"), _matrix_offset(mag_cal, "mag"), still,
                          settings["min_poses"], settings["max_angle_se_deg"], settings["max_iterations"])
    except _trical.Error as exc:
        status, message = exc.args
        if status == _trical.STATUS_ERROR_TOO_FEW_SAMPLES:
            raise InputError(f"{exc.poses} still poses of the accelerometer, at least 5 needed to align the "
                             f"magnetometer: hold the device still for a second in more orientations", status) from None
        if status == _trical.STATUS_ERROR_SINGULAR:
            raise CalibrationError("the still poses all point one way up: the rotation about it is free; hold the "
                                   "device still with other faces up", status) from None
        if status == _trical.STATUS_ERROR_NUMERICAL:
            raise CalibrationError("a calibration takes a still pose to the zero vector (no direction): check the "
                                   "calibrations given", status) from None
        if status == _trical.STATUS_ERROR_INVALID_SETTINGS:
            raise InputError(f"alignment settings out of range ({settings})", status) from None
        raise CalibrationError(f"alignment: {message}", status) from None
    return Alignment(rotation=np.array(d["rotation"], dtype=np.float64), angle_deg=d["angle_deg"],
                     rotation_se_deg=tuple(d["rotation_se_deg"]), angle_se_deg=d["angle_se_deg"],
                     dip_deg=d["dip_deg"], dip_se_deg=d["dip_se_deg"], misfit_deg=d["misfit_deg"],
                     up_spread=d["up_spread"], poses=d["poses"], still_samples=d["still_samples"],
                     min_poses=settings["min_poses"], max_angle_se_deg=settings["max_angle_se_deg"],
                     determined=d["determined"], cause=d["cause"])
