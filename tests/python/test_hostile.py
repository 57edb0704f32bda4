"""Hostile input (issue 10, part B): one regression test per defect found by the probe, the
progress / cancel callback, the binding's copy of the readings, and property tests (hypothesis).

The numbers checked are the library's own results compared with themselves under a change that
must not matter (a copy, a callback, a scale, a shift, an order): regression checks of
invariance, not evidence of accuracy. The tolerances are the solver's: it stops when J decreases
by less than 100 ulps, which settles the parameters to ~1e-7 relative (sqrt of that).
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from hypothesis.extra import numpy as hnp

import trical
from trical import _trical
from trical.export import c_header
from conftest import run_trical, synthetic
from synthetic import directions
from test_cli import mag_csv, one_line_error, write_csv  # noqa: F401 (fixture)


# ---------------------------------------------------------------- the binding

def test_progress_is_called_and_changes_nothing(mag_data):
    y, _, _ = mag_data
    calls = []
    plain = trical.calibrate(y, method="paper")
    watched = trical.calibrate(y, method="paper", progress=lambda i, m: calls.append((i, m)))
    assert calls and calls[0] == (1, plain.settings["max_iterations"])
    assert [i for i, _ in calls] == sorted(i for i, _ in calls)
    assert np.array_equal(plain.matrix, watched.matrix) and np.array_equal(plain.offset, watched.offset)


class Stop(Exception):
    pass


@pytest.mark.parametrize("method", ["paper", "quartic", "gn", "ml"])
def test_what_progress_raises_cancels_and_propagates(mag_data, method):
    y, _, _ = mag_data

    def stop(i, m):  # called at iteration 1, then every ~10^5 readings of work
        raise Stop()

    with pytest.raises(Stop):
        trical.calibrate(y, method=method, progress=stop)


def test_progress_must_be_callable(mag_data):
    with pytest.raises(TypeError, match="progress"):
        _trical.calibrate(mag_data[0], {}, 0, 42)


def test_ctrl_c_raises_keyboard_interrupt_within_a_second(mag_data):
    """SIGINT during a paper solve that would run for minutes: KeyboardInterrupt, promptly."""
    y = np.tile(mag_data[0], (25, 1))  # 10^4 readings: ~1 ms an iteration
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        trical.calibrate(y, method="paper", max_iterations=10**8, relative_tolerance=0.0, gradient_tolerance=0.0)
    assert time.monotonic() - start < 1.3
    timer.join()


def test_writing_or_resizing_the_array_during_the_solve_changes_nothing(mag_data):
    """Defect 4: the core read the caller's array in place with the GIL released. The progress
    callable runs with the GIL held in the middle of the solve, as another thread would."""
    y = np.array(mag_data[0])
    clean = trical.calibrate(y.copy(), method="gn")

    def vandal(i, m):
        y[:] = np.nan  # what another thread might write
    a = trical.calibrate(y, method="gn", progress=vandal)
    assert np.array_equal(a.matrix, clean.matrix) and np.array_equal(a.offset, clean.offset)

    z = np.array(mag_data[0])

    def resize(i, m):
        z.resize((5, 3), refcheck=False)  # only possible when no buffer export is held
    b = _trical.calibrate(z, {"method": _trical.METHOD_GN}, 0, resize)
    assert b["offset"] == tuple(clean.offset)


def test_a_misaligned_array_is_read_as_an_aligned_one(mag_data):
    y = np.ascontiguousarray(mag_data[0])
    raw = bytearray(y.nbytes + 1)
    z = np.frombuffer(raw, dtype=np.float64, offset=1, count=y.size).reshape(y.shape)
    z[:] = y
    assert not z.flags.aligned
    want = _trical.calibrate(y, {"method": _trical.METHOD_ML}, 0)
    got = _trical.calibrate(z, {"method": _trical.METHOD_ML}, 0)
    assert got["matrix"] == want["matrix"] and got["offset"] == want["offset"]
    assert _trical.coverage_cells(z / np.linalg.norm(z, axis=1)[:, None].copy()) is not None


# ---------------------------------------------------------------- the command line

def test_output_that_is_the_input_is_refused(mag_csv, tmp_path):
    before = mag_csv.read_bytes()
    one_line_error(run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", mag_csv), 2, "same file")
    assert mag_csv.read_bytes() == before
    p = tmp_path / "p.json"
    one_line_error(run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", p, "--header", p), 2, "same file")
    assert not p.exists()
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", p).returncode == 0
    params = p.read_bytes()
    one_line_error(run_trical("apply", p, mag_csv, "--output", mag_csv), 2, "same file")
    one_line_error(run_trical("apply", p, mag_csv, "--output", p), 2, "same file")
    assert mag_csv.read_bytes() == before and p.read_bytes() == params


def test_no_command_overwrites_its_input_or_a_recording(mag_csv, tmp_path):
    """poses, export, report and capture: an output that is an input, or capture's log that exists
    already (an earlier recording), is a usage error, and the file keeps its bytes."""
    data = tmp_path / "log.csv"
    data.write_bytes(mag_csv.read_bytes())
    before = data.read_bytes()
    one_line_error(run_trical("poses", data, "--rate", "100", "--output", data), 2, "same file")
    p = tmp_path / "p.json"
    assert run_trical("calibrate", data, "--sensor", "mag", "--units", "uT", "--output", p).returncode == 0
    params = p.read_bytes()
    one_line_error(run_trical("export", p, "--format", "px4", "--output", p), 2, "same file")
    report_dir = tmp_path / "r"
    report_dir.mkdir()
    inside = report_dir / "summary.txt"
    inside.write_bytes(before)
    one_line_error(run_trical("report", inside, "--sensor", "mag", "--output-dir", report_dir), 2, "same file")
    one_line_error(run_trical("capture", "--port", "-", "--sensor", "mag", "--log", data, stdin=before.decode()),
                   2, "exists")
    log = tmp_path / "new.log"
    one_line_error(run_trical("capture", "--port", "-", "--sensor", "mag", "--log", log, "--output", log,
                              stdin=before.decode()), 2, "same file")
    assert data.read_bytes() == before and inside.read_bytes() == before and p.read_bytes() == params
    assert not log.exists()


def test_binary_and_endless_input_end_early(tmp_path):
    one_line_error(run_trical("calibrate", "/dev/zero", "--sensor", "mag", timeout=60), 2, "binary")
    yes = subprocess.Popen(["yes", "1,2,3"], stdout=subprocess.PIPE)
    try:
        r = subprocess.run([sys.executable, "-m", "trical", "calibrate", "-", "--sensor", "mag"], stdin=yes.stdout,
                           capture_output=True, text=True, timeout=120)
    finally:
        yes.kill()
        yes.wait()
    one_line_error(r, 2, "MiB of text")
    big = tmp_path / "big.bin"
    with open(big, "wb") as fh:  # a large file with binary in its first bytes: refused before it is read
        fh.write(b"1,2,3\n\x00")
        fh.truncate(64 << 20)
    one_line_error(run_trical("calibrate", big, "--sensor", "mag"), 2, "binary")


def test_the_input_limit_is_enforced_as_it_arrives(monkeypatch, tmp_path):
    from trical import table
    p = write_csv(tmp_path / "a.csv", np.ones((1000, 3)))
    monkeypatch.setattr(table, "MAX_INPUT_BYTES", 1000)
    with pytest.raises(table.InputFileError, match="MiB of text"):
        trical.read_readings(str(p))


@pytest.mark.parametrize("args,needle", [
    (["--output-unit", ""], "output_unit"),
    (["--field", "1e39", "--header", "{tmp}/h.h"], "C float"),
])
def test_bad_option_values_exit_2(mag_csv, tmp_path, args, needle):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    one_line_error(run_trical("calibrate", mag_csv, "--sensor", "mag", *args), 2, needle)


def test_closed_stdin_and_full_stdout_exit_2(mag_csv):
    env = dict(os.environ)
    env.pop("TRICAL_DEBUG", None)
    r = subprocess.run([sys.executable, "-m", "trical", "calibrate", "-", "--sensor", "mag"],
                       stdin=subprocess.DEVNULL, capture_output=True, text=True, env=env)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    closed = subprocess.run(f'"{sys.executable}" -m trical calibrate - --sensor mag <&-', shell=True,
                            capture_output=True, text=True, env=env)
    one_line_error(closed, 2, "standard input is closed")
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "trical", "calibrate", str(mag_csv), "--sensor", "mag"],
                           stdout=full, stderr=subprocess.PIPE, text=True, env=env)
    one_line_error(r, 2, "No space left")


def _params(mag_csv, tmp_path):
    p = tmp_path / "p.json"
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", p).returncode == 0
    return json.loads(p.read_text())


@pytest.mark.parametrize("change,needle", [
    (lambda d: d.update(matrix=[[0, 0, 0]] * 3), "singular"),
    (lambda d: d.update(matrix=[[1, 0, 0], [0, 1, 0], [0, 0, 1e-300]]), "singular"),
    (lambda d: d.update(field=10 ** 400), "too large"),
])
def test_apply_refuses_bad_parameters(mag_csv, tmp_path, change, needle):
    d = _params(mag_csv, tmp_path)
    change(d)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    one_line_error(run_trical("apply", bad, mag_csv), 2, needle)


def test_deeply_nested_json_exits_2(mag_csv, tmp_path):
    bad = tmp_path / "deep.json"
    bad.write_text("[" * 100000 + "]" * 100000)
    one_line_error(run_trical("apply", bad, mag_csv), 2, "nested too deep")


def test_replacing_an_output_keeps_mode_symlink_and_fifo(mag_csv, tmp_path):
    p = tmp_path / "p.json"
    p.write_text("old")
    p.chmod(0o600)
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", p).returncode == 0
    assert (p.stat().st_mode & 0o777) == 0o600
    link = tmp_path / "link.json"
    link.symlink_to(p)
    assert run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", link).returncode == 0
    assert link.is_symlink() and json.loads(p.read_text())["format"]
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo).read()))
    reader.start()
    r = run_trical("calibrate", mag_csv, "--sensor", "mag", "--output", fifo, timeout=60)
    reader.join(30)
    assert r.returncode == 0, r.stderr
    assert fifo.is_fifo() and json.loads(got[0])["format"]


def _cpu_seconds(pid):
    """User + system CPU time of a running process, in seconds (Linux: /proc/PID/stat)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_ctrl_c_exits_130_and_writes_nothing(tmp_path):
    y = np.tile(synthetic(n=400, sigma=0.005, seed=3)[0], (25, 1))
    csv = write_csv(tmp_path / "big.csv", y)
    out = tmp_path / "p.json"
    env = dict(os.environ)
    env.pop("TRICAL_DEBUG", None)
    proc = subprocess.Popen([sys.executable, "-m", "trical", "calibrate", str(csv), "--sensor", "mag", "--method",
                             "paper", "--output", str(out)], stderr=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True, env=env)
    # Into the solve (paper on 10^4 readings: minutes) once the process has used 2 s of CPU time
    # (start-up and reading take under 1 s): on a loaded machine a fixed wall-clock wait could
    # interrupt the imports instead.
    if os.path.exists(f"/proc/{proc.pid}/stat"):
        deadline = time.monotonic() + 60
        while _cpu_seconds(proc.pid) < 2.0 and time.monotonic() < deadline:
            assert proc.poll() is None
            time.sleep(0.05)
    else:
        time.sleep(2.5)
    assert proc.poll() is None
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert time.monotonic() - sent < 1.0
    assert proc.returncode == 130 and "interrupted" in err
    assert not out.exists() and not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_ambiguous_duplicate_column_name_is_refused(tmp_path):
    p = write_csv(tmp_path / "d.csv", synthetic(n=50)[0], header="mx,mx,mz")
    one_line_error(run_trical("calibrate", p, "--sensor", "mag", "--columns", "mx,1,mz"), 2, "ambiguous")
    assert run_trical("calibrate", p, "--sensor", "mag", "--columns", "0,1,mz").returncode == 0


