"""Points off the ground stay above it: no penetration."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .base import GlobalConstraint, PointConstraint
from .footprints import Footprints


@dataclass(frozen=True)
class _AbovePlane:
    """The plane a clearance keeps points above: the ground's height and the
    clearance asked (``contact.ground_height_m``, ``clearance_m``); none
    without ``contact.ground_clearance``."""
    ground_height_m: float = 0.0
    clearance_m: float = 0.0

    @classmethod
    def from_options(cls, options):
        c = options.contact
        return cls(c.ground_height_m, c.clearance_m) if c.ground_clearance else None


@dataclass(frozen=True)
class GroundClearance(_AbovePlane, PointConstraint):
    """y ≥ ground + clearance for every contact point of the model that is
    off the ground, at every collocation point (points in contact are held
    by their footprints instead, unless these are a penalty only).  Without it a weakened kick was measured
    putting the swing toe 9 cm below the floor, a limping walk 3 cm.  The
    motion being data when it is held, the rows do not bind in inverse
    mode."""
    name = "ground_clearance"
    meaning = "contact points off the ground at or above the ground plane"
    binds_held_motion = False

    def size(self, tr) -> int:
        return len(tr.model.contact_points)

    def rows(self, pt):
        return pt.foot_points[1::3]

    def bounds(self, tr):
        n = self.size(tr)
        return (np.full((n, tr.N), self.ground_height_m + self.clearance_m), np.full((n, tr.N), np.inf))

    def active(self, tr) -> np.ndarray:
        """Off the ground: never touching, or outside its contact phases;
        with ``footprints: penalty`` every point always (nothing else holds
        a point in contact out of the floor), with ``free`` also in contact
        between the points where its footprint is a row."""
        names = [c.name for c in tr.model.contact_points]
        out = np.ones((len(names), tr.N), bool)
        footprints = tr.problem.options.contact.footprints
        if footprints == "penalty":
            return out
        # free footprints are rows at one point per span only (Footprints):
        # in between, a point in contact is kept out of the floor here
        between = ~Footprints().held_points(tr) if footprints == "free" else np.zeros(tr.N, bool)
        for k, name in enumerate(tr.contact_points):
            out[names.index(name)] = ~tr.active[:, k] | between
        return out

    def row_label(self, tr, i: int) -> str:
        return f"{tr.model.contact_points[i].name}.y"


#: how far below the ground a contact point may dip at a check point: held
#: exactly there, the front kick's support foot (0.25 mm under the plane
#: between its footprint rows, as made) bound its spline everywhere: 18 → 78
#: iterations, tracking 0.08° → 0.94° RMS
BETWEEN_TOLERANCE_M = 0.002


@dataclass(frozen=True)
class BetweenClearance(_AbovePlane, GlobalConstraint):
    """y ≥ ground + clearance − BETWEEN_TOLERANCE_M at the check points
    between the collocation points (ocp.convert.between) for each contact
    point near the floor there (:meth:`CheckPoints.rows`) — touching or
    not: a point in contact is held on the ground by its footprint at the
    points, and may not sink in between either."""
    name = "ground_clearance_between"
    meaning = "contact points at or above the ground plane between the collocation points"
    binds_held_motion = False

    def _selection(self, tr) -> list[int]:
        """Indices into vec(heights) (n_feet × n) of the checked rows."""
        return np.flatnonzero(tr.check_points.rows(tr).T.ravel()).tolist()

    def size(self, tr) -> int:
        return len(self._selection(tr))

    def rows(self, tr, parts):
        return ca.vec(tr.check_points.heights(parts["C"]))[self._selection(tr)]

    def pointwise(self, tr, parts):
        """(the rows as one function of a check point's pose, the basis at
        the check points, the rows kept): the derivatives are taken in SX
        of the coefficients (ocp.convert.assembly.global_jacobian)."""
        chk = tr.check_points
        return chk.height, chk.B, self._selection(tr)

    def bounds(self, tr):
        n = self.size(tr)
        return np.full(n, self.ground_height_m + self.clearance_m - BETWEEN_TOLERANCE_M), np.full(n, np.inf)

    def row_label(self, tr, i: int) -> str:
        chk = tr.check_points
        j, k = divmod(self._selection(tr)[i], chk.n_feet)
        return f"{tr.model.contact_points[k].name}.y at s = {chk.s[j]:.3f}"
