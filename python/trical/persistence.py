"""The parameters file (JSON, format version 1; DESIGN.md, README "The parameters file").

This module works on plain data, beside :class:`trical.Calibration` rather than inside it:
:func:`to_dict` reads a calibration's attributes into the file's content, :func:`fields_from_dict`
checks a file's content and turns it into the keyword arguments of the calibration's
constructor, and :func:`from_dict` / :func:`load` call the constructor they are given with them
(``Calibration.from_dict`` and ``Calibration.load`` pass the class), so that this module never
imports :mod:`trical.result`.
"""

from __future__ import annotations

import json
import math
import os
import types
from typing import TYPE_CHECKING, Any, Callable, Dict, Mapping, Optional, TypeVar, Union

import numpy as np

from . import _trical
from .units import DEFAULT_INPUT_UNIT, DEFAULT_OUTPUT_UNIT
from .verdict import REASONS, Reason

if TYPE_CHECKING:  # pragma: no cover
    from .result import Calibration

__all__ = ["FORMAT", "FORMAT_VERSION", "MAX_FILE_BYTES", "check_input_columns", "fields_from_dict", "from_dict",
           "load", "save", "to_dict", "to_json", "write_text"]

#: The ``format`` value of a parameters file, and the only version this trical reads and writes.
FORMAT = "trical-calibration"
FORMAT_VERSION = 1

_T = TypeVar("_T")
_Path = Union[str, "os.PathLike[str]"]


# --------------------------------------------------------------------------- writing


def to_dict(cal: "Calibration") -> Dict[str, Any]:
    """The parameters file's content (DESIGN.md, format version 1) as plain Python values.

    Keys: format, version, sensor, method, canonical, matrix (row-major), offset, field,
    converged, iterations, metrics; and extras whose meaning never changes: input_unit,
    output_unit, input (the input columns that became x, y, z), model, verdict, reasons, coverage,
    uncertainty, field_magnitude, rejected, clipped, robust, consistency, heading, before_comparable,
    stop_reason, solver (initial_estimate, final_cost, prescale_scale,
    prescale_center: the scaling used while solving, not the calibration), settings,
    trical_version (those that are known). Every key is documented in the README.
    Non-finite numbers are written as null.
    """

    def num(x: float) -> Optional[float]:
        x = float(x)
        return x if math.isfinite(x) else None

    # The three metrics DESIGN.md lists are always written (null when unknown).
    metrics: Dict[str, Any] = {"samples": None, "magnitude_rms_before": None, "magnitude_rms_after": None}
    for k, v in cal.metrics.items():
        metrics[k] = num(v) if isinstance(v, float) else v
    d: Dict[str, Any] = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "sensor": cal.sensor,
        "method": cal.method,
        "canonical": cal.canonical,
        "matrix": [[float(x) for x in row] for row in cal.matrix],
        "offset": [float(x) for x in cal.offset],
        "field": float(cal.field),
        "converged": bool(cal.converged),
        "iterations": int(cal.iterations),
        "metrics": metrics,
        "input_unit": cal.input_unit,
        "output_unit": cal.output_unit,
    }
    if cal.input_columns is not None:
        d["input"] = {"columns": [dict(c) for c in cal.input_columns["columns"]],
                      "chosen_by": cal.input_columns["chosen_by"]}
        if cal.input_columns.get("log") is not None:
            d["input"]["log"] = dict(cal.input_columns["log"])
    d["model"] = cal.model
    if cal.verdict is not None:
        d["verdict"] = cal.verdict
    d["reasons"] = [x.to_dict() for x in cal.reasons]
    if cal.coverage is not None:
        cov = dict(cal.coverage)
        cov["gap_direction"] = [float(x) for x in cov["gap_direction"]]
        d["coverage"] = cov
    if cal.uncertainty_matrix is not None and cal.uncertainty_offset is not None:
        d["uncertainty"] = {"matrix": [[num(x) for x in row] for row in cal.uncertainty_matrix],
                            "offset": [num(x) for x in cal.uncertainty_offset]}
    if cal.field_magnitude is not None:
        d["field_magnitude"] = num(cal.field_magnitude)
    d["rejected"] = cal.rejected
    d["clipped"] = cal.clipped
    d["robust"] = cal.robust
    if cal.before_comparable is not None:
        d["before_comparable"] = cal.before_comparable
    if cal.consistency is not None:
        cons = dict(cal.consistency)
        cons["offset"] = [num(x) for x in cons["offset"]]
        cons["gain"] = [num(x) for x in cons["gain"]]
        d["consistency"] = cons
    if cal.heading is not None:
        d["heading"] = {k: num(v) if isinstance(v, float) else v for k, v in cal.heading.items()}
    if cal.yaw is not None:
        d["yaw"] = {"dip_deg": num(cal.yaw["dip_deg"]), "tilt_deg": num(cal.yaw["tilt_deg"]),
                    "tilt_rms_deg": num(cal.yaw["tilt_rms_deg"]), "vertical_calibrated": cal.yaw["vertical_calibrated"],
                    "arc_gap_deg": num(cal.yaw["arc_gap_deg"]), "up": [num(x) for x in cal.yaw["up"]]}
    if cal.stop_reason is not None:
        d["stop_reason"] = cal.stop_reason
    solver: Dict[str, Any] = {}
    if cal.initial_estimate is not None:
        solver["initial_estimate"] = cal.initial_estimate
    if cal.final_cost is not None:
        solver["final_cost"] = num(cal.final_cost)
    if cal.scale is not None:
        solver["prescale_scale"] = num(cal.scale)
    if cal.center is not None:
        solver["prescale_center"] = [float(x) for x in cal.center]
    if solver:
        d["solver"] = solver
    if cal.settings is not None:
        d["settings"] = dict(cal.settings)
    if cal.trical_version is not None:
        d["trical_version"] = cal.trical_version
    return d


