"""Which three columns of a table are the sensor's x, y and z: :func:`choose_columns`.

- ``--columns`` (three names or 0-based indices) is taken as given, in the order given.
- Else by the header's names. Each name is cut into words (:func:`trical.names.words`); the
  word x, y or z, or a word that ends in one after a sensor's stem (``mx``, ``magX``,
  ``AccX``), is its axis, and the other words group the axes into triples: ``mag_x, mag_y,
  mag_z``; ``x_mean (g), y_mean (g), z_mean (g)``; ``field.magnetic_field.x``; and the plain
  ``x, y, z``. A triple whose words name the sensor (:data:`SENSOR_WORDS`: mag, compass,
  magnetic_field, ...; acc, accel, linear_acceleration, ...) comes first, then one that names
  no sensor; one that names another sensor (gyro, the other of accel and mag, an orientation)
  is never taken. Of these, a triple of readings' words (mean, avg, raw, uncalibrated) comes
  before one without, and a triple of :data:`NOT_READINGS` words (true, std, min, bias, cal,
  ...: a reference, a spread, a result) is never taken. The axes are put in x, y, z order by
  their names, whatever the file's order. Two triples equally good are a question.
- Else by position: the numeric columns that are not a counter or a time (a name that says
  so, or values that only increase over 50 readings or more). Three or four or five of them:
  the first three. Six or more (``ax, ay, az, mx, my, mz`` without a header) are several
  plausible triples that nothing names: a question.

A question is a :class:`ColumnQuestion` (an :class:`InputFileError`, exit status 2 on the
command line) whose one-line message lists the candidate triples, their magnitude statistics
(mean |reading| and its spread) and the ``--columns`` that chooses each.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .names import bare, words
from .table import InputFileError, Table
from .timebase import time_name

__all__ = ["ColumnQuestion", "ColumnSpec", "Columns", "SENSOR_AXES", "SENSOR_WORDS", "READINGS", "NOT_READINGS", "choose_columns",
           "recorded_columns", "parse_columns", "sensor_columns", "triples", "is_counter_or_time", "only_increases"]

ColumnSpec = Union[None, str, Sequence[Union[str, int]]]


class ColumnQuestion(InputFileError):
    """The file holds several triples of columns that could be the sensor's and nothing says
    which: the message asks, listing them with the --columns that chooses each."""


#: Stems a name's axis letter may follow in one word ("accx", "mx", "rawmagx"), per sensor.
SENSOR_AXES = {
    "accel": ("a", "acc", "accel", "accl", "accelerometer", "acceleration", "imuacc", "rawacc", "rawa"),
    "mag": ("m", "mag", "magn", "magnet", "magnetometer", "compass", "imumag", "rawmag", "rawm"),
    "gyro": ("g", "w", "gyr", "gyro", "gyroscope", "imugyr", "imugyro", "rawgyr", "rawgyro", "rawg",
             "omega", "rate"),
}
_STEM = re.compile(r"^(%s)([xyz])$" % "|".join(sorted({s for v in SENSOR_AXES.values() for s in v}, key=len, reverse=True)))
_STEM_SENSOR = {s: sensor for sensor, stems in SENSOR_AXES.items() for s in stems}

#: Words that name a sensor (a triple "linear_acceleration.x, .y, .z" is the accelerometer's);
#: "other" ones name a quantity that is no sensor's raw reading.
SENSOR_WORDS = {
    "accel": {"a", "acc", "accel", "accl", "accelerometer", "acceleration", "imuacc", "rawacc"},
    "mag": {"m", "mag", "magn", "magnet", "magnetic", "magnetometer", "compass", "imumag", "rawmag"},
    "gyro": {"g", "w", "gyr", "gyro", "gyroscope", "omega", "angular", "imugyr", "imugyro", "rawgyr", "rawgyro"},
    "other": {"orientation", "quat", "quaternion", "euler", "gravity", "pos", "position", "vel", "velocity",
              "heading", "attitude", "rotation", "rot", "q"},
}
#: Words of a triple that is a reading (preferred over a triple without them).
READINGS = {"mean", "avg", "average", "median", "raw", "uncal", "uncalibrated"}
#: Words of a triple that is not a reading: a reference, a spread, a result of a calibration.
NOT_READINGS = {"true", "truth", "ref", "reference", "expected", "ideal", "target", "nominal", "std", "sd",
                "stdev", "stddev", "sigma", "spread", "dev", "deviation", "se", "sem", "var", "variance", "err",
                "error", "min", "max", "range", "cov",
                "covariance", "bias", "offset", "scale", "cal", "calibrated", "corrected", "comp",
                "compensated", "norm", "normalized", "unit", "noise", "uncertainty"}

#: sample counters (not sensor axes, not time)
_COUNTER_NAMES = {"sample", "samples", "index", "idx", "i", "n", "count", "counter", "frame", "seq",
                  "id", "no", "nr", "row", "line"}
#: readings after which a column that only increases is taken for a counter or a clock: a
#: sensor axis goes up and down as the device turns (and with its noise)
_COUNTER_MIN_ROWS = 50
_SENSOR_NAMES = {"accel": "accelerometer", "mag": "magnetometer", "gyro": "gyroscope", "other": "orientation"}


def is_counter_or_time(name: str) -> bool:
    """A column name that is a sample counter or a clock, not a sensor axis."""
    ws = words(name)
    return bare(name) in _COUNTER_NAMES or bool(ws and ws[-1] in _COUNTER_NAMES) or time_name(name)[0]


def only_increases(values: np.ndarray) -> bool:
    """A column that is a sample counter or a time stamp (millis, an index), whatever its name."""
    return values.size >= _COUNTER_MIN_ROWS and bool(np.all(np.diff(values) > 0))


# ---------------------------------------------------------------------------- triples by name

@dataclass(frozen=True)
class _Triple:
    indices: Tuple[int, int, int]   # x, y, z
    words: Tuple[str, ...]          # what the names share besides the axis
    sensor: Optional[str]           # the sensor they name, or None


def _axis(name: str) -> Optional[Tuple[str, Tuple[str, ...], Optional[str]]]:
    """(axis, the other words, the sensor a stem glued to the axis names) of a column name,
    or None when it names no axis."""
    ws = words(name)
    for k in range(len(ws) - 1, -1, -1):
        w = ws[k]
        if w in ("x", "y", "z"):
            return w, tuple(ws[:k] + ws[k + 1:]), None
        m = _STEM.match(w)
        if m:
            return m.group(2), tuple(ws[:k] + [m.group(1)] + ws[k + 1:]), _STEM_SENSOR[m.group(1)]
    return None


def triples(names: Sequence[str]) -> List[_Triple]:
    """Every group of three names that differ only in their axis (x, y, z once each), in the
    order of their first column."""
    groups: Dict[Tuple[str, ...], Dict[str, List[int]]] = {}
    stems: Dict[Tuple[str, ...], Optional[str]] = {}
    for j, name in enumerate(names):
        found = _axis(name)
        if found is None:
            continue
        axis, rest, stem_sensor = found
        groups.setdefault(rest, {"x": [], "y": [], "z": []})[axis].append(j)
        stems[rest] = stems.get(rest) or stem_sensor
    out = []
    for rest, axes in groups.items():
        if all(len(v) == 1 for v in axes.values()):
            sensor = stems[rest] or next((s for s, ws in SENSOR_WORDS.items() if set(rest) & ws), None)
            out.append(_Triple((axes["x"][0], axes["y"][0], axes["z"][0]), rest, sensor))
    return sorted(out, key=lambda t: min(t.indices))


def sensor_columns(names: Optional[Sequence[str]], sensor: str) -> Optional[List[int]]:
    """The x, y, z columns the names give ``sensor`` ("accel", "mag" or "gyro"): its one
    triple of readings (the best by the rules of the module docs), or None."""
    if names is None:
        return None
    best = _best(triples(names), sensor)
    return list(best[0].indices) if len(best) == 1 else None


def _rank(t: _Triple) -> int:
    """0 a triple of readings' words (mean, raw), 1 one without, 2 one that is not a reading."""
    if set(t.words) & NOT_READINGS:
        return 2
    return 0 if set(t.words) & READINGS else 1


