"""Shared helpers of the Python tests: synthetic readings with known truth.

Helpers (plain functions, import them with ``from conftest import ...``) come first; other
test files may append fixtures below. bench/ is put on the import path here: its synthetic.py
holds the one generator of directions (``from synthetic import directions``) and the sensors
the benchmarks and the tests share.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from synthetic import directions  # noqa: E402


def synthetic(n=300, sensor="mag", sigma=0.0, seed=0, cap_deg=180.0):
    """Readings y = T n + h + sigma * field * e with a fixed seed, and the truth.

    T is symmetric positive definite, so the symmetric canonical M is exactly T^-1.
    Returns (samples, M_true, b_true); the field is 48 (uT) for "mag", 16384 (counts) for "accel".
    """
    rng = np.random.default_rng(seed)
    if sensor == "mag":
        field = 48.0
        A = np.array([[1.15, 0.06, -0.04], [0.06, 0.92, 0.05], [-0.04, 0.05, 1.05]])
        h = np.array([12.5, -31.0, 7.25])
    else:
        field = 16384.0
        A = np.array([[1.02, 0.01, -0.005], [0.01, 0.98, 0.012], [-0.005, 0.012, 1.01]])
        h = np.array([150.0, -220.0, 310.0])
    T = field * A
    d = directions(rng, n, cap_deg)
    y = d @ T.T + h + sigma * field * rng.normal(size=(n, 3))
    return y, np.linalg.inv(T), h


def upper_factor(M):
    """The upper-triangular R (positive diagonal) with M = Q R, Q a rotation: the
    "upper_triangular" canonical form of M."""
    Q, R = np.linalg.qr(M)
    return np.diag(np.sign(np.diag(R))) @ R


@pytest.fixture
def mag_data():
    """Noisy magnetometer readings (noise 0.5% of the field), 400 readings, full sphere."""
    return synthetic(n=400, sensor="mag", sigma=0.005, seed=11)


# ---- the command line and the real data files (test_cli*.py, test_report.py) ----------

import os as _os
import subprocess as _subprocess
import sys as _sys
from pathlib import Path as _Path

#: the repository root
REPO = _Path(__file__).resolve().parents[2]
#: ../shared/data beside the repository: the real recordings (absent outside the workplace)
SHARED_DATA = REPO.parent / "shared" / "data"
#: the recordings bundled with the repository
EXAMPLES_DATA = REPO / "examples" / "data"


def run_trical(*args, stdin=None, cwd=None, timeout=300):
    """Run ``python -m trical ARGS`` in a subprocess; returns the CompletedProcess (text)."""
    env = dict(_os.environ)
    env.pop("TRICAL_DEBUG", None)
    env["MPLBACKEND"] = "Agg"
    return _subprocess.run([_sys.executable, "-m", "trical", *map(str, args)], input=stdin,
                           capture_output=True, text=True, cwd=cwd, timeout=timeout, env=env)


@pytest.fixture
def shared_data():
    """The folder ../shared/data, or a skip saying it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"needs the real sensor recordings of ../shared/data (imucal, MPU-6050, "
                    f"QMC5883L, ckexplorer logs), which CI places beside the repository; "
                    f"{SHARED_DATA} is absent here")
    return SHARED_DATA
