"""Units of raw readings that trical knows (``--units``), and the field magnitude plausible in each.

The fitted field magnitude (``Calibration.field_magnitude``, the mean semi-axis of the fitted
ellipsoid in input units) is checked against these ranges: reason ``field_implausible`` when it
falls outside. The ranges hold the true field (Earth's gravity 9.78-9.83 m/s^2; Earth's magnetic
field 22-67 uT at the surface, IGRF) widened for what an uncalibrated sensor reports: scale-factor
errors of MEMS accelerometers up to about 10 %, of magnetometers up to about 30 % (soft iron,
gain tolerances), and indoor fields that differ from the geomagnetic one. ``counts`` has no range.
"""

from __future__ import annotations

from typing import Dict, Optional, Tuple

__all__ = ["DEFAULT_INPUT_UNIT", "DEFAULT_OUTPUT_UNIT", "UNITS", "input_unit_of", "plausible_field", "implausible_field"]

#: Unit names used when none is given: raw readings are in "input units"; with the
#: default field of 1 the calibrated output is in multiples of the field ("field").
DEFAULT_INPUT_UNIT = "input units"
DEFAULT_OUTPUT_UNIT = "field"

#: unit -> (sensor, lowest plausible field, highest plausible field), in that unit
UNITS: Dict[str, Tuple[Optional[str], float, float]] = {
    "counts": (None, 0.0, 0.0),
    "g": ("accel", 0.85, 1.15),
    "m/s^2": ("accel", 0.85 * 9.80665, 1.15 * 9.80665),
    "uT": ("mag", 15.0, 90.0),
    "mG": ("mag", 150.0, 900.0),
    "gauss": ("mag", 0.15, 0.9),
    "nT": ("mag", 15000.0, 90000.0),
}


def input_unit_of(units: Optional[str], input_unit: Optional[str]) -> Optional[str]:
    """The raw readings' unit from ``units`` (``--units``, one of :data:`UNITS`) and
    ``input_unit`` (``--input-unit``, any name): either one, or both when they agree.

    Raises ValueError when they disagree, or when units is not one of UNITS.
    """
    if units is not None and units not in UNITS:
        raise ValueError(f"units must be one of {', '.join(map(repr, UNITS))}; got {units!r}")
    if units is not None and input_unit is not None and input_unit != units:
        raise ValueError(f"the readings' unit is given twice, and differently: units {units!r}, input unit "
                         f"{input_unit!r}; give one (units also checks the fitted field against it)")
    return units if units is not None else input_unit


def implausible_field(value: Optional[float], unit: str, sensor: str) -> Optional[str]:
    """Why a fitted field of ``value`` (in ``unit``) is not a raw ``sensor``'s field in that
    unit ('1175 uT, outside the 15-90 uT plausible for a raw sensor'), or None when it is, or
    when nothing is known about the unit (not one of :data:`UNITS`, counts, another sensor's)."""
    if value is None or unit not in UNITS:
        return None
    kind, lo, hi = UNITS[unit]
    if kind != sensor or lo <= value <= hi:
        return None
    return f"{value:.4g} {unit}, outside the {lo:g}-{hi:g} {unit} plausible for a raw sensor"


def plausible_field(units: str, sensor: str) -> Tuple[float, float]:
    """(field_min, field_max) for the C core's settings: (0, 0) turns the check off.

    Raises ValueError for an unknown unit or one of the other sensor (uT for an accelerometer).
    """
    if units not in UNITS:
        raise ValueError(f"units must be one of {', '.join(map(repr, UNITS))}; got {units!r}")
    kind, lo, hi = UNITS[units]
    if kind is not None and kind != sensor:
        raise ValueError(f"units {units!r} are a {'magnetometer' if kind == 'mag' else 'accelerometer'}'s, "
                         f"not a{'n accelerometer' if sensor == 'accel' else ' magnetometer'}'s")
    return lo, hi