def test_c_header_writes_no_denormal(mag_data):
    cal = trical.calibrate(mag_data[0])
    d = cal.to_dict()
    m = [list(r) for r in d["matrix"]]
    m[0][1] = m[1][0] = 1e-42  # below float's normal range, far below the row's precision
    d["matrix"] = m
    text = c_header(trical.Calibration.from_dict(d), "cal")
    assert "e-42" not in text and "e-39" not in text and "e-40" not in text and "e-41" not in text
    d["matrix"] = [[x * 1e-40 for x in row] for row in d["matrix"]]
    with pytest.raises(ValueError, match="range of a C float"):
        c_header(trical.Calibration.from_dict(d), "cal")


# ---------------------------------------------------------------- properties (hypothesis)

_BASE = synthetic(n=200, sigma=0.005, seed=21)[0]
_CLEAN = trical.calibrate(_BASE, method="gn")


@settings(max_examples=25, deadline=None)
@given(st.floats(min_value=1e-6, max_value=1e6))
def test_invariant_to_the_units_scale(k):
    c = trical.calibrate(_BASE * k, method="gn")
    assert np.allclose(c.matrix * k, _CLEAN.matrix, rtol=1e-6, atol=1e-6 * np.abs(_CLEAN.matrix).max())
    assert np.allclose(c.offset / k, _CLEAN.offset, rtol=0, atol=1e-6 * 48)


