"""The file reader's rules applied to lines as they arrive (a serial port, a pipe):
:class:`LineReader`.

The data's layout is learned by :func:`trical.table.table_from_bytes` from the first lines
that hold numbers (``learn`` of them; up to 10 times as many when some are garbage, then the
lines are unreadable). Until then at most the last 10 x ``learn`` lines (and
:data:`LineReader.MAX_PENDING_BYTES`) are held, the older ones counted as skipped: a banner or
prompts that never end hold no more memory than that, and the data lines that follow them soon
outnumber what is left of them. From then on each line
is a data row when its shape (the same C scan as for files) has the data rows' key
(:meth:`trical.table.Table.row_values`), and every other line is counted, never fatal:
``skipped`` (prompts, banners, the other MotionCal kind, another label's print such as
``Cal2:``), ``damaged`` (a data row with a field that is not a finite number, a line holding
binary bytes, a line longer than :data:`~trical.table.MAX_LINE_BYTES`).

Bytes go in through :meth:`LineReader.feed_bytes`, which cuts them into lines at LF, CR LF or
CR, whatever the chunks' boundaries, and keeps at most MAX_LINE_BYTES of a line that has not
ended: time and memory stay linear in the input.
"""

from __future__ import annotations

import re
from collections import deque
from typing import Any, Deque, Dict, Optional, Tuple

import numpy as np

from .columns import ColumnSpec, ColumnQuestion, Columns, choose_columns, parse_columns
from .table import (MAX_LINE_BYTES, InputFileError, Table, has_binary, motioncal_label, other_motioncal_kind,
                    table_from_bytes)

__all__ = ["LineReader"]

_LINE_END = re.compile(rb"\r\n|\r|\n")


