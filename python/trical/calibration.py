"""The Python API of trical: :func:`calibrate` and the :class:`Calibration` it returns.

Every number is computed by the C core (``include/trical.h``) through the thin binding
``trical._trical``; this module only checks arguments, converts them, turns C status codes
into exceptions with a message that says what was wrong and what to do, and applies the
result. Its parameters file (JSON) is :mod:`trical.persistence`'s, its C header
:mod:`trical.export`'s.

The model (DESIGN.md)::

    calibrated = field * matrix @ (raw - offset)

``offset`` is in the input's units (``input_unit``); ``matrix @ (raw - offset)`` has unit
magnitude on the calibration sphere, so ``matrix`` is in 1/``input_unit``; ``field`` is the
magnitude the output should have, in ``output_unit`` (1 "field" by default; 9.80665 for
m/s^2, the local field strength for uT, ...).
"""

from __future__ import annotations

import math
import numbers
import os
import time
import types
import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Dict, Mapping, Optional, Tuple, Union

import numpy as np

from . import _trical, persistence
from .export import c_header
from .persistence import FORMAT, FORMAT_VERSION
from .units import DEFAULT_INPUT_UNIT, DEFAULT_OUTPUT_UNIT, UNITS, input_unit_of, plausible_field
from .verdict import REASONS, VERDICTS, Reason, gap_words, reasons_of

__all__ = [
    "CANONICAL_FORMS",
    "Calibration",
    "CalibrationError",
    "DEFAULT_INPUT_UNIT",
    "DEFAULT_METHOD",
    "DEFAULT_METHODS",
    "DEFAULT_OUTPUT_UNIT",
    "FORMAT",
    "FORMAT_VERSION",
    "DEFAULT_MODEL",
    "InputError",
    "METHODS",
    "MODELS",
    "REASONS",
    "Reason",
    "RefusedError",
    "UNITS",
    "VERDICTS",
    "SENSORS",
    "SETTINGS",
    "calibrate",
]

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

#: The contract model names, in the C core's order (``trical_model_name``): which parameters are
#: estimated; "auto" picks the largest that the data determine (DESIGN.md).
MODELS: Tuple[str, ...] = tuple(_trical.model_name(i) for i in range(_trical.MODEL_COUNT))
DEFAULT_MODEL = "auto"

#: Sensor names and the C codes they stand for.
SENSORS: Tuple[str, ...] = ("accel", "mag")
_SENSOR_CODES = {"accel": _trical.SENSOR_ACCEL, "mag": _trical.SENSOR_MAG}

#: Canonical forms of the matrix (the data cannot see a rotation R M; DESIGN.md).
CANONICAL_FORMS: Tuple[str, ...] = ("symmetric", "upper_triangular")
_CANONICAL_CODES = {
    "symmetric": _trical.CANONICAL_SYMMETRIC,
    "upper_triangular": _trical.CANONICAL_UPPER_TRIANGULAR,
}

