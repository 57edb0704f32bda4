"""``trical report``: calibrate and draw the figures a user needs to judge the result
(trical.report, matplotlib: the extra trical[report])."""

from __future__ import annotations

import os

import click

from .. import report as report_mod
from .common import (EXIT_CALIBRATION, EXIT_INPUT, CLIError, check_units, load_samples, motion_window,
                     run_calibration, warn_reasons)
from .files import check_distinct, write_all_atomic
from .options import (CONTEXT, canonical_option, columns_option, field_option, force_option, input_unit_option,
                      method_option, model_option, output_unit_option, robust_option, sensor_option, units_option)
from .summary import format_summary


@click.command(context_settings=CONTEXT)
@click.argument("input", metavar="INPUT")
@sensor_option
@columns_option
@click.option("--output-dir", "-d", metavar="DIR", default="trical-report", show_default=True,
              help="Folder for the figures (PNG), params.json and summary.txt; created when "
                   "missing. Example: --output-dir docs/figures")
@method_option("Used for params.json and the magnitude and point-cloud figures; the "
                "convergence figures always run paper and quartic. ")
@field_option
@canonical_option
@input_unit_option
@output_unit_option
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
@model_option
@units_option
@force_option
@robust_option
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
    files["params.json"] = cal.to_json()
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
