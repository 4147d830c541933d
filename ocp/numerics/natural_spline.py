"""The natural cubic interpolating spline of many columns at once.

OpenSim fits force data with a GCVSpline of zero error variance, which is
the natural cubic interpolating spline (zero second derivative at both
ends).  Its second derivatives at the knots solve one tridiagonal system,
diagonally dominant, so the Thomas algorithm needs no pivoting; the
elimination factors depend on the times only and are shared by every
column.  Its own code rather than SciPy's CubicSpline because importing
scipy.interpolate costs a quarter of a second of every run's start-up, and
force data are the one use of it on a conversion's path.
"""
from __future__ import annotations

import numpy as np


class NaturalSpline:
    """``NaturalSpline(t, Y)(x)``: Y (n × c) interpolated at x (m,) → (m × c).

    ``t`` strictly increasing, n ≥ 2 (with 2 rows the spline is the line);
    x outside [t₀, tₙ₋₁] continues the end cubics."""

    def __init__(self, t, Y):
        self.t = np.asarray(t, float)
        self.Y = np.asarray(Y, float)
        if self.Y.ndim == 1:
            self.Y = self.Y[:, None]
        if self.t.ndim != 1 or self.t.size < 2 or self.t.size != self.Y.shape[0]:
            raise ValueError("a natural spline needs n ≥ 2 times and as many rows")
        h = np.diff(self.t)
        if np.any(h <= 0):
            raise ValueError("the times must increase strictly")
        self.h = h
        self.M = self._second_derivatives(h, self.Y)

    @staticmethod
    def _second_derivatives(h: np.ndarray, Y: np.ndarray) -> np.ndarray:
        n = Y.shape[0]
        M = np.zeros_like(Y)
        if n < 3:
            return M
        slope = np.diff(Y, axis=0) / h[:, None]
        rhs = 6.0 * (slope[1:] - slope[:-1])                 # rows 1 … n−2
        sub, diag, sup = h[:-1], 2.0 * (h[:-1] + h[1:]), h[1:]
        m = n - 2
        cp = np.empty(m)
        dp = np.empty_like(rhs)
        cp[0] = sup[0] / diag[0]
        dp[0] = rhs[0] / diag[0]
        for i in range(1, m):
            w = diag[i] - sub[i] * cp[i - 1]
            cp[i] = sup[i] / w
            dp[i] = (rhs[i] - sub[i] * dp[i - 1]) / w
        inner = M[1:-1]
        inner[-1] = dp[-1]
        for i in range(m - 2, -1, -1):
            inner[i] = dp[i] - cp[i] * inner[i + 1]
        return M

    def __call__(self, x) -> np.ndarray:
        x = np.atleast_1d(np.asarray(x, float))
        t, h, Y, M = self.t, self.h, self.Y, self.M
        i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, t.size - 2)
        hi = h[i][:, None]
        a = (t[i + 1][:, None] - x[:, None])                  # distance to the right knot
        b = (x[:, None] - t[i][:, None])                      # distance to the left knot
        return ((M[i] * a ** 3 + M[i + 1] * b ** 3) / (6.0 * hi)
                + (Y[i] / hi - M[i] * hi / 6.0) * a + (Y[i + 1] / hi - M[i + 1] * hi / 6.0) * b)
