"""Fitting domains: the box of coordinate values a fit is made and
validated over."""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ...errors import ModelError
from ...model.types import Model
from .geometry import check_samples

TRANSLATION_HALF_RANGE = 1.0   # m about the default: the default domain of a translation
DOMAIN_GRID = 0.01             # rad or m: fit_for_motion rounds its domain outward to this grid

Domain = dict[str, tuple[float, float]]


def sane_range(model: Model, name: str) -> tuple[float, float]:
    c = model.coordinate(name)
    lo, hi = c.range
    if model.is_length(name):
        return (max(lo, c.default_value - TRANSLATION_HALF_RANGE),
                min(hi, c.default_value + TRANSLATION_HALF_RANGE))
    return max(lo, -math.pi), min(hi, math.pi)


def default_domain(model: Model) -> Domain:
    """Each independent coordinate's range, clipped to ±π (rotations) or to
    ±``TRANSLATION_HALF_RANGE`` about the default (translations)."""
    return {n: sane_range(model, n) for n in model.independent_coordinates}


def motion_domain(model: Model, q_samples, margin_rad: float = 0.35,
                  margin_m: float = 0.05) -> Domain:
    """The range of a captured motion (``q_samples`` (n, nq), independent
    coordinates in the model's order) widened by a margin (radians for
    rotational, metres for translational coordinates) and clipped to the
    default domain (:func:`default_domain`)."""
    Q = check_samples(model, q_samples, "q_samples")
    out: Domain = {}
    for j, name in enumerate(model.independent_coordinates):
        margin = margin_m if model.is_length(name) else margin_rad
        rlo, rhi = sane_range(model, name)
        lo = float(np.clip(Q[:, j].min() - margin, rlo, rhi))
        hi = float(np.clip(Q[:, j].max() + margin, rlo, rhi))
        if hi <= lo:   # the motion lies wholly outside the range: use the nearest edge band
            lo, hi = (rhi - 2 * margin, rhi) if Q[:, j].min() > rhi else (rlo, rlo + 2 * margin)
        out[name] = (lo, hi)
    return out


def full_domain(model: Model, domain: Mapping[str, tuple[float, float]] | None) -> Domain:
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


def rounded_domain(model: Model, domain: Domain) -> Domain:
    out = {}
    for name, (lo, hi) in domain.items():
        rlo, rhi = sane_range(model, name)
        # the 1e-9 keeps a bound already on the grid (up to rounding) where it is
        k_lo, k_hi = math.floor(lo / DOMAIN_GRID + 1e-9), math.ceil(hi / DOMAIN_GRID - 1e-9)
        out[name] = (max(rlo, round(k_lo * DOMAIN_GRID, 12)),
                     min(rhi, round(k_hi * DOMAIN_GRID, 12)))
    return out
