"""trical send (and trical capture --send) against a board emulated on a pseudo-terminal
(tests/python/board.py: the calibration sketch's receiver, stores and echo, written from the
Adafruit and PJRC sketches' sources); the packet against its documented layout and the CRC
catalogue's check value."""

import os
import pty
import struct
import subprocess
import sys
import time
import tty

import numpy as np
import pytest

import trical
from synthetic import directions
from trical import send
from board import Board, Sketch, print_float

pytest.importorskip("serial", reason="trical send reads the port through pyserial (the test extra has it)")


def mag_cal(unit="uT", canonical="symmetric", seed=0, field=48.0):
    rng = np.random.default_rng(seed)
    T = field * (np.eye(3) + 0.08 * rng.standard_normal((3, 3)))
    h = rng.uniform(-40, 40, 3) * field / 48.0
    y = directions(rng, 2000) @ T.T + h + 0.002 * field * rng.standard_normal((2000, 3))
    return trical.calibrate(y, sensor="mag", input_unit=unit, canonical=canonical), y


def test_crc_is_crc16_modbus():
    """The CRC catalogue's check value of CRC-16/MODBUS (poly 0x8005 reflected = 0xA001, init
    0xFFFF) over "123456789" is 0x4B37; a packet's CRC, appended low byte first, makes the CRC
    over all 68 bytes 0 (the sketches' test)."""
    assert send.crc16(b"123456789") == 0x4B37
    cal, _ = mag_cal()
    pkt = send.packet(cal)
    assert len(pkt.data) == 68 and pkt.data[:2] == bytes([117, 84]) and send.crc16(pkt.data) == 0


def test_packet_layout_and_what_the_board_applies():
    """The 16 floats in MotionCal's order; the board's correction (Adafruit_Sensor_Calibration::
    calibrate, float32) of the raw readings in uT is the calibration's, with the fitted field's
    strength (error: float32 rounding, at most a few 1e-7 of the field)."""
    cal, y = mag_cal("uT")
    pkt = send.packet(cal)
    values = np.array(struct.unpack("<16f", pkt.data[2:66]))
    assert np.all(values[:6] == 0)
    assert np.allclose(values[6:9], cal.offset, rtol=1e-6)
    assert np.isclose(values[9], cal.field_magnitude, rtol=1e-6)
    board = Sketch()
    for b in pkt.data:
        board.byte(b)
    assert board.received == 1
    out = board.calibrate_mag(y) / cal.field_magnitude
    err = np.max(np.abs(out - cal.apply(y) / cal.field))
    assert err < 2e-6, err
    # MotionCal's Raw: unit (0.1 uT): the packet is in uT all the same
    tenth = trical.Calibration.from_dict({**cal.to_dict(), "input_unit": "0.1 uT",
                                          "offset": list(10 * np.asarray(cal.offset)),
                                          "matrix": (np.asarray(cal.matrix) / 10).tolist(),
                                          "field_magnitude": 10 * cal.field_magnitude})
    assert np.allclose(send.packet(tenth).values, pkt.values, rtol=1e-6)


def test_refusals():
    upper, _ = mag_cal(canonical="upper_triangular")
    with pytest.raises(trical.autopilot.ExportError, match="symmetric"):
        send.packet(upper)
    lossy = send.packet(upper, lossy=True)
    assert "symmetric part" in lossy.loss
    counts, _ = mag_cal("counts")
    with pytest.raises(trical.autopilot.ExportError, match="unit"):
        send.packet(counts, lossy=True)  # --lossy does not make a unit: the board works in uT
    assert send.packet(counts, input_unit="uT").values[9] > 0
    acc = trical.calibrate(mag_cal()[1] / 48.0, sensor="accel", input_unit="g")
    with pytest.raises(trical.autopilot.ExportError, match="zero-g"):
        send.packet(mag_cal()[0], acc)
    with_acc = send.packet(mag_cal()[0], acc, lossy=True)
    assert np.allclose(with_acc.values[:3], 9.80665 * np.asarray(acc.offset), rtol=1e-6) and "scale" in with_acc.loss


def test_print_float_is_arduinos():
    assert [print_float(x, 3) for x in (0.0, -1.2345, 49.99951, 12.5)] == ["0.000", "-1.235", "50.000", "12.500"]
    assert print_float(0.98766, 4) == "0.9877" and print_float(0.98765, 4) == "0.9876"  # float32(0.98765) < 0.98765


