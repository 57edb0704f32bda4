"""Argument checks shared by the API (calibrate, Calibration, detect_static, StreamCalibrator):
each returns the value in the form the C core takes, or raises a ValueError (an InputError for
NaN or infinite readings) that says what was wrong."""

from __future__ import annotations

import math
import numbers
from typing import Any, Tuple

import numpy as np

from .errors import InputError

__all__ = ["as_readings", "check_finite_rows", "check_choice", "check_field", "check_unit", "read_only"]


def as_readings(data: Any, what: str, allow_single: bool = False, check_finite: bool = True) -> np.ndarray:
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
        check_finite_rows(arr, what)
    return arr


def check_finite_rows(arr: np.ndarray, what: str) -> None:
    """An InputError naming the rows when arr holds NaN or infinite values."""
    finite = np.isfinite(arr)
    if not finite.all():
        rows = np.flatnonzero(~finite.reshape(-1, 3).all(axis=1))
        raise InputError(
            f"{what}: {rows.size} reading(s) hold NaN or infinite values (first at row {rows[0]}, 0-based): "
            "remove or repair them first"
        )


def check_choice(value: Any, name: str, choices: Tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}; got {value!r}")
    return value


def check_field(field: Any) -> float:
    if isinstance(field, bool) or not isinstance(field, numbers.Real):
        raise ValueError(f"field must be a positive number, got {field!r}")
    f = float(field)
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"field must be a positive finite number (the output magnitude), got {field!r}")
    return f


def check_unit(unit: Any, name: str, default: str) -> str:
    if unit is None:
        return default
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"{name} must be a non-empty string or None, got {unit!r}")
    return unit


def read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