_INITIAL_ESTIMATES = {
    _trical.INIT_IDENTITY: "identity",
    _trical.INIT_ELLIPSOID: "ellipsoid",
    _trical.INIT_SPHERE: "sphere",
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

_METRIC_KEYS = (
    "samples",
    "magnitude_rms_before",
    "magnitude_rms_after",
    "condition_number",
    "singular_ratio",
    "growth_ratio",
    "direction_spread",
    "residual_kurtosis",
    "relative_se",
    "reading_se",
    "misfit_ratio",
    "planar_ratio",
    "motion",
    "unique_samples",
    "autocorrelation",
    "consistency",
    "noise",
    "motion_rms",
    "quantization",
    "clipping_bias",
)

# Metrics that count readings (integers; the others are reals).
_COUNT_METRICS = ("samples", "unique_samples")


# --------------------------------------------------------------------------- errors


class InputError(ValueError):
    """The readings (or settings) cannot be calibrated as given: too few readings, NaN or
    infinite values, readings that do not cover enough orientations, a setting out of range.

    ``status`` is the C status code (``trical._trical.STATUS_*``) or None when the problem was
    found before the C core was called.
    """

    def __init__(self, message: str, status: Optional[int] = None):
        super().__init__(message)
        self.status = status


class CalibrationError(RuntimeError):
    """The solver failed on these readings: the fit is not an ellipsoid, the solution
    collapsed, a matrix became singular, or a value became non-finite.

    ``status`` is the C status code (``trical._trical.STATUS_*``).
    """

    def __init__(self, message: str, status: Optional[int] = None):
        super().__init__(message)
        self.status = status


_ROTATE = "rotate the sensor slowly through as many different directions as you can (ideally the whole sphere) and record again"


class RefusedError(CalibrationError):
    """The readings do not support the calibration the solver found (verdict ``refused``).

    ``calibration`` is that calibration (its ``verdict`` is "refused"; pass ``force=True`` to
    :func:`calibrate` to have it returned instead), ``reasons`` its :class:`Reason` tuple.
    """

    def __init__(self, message: str, calibration: Optional["Calibration"], reasons: Tuple["Reason", ...]):
        super().__init__(message, _trical.STATUS_ERROR_REFUSED)
        self.calibration = calibration
        self.reasons = reasons


def _error_for_status(status: int, c_message: str, n: int, method: str, model: str,
                      overrides: Mapping[str, Any]) -> Exception:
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


# ------------------------------------------------------------------ argument checks


def _as_readings(data: Any, what: str, allow_single: bool = False, check_finite: bool = True) -> np.ndarray:
    """data as a C-contiguous float64 (N, 3) array (or (3,) when allow_single), or a ValueError.

    check_finite=False leaves the NaN/infinity check to the C core (calibrate: one pass fewer).
    """
    if isinstance(data, (str, bytes)):
        raise ValueError(f"{what} must be an (N, 3) array of numbers, got {type(data).__name__}")
    try:
        arr = np.asarray(data)
    except (ValueError, TypeError) as e:
        raise ValueError(f"{what} must be an (N, 3) array of numbers (rows of equal length): {e}") from None
    if arr.dtype.kind not in "iuf":
        raise ValueError(
            f"{what} must hold real numbers (integers or floats), got dtype {arr.dtype}"
            + (" (rows of unequal length?)" if arr.dtype.kind == "O" else "")
        )
    wanted = "(N, 3) or (3,)" if allow_single else "(N, 3)"
    if not (arr.ndim == 2 and arr.shape[1] == 3) and not (allow_single and arr.shape == (3,)):
        hint = ""
        if arr.ndim == 2 and arr.shape[0] == 3 and arr.shape[1] != 3:
            hint = f"; to pass {arr.shape[1]} readings stored as columns, transpose it (x.T)"
        raise ValueError(
            f"{what} must have shape {wanted} (one row per reading, columns x, y, z), "
            f"got shape {tuple(arr.shape)}{hint}"
        )
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if check_finite:
        _check_finite(arr, what)
    return arr


def _check_finite(arr: np.ndarray, what: str) -> None:
    """An InputError naming the rows when arr holds NaN or infinite values."""
    finite = np.isfinite(arr)
    if not finite.all():
        rows = np.flatnonzero(~finite.reshape(-1, 3).all(axis=1))
        raise InputError(
            f"{what}: {rows.size} reading(s) hold NaN or infinite values (first at row {rows[0]}, 0-based): "
            "remove or repair them first"
        )


def _check_choice(value: Any, name: str, choices: Tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}; got {value!r}")
    return value


def _check_field(field: Any) -> float:
    if isinstance(field, bool) or not isinstance(field, numbers.Real):
        raise ValueError(f"field must be a positive number, got {field!r}")
    f = float(field)
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"field must be a positive finite number (the output magnitude), got {field!r}")
    return f


