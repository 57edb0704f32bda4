"""ROS echoes as rows: ``rostopic echo`` (ROS 1) and ``ros2 topic echo`` (ROS 2) print one
message per record, ``key: value`` lines indented by nesting, records ended by ``---``::

    header:
      stamp:
        secs: 1600000000
        nsecs:  20000000
    magnetic_field:
      x: 2.2e-05
      y: -4.1e-06
      z: 4.3e-05
    magnetic_field_covariance: [0.0, 0.0, ...]
    ---

:func:`records_as_rows` turns them into a CSV text with the same line numbers: the first
record's first line becomes the header (the number leaves by their path, ``magnetic_field.x``;
a stamp's seconds and nanoseconds one column ``header.stamp [s]``), each record's second line
its row, every other line blank. Lists (covariances, ``- 0.0`` items) and strings are left out.
A record whose leaves differ from the first one's becomes a ``#`` comment line (skipped and
counted by the table reader).
"""

from __future__ import annotations

import re
from typing import List, Optional, Tuple

__all__ = ["RecordRows", "records_as_rows", "echo_counts", "is_echo", "separator_lines"]

_SEPARATOR = re.compile(rb"(?m)^---[ \t]*$")
_KEYED = re.compile(rb"(?m)^ *[A-Za-z_][A-Za-z0-9_]*:(?:[ \t].*)?$")
_ITEM = re.compile(rb"(?m)^ *- ")
_BLANK = re.compile(rb"(?m)^[ \t]*$")
_LINE = re.compile(rb"( *)([A-Za-z_][A-Za-z0-9_]*):[ \t]*(.*?)[ \t]*")
#: (seconds, nanoseconds) leaf names of a stamp: ROS 1's time, ROS 2's builtin_interfaces/Time
_STAMPS = ((b"secs", b"nsecs"), (b"sec", b"nanosec"))


def records_as_rows(data: bytes) -> Optional[bytes]:
    """The CSV text of an echo's records (see the module docs), or None when data is not an
    echo: at least two ``---`` lines, and nine in ten of its other lines ``key: value`` lines
    or list items."""
    if data.count(b"---") < 2 or not is_echo(echo_counts(data)):  # (bytes.count: a quick pass first)
        return None
    rows = RecordRows()
    return rows.feed(data) + rows.finish()


class RecordRows:
    """:func:`records_as_rows` of an echo given in blocks of whole lines (the caller has told it
    is one: :func:`is_echo` of the blocks' :func:`echo_counts` added up): :meth:`feed` returns
    the rows of the records a block completes, a line for each of their lines, and keeps the lines
    of the record it ends inside for the next; :meth:`finish` the last record's. What it holds is
    one record's lines, not the text."""

    def __init__(self) -> None:
        self.names: Optional[List[bytes]] = None  # the first record's leaves: the header
        self.carry: List[bytes] = []              # the lines of the record not ended yet

    def feed(self, block: bytes) -> bytes:
        lines = self.carry + block.split(b"\n")[:-1]  # a block ends with a newline
        ends = [i for i, line in enumerate(lines) if line.rstrip(b" \t") == b"---"]
        if not ends:
            self.carry = lines
            return b""
        self.carry = lines[ends[-1] + 1:]
        return self._rows(lines[:ends[-1] + 1], ends)

    def finish(self) -> bytes:
        lines, self.carry = self.carry, []
        return self._rows(lines, [])

    def _rows(self, lines: List[bytes], ends: List[int]) -> bytes:
        """The rows of the records of lines, ended at the separators ends (and at the end)."""
        out = [b""] * len(lines)
        for first, last in zip([0] + [i + 1 for i in ends], ends + [len(lines)]):
            record = lines[first:last]
            if not any(line.strip() for line in record):
                continue
            leaves = _leaves(record)
            if self.names is None and len(record) >= 2 and leaves:
                self.names = [name for name, _ in leaves]
                out[first] = b",".join(self.names)
            if len(record) < 2:
                continue
            if self.names is not None and [name for name, _ in leaves] == self.names:
                out[first + 1] = b",".join(value for _, value in leaves)
            else:
                out[first + 1] = b"# a record with other fields"
        return b"".join(line + b"\n" for line in out)


def echo_counts(data: bytes) -> Tuple[int, int, int, int]:
    """What tells an echo (:func:`is_echo`) in a text that ends with a newline: its ``---``
    lines, its ``key: value`` lines and list items, its blank lines and its lines; the counts
    of the pieces of a text cut between lines add up to the text's."""
    separators = separator_lines(data)
    structured = len(_KEYED.findall(data)) + len(_ITEM.findall(data))
    blank = len(_BLANK.findall(data)) - 1  # the empty match after the final newline
    return separators, structured, blank, data.count(b"\n")


def separator_lines(data: bytes) -> int:
    """The ``---`` lines of a text."""
    return len(_SEPARATOR.findall(data)) if b"---" in data else 0


def is_echo(counts: Tuple[int, int, int, int]) -> bool:
    """:func:`echo_counts` of an echo: at least two ``---`` lines, and nine in ten of the other
    lines that are not blank ``key: value`` lines or list items."""
    separators, structured, blank, lines = counts
    return separators >= 2 and structured >= 0.9 * (lines - blank - separators)


def _leaves(record: List[bytes]) -> List[Tuple[bytes, bytes]]:
    """(path, number text) of the record's number leaves, in order; a stamp's (secs, nsecs)
    as one leaf ``PATH [s]`` in seconds."""
    leaves: List[Tuple[bytes, bytes]] = []
    stack: List[Tuple[int, bytes]] = []
    for line in record:
        m = _LINE.fullmatch(line)
        if m is None:  # a list item, a separator, a blank line
            continue
        indent, key, value = len(m.group(1)), m.group(2), m.group(3)
        while stack and stack[-1][0] >= indent:
            stack.pop()
        if value == b"":
            stack.append((indent, key))
            continue
        try:
            float(value)
        except ValueError:  # a string (frame_id), a list (a covariance)
            continue
        leaves.append((b".".join([k for _, k in stack] + [key]), value))
    merged: List[Tuple[bytes, bytes]] = []
    for path, value in leaves:
        head, _, leaf = path.rpartition(b".")
        for secs, nsecs in _STAMPS:
            if leaf == nsecs and merged and merged[-1][0] == (head + b"." if head else b"") + secs:
                whole = merged.pop()[1]
                if whole.isdigit() and value.isdigit():
                    merged.append(((head or b"stamp") + b" [s]", whole + b"." + value.rjust(9, b"0")))
                else:
                    merged.append(((head or b"stamp") + b" [s]", whole))
                break
        else:
            merged.append((path, value))
    return merged
