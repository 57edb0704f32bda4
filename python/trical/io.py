"""Reading sensor logs as real loggers write them: :func:`read_readings`.

    import trical
    r = trical.read_readings("log.csv", sensor="accel")   # or columns="ax,ay,az"
    r.data          # (N, 3) float64 raw readings, in the file's units
    r.names         # the three columns used, r.indices their 0-based positions
    r.gyro          # (N, 3) gyro columns when the file names them (accelerometer logs), or None
    r.rate          # readings per second from a time column or a preamble line (Fs,100), or None
    r.skipped       # how many non-data lines were skipped (prompts, banners, separators)

What is read:

- **Data rows** are the lines that share the file's most common *shape*: the line with every
  number replaced by ``0``, every word by ``a`` and runs of spaces collapsed. So CSV
  (``,`` ``;``), whitespace- or tab-separated columns, Python tuple prints
  (``((ax, ay, az), (mx, my, mz))``), bracketed lists (``[1, 2, 3]``) and ``key value`` rows
  (``Mx 144 My -270 Mz 415``, ``ax=0.1 ay=0.2 az=9.8``) are all read, and a text label column
  (imucal's ``part``) is carried along and ignored.
- **MotionCal lines** (``Raw:ax,ay,az,gx,gy,gz,mx,my,mz`` and ``Uni:``, PJRC MotionCal's serial
  format): one kind is read (``Raw:`` when present), its nine columns named ax .. mz; the other
  kind's lines (the same readings in other units) are skipped and counted.
- **Other lines** (preamble such as ``Fs,100``, prompts such as ``>>> Type key when ready...``,
  banners, ``---`` separators, repeated headers, ``#`` comments) are skipped anywhere in the
  file and counted (``skipped``, with their line numbers in ``table.skipped``). Blank lines
  are skipped too. A UTF-8 byte-order mark and CRLF line ends are accepted.
- **A line that looks like a damaged data row** is an error with its line number: a row with
  the data's field count in which some fields are numbers and a needed one is not
  (``1.0,oops,3``, ``4,,6``, ``nan``). A row of numbers with a different count after the
  first data row (a line cut short: a pulled cable, a serial buffer overrun) is skipped and
  reported (``table.cut``) while such rows are at most 1 % of the data rows; more of them are
  an error with the first one's line number.
- **A file that is mostly not data** (fewer data rows than other lines) is refused, naming the
  first line that is not data.
- **Columns**: the line just before the first data row names the columns when it has their
  count (``ax,ay,az``, ``acc_x [m/s^2]``: units in brackets are part of the name). Sensor
  columns are recognised by name (ax/ay/az, acc_x, accel_x, AccX, ...; mx/my/mz, mag_x, ...;
  gx/gy/gz, gyr_x, gyro_x, ...), a time column by name (t, time, timestamp, time_ms,
  millis, ...; its unit from the name, else from the size of its steps). Without a time
  column, a preamble line such as ``Fs,100`` or ``Sample rate: 204.8 Hz`` gives the rate.

Live input (a serial port) goes through :class:`LineReader`: the same rules, line by line.

Reading is fast: the shape of every line comes from one pass in C over the whole file (the
binding's ``scan_text``), the numbers are parsed by numpy's C parser, and only the lines that
are not data rows are looked at one by one in Python. Every problem is an
:class:`InputFileError` whose message is one line naming the file and, where there is one,
the line number.
"""

from __future__ import annotations

import os
import re
import stat
import sys
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any, Deque, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _trical

__all__ = ["InputFileError", "Table", "Readings", "Samples", "read_table", "read_readings",
           "read_samples", "parse_columns", "sensor_columns", "SENSOR_AXES", "table_from_bytes",
           "LineReader", "MOTIONCAL_NAMES", "MOTIONCAL_UNITS", "motioncal_label", "shape_key"]


class InputFileError(ValueError):
    """A file that cannot be read as sensor data; the message is one line."""


# ---------------------------------------------------------------------------- names

#: Column-name stems recognised per sensor (after lower-casing, dropping units in brackets
#: and every character that is not a letter or digit): stem + x, y or z ("acc_x" -> "accx").
SENSOR_AXES = {
    "accel": ("a", "acc", "accel", "accl", "accelerometer", "acceleration", "imuacc", "rawacc", "rawa"),
    "mag": ("m", "mag", "magn", "magnet", "magnetometer", "compass", "imumag", "rawmag", "rawm"),
    "gyro": ("g", "w", "gyr", "gyro", "gyroscope", "imugyr", "imugyro", "rawgyr", "rawgyro", "rawg",
             "omega", "rate"),
}
_AXIS_RE = {sensor: re.compile(r"^(?:%s)_?([xyz])$" % "|".join(sorted(stems, key=len, reverse=True)))
            for sensor, stems in SENSOR_AXES.items()}

#: Time columns and the unit their name implies (None: decided by the size of the steps).
_TIME_NAMES = {"t": None, "time": None, "timestamp": None, "ts": None, "stamp": None,
               "elapsed": None, "clock": None,
               "times": 1.0, "ts_s": 1.0, "sec": 1.0, "secs": 1.0, "seconds": 1.0,
               "timems": 1e-3, "tms": 1e-3, "ms": 1e-3, "millis": 1e-3, "timestampms": 1e-3,
               "timeus": 1e-6, "tus": 1e-6, "us": 1e-6, "micros": 1e-6, "timestampus": 1e-6,
               "timens": 1e-9, "tns": 1e-9, "ns": 1e-9}