def _best(found: List[_Triple], sensor: Optional[str]) -> List[_Triple]:
    """The triples that are equally the best for ``sensor`` (None: accel or mag), or []."""
    wanted = ("accel", "mag") if sensor is None else (sensor,)
    usable = [t for t in found if _rank(t) < 2 and (t.sensor in wanted or t.sensor is None)]
    if not usable:
        return []
    key = [(t.sensor is None, _rank(t)) for t in usable]
    top = min(key)
    return [t for t, k in zip(usable, key) if k == top]


# ---------------------------------------------------------------------------- the choice

@dataclass(frozen=True)
class Columns:
    """The three input columns that became x, y and z, and how they were chosen."""

    indices: Tuple[int, int, int]          # 0-based, in the order x, y, z
    names: Optional[Tuple[str, str, str]]  # their header names, or None (no header)
    chosen_by: str                         # "columns" (as given), "names", "position", "calibration"

    def labels(self) -> Tuple[str, str, str]:
        """The names, or the indices as text without a header."""
        if self.names is not None:
            return self.names
        return tuple(str(j) for j in self.indices)  # type: ignore[return-value]

    def mapping(self) -> Dict[str, Any]:
        """What the parameters file records (key "input"): {"columns": [{"axis": "x", "index":
        4, "name": "x"}, ...], "chosen_by": "names"}."""
        return {"columns": [{"axis": a, "index": int(j), "name": None if self.names is None else self.names[k]}
                            for k, (a, j) in enumerate(zip("xyz", self.indices))],
                "chosen_by": self.chosen_by}

    def describe(self) -> str:
        """'x (#4), y (#3), z (#2), put in x, y, z order by their names'."""
        if self.names is not None:
            text = ", ".join(f"{n} (#{i})" for n, i in zip(self.names, self.indices))
        else:
            text = ", ".join(str(i) for i in self.indices) + " (0-based; the file has no header row)"
        if self.chosen_by == "names" and list(self.indices) != sorted(self.indices):
            text += ", put in x, y, z order by their names"
        return text


