"""The whole-log judgment from Python (issue 18): honest standard errors for time-correlated noise
and exact repeats (Monte Carlo against the truth), and what the command line says of a log that is
not one sensor state. The C tests (tests/c/test_trust.c) check each measure; the seeded families
with a known truth are bench/evidence_trust.py's."""

import numpy as np
import pytest

import trical
from conftest import run_trical
from synthetic import directions


def write_csv(path, data, header):
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def path_directions(rng, n, step_deg=3.0):
    """A path over the sphere as a hand turns a board: each direction step_deg from the one before,
    turned about an axis that wanders slowly (arcs that sweep the sphere, not a random walk that
    stays near its start)."""
    d, axis = rng.normal(size=3), rng.normal(size=3)
    out = np.empty((n, 3))
    a = np.radians(step_deg)
    for k in range(n):
        d /= np.linalg.norm(d)
        out[k] = d
        axis = axis + 0.1 * rng.normal(size=3)
        w = np.cross(axis, d)
        w /= np.linalg.norm(w)
        d = np.cos(a) * d + np.sin(a) * w  # d turned by step_deg in the plane of d and w
    return out


def ar1(rng, n, sigma, rho):
    """(n, 3) noise of standard deviation sigma per axis, lag-1 autocorrelation rho."""
    e = sigma * rng.normal(size=(n, 3))
    out = np.empty_like(e)
    out[0] = e[0]
    for k in range(1, n):
        out[k] = rho * out[k - 1] + np.sqrt(1 - rho * rho) * e[k]
    return out


SENSOR_T = np.array([[1.15, 0.06, -0.04], [0.06, 0.92, 0.05], [-0.04, 0.05, 1.05]]) * 48.0
SENSOR_H = np.array([12.5, -31.0, 7.25])


def z_scores(rho, repeat=1, seeds=60, n=1500, sigma=0.005):
    """(offset z, matrix z): the errors of the calibration against the truth in units of its own
    standard errors, over seeded logs of the sensor turned along a path, with AR(1) noise of lag-1
    correlation rho, every reading logged `repeat` times."""
    M_true = np.linalg.inv(SENSOR_T)  # symmetric T: the symmetric canonical M is T^-1
    zb, zm = [], []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        u = path_directions(rng, n)
        y = (u + ar1(rng, n, sigma, rho)) @ SENSOR_T.T + SENSOR_H
        cal = trical.calibrate(np.repeat(y, repeat, axis=0), sensor="mag", method="gn", model="full")
        zb.append((cal.offset - SENSOR_H) / cal.uncertainty_offset)
        zm.append(((cal.matrix - M_true) / cal.uncertainty_matrix).ravel())
    return np.concatenate(zb), np.concatenate(zm)


@pytest.mark.parametrize("rho, repeat", [(0.0, 1), (0.6, 1), (0.0, 3)])
def test_standard_errors_are_honest(rho, repeat):
    """RMS z in 0.8-1.25 (the issue's bound): for white noise, for AR(1) noise of lag-1 correlation
    0.6 along a path (a filtered sensor: the errors widened by about sqrt((1 + 0.6) / (1 - 0.6)) = 2,
    without which RMS z would be about 2), and for every reading logged three times (without counting
    repeats once, about sqrt(3)). 60 logs give 180 offset z's: RMS z within about +-0.1 of 1 by
    chance; the matrix's entries are correlated, so they are pooled with the offset's."""
    zb, zm = z_scores(rho, repeat)
    rms = np.sqrt(np.mean(np.concatenate([zb, zm]) ** 2))
    assert 0.8 <= rms <= 1.25, (rho, repeat, np.sqrt(np.mean(zb ** 2)), np.sqrt(np.mean(zm ** 2)))


