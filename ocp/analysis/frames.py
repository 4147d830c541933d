"""The feet in the written motion: what motion.mot shows between the
collocation points.

The conversion's rows and goals hold at the collocation points, which lie
inside the spline's spans; ``ground_penetration_max_m`` is measured there.
The written motion samples the spline at 100 frames a second, the clip's
first and last instants among them, and there a foot can do what no row
sees: a converted walk whose feet sat within 0.1 mm of their footprints at
every collocation point slid 54 mm between them, and a contact point stood
42 mm below the floor at the first frame.  These numbers say so:

- ``ground_penetration_frames_max_m``: how deep the lowest contact point of
  the model goes below the ground plane at any frame;
- ``footprint_drift_frames_max_m``: the farthest a contact point in a held
  (not sliding) phase moves along the ground from its mean position over
  the frames of that phase.

Both ``None`` without contact points.
"""
from __future__ import annotations

import numpy as np

from ..model.types import Model
from ..physics.skeleton import Skeleton
from .task import point_tracks

#: motion.mot's sampling (ocp.study.record.motion_table)
FRAMES_PER_S = 100


def frame_times(sol) -> np.ndarray:
    n = max(2, int(round(sol.duration * FRAMES_PER_S)) + 1)
    return sol.trajectory().times(n)


def frame_feet(model: Model, sol, phases=()) -> dict:
    """The two numbers of the module doc; ``phases`` the problem's contact
    phases (point, start, end on normalised time, slides)."""
    out = {"ground_penetration_frames_max_m": None, "footprint_drift_frames_max_m": None}
    names = list(sol.foot_points)
    if not names:
        return out
    t = frame_times(sol)
    q = sol.trajectory().q(t)
    pos = point_tracks(Skeleton(model), sol, names, q)         # each (n, 3)
    lowest = min(float(np.min(p[:, 1])) for p in pos)
    out["ground_penetration_frames_max_m"] = max(0.0, float(sol.ground_height) - lowest)
    s = (t - t[0]) / (t[-1] - t[0])
    drift = []
    for ph in phases:
        if ph.slides or ph.point not in names:
            continue
        on = (s >= ph.start) & (s <= ph.end)
        if on.sum() < 2:
            continue
        xz = pos[names.index(ph.point)][on][:, [0, 2]]
        drift.append(float(np.max(np.linalg.norm(xz - xz.mean(axis=0), axis=1))))
    out["footprint_drift_frames_max_m"] = max(drift) if drift else None
    return out
