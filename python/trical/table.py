"""Text logs as tables of numbers: :func:`read_table` and :func:`table_from_bytes`.

What is read:

- **Data rows** are the lines that share the file's most common *shape*: the line with every
  number replaced by ``0``, every word by ``a`` and runs of spaces collapsed (the binding's
  ``scan_text``, one pass in C). So CSV (``,`` ``;``), whitespace- or tab-separated columns,
  Python tuple prints (``((ax, ay, az), (mx, my, mz))``), bracketed lists (``[1, 2, 3]``) and
  ``key value`` rows (``Mx 144 My -270 Mz 415``, ``ax=0.1 ay=0.2 az=9.8``) are all read. A text
  label column (imucal's ``part``, a pose table's ``+X UP``) is carried along and ignored: a
  field of words counts as one word whatever its words and signs.
- **Labelled prints** (``Raw:1,2,3``, ``Cal2:1.01,0.02,...``): the label is part of a line's
  shape, so the lines of another label (a MotionCal sketch's ``Cal1:`` and ``Cal2:`` lines
  between its ``Raw:`` readings) are skipped and counted by their label (``labels``).
- **MotionCal lines** (``Raw:ax,ay,az,gx,gy,gz,mx,my,mz`` and ``Uni:``, PJRC MotionCal's serial
  format): one kind is read (``Raw:`` when present), its nine columns named ax .. mz; the other
  kind's lines (the same readings in other units) are skipped and counted.
- **A decimal comma** (a European spreadsheet's CSV: ``;`` or tabs between fields, ``1,25`` for
  1.25, ``.`` between groups of thousands as in ``16.384,5``) is read as such (``decimal``).
  Thousands separators that are also the field separator (``16,384.25,-1,022.75``) are refused
  with that cause: the fields cannot be told apart.
- **ROS echoes** (``rostopic echo`` and ``ros2 topic echo``: ``key: value`` records between
  ``---`` lines) are read one row per record (:mod:`trical.records`), columns named by their
  path (``magnetic_field.x``, ``header.stamp [s]``).
- **Other lines** (preamble such as ``Fs,100``, prompts such as ``>>> Type key when ready...``,
  banners, ``---`` separators, repeated headers, ``#`` comments) are skipped anywhere in the
  file and counted (``skipped``, their line numbers). Blank lines are skipped too. A UTF-8 or
  UTF-16 byte-order mark and CRLF or CR line ends are accepted.
- **Damaged lines**: a line holding binary bytes (NUL, 0xFF, ...: a serial line's noise at
  connect or at a baud mismatch) or longer than :data:`MAX_LINE_BYTES` is skipped and counted
  (``garbled``); a file is refused as binary only when such bytes are a real share of it (a
  quarter of its lines, or 5 % of its bytes).
- **A line that looks like a damaged data row** is an error with its line number: a row with
  the data's field count in which some fields are numbers and a needed one is not
  (``1.0,oops,3``, ``4,,6``, ``nan``). A row of numbers with a different count after the
  first data row (a line cut short: a pulled cable, a serial buffer overrun) is skipped and
  reported (``cut``) while such rows are at most 1 % of the data rows; more of them are an
  error with the first one's line number.
- **A file that is mostly not data** (fewer data rows than other lines) is refused, naming the
  first line that is not data.
- **The header**: the line just before the first data row names the columns when it has their
  count (``ax,ay,az``, ``acc_x [m/s^2]``: units in brackets are part of the name).

- **Memory**: :func:`read_table` reads its input piece by piece into a temporary file
  (:func:`_spooled`): a text without a number in it is refused as it is read, and a line longer
  than :data:`MAX_LINE_BYTES` is never held; a text with numbers is read from there block by
  block, twice (:func:`_table`: the shapes counted, then the rows read), keeping the rows'
  numbers and the text of only the lines a message may quote (``Table.lines``), so that memory
  is a fixed multiple of the readings kept, not of the text (docs/reading-logs.md, "Memory").

Every problem is an :class:`InputFileError` whose message is one line naming the file and,
where there is one, the line number.
"""

from __future__ import annotations

import array
import itertools
import os
import re
import stat
import sys
import tempfile
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Optional, Set, Tuple, Union

import numpy as np

from . import _trical
from .records import RecordRows, echo_counts, is_echo, records_as_rows, separator_lines

__all__ = ["InputFileError", "Table", "read_table", "table_from_bytes", "MAX_INPUT_BYTES", "MAX_LINE_BYTES",
           "MOTIONCAL_NAMES", "MOTIONCAL_UNITS", "motioncal_label", "other_motioncal_kind", "has_binary",
           "decode_line", "NUMBER_RE"]


class InputFileError(ValueError):
    """A file that cannot be read as sensor data; the message is one line."""


#: Most bytes of text read from one input: 10^7 readings of up to 100 characters a line. More
#: is refused as it arrives (endless input such as ``yes 1,2,3 | trical calibrate -``).
MAX_INPUT_BYTES = 1 << 30
#: Longest line that can be a reading (bytes); a longer one (a stream without line breaks) is
#: skipped and counted as damaged, so that time and memory stay linear in the input.
MAX_LINE_BYTES = 1 << 16
#: Bytes read at a time from a pipe (its first 64 KiB are checked for binary data as a file's
#: are: /dev/zero is refused there).
_CHUNK_BYTES = 1 << 20

#: bytes that are not text: the C0 controls but tab, line feed, vertical tab, form feed,
#: carriage return and escape (a terminal's colours), DEL, and 0xFE, 0xFF (never in UTF-8)
_BINARY = np.zeros(256, dtype=bool)
_BINARY[[*range(0, 9), *range(14, 27), *range(28, 32), 0x7F, 0xFE, 0xFF]] = True
_BINARY_CLASS = re.compile(rb"[\x00-\x08\x0e-\x1a\x1c-\x1f\x7f\xfe\xff]")

NUMBER_RE = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf(?:inity)?)\b", re.IGNORECASE)


def has_binary(line: bytes) -> bool:
    """A line holding bytes that are not text (see the module docs)."""
    return _BINARY_CLASS.search(line) is not None