def parse_columns(spec: ColumnSpec, option: str = "--columns") -> Optional[List[Union[str, int]]]:
    """Turn "ax,ay,az" / "2,3,4" / ["ax", 3, "az"] into a list of three names or indices (``option``:
    what the messages call the choice: the CLI's option)."""
    if spec is None:
        return None
    if isinstance(spec, str):
        items = [s.strip() for s in spec.split(",")]
    else:
        items = list(spec)
    if len(items) != 3 or any(isinstance(i, str) and not i for i in items):
        raise InputFileError(
            f"{option} needs exactly three column names or 0-based indices separated by commas "
            f"(e.g. mx,my,mz or 0,1,2), got {spec!r}")
    return items


def _resolve(table: Table, item: Union[str, int]) -> int:
    ncols = table.ncols
    if isinstance(item, str) and table.names is not None:
        if item in table.names:
            where = [i for i, n in enumerate(table.names) if n == item]
            if len(where) > 1:  # which one was meant? (the first, silently, would be a guess)
                raise InputFileError(
                    f"{table.source}: the column name {item!r} is ambiguous: the header has it "
                    f"{len(where)} times (columns {', '.join(map(str, where))}, 0-based); give indices")
            return where[0]
        folded = [n.casefold() for n in table.names]
        if folded.count(item.casefold()) == 1:
            return folded.index(item.casefold())
        bares = [bare(n) for n in table.names]  # "acc_x" finds "acc_x [m/s^2]"
        if bare(item) and bares.count(bare(item)) == 1:
            return bares.index(bare(item))
    index = None
    if isinstance(item, (int, np.integer)) and not isinstance(item, bool):
        index = int(item)
    elif isinstance(item, str):
        try:
            index = int(item)
        except ValueError:
            index = None
    if index is None:
        if table.names is None:
            raise InputFileError(
                f"{table.source}: no column named {item!r}: the file has no header row; "
                f"use 0-based indices 0-{ncols - 1}")
        raise InputFileError(
            f"{table.source}: no column named {item!r}; available: {', '.join(table.names)}")
    if not 0 <= index < ncols:
        raise InputFileError(
            f"{table.source}: column index {index} is out of range: the file has {ncols} "
            f"column{'s' if ncols != 1 else ''} (indices 0-{ncols - 1})")
    return index


def _magnitudes(table: Table, indices: Sequence[int]) -> str:
    """'mean |reading| 16390, spread 2.1 %' of three columns (their finite rows)."""
    v = table.values[:, list(indices)]
    v = v[np.isfinite(v).all(axis=1)]
    if v.shape[0] == 0:
        return "no finite rows"
    m = np.linalg.norm(v, axis=1)
    mean = float(m.mean())
    spread = f", spread {100 * float(m.std()) / mean:.2g} %" if mean > 0 else ""
    return f"mean |reading| {mean:.4g}{spread}"


def _question(table: Table, sensor: Optional[str], options: List[Tuple[int, int, int]], why: str,
              option: str = "--columns") -> ColumnQuestion:
    who = f"the {_SENSOR_NAMES[sensor]}'s" if sensor is not None else "the sensor's"
    listed = "; ".join(
        f"{', '.join(table.column_label(j) for j in t)} ({_magnitudes(table, t)}): {option} "
        + ",".join(table.column_label(j) if table.names is not None and "," not in table.column_label(j)
                   else str(j) for j in t)
        for t in options)
    return ColumnQuestion(f"{table.source}: {why}: which are {who} x, y, z? {listed}")