def to_json(cal: "Calibration") -> str:
    """The parameters file as text: one key per line, matrix one row per line."""
    d = to_dict(cal)
    lines = []
    for key, value in d.items():
        if key == "matrix":
            rows = ",\n".join("    " + json.dumps(row, allow_nan=False) for row in value)
            lines.append(f'  "matrix": [\n{rows}\n  ]')
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value, allow_nan=False)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def write_text(path: _Path, text: str) -> None:
    """Write text to path (UTF-8), replacing what it held."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def save(cal: "Calibration", path: _Path) -> None:
    """Write the parameters file (JSON, format version 1) of cal to path."""
    write_text(path, to_json(cal))


# --------------------------------------------------------------------------- reading


def fields_from_dict(d: Any) -> Dict[str, Any]:
    """The constructor arguments of the calibration in a parameters file's content (see
    :func:`to_dict`), the content checked as a whole.

    Refuses, with a ValueError that says why: a value that is not a JSON object, another
    ``format``, a ``version`` other than 1, a missing key, a value of the wrong type or shape, a
    number that is not finite or beyond a float's range, a negative standard error or count, a
    count above the readings, a verdict its reasons contradict (good beside a reason, usable
    beside a refusing one, refused beside none), a matrix that is singular or a reflection
    (a calibration's has a positive determinant). Unknown extra keys are ignored; the
    constructor checks the names (sensor, canonical, model, verdict, units).
    """
    if not isinstance(d, Mapping):
        raise ValueError(f"not a trical parameters file: expected a JSON object, got {type(d).__name__}")
    fmt = d.get("format")
    if fmt != FORMAT:
        raise ValueError(f"not a trical parameters file: 'format' is {_short(fmt)}, expected {FORMAT!r}")
    version = d.get("version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise ValueError(f"parameters file has no valid 'version' (got {_short(version)}); expected {FORMAT_VERSION}")
    if version != FORMAT_VERSION:
        raise ValueError(
            f"parameters file version {_short(version)} is not supported: this trical ({_trical.VERSION}) reads "
            f"version {FORMAT_VERSION} only; use the trical that wrote the file, or a newer one"
        )
    required = ("sensor", "method", "canonical", "matrix", "offset", "field", "converged", "iterations", "metrics")
    missing = [k for k in required if k not in d]
    if missing:
        raise ValueError(f"parameters file lacks required key(s): {', '.join(missing)}")
    metrics = _metrics(d["metrics"])
    samples = metrics["samples"]
    matrix = _matrix(d["matrix"], "matrix")
    _check_calibration_matrix(matrix)
    solver = d.get("solver", {})
    if not isinstance(solver, Mapping):
        raise ValueError(f"parameters file: 'solver' must be an object, got {_short(solver)}")
    center = solver.get("prescale_center")
    uncertainty = d.get("uncertainty")
    se_matrix = se_offset = None
    if uncertainty is not None:  # null entries (a standard error that could not be computed) are NaN
        if not isinstance(uncertainty, Mapping) or "matrix" not in uncertainty or "offset" not in uncertainty:
            raise ValueError("parameters file: 'uncertainty' must be an object with 'matrix' and 'offset'")
        se_matrix = _matrix(uncertainty["matrix"], "uncertainty.matrix", null=True, minimum=0.0)
        se_offset = _vector(uncertainty["offset"], "uncertainty.offset", null=True, minimum=0.0)
    reasons = _reasons(d.get("reasons", []))
    verdict = d.get("verdict")
    _check_verdict(verdict, reasons)
    settings = d.get("settings")
    if settings is not None:
        if not isinstance(settings, Mapping):
            raise ValueError(f"parameters file: 'settings' must be an object, got {_short(settings)}")
        for k, v in settings.items():
            _plain(v, f"settings.{k}")
    return {
        "sensor": d["sensor"],
        "method": d["method"],
        "canonical": d["canonical"],
        "matrix": matrix,
        "offset": _vector(d["offset"], "offset"),
        "field": _number(d["field"], "field", positive=True),
        "input_unit": _text(d.get("input_unit", DEFAULT_INPUT_UNIT), "input_unit"),
        "output_unit": _text(d.get("output_unit", DEFAULT_OUTPUT_UNIT), "output_unit"),
        "converged": d["converged"],
        "iterations": d["iterations"],
        "stop_reason": _text(d.get("stop_reason"), "stop_reason", null=True),
        "final_cost": _number(solver.get("final_cost"), "solver.final_cost", null=True),
        "initial_estimate": _text(solver.get("initial_estimate"), "solver.initial_estimate", null=True),
        "metrics": metrics,
        "scale": _number(solver.get("prescale_scale"), "solver.prescale_scale", null=True, positive=True),
        "center": None if center is None else _vector(center, "solver.prescale_center"),
        "settings": settings,
        "trical_version": _text(d.get("trical_version"), "trical_version", null=True),
        "model": d.get("model", "full"),
        "verdict": verdict,
        "reasons": reasons,
        "field_magnitude": _number(d.get("field_magnitude"), "field_magnitude", null=True, positive=True),
        "uncertainty_matrix": se_matrix,
        "uncertainty_offset": se_offset,
        "coverage": _coverage(d.get("coverage")),
        "rejected": _count(d.get("rejected", 0), "rejected", samples),
        "clipped": _count(d.get("clipped", 0), "clipped", samples),
        "robust": _flag(d.get("robust", False), "robust"),
        "before_comparable": None if d.get("before_comparable") is None else _flag(d["before_comparable"], "before_comparable"),
        "consistency": _consistency(d.get("consistency"), samples),
        "heading": _heading(d.get("heading")),
        "yaw": _yaw(d.get("yaw"), d.get("model", "full")),
        "input_columns": check_input_columns(d.get("input")),
    }


def check_input_columns(value: Any) -> Optional[Mapping[str, Any]]:
    """The input columns of a calibration (key "input") checked, read-only: {"columns": three
    {"axis", "index", "name"} for x, y, z in that order (index an integer >= 0, each once; name a
    string, or null without a header), "chosen_by": a string}; None for None. ValueError
    otherwise."""
    if value is None:
        return None
    columns = value.get("columns") if isinstance(value, Mapping) else None
    if not (isinstance(columns, (list, tuple)) and len(columns) == 3 and isinstance(value.get("chosen_by"), str)):
        raise ValueError(f"'input' must be an object with 'columns' (3 objects) and 'chosen_by' (a string), got {value!r}")
    out = []
    for axis, c in zip("xyz", columns):
        index = c.get("index") if isinstance(c, Mapping) else None
        name = c.get("name") if isinstance(c, Mapping) else None
        if (not isinstance(c, Mapping) or c.get("axis") != axis or isinstance(index, bool) or not isinstance(index, int)
                or index < 0 or not (name is None or isinstance(name, str))):
            raise ValueError(f"'input' column {axis} must be {{\"axis\": \"{axis}\", \"index\": an integer >= 0, "
                             f"\"name\": a string or null}}, got {c!r}")
        out.append(types.MappingProxyType({"axis": axis, "index": index, "name": name}))
    if len({c["index"] for c in out}) != 3:
        raise ValueError(f"'input' names the same column twice: {[c['index'] for c in out]}")
    checked: Dict[str, Any] = {"columns": tuple(out), "chosen_by": value["chosen_by"]}
    log = value.get("log")
    if log is not None:  # the flight log the readings came from (trical.flightlog)
        if not (isinstance(log, Mapping) and all(isinstance(k, str) and (v is None or isinstance(v, (str, int, float)))
                                                 for k, v in log.items())):
            raise ValueError(f"'input' 'log' must be an object of names to strings or numbers, got {log!r}")
        checked["log"] = types.MappingProxyType(dict(log))
    return types.MappingProxyType(checked)


def from_dict(d: Any, make: Callable[..., _T]) -> _T:
    """``make(**fields_from_dict(d))``: the calibration of a parameters file's content, made by
    make (the Calibration class); a ValueError of make's checks is prefixed "parameters file: "."""
    fields = fields_from_dict(d)
    try:
        return make(**fields)
    except ValueError as e:
        raise ValueError(f"parameters file: {e}") from None


def load(path: _Path, from_content: Callable[[Any], _T]) -> _T:
    """``from_content(content)`` of the parameters file at path (format version 1), written by
    :func:`save`; from_content is ``Calibration.from_dict``.

    Raises OSError when the file cannot be read, ValueError (naming the file) when it is
    larger than MAX_FILE_BYTES (/dev/zero, a recording given by mistake: at most that much is
    read), not UTF-8, not strict JSON (NaN and Infinity are not JSON), not a trical parameters
    file, of another version, or its content does not hold together (:func:`fields_from_dict`).
    """
    name = os.fspath(path)
    with open(path, "rb") as f:
        raw = f.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise ValueError(f"{name}: not a trical parameters file (more than {MAX_FILE_BYTES >> 10} KiB; "
                         "one is a few KiB of JSON)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{name}: not a trical parameters file (not UTF-8 text: byte {e.start})") from None
    try:
        d = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as e:
        raise ValueError(f"{name}: not a trical parameters file (invalid JSON: {e})") from None
    except RecursionError:
        raise ValueError(f"{name}: not a trical parameters file (JSON nested too deep)") from None
    except ValueError as e:  # NaN, Infinity; an integer of more than 4300 digits
        raise ValueError(f"{name}: not a trical parameters file ({e})") from None
    try:
        return from_content(d)
    except RecursionError:
        raise ValueError(f"{name}: not a trical parameters file (JSON nested too deep)") from None
    except ValueError as e:
        raise ValueError(f"{name}: {e}") from None


#: The largest parameters file read (a few KiB is usual).
MAX_FILE_BYTES = 1 << 20


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def _short(x: Any) -> str:
    """repr(x), at most 60 characters (a 400-digit number, a long list), on one line."""
    text = " ".join(repr(x).split())
    return text if len(text) <= 60 else text[:57] + "..."


def _is_json_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _number(x: Any, name: str, *, null: bool = False, positive: bool = False,
            minimum: Optional[float] = None, maximum: Optional[float] = None) -> float:
    """x as a finite float (null: None gives NaN), or a ValueError naming the key."""
    if x is None and null:
        return math.nan
    if not _is_json_number(x):
        raise ValueError(f"parameters file: {name!r} must be a number{' or null' if null else ''}, got {_short(x)}")
    try:
        f = float(x)
    except OverflowError:  # an integer such as 10^400
        raise ValueError(f"parameters file: {name!r} is too large for a number ({_short(x)})") from None
    if not math.isfinite(f):
        raise ValueError(f"parameters file: {name!r} must be finite, got {_short(x)}")
    if positive and not f > 0:
        raise ValueError(f"parameters file: {name!r} must be positive, got {_short(x)}")
    if (minimum is not None and f < minimum) or (maximum is not None and f > maximum):
        raise ValueError(f"parameters file: {name!r} must be in [{minimum}, {maximum}], got {_short(x)}"
                         if maximum is not None else f"parameters file: {name!r} must be at least {minimum}, "
                         f"got {_short(x)}")
    return f


#: A count no recording reaches (the C core's size_t on a 64-bit machine holds up to 2^64 - 1).
_MAX_COUNT = 2**63


def _count(x: Any, name: str, samples: Optional[int] = None, *, null: bool = False) -> Optional[int]:
    """x as an integer >= 0 (and at most samples, the readings, when known), or a ValueError."""
    if x is None and null:
        return None
    if isinstance(x, bool) or not isinstance(x, int) or x < 0:
        raise ValueError(f"parameters file: {name!r} must be an integer >= 0{' or null' if null else ''}, "
                         f"got {_short(x)}")
    if samples is not None and x > samples:
        raise ValueError(f"parameters file: {name!r} is {x}, more than the {samples} readings")
    if x > _MAX_COUNT:
        raise ValueError(f"parameters file: {name!r} is {_short(x)}, beyond any count of readings (2^63)")
    return x


def _flag(x: Any, name: str) -> bool:
    if not isinstance(x, bool):  # "no" would read as true
        raise ValueError(f"parameters file: {name!r} must be true or false, got {_short(x)}")
    return x


def _text(x: Any, name: str, *, null: bool = False) -> Optional[str]:
    if x is None and null:
        return None
    if not isinstance(x, str):
        raise ValueError(f"parameters file: {name!r} must be a string{' or null' if null else ''}, got {_short(x)}")
    return x


def _entries_ok(v: Any, null: bool) -> bool:
    return isinstance(v, list) and len(v) == 3 and all(_is_json_number(x) or (null and x is None) for x in v)


def _vector(v: Any, name: str, *, null: bool = False, **limits: Any) -> list:
    if not _entries_ok(v, null):
        raise ValueError(f"parameters file: {name!r} must be a list of 3 numbers, got {_short(v)}")
    return [_number(x, f"{name}[{i}]", null=null, **limits) for i, x in enumerate(v)]


def _matrix(m: Any, name: str, *, null: bool = False, **limits: Any) -> list:
    if not (isinstance(m, list) and len(m) == 3 and all(_entries_ok(row, null) for row in m)):
        raise ValueError(f"parameters file: {name!r} must be 3 rows of 3 numbers (row-major), got {_short(m)}")
    return [[_number(x, f"{name}[{i}][{j}]", null=null, **limits) for j, x in enumerate(row)]
            for i, row in enumerate(m)]


def _plain(v: Any, name: str) -> None:
    """v a JSON value whose numbers are finite floats' (settings, unknown metrics), or a ValueError."""
    if isinstance(v, (str, bool)) or v is None:
        return
    if _is_json_number(v):
        _number(v, name)
    elif isinstance(v, list):
        for i, x in enumerate(v):
            _plain(x, f"{name}[{i}]")
    elif isinstance(v, Mapping):
        for k, x in v.items():
            _plain(x, f"{name}.{k}")
    else:
        raise ValueError(f"parameters file: {name!r} is not a JSON value, got {_short(v)}")


def _check_calibration_matrix(m: list) -> None:
    """A ValueError when M is singular (sigma_min / sigma_max below 1e-12: applying it writes zeros
    or inf, and no sensor has an axis 10^12 times less sensitive than another) or a reflection
    (trical's M, symmetric positive definite or upper triangular with a positive diagonal, has a
    positive determinant)."""
    a = np.array(m, dtype=np.float64)
    a = a / np.abs(a).max() if np.abs(a).max() > 0 else a  # the determinant of M itself under- or overflows
    sv = np.linalg.svd(a, compute_uv=False)
    if not sv[-1] > 1e-12 * sv[0]:
        raise ValueError(f"parameters file: 'matrix' is singular (singular values relative to the largest "
                         f"{', '.join('%.3g' % x for x in sv / max(sv[0], 1e-300))}): not a calibration")
    if not np.linalg.det(a) > 0:
        raise ValueError("parameters file: 'matrix' is a reflection (negative determinant): a calibration's "
                         "M has a positive determinant")


_METRIC_COUNTS = ("samples", "unique_samples")


def _metrics(m: Any) -> Dict[str, Any]:
    if not isinstance(m, Mapping):
        raise ValueError(f"parameters file: 'metrics' must be an object, got {_short(m)}")
    lacking = [k for k in ("samples", "magnitude_rms_before", "magnitude_rms_after") if k not in m]
    if lacking:
        raise ValueError(f"parameters file: 'metrics' lacks {', '.join(lacking)}")
    out: Dict[str, Any] = {}
    samples = _count(m["samples"], "metrics.samples", null=True)
    for k, v in m.items():
        name = f"metrics.{k}"
        if k in _METRIC_COUNTS:
            out[k] = _count(v, name, samples, null=True)
        elif _is_json_number(v) or v is None:
            out[k] = _number(v, name, null=True)
        else:
            _plain(v, name)
            out[k] = v
    return out


_COVERAGE_KEYS = ("fraction", "cells", "cells_hit", "gap_deg", "gap_direction", "missing")


def _coverage(c: Any) -> Optional[Dict[str, Any]]:
    """The coverage as trical.calibrate gives it (the direction a tuple), checked."""
    if c is None:
        return None
    if not (isinstance(c, Mapping) and all(k in c for k in _COVERAGE_KEYS)):
        raise ValueError(f"parameters file: 'coverage' must be an object with {', '.join(_COVERAGE_KEYS)}")
    cells = _count(c["cells"], "coverage.cells")
    return {**c,
            "fraction": _number(c["fraction"], "coverage.fraction", minimum=0.0, maximum=1.0),
            "cells": cells,
            "cells_hit": _count(c["cells_hit"], "coverage.cells_hit", cells),
            "gap_deg": _number(c["gap_deg"], "coverage.gap_deg", minimum=0.0, maximum=180.0),
            "gap_direction": tuple(_vector(c["gap_direction"], "coverage.gap_direction")),
            "missing": _text(c["missing"], "coverage.missing", null=True)}


def _reasons(reasons: Any) -> tuple:
    if not isinstance(reasons, list) or not all(
            isinstance(x, Mapping) and isinstance(x.get("code"), str) and isinstance(x.get("message"), str)
            for x in reasons):
        raise ValueError("parameters file: 'reasons' must be a list of {\"code\", \"message\"} objects")
    out = []
    for i, x in enumerate(reasons):
        if x["code"] not in REASONS:
            raise ValueError(f"parameters file: reasons[{i}] has the code {_short(x['code'])}, not one of "
                             f"{', '.join(REASONS)}")
        out.append(Reason(x["code"], x["message"], _flag(x.get("refuses", False), f"reasons[{i}].refuses")))
    return tuple(out)


def _check_verdict(verdict: Any, reasons: tuple) -> None:
    """A ValueError when the verdict and its reasons disagree: good has none, usable has some and
    none refuses, refused has a refusing one (a file without a verdict has no reasons)."""
    refusing = [x.code for x in reasons if x.refuses]
    if verdict == "good" or verdict is None:
        wrong = f"{', '.join(x.code for x in reasons)} given" if reasons else ""
    elif verdict == "usable":
        wrong = f"{', '.join(refusing)} refusing" if refusing else ("" if reasons else "no reason given")
    elif verdict == "refused":
        wrong = "" if refusing else "no reason refusing"
    else:
        return  # not a verdict: the constructor names the choices
    if wrong:
        raise ValueError(f"parameters file: the verdict ({verdict or 'absent'}) and its reasons disagree ({wrong}); "
                         "trical writes good with no reason, usable with reasons none of which refuses, refused "
                         "with a refusing one")


def _consistency(c: Any, samples: Optional[int]) -> Optional[Dict[str, Any]]:
    """What the time-consistency test found (the keys of calibrate()'s consistency), checked."""
    if c is None:
        return None
    keys = ("parts", "part", "first_reading", "last_reading", "disagreement", "offset", "gain")
    if not (isinstance(c, Mapping) and all(k in c for k in keys)):
        raise ValueError(f"parameters file: 'consistency' must be null or an object with {', '.join(keys)}")
    parts = _count(c["parts"], "consistency.parts")
    part = _count(c["part"], "consistency.part")
    first = _count(c["first_reading"], "consistency.first_reading", samples)
    last = _count(c["last_reading"], "consistency.last_reading", samples)
    if not (parts >= 1 and part < parts and first <= last):  # type: ignore[operator]
        raise ValueError(f"parameters file: 'consistency' has part {part} of {parts}, readings {first} to {last}")
    return {**c, "parts": parts, "part": part, "first_reading": first, "last_reading": last,
            "disagreement": _number(c["disagreement"], "consistency.disagreement", minimum=0.0),
            "offset": tuple(_vector(c["offset"], "consistency.offset", null=True)),
            "gain": tuple(_vector(c["gain"], "consistency.gain", null=True))}


_YAW_KEYS = ("dip_deg", "tilt_deg", "tilt_rms_deg", "vertical_calibrated", "arc_gap_deg", "up")


def _yaw(y: Any, model: Any) -> Optional[Dict[str, Any]]:
    """The yaw model's log (calibrate()'s yaw: dip_deg, tilt_deg, tilt_rms_deg, vertical_calibrated,
    arc_gap_deg, up), checked: present exactly when the model is "yaw"."""
    if y is None and model != "yaw":
        return None
    if not (isinstance(y, Mapping) and all(k in y for k in _YAW_KEYS)) or model != "yaw":
        raise ValueError(f"parameters file: 'yaw' must be an object with {', '.join(_YAW_KEYS)} where the model is "
                         "\"yaw\", and absent otherwise")
    return {"dip_deg": _number(y["dip_deg"], "yaw.dip_deg", minimum=-90.0, maximum=90.0),
            "tilt_deg": _number(y["tilt_deg"], "yaw.tilt_deg", minimum=0.0, maximum=180.0),
            "tilt_rms_deg": _number(y["tilt_rms_deg"], "yaw.tilt_rms_deg", minimum=0.0, maximum=180.0),
            "vertical_calibrated": _flag(y["vertical_calibrated"], "yaw.vertical_calibrated"),
            "arc_gap_deg": _number(y["arc_gap_deg"], "yaw.arc_gap_deg", minimum=0.0, maximum=360.0),
            "up": tuple(_vector(y["up"], "yaw.up"))}


_HEADING_KEYS = ("rms_deg", "worst_deg", "calibration_deg", "misfit_deg", "dip_deg", "dip_source")


def _heading(h: Any) -> Optional[Dict[str, Any]]:
    """The expected heading error (the keys of calibrate()'s heading), checked."""
    if h is None:
        return None
    if not (isinstance(h, Mapping) and all(k in h for k in _HEADING_KEYS)):
        raise ValueError(f"parameters file: 'heading' must be null or an object with {', '.join(_HEADING_KEYS)}")
    if h["dip_source"] not in ("assumed", "measured", "model"):
        raise ValueError(f"parameters file: 'heading.dip_source' must be \"assumed\", \"measured\" or \"model\", got "
                         f"{_short(h['dip_source'])}")
    out = {**h, "dip_deg": _number(h["dip_deg"], "heading.dip_deg", minimum=0.0, maximum=90.0)}
    for k in ("rms_deg", "worst_deg", "calibration_deg", "misfit_deg"):
        out[k] = _number(h[k], f"heading.{k}", null=True, minimum=0.0)
    return out
