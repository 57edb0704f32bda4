"""Live capture: lines from a serial port (pyserial) or standard input, every raw byte logged as
it arrives, every reading into the C stream calibrator, and a terminal view of how much of the
sphere is covered.

    cap = Capture(sensor="mag")                      # a StreamCalibrator and a LineReader
    cap.feed(b"Raw:1,2,8192,0,0,0,310,-45,402\\n")   # bytes as they come; returns readings added
    cap.view()                                       # the current frame (text)

The lines are read by :class:`trical.live.LineReader`, the file reader's rules line by line
(MotionCal's ``Raw:``/``Uni:`` lines included); lines that are not data are counted. The map
bins the held readings' calibrated directions (the current calibration of the stream's subset)
into the C core's 106 equal-area cells (``_trical.coverage_cells``): one text row per band of
z, each cell as wide as its longitude span.
"""

from __future__ import annotations

import os
import select
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np

try:  # POSIX terminals; elsewhere the keys are not silenced (Ctrl-C still stops)
    import termios
except ImportError:  # pragma: no cover (Windows)
    termios = None

from . import _trical
from .errors import CalibrationError, InputError
from .live import LineReader
from .result import Calibration
from .stream import StreamCalibrator
from .table import MOTIONCAL_UNITS

__all__ = ["Capture", "coverage_map", "open_source", "Disconnected", "EndOfInput", "HIDE_CURSOR", "SHOW_CURSOR"]

#: the cells per band of z of the core's partition (src/coverage.c), north to south
BAND_CELLS = (1, 6, 12, 16, 18, 18, 16, 12, 6, 1)
HIDE_CURSOR, SHOW_CURSOR, HOME_CLEAR = "\x1b[?25l", "\x1b[?25h", "\x1b[H\x1b[J"
MAP_WIDTH = 72  # characters per band: 360 degrees of longitude


class Disconnected(Exception):
    """The source went away (cable pulled, the writer of a pty closed)."""


class EndOfInput(Disconnected):
    """Standard input ended (the logger piping in finished)."""


def coverage_map(directions: np.ndarray, width: int = MAP_WIDTH) -> List[str]:
    """Text rows of the equal-area map: '#' a cell holding a direction, '.' an empty one.

    One row per band of z (+z on top), longitude -180..180 degrees left to right. Each
    character is binned by the C core (the cell of the direction at its centre), so the map is
    the core's partition, not a second one.
    """
    hit = np.zeros(_trical.COVERAGE_CELLS, dtype=bool)
    if directions.shape[0]:
        hit[np.frombuffer(_trical.coverage_cells(np.ascontiguousarray(directions, dtype=np.float64)),
                          dtype=np.uint8)] = True
    edges = np.concatenate([[1.0], 1 - 2 * np.cumsum(BAND_CELLS) / _trical.COVERAGE_CELLS])
    z = 0.5 * (edges[:-1] + edges[1:])
    lon = np.radians(-180 + 360 * (np.arange(width) + 0.5) / width)
    rows = []
    for zb in z:
        r = np.sqrt(1 - zb * zb)
        grid = np.column_stack([r * np.cos(lon), r * np.sin(lon), np.full(width, zb)])
        cells = np.frombuffer(_trical.coverage_cells(np.ascontiguousarray(grid)), dtype=np.uint8)
        rows.append("".join("#" if hit[c] else "." for c in cells))
    return rows


