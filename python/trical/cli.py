"""The ``trical`` command: calibrate, apply, report.

Exit status (DESIGN.md): 0 success; 2 bad usage or unreadable/invalid input (one line on
stderr, no traceback); 3 the calibration failed or was refused (the reason on stderr).
Outputs are written only on success, every one whole or none (write_all_atomic), never onto an
input whatever path names it (check_distinct).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import os
import re
import select
import sys
import stat
import tempfile
import time
from typing import Dict, List, Optional, Sequence, Tuple, Union

import click
import numpy as np

from . import _trical
from .calibration import (DEFAULT_METHODS, METHODS, MODELS, UNITS, Calibration, CalibrationError,
                          InputError, RefusedError, calibrate as api_calibrate)
from . import autopilot
from . import paramfiles
from . import capture as capture_mod
from . import flightlog
from . import report as report_mod
from . import send as send_mod
from .columns import ColumnQuestion
from .export import line_text
from .io import Readings, read_readings
from .static import detect_static
from .table import InputFileError
from .timebase import stated_rate
from .units import input_unit_of

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_CALIBRATION = 3

SENSOR_NAMES = {"accel": "accelerometer", "mag": "magnetometer"}

class CLIError(Exception):
    """An error with its exit status and a one-line message."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code
        self.message = message


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


# ---------------------------------------------------------------------------- files

def write_atomic(path: str, data: Union[str, bytes]) -> None:
    """Write one output (see :func:`write_all_atomic`)."""
    write_all_atomic({path: data})


def _open_descriptor(path: str) -> Optional[int]:
    """1 or 2 when path names this process's standard output or error (/dev/stdout, /dev/fd/1,
    /proc/self/fd/2, a link to them, or the file or pipe they are), else None."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    for fd in (1, 2):
        try:
            std = os.fstat(fd)
        except OSError:
            continue
        if (info.st_dev, info.st_ino) == (std.st_dev, std.st_ino) and not stat.S_ISREG(info.st_mode):
            return fd
    return None


def to_stdout(path: Optional[str]) -> bool:
    """True when the output path is standard output ('-', /dev/stdout, ...): the summary then
    goes to standard error."""
    return path == "-" or (path is not None and _open_descriptor(path) == 1)


def _write_stream(fd: int, raw: bytes) -> None:
    """raw to standard output (fd 1) or error (2), through Python's stream of it."""
    stream = sys.stdout if fd == 1 else sys.stderr
    if stream is None:
        raise CLIError(EXIT_INPUT, f"standard {'output' if fd == 1 else 'error'} is closed: nothing written")
    stream.flush()
    stream.buffer.write(raw)
    stream.flush()


def write_all_atomic(files: Dict[str, Union[str, bytes]]) -> None:
    """Write every output whole or none: each regular file goes to a temporary file in its
    folder first; then the outputs that are streams ('-' standard output, a pipe, a device such
    as /dev/stdout or /dev/full) are written; only when all of that succeeded are the temporary
    files renamed into place. A failure leaves no file changed (a stream already written to
    keeps what it received). A symbolic link keeps pointing where it did: its target is replaced,
    keeping its mode; a new file gets the umask's."""
    staged: List[Tuple[str, str]] = []
    streams: List[Tuple[str, bytes]] = []
    try:
        for given, data in files.items():
            raw = data.encode("utf-8") if isinstance(data, str) else data
            if given == "-":
                streams.append((given, raw))
                continue
            try:
                info: Optional[os.stat_result] = os.stat(given)
            except OSError:
                info = None
            if info is not None and not stat.S_ISREG(info.st_mode):
                streams.append((given, raw))
                continue
            path = os.path.realpath(given)
            folder = os.path.dirname(path)
            if not os.path.isdir(folder):
                raise CLIError(EXIT_INPUT, f"{given}: the folder {folder} does not exist")
            try:
                fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".",
                                           suffix=".tmp", dir=folder)
            except OSError as exc:
                raise CLIError(EXIT_INPUT, f"{given}: cannot write ({exc.strerror or exc})") from None
            staged.append((tmp, path))
            try:
                with os.fdopen(fd, "wb") as fh:
                    fh.write(raw)
                os.chmod(tmp, stat.S_IMODE(info.st_mode) if info is not None else 0o666 & ~_umask())
            except OSError as exc:
                raise CLIError(EXIT_INPUT, f"{given}: cannot write ({exc.strerror or exc})") from None
        for given, raw in streams:
            fd = 1 if given == "-" else _open_descriptor(given)
            try:
                if fd is not None:
                    _write_stream(fd, raw)
                else:
                    with open(given, "wb") as fh:
                        fh.write(raw)
            except BrokenPipeError:  # a reader that stopped early (| head): main() exits 0
                raise
            except OSError as exc:
                what = "standard output" if given == "-" else given
                raise CLIError(EXIT_INPUT, f"{what}: cannot write ({exc.strerror or exc})") from None
        for tmp, path in staged:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise CLIError(EXIT_INPUT, f"{path}: cannot write ({exc.strerror or exc})") from None
    finally:
        for tmp, _ in staged:
            if os.path.exists(tmp):
                try:
                    os.unlink(tmp)
                except OSError:  # pragma: no cover
                    pass


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _check_writable(path: Optional[str], what: str) -> None:
    """Fail before the (possibly long) calibration when an output cannot be written."""
    if path is None or path == "-":
        return
    try:
        info: Optional[os.stat_result] = os.stat(path)
    except OSError:
        info = None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise CLIError(EXIT_INPUT, f"{what} {path}: is a directory")
    if info is not None and not stat.S_ISREG(info.st_mode):  # a pipe or a device: written into
        if not os.access(path, os.W_OK):
            raise CLIError(EXIT_INPUT, f"{what} {path}: not writable")
        return
    folder = os.path.dirname(os.path.realpath(path))  # a link's target is replaced in its folder
    if not os.path.isdir(folder):
        raise CLIError(EXIT_INPUT, f"{what} {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise CLIError(EXIT_INPUT, f"{what} {path}: the folder {folder} is not writable")


def _identity(path: str, fd: int) -> Tuple[object, ...]:
    """What path names, links followed ('-': descriptor fd): ("file", device, inode) for a file or
    a pipe, ("device",) for a terminal or another device (reading from one and writing to it
    destroys nothing), ("new", its real path) for a path that does not exist yet."""
    try:
        info = os.fstat(fd) if path == "-" else os.stat(path)
    except OSError:
        return ("new", os.path.realpath(path)) if path != "-" else ("device",)
    if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode):
        return ("device",)
    return ("file", info.st_dev, info.st_ino)


def check_distinct(inputs: Dict[str, Optional[str]], outputs: Dict[str, Optional[str]]) -> None:
    """Exit 2 when an output is an input or another output, whatever path names it (a link, a
    hard link, /dev/stdin, /dev/fd/N, /proc/self/fd/N; '-' is standard input among the inputs,
    standard output among the outputs): writing it would destroy data. what -> path, None skipped."""
    seen = [(w, p, _identity(p, 0)) for w, p in inputs.items() if p is not None]
    for what, path in outputs.items():
        if path is None:
            continue
        ident = _identity(path, 1)
        for other, other_path, other_ident in seen:
            if ident == other_ident and ident != ("device",):
                shown = "(standard input)" if other_path == "-" else other_path
                raise CLIError(EXIT_INPUT, f"{what} {path} is the same file as {other} {shown}: "
                                           "it would be overwritten; give another name")
        seen.append((what, path, ident))


def load_samples(path: str, columns: Optional[str], *, sensor: Optional[str] = None, rate: Optional[float] = None,
                 calibration: Optional[Calibration] = None, params: str = "") -> Readings:
    """read_readings with its errors as exit status 2; --rate overrides the file's rate; with a
    calibration (apply), its input columns unless --columns; the file's doubts as warnings."""
    try:
        samples = read_readings(path, columns, sensor=sensor, params=params,
                                mapping=None if calibration is None else calibration.input_columns)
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
        raise CLIError(EXIT_INPUT, f"{what}: {_one_line(exc)}") from None


def _check_enough(samples: Readings) -> None:
    need = _trical.MIN_SAMPLES
    n = samples.data.shape[0]
    if n < need:
        raise CLIError(
            EXIT_INPUT,
            f"{samples.source}: {n} reading{'s' if n != 1 else ''}; at least {need} are needed "
            f"(the offset model's parameters; the full model needs 9), ideally hundreds from many orientations")


# ---------------------------------------------------------------------------- calibration

def run_calibration(samples: Readings, sensor: str, method: Optional[str], *, force: bool = False,
                    require: str = "usable", **kwargs) -> Calibration:
    """trical.calibrate with its exceptions turned into CLIError (exit 3).

    A refused calibration exits 3 unless force; with require="good" a usable one does too.
    The summary goes to stdout either way, so that the user sees why.
    """
    _check_enough(samples)
    bar = ProgressBar()
    try:
        cal = api_calibrate(samples.data, sensor=sensor, method=method, force=force, progress=bar,
                            input_columns=samples.input_mapping(), **kwargs)
    except RefusedError as exc:
        bar.clear()
        click.echo(format_summary(exc.calibration, samples))
        raise CLIError(EXIT_CALIBRATION, f"{_one_line(exc)}{columns_note(samples)} (--force writes it "
                                         "anyway)") from None
    except InputError as exc:
        raise CLIError(EXIT_CALIBRATION, f"calibration refused: {_one_line(exc)}{columns_note(samples)}") from None
    except CalibrationError as exc:
        raise CLIError(EXIT_CALIBRATION, f"calibration failed: {_one_line(exc)}{columns_note(samples)}") from None
    except ValueError as exc:  # an option's value (an empty --output-unit)
        raise CLIError(EXIT_INPUT, _one_line(exc)) from None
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


