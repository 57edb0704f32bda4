"""The summary that ``trical calibrate`` (report, capture) prints: the verdict and its reasons,
M and b with their standard errors, coverage, the fit's checks, the magnitude error, the solver."""

from __future__ import annotations

from typing import List, Optional, Tuple

import numpy as np

from ..export import line_text
from ..io import Readings
from ..result import Calibration
from ..verdict import direction_words, heading_words

SENSOR_NAMES = {"accel": "accelerometer", "mag": "magnetometer"}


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
    if cal.model == "yaw":
        y = cal.yaw
        vertical = ("the vertical axis' gain and coupling from its tilts" if y["vertical_calibrated"] else
                    "the vertical axis' gain taken as the horizontal's (the log hardly tilts)")
        lines.append(f"  model:  yaw: turns about the vertical (up: {direction_words(y['up'])}), tilted up to "
                     f"{y['tilt_deg']:.1f} degrees ({y['tilt_rms_deg']:.1f} RMS), at a dip of {y['dip_deg']:.1f} "
                     f"degrees; {vertical}; headings without a reading: {y['arc_gap_deg']:.0f} degrees")
    elif cal.model != "full":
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
    if cal.coverage is not None and cal.model != "yaw":  # the yaw model's coverage is its headings (above)
        cov = cal.coverage
        missing = cov["missing"] or "every cell holds a reading"
        lines.append(f"  coverage: {100 * cov['fraction']:.0f} % of {cov['cells']} equal-area cells of the sphere; "
                     f"{missing}")
    lines += _fit_lines(cal)
    if cal.heading is not None:
        lacks = ("" if cal.model == "full" else
                 f"; over the log's attitudes (every heading, tilts up to {cal.yaw['tilt_deg']:.0f} degrees)"
                 if cal.model == "yaw" else f"; not counting the errors the {cal.model} model lacks (above), which "
                 "can be larger")
        lines.append(f"  heading: {heading_words(cal.heading)}{lacks}")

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
    return "\n".join(line_text(x) for x in lines)  # a file name's or a unit's newline stays on its line

