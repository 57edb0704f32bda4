"""A calibration sent to the board as MotionCal's "Send Calibration" sends it, and the board's
echo checked.

The packet (PJRC's MotionCal, ``send_calibration`` in rawdata.c / imuread.c; received by the
``receiveCalibration`` of PJRC's and Adafruit's calibration sketches, which store it through
Adafruit_Sensor_Calibration): 68 bytes::

    117, 84                            the signature
    16 floats, little-endian IEEE 754 single precision:
      0-2    accelerometer zero-g offsets, m/s^2   (the board subtracts them)
      3-5    gyroscope zero-rate offsets, rad/s    (the board subtracts them)
      6-8    hard iron, uT                          (subtracted from the reading in uT)
      9      the field magnitude, uT
      10-15  soft iron: [0][0], [1][1], [2][2], [0][1], [0][2], [1][2] of a symmetric matrix
    CRC-16 of the 66 bytes before it: polynomial 0xA001 (reflected), initial 0xFFFF, low byte first

The board (``Adafruit_Sensor_Calibration::calibrate``) applies ``mag = softiron * (raw_uT -
hardiron)`` and ``accel -= zerog``; so, with c the uT per input unit and R_f the fitted field:
hard iron = c b, soft iron = R_f M (the corrected field keeps its strength, as MotionCal's
does), field = c R_f. The sketch prints its stored values every second or so::

    Cal1:ax,ay,az,gx,gy,gz,hx,hy,hz,field       (3 decimals)
    Cal2:s00,s01,s02,s10,s11,s12,s20,s21,s22    (4 decimals, the 3x3 soft iron row by row)

and MotionCal compares them with what it sent (``cal1_data``, ``cal2_data``). :func:`exchange`
does the same: the calibration counts as stored when a Cal1: and a Cal2: line after the packet
both agree with it to their printed precision.
"""

from __future__ import annotations

import re
import struct
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, List, Optional, Tuple

import numpy as np

from .autopilot import STANDARD_GRAVITY, ExportError, field_magnitude, unit_scale

if TYPE_CHECKING:  # pragma: no cover
    from .result import Calibration

__all__ = ["SIGNATURE", "PACKET_SIZE", "SOFTIRON_FROM_PACKET", "SAVE_FAILED", "SendError", "Packet", "Result",
           "crc16", "packet", "board_echo", "parse_echo", "exchange"]

SIGNATURE = bytes([117, 84])
PACKET_SIZE = 68
#: the soft-iron matrix as the sketch stores it from the packet's floats 10-15, row by row
SOFTIRON_FROM_PACKET = (10, 13, 14, 13, 11, 15, 14, 15, 12)


class SendError(Exception):
    """The board did not confirm the calibration (no answer, other values, a failed save): exit 3."""


