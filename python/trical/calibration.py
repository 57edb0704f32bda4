"""The Python API of trical: :func:`calibrate`, which returns a :class:`trical.result.Calibration`.

Every number is computed by the C core (``include/trical.h``) through the thin binding
``trical._trical``; this module only checks arguments (:mod:`trical.checks`), converts them,
turns C status codes into exceptions (:mod:`trical.errors`) with a message that says what was
wrong and what to do, and turns the C result into a Calibration.

The model (DESIGN.md)::

    calibrated = field * matrix @ (raw - offset)

``offset`` is in the input's units (``input_unit``); ``matrix @ (raw - offset)`` has unit
magnitude on the calibration sphere, so ``matrix`` is in 1/``input_unit``; ``field`` is the
magnitude the output should have, in ``output_unit`` (1 "field" by default; 9.80665 for
m/s^2, the local field strength for uT, ...).
"""

from __future__ import annotations

import numbers
import time
from typing import Any, Callable, Dict, Mapping, Optional, Tuple, Union

import numpy as np

from . import _trical, persistence
from .checks import as_readings, check_choice, check_field, check_finite_rows, check_unit
from .errors import CalibrationError, InputError, RefusedError
from .result import CANONICAL_FORMS, MODELS, SENSORS, Calibration
from .units import DEFAULT_INPUT_UNIT, DEFAULT_OUTPUT_UNIT, UNITS, input_unit_of, plausible_field

__all__ = ["DEFAULT_METHOD", "DEFAULT_METHODS", "DEFAULT_MODEL", "METHODS", "SETTINGS", "calibrate"]

#: The contract method names, in the C core's order (``trical_method_name``).
METHODS: Tuple[str, ...] = tuple(_trical.method_name(i) for i in range(_trical.METHOD_COUNT))

#: The method :func:`calibrate` uses when none is given, per sensor (README, BENCHMARKS.md):
#: maximum likelihood for magnetometers (continuous rotation, often partial coverage, where it
#: is the most accurate), Levenberg-Marquardt on the exact-constraint cost for accelerometers
#: (a few static poses, where the ML estimate is poorly determined and drifts).
#: One rule, the C core's (``trical_default_method``).
DEFAULT_METHODS: Dict[str, str] = {
    name: METHODS[_trical.default_method(code)]
    for name, code in (("accel", _trical.SENSOR_ACCEL), ("mag", _trical.SENSOR_MAG))
}

#: The default method of the default sensor ("mag").
DEFAULT_METHOD = DEFAULT_METHODS["mag"]

#: The model :func:`calibrate` estimates when none is given: the largest the data determine.
DEFAULT_MODEL = "auto"

#: The C codes of the sensor names.
_SENSOR_CODES = {"accel": _trical.SENSOR_ACCEL, "mag": _trical.SENSOR_MAG}

#: The C codes of the canonical forms.
_CANONICAL_CODES = {
    "symmetric": _trical.CANONICAL_SYMMETRIC,
    "upper_triangular": _trical.CANONICAL_UPPER_TRIANGULAR,
}

_OTHER_OUTPUT_UNIT = "output units"  # field != 1 and no output_unit given

#: Solver settings that :func:`calibrate` takes as keyword arguments: the trical_settings
#: field names, with C's ``lambda`` spelled ``lambda_``.
_C_SETTING_OF = {
    ("lambda_" if name == "lambda" else name): name
    for name in _trical.default_settings(_trical.SENSOR_MAG, _trical.METHOD_GN)
    if name not in ("sensor", "method", "canonical", "model")
}
SETTINGS: Tuple[str, ...] = tuple(_C_SETTING_OF)

# What each setting accepts: the C core's table (trical_setting_info), keyed by the Python names;
# quoted when the C core refuses a setting. sensor, method, canonical and model are choices,
# checked by name here.
_SETTING_RANGE_OF = {
    ("lambda_" if row[0] == "lambda" else row[0]): row
    for row in _trical.setting_ranges()
    if row[0] not in ("sensor", "method", "canonical", "model")
}


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else f"{x:g}"


