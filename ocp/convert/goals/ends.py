"""The motion's first and last poses on the capture's."""
from __future__ import annotations

import casadi as ca

from .base import Goal


class Ends(Goal):
    """Σ over s = 0 and s = 1 of ‖(q(s) − q_capture(s)) / σ_q‖², σ_q as in
    tracking (1 rad, 0.1 m).  Tracking weighs the poses at the collocation
    points, which lie inside the spans, so nothing holds the spline's very
    ends, and a converted window spliced back into its clip jumps there
    (docs/export.md).  A terminal term: the B-spline is clamped, so its end
    poses are its first and last coefficients."""
    name = "ends"
    meaning = "squared distance of the first and last poses from the capture's"
    of_motion = True

    def terminal(self, end):
        if end.poses is None:
            return None
        scale = ca.DM(end.q_scale)
        return sum(ca.sumsqr((q - ca.DM(qc)) / scale) for q, qc in zip(end.poses, end.capture_poses))
