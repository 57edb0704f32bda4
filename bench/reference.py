"""Independent reference: scipy.optimize.least_squares on the same cost as `gn`.

    min over symmetric H (6) and v (3) of  sum_k (|H z_k - v| - 1)^2

on data scaled here with numpy (rough offset from a linear sphere fit for the
magnetometer, none for the accelerometer), started from H = I, v = 0. Written
against numpy/scipy only: it shares no code with trical.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

_SYM = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]


def _unpack(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    H = np.empty((3, 3))
    for value, (i, j) in zip(q[:6], _SYM):
        H[i, j] = H[j, i] = value
    return H, q[6:]


def _scaling(y: np.ndarray, sensor: str) -> tuple[np.ndarray, float]:
    if sensor == "accel":
        return np.zeros(3), float(np.sqrt(np.mean(np.sum(y * y, axis=1))))
    A = np.column_stack([2 * y, np.ones(len(y))])
    sol, *_ = np.linalg.lstsq(A, np.sum(y * y, axis=1), rcond=None)
    c = sol[:3]
    return c, float(np.sqrt(sol[3] + c @ c))


def reference_fit(y: np.ndarray, sensor: str, analytic_jacobian: bool = True) -> dict:
    """Returns {"matrix", "offset", "iterations"} with calibrated = matrix @ (y - offset), and
    the solution on the scaled data: "q" (H11 H22 H33 H12 H13 H23 v1 v2 v3), "jacobian" there,
    "cost" (the sum of squared residuals), "center" and "scale" (z = (y - center) / scale).

    analytic_jacobian=False is scipy as most people call it: least_squares' default
    trust-region method with a finite-difference Jacobian.
    """
    c, s = _scaling(y, sensor)
    z = (y - c) / s

    def residuals(q):
        H, v = _unpack(q)
        return np.linalg.norm(z @ H - v, axis=1) - 1  # H symmetric: z @ H == (H z^T)^T

    def jacobian(q):
        H, v = _unpack(q)
        w = z @ H - v
        u = w / np.linalg.norm(w, axis=1, keepdims=True)
        cols = [u[:, i] * z[:, j] + (u[:, j] * z[:, i] if i != j else 0) for i, j in _SYM]
        return np.column_stack(cols + [-u[:, 0], -u[:, 1], -u[:, 2]])

    q0 = np.array([1, 1, 1, 0, 0, 0, 0, 0, 0], dtype=float)
    if analytic_jacobian:
        sol = least_squares(residuals, q0, jac=jacobian, method="lm", xtol=1e-12, ftol=1e-12, gtol=1e-12)
    else:
        sol = least_squares(residuals, q0, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    H, v = _unpack(sol.x)
    return {"matrix": H / s, "offset": c + s * np.linalg.solve(H, v), "iterations": int(sol.nfev),
            "q": sol.x, "jacobian": sol.jac, "cost": 2 * float(sol.cost), "center": c, "scale": s}