class Capture:
    """The state of one capture: the reader, the stream, the counts and the latest calibration."""

    def __init__(self, sensor: str = "mag", columns: Any = None, capacity: Optional[int] = None,
                 calibrate_kwargs: Optional[Dict[str, Any]] = None, label: str = "<serial>"):
        self.sensor = sensor
        self.label = label
        self.reader = LineReader(columns, sensor=sensor, label=label)
        self.stream = StreamCalibrator(sensor, capacity=capacity)
        self.kwargs = dict(calibrate_kwargs or {})
        self.started = time.monotonic()
        self.calibration: Optional[Calibration] = None
        self.problem: Optional[str] = None   # why the live calibration is not there
        self.history: List[Any] = []         # (readings seen, calibration) of some updates, for settled()
        self._added_since = 0

    def feed(self, chunk: bytes) -> int:
        """Bytes as they arrived; complete lines go through the reader into the stream."""
        y = self.reader.feed_bytes(chunk)
        if y.shape[0]:
            self.stream.add(y)
        self._added_since += y.shape[0]
        return int(y.shape[0])

    def finish(self) -> int:
        """The end of the input: the last line without its line end, and what is still pending."""
        y = self.reader.finish()
        if y.shape[0]:
            self.stream.add(y)
        return int(y.shape[0])

    def update(self) -> Optional[Calibration]:
        """Calibrate the stream's subset again when readings came in (force: the verdict, even
        refused, is what the view shows)."""
        if self._added_since == 0 and (self.calibration is not None or self.problem is not None):
            return self.calibration
        self._added_since = 0
        if self.stream.count < _trical.STREAM_MIN_CAPACITY:
            self.problem = f"waiting for readings ({self.stream.count} of {_trical.STREAM_MIN_CAPACITY})"
            return self.calibration
        self.motioncal_unit()
        try:
            self.calibration = self.stream.calibrate(force=True, **self.kwargs)
            self.problem = None
            self._remember(self.stream.seen, self.calibration)
        except (InputError, CalibrationError) as exc:
            self.calibration = None
            self.problem = " ".join(str(exc).split())
        return self.calibration

    #: settled() compares the calibration with the one of SETTLE_SHARE as many readings seen
    SETTLE_SHARE = 0.75
    #: the updates remembered for it are at least this factor apart in readings seen
    SETTLE_SPACING = 1.01

    def _remember(self, seen: int, cal: Calibration) -> None:
        """Keep (seen, cal) for settled(), in bounded memory however long the capture runs: the
        update before it goes when it is within SETTLE_SPACING of the one before that (settled()
        then compares with one of at most 1 % fewer readings than SETTLE_SHARE), and the updates
        before the latest of SETTLE_SHARE as many readings are never compared again (about 30
        are kept)."""
        h = self.history
        h.append((seen, cal))
        if len(h) >= 3 and h[-2][0] < self.SETTLE_SPACING * h[-3][0]:
            del h[-2]
        earlier = [i for i, (n, _) in enumerate(h) if n <= self.SETTLE_SHARE * seen]
        if earlier:
            del h[:earlier[-1]]

    def settled(self) -> bool:
        """The settle rule of --until good: the live calibration is good, and the one made when
        three quarters as many readings had been seen differs from it by at most two of its
        standard errors in every entry, with the sphere covered (C: trical_stream_settled)."""
        cal = self.calibration
        if cal is None or cal.verdict != "good" or not self.history:
            return False
        seen = self.history[-1][0]
        earlier = [c for n, c in self.history if n <= self.SETTLE_SHARE * seen]
        return bool(earlier) and StreamCalibrator.settled(earlier[-1], cal)

    def motioncal_unit(self) -> Dict[str, Any]:
        """MotionCal lines say their unit (Raw: 0.1 uT and 1/8192 g, Uni: uT and m/s^2): it
        becomes the calibration's input unit unless one was given. Returns the keywords."""
        kind = self.reader.motioncal
        if kind is not None and self.kwargs.get("input_unit") is None and self.kwargs.get("units") is None:
            self.kwargs["input_unit"] = MOTIONCAL_UNITS[kind][self.sensor]
        return self.kwargs

    def view(self, width: int = MAP_WIDTH) -> str:
        """The frame: readings so far, the map, the fitted field, the verdict and its reasons."""
        r = self.reader
        secs = time.monotonic() - self.started
        lines = [f"trical capture ({self.sensor}): {self.stream.seen} readings in {secs:.0f} s, "
                 f"{r.lines} lines ({r.skipped} not data, {r.damaged} damaged), "
                 f"{self.stream.count} held of {self.stream.capacity}"]
        cal = self.calibration
        if cal is not None:
            u = cal.apply(self.stream.readings)
            n = np.linalg.norm(u, axis=1)
            u = u[n > 0] / n[n > 0, None]
            cov = cal.coverage or {}
            lines.append(f"coverage: {100 * cov.get('fraction', 0):.0f} % of {_trical.COVERAGE_CELLS} "
                         f"equal-area cells; {cov.get('missing') or 'every cell holds a reading'}")
        else:
            u = np.zeros((0, 3))
            cov = self.stream.coverage
            lines.append(f"coverage: {100 * cov['fraction']:.0f} % of {_trical.COVERAGE_CELLS} cells "
                         f"(about the readings' sphere fit)")
        lines.append("  +z " + "-" * width)
        for k, row in enumerate(coverage_map(u, width)):
            lines.append(f"     |{row}|")
        lines.append("  -z " + "-" * width + "  (longitude -180 .. 180 degrees, # = cell hit)")
        if cal is not None:
            unit = cal.input_unit or "input units"
            lines.append(f"field: {cal.field_magnitude:.6g} {unit} (fitted); magnitude error after "
                         f"{100 * float(cal.metrics.get('magnitude_rms_after', float('nan'))):.3g} %")
            lines.append(f"verdict: {cal.verdict.upper()}" + ("" if cal.reasons else " (no reason to doubt it)"))
            for x in cal.reasons:
                lines.append(f"  - {x.code}{' (refuses)' if x.refuses else ''}: {x.message}")
        else:
            lines.append(f"verdict: none yet: {self.problem or 'waiting for readings'}")
        lines.append("Enter or Ctrl-C stops")
        return "\n".join(lines)


