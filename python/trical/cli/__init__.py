"""The ``trical`` command: calibrate, apply, poses, capture, report, export, send, align.

Exit status (DESIGN.md): 0 success; 2 bad usage or unreadable/invalid input (one line on
stderr, no traceback); 3 the calibration failed or was refused (the reason on stderr).
Outputs are written only on success, every one whole or none (files.write_all_atomic), never
onto an input whatever path names it (files.check_distinct).

One module per command; common (exit statuses, errors, inputs, running a calibration), files
(outputs), options (shared options) and summary (the calibration summary) are what they share.
"""

from __future__ import annotations

import os
import sys
from typing import Optional, Sequence

import click

from .. import _trical
from . import align, apply, calibrate, capture, export, poses, report, send
from .common import EXIT_INPUT, EXIT_INTERNAL, EXIT_OK, CLIError, one_line
from .options import CONTEXT

__all__ = ["cli", "main"]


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


cli.add_command(calibrate.calibrate)
cli.add_command(apply.apply)
cli.add_command(report.report)
cli.add_command(poses.poses)
cli.add_command(capture.capture)
cli.add_command(export.export)
cli.add_command(send.send)
cli.add_command(align.align_command, name="align")


def _usage_message(exc: click.exceptions.UsageError) -> str:
    ctx = exc.ctx
    cmd = ctx.command_path if ctx is not None else "trical"
    return f"{cmd}: error: {one_line(exc.format_message())} (see '{cmd} --help')"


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
        click.echo(f"trical: error: {one_line(exc.format_message())}", err=True)
        code = EXIT_INPUT
    except CLIError as exc:
        click.echo(f"trical: error: {one_line(exc.message)}", err=True)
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
        click.echo(f"trical: internal error: {type(exc).__name__}: {one_line(exc)} "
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




def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except OSError:  # pragma: no cover
        pass
