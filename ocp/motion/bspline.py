"""Cubic B-spline trajectories: the paper's representation of every coordinate.

A trajectory lives on normalised time ``s = (t − t0) / T`` in [0, 1] with a
clamped, uniform knot vector, so the curve starts at the first coefficient and
ends at the last, and (convex-hull property) stays between the smallest and
largest coefficient: bounding coefficients bounds the whole motion.  With the
duration T as a separate number, q̇ = q_s / T and q̈ = q_ss / T², which is how
the conversion lets T be a decision variable.

Fitting a captured clip picks the number of spans either from the user or
from the clip's content: the fewest spans whose least-squares fit reproduces
every sample within ``tolerance`` (default 0.25° for angles, 1 mm for
translations), capped at one span per two frames.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Sequence

import numpy as np
from numpy.polynomial.legendre import leggauss

from ..errors import MotionError


@dataclass(frozen=True)
class BSplineBasis:
    """Clamped uniform B-spline basis of ``degree`` with ``n_spans`` spans on [0, 1]."""
    n_spans: int
    degree: int = 3

    def __post_init__(self):
        if self.n_spans < 1:
            raise ValueError("a B-spline needs at least one span")

    @cached_property
    def knots(self) -> np.ndarray:
        inner = np.linspace(0.0, 1.0, self.n_spans + 1)
        return np.concatenate([np.zeros(self.degree), inner, np.ones(self.degree)])

    @property
    def n_coefficients(self) -> int:
        return self.n_spans + self.degree

    def matrix(self, s: Sequence[float], derivative: int = 0) -> np.ndarray:
        """Basis values (or their s-derivatives) at s: shape (len(s), n_coefficients)."""
        s = np.clip(np.asarray(s, float).ravel(), 0.0, 1.0)
        return basis_matrix(self.knots, self.degree, s, derivative)

    def collocation(self, per_span: int) -> tuple[np.ndarray, np.ndarray]:
        """Gauss–Legendre points and weights, ``per_span`` in every span; the
        weights integrate over s ∈ [0, 1] (multiply by T for time)."""
        x, w = leggauss(per_span)
        edges = np.linspace(0.0, 1.0, self.n_spans + 1)
        h = np.diff(edges)
        pts = (edges[:-1, None] + 0.5 * h[:, None] * (x[None, :] + 1.0)).ravel()
        wts = (0.5 * h[:, None] * w[None, :]).ravel()
        return pts, wts


def basis_matrix(knots: np.ndarray, degree: int, s: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Every basis function of the knot vector (or its ``derivative``-th
    derivative) at the points s inside [knots[0], knots[-1]]: Cox–de Boor
    up to degree − derivative, then the derivative recurrence
    N⁽ᵈ⁾ᵢ,ₖ = k (N⁽ᵈ⁻¹⁾ᵢ,ₖ₋₁ / (tᵢ₊ₖ − tᵢ) − N⁽ᵈ⁻¹⁾ᵢ₊₁,ₖ₋₁ / (tᵢ₊ₖ₊₁ − tᵢ₊₁))
    (de Boor, A Practical Guide to Splines, ch. X), with 0/0 taken as 0 at
    repeated knots.  Its own code rather than SciPy's BSpline: the one use
    of scipy.interpolate on a conversion's path, whose import costs a
    quarter of a second of every run's start-up.  A point on the last knot
    belongs to the last non-empty span (the curve's end value)."""
    t = np.asarray(knots, float)
    n_coef = t.size - degree - 1
    if derivative > degree:
        return np.zeros((s.size, n_coef))
    span = np.searchsorted(t, s, side="right") - 1
    last = int(np.flatnonzero(t[1:] > t[:-1])[-1])          # the last non-empty span
    span = np.clip(span, 0, last)
    B = np.zeros((s.size, t.size - 1))
    B[np.arange(s.size), span] = 1.0
    x = s[:, None]
    for k in range(1, degree - derivative + 1):               # values, degree k
        n = t.size - k - 1
        left, right = _ratio(t[:n], t[k:k + n]), _ratio(t[1:n + 1], t[k + 1:k + 1 + n])
        B = (x - t[:n]) * left * B[:, :n] + (t[k + 1:k + 1 + n] - x) * right * B[:, 1:n + 1]
    for k in range(degree - derivative + 1, degree + 1):      # derivatives, degree k
        n = t.size - k - 1
        left, right = _ratio(t[:n], t[k:k + n]), _ratio(t[1:n + 1], t[k + 1:k + 1 + n])
        B = k * (left * B[:, :n] - right * B[:, 1:n + 1])
    return B


