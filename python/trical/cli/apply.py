"""``trical apply``: a parameters file applied to readings, written as CSV."""

from __future__ import annotations

import csv
import io

import click
import numpy as np

from ..export import line_text
from ..io import Readings
from .common import EXIT_INPUT, CLIError, load_calibration, load_samples, one_line
from .files import check_distinct, check_writable, write_atomic
from .options import CONTEXT, columns_option
from .summary import field_text, unit_labels


@click.command(context_settings=CONTEXT)
@click.argument("params", metavar="PARAMS.json")
@click.argument("input", metavar="INPUT")
@columns_option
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
    check_writable(output, "--output")
    check_distinct({"PARAMS.json": params, "INPUT": input}, {"--output": "-" if output is None else output})
    samples = load_samples(input, columns, sensor=cal.sensor, calibration=cal, params=params)
    try:
        out = np.asarray(cal.apply(samples.data), dtype=np.float64)
    except ValueError as exc:
        raise CLIError(EXIT_INPUT, f"{params} applied to {samples.source}: {one_line(exc)}") from None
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