_UNIT_SECONDS = {"s": 1.0, "sec": 1.0, "seconds": 1.0, "ms": 1e-3, "us": 1e-6, "\u00b5s": 1e-6,
                 "ns": 1e-9}
#: sample counters (not sensor axes, not time)
_COUNTER_NAMES = {"sample", "samples", "index", "idx", "i", "n", "count", "counter", "frame", "seq",
                  "id", "no", "nr", "row", "line"}


def is_counter_or_time(name: str) -> bool:
    """A column name that is a sample counter or a clock, not a sensor axis."""
    return _bare(name) in _COUNTER_NAMES or _time_scale(name)[0]


#: readings after which a column that only increases is taken for a counter or a clock: a
#: sensor axis goes up and down as the device turns (and with its noise)
_COUNTER_MIN_ROWS = 50


def only_increases(values: np.ndarray) -> bool:
    """A column that is a sample counter or a time stamp (millis, an index), whatever its name."""
    return values.size >= _COUNTER_MIN_ROWS and bool(np.all(np.diff(values) > 0))


def _bare(name: str) -> str:
    """'Acc_X [m/s^2]' -> 'accx': lower case, no units in brackets, letters and digits only."""
    name = re.sub(r"[\[(<{].*?[\])>}]", "", name)
    return re.sub(r"[^0-9a-z\u00b5]", "", name.casefold())


def _name_unit(name: str) -> Optional[str]:
    m = re.search(r"[\[(<{]\s*([^\])>}]*?)\s*[\])>}]", name)
    return m.group(1).casefold() if m else None


def sensor_columns(names: Optional[Sequence[str]], sensor: str) -> Optional[List[int]]:
    """The indices of the x, y, z columns that ``names`` gives ``sensor`` ("accel", "mag" or
    "gyro"), or None when the header does not name all three exactly once."""
    if names is None:
        return None
    found: Dict[str, List[int]] = {"x": [], "y": [], "z": []}
    for j, name in enumerate(names):
        m = _AXIS_RE[sensor].match(_bare(name))
        if m:
            found[m.group(1)].append(j)
    if all(len(v) == 1 for v in found.values()):
        return [found["x"][0], found["y"][0], found["z"][0]]
    return None


def _time_scale(name: str) -> Tuple[bool, Optional[float]]:
    """(is a time column, seconds per unit or None when the name does not say)."""
    bare = _bare(name)
    unit = _name_unit(name)
    if bare in _TIME_NAMES or (unit in _UNIT_SECONDS and bare in ("t", "time", "timestamp", "ts")):
        if unit in _UNIT_SECONDS:
            return True, _UNIT_SECONDS[unit]
        return True, _TIME_NAMES.get(bare)
    return False, None


# ---------------------------------------------------------------------------- the table

@dataclass
class Table:
    """The data rows of a file as numbers, with where they came from."""

    source: str                       # the path as given, or "<stdin>"
    names: Optional[List[str]]        # column names from the header row, or None
    values: np.ndarray                # (rows, columns) float64; NaN where a field is not a number
    line_numbers: np.ndarray          # (rows,) 1-based line number of each row
    numeric: List[int]                # the columns that hold numbers
    delimiter: Optional[str]          # ",", ";", "\t", None (whitespace); None also for other layouts
    layout: str = "columns"           # "columns", "key-value" or "tuple"
    skipped: List[int] = field(default_factory=list)  # line numbers of the non-data lines skipped
    blank: int = 0                    # blank lines
    header_line: Optional[int] = None  # line number of the header row
    damaged: Dict[int, str] = field(default_factory=dict)  # row -> its text, rows with a field that is not a number
    _lines: Optional[List[bytes]] = field(default=None, repr=False)
    cut: List[int] = field(default_factory=list)  # of the skipped: line numbers of data rows cut short

    @property
    def ncols(self) -> int:
        return int(self.values.shape[1])

    @property
    def rows(self) -> int:
        return int(self.values.shape[0])

    def column_label(self, index: int) -> str:
        if self.names is not None:
            return self.names[index]
        return str(index)

    @property
    def time_column(self) -> Optional[int]:
        if self.names is None:
            return None
        for j in self.numeric:
            if _time_scale(self.names[j])[0]:
                return j
        return None

    def fields(self, row: int) -> List[str]:
        """The texts of the fields of one data row, one per column."""
        text = _decode(self._lines[self.line_numbers[row] - 1]) if self._lines else ""
        if self.layout == "columns":
            return _split(text, self.delimiter)
        return _NUMBER_RE.findall(text)

    def preamble_rate(self) -> Tuple[Optional[float], Optional[int]]:
        """(rate in Hz, line number) from a preamble line before the first data row that states
        the sampling rate ("Fs,100", "Sample rate: 204.8 Hz", "ODR = 50"), or (None, None)."""
        if not self._lines or self.rows == 0:
            return None, None
        first = int(self.line_numbers[0])
        for k in self.skipped:
            if k >= first:
                break
            m = _RATE_RE.match(_decode(self._lines[k - 1]).strip())
            if m:
                value = float(m.group(1))
                if value > 0 and np.isfinite(value):
                    return value, k
        return None, None

    def column_text(self, index: int) -> List[str]:
        """The texts of one column, one per row (a label column such as imucal's ``part``)."""
        if self.layout != "columns":
            return [f"{v:.17g}" for v in self.values[:, index]]
        return [_split(_decode(self._lines[k - 1]).strip(), self.delimiter)[index]
                for k in self.line_numbers.tolist()]

    def skipped_summary(self) -> str:
        """'skipped 38 non-data lines (lines 1-4, 4017, ...)', or '' when none were."""
        n = len(self.skipped)
        if n == 0:
            return ""
        shown = ", ".join(str(k) for k in self.skipped[:5]) + (", ..." if n > 5 else "")
        text = f"skipped {n} non-data line{'s' if n != 1 else ''} (line{'s' if n != 1 else ''} {shown})"
        if self.cut:
            c = len(self.cut)
            shown = ", ".join(str(k) for k in self.cut[:5]) + (", ..." if c > 5 else "")
            text += f", {c} of them data rows cut short (line{'s' if c != 1 else ''} {shown})"
        return text


