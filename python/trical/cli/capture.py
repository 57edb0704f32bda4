"""``trical capture``: readings live from a serial port or standard input, every byte logged,
the coverage shown, a calibration when it stops (trical.capture; pyserial: the extra
trical[capture])."""

from __future__ import annotations

import os
import select
import sys
import time
from typing import Dict, Optional, Union

import click

from .. import _trical
from .. import capture as capture_mod
from ..columns import ColumnQuestion
from ..errors import CalibrationError, InputError, RefusedError
from ..table import InputFileError
from .common import (EXIT_CALIBRATION, EXIT_INPUT, CLIError, c_header_text, check_units, header_prefix, one_line,
                     warn_reasons)
from .files import check_distinct, check_writable, to_stdout, write_all_atomic
from .options import CONTEXT, calibration_options, columns_option, method_option, model_option, positive_number
from .send import send_calibration
from .summary import format_summary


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
            return f"disconnected ({one_line(exc)})"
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
            cap.update()
            if show:
                sys.stdout.write(capture_mod.HOME_CLEAR + cap.view() + "\n")
                sys.stdout.flush()
            if until == "good" and cap.settled():
                return "--until good: the verdict is good and the calibration has settled"



@click.command(context_settings=CONTEXT)
@click.option("--port", required=True, metavar="PORT",
              help="The serial port (pyserial: /dev/ttyUSB0, /dev/ttyACM0, COM3) or '-' for "
                   "standard input (any logger can pipe in). Example: --port /dev/ttyUSB0")
@click.option("--baud", type=click.IntRange(min=50), default=115200, show_default=True,
              help="Serial speed in bits per second (ignored for '-'). Example: --baud 9600")
@click.option("--sensor", type=click.Choice(["accel", "mag"]), default="mag", show_default=True,
              help="Whose columns to read and calibrate (a MotionCal line holds both). "
                   "Example: --sensor accel")
@columns_option
@click.option("--log", metavar="FILE", default=None,
              help="Where every byte received is written as it arrives (default: "
                   "trical-capture-YYYYMMDD-HHMMSS.log in the current folder); a new file: an "
                   "existing one (an earlier recording) is refused. 'trical calibrate FILE' "
                   "re-calibrates it later. Example: --log session.log")
@click.option("--duration", type=float, default=None, metavar="S", callback=positive_number,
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
@method_option()
@model_option
@calibration_options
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
    check_writable(output, "--output")
    check_writable(header, "--header")
    if send_to_board and (port == "-" or sensor != "mag"):
        raise click.UsageError("--send needs the board's serial port (not '-') and --sensor mag (MotionCal's packet "
                               "carries a magnetometer calibration)")
    prefix = header_prefix(prefix, sensor)
    log_path = _capture_log_path(log)
    check_writable(log_path, "--log")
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
        raise CLIError(EXIT_INPUT, one_line(exc)) from None
    show = sys.stdout is not None and sys.stdout.isatty()
    keys = sys.stdin.fileno() if port != "-" and sys.stdin is not None and sys.stdin.isatty() else None
    click.echo(f"trical: capturing from {cap.label} into {log_path}"
               + (" (Enter or Ctrl-C stops)" if keys is not None else " (Ctrl-C stops)"), err=True)
    saved_tty = capture_mod.quiet_keys(keys)
    unreadable: Optional[str] = None  # why the input stopped being read, when it did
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
                unreadable = one_line(exc)
                stop = f"unreadable input ({unreadable})"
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
        raise CLIError(EXIT_INPUT, f"{one_line(question)}; the log {log_path} holds every line")
    try:
        cap.finish()
    except InputFileError as exc:
        raise CLIError(EXIT_INPUT, f"{one_line(exc)}; the log {log_path} holds every line") from None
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
        if unreadable is not None:  # the cause, not its consequence
            raise CLIError(EXIT_INPUT, f"{unreadable}; the log {log_path} holds every line received")
        raise CLIError(EXIT_INPUT, f"{cap.stream.seen} readings captured; at least {_trical.MIN_SAMPLES} "
                                   f"are needed (the log {log_path} holds every line received)")
    kwargs = dict(cap.motioncal_unit(), input_columns=r.mapping())
    try:
        cal = cap.stream.calibrate(force=force, **kwargs)
    except RefusedError as exc:
        click.echo(format_summary(exc.calibration))
        click.echo(note)
        raise CLIError(EXIT_CALIBRATION, f"{one_line(exc)} (--force writes it anyway; the log {log_path} is kept)") from None
    except (InputError, CalibrationError) as exc:
        click.echo(note)
        raise CLIError(EXIT_CALIBRATION, f"calibration failed: {one_line(exc)} (the log {log_path} is kept)") from None
    if require == "good" and cal.verdict != "good" and not force:
        click.echo(format_summary(cal))
        click.echo(note)
        raise CLIError(EXIT_CALIBRATION, f"calibration is {cal.verdict}, not good (--require good): "
                       + "; ".join(x.message for x in cal.reasons))
    files: Dict[str, Union[str, bytes]] = {}
    if output is not None:
        files[output] = cal.to_json()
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