def decode_line(line: bytes) -> str:
    """A line's text: UTF-8, else Latin-1 (every byte a character)."""
    try:
        return line.decode("utf-8")
    except UnicodeDecodeError:
        return line.decode("latin-1")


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
    lines: Optional[Dict[int, bytes]] = field(default=None, repr=False)  # line number -> text, of the lines kept to quote
    cut: List[int] = field(default_factory=list)  # of the skipped: line numbers of data rows cut short
    key: bytes = b""                  # what every data row's shape is (row_values compares with it)
    decimal: str = "."                # the decimal point: "." or "," (a European spreadsheet)
    garbled: Dict[int, str] = field(default_factory=dict)  # line number -> why: binary bytes, too long
    labels: Counter = field(default_factory=Counter)  # label -> skipped lines printed with it ("Cal2")
    records: Optional[str] = None     # "ROS echo" when the rows are records between "---" lines
    text_columns: Dict[int, List[str]] = field(default_factory=dict, repr=False)  # column -> texts, of the label columns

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

    def line_text(self, number: int) -> str:
        """The text of line ``number`` (1-based), stripped: a line the table keeps (``lines``:
        the preamble, the header, the first lines skipped, the first row of each column that
        is not a finite number, ...)."""
        return decode_line(self.lines[number]).strip()  # type: ignore[index]

    def fields(self, row: int) -> List[str]:
        """The texts of the fields of one data row, one per column: a damaged row, or the first
        row of a column that is not a finite number (the rows a message quotes)."""
        if row in self.damaged:
            text = self.damaged[row].strip()
        else:
            text = self.line_text(int(self.line_numbers[row])) if self.lines is not None else ""
        if self.layout == "columns":
            return _split(text, self.delimiter)
        return NUMBER_RE.findall(text)

    def column_text(self, index: int) -> List[str]:
        """The texts of one column, one per row: a label column's (imucal's ``part``) as written,
        a column of numbers' as the numbers read."""
        if index in self.text_columns:
            return list(self.text_columns[index])
        return [f"{v:.17g}" for v in self.values[:, index]]

    def preamble(self) -> List[Tuple[int, str]]:
        """(line number, text) of the lines skipped before the first row that are kept: all but
        comments, up to their first MiB (a rate stated there: :func:`trical.timebase.preamble_timing`)."""
        first = int(self.line_numbers[0]) if self.rows else 0
        return [(k, self.line_text(k)) for k in itertools.takewhile(lambda k: k < first, self.skipped)
                if self.lines is not None and k in self.lines]

    def row_values(self, line: bytes) -> Optional[np.ndarray]:
        """One more line read as a data row of this table: its (ncols,) values (NaN where a
        field is not a number), or None when its shape is not the data rows' (the live reader
        classifies each line with it)."""
        values = np.full(self.ncols, np.nan)
        if self.decimal == ",":
            if not all(_THOUSANDS_DOT.fullmatch(token) for token in _DOTTED.findall(line)):
                return values  # a '.' that is not between thousands: damaged
            line = _decimal_point(line)
        shape = _trical.scan_text(line + b"\n")[0].split(b"\n")[0]
        label = _LABEL_RE.match(line)
        if _match_key(label.group(1) if label else b"", shape, self.layout) != self.key:
            return None
        text = decode_line(line).strip()
        if self.layout == "columns":
            fields = _split(text, self.delimiter)
            for j in self.numeric:
                values[j] = _number(fields[j]) if j < len(fields) else np.nan
        else:
            for j, text in zip(self.numeric, NUMBER_RE.findall(text)):
                values[j] = _number(text)
        return values

    def skipped_summary(self) -> str:
        """'skipped 38 non-data lines (15 Cal2: lines; lines 1-4, 4017, ...)', and the damaged
        lines; '' when there were none."""
        parts = []
        n = len(self.skipped)
        if n:
            shown = ", ".join(str(k) for k in self.skipped[:5]) + (", ..." if n > 5 else "")
            named = ", ".join(f"{c} {label}:" for label, c in sorted(self.labels.items(), key=lambda x: -x[1]))
            text = (f"skipped {n} non-data line{'s' if n != 1 else ''} ({named + ' lines; ' if named else ''}"
                    f"line{'s' if n != 1 else ''} {shown})")
            if self.cut:
                c = len(self.cut)
                shown = ", ".join(str(k) for k in self.cut[:5]) + (", ..." if c > 5 else "")
                text += f", {c} of them data rows cut short (line{'s' if c != 1 else ''} {shown})"
            parts.append(text)
        if self.garbled:
            g = sorted(self.garbled)
            why = ", ".join(sorted(set(self.garbled.values())))
            shown = ", ".join(str(k) for k in g[:5]) + (", ..." if len(g) > 5 else "")
            parts.append(f"{len(g)} damaged line{'s' if len(g) != 1 else ''} skipped ({why}: "
                         f"line{'s' if len(g) != 1 else ''} {shown})")
        return "; ".join(parts)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return float("nan")


# ---------------------------------------------------------------------------- bytes

def _too_long(label: str) -> InputFileError:
    return InputFileError(f"{label}: more than {MAX_INPUT_BYTES >> 20} MiB of text: not a log of readings "
                          "(endless input?); split it or keep every n-th line")


def _binary_lines(label: str, b: np.ndarray, offset: int = 0) -> np.ndarray:
    """The indices of the lines of b (bytes as uint8; lines end at LF or CR, the last may be
    unended) that hold binary bytes; refuses binary data: such lines more than a quarter of
    the lines, or binary bytes more than 5 % of the bytes (offset: of b's first byte, for the
    message)."""
    pos = np.flatnonzero(_BINARY[b])
    if pos.size == 0:
        return pos
    ends = np.flatnonzero((b == 10) | (b == 13))
    lines = ends.size + (0 if ends.size and ends[-1] == b.size - 1 else 1)
    hit = np.unique(np.searchsorted(ends, pos))
    if 4 * hit.size > lines or 20 * pos.size > b.size:
        raise InputFileError(
            f"{label}: not a text file (binary data: {hit.size} of {lines} line{'s' if lines != 1 else ''} hold "
            f"bytes that are not text, such as {int(b[pos[0]]):#04x} at byte {offset + int(pos[0])})")
    return hit


# ---------------------------------------------------------------------------- streaming

#: Bytes of a regular file read at a time by :func:`read_table` (after its first 64 KiB), and of
#: the spooled text read again (:class:`_Text`): the reader holds a few such pieces at a time,
#: never the input.
_BLOCK_BYTES = 1 << 20
#: a line of a shape that is neither blank nor a comment (shapes: blanks collapsed to one ' ')
_TEXT_LINE = re.compile(rb"(?m)^ ?[^ \n#]")


