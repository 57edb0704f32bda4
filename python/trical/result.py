"""The result of a calibration, :class:`Calibration`: ``calibrated = field * matrix @ (raw - offset)``
and how it was found.

Its constructor checks every field (one check per field, ``_CHECKS``); :meth:`Calibration.from_core`
makes one from the C core's result (the binding's dict) for :func:`trical.calibrate`. A parameters
file is read by :mod:`trical.persistence`, which checks the file's JSON (types, shapes, counts,
the verdict against its reasons, naming the keys) and hands the values to the constructor;
a Calibration is written as a parameters file (:mod:`trical.persistence`) or a C header
(:mod:`trical.export`).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import types
from dataclasses import dataclass
from typing import Any, Callable, Dict, Mapping, Optional, Tuple, Union

import numpy as np

from . import _trical, persistence
from .checks import as_readings, check_choice, check_field, check_unit, read_only
from .export import c_header
from .units import DEFAULT_INPUT_UNIT, DEFAULT_OUTPUT_UNIT
from .verdict import DIP_SOURCES, REASONS, VERDICTS, Reason, gap_words, reasons_of

__all__ = ["Calibration", "CANONICAL_FORMS", "COUNT_METRICS", "METRIC_KEYS", "MODELS", "SENSORS"]

#: Sensor names (the C core's trical_sensor).
SENSORS: Tuple[str, ...] = ("accel", "mag")

#: Canonical forms of the matrix (the data cannot see a rotation R M; DESIGN.md).
CANONICAL_FORMS: Tuple[str, ...] = ("symmetric", "upper_triangular")

#: The form of the yaw model's matrix (C: yaw.c, trical_yaw.h): symmetric but for the vertical axis' row,
#: whose departure from symmetry (the tilt between the magnetometer's vertical and the accelerometer's up)
#: a tilting log determines; symmetric where the log hardly tilts.
YAW_CANONICAL = "yaw"

#: The contract model names, in the C core's order (``trical_model_name``): which parameters are
#: estimated; "auto" picks the largest that the data determine (DESIGN.md).
MODELS: Tuple[str, ...] = tuple(_trical.model_name(i) for i in range(_trical.MODEL_COUNT))

#: The metrics a calibration reports (its ``metrics`` mapping; README, "The parameters file").
METRIC_KEYS = (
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

#: The metrics that count readings (integers; the others are reals).
COUNT_METRICS = ("samples", "unique_samples")


# ------------------------------------------------------------- the fields' checks


def _finite_array(value: Any, shape: Tuple[int, ...], name: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=np.float64)
    except (ValueError, TypeError):
        raise ValueError(f"{name} must be numbers of shape {shape}, got {value!r}") from None
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {value!r}")
    return read_only(a)


def _array(shape: Tuple[int, ...]) -> Callable[[Any, str], np.ndarray]:
    """A finite float64 array of that shape, read-only."""
    return lambda value, name: _finite_array(value, shape, name)


def _optional(check: Callable[[Any, str], Any]) -> Callable[[Any, str], Any]:
    """None, or what check makes of the value."""
    return lambda value, name: None if value is None else check(value, name)


def _choice(choices: Tuple[str, ...]) -> Callable[[Any, str], str]:
    return lambda value, name: check_choice(value, name, choices)


def _unit(default: str) -> Callable[[Any, str], str]:
    return lambda value, name: check_unit(value, name, default)


def _name(value: Any, name: str) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{name} must be a non-empty string, got {value!r}")
    return value


def _text(value: Any, name: str) -> Optional[str]:
    if value is not None and not isinstance(value, str):
        raise ValueError(f"{name} must be a string or None, got {value!r}")
    return value


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number or None, got {value!r}")
    return float(value)


def _count(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
    return int(value)


def _flag(value: Any, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be true or false, got {value!r}")
    return bool(value)


def _mapping(value: Any, name: str) -> Mapping[str, Any]:
    """A read-only copy of a mapping."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping or None, got {value!r}")
    return types.MappingProxyType(dict(value))


def _metrics(value: Any, name: str) -> Mapping[str, Any]:
    """The metrics, read-only: counts as int (or None), the other known ones as float (None: NaN)."""
    if value is None:
        value = {}
    if not isinstance(value, Mapping):
        raise ValueError(f"metrics must be a mapping, got {value!r}")
    metrics: Dict[str, Any] = {}
    for k, v in value.items():
        if k in COUNT_METRICS:
            if v is not None:
                if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
                    raise ValueError(f"metrics.{k} must be an integer >= 0 or null, got {v!r}")
                v = int(v)
        elif k in METRIC_KEYS:
            if v is None:
                v = math.nan
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise ValueError(f"metrics.{k} must be a number, got {v!r}")
            v = float(v)
        metrics[k] = v
    return types.MappingProxyType(metrics)


