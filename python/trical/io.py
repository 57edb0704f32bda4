"""Reading sensor logs: CSV or whitespace-separated text, as real loggers write them.

A file is read as a block of rows that share one field count (the most common count in
the file). What comes before the first row of that block whose numeric columns all hold
numbers is preamble (``Fs,50.00``, ``Initialization time,60``, ``Logging Type,0``) and is
skipped; the line just before the block, when it has the block's field count, is the
header and names the columns. Lines starting with ``#`` and blank lines are skipped
anywhere. A column is numeric when most rows of the block hold a number in it; other
columns (text labels such as imucal's ``part``) are carried along and ignored.

Every problem is reported as an :class:`InputFileError` whose message is one line and
names the file and, where there is one, the line number.
"""

from __future__ import annotations

import math
import os
import sys
from collections import Counter
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

__all__ = ["InputFileError", "Table", "read_table", "read_samples", "parse_columns"]


class InputFileError(ValueError):
    """A file that cannot be read as sensor data; the message is one line."""


@dataclass
class Table:
    """The data block of a file: rows of fields with their line numbers."""

    source: str                      # the path as given, or "<stdin>"
    names: Optional[List[str]]       # header names, or None when the file has none
    rows: List[List[str]]            # the fields of each data row
    line_numbers: List[int]          # 1-based line number of each row in the file
    numeric: List[int]               # indices of the numeric columns
    delimiter: Optional[str]         # ",", ";", "\t" or None (any whitespace)
    skipped_preamble: List[int] = field(default_factory=list)  # line numbers skipped before the header

    @property
    def ncols(self) -> int:
        return len(self.rows[0]) if self.rows else (len(self.names) if self.names else 0)

    def column_label(self, index: int) -> str:
        if self.names is not None:
            return self.names[index]
        return str(index)


@dataclass
class Samples:
    """Three columns of a file as an (N, 3) float array, with where they came from."""

    data: np.ndarray                  # (N, 3) float64
    names: Tuple[str, str, str]       # column names (or their indices as text when no header)
    indices: Tuple[int, int, int]     # 0-based column indices in the file
    source: str
    line_numbers: np.ndarray          # (N,) line number of each reading
    table: Table

    def describe_columns(self) -> str:
        if self.table.names is not None:
            return ", ".join(f"{n} (#{i})" for n, i in zip(self.names, self.indices))
        return ", ".join(str(i) for i in self.indices) + " (0-based; the file has no header row)"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_text(source: Union[str, "os.PathLike[str]"]) -> Tuple[str, str]:
    """The text of a file, or of standard input for "-"; (label, text)."""

    if str(source) == "-":
        label = "<stdin>"
        try:
            data = sys.stdin.buffer.read()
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
                data = fh.read()
        except OSError as exc:
            raise InputFileError(f"{label}: cannot read ({exc.strerror or exc})") from None
    if b"\x00" in data[:65536]:
        raise InputFileError(f"{label}: not a text file (binary data)")
    for enc in ("utf-8-sig", "latin-1"):
        try:
            return label, data.decode(enc)
        except UnicodeDecodeError:
            continue
    raise InputFileError(f"{label}: not a text file")  # pragma: no cover (latin-1 decodes all)


def _choose_delimiter(lines: Sequence[str]) -> Optional[str]:
    """The field separator of the data, decided on the last lines (preamble may differ).

    Each candidate (comma, semicolon, tab, any whitespace) splits the last lines; the one
    under which most of them share one field count (of at least 2) wins, then the one giving
    more fields, then the earlier in that list (so "1, 2, 3" is comma-separated).
    """
    tail = lines[-50:]
    best, best_score = None, (-1.0, -1.0, -1)
    for delim in (",", ";", "\t", None):
        if delim is not None and sum(delim in ln for ln in tail) * 2 <= len(tail):
            continue
        counts = Counter(len(_split(ln, delim)) for ln in tail)
        count, freq = max(counts.items(), key=lambda kv: (kv[1], kv[0]))
        score = (float(count >= 2), freq / len(tail), count)
        if score > best_score:
            best, best_score = delim, score
    return best


def _split(line: str, delimiter: Optional[str]) -> List[str]:
    if delimiter is None:
        return line.split()
    fields = [f.strip() for f in line.split(delimiter)]
    while len(fields) > 1 and fields[-1] == "":  # a trailing separator ("1,2,3,")
        fields.pop()
    return fields