def _raw_pieces(label: str, fh: Any, regular: bool) -> Any:
    """The bytes of fh piece by piece, with the reader's guards as they arrive: a regular file's
    size; the first 64 KiB's binary bytes (a file's or a pipe's alike: the same bytes are judged
    the same way however they come; the rest by the whole text's rule, _Normalized.check; UTF-16
    by the UTF-8 they decode to); more than MAX_INPUT_BYTES."""
    if regular and os.fstat(fh.fileno()).st_size > MAX_INPUT_BYTES:
        raise _too_long(label)
    head = fh.read(65536)
    while not regular and head and len(head) < 65536:  # a pipe gives what it has: the same 64 KiB
        more = fh.read(65536 - len(head))
        if not more:
            break
        head += more
    _binary_lines(label, np.frombuffer(_utf16_head(head), dtype=np.uint8))
    total = len(head)
    if head:
        yield head
    while True:
        piece = fh.read(_BLOCK_BYTES if regular else _CHUNK_BYTES)
        if not piece:
            return
        total += len(piece)
        if total > MAX_INPUT_BYTES:
            raise _too_long(label)
        yield piece


class _Normalized:
    """What :func:`_text` makes of bytes that arrive piece by piece (UTF-8 only: UTF-16 input
    is read whole): :meth:`feed` returns the complete lines so far, each line holding binary
    bytes or longer than MAX_LINE_BYTES emptied (and put in ``garbled``); of a line in
    progress at most MAX_LINE_BYTES are held; :meth:`finish` ends the text and :meth:`check`
    refuses binary data by :func:`_binary_lines`'s rule over the whole text."""

    def __init__(self, label: str):
        self.label = label
        self.garbled: Dict[int, str] = {}
        self.lines = 0        # lines ended
        self.size = 0         # bytes of the text (garbled lines whole)
        self.binary = 0       # binary bytes
        self.hit = 0          # lines holding binary bytes
        self.first_binary: Optional[Tuple[int, int]] = None  # (byte, offset) of the first binary byte
        self._head: Optional[bytes] = b""  # the first bytes until there are three (a byte-order mark)
        self._cr = False      # the last piece ended with CR (CRLF split between pieces?)
        self._carry: List[bytes] = []  # the line in progress, while it is not too long
        self._carry_len = 0
        self._carry_bin = False

    def feed(self, piece: bytes) -> bytes:
        if self._head is not None:
            self._head += piece
            if len(self._head) < 3:
                return b""
            piece, self._head = self._head, None
            if piece.startswith(b"\xef\xbb\xbf"):
                piece = piece[3:]
        return self._normal(piece, False)

    def finish(self) -> bytes:
        out = b""
        if self._head is not None:
            piece, self._head = self._head, None
            out = self._normal(piece, True)
        elif self._cr:
            out = self._normal(b"", True)
        if self._carry_len or self.size == 0:  # an unended last line, or no text: a final newline
            out += self._lines(b"\n")
        return out

    def check(self) -> None:
        if self.binary and (4 * self.hit > self.lines or 20 * self.binary > self.size):
            value, offset = self.first_binary  # type: ignore[misc]
            raise InputFileError(
                f"{self.label}: not a text file (binary data: {self.hit} of {self.lines} "
                f"line{'s' if self.lines != 1 else ''} hold bytes that are not text, such as {value:#04x} at byte {offset})")

    def _normal(self, piece: bytes, last: bool) -> bytes:
        if self._cr:
            piece = b"\r" + piece
            self._cr = False
        if not last and piece.endswith(b"\r"):
            piece = piece[:-1]
            self._cr = True
        if b"\r" in piece:
            piece = piece.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
        return self._lines(piece) if piece else b""

    def _extend(self, segment: bytes, binary: bool) -> None:
        self._carry_bin = self._carry_bin or binary
        self._carry_len += len(segment)
        if self._carry_len > MAX_LINE_BYTES:
            self._carry = []  # too long: counted, not held
        else:
            self._carry.append(segment)

    def _end_line(self) -> bytes:
        self.lines += 1
        bad = self._carry_bin or self._carry_len > MAX_LINE_BYTES
        if self._carry_bin:
            self.hit += 1
            self.garbled[self.lines] = "binary bytes"
        if self._carry_len > MAX_LINE_BYTES:
            self.garbled[self.lines] = f"longer than {MAX_LINE_BYTES} bytes"
        line = b"" if bad else b"".join(self._carry)
        self._carry, self._carry_len, self._carry_bin = [], 0, False
        return line + b"\n"

    def _lines(self, piece: bytes) -> bytes:
        arr = np.frombuffer(piece, dtype=np.uint8)
        pos = np.flatnonzero(_BINARY[arr])
        if pos.size:
            if self.first_binary is None:
                self.first_binary = (int(arr[pos[0]]), self.size + int(pos[0]))
            self.binary += int(pos.size)
        self.size += len(piece)
        ends = np.flatnonzero(arr == 10)
        if ends.size == 0:
            self._extend(piece, bool(pos.size))
            return b""
        e0, hi = int(ends[0]), int(ends[-1]) + 1
        self._extend(piece[:e0], bool(pos.size) and int(pos[0]) < e0)
        out = [self._end_line()]
        if hi > e0 + 1:  # the lines that begin and end in this piece
            lo = e0 + 1
            block, ends = arr[lo:hi], ends[1:] - lo
            bpos = pos[(pos >= lo) & (pos < hi)] - lo
            n0 = self.lines + 1
            lengths = np.diff(ends, prepend=-1) - 1
            hit = np.unique(np.searchsorted(ends, bpos)) if bpos.size else bpos
            long = np.flatnonzero(lengths > MAX_LINE_BYTES)
            self.hit += int(hit.size)
            for i in hit.tolist():
                self.garbled[n0 + i] = "binary bytes"
            for i in long.tolist():
                self.garbled[n0 + i] = f"longer than {MAX_LINE_BYTES} bytes"
            self.lines += int(ends.size)
            if hit.size or long.size:
                drop = np.zeros(ends.size, dtype=bool)
                drop[hit] = True
                drop[long] = True
                keep = ~np.repeat(drop, lengths + 1)
                keep[ends] = True
                out.append(block[keep].tobytes())
            else:
                out.append(piece[lo:hi])
        if hi < len(piece):
            self._extend(piece[hi:], bool(pos.size) and int(pos[-1]) >= hi)
        return b"".join(out) if len(out) > 1 else out[0]


