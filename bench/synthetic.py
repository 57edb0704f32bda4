"""Synthetic sensors with known truth, shared by the benchmark scripts.

A sensor is the model of DESIGN.md / paper eq. 5, y = T n + h + e, with the
noise e isotropic on the raw readings (the model eq. 6 is the likelihood of),
sigma given as a fraction of the field. T is normalised so that det T = 1,
i.e. the raw field has geometric-mean magnitude 1.
"""
from __future__ import annotations

import dataclasses

import numpy as np

COVERAGES = {"full": 180.0, "cap120": 120.0, "cap90": 90.0}


@dataclasses.dataclass(frozen=True)
class Sensor:
    kind: str  # "accel" or "mag"
    T: np.ndarray  # 3x3, raw units per unit field
    h: np.ndarray  # 3, raw units

    @property
    def M_true(self) -> np.ndarray:
        return np.linalg.inv(self.T)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def make_sensor(kind: str, rng: np.random.Generator) -> Sensor:
    if kind == "accel":
        # Scale-factor errors of a few percent, cross-coupling of about 1 %, bias of a few % of 1 g.
        T = np.eye(3) + np.diag(rng.uniform(-0.05, 0.05, 3)) + rng.uniform(-0.01, 0.01, (3, 3))
        h = rng.uniform(-0.05, 0.05, 3)
    elif kind == "mag":
        # Strong soft iron (axis ratio up to 2) in a random orientation; hard iron up to 3x the field.
        R = random_rotation(rng)
        T = R @ np.diag(rng.uniform(0.7, 1.4, 3)) @ R.T + rng.uniform(-0.05, 0.05, (3, 3))
        h = rng.uniform(-3.0, 3.0, 3)
    else:
        raise ValueError(kind)
    T = T / np.cbrt(np.linalg.det(T))
    return Sensor(kind, T, h)


