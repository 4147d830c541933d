"""A looping built-in motion repeated: the walk's cycle twice in a row.

One gait cycle from right heel strike to the next has the right foot strike
only at its start, so a right step length cannot be measured on it
(:mod:`ocp.analysis.task` counts strikes after the start); two cycles have a
right strike in the middle and two left ones, so both sides' steps are
measured, and their asymmetry (the limp of the paper's Figure 9(b)) too.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ...model.types import Model
from ...physics.skeleton import Skeleton
from ..contacts import ContactPhase
from .clip import BuiltinMotion

#: contact phases of one point that meet at a seam closer than this (in the
#: clip's normalised time) are one phase
_SEAM = 1e-9


def repeated(motion: BuiltinMotion, model: Model, n: int, name: str, description: str) -> BuiltinMotion:
    """``motion`` (a clip whose last frame is its first one moved along)
    ``n`` times in a row.  Each copy starts where the one before ended: its
    coordinates are advanced by last − first frame (the pelvis by a stride;
    the angles by the clip's periodicity residual, a few 1e-5 rad), its
    footprints by the root body's travel over the ground, and a point's
    phase that runs to the end of one copy and one that starts the next
    are one phase (footprint: their mean)."""
    t, q = motion.times, motion.q
    step = q[-1] - q[0]
    travel = _ground_travel(model, motion.coordinates, q[0], q[-1])
    times = np.concatenate([t] + [t[1:] + k * t[-1] for k in range(1, n)])
    frames = np.vstack([q] + [q[1:] + k * step for k in range(1, n)])
    phases: list[ContactPhase] = []
    for k in range(n):
        for ph in motion.contacts:
            fp = tuple(float(v) for v in np.asarray(ph.footprint) + k * travel)
            start, end = (k + ph.start) / n, (k + ph.end) / n
            prior = next((i for i, p in enumerate(phases)
                          if p.point == ph.point and abs(p.end - start) < _SEAM), None)
            if prior is None:
                phases.append(ContactPhase(ph.point, start, end, fp, ph.slides))
            else:
                p = phases[prior]
                mean = tuple(float(v) for v in (np.asarray(p.footprint) + fp) / 2)
                phases[prior] = ContactPhase(p.point, p.start, end, mean, p.slides or ph.slides)
    return BuiltinMotion(name, description, motion.coordinates, times, frames,
                         tuple(sorted(phases, key=lambda p: (p.start, p.point))), motion.balance_over)


def _ground_travel(model: Model, coordinates, q0, q1) -> np.ndarray:
    """How far the root body moves along the ground (x, 0, z) from pose q0 to q1."""
    sk = Skeleton(model)
    root = next(j.child.body for j in model.joints if j.parent.body == "ground")
    origin = ca.Function("origin", [sk.q], [sk.point_position(sk.body_poses(sk.q), root, (0.0, 0.0, 0.0))])
    order = [list(coordinates).index(c) for c in sk.coordinates]
    a, b = (np.asarray(origin(np.asarray(v)[order])).ravel() for v in (q0, q1))
    d = b - a
    d[1] = 0.0
    return d
