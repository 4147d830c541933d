"""What a point constraint is: rows of one collocation point, and where they bind.

A constraint gives ``rows`` at a point (a CasADi SX vector of fixed size,
from the point's named quantities), their bounds at every point, which of
them enter the NLP at which points (``active``), and may bound variables
directly (``variable_bounds``: joint ranges on the spline coefficients,
zero ground reaction off the ground).  The transcription stacks the active
rows constraint by constraint, point by point, and can name every row
(:meth:`ocp.convert.transcription.BSplineCollocation.g_lookup`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class PointConstraint:
    name: ClassVar[str] = ""
    meaning: ClassVar[str] = ""
    #: kept by ``hessian: gauss-newton`` (the dynamics rows' curvature is not)
    gauss_newton_curvature: ClassVar[bool] = True
    #: binds when the motion is held (inverse mode); kinematic rows do not,
    #: the motion being data there
    binds_held_motion: ClassVar[bool] = True

    @classmethod
    def from_options(cls, options) -> "PointConstraint | None":
        """The constraint as ``options`` (ConversionOptions) set it, or None
        when they leave it out."""
        return cls()

    def size(self, tr) -> int:
        return 0

    def rows(self, pt) -> ca.SX:
        return ca.SX(0, 1)

    def bounds(self, tr) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper), each (size, N)."""
        z = np.zeros((self.size(tr), tr.N))
        return z, z.copy()

    def active(self, tr) -> np.ndarray:
        """Which rows enter the NLP at which points: bool (size, N)."""
        return np.ones((self.size(tr), tr.N), bool)

    def variable_bounds(self, tr, lo: dict, hi: dict) -> None:
        """Tighten the bounds of x's blocks in place (numbers, block shapes)."""

    def row_label(self, tr, i: int) -> str:
        return str(i)


@dataclass(frozen=True)
class GlobalConstraint:
    """Rows of the whole decision vector (CasADi MX of x's blocks), for what
    ties points together — a state's quadrature.  They enter the NLP after
    the point rows and are differentiated directly."""
    name: ClassVar[str] = ""
    meaning: ClassVar[str] = ""
    binds_held_motion: ClassVar[bool] = True

    def size(self, tr) -> int:
        return 0

    def rows(self, tr, parts) -> ca.MX:
        return ca.MX(0, 1)

    def pointwise(self, tr, parts):
        """(fn, B, kept) when the rows are ``vec(fn.map(n)((B C)ᵀ))[kept]``
        — one SX function of the pose at each of n instants, C the spline
        coefficients — so that their derivatives are taken in SX of C, with
        their true sparsity; None: by AD of :meth:`rows` through x."""
        return None

    def bounds(self, tr) -> tuple[np.ndarray, np.ndarray]:
        z = np.zeros(self.size(tr))
        return z, z.copy()

    def row_label(self, tr, i: int) -> str:
        return str(i)