class _TextOnly:
    """Pass 1's question, block by block of the text: does any line hold a number? When none
    does, the file is refused as :func:`_table` refuses it (only text lines, every line damaged,
    empty), without holding it; ROS echoes and MotionCal lines (whose lines the reader
    rewrites) are read whole instead."""

    def __init__(self) -> None:
        self.number = False     # a line holds a number: the text is read whole (pass 2)
        self.text_line = False  # a line that is not blank nor a comment
        self.dashes = 0         # "---" (two or more: maybe a ROS echo)
        self.motioncal = False  # "Raw:" or "Uni:"

    def update(self, text: bytes) -> None:
        if self.number or not text:
            return
        shapes = _trical.scan_text(text)[0]
        if b"0" in shapes:
            self.number = True
            return
        self.dashes += text.count(b"---")
        self.motioncal = self.motioncal or b"Raw:" in text or b"Uni:" in text
        self.text_line = self.text_line or _TEXT_LINE.search(shapes) is not None

    def refuse(self, label: str, garbled: Dict[int, str]) -> None:
        """Raise what _table raises on a text without numbers (unless it may be rewritten)."""
        if self.number or self.dashes >= 2 or self.motioncal:
            return
        if self.text_line:
            raise InputFileError(f"{label}: no numeric data rows (only text lines)")
        if garbled:
            first = min(garbled)
            raise InputFileError(f"{label}: no data rows: every line is damaged (line {first}: {garbled[first]})")
        raise InputFileError(f"{label}: empty file (no data rows)")


class _Text:
    """A normalised text (:func:`_text`: LF line ends, a final newline) in blocks of whole
    lines, read as many times as the reader needs: held in memory (``data``), or spooled to a
    temporary file (``spool``: :func:`_spooled`). ``motioncal``: :func:`motioncal_label` of the
    text; ``separators``: its ``---`` lines (a ROS echo has two or more)."""

    def __init__(self, data: Optional[bytes], spool: Any = None, motioncal: Optional[bytes] = None,
                 separators: int = 0):
        self.data = data
        self.spool = spool
        self.motioncal = motioncal if data is None else motioncal_label(data)
        self.separators = separators

    def blocks(self) -> Iterator[bytes]:
        """The text in blocks of whole lines (one block when held)."""
        if self.spool is None:
            yield self.data  # type: ignore[misc]
            return
        self.spool.seek(0)
        carry: List[bytes] = []
        while True:
            piece = self.spool.read(_BLOCK_BYTES)
            if not piece:
                return
            cut = piece.rfind(b"\n") + 1
            if cut == 0:
                carry.append(piece)
                continue
            carry.append(piece[:cut])
            yield b"".join(carry)
            carry = [piece[cut:]] if cut < len(piece) else []

    def echo_rows(self) -> Optional["_Text"]:
        """The text of :func:`records_as_rows` of this one: a ROS echo's rows (held, or spooled
        block by block: :class:`RecordRows`), or None."""
        if self.spool is None:
            rows = records_as_rows(self.data)  # type: ignore[arg-type]
            return None if rows is None else _Text(rows)
        if self.separators < 2:
            return None
        counts = [echo_counts(block) for block in self.blocks()]
        if not is_echo(tuple(sum(c) for c in zip(*counts))):  # type: ignore[arg-type]
            return None
        spool = tempfile.TemporaryFile()
        try:
            rows = RecordRows()
            for block in self.blocks():
                spool.write(rows.feed(block))
            spool.write(rows.finish())
        except BaseException:
            spool.close()
            raise
        return _Text(None, spool)  # an echo's rows are no MotionCal print

    def close(self) -> None:
        if self.spool is not None:
            self.spool.close()


def _spooled(label: str, fh: Any, regular: bool) -> Tuple[_Text, Dict[int, str]]:
    """:func:`_text` of what fh holds, read piece by piece into a temporary file (the reader's
    later passes read it from there): a text without numbers is refused as it is read
    (:class:`_TextOnly`); UTF-16 text is read whole."""
    pieces = _raw_pieces(label, fh, regular)
    first = next(pieces, b"")
    if first.startswith((b"\xff\xfe", b"\xfe\xff")):  # UTF-16 (or noise like it): read whole, as before
        data, garbled = _text(label, first + b"".join(pieces))
        return _Text(data), garbled
    spool = tempfile.TemporaryFile()
    try:
        norm, scan = _Normalized(label), _TextOnly()
        kinds: Set[bytes] = set()
        separators = 0
        for out in _normalized(norm, itertools.chain((first,), pieces)):
            scan.update(out)
            if b"Raw:" in out or b"Uni:" in out:
                kinds.update(_MOTIONCAL_LINE.findall(out))
            separators += separator_lines(out)
            spool.write(out)
        norm.check()
        scan.refuse(label, norm.garbled)
    except BaseException:
        spool.close()
        raise
    return _Text(None, spool, _motioncal_kind(kinds), separators), norm.garbled


def _normalized(norm: _Normalized, pieces: Iterator[bytes]) -> Iterator[bytes]:
    """The complete lines of the pieces, normalised, and the end of the text."""
    for piece in pieces:
        yield norm.feed(piece)
    yield norm.finish()


def _read_text(source: Union[str, "os.PathLike[str]"]) -> Tuple[str, _Text, Dict[int, str]]:
    """(label, the :class:`_Text` of the file's or standard input's bytes, its damaged lines),
    read piece by piece (:func:`_spooled`); the caller closes the text."""
    if str(source) == "-":
        label = "<stdin>"
        if sys.stdin is None:
            raise InputFileError(f"{label}: standard input is closed")
        try:
            stream = getattr(sys.stdin, "buffer", None)  # a text stream without one (a test's StringIO)
            if stream is None:
                data, garbled = _text(label, sys.stdin.read().encode("utf-8"))
                return label, _Text(data), garbled
            return (label, *_spooled(label, stream, False))
        except InputFileError:
            raise
        except (OSError, ValueError) as exc:
            raise InputFileError(f"{label}: cannot read standard input ({exc})") from None
    label = str(source)
    if not os.path.exists(label):
        raise InputFileError(f"{label}: no such file")
    if os.path.isdir(label):
        raise InputFileError(f"{label}: is a directory, not a data file")
    try:
        with open(label, "rb") as fh:
            return (label, *_spooled(label, fh, stat.S_ISREG(os.fstat(fh.fileno()).st_mode)))
    except OSError as exc:
        raise InputFileError(f"{label}: cannot read ({exc.strerror or exc})") from None


def _utf16(data: bytes) -> bytes:
    """UTF-16 text with its byte-order mark (PowerShell's ``>``) as UTF-8; other data as it is
    (a serial log that starts with 0xFF 0xFE noise stays bytes: its decoded text is not text)."""
    if not data.startswith((b"\xff\xfe", b"\xfe\xff")) or len(data) % 2:
        return data
    try:
        text = data.decode("utf-16")
    except UnicodeDecodeError:
        return data
    if sum(ch < "\x80" for ch in text[:4096]) < 0.9 * min(len(text), 4096):
        return data
    return text.encode("utf-8")