@pytest.fixture
def pty_port():
    master, slave = pty.openpty()
    tty.setraw(slave)
    yield master, os.ttyname(slave)
    os.close(master)
    os.close(slave)


def run_send(port, params, *extra, timeout=60):
    return subprocess.run([sys.executable, "-m", "trical", "send", str(params), "--port", port, *extra],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("drop_first", [0, 30])
def test_send_to_emulated_board(pty_port, tmp_path, drop_first):
    """The exchange: the board stores the packet and echoes it; trical says it is stored (exit 0),
    and what the board stores is the packet's floats exactly. drop_first: the board misses the
    start of the first packet (booting after the port opened): the packet is sent again."""
    master, port = pty_port
    cal, _ = mag_cal("uT")
    cal.save(tmp_path / "mag.json")
    board = Board(master, period=0.3, drop_first=drop_first)
    board.start()
    try:
        r = run_send(port, tmp_path / "mag.json", "--timeout", "15")
    finally:
        board.stop.set()
        board.join(5)
    assert r.returncode == 0, r.stderr
    assert "stored:" in r.stdout and "Cal1:" in r.stdout and "Cal2:" in r.stdout
    pkt = send.packet(cal)
    assert board.sketch.received >= 1
    assert np.array_equal(board.sketch.mag_hardiron, pkt.values[6:9])
    assert np.array_equal(board.sketch.mag_softiron, pkt.expected()[1])
    assert f"({2 if drop_first else 1} packet" in r.stdout, r.stdout


@pytest.mark.parametrize("mode,message", [("wrong", "did not store what was sent: Cal2 soft iron [1][1]"),
                                          ("silent", "no Cal1:/Cal2: answer"),
                                          ("nosave", "could not save")])
def test_send_fails_with_the_true_cause(pty_port, tmp_path, mode, message):
    master, port = pty_port
    cal, _ = mag_cal("uT")
    cal.save(tmp_path / "mag.json")
    board = Board(master, mode=mode, period=0.2)
    board.start()
    try:
        r = run_send(port, tmp_path / "mag.json", "--timeout", "2")
    finally:
        board.stop.set()
        board.join(5)
    assert r.returncode == 3 and message in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 2 and "Traceback" not in r.stderr  # the 'sending' line, the error


def test_send_usage(tmp_path):
    cal, _ = mag_cal("uT")
    cal.save(tmp_path / "mag.json")
    r = run_send("-", tmp_path / "mag.json")
    assert r.returncode == 2
    r = run_send("/dev/does-not-exist", tmp_path / "mag.json")
    assert r.returncode == 2 and "cannot open" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    refusing = [{"code": "coverage", "message": "the directions point one way", "refuses": True}]
    refused = trical.Calibration.from_dict({**cal.to_dict(), "verdict": "refused", "reasons": refusing})
    refused.save(tmp_path / "refused.json")
    r = run_send("/dev/does-not-exist", tmp_path / "refused.json")
    assert r.returncode == 3 and "refused" in r.stderr
    upper, _ = mag_cal(canonical="upper_triangular")
    upper.save(tmp_path / "upper.json")
    r = run_send("/dev/does-not-exist", tmp_path / "upper.json")
    assert r.returncode == 3 and "--canonical symmetric" in r.stderr


def test_capture_send(pty_port, tmp_path):
    """trical capture --until good --send: MotionCal Raw: lines in (0.1 uT), the calibration
    sent back once good and the echo checked, all on one port."""
    from conftest import synthetic

    master, port = pty_port
    y, _, _ = synthetic(n=1500, sensor="mag", sigma=0.003, seed=4)  # 48 uT
    lines = [f"Raw:0,0,8192,0,0,0,{int(round(10 * a))},{int(round(10 * b))},{int(round(10 * c))}\r\n".encode()
             for a, b, c in y]
    board = Board(master, period=0.5, lines=lines, rate=3000)
    board.start()
    try:
        r = subprocess.run([sys.executable, "-m", "trical", "capture", "--port", port, "--sensor", "mag",
                            "--until", "good", "--send", "--capacity", "256", "--duration", "30",
                            "--log", str(tmp_path / "cap.log"), "--output", str(tmp_path / "mag.json")],
                           capture_output=True, text=True, timeout=90)
    finally:
        board.stop.set()
        board.join(5)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "stored:" in r.stdout
    cal = trical.Calibration.load(tmp_path / "mag.json")
    assert cal.input_unit == "0.1 uT"
    assert np.array_equal(board.sketch.mag_softiron, send.packet(cal).expected()[1])
