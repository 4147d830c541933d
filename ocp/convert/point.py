"""One collocation point, named: what goals, constraints and states read.

The transcription makes a :class:`Point` from symbolic vectors — the point's
local vector ``y`` (its motion, forces and states, laid out by
:attr:`PointSpace.y`) and its parameters ``pp`` (data that varies by point:
captured pose, footprints, quadrature weight, muscle force scales, measured
loads) — and every part of the problem reads from it by name.  Quantities
come scaled as the NLP's variables are (τ_ext by body weight × height,
ground reactions by body weight); :attr:`PointSpace.scales` converts.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
import casadi as ca
import numpy as np

from .layout import Layout


@dataclass(frozen=True)
class Scales:
    """How the NLP's variables are scaled: τ (per coordinate: body weight ×
    height for rotations, body weight for translations), ground reactions
    (body weight), and the tracking unit of each coordinate (1 rad, 0.1 m)."""
    tau: np.ndarray
    q: np.ndarray
    weight: float
    height: float


@dataclass(frozen=True)
class Counts:
    nq: int
    nm: int
    na: int
    nc: int
    ne: int
    nl: int = 0


@dataclass(frozen=True)
class PointSpace:
    """Everything a point needs that does not change from point to point."""
    y: Layout
    pp: Layout
    scales: Scales
    counts: Counts
    physics: ca.Function          # ocp.convert.pointwise.PointPhysics.function
    states: tuple = ()            # ocp.convert.states.State objects

    def point(self, y, pp) -> "Point":
        return Point(self, y, pp)

    def symbols(self) -> tuple[ca.SX, ca.SX]:
        return ca.SX.sym("y", self.y.n), ca.SX.sym("pp", self.pp.n)


class Point:
    """Named views of one point's ``y`` and ``pp`` (CasADi SX)."""

    def __init__(self, space: PointSpace, y, pp):
        self.space = space
        self.y_vector, self.pp_vector = y, pp
        self.y = space.y.split_sym(y)
        self.pp = space.pp.split_sym(pp)
        self.scales, self.counts = space.scales, space.counts

    # ---------------------------------------------------------------- motion
    @property
    def q(self):
        return self.y["q"]

    @property
    def qd(self):
        return self.y["qd"]

    @property
    def qdd(self):
        return self.y["qdd"]

    @property
    def duration_factor(self):
        """T / T_capture."""
        return self.y["T"]

    # ---------------------------------------------------------------- forces
    @property
    def excitation(self):
        """What the muscles are driven by: the activation itself, or the
        excitation of an activation-dynamics state."""
        for s in self.space.states:
            if s.drives_muscles:
                return s.control(self)
        return self.y["a"]

    @property
    def activation(self):
        return self.physics_inputs["a"]

    @property
    def controls(self):
        return self.y["u"]

    @property
    def tau_ext(self):
        """τ_ext (scaled); on the root coordinates the balance term s."""
        return self.y["e"]

    @property
    def ground_reaction(self):
        """Ground reaction at each contact point, xyz, in body weights."""
        return self.y["lam"]

    def param(self, name: str):
        return self.pp[name]

    @property
    def weight(self):
        """Quadrature weight of the point on normalised time."""
        return self.pp["w"]

    @property
    def in_contact(self):
        """1 for each contact point on the ground at this point, else 0."""
        return self.pp["in_contact"]

    @property
    def footprint_held(self):
        """(3·nc) 1 for each footprint coordinate held: x, y, z of a contact
        point in contact, only y (its height) when it slides."""
        on, sl = self.in_contact, self.pp["slides"]
        return ca.vertcat(*[v for k in range(on.numel())
                            for v in (on[k] * (1 - sl[k]), on[k], on[k] * (1 - sl[k]))])

    @property
    def footprint_target(self):
        """Where each contact point in contact must be (3·nc): the free
        footprint variables, or the given footprints."""
        return self.y["fp"] if "fp" in self.y else self.pp["fp"]

    def state(self, name: str):
        return self.y[name]

    # ---------------------------------------------------------------- physics
    @cached_property
    def physics_inputs(self) -> dict:
        """Inputs of the point's physics in SI units; states change them
        (activation dynamics sets ``a``, fatigue scales ``scale``)."""
        sc = self.scales
        inputs = {"q": self.q, "qd": self.qd, "qdd": self.qdd,
                  "a": self.y["a"] if "a" in self.y else None, "u": self.controls,
                  "tau_ext": self.tau_ext * ca.DM(sc.tau), "lam": self.ground_reaction * sc.weight,
                  "ext": self.pp["ext"], "scale": self.pp["scale"], "body_load": self.pp["body_load"]}
        for s in self.space.states:
            inputs = s.apply(self, inputs)
        return inputs

    @cached_property
    def _physics(self):
        i = self.physics_inputs
        return self.space.physics(i["q"], i["qd"], i["qdd"], i["a"], i["u"], i["tau_ext"], i["lam"],
                                  i["ext"], i["scale"], i["body_load"])

    @property
    def dynamics_residual(self):
        """ID − A·f − B·u − τ_ext in SI units (nq)."""
        return self._physics[0]

    @property
    def muscle_forces(self):
        return self._physics[1]

    @property
    def contact_positions(self):
        """Ground positions of the contact points (3·nc), metres."""
        return self._physics[2]

    def contact_position(self, k: int):
        return self.contact_positions[3 * k:3 * k + 3]

    @property
    def foot_points(self):
        """Ground positions of every contact point of the model (3·n), in
        the model's order — those that never touch the ground too."""
        return self._physics[3]

