"""``trical calibrate``: calibrate from a file of readings (or a flight log), judge, print the
summary, write the parameters file and the C header."""

from __future__ import annotations

import dataclasses
from typing import Any, Dict, Optional, Tuple, Union

import click
import numpy as np

from .. import _trical, flightlog
from ..fieldmodel import LocalField
from ..io import Readings
from ..table import InputFileError
from ..timebase import stated_rate
from ..units import input_unit_of
from .common import (EXIT_CALIBRATION, EXIT_INPUT, CLIError, c_header_text, check_units, header_prefix, load_samples,
                     local_output, located_field, motion_window, one_line, paired, run_calibration, warn_reasons)
from .files import check_distinct, check_writable, to_stdout, write_all_atomic
from .options import (CONTEXT, calibration_options, columns_option, field_model_options, method_option,
                      min_duration_option, model_option, rate_option, robust_option, sensor_option, window_option)
from .poses import still_readings
from .summary import format_summary


#: --level's choices: the device's axis that points up.
LEVEL_AXES = ("+x", "-x", "+y", "-y", "+z", "-z")


@click.command(context_settings=CONTEXT)
@click.argument("input", metavar="INPUT")
@sensor_option
@method_option()
@model_option
@columns_option
@calibration_options
@robust_option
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
@rate_option
@window_option
@min_duration_option
@click.option("--heading-dip", "heading_dip", type=click.FloatRange(-90, 90, min_open=True, max_open=True), default=None,
              metavar="DEG",
              help="A magnetometer: the magnetic field's dip (inclination) where the device is used, in degrees, "
                   "for the expected heading error (default 60, mid-latitudes; the summary says it is assumed) and "
                   "the yaw model; negative in the southern hemisphere (the field points up). "
                   "Example: --heading-dip 64")
@click.option("--up-columns", "up_columns", default=None, metavar="COLS",
              help="A magnetometer on a vehicle that turns about its vertical only: the accelerometer's three "
                   "columns in INPUT (by name or 0-based index), the up direction of each reading, for the yaw "
                   "model (with --location or --heading-dip). Example: --up-columns ax,ay,az")
@click.option("--level", type=click.Choice(LEVEL_AXES), default=None, metavar="AXIS",
              help="The same for a device assumed level, without an accelerometer: its axis that points up "
                   f"({', '.join(LEVEL_AXES)}; -z for a board whose z axis points down, as in NED). Example: --level +z")
@field_model_options
@click.option("--instance", type=click.IntRange(0, 9), default=None, metavar="K",
              help="A flight log (ArduPilot DataFlash .bin, PX4 ULog .ulg): which compass or accelerometer "
                   "instance to read, when it logs several. Example: --instance 1")
