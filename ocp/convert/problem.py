"""What a conversion is asked to do, independent of how it is solved.

A :class:`ConversionProblem` holds the (possibly changed) body model, the
captured motion as B-splines over the model's independent coordinates, the
foot contact phases with their footprints, extra loads (springs) and the
gravity vector.  :meth:`ConversionProblem.checked` validates it once —
names, ranges, NaNs, phase times — and every solver starts from a checked
problem.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import OcpError
from ..body.changes import ExternalForceSpec
from ..model.types import GROUND, Model
from ..model.validate import validate_model
from ..motion.bspline import SplineTrajectory
from ..motion.contacts import ContactPhase
from ..physics.dynamics import Spring
from .options import ConversionOptions
from .states.fatigue import FatigueState


#: How far from the ground plane a footprint (a contact point on the ground)
#: may be: captures put feet a few centimetres off; more is a wrong phase.
MAX_FOOTPRINT_HEIGHT_M = 0.2


@dataclass(frozen=True)
class ConversionProblem:
    model: Model
    capture: SplineTrajectory
    contacts: tuple[ContactPhase, ...] = ()
    springs: tuple[Spring, ...] = ()
    gravity: tuple[float, float, float] | None = None
    options: ConversionOptions = field(default_factory=ConversionOptions)
    loads: tuple[ExternalForceSpec, ...] = ()   # forces on body points (ocp.body), in the capture's time
    name: str = "conversion"

    @property
    def gravity_vector(self) -> tuple[float, float, float]:
        return tuple(self.model.gravity if self.gravity is None else self.gravity)

    @property
    def root_coordinates(self) -> tuple[str, ...]:
        """Coordinates of the joint(s) attaching the body to ground: their
        residual generalized force is the balance term s."""
        names = set()
        for j in self.model.joints:
            if j.parent.body == GROUND:
                names.update(j.coordinates)
        return tuple(c for c in self.model.independent_coordinates if c in names)

    def checked(self) -> "ConversionProblem":
        src = self.name
        validate_model(self.model)
        coords = self.model.independent_coordinates
        if tuple(self.capture.names) != tuple(coords):
            missing = [c for c in coords if c not in self.capture.names]
            extra = [c for c in self.capture.names if c not in coords]
            raise OcpError("captured motion does not match the model's coordinates"
                           + (f"; missing: {', '.join(missing)}" if missing else "")
                           + (f"; not in the model: {', '.join(extra)}" if extra else "")
                           + ("; order differs" if not missing and not extra else ""), source=src)
        if not np.all(np.isfinite(self.capture.coefficients)) or not np.isfinite(self.capture.duration):
            raise OcpError("captured motion contains NaN or infinite values", source=src)
        if self.capture.duration <= 0:
            raise OcpError("captured motion has no duration", source=src)
        points = {c.name for c in self.model.contact_points}
        for k, ph in enumerate(self.contacts):
            if ph.point not in points:
                raise OcpError(f"unknown contact point '{ph.point}'; the model has: "
                               f"{', '.join(sorted(points)) or 'none'}", source=src,
                               where=f"contacts[{k}]")
            if not (0.0 <= ph.start < ph.end <= 1.0):
                raise OcpError(f"contact phase must satisfy 0 ≤ start < end ≤ 1 (normalised time), "
                               f"got {ph.start}..{ph.end}", source=src, where=f"contacts[{k}]")
            if not np.all(np.isfinite(ph.footprint)):
                raise OcpError("footprint is not finite", source=src, where=f"contacts[{k}]")
            height = ph.footprint[1] - self.options.contact.ground_height_m
            if abs(height) > MAX_FOOTPRINT_HEIGHT_M:
                raise OcpError(f"the footprint of '{ph.point}' is {height:+.3g} m from the ground "
                               f"plane (y = {self.options.contact.ground_height_m:g} m); a point in "
                               f"contact is on the ground (within {MAX_FOOTPRINT_HEIGHT_M} m)",
                               source=src, where=f"contacts[{k}]")
        for k, ph in enumerate(self.contacts):
            for j, other in enumerate(self.contacts[:k]):
                if other.point == ph.point and ph.start < other.end and other.start < ph.end:
                    raise OcpError(f"phases {j} and {k} of '{ph.point}' overlap (normalised "
                                   f"{other.start:.3g}–{other.end:.3g} and {ph.start:.3g}–"
                                   f"{ph.end:.3g}); a point is on the ground once at a time",
                                   source=src, where=f"contacts[{k}]")
        bodies = {b.name for b in self.model.bodies} | {GROUND}
        for k, sp in enumerate(self.springs):
            for b in (sp.body, sp.other):
                if b not in bodies:
                    raise OcpError(f"spring attached to unknown body '{b}'", source=src,
                                   where=f"springs[{k}]")
        for k, ld in enumerate(self.loads):
            if ld.body not in bodies:
                raise OcpError(f"external force on unknown body '{ld.body}'", source=src,
                               where=f"loads[{k}]")
        g = np.asarray(self.gravity_vector, float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise OcpError("gravity must be three finite numbers", source=src)
        if self.options.fatigue is not None:   # selectors and initial state against the model
            FatigueState(self.options.fatigue).check(self.model)
        return self

    def with_model(self, model: Model) -> "ConversionProblem":
        return replace(self, model=model)
