"""Inverse dynamics by a recursive Newton–Euler pass, with external loads.

``τ = ID(q, q̇, q̈)`` is the generalized force that must act along +q for the
body to follow the motion: OpenSim's convention, τ = M q̈ + C − G − Jᵀ F_ext.
The forward pass is :meth:`Skeleton.body_states`; the backward pass here
accumulates, from the leaves to the root, the wrench each subtree needs
(inertial minus gravity minus applied loads, about the subtree's joint
origin) and projects it on the joint's partial velocities.  A coordinate that
drives several joints (through a coupler) collects from all of them.

Loads are small frozen objects whose numbers may be CasADi expressions of
other decision variables (contact forces, spring parameters).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, Union

import casadi as ca

from ..errors import ModelError
from ..model.types import GROUND
from .skeleton import BodyState, Skeleton
from .spatial import inertia_matrix, vec


@dataclass(frozen=True)
class PointForce:
    """A force on ``body`` acting at ``point``.  ``in_ground`` says whether the
    point is given in ground coordinates (a centre of pressure) or in the body
    frame.  The force is always in ground."""
    body: str
    point: object
    force: object
    in_ground: bool = False


@dataclass(frozen=True)
class BodyTorque:
    """A free torque on ``body`` (ground axes)."""
    body: str
    torque: object


@dataclass(frozen=True)
class Spring:
    """A linear spring–damper between a point on ``body`` and a point on
    ``other`` (``other`` = "ground": ``other_point`` is a ground anchor).

    Tension ``k (L − L0) + c L̇`` pulls the two ends together when positive.
    """
    body: str
    point: Sequence[float]
    other: str
    other_point: Sequence[float]
    stiffness: float
    rest_length: float = 0.0
    damping: float = 0.0


Load = Union[PointForce, BodyTorque, Spring]


def spring_forces(spring: Spring, states: dict[str, BodyState]) -> tuple[PointForce, PointForce]:
    a = states[spring.body]
    b = states[spring.other]
    pa, pb = a.point(spring.point), b.point(spring.other_point)
    d = pb - pa
    length = ca.sqrt(ca.sumsqr(d) + 1e-12)
    u = d / length
    speed = ca.dot(b.point_velocity(spring.other_point) - a.point_velocity(spring.point), u)
    tension = spring.stiffness * (length - spring.rest_length) + spring.damping * speed
    return (PointForce(spring.body, pa, tension * u, in_ground=True),
            PointForce(spring.other, pb, -tension * u, in_ground=True))


def _applied(loads: Sequence[Load], states: dict[str, BodyState], bodies: set[str]):
    """Per body: total applied force and moment about the body origin (ground)."""
    force = {b: ca.SX.zeros(3, 1) for b in bodies}
    moment = {b: ca.SX.zeros(3, 1) for b in bodies}
    expanded: list = []
    for load in loads:
        if isinstance(load, Spring):
            expanded.extend(spring_forces(load, states))
        else:
            expanded.append(load)
    for load in expanded:
        if load.body == GROUND:
            continue
        if load.body not in force:
            raise ModelError(f"load acts on unknown body '{load.body}'")
        s = states[load.body]
        if isinstance(load, PointForce):
            f = vec(load.force) if not isinstance(load.force, ca.SX) else load.force
            p = (vec(load.point) if not isinstance(load.point, ca.SX) else load.point)
            p = p if load.in_ground else s.point(load.point)
            force[load.body] = force[load.body] + f
            moment[load.body] = moment[load.body] + ca.cross(p - s.p, f)
        elif isinstance(load, BodyTorque):
            t = vec(load.torque) if not isinstance(load.torque, ca.SX) else load.torque
            moment[load.body] = moment[load.body] + t
        else:  # pragma: no cover - the Load union is closed
            raise TypeError(load)
    return force, moment


def body_wrenches(sk: Skeleton, states: dict[str, BodyState], gravity, loads: Sequence[Load] = ()):
    """Net wrench each body needs (inertia − gravity − applied), about its origin."""
    g = vec(gravity)
    bodies = set(sk.bodies)
    f_app, m_app = _applied(loads, states, bodies)
    force, moment = {}, {}
    for b in sk.model.bodies:
        s = states[b.name]
        rc = ca.mtimes(s.R, vec(b.mass_center))
        a_c = s.a + ca.cross(s.alpha, rc) + ca.cross(s.omega, ca.cross(s.omega, rc))
        I_g = ca.mtimes([s.R, ca.SX(ca.DM(inertia_matrix(b.inertia))), s.R.T])
        f = b.mass * (a_c - g) - f_app[b.name]
        m_c = ca.mtimes(I_g, s.alpha) + ca.cross(s.omega, ca.mtimes(I_g, s.omega))
        force[b.name] = f
        moment[b.name] = m_c + ca.cross(rc, b.mass * (a_c - g)) - m_app[b.name]
    return force, moment


def inverse_dynamics_expr(sk: Skeleton, loads: Sequence[Load] = (), gravity=None) -> ca.SX:
    """τ as an expression of the skeleton's own symbols ``sk.q, sk.qd, sk.qdd``
    (and of any symbols inside ``loads``)."""
    g = sk.model.gravity if gravity is None else gravity
    states = sk.body_states(sk.q, sk.qd, sk.qdd)
    force, moment = body_wrenches(sk, states, g, loads)
    # Backward pass: subtree wrench about each body's origin.
    sub_f = dict(force)
    sub_m = dict(moment)
    tau = ca.SX.zeros(sk.nq, 1)
    for joint in reversed(sk.model.joints):
        child, parent = joint.child.body, joint.parent.body
        J_w, J_v = sk.joint_partials(joint)
        tau = tau + ca.mtimes(J_w.T, sub_m[child]) + ca.mtimes(J_v.T, sub_f[child])
        if parent != GROUND:
            r = states[child].p - states[parent].p
            sub_f[parent] = sub_f[parent] + sub_f[child]
            sub_m[parent] = sub_m[parent] + sub_m[child] + ca.cross(r, sub_f[child])
    return tau


def inverse_dynamics_function(sk: Skeleton, gravity=None, name: str = "inverse_dynamics") -> ca.Function:
    """casadi.Function ``(q, qd, qdd) -> tau`` without external loads."""
    tau = inverse_dynamics_expr(sk, (), gravity)
    return ca.Function(name, [sk.q, sk.qd, sk.qdd], [tau], ["q", "qd", "qdd"], ["tau"])


def ground_wrench_expr(sk: Skeleton, loads: Sequence[Load] = (), gravity=None) -> tuple[ca.SX, ca.SX]:
    """Net external wrench (force, moment about the ground origin) that the
    environment — the ground — must supply for the motion, given the other
    loads.  Expressions of ``sk.q, sk.qd, sk.qdd``."""
    g = sk.model.gravity if gravity is None else gravity
    states = sk.body_states(sk.q, sk.qd, sk.qdd)
    force, moment = body_wrenches(sk, states, g, loads)
    F = ca.SX.zeros(3, 1)
    M = ca.SX.zeros(3, 1)
    for b in sk.bodies:
        F = F + force[b]
        M = M + moment[b] + ca.cross(states[b].p, force[b])
    return F, M