def _range_text(name: str) -> str:
    """One setting's range as the C core's table gives it: ``lambda_ > 0``, ``armijo_alpha in (0, 0.5)``."""
    _, _, lo, lo_open, hi, hi_open, rule = _SETTING_RANGE_OF[name]
    if hi == float("inf"):
        text = f"{name} {'>' if lo_open else '>='} {_number(lo)}"
    else:
        text = f"{name} in {'(' if lo_open else '['}{_number(lo)}, {_number(hi)}{')' if hi_open else ']'}"
    return f"{text} ({rule})" if rule else text


def _in_range(name: str, value: object) -> bool:
    """Whether a setting's value is within its range (the table's; its rule is the C core's to test)."""
    _, _, lo, lo_open, hi, hi_open, _ = _SETTING_RANGE_OF[name]
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False
    return (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)


_SETTING_RANGES = ", ".join(_range_text(name) for name in _SETTING_RANGE_OF)

#: The methods that take robust=True (``trical_method_robust``: the least-squares solvers in this build).
_ROBUST_METHODS: Tuple[str, ...] = tuple(m for i, m in enumerate(METHODS) if _trical.method_robust(i))

# The longest cost trace trace=True records (entries of 8 bytes, two arrays).
_MAX_TRACE = 10_000_001



# ------------------------------------------------------------------ C status codes

_ROTATE = "rotate the sensor slowly through as many different directions as you can (ideally the whole sphere) and record again"


def _far_words(data: np.ndarray) -> str:
    """Which reading lies farthest from the rest (for the message of TRICAL_ERROR_FAR_READINGS, which
    the C core decided): its number, values and distance from the median over the median distance."""
    center = np.median(data, axis=0)
    offsets = data - center
    scale = float(np.max(np.abs(offsets))) or 1.0  # scaled first: a reading of 1e300 squared overflows
    distance = np.linalg.norm(offsets / scale, axis=1) * scale
    k = int(np.argmax(distance))
    typical = float(np.median(distance))
    ratio = f", {distance[k] / typical:.3g} times the median reading's distance from the median" if typical > 0 else ""
    values = ", ".join(f"{v:.6g}" for v in data[k])
    return f"reading {k + 1} of {data.shape[0]} is ({values}){ratio}"


