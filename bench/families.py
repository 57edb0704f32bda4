"""Seeded families of synthetic logs with a known truth, for judging the verdict (issue 18).

Every log is time-ordered: the sensor follows a continuous rotation (a random walk on the rotation
group at about 90 degrees a second, sampled at RATE_HZ), as a hand turning a board does, so that a
part of the log covers part of the sphere. A family's make(rng) returns a Log: the readings, the
sensor states it holds (one for a clean log; two for a step or two boards; several along a drift),
and the readings of its clean counterpart (the same directions and noise, one state), whose
calibration gives the noise-limited error the corrupted log is compared with.

The true error of a calibration (M, b) on a state (T, h) is the RMS over the sphere of the vector
error of the calibrated output, both calibrations in the symmetric gauge:

    e = sqrt(||M T - Q||_F^2 / 3 + |M (h - b)|^2),   Q = polar(M_true T) (a rotation)

(field units); a log of several states takes the worst. A false good is `good` with a true error
above twice the noise-limited error and above 1 % of the field (the issue's definition).
"""
from __future__ import annotations

import dataclasses
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from synthetic import directions  # bench/synthetic.py

RATE_HZ = 50.0
G_TILT_FIELD = np.array([0.0, 0.0, 1.0])


@dataclasses.dataclass
class State:
    T: np.ndarray  # 3x3, raw units per unit field
    h: np.ndarray  # 3, raw units
    # a nonlinear sensor: raw = f(T n) + h (None: linear); the true error is then over its outputs
    f: Optional[Callable[[np.ndarray], np.ndarray]] = None


@dataclasses.dataclass
class Log:
    kind: str                    # "accel" or "mag"
    y: np.ndarray                # (N, 3) raw readings, time order
    states: List[State]          # the sensor states the readings come from (truth)
    clean: Optional[np.ndarray]  # the clean counterpart (one state: states[0]), or None
    corrupt: bool                # True: the log is not one clean sensor state
    calibrate: dict = dataclasses.field(default_factory=dict)  # extra trical.calibrate() arguments
    field: float = 1.0           # raw units per unit field (true errors are in field units)
    clean_state: int = 0         # the state of the clean counterpart
    same_as_clean: bool = False  # the verdict should be the clean counterpart's (repeats: the same information)


