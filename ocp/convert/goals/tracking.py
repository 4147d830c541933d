"""Staying close to the captured motion."""
from __future__ import annotations

import casadi as ca

from .base import Goal


class Tracking(Goal):
    """∫ ‖(q − q_capture) / σ_q‖² ds, σ_q = 1 rad for rotations, 0.1 m for
    translations (the captured pose at the same normalised time)."""
    name = "tracking"
    meaning = "squared distance of the coordinates from the capture's"
    of_motion = True

    def integrand_parts(self, pt):
        return ca.sumsqr(self.rows(pt)), 1.0

    def rows_parts(self, pt):
        return (pt.q - pt.param("q_capture")) / ca.DM(pt.scales.q), 1.0