def _error_for_status(status: int, c_message: str, n: int, method: str, model: str,
                      overrides: Mapping[str, Any], data: np.ndarray) -> Exception:
    """The Python exception for a C status other than TRICAL_OK."""
    t = _trical
    if status == t.STATUS_ERROR_TOO_FEW_SAMPLES:
        need = t.model_parameters(MODELS.index(model)) if model != "auto" else t.MIN_SAMPLES
        what = f"the {model} model's {need} parameters" if model != "auto" else f"the smallest model's {need} parameters"
        return InputError(
            f"only {n} reading(s) were given (exact repeats of the reading before count once); at least {need} "
            f"are needed ({what}): record more readings while rotating the sensor through different directions",
            status,
        )
    if status == t.STATUS_ERROR_NONFINITE_INPUT:
        return InputError("a reading is NaN or infinite: remove or repair such readings and try again", status)
    if status == t.STATUS_ERROR_OUT_OF_RANGE:
        return InputError(
            f"the readings' largest value is beyond 2^{t.RANGE_EXP} or below 2^-{t.RANGE_EXP} units (about "
            f"1e{int(t.RANGE_EXP * 0.30103)} and 1e-{int(t.RANGE_EXP * 0.30103)}): their calibration would not be "
            "representable; give the readings in other units (a unit mix-up, or a wrong column?)",
            status,
        )
    if status == t.STATUS_ERROR_FAR_READINGS:
        return InputError(
            "a few readings lie so far from the rest (spikes, corrupted lines) that the others look flat and no "
            f"sphere fits them: {_far_words(data)}; remove such readings (or repair the lines) and calibrate again",
            status,
        )
    if status == t.STATUS_ERROR_DEGENERATE_INPUT and model == "yaw":
        return InputError(
            "the yaw model needs a vehicle's log: its up directions (up=) do not share one up (a device turned "
            "over: calibrate it without up and dip_deg, with the sphere's models), or its readings do not turn "
            "about it (they keep one value)",
            status,
        )
    if status == t.STATUS_ERROR_DEGENERATE_INPUT:
        return InputError(
            "the readings lie in a plane or on a line (a sphere fit is undetermined): " + _ROTATE,
            status,
        )
    if status == t.STATUS_ERROR_INVALID_SETTINGS:
        if not _trical.method_available(METHODS.index(method)):
            return InputError(
                f"method {method!r} is not available in this build of the C core: "
                f"use another method (for example {DEFAULT_METHOD!r})",
                status,
            )
        if overrides.get("robust") == 1 and method not in _ROBUST_METHODS:
            # a combination of options, not a value out of range: the caller's usage (CLI: exit 2)
            return ValueError(f"robust estimation is not available for method {method!r}: use method "
                              + ", ".join(repr(m) for m in _ROBUST_METHODS) + " with robust")
        given = ", ".join(f"{k}={v!r}" for k, v in overrides.items())
        outside = [_range_text(k) for k, v in overrides.items() if k in _SETTING_RANGE_OF and not _in_range(k, v)]
        which = f": {'; '.join(outside)}" if outside else ""
        return InputError(f"a setting is out of its range ({given}){which}; the ranges are: {_SETTING_RANGES}",
                          status)
    if status == t.STATUS_ERROR_NOT_ELLIPSOID:
        return CalibrationError(
            "the algebraic fit of these readings is not an ellipsoid (too little orientation coverage, "
            f"or outliers): {_ROTATE}, or use method 'gn', which does not need the fit to be an ellipsoid",
            status,
        )
    if status == t.STATUS_ERROR_SINGULAR:
        return CalibrationError(
            "a matrix became singular during the solve (the readings determine the calibration poorly): "
            f"{_ROTATE}, or try another method",
            status,
        )
    if status == t.STATUS_ERROR_NUMERICAL:
        return CalibrationError(
            "the solver produced a non-finite value: check the readings for extreme values "
            "(a wrong column, a unit mix-up) or try another method",
            status,
        )
    return CalibrationError(
        f"internal error in the C core ({c_message}, status {status}): please report this as a bug", status
    )


# ------------------------------------------------------------------------ calibrate


def _yaw_inputs(up: Any, dip_deg: Any, sensor: str, model: str, n: int) -> Optional[np.ndarray]:
    """The up directions of the yaw model, checked with the dip; None where none are given."""
    if up is None and dip_deg is None:
        if model == "yaw":
            raise ValueError("model 'yaw' needs up (the up direction at each reading) and dip_deg (the field's dip)")
        return None
    if up is None or dip_deg is None:
        raise ValueError("up and dip_deg go together (the yaw model needs both)")
    if sensor != "mag":
        raise ValueError(f"up and dip_deg are for a magnetometer (the yaw model), not sensor={sensor!r}")
    if isinstance(dip_deg, bool) or not isinstance(dip_deg, numbers.Real) or not abs(float(dip_deg)) <= _trical.YAW_MAX_DIP_DEG:
        raise ValueError(f"dip_deg must be a number of degrees in [-{_trical.YAW_MAX_DIP_DEG}, {_trical.YAW_MAX_DIP_DEG}] "
                         f"(beyond, the horizontal field is too weak for a heading), got {dip_deg!r}")
    directions = as_readings(up, "up")
    if directions.shape[0] != n:
        raise ValueError(f"up must have one row per reading ({n}), got {directions.shape[0]}")
    if not np.all(np.any(directions != 0, axis=1)):
        row = int(np.flatnonzero(~np.any(directions != 0, axis=1))[0])
        raise ValueError(f"up: row {row} is (0, 0, 0), which gives no direction")
    return directions


