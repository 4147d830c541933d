"""Feet on their footprints between the points where footprints are held."""
from __future__ import annotations

import casadi as ca

from .base import Goal

#: weights.footprint (None) where the footprints are a motion's own (a
#: built-in motion's), and where they come from a capture (detected, or a
#: contact file's, held by the penalty alone): a lower weight there tracks
#: the capture better for a fraction of a millimetre more drift
#: (docs/real_captures.md).
MOTION_FOOTPRINT = 10.0
CAPTURE_FOOTPRINT = 1.0

FOOTPRINT_UNIT_M = 0.01   # drift is penalised per (cm)²


class Footprint(Goal):
    """∫ Σ_in-contact ‖p − footprint‖² / (1 cm)² ds: drift of the contact
    points in contact from their footprints (of a sliding one, its height
    only).  Beside the hard footprint rows
    (one point per span) it keeps a foot still in between; alone it is what
    the paper's unconstrained BFGS can hold footprints with."""
    name = "footprint"
    meaning = "squared drift of the contact points in contact from their footprints, per cm²"
    of_motion = True

    def integrand_parts(self, pt):
        nc = pt.counts.nc
        if not nc:
            return ca.SX(0), 1.0
        # the held mask is 0 or 1, so Σ held·d² = ‖held·d‖²
        drift = ca.sumsqr(pt.footprint_held * (pt.contact_positions - pt.footprint_target))
        return drift, FOOTPRINT_UNIT_M ** 2

    def terminal(self, end):
        """The clip's first and last frames, each weighed like a collocation
        point, where the footprints are free
        (:meth:`.transcription.BSplineCollocation.end_footprint_drift`): the
        points lie inside the spans, and with nothing at the ends the limp's
        first frame had a foot 45 mm off its footprint (docs/scenarios.md,
        "The feet in the written frames")."""
        drifts = [d for d in (end.feet or ()) if d is not None]
        if not drifts:
            return None
        return end.point_weight * sum(ca.sumsqr(d) for d in drifts) / FOOTPRINT_UNIT_M ** 2

    def rows_parts(self, pt):
        return pt.footprint_held * (pt.contact_positions - pt.footprint_target), FOOTPRINT_UNIT_M ** 2
