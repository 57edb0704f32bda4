"""Sensor logs in the shapes real loggers write them, made by the tests themselves (issue 19:
each failure the issue lists is a test on a file of its shape): serial prints without a header,
tables of pose statistics, phone logs, ROS echoes, MotionCal prints with their Cal1:/Cal2:
lines, serial captures with binary bytes, European CSV.

Each function writes one file into ``folder`` and returns its path; the readings are
``conftest.synthetic``'s (known truth) unless said otherwise.
"""

from pathlib import Path

import numpy as np

from conftest import synthetic

#: a magnetometer's readings in raw counts (the field about 480 counts: 0.1 uT per count)
MAG_COUNTS = 10.0


def mag_and_accel(n, seed=0):
    """(accelerometer counts (n, 3), magnetometer counts (n, 3)) of one board turned through
    every orientation: the accelerometer sees gravity (16384 counts per g), the magnetometer
    the Earth's field (about 480 counts)."""
    acc, _, _ = synthetic(n=n, sensor="accel", sigma=0.002, seed=seed)
    mag, _, _ = synthetic(n=n, sensor="mag", sigma=0.003, seed=seed + 1)
    return np.round(acc), np.round(MAG_COUNTS * mag)


def _write(folder, name, text):
    path = Path(folder) / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


def serial_print(folder, n=600, gyro=False, name="serial.txt"):
    """A sketch's headerless print after three prompt lines: ``ax, ay, az, mx, my, mz`` (or
    ``ax, ay, az, gx, gy, gz, mx, my, mz`` with gyro)."""
    acc, mag = mag_and_accel(n)
    rng = np.random.default_rng(5)
    cols = [acc] + ([np.round(rng.normal(scale=40, size=(n, 3)))] if gyro else []) + [mag]
    rows = np.column_stack(cols).astype(int)
    lines = ["MPU9250 + AK8963 ready", "Press any key to start logging...", "Logging started"]
    lines += [", ".join(str(v) for v in row) for row in rows]
    return _write(folder, name, "\n".join(lines) + "\n")


POSE_LABELS = ["+X UP", "-X UP", "+Y UP", "-Y UP", "+Z UP", "-Z UP"]
#: the accelerometer of pose_statistics: scale per axis and offset, in g
POSE_SCALE = np.array([1.02, 0.98, 1.01])
POSE_OFFSET = np.array([0.031, -0.022, 0.045])


def pose_statistics(folder, name="poses.csv", labels=True, repeats=2):
    """Held poses of an accelerometer in g, ``repeats`` rows per pose: with ``labels`` a label
    column whose values start with a sign (``+X UP``), then per axis the true value, the mean
    of the readings and their spread: ``x_true (g), x_mean (g), x_std (g), y_true (g), ...``.
    Returns (path, the means)."""
    true = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    rng = np.random.default_rng(4)
    head = (["pose"] if labels else []) + [f"{a}_{k} (g)" for a in "xyz" for k in ("true", "mean", "std")]
    lines, means = [",".join(head)], []
    for _ in range(repeats):
        for label, t in zip(POSE_LABELS, true):
            m = np.round(t * POSE_SCALE + POSE_OFFSET + 0.0005 * rng.standard_normal(3), 5)
            means.append(m)
            fields = [label] if labels else []
            for j in range(3):
                fields += [f"{t[j]:.0f}", f"{m[j]:.5f}", "0.00210"]
            lines.append(",".join(fields))
    return _write(folder, name, "\n".join(lines) + "\n"), np.array(means)


def labelled_poses_whitespace(folder, name="poses.txt"):
    """The same poses printed by a sketch: ``+X_UP 1.05100 -0.02200 0.04500`` (a signed label
    word first, whitespace between fields)."""
    true = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
    means = true * POSE_SCALE + POSE_OFFSET
    lines = [f"{label.replace(' ', '_')} {m[0]:.5f} {m[1]:.5f} {m[2]:.5f}" for label, m in zip(POSE_LABELS * 2, np.vstack([means, means]))]
    return _write(folder, name, "\n".join(lines) + "\n"), np.vstack([means, means])


