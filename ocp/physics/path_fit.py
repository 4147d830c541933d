"""Polynomial surrogates of muscle–tendon paths (Moco's PolynomialPathFitter,
Falisse et al. 2019), for cheap exact Hessians in the conversion NLP.

The NLP's exact Hessian needs third derivatives of every length ``l_i(q)``;
with geometric paths that graph is ~0.8 M SX instructions per collocation
point on gait2392.  Here each muscle's length is fitted, over the coordinates
it spans, by a polynomial in those coordinates, and the model's paths are
replaced by :class:`~ocp.model.types.FunctionPath` s.

How a muscle is fitted
----------------------
* **Spanned coordinates**: the independent coordinates whose geometric moment
  arm ``r = −∂l/∂q`` exceeds ``SPAN_THRESHOLD`` (1e-4 m, or 1e-4 m/m for a
  translation) in absolute value at some of ``SPAN_SAMPLES`` random samples
  of the whole fitting domain (on gait2392 every other moment arm is ~1e-16:
  the test is structural in practice).
* **Samples**: randomly shifted Halton points of the spanned sub-box (plus its
  corners when there are few, because a polynomial goes wrong first at the
  corners), all other coordinates at their defaults — they do not matter, by
  the definition above.  A later stretch of the sequence, shifted
  differently, is the validation set.  Exact lengths and moment arms come
  from one mapped CasADi Function per group of muscles spanning the same
  coordinates.
* **Least squares** on lengths and moment arms together; a moment-arm row is
  weighted by ``length_tol / moment_arm_tol``, so both residuals are measured
  in units of their tolerance.  The coordinates are scaled to [−1, 1] (centre
  and half-width of the domain) and the basis is products of Legendre
  polynomials of total degree ≤ order — the same space as the monomials, but
  well enough conditioned for the normal equations.  The order rises from 2
  to ``max_order`` (orders ≤ ``FIRST_STAGE_ORDER`` on a prefix of the
  samples, which is all most muscles need); the first whose validation length
  RMS and moment-arm RMS are within the tolerances is kept, otherwise the
  order with the smallest tolerance-normalised validation error, flagged.
* **Stored form**: the fit is expanded exactly (Legendre → monomials →
  binomial expansion of the affine map) into an ordinary
  :class:`~ocp.model.functions.MultivariatePolynomial` of the raw coordinate
  values — OpenSim's own FunctionBasedPath form, so the fitted model stays
  plain, exportable data and needs no new function type.  The rounding this
  costs is measured on the validation set (``expansion_error``; ≤ 2e-15 m on
  gait2392).
* Conditional path points make the geometric length kink (and, after the
  continuity repair of :mod:`ocp.physics.paths`, bend over 0.01 rad); the fit
  smooths that, which shows up as a larger moment-arm error near the switch
  (the vasti of gait2392); wrap switching does the same (Rajagopal's gluteus
  maximus, psoas, iliacus).
* A muscle that spans no coordinate keeps its geometric path (its length is
  constant, exact, and cheap).
* The polynomials are validated only inside the fitting domain
  (:attr:`PathFitReport.bounds`); outside it they extrapolate freely, so the
  NLP should bound q to it.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping, Sequence

import casadi as ca
import numpy as np

from ..errors import ModelError, MotionError
from ..model.functions import MultivariatePolynomial, polynomial_exponents
from ..model.types import FunctionPath, Model, Muscle

SPAN_THRESHOLD = 1e-4          # m (m/m for translations): max |moment arm| that counts as spanning
TRANSLATION_HALF_RANGE = 1.0   # m about the default: the default domain of a translation
DOMAIN_GRID = 0.01             # rad or m: fit_for_motion rounds its domain outward to this grid
FIRST_STAGE_ORDER = 4          # orders 2…4 are tried on fewer samples before the higher ones
SPAN_SAMPLES = 256             # samples of the whole domain used to find the spanned coordinates
_VALIDATION_START = 100_000    # the validation set is a later stretch of the sequence
FIT_VERSION = 1                # bump when the fitting changes, to invalidate disk caches

Domain = dict[str, tuple[float, float]]


# ====================================================================== results

@dataclass(frozen=True)
class MusclePathFit:
    """The fit of one muscle; errors are on the validation samples.

    ``length`` is ``None`` (and ``order`` 0) for a muscle that spans no
    coordinate: it keeps its geometric path."""
    muscle: str
    coordinates: tuple[str, ...]
    length: MultivariatePolynomial | None
    order: int
    n_samples: int                 # fitting samples (validation: ``n_validation``)
    n_validation: int
    length_rms: float              # m
    length_max: float              # m
    moment_arm_rms: float          # m (RMS over samples and spanned coordinates)
    moment_arm_max: float          # m
    within_tolerance: bool
    expansion_error: float = 0.0   # m, raw-monomial form vs the scaled fit, max on validation

    @property
    def n_terms(self) -> int:
        return 0 if self.length is None else len(self.length.coefficients)


@dataclass(frozen=True)
class PathFitReport:
    """Per-muscle fits of a model over ``domain`` (name → (low, high), every
    independent coordinate), with the tolerances they were held to.
    ``geometry`` is a digest of the fitted model's path geometry (joints,
    coordinates, couplers, wrap objects, muscle paths), checked by
    :meth:`apply`."""
    model: str
    domain: tuple[tuple[str, float, float], ...]
    fits: tuple[MusclePathFit, ...]
    length_tol: float
    moment_arm_tol: float
    max_order: int
    geometry: str = ""

    def fit(self, muscle: str) -> MusclePathFit:
        for f in self.fits:
            if f.muscle == muscle:
                return f
        raise ModelError(f"the path fit has no muscle '{muscle}'", source=self.model)

    @property
    def bounds(self) -> Domain:
        """The fitting domain as name → (low, high): the polynomials are
        validated only inside it (the NLP should keep q there)."""
        return {n: (lo, hi) for n, lo, hi in self.domain}

    @property
    def flagged(self) -> tuple[str, ...]:
        """Muscles whose best fit misses a tolerance."""
        return tuple(f.muscle for f in self.fits if not f.within_tolerance)

    def apply(self, model: Model) -> Model:
        """``model`` with every fitted muscle's path replaced by its
        FunctionPath (muscles that span nothing keep their geometry).  Other
        muscle properties (forces, fatigue scales …) are taken from ``model``,
        whose path geometry must be the fitted one."""
        if self.geometry and _geometry_key(model) != self.geometry:
            raise ModelError(f"the path fit was made for another geometry (model "
                             f"'{self.model}'): joints, coordinates or muscle paths differ; "
                             f"fit this model's paths again", source=model.name)
        by_name = {f.muscle: f for f in self.fits}
        missing = [m.name for m in model.muscles if m.name not in by_name]
        if missing:
            raise ModelError(f"the path fit (of model '{self.model}') has no muscle "
                             f"{', '.join(repr(m) for m in missing[:5])}",
                             source=model.name, where="muscles")
        muscles = []
        for m in model.muscles:
            f = by_name[m.name]
            muscles.append(m if f.length is None
                           else replace(m, path=FunctionPath(f.coordinates, f.length)))
        return replace(model, muscles=tuple(muscles))

    def summary(self, worst: int = 8) -> str:
        """A short text table: the worst muscles by tolerance-normalised error."""
        def score(f: MusclePathFit) -> float:
            return max(f.length_rms / self.length_tol, f.moment_arm_rms / self.moment_arm_tol)
        fitted = [f for f in self.fits if f.length is not None]
        lines = [f"{len(fitted)} of {len(self.fits)} muscles fitted "
                 f"(tolerances: length RMS {self.length_tol * 1e3:.2g} mm, moment-arm RMS "
                 f"{self.moment_arm_tol * 1e3:.2g} mm); flagged: {len(self.flagged)}",
                 f"{'muscle':<14} {'coords':>6} {'order':>5} {'terms':>5} {'l rms':>7} "
                 f"{'l max':>7} {'r rms':>7} {'r max':>7}  (mm)"]
        for f in sorted(fitted, key=score, reverse=True)[:worst]:
            lines.append(f"{f.muscle:<14} {len(f.coordinates):>6} {f.order:>5} {f.n_terms:>5} "
                         f"{f.length_rms * 1e3:7.3f} {f.length_max * 1e3:7.3f} "
                         f"{f.moment_arm_rms * 1e3:7.3f} {f.moment_arm_max * 1e3:7.3f}"
                         f"{'' if f.within_tolerance else '  FLAGGED'}")
        return "\n".join(lines)

    # -- JSON (the on-disk cache)
    def to_json(self) -> dict:
        return {"model": self.model, "domain": [list(d) for d in self.domain],
                "length_tol": self.length_tol, "moment_arm_tol": self.moment_arm_tol,
                "max_order": self.max_order, "geometry": self.geometry,
                "fits": [{"muscle": f.muscle, "coordinates": list(f.coordinates),
                          "order": f.order,
                          "coefficients": None if f.length is None else list(f.length.coefficients),
                          "n_samples": f.n_samples, "n_validation": f.n_validation,
                          "length_rms": f.length_rms, "length_max": f.length_max,
                          "moment_arm_rms": f.moment_arm_rms, "moment_arm_max": f.moment_arm_max,
                          "within_tolerance": f.within_tolerance,
                          "expansion_error": f.expansion_error} for f in self.fits]}

    @classmethod
    def from_json(cls, data: dict) -> "PathFitReport":
        fits = []
        for f in data["fits"]:
            coords = tuple(str(c) for c in f["coordinates"])
            coef = f["coefficients"]
            poly = None if coef is None else MultivariatePolynomial(
                len(coords), int(f["order"]), tuple(float(c) for c in coef))
            fits.append(MusclePathFit(
                str(f["muscle"]), coords, poly, int(f["order"]), int(f["n_samples"]),
                int(f["n_validation"]), float(f["length_rms"]), float(f["length_max"]),
                float(f["moment_arm_rms"]), float(f["moment_arm_max"]),
                bool(f["within_tolerance"]), float(f["expansion_error"])))
        return cls(str(data["model"]),
                   tuple((str(n), float(lo), float(hi)) for n, lo, hi in data["domain"]),
                   tuple(fits), float(data["length_tol"]), float(data["moment_arm_tol"]),
                   int(data["max_order"]), str(data["geometry"]))


# ====================================================================== geometry

class _Geometry:
    """Exact geometric lengths of a model's muscles, built once per model."""

    def __init__(self, model: Model):
        from .paths import path_length
        from .skeleton import Skeleton
        sk = Skeleton(model)
        self.model = model
        self.coordinates = sk.coordinates
        self.q = sk.q
        poses, values = sk.body_poses(sk.q), sk.coordinate_values(sk.q)
        self.lengths = [path_length(model, m, poses, values) for m in model.muscles]
        self.default = np.array([model.coordinate(c).default_value for c in self.coordinates])
        self._functions: dict[tuple, ca.Function] = {}

    def function(self, rows: tuple[int, ...], cols: tuple[int, ...]) -> ca.Function:
        """q → (lengths of ``rows``, their moment arms about ``cols``)."""
        key = (rows, cols)
        if key not in self._functions:
            l = ca.vertcat(*[self.lengths[i] for i in rows])
            qc = ca.vertcat(*[self.q[j] for j in cols])
            self._functions[key] = ca.Function("geometry", [self.q], [l, -ca.jacobian(l, qc)])
        return self._functions[key]

    def evaluate(self, rows, cols, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``Q`` (n, nq) → lengths (n, len(rows)), moment arms (n, len(rows), len(cols))."""
        n = Q.shape[0]
        l, r = self.function(tuple(rows), tuple(cols)).map(n)(Q.T)
        l = np.asarray(l, float).reshape(len(rows), n).T
        r = np.asarray(r, float).reshape(len(rows), len(cols), n, order="F").transpose(2, 0, 1)
        return l, r


_GEOMETRY: dict[int, _Geometry] = {}


def _geometry(model: Model) -> _Geometry:
    hit = _GEOMETRY.get(id(model))
    if hit is not None and hit.model is model:
        return hit
    if len(_GEOMETRY) > 4:
        _GEOMETRY.clear()
    _GEOMETRY[id(model)] = g = _Geometry(model)
    return g


def _muscle_index(model: Model, muscle: str | Muscle) -> int:
    name = muscle if isinstance(muscle, str) else muscle.name
    try:
        return model.muscle_names.index(name)
    except ValueError:
        raise ModelError(f"the model has no muscle '{name}'", source=model.name) from None


def _check_samples(model: Model, samples, label: str) -> np.ndarray:
    nq = len(model.independent_coordinates)
    Q = np.asarray(samples, float)
    if Q.ndim == 1 and Q.size == nq:
        Q = Q.reshape(1, nq)
    if Q.ndim != 2 or Q.shape[1] != nq or Q.shape[0] == 0:
        raise MotionError(f"{label} must be an (n, {nq}) array of the model's independent "
                          f"coordinates, got shape {np.shape(samples)}", source=model.name)
    if not np.all(np.isfinite(Q)):
        raise MotionError(f"{label} holds NaN or infinite values", source=model.name)
    return Q


def _spanned_indices(moment_arms: np.ndarray) -> list[tuple[int, ...]]:
    """(n, nm, nq) moment arms → per muscle, the coordinate indices spanned."""
    peak = np.abs(moment_arms).max(axis=0)
    return [tuple(int(j) for j in np.flatnonzero(row > SPAN_THRESHOLD)) for row in peak]


def spanned_coordinates(model: Model, muscle: str | Muscle, samples) -> tuple[str, ...]:
    """Independent coordinates (in the model's order) whose geometric moment
    arm about ``muscle`` exceeds ``SPAN_THRESHOLD`` (1e-4 m, or m/m) in
    absolute value at some row of ``samples`` ((n, nq), independent
    coordinates)."""
    i = _muscle_index(model, muscle)
    Q = _check_samples(model, samples, "samples")
    g = _geometry(model)
    _, r = g.evaluate((i,), tuple(range(len(g.coordinates))), Q)
    return tuple(g.coordinates[j] for j in _spanned_indices(r)[0])


# ====================================================================== domains

def _sane_range(model: Model, name: str) -> tuple[float, float]:
    c = model.coordinate(name)
    lo, hi = c.range
    if c.motion_type == "translational":
        return (max(lo, c.default_value - TRANSLATION_HALF_RANGE),
                min(hi, c.default_value + TRANSLATION_HALF_RANGE))
    return max(lo, -math.pi), min(hi, math.pi)


def default_domain(model: Model) -> Domain:
    """Each independent coordinate's range, clipped to ±π (rotations) or to
    ±``TRANSLATION_HALF_RANGE`` about the default (translations)."""
    return {n: _sane_range(model, n) for n in model.independent_coordinates}


def motion_domain(model: Model, q_samples, margin_rad: float = 0.35,
                  margin_m: float = 0.05) -> Domain:
    """The range of a captured motion (``q_samples`` (n, nq), independent
    coordinates in the model's order) widened by a margin (radians for
    rotational, metres for translational coordinates) and clipped to the
    default domain (:func:`default_domain`)."""
    Q = _check_samples(model, q_samples, "q_samples")
    out: Domain = {}
    for j, name in enumerate(model.independent_coordinates):
        margin = margin_m if model.coordinate(name).motion_type == "translational" else margin_rad
        rlo, rhi = _sane_range(model, name)
        lo = float(np.clip(Q[:, j].min() - margin, rlo, rhi))
        hi = float(np.clip(Q[:, j].max() + margin, rlo, rhi))
        if hi <= lo:   # the motion lies wholly outside the range: use the nearest edge band
            lo, hi = (rhi - 2 * margin, rhi) if Q[:, j].min() > rhi else (rlo, rlo + 2 * margin)
        out[name] = (lo, hi)
    return out


def _full_domain(model: Model, domain: Mapping[str, tuple[float, float]] | None) -> Domain:
    out = default_domain(model)
    for name, bounds in (domain or {}).items():
        if name not in out:
            raise ModelError(f"the fitting domain names '{name}', which is not an independent "
                             f"coordinate of the model", source=model.name, where=f"domain {name}")
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise ModelError(f"expected a (low, high) pair of numbers, got {bounds!r}",
                             source=model.name, where=f"domain {name}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ModelError(f"expected finite bounds with low < high, got ({lo}, {hi})",
                             source=model.name, where=f"domain {name}")
        out[name] = (lo, hi)
    return out


# ====================================================================== sampling and basis

def _primes(n: int) -> list[int]:
    out, k = [], 2
    while len(out) < n:
        if all(k % p for p in out if p * p <= k):
            out.append(k)
        k += 1
    return out


def _halton(n: int, lo: np.ndarray, hi: np.ndarray, seed: int, start: int = 0) -> np.ndarray:
    """Halton points ``start + 1 … start + n`` of the box [lo, hi], randomly
    shifted (mod 1) by ``seed`` (a Cranley–Patterson rotation)."""
    d = len(lo)
    primes = _primes(d)
    u = np.empty((n, d))
    index = np.arange(start + 1, start + n + 1)
    for k in range(d):
        b, i, f = primes[k], index.copy(), np.ones(n)
        x = np.zeros(n)
        while np.any(i > 0):
            f = f / b
            x += f * (i % b)
            i //= b
        u[:, k] = x
    u = (u + np.random.default_rng(seed).random(d)) % 1.0
    return lo + u * (hi - lo)


def _corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    d = len(lo)
    bits = (np.arange(2 ** d)[:, None] >> np.arange(d)) & 1
    return np.where(bits == 1, hi, lo)


def _exponents(d: int, order: int) -> np.ndarray:
    """Exponent rows (OpenSim order) as an int array (terms, d)."""
    return np.array(polynomial_exponents(d, order), int).reshape(-1, d)


def _basis(x: np.ndarray, exps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Products of Legendre polynomials ``Π_k P_{e_k}(x_k)`` of ``x`` (n, d)
    (in [−1, 1]) and their derivatives: (n, T) and (d, n, T).  They span the
    same space as the monomials of total degree ≤ order, far better
    conditioned."""
    n, d = x.shape
    p = int(exps.max(initial=0))
    P = np.zeros((d, p + 1, n))
    D = np.zeros((d, p + 1, n))
    P[:, 0] = 1.0
    if p >= 1:
        P[:, 1] = x.T
        D[:, 1] = 1.0
    for e in range(1, p):
        P[:, e + 1] = ((2 * e + 1) * x.T * P[:, e] - e * P[:, e - 1]) / (e + 1)
        D[:, e + 1] = D[:, e - 1] + (2 * e + 1) * P[:, e]
    value = np.ones((n, len(exps)))
    for k in range(d):
        value *= P[k, exps[:, k]].T
    grad = np.ones((d, n, len(exps)))
    for k in range(d):
        for m in range(d):
            grad[k] *= (D if m == k else P)[m, exps[:, m]].T
    return value, grad


def _legendre_to_monomials(p: int) -> np.ndarray:
    """L[j, e]: the coefficient of x^j in the Legendre polynomial P_e."""
    L = np.zeros((p + 1, p + 1))
    L[0, 0] = 1.0
    if p >= 1:
        L[1, 1] = 1.0
    for e in range(1, p):
        L[1:, e + 1] = (2 * e + 1) * L[:-1, e]
        L[:, e + 1] -= e * L[:, e - 1]
        L[:, e + 1] /= e + 1
    return L


def _to_raw_monomials(coef: np.ndarray, exps: np.ndarray, center: np.ndarray,
                      scale: np.ndarray) -> np.ndarray:
    """Coefficients, on the monomials ``exps`` of the raw coordinates q, of
    ``Σ coef · Π_k P_{e_k}((q_k − c_k)/s_k)``.

    Axis by axis, P_e(x) = Σ_i L[i, e] x^i and x^i = ((q − c)/s)^i =
    Σ_j C(i, j) q^j (−c)^(i−j) / s^i: a triangular map per axis, so no
    exponent grows and the total degree stays within the order."""
    d = exps.shape[1]
    p = int(exps.max(initial=0))
    L = _legendre_to_monomials(p)
    maps = []
    for k in range(d):
        affine = np.zeros((p + 1, p + 1))
        for i in range(p + 1):
            for j in range(i + 1):
                affine[j, i] = math.comb(i, j) * (-center[k]) ** (i - j) / scale[k] ** i
        maps.append(affine @ L)
    terms = {tuple(int(v) for v in e): float(a) for e, a in zip(exps, coef)}
    for k in range(d):
        out: dict[tuple[int, ...], float] = dict.fromkeys(terms, 0.0)
        for e, a in terms.items():
            for j in range(e[k] + 1):
                out[e[:k] + (j,) + e[k + 1:]] += a * maps[k][j, e[k]]
        terms = out
    return np.array([terms[tuple(int(v) for v in e)] for e in exps])


def nested_polynomial(poly: MultivariatePolynomial, *x):
    """``poly(*x)`` evaluated in nested (multivariate Horner) form.

    Same value as ``poly(*x)``; on CasADi symbols the graph is smaller, and so
    are its derivatives: for the fitted gait2392 paths the NLP's Hessian term
    (:func:`nlp_path_cost`) has ~25 % (default tolerances, orders 2–3), ~45 %
    (0.1 mm / 0.5 mm tolerances) and ~70 % (order 6) fewer instructions than
    with the term-by-term sum of :class:`~ocp.model.functions.MultivariatePolynomial`."""
    return poly.nested(*x)


# ====================================================================== fitting

def _fit_group(names: Sequence[str], coords: tuple[str, ...], lo, hi, Qfit, lfit, rfit,
               Qval, lval, rval, *, prefix: Mapping[int, int], length_tol: float,
               moment_arm_tol: float) -> list[MusclePathFit]:
    """Fit the muscles ``names`` that span the same coordinates.

    ``lfit`` (n, m), ``rfit`` (n, m, d); ``Q*`` the spanned coordinates (n, d).
    ``prefix`` maps the top order of each stage to the number of leading
    fitting samples it uses (a prefix of a Halton set is itself well spread).
    The muscles share their samples, and with the basis sorted by degree the
    basis of each order is a leading block of the basis of the stage's top
    order: so one Cholesky factorisation per stage serves all its orders and
    muscles (a low first stage keeps the common case cheap)."""
    center, scale = 0.5 * (lo + hi), 0.5 * (hi - lo)
    xf, xv = (Qfit - center) / scale, (Qval - center) / scale
    w = length_tol / moment_arm_tol
    d, m = len(coords), len(names)
    exps = _exponents(d, max(prefix))
    exps = exps[np.argsort(exps.sum(axis=1), kind="stable")]
    degree = exps.sum(axis=1)
    Vf, Gf = _basis(xf, exps)
    Vv, Gv = _basis(xv, exps)
    best: list[tuple | None] = [None] * m
    first = 2
    for top, k in sorted(prefix.items()):
        T = int(np.count_nonzero(degree <= top))
        # rows: lengths, then the weighted moment arms r_j = −∂l/∂q_j = −(1/s_j) ∂p/∂x_j
        A = np.vstack([Vf[:k, :T]] + [-w / scale[j] * Gf[j][:k, :T] for j in range(d)])
        b = np.concatenate([lfit[:k]] + [w * rfit[:k, :, j] for j in range(d)], axis=0)
        cs = np.sqrt(np.einsum("ij,ij->j", A, A))      # column equilibration
        A = A / cs
        # Normal equations: the Legendre basis keeps them well conditioned, and
        # einsum (no threaded BLAS) stays fast on a busy machine.  The Cholesky
        # factor's leading block is the factor of each lower order's system.
        C = _cholesky(np.einsum("ij,ik->jk", A, A))
        h = np.einsum("ij,ik->jk", A, b)
        for order in range(first, top + 1):
            n = int(np.count_nonzero(degree <= order))
            Ln = C[:n, :n]
            coef = np.linalg.solve(Ln.T, np.linalg.solve(Ln, h[:n])) / cs[:n, None]
            el = np.einsum("ij,jk->ik", Vv[:, :n], coef) - lval                  # (n, m)
            er = np.stack([-np.einsum("ij,jk->ik", Gv[j][:, :n], coef) / scale[j]
                           for j in range(d)], axis=2) - rval
            for i in range(m):
                if best[i] is not None and best[i][5]:
                    continue      # already within tolerance at a lower order
                stats = (float(np.sqrt(np.mean(el[:, i] ** 2))), float(np.abs(el[:, i]).max()),
                         float(np.sqrt(np.mean(er[:, i] ** 2))), float(np.abs(er[:, i]).max()))
                ok = stats[0] <= length_tol and stats[2] <= moment_arm_tol
                score = max(stats[0] / length_tol, stats[2] / moment_arm_tol)
                if best[i] is None or ok or score < best[i][0]:
                    best[i] = (score, order, n, coef[:, i].copy(), stats, ok, k)
            if all(bi[5] for bi in best):
                break
        else:
            first = top + 1
            continue
        break
    out = []
    for name, (_, order, n, coef, stats, ok, k) in zip(names, best):
        # back to OpenSim's term order, then to monomials of the raw coordinates
        position = {tuple(e): j for j, e in enumerate(exps[:n].tolist())}
        ordered = _exponents(d, order)
        coef = coef[[position[tuple(e)] for e in ordered.tolist()]]
        raw = _to_raw_monomials(coef, ordered, center, scale)
        poly = MultivariatePolynomial(d, order, tuple(float(c) for c in raw))
        fitted = np.einsum("ij,j->i", _basis(xv, ordered)[0], coef)
        expansion = float(np.abs(poly(*Qval.T) - fitted).max())
        out.append(MusclePathFit(name, coords, poly, order, k, len(Qval), *stats,
                                 within_tolerance=ok, expansion_error=expansion))
    return out


def _cholesky(G: np.ndarray) -> np.ndarray:
    """Cholesky factor of the (unit-diagonal) normal matrix; a degenerate set
    of samples gets a tiny ridge rather than a failure."""
    try:
        return np.linalg.cholesky(G)
    except np.linalg.LinAlgError:
        return np.linalg.cholesky(G + 1e-10 * np.eye(len(G)))


def _sample_counts(d: int, max_order: int, n_samples: int | None) -> tuple[int, int]:
    terms = math.comb(d + max_order, max_order)
    if n_samples is None:
        # about twice as many samples as terms (each gives 1 + d equations)
        n_samples = max(40 * d, 2 * terms)
    n_samples = max(n_samples, terms)     # fewer cannot determine the polynomial
    return n_samples, max(n_samples // 2, 20)


def fit_muscle_paths(model: Model, *, domain: Mapping[str, tuple[float, float]] | None = None,
                     max_order: int = 6, length_tol_m: float = 5e-4,
                     moment_arm_tol_m: float = 1.5e-3, n_samples: int | None = None,
                     seed: int = 0) -> PathFitReport:
    """Fit every muscle's length by a polynomial of the coordinates it spans,
    over ``domain`` (name → (low, high); unnamed coordinates: the
    :func:`default_domain`).  ``n_samples`` is the number of fitting samples
    per muscle (default: twice the number of terms of the highest order tried,
    at least 40 per coordinate; never fewer than that number of terms); the
    validation set has half as many (at least 20).  Each fit's errors are on
    the validation set.  See the module docstring for the method."""
    if max_order < 2:
        raise ModelError(f"max_order must be at least 2, got {max_order}", source=model.name)
    full = _full_domain(model, domain)
    g = _geometry(model)
    names = g.coordinates
    lo_all = np.array([full[n][0] for n in names])
    hi_all = np.array([full[n][1] for n in names])
    base = np.clip(g.default, lo_all, hi_all)
    nm = len(model.muscles)
    if nm == 0:
        spans: list[tuple[int, ...]] = []
    else:
        # the whole box, at random (a Halton set of ~30 dimensions is poorly spread)
        rng = np.random.default_rng(seed)
        box = lo_all + rng.random((SPAN_SAMPLES, len(names))) * (hi_all - lo_all)
        probe = np.vstack([base, box])
        _, r = g.evaluate(tuple(range(nm)), tuple(range(len(names))), probe)
        spans = _spanned_indices(r)
    groups: dict[tuple[int, ...], list[int]] = {}
    for i, cols in enumerate(spans):
        groups.setdefault(cols, []).append(i)
    fits: dict[int, MusclePathFit] = {}
    for cols, rows in groups.items():
        if not cols:
            for i in rows:
                fits[i] = MusclePathFit(model.muscles[i].name, (), None, 0, 0, 0,
                                        0.0, 0.0, 0.0, 0.0, True)
            continue
        d = len(cols)
        lo, hi = lo_all[list(cols)], hi_all[list(cols)]
        tops = sorted({min(FIRST_STAGE_ORDER, max_order), max_order})
        counts = {top: _sample_counts(d, top, n_samples)[0] for top in tops}
        n_val = _sample_counts(d, max_order, n_samples)[1]
        sub_fit = _halton(counts[max_order], lo, hi, seed + 1)
        corners = 2 ** d <= min(counts.values()) // 4
        if corners:    # first, so that every stage's prefix holds them
            sub_fit = np.vstack([_corners(lo, hi), sub_fit])
        prefix = {top: n + (2 ** d if corners else 0) for top, n in counts.items()}
        sub_val = _halton(n_val, lo, hi, seed + 2, start=_VALIDATION_START)
        Qfit = np.tile(base, (len(sub_fit), 1))
        Qfit[:, list(cols)] = sub_fit
        Qval = np.tile(base, (len(sub_val), 1))
        Qval[:, list(cols)] = sub_val
        lf, rf = g.evaluate(tuple(rows), cols, Qfit)
        lv, rv = g.evaluate(tuple(rows), cols, Qval)
        coords = tuple(names[j] for j in cols)
        group = _fit_group([model.muscles[i].name for i in rows], coords, lo, hi, sub_fit, lf, rf,
                           sub_val, lv, rv, prefix=prefix, length_tol=length_tol_m,
                           moment_arm_tol=moment_arm_tol_m)
        fits.update(zip(rows, group))
    return PathFitReport(model.name, tuple((n, *full[n]) for n in names),
                         tuple(fits[i] for i in range(nm)), length_tol_m, moment_arm_tol_m,
                         max_order, _geometry_key(model))


# ====================================================================== cost

@dataclass(frozen=True)
class PathCost:
    """Size of the path terms the conversion NLP differentiates, per
    collocation point: the lengths ``l(q)`` and the Hessian over (q, f) of
    ``μᵀ τ_m`` with ``τ_m = −(∂l/∂q)ᵀ f`` (which needs third derivatives of l)."""
    length_instructions: int
    hessian_instructions: int
    hessian_nnz: int
    build_seconds: float          # building the Hessian expression and its Function


def nlp_path_cost(model: Model) -> PathCost:
    """Measure :class:`PathCost` for ``model``'s muscle paths as they are
    (geometric, fitted, or mixed)."""
    import time
    from .paths import path_length
    from .skeleton import Skeleton
    sk = Skeleton(model)
    q = sk.q
    poses, values = sk.body_poses(q), sk.coordinate_values(q)
    l = ca.vertcat(*[path_length(model, m, poses, values) for m in model.muscles])
    n_length = ca.Function("l", [q], [l]).n_instructions()
    start = time.perf_counter()
    f = ca.SX.sym("f", l.numel())
    mu = ca.SX.sym("mu", sk.nq)
    tau = -ca.jtimes(l, q, f, True)
    H = ca.hessian(ca.dot(mu, tau), ca.vertcat(q, f))[0]
    n_hessian = ca.Function("h", [q, f, mu], [H]).n_instructions()
    return PathCost(n_length, n_hessian, H.nnz(), time.perf_counter() - start)


# ====================================================================== caching

def _geometry_key(model: Model) -> str:
    """A digest of everything a muscle path's length depends on (not forces,
    fatigue scales or masses, so a weakened model reuses its fit)."""
    hit = _KEYS.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    content = repr((model.name, model.joints, model.coordinates, model.couplers,
                    model.wrap_objects, tuple((m.name, m.path) for m in model.muscles)))
    key = hashlib.sha256(content.encode()).hexdigest()
    if len(_KEYS) > 16:
        _KEYS.clear()
    _KEYS[id(model)] = (model, key)
    return key


_KEYS: dict[int, tuple[Model, str]] = {}
_MEMO: dict[str, PathFitReport] = {}
_CACHE_FORMAT = "ocp-path-fit"


def _rounded_domain(model: Model, domain: Domain) -> Domain:
    out = {}
    for name, (lo, hi) in domain.items():
        rlo, rhi = _sane_range(model, name)
        # the 1e-9 keeps a bound already on the grid (up to rounding) where it is
        k_lo, k_hi = math.floor(lo / DOMAIN_GRID + 1e-9), math.ceil(hi / DOMAIN_GRID - 1e-9)
        out[name] = (max(rlo, round(k_lo * DOMAIN_GRID, 12)),
                     min(rhi, round(k_hi * DOMAIN_GRID, 12)))
    return out


def fit_for_motion(model: Model, q_samples, *, margin_rad: float = 0.35, margin_m: float = 0.05,
                   cache_dir: str | os.PathLike | None = None, **fit_options) -> PathFitReport:
    """:func:`fit_muscle_paths` over the :func:`motion_domain` of
    ``q_samples`` (rounded outward to ``DOMAIN_GRID``), remembered in-process
    and, with ``cache_dir``, on disk (``path-fit-<hash>.json``, keyed by a
    hash of the model's geometry, the domain and the fit options), so that
    repeated runs do not refit.  ``fit_options`` are those of
    :func:`fit_muscle_paths` except ``domain``."""
    if "domain" in fit_options:
        raise TypeError("fit_for_motion takes its domain from q_samples")
    unknown = set(fit_options) - {"max_order", "length_tol_m", "moment_arm_tol_m", "n_samples",
                                  "seed"}
    if unknown:
        raise TypeError(f"unknown fit option(s): {', '.join(sorted(unknown))}")
    domain = _rounded_domain(model, motion_domain(model, q_samples, margin_rad, margin_m))
    options = dict(max_order=6, length_tol_m=5e-4, moment_arm_tol_m=1.5e-3, n_samples=None,
                   seed=0)
    options.update(fit_options)
    content = (FIT_VERSION, _geometry_key(model), sorted(domain.items()), sorted(options.items()))
    key = hashlib.sha256(repr(content).encode()).hexdigest()
    if key in _MEMO:
        return _MEMO[key]
    path = Path(cache_dir) / f"path-fit-{key[:24]}.json" if cache_dir is not None else None
    report = _read_cache(path, key) if path is not None else None
    if report is None:
        report = fit_muscle_paths(model, domain=domain, **options)
        if path is not None:
            from ..io import atomic_write_text
            atomic_write_text(path, json.dumps({"format": _CACHE_FORMAT, "version": FIT_VERSION,
                                                "key": key, "report": report.to_json()}) + "\n")
    if len(_MEMO) > 32:
        _MEMO.clear()
    _MEMO[key] = report
    return report


def _read_cache(path: Path, key: str) -> PathFitReport | None:
    """The cached report, or None when the file is missing, stale or damaged
    (a cache is never an error: the fit is simply redone and rewritten)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if (data.get("format"), data.get("version"), data.get("key")) != \
                (_CACHE_FORMAT, FIT_VERSION, key):
            return None
        return PathFitReport.from_json(data["report"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
