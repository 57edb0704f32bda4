"""What the commands share: exit statuses, the one-line error, reading the inputs (readings,
a parameters file), running and judging a calibration, and the C header's prefix."""

from __future__ import annotations

import dataclasses
import datetime
import os
import re
import sys
import time
from typing import Any, Dict, Optional, Tuple

import click
import numpy as np

from .. import _trical
from ..calibration import calibrate
from ..errors import CalibrationError, InputError, RefusedError
from ..fieldmodel import FieldModelError, LocalField, local_field, parse_location
from ..io import Readings, read_readings
from ..result import Calibration
from ..table import InputFileError
from ..timebase import stated_rate
from ..units import input_unit_of
from .summary import format_summary

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_CALIBRATION = 3


class CLIError(Exception):
    """An error with its exit status and a one-line message."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code
        self.message = message


def one_line(text: object) -> str:
    """text on one line (its runs of white space, newlines too, as one space)."""
    return " ".join(str(text).split())



def load_samples(path: str, columns: Optional[str], *, sensor: Optional[str] = None, rate: Optional[float] = None,
                 calibration: Optional[Calibration] = None, params: str = "", option: str = "--columns") -> Readings:
    """read_readings with its errors as exit status 2; --rate overrides the file's rate; with a
    calibration (apply), its input columns unless --columns (``option``: the command's name for it);
    the file's doubts as warnings."""
    try:
        samples = read_readings(path, columns, sensor=sensor, params=params,
                                mapping=None if calibration is None else calibration.input_columns, option=option)
    except InputFileError as exc:
        raise CLIError(EXIT_INPUT, str(exc)) from None
    if rate is not None:
        samples = dataclasses.replace(samples, timing=stated_rate(rate, samples.timing))
    for w in samples.warnings:
        click.echo(f"trical: warning: {w}", err=True)
    return samples


def header_prefix(prefix: Optional[str], sensor: str) -> str:
    """--prefix, by default trical_<sensor>; a usage error unless it is a C identifier."""
    prefix = prefix or f"trical_{sensor}"
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", prefix):
        raise click.BadParameter("must be a C identifier (letters, digits and _, not starting "
                                 f"with a digit), got {prefix!r}", param_hint="'--prefix'")
    return prefix


def c_header_text(cal: Calibration, prefix: str, what: str) -> str:
    """cal's C header; exit 2 (the message starting with what) when a value does not fit a C float
    (--field 1e39, a parameters file's offset of 1e39)."""
    try:
        return cal.to_c_header(prefix)
    except ValueError as exc:
        raise CLIError(EXIT_INPUT, f"{what}: {one_line(exc)}") from None


def _check_enough(samples: Readings) -> None:
    need = _trical.MIN_SAMPLES
    n = samples.data.shape[0]
    if n < need:
        raise CLIError(
            EXIT_INPUT,
            f"{samples.source}: {n} reading{'s' if n != 1 else ''}; at least {need} are needed "
            f"(the offset model's parameters; the full model needs 9), ideally hundreds from many orientations")


def check_units(units: Optional[str], input_unit: Optional[str]) -> None:
    """--units and --input-unit together: a usage error unless they agree."""
    try:
        input_unit_of(units, input_unit)
    except ValueError as exc:
        raise click.UsageError(one_line(exc)) from None



def located_field(location: Optional[str], date: Optional[str], scale: bool, sensor: str) -> Optional[LocalField]:
    """--location and --date as the field model's field there (None without --location); usage errors
    for --date or --local-field alone, or an accelerometer; exit 2 (one line) without the extra."""
    if location is None:
        if date is not None or scale:
            raise click.UsageError(f"{'--date' if date is not None else '--local-field'} needs --location")
        return None
    if sensor != "mag":
        raise click.UsageError("--location is for a magnetometer (--sensor mag): the field model is the Earth's "
                               "magnetic field")
    try:
        lat, lon, alt = parse_location(location)
    except ValueError as exc:
        raise click.BadParameter(one_line(exc), param_hint="'--location'") from None
    day = None
    if date is not None:
        try:
            day = datetime.date.fromisoformat(date)
        except ValueError:
            raise click.BadParameter(f"expected a date YYYY-MM-DD, got {date!r}", param_hint="'--date'") from None
    try:
        return local_field(lat, lon, alt, day)
    except FieldModelError as exc:
        raise CLIError(EXIT_INPUT, f"--location: {one_line(exc)}") from None


def local_output(local: Optional[LocalField], scale: bool, field: float, output_unit: Optional[str]) -> Dict[str, Any]:
    """calibrate()'s field and output_unit: --local-field's (the model's strength in uT), else as given."""
    if not scale or local is None:
        return {"field": field, "output_unit": output_unit}
    if field != 1.0 or output_unit not in (None, "uT"):
        raise click.UsageError("--local-field sets --field (the model's strength) and --output-unit uT: give "
                               "either, not both")
    return {"field": local.strength_nT / 1000, "output_unit": "uT"}


def load_calibration(path: str):
    if path == "-":
        raise CLIError(EXIT_INPUT, "PARAMS.json must be a file (INPUT may be '-')")
    if not os.path.exists(path):
        raise CLIError(EXIT_INPUT, f"{path}: no such file")
    try:
        return Calibration.load(path)
    except (OSError, ValueError) as exc:
        raise CLIError(EXIT_INPUT, f"{path}: not a trical calibration file ({one_line(exc)})") from None



def paired(accel: Readings, mag: Readings, command: str) -> Tuple[Readings, Readings]:
    """The two sensors' readings of the lines both have (a line damaged in one sensor's columns
    drops from both, with a warning); exit 2 when fewer than half the lines are shared (``command``:
    what needs them, for the message)."""
    if np.array_equal(accel.line_numbers, mag.line_numbers):
        return accel, mag
    shared, ia, im = np.intersect1d(accel.line_numbers, mag.line_numbers, assume_unique=True, return_indices=True)
    most = max(accel.data.shape[0], mag.data.shape[0])
    if 2 * shared.size < most:
        raise CLIError(EXIT_INPUT, f"{accel.source}: the accelerometer's columns give {accel.data.shape[0]} readings, "
                                   f"the magnetometer's {mag.data.shape[0]}, on only {shared.size} common lines: "
                                   f"{command} needs both sensors on the same lines")
    dropped = most - shared.size
    click.echo(f"trical: warning: {accel.source}: {dropped} line{' holds' if dropped == 1 else 's hold'} one sensor's "
               f"readings only (a field damaged in the other's columns): left out of both", err=True)
    return accel.subset(ia), mag.subset(im)


def run_calibration(samples: Readings, sensor: str, method: Optional[str], *, force: bool = False,
                    require: str = "usable", **kwargs) -> Calibration:
    """trical.calibrate with its exceptions turned into CLIError (exit 3).

    A refused calibration exits 3 unless force; with require="good" a usable one does too.
    The summary goes to stdout either way, so that the user sees why.
    """
    _check_enough(samples)
    bar = ProgressBar()
    try:
        cal = calibrate(samples.data, sensor=sensor, method=method, force=force, progress=bar,
                            input_columns=samples.input_mapping(), **kwargs)
    except RefusedError as exc:
        bar.clear()
        click.echo(format_summary(exc.calibration, samples))
        raise CLIError(EXIT_CALIBRATION, f"{one_line(exc)}{columns_note(samples)} (--force writes it "
                                         "anyway)") from None
    except InputError as exc:
        raise CLIError(EXIT_CALIBRATION, f"calibration refused: {one_line(exc)}{columns_note(samples)}") from None
    except CalibrationError as exc:
        raise CLIError(EXIT_CALIBRATION, f"calibration failed: {one_line(exc)}{columns_note(samples)}") from None
    except ValueError as exc:  # an option's value (an empty --output-unit)
        raise CLIError(EXIT_INPUT, one_line(exc)) from None
    finally:
        bar.clear()
    if require == "good" and cal.verdict != "good" and not force:
        click.echo(format_summary(cal, samples))
        raise CLIError(EXIT_CALIBRATION, f"calibration is {cal.verdict}, not good (--require good): "
                       + "; ".join(x.message for x in cal.reasons))
    return cal


class ProgressBar:
    """The solver's progress on stderr, for solves longer than a second, only on a terminal.
    trical.calibrate calls it every few milliseconds (and turns Ctrl-C into KeyboardInterrupt
    then, so that the CLI exits 130 within a second, nothing written)."""

    def __init__(self) -> None:
        self.start = time.monotonic()
        self.shown = 0.0
        self.on = sys.stderr is not None and sys.stderr.isatty()

    def __call__(self, iteration: int, max_iterations: int) -> None:
        now = time.monotonic()
        if not self.on or now - self.start < 1.0 or now - self.shown < 0.1:
            return
        self.shown = now
        width = 30
        filled = int(width * iteration / max(max_iterations, 1))
        sys.stderr.write(f"\r  solving [{'#' * filled}{'.' * (width - filled)}] iteration {iteration} "
                         f"of at most {max_iterations}, {now - self.start:.0f} s (Ctrl-C stops)")
        sys.stderr.flush()

    def clear(self) -> None:
        if self.shown:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
            self.shown = 0.0


def warn_reasons(cal: Calibration) -> None:
    """Each reason of a usable (or forced) calibration as a warning on stderr."""
    for x in cal.reasons:
        click.echo(f"trical: warning: {x.code}: {x.message}", err=True)


def columns_note(samples: Readings) -> str:
    """' (columns used: ...; other columns with --columns)' for failure messages: the data may
    be fine and the columns wrong."""
    t = samples.table
    numeric = ", ".join(t.column_label(j) for j in t.numeric)
    return (f" (columns used: {', '.join(samples.names)} of the numeric columns {numeric}; "
            f"if these are not the sensor's x, y, z, choose them with --columns)")



def motion_window(samples: Readings, window: float) -> int:
    """Readings per block of the C core's motion measure (reason ``motion``): window seconds at the
    log's rate (--rate, a time column or a preamble line); 50 readings (0.5 s at 100 Hz) without
    one: the measure compares blocks of the same log with each other, so their length matters
    little."""
    hz = samples.rate
    # At most one more than the readings: a block longer than the log never fills (window * hz
    # may be 1e300, or overflow to inf).
    return 50 if hz is None else max(2, int(round(min(window * float(hz), samples.data.shape[0] + 1))))

