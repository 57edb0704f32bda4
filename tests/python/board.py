"""A board running a MotionCal calibration sketch, emulated on a pseudo-terminal for the tests of
``trical send`` and ``trical capture --send``.

Written from the sketches' sources, not from trical: ``receiveCalibration`` of Adafruit's and
PJRC's calibration sketches (the byte-by-byte receiver: 117 then 84, 68 bytes, CRC-16 over all
68 must be 0, on a bad CRC a search for 117, 84 inside the data), the stores of
Adafruit_Sensor_Calibration (``mag_softiron[0..8] = offsets[10, 13, 14, 13, 11, 15, 14, 15,
12]``), its ``calibrate`` (``mag = softiron * (raw - hardiron)``), and the loop's echo: ``Cal1:``
with ``Serial.print(value, 3)``, ``Cal2:`` with 4 decimals, as Arduino's ``Print::printFloat``
prints a float (AVR: float arithmetic).
"""

import os
import select
import struct
import threading
import time

import numpy as np

f32 = np.float32


def crc16_update(crc, a):
    """avr-libc's _crc16_update (polynomial 0xA001), as the sketches define it."""
    crc ^= a
    for _ in range(8):
        crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


def print_float(number, digits):
    """Arduino's Print::printFloat(number, digits) in float32 arithmetic."""
    number = f32(number)
    out = ""
    if number < 0:
        out += "-"
        number = -number
    rounding = f32(0.5)
    for _ in range(digits):
        rounding = f32(rounding / f32(10.0))
    number = f32(number + rounding)
    int_part = int(number)
    remainder = f32(number - f32(int_part))
    out += str(int_part)
    if digits > 0:
        out += "."
    for _ in range(digits):
        remainder = f32(remainder * f32(10.0))
        to_print = int(remainder)
        out += str(to_print)
        remainder = f32(remainder - f32(to_print))
    return out


class Sketch:
    """The calibration sketch's state: the receiver and what Adafruit_Sensor_Calibration stores."""

    def __init__(self, mode="good"):
        self.mode = mode                      # good, wrong (stores a soft-iron term wrong), nosave
        self.caldata = bytearray(68)
        self.calcount = 0
        self.accel_zerog = np.zeros(3, dtype=f32)
        self.gyro_zerorate = np.zeros(3, dtype=f32)
        self.mag_hardiron = np.zeros(3, dtype=f32)
        self.mag_field = f32(50.0)
        self.mag_softiron = np.eye(3, dtype=f32).ravel()
        self.received = 0                     # packets that passed the CRC
        self.said = []                        # lines the receiver prints

    def byte(self, b):
        """One byte of receiveCalibration()."""
        if self.calcount == 0 and b != 117:
            return
        if self.calcount == 1 and b != 84:
            self.calcount = 0
            return
        self.caldata[self.calcount] = b
        self.calcount += 1
        if self.calcount < 68:
            return
        crc = 0xFFFF
        for i in range(68):
            crc = crc16_update(crc, self.caldata[i])
        if crc == 0:
            offsets = np.array(struct.unpack("<16f", bytes(self.caldata[2:66])), dtype=f32)
            self.store(offsets)
            self.calcount = 0
            return
        for i in range(2, 67):
            if self.caldata[i] == 117 and self.caldata[i + 1] == 84:
                self.calcount = 68 - i
                self.caldata[:self.calcount] = self.caldata[i:68]
                return
        if self.caldata[67] == 117:
            self.caldata[0] = 117
            self.calcount = 1
        else:
            self.calcount = 0

    def store(self, offsets):
        if self.mode == "nosave":
            self.said.append("**WARNING** Couldn't save calibration")
            return
        self.accel_zerog = offsets[0:3].copy()
        self.gyro_zerorate = offsets[3:6].copy()
        self.mag_hardiron = offsets[6:9].copy()
        self.mag_field = offsets[9]
        self.mag_softiron = offsets[[10, 13, 14, 13, 11, 15, 14, 15, 12]].copy()
        if self.mode == "wrong":  # a sketch with the soft iron's order wrong
            self.mag_softiron[4] = offsets[12]
        self.received += 1
        self.said.append("Wrote calibration")

    def calibrate_mag(self, raw_ut):
        """Adafruit_Sensor_Calibration::calibrate for SENSOR_TYPE_MAGNETIC_FIELD, float32."""
        m = (np.asarray(raw_ut, dtype=f32) - self.mag_hardiron).astype(f32)
        s = self.mag_softiron.reshape(3, 3)
        return np.column_stack([m[:, 0] * s[i, 0] + m[:, 1] * s[i, 1] + m[:, 2] * s[i, 2] for i in range(3)])

    def echo(self):
        cal1 = [print_float(v, 3) for v in (*self.accel_zerog, *self.gyro_zerorate, *self.mag_hardiron, self.mag_field)]
        cal2 = [print_float(v, 4) for v in self.mag_softiron]
        return f"Cal1:{','.join(cal1)}\r\nCal2:{','.join(cal2)}\r\n".encode()


class Board(threading.Thread):
    """The sketch on the master end of a pty: reads what trical writes, prints its lines (Raw:
    lines given, then the Cal1:/Cal2: echo every ``period`` s unless silent)."""

    def __init__(self, master, mode="good", period=0.3, lines=(), rate=2000.0, drop_first=0):
        super().__init__(daemon=True)
        self.master, self.period, self.lines, self.rate = master, period, list(lines), rate
        self.sketch = Sketch("good" if mode in ("silent",) else mode)
        self.silent = mode == "silent"
        self.drop_first = drop_first          # bytes lost before the sketch listens (a board booting)
        self.stop = threading.Event()
        self.got = bytearray()

    def write(self, data):
        while data and not self.stop.is_set():
            try:
                data = data[os.write(self.master, data):]
            except BlockingIOError:
                time.sleep(0.005)
            except OSError:
                return

    def run(self):
        os.set_blocking(self.master, False)
        next_echo = time.monotonic() + self.period
        k = 0
        while not self.stop.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.002)
            if ready:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    data = b""
                for b in data:
                    self.got.append(b)
                    if len(self.got) > self.drop_first:
                        self.sketch.byte(b)
            while self.sketch.said:
                self.write((self.sketch.said.pop(0) + "\r\n").encode())
            if k < len(self.lines):
                burst = self.lines[k:k + 20]
                self.write(b"".join(burst))
                k += len(burst)
                time.sleep(len(burst) / self.rate)
            now = time.monotonic()
            if not self.silent and now >= next_echo:
                self.write(self.sketch.echo())
                next_echo = now + self.period