@dataclass
class Readings:
    """Three columns of a file as an (N, 3) float array, with where they came from."""

    data: np.ndarray                  # (N, 3) float64, the file's units
    names: Tuple[str, str, str]       # column names (or their indices as text when no header)
    indices: Tuple[int, int, int]     # 0-based column indices in the file
    source: str
    line_numbers: np.ndarray          # (N,) line number of each reading
    table: Table
    gyro: Optional[np.ndarray] = None          # (N, 3) gyro columns named in the header (with sensor="accel")
    gyro_indices: Optional[Tuple[int, int, int]] = None
    time: Optional[np.ndarray] = None          # (N,) seconds, from a time column
    time_index: Optional[int] = None
    rate: Optional[float] = None               # readings per second, from the time column or the preamble
    rate_line: Optional[int] = None            # the preamble line that gave the rate ("Fs,100")

    @property
    def skipped(self) -> int:
        """Non-data lines skipped (prompts, banners, preamble, comments)."""
        return len(self.table.skipped)

    def describe_columns(self) -> str:
        t = self.table
        if t.names is not None:
            text = ", ".join(f"{n} (#{i})" for n, i in zip(self.names, self.indices))
        else:
            text = ", ".join(str(i) for i in self.indices) + " (0-based; the file has no header row)"
        counters = [j for j in t.numeric if j < max(self.indices) and j not in self.indices
                    and only_increases(t.values[:, j])]
        if len(t.numeric) > 3 and (t.names is None or not _names_say_sensor(t.names)):
            text += (f" of {len(t.numeric)} numeric columns: the first three "
                     f"{'that are not counters ' if counters else ''}by default, others with --columns")
        if counters:
            names = ", ".join(t.column_label(j) for j in counters)
            text += (f"; column{'s' if len(counters) > 1 else ''} {names} only increase"
                     f"{'s' if len(counters) == 1 else ''}: a counter or time stamp, skipped")
        return text

    def describe_reading(self) -> str:
        """'9414 rows; skipped 38 non-data lines (...); time column t, 204.8 Hz' (for summaries)."""
        parts = [f"{self.table.rows} rows"]
        s = self.table.skipped_summary()
        if s:
            parts.append(s)
        if self.time_index is not None and self.rate is not None:
            parts.append(f"time column {self.table.column_label(self.time_index)}, {self.rate:.4g} Hz")
        elif self.rate_line is not None and self.rate is not None:
            parts.append(f"{self.rate:.4g} Hz from line {self.rate_line}")
        if self.gyro_indices is not None:
            parts.append("gyro " + ", ".join(self.table.column_label(j) for j in self.gyro_indices))
        return "; ".join(parts)


#: the name the command line and older code use
Samples = Readings


def _names_say_sensor(names: Sequence[str]) -> bool:
    return any(sensor_columns(names, s) is not None for s in SENSOR_AXES)


#: a preamble line that states the sampling rate: "Fs,100", "Sample rate: 204.8 Hz", "ODR = 50"
_RATE_RE = re.compile(r"(?i)^(?:fs|f_s|sample[ _-]?rate|sampling[ _-]?rate|sampling[ _-]?frequency|"
                      r"rate|odr|data[ _-]?rate)(?:\s*\[hz\])?\s*[,;:=\s]\s*([0-9]*\.?[0-9]+)\s*(?:hz)?$")


# ---------------------------------------------------------------------------- bytes

_NUMBER_RE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf(?:inity)?)\b",
                        re.IGNORECASE)


def _decode(line: bytes) -> str:
    try:
        return line.decode("utf-8")
    except UnicodeDecodeError:
        return line.decode("latin-1")


#: Most bytes of text read from one input: 10^7 readings of up to 100 characters a line. More
#: is refused as it arrives (endless input such as ``yes 1,2,3 | trical calibrate -``).
MAX_INPUT_BYTES = 1 << 30
#: Bytes read at a time from a pipe; each piece is checked for NUL bytes (binary input such as
#: /dev/zero is refused after the first piece).
_CHUNK_BYTES = 1 << 20


def _too_long(label: str) -> InputFileError:
    return InputFileError(f"{label}: more than {MAX_INPUT_BYTES >> 20} MiB of text: not a log of readings "
                          "(endless input?); split it or keep every n-th line")


def _binary(label: str, where: int) -> InputFileError:
    return InputFileError(f"{label}: not a text file (binary data: a NUL byte at byte {where})")