def _by_position(table: Table, sensor: Optional[str], option: str = "--columns") -> Columns:
    skip = {j for j in table.numeric
            if (table.names is not None and is_counter_or_time(table.names[j])) or only_increases(table.values[:, j])}
    cols = [j for j in table.numeric if j not in skip]
    if len(cols) < 3:
        found = ", ".join(table.column_label(j) for j in table.numeric)
        raise InputFileError(
            f"{table.source}: {len(table.numeric)} numeric column{'s' if len(table.numeric) != 1 else ''}"
            f" ({found}){'' if not skip else ', of which ' + ', '.join(table.column_label(j) for j in sorted(skip)) + ' count or time'}"
            f"; 3 are needed (x, y, z)")
    if len(cols) >= 6:
        named = "no header row names them" if table.names is None else "the header does not name them as axes"
        options = [tuple(cols[k:k + 3]) for k in range(0, len(cols) - 2, 3)]
        raise _question(table, sensor, options, f"{len(cols)} numeric columns and {named}", option)  # type: ignore[arg-type]
    indices = tuple(cols[:3])
    return Columns(indices, None if table.names is None else tuple(table.names[j] for j in indices),  # type: ignore[arg-type]
                   "position")


def choose_columns(table: Table, columns: ColumnSpec = None, sensor: Optional[str] = None,
                   option: str = "--columns") -> Columns:
    """The three columns of x, y, z (see the module docs): ``columns`` resolved, else by the
    header's names for ``sensor`` ("accel", "mag" or None: either), else by position.
    Raises :class:`InputFileError` (a :class:`ColumnQuestion` when it cannot tell); ``option`` is
    what its messages call the choice of columns (the command's option: ``trical align`` has one
    a sensor)."""
    if sensor is not None and sensor not in ("accel", "mag"):
        raise InputFileError(f"sensor must be 'accel' or 'mag', got {sensor!r}")
    items = parse_columns(columns, option)
    names = table.names
    if items is not None:
        indices = [_resolve(table, it) for it in items]
        if len(set(indices)) != 3:
            raise InputFileError(
                f"{table.source}: {option} names the same column twice "
                f"({', '.join(table.column_label(j) for j in indices)})")
        return Columns(tuple(indices), None if names is None else tuple(names[j] for j in indices),  # type: ignore[arg-type]
                       "columns")
    if names is None:
        return _by_position(table, sensor, option)
    found = [t for t in triples(names) if all(j in table.numeric for j in t.indices)]
    best = _best(found, sensor)
    if len(best) == 1:
        t = best[0]
        return Columns(t.indices, tuple(names[j] for j in t.indices), "names")  # type: ignore[arg-type]
    if len(best) > 1:
        raise _question(table, sensor, [t.indices for t in best], f"the header names {len(best)} triples of axes", option)
    others = [t for t in found if t.sensor is not None and t.sensor != sensor and _rank(t) < 2]
    if others and sensor is not None:
        listed = "; ".join(f"{_SENSOR_NAMES[t.sensor]}: {', '.join(names[j] for j in t.indices)}" for t in others)
        raise InputFileError(
            f"{table.source}: the header names no {_SENSOR_NAMES[sensor]} columns ({listed}): "
            + ("is --sensor right? " if option == "--columns" else "")
            + f"{option} chooses columns whatever their names")
    return _by_position(table, sensor, option)


def recorded_columns(table: Table, mapping: Mapping[str, Any], params: str) -> Columns:
    """The columns a calibration was made from (its "input" mapping) in another file: by
    name when the calibration's file had a header, else by index; an error saying why not
    when this file has no such columns."""
    recorded = mapping["columns"]
    names = [c["name"] for c in recorded]
    indices = [int(c["index"]) for c in recorded]
    if all(n is not None for n in names):
        if table.names is None:
            raise InputFileError(
                f"{table.source}: has no header row, and {params} was calibrated from the columns named "
                f"{', '.join(names)}: give --columns")
        missing = [n for n in names if n not in table.names]
        if missing:
            raise InputFileError(
                f"{table.source}: no column named {missing[0]!r}, and {params} was calibrated from "
                f"{', '.join(names)} (available: {', '.join(table.names)}): give --columns")
        return Columns(tuple(_resolve(table, n) for n in names), tuple(names), "calibration")  # type: ignore[arg-type]
    if table.names is not None:
        raise InputFileError(
            f"{table.source}: has a header row, and {params} was calibrated from columns "
            f"{', '.join(map(str, indices))} of a file without one: give --columns")
    for j in indices:
        _resolve(table, j)
    return Columns(tuple(indices), None, "calibration")  # type: ignore[arg-type]