def read_table(source: Union[str, "os.PathLike[str]"]) -> Table:
    """Read a file (or "-" for standard input) into its data block. See the module docs."""
    label, text = _read_text(source)
    numbered = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        numbered.append((lineno, s))
    if not numbered:
        raise InputFileError(f"{label}: empty file (no data rows)")

    delimiter = _choose_delimiter([s for _, s in numbered])
    split = [(lineno, _split(s, delimiter)) for lineno, s in numbered]

    # The block's field count: the most common one (ties go to the count of the last line).
    counts = Counter(len(f) for _, f in split)
    top = max(counts.values())
    candidates = {c for c, k in counts.items() if k == top}
    nfields = len(split[-1][1]) if len(split[-1][1]) in candidates else max(candidates)

    same = [f for _, f in split if len(f) == nfields]
    # A column is numeric when at least as many rows hold numbers in it as not (the header
    # row not counted); label columns such as imucal's "part" hold no numbers at all.
    numeric = [j for j in range(nfields)
               if 2 * sum(_is_number(f[j]) for f in same) >= len(same) - 1]
    if not numeric:
        raise InputFileError(f"{label}: no numeric data rows (no column holds numbers in most rows)")

    def has_number(f: List[str]) -> bool:
        return any(_is_number(f[j]) for j in numeric)

    # The first data row: the first line with the block's field count whose numeric columns
    # all parse; a line just before it that holds some numbers there is a damaged data row
    # (reported below with its line number), not a header.
    start = next((pos for pos, (_, f) in enumerate(split)
                  if len(f) == nfields and all(_is_number(f[j]) for j in numeric)), None)
    if start is None:
        raise InputFileError(f"{label}: no numeric data rows (only text lines)")
    while start > 0 and len(split[start - 1][1]) == nfields and has_number(split[start - 1][1]):
        start -= 1

    names = None
    preamble_end = start
    if start > 0 and len(split[start - 1][1]) == nfields:
        names = split[start - 1][1]
        preamble_end = start - 1
    skipped = [lineno for lineno, _ in split[:preamble_end]]

    rows, line_numbers = [], []
    for lineno, f in split[start:]:
        if len(f) != nfields:
            raise InputFileError(
                f"{label}, line {lineno}: {len(f)} field{'s' if len(f) != 1 else ''} where the data "
                f"rows have {nfields} (is the line cut short or is it a second header?)")
        rows.append(f)
        line_numbers.append(lineno)

    if names is not None:
        names = [n if n else str(j) for j, n in enumerate(names)]
    return Table(label, names, rows, line_numbers, numeric, delimiter, skipped)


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
            return table.names.index(item)
        folded = [n.casefold() for n in table.names]
        if folded.count(item.casefold()) == 1:
            return folded.index(item.casefold())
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


def read_samples(source: Union[str, "os.PathLike[str]"],
                 columns: Union[None, str, Sequence[Union[str, int]]] = None,
                 table: Optional[Table] = None) -> Samples:
    """Read three columns of a file as an (N, 3) array of finite floats.

    ``columns``: three names or 0-based indices (a "x,y,z" string or a sequence); default:
    the first three numeric columns. Raises :class:`InputFileError` with a one-line message.
    """
    if table is None:
        table = read_table(source)
    items = parse_columns(columns)
    if items is None:
        if len(table.numeric) < 3:
            found = ", ".join(table.column_label(j) for j in table.numeric)
            raise InputFileError(
                f"{table.source}: {len(table.numeric)} numeric column"
                f"{'s' if len(table.numeric) != 1 else ''} ({found}); 3 are needed (x, y, z)")
        indices = table.numeric[:3]
    else:
        indices = [_resolve(table, it) for it in items]
        if len(set(indices)) != 3:
            raise InputFileError(
                f"{table.source}: --columns names the same column twice "
                f"({', '.join(table.column_label(j) for j in indices)})")

    n = len(table.rows)
    data = np.empty((n, 3), dtype=np.float64)
    for i, row in enumerate(table.rows):
        for col, j in enumerate(indices):
            text = row[j]
            try:
                value = float(text)
            except ValueError:
                what = "empty field" if text == "" else f"{text!r} is not a number"
                raise InputFileError(
                    f"{table.source}, line {table.line_numbers[i]}: {what} "
                    f"(column {table.column_label(j)})") from None
            if not math.isfinite(value):
                raise InputFileError(
                    f"{table.source}, line {table.line_numbers[i]}: {text} in column "
                    f"{table.column_label(j)} (readings must be finite numbers)")
            data[i, col] = value
    names = tuple(table.column_label(j) for j in indices)
    return Samples(data, names, tuple(indices), table.source,  # type: ignore[arg-type]
                   np.asarray(table.line_numbers, dtype=np.int64), table)