def _utf16_head(head: bytes) -> bytes:
    """The first bytes of a text as the binary guard judges them: UTF-16's as the UTF-8 they decode to
    (:func:`_utf16`; a character the 64 KiB cut in two left out), other data as it is."""
    if not head.startswith((b"\xff\xfe", b"\xfe\xff")):
        return head
    cut = len(head) & ~1
    if cut >= 2:
        unit = head[cut - 2] | head[cut - 1] << 8 if head.startswith(b"\xff\xfe") else head[cut - 2] << 8 | head[cut - 1]
        cut -= 2 if 0xD800 <= unit < 0xDC00 else 0  # the first half of a surrogate pair
    return _utf16(head[:cut])


def _text(label: str, data: bytes) -> Tuple[bytes, Dict[int, str]]:
    """data as the reader scans it: UTF-16 as UTF-8, no byte-order mark, LF line ends (CRLF and
    CR made LF), a final newline; the lines holding binary bytes or longer than MAX_LINE_BYTES
    emptied and returned as {line number: why}. Binary data is refused."""
    data = _utf16(data)
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    if not data.endswith(b"\n"):
        data += b"\n"
    b = np.frombuffer(data, dtype=np.uint8)
    ends = np.flatnonzero(b == 10)
    garbled: Dict[int, str] = {int(i) + 1: "binary bytes" for i in _binary_lines(label, b)}
    lengths = np.diff(ends, prepend=-1) - 1
    for i in np.flatnonzero(lengths > MAX_LINE_BYTES).tolist():
        garbled[i + 1] = f"longer than {MAX_LINE_BYTES} bytes"
    if garbled:
        drop = np.zeros(ends.size, dtype=bool)
        drop[np.array(list(garbled), dtype=np.intp) - 1] = True
        keep = ~np.repeat(drop, lengths + 1)
        keep[ends] = True
        data = b[keep].tobytes()
    return data, garbled


# ---------------------------------------------------------------------------- shapes

#: a labelled print: "Raw:", "Cal2:", "X: " before a number
_LABEL_RE = re.compile(rb"[ \t]*([A-Za-z][A-Za-z0-9_]*)[ \t]*:(?=[ \t]*[-+.0-9])")
_LABELS_RE = re.compile(rb"(?m)^" + _LABEL_RE.pattern)


def _row_key(shape: bytes) -> bytes:
    """What data rows of one kind share: the shape without its outer blanks, and in delimited
    rows each field stripped, a field of words (a label: ``+X UP``, ``level``) one word."""
    s = shape.strip()
    for delim in (b",", b";", b"\t"):
        if delim in s:
            fields = [f.strip() for f in s.split(delim)]
            return delim.join(b"a" if b"a" in f and b"0" not in f and b"x" not in f else f for f in fields)
    return s


def _match_key(label: bytes, shape: bytes, layout: str) -> bytes:
    """The key a line of this shape (and label) matches the data rows with: its row key, without
    any blanks in key-value and tuple rows (whose spacing varies with the numbers)."""
    key = _row_key(shape)
    if layout != "columns":
        key = key.replace(b" ", b"")
    return label + b"\x00" + key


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


def _columns_layout(key: bytes) -> Optional[Tuple[Optional[str], List[bytes], str]]:
    """(delimiter, field kinds, decimal point) when the row key is delimited columns of one
    token each; numbers written with a decimal comma (``0,0`` between ``;``, tabs or blanks)
    are one field."""
    for delim, name in ((b",", ","), (b";", ";"), (b"\t", "\t")):
        if delim in key:
            fields = [f.strip() for f in key.split(delim)]
            while len(fields) > 1 and fields[-1] == b"":
                fields.pop()
            if all(f in (b"0", b"a", b"x", b"") for f in fields):
                return name, fields, "."
            break
    if b"0,0" in key:  # a European spreadsheet: 1,25;-3,5
        for delim, name in ((b";", ";"), (b"\t", "\t"), (None, None)):
            if delim is None or delim in key:
                fields = key.split(delim) if delim is not None else key.split()
                fields = [f.strip() for f in fields]
                while len(fields) > 1 and fields[-1] == b"":
                    fields.pop()
                if all(f in (b"0", b"a", b"x", b"", b"0,0") for f in fields):
                    return name, [b"0" if f == b"0,0" else f for f in fields], ","
                return None
    fields = key.split()
    if fields and all(f in (b"0", b"a", b"x") for f in fields):
        return None, fields, "."
    return None


_THOUSANDS_DOT = re.compile(rb"[-+]?\d{1,3}(?:\.\d{3})+(?:,\d+)?")
_DOTTED = re.compile(rb"[-+]?[\d.]*\.[\d.]*(?:,\d+)?")
_THOUSANDS_COMMA = re.compile(r"(?<![\d.])[-+]?\d{1,3}(?:,\d{3})+\.\d+")


def _decimal_point(text: bytes) -> bytes:
    """Numbers of a decimal-comma file in the C locale: 16.384,5 -> 16384.5."""
    return text.replace(b".", b"").replace(b",", b".")


def _decimal_comma_text(label: str, data: bytes, lines: _Lines, convert: np.ndarray, line_ends: np.ndarray,
                        base: int) -> bytes:
    """data with the numbers of the lines ``convert`` (a mask over the lines) in the C locale:
    ',' the decimal point, '.' only between groups of thousands (removed); a '.' anywhere else
    in those lines is refused: the numbers cannot be read one way (base: the index of data's
    first line in the text, for the message)."""
    arr = np.frombuffer(data, dtype=np.uint8)
    in_rows = np.repeat(convert, np.diff(line_ends, prepend=-1))
    dots = np.flatnonzero(in_rows & (arr == ord(".")))
    if dots.size:
        for i in np.unique(np.searchsorted(line_ends, dots)).tolist():
            text = decode_line(lines[i])
            us = _THOUSANDS_COMMA.search(text)
            if us:  # 1,234.5: ',' between thousands, not a decimal comma
                raise InputFileError(
                    f"{label}, line {base + i + 1}: the numbers have thousands separators ({us.group(0)!r}): "
                    f"save the file without thousands separators")
            for token in _DOTTED.findall(lines[i]):
                if not _THOUSANDS_DOT.fullmatch(token):
                    raise InputFileError(
                        f"{label}, line {base + i + 1}: {token.decode()!r} has a '.' in a file whose decimal point is ',' "
                        f"(1,25 for 1.25): a '.' can only separate groups of three digits (16.384,5); "
                        f"save the file with one decimal point")
    out = arr.copy()
    out[in_rows & (arr == ord(","))] = ord(".")
    return out[~(in_rows & (arr == ord(".")))].tobytes()



