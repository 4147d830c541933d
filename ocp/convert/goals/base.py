"""What a goal is: a weighted term of the objective.

A goal has a ``weight`` and gives its ``integrand`` at a point — a density
over normalised time s ∈ [0, 1], integrated by the collocation points'
quadrature weights — and, where it has one, a ``terminal`` term of the
motion's global quantities (duration, states at the ends).  The objective is

    Σ_goals weight · ( ∫₀¹ integrand ds + terminal ).

One definition serves every user of the objective: the IPOPT NLP (its exact
derivatives too), the paper's BFGS and its per-point least squares (the
closing forces), and the terms reported in ``metrics.json``.  Integrands are
written in the NLP's scaled units (see :class:`ocp.convert.point.Scales`),
normalised so that a weight of 1 means the same thing on every body.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class End:
    """The motion's global quantities, for terminal terms (CasADi MX)."""
    duration_factor: object                 # T / T_capture
    initial: dict                           # state name -> value at s = 0
    final: dict                             # state name -> value at s = 1
    #: the pose at s = 0 and at s = 1 (nq each), where the coefficients are known
    poses: tuple | None = None
    #: the capture's pose at s = 0 and s = 1, and each coordinate's tracking unit
    capture_poses: tuple | None = None
    q_scale: np.ndarray | None = None
    #: the footprint drift (held coordinates of the contact points in a
    #: phase at that end, less their footprints) at s = 0 and at s = 1,
    #: each None where no phase holds that end; and one collocation point's
    #: share of the integral (1 / N), which weighs each end like a point
    feet: tuple | None = None
    point_weight: float = 0.0


@dataclass(frozen=True)
class Goal:
    weight: float = 1.0
    name: ClassVar[str] = ""
    #: the quantity the goal measures, for documents and reports
    meaning: ClassVar[str] = ""
    #: it measures the motion alone (its value is a constant when the
    #: motion is held: inverse mode)
    of_motion: ClassVar[bool] = False

    def __post_init__(self):
        if not (self.weight >= 0 and self.weight < float("inf")):
            raise ValueError(f"goal '{self.name}': weight must be a finite number ≥ 0, got {self.weight}")

    def integrand(self, pt) -> ca.SX:
        """Density at a point (scaled units); 0 when the goal is terminal only."""
        raw, norm = self.integrand_parts(pt)
        return raw / norm if norm != 1 else raw

    def integrand_parts(self, pt) -> tuple[ca.SX, float]:
        """(raw, normaliser) with integrand = raw / normaliser."""
        return ca.SX(0), 1.0

    def weighted(self, pt) -> ca.SX:
        """weight · integrand, as (weight · raw) / normaliser: one
        association of the product for every user."""
        raw, norm = self.integrand_parts(pt)
        out = raw if self.weight == 1 else self.weight * raw
        return out / norm if norm != 1 else out

    def rows(self, pt):
        """The integrand as a least-squares residual, integrand = ‖rows‖²,
        where it is one (what the closing forces' per-point least squares
        use); None otherwise."""
        parts = self.rows_parts(pt)
        if parts is None:
            return None
        raw, norm = parts
        return raw / np.sqrt(norm) if norm != 1 else raw

    def rows_parts(self, pt):
        """(raw rows, normaliser) with rows = raw / √normaliser, or None."""
        return None

    def terminal(self, end: End):
        """Term of the global quantities, or None."""
        return None