def unit_labels(cal) -> Tuple[str, str]:
    """(input unit, output unit) as shown to people."""
    unit_in = cal.input_unit or "input units"
    unit_out = cal.output_unit
    if not unit_out:
        unit_out = "field" if float(cal.field) == 1.0 else "output units"
    return unit_in, unit_out


def field_text(cal) -> str:
    """'field = 9.80665 m/s^2', or for the default unit 'field = 1 (output in units of the field)'."""
    _, unit_out = unit_labels(cal)
    if unit_out == "field":
        return f"field = {float(cal.field):g} (output in units of the field)"
    return f"field = {float(cal.field):g} {unit_out}"


def _fmt_matrix_rows(rows: np.ndarray, indent: str) -> List[str]:
    rows = np.atleast_2d(rows)
    texts = [[f"{v:.6g}" for v in row] for row in rows]
    width = max(len(t) for row in texts for t in row)
    return [indent + "  ".join(t.rjust(width) for t in row) for row in texts]


def _with_se(values: np.ndarray, se: Optional[np.ndarray], indent: str) -> List[str]:
    """Rows of 'value +- se' columns, aligned."""
    values = np.atleast_2d(values)
    se = None if se is None else np.atleast_2d(se)
    texts = [[f"{v:.6g}" + ("" if se is None else f" +- {e:.2g}") for v, e in
              zip(row, se[i] if se is not None else row)] for i, row in enumerate(values)]
    width = max(len(t) for row in texts for t in row)
    return [indent + "  ".join(t.rjust(width) for t in row) for row in texts]


def _fit_lines(cal: Calibration) -> List[str]:
    """What the whole-log judgment measured (C: consistency.c, motion.c, weights.c), as summary lines:
    the robust fit's rejections, the parts of the log compared in time order, the accelerometer's
    motion."""
    m = cal.metrics
    lines = []
    n = int(m.get("samples") or 0)
    unique = m.get("unique_samples")
    repeats = n - cal.rejected - int(unique) if unique is not None else 0
    if repeats > 0.01 * n:  # a few are chance (a coarse sensor at rest)
        lines.append(f"  repeats: {repeats} readings repeat the one before exactly and count once (a logger "
                     "faster than its sensor)")
    if cal.robust:
        lines.append(f"  robust: {cal.rejected} readings ({100 * cal.rejected / max(n, 1):.2g} %) given weight 0; "
                     "the calibration is the others'")
    cons = cal.consistency
    rho = float(m.get("autocorrelation", 0.0))
    corr = (f"; residuals correlated in time (lag 1: {rho:.2f}), the standard errors widened "
            f"{np.sqrt((1 + rho) / (1 - rho)):.2g}x" if rho > 0 else "")
    if cons is None:
        lines.append("  time:   the parts of the log were not compared (too few readings, or no time order)" + corr)
    elif cons["disagreement"] == 0:
        lines.append(f"  time:   {cons['parts']} parts of the log in time order agree within their noise" + corr)
    else:
        lines.append(f"  time:   readings {cons['first_reading'] + 1}-{cons['last_reading'] + 1} fit a calibration of "
                     f"their own {100 * cons['disagreement']:.2g} % of the field better (of {cons['parts']} parts)"
                     + corr)
    if cal.sensor == "accel" and float(m.get("noise", 0.0)) > 0:
        lines.append(f"  motion: |calibrated| varies {100 * float(m['motion_rms']):.2g} % of the field beyond its "
                     f"{100 * float(m['noise']):.2g} % noise among readings of one direction "
                     f"({float(m['motion']):.3g}x the noise)")
    return lines