class LineReader:
    """Lines in, readings out: :meth:`feed_bytes` (chunks as they arrive) or :meth:`feed`
    (one line); each returns a (k, 3) array of readings, k >= 0."""

    #: bytes of lines held while the layout is not learned yet
    MAX_PENDING_BYTES = 1 << 20

    def __init__(self, columns: ColumnSpec = None, sensor: Optional[str] = None, learn: int = 20,
                 label: str = "<serial>"):
        self.columns = parse_columns(columns)
        self.sensor = sensor
        self.learn = learn
        self.label = label
        self.lines = 0          # lines fed (blank ones too)
        self._learn_limit = 10 * learn  # lines held, and numeric lines that never form a table: unreadable
        self.readings = 0       # readings returned
        self.skipped = 0        # non-data lines (not counting blank ones)
        self.damaged = 0        # data rows with a field that is not a finite number, binary or overlong lines
        self.other_kind = 0     # of the skipped: MotionCal lines of the kind not read (Uni: beside Raw:)
        self.table: Optional[Table] = None   # the learned block
        self.chosen: Optional[Columns] = None
        self._pending: Deque[bytes] = deque()
        self._pending_bytes = 0
        self._numeric_lines = 0
        self._motioncal: Optional[bytes] = None
        self._partial = b""         # the line that has not ended yet (at most MAX_LINE_BYTES)
        self._overlong = False      # the line that has not ended is longer than that: dropped
        self._after_cr = False      # the last chunk ended with CR: an LF first is its CR LF
        self.bytes = 0              # bytes fed
        self._binary = False        # binary bytes came before the layout was learned

    @property
    def learned(self) -> bool:
        return self.table is not None

    @property
    def names(self) -> Optional[Tuple[str, str, str]]:
        """The columns read as x, y, z (their names, or indices as text), once learned."""
        return None if self.chosen is None else self.chosen.labels()

    @property
    def motioncal(self) -> Optional[str]:
        """"Raw" or "Uni" when the lines are MotionCal's (the kind read), else None."""
        return None if self._motioncal is None else self._motioncal.decode()

    def feed_bytes(self, chunk: bytes) -> np.ndarray:
        """Bytes as they arrived -> the readings of the lines they complete, shape (k, 3).
        InputFileError when MAX_PENDING_BYTES have come before the layout is learned, binary bytes
        among them, and at least 9 lines in 10 were binary or overlong, or none ended (/dev/zero,
        /dev/urandom, a binary protocol; a text line that does not end is only held in part)."""
        self.bytes += len(chunk)
        if self.table is None and not self._binary:
            self._binary = has_binary(chunk)
        if (self.table is None and self._binary and self.bytes > self.MAX_PENDING_BYTES
                and 10 * (self.lines - self.damaged) <= self.lines):
            raise InputFileError(f"{self.label}: {self.bytes} bytes, and {self.damaged} of their {self.lines} lines "
                                 "binary or overlong: not a text of sensor readings (binary data, or no line ends)")
        if self._after_cr and chunk.startswith(b"\n"):
            chunk = chunk[1:]
        self._after_cr = chunk.endswith(b"\r")
        pieces = _LINE_END.split(chunk)
        out = []
        for k, piece in enumerate(pieces):
            last = k == len(pieces) - 1
            if self._overlong:
                if last:
                    break
                self._overlong = False  # the overlong line ended here
                self.lines += 1
                self.damaged += 1
                continue
            if len(self._partial) + len(piece) > MAX_LINE_BYTES:
                self._partial = b""
                if last:
                    self._overlong = True
                    break
                self.lines += 1
                self.damaged += 1
                continue
            if last:
                self._partial += piece
                break
            line, self._partial = self._partial + piece, b""
            y = self.feed(line)
            if y.shape[0]:
                out.append(y)
        return np.vstack(out) if out else np.zeros((0, 3))

    def feed(self, line: bytes) -> np.ndarray:
        """One line (without or with its line end) -> its readings, shape (0, 3) or (k, 3)."""
        line = line.rstrip(b"\r\n")
        self.lines += 1
        if has_binary(line) or len(line) > MAX_LINE_BYTES:
            self.damaged += 1
            return np.zeros((0, 3))
        if self.table is None:
            self._pending.append(line)
            self._pending_bytes += len(line) + 1
            self._numeric_lines += _numeric(line)
            while len(self._pending) > self._learn_limit or self._pending_bytes > self.MAX_PENDING_BYTES:
                old = self._pending.popleft()
                self._pending_bytes -= len(old) + 1
                self._numeric_lines -= _numeric(old)
                self.skipped += 1
            if self._numeric_lines >= self.learn:
                return self._learn()
            return np.zeros((0, 3))
        return self._row(line)

    def finish(self) -> np.ndarray:
        """The end of the stream: the line that has not ended, and a layout learned from what
        is pending (fewer lines than ``learn``)."""
        out = []
        if self._overlong:
            self._overlong = False
            self.lines += 1
            self.damaged += 1
        elif self._partial.strip():
            y = self.feed(self._partial)
            if y.shape[0]:
                out.append(y)
        self._partial = b""
        if self.table is None and self._numeric_lines > 0:
            y = self._learn(final=True)
            if y.shape[0]:
                out.append(y)
        return np.vstack(out) if out else np.zeros((0, 3))

    def _learn(self, final: bool = False) -> np.ndarray:
        text = b"\n".join(self._pending) + b"\n"
        try:
            table = table_from_bytes(self.label, text)
            if table.records is not None:
                raise InputFileError(f"{self.label}: ROS echo records are read from a file: save the echo "
                                     f"(rostopic echo TOPIC > FILE) and run 'trical calibrate FILE'")
            chosen = choose_columns(table, self.columns, self.sensor)
        except ColumnQuestion:
            raise  # more lines would not tell which columns are meant
        except InputFileError:
            if final or self._numeric_lines >= self._learn_limit:
                raise
            self.learn = min(2 * self.learn, self._learn_limit)  # garbage among the first lines: wait for more
            return np.zeros((0, 3))
        self.table = table
        self.chosen = chosen
        self._motioncal = motioncal_label(text)
        self.skipped += len(table.skipped)
        self.damaged += len(table.garbled)
        if self._motioncal is not None:
            self.other_kind += sum(1 for line in self._pending if other_motioncal_kind(line, self._motioncal))
        data = table.values[:, list(chosen.indices)]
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
        if self._motioncal is not None and other_motioncal_kind(line, self._motioncal):
            self.skipped += 1
            self.other_kind += 1
            return none
        values = self.table.row_values(line)  # type: ignore[union-attr]
        if values is None:
            self.skipped += 1
            return none
        y = values[list(self.chosen.indices)]  # type: ignore[union-attr]
        if not np.isfinite(y).all():
            self.damaged += 1
            return none
        self.readings += 1
        return y.reshape(1, 3)

    def mapping(self) -> Optional[Dict[str, Any]]:
        """The input columns the readings came from (the parameters file's "input"), once learned."""
        return None if self.chosen is None else self.chosen.mapping()


def _numeric(line: bytes) -> int:
    """1 for a line LineReader learns from (one with a digit), else 0."""
    return 1 if re.search(rb"\d", line) else 0
