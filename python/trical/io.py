"""Reading sensor logs as real loggers write them: :func:`read_readings`.

    import trical
    r = trical.read_readings("log.csv", sensor="accel")   # or columns="ax,ay,az"
    r.data          # (N, 3) float64 raw readings, in the file's units
    r.names         # the three columns used (x, y, z), r.indices their 0-based positions
    r.columns       # how they were chosen; r.columns.mapping() what the parameters file records
    r.gyro          # (N, 3) gyro columns when the file names them (accelerometer logs), or None
    r.timing        # the rate and where it came from (a time column, a preamble line), or None
    r.warnings      # what is doubtful about the file (uneven time stamps, ...), one line each
    r.skipped       # how many non-data lines were skipped (prompts, banners, separators)

The reader has three parts, one module each: :mod:`trical.table` (the text's lines into a
table of numbers: the layouts, the lines skipped and why), :mod:`trical.columns` (which three
columns are x, y, z: by name, by position, or a question) and :mod:`trical.timebase` (the
sampling rate). Live input (a serial port) goes through :class:`trical.live.LineReader`: the
same rules, line by line.

Reading is fast: the shape of every line comes from one pass in C over the whole file (the
binding's ``scan_text``), the numbers are parsed by numpy's C parser, and only the lines that
are not data rows are looked at one by one in Python. Every problem is an
:class:`~trical.table.InputFileError` whose message is one line naming the file and, where
there is one, the line number.
"""

from __future__ import annotations

import os
import dataclasses
from dataclasses import dataclass, field
from typing import Any, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .columns import ColumnSpec, Columns, choose_columns, only_increases, recorded_columns, sensor_columns
from .table import InputFileError, Table, read_table
from .timebase import Timing, column_timing, preamble_timing, time_column

__all__ = ["Readings", "read_readings"]


@dataclass
class Readings:
    """Three columns of a file as an (N, 3) float array, with where they came from."""

    data: np.ndarray                  # (N, 3) float64, the file's units
    columns: Columns                  # the input columns of x, y, z and how they were chosen
    source: str
    line_numbers: np.ndarray          # (N,) line number of each reading
    table: Table
    gyro: Optional[np.ndarray] = None          # (N, 3) gyro columns named in the header (with sensor="accel")
    gyro_indices: Optional[Tuple[int, int, int]] = None
    time: Optional[np.ndarray] = None          # (N,) seconds since the first reading, from a time column
    time_index: Optional[int] = None
    timing: Optional[Timing] = None            # the rate and its source
    notes: List[str] = field(default_factory=list)  # what is doubtful about the file besides its timing
    log: Optional[Mapping[str, Any]] = None    # a flight log's provenance (trical.flightlog), else None

    def subset(self, keep: np.ndarray) -> "Readings":
        """These readings at ``keep`` (a mask or indices), with their line numbers, gyro and time."""
        return dataclasses.replace(self, data=np.ascontiguousarray(self.data[keep]), line_numbers=self.line_numbers[keep],
                                   gyro=None if self.gyro is None else self.gyro[keep],
                                   time=None if self.time is None else self.time[keep])

    def input_mapping(self) -> Mapping[str, Any]:
        """What the parameters file records as "input": the columns, and the flight log they came
        from when they did."""
        mapping = dict(self.columns.mapping())
        if self.log is not None:
            mapping["log"] = dict(self.log)
        return mapping

    @property
    def names(self) -> Tuple[str, str, str]:
        """The columns of x, y, z: their header names, or their indices as text."""
        return self.columns.labels()

    @property
    def indices(self) -> Tuple[int, int, int]:
        return self.columns.indices

    @property
    def rate(self) -> Optional[float]:
        """Readings per second (:attr:`timing`), or None."""
        return None if self.timing is None else self.timing.rate

    @property
    def warnings(self) -> List[str]:
        """What is doubtful about the file and its rate (uneven time stamps, a rate outside what
        sensors log), one line each, naming the file."""
        found = self.notes + list(self.timing.warnings if self.timing is not None else ())
        return [f"{self.source}: {w}" for w in found]

    @property
    def skipped(self) -> int:
        """Non-data lines skipped (prompts, banners, preamble, comments)."""
        return len(self.table.skipped)

    def describe_columns(self) -> str:
        t = self.table
        text = self.columns.describe()
        by_position = self.columns.chosen_by == "position"
        counters = [j for j in t.numeric if by_position and j < max(self.indices) and j not in self.indices
                    and only_increases(t.values[:, j])]
        if by_position and len(t.numeric) > 3:
            text += (f" of {len(t.numeric)} numeric columns: the first three "
                     f"{'that are not counters ' if counters else ''}by default, others with --columns")
        if counters:
            names = ", ".join(t.column_label(j) for j in counters)
            text += (f"; column{'s' if len(counters) > 1 else ''} {names} only increase"
                     f"{'s' if len(counters) == 1 else ''}: a counter or time stamp, skipped")
        return text

    def describe_reading(self) -> str:
        """'9414 rows; skipped 38 non-data lines (...); rate 204.8 Hz from time column t (s)'."""
        parts = [f"{self.table.rows} {'records (' + self.table.records + ')' if self.table.records else 'rows'}"]
        if self.table.decimal == ",":
            parts.append("decimal comma")
        s = self.table.skipped_summary()
        if s:
            parts.append(s)
        if self.timing is not None:
            parts.append("rate " + self.timing.describe())
        if self.gyro_indices is not None:
            parts.append("gyro " + ", ".join(self.table.column_label(j) for j in self.gyro_indices))
        return "; ".join(parts)