# ---------------------------------------------------------------------------- the keyboard

def quiet_keys(fd: Optional[int]) -> Optional[list]:
    """Turn the echo of terminal fd off (Enter stops the capture; the keys are not drawn into
    the frame); returns the settings to restore, or None."""
    if fd is None or termios is None:
        return None
    saved = termios.tcgetattr(fd)
    quiet = termios.tcgetattr(fd)
    quiet[3] &= ~termios.ECHO
    termios.tcsetattr(fd, termios.TCSANOW, quiet)
    return saved


def restore_keys(fd: Optional[int], saved: Optional[list]) -> None:
    if fd is not None and saved is not None and termios is not None:
        termios.tcsetattr(fd, termios.TCSANOW, saved)


# ---------------------------------------------------------------------------- sources

class _FdSource:
    """Standard input (or any file descriptor): os.read when select says it is readable."""

    def __init__(self, fd: int, label: str):
        self.fd, self.label = fd, label

    def read(self, timeout: float) -> bytes:
        ready, _, _ = select.select([self.fd], [], [], timeout)
        if not ready:
            return b""
        try:
            data = os.read(self.fd, 65536)
        except OSError as exc:  # a pty whose other end closed: EIO
            raise Disconnected(f"{self.label}: {exc.strerror or exc}") from None
        if not data:
            raise EndOfInput(f"{self.label}: end of input")
        return data

    def close(self) -> None:
        pass


class _SerialSource:
    """A serial port through pyserial (the extra ``trical[capture]``), imported when a port is
    opened: reading standard input needs none."""

    def __init__(self, port: str, baud: int):
        self.label = port
        try:
            import serial
        except ImportError:
            raise OSError(f"{port}: reading a serial port needs pyserial: pip install 'trical[capture]' (in the "
                          f"repository: pip install '.[capture]'), or pipe the port into --port -") from None
        self.errors = (serial.SerialException, OSError)
        try:
            self.port = serial.Serial(port, baud, timeout=0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise OSError(f"{port}: cannot open ({' '.join(str(exc).split())})") from None

    def read(self, timeout: float) -> bytes:
        try:
            ready, _, _ = select.select([self.port.fileno()], [], [], timeout)
            if not ready:
                return b""
            data = self.port.read(self.port.in_waiting or 1)
        except self.errors as exc:
            raise Disconnected(f"{self.label}: {' '.join(str(exc).split())}") from None
        if not data:
            raise Disconnected(f"{self.label}: the device disconnected")
        return data

    def write(self, data: bytes) -> None:
        """Bytes to the device (trical send, capture --send); Disconnected when it has gone."""
        try:
            self.port.write(data)
            self.port.flush()
        except self.errors as exc:
            raise Disconnected(f"{self.label}: {' '.join(str(exc).split())}") from None

    def close(self) -> None:
        try:
            self.port.close()
        except Exception:  # pragma: no cover (closing a vanished port)
            pass


def open_source(port: str, baud: int):
    """'-' standard input, else a serial port (pyserial)."""
    if port == "-":
        return _FdSource(sys.stdin.fileno(), "<stdin>")
    return _SerialSource(port, baud)
