"""``trical align``: an accelerometer and a magnetometer recorded together: each calibrated, then
the rotation between their calibrated frames and the dip (trical.align), from the still poses."""

from __future__ import annotations

import json
from typing import Dict, Union

import click

from .._trical import DIP_MEASURED
from ..align import Alignment, align
from ..errors import CalibrationError, InputError
from ..export import joint_c_header
from ..fieldmodel import heading_dip
from ..persistence import FORMAT_VERSION
from .common import (EXIT_CALIBRATION, EXIT_INPUT, CLIError, header_prefix, load_calibration, load_samples,
                     local_output, located_field, one_line, paired, run_calibration, warn_reasons)
from .files import check_distinct, check_writable, to_stdout, write_all_atomic
from .options import (CONTEXT, field_model_options, force_option, method_option, min_duration_option, rate_option,
                      window_option)
from .poses import log_rate, still_readings
from .summary import format_summary

#: the joint parameters file's "format" (its "version" is the calibration file's)
JOINT_FORMAT = "trical-alignment"


def alignment_lines(a: Alignment) -> str:
    se = ", ".join(f"{x:.3f}" for x in a.rotation_se_deg)
    rows = "\n".join("    " + " ".join(f"{x:+.6f}" for x in row) for row in a.rotation)
    return (f"trical: alignment {'DETERMINED' if a.determined else 'NOT DETERMINED'}: {a.message}\n"
            f"  rotation R (calibrated magnetometer -> accelerometer frame; h_accel = R h_mag):\n{rows}\n"
            f"  angle:  {a.angle_deg:.3f} +- {a.angle_se_deg:.3f} deg (one standard error about x, y, z: {se} deg)\n"
            f"  dip:    {a.dip_deg:.3f} +- {a.dip_se_deg:.3f} deg below the horizontal\n"
            f"  poses:  {a.poses} still poses, {a.still_samples} readings; the angle between up and the field "
            f"varies {a.misfit_deg:.3f} deg RMS about its fit")


@click.command(context_settings=CONTEXT)
@click.argument("input", metavar="INPUT")
@click.option("--accel-columns", default=None, metavar="COLS",
              help="The accelerometer's three columns, by name or 0-based index (default: by their names, "
                   "such as ax, ay, az). Example: --accel-columns ax,ay,az")
@click.option("--mag-columns", default=None, metavar="COLS",
              help="The magnetometer's three columns (default: by their names, such as mx, my, mz). "
                   "Example: --mag-columns 3,4,5")
@click.option("--accel-params", metavar="PARAMS.json", default=None,
              help="Use this calibration of the accelerometer (a parameters file of 'trical calibrate') instead "
                   "of calibrating it from the log's still poses: a factory-calibrated or earlier-calibrated "
                   "accelerometer. Example: --accel-params acc.json")
@method_option()
@rate_option
@window_option
@min_duration_option
@click.option("--output", "-o", metavar="JOINT.json", default=None,
              help="Write both calibrations and the alignment (JSON: format trical-alignment, version 1). "
                   "'-' writes it to standard output (and the summary to standard error). Example: --output joint.json")
@click.option("--header", metavar="JOINT.h", default=None,
              help="Also write a C header with both calibrations and the rotation. Example: --header imu_cal.h")
@click.option("--prefix", metavar="NAME", default=None,
              help="Prefix of the names in the C header (default: trical_imu). Example: --prefix imu_cal")