def _check_unit(unit: Any, name: str, default: str) -> str:
    if unit is None:
        return default
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"{name} must be a non-empty string or None, got {unit!r}")
    return unit


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


# ------------------------------------------------------------------------ calibrate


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
        that the data determine (six static poses get "diagonal").
    units : one of :data:`UNITS`, optional
        The raw readings' unit: recorded as input_unit and used to check the fitted field
        magnitude (reason ``field_implausible``); with input_unit, the two must agree.
    input_columns : mapping, optional
        Which input columns the readings came from (:meth:`trical.columns.Columns.mapping`:
        ``{"columns": [{"axis": "x", "index": 4, "name": "x"}, ...], "chosen_by": ...}``),
        recorded in the result (``input_columns``), its JSON (key "input") and C header.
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
    sensor = _check_choice(sensor, "sensor", SENSORS)
    if not isinstance(force, (bool, np.bool_)):  # "no" would read as True
        raise ValueError(f"force must be True or False, got {force!r}")
    method = _check_choice(DEFAULT_METHODS[sensor] if method is None else method, "method", METHODS)
    canonical = _check_choice(canonical, "canonical", CANONICAL_FORMS)
    model = _check_choice(model, "model", MODELS)
    field = _check_field(field)
    input_unit = _check_unit(input_unit_of(units, input_unit), "input_unit", DEFAULT_INPUT_UNIT)
    input_columns = persistence.check_input_columns(input_columns)
    field_range = plausible_field(input_unit, sensor) if input_unit in UNITS else (0.0, 0.0)
    output_unit = _check_unit(output_unit, "output_unit", DEFAULT_OUTPUT_UNIT if field == 1.0 else _OTHER_OUTPUT_UNIT)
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
    data = _as_readings(samples, "samples", check_finite=False)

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
        r = _trical.calibrate(data, c_settings, capacity, progress)
        elapsed = time.perf_counter() - start
    except _trical.Error as e:
        if e.status == _trical.STATUS_ERROR_NONFINITE_INPUT:
            _check_finite(data, "samples")  # names the rows
        if e.status != _trical.STATUS_ERROR_REFUSED:
            raise _error_for_status(e.status, e.args[1], data.shape[0], method, model, settings) from None
        r, elapsed = e.result, None
    except (TypeError, ValueError) as e:
        # A setting of the wrong type or out of the int range: name it as the caller spelled it.
        raise type(e)(str(e).replace("setting 'lambda'", "setting 'lambda_'")) from None

    cal = _result(r, sensor, canonical, field, input_unit, output_unit, capacity, elapsed, input_columns)
    if cal.verdict == "refused" and not force:
        raise RefusedError("calibration refused: " + "; ".join(x.message for x in cal.reasons if x.refuses),
                           cal, cal.reasons)
    return cal


