"""trical capture on a real pseudo-terminal, no hardware: a thread plays the bundled QMC5883L
recording into one end as MotionCal lines (Raw: and Uni:) at a real rate, with a banner, prompt
lines and a burst of garbage in the middle; `trical capture` reads the other end through
pyserial, as it reads /dev/ttyUSB0."""

import os
import pty
import select
import subprocess
import sys
import termios
import threading
import time

import numpy as np
import pytest

import trical
from conftest import synthetic
from synthetic import directions
from trical.capture import coverage_map

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MAG = os.path.join(ROOT, "examples", "data", "suarez_qmc5883l_mag", "filtered_raw_data.csv")
RATE = 1000  # lines per second (500 readings: a Raw: and a Uni: line each)


def recording(n=1500):
    """n readings of the hand rotation (the 60 s static start skipped), evenly spaced."""
    y = trical.read_readings(MAG, sensor="mag").data[3000:]
    return y[np.linspace(0, y.shape[0] - 1, n).astype(int)]


def motioncal_lines(y):
    out = []
    for mx, my, mz in y.astype(int):
        out.append(f"Raw:12,-40,8190,3,-2,1,{mx},{my},{mz}\r\n".encode())
        out.append(f"Uni:0.01,-0.05,9.80,0.0031,-0.0020,0.0010,{mx / 10:.2f},{my / 10:.2f},{mz / 10:.2f}\r\n".encode())
    return out


GARBAGE = [b"\x1b[2J\xff\xfe garbage \x07\r\n", b"ERR: I2C timeout 0x0D\r\n", b",,,,\r\n",
           b"Raw:1,2\r\n", b"Raw:1,2,3,4,5,6,7,oops,9\r\n", b"@@@@###@@@\r\n"]


def script(y, cut_at=None):
    """The bytes a board prints: a banner, prompts, the lines, garbage in the middle; cut_at ends
    the stream in the middle of a line (the cable pulled)."""
    lines = motioncal_lines(y)
    half = len(lines) // 2
    body = ([b"Adafruit SensorLab - MotionCal calibration\r\n", b"Found LIS3MDL magnetometer\r\n",
             b">>> Rotate the board slowly in every direction\r\n"]
            + lines[:half] + GARBAGE + [b">>> still rotating?\r\n"] + lines[half:])
    if cut_at is not None:
        body = body[:cut_at] + [body[cut_at][:7]]
    return body


class Writer(threading.Thread):
    def __init__(self, master, chunks, rate=RATE):
        super().__init__(daemon=True)
        self.master, self.chunks, self.rate = master, chunks, rate
        self.go = threading.Event()
        self.stop = threading.Event()  # the reader has gone: stop writing into a full buffer

    def write(self, chunk):
        while chunk and not self.stop.is_set():
            try:
                chunk = chunk[os.write(self.master, chunk):]
            except BlockingIOError:
                time.sleep(0.01)

    def run(self):
        self.go.wait(10)
        os.set_blocking(self.master, False)
        t0 = time.monotonic()
        for k, chunk in enumerate(self.chunks):
            self.write(chunk)
            if k % 10 == 9:  # a real rate: sleep until the k-th line is due
                delay = t0 + (k + 1) / self.rate - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
        time.sleep(0.1)
        os.close(self.master)  # the cable pulled: the reader's end gets EIO


def start_capture(args, **kw):
    return subprocess.Popen([sys.executable, "-m", "trical", "capture", *args], **kw)


def wait_for(stream_fd, text, timeout=10):
    seen = b""
    end = time.monotonic() + timeout
    while text not in seen and time.monotonic() < end:
        r, _, _ = select.select([stream_fd], [], [], 0.1)
        if r:
            seen += os.read(stream_fd, 4096)
    assert text in seen, seen
    return seen