def _reasons(value: Any, name: str) -> Tuple[Reason, ...]:
    reasons = tuple(value)
    for x in reasons:
        if not isinstance(x, Reason) or x.code not in REASONS:
            raise ValueError(f"reasons must be Reason objects with a code of {', '.join(REASONS)}, got {x!r}")
    return reasons


def _standard_errors(shape: Tuple[int, ...]) -> Callable[[Any, str], np.ndarray]:
    """float64 of that shape, read-only; NaN where a standard error could not be computed."""
    def check(value: Any, name: str) -> np.ndarray:
        a = read_only(np.array(value, dtype=np.float64))
        if a.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
        return a
    return check


def _trace(value: Any, name: str) -> np.ndarray:
    a = np.array(value, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {a.shape}")
    return read_only(a)


def _rails(value: Any, name: str) -> Tuple[float, ...]:
    rails = tuple(_number(x, name) for x in value)
    if len(rails) != 6:
        raise ValueError(f"{name} must be 6 numbers (lowest, highest of x, y, z), got {value!r}")
    return rails


def _input_columns(value: Any, name: str) -> Optional[Mapping[str, Any]]:
    return persistence.check_input_columns(value)


#: One check per field, in the fields' order: the value given -> the value kept, or a ValueError.
_CHECKS: Dict[str, Callable[[Any, str], Any]] = {
    "sensor": _choice(SENSORS),
    "method": _name,
    "canonical": _choice(CANONICAL_FORMS + (YAW_CANONICAL,)),
    "matrix": _array((3, 3)),
    "offset": _array((3,)),
    "field": lambda value, name: check_field(value),
    "input_unit": _unit(DEFAULT_INPUT_UNIT),
    "output_unit": _unit(DEFAULT_OUTPUT_UNIT),
    "converged": _flag,
    "iterations": _count,
    "stop_reason": _text,
    "final_cost": _optional(_number),
    "initial_estimate": _text,
    "metrics": _metrics,
    "scale": _optional(_number),
    "center": _optional(_array((3,))),
    "settings": _optional(_mapping),
    "cost_trace": _optional(_trace),
    "cost_other_trace": _optional(_trace),
    "elapsed_s": _optional(_number),
    "trical_version": _text,
    "model": _choice(tuple(m for m in MODELS if m != "auto")),
    "verdict": _optional(_choice(VERDICTS)),
    "reasons": _reasons,
    "field_magnitude": _optional(_number),
    "uncertainty_matrix": _optional(_standard_errors((3, 3))),
    "uncertainty_offset": _optional(_standard_errors((3,))),
    "coverage": _optional(_mapping),
    "rejected": _count,
    "clipped": _count,
    "robust": _flag,
    "consistency": _optional(_mapping),
    "heading": _optional(_mapping),
    "yaw": _optional(_mapping),
    "before_comparable": _optional(_flag),
    "robust_cut": _number,
    "rail_value": _optional(_rails),
    "input_columns": _input_columns,
}


# ------------------------------------------------------------- the C core's result

_INITIAL_ESTIMATES = {
    _trical.INIT_IDENTITY: "identity",
    _trical.INIT_ELLIPSOID: "ellipsoid",
    _trical.INIT_SPHERE: "sphere",
}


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


def _heading(r: Mapping[str, Any]) -> Optional[Mapping[str, Any]]:
    """The expected tilt-compensated heading error (C: heading.c), or None where there is none (an
    accelerometer; a core built without it): rms_deg, worst_deg, calibration_deg, misfit_deg,
    dip_deg (degrees) and dip_source ("assumed": the setting heading_dip_deg; "measured"; "model": the
    Earth's field model's inclination at the place)."""
    source = DIP_SOURCES[r["heading_dip_source"]]
    if source == "none":
        return None
    return types.MappingProxyType({
        "rms_deg": float(r["heading_rms_deg"]),
        "worst_deg": float(r["heading_worst_deg"]),
        "calibration_deg": float(r["heading_calibration_deg"]),
        "misfit_deg": float(r["heading_misfit_deg"]),
        "dip_deg": float(r["heading_dip_deg"]),
        "dip_source": source,
    })


def _yaw(r: Mapping[str, Any]) -> Optional[Mapping[str, Any]]:
    """The yaw model's log (C: yaw.c), or None for the other models: the dip it was fitted with (signed,
    degrees), the largest and the RMS tilt of a reading's up from their mean (degrees), whether those tilts
    calibrated the vertical axis' gain and coupling, the widest range of headings no reading has (degrees)
    and the mean up direction (a unit vector in the magnetometer's axes)."""
    if _trical.model_name(r["model"]) != "yaw":
        return None
    return types.MappingProxyType({
        "dip_deg": float(r["yaw_dip_deg"]),
        "tilt_deg": float(r["yaw_tilt_deg"]),
        "tilt_rms_deg": float(r["yaw_tilt_rms_deg"]),
        "vertical_calibrated": bool(r["yaw_vertical_calibrated"]),
        "arc_gap_deg": float(r["yaw_arc_gap_deg"]),
        "up": tuple(float(x) for x in r["yaw_up"]),
    })


def _missing_words(r: Mapping[str, Any]) -> Optional[str]:
    """The largest empty region in words, or None when every cell holds a reading."""
    if r["coverage_cells_hit"] >= _trical.COVERAGE_CELLS:
        return None
    return gap_words(r)


# ---------------------------------------------------------------------- the result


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
        The model estimated ("full", "diagonal", "offset", "yaw"; what "auto" chose).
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
    heading : mapping or None
        A magnetometer's expected tilt-compensated heading error over attitudes (README, "Heading"):
        rms_deg, worst_deg, calibration_deg (the standard errors' share), misfit_deg (one reading's
        misfit), dip_deg and dip_source ("assumed": settings heading_dip_deg); None for an accelerometer.
    yaw : mapping or None
        The yaw model's log (README, "Vehicles that cannot be tumbled"): dip_deg (signed), tilt_deg,
        tilt_rms_deg, vertical_calibrated, arc_gap_deg, up (the mean up direction); None for the other
        models.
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
    heading: Optional[Mapping[str, Any]] = None
    yaw: Optional[Mapping[str, Any]] = None
    before_comparable: Optional[bool] = None
    robust_cut: float = 0.0
    rail_value: Optional[Tuple[float, ...]] = None
    input_columns: Optional[Mapping[str, Any]] = None

    def __post_init__(self) -> None:
        for name, check in _CHECKS.items():
            object.__setattr__(self, name, check(getattr(self, name), name))

    @classmethod
    def _unchecked(cls, values: Dict[str, Any]) -> "Calibration":
        """A Calibration of values already in the form the checks give them (read-only float64
        arrays, mapping proxies, plain numbers), made without them (:meth:`from_core`)."""
        unknown = values.keys() - _CALIBRATION_DEFAULTS.keys()
        if unknown:
            raise TypeError(f"unknown Calibration fields: {', '.join(sorted(unknown))}")
        self = object.__new__(cls)
        fields = self.__dict__  # a frozen dataclass refuses setattr, not its __dict__
        fields.update(_CALIBRATION_DEFAULTS)
        fields.update(values)
        return self

    @classmethod
    def from_core(cls, r: Dict[str, Any], sensor: str, canonical: str, field: float, input_unit: str, output_unit: str,
                  capacity: int, elapsed: Optional[float], input_columns: Optional[Mapping[str, Any]]) -> "Calibration":
        """The Calibration of the binding's result dict r (``_trical.calibrate``), with what
        :func:`trical.calibrate` checked (sensor, canonical, field, units, input_columns), the trace
        capacity and the wall time. Its values are made in the form the constructor's checks give
        them, so it skips those checks: they would add about 40 % to calibrate() on a few hundred
        readings (test_api checks that both ways agree)."""
        cost_trace = cost_other_trace = None
        if capacity > 0:
            cost_trace = read_only(np.frombuffer(r["trace_cost"], dtype=np.float64).copy())
            other = np.frombuffer(r["trace_cost_other"], dtype=np.float64).copy()
            # Solvers without a second cost (gn, ml) fill it with NaN: say so with None.
            cost_other_trace = None if other.size and np.isnan(other).all() else read_only(other)
        used = dict(r["settings"])
        for name in ("sensor", "method", "canonical"):
            del used[name]
        used["model"] = MODELS[used["model"]]  # the model asked for ("auto"); the result's model is what it chose
        # (10, 3), one copy: matrix, offset, center, uncertainty of matrix, of offset
        rows = read_only(np.array(r["matrix"] + (r["offset"], r["center"]) + r["uncertainty_matrix"]
                                   + (r["uncertainty_offset"],), dtype=np.float64))
        return cls._unchecked({
            "sensor": sensor,
            "method": _trical.method_name(r["method"]),
            "canonical": YAW_CANONICAL if _trical.model_name(r["model"]) == "yaw" else canonical,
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
            "metrics": types.MappingProxyType({k: r[k] for k in METRIC_KEYS}),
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
            "heading": _heading(r),
            "yaw": _yaw(r),
            "before_comparable": bool(r["before_comparable"]),
            "robust_cut": float(r["robust_cut"]),
            "rail_value": tuple(float(x) for x in r["rail_value"]),
            "clipped": int(r["clipped"]),
            "input_columns": input_columns,
        })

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
        y = as_readings(raw, "raw", allow_single=True)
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
        y = as_readings(raw, "raw")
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
if _CHECKS.keys() != _CALIBRATION_DEFAULTS.keys():  # pragma: no cover (a field added without its check)
    raise ImportError(f"Calibration's fields and their checks differ: {_CHECKS.keys() ^ _CALIBRATION_DEFAULTS.keys()}")