def _result(r: Dict[str, Any], sensor: str, canonical: str, field: float, input_unit: str, output_unit: str,
            capacity: int, elapsed: Optional[float], input_columns: Optional[Mapping[str, Any]]) -> "Calibration":
    """The Calibration of the binding's result dict r."""
    cost_trace = cost_other_trace = None
    if capacity > 0:
        cost_trace = _read_only(np.frombuffer(r["trace_cost"], dtype=np.float64).copy())
        other = np.frombuffer(r["trace_cost_other"], dtype=np.float64).copy()
        # Solvers without a second cost (gn, ml) fill it with NaN: say so with None.
        cost_other_trace = None if other.size and np.isnan(other).all() else _read_only(other)
    used = dict(r["settings"])
    for name in ("sensor", "method", "canonical"):
        del used[name]
    used["model"] = MODELS[used["model"]]  # the model asked for ("auto"); the result's model is what it chose
    # (10, 3), one copy: matrix, offset, center, uncertainty of matrix, of offset
    rows = _read_only(np.array(r["matrix"] + (r["offset"], r["center"]) + r["uncertainty_matrix"]
                               + (r["uncertainty_offset"],), dtype=np.float64))
    return Calibration._from_core({
        "sensor": sensor,
        "method": _trical.method_name(r["method"]),
        "canonical": canonical,
        "matrix": rows[:3],
        "offset": rows[3],
        "field": field,
        "input_unit": input_unit,
        "output_unit": output_unit,
        "converged": bool(r["converged"]),
        "iterations": int(r["iterations"]),
        "stop_reason": _trical.stop_reason_name(r["stop_reason"]),
        "final_cost": float(r["final_cost"]),
        "initial_estimate": _INITIAL_ESTIMATES.get(r["initial_estimate"], "unknown"),
        "metrics": types.MappingProxyType({k: r[k] for k in _METRIC_KEYS}),
        "scale": float(r["scale"]),
        "center": rows[4],
        "settings": types.MappingProxyType(used),
        "cost_trace": cost_trace,
        "cost_other_trace": cost_other_trace,
        "elapsed_s": elapsed,
        "trical_version": _trical.VERSION,
        "model": _trical.model_name(r["model"]),
        "verdict": VERDICTS[r["verdict"]],
        "reasons": reasons_of(r, sensor, input_unit),
        "field_magnitude": float(r["field_magnitude"]),
        "uncertainty_matrix": rows[5:8],
        "uncertainty_offset": rows[8],
        "coverage": types.MappingProxyType({
            "fraction": float(r["coverage_fraction"]),
            "cells": int(_trical.COVERAGE_CELLS),
            "cells_hit": int(r["coverage_cells_hit"]),
            "gap_deg": float(r["coverage_gap_deg"]),
            "gap_direction": tuple(float(x) for x in r["coverage_gap_direction"]),
            "missing": _missing_words(r),
        }),
        "rejected": int(r["rejected"]),
        "robust": bool(r["robust"]),
        "consistency": _consistency(r),
        "before_comparable": bool(r["before_comparable"]),
        "robust_cut": float(r["robust_cut"]),
        "rail_value": tuple(float(x) for x in r["rail_value"]),
        "clipped": int(r["clipped"]),
        "input_columns": input_columns,
    })


def _consistency(r: Mapping[str, Any]) -> Optional[Mapping[str, Any]]:
    """What the time-consistency test found (C: consistency.c), or None when it did not run: the
    parts compared, the one that disagrees most (0-based; its readings first_reading ..
    last_reading, 0-based over the readings given), how much better it fits a calibration of its
    own (disagreement, a fraction of the field; 0 when no part disagrees), and that calibration's
    offset minus the whole log's (input units) and gains (per calibrated axis, minus 1)."""
    parts = int(r["consistency_parts"])
    if parts == 0:
        return None
    part, n = int(r["consistency_part"]), int(r["samples"])
    return types.MappingProxyType({
        "parts": parts,
        "part": part,
        "first_reading": part * n // parts,
        "last_reading": (part + 1) * n // parts - 1,
        "disagreement": float(r["consistency"]),
        "offset": tuple(float(x) for x in r["consistency_offset"]),
        "gain": tuple(float(x) for x in r["consistency_gain"]),
    })


def _missing_words(r: Mapping[str, Any]) -> Optional[str]:
    """The largest empty region in words, or None when every cell holds a reading."""
    if r["coverage_cells_hit"] >= _trical.COVERAGE_CELLS:
        return None
    return gap_words(r)


# ---------------------------------------------------------------------- the result


def _finite_array(value: Any, shape: Tuple[int, ...], name: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=np.float64)
    except (ValueError, TypeError):
        raise ValueError(f"{name} must be numbers of shape {shape}, got {value!r}") from None
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {value!r}")
    return _read_only(a)