def polar(a: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(a)
    return u @ vt


def sym_polar_factor(a: np.ndarray) -> np.ndarray:
    """P = sqrt(a^T a): the symmetric positive definite factor of a = R P."""
    u, s, vt = np.linalg.svd(a)
    return vt.T @ np.diag(s) @ vt


_SPHERE = None


def true_error(M: np.ndarray, b: np.ndarray, state: State) -> float:
    """RMS over the sphere of |M (T n + h - b) - Q n| (field units), Q the rotation that the true
    symmetric calibration gives: e = sqrt(||M T - Q||_F^2 / 3 + |M (h - b)|^2); for a nonlinear
    sensor the same over its outputs f(T n) + h, on 4000 fixed directions."""
    global _SPHERE
    M_true = sym_polar_factor(np.linalg.inv(state.T))
    Q = M_true @ state.T
    if state.f is None:
        E = M @ state.T - Q
        return float(np.sqrt(np.sum(E * E) / 3 + np.sum((M @ (state.h - b)) ** 2)))
    if _SPHERE is None:
        _SPHERE = directions(np.random.default_rng(12345), 4000)
    out = (state.f(_SPHERE @ state.T.T) + state.h - b) @ M.T
    return float(np.sqrt(np.mean(np.sum((out - _SPHERE @ Q.T) ** 2, axis=1))))


def worst_error(M, b, states: Sequence[State]) -> float:
    return max(true_error(M, b, s) for s in states)


# ------------------------------------------------------------------------- sensors


def random_rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def mag_sensor(rng, soft=(0.8, 1.25), hard=2.0) -> State:
    R = random_rotation(rng)
    T = R @ np.diag(rng.uniform(*soft, 3)) @ R.T + rng.uniform(-0.03, 0.03, (3, 3))
    T = T / np.cbrt(np.linalg.det(T))
    return State(T, rng.uniform(-hard, hard, 3))


def accel_sensor(rng, gains=(0.95, 1.05)) -> State:
    T = np.diag(rng.uniform(*gains, 3)) + rng.uniform(-0.01, 0.01, (3, 3))
    return State(T, rng.uniform(-0.05, 0.05, 3))


def scaled(state: State, field: float) -> State:
    return State(state.T * field, state.h * field)


def unscaled(state: State, field: float) -> State:
    """The state in units of the field (true errors are in field units)."""
    f = None if state.f is None else (lambda x, g=state.f: g(x * field) / field)
    return State(state.T / field, state.h / field, f)


# ---------------------------------------------------------------------- rotations


def _expm_so3(w: np.ndarray) -> np.ndarray:
    a = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if a < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + np.sin(a) / a * K + (1 - np.cos(a)) / a ** 2 * K @ K


def rotation_path(rng, n: int, speed_dps: float = 120.0, smooth_s: float = 0.5) -> np.ndarray:
    """n orientations (body to world) of a hand turning a board: the angular velocity a smooth random
    process (white noise through two first-order lags of time constant smooth_s, so that the angular
    acceleration is finite), scaled to an RMS speed of speed_dps."""
    dt = 1 / RATE_HZ
    a = np.exp(-dt / smooth_s)
    x = np.zeros(3)
    w = np.empty((n, 3))
    w[0] = 0
    white = rng.standard_normal((n, 3))
    v = np.zeros(3)
    for k in range(n):
        x = a * x + (1 - a) * white[k]
        v = a * v + (1 - a) * x
        w[k] = v
    w *= np.radians(speed_dps) / np.sqrt(np.mean(np.sum(w * w, axis=1)))
    R = random_rotation(rng)
    out = np.empty((n, 3, 3))
    for k in range(n):
        out[k] = R
        R = R @ _expm_so3(w[k] * dt)
    return out


def body_directions(path: np.ndarray, world: np.ndarray = G_TILT_FIELD) -> np.ndarray:
    """The world vector's direction in the body frame along the path: R_k^T world."""
    return np.einsum("kji,j->ki", path, world / np.linalg.norm(world))


def noise(rng, n: int, sigma: float, rho: float = 0.0) -> np.ndarray:
    """(n, 3) noise of standard deviation sigma per axis, AR(1) with lag-1 correlation rho."""
    e = sigma * rng.standard_normal((n, 3))
    if rho == 0:
        return e
    out = np.empty_like(e)
    out[0] = e[0]
    c = np.sqrt(1 - rho * rho)
    for k in range(1, n):
        out[k] = rho * out[k - 1] + c * e[k]
    return out


def readings(state: State, u: np.ndarray, e: np.ndarray) -> np.ndarray:
    return u @ state.T.T + state.h + e


# ------------------------------------------------------------------------ families


def _field(kind):
    return 1000.0 if kind == "mag" else 16384.0


def clean(kind: str, n: int = 2000, sigma: float = 0.005, rho: float = 0.0, sensor=None) -> Callable:
    def make(rng):
        f = _field(kind)
        s = scaled((sensor or (mag_sensor if kind == "mag" else accel_sensor))(rng), f)
        u = body_directions(rotation_path(rng, n))
        y = readings(s, u, noise(rng, n, sigma * f, rho))
        return Log(kind, y, [s], y, False, field=f)
    return make


def hard_iron_step(size: Tuple[float, float], n: int = 2000, sigma: float = 0.005) -> Callable:
    """A hard-iron step (a motor switched on) at a random time in the middle 60 % of the log."""
    def make(rng):
        f = _field("mag")
        s = scaled(mag_sensor(rng), f)
        u = body_directions(rotation_path(rng, n))
        e = noise(rng, n, sigma * f)
        d = rng.standard_normal(3)
        s2 = State(s.T, s.h + f * rng.uniform(*size) * d / np.linalg.norm(d))
        k = int(n * rng.uniform(0.2, 0.8))
        y = np.vstack([readings(s, u[:k], e[:k]), readings(s2, u[k:], e[k:])])
        return Log("mag", y, [s, s2], readings(s, u, e), True, field=f)
    return make


def offset_drift(kind: str, size: Tuple[float, float], n: int = 2000, sigma: float = 0.005) -> Callable:
    """The offset drifts linearly by size (fraction of the field) over the log (temperature)."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        u = body_directions(rotation_path(rng, n))
        e = noise(rng, n, sigma * f)
        d = rng.standard_normal(3)
        d = f * rng.uniform(*size) * d / np.linalg.norm(d)
        t = np.linspace(-0.5, 0.5, n)[:, None]
        y = readings(s, u, e) + t * d
        states = [State(s.T, s.h + a * d) for a in (-0.5, 0.0, 0.5)]
        return Log(kind, y, states, readings(states[1], u, e), True, field=f, clean_state=1)
    return make


def two_boards(kind: str, n: int = 2000, sigma: float = 0.005) -> Callable:
    """Two boards of the same design in one file (their logs concatenated): the second's gains and
    cross-coupling differ by a few percent, its offset by 10-50 % of the field (magnetometer: the
    hard iron of its own board) or 2-10 % (accelerometer)."""
    def make(rng):
        f = _field(kind)
        s1 = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        T2 = s1.T @ (np.eye(3) + rng.uniform(-0.03, 0.03, (3, 3)))
        d = rng.standard_normal(3)
        d *= rng.uniform(*((0.1, 0.5) if kind == "mag" else (0.02, 0.1))) / np.linalg.norm(d)
        s2 = State(T2, s1.h + f * d)
        u = body_directions(rotation_path(rng, n))
        e = noise(rng, n, sigma * f)
        k = n // 2
        y = np.vstack([readings(s1, u[:k], e[:k]), readings(s2, u[k:], e[k:])])
        return Log(kind, y, [s1, s2], readings(s1, u, e), True, field=f)
    return make


def gain_step(kind: str, size: Tuple[float, float], n: int = 2000, sigma: float = 0.005) -> Callable:
    """Per-axis gains change by size (a range switched, a supply dropped) at a random time."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        u = body_directions(rotation_path(rng, n))
        e = noise(rng, n, sigma * f)
        g = 1 + rng.choice([-1, 1], 3) * rng.uniform(*size, 3)
        s2 = State(np.diag(g) @ s.T, s.h)
        k = int(n * rng.uniform(0.2, 0.8))
        y = np.vstack([readings(s, u[:k], e[:k]), readings(s2, u[k:], e[k:])])
        return Log(kind, y, [s, s2], readings(s, u, e), True, field=f)
    return make


def local_distortion(size: Tuple[float, float], n: int = 2000, sigma: float = 0.005) -> Callable:
    """A ferrous object near the sensor for 15-40 % of the log: extra soft and hard iron."""
    def make(rng):
        f = _field("mag")
        s = scaled(mag_sensor(rng), f)
        u = body_directions(rotation_path(rng, n))
        e = noise(rng, n, sigma * f)
        a = rng.uniform(*size)
        d = rng.standard_normal(3)
        D = np.eye(3) + a * rng.uniform(-1, 1, (3, 3))
        s2 = State(D @ s.T, s.h + f * a * d / np.linalg.norm(d))
        k0 = int(n * rng.uniform(0.1, 0.5))
        k1 = k0 + int(n * rng.uniform(0.15, 0.4))
        y = readings(s, u, e)
        y[k0:k1] = readings(s2, u[k0:k1], e[k0:k1])
        return Log("mag", y, [s, s2], readings(s, u, e), True, field=f)
    return make


def analog_rail(kind: str, at: Tuple[float, float], n: int = 2000, sigma: float = 0.005) -> Callable:
    """An axis saturates (an analog stage at its rail) at a fraction `at` of its extent, with the
    ADC's noise after the rail: no readings exactly at one value."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        u = body_directions(rotation_path(rng, n))
        x = u @ s.T.T + s.h
        i = rng.integers(3)
        side = rng.choice([-1, 1])
        extent = np.linalg.norm(s.T[i])
        rail = s.h[i] + side * rng.uniform(*at) * extent
        x[:, i] = np.minimum(x[:, i], rail) if side > 0 else np.maximum(x[:, i], rail)
        e = noise(rng, n, sigma * f)
        return Log(kind, x + e, [s], readings(s, u, e), True, field=f)
    return make


def compression(kind: str, amount: Tuple[float, float], n: int = 2000, sigma: float = 0.005) -> Callable:
    """A compressing amplifier: each axis' signal about its offset goes through c tanh(x / c), the
    gain at the extent reduced by `amount`."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        u = body_directions(rotation_path(rng, n))
        a = rng.uniform(*amount)
        # tanh'(1 / c') = 1 - a at the extent: c' from 1 - tanh^2(1 / c') = 1 - a
        cprime = 1 / np.arctanh(np.sqrt(a))
        ext = np.linalg.norm(s.T, axis=1)

        def amplifier(x, c=cprime * ext):
            return c * np.tanh(x / c)

        e = noise(rng, n, sigma * f)
        s_nl = State(s.T, s.h, amplifier)
        return Log(kind, amplifier(u @ s.T.T) + s.h + e, [s_nl], readings(s, u, e), True, field=f)
    return make


def hand_held(accel_g: Tuple[float, float], lever_m: Tuple[float, float] = (0.0, 0.0), n: int = 3000,
              sigma: float = 0.003) -> Callable:
    """An accelerometer held in the hand while turned: the specific force R^T (g + a) with a the
    hand's acceleration (a smooth random process of RMS accel_g) and the lever arm's (the sensor
    lever_m from the centre of rotation: alpha x r + w x (w x r))."""
    def make(rng):
        f = _field("accel")
        s = scaled(accel_sensor(rng), f)
        path = rotation_path(rng, n)
        dt = 1 / RATE_HZ
        g = np.array([0.0, 0.0, 1.0])
        amp = rng.uniform(*accel_g)
        a = np.zeros((n, 3))
        if amp > 0:
            # smooth (0.3 s) random acceleration, RMS amp
            c = np.exp(-dt / 0.3)
            v = rng.standard_normal(3)
            for k in range(n):
                v = c * v + np.sqrt(1 - c * c) * rng.standard_normal(3)
                a[k] = amp * v / np.sqrt(3)
        lever = rng.uniform(*lever_m)
        if lever > 0:
            r_body = lever * rng.standard_normal(3)
            r_body /= np.linalg.norm(r_body) / lever
            p = np.einsum("kij,j->ki", path, r_body)  # world position of the sensor
            acc = np.gradient(np.gradient(p, dt, axis=0), dt, axis=0) / 9.80665
            a += acc
        u_true = body_directions(path)
        force = np.einsum("kji,kj->ki", path, g + a)  # R^T (g + a), in g
        e = noise(rng, n, sigma * f)
        y = force @ s.T.T + s.h + e
        return Log("accel", y, [s], readings(s, u_true, e), True, field=f)
    return make


def strong_soft_iron(cond: Tuple[float, float], n: int = 2000, sigma: float = 0.005) -> Callable:
    """A clean full sphere with soft iron of condition number cond (an elongated ellipsoid)."""
    def make(rng):
        f = _field("mag")
        R = random_rotation(rng)
        c = rng.uniform(*cond)
        T = R @ np.diag([1.0, rng.uniform(1, c), c]) @ R.T
        T /= np.cbrt(np.linalg.det(T))
        s = scaled(State(T, rng.uniform(-2, 2, 3)), f)
        u = body_directions(rotation_path(rng, n))
        y = readings(s, u, noise(rng, n, sigma * f))
        return Log("mag", y, [s], y, False, field=f)
    return make


def unequal_gains(ratio: Tuple[float, float], n: int = 2000, sigma: float = 0.003) -> Callable:
    """A clean accelerometer whose axes' gains are ratio apart (axes on different ranges)."""
    def make(rng):
        f = _field("accel")
        r = rng.uniform(*ratio)
        g = rng.permutation([1.0, rng.uniform(1, r), r])
        s = scaled(State(np.diag(g) + rng.uniform(-0.01, 0.01, (3, 3)), rng.uniform(-0.05, 0.05, 3)), f)
        u = body_directions(rotation_path(rng, n))
        y = readings(s, u, noise(rng, n, sigma * f))
        return Log("accel", y, [s], y, False, field=f)
    return make


def mostly_still(kind: str, turning: float = 0.03, n: int = 20000, sigma: float = 0.005) -> Callable:
    """A log that turns through the sphere for `turning` of its readings, then rests on a desk."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        k = int(turning * n)
        path = rotation_path(rng, k, speed_dps=180.0)
        u = body_directions(path)
        u = np.vstack([u, np.repeat(u[-1:], n - k, axis=0)])
        y = readings(s, u, noise(rng, n, sigma * f))
        return Log(kind, y, [s], y, False, field=f)
    return make


def few_readings(kind: str, n: int, sigma: float = 0.005) -> Callable:
    """A clean log of only n readings in directions spread at random over the sphere (a slow
    logger, or a log thinned out): the full model's 9 parameters from a few dozen readings."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        u = rng.normal(size=(n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        y = readings(s, u, noise(rng, n, sigma * f))
        return Log(kind, y, [s], y, False, field=f)
    return make


def coarse(kind: str, counts: Tuple[float, float], n: int = 2000, sigma: float = 0.002) -> Callable:
    """A clean log quantised to `counts` per unit field (rounded to integers)."""
    def make(rng):
        f = rng.uniform(*counts)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        u = body_directions(rotation_path(rng, n))
        y = np.round(readings(s, u, noise(rng, n, sigma * f)))
        return Log(kind, y, [s], y, False, field=f)
    return make


def repeats(kind: str, times: Tuple[int, int], cap_deg: float = 180.0, n: int = 600, sigma: float = 0.005) -> Callable:
    """A logger faster than its sensor: every reading repeated exactly `times` times in a row. With
    cap_deg < 180, the directions stay within that cap (a log the verdict should doubt)."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        path = rotation_path(rng, 8 * n)
        u = body_directions(path)
        if cap_deg < 180:
            u = u[u @ u[0] >= np.cos(np.radians(cap_deg))]
        u = u[::max(1, len(u) // n)][:n]  # spread over the path
        y = readings(s, u, noise(rng, len(u), sigma * f))
        r = int(rng.integers(times[0], times[1] + 1))
        return Log(kind, np.repeat(y, r, axis=0), [s], y, False, field=f, same_as_clean=True)
    return make


def spikes(kind: str, fraction: float, n: int = 2000, sigma: float = 0.005) -> Callable:
    """A clean log with `fraction` of its readings spiked by half the field (a bumped or disturbed
    reading): a robust fit supports it."""
    def make(rng):
        f = _field(kind)
        s = scaled((mag_sensor if kind == "mag" else accel_sensor)(rng), f)
        u = body_directions(rotation_path(rng, n))
        e = noise(rng, n, sigma * f)
        y = readings(s, u, e)
        idx = rng.choice(n, int(fraction * n), replace=False)
        y[idx] += 0.5 * f * rng.standard_normal((len(idx), 3))
        return Log(kind, y, [s], readings(s, u, e), False, field=f)
    return make


def six_pose_means(per_pose: int = 1, sigma: float = 0.0005) -> Callable:
    """The classic six-position accelerometer calibration: the six faces' means (or per_pose
    readings of each), no time order; the diagonal model is exactly determined by six."""
    def make(rng):
        f = _field("accel")
        s = scaled(accel_sensor(rng), f)
        u = []
        for axis in range(3):
            for sign in (1, -1):
                v = np.zeros(3)
                v[axis] = sign
                v = v + np.radians(2.0) * rng.standard_normal(3)
                u += [v / np.linalg.norm(v)] * per_pose
        u = np.array(u)
        y = readings(s, u, noise(rng, len(u), sigma * f))
        return Log("accel", y, [s], y, False, calibrate={"model": "diagonal"}, field=f)
    return make


#: name, make, seeds (the issue's kinds; corrupt families first)
FAMILIES = [
    ("mag hard-iron step 4-30 %", hard_iron_step((0.04, 0.30))),
    ("mag offset drift 3-20 %", offset_drift("mag", (0.03, 0.20))),
    ("accel offset drift 3-20 %", offset_drift("accel", (0.03, 0.20))),
    ("mag two boards", two_boards("mag")),
    ("accel two boards", two_boards("accel")),
    ("mag gain step 2-10 %", gain_step("mag", (0.02, 0.10))),
    ("accel gain step 2-10 %", gain_step("accel", (0.02, 0.10))),
    ("mag local distortion 5-20 %", local_distortion((0.05, 0.20))),
    ("mag analog rail at 75-95 %", analog_rail("mag", (0.75, 0.95))),
    ("accel analog rail at 75-95 %", analog_rail("accel", (0.75, 0.95))),
    ("mag compression 10-30 %", compression("mag", (0.10, 0.30))),
    ("accel compression 10-30 %", compression("accel", (0.10, 0.30))),
    ("accel hand-held 0.05-0.2 g", hand_held((0.05, 0.2))),
    ("accel lever arm 5-25 cm", hand_held((0.0, 0.0), (0.05, 0.25))),
    ("mag repeats x2-5 on a 60 deg cap", repeats("mag", (2, 5), cap_deg=60.0)),
    ("mag clean", clean("mag")),
    ("accel clean", clean("accel")),
    ("mag clean, AR(1) noise 0.6", clean("mag", rho=0.6)),
    ("mag strong soft iron, cond 6-20", strong_soft_iron((6.0, 20.0))),
    ("accel unequal gains 4-8x", unequal_gains((4.0, 8.0))),
    ("mag mostly still (3 % turning)", mostly_still("mag")),
    ("accel mostly still (3 % turning)", mostly_still("accel")),
    ("mag few readings (30)", few_readings("mag", 30)),
    ("accel few readings (30)", few_readings("accel", 30)),
    ("mag few readings (60)", few_readings("mag", 60)),
    ("mag coarse 4-30 counts", coarse("mag", (4.0, 30.0))),
    ("accel coarse 4-30 counts", coarse("accel", (4.0, 30.0))),
    ("mag repeats x2-5", repeats("mag", (2, 5))),
    ("mag 2 % spikes", spikes("mag", 0.02)),
    ("accel 2 % spikes", spikes("accel", 0.02)),
    ("accel six pose means", six_pose_means()),
]