@settings(max_examples=25, deadline=None)
@given(hnp.arrays(np.float64, 3, elements=st.floats(-1e4, 1e4)))
def test_invariant_to_translation(t):
    c = trical.calibrate(_BASE + t, method="gn")
    assert np.allclose(c.matrix, _CLEAN.matrix, rtol=1e-6, atol=1e-6 * np.abs(_CLEAN.matrix).max())
    # the readings themselves round at ulp(|t| + 48): that is the floor of the offset's agreement
    assert np.allclose(c.offset - t, _CLEAN.offset, rtol=0, atol=1e-6 * 48 + 1e-11 * np.abs(t).max())


@settings(max_examples=25, deadline=None)
@given(st.permutations(range(len(_BASE))))
def test_invariant_to_the_order_of_readings(order):
    c = trical.calibrate(_BASE[list(order)], method="gn")
    assert np.allclose(c.matrix, _CLEAN.matrix, rtol=1e-7, atol=1e-7 * np.abs(_CLEAN.matrix).max())
    assert np.allclose(c.offset, _CLEAN.offset, rtol=0, atol=1e-7 * 48)


_finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hnp.arrays(np.float64, st.tuples(st.integers(0, 40), st.just(3)), elements=_finite),
       st.sampled_from(trical.METHODS), st.sampled_from(["mag", "accel"]),
       st.sampled_from(["auto", "full", "diagonal", "offset"]))