def _ratio(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """1 / (hi − lo), 0 where the knots coincide."""
    h = hi - lo
    return np.divide(1.0, h, out=np.zeros_like(h), where=h > 0)


@dataclass(frozen=True)
class SplineTrajectory:
    """Coordinates as cubic B-splines: ``coefficients`` (n_coefficients, n_coords)."""
    names: tuple[str, ...]
    basis: BSplineBasis
    coefficients: np.ndarray = field(repr=False)
    t0: float
    duration: float
    #: the sampled first and last poses the spline was fitted to (None: not from samples)
    end_samples: tuple | None = field(default=None, repr=False)

    def _s(self, t) -> np.ndarray:
        return (np.asarray(t, float).ravel() - self.t0) / self.duration

    def q(self, t) -> np.ndarray:
        return self.basis.matrix(self._s(t)) @ self.coefficients

    def qd(self, t) -> np.ndarray:
        return self.basis.matrix(self._s(t), 1) @ self.coefficients / self.duration

    def qdd(self, t) -> np.ndarray:
        return self.basis.matrix(self._s(t), 2) @ self.coefficients / self.duration**2

    def times(self, n: int) -> np.ndarray:
        return self.t0 + np.linspace(0.0, self.duration, n)

    def column(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise MotionError(f"trajectory has no coordinate '{name}'") from None

    def with_coefficients(self, coefficients: np.ndarray, duration: float | None = None) -> "SplineTrajectory":
        return SplineTrajectory(self.names, self.basis, np.asarray(coefficients, float), self.t0,
                                self.duration if duration is None else float(duration), self.end_samples)


def _lstsq(B: np.ndarray, y: np.ndarray, smoothing: float, n_coef: int, basis: BSplineBasis) -> np.ndarray:
    if smoothing <= 0.0:
        return np.linalg.lstsq(B, y, rcond=None)[0]
    # Penalise the integral of q_ss^2 (discretised on a fine grid).
    grid = np.linspace(0, 1, 8 * basis.n_spans + 1)
    D = basis.matrix(grid, 2) / np.sqrt(len(grid))
    A = np.vstack([B, np.sqrt(smoothing) * D])
    rhs = np.vstack([y, np.zeros((D.shape[0], y.shape[1]))])
    return np.linalg.lstsq(A, rhs, rcond=None)[0]


def fit_trajectory(times: Sequence[float], values: np.ndarray, names: Sequence[str], *,
                   rotational: Sequence[bool] | None = None, n_spans: int | None = None,
                   knot_spacing: float | None = None, tolerance_rad: float = np.radians(0.25),
                   tolerance_m: float = 1e-3, smoothing: float = 0.0,
                   source: str | None = None) -> SplineTrajectory:
    """Least-squares cubic B-spline through sampled coordinates.

    ``values`` is (n_frames, n_coords) in radians / metres.  Rotational columns
    are unwrapped first so a ±π jump does not become a spin.  Give
    ``n_spans`` or ``knot_spacing`` (seconds) to fix the knots, otherwise the
    clip's content decides (see the module docstring).
    """
    t = np.asarray(times, float).ravel()
    y = np.array(values, float, copy=True)
    if y.ndim != 2 or y.shape[0] != len(t):
        raise MotionError("values must be (n_frames, n_coordinates)", source=source)
    if len(t) < 4:
        raise MotionError(f"needs at least 4 frames to fit a cubic spline, got {len(t)}", source=source)
    bad = ~np.isfinite(y)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise MotionError(f"NaN or infinite value at t = {t[i]:.6g} s in '{names[j]}'; "
                          "fill or trim the gap first", source=source)
    if np.any(np.diff(t) <= 0):
        raise MotionError("frame times must increase strictly", source=source)
    rot = np.ones(y.shape[1], bool) if rotational is None else np.asarray(rotational, bool)
    y[:, rot] = np.unwrap(y[:, rot], axis=0)
    t0, T = float(t[0]), float(t[-1] - t[0])
    s = (t - t0) / T
    max_spans = max(1, (len(t) - 1) // 2)
    tol = np.where(rot, tolerance_rad, tolerance_m)

    def fit(spans: int) -> tuple[BSplineBasis, np.ndarray, float]:
        basis = BSplineBasis(spans)
        B = basis.matrix(s)
        c = _lstsq(B, y, smoothing, basis.n_coefficients, basis)
        err = np.max(np.abs(B @ c - y) / tol)
        return basis, c, err

    if n_spans is None and knot_spacing is not None:
        n_spans = max(1, int(round(T / knot_spacing)))
    if n_spans is not None:
        basis, c, _ = fit(min(int(n_spans), max_spans) if n_spans > max_spans else int(n_spans))
    else:
        lo, hi = 1, max_spans
        best = fit(hi)
        if best[2] > 1.0:
            basis, c, _ = best
        else:  # smallest span count meeting the tolerance (error decreases ~monotonically)
            while lo < hi:
                mid = (lo + hi) // 2
                cand = fit(mid)
                if cand[2] <= 1.0:
                    hi, best = mid, cand
                else:
                    lo = mid + 1
            basis, c, _ = best if best[0].n_spans == hi else fit(hi)
    return SplineTrajectory(tuple(names), basis, c, t0, T, (y[0].copy(), y[-1].copy()))
