"""The stream calibrator (``src/stream.c``) from Python: readings go in as they come, a fixed
buffer keeps a subset spread over the directions and over the whole recording in time (in the
order the readings came), coverage is known at every step, and
:meth:`StreamCalibrator.calibrate` calibrates the subset (with its verdict) on demand;
:meth:`StreamCalibrator.settled` is the settle rule of ``trical capture --until good``.

The memory is one block that the C core lays out and works in; this class owns it (a
``bytearray``) and never looks inside: the same code runs on a microcontroller with the block
in its RAM.
"""

from __future__ import annotations

import operator
from typing import Any, Mapping, Optional

import numpy as np

from . import _trical
from .calibration import calibrate
from .checks import as_readings, check_choice
from .result import CANONICAL_FORMS, MODELS, SENSORS, Calibration
from .verdict import VERDICTS

__all__ = ["StreamCalibrator"]


class StreamCalibrator:
    """A bounded-memory calibrator fed one reading (or a batch) at a time.

    sensor: "mag" or "accel". capacity: readings the buffer keeps; by default DEFAULT_CAPACITY,
    what a firmware's 4 KiB (``trical._trical.STREAM_DEFAULT_BYTES``) holds in the float build,
    so that this double build keeps the same readings and reaches the same accuracy (README,
    "Stream calibration"; its memory_bytes is then about 8 KiB). The memory does not grow with
    the number of readings added.
    """

    #: readings of the float build's default 4 KiB stream (a reading's 12 bytes, its cell and its key)
    DEFAULT_CAPACITY = (_trical.STREAM_DEFAULT_BYTES - _trical.STREAM_STATE_BYTES) // (3 * 4 + 3)

    def __init__(self, sensor: str = "mag", capacity: Optional[int] = None):
        self.sensor = check_choice(sensor, "sensor", SENSORS)
        given = self.DEFAULT_CAPACITY if capacity is None else capacity
        try:  # int and numpy integers; not bool, float or str
            capacity = None if isinstance(given, (bool, np.bool_)) else operator.index(given)
        except TypeError:
            capacity = None
        if capacity is None or not _trical.STREAM_MIN_CAPACITY <= capacity <= _trical.STREAM_MAX_CAPACITY:
            raise ValueError(f"capacity must be an integer from {_trical.STREAM_MIN_CAPACITY} to "
                             f"{_trical.STREAM_MAX_CAPACITY}, got {given!r}")
        size = _trical.stream_bytes(capacity)
        self._memory = bytearray(size)
        self.capacity = _trical.stream_init(self._memory)

    @property
    def memory_bytes(self) -> int:
        """Bytes of the stream's memory block (state, readings and their cells)."""
        return len(self._memory)

    def add(self, readings: Any) -> "StreamCalibrator":
        """Add one reading (3,) or several (N, 3), in input units. NaN or infinite values raise a
        ValueError naming the first such row (the readings before it are kept)."""
        y = as_readings(readings, "readings", allow_single=True, check_finite=False)
        _trical.stream_add(self._memory, np.ascontiguousarray(y.reshape(-1, 3)))
        return self

    def _state(self) -> Mapping[str, Any]:
        return _trical.stream_state(self._memory)

    @property
    def count(self) -> int:
        """Readings held (at most the capacity)."""
        return int(self._state()["count"])

    @property
    def seen(self) -> int:
        """Readings added so far."""
        return int(self._state()["seen"])

    @property
    def coverage(self) -> Mapping[str, Any]:
        """fraction (of the 106 equal-area cells hit), gap_deg and gap_direction (the largest
        empty region) of the held readings' directions about their sphere-fit centre."""
        st = self._state()
        return {"fraction": st["coverage_fraction"], "gap_deg": st["coverage_gap_deg"],
                "gap_direction": tuple(st["coverage_gap_direction"]), "cells": _trical.COVERAGE_CELLS}

    @property
    def readings(self) -> np.ndarray:
        """A copy of the held readings, (count, 3)."""
        return np.frombuffer(self._state()["readings"], dtype=np.float64).reshape(-1, 3).copy()

    def calibrate(self, **kwargs: Any) -> Calibration:
        """:func:`trical.calibrate` on the held readings (what ``trical_stream_calibrate`` does in C),
        with the same keyword arguments; ``sensor`` is the stream's."""
        return calibrate(self.readings, sensor=self.sensor, **kwargs)

    @staticmethod
    def settled(earlier: Calibration, later: Calibration, tolerance: float = 2.0) -> bool:
        """The settle rule (C: ``trical_stream_settled``): True when ``later`` differs from
        ``earlier`` by at most ``tolerance`` of its standard errors in every entry of the matrix and
        the offset, neither is refused, both are of one model and form, and ``later``'s largest
        empty region is within its settings' coverage_gap_deg."""
        def fields(c: Calibration) -> dict:
            if c.uncertainty_matrix is None or c.uncertainty_offset is None or c.coverage is None:
                raise ValueError("settled() needs calibrations with their uncertainty and coverage")
            return {"matrix": c.matrix.tolist(), "uncertainty_matrix": c.uncertainty_matrix.tolist(),
                    "offset": c.offset.tolist(), "uncertainty_offset": c.uncertainty_offset.tolist(),
                    "verdict": VERDICTS.index(c.verdict), "model": MODELS.index(c.model),
                    "canonical": CANONICAL_FORMS.index(c.canonical), "coverage_gap_deg": c.coverage["gap_deg"]}
        gap = (later.settings or {}).get("coverage_gap_deg", 70.0)
        return bool(_trical.stream_settled(fields(earlier), fields(later), float(gap), float(tolerance)))

    def __repr__(self) -> str:
        st = self._state()
        return (f"StreamCalibrator(sensor={self.sensor!r}, capacity={self.capacity}, held={st['count']}, "
                f"seen={st['seen']}, coverage={100 * st['coverage_fraction']:.0f} %, {self.memory_bytes} bytes)")