def run_rig(tmp_path, chunks, extra=(), rate=RATE):
    master, slave = pty.openpty()
    port = os.ttyname(slave)
    log = tmp_path / "capture.log"
    out = tmp_path / "mag.json"
    p = start_capture(["--port", port, "--sensor", "mag", "--log", str(log), "--output", str(out), *extra],
                      stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    writer = Writer(master, chunks, rate)
    writer.start()
    wait_for(p.stderr.fileno(), b"capturing from")
    writer.go.set()
    try:
        stdout, stderr = p.communicate(timeout=60)
    finally:
        writer.stop.set()
        writer.join(5)
        os.close(slave)
    err_rest = stderr.decode()
    return p.returncode, stdout.decode(), err_rest, log, out


def test_pty_capture_equals_the_stream_and_the_batch_calibration(tmp_path):
    y = recording()
    chunks = script(y)
    code, stdout, stderr, log, out = run_rig(tmp_path, chunks, extra=("--capacity", "256"))
    assert code == 0, stderr
    # every byte the board printed is in the log, in order
    assert log.read_bytes() == b"".join(chunks)
    assert "disconnected" in stdout and "disconnected" in stderr and "Traceback" not in stderr
    cal = trical.Calibration.load(out)
    assert cal.input_unit == "0.1 uT"  # MotionCal's Raw: magnetometer unit, so that export can convert
    # the log re-read by the file reader gives the same readings (Raw: lines only, garbage skipped)
    logged = trical.read_readings(str(log), sensor="mag")
    assert np.array_equal(logged.data, y)
    # regression of the plumbing: the capture's calibration is the stream calibrator's on them
    sc = trical.StreamCalibrator("mag", capacity=256).add(y)
    ref = sc.calibrate()
    assert np.array_equal(cal.matrix, ref.matrix) and np.array_equal(cal.offset, ref.offset)
    # against the batch calibration of the same readings: within the stream's tolerance, that
    # is the stream subset's own standard errors (4 of them: 12 parameters, so a normal error
    # passes with probability 0.999; the subset of 256 of 1500 readings scatters about the
    # batch by a little less than its own error), and a magnitude error on every reading
    # within 1.2x (the README's QMC5883L figure is 1.17x on the whole recording)
    batch = trical.calibrate(y, sensor="mag")
    z_m = np.abs(cal.matrix - batch.matrix) / cal.uncertainty_matrix
    z_b = np.abs(cal.offset - batch.offset) / cal.uncertainty_offset
    assert z_m.max() < 4 and z_b.max() < 4, (z_m, z_b)
    def rms(c):
        return np.sqrt(np.mean((np.linalg.norm(c.apply(y), axis=1) - 1) ** 2))
    assert rms(cal) < 1.2 * rms(batch), (rms(cal), rms(batch))
    assert f"{2 * len(y) + 10} lines" in stdout  # 3 banner lines, 6 garbage, 1 prompt
    assert f"{len(y)} Uni: lines" in stdout


def test_pulled_cable_mid_line_keeps_the_log_and_calibrates(tmp_path):
    y = recording(800)
    chunks = script(y, cut_at=1200)
    code, stdout, stderr, log, out = run_rig(tmp_path, chunks)
    assert code == 0, stderr
    assert log.read_bytes() == b"".join(chunks)
    assert "disconnected" in stderr and "the log" in stderr and "is kept" in stderr
    cal = trical.Calibration.load(out)
    assert cal.metrics["samples"] > 500


def test_duration_and_too_few_readings(tmp_path):
    y = recording(100)
    code, stdout, stderr, log, out = run_rig(tmp_path, script(y)[:8], extra=("--duration", "1"))
    assert code == 2 and "at least" in stderr and not out.exists()
    assert log.exists() and "Traceback" not in stderr


def test_until_good_stops_by_itself(tmp_path):
    """A clean synthetic rotation (the shared QMC5883L recording is not one sensor state: usable,
    inconsistent): the live verdict turns good and the estimate settles before the log ends."""
    y = synthetic(n=4000, sensor="mag", sigma=0.005, seed=5)[0] * 20
    code, stdout, stderr, log, out = run_rig(tmp_path, script(y), extra=("--until", "good"), rate=4000)
    assert code == 0, stderr
    assert "stopped: --until good" in stdout and '"verdict": "good"' in out.read_text()
    sent = b"".join(script(y))
    assert 0 < len(log.read_bytes()) < len(sent) and sent.startswith(log.read_bytes())


def test_stdin_pipe(tmp_path):
    y = recording(600)
    data = b"".join(script(y))
    r = subprocess.run([sys.executable, "-m", "trical", "capture", "--port", "-", "--log", str(tmp_path / "s.log"),
                        "--output", str(tmp_path / "s.json")], input=data, capture_output=True)
    assert r.returncode == 0, r.stderr
    assert b"end of input" in r.stdout and (tmp_path / "s.log").read_bytes() == data


@pytest.mark.parametrize("path,sensor", [
    ("examples/data/suarez_qmc5883l_mag/filtered_raw_data.csv", "mag"),
    ("examples/data/ckexplorer_acc/acc_log.csv", "accel"),
    ("examples/data/suarez_mpu6050_multipos/example_data_calibration.csv", "accel"),
    ("examples/data/suarez_mpu6050_multipos/reference_calibrated_accel_avg_data.csv", None),
])
def test_line_reader_reads_as_the_file_reader(path, sensor):
    """Fed line by line, the live reader returns exactly the readings read_readings finds in the
    file (the same reader: the layout learned by it, every line classified by the same scan)."""
    from trical.live import LineReader
    full = os.path.join(ROOT, path)
    ref = trical.read_readings(full, sensor=sensor)
    reader = LineReader(sensor=sensor)
    with open(full, "rb") as fh:
        got = [reader.feed(line) for line in fh]
    got.append(reader.finish())
    assert np.array_equal(np.vstack(got), ref.data)
    assert reader.names == ref.names and reader.skipped == ref.skipped and reader.damaged == 0


def test_the_map_is_the_cores_partition():
    rows = coverage_map(np.zeros((0, 3)))
    assert len(rows) == 10 and set("".join(rows)) == {"."}
    up = coverage_map(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]))
    assert set(up[0]) == {"#"} and set(up[-1]) == {"#"} and set("".join(up[1:-1])) == {"."}
    rng = np.random.default_rng(0)
    assert set("".join(coverage_map(directions(rng, 20000)))) == {"#"}


