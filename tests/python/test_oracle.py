"""The C core's closed-form pieces against numpy, for every length of the last block.

The passes over the readings run in blocks of _trical.LANES readings; N from 10 to 10 + 4 LANES
covers every tail length several times. numpy (lstsq, eigh) is the oracle: it shares no code with
trical, and only the formulas of the documentation are written again here.
"""
import numpy as np
import pytest

import trical
from trical import _trical
from conftest import synthetic

SIZES = range(10, 10 + 4 * _trical.LANES + 1)


def sphere_fit(y):
    """Least-squares sphere |y - c|^2 = r^2, linear in (c, r^2 - |c|^2)."""
    A = np.column_stack([2 * y, np.ones(len(y))])
    sol, *_ = np.linalg.lstsq(A, np.sum(y * y, axis=1), rcond=None)
    c = sol[:3]
    return c, float(np.sqrt(sol[3] + c @ c))


def ellipsoid_fit(y, c, s):
    """The 9-parameter algebraic fit on z = (y - c) / s, as calibrated = M (y - b)."""
    z = (y - c) / s
    x, w, v = z.T
    D = np.column_stack([x * x, w * w, v * v, 2 * x * w, 2 * x * v, 2 * w * v, 2 * x, 2 * w, 2 * v])
    q, *_ = np.linalg.lstsq(D, np.ones(len(z)), rcond=None)
    A = np.array([[q[0], q[3], q[4]], [q[3], q[1], q[5]], [q[4], q[5], q[2]]])
    o = -np.linalg.solve(A, q[6:])
    evals, V = np.linalg.eigh(A / (1 + o @ A @ o))
    H = V @ np.diag(np.sqrt(evals)) @ V.T
    return H / s, c + s * o


BAND_CELLS = (1, 6, 12, 16, 18, 18, 16, 12, 6, 1)  # DESIGN: 106 equal-area cells in 10 bands of z


def cell_centre(cell):
    """The centre of a cell of the equal-area partition, from its definition (src/coverage.c's
    comment): bands of equal height in z, cells of equal longitude width from +x toward +y."""
    edges = 1 - 2 * np.concatenate([[0], np.cumsum(BAND_CELLS)]) / sum(BAND_CELLS)
    first = np.concatenate([[0], np.cumsum(BAND_CELLS)])
    band = int(np.searchsorted(first, cell, side="right") - 1)
    if BAND_CELLS[band] == 1:  # a polar cap: its centre is the pole
        return np.array([0.0, 0.0, 1.0 if band == 0 else -1.0])
    z = (edges[band] + edges[band + 1]) / 2
    phi = 2 * np.pi * (cell - first[band] + 0.5) / BAND_CELLS[band]
    return np.array([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z])


def noisy(n, seed, sensor):
    return synthetic(n=n, sensor=sensor, sigma=0.01, seed=seed)[0]


@pytest.mark.parametrize("sensor", ["mag", "accel"])
def test_scaling_and_metrics(sensor):
    for n in SIZES:
        y = noisy(n, n, sensor)
        cal = trical.calibrate(y, sensor=sensor, method="ellipsoid", model="full", force=True)
        c, s = sphere_fit(y)  # every sensor: the centre of the sphere fit (translation invariance)
        np.testing.assert_allclose(cal.center, c, rtol=0, atol=1e-10 * s, err_msg=f"N {n}")
        assert cal.scale == pytest.approx(s, rel=1e-12), n
        r = np.linalg.norm(y, axis=1)
        assert cal.metrics["magnitude_rms_before"] == pytest.approx(np.sqrt(np.mean((r / r.mean() - 1) ** 2)),
                                                                    rel=1e-10), n
        out = cal.apply(y)
        norms = np.linalg.norm(out, axis=1)
        assert cal.metrics["magnitude_rms_after"] == pytest.approx(np.sqrt(np.mean((norms - 1) ** 2)), rel=1e-10), n
        # one-sidedness weighs places: the mean of the hit cells' centres (the band's middle z, the
        # cell's middle longitude; the core keeps them in Q15, within 2e-5)
        cells = np.unique(np.frombuffer(_trical.coverage_cells(np.ascontiguousarray(out / norms[:, None])),
                                        dtype=np.uint8))
        spread = 1 - np.linalg.norm(np.mean([cell_centre(c) for c in cells], axis=0))
        assert cal.metrics["direction_spread"] == pytest.approx(spread, abs=1e-4), n


def test_ellipsoid_fit():
    """The ellipsoid method is the algebraic fit on the sphere-fit scaling; the normal equations
    square the condition number of the design matrix (~10-100 here), so 1e-9 relative."""
    for n in SIZES:
        y = noisy(n, 100 + n, "mag")
        c, s = sphere_fit(y)
        M, b = ellipsoid_fit(y, c, s)
        cal = trical.calibrate(y, sensor="mag", method="ellipsoid", model="full", force=True)
        np.testing.assert_allclose(cal.matrix, M, rtol=0, atol=1e-9 * np.abs(M).max(), err_msg=f"N {n}")
        np.testing.assert_allclose(cal.offset, b, rtol=0, atol=1e-9 * s, err_msg=f"N {n}")
