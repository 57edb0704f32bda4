"""``trical poses``: the still intervals of a continuous log (trical.detect_static), listed and
written as CSV; the still readings that ``trical calibrate --static`` calibrates from."""

from __future__ import annotations

from typing import Tuple

import click

from ..export import line_text
from ..io import Readings
from ..static import StaticPoses, detect_static
from .common import EXIT_CALIBRATION, EXIT_INPUT, CLIError, columns_note, load_samples, one_line
from .files import check_distinct, check_writable, to_stdout, write_atomic
from .options import CONTEXT, columns_option, min_duration_option, rate_option, window_option


def log_rate(samples: Readings) -> float:
    """The log's rate (--rate, a time column or a preamble line); exit 2 when there is none."""
    if samples.rate is not None:
        return float(samples.rate)
    raise CLIError(EXIT_INPUT, f"{samples.source}: the sampling rate is needed to find still "
                               "intervals and the file has no time column (t, time, timestamp, "
                               "time_ms, ...) nor a preamble line such as 'Fs,100': give it with "
                               "--rate HZ")


def find_poses(samples: Readings, window: float, min_duration: float) -> StaticPoses:
    """trical.detect_static on the file's readings (and its gyro columns, when named)."""
    hz = log_rate(samples)
    try:
        return detect_static(samples.data, hz, samples.gyro, window=window,
                                    min_duration=min_duration)
    except ValueError as exc:
        raise CLIError(EXIT_INPUT, f"{samples.source}: {one_line(exc)}") from None


def still_readings(samples: Readings, window: float, min_duration: float) -> Tuple[Readings, str]:
    """The readings of the still intervals only, and a line for the summary."""
    poses = find_poses(samples, window, min_duration)
    if len(poses) == 0:
        raise CLIError(EXIT_CALIBRATION,
                       f"calibration refused: no still interval of at least {min_duration:g} s in "
                       f"{samples.source} (the sensor never rested; --min-duration shorter, or "
                       f"record poses held for a few seconds){columns_note(samples)}")
    keep = poses.mask()
    still = samples.subset(keep)
    gyro = "" if samples.gyro is None else " and gyro"
    note = (f"  static: {len(poses)} still interval{'s' if len(poses) != 1 else ''}, "
            f"{poses.still_samples} of {poses.samples} readings (accelerometer{gyro} variance, "
            f"{window:g} s blocks at {poses.rate:.4g} Hz, at least {min_duration:g} s; "
            f"'trical poses' lists them)")
    return still, note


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



@click.command(context_settings=CONTEXT)
@click.argument("input", metavar="INPUT")
@click.option("--sensor", type=click.Choice(["accel", "mag"]), default="accel", show_default=True,
              help="Whose columns to read when the header names several sensors (with accel, "
                   "named gyro columns take part too). Example: --sensor mag")
@columns_option
@rate_option
@window_option
@min_duration_option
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
    check_writable(output, "--output")
    check_distinct({"INPUT": input}, {"--output": output})
    samples = load_samples(input, columns, sensor=sensor, rate=rate)
    found = find_poses(samples, window, min_duration)
    if output is not None:
        write_atomic(output, poses_csv(found, samples))  # '-': on stdout, the summary on stderr
    click.echo(format_poses(found, samples), err=to_stdout(output))
    if output is not None and output != "-":
        click.echo(f"  wrote {output}")
