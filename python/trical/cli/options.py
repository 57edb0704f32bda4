"""The options several commands share, with their help texts, and the context settings."""

from __future__ import annotations

import math

import click

from ..calibration import DEFAULT_METHODS, METHODS
from ..result import MODELS
from ..units import UNITS


def positive_number(ctx, param, value):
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


def method_option(help_extra: str = ""):
    methods = METHODS
    described = "; ".join(f"{m} ({_METHOD_HELP[m]})" if m in _METHOD_HELP else m for m in methods)
    return click.option(
        "--method", type=click.Choice(methods), default=None,
        help=f"Solver: {described}. Default: " +
             ", ".join(f"{m} for {s}" for s, m in sorted(DEFAULT_METHODS.items())) + ". " +
             help_extra + "Example: --method paper")


columns_option = click.option(
    "--columns", metavar="X,Y,Z", default=None,
    help="The three columns holding x, y, z, in that order: names from the header row or 0-based "
         "indices, comma-separated. Default: the columns the header names for the sensor (mx, mag_x, "
         "magX, x, x_mean, ...), put in x, y, z order by their names; without names the first three "
         "of three to five numeric columns, and for six or more a question (exit 2) that lists the "
         "candidates. Example: --columns mx,my,mz  or  --columns 3,4,5")
sensor_option = click.option(
    "--sensor", type=click.Choice(["accel", "mag"]), required=True,
    help="accel (accelerometer: starts from M = I) or mag (magnetometer: starts from the "
         "algebraic ellipsoid fit). Example: --sensor mag")
field_option = click.option(
    "--field", type=float, default=1.0, show_default=True, callback=positive_number, metavar="F",
    help="Magnitude the calibrated output should have: 1 for unit vectors, 9.80665 for m/s^2, "
         "the local field strength in uT. Example: --field 9.80665")
input_unit_option = click.option(
    "--input-unit", metavar="U", default=None,
    help="Unit of the raw readings, recorded in the JSON and the summary (the offset b is in "
         "this unit). Example: --input-unit counts")
output_unit_option = click.option(
    "--output-unit", metavar="U", default=None,
    help="Unit of the calibrated output (the unit of --field). Example: --output-unit m/s^2")
#: --canonical spellings -> trical.calibrate(canonical=...)
CANONICAL = {"symmetric": "symmetric", "upper": "upper_triangular",
             "upper_triangular": "upper_triangular"}

canonical_option = click.option(
    "--canonical", type=click.Choice(list(CANONICAL)), default="symmetric", show_default=True,
    callback=lambda ctx, param, value: CANONICAL[value],
    help="Which of the equally good matrices R*M to return: symmetric (the polar factor, rotates "
         "the axes least) or upper (upper triangular, also spelled upper_triangular: axes tied to "
         "the sensor's x axis and xy plane, usual for accelerometers). Example: --canonical upper")

model_option = click.option(
    "--model", type=click.Choice(MODELS), default="auto", show_default=True,
    help="Which parameters to estimate: full (scale, cross-coupling and offset: 9), diagonal (a scale "
         "per axis and the offset: 6), offset (one radius and the offset: 4), yaw (a vehicle turned about "
         "its vertical only: needs --up-columns or --level, and the dip), or auto: the largest that the "
         "readings determine (six static poses get diagonal; with the yaw model's inputs, yaw for a "
         "yaw-only log). Example: --model diagonal")
units_option = click.option(
    "--units", type=click.Choice(list(UNITS)), default=None,
    help="Unit of the raw readings: recorded in the JSON (as input_unit) and used to check that the "
         "fitted field magnitude is plausible (Earth's field 15-90 uT raw; gravity 0.85-1.15 g raw). "
         "Example: --units uT")
force_option = click.option(
    "--force", is_flag=True, default=False,
    help="Write the outputs even when the verdict is refused (the JSON then says \"verdict\": "
         "\"refused\"); the exit status is 3 all the same. Example: --force")
robust_option = click.option(
    "--robust/--no-robust", default=None,
    help="Robust estimation (README, \"Robustness\"): weigh each reading by its fit (Tukey's "
         "biweight), so that outliers (a magnet nearby, a bump, zero rows) and readings at the ADC's "
         "rails get weight 0 (counted as \"rejected\" in the JSON). Default: the method's (off). "
         "Not for paper, quartic. Example: --robust")
require_option = click.option(
    "--require", type=click.Choice(["usable", "good"]), default="usable", show_default=True,
    help="The verdict needed for exit status 0 and written files: usable (the default) or good "
         "(then a usable calibration exits 3 too). Example: --require good")

rate_option = click.option(
    "--rate", type=float, default=None, metavar="HZ", callback=positive_number,
    help="Sampling rate of the log in readings per second, for --static and 'poses' (default: "
         "from a time column such as t, time, timestamp, time_ms, its unit from its name, values or "
         "steps, or a preamble line such as 'Fs,100'; the summary says which). Example: --rate 100")
window_option = click.option(
    "--window", type=float, default=0.5, show_default=True, metavar="S", callback=positive_number,
    help="Static-pose detection: seconds per block; each block is judged still or moving by "
         "the variance of its readings against the log's quietest block. Example: --window 0.25")
min_duration_option = click.option(
    "--min-duration", type=float, default=1.0, show_default=True, metavar="S",
    callback=positive_number,
    help="Static-pose detection: the shortest still interval kept, in seconds. "
         "Example: --min-duration 2")

location_option = click.option(
    "--location", metavar="LAT,LON[,ALT_M]", default=None,
    help="A magnetometer: where it is used (geodetic latitude and longitude in degrees, altitude in metres "
         "above the WGS 84 ellipsoid, default 0): the Earth's field model (WMM, the extra trical[field]) gives "
         "the expected strength, dip and declination; a fitted field (in --units uT, gauss, mG, nT) or a "
         "measured dip that disagrees is reason field_mismatch, and the heading estimate takes the model's "
         "dip. Example: --location 52.0,4.37,10")
date_option = click.option(
    "--date", "date", metavar="YYYY-MM-DD", default=None,
    help="With --location: the date of the recording, for the field model (default: today). "
         "Example: --date 2026-03-14")
local_field_option = click.option(
    "--local-field", "local_field", is_flag=True, default=False,
    help="With --location: scale the calibrated output to the field model's strength there, in uT "
         "(--field and --output-unit uT from the model). Example: --local-field")


def field_model_options(f):
    """--location, --date, --local-field (calibrate, align)."""
    for option in reversed((location_option, date_option, local_field_option)):
        f = option(f)
    return f


def calibration_options(f):
    """--units, --field, --canonical, --input-unit, --output-unit, --force, --require (calibrate, capture)."""
    for option in reversed((units_option, field_option, canonical_option, input_unit_option,
                            output_unit_option, force_option, require_option)):
        f = option(f)
    return f


CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}