def format_summary(cal: Calibration, samples: Optional[Readings] = None) -> str:
    """The human summary that ``trical calibrate`` prints: the verdict and its reasons first,
    then M and b with one standard error, the fitted field, coverage, errors, the solver."""
    unit_in_many, unit_out = unit_labels(cal)
    unit_in_one = "input unit" if unit_in_many == "input units" else unit_in_many
    fld = float(cal.field)
    sensor = SENSOR_NAMES.get(cal.sensor, cal.sensor)
    m = cal.metrics
    n = int(m.get("samples", samples.data.shape[0] if samples is not None else 0))
    lines = [f"trical: {sensor} ({cal.sensor}) calibration, method {cal.method}, model {cal.model}, {n} readings"]
    if samples is not None:
        lines.append(f"  input:  {samples.source}, columns {samples.describe_columns()}")
        lines.append(f"  read:   {samples.describe_reading()}")
    verdict = (cal.verdict or "unknown").upper()
    lines.append(f"  verdict: {verdict}" + ("" if cal.reasons else " (no reason to doubt it)"))
    for x in cal.reasons:
        lines.append(f"    - {x.code}{' (refuses)' if x.refuses else ''}: {x.message}")
    if cal.model != "full":
        why = {"diagonal": "a scale per axis and the offset, no cross-coupling (any the sensor has stays in "
                           "the output",
               "offset": "the offset and one radius (the sensor's scale and cross-coupling errors stay in "
                         "the output"}[cal.model]
        auto = cal.settings is not None and cal.settings.get("model") == "auto"
        why += ("; these readings cannot show them, and the magnitude error below is only in their directions)"
                " (auto: the readings do not determine the larger models)" if auto else ")")
        lines.append(f"  model:  {cal.model}: {why}")
    lines.append(f"  calibrated = field * M @ (raw - b), {field_text(cal)}")
    lines.append(f"  offset b [{unit_in_many}], +- one standard error:")
    lines += _with_se(np.asarray(cal.offset, dtype=float)[None, :],
                      None if cal.uncertainty_offset is None else cal.uncertainty_offset[None, :], "    ")
    matrix = np.asarray(cal.matrix, dtype=float)
    se = cal.uncertainty_matrix
    if fld == 1.0:
        lines.append(f"  matrix M [{unit_out} per {unit_in_one}], {cal.canonical}, +- one standard error:")
        lines += _with_se(matrix, se, "    ")
    else:
        lines.append(f"  field * M [{unit_out} per {unit_in_one}], {cal.canonical}, +- one standard error "
                     f"(the JSON's matrix is M, without the field):")
        lines += _with_se(fld * matrix, None if se is None else fld * se, "    ")
    if cal.field_magnitude is not None:
        lines.append(f"  fitted field magnitude: {cal.field_magnitude:.6g} {unit_in_many} "
                     f"(mean semi-axis of the fitted ellipsoid)")
    if cal.coverage is not None:
        cov = cal.coverage
        missing = cov["missing"] or "every cell holds a reading"
        lines.append(f"  coverage: {100 * cov['fraction']:.0f} % of {cov['cells']} equal-area cells of the sphere; "
                     f"{missing}")
    lines += _fit_lines(cal)
    before = 100.0 * float(m.get("magnitude_rms_before", float("nan")))
    after = 100.0 * float(m.get("magnitude_rms_after", float("nan")))
    if cal.before_comparable is False:
        ratio = (" (before is not comparable: the offset is many times the field, so |raw| hardly varies as "
                 "the sensor turns; the verdict does not compare them)")
    elif after > 0 and before / after >= 1.05:
        ratio = f", {before / after:.3g}x smaller"
    elif after > 0 and before / after > 0.95:
        ratio = ", about the same"
    elif after > 0:
        ratio = f", WORSE: {after / before:.3g}x larger"
    else:
        ratio = ""
    lines.append(f"  magnitude error, RMS of |calibrated|/field - 1: before {before:.3g} %, "
                 f"after {after:.3g} %{ratio}")
    converged = "converged" if cal.converged else "NOT converged"
    lines.append(f"  solver: {converged} after {cal.iterations} iteration"
                 f"{'s' if cal.iterations != 1 else ''} (stop: {cal.stop_reason}); "
                 f"condition number of M {float(m.get('condition_number', float('nan'))):.4g}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------- click plumbing

def _parse_field(ctx, param, value):
    if value is None:
        return value
    if not (math.isfinite(value) and value > 0):
        raise click.BadParameter(f"must be a positive finite number, got {value:g}")
    return value


_METHOD_HELP = {
    "paper": "Algorithm 1 of the paper, gradient descent on J (eq. 11); thousands of iterations",
    "quartic": "the same descent on J0 (eq. 7), the paper's baseline",
    "ellipsoid": "the closed-form algebraic ellipsoid fit alone",
    "gn": "Levenberg-Marquardt on sum (|M (y - b)| - 1)^2, a handful of iterations",
    "ml": "maximum likelihood for eq. 6",
}


def _method_option(help_extra: str = ""):
    methods = METHODS
    described = "; ".join(f"{m} ({_METHOD_HELP[m]})" if m in _METHOD_HELP else m for m in methods)
    return click.option(
        "--method", type=click.Choice(methods), default=None,
        help=f"Solver: {described}. Default: " +
             ", ".join(f"{m} for {s}" for s, m in sorted(DEFAULT_METHODS.items())) + ". " +
             help_extra + "Example: --method paper")


_columns_option = click.option(
    "--columns", metavar="X,Y,Z", default=None,
    help="The three columns holding x, y, z, in that order: names from the header row or 0-based "
         "indices, comma-separated. Default: the columns the header names for the sensor (mx, mag_x, "
         "magX, x, x_mean, ...), put in x, y, z order by their names; without names the first three "
         "of three to five numeric columns, and for six or more a question (exit 2) that lists the "
         "candidates. Example: --columns mx,my,mz  or  --columns 3,4,5")
_sensor_option = click.option(
    "--sensor", type=click.Choice(["accel", "mag"]), required=True,
    help="accel (accelerometer: starts from M = I) or mag (magnetometer: starts from the "
         "algebraic ellipsoid fit). Example: --sensor mag")
_field_option = click.option(
    "--field", type=float, default=1.0, show_default=True, callback=_parse_field, metavar="F",
    help="Magnitude the calibrated output should have: 1 for unit vectors, 9.80665 for m/s^2, "
         "the local field strength in uT. Example: --field 9.80665")
_input_unit_option = click.option(
    "--input-unit", metavar="U", default=None,
    help="Unit of the raw readings, recorded in the JSON and the summary (the offset b is in "
         "this unit). Example: --input-unit counts")
_output_unit_option = click.option(
    "--output-unit", metavar="U", default=None,
    help="Unit of the calibrated output (the unit of --field). Example: --output-unit m/s^2")
#: --canonical spellings -> trical.calibrate(canonical=...)
CANONICAL = {"symmetric": "symmetric", "upper": "upper_triangular",
             "upper_triangular": "upper_triangular"}

_canonical_option = click.option(
    "--canonical", type=click.Choice(list(CANONICAL)), default="symmetric", show_default=True,
    callback=lambda ctx, param, value: CANONICAL[value],
    help="Which of the equally good matrices R*M to return: symmetric (the polar factor, rotates "
         "the axes least) or upper (upper triangular, also spelled upper_triangular: axes tied to "
         "the sensor's x axis and xy plane, usual for accelerometers). Example: --canonical upper")

_model_option = click.option(
    "--model", type=click.Choice(MODELS), default="auto", show_default=True,
    help="Which parameters to estimate: full (scale, cross-coupling and offset: 9), diagonal (a scale "
         "per axis and the offset: 6), offset (one radius and the offset: 4), or auto: the largest "
         "that the readings determine (six static poses get diagonal). Example: --model diagonal")
_units_option = click.option(
    "--units", type=click.Choice(list(UNITS)), default=None,
    help="Unit of the raw readings: recorded in the JSON (as input_unit) and used to check that the "
         "fitted field magnitude is plausible (Earth's field 15-90 uT raw; gravity 0.85-1.15 g raw). "
         "Example: --units uT")
_force_option = click.option(
    "--force", is_flag=True, default=False,
    help="Write the outputs even when the verdict is refused (the JSON then says \"verdict\": "
         "\"refused\"); the exit status is 3 all the same. Example: --force")
_robust_option = click.option(
    "--robust/--no-robust", default=None,
    help="Robust estimation (README, \"Robustness\"): weigh each reading by its fit (Tukey's "
         "biweight), so that outliers (a magnet nearby, a bump, zero rows) and readings at the ADC's "
         "rails get weight 0 (counted as \"rejected\" in the JSON). Default: the method's (off). "
         "Not for paper, quartic. Example: --robust")
_require_option = click.option(
    "--require", type=click.Choice(["usable", "good"]), default="usable", show_default=True,
    help="The verdict needed for exit status 0 and written files: usable (the default) or good "
         "(then a usable calibration exits 3 too). Example: --require good")

_rate_option = click.option(
    "--rate", type=float, default=None, metavar="HZ", callback=_parse_field,
    help="Sampling rate of the log in readings per second, for --static and 'poses' (default: "
         "from a time column such as t, time, timestamp, time_ms, its unit from its name, values or "
         "steps, or a preamble line such as 'Fs,100'; the summary says which). Example: --rate 100")
_window_option = click.option(
    "--window", type=float, default=0.5, show_default=True, metavar="S", callback=_parse_field,
    help="Static-pose detection: seconds per block; each block is judged still or moving by "
         "the variance of its readings against the log's quietest block. Example: --window 0.25")
_min_duration_option = click.option(
    "--min-duration", type=float, default=1.0, show_default=True, metavar="S",
    callback=_parse_field,
    help="Static-pose detection: the shortest still interval kept, in seconds. "
         "Example: --min-duration 2")

def _calibration_options(f):
    """--units, --field, --canonical, --input-unit, --output-unit, --force, --require (calibrate, capture)."""
    for option in reversed((_units_option, _field_option, _canonical_option, _input_unit_option,
                            _output_unit_option, _force_option, _require_option)):
        f = option(f)
    return f


CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


@click.group(context_settings=CONTEXT, invoke_without_command=False, no_args_is_help=True)
# The package's version is the C core's (pyproject.toml reads CMakeLists.txt's project()): given
# here, it needs no lookup of the installed metadata.
@click.version_option(version=_trical.VERSION, prog_name="trical", message="%(prog)s %(version)s")
def cli():
    """Calibrate 3-axis accelerometers and magnetometers from raw readings
    (Papafotis & Sotiriadis 2019): calibrated = field * M @ (raw - b).

    \b
    Examples (run in the repository; the files are bundled in examples/data/):
      trical calibrate examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv --sensor mag --output params.json
      trical apply params.json examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv --output calibrated.csv
      trical report examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv --sensor mag --output-dir report/
      trical poses examples/data/suarez_mpu6050_multipos/example_data_calibration.csv --rate 100

    Exit status: 0 success, 2 bad usage or unreadable input, 3 the calibration failed or was
    refused.
    """


@cli.command(context_settings=CONTEXT)
@click.argument("input", metavar="INPUT")
@_sensor_option
@_method_option()
@_model_option
@_columns_option
@_calibration_options
@_robust_option
@click.option("--output", "-o", metavar="PARAMS.json", default=None,
              help="Write the calibration (JSON, format version 1) here; written only when the "
                   "calibration succeeds. '-' writes it to standard output (and the summary to "
                   "standard error). Example: --output params.json")
@click.option("--header", metavar="PARAMS.h", default=None,
              help="Also write a C header with the calibration as static const float arrays, "
                   "for firmware. Example: --header mag_cal.h")
@click.option("--prefix", metavar="NAME", default=None,
              help="Prefix of the names in the C header (default: trical_<sensor>). "
                   "Example: --prefix mag_cal")
@click.option("--static", "static", is_flag=True, default=False,
              help="Calibrate from the still intervals of a continuous log only (the readings "
                   "taken while the sensor was held still; 'trical poses' lists them). Needs the "
                   "sampling rate: --rate, a time column (t, time, time_ms, ...) or a preamble "
                   "line such as 'Fs,100'. "
                   "Example: --static --rate 100")
@_rate_option
@_window_option
@_min_duration_option
@click.option("--instance", type=click.IntRange(0, 9), default=None, metavar="K",
              help="A flight log (ArduPilot DataFlash .bin, PX4 ULog .ulg): which compass or accelerometer "
                   "instance to read, when it logs several. Example: --instance 1")
def calibrate(input, sensor, method, model, columns, units, field, canonical, input_unit, output_unit,
              force, require, robust, output, header, prefix, static, rate, window, min_duration, instance):
    """Calibrate from the raw readings in INPUT, judge the result and print a summary.

    INPUT is a CSV or whitespace-separated text file ('-' reads standard input). Lines starting
    with '#' and text preamble lines (such as 'Fs,50.00') are skipped; a header row names the
    columns; extra columns (gyro, time stamps, labels) are ignored.

    The verdict comes first: good, usable (its reasons are printed on stderr too) or refused
    (exit status 3 and no files, unless --force). Then M and b with one standard error each,
    the fitted field magnitude, the coverage of the sphere, the magnitude error before and after.

    With --static, only the readings of the still intervals of a continuous log are used
    (see 'trical poses'); without it, an accelerometer log that moved while recording gets a
    warning that says so.

    \b
    Examples (run in the repository; the files are bundled in examples/data/):
      trical calibrate examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv --sensor mag
      trical calibrate examples/data/ckexplorer_acc/acc_log.csv --sensor accel \\
          --columns ax,ay,az --field 9.80665 --output-unit m/s^2 --input-unit g --output acc.json
      trical calibrate examples/data/suarez_mpu6050_multipos/example_data_calibration.csv \\
          --sensor accel --static --rate 100
      cat examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv | trical calibrate - --sensor mag \\
          --columns 0,1,2 --header mag_cal.h
    """
    _check_writable(output, "--output")
    if header == "-":
        raise click.BadParameter("give a file name (only --output can be '-')",
                                 param_hint="'--header'")
    _check_writable(header, "--header")
    check_distinct({"INPUT": input}, {"--output": output, "--header": header})
    prefix = header_prefix(prefix, sensor)
    check_units(units, input_unit)
    if flightlog.kind_of(input) is not None:
        samples, units = flight_log_samples(input, sensor, instance, columns, units, input_unit, rate)
    elif instance is not None:
        raise click.UsageError("--instance is for flight logs (ArduPilot DataFlash .bin, PX4 ULog .ulg)")
    else:
        samples = load_samples(input, columns, sensor=sensor, rate=rate)
    static_note = ""
    if static:
        samples, static_note = still_readings(samples, window, min_duration)
    # --static: the still intervals' readings, whose motion the detector has judged already
    cal = run_calibration(samples, sensor, method, force=force, require=require, model=model, units=units,
                          field=field, canonical=canonical, input_unit=input_unit, output_unit=output_unit,
                          motion_window=0 if static else motion_window(samples, window),
                          **({} if robust is None else {"robust": robust}))
    files: Dict[str, Union[str, bytes]] = {}
    if output is not None:
        files[output] = calibration_json(cal)  # '-': on stdout, the summary on stderr
    if header is not None:
        files[header] = c_header_text(cal, prefix, f"--header {header}")
    write_all_atomic(files)
    err = to_stdout(output)
    click.echo(format_summary(cal, samples), err=err)
    if static_note:
        click.echo(static_note, err=err)
    for path in files:
        if path != "-":
            click.echo(f"  wrote {path}", err=err)
    warn_reasons(cal)
    if cal.verdict == "refused":  # --force: written, and still not a success
        raise CLIError(EXIT_CALIBRATION, "calibration refused (written anyway: --force): "
                       + "; ".join(x.message for x in cal.reasons if x.refuses))


def flight_log_samples(path: str, sensor: str, instance: Optional[int], columns: Optional[str],
                       units: Optional[str], input_unit: Optional[str], rate: Optional[float]) -> Tuple[Readings, str]:
    """A flight log's readings before the autopilot's calibration (trical.flightlog), and their
    unit (the log's: --units or --input-unit must agree with it)."""
    if columns is not None:
        raise click.UsageError("--columns is not for a flight log: its messages name the axes")
    try:
        samples = flightlog.read_flight_log(path, sensor, instance)
    except InputFileError as exc:
        raise CLIError(EXIT_INPUT, _one_line(exc)) from None
    unit = samples.log["unit"]
    given = units or input_unit
    if given is not None and given != unit:
        raise click.UsageError(f"{path} logs its readings in {unit}, not {given}: leave --units/--input-unit out")
    if rate is not None:
        samples = dataclasses.replace(samples, timing=stated_rate(rate, samples.timing))
    for w in samples.warnings:
        click.echo(f"trical: warning: {w}", err=True)
    return samples, unit


def check_units(units: Optional[str], input_unit: Optional[str]) -> None:
    """--units and --input-unit together: a usage error unless they agree."""
    try:
        input_unit_of(units, input_unit)
    except ValueError as exc:
        raise click.UsageError(_one_line(exc)) from None


def calibration_json(cal) -> str:
    """The JSON text cal.save() writes."""
    return cal.to_json()


def load_calibration(path: str):
    if path == "-":
        raise CLIError(EXIT_INPUT, "PARAMS.json must be a file (INPUT may be '-')")
    if not os.path.exists(path):
        raise CLIError(EXIT_INPUT, f"{path}: no such file")
    try:
        return Calibration.load(path)
    except (OSError, ValueError) as exc:
        raise CLIError(EXIT_INPUT, f"{path}: not a trical calibration file ({_one_line(exc)})") from None


@cli.command(context_settings=CONTEXT)
@click.argument("params", metavar="PARAMS.json")
@click.argument("input", metavar="INPUT")
@_columns_option
@click.option("--output", "-o", metavar="OUT.csv", default=None,
              help="Write the calibrated readings here (CSV) instead of standard output; written "
                   "only when everything succeeds. Example: --output calibrated.csv")
def apply(params, input, columns, output):
    """Apply the calibration in PARAMS.json to the raw readings in INPUT.

    Writes CSV: a '#' comment line saying what was done, a header row naming the calibrated
    columns and their unit, then one row per reading: field * M @ (raw - b). Values are
    written with full precision (they read back bit for bit).

    \b
    Examples (run in the repository; params.json and acc.json from the examples of
    'trical calibrate --help'):
      trical apply params.json examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv > calibrated.csv
      trical apply acc.json examples/data/ckexplorer_acc/acc_log.csv --columns ax,ay,az --output acc_ms2.csv
    """
    cal = load_calibration(params)
    _check_writable(output, "--output")
    check_distinct({"PARAMS.json": params, "INPUT": input}, {"--output": "-" if output is None else output})
    samples = load_samples(input, columns, sensor=cal.sensor, calibration=cal, params=params)
    try:
        out = np.asarray(cal.apply(samples.data), dtype=np.float64)
    except ValueError as exc:
        raise CLIError(EXIT_INPUT, f"{params} applied to {samples.source}: {_one_line(exc)}") from None
    text = calibrated_csv(cal, samples, out, params)
    write_atomic("-" if output is None else output, text)


def calibrated_csv(cal, samples: Readings, out: np.ndarray, params: str = "") -> str:
    """The calibrated readings as CSV: a comment line, the header row, one row per reading. Every
    text from the files (names, units, paths) is one line (line_text), a name quoted where it holds
    a comma or a quote."""
    _, unit_out = unit_labels(cal)
    names = [line_text(f"{n}_cal [{unit_out}]") for n in samples.names]
    head = line_text(f"# trical apply: calibrated = field * M @ (raw - b), {field_text(cal)}, "
                     f"sensor {cal.sensor}, method {cal.method}"
                     + (f", from {params}" if params else "") + f"; input {samples.source}, columns "
                     + f"{samples.columns.describe()} as x, y, z")
    row = io.StringIO()
    csv.writer(row, lineterminator="").writerow(names)
    parts = [head, row.getvalue()]
    r = float.__repr__
    parts.extend(f"{r(float(a))},{r(float(b))},{r(float(c))}" for a, b, c in out)
    return "\n".join(parts) + "\n"


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except OSError:  # pragma: no cover
        pass


@cli.command(context_settings=CONTEXT)
@click.argument("input", metavar="INPUT")
@_sensor_option
@_columns_option
@click.option("--output-dir", "-d", metavar="DIR", default="trical-report", show_default=True,
              help="Folder for the figures (PNG), params.json and summary.txt; created when "
                   "missing. Example: --output-dir docs/figures")
@_method_option("Used for params.json and the magnitude and point-cloud figures; the "
                "convergence figures always run paper and quartic. ")
@_field_option
@_canonical_option
@_input_unit_option
@_output_unit_option
@click.option("--descent-samples", metavar="N", type=click.IntRange(min=10), default=1000,
              show_default=True,
              help="The paper and quartic gradient descents (convergence figures) use at most N "
                   "readings, evenly spaced through the file, because each takes thousands of "
                   "iterations over all readings. Example: --descent-samples 500")
@click.option("--dpi", type=click.IntRange(min=30, max=600), default=100, show_default=True,
              help="Resolution of the PNG files. Example: --dpi 150")
@click.option("--paper-figures", is_flag=True, default=False,
              help="Also run the paper's gradient descents (paper, quartic) for its convergence "
                   "figures, Figs. 1-3 (slow: thousands of iterations). Example: --paper-figures")
@_model_option
@_units_option
@_force_option
@_robust_option
def report(input, sensor, columns, output_dir, method, field, canonical, input_unit, output_unit,
           descent_samples, dpi, paper_figures, model, units, force, robust):
    """Calibrate the readings in INPUT and draw what a user needs to judge the result.

    \b
    Writes into DIR:
      magnitude.png    |raw|/mean|raw| before and |calibrated|/field after, per reading
                       (Figs. 4, 5)
      projections.png  the point cloud before and after, xy, xz and yz, with the unit circle
      coverage.png     the calibrated directions on the 106 equal-area cells of the sphere,
                       the cells hit shaded, the emptiest region marked
      residuals.png    histogram of |calibrated|/field - 1 against the normal (outliers)
      params.json      the calibration (--method), as 'trical calibrate --output' writes it
      summary.txt      the calibration summary and what each figure shows
    and with --paper-figures the paper's section IV figures:
      convergence.png  cost J per iteration of Algorithm 1 (method paper), log scale (Figs. 1, 2)
      comparison.png   paper vs quartic, each evaluated with J and J0, against iteration
                       and against time (Fig. 3)

    \b
    Examples (run in the repository; the files are bundled in examples/data/):
      trical report examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv --sensor mag --output-dir report
      trical report examples/data/ckexplorer_acc/acc_log.csv --sensor accel --columns ax,ay,az -d report
    """
    if os.path.exists(output_dir) and not os.path.isdir(output_dir):
        raise CLIError(EXIT_INPUT, f"--output-dir {output_dir}: exists and is not a folder")
    missing = report_mod.missing_matplotlib()
    if missing:
        raise CLIError(EXIT_INPUT, missing)
    check_units(units, input_unit)
    samples = load_samples(input, columns, sensor=sensor)
    cal = run_calibration(samples, sensor, method, force=force, model=model, units=units, field=field,
                          canonical=canonical, input_unit=input_unit, output_unit=output_unit,
                          motion_window=motion_window(samples, 0.5),
                          **({} if robust is None else {"robust": robust}))
    try:
        rep = report_mod.build_report(samples, cal, sensor=sensor, canonical=canonical,
                                      descent_samples=descent_samples,
                                      summary=format_summary(cal, samples), paper=paper_figures)
        files = rep.render(dpi=dpi)
    finally:
        report_mod.close_all()
    files["params.json"] = calibration_json(cal)
    paths = {os.path.join(output_dir, name): data for name, data in files.items()}
    check_distinct({"INPUT": input}, {f"--output-dir's {os.path.basename(path)}": path for path in paths})
    try:
        os.makedirs(output_dir, exist_ok=True)
    except OSError as exc:
        raise CLIError(EXIT_INPUT, f"--output-dir {output_dir}: cannot create ({exc.strerror})") from None
    write_all_atomic(paths)
    click.echo(rep.summary_text)
    for w in rep.warnings:
        click.echo(f"trical: warning: {w}", err=True)
    click.echo(f"  wrote {', '.join(sorted(files))} in {output_dir}")
    warn_reasons(cal)
    if cal.verdict == "refused":  # --force: drawn, and still not a success
        raise CLIError(EXIT_CALIBRATION, "calibration refused (the report was written anyway: --force): "
                       + "; ".join(x.message for x in cal.reasons if x.refuses))


# ---------------------------------------------------------------------------- static poses

def log_rate(samples: Readings) -> float:
    """The log's rate (--rate, a time column or a preamble line); exit 2 when there is none."""
    if samples.rate is not None:
        return float(samples.rate)
    raise CLIError(EXIT_INPUT, f"{samples.source}: the sampling rate is needed to find still "
                               "intervals and the file has no time column (t, time, timestamp, "
                               "time_ms, ...) nor a preamble line such as 'Fs,100': give it with "
                               "--rate HZ")


def find_poses(samples: Readings, window: float, min_duration: float):
    """trical.detect_static on the file's readings (and its gyro columns, when named)."""
    hz = log_rate(samples)
    try:
        return detect_static(samples.data, hz, samples.gyro, window=window,
                                    min_duration=min_duration)
    except ValueError as exc:
        raise CLIError(EXIT_INPUT, f"{samples.source}: {_one_line(exc)}") from None


def still_readings(samples: Readings, window: float, min_duration: float) -> Tuple[Readings, str]:
    """The readings of the still intervals only, and a line for the summary."""
    poses = find_poses(samples, window, min_duration)
    if len(poses) == 0:
        raise CLIError(EXIT_CALIBRATION,
                       f"calibration refused: no still interval of at least {min_duration:g} s in "
                       f"{samples.source} (the sensor never rested; --min-duration shorter, or "
                       f"record poses held for a few seconds){columns_note(samples)}")
    keep = poses.mask()
    still = dataclasses.replace(samples, data=np.ascontiguousarray(samples.data[keep]),
                                line_numbers=samples.line_numbers[keep],
                                gyro=None if samples.gyro is None else samples.gyro[keep],
                                time=None if samples.time is None else samples.time[keep])
    gyro = "" if samples.gyro is None else " and gyro"
    note = (f"  static: {len(poses)} still interval{'s' if len(poses) != 1 else ''}, "
            f"{poses.still_samples} of {poses.samples} readings (accelerometer{gyro} variance, "
            f"{window:g} s blocks at {poses.rate:.4g} Hz, at least {min_duration:g} s; "
            f"'trical poses' lists them)")
    return still, note


def motion_window(samples: Readings, window: float) -> int:
    """Readings per block of the C core's motion measure (reason ``motion``): window seconds at the
    log's rate (--rate, a time column or a preamble line); 50 readings (0.5 s at 100 Hz) without
    one: the measure compares blocks of the same log with each other, so their length matters
    little."""
    hz = samples.rate
    # At most one more than the readings: a block longer than the log never fills (window * hz
    # may be 1e300, or overflow to inf).
    return 50 if hz is None else max(2, int(round(min(window * float(hz), samples.data.shape[0] + 1))))


def poses_csv(poses, samples: Readings) -> str:
    """The still intervals as CSV: x,y,z first, so that the file is itself calibration input."""
    unit = "input units"
    head = line_text(f"# trical poses: still intervals of {samples.source} (columns {', '.join(samples.names)}); "
                     f"x,y,z = mean reading [{unit}], spread = per-axis standard deviation [{unit}], "
                     f"start/end = reading index (end exclusive) and seconds at {poses.rate:.6g} Hz")
    rows = [head, "x,y,z,samples,spread_x,spread_y,spread_z,start_s,end_s,start,end"]
    r = float.__repr__
    for k in range(len(poses)):
        m, sp = poses.means[k], poses.spreads[k]
        rows.append(",".join([r(float(m[0])), r(float(m[1])), r(float(m[2])), str(int(poses.counts[k])),
                              r(float(sp[0])), r(float(sp[1])), r(float(sp[2])),
                              f"{poses.start_s[k]:.6g}", f"{poses.end_s[k]:.6g}",
                              str(int(poses.start[k])), str(int(poses.end[k]))]))
    return "\n".join(rows) + "\n"


def format_poses(poses, samples: Readings) -> str:
    gyro = "" if samples.gyro is None else ", gyro " + ", ".join(
        samples.table.column_label(j) for j in samples.gyro_indices)
    lines = [f"trical: {len(poses)} still interval{'s' if len(poses) != 1 else ''} in "
             f"{poses.samples} readings ({poses.still_samples} still), {poses.rate:.4g} Hz, "
             f"blocks of {poses.window} readings",
             f"  input:  {samples.source}, columns {samples.describe_columns()}{gyro}",
             f"  read:   {samples.describe_reading()}",
             f"  motion: |reading| varies {poses.motion:.3g}x its noise in the quietest block "
             f"(threshold {poses.motion_threshold:g}: "
             f"{'the log moved; calibrate with --static' if poses.has_motion else 'still poses'})"]
    if len(poses):
        table = [["#", "start [s]", "end [s]", "samples", "mean x", "mean y", "mean z",
                  "spread x", "spread y", "spread z"]]
        for k in range(len(poses)):
            table.append([str(k + 1), f"{poses.start_s[k]:.2f}", f"{poses.end_s[k]:.2f}",
                          str(int(poses.counts[k]))] + [f"{v:.6g}" for v in poses.means[k]]
                         + [f"{v:.3g}" for v in poses.spreads[k]])
        widths = [max(len(row[j]) for row in table) for j in range(len(table[0]))]
        lines.append("  mean and spread (per-axis standard deviation) in input units:")
        lines += ["  " + "  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in table]
    return "\n".join(lines)


@cli.command(context_settings=CONTEXT)
@click.argument("input", metavar="INPUT")
@click.option("--sensor", type=click.Choice(["accel", "mag"]), default="accel", show_default=True,
              help="Whose columns to read when the header names several sensors (with accel, "
                   "named gyro columns take part too). Example: --sensor mag")
@_columns_option
@_rate_option
@_window_option
@_min_duration_option
@click.option("--output", "-o", metavar="POSES.csv", default=None,
              help="Write the still intervals as CSV (x,y,z = the mean reading first, so that "
                   "'trical calibrate POSES.csv --sensor accel' calibrates from the means: 6 poses fit "
                   "the diagonal model exactly, and nothing checks them (usable, reason unchecked); "
                   "the full model needs 9; a few more than the model's parameters let the fit be "
                   "checked). Example: --output poses.csv")
def poses(input, sensor, columns, rate, window, min_duration, output):
    """List the still intervals of a continuous log: start, end, samples, mean, spread.

    A block of --window seconds is still when the variance of its readings (and of the gyro,
    when the header names gyro columns) is at most a few times that of the log's quietest
    block; a run of still blocks of at least --min-duration seconds is one pose, averaged.
    Also says whether the log moved (|reading| varying inside blocks far beyond the still
    noise), the case for 'trical calibrate --static'.

    \b
    Examples (run in the repository; the file is bundled in examples/data/):
      trical poses examples/data/suarez_mpu6050_multipos/example_data_calibration.csv --rate 100
      trical poses examples/data/suarez_mpu6050_multipos/example_data_calibration.csv --rate 100 \\
          --window 0.25 --min-duration 2 --output poses.csv
    """
    _check_writable(output, "--output")
    check_distinct({"INPUT": input}, {"--output": output})
    samples = load_samples(input, columns, sensor=sensor, rate=rate)
    found = find_poses(samples, window, min_duration)
    if output is not None:
        write_atomic(output, poses_csv(found, samples))  # '-': on stdout, the summary on stderr
    click.echo(format_poses(found, samples), err=to_stdout(output))
    if output is not None and output != "-":
        click.echo(f"  wrote {output}")


# ---------------------------------------------------------------------------- live capture

def _capture_log_path(log: Optional[str]) -> str:
    if log:
        return log
    return time.strftime("trical-capture-%Y%m%d-%H%M%S.log")


def _run_capture(source, cap, log_file, duration: Optional[float], until: Optional[str],
                 show: bool, keys: Optional[int]) -> str:
    """Read until a stop; return why it stopped. Every chunk is logged before it is parsed."""
    started = time.monotonic()
    next_frame = 0.0
    last_sync = started
    while True:
        now = time.monotonic()
        if duration is not None and now - started >= duration:
            return f"--duration {duration:g} s"
        try:
            chunk = source.read(0.05)
        except capture_mod.EndOfInput:
            return "end of input"
        except capture_mod.Disconnected as exc:
            return f"disconnected ({_one_line(exc)})"
        if chunk:
            log_file.write(chunk)
            log_file.flush()
            cap.feed(chunk)
        if now - last_sync >= 1.0:
            os.fsync(log_file.fileno())
            last_sync = now
        if keys is not None:
            ready, _, _ = select.select([keys], [], [], 0)
            if ready and os.read(keys, 1024):
                return "Enter"
        if now >= next_frame:
            next_frame = now + 0.25
            cal = cap.update()
            if show:
                sys.stdout.write(capture_mod.HOME_CLEAR + cap.view() + "\n")
                sys.stdout.flush()
            if until == "good" and cap.settled():
                return "--until good: the verdict is good and the calibration has settled"


@cli.command(context_settings=CONTEXT)
@click.option("--port", required=True, metavar="PORT",
              help="The serial port (pyserial: /dev/ttyUSB0, /dev/ttyACM0, COM3) or '-' for "
                   "standard input (any logger can pipe in). Example: --port /dev/ttyUSB0")
@click.option("--baud", type=click.IntRange(min=50), default=115200, show_default=True,
              help="Serial speed in bits per second (ignored for '-'). Example: --baud 9600")
@click.option("--sensor", type=click.Choice(["accel", "mag"]), default="mag", show_default=True,
              help="Whose columns to read and calibrate (a MotionCal line holds both). "
                   "Example: --sensor accel")
@_columns_option
@click.option("--log", metavar="FILE", default=None,
              help="Where every byte received is written as it arrives (default: "
                   "trical-capture-YYYYMMDD-HHMMSS.log in the current folder); a new file: an "
                   "existing one (an earlier recording) is refused. 'trical calibrate FILE' "
                   "re-calibrates it later. Example: --log session.log")
@click.option("--duration", type=float, default=None, metavar="S", callback=_parse_field,
              help="Stop after S seconds. Example: --duration 60")
@click.option("--until", type=click.Choice(["good"]), default=None,
              help="Stop by itself once the live verdict is good and the calibration has settled (it "
                   "moved by at most two standard errors over the last quarter of the readings). "
                   "Example: --until good")
@click.option("--capacity", type=click.IntRange(min=_trical.STREAM_MIN_CAPACITY, max=_trical.STREAM_MAX_CAPACITY),
              default=1024,
              show_default=True,
              help="Readings the stream calibrator keeps (a spatially even subset of all readings); "
                   "the calibration is made from them. Example: --capacity 256")
@_method_option()
@_model_option
@_calibration_options
@click.option("--output", "-o", metavar="PARAMS.json", default=None,
              help="Write the calibration (JSON) here when it succeeds. Example: --output mag.json")
@click.option("--header", metavar="PARAMS.h", default=None,
              help="Also write a C header. Example: --header mag_cal.h")
@click.option("--prefix", metavar="NAME", default=None,
              help="Prefix of the names in the C header (default: trical_<sensor>). Example: --prefix mag_cal")
@click.option("--send", "send_to_board", is_flag=True, default=False,
              help="When the calibration is good, send it to the board on --port as 'trical send' does "
                   "(MotionCal's packet) and check its echo; a calibration that is not good is not sent "
                   "(exit 3). Example: --until good --send")
def capture(port, baud, sensor, columns, log, duration, until, capacity, method, model, units, field,
            canonical, input_unit, output_unit, force, require, output, header, prefix, send_to_board):
    """Capture readings live from a serial port or standard input, show how much of the sphere
    is covered, and calibrate when you stop.

    Lines are read as 'trical calibrate' reads files (CSV, key-value, MotionCal's
    'Raw:ax,ay,az,gx,gy,gz,mx,my,mz' and 'Uni:' lines, ...); lines that are not data are
    counted, never fatal. Every byte is written to --log as it arrives. The terminal shows,
    a few times a second, the readings so far, the 106 equal-area cells of the sphere (# hit,
    . empty) with the largest empty region in words, the fitted field and the verdict.
    Stops on Enter or Ctrl-C, after --duration, with --until good, or when the device
    disconnects (the log is kept and what was read is calibrated). Then the summary, and
    --output / --header as 'trical calibrate' writes them.

    \b
    Examples:
      trical capture --port /dev/ttyUSB0 --sensor mag --output mag.json
      trical capture --port /dev/ttyACM0 --baud 9600 --until good --units uT --header mag_cal.h
      my_logger | trical capture --port - --sensor mag --duration 120
    """
    _check_writable(output, "--output")
    _check_writable(header, "--header")
    if send_to_board and (port == "-" or sensor != "mag"):
        raise click.UsageError("--send needs the board's serial port (not '-') and --sensor mag (MotionCal's packet "
                               "carries a magnetometer calibration)")
    prefix = header_prefix(prefix, sensor)
    log_path = _capture_log_path(log)
    _check_writable(log_path, "--log")
    if os.path.lexists(log_path):  # an earlier capture's log: a recording, not to be truncated
        raise CLIError(EXIT_INPUT, f"--log {log_path}: exists (an earlier recording?); give a new name")
    check_distinct({"--port": port, "--log": log_path}, {"--output": output, "--header": header})
    check_units(units, input_unit)
    kwargs = dict(method=method, model=model, units=units, field=field, canonical=canonical,
                  input_unit=input_unit, output_unit=output_unit)
    try:
        cap = capture_mod.Capture(sensor, columns, capacity=capacity, calibrate_kwargs=kwargs,
                                  label=port if port != "-" else "<stdin>")
    except InputFileError as exc:
        raise CLIError(EXIT_INPUT, str(exc)) from None
    if port == "-" and sys.stdin is None:
        raise CLIError(EXIT_INPUT, "--port -: standard input is closed")
    try:
        source = capture_mod.open_source(port, baud)
    except OSError as exc:
        raise CLIError(EXIT_INPUT, _one_line(exc)) from None
    show = sys.stdout is not None and sys.stdout.isatty()
    keys = sys.stdin.fileno() if port != "-" and sys.stdin is not None and sys.stdin.isatty() else None
    click.echo(f"trical: capturing from {cap.label} into {log_path}"
               + (" (Enter or Ctrl-C stops)" if keys is not None else " (Ctrl-C stops)"), err=True)
    saved_tty = capture_mod.quiet_keys(keys)
    question: Optional[ColumnQuestion] = None
    try:
        with open(log_path, "wb") as log_file:
            if show:
                sys.stdout.write(capture_mod.HIDE_CURSOR)
            try:
                stop = _run_capture(source, cap, log_file, duration, until, show, keys)
            except KeyboardInterrupt:
                stop = "Ctrl-C"
            except ColumnQuestion as exc:
                question = exc
            except InputFileError as exc:
                stop = f"unreadable input ({_one_line(exc)})"
            log_file.flush()
            os.fsync(log_file.fileno())
    except OSError as exc:
        raise CLIError(EXIT_INPUT, f"--log {log_path}: cannot write ({exc.strerror or exc})") from None
    finally:
        source.close()
        capture_mod.restore_keys(keys, saved_tty)
        if show:
            sys.stdout.write(capture_mod.SHOW_CURSOR)
            sys.stdout.flush()
    if question is not None:  # more lines would not tell: ask now
        raise CLIError(EXIT_INPUT, f"{_one_line(question)}; the log {log_path} holds every line")
    try:
        cap.finish()
    except InputFileError as exc:
        raise CLIError(EXIT_INPUT, f"{_one_line(exc)}; the log {log_path} holds every line") from None
    r = cap.reader
    other = (f", of which {r.other_kind} {'Uni' if r.motioncal == 'Raw' else 'Raw'}: lines (the same "
             f"readings in other units)" if r.other_kind else "")
    note = (f"  capture: {cap.label}, {r.lines} lines ({r.skipped} not data{other}, {r.damaged} damaged), "
            f"{cap.stream.seen} readings{' (columns ' + ', '.join(r.names) + ')' if r.names else ''}; "
            f"stopped: {stop}\n"
            f"  log:     {log_path} (every byte received; 'trical calibrate {log_path} --sensor {sensor}' "
            f"calibrates every reading)\n"
            f"  stream:  calibrated from the {cap.stream.count} readings the stream calibrator kept, "
            f"spread evenly over the sphere")
    if stop.startswith("disconnected"):
        click.echo(f"trical: warning: {stop}: the log {log_path} is kept; calibrating what was read", err=True)
    if cap.stream.count < _trical.MIN_SAMPLES:
        click.echo(note)
        raise CLIError(EXIT_INPUT, f"{cap.stream.seen} readings captured; at least {_trical.MIN_SAMPLES} "
                                   f"are needed (the log {log_path} holds every line received)")
    kwargs = dict(cap.motioncal_unit(), input_columns=r.mapping())
    try:
        cal = cap.stream.calibrate(force=force, **kwargs)
    except RefusedError as exc:
        click.echo(format_summary(exc.calibration))
        click.echo(note)
        raise CLIError(EXIT_CALIBRATION, f"{_one_line(exc)} (--force writes it anyway; the log {log_path} is kept)") from None
    except (InputError, CalibrationError) as exc:
        click.echo(note)
        raise CLIError(EXIT_CALIBRATION, f"calibration failed: {_one_line(exc)} (the log {log_path} is kept)") from None
    if require == "good" and cal.verdict != "good" and not force:
        click.echo(format_summary(cal))
        click.echo(note)
        raise CLIError(EXIT_CALIBRATION, f"calibration is {cal.verdict}, not good (--require good): "
                       + "; ".join(x.message for x in cal.reasons))
    files: Dict[str, Union[str, bytes]] = {}
    if output is not None:
        files[output] = calibration_json(cal)
    if header is not None:
        files[header] = c_header_text(cal, prefix, f"--header {header}")
    write_all_atomic(files)
    err = to_stdout(output) or to_stdout(header)
    click.echo(format_summary(cal), err=err)
    click.echo(note, err=err)
    for path in files:
        if path != "-":
            click.echo(f"  wrote {path}", err=err)
    warn_reasons(cal)
    if cal.verdict == "refused":
        raise CLIError(EXIT_CALIBRATION, "calibration refused (written anyway: --force): "
                       + "; ".join(x.message for x in cal.reasons if x.refuses))
    if send_to_board:
        if cal.verdict != "good":
            raise CLIError(EXIT_CALIBRATION, f"not sent (--send): the calibration is {cal.verdict}, not good: "
                           + "; ".join(x.message for x in cal.reasons) + f" (the log {log_path} is kept)")
        send_calibration(cal, port, baud, what="the capture's calibration")


# ---------------------------------------------------------------------------- export

@cli.command(context_settings=CONTEXT)
@click.argument("params", metavar="PARAMS.json")
@click.option("--format", "fmt", type=click.Choice(["json", "c", *paramfiles.FORMATS]), required=True,
              help="json (the parameters file), c (a C header); ardupilot or ardupilot-parm (COMPASS_* or "
                   "INS_ACC*, a Mission Planner / MAVProxy .parm file), ardupilot-qgc (the same as a "
                   "QGroundControl .params file); px4 or px4-shell (CAL_MAG0_* or CAL_ACC0_*, 'param set' lines "
                   "for the PX4 shell), px4-qgc (a QGroundControl .params file). Example: --format px4-qgc")
@click.option("--output", "-o", metavar="FILE", default=None,
              help="Write here instead of standard output. Example: --output compass.parm")
@click.option("--input-unit", metavar="U", default=None,
              help="The unit of the raw readings when the calibration does not say (uT, mG, gauss, nT; "
                   "g, m/s^2; MotionCal's '0.1 uT'); one that contradicts the calibration's is refused. "
                   "Example: --input-unit uT")
@click.option("--orientation", metavar="NAME|NUMBER", default=None,
              help="ardupilot: the compass's rotation as ArduPilot's COMPASS_ORIENT (external compass) or "
                   "AHRS_ORIENTATION (internal) holds it, a number 0-43 or a name (NONE, YAW_90, ROLL_180, "
                   "ROLL_90_YAW_90, ...; libraries/AP_Math/rotations.h): the offsets and matrix are rotated "
                   "into the frame ArduPilot applies them in. Example: --orientation ROLL_180")
@click.option("--params", "vehicle_file", metavar="FILE", default=None,
              help="The vehicle's parameters as a ground station saved them (.params, .parm, 'param set' "
                   "lines): ardupilot reads the orientation and COMPASS_OFFS_MAX from it, px4 CAL_MAG0_ID "
                   "(CAL_ACC0_ID) and the current values for its thresholds. Example: --params vehicle.params")
@click.option("--device-id", type=int, default=None, metavar="N",
              help="px4: the sensor's device id, written as CAL_MAG0_ID (CAL_ACC0_ID); PX4 applies the "
                   "calibration only to the sensor with this id ('param show CAL_MAG0_ID' in the MAVLink "
                   "console shows it). Example: --device-id 396825")
@click.option("--instance", type=click.IntRange(0, 3), default=None, metavar="K",
              help="Which of the autopilot's sensors: px4 CAL_MAG<K>_* (0-3), ardupilot compass or "
                   "accelerometer K+1 (0-2: COMPASS_OFS_*, COMPASS_OFS2_*, ...). Default: the flight log's "
                   "(a calibration from one), else 0. Example: --instance 1")
@click.option("--system-id", type=click.IntRange(1, 255), default=1, show_default=True,
              help="*-qgc: the vehicle's MAVLink system id (QGroundControl loads a .params file only onto "
                   "the vehicle with that id). Example: --system-id 2")
@click.option("--strict", is_flag=True, default=False,
              help="ardupilot, px4: refuse (exit 3, nothing written) where the autopilot would refuse the values "
                   "(pre-arm checks) or keep its own (PX4's thresholds), instead of warning. Example: --strict")
@click.option("--lossy", is_flag=True, default=False,
              help="accelerometer for ardupilot or px4: drop the cross-coupling they cannot hold, and say how "
                   "much that costs. Example: --lossy")
@click.option("--prefix", metavar="NAME", default=None,
              help="c: prefix of the names (default: trical_<sensor>). Example: --prefix mag_cal")
@click.option("--force", is_flag=True, default=False,
              help="c, ardupilot, px4: write a calibration whose verdict is refused all the same (saved "
                   "with 'trical calibrate --force'); the exit status is 3 all the same. Example: --force")
def export(params, fmt, output, input_unit, orientation, vehicle_file, device_id, instance, system_id, strict,
           lossy, prefix, force):
    """Write the calibration in PARAMS.json in the format an autopilot, its ground station or a
    firmware reads.

    \b
    ardupilot: COMPASS_OFS_X/Y/Z (mG, added to the raw reading), COMPASS_DIA_*, COMPASS_ODI_*:
               mag = mat * (R raw + OFS), R the compass's orientation (--orientation, --params;
               without either an unrotated mount is assumed, and said); INS_ACCOFFS_*, INS_ACCSCAL_*
    px4:       CAL_MAG0_{X,Y,Z}OFF (gauss, subtracted), _SCALE, _ODIAG: mag = S * (raw - OFF), and
               CAL_MAG0_ID (--device-id, --params); CAL_ACC0_{X,Y,Z}OFF (m/s^2), _SCALE
    Where the autopilot would refuse or ignore a value it says so (--strict: refuses). The
    readings' unit must be known (--units at calibration, or --input-unit here).

    \b
    Examples:
      trical export mag.json --format ardupilot --orientation ROLL_180 --output compass.parm
      trical export mag.json --format px4-qgc --device-id 396825 --output mag.params
      trical export acc.json --format px4 --lossy
    """
    cal = load_calibration(params)
    _check_writable(output, "--output")
    check_distinct({"PARAMS.json": params, "--params": vehicle_file}, {"--output": "-" if output is None else output})
    pilot, layout = paramfiles.FORMATS.get(fmt, (None, None))
    given = {"--orientation": orientation, "--params": vehicle_file, "--device-id": device_id}
    for option, value in given.items():
        if value is not None and (pilot is None or (option == "--orientation" and pilot == "px4")
                                  or (option == "--device-id" and pilot == "ardupilot")):
            why = ("PX4 applies its rotation after the calibration, so it does not change CAL_MAG0_*" if pilot == "px4"
                   else "ArduPilot sets COMPASS_DEV_ID itself" if pilot == "ardupilot" else f"--format {fmt} has none")
            raise click.UsageError(f"{option} is not for --format {fmt} ({why})")
    if system_id != 1 and layout != "qgc":
        raise click.UsageError(f"--system-id is for the QGroundControl formats (*-qgc), not --format {fmt}")
    if fmt != "json" and cal.verdict == "refused" and not force:  # what a firmware or an autopilot will apply
        raise CLIError(EXIT_CALIBRATION, f"{params}: the calibration's verdict is refused (it was saved with "
                                         "--force): the readings do not support it; --force exports it anyway")
    exp = None
    if fmt == "json":
        text = calibration_json(cal)
    elif fmt == "c":
        text = c_header_text(cal, header_prefix(prefix, cal.sensor), f"{params}: cannot export as c")
    else:
        try:
            vehicle = None if vehicle_file is None else paramfiles.read_params_file(vehicle_file)
        except paramfiles.ParamFileError as exc:
            raise CLIError(EXIT_INPUT, f"--params {_one_line(exc)}") from None
        try:
            text, exp = paramfiles.export_file(cal, fmt, source=params, input_unit=input_unit, lossy=lossy,
                                               orientation=orientation, instance=instance, device_id=device_id,
                                               vehicle=vehicle, system_id=system_id)
        except autopilot.InputUnitError as exc:
            option = "--orientation" if isinstance(exc, autopilot.OrientationError) else "--input-unit"
            raise CLIError(EXIT_INPUT, f"{option}: {_one_line(exc)}") from None
        except autopilot.RangeError as exc:
            raise CLIError(EXIT_INPUT, f"{params}: cannot export as {fmt}: {_one_line(exc)}") from None
        except autopilot.ExportError as exc:
            raise CLIError(EXIT_CALIBRATION, f"{params}: cannot export as {fmt}: {_one_line(exc)}") from None
        if strict and exp.warnings:
            raise CLIError(EXIT_CALIBRATION, f"{params}: not exported (--strict): {_one_line(exp.warnings[0])}"
                           + (f" (and {len(exp.warnings) - 1} more)" if len(exp.warnings) > 1 else ""))
    write_atomic("-" if output is None else output, text)
    if output is not None and output != "-":
        click.echo(f"trical: wrote {output} ({fmt})", err=True)
    if exp is not None:
        for note in exp.notes:
            click.echo(f"trical: note: {note}", err=True)
        for w in ([exp.loss] if exp.loss else []) + exp.warnings:
            click.echo(f"trical: warning: {w}", err=True)
    if fmt != "json" and cal.verdict == "refused":  # --force: written, and still not a success
        raise CLIError(EXIT_CALIBRATION, f"{params}: exported a calibration whose verdict is refused (--force)")


# ---------------------------------------------------------------------------- send

def send_calibration(cal: Calibration, port: str, baud: int, *, accel: Optional[Calibration] = None,
                     input_unit: Optional[str] = None, lossy: bool = False, timeout: float = 10.0,
                     what: str = "PARAMS.json") -> None:
    """MotionCal's calibration packet to the board on port, and its Cal1:/Cal2: echo checked
    (trical.send): exit 3 when the packet cannot hold the calibration or the board does not
    confirm it."""
    try:
        pkt = send_mod.packet(cal, accel, input_unit=input_unit, lossy=lossy)
    except autopilot.InputUnitError as exc:
        raise CLIError(EXIT_INPUT, f"--input-unit: {_one_line(exc)}") from None
    except autopilot.ExportError as exc:
        raise CLIError(EXIT_CALIBRATION, f"{what}: cannot send: {_one_line(exc)}") from None
    try:
        source = capture_mod.open_source(port, baud)
    except OSError as exc:
        raise CLIError(EXIT_INPUT, _one_line(exc)) from None
    click.echo(f"trical: sending the calibration to {port} (MotionCal's 68-byte packet) and waiting for the "
               f"board's Cal1:/Cal2: echo (at most {timeout:g} s)", err=True)
    try:
        result = send_mod.exchange(source.write, source.read, pkt, timeout=timeout)
    except send_mod.SendError as exc:
        raise CLIError(EXIT_CALIBRATION, f"{port}: {_one_line(exc)}") from None
    except capture_mod.Disconnected as exc:
        raise CLIError(EXIT_CALIBRATION, f"{port}: the board went away before it confirmed ({_one_line(exc)})") from None
    finally:
        source.close()
    cal1, cal2 = pkt.expected()
    click.echo(f"  sent:    hard iron {', '.join('%.6g' % v for v in cal1[6:9])} uT, field {cal1[9]:.6g} uT, soft iron "
               f"{', '.join('%.6g' % v for v in cal2)} (row by row), accelerometer zero-g "
               f"{', '.join('%.6g' % v for v in cal1[0:3])} m/s^2")
    click.echo(f"  stored:  the board echoed the same values ({result.sends} packet{'s' if result.sends != 1 else ''}, "
               f"{result.seconds:.1f} s): {result.lines[0]} / {result.lines[1]}")
    for note in pkt.notes:
        click.echo(f"trical: note: {note}", err=True)
    if pkt.loss:
        click.echo(f"trical: warning: {pkt.loss}", err=True)


@cli.command(context_settings=CONTEXT)
@click.argument("params", metavar="PARAMS.json")
@click.option("--port", required=True, metavar="PORT",
              help="The board's serial port (pyserial). Example: --port /dev/ttyACM0")
@click.option("--baud", type=click.IntRange(min=50), default=115200, show_default=True,
              help="Serial speed in bits per second. Example: --baud 9600")
@click.option("--accel", "accel_file", metavar="ACC.json", default=None,
              help="Also send an accelerometer calibration's zero-g offsets (the packet holds no scale: with "
                   "--lossy, its cost stated). Without it the zero-g offsets are sent as 0, as MotionCal sends "
                   "them. Example: --accel acc.json")
@click.option("--input-unit", metavar="U", default=None,
              help="The unit of the raw readings when the calibration does not say (uT, mG, gauss, nT, "
                   "'0.1 uT'): the board applies the packet to readings in uT. Example: --input-unit uT")
@click.option("--lossy", is_flag=True, default=False,
              help="Send what the packet can hold of a calibration it cannot hold whole (the symmetric part of "
                   "an upper-triangular M; an accelerometer's offsets without its scale), the cost stated. "
                   "Example: --lossy")
@click.option("--timeout", type=float, default=10.0, show_default=True, metavar="S", callback=_parse_field,
              help="Seconds to wait for the board's Cal1:/Cal2: echo (the packet is sent again every 2 s "
                   "meanwhile). Example: --timeout 20")
@click.option("--force", is_flag=True, default=False,
              help="Send a calibration whose verdict is refused all the same; the exit status is 3 all the "
                   "same. Example: --force")
def send(params, port, baud, accel_file, input_unit, lossy, timeout, force):
    """Send the magnetometer calibration in PARAMS.json to a board as MotionCal's "Send
    Calibration" does, and check that the board stored it.

    The board runs a MotionCal calibration sketch (Adafruit_Sensor_Calibration's, PJRC's): it
    receives the 68-byte packet (hard iron in uT, the field, the 6 soft-iron terms, the
    accelerometer and gyroscope zeros; CRC-16), stores it, and prints its stored values as
    Cal1:/Cal2: lines. trical waits for those and compares them with what it sent: exit 0 when
    they agree, 3 when they differ or nothing answers.

    \b
    Examples:
      trical send mag.json --port /dev/ttyACM0
      trical send mag.json --port /dev/ttyUSB0 --baud 9600 --accel acc.json --lossy
    """
    if port == "-":
        raise click.UsageError("--port must be the board's serial port (the packet goes to it and the answer comes "
                               "from it), not '-'")
    cal = load_calibration(params)
    acc = None if accel_file is None else load_calibration(accel_file)
    for what, c in ((params, cal), (accel_file, acc)):
        if c is None:
            continue
        if c.verdict == "refused" and not force:
            raise CLIError(EXIT_CALIBRATION, f"{what}: the calibration's verdict is refused (it was saved with "
                                             "--force): the readings do not support it; --force sends it anyway")
    send_calibration(cal, port, baud, accel=acc, input_unit=input_unit, lossy=lossy, timeout=timeout, what=params)
    if any(c is not None and c.verdict == "refused" for c in (cal, acc)):
        raise CLIError(EXIT_CALIBRATION, f"{params}: sent a calibration whose verdict is refused (--force)")


# ---------------------------------------------------------------------------- entry point

def _usage_message(exc: click.exceptions.UsageError) -> str:
    ctx = exc.ctx
    cmd = ctx.command_path if ctx is not None else "trical"
    return f"{cmd}: error: {_one_line(exc.format_message())} (see '{cmd} --help')"


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Console-script entry point; returns (and exits with) the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    code = EXIT_OK
    try:
        rv = cli.main(args=args, prog_name="trical", standalone_mode=False)
        if isinstance(rv, int):
            code = rv
    except click.exceptions.UsageError as exc:
        no_args = getattr(click.exceptions, "NoArgsIsHelpError", None)
        if no_args is not None and isinstance(exc, no_args) and exc.ctx is not None:
            click.echo(exc.ctx.get_help())  # bare "trical": the help is what was asked for
            code = EXIT_OK
        else:
            click.echo(_usage_message(exc), err=True)
            code = EXIT_INPUT
    except click.exceptions.Abort as exc:
        if isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):  # click's form of Ctrl-C
            click.echo("trical: interrupted", err=True)
            code = 130
        else:
            click.echo("trical: aborted", err=True)
            code = EXIT_INPUT
    except click.exceptions.Exit as exc:  # pragma: no cover (standalone_mode=False returns it)
        code = exc.exit_code
    except click.ClickException as exc:
        click.echo(f"trical: error: {_one_line(exc.format_message())}", err=True)
        code = EXIT_INPUT
    except CLIError as exc:
        click.echo(f"trical: error: {_one_line(exc.message)}", err=True)
        code = exc.code
    except BrokenPipeError:
        _silence_stdout()
        code = EXIT_OK
    except OSError as exc:  # standard output or error cannot be written (/dev/full)
        _silence_stdout()
        _report_io_error(exc)
        code = EXIT_INPUT
    except KeyboardInterrupt:
        click.echo("trical: interrupted", err=True)
        code = 130
    except Exception as exc:  # a bug in trical: still no traceback unless asked for
        if os.environ.get("TRICAL_DEBUG"):
            raise
        click.echo(f"trical: internal error: {type(exc).__name__}: {_one_line(exc)} "
                   f"(set TRICAL_DEBUG=1 to see the traceback, and please report it)", err=True)
        code = EXIT_INTERNAL
    try:
        if sys.stdout is not None:
            sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    except OSError as exc:
        _silence_stdout()
        _report_io_error(exc)
        code = EXIT_INPUT if code == EXIT_OK else code
    if argv is None:
        sys.exit(code)
    return code


def _report_io_error(exc: OSError) -> None:
    try:
        sys.stderr.write(f"trical: error: cannot write the output ({exc.strerror or exc})\n")
        sys.stderr.flush()
    except (OSError, AttributeError):  # stderr too: the exit status says it
        pass


if __name__ == "__main__":  # pragma: no cover
    main()
