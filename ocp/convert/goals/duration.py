"""Keeping the duration near the captured one."""
from __future__ import annotations

from .base import Goal


class Duration(Goal):
    """(T / T_capture − 1)², the duration moving only when feasibility needs
    it.  Written as a constant density (the quadrature weights sum to 1)
    rather than as a terminal term: the same value, and every point's block
    then holds the whole objective (measured: a terminal form sent the
    limited-memory solve of the feasible pendulum swing from 286 iterations
    to no convergence in 1000, from round-off alone)."""
    name = "duration"
    meaning = "squared relative change of the duration"
    of_motion = True

    def integrand_parts(self, pt):
        return (pt.duration_factor - 1.0) ** 2, 1.0