def _take(table: Table, indices: Sequence[int]) -> np.ndarray:
    """The columns as an (N, 3) array; the first row (in file order) with a field that is not
    a finite number in them is an error naming the line and the column."""
    data = np.ascontiguousarray(table.values[:, list(indices)])
    ok = np.isfinite(data)
    if not ok.all():
        r = int(np.flatnonzero(~ok.all(axis=1))[0])
        col = indices[int(np.flatnonzero(~ok[r])[0])]
        fields = table.fields(r)
        numeric_pos = table.numeric.index(col) if table.layout != "columns" else col
        text = fields[numeric_pos] if numeric_pos < len(fields) else ""
        where = f"{table.source}, line {table.line_numbers[r]}"
        if text == "":
            raise InputFileError(f"{where}: empty field (column {table.column_label(col)})")
        try:
            float(text)
        except ValueError:
            raise InputFileError(f"{where}: {text!r} is not a number (column {table.column_label(col)})") from None
        raise InputFileError(f"{where}: {text} in column {table.column_label(col)} (readings must be finite numbers)")
    return data


def read_readings(source: Union[str, "os.PathLike[str]"], columns: ColumnSpec = None, sensor: Optional[str] = None,
                  table: Optional[Table] = None, mapping: Optional[Mapping[str, Any]] = None,
                  params: str = "the calibration", option: str = "--columns") -> Readings:
    """Read a sensor log (a path, or "-" for standard input) as an (N, 3) array of finite floats.

    ``columns``: three names or 0-based indices (a "x,y,z" string or a sequence), taken in the
    order given. Default: the columns the header names for ``sensor`` ("accel" or "mag"; None:
    either), put in x, y, z order by their names; without such names, the numeric columns that
    are not a counter or a time when there are three to five; a
    :class:`~trical.columns.ColumnQuestion` when there are more (``trical.columns`` has the
    rules). ``mapping``: a calibration's "input" (:meth:`Columns.mapping`), the columns to take
    when ``columns`` is None (``params`` names the calibration in messages). With
    ``sensor="accel"``, gyro columns named in the header come along as ``.gyro``; a time column
    gives ``.time`` (seconds) and ``.timing``. Raises :class:`InputFileError` with a one-line
    message (the file, the line, the column; ``option`` names the choice of columns there). See
    :mod:`trical.table` for the formats.
    """
    if table is None:
        table = read_table(source)
    if columns is None and mapping is not None:
        chosen = recorded_columns(table, mapping, params)
    else:
        chosen = choose_columns(table, columns, sensor, option)
    indices = chosen.indices
    data = _take(table, indices)
    out = Readings(data, chosen, table.source, table.line_numbers, table)
    if sensor == "accel":
        g = sensor_columns(table.names, "gyro")
        if g is not None and not set(g) & set(indices):  # a damaged (NaN) gyro field: its block is moving
            out.gyro, out.gyro_indices = np.ascontiguousarray(table.values[:, g]), tuple(g)  # type: ignore[assignment]
    tcol = time_column(table)
    if tcol is not None and tcol not in indices:
        out.time, out.timing, problem = column_timing(table, tcol)
        out.time_index = tcol if out.time is not None else None
        out.notes += list(problem)
    if out.timing is None:
        out.timing = preamble_timing(table)
    return out