def _read_stream(fh: Any, label: str) -> bytes:
    """Everything fh holds, read piece by piece: NUL bytes and more than MAX_INPUT_BYTES are
    refused as they arrive, so that binary or endless input ends early in bounded memory."""
    pieces: List[bytes] = []
    total = 0
    while True:
        piece = fh.read(_CHUNK_BYTES)
        if not piece:
            break
        nul = piece.find(b"\x00")
        if nul >= 0:
            raise _binary(label, total + nul)
        total += len(piece)
        if total > MAX_INPUT_BYTES:
            raise _too_long(label)
        pieces.append(piece)
    return b"".join(pieces)


def _read_bytes(source: Union[str, "os.PathLike[str]"]) -> Tuple[str, bytes]:
    """The bytes of a file, or of standard input for "-"; (label, data)."""
    if str(source) == "-":
        label = "<stdin>"
        if sys.stdin is None:
            raise InputFileError(f"{label}: standard input is closed")
        try:
            stream = getattr(sys.stdin, "buffer", None)
            data = _read_stream(stream, label) if stream is not None else sys.stdin.read().encode("utf-8")
        except InputFileError:
            raise
        except (OSError, ValueError) as exc:
            raise InputFileError(f"{label}: cannot read standard input ({exc})") from None
    else:
        label = str(source)
        if not os.path.exists(label):
            raise InputFileError(f"{label}: no such file")
        if os.path.isdir(label):
            raise InputFileError(f"{label}: is a directory, not a data file")
        try:
            with open(label, "rb") as fh:
                info = os.fstat(fh.fileno())
                if stat.S_ISREG(info.st_mode):
                    if info.st_size > MAX_INPUT_BYTES:
                        raise _too_long(label)
                    head = fh.read(65536)  # binary is refused before the rest is read
                    nul = head.find(b"\x00")
                    if nul >= 0:
                        raise _binary(label, nul)
                    data = head + fh.read()  # sized from fstat (read(n) would allocate n bytes)
                    if len(data) > MAX_INPUT_BYTES:  # grew while read
                        raise _too_long(label)
                else:  # a FIFO or a device (/dev/zero): piece by piece
                    data = _read_stream(fh, label)
        except OSError as exc:
            raise InputFileError(f"{label}: cannot read ({exc.strerror or exc})") from None
    return label, _normalise(label, data)


def _normalise(label: str, data: bytes) -> bytes:
    """Refuse binary data; drop a byte-order mark; CRLF and CR to LF; end with a newline."""
    if b"\x00" in data[:65536]:
        raise _binary(label, data.find(b"\x00"))
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    if not data.endswith(b"\n"):
        data += b"\n"
    return data


class _Lines:
    """The lines of the data (without their newline), cut on demand."""

    def __init__(self, data: bytes, ends: np.ndarray):
        self.data = data
        self.ends = ends

    def __len__(self) -> int:
        return int(self.ends.size)

    def __getitem__(self, i: int) -> bytes:
        lo = int(self.ends[i - 1]) + 1 if i > 0 else 0
        return self.data[lo:int(self.ends[i])]


def _split(line: str, delimiter: Optional[str]) -> List[str]:
    if delimiter is None:
        return line.split()
    fields = [f.strip() for f in line.split(delimiter)]
    while len(fields) > 1 and fields[-1] == "":  # a trailing separator ("1,2,3,")
        fields.pop()
    return fields


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _columns_layout(shape: bytes) -> Optional[Tuple[Optional[str], List[bytes]]]:
    """(delimiter, field kinds) when the shape is delimited columns of one token each."""
    for delim, name in ((b",", ","), (b";", ";"), (b"\t", "\t")):
        if delim in shape:
            fields = [f.strip() for f in shape.split(delim)]
            while len(fields) > 1 and fields[-1] == b"":
                fields.pop()
            if all(f in (b"0", b"a", b"x", b"") for f in fields):
                return name, fields
            return None
    fields = shape.split()
    if fields and all(f in (b"0", b"a", b"x") for f in fields):
        return None, fields
    return None


def read_table(source: Union[str, "os.PathLike[str]"]) -> Table:
    """Read a file (or "-" for standard input) into its data rows. See the module docs."""
    return table_from_bytes(*_read_bytes(source))