def test_arbitrary_finite_input_never_crashes(y, method, sensor, model):
    caps = {"max_iterations": 300 if method in ("paper", "quartic") else 50}
    try:
        c = trical.calibrate(y, sensor=sensor, method=method, model=model, force=True, **caps)
    except (trical.InputError, trical.CalibrationError):
        return
    assert c.verdict in ("good", "usable", "refused")


# ---------------------------------------------------------------- extreme units (the C core)

_ELLIPSOID = synthetic(n=400, sigma=0.005, seed=11)[0] / 48.0


@pytest.mark.parametrize("k", [1e-300, 1e-200, 1e-160, 1e153, 1e160, 1e200, 1e300])
@pytest.mark.parametrize("method", ["ellipsoid", "gn", "ml"])
def test_extreme_units_are_judged_as_unit_ones(k, method):
    """Readings times 1e-300 .. 1e300: the verdict and reasons of the readings in units near 1, and
    the same calibration up to the factor (the quantisation's and the standard errors' squares
    overflowed beyond 1e154 and underflowed below 1e-154: worse_than_raw, or undetermined)."""
    ref = trical.calibrate(_ELLIPSOID, method=method, force=True)
    c = trical.calibrate(_ELLIPSOID * k, method=method, force=True)
    assert (c.verdict, [x.code for x in c.reasons]) == (ref.verdict, [x.code for x in ref.reasons])
    assert ref.verdict == "good"
    assert np.allclose(c.matrix * k, ref.matrix, rtol=1e-6) and np.allclose(c.offset / k, ref.offset, atol=1e-6)
    assert np.allclose(c.uncertainty_matrix * k, ref.uncertainty_matrix, rtol=1e-4)