def crc16(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16 with the reflected polynomial 0xA001 (MotionCal's crc16, avr-libc's _crc16_update)."""
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


@dataclass
class Packet:
    """The 16 floats (float32) and the bytes sent; what the board will echo."""

    values: np.ndarray          # (16,) float32, the packet's order
    data: bytes                 # the 68 bytes
    notes: List[str] = field(default_factory=list)
    loss: Optional[str] = None

    def expected(self) -> Tuple[np.ndarray, np.ndarray]:
        """(Cal1's 10 values, Cal2's 9) as the board stores them."""
        return self.values[:10].copy(), self.values[list(SOFTIRON_FROM_PACKET)]


def _loss(m: np.ndarray, sent: np.ndarray) -> float:
    """The largest relative error of a corrected reading when ``sent`` replaces ``m``."""
    return float(np.linalg.norm((sent - m) @ np.linalg.inv(m), 2))


def packet(mag: "Calibration", accel: Optional["Calibration"] = None, input_unit: Optional[str] = None,
           lossy: bool = False) -> Packet:
    """The packet of a magnetometer calibration (and an accelerometer's zero-g offsets)."""
    if mag.sensor != "mag":
        raise ExportError("MotionCal's packet carries a magnetometer calibration (hard and soft iron): give the "
                          "magnetometer's PARAMS.json (an accelerometer's offsets go with --accel)")
    notes: List[str] = []
    losses: List[str] = []
    c = unit_scale(mag, "uT", input_unit)
    rf = field_magnitude(mag)
    m = np.asarray(mag.matrix, dtype=float)
    sym = 0.5 * (m + m.T)
    if not np.allclose(m, m.T, rtol=0, atol=1e-12 * np.abs(m).max()):
        worst = _loss(m, sym)
        if not lossy:
            raise ExportError(f"the packet holds a symmetric soft-iron matrix and this calibration's M is {mag.canonical}: "
                              f"its symmetric part changes a reading by up to {100 * worst:.3g} %; calibrate with "
                              "--canonical symmetric (the same readings give the M the packet holds), or send with "
                              "--lossy")
        losses.append(f"M's symmetric part was sent (the packet holds no other): a corrected reading is off by up "
                      f"to {100 * worst:.3g} % of its magnitude (sigma_max((S - M) M^-1))")
    s = rf * sym
    zerog = np.zeros(3)
    if accel is not None:
        if accel.sensor != "accel":
            raise ExportError("--accel takes an accelerometer calibration")
        ca = unit_scale(accel, "m/s^2", None)
        ma = np.asarray(accel.matrix, dtype=float)
        worst = float(np.linalg.norm(ca / STANDARD_GRAVITY * np.linalg.inv(ma) - np.eye(3), 2))
        if not lossy:
            raise ExportError(f"the packet holds only the accelerometer's zero-g offsets, not its scale: the corrected "
                              f"reading would be off by up to {100 * worst:.3g} %; send with --lossy to send the "
                              "offsets alone")
        zerog = ca * np.asarray(accel.offset, dtype=float)
        losses.append(f"the accelerometer's scale and cross-coupling were dropped (the packet holds zero-g offsets "
                      f"only): its corrected reading is off by up to {100 * worst:.3g} %")
    else:
        notes.append("accelerometer zero-g offsets sent as 0, as MotionCal sends them (the board's stored ones are "
                     "replaced; --accel ACC.json sends an accelerometer calibration's)")
    notes.append("gyroscope zero-rate offsets sent as 0 (trical does not calibrate gyroscopes; MotionCal sends 0 too)")
    values = np.array(list(zerog) + [0.0, 0.0, 0.0] + list(c * np.asarray(mag.offset, dtype=float)) + [c * rf]
                      + [s[0, 0], s[1, 1], s[2, 2], s[0, 1], s[0, 2], s[1, 2]], dtype=np.float64)
    with np.errstate(over="ignore"):
        f32 = values.astype(np.float32)
    if not np.isfinite(f32).all():
        raise ExportError("a value does not fit in a float (the packet's numbers are float32)")
    body = SIGNATURE + struct.pack("<16f", *f32)
    crc = crc16(body)
    return Packet(f32, body + struct.pack("<H", crc), notes, "; ".join(losses) or None)


_ECHO = re.compile(r"(Cal1|Cal2):(.*)")


def parse_echo(line: str) -> Optional[Tuple[str, np.ndarray, np.ndarray]]:
    """("Cal1" or "Cal2", values, the tolerance of each: one unit in its last printed digit, and
    1e-6 of it for the board's float arithmetic) of an echo line, or None."""
    m = _ECHO.search(line)
    if m is None:
        return None
    fields = [f.strip() for f in m.group(2).split(",")]
    want = 10 if m.group(1) == "Cal1" else 9
    if len(fields) != want:
        return None
    try:
        values = np.array([float(f) for f in fields])
    except ValueError:
        return None
    decimals = np.array([len(f.split(".", 1)[1]) if "." in f else 0 for f in fields])
    return m.group(1), values, 10.0 ** -decimals.astype(float) + 1e-6 * np.abs(values)


#: what the sketches print when the board could not store the calibration
SAVE_FAILED = re.compile(r"couldn'?t save calibration", re.IGNORECASE)

_NAMES1 = ["accel zero-g x", "accel zero-g y", "accel zero-g z", "gyro zero-rate x", "gyro zero-rate y",
           "gyro zero-rate z", "hard iron x", "hard iron y", "hard iron z", "field"]
_NAMES2 = [f"soft iron [{i}][{j}]" for i in range(3) for j in range(3)]


def board_echo(pkt: Packet, kind: str, values: np.ndarray, tol: np.ndarray) -> Optional[str]:
    """None when an echo agrees with the packet, else what differs (the first value)."""
    expected = pkt.expected()[0 if kind == "Cal1" else 1]
    bad = np.flatnonzero(np.abs(values - expected) > tol)
    if bad.size == 0:
        return None
    k = int(bad[0])
    name = (_NAMES1 if kind == "Cal1" else _NAMES2)[k]
    return f"{kind} {name} is {values[k]:.6g}, sent {float(expected[k]):.6g}"


@dataclass
class Result:
    """What the exchange saw."""

    sends: int                 # packets written
    seconds: float
    lines: List[str]           # the Cal1:/Cal2: lines that confirmed


def exchange(write: Callable[[bytes], None], read: Callable[[float], bytes], pkt: Packet, timeout: float = 10.0,
             resend: float = 2.0, clock: Callable[[], float] = time.monotonic) -> Result:
    """Write the packet, and again every ``resend`` seconds until the board's Cal1: and Cal2:
    lines after a packet agree with it; SendError when ``timeout`` seconds pass without that
    (naming the last disagreement, or that nothing answered) or the board says it could not
    save. ``read(timeout)`` returns the bytes that came (b"" none)."""
    start = clock()
    write(pkt.data)
    sends, last_send = 1, start
    confirmed = {}
    pending = b""
    mismatch: Optional[str] = None
    echoes = 0
    while True:
        now = clock()
        if now - start > timeout:
            if mismatch is not None:
                raise SendError(f"the board did not store what was sent: {mismatch} (in {echoes} echo lines over "
                                f"{timeout:g} s, {sends} packet{'s' if sends != 1 else ''} sent)")
            raise SendError(f"no Cal1:/Cal2: answer within {timeout:g} s ({sends} packet{'s' if sends != 1 else ''} "
                            "sent): is the board running a MotionCal calibration sketch (Adafruit_Sensor_Calibration's "
                            "or PJRC's), at this --baud?")
        if resend > 0 and now - last_send >= resend and len(confirmed) < 2:
            write(pkt.data)
            sends, last_send = sends + 1, now
            confirmed.clear()
        chunk = read(0.05)
        if not chunk:
            continue
        pending += chunk
        *lines, pending = re.split(rb"\r\n|\r|\n", pending)
        pending = pending[-4096:]
        for raw in lines:
            line = raw.decode("utf-8", "replace")
            if SAVE_FAILED.search(line):
                raise SendError(f"the board could not save the calibration: {line.strip()[:80]!r}")
            echo = parse_echo(line)
            if echo is None:
                continue
            echoes += 1
            kind, values, tol = echo
            why = board_echo(pkt, kind, values, tol)
            if why is None:
                confirmed[kind] = line.strip()
                if len(confirmed) == 2:
                    return Result(sends, clock() - start, [confirmed["Cal1"], confirmed["Cal2"]])
            else:
                mismatch = why
                confirmed.pop(kind, None)