@field_model_options
@force_option
def align_command(input, accel_columns, mag_columns, accel_params, method, rate, window, min_duration, output, header,
                  prefix, location, date, local_field, force):
    """Calibrate an accelerometer and a magnetometer logged together in INPUT, then find the
    rotation between their calibrated frames and the field's dip.

    Each sensor's calibration fixes its matrix only up to a rotation; a tilt-compensated heading
    errs by up to the angle between the two sensors' frames. At every still pose the angle
    between gravity and the field is the same, which determines that rotation: hold the device
    still for a second or more in 6 or more orientations (faces and edges up), moving between
    them. The accelerometer is calibrated from those still poses, the magnetometer from every
    reading. Needs the sampling rate (--rate, a time column or a preamble line).

    Exit status 3 and no files when a calibration is refused or the rotation is not determined
    (too few poses, or all one way up), unless --force.

    \b
    Examples (run in the repository; the file is bundled in examples/data/):
      trical align examples/data/synthetic_imu/imu_log.csv --output joint.json --header imu_cal.h
    """
    if input == "-":
        raise click.UsageError("INPUT must be a file: align reads it for each sensor's columns")
    check_writable(output, "--output")
    if header == "-":
        raise click.BadParameter("give a file name (only --output can be '-')", param_hint="'--header'")
    check_writable(header, "--header")
    check_distinct({"INPUT": input, "--accel-params": accel_params}, {"--output": output, "--header": header})
    prefix = header_prefix(prefix, "imu")
    local = located_field(location, date, local_field, "mag")
    scaled = local_output(local, local_field, 1.0, None)
    accel, mag = paired(load_samples(input, accel_columns, sensor="accel", rate=rate, option="--accel-columns"),
                        load_samples(input, mag_columns, sensor="mag", rate=rate, option="--mag-columns"), "align")
    if set(accel.indices) & set(mag.indices):
        raise CLIError(EXIT_INPUT, f"{input}: the accelerometer's columns ({accel.describe_columns()}) and the "
                                   f"magnetometer's ({mag.describe_columns()}) share a column: choose each sensor's "
                                   f"with --accel-columns and --mag-columns")
    hz = log_rate(accel)
    if accel_params is not None:
        acc_cal, still, static_note = load_calibration(accel_params), None, f"trical: accelerometer calibration from {accel_params}"
        if acc_cal.sensor != "accel":
            raise CLIError(EXIT_INPUT, f"{accel_params}: a calibration of the {acc_cal.sensor}, not of the accelerometer")
        if acc_cal.verdict == "refused" and not force:
            raise CLIError(EXIT_CALIBRATION, f"{accel_params}: its calibration was refused (verdict refused): "
                                             "calibrate the accelerometer again, or --force")
    else:
        still, static_note = still_readings(accel, window, min_duration)
        acc_cal = run_calibration(still, "accel", None, force=force, motion_window=0)
    mag_cal = run_calibration(mag, "mag", method, force=force, motion_window=0, **scaled,
                              **({} if local is None else local.settings(None)))
    try:
        a = align(accel.data, mag.data, acc_cal, mag_cal, hz, window=window, min_duration=min_duration)
    except (InputError, CalibrationError) as exc:
        raise CLIError(EXIT_CALIBRATION, f"alignment refused: {one_line(exc)}") from None
    if a.determined:  # the magnetometer's expected heading error at the dip the log measured, not an assumed one;
        # with --location, that dip checked against the field model's (reason field_mismatch)
        measured = (heading_dip(a.dip_deg, DIP_MEASURED) if local is None else
                    local.settings(None, measured_dip_deg=a.dip_deg))
        mag_cal = run_calibration(mag, "mag", method, force=force, motion_window=0, **scaled, **measured)
    files: Dict[str, Union[str, bytes]] = {}
    if a.determined or force:
        if output is not None:
            files[output] = json.dumps({"format": JOINT_FORMAT, "version": FORMAT_VERSION, "accel": acc_cal.to_dict(),
                                        "mag": mag_cal.to_dict(), "alignment": a.to_dict()}, indent=2) + "\n"
        if header is not None:
            try:
                files[header] = joint_c_header(acc_cal, mag_cal, a, prefix)
            except ValueError as exc:
                raise CLIError(EXIT_INPUT, f"--header {header}: {one_line(exc)}") from None
    write_all_atomic(files)
    err = to_stdout(output)
    if still is not None:  # calibrated here (not --accel-params: its file says what it is)
        click.echo(format_summary(acc_cal, still), err=err)
    click.echo(static_note, err=err)
    click.echo(format_summary(mag_cal, mag), err=err)
    click.echo(alignment_lines(a), err=err)
    if a.determined:
        click.echo(f"  the heading above leaves out the rotation's own standard error ({a.angle_se_deg:.2g} deg), "
                   "an error of the reference it is levelled with", err=err)
    if a.dip_deg < 0:
        click.echo(f"trical: warning: the field points up at the still poses (dip {a.dip_deg:.1f} degrees): the "
                   "southern magnetic hemisphere, or a magnetometer axis inverted (a left-handed mounting: check the "
                   "signs of its axes), or an accelerometer that reads -1 g up at rest", err=True)
    if local is not None:
        click.echo(f"  field model: {local.words()}; the measured dip compared with its dip", err=err)
    for path in files:
        if path != "-":
            click.echo(f"  wrote {path}", err=err)
    warn_reasons(acc_cal)
    warn_reasons(mag_cal)
    if not a.determined:
        raise CLIError(EXIT_CALIBRATION, f"alignment not determined{' (written anyway: --force)' if force else ''}: "
                                         f"{a.message}")
    if "refused" in (acc_cal.verdict, mag_cal.verdict):  # only with --force: written, and still not a success
        raise CLIError(EXIT_CALIBRATION, "a calibration was refused (written anyway: --force)")