def calibrate(
    samples: Any,
    sensor: str = "mag",
    method: Optional[str] = None,
    field: float = 1.0,
    canonical: str = "symmetric",
    input_unit: Optional[str] = None,
    output_unit: Optional[str] = None,
    trace: Union[bool, int] = False,
    model: str = DEFAULT_MODEL,
    units: Optional[str] = None,
    force: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
    input_columns: Optional[Mapping[str, Any]] = None,
    up: Any = None,
    dip_deg: Optional[float] = None,
    **settings: Any,
) -> "Calibration":
    """Calibrate a 3-axis accelerometer or magnetometer from raw readings.

    Parameters
    ----------
    samples : array-like, shape (N, 3)
        Raw readings, one per row (x, y, z), in any unit (counts, g, m/s^2, uT, ...).
        N >= 10; readings should cover many orientations.
    sensor : "mag" or "accel"
        Selects the initial estimate (algebraic ellipsoid fit for "mag", identity for "accel").
    method : one of :data:`METHODS`
        The solver ("paper", "quartic", "ellipsoid", "gn", "ml"); default (None) the sensor's
        :data:`DEFAULT_METHODS` entry: "ml" for "mag", "gn" for "accel".
    field : float > 0
        The magnitude the calibrated output should have (1 by default; 9.80665 for m/s^2,
        the local field strength for uT).
    canonical : "symmetric" or "upper_triangular"
        Which of the equally good matrices R M is returned.
    input_unit, output_unit : str, optional
        Names of the raw readings' unit and of the output's unit, recorded in the result, its
        JSON and C header. Defaults: "input units", and "field" when field == 1 (the output is
        in multiples of the field), else "output units". An input_unit of :data:`UNITS` (uT,
        g, ...) checks the fitted field as ``units`` does.
    trace : bool or int
        Record the cost per iteration (``cost_trace``, ``cost_other_trace``): True records up
        to max_iterations + 1 entries (at most 10,000,001), an int that many.
    model : one of :data:`MODELS`
        Which parameters are estimated: "full" (symmetric M and b), "diagonal" (a scale per
        axis and b), "offset" (one radius and b), or "auto" (default): the largest of these
        that the data determine (six static poses get "diagonal"; with ``up`` and ``dip_deg``, "yaw"
        for a log the sphere's models refuse that turned about the vertical only); "yaw" (needs
        ``up`` and ``dip_deg``): the yaw model of a vehicle that cannot be tumbled (README, "Vehicles
        that cannot be tumbled").
    units : one of :data:`UNITS`, optional
        The raw readings' unit: recorded as input_unit and used to check the fitted field
        magnitude (reason ``field_implausible``); with input_unit, the two must agree.
    input_columns : mapping, optional
        Which input columns the readings came from (:meth:`trical.columns.Columns.mapping`:
        ``{"columns": [{"axis": "x", "index": 4, "name": "x"}, ...], "chosen_by": ...}``),
        recorded in the result (``input_columns``), its JSON (key "input") and C header.
    up : array-like, shape (N, 3), optional
        A magnetometer: the up direction at each reading, in the magnetometer's axes, any unit (the
        accelerometer read with it: at rest it reads +1 g up; or one row repeated, (0, 0, 1) for a
        device level with +z up). With ``dip_deg``, it enables the yaw model.
    dip_deg : float, optional
        The field's dip (inclination) at the place, degrees, signed (positive: the field points down,
        the northern hemisphere), at most 80 in size: the World Magnetic Model's
        (:func:`trical.fieldmodel.local_field`), or measured. Also the heading estimate's dip.
    force : bool
        Return a calibration the data do not support (verdict "refused") instead of raising
        :class:`RefusedError`.
    progress : callable, optional
        Called as ``progress(iteration, max_iterations)`` every few milliseconds of an iterative
        solve (with the GIL held); what it raises cancels the calibration and propagates. Ctrl-C
        cancels it too (KeyboardInterrupt), whether or not progress is given.
    **settings
        Solver and judgment settings by their C names (:data:`SETTINGS`; ``include/trical.h``
        documents each): lambda_, initial_step, armijo_alpha, backtrack_beta, max_iterations,
        max_backtracks, relative_tolerance, gradient_tolerance, step_tolerance, collapse_ratio,
        min_spread, and the verdict's thresholds coverage_gap_deg, coverage_refuse_deg,
        planar_ratio, max_relative_se, max_reading_se, max_residual, max_misfit_ratio,
        outlier_kurtosis, motion_window, motion_threshold, field_min, field_max. Unset ones take
        the C defaults.

    Returns
    -------
    Calibration

    Raises
    ------
    ValueError
        an argument has the wrong shape, type or value.
    InputError (a ValueError)
        the readings cannot be calibrated as given (too few, NaN, too few orientations) or a
        setting is out of range.
    CalibrationError (a RuntimeError)
        the solver failed on these readings.
    RefusedError (a CalibrationError)
        the data do not support the calibration (unless force=True); it carries
        ``.calibration`` and ``.reasons``.
    """
    sensor = check_choice(sensor, "sensor", SENSORS)
    if not isinstance(force, (bool, np.bool_)):  # "no" would read as True
        raise ValueError(f"force must be True or False, got {force!r}")
    method = check_choice(DEFAULT_METHODS[sensor] if method is None else method, "method", METHODS)
    canonical = check_choice(canonical, "canonical", CANONICAL_FORMS)
    model = check_choice(model, "model", MODELS)
    field = check_field(field)
    input_unit = check_unit(input_unit_of(units, input_unit), "input_unit", DEFAULT_INPUT_UNIT)
    input_columns = persistence.check_input_columns(input_columns)
    field_range = plausible_field(input_unit, sensor) if input_unit in UNITS else (0.0, 0.0)
    output_unit = check_unit(output_unit, "output_unit", DEFAULT_OUTPUT_UNIT if field == 1.0 else _OTHER_OUTPUT_UNIT)
    for name in settings:
        if name not in _C_SETTING_OF:
            hint = " (spell it lambda_)" if name == "lambda" else ""
            raise TypeError(
                f"calibrate() got an unexpected keyword argument {name!r}{hint}; "
                f"the solver settings are: {', '.join(SETTINGS)}"
            )
    if isinstance(trace, bool):
        capacity = -1 if trace else 0
    elif isinstance(trace, numbers.Integral) and trace >= 0:
        capacity = int(trace)
    else:
        raise ValueError(f"trace must be True, False or a number of entries >= 0, got {trace!r}")
    data = as_readings(samples, "samples", check_finite=False)
    up_data = _yaw_inputs(up, dip_deg, sensor, model, data.shape[0])
    if up_data is not None:
        settings.setdefault("heading_dip_deg", abs(float(dip_deg)))

    method_code = METHODS.index(method)
    c_settings: Dict[str, Any] = {
        "sensor": _SENSOR_CODES[sensor],
        "method": method_code,
        "canonical": _CANONICAL_CODES[canonical],
        "model": MODELS.index(model),
        "field_min": field_range[0],
        "field_max": field_range[1],
    }
    for name, value in settings.items():
        c_settings[_C_SETTING_OF[name]] = value
    try:
        if capacity < 0:
            effective = _trical.default_settings(c_settings["sensor"], method_code)
            effective.update(c_settings)
            max_iterations = effective["max_iterations"]
            if not isinstance(max_iterations, numbers.Integral) or isinstance(max_iterations, bool):
                max_iterations = 0  # the binding reports the type error below
            capacity = int(min(max(int(max_iterations), 0) + 1, _MAX_TRACE))
        start = time.perf_counter()
        if up_data is None:
            r = _trical.calibrate(data, c_settings, capacity, progress)
        else:
            r = _trical.calibrate(data, c_settings, capacity, progress, up_data, float(dip_deg))
        elapsed = time.perf_counter() - start
    except _trical.Error as e:
        if e.status == _trical.STATUS_ERROR_NONFINITE_INPUT:
            check_finite_rows(data, "samples")  # names the rows
        if e.status != _trical.STATUS_ERROR_REFUSED:
            raise _error_for_status(e.status, e.args[1], data.shape[0], method, model, settings, data) from None
        r, elapsed = e.result, None
    except (TypeError, ValueError) as e:
        # A setting of the wrong type or out of the int range: name it as the caller spelled it.
        raise type(e)(str(e).replace("setting 'lambda'", "setting 'lambda_'")) from None

    cal = Calibration.from_core(r, sensor, canonical, field, input_unit, output_unit, capacity, elapsed,
                                input_columns)
    if cal.verdict == "refused" and not force:
        raise RefusedError("calibration refused: " + "; ".join(x.message for x in cal.reasons if x.refuses),
                           cal, cal.reasons)
    return cal
