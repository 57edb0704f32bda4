"""``trical send``: a magnetometer calibration sent to a board as MotionCal's packet, and the
board's echo checked (trical.send; pyserial: the extra trical[capture])."""

from __future__ import annotations

from typing import Optional

import click

from .. import autopilot
from .. import capture as capture_mod
from .. import send as send_mod
from ..result import Calibration
from .common import EXIT_CALIBRATION, EXIT_INPUT, CLIError, load_calibration, one_line
from .options import CONTEXT, positive_number


def send_calibration(cal: Calibration, port: str, baud: int, *, accel: Optional[Calibration] = None,
                     input_unit: Optional[str] = None, lossy: bool = False, timeout: float = 10.0,
                     what: str = "PARAMS.json") -> None:
    """MotionCal's calibration packet to the board on port, and its Cal1:/Cal2: echo checked
    (trical.send): exit 3 when the packet cannot hold the calibration or the board does not
    confirm it."""
    try:
        pkt = send_mod.packet(cal, accel, input_unit=input_unit, lossy=lossy)
    except autopilot.InputUnitError as exc:
        raise CLIError(EXIT_INPUT, f"{exc.option}: {one_line(exc)}") from None
    except autopilot.ExportError as exc:
        raise CLIError(EXIT_CALIBRATION, f"{what}: cannot send: {one_line(exc)}") from None
    try:
        source = capture_mod.open_source(port, baud)
    except OSError as exc:
        raise CLIError(EXIT_INPUT, one_line(exc)) from None
    click.echo(f"trical: sending the calibration to {port} (MotionCal's 68-byte packet) and waiting for the "
               f"board's Cal1:/Cal2: echo (at most {timeout:g} s)", err=True)
    try:
        result = send_mod.exchange(source.write, source.read, pkt, timeout=timeout)
    except send_mod.SendError as exc:
        raise CLIError(EXIT_CALIBRATION, f"{port}: {one_line(exc)}") from None
    except capture_mod.Disconnected as exc:
        raise CLIError(EXIT_CALIBRATION, f"{port}: the board went away before it confirmed ({one_line(exc)})") from None
    finally:
        source.close()
    cal1, cal2 = pkt.expected()
    click.echo(f"  sent:    hard iron {', '.join('%.6g' % v for v in cal1[6:9])} uT, field {cal1[9]:.6g} uT, soft iron "
               f"{', '.join('%.6g' % v for v in cal2)} (row by row), accelerometer zero-g "
               f"{', '.join('%.6g' % v for v in cal1[0:3])} m/s^2")
    click.echo(f"  stored:  the board echoed the same values ({result.sends} packet{'s' if result.sends != 1 else ''}, "
               f"{result.seconds:.1f} s): {result.lines[0]} / {result.lines[1]}")
    for note in pkt.notes:
        click.echo(f"trical: note: {note}", err=True)
    if pkt.loss:
        click.echo(f"trical: warning: {pkt.loss}", err=True)



@click.command(context_settings=CONTEXT)
@click.argument("params", metavar="PARAMS.json")
@click.option("--port", required=True, metavar="PORT",
              help="The board's serial port (pyserial). Example: --port /dev/ttyACM0")
@click.option("--baud", type=click.IntRange(min=50), default=115200, show_default=True,
              help="Serial speed in bits per second. Example: --baud 9600")
@click.option("--accel", "accel_file", metavar="ACC.json", default=None,
              help="Also send an accelerometer calibration's zero-g offsets (the packet holds no scale: with "
                   "--lossy, its cost stated). Without it the zero-g offsets are sent as 0, as MotionCal sends "
                   "them. Example: --accel acc.json")
@click.option("--input-unit", metavar="U", default=None,
              help="The unit of the raw readings when the calibration does not say (uT, mG, gauss, nT, "
                   "'0.1 uT'): the board applies the packet to readings in uT. Example: --input-unit uT")
@click.option("--lossy", is_flag=True, default=False,
              help="Send what the packet can hold of a calibration it cannot hold whole (the symmetric part of "
                   "an upper-triangular M; an accelerometer's offsets without its scale), the cost stated. "
                   "Example: --lossy")
@click.option("--timeout", type=float, default=10.0, show_default=True, metavar="S", callback=positive_number,
              help="Seconds to wait for the board's Cal1:/Cal2: echo (the packet is sent again every 2 s "
                   "meanwhile). Example: --timeout 20")
@click.option("--force", is_flag=True, default=False,
              help="Send a calibration whose verdict is refused all the same; the exit status is 3 all the "
                   "same. Example: --force")
def send(params, port, baud, accel_file, input_unit, lossy, timeout, force):
    """Send the magnetometer calibration in PARAMS.json to a board as MotionCal's "Send
    Calibration" does, and check that the board stored it.

    The board runs a MotionCal calibration sketch (Adafruit_Sensor_Calibration's, PJRC's): it
    receives the 68-byte packet (hard iron in uT, the field, the 6 soft-iron terms, the
    accelerometer and gyroscope zeros; CRC-16), stores it, and prints its stored values as
    Cal1:/Cal2: lines. trical waits for those and compares them with what it sent: exit 0 when
    they agree, 3 when they differ or nothing answers.

    \b
    Examples:
      trical send mag.json --port /dev/ttyACM0
      trical send mag.json --port /dev/ttyUSB0 --baud 9600 --accel acc.json --lossy
    """
    if port == "-":
        raise click.UsageError("--port must be the board's serial port (the packet goes to it and the answer comes "
                               "from it), not '-'")
    cal = load_calibration(params)
    acc = None if accel_file is None else load_calibration(accel_file)
    for what, c in ((params, cal), (accel_file, acc)):
        if c is None:
            continue
        if c.verdict == "refused" and not force:
            raise CLIError(EXIT_CALIBRATION, f"{what}: the calibration's verdict is refused (it was saved with "
                                             "--force): the readings do not support it; --force sends it anyway")
    send_calibration(cal, port, baud, accel=acc, input_unit=input_unit, lossy=lossy, timeout=timeout, what=params)
    if any(c is not None and c.verdict == "refused" for c in (cal, acc)):
        raise CLIError(EXIT_CALIBRATION, f"{params}: sent a calibration whose verdict is refused (--force)")