def phone_log(folder, n=1500, name="Magnetometer.csv", rate=100.0):
    """A phone app's magnetometer log: ``time,seconds_elapsed,z,y,x`` (the axes in reverse
    order), time in nanoseconds since the epoch, about ``rate`` readings per second with jitter,
    the field in uT."""
    mag, _, _ = synthetic(n=n, sensor="mag", sigma=0.003, seed=7)
    rng = np.random.default_rng(8)
    steps = (1e9 / rate) * (1 + 0.02 * rng.standard_normal(n))
    t = 1_697_040_000_000_000_000 + np.concatenate([[0], np.cumsum(steps[1:])]).astype(np.int64)
    elapsed = (t - t[0]) / 1e9
    lines = ["time,seconds_elapsed,z,y,x"]
    lines += [f"{ti},{e:.6f},{z:.4f},{y:.4f},{x:.4f}" for ti, e, (x, y, z) in zip(t, elapsed, mag)]
    return _write(folder, name, "\n".join(lines) + "\n"), mag


def bursty_serial_log(folder, n=1540, name="bursty.csv", burst=4, rate=77.0, header="ms"):
    """A serial log time-stamped on arrival in milliseconds: the readings come in bursts of
    ``burst`` (a USB packet), 3 ms apart inside a burst, ``rate`` readings per second on
    average. The median step (3 ms) is not the rate."""
    acc, _ = mag_and_accel(n, seed=3)
    period = 1000.0 * burst / rate
    t = np.array([(k // burst) * period + 3.0 * (k % burst) for k in range(n)])
    lines = [f"{header},ax,ay,az"] + [f"{ti:.0f},{a:.0f},{b:.0f},{c:.0f}" for ti, (a, b, c) in zip(t, acc)]
    return _write(folder, name, "\n".join(lines) + "\n")


def microsecond_log(folder, n=600, name="us.csv", header="time_ms"):
    """An accelerometer log at 100 Hz whose time column counts microseconds whatever its name."""
    acc, _ = mag_and_accel(n, seed=6)
    t = 10_000 * np.arange(n)
    lines = [f"{header},ax,ay,az"] + [f"{ti},{a:.0f},{b:.0f},{c:.0f}" for ti, (a, b, c) in zip(t, acc)]
    return _write(folder, name, "\n".join(lines) + "\n")


def rostopic_echo_mag(folder, n=400, name="mag.echo", ros2=False):
    """``rostopic echo /imu/mag`` (ROS 1) or ``ros2 topic echo`` (ROS 2) of
    sensor_msgs/MagneticField records, in tesla, 50 Hz stamps."""
    mag, _, _ = synthetic(n=n, sensor="mag", sigma=0.003, seed=9)
    tesla = mag * 1e-6
    out = []
    for k, (x, y, z) in enumerate(tesla):
        secs, nsecs = 1_600_000_000 + k // 50, (k % 50) * 20_000_000
        if ros2:
            out += ["header:", "  stamp:", f"    sec: {secs}", f"    nanosec: {nsecs}", "  frame_id: imu_link",
                    "magnetic_field:", f"  x: {float(x)!r}", f"  y: {float(y)!r}", f"  z: {float(z)!r}",
                    "magnetic_field_covariance:"] + ["- 0.0"] * 9 + ["---"]
        else:
            out += ["header: ", f"  seq: {k}", "  stamp: ", f"    secs: {secs}", f"    nsecs: {nsecs:9d}",
                    '  frame_id: "imu_link"', "magnetic_field: ", f"  x: {float(x)!r}", f"  y: {float(y)!r}", f"  z: {float(z)!r}",
                    "magnetic_field_covariance: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "---"]
    return _write(folder, name, "\n".join(out) + "\n"), tesla


def ros2_echo_imu(folder, n=400, name="imu.echo"):
    """``ros2 topic echo /imu/data`` of sensor_msgs/Imu records: orientation (x, y, z, w),
    angular_velocity and linear_acceleration (m/s^2), each with its covariance list."""
    acc, _, _ = synthetic(n=n, sensor="accel", sigma=0.002, seed=10)
    acc = acc / 16384.0 * 9.80665
    rng = np.random.default_rng(11)
    out = []
    for k, (x, y, z) in enumerate(acc):
        g = rng.normal(scale=0.01, size=3)
        out += ["header:", "  stamp:", f"    sec: {1_700_000_000 + k // 100}", f"    nanosec: {(k % 100) * 10_000_000}",
                "  frame_id: imu", "orientation:", "  x: 0.0", "  y: 0.0", "  z: 0.0", "  w: 1.0",
                "orientation_covariance:"] + ["- -1.0"] + ["- 0.0"] * 8 + [
                "angular_velocity:", f"  x: {float(g[0])!r}", f"  y: {float(g[1])!r}", f"  z: {float(g[2])!r}",
                "angular_velocity_covariance:"] + ["- 0.0"] * 9 + [
                "linear_acceleration:", f"  x: {float(x)!r}", f"  y: {float(y)!r}", f"  z: {float(z)!r}",
                "linear_acceleration_covariance:"] + ["- 0.0"] * 9 + ["---"]
    return _write(folder, name, "\n".join(out) + "\n"), acc


def motioncal_print(folder, n=1500, every=100, name="motioncal.txt"):
    """A MotionCal sketch's print: ``Raw:`` lines (nine integers), and every ``every`` readings
    its ``Cal1:`` (ten numbers) and ``Cal2:`` (nine: the soft-iron matrix) lines."""
    acc, mag = mag_and_accel(n, seed=12)
    lines = []
    for k in range(n):
        a, m = acc[k].astype(int), mag[k].astype(int)
        lines.append(f"Raw:{a[0] // 2},{a[1] // 2},{a[2] // 2},3,-2,1,{m[0]},{m[1]},{m[2]}")
        if k % every == every - 1:
            lines.append("Cal1:0.000,0.000,0.000,0.000,0.000,0.000,12.500,-31.000,7.250,48.000")
            lines.append("Cal2:1.0100,0.0200,-0.0100,0.0200,0.9800,0.0100,-0.0100,0.0100,1.0050")
    return _write(folder, name, "\r\n".join(lines) + "\r\n"), mag


def capture_log_with_binary(folder, n=800, name="capture.log"):
    """A serial capture's log: garbage bytes at connect (NUL, 0xFF: a baud mismatch), a banner,
    CSV readings of a magnetometer, and one line hit by a NUL in the middle."""
    _, mag = mag_and_accel(n, seed=13)
    rows = [f"{int(x)},{int(y)},{int(z)}".encode() for x, y, z in mag]
    body = [b"\x00\xff\xfe\x00\xf0\x00", b"\xff\xff\x00Hello", b"mx,my,mz"] + rows[: n // 2]
    body += [b"12\x00,-3" + rows[n // 2][3:]] + rows[n // 2 + 1:]
    return _write(folder, name, b"\r\n".join(body) + b"\r\n")


def european_csv(folder, n=500, name="euro.csv", thousands=False):
    """A spreadsheet's CSV in a European locale: ``;`` between fields, ``,`` as the decimal
    point (with ``thousands``: ``.`` between groups of three digits, 16.384,5)."""
    acc, _ = mag_and_accel(n, seed=14)
    acc = acc + 0.25

    def num(v):
        text = f"{v:.2f}"
        if thousands:
            sign, digits = ("-", text[1:]) if text.startswith("-") else ("", text)
            whole, frac = digits.split(".")
            groups = []
            while len(whole) > 3:
                groups.insert(0, whole[-3:])
                whole = whole[:-3]
            text = sign + ".".join([whole] + groups) + "," + frac
            return text
        return text.replace(".", ",")

    lines = ["ax;ay;az"] + [";".join(num(v) for v in row) for row in acc]
    return _write(folder, name, "\n".join(lines) + "\n"), acc


def us_thousands_csv(folder, n=500, name="thousands.csv"):
    """A CSV written with thousands separators in a locale whose decimal point is ``.``:
    ``16,384.25,-1,022.75,...`` (the separator is the field separator)."""
    acc, _ = mag_and_accel(n, seed=15)
    acc = acc + 0.25
    lines = ["ax,ay,az"] + [",".join(f"{v:,.2f}" for v in row) for row in acc]
    return _write(folder, name, "\n".join(lines) + "\n"), acc


def raw_counts_csv(folder, n=600, name="counts.csv"):
    """A magnetometer's raw counts (field about 1130 counts: 0.088 uT per count), headed
    mx,my,mz: not in uT whatever a flag says."""
    mag, _, _ = synthetic(n=n, sensor="mag", sigma=0.003, seed=16)
    y = np.round(mag * 1130.0 / 48.0)
    return _write(folder, name, "mx,my,mz\n" + "".join(f"{a:.0f},{b:.0f},{c:.0f}\n" for a, b, c in y))


def us_thousands_whitespace(folder, n=300, name="thousands.txt"):
    """Whitespace-separated numbers with ',' between thousands: ``16,384.25 -1,022.75 ...``."""
    acc, _ = mag_and_accel(n, seed=17)
    acc = acc + 0.25
    lines = ["ax ay az"] + [" ".join(f"{v:,.2f}" for v in row) for row in acc]
    return _write(folder, name, "\n".join(lines) + "\n")


def csv_lines(y, header="mx,my,mz"):
    """Readings as CSV lines (bytes, no line ends), the header first."""
    return [header.encode()] + [f"{a:.0f},{b:.0f},{c:.0f}".encode() for a, b, c in y]
