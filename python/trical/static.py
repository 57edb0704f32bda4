"""Static-pose detection: the still intervals of a continuous log (the C core's src/static.c).

    import trical
    poses = trical.detect_static(acc, rate=100.0, gyro=gyr)   # acc, gyr: (N, 3) raw readings
    poses.means              # (K, 3) one averaged reading per still interval, input units
    poses.start, poses.end   # (K,) reading indices, end exclusive; poses.start_s in seconds
    cal = trical.calibrate(poses.means, sensor="accel")

The log is cut into blocks of ``window`` seconds; a block is still when the summed per-axis
variance of its accelerometer readings is at most ``accel_factor`` times that of the log's
quietest block (and, with ``gyro``, the same for the gyroscope with ``gyro_factor``). A run of
still blocks that lasts at least ``min_duration`` seconds is one pose, averaged into one
reading with its count and spread. ``motion`` measures how much the magnitude |reading| moves
inside blocks, in units of the quietest block's (1 for a log of still poses); above
``motion_threshold`` the log holds motion and should be calibrated from its still intervals.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import _trical
from .checks import as_readings

__all__ = ["StaticPoses", "detect_static"]


@dataclass
class StaticPoses:
    """The still intervals of a log, one row per interval."""

    start: np.ndarray        # (K,) index of the first reading
    end: np.ndarray          # (K,) index one past the last reading
    counts: np.ndarray       # (K,) readings averaged
    means: np.ndarray        # (K, 3) mean reading, input units
    spreads: np.ndarray      # (K, 3) per-axis standard deviation of the readings, input units
    rate: float              # readings per second (Hz)
    window: int              # readings per block
    accel_floor: float       # noise floor used: summed per-axis variance of the quietest block, (input units)^2
    gyro_floor: float        # the same for the gyroscope, (gyro units)^2; 0 without gyro
    motion: float            # RMS within-block spread of |reading| over the quietest block's (dimensionless)
    motion_threshold: float  # above it the log holds motion
    samples: int             # readings in the log

    def __len__(self) -> int:
        return int(self.counts.shape[0])

    @property
    def start_s(self) -> np.ndarray:
        """Start of each interval in seconds from the first reading."""
        return self.start / self.rate

    @property
    def end_s(self) -> np.ndarray:
        """End of each interval in seconds (the time of the reading after its last)."""
        return self.end / self.rate

    @property
    def has_motion(self) -> bool:
        """True when |reading| moves within blocks far beyond the still-window noise."""
        return self.motion > self.motion_threshold

    @property
    def still_samples(self) -> int:
        return int(self.counts.sum())

    def mask(self) -> np.ndarray:
        """(samples,) bool: True for the readings inside a still interval."""
        m = np.zeros(self.samples, dtype=bool)
        for a, b in zip(self.start.tolist(), self.end.tolist()):
            m[a:b] = True
        return m


def detect_static(readings, rate: float, gyro=None, *, window: float = 0.5,
                  min_duration: float = 1.0, accel_factor: Optional[float] = None,
                  gyro_factor: Optional[float] = None, edge_blocks: int = 0,
                  accel_floor: float = 0.0, gyro_floor: float = 0.0,
                  max_noise: Optional[float] = None) -> StaticPoses:
    """The still intervals of a continuous log of (N, 3) readings sampled at ``rate`` Hz.

    ``gyro``: the gyroscope's (N, 3) readings of the same instants (optional; a pose must then
    be still in both; a NaN or infinite gyro value makes its block moving). ``window``: block length in seconds (0.5); ``min_duration``: shortest
    pose kept, in seconds (1.0). ``accel_factor`` / ``gyro_factor``: how many times the
    quietest block's variance a still block may have (defaults from the C core: 4 and 1000).
    ``edge_blocks``: still blocks dropped at each end of a pose. ``accel_floor`` /
    ``gyro_floor``: give the noise floors ((units)^2, summed over the axes) instead of learning
    them from the log. ``max_noise``: a block whose per-axis RMS standard deviation exceeds this
    fraction of its mean magnitude is never still (default 0.1). Raises ValueError for bad
    arguments.
    """
    acc = as_readings(readings, "readings")  # shape, type and finiteness, as calibrate() checks them
    # A gyro reading that is NaN (a damaged field) makes its block moving (C: static.c).
    gyr = None if gyro is None else as_readings(gyro, "gyro", check_finite=False)
    if gyr is not None and gyr.shape[0] != acc.shape[0]:
        raise ValueError(f"gyro has {gyr.shape[0]} readings, readings {acc.shape[0]}")
    settings = static_settings(acc.shape[0], rate, window=window, min_duration=min_duration,
                               accel_factor=accel_factor, gyro_factor=gyro_factor, edge_blocks=edge_blocks,
                               accel_floor=accel_floor, gyro_floor=gyro_floor, max_noise=max_noise)
    block = settings["window"]
    try:
        intervals, report = _trical.static_detect(acc, gyr, settings)
    except _trical.Error as exc:
        raise ValueError(f"static-pose detection: {exc.args[1]} (settings {settings})") from None
    k = len(intervals)
    start = np.array([iv[0] for iv in intervals], dtype=np.int64)
    counts = np.array([iv[1] for iv in intervals], dtype=np.int64)
    means = np.array([iv[2] for iv in intervals], dtype=np.float64).reshape(k, 3)
    spreads = np.array([iv[3] for iv in intervals], dtype=np.float64).reshape(k, 3)
    return StaticPoses(start=start, end=start + counts, counts=counts, means=means, spreads=spreads,
                       rate=float(rate), window=block, accel_floor=float(report["accel_floor"]),
                       gyro_floor=float(report["gyro_floor"]), motion=float(report["motion"]),
                       motion_threshold=float(settings["motion_threshold"]), samples=int(acc.shape[0]))


def static_settings(n: int, rate: float, *, window: float = 0.5, min_duration: float = 1.0,
                    accel_factor: Optional[float] = None, gyro_factor: Optional[float] = None,
                    edge_blocks: int = 0, accel_floor: float = 0.0, gyro_floor: float = 0.0,
                    max_noise: Optional[float] = None) -> dict:
    """The C detector's settings (``_trical.static_default_settings`` with the changes) for a log
    of ``n`` readings at ``rate`` Hz, the arguments in seconds as :func:`detect_static` takes them.
    Raises ValueError for bad arguments."""
    for name, value in (("rate", rate), ("window", window), ("min_duration", min_duration)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{name} must be a number, got {value!r}")
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be a positive number of readings per second (Hz), got {rate!r}")
    if not (np.isfinite(window) and window > 0 and np.isfinite(min_duration) and min_duration >= 0):
        raise ValueError("window must be > 0 and min_duration >= 0 (seconds)")
    # In readings, at most one more than the log holds: a block (or a pose) longer than the log
    # never fills, however long (window * rate may be 1e300, or overflow to inf).
    longest = n + 1
    block = max(2, int(round(min(window * rate, longest))))
    settings = _trical.static_default_settings(block)
    settings["min_samples"] = max(1, int(round(min(min_duration * rate, longest))))
    settings["edge_blocks"] = int(edge_blocks)
    settings["accel_floor"] = float(accel_floor)
    settings["gyro_floor"] = float(gyro_floor)
    if accel_factor is not None:
        settings["accel_factor"] = float(accel_factor)
    if gyro_factor is not None:
        settings["gyro_factor"] = float(gyro_factor)
    if max_noise is not None:
        settings["max_noise"] = float(max_noise)
    return settings