def _thousands_separators(label: str, lines: List[Tuple[int, bytes]]) -> None:
    """Refuse, with that cause, numbers with thousands separators in a file whose fields ','
    separates as well (16,384.25,-1,022.75): the fields cannot be told apart. lines: (index,
    text) of the data rows and rows cut short to look at."""
    hits = [(i, m.group(0)) for i, line in lines[:200] for m in [_THOUSANDS_COMMA.search(decode_line(line))] if m]
    if len(hits) * 2 >= min(len(lines), 200):
        i, example = hits[0]
        raise InputFileError(
            f"{label}, line {i + 1}: the numbers have thousands separators ({example!r}) and ',' also separates "
            f"the fields, so the fields cannot be told apart: save the file without thousands separators")


# ---------------------------------------------------------------------------- reading

def read_table(source: Union[str, "os.PathLike[str]"]) -> Table:
    """Read a file (or "-" for standard input) into its data rows. See the module docs."""
    label, text, garbled = _read_text(source)
    try:
        return _table_of_text(label, text, garbled)
    finally:
        text.close()


def table_from_bytes(label: str, data: bytes) -> Table:
    """:func:`read_table` on text already read (``label`` names it in messages)."""
    normal, garbled = _text(label, data)
    return _table_of_text(label, _Text(normal), garbled)


def _table_of_text(label: str, text: _Text, garbled: Dict[int, str]) -> Table:
    """The table of :func:`_text`'s text and damaged lines."""
    rows_text = text.echo_rows()
    if rows_text is not None:
        try:
            table = _table(label, rows_text, garbled, ".")
        finally:
            rows_text.close()
        table.records = "ROS echo"
        return table
    return _table(label, text, garbled, ".")


#: Bytes of text of the lines before the first data row that a table keeps (the preamble a
#: rate is read from: :meth:`Table.preamble`); comments are not kept.
_HEAD_BYTES = 1 << 20
#: Data rows and rows cut short whose text is kept to tell thousands separators (their first ones)
_SAMPLE_ROWS = 200


class _Block:
    """One block of whole lines as the reader sees it: the other MotionCal kind's lines made
    comments (``other_kind`` of them), every line's shape and keyed shape (a labelled print's
    label before its shape), the text of the numbers (the binding's ``scan_text``)."""

    def __init__(self, data: bytes, motioncal: Optional[bytes]):
        self.other_kind = 0
        if motioncal is not None:
            data, self.other_kind = _MOTIONCAL_OTHER[motioncal].subn(b"#", data)
        self.data = data
        shapes_blob, self.number_text = _trical.scan_text(data)
        self.shapes = shapes_blob.split(b"\n")[:-1]  # the data ends with a newline
        self.ends = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == 10)
        self.lines = _Lines(data, self.ends)
        self.line_label: Dict[int, bytes] = {}
        if b":" in shapes_blob:
            found = list(_LABELS_RE.finditer(data))
            if found:
                at = np.searchsorted(self.ends, np.fromiter((m.start() for m in found), dtype=np.int64, count=len(found)))
                self.line_label = {int(i): m.group(1) for i, m in zip(at.tolist(), found)}
        self.keyed = list(self.shapes)
        for i, name in self.line_label.items():
            self.keyed[i] = name + b"\x00" + self.shapes[i]


def _blocks(text: _Text) -> Iterator[Tuple[int, _Block]]:
    """(index of its first line, the block) of each block of the text."""
    base = 0
    for data in text.blocks():
        block = _Block(data, text.motioncal)
        yield base, block
        base += len(block.keyed)


class _Converted(_Text):
    """A decimal-comma text with its numbers in the C locale (:func:`_decimal_comma_text`),
    block by block: the lines ``convert`` says, by their keyed shape."""

    def __init__(self, label: str, text: _Text, convert: Dict[bytes, bool]):
        super().__init__(None, None, text.motioncal)
        self.label, self.text, self.convert = label, text, convert

    def blocks(self) -> Iterator[bytes]:
        for base, block in _blocks(self.text):
            convert = np.fromiter(map(self.convert.__getitem__, block.keyed), dtype=bool, count=len(block.keyed))
            yield _decimal_comma_text(self.label, block.data, block.lines, convert, block.ends, base)


def _table(label: str, text: _Text, garbled: Dict[int, str], decimal: str) -> Table:
    """The table of a normalised text; decimal "," when the numbers were made C-locale
    numbers already. Two passes over the text's blocks: the shapes are counted (which is the
    data rows' shape), then the rows are read; what is kept is the rows' numbers and the text
    of the few lines a message or the preamble may quote (``Table.lines``)."""
    motioncal = text.motioncal
    labels: Counter = Counter()
    counts: Counter = Counter()
    nlines = other_kind = 0
    for _, block in _blocks(text):
        counts.update(block.keyed)
        nlines += len(block.keyed)
        other_kind += block.other_kind
    if other_kind:  # the other kind's lines became comments: skipped and counted
        labels[("Uni" if motioncal == b"Raw" else "Raw")] = other_kind
    parts = {s: (s.split(b"\x00", 1) if b"\x00" in s else (b"", s)) for s in counts}
    stripped = {s: parts[s][1].strip() for s in counts}
    totals: Counter = Counter()
    for s, k in counts.items():
        totals[(parts[s][0], _row_key(parts[s][1]))] += k
    blank = sum(k for s, k in counts.items() if stripped[s] == b"")
    comment = sum(k for s, k in counts.items() if stripped[s].startswith(b"#"))
    if blank + comment == nlines:
        if garbled:
            first = min(garbled)
            raise InputFileError(f"{label}: no data rows: every line is damaged (line {first}: {garbled[first]})")
        raise InputFileError(f"{label}: empty file (no data rows)")
    candidates = [(k, key.count(b"0"), (name, key)) for (name, key), k in totals.items()
                  if b"0" in key and not key.startswith(b"#")]
    if not candidates:
        raise InputFileError(f"{label}: no numeric data rows (only text lines)")
    _, _, (data_label, best) = max(candidates)
    layout_cols = _columns_layout(best)
    toks = re.findall(rb"[0ax]", best)
    half = len(toks) // 2
    if (layout_cols is not None and layout_cols[0] is None and len(toks) % 2 == 0
            and toks[0::2] == [b"a"] * half and toks[1::2] == [b"0"] * half):
        layout_cols = None  # "Mx 144 My -270 Mz 415": key-value, not columns
    if layout_cols is not None:
        layout, (delimiter, kinds, point) = "columns", layout_cols
    else:
        delimiter, point = None, "."
        kinds = [k for k in toks if k == b"0"]
        layout = ("key-value" if len(toks) % 2 == 0 and toks[0::2] == [b"a"] * half
                  and toks[1::2] == [b"0"] * half else "tuple")
    key = _match_key(data_label, best, layout)
    match = {s: _match_key(parts[s][0], parts[s][1], layout) == key for s in counts}
    if point == "," and decimal == ".":
        # Read again with the numbers in the C locale: the data rows, and every line of numbers
        # only or with a decimal comma in it (damaged and cut rows), keep their line numbers.
        convert = {s: match[s] or (stripped[s] != b"" and (b"0,0" in stripped[s] or not re.search(rb"[ax]", stripped[s])))
                   for s in counts}
        return _table(label, _Converted(label, text, convert), garbled, ",")
    rows = _Rows(label, [k == b"0" for k in kinds], layout, delimiter, data_label, match, stripped, labels,
                 sum(k for s, k in counts.items() if match[s]), nlines - blank, other_kind)
    for base, block in _blocks(text):
        rows.read(base, block)
    return rows.table(key, decimal, garbled, blank, motioncal is not None)