@pytest.mark.parametrize("k", [1.0, 1e153, 1e-153])
@pytest.mark.parametrize("sensor", ["mag", "accel"])
def test_a_noise_free_sphere_is_good(k, sensor):
    """Errors of a few ulps, before and after, in either order: not worse than raw."""
    rng = np.random.default_rng(0)
    d = directions(rng, 400)
    for method in trical.METHODS:
        c = trical.calibrate(d * k, sensor=sensor, method=method, force=True)
        assert c.verdict == "good", (method, [x.code for x in c.reasons])


@pytest.mark.parametrize("k", [1e-310, 1e-305, 1e305])
def test_readings_beyond_the_range_say_so(k):
    """A sphere of radius 1e-310 (denormals: 1 / scale overflows, and so would M) was called planar."""
    with pytest.raises(trical.InputError, match="not be representable"):
        trical.calibrate(_ELLIPSOID * k, method="gn")


def test_clipped_counts_readings():
    """An accelerometer clipped at 0.66 g on every axis: many readings sit at two rails; clipped
    counts each reading once (it counted (reading, axis) pairs and exceeded N)."""
    y = synthetic(n=2000, sensor="accel", sigma=0.002, seed=25)[0]
    rail = 0.66 * 16384
    y = np.clip(np.round(y), -rail, rail)
    at = np.abs(y) == rail
    c = trical.calibrate(y, sensor="accel", method="gn", force=True)
    assert at.sum() > at.any(axis=1).sum() + 100
    assert c.clipped == at.any(axis=1).sum() <= len(y)


@pytest.mark.parametrize("k", [1e-200, 1e200, 2.0 ** 600])
def test_static_poses_at_extreme_units(k):
    from test_static import synthetic_log
    acc, gyr, truth, _ = synthetic_log()
    ref = trical.detect_static(acc, 100.0, gyr)
    got = trical.detect_static(acc * k, 100.0, gyr * k)
    assert len(ref) == len(truth) and len(got) == len(ref)
    assert np.array_equal(got.start, ref.start) and np.array_equal(got.counts, ref.counts)
    assert np.allclose(got.means / k, ref.means, rtol=1e-12) and np.allclose(got.spreads / k, ref.spreads, rtol=1e-9)
    assert got.motion == pytest.approx(ref.motion, rel=1e-9)


# ---------------------------------------------------------------- static poses, capture

def test_one_nan_gyro_field_makes_one_block_moving(tmp_path):
    """One NaN gyro field dropped every gyro column from pose detection: the yaw turn that only the
    gyro sees merged two poses into one. Now the NaN's block is moving, and the rest of the gyro counts."""
    from test_static import synthetic_log
    acc, gyr, truth, _ = synthetic_log()
    with_gyro = trical.detect_static(acc, 100.0, gyr)
    gyr = gyr.copy()
    gyr[truth[2][0] + 120, 1] = np.nan  # inside the third pose
    got = trical.detect_static(acc, 100.0, gyr)
    assert len(got) == len(with_gyro) + 1  # the third pose cut in two at the NaN's block
    lines = ["ax,ay,az,gx,gy,gz"] + [",".join("%.6g" % v for v in np.concatenate([a, g])) for a, g in zip(acc, gyr)]
    log = tmp_path / "log.csv"
    log.write_text("\n".join(lines).replace("nan", "") + "\n")
    r = run_trical("poses", log, "--rate", "100")
    assert r.returncode == 0 and "gyro gx, gy, gz" in r.stdout, r.stderr
    assert f"{len(got)} still intervals" in r.stdout


@pytest.mark.parametrize("args", [{"rate": 1e20}, {"rate": 1e300}, {"window": 1e300}, {"min_duration": 1e300},
                                  {"rate": 1e300, "window": 1e300}])
def test_detect_static_with_huge_numbers_finds_no_pose(args):
    """OverflowError (int of inf, or a size_t overflow); not the documented ValueError, and a block or
    a pose longer than the log simply never fills."""
    from test_static import synthetic_log
    acc, _, _, _ = synthetic_log(poses=2)
    kwargs = {"rate": 100.0, **args}
    assert len(trical.detect_static(acc, **kwargs)) == 0


@pytest.mark.parametrize("bad", ["100", None, True])
def test_detect_static_refuses_non_numbers_with_value_error(bad):
    from test_static import synthetic_log
    with pytest.raises(ValueError, match="rate must be a number"):
        trical.detect_static(synthetic_log(poses=2)[0], bad)


