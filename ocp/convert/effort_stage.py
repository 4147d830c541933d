"""Inverse mode's effort stage: the muscles' share, resolved.

Inverse mode minimises the residual τ_ext (weight 1e6) with the effort goal
(1e-5) as the tie-break: per point by least squares, that is exact at any
ratio.  With states linking the points (activation dynamics) it is one NLP
solved to IPOPT's tolerance, and what the effort decides — how the joint
torques are split among the muscles — moves the objective by less than a
billionth of it: IPOPT stops with the split unresolved (activations twice
MocoInverse's on the Moco 3D example, docs/comparisons.md).  So a second,
warm-started solve holds τ_ext where the first put it and scales the
objective by 1 / the effort's weight: the residual term is then a constant,
and the effort is what IPOPT's tolerance judges.
"""
from __future__ import annotations

import numpy as np


def effort_weight(tr) -> float:
    return float(next((g.weight for g in tr.goals if g.name == "effort"), 0.0))


def resolves_effort(tr) -> bool:
    """An inverse NLP (motion held) whose states link its points, with an effort goal."""
    return bool(tr.held_motion and tr.states and effort_weight(tr) > 0)


def effort_scaling(tr) -> float:
    """IPOPT's objective scaling in the effort stage: the effort at weight 1."""
    return 1.0 / effort_weight(tr)


def held_forces_bounds(tr, x, lbx, ubx) -> tuple[np.ndarray, np.ndarray]:
    """``lbx``, ``ubx`` with τ_ext (the layout's block "e") fixed at its values in ``x``."""
    L = tr.layout
    lo, hi = L.split(np.array(lbx, float)), L.split(np.array(ubx, float))
    tau = L.split(np.asarray(x, float).ravel())["e"]
    lo["e"][:] = tau
    hi["e"][:] = tau
    return L.join(lo), L.join(hi)