def test_terminal_view_under_a_pty(tmp_path):
    """The view on a terminal: frames render, Enter stops, the cursor and the echo come back."""
    master, slave = pty.openpty()
    tmaster, tslave = pty.openpty()
    before = termios.tcgetattr(tslave)
    p = start_capture(["--port", os.ttyname(slave), "--log", str(tmp_path / "v.log"),
                       "--output", str(tmp_path / "v.json")], stdin=tslave, stdout=tslave, stderr=tslave)
    y = recording(3000)
    writer = Writer(master, script(y), rate=600)
    writer.start()
    seen = wait_for(tmaster, b"capturing from")
    writer.go.set()
    seen += wait_for(tmaster, b"verdict: ", timeout=15)
    time.sleep(1.0)
    os.write(tmaster, b"\n")
    try:
        p.wait(timeout=20)
    finally:
        pass
    end = time.monotonic() + 2
    while time.monotonic() < end:
        r, _, _ = select.select([tmaster], [], [], 0.1)
        if not r:
            break
        try:
            seen += os.read(tmaster, 65536)
        except OSError:
            break
    after = termios.tcgetattr(tslave)
    for fd in (slave, tslave, tmaster):
        os.close(fd)
    text = seen.decode("utf-8", "replace")
    assert p.returncode == 0, text[-2000:]
    assert "\x1b[?25l" in text and text.count("\x1b[H\x1b[J") >= 2  # cursor hidden, frames drawn
    assert "+z" in text and "|" in text and "coverage:" in text and "readings in" in text
    assert "stopped: Enter" in text
    assert text.rfind("\x1b[?25h") > text.rfind("\x1b[H\x1b[J")  # the cursor shown after the last frame
    assert after == before  # echo and line mode restored