def test_a_hard_iron_step_is_named_on_the_command_line(tmp_path):
    """A log whose offset steps by 30 % of the field halfway (a motor switched on): exit 3 and no
    file without --force; the summary and the reason name the part and the offset's move."""
    rng = np.random.default_rng(3)
    u = path_directions(rng, 3000)
    y = (u + 0.005 * rng.normal(size=u.shape)) @ SENSOR_T.T + SENSOR_H
    y[1500:] += 0.3 * 48.0 * np.array([1.0, 0.0, 0.0])
    path = write_csv(tmp_path / "step.csv", y, header="mx,my,mz")
    out = tmp_path / "params.json"
    r = run_trical("calibrate", path, "--sensor", "mag", "--no-robust", "-o", out)
    assert r.returncode == 3 and not out.exists(), r.stderr
    assert "inconsistent (refuses): the log is not one sensor state: readings" in r.stdout
    assert "want a calibration of their own" in r.stdout and "% of the field away" in r.stdout
    r = run_trical("calibrate", path, "--sensor", "mag", "-o", out)  # the default: never good
    assert "verdict: GOOD" not in r.stdout


def test_six_pose_means_give_the_diagonal_model(tmp_path):
    """The classic six-position calibration from its six means: the diagonal model, exact, usable
    with reason unchecked (nothing redundant checks it); exit 0."""
    g, h = np.array([1.03, 0.97, 1.01]), np.array([0.02, -0.04, 0.03])
    poses = np.array([[s * (i == a) for i in range(3)] for a in range(3) for s in (1, -1)], dtype=float)
    y = 16384.0 * (poses * g + h)
    path = write_csv(tmp_path / "poses.csv", y, header="ax,ay,az")
    out = tmp_path / "params.json"
    r = run_trical("calibrate", path, "--sensor", "accel", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "verdict: USABLE" in r.stdout and "unchecked" in r.stdout and "model diagonal" in r.stdout
    cal = trical.Calibration.load(out)
    np.testing.assert_allclose(np.diag(cal.matrix), 1 / (16384.0 * g), rtol=1e-9)
    np.testing.assert_allclose(cal.offset, 16384.0 * h, rtol=0, atol=1e-6 * 16384)


def test_the_stream_keeps_the_whole_recording(tmp_path):
    """A long recording whose offset drifts: the stream's readings are spread over all of it (every
    tenth holds about a tenth of them; the buffer in time order), so its calibration sees the drift
    (inconsistent), as the whole recording's does, not just its end."""
    rng = np.random.default_rng(4)
    n = 30000
    d = directions(rng, n)
    y = (d + 0.005 * rng.normal(size=d.shape)) @ SENSOR_T.T + SENSOR_H
    y[:, 0] += np.linspace(0, 0.2 * 48.0, n)
    s = trical.StreamCalibrator("mag")
    s.add(y)
    index = {tuple(row): k for k, row in enumerate(y)}
    held = np.array([index[tuple(row)] for row in s.readings])
    assert np.all(np.diff(held) > 0)
    counts = np.histogram(held, bins=10, range=(0, n))[0]
    assert counts.min() >= 0.4 * s.capacity / 10 and counts.max() <= 1.8 * s.capacity / 10, counts
    assert "inconsistent" in {r.code for r in s.calibrate(force=True).reasons}


def test_the_settle_rule():
    """StreamCalibrator.settled (C: trical_stream_settled): a calibration against itself, a refused
    one, and one moved by three of its standard errors."""
    rng = np.random.default_rng(6)
    d = directions(rng, 2000)
    y = (d + 0.005 * rng.normal(size=d.shape)) @ SENSOR_T.T + SENSOR_H
    a = trical.calibrate(y, sensor="mag")
    assert trical.StreamCalibrator.settled(a, a)
    moved = trical.Calibration.from_dict({**a.to_dict(), "offset": list(a.offset + 3 * a.uncertainty_offset)})
    assert not trical.StreamCalibrator.settled(a, moved)
    refusing = {"code": "coverage", "message": "the readings cover too little of the sphere", "refuses": True}
    refused = trical.Calibration.from_dict({**a.to_dict(), "verdict": "refused", "reasons": [refusing]})
    assert not trical.StreamCalibrator.settled(a, refused) and not trical.StreamCalibrator.settled(refused, a)
