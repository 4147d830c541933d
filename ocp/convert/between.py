"""Between the collocation points: where the feet are checked too.

The point rows hold at the collocation points only, which lie inside the
spline's spans, and between them the spline is free to do what no row sees:
a converted walking2.c3d put a toe 42 mm below the floor in its first span,
the limping walk 42 mm at its first frame, where every collocation point
had it on or above the ground (docs/scenarios.md, "The feet in the written
frames").  A contact point's height is a function of the motion alone, and
cheap: so at every span's ends and middle — the check points — every contact
point of the model near the floor is kept out of it too
(:class:`~ocp.convert.constraints.clearance.BetweenClearance`).  Nothing else
is evaluated there: no dynamics, no per-point variables.

The rows are a function of each check point's pose q = B(s) C alone, so
their derivatives are taken per check point by q and chained through the
basis — as the collocation points' blocks are (ocp.convert.assembly) —
instead of by AD through the whole decision vector (measured: 165 ms a
Hessian evaluation on walking2's 12 spans that way).
"""
from __future__ import annotations

import casadi as ca
import numpy as np


#: a contact point higher than this above the ground in the capture, at a
#: check point, is not checked there (its swing cannot bring it down to the
#: floor between two collocation points)
CHECK_BAND_M = 0.10
#: check points per span (its start and its middle): 40 ms apart at the
#: default knot spacing (four a span were no better: docs/scenarios.md)
PER_SPAN = 2


class CheckPoints:
    """The spans' ends and middles, and the heights of the model's contact
    points there as a function of the pose."""

    def __init__(self, tr):
        self.s = np.linspace(0.0, 1.0, PER_SPAN * tr.basis.n_spans + 1)
        self.n = len(self.s)
        # sparse: each check point sees the 4 coefficients of its span, not all
        self.B = ca.sparsify(ca.DM(tr.basis.matrix(self.s)))
        model, sk = tr.model, tr.sk
        self.n_feet = len(model.contact_points)
        q = ca.SX.sym("q", sk.nq)
        poses = sk.body_poses(q)
        h = ca.vertcat(*[sk.point_position(poses, c.body, c.location)[1] for c in model.contact_points]) \
            if self.n_feet else ca.SX(0, 1)
        self.height = ca.Function("check_height", [q], [h])
        self._rows = None

    def rows(self, tr) -> np.ndarray:
        """(n_feet × n) where a contact point is checked: in one of its
        contact phases, or lower than CHECK_BAND_M above the plane in the
        capture.  A foot far above the floor cannot reach it between two
        points.  Points in contact count whatever holds their footprints:
        left to its fixed footprints' rows, the 30° slope walk's feet sank
        9.7 mm between them (checked, 1.9 mm; it costs the front kick 4
        iterations of 18)."""
        if self._rows is None:
            names = [c.name for c in tr.model.contact_points]
            on = np.zeros((self.n_feet, self.n), bool)
            for ph in tr.problem.contacts:
                on[names.index(ph.point)] |= (self.s >= ph.start) & (self.s <= ph.end)
            low = np.asarray(self.height.map(self.n)(self.poses(ca.DM(tr.capture_coefficients)))) \
                < tr.problem.options.contact.ground_height_m + CHECK_BAND_M
            self._rows = low | on
        return self._rows

    def poses(self, C) -> ca.MX:
        """(nq × n) the pose at every check point, linear in C."""
        return ca.mtimes(self.B, C).T

    def heights(self, C) -> ca.MX:
        """(n_feet × n) the height of every contact point of the model."""
        return self.height.map(self.n)(self.poses(C))