class _Rows:
    """The second pass of :func:`_table`: the rows of the blocks, in order, with what is kept
    of the other lines (their line numbers; the text of the few that a message may quote)."""

    def __init__(self, label: str, numeric_kinds: List[bool], layout: str, delimiter: Optional[str],
                 data_label: bytes, match: Dict[bytes, bool], stripped: Dict[bytes, bytes], labels: Counter,
                 ndata: int, lines: int, other_kind: int):
        """lines: the lines that are not blank; other_kind: of them, the other MotionCal kind's."""
        self.label, self.layout, self.delimiter, self.data_label = label, layout, delimiter, data_label
        self.match, self.stripped, self.labels, self.ndata = match, stripped, labels, ndata
        self.total = lines - other_kind  # the lines a data row is counted among (less the header)
        # rows (data or damaged) are at most lines - (skipped - 1) and must be half of total - 1
        self.possible, self.hopeless_at = lines + 1, (lines - 1 - other_kind) / 2
        self.ncols = len(numeric_kinds)
        self.numeric = [j for j, k in enumerate(numeric_kinds) if k]
        self.text_columns: Dict[int, List[str]] = ({j: [] for j, k in enumerate(numeric_kinds) if not k}
                                                   if layout == "columns" else {})
        self.first: Optional[int] = None       # index of the first data row
        self.first_row: Optional[int] = None   # of the first row, data or damaged
        self.header: Optional[int] = None      # the last line before it that is not blank nor a comment
        self.head_bytes = 0
        self.skipped = array.array("q")  # their line numbers (8 bytes each)
        self.nskipped = 0
        self.after: Optional[int] = None       # the first skipped line after the first data row
        self.cut: List[Tuple[int, str]] = []
        self.ncut = 0
        self.cut_texts: List[Tuple[int, bytes]] = []
        self.row_texts: List[Tuple[int, bytes]] = []  # the first data rows
        self.quoted: Dict[int, bytes] = {}     # line number -> text
        self.nonfinite: Set[int] = set()       # columns with a row that is not a finite number kept
        self.values: List[np.ndarray] = []
        self.line_numbers: List[np.ndarray] = []
        self.damaged: Dict[int, str] = {}
        self.nrows = 0
        self.header_text = b""

    @property
    def hopeless(self) -> bool:
        """So many lines skipped that the rows cannot be half of the lines: refused (nothing
        more is kept)."""
        return self.possible - self.nskipped < self.hopeless_at

    def _skip(self, i: int, s: bytes, line: bytes) -> None:
        self.nskipped += 1
        if not self.hopeless:
            self.skipped.append(i + 1)
        if self.nskipped <= 2:
            self.quoted[i + 1] = line
        if self.first is not None and i > self.first and self.after is None:
            self.after = i + 1
            self.quoted[i + 1] = line
        if self.first_row is None and not s.startswith(b"#") and self.head_bytes + len(line) <= _HEAD_BYTES:
            self.head_bytes += len(line)
            self.quoted[i + 1] = line

    def read(self, base: int, block: _Block) -> None:
        layout, delimiter, ncols, numeric = self.layout, self.delimiter, self.ncols, self.numeric
        lines, keyed = block.lines, block.keyed
        n = len(keyed)
        is_data = np.fromiter(map(self.match.__getitem__, keyed), dtype=bool, count=n)
        data_rows = np.flatnonzero(is_data)
        if self.first is None and data_rows.size:
            self.first = base + int(data_rows[0])
        first = self.first
        damaged_rows: Dict[int, List[str]] = {}  # line index in the block -> fields
        for i in np.flatnonzero(~is_data).tolist():
            s = self.stripped[keyed[i]]
            if s == b"":
                continue
            g = base + i
            if self.first_row is None and data_rows.size and i > data_rows[0]:
                self.first_row = base + int(data_rows[0])
            line = lines[i]
            if s.startswith(b"#"):
                self._skip(g, s, line)
                continue
            if i in block.line_label and block.line_label[i] != self.data_label:
                self.labels[decode_line(block.line_label[i])] += 1
                self._header(g, line)
                self._skip(g, s, line)
                continue
            text = decode_line(line).strip()
            if layout == "columns":
                fields = _split(text, delimiter)
                if len(fields) == ncols:
                    parsed = sum(_is_number(fields[j]) for j in numeric)
                    if parsed * 2 >= len(numeric) and parsed > 0:
                        damaged_rows[i] = fields
                        if self.first_row is None:
                            self.first_row = g
                        continue
                elif b"0" in s and b"a" not in s and b"x" not in s and first is not None and g > first:
                    self._cut(g, line, f"{len(fields)} field{'s' if len(fields) != 1 else ''} where the data rows "
                                       f"have {ncols} (is the line cut short or is it a second header?)")
            elif b"a" not in s and b"x" not in s and b"0" in s and first is not None and g > first and s.count(b"0") != ncols:
                k = s.count(b"0")
                self._cut(g, line, f"{k} number{'s' if k != 1 else ''} where the data rows have {ncols} "
                                   "(is the line cut short?)")
            self._header(g, line)
            self._skip(g, s, line)
        if self.first_row is None and data_rows.size:
            self.first_row = base + int(data_rows[0])
        for i in data_rows[:max(0, _SAMPLE_ROWS - len(self.row_texts))].tolist():
            self.row_texts.append((base + i, lines[i]))
        if not self.hopeless:
            self._values(base, block, is_data, data_rows, damaged_rows)
        else:
            self.nrows += int(data_rows.size) + len(damaged_rows)

    def _header(self, g: int, line: bytes) -> None:
        """A line that is not blank nor a comment: the header while no row came yet."""
        if self.first_row is None:
            self.header, self.header_text = g, line

    def _cut(self, g: int, line: bytes, what: str) -> None:
        self.ncut += 1
        if len(self.cut) <= max(1, self.ndata // 100):
            self.cut.append((g + 1, what))
        if len(self.cut_texts) < _SAMPLE_ROWS:
            self.cut_texts.append((g, line))

    def _values(self, base: int, block: _Block, is_data: np.ndarray, data_rows: np.ndarray,
                damaged_rows: Dict[int, List[str]]) -> None:
        """The numbers of the block's rows, parsed in C: every byte that is not part of a number
        (and every byte of the other lines) becomes a space."""
        layout, delimiter, numeric, lines = self.layout, self.delimiter, self.numeric, block.lines
        rows = data_rows.astype(np.int64)
        if damaged_rows:
            rows = np.sort(np.concatenate([rows, np.fromiter(damaged_rows, dtype=np.int64)]))
        values = np.full((rows.size, self.ncols), np.nan)
        arr = np.frombuffer(block.number_text, dtype=np.uint8).copy()
        arr[~np.repeat(is_data, np.diff(block.ends, prepend=-1))] = ord(" ")
        k0 = len(numeric)
        try:
            flat = np.fromstring(arr.tobytes(), dtype=np.float64, sep=" ") if k0 else np.zeros(0)  # text mode: not deprecated
        except ValueError:  # a token that looked like a number is not one (numpy >= 2 raises)
            flat = np.zeros(0)
        del arr
        is_data_row = is_data[rows]
        if flat.size == data_rows.size * k0:
            values[np.ix_(is_data_row, numeric)] = flat.reshape(data_rows.size, k0)
        else:  # a token that looked like a number is not one (1.2.3): find it, line by line
            for r in np.flatnonzero(is_data_row).tolist():
                text = decode_line(lines[int(rows[r])])
                fields = _split(text.strip(), delimiter) if layout == "columns" else NUMBER_RE.findall(text)
                for col, j in enumerate(numeric):
                    try:
                        values[r, j] = float(fields[j] if layout == "columns" else fields[col])
                    except (ValueError, IndexError):
                        pass
        for r in np.flatnonzero(~is_data_row).tolist():
            i = int(rows[r])
            fields = damaged_rows[i]
            self.damaged[self.nrows + r] = decode_line(lines[i])
            for j in numeric:
                try:
                    values[r, j] = float(fields[j])
                except (ValueError, IndexError):
                    pass
        for j in set(numeric) - self.nonfinite:  # the first row of each column that is not a finite number
            bad = np.flatnonzero(~np.isfinite(values[:, j]))
            if bad.size:
                self.nonfinite.add(j)
                self.quoted[base + int(rows[bad[0]]) + 1] = lines[int(rows[bad[0]])]
        if self.text_columns:
            seen: Dict[str, str] = {}
            for i in rows.tolist():
                fields = _split(decode_line(lines[i]).strip(), delimiter)
                for j, texts in self.text_columns.items():
                    f = fields[j] if j < len(fields) else ""
                    texts.append(seen.setdefault(f, f))
        self.values.append(values)
        self.line_numbers.append(rows + base + 1)
        self.nrows += int(rows.size)

    def table(self, key: bytes, decimal: str, garbled: Dict[int, str], blank: int, motioncal: bool) -> Table:
        """The table read, or the error of a file that is not one (the checks that need every line)."""
        label, layout, delimiter, ncols, numeric = self.label, self.layout, self.delimiter, self.ncols, self.numeric
        first, total = self.first, self.total
        assert first is not None
        if self.ncut > max(1, self.ndata // 100):  # damage, not a pulled cable
            if delimiter in (",", None):  # None: also quoted fields ("30,356.00","31,375.10")
                _thousands_separators(label, (self.cut_texts + self.row_texts[:100])[:_SAMPLE_ROWS])
            line, what = self.cut[0]
            raise InputFileError(f"{label}, line {line}: {what}; {self.ncut} such lines")
        # The header: the last line before the first row (data or damaged) that is not blank or
        # a comment.
        names: Optional[List[str]] = None
        header_index: Optional[int] = None
        if self.header is not None:
            text = decode_line(self.header_text).strip()
            if layout == "columns":
                if delimiter is None:
                    text = re.sub(r"\s*[\[(<{][^\])>}]*[\])>}]", "", text)
                fields = _split(text, delimiter)
                if len(fields) == ncols and not any(_is_number(fields[j]) for j in numeric):
                    names = [f if f else str(j) for j, f in enumerate(fields)]
                    header_index = self.header
                elif delimiter == "," and not any(_is_number(f) for f in fields):  # a header of fewer fields
                    _thousands_separators(label, self.row_texts)
        if layout == "key-value":
            words = re.findall(r"(?<![\w.])[A-Za-z_\u0080-\uffff][\w\u0080-\uffff]*", decode_line(self.row_texts[0][1]))
            keys = [w for w in words if not _is_number(w)]
            if len(keys) == ncols and len(set(keys)) == ncols:
                names = keys
        skipped = self.skipped.tolist()
        self.skipped = array.array("q")
        if header_index is not None:
            skipped = [k for k in skipped if k != header_index + 1]
            total -= 1
            self.quoted[header_index + 1] = self.header_text
        if 2 * self.nrows < total:
            bad = self.after if self.after is not None else skipped[0]
            raise InputFileError(
                f"{label}: mostly not sensor data: {self.nrows} of {total} lines are data rows like line "
                f"{first + 1}; line {bad} is not: {decode_line(self.quoted[bad]).strip()[:60]!r}")
        if motioncal and names is None and ncols == len(MOTIONCAL_NAMES):
            names = list(MOTIONCAL_NAMES)
        values = np.concatenate(self.values) if len(self.values) > 1 else self.values[0]
        self.values = []
        line_numbers = np.concatenate(self.line_numbers) if len(self.line_numbers) > 1 else self.line_numbers[0]
        return Table(label, names, values, line_numbers, numeric, delimiter, layout, skipped, blank,
                     None if header_index is None else header_index + 1, self.damaged, self.quoted,
                     [line for line, _ in self.cut], key, decimal, garbled, self.labels, text_columns=self.text_columns)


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
    if b"Raw:" not in data and b"Uni:" not in data:  # (a quick pass before the regular expression)
        return None
    return _motioncal_kind(set(_MOTIONCAL_LINE.findall(data)))


def _motioncal_kind(kinds: Set[bytes]) -> Optional[bytes]:
    """The kind read of the MotionCal line kinds a text holds."""
    if b"Raw" in kinds:
        return b"Raw"
    return b"Uni" if kinds else None


def other_motioncal_kind(line: bytes, kind: bytes) -> bool:
    """A MotionCal line of the kind not read, when ``kind`` (b"Raw" or b"Uni") is read."""
    return _MOTIONCAL_OTHER[kind].match(line) is not None
