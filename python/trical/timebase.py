"""The sampling rate of a log: from its time column, a preamble line, or as stated (``--rate``).

A time column is found by its name (t, time, timestamp, stamp, time_ms, micros, ``t [s]``,
``header.stamp [s]``, ...). Its unit (s, ms, us, ns) is the name's when it says; else the
values': stamps since the Unix epoch (2001-2100) in seconds, milliseconds, microseconds or
nanoseconds, when the rate they give is one sensors log (a microsecond counter 20 minutes
after a reset is no epoch); else the steps': the unit that puts the rate nearest the middle of
what sensors log (0.5 Hz-10 kHz, on a log scale). The rate is one over the median time per
reading over windows of :data:`WINDOW` readings, so that readings stamped in bursts (a USB
packet of several, stamped on arrival) or a pause now and then give the rate the readings came
at.

:class:`Timing` says where the rate came from and warns when the spacing is uneven (the
10th-90th percentile range of the single steps more than half the time per reading) or the
rate is outside 0.5 Hz-10 kHz.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional, Tuple

import numpy as np

from .names import bare, name_unit, words

if TYPE_CHECKING:  # pragma: no cover
    from .table import Table

__all__ = ["Timing", "RATE_RANGE", "TIME_UNITS", "WINDOW", "time_name", "time_column", "column_timing",
           "preamble_timing", "stated_rate"]

#: readings per second that sensors log (Hz): a rate outside is warned about
RATE_RANGE = (0.5, 10000.0)
#: seconds per unit of a time column
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: readings per window of the rate's median
WINDOW = 16
#: a time stamp since the Unix epoch, in seconds: 2001-09-09 to 2099-12-04
_EPOCH = (1e9, 4.1e9)

_UNIT_NAMES = {"s": "s", "sec": "s", "secs": "s", "second": "s", "seconds": "s", "ms": "ms", "msec": "ms",
               "millis": "ms", "milliseconds": "ms", "us": "us", "\u00b5s": "us", "usec": "us", "micros": "us",
               "microseconds": "us", "ns": "ns", "nsec": "ns", "nanos": "ns", "nanoseconds": "ns"}
_TIME_WORDS = {"t", "time", "timestamp", "stamp", "ts", "clock", "elapsed", "tick", "ticks"}


def time_name(name: str) -> Tuple[bool, Optional[str]]:
    """(whether a column of this name is a time column, its unit when the name says): a name
    that starts or ends with t, time, timestamp, stamp, ts, clock or elapsed ("time",
    "header.stamp", "seconds_elapsed", "time_since_boot_ms"), such a word run into a unit
    ("timems", "tus"), or a unit word alone ("millis", "micros", "seconds"); the unit from
    brackets ("t [s]") or a unit word ("time_ms")."""
    ws = words(name)
    if not ws:
        return False, None
    flat = bare(name)
    if len(ws) == 1 and ws[0] in _UNIT_NAMES:
        return True, _UNIT_NAMES[ws[0]]
    joined = next((u for t in _TIME_WORDS for u in _UNIT_NAMES if flat == t + u), None)
    if joined is not None:
        return True, _UNIT_NAMES[joined]
    if ws[0] in _TIME_WORDS or ws[-1] in _TIME_WORDS:
        unit = _UNIT_NAMES.get(name_unit(name) or "") or next((_UNIT_NAMES[w] for w in ws if w in _UNIT_NAMES), None)
        return True, unit
    return False, None


def time_column(table: "Table") -> Optional[int]:
    """The first numeric column named as a time column, or None."""
    if table.names is None:
        return None
    return next((j for j in table.numeric if time_name(table.names[j])[0]), None)


def _duration(seconds: float) -> str:
    """'13 ms', '2.5 s', '500 us'."""
    if seconds >= 1:
        return f"{seconds:.3g} s"
    if seconds >= 1e-3:
        return f"{1e3 * seconds:.3g} ms"
    return f"{1e6 * seconds:.3g} us"


@dataclass(frozen=True)
class Timing:
    """Where a log's rate comes from, and what is doubtful about it."""

    rate: float                      # readings per second
    source: str                      # "time column t", "line 1 (Fs,100)", "--rate"
    unit: Optional[str] = None       # a time column's unit: "s", "ms", "us", "ns"
    unit_from: Optional[str] = None  # "name", "epoch" (the values are stamps since 1970) or "steps"
    step: Optional[float] = None     # seconds per reading (the median over WINDOW readings)
    steps: Optional[Tuple[float, float]] = None  # 10th and 90th percentile of the single steps, seconds
    warnings: Tuple[str, ...] = ()

    def describe(self) -> str:
        """'100 Hz from time column time (ns since the epoch; steps 9.8-10.2 ms)'."""
        text = f"{self.rate:.4g} Hz from {self.source}"
        if self.unit is not None:
            how = {"name": "", "epoch": " since the epoch", "steps": " by the size of its steps"}[self.unit_from or "name"]
            steps = ""
            if self.steps is not None:
                lo, hi = self.steps
                steps = f"; steps {_duration(lo)}" if hi - lo <= 0.02 * hi else f"; steps {_duration(lo)}-{_duration(hi)}"
            text += f" ({self.unit}{how}{steps})"
        return text

    @property
    def uneven(self) -> bool:
        """The 10th-90th percentile range of the single steps is wider than half the time per reading."""
        return self.step is not None and self.steps is not None and self.steps[1] - self.steps[0] > 0.5 * self.step