@pytest.mark.parametrize("args", [["--rate", "1e20"], ["--rate", "100", "--window", "1e300"],
                                  ["--rate", "100", "--min-duration", "1e300"]])
def test_poses_and_static_calibration_with_huge_numbers(tmp_path, args):
    from test_static import synthetic_log
    acc = synthetic_log(poses=2)[0]
    log = write_csv(tmp_path / "log.csv", acc, header="ax,ay,az")
    r = run_trical("poses", log, *args)
    assert r.returncode == 0 and "0 still intervals" in r.stdout, r.stderr
    r = run_trical("calibrate", log, "--sensor", "accel", "--static", *args)
    errors = [x for x in r.stderr.splitlines() if not x.startswith("trical: warning:")]  # --rate 1e20 is doubted
    assert r.returncode == 3 and len(errors) == 1 and "no still interval" in errors[0], r.stderr
    assert run_trical("calibrate", log, "--sensor", "accel", *args).returncode in (0, 3)


def test_a_time_column_of_1e25_hz(tmp_path):
    from test_static import synthetic_log
    acc = synthetic_log(poses=2)[0]
    t = np.arange(len(acc)) * 1e-25
    log = write_csv(tmp_path / "log.csv", np.column_stack([t, acc]), header="t,ax,ay,az", fmt="%.17g")
    r = run_trical("poses", log)
    assert r.returncode == 0 and "0 still intervals" in r.stdout, r.stderr
    r = run_trical("calibrate", log, "--sensor", "accel")
    assert r.returncode in (0, 3) and "Traceback" not in r.stderr and "internal error" not in r.stderr


def test_capture_memory_is_bounded_by_lines_that_never_form_a_table():
    """100 MB of lines that never form a table held 2.29 GB: at most 10 x learn lines (and
    MAX_PENDING_BYTES) are held until the layout is learned, the older counted as not data; the
    data lines after them are read."""
    from trical.capture import Capture
    from trical.live import LineReader
    cap = Capture("mag")
    chunk = b"connecting to the sensor, please wait\n" * 1000
    for _ in range(100):
        cap.feed(chunk)
    r = cap.reader
    assert len(r._pending) <= 10 * r.learn and r._pending_bytes <= LineReader.MAX_PENDING_BYTES
    assert r.skipped == r.lines - len(r._pending) and r.lines == 100_000
    good = "".join(f"{x:.4f},{y:.4f},{z:.4f}\n" for x, y, z in synthetic(n=300, sigma=0.005, seed=4)[0])
    cap.feed(good.encode())
    cap.finish()
    assert cap.stream.seen == 300


def test_capture_gives_up_on_numbers_that_never_form_a_table():
    """Numeric lines of ever-changing shape: the reader waited for twice as many each time (its
    limit grew with them), holding every line; now after 10 x learn of them the input is unreadable."""
    from trical.capture import Capture
    from trical.table import InputFileError
    cap = Capture("mag")
    with pytest.raises(InputFileError, match="not sensor data"):
        for i in range(10_000):
            cap.feed(("x%d %s\n" % (i, ",".join(str(j) for j in range(i % 7 + 1)))).encode())
    assert i < 300


def test_poses_help_says_what_calibrate_does_with_six():
    r = run_trical("poses", "--help")
    text = " ".join(r.stdout.split())
    assert r.returncode == 0 and "6 poses fit the diagonal model exactly" in text and "unchecked" in text


def test_capture_history_stays_bounded():
    """The updates remembered for --until good grew by one a quarter second for as long as a capture
    ran without --until: now about 30, however many updates."""
    from trical.capture import Capture
    cap = Capture("mag", capacity=100)
    y = synthetic(n=4000, sigma=0.005, seed=5)[0]
    lines = [f"{a:.5f},{b:.5f},{c:.5f}\n".encode() for a, b, c in y]
    for k in range(0, len(lines), 10):
        cap.feed(b"".join(lines[k:k + 10]))
        cap.update()
    assert cap.stream.seen == 4000 and len(cap.history) <= 40
    seen = [n for n, _ in cap.history]
    assert seen[0] <= cap.SETTLE_SHARE * seen[-1] and seen == sorted(seen)