def table_from_bytes(label: str, data: bytes) -> Table:
    """:func:`read_table` on text already read (``label`` names it in messages)."""
    data = _normalise(label, data)
    motioncal = motioncal_label(data)
    if motioncal is not None:  # the other labels' lines become comments: skipped and counted
        data, other_kind = _MOTIONCAL_OTHER[motioncal].subn(b"#", data)
    else:
        other_kind = 0
    b = np.frombuffer(data, dtype=np.uint8)
    # One pass in C (the binding's scan_text): every line's shape, and the bytes of the numbers.
    shapes_blob, number_text = _trical.scan_text(data)
    shapes = shapes_blob.split(b"\n")[:-1]  # the data ends with a newline
    line_ends = np.flatnonzero(b == 10)
    lines = _Lines(data, line_ends)
    nlines = len(lines)
    counts = Counter(shapes)
    stripped = {s: s.strip() for s in counts}
    totals: Counter = Counter()
    for s, k in counts.items():
        totals[stripped[s]] += k
    blank = totals.get(b"", 0)
    comment = sum(k for s, k in totals.items() if s.startswith(b"#"))
    if blank + comment == nlines:
        raise InputFileError(f"{label}: empty file (no data rows)")
    candidates = [(k, s.count(b"0"), s) for s, k in totals.items()
                  if b"0" in s and not s.startswith(b"#")]
    if not candidates:
        raise InputFileError(f"{label}: no numeric data rows (only text lines)")
    _, _, shape = max(candidates)
    layout_cols = _columns_layout(shape)
    toks = re.findall(rb"[0ax]", shape)
    half = len(toks) // 2
    if (layout_cols is not None and layout_cols[0] is None and len(toks) % 2 == 0
            and toks[0::2] == [b"a"] * half and toks[1::2] == [b"0"] * half):
        layout_cols = None  # "Mx 144 My -270 Mz 415": key-value, not columns
    if layout_cols is not None:
        layout, (delimiter, kinds) = "columns", layout_cols
        variants = {s for s in counts if shape_key(s, layout) == shape}
    else:
        delimiter = None
        kinds = [k for k in toks if k == b"0"]
        layout = ("key-value" if len(toks) % 2 == 0 and toks[0::2] == [b"a"] * half
                  and toks[1::2] == [b"0"] * half else "tuple")
        variants = {s for s in counts if shape_key(s, layout) == shape_key(shape, layout)}
    ids = {s: k for k, s in enumerate(counts)}
    is_variant = np.array([s in variants for s in counts], dtype=bool)
    is_data = is_variant[np.fromiter(map(ids.__getitem__, shapes), dtype=np.intp, count=nlines)]
    data_rows = np.flatnonzero(is_data)
    ncols = len(kinds)
    numeric = [j for j, k in enumerate(kinds) if k == b"0"]
    first, last = int(data_rows[0]), int(data_rows[-1])

    # Lines that are not data rows: damaged data rows (errors or rows with a bad field) or
    # non-data lines (skipped).
    damaged_rows: Dict[int, List[str]] = {}  # line index -> fields
    skipped: List[int] = []
    cut: List[Tuple[int, str]] = []  # (line number, what is wrong): data rows cut short
    header_index: Optional[int] = None
    other = np.flatnonzero(~is_data)
    for i in other.tolist():
        s = stripped[shapes[i]]
        if s == b"":
            continue
        if s.startswith(b"#"):
            skipped.append(i + 1)
            continue
        text = _decode(lines[i]).strip()
        if layout == "columns":
            fields = _split(text, delimiter)
            if len(fields) == ncols:
                parsed = sum(_is_number(fields[j]) for j in numeric)
                if parsed * 2 >= len(numeric) and parsed > 0:
                    damaged_rows[i] = fields
                    continue
            elif b"0" in s and b"a" not in s and b"x" not in s and i > first:
                cut.append((i + 1, f"{len(fields)} field{'s' if len(fields) != 1 else ''} where the data rows "
                                   f"have {ncols} (is the line cut short or is it a second header?)"))
        elif b"a" not in s and b"x" not in s and b"0" in s and i > first:
            k = s.count(b"0")
            cut.append((i + 1, f"{k} number{'s' if k != 1 else ''} where the data rows have {ncols} "
                               "(is the line cut short?)"))
        skipped.append(i + 1)
    if len(cut) > max(1, data_rows.size // 100):  # damage, not a pulled cable
        line, what = cut[0]
        raise InputFileError(f"{label}, line {line}: {what}; {len(cut)} such lines")

    # The header: the last line before the first row (data or damaged) that is not blank or
    # a comment.
    names: Optional[List[str]] = None
    first_row = min(first, min(damaged_rows)) if damaged_rows else first
    i = next((i for i in range(first_row - 1, -1, -1) if stripped[shapes[i]] != b""
              and not stripped[shapes[i]].startswith(b"#")), None)
    if i is not None:
        text = _decode(lines[i]).strip()
        if layout == "columns":
            if delimiter is None:
                text = re.sub(r"\s*[\[(<{][^\])>}]*[\])>}]", "", text)
            fields = _split(text, delimiter)
            if len(fields) == ncols and not any(_is_number(fields[j]) for j in numeric):
                names = [f if f else str(j) for j, f in enumerate(fields)]
                header_index = i
    if layout == "key-value":
        words = re.findall(r"(?<![\w.])[A-Za-z_\u0080-\uffff][\w\u0080-\uffff]*", _decode(lines[first]))
        keys = [w for w in words if not _is_number(w)]
        if len(keys) == ncols and len(set(keys)) == ncols:
            names = keys
    if header_index is not None:
        skipped = [k for k in skipped if k != header_index + 1]

    rows = data_rows.astype(np.int64)
    if damaged_rows:
        rows = np.sort(np.concatenate([rows, np.fromiter(damaged_rows, dtype=np.int64)]))
    total = nlines - blank - (1 if header_index is not None else 0) - other_kind
    if 2 * rows.size < total:
        after = [k for k in skipped if k > first + 1]
        bad = after[0] if after else skipped[0]
        raise InputFileError(
            f"{label}: mostly not sensor data: {rows.size} of {total} lines are data rows like line "
            f"{first + 1}; line {bad} is not: {_decode(lines[bad - 1]).strip()[:60]!r}")

    values = np.full((rows.size, ncols), np.nan)
    # The numbers of the data rows, parsed in C: every byte that is not part of a number
    # (and every byte of the other lines) becomes a space.
    # the numbers of the data rows only: the other lines blanked
    not_data = np.flatnonzero(~is_data)
    if not_data.size < 10000:
        buf = bytearray(number_text)
        for i in not_data.tolist():
            lo, hi = (int(line_ends[i - 1]) + 1 if i > 0 else 0), int(line_ends[i])
            buf[lo:hi] = b" " * (hi - lo)
        buf = bytes(buf)
    else:
        arr = np.frombuffer(number_text, dtype=np.uint8).copy()
        arr[~np.repeat(is_data, np.diff(line_ends, prepend=-1))] = ord(" ")
        buf = arr.tobytes()
    k0 = len(numeric)
    try:
        flat = np.fromstring(buf, dtype=np.float64, sep=" ") if k0 else np.zeros(0)  # text mode: not deprecated
    except ValueError:  # a token that looked like a number is not one (numpy >= 2 raises)
        flat = np.zeros(0)
    is_data_row = is_data[rows]
    if flat.size == data_rows.size * k0:
        values[np.ix_(is_data_row, numeric)] = flat.reshape(data_rows.size, k0)
    else:  # a token that looked like a number is not one (1.2.3): find it, line by line
        for r in np.flatnonzero(is_data_row).tolist():
            i = int(rows[r])
            toks = _NUMBER_RE.findall(_decode(lines[i])) if layout != "columns" else None
            fields = _split(_decode(lines[i]).strip(), delimiter) if layout == "columns" else toks
            for col, j in enumerate(numeric):
                text = fields[j] if layout == "columns" else fields[col]
                try:
                    values[r, j] = float(text)
                except (ValueError, IndexError):
                    damaged_rows[i] = fields if layout == "columns" else toks
    damaged: Dict[int, str] = {}
    for r in np.flatnonzero(~is_data_row).tolist():
        i = int(rows[r])
        fields = damaged_rows[i]
        damaged[r] = _decode(lines[i])
        for j in numeric:
            try:
                values[r, j] = float(fields[j])
            except (ValueError, IndexError):
                pass
    if motioncal is not None and names is None and ncols == len(MOTIONCAL_NAMES):
        names = list(MOTIONCAL_NAMES)
    return Table(label, names, values, rows + 1, numeric, delimiter, layout, skipped, blank,
                 None if header_index is None else header_index + 1, damaged, lines, [line for line, _ in cut])


def shape_key(shape: bytes, layout: str) -> bytes:
    """What the data rows of a layout share: the shape without its outer spaces (columns), or
    without any spaces (key-value and tuple rows, whose spacing varies with the numbers)."""
    if layout == "columns":
        return shape.strip()
    return shape.replace(b" ", b"").strip()


# ---------------------------------------------------------------------------- MotionCal

#: The nine values of a MotionCal line (PJRC MotionCal; Adafruit's calibration sketches):
#: ``Raw:`` integers, accelerometer 8192 per g, gyro 16 per degree/s, magnetometer 10 per uT;
#: ``Uni:`` the same readings in m/s^2, rad/s and uT.
MOTIONCAL_NAMES = ("ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz")
#: unit of the magnetometer and accelerometer columns of each MotionCal line kind
MOTIONCAL_UNITS = {"Raw": {"mag": "0.1 uT", "accel": "1/8192 g"}, "Uni": {"mag": "uT", "accel": "m/s^2"}}
_MOTIONCAL_LINE = re.compile(rb"(?m)^[ \t]*(Raw|Uni):")
_MOTIONCAL_OTHER = {b"Raw": re.compile(rb"(?m)^(?=[ \t]*Uni:)"), b"Uni": re.compile(rb"(?m)^(?=[ \t]*Raw:)")}


def motioncal_label(data: bytes) -> Optional[bytes]:
    """b"Raw" when the text holds MotionCal ``Raw:`` lines (the ones MotionCal reads), else
    b"Uni" when it holds ``Uni:`` lines, else None. The other kind repeats the same readings
    in other units, so its lines are skipped (as comments), not mixed in."""
    kinds = set(_MOTIONCAL_LINE.findall(data))
    if b"Raw" in kinds:
        return b"Raw"
    return b"Uni" if kinds else None


# ---------------------------------------------------------------------------- line by line

class LineReader:
    """The file reader's rules applied to lines as they arrive (a serial port, a pipe).

    The data's layout is learned by :func:`table_from_bytes` from the first lines that hold
    numbers (``learn`` of them; fewer when they already agree; up to 10 times as many when some
    are garbage, then the lines are unreadable); until then at most the last 10 x ``learn``
    lines (and MAX_PENDING_BYTES) are held, the older ones counted as skipped: a banner or
    prompts that never end hold no more memory than that, and the data lines that follow them
    soon outnumber what is left of them; from then on each line is a
    data row when its shape (the same C scan as for files) has the data rows' key, and every
    other line is counted, never fatal: ``skipped`` (prompts, banners, the other MotionCal
    kind), ``damaged`` (a data row with a field that is not a finite number). :meth:`feed`
    returns the readings of the line (or of the learned block), an (k, 3) array.
    """

    #: bytes held while the layout is not learned yet
    MAX_PENDING_BYTES = 1 << 20

    def __init__(self, columns: Union[None, str, Sequence[Union[str, int]]] = None,
                 sensor: Optional[str] = None, learn: int = 20, label: str = "<serial>"):
        self.columns = parse_columns(columns)
        self.sensor = sensor
        self.learn = learn
        self.label = label
        self.lines = 0          # lines fed
        self._learn_limit = 10 * learn  # lines held, and numeric lines that never form a table: unreadable
        self.readings = 0       # readings returned
        self.skipped = 0        # non-data lines (not counting blank ones)
        self.damaged = 0        # data-shaped lines with a field that is not a finite number
        self.other_kind = 0     # of the skipped: MotionCal lines of the kind not read (Uni: beside Raw:)
        self.table: Optional[Table] = None   # the learned block
        self.names: Optional[Tuple[str, str, str]] = None
        self._pending: Deque[bytes] = deque()
        self._pending_bytes = 0
        self._numeric_lines = 0
        self._key: Optional[bytes] = None
        self._pick: List[int] = []
        self._motioncal: Optional[bytes] = None

    @property
    def learned(self) -> bool:
        return self.table is not None

    @property
    def motioncal(self) -> Optional[str]:
        """"Raw" or "Uni" when the lines are MotionCal's (the kind read), else None."""
        return None if self._motioncal is None else self._motioncal.decode()

    def feed(self, line: bytes) -> np.ndarray:
        """One line (without or with its newline) -> its readings, shape (0, 3) or (k, 3)."""
        line = line.rstrip(b"\r\n")
        self.lines += 1
        if self.table is None:
            self._pending.append(line)
            self._pending_bytes += len(line) + 1
            if _numeric_line(line):
                self._numeric_lines += 1
            while len(self._pending) > self._learn_limit or self._pending_bytes > self.MAX_PENDING_BYTES:
                old = self._pending.popleft()
                self._pending_bytes -= len(old) + 1
                self._numeric_lines -= _numeric_line(old)
                self.skipped += 1
            if self._numeric_lines >= self.learn:
                return self._learn()
            return np.zeros((0, 3))
        return self._row(line)

    def finish(self) -> np.ndarray:
        """The end of the stream: learn from what is pending (fewer lines than ``learn``)."""
        if self.table is None and self._numeric_lines > 0:
            return self._learn(final=True)
        return np.zeros((0, 3))

    def _learn(self, final: bool = False) -> np.ndarray:
        text = b"\n".join(self._pending) + b"\n"
        try:
            table = table_from_bytes(self.label, text)
            indices = column_indices(table, self.columns, self.sensor)
        except InputFileError:
            if final or self._numeric_lines >= self._learn_limit:
                raise
            self.learn = min(2 * self.learn, self._learn_limit)  # garbage among the first lines: wait for more
            return np.zeros((0, 3))
        self.table = table
        self.names = tuple(table.column_label(j) for j in indices)  # type: ignore[assignment]
        self._motioncal = motioncal_label(text)
        self._layout = table.layout
        self._delimiter = table.delimiter
        first = self._pending[int(table.line_numbers[0]) - 1]
        self._key = shape_key(_shape(first), table.layout)
        self._pick = indices if table.layout == "columns" else [table.numeric.index(j) for j in indices]
        self.skipped += len(table.skipped)
        if self._motioncal is not None:
            self.other_kind += sum(1 for line in self._pending if _MOTIONCAL_OTHER[self._motioncal].match(line))
        data = table.values[:, indices]
        bad = ~np.isfinite(data).all(axis=1)
        self.damaged += int(bad.sum())
        data = data[~bad]
        self._pending.clear()
        self._pending_bytes = 0
        self.readings += data.shape[0]
        return np.ascontiguousarray(data, dtype=np.float64)

    def _row(self, line: bytes) -> np.ndarray:
        none = np.zeros((0, 3))
        if not line.strip():
            return none
        if self._motioncal is not None and _MOTIONCAL_OTHER[self._motioncal].match(line):
            self.skipped += 1
            self.other_kind += 1
            return none
        if b"\x00" in line or shape_key(_shape(line), self._layout) != self._key:
            self.skipped += 1
            return none
        text = _decode(line).strip()
        fields = _split(text, self._delimiter) if self._layout == "columns" else _NUMBER_RE.findall(text)
        try:
            y = np.array([float(fields[j]) for j in self._pick], dtype=np.float64)
        except (ValueError, IndexError):
            y = np.array([np.nan])
        if y.size != 3 or not np.isfinite(y).all():
            self.damaged += 1
            return none
        self.readings += 1
        return y.reshape(1, 3)


def _numeric_line(line: bytes) -> bool:
    """A line LineReader learns from: one with a digit and no NUL byte."""
    return b"\x00" not in line and re.search(rb"\d", line) is not None


def _shape(line: bytes) -> bytes:
    """The shape of one line: the C scan the file reader runs over whole files."""
    return _trical.scan_text(line + b"\n")[0].split(b"\n")[0]


# ---------------------------------------------------------------------------- columns

def parse_columns(spec: Union[None, str, Sequence[Union[str, int]]]) -> Optional[List[Union[str, int]]]:
    """Turn "ax,ay,az" / "2,3,4" / ["ax", 3, "az"] into a list of three names or indices."""
    if spec is None:
        return None
    if isinstance(spec, str):
        items = [s.strip() for s in spec.split(",")]
    else:
        items = list(spec)
    if len(items) != 3 or any(isinstance(i, str) and not i for i in items):
        raise InputFileError(
            f"--columns needs exactly three column names or 0-based indices separated by commas "
            f"(e.g. mx,my,mz or 0,1,2), got {spec!r}")
    return items


def _resolve(table: Table, item: Union[str, int]) -> int:
    ncols = table.ncols
    if isinstance(item, str) and table.names is not None:
        if item in table.names:
            where = [i for i, n in enumerate(table.names) if n == item]
            if len(where) > 1:  # which one was meant? (the first, silently, was a guess)
                raise InputFileError(
                    f"{table.source}: the column name {item!r} is ambiguous: the header has it "
                    f"{len(where)} times (columns {', '.join(map(str, where))}, 0-based); give indices")
            return where[0]
        folded = [n.casefold() for n in table.names]
        if folded.count(item.casefold()) == 1:
            return folded.index(item.casefold())
        bare = [_bare(n) for n in table.names]  # "acc_x" finds "acc_x [m/s^2]"
        if _bare(item) and bare.count(_bare(item)) == 1:
            return bare.index(_bare(item))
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


def _default_columns(table: Table, sensor: Optional[str]) -> List[int]:
    if sensor is not None:
        named = sensor_columns(table.names, sensor)
        if named is not None:
            return named
    skip = {j for j in table.numeric
            if (table.names is not None and is_counter_or_time(table.names[j])) or only_increases(table.values[:, j])}
    cols = [j for j in table.numeric if j not in skip]
    if len(cols) < 3:
        found = ", ".join(table.column_label(j) for j in table.numeric)
        raise InputFileError(
            f"{table.source}: {len(table.numeric)} numeric column{'s' if len(table.numeric) != 1 else ''}"
            f" ({found}){'' if not skip else ', of which ' + ', '.join(table.column_label(j) for j in sorted(skip)) + ' count or time'}"
            f"; 3 are needed (x, y, z)")
    return cols[:3]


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
        if _is_number(text):
            raise InputFileError(f"{where}: {text} in column {table.column_label(col)} "
                                 f"(readings must be finite numbers)")
        raise InputFileError(f"{where}: {text!r} is not a number (column {table.column_label(col)})")
    return data


def column_indices(table: Table, columns: Union[None, str, Sequence[Union[str, int]]] = None,
                   sensor: Optional[str] = None) -> List[int]:
    """The 0-based columns of x, y, z: ``columns`` resolved, or the default for ``sensor``."""
    if sensor is not None and sensor not in ("accel", "mag"):
        raise InputFileError(f"sensor must be 'accel' or 'mag', got {sensor!r}")
    items = parse_columns(columns)
    if items is None:
        return _default_columns(table, sensor)
    indices = [_resolve(table, it) for it in items]
    if len(set(indices)) != 3:
        raise InputFileError(
            f"{table.source}: --columns names the same column twice "
            f"({', '.join(table.column_label(j) for j in indices)})")
    return indices


def read_readings(source: Union[str, "os.PathLike[str]"],
                  columns: Union[None, str, Sequence[Union[str, int]]] = None,
                  sensor: Optional[str] = None, table: Optional[Table] = None) -> Readings:
    """Read a sensor log (a path, or "-" for standard input) as an (N, 3) array of finite floats.

    ``columns``: three names or 0-based indices (a "x,y,z" string or a sequence). Default: the
    columns the header names for ``sensor`` ("accel" or "mag": ax/ay/az, acc_x, mag_x, ...),
    else the first three numeric columns that are not a counter or a time. With
    ``sensor="accel"``, gyro columns named in the header come along as ``.gyro``; a time
    column gives ``.time`` (seconds) and ``.rate`` (Hz). Raises :class:`InputFileError` with a
    one-line message (the file, the line, the column). See the module docs for the formats.
    """
    if table is None:
        table = read_table(source)
    indices = column_indices(table, columns, sensor)
    data = _take(table, indices)
    out = Readings(data, tuple(table.column_label(j) for j in indices), tuple(indices),  # type: ignore[arg-type]
                   table.source, table.line_numbers, table)
    if sensor == "accel":
        g = sensor_columns(table.names, "gyro")
        if g is not None and not set(g) & set(indices):  # a damaged (NaN) gyro field: its block is moving
            out.gyro, out.gyro_indices = np.ascontiguousarray(table.values[:, g]), tuple(g)  # type: ignore[assignment]
    tcol = table.time_column
    if tcol is not None and tcol not in indices:
        t = table.values[:, tcol]
        steps = np.diff(t)
        if t.size > 2 and np.isfinite(t).all() and np.all(steps > 0):
            scale = _time_scale(table.names[tcol])[1]  # type: ignore[index]
            dt = float(np.median(steps))
            if scale is None:  # the name does not say: s below 0.5, ms below 500, else us
                scale = 1.0 if dt < 0.5 else 1e-3 if dt < 500 else 1e-6
            out.time = (t - t[0]) * scale
            out.time_index = tcol
            out.rate = 1.0 / (dt * scale)
    if out.rate is None:
        out.rate, out.rate_line = table.preamble_rate()
    return out


def read_samples(source: Union[str, "os.PathLike[str]"],
                 columns: Union[None, str, Sequence[Union[str, int]]] = None,
                 table: Optional[Table] = None, sensor: Optional[str] = None) -> Readings:
    """:func:`read_readings` (the older name)."""
    return read_readings(source, columns, sensor=sensor, table=table)