def _range_warning(rate: float, source: str, hint: str) -> Tuple[str, ...]:
    lo, hi = RATE_RANGE
    if lo <= rate <= hi:
        return ()
    return (f"the rate {rate:.3g} Hz from {source} is outside what sensors log ({lo:g} Hz-{hi / 1000:g} kHz): "
            f"{hint}",)


def column_timing(table: "Table", column: int) -> Tuple[Optional[np.ndarray], Optional[Timing], Tuple[str, ...]]:
    """(seconds since the first reading, the Timing, ()) of a time column; (None, None, why)
    when its values are not time stamps that advance."""
    name = table.column_label(column)
    t = table.values[:, column]
    if t.size < 3 or not np.isfinite(t).all():
        return None, None, ()
    steps = np.diff(t)
    if t[-1] <= t[0] or np.count_nonzero(steps < 0) > 0.01 * steps.size:
        return None, None, (f"column {name} is named as a time but does not increase: not used for the rate",)
    k = min(WINDOW, t.size - 1)
    per = float(np.median((t[k:] - t[:-k]) / k))
    if not per > 0:
        return None, None, (f"the time stamps of column {name} do not advance over {k} readings: not used for the rate",)
    unit = time_name(name)[1]
    unit_from = "name"
    if unit is None:  # stamps since the epoch, when the rate they give is one sensors log
        t0 = abs(float(t[0]))
        unit = next((u for u, s in TIME_UNITS.items() if _EPOCH[0] <= t0 * s <= _EPOCH[1]
                     and RATE_RANGE[0] <= 1.0 / (per * s) <= RATE_RANGE[1]), None)
        unit_from = "epoch"
    if unit is None:  # the unit that puts the rate nearest the middle of RATE_RANGE (log scale)
        middle = 0.5 * (math.log10(RATE_RANGE[0]) + math.log10(RATE_RANGE[1]))
        unit = min(TIME_UNITS, key=lambda u: abs(-math.log10(per * TIME_UNITS[u]) - middle))
        unit_from = "steps"
    scale = TIME_UNITS[unit]
    lo, hi = (float(v) * scale for v in np.percentile(steps, [10, 90]))
    timing = Timing(1.0 / (per * scale), f"time column {name}", unit, unit_from, per * scale, (lo, hi))
    warnings = _range_warning(timing.rate, timing.source,
                              "is the unit in its name right?" if unit_from == "name" else
                              f"check the time column's unit (taken as {unit} from its steps)")
    if timing.uneven:
        warnings += (f"the readings are unevenly spaced (time column {name}: 10 % of the steps are below "
                     f"{_duration(lo)}, 10 % above {_duration(hi)}): the rate {timing.rate:.4g} Hz is the median "
                     f"over {k} readings; --rate overrides it",)
    return (t - t[0]) * scale, dataclasses.replace(timing, warnings=warnings), ()


#: a preamble line that states the sampling rate: "Fs,100", "Sample rate: 204.8 Hz", "ODR = 50"
_RATE_RE = re.compile(r"(?i)^(?:fs|f_s|sample[ _-]?rate|sampling[ _-]?rate|sampling[ _-]?frequency|"
                      r"rate|odr|data[ _-]?rate)(?:\s*\[hz\])?\s*[,;:=\s]\s*([0-9]*\.?[0-9]+)\s*(?:hz)?$")


def preamble_timing(table: "Table") -> Optional[Timing]:
    """The rate a preamble line before the first data row states ("Fs,100", "Sample rate:
    204.8 Hz", "ODR = 50"), or None."""
    if table.lines is None or table.rows == 0:
        return None
    for k, text in table.preamble():
        m = _RATE_RE.match(text)
        if m:
            value = float(m.group(1))
            if value > 0 and math.isfinite(value):
                source = f"line {k} ({text})"
                return Timing(value, source, warnings=_range_warning(value, source, "give --rate"))
    return None


def stated_rate(rate: float, found: Optional[Timing], source: str = "--rate") -> Timing:
    """The rate the user states, which overrides what the file gives (``found``, said in the
    source when it differs by more than 1 %)."""
    text = source
    if found is not None and abs(found.rate - rate) > 0.01 * rate:
        text += f"; the file's {found.describe()}"
    return Timing(float(rate), text, warnings=_range_warning(float(rate), source, "is it right?"))