def _optional_trace(value: Any, name: str) -> Optional[np.ndarray]:
    if value is None:
        return None
    a = np.array(value, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {a.shape}")
    return _read_only(a)


@dataclass(frozen=True, eq=False, repr=False)
class Calibration:
    """A calibration: ``calibrated = field * matrix @ (raw - offset)``, and how it was found.

    Made by :func:`calibrate` or read by :meth:`load` / :meth:`from_dict`; immutable (its
    arrays are read-only). Attributes:

    sensor, method, canonical
        "mag"/"accel", the solver's name, "symmetric"/"upper_triangular".
    matrix : ndarray (3, 3)
        M, row-major, in 1/``input_unit``: ``matrix @ (raw - offset)`` has unit magnitude.
    offset : ndarray (3,)
        b, in ``input_unit``.
    field : float
        The output magnitude, in ``output_unit``.
    input_unit, output_unit : str
        Unit names (defaults: "input units"; "field" when field == 1, else "output units").
    converged, iterations, stop_reason, final_cost, initial_estimate
        What the solver reports (stop_reason is a name such as "relative_decrease";
        final_cost is on the scaled data; initial_estimate is "identity", "ellipsoid" or
        "sphere").
    metrics : mapping
        samples, magnitude_rms_before, magnitude_rms_after (RMS of |calibrated| / field - 1),
        condition_number, singular_ratio, growth_ratio, direction_spread, residual_kurtosis,
        relative_se, reading_se, misfit_ratio, planar_ratio, motion (README, "The parameters
        file", says what each is).
    scale, center
        The scaling the C core used (input units per unit field; rough offset).
    settings : mapping or None
        The solver settings used, by their C names.
    cost_trace, cost_other_trace : ndarray or None
        The cost per iteration (entry 0: the start) when calibrate(trace=True); the other
        formulation's cost for paper/quartic (None for solvers without one).
    elapsed_s : float or None
        Wall time of the C call in seconds (None for a loaded calibration).
    trical_version : str or None
        The trical that computed it.
    model : str
        The model estimated ("full", "diagonal", "offset"; what "auto" chose).
    verdict : str
        "good", "usable" or "refused" (DESIGN.md, "Judging a calibration").
    reasons : tuple of Reason
        Every reason that applies: code, a message that says what to do, whether it refuses.
    field_magnitude : float or None
        The fitted field: mean semi-axis of the fitted ellipsoid, in ``input_unit``.
    uncertainty_matrix, uncertainty_offset : ndarray or None
        One standard error of each entry of matrix (its units) and of offset (``input_unit``).
    coverage : mapping or None
        fraction, cells, cells_hit, gap_deg, gap_direction, missing (words or None).
    rejected, clipped : int
        Readings given zero weight (0: all were used); readings at an axis' extreme value.
    robust : bool
        True when the robust fit was used (robust=True, or the default and the evidence asked for it).
    before_comparable : bool or None
        True when metrics.magnitude_rms_before says how wrong the raw readings were (their offset at
        most twice the field); False for a raw ADC whose offset is many times the field (|raw| then
        hardly varies as the sensor turns: the verdict does not compare after with before).
    consistency : mapping or None
        What the time-consistency test found (parts, part, first_reading, last_reading,
        disagreement, offset, gain); None when it did not run (too few readings, or no time order).
    input_columns : mapping or None
        The input columns that became x, y and z (``{"columns": [{"axis": "x", "index": 4,
        "name": "x"}, ...], "chosen_by": "names"}``; the parameters file's "input"), when known.
    robust_cut, rail_value
        What the robust solver rejected: |M (raw - b)| - 1 beyond robust_cut (0: not robust), and
        readings at the rails (6 values, axis by axis: lowest, highest; inf: none); see
        :meth:`rejected_mask`. Not written to the parameters file.
    """

    sensor: str
    method: str
    canonical: str
    matrix: np.ndarray
    offset: np.ndarray
    field: float = 1.0
    input_unit: str = DEFAULT_INPUT_UNIT
    output_unit: str = DEFAULT_OUTPUT_UNIT
    converged: bool = True
    iterations: int = 0
    stop_reason: Optional[str] = None
    final_cost: Optional[float] = None
    initial_estimate: Optional[str] = None
    metrics: Optional[Mapping[str, Any]] = None
    scale: Optional[float] = None
    center: Optional[np.ndarray] = None
    settings: Optional[Mapping[str, Any]] = None
    cost_trace: Optional[np.ndarray] = None
    cost_other_trace: Optional[np.ndarray] = None
    elapsed_s: Optional[float] = None
    trical_version: Optional[str] = None
    model: str = "full"
    verdict: Optional[str] = None
    reasons: Tuple[Reason, ...] = ()
    field_magnitude: Optional[float] = None
    uncertainty_matrix: Optional[np.ndarray] = None
    uncertainty_offset: Optional[np.ndarray] = None
    coverage: Optional[Mapping[str, Any]] = None
    rejected: int = 0
    clipped: int = 0
    robust: bool = False
    consistency: Optional[Mapping[str, Any]] = None
    before_comparable: Optional[bool] = None
    robust_cut: float = 0.0
    rail_value: Optional[Tuple[float, ...]] = None
    input_columns: Optional[Mapping[str, Any]] = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        _check_choice(self.sensor, "sensor", SENSORS)
        if not isinstance(self.method, str) or not self.method:
            raise ValueError(f"method must be a non-empty string, got {self.method!r}")
        _check_choice(self.canonical, "canonical", CANONICAL_FORMS)
        set_(self, "matrix", _finite_array(self.matrix, (3, 3), "matrix"))
        set_(self, "offset", _finite_array(self.offset, (3,), "offset"))
        set_(self, "field", _check_field(self.field))
        set_(self, "input_unit", _check_unit(self.input_unit, "input_unit", DEFAULT_INPUT_UNIT))
        set_(self, "output_unit", _check_unit(self.output_unit, "output_unit", DEFAULT_OUTPUT_UNIT))
        if not isinstance(self.converged, (bool, np.bool_)):
            raise ValueError(f"converged must be true or false, got {self.converged!r}")
        set_(self, "converged", bool(self.converged))
        if isinstance(self.iterations, bool) or not isinstance(self.iterations, numbers.Integral) or self.iterations < 0:
            raise ValueError(f"iterations must be an integer >= 0, got {self.iterations!r}")
        set_(self, "iterations", int(self.iterations))
        for name in ("stop_reason", "initial_estimate", "trical_version"):
            v = getattr(self, name)
            if v is not None and not isinstance(v, str):
                raise ValueError(f"{name} must be a string or None, got {v!r}")
        for name in ("final_cost", "scale", "elapsed_s"):
            v = getattr(self, name)
            if v is not None:
                if isinstance(v, bool) or not isinstance(v, numbers.Real):
                    raise ValueError(f"{name} must be a number or None, got {v!r}")
                set_(self, name, float(v))
        if self.center is not None:
            set_(self, "center", _finite_array(self.center, (3,), "center"))
        if self.metrics is None:
            set_(self, "metrics", {})
        if not isinstance(self.metrics, Mapping):
            raise ValueError(f"metrics must be a mapping, got {self.metrics!r}")
        metrics: Dict[str, Any] = {}
        for k, v in self.metrics.items():
            if k in _COUNT_METRICS:
                if v is not None:
                    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
                        raise ValueError(f"metrics.{k} must be an integer >= 0 or null, got {v!r}")
                    v = int(v)
            elif k in _METRIC_KEYS:
                if v is None:
                    v = math.nan
                if isinstance(v, bool) or not isinstance(v, numbers.Real):
                    raise ValueError(f"metrics.{k} must be a number, got {v!r}")
                v = float(v)
            metrics[k] = v
        set_(self, "metrics", types.MappingProxyType(metrics))
        if self.settings is not None:
            if not isinstance(self.settings, Mapping):
                raise ValueError(f"settings must be a mapping or None, got {self.settings!r}")
            set_(self, "settings", types.MappingProxyType(dict(self.settings)))
        _check_choice(self.model, "model", MODELS[:-1])
        if self.verdict is not None:
            _check_choice(self.verdict, "verdict", VERDICTS)
        reasons = tuple(self.reasons)
        for x in reasons:
            if not isinstance(x, Reason) or x.code not in REASONS:
                raise ValueError(f"reasons must be Reason objects with a code of {', '.join(REASONS)}, got {x!r}")
        set_(self, "reasons", reasons)
        if self.field_magnitude is not None:
            if isinstance(self.field_magnitude, bool) or not isinstance(self.field_magnitude, numbers.Real):
                raise ValueError(f"field_magnitude must be a number or None, got {self.field_magnitude!r}")
            set_(self, "field_magnitude", float(self.field_magnitude))
        if self.uncertainty_matrix is not None:
            set_(self, "uncertainty_matrix", _read_only(np.array(self.uncertainty_matrix, dtype=np.float64)))
            if self.uncertainty_matrix.shape != (3, 3):
                raise ValueError(f"uncertainty_matrix must have shape (3, 3), got {self.uncertainty_matrix.shape}")
        if self.uncertainty_offset is not None:
            set_(self, "uncertainty_offset", _read_only(np.array(self.uncertainty_offset, dtype=np.float64)))
            if self.uncertainty_offset.shape != (3,):
                raise ValueError(f"uncertainty_offset must have shape (3,), got {self.uncertainty_offset.shape}")
        if self.coverage is not None:
            if not isinstance(self.coverage, Mapping):
                raise ValueError(f"coverage must be a mapping or None, got {self.coverage!r}")
            set_(self, "coverage", types.MappingProxyType(dict(self.coverage)))
        for name in ("rejected", "clipped"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
            set_(self, name, int(v))
        for name in ("robust", "before_comparable"):
            v = getattr(self, name)
            if v is None and name == "before_comparable":
                continue
            if not isinstance(v, (bool, np.bool_)):
                raise ValueError(f"{name} must be true or false, got {v!r}")
            set_(self, name, bool(v))
        if self.consistency is not None:
            if not isinstance(self.consistency, Mapping):
                raise ValueError(f"consistency must be a mapping or None, got {self.consistency!r}")
            set_(self, "consistency", types.MappingProxyType(dict(self.consistency)))
        set_(self, "input_columns", persistence.check_input_columns(self.input_columns))
        set_(self, "cost_trace", _optional_trace(self.cost_trace, "cost_trace"))
        set_(self, "cost_other_trace", _optional_trace(self.cost_other_trace, "cost_other_trace"))

    @classmethod
    def _from_core(cls, values: Dict[str, Any]) -> "Calibration":
        """calibrate()'s result, from values already in the form __post_init__ gives them
        (read-only float64 arrays, mapping proxies, plain numbers): its checks cost more than
        the C call on a few hundred readings. test_api checks that both ways agree."""
        unknown = values.keys() - _CALIBRATION_DEFAULTS.keys()
        if unknown:
            raise TypeError(f"unknown Calibration fields: {', '.join(sorted(unknown))}")
        self = object.__new__(cls)
        fields = self.__dict__  # a frozen dataclass refuses setattr, not its __dict__
        fields.update(_CALIBRATION_DEFAULTS)
        fields.update(values)
        return self

    def __repr__(self) -> str:
        m = self.metrics
        rms = ""
        if "magnitude_rms_before" in m and "magnitude_rms_after" in m:
            rms = f", magnitude_rms {m['magnitude_rms_before']:.3g} -> {m['magnitude_rms_after']:.3g}"
        return (
            f"Calibration(sensor={self.sensor!r}, method={self.method!r}, model={self.model!r}, "
            f"verdict={self.verdict!r}, converged={self.converged}, iterations={self.iterations}{rms})"
        )

    # ------------------------------------------------------------------ applying

    def apply(self, raw: Any) -> np.ndarray:
        """Calibrated readings ``field * (raw - offset) @ matrix.T``.

        raw: (N, 3) readings in ``input_unit`` (or one reading of shape (3,)); returns a new
        float64 array of the same shape, in ``output_unit``. Refuses other shapes, non-numbers
        and NaN/infinite values with a ValueError, and so readings whose calibrated values are
        beyond float64's range (a matrix or offset no sensor has).
        """
        y = _as_readings(raw, "raw", allow_single=True)
        if y.ndim == 1:
            return self.apply(y[np.newaxis, :])[0]
        # Element by element in trical_apply()'s order (no BLAS): every reading gets the same
        # bits whatever the batch it comes in, and the same bits as the C core.
        with np.errstate(over="ignore", invalid="ignore"):
            d = y - self.offset
            m = self.matrix
            out = np.empty_like(d)
            for i in range(3):
                out[:, i] = m[i, 0] * d[:, 0] + m[i, 1] * d[:, 1] + m[i, 2] * d[:, 2]
            out *= self.field
        finite = np.isfinite(out).all(axis=1)
        if not finite.all():
            row = int(np.flatnonzero(~finite)[0])
            raise ValueError(f"the calibrated value of reading {row} (0-based) is beyond float64's range: "
                             "the calibration's matrix, offset or field is not a sensor's")
        return out

    def rejected_mask(self, raw: Any) -> np.ndarray:
        """A boolean (N,) array: True for the readings of raw the robust solver gave zero weight
        (C: trical_rejected); all False when it was not robust."""
        y = _as_readings(raw, "raw")
        rails = self.rail_value if self.rail_value is not None else (math.inf,) * 6
        mask = _trical.rejected(y, self.matrix.ravel().tolist(), self.offset.tolist(), self.robust_cut, rails)
        return np.frombuffer(mask, dtype=np.uint8).astype(bool)

    # ------------------------------------------- the parameters file, JSON v1 (trical.persistence)

    def to_dict(self) -> Dict[str, Any]:
        """The parameters file's content (DESIGN.md, format version 1) as plain Python values
        (:func:`trical.persistence.to_dict` says which keys)."""
        return persistence.to_dict(self)

    def to_json(self) -> str:
        """The parameters file as text: one key per line, matrix one row per line."""
        return persistence.to_json(self)

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Write the parameters file (JSON, format version 1) to path."""
        persistence.save(self, path)

    @classmethod
    def from_dict(cls, d: Any) -> "Calibration":
        """A Calibration from a parameters file's content (see :meth:`to_dict`).

        Refuses, with a ValueError that says why: a value that is not a JSON object, another
        ``format``, a ``version`` other than 1, a missing key, a value of the wrong type or shape.
        Unknown extra keys are ignored.
        """
        return persistence.from_dict(d, cls)

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "Calibration":
        """Read a parameters file written by :meth:`save` (format version 1).

        Raises OSError when the file cannot be read, ValueError (naming the file) when it is
        not valid JSON, not a trical parameters file, or of another version.
        """
        return persistence.load(path, cls.from_dict)

    # ---------------------------------------------------------------- C header

    def to_c_header(self, prefix: str = "trical_mag") -> str:
        """A C header with ``static const float PREFIX_matrix[3][3]``, ``PREFIX_offset[3]`` and
        ``PREFIX_field``, ready to paste into firmware (see :mod:`trical.export`)."""
        return c_header(self, prefix)

    def save_c_header(self, path: Union[str, "os.PathLike[str]"], prefix: str = "trical_mag") -> None:
        """Write :meth:`to_c_header` to path."""
        persistence.write_text(path, self.to_c_header(prefix))


_CALIBRATION_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Calibration)}