def directions(rng: np.random.Generator, n: int, cap_deg: float = 180.0) -> np.ndarray:
    """n unit vectors, (n, 3), uniform on the cap of half-angle cap_deg degrees about +z (180: the
    whole sphere): z uniform in [cos(cap_deg), 1] and the longitude uniform (equal bands of z hold
    equal areas). The one generator of directions of the benchmarks and the tests."""
    zmin = np.cos(np.radians(cap_deg))
    z = rng.uniform(zmin, 1.0, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    s = np.sqrt(1 - z * z)
    return np.column_stack([s * np.cos(phi), s * np.sin(phi), z])


def readings(sensor: Sensor, n_dirs: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    return n_dirs @ sensor.T.T + sensor.h + sigma * rng.standard_normal(n_dirs.shape)


def calibration_error(M: np.ndarray, b: np.ndarray, sensor: Sensor) -> tuple[float, float]:
    """Rotation-invariant errors: max |sv(M T) - 1| and |b - h| (both per unit field)."""
    sv = np.linalg.svd(M @ sensor.T, compute_uv=False)
    return float(np.max(np.abs(sv - 1))), float(np.linalg.norm(b - sensor.h))


def noise_floor(sensor: Sensor, n_dirs: np.ndarray, sigma: float) -> float:
    """RMS of |calibrated| - 1 that the true calibration leaves on these directions.

    Raw noise e maps to M e after calibration; its radial part n^T M e has
    variance sigma^2 |M^T n|^2, so the floor is sigma * sqrt(mean |M^T n|^2).
    """
    m = n_dirs @ sensor.M_true  # rows: (M^T n)^T
    return float(sigma * np.sqrt(np.mean(np.sum(m * m, axis=1))))


def six_poses(rng: np.random.Generator, per: int, tilt_deg: float = 3.0) -> np.ndarray:
    """Six static faces (+-x, +-y, +-z), each tilted at random by about tilt_deg, per readings each."""
    out = []
    for axis in range(3):
        for sign in (1, -1):
            v = np.zeros(3)
            v[axis] = sign
            v = v + np.radians(tilt_deg) * rng.standard_normal(3)
            out += [v / np.linalg.norm(v)] * per
    return np.array(out)


def yaw_only(rng: np.random.Generator, n: int, wobble_deg: float, inclination_deg: float = 60.0) -> np.ndarray:
    """The field's direction in the frame of a device turned once about its z axis only (a ground
    robot, a boat), tilted at random by up to wobble_deg; the field dips inclination_deg."""
    inc = np.radians(inclination_deg)
    f = np.array([np.cos(inc), 0.0, -np.sin(inc)])
    out = []
    for k in range(n):
        psi = 2 * np.pi * k / n
        a, b = np.radians(wobble_deg) * rng.uniform(-1, 1, 2)
        Rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
        Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
        Ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
        out.append((Rz @ Rx @ Ry).T @ f)
    return np.array(out)


def rotation_about(axis: np.ndarray, deg: float) -> np.ndarray:
    """The rotation of deg degrees about the unit vector axis (Rodrigues)."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    t = np.radians(deg)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K


@dataclasses.dataclass(frozen=True)
class PairedLog:
    """A log of an accelerometer and a magnetometer on one board, with its truth."""

    accel: np.ndarray      # (N, 3) raw accelerometer readings
    mag: np.ndarray        # (N, 3) raw magnetometer readings, the same instants
    rate: float            # Hz
    accel_sensor: Sensor
    mag_sensor: Sensor
    mounting: np.ndarray   # R: the magnetometer's true field direction in the accelerometer's frame is R h_mag
    dip_deg: float
    still: np.ndarray      # (N,) True where the board was held still


def paired_log(rng: np.random.Generator, poses: int, misalignment_deg: float, dip_deg: float = 60.0,
               sigma_accel: float = 0.003, sigma_mag: float = 0.005, rate: float = 100.0, hold_s: float = 1.5,
               move_s: float = 1.0, shake: float = 0.3) -> PairedLog:
    """`poses` still attitudes at random, each held hold_s seconds, joined by moves of move_s
    seconds (the attitude interpolated, the accelerometer reading `shake` g of dynamic acceleration
    that rises and falls over the move). The world is x north, z up; the field dips dip_deg. The
    accelerometer reads up (1 g) at rest; the magnetometer, turned misalignment_deg about a random
    axis from the accelerometer (mounting R), reads R^T of the field's direction in the board."""
    accel_sensor, mag_sensor = make_sensor("accel", rng), make_sensor("mag", rng)
    mounting = rotation_about(rng.standard_normal(3), misalignment_deg)
    dip = np.radians(dip_deg)
    up_w, field_w = np.array([0.0, 0.0, 1.0]), np.array([np.cos(dip), 0.0, -np.sin(dip)])
    attitudes = [random_rotation(rng) for _ in range(poses)]  # board -> world
    hold, move = int(round(hold_s * rate)), int(round(move_s * rate))
    g, f, still = [], [], []
    for k, W in enumerate(attitudes):
        for _ in range(hold):
            g.append(W.T @ up_w)
            f.append(W.T @ field_w)
            still.append(True)
        if k + 1 == len(attitudes):
            break
        # The move to the next attitude: along the rotation between them, with a bump of acceleration.
        D = attitudes[k + 1] @ W.T
        angle = np.degrees(np.arccos(np.clip((np.trace(D) - 1) / 2, -1, 1)))
        axis = np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
        axis = axis if np.linalg.norm(axis) > 1e-9 else np.array([1.0, 0.0, 0.0])
        push = rng.standard_normal(3)
        for j in range(1, move + 1):
            s = j / (move + 1)
            Ws = rotation_about(axis, angle * s) @ W
            dyn = shake * np.sin(np.pi * s) * push / np.linalg.norm(push)
            g.append(Ws.T @ (up_w + dyn))
            f.append(Ws.T @ field_w)
            still.append(False)
    g, f = np.array(g), np.array(f)
    h_mag = f @ mounting  # rows: (R^T f)^T
    accel = g @ accel_sensor.T.T + accel_sensor.h + sigma_accel * rng.standard_normal(g.shape)
    mag = h_mag @ mag_sensor.T.T + mag_sensor.h + sigma_mag * rng.standard_normal(g.shape)
    return PairedLog(accel, mag, rate, accel_sensor, mag_sensor, mounting, float(dip_deg), np.array(still))


def polar_rotation(M: np.ndarray) -> np.ndarray:
    """U of M = U P (P symmetric positive definite): what the symmetric canonical form leaves out."""
    u, _, vt = np.linalg.svd(M)
    return u @ vt


def calibrated_mounting(log: PairedLog) -> np.ndarray:
    """The rotation between the two calibrated frames that a perfect calibration of each sensor in
    the symmetric canonical form gives: M_true = U P, calibrated = P (y - b) = U^T (true direction), so
    R_cal = U_a^T R U_m."""
    Ua = polar_rotation(log.accel_sensor.M_true)
    Um = polar_rotation(log.mag_sensor.M_true)
    return Ua.T @ log.mounting @ Um


@dataclasses.dataclass(frozen=True)
class VehicleLog:
    """A magnetometer on a vehicle that turns about the vertical, tilted a little, with the up direction
    an accelerometer reads at each reading, and its truth."""

    mag: np.ndarray        # (N, 3) raw magnetometer readings
    up: np.ndarray         # (N, 3) the accelerometer's readings (1 g up, noisy), the board's axes
    attitudes: np.ndarray  # (N, 3, 3) board -> world (x north, z up)
    sensor: Sensor
    dip_deg: float
    mounting: np.ndarray   # R: the magnetometer reads R^T of the field in the board


def symmetric_sensor(rng: np.random.Generator) -> Sensor:
    """A magnetometer as make_sensor("mag") with T symmetric: no rotation that the symmetric canonical
    form leaves out (so that a heading error is the calibration's, not the gauge's)."""
    s = make_sensor("mag", rng)
    T = (s.T + s.T.T) / 2
    return Sensor("mag", T / np.cbrt(np.linalg.det(T)), s.h)


def vehicle_attitudes(rng: np.random.Generator, n: int, tilt_deg: float, turns: float = 2.0) -> np.ndarray:
    """n attitudes (board -> world) of a vehicle turning `turns` times about the vertical at a steady
    rate with a little jitter, rolling and pitching slowly by up to tilt_deg (two sines of random
    phase and frequency)."""
    k = np.arange(n)
    psi = 2 * np.pi * turns * k / n + rng.normal(0, 0.02, n)
    phase, freq = rng.uniform(0, 2 * np.pi, 2), rng.uniform(1.5, 4.0, 2)
    roll = np.radians(tilt_deg) * np.sin(2 * np.pi * freq[0] * k / n + phase[0])
    pitch = np.radians(tilt_deg) * np.sin(2 * np.pi * freq[1] * k / n + phase[1])
    z, x, y = np.array([0.0, 0, 1]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0])
    return np.array([rotation_about(z, np.degrees(psi[i])) @ rotation_about(x, np.degrees(roll[i]))
                     @ rotation_about(y, np.degrees(pitch[i])) for i in range(n)])


def field_in_board(attitudes: np.ndarray, dip_deg: float) -> np.ndarray:
    """The field's unit direction in the board's frame at each attitude; the field dips dip_deg (x north)."""
    dip = np.radians(dip_deg)
    return np.einsum("nji,j->ni", attitudes, np.array([np.cos(dip), 0.0, -np.sin(dip)]))


def vehicle_log(rng: np.random.Generator, sensor: Sensor, n: int, tilt_deg: float, dip_deg: float = 64.0,
                sigma: float = 0.005, sigma_up: float = 0.003, turns: float = 2.0,
                misalignment_deg: float = 0.0) -> VehicleLog:
    """A yaw-only log of `sensor` (vehicle_attitudes), its readings' noise sigma (per unit field), the
    accelerometer's sigma_up (per g); the magnetometer turned misalignment_deg about a random axis from
    the accelerometer (the board's frame, whose up `up` is): it reads R^T of the field in the board."""
    att = vehicle_attitudes(rng, n, tilt_deg, turns)
    mounting = rotation_about(rng.standard_normal(3), misalignment_deg)
    mag = readings(sensor, field_in_board(att, dip_deg) @ mounting, sigma, rng)
    up = att[:, 2, :] + sigma_up * rng.standard_normal((n, 3))  # world z in the board: row 2 of W
    return VehicleLog(mag, up, att, sensor, float(dip_deg), mounting)


def heading_errors(M: np.ndarray, b: np.ndarray, sensor: Sensor, attitudes: np.ndarray, dip_deg: float,
                   mounting: np.ndarray = np.eye(3)) -> np.ndarray:
    """The tilt-compensated heading error (degrees) of the calibration (M, b) at each attitude (board ->
    world), noise-free readings of a magnetometer mounted turned by `mounting` (vehicle_log), the true
    up direction levelling it: the heading of the calibrated field's horizontal part in the world frame,
    against north."""
    raw = (field_in_board(attitudes, dip_deg) @ mounting) @ sensor.T.T + sensor.h
    m = (raw - b) @ M.T
    world = np.einsum("nij,nj->ni", attitudes, m)
    return np.degrees(np.arctan2(world[:, 1], world[:, 0]))