def calibrate(input, sensor, method, model, columns, units, field, canonical, input_unit, output_unit,
              force, require, robust, output, header, prefix, static, rate, window, min_duration, heading_dip,
              up_columns, level, location, date, local_field, instance):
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
      trical calibrate examples/data/synthetic_vehicle/yaw_turns.csv --sensor mag --columns mx,my,mz \\
          --up-columns ax,ay,az --heading-dip 64
    """
    check_writable(output, "--output")
    if header == "-":
        raise click.BadParameter("give a file name (only --output can be '-')",
                                 param_hint="'--header'")
    check_writable(header, "--header")
    check_distinct({"INPUT": input}, {"--output": output, "--header": header})
    prefix = header_prefix(prefix, sensor)
    check_units(units, input_unit)
    local = located_field(location, date, local_field, sensor)
    if local is not None and heading_dip is not None:
        raise click.UsageError("--heading-dip and --location both give the dip: give one")
    yaw = yaw_inputs(model, sensor, up_columns, level, static, input, local, heading_dip)
    up = None
    if flightlog.kind_of(input) is not None:
        if up_columns is not None:
            raise click.UsageError("--up-columns is for a text log (a flight log's accelerometer is not read with it)")
        samples, units = flight_log_samples(input, sensor, instance, columns, units, input_unit, rate)
    elif instance is not None:
        raise click.UsageError("--instance is for flight logs (ArduPilot DataFlash .bin, PX4 ULog .ulg)")
    elif up_columns is not None:
        up, samples = paired(load_samples(input, up_columns, sensor="accel", rate=rate, option="--up-columns"),
                             load_samples(input, columns, sensor=sensor, rate=rate), "the yaw model")
        if set(up.indices) & set(samples.indices):
            raise CLIError(EXIT_INPUT, f"{input}: the accelerometer's columns ({up.describe_columns()}) and the "
                                       f"magnetometer's ({samples.describe_columns()}) overlap: give each sensor's "
                                       "with --up-columns and --columns")
    else:
        samples = load_samples(input, columns, sensor=sensor, rate=rate)
    if level is not None:
        axis = np.zeros(3)
        axis["xyz".index(level[1])] = 1.0 if level[0] == "+" else -1.0
        yaw["up"] = np.tile(axis, (samples.data.shape[0], 1))
    elif up is not None:
        yaw["up"] = up.data
    static_note = ""
    if static:
        samples, static_note = still_readings(samples, window, min_duration)
    # --static: the still intervals' readings, whose motion the detector has judged already
    expected = {} if local is None else local.settings(input_unit_of(units, input_unit))
    cal = run_calibration(samples, sensor, method, force=force, require=require, model=model, units=units,
                          canonical=canonical, input_unit=input_unit,
                          **local_output(local, local_field, field, output_unit),
                          motion_window=0 if static else motion_window(samples, window),
                          **({} if robust is None else {"robust": robust}),
                          **({} if heading_dip is None else {"heading_dip_deg": abs(heading_dip)}), **expected, **yaw)
    files: Dict[str, Union[str, bytes]] = {}
    if output is not None:
        files[output] = cal.to_json()  # '-': on stdout, the summary on stderr
    if header is not None:
        files[header] = c_header_text(cal, prefix, f"--header {header}")
    write_all_atomic(files)
    err = to_stdout(output)
    click.echo(format_summary(cal, samples), err=err)
    if static_note:
        click.echo(static_note, err=err)
    if local is not None:
        compared = ("the fitted field compared with its strength" if "field_expected" in expected else
                    "the strength not compared (readings in no magnetic unit: --units uT, gauss, mG or nT)")
        click.echo(f"  field model: {local.words()}; {compared}; the heading estimate at its dip", err=err)
    for path in files:
        if path != "-":
            click.echo(f"  wrote {path}", err=err)
    warn_reasons(cal)
    if cal.verdict == "refused":  # --force: written, and still not a success
        raise CLIError(EXIT_CALIBRATION, "calibration refused (written anyway: --force): "
                       + "; ".join(x.message for x in cal.reasons if x.refuses))



def yaw_inputs(model: str, sensor: str, up_columns: Optional[str], level: Optional[str], static: bool, input: str,
               local: Optional[LocalField], heading_dip: Optional[float]) -> Dict[str, Any]:
    """The yaw model's dip (calibrate()'s dip_deg: the field model's inclination, else --heading-dip) where
    --up-columns or --level is given; usage errors for what does not go with it."""
    if up_columns is None and level is None:
        if model == "yaw":
            raise click.UsageError("--model yaw needs each reading's up direction: --up-columns (the accelerometer's "
                                   "columns) or --level AXIS (a device held level)")
        return {}
    if up_columns is not None and level is not None:
        raise click.UsageError("--up-columns and --level both give the up direction: give one")
    if sensor != "mag":
        raise click.UsageError("--up-columns and --level are for a magnetometer (--sensor mag): the yaw model")
    if static:
        raise click.UsageError("--static is for still poses; the yaw model takes every reading of the turns")
    if up_columns is not None and input == "-":
        raise click.UsageError("--up-columns reads INPUT twice: give a file, not '-'")
    dip = local.inclination_deg if local is not None else heading_dip
    if dip is None:
        raise click.UsageError("the yaw model needs the field's dip (inclination) where the vehicle is: --location "
                               "LAT,LON (the World Magnetic Model's) or --heading-dip DEG")
    if abs(dip) > _trical.YAW_MAX_DIP_DEG:
        raise CLIError(EXIT_INPUT, f"the dip is {dip:.1f} degrees: beyond {_trical.YAW_MAX_DIP_DEG} the horizontal "
                                   "field is too weak for a compass, and the yaw model does not calibrate one")
    return {"dip_deg": float(dip)}


def flight_log_samples(path: str, sensor: str, instance: Optional[int], columns: Optional[str],
                       units: Optional[str], input_unit: Optional[str], rate: Optional[float]) -> Tuple[Readings, str]:
    """A flight log's readings before the autopilot's calibration (trical.flightlog), and their
    unit (the log's: --units or --input-unit must agree with it)."""
    if columns is not None:
        raise click.UsageError("--columns is not for a flight log: its messages name the axes")
    try:
        samples = flightlog.read_flight_log(path, sensor, instance)
    except InputFileError as exc:
        raise CLIError(EXIT_INPUT, one_line(exc)) from None
    unit = samples.log["unit"]
    given = units or input_unit
    if given is not None and given != unit:
        raise click.UsageError(f"{path} logs its readings in {unit}, not {given}: leave --units/--input-unit out")
    if rate is not None:
        samples = dataclasses.replace(samples, timing=stated_rate(rate, samples.timing))
    for w in samples.warnings:
        click.echo(f"trical: warning: {w}", err=True)
    return samples, unit
