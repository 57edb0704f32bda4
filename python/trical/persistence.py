"""The parameters file (JSON, format version 1; DESIGN.md, README "The parameters file").

This module works on plain data, beside :class:`trical.Calibration` rather than inside it:
:func:`to_dict` reads a calibration's attributes into the file's content, :func:`fields_from_dict`
checks a file's content and turns it into the keyword arguments of the calibration's
constructor, and :func:`from_dict` / :func:`load` call the constructor they are given with them
(``Calibration.from_dict`` and ``Calibration.load`` pass the class), so that this module never
imports :mod:`trical.calibration`.
"""

from __future__ import annotations

import json
import math
import os
import types
from typing import TYPE_CHECKING, Any, Callable, Dict, Mapping, Optional, TypeVar, Union

from . import _trical
from .units import DEFAULT_INPUT_UNIT, DEFAULT_OUTPUT_UNIT
from .verdict import Reason

if TYPE_CHECKING:  # pragma: no cover
    from .calibration import Calibration

__all__ = ["FORMAT", "FORMAT_VERSION", "check_input_columns", "fields_from_dict", "from_dict", "load", "save",
           "to_dict", "to_json", "write_text"]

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
    uncertainty, field_magnitude, rejected, clipped, robust, consistency, before_comparable,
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
    :func:`to_dict`); the constructor checks their values.

    Refuses, with a ValueError that says why: a value that is not a JSON object, another
    ``format``, a ``version`` other than 1, a missing key, a value of the wrong type or shape.
    Unknown extra keys are ignored.
    """
    if not isinstance(d, Mapping):
        raise ValueError(f"not a trical parameters file: expected a JSON object, got {type(d).__name__}")
    fmt = d.get("format")
    if fmt != FORMAT:
        raise ValueError(f"not a trical parameters file: 'format' is {fmt!r}, expected {FORMAT!r}")
    version = d.get("version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise ValueError(f"parameters file has no valid 'version' (got {version!r}); expected {FORMAT_VERSION}")
    if version != FORMAT_VERSION:
        raise ValueError(
            f"parameters file version {version} is not supported: this trical ({_trical.VERSION}) reads "
            f"version {FORMAT_VERSION} only; use the trical that wrote the file, or a newer one"
        )
    required = ("sensor", "method", "canonical", "matrix", "offset", "field", "converged", "iterations", "metrics")
    missing = [k for k in required if k not in d]
    if missing:
        raise ValueError(f"parameters file lacks required key(s): {', '.join(missing)}")
    metrics = d["metrics"]
    if not isinstance(metrics, Mapping):
        raise ValueError(f"parameters file: 'metrics' must be an object, got {metrics!r}")
    lacking = [k for k in ("samples", "magnitude_rms_before", "magnitude_rms_after") if k not in metrics]
    if lacking:
        raise ValueError(f"parameters file: 'metrics' lacks {', '.join(lacking)}")
    _check_json_matrix(d["matrix"])
    _check_json_vector(d["offset"], "offset")
    solver = d.get("solver", {})
    if not isinstance(solver, Mapping):
        raise ValueError(f"parameters file: 'solver' must be an object, got {solver!r}")
    center = solver.get("prescale_center")
    if center is not None:
        _check_json_vector(center, "solver.prescale_center")
    uncertainty = d.get("uncertainty")
    se_matrix = se_offset = None
    if uncertainty is not None:  # null entries (a standard error that could not be computed) are NaN
        if not isinstance(uncertainty, Mapping) or "matrix" not in uncertainty or "offset" not in uncertainty:
            raise ValueError("parameters file: 'uncertainty' must be an object with 'matrix' and 'offset'")
        se_matrix = _nulls_as_nan(uncertainty["matrix"], 2)
        se_offset = _nulls_as_nan(uncertainty["offset"], 1)
        _check_json_matrix(se_matrix, "uncertainty.matrix")
        _check_json_vector(se_offset, "uncertainty.offset")
    coverage = d.get("coverage")
    coverage_keys = ("fraction", "cells", "cells_hit", "gap_deg", "gap_direction", "missing")
    if coverage is not None and not (isinstance(coverage, Mapping) and all(k in coverage for k in coverage_keys)):
        raise ValueError(f"parameters file: 'coverage' must be an object with {', '.join(coverage_keys)}")
    if coverage is not None:  # as trical.calibrate gives it: the direction a tuple
        coverage = {**coverage, "gap_direction": tuple(float(x) for x in coverage["gap_direction"])}
    reasons = d.get("reasons", [])
    if not isinstance(reasons, list) or not all(
            isinstance(x, Mapping) and isinstance(x.get("code"), str) and isinstance(x.get("message"), str)
            for x in reasons):
        raise ValueError("parameters file: 'reasons' must be a list of {\"code\", \"message\"} objects")
    return {
        "sensor": d["sensor"],
        "method": d["method"],
        "canonical": d["canonical"],
        "matrix": d["matrix"],
        "offset": d["offset"],
        "field": d["field"],
        "input_unit": d.get("input_unit", DEFAULT_INPUT_UNIT),
        "output_unit": d.get("output_unit", DEFAULT_OUTPUT_UNIT),
        "converged": d["converged"],
        "iterations": d["iterations"],
        "stop_reason": d.get("stop_reason"),
        "final_cost": _nan_if_none(solver.get("final_cost")),
        "initial_estimate": solver.get("initial_estimate"),
        "metrics": metrics,
        "scale": _nan_if_none(solver.get("prescale_scale")),
        "center": center,
        "settings": d.get("settings"),
        "trical_version": d.get("trical_version"),
        "model": d.get("model", "full"),
        "verdict": d.get("verdict"),
        "reasons": tuple(Reason(x["code"], x["message"], bool(x.get("refuses", False))) for x in reasons),
        "field_magnitude": _nan_if_none(d.get("field_magnitude")),
        "uncertainty_matrix": se_matrix,
        "uncertainty_offset": se_offset,
        "coverage": coverage,
        "rejected": d.get("rejected", 0),
        "clipped": d.get("clipped", 0),
        "robust": d.get("robust", False),
        "before_comparable": d.get("before_comparable"),
        "consistency": d.get("consistency"),
        "input_columns": d.get("input"),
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
    not valid JSON, not a trical parameters file, or of another version.
    """
    with open(path, "r", encoding="utf-8") as f:
        text = f.read()
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{os.fspath(path)}: not a trical parameters file (invalid JSON: {e})") from None
    except RecursionError:
        raise ValueError(f"{os.fspath(path)}: not a trical parameters file (JSON nested too deep)") from None
    try:
        return from_content(d)
    except (OverflowError, RecursionError) as e:  # an integer such as 10^400 where a number is read
        raise ValueError(f"{os.fspath(path)}: not a trical parameters file ({e})") from None
    except ValueError as e:
        raise ValueError(f"{os.fspath(path)}: {e}") from None


def _nan_if_none(x: Any) -> Any:
    return math.nan if x is None else x


def _nulls_as_nan(v: Any, depth: int) -> Any:
    """A JSON list (of lists, depth 2) with null entries as NaN; anything else as it is."""
    if not isinstance(v, list):
        return v
    return [_nulls_as_nan(x, depth - 1) if depth > 1 else _nan_if_none(x) for x in v]


def _is_json_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _check_json_vector(v: Any, name: str) -> None:
    if not (isinstance(v, list) and len(v) == 3 and all(_is_json_number(x) for x in v)):
        raise ValueError(f"parameters file: {name!r} must be a list of 3 numbers, got {v!r}")


def _check_json_matrix(m: Any, name: str = "matrix") -> None:
    ok = isinstance(m, list) and len(m) == 3 and all(
        isinstance(row, list) and len(row) == 3 and all(_is_json_number(x) for x in row) for row in m
    )
    if not ok:
        raise ValueError(f"parameters file: {name!r} must be 3 rows of 3 numbers (row-major), got {m!r}")
