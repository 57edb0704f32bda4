"""``trical export``: a parameters file in the format an autopilot, its ground station or a
firmware reads (trical.paramfiles, trical.autopilot, trical.export)."""

from __future__ import annotations

import click

from .. import autopilot, paramfiles
from .common import EXIT_CALIBRATION, EXIT_INPUT, CLIError, c_header_text, header_prefix, load_calibration, one_line
from .files import check_distinct, check_writable, write_atomic
from .options import CONTEXT


@click.command(context_settings=CONTEXT)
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
    check_writable(output, "--output")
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
    if fmt != "json" and cal.verdict is None:
        click.echo(f"trical: warning: {params} records no verdict: whether its readings support this calibration "
                   "is unknown (calibrate again with this trical to have it judged)", err=True)
    if fmt != "json" and cal.verdict == "refused" and not force:  # what a firmware or an autopilot will apply
        raise CLIError(EXIT_CALIBRATION, f"{params}: the calibration's verdict is refused (it was saved with "
                                         "--force): the readings do not support it; --force exports it anyway")
    exp = None
    if fmt == "json":
        text = cal.to_json()
    elif fmt == "c":
        text = c_header_text(cal, header_prefix(prefix, cal.sensor), f"{params}: cannot export as c")
    else:
        try:
            vehicle = None if vehicle_file is None else paramfiles.read_params_file(vehicle_file)
        except paramfiles.ParamFileError as exc:
            raise CLIError(EXIT_INPUT, f"--params {one_line(exc)}") from None
        try:
            text, exp = paramfiles.export_file(cal, fmt, source=params, input_unit=input_unit, lossy=lossy,
                                               orientation=orientation, instance=instance, device_id=device_id,
                                               vehicle=vehicle, system_id=system_id)
        except autopilot.InputUnitError as exc:
            raise CLIError(EXIT_INPUT, f"{exc.option}: {one_line(exc)}") from None
        except autopilot.RangeError as exc:
            raise CLIError(EXIT_INPUT, f"{params}: cannot export as {fmt}: {one_line(exc)}") from None
        except autopilot.ExportError as exc:
            raise CLIError(EXIT_CALIBRATION, f"{params}: cannot export as {fmt}: {one_line(exc)}") from None
        if strict and exp.warnings:
            raise CLIError(EXIT_CALIBRATION, f"{params}: not exported (--strict): {one_line(exp.warnings[0])}"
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
