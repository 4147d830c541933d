"""Kinematics of the body tree as CasADi expressions.

A :class:`Skeleton` is built once per model.  Its generalized coordinates are
the model's *independent* coordinates; coordinates set by a
CoordinateCouplerConstraint (Rajagopal's patella ``knee_angle_*_beta``) are
resolved as functions of them, so every expression is already
constraint-consistent and its derivatives carry the chain rule.

Joint transforms follow OpenSim's CustomJoint exactly:
``X_PB = X_PF · X_FM(q) · X_BM⁻¹`` with ``R_FM`` the product of the rotation
axes in order (each about its axis in the frame left by the previous ones,
i.e. body-fixed) and ``p_FM`` the sum of the translation axes, expressed in F.

All spatial quantities are in ground and refer to body *origins*.  Velocities
and accelerations come from a recursive pass over the tree: each joint adds
its relative angular and linear velocity (time derivatives of its own small
transform, taken by forward-mode AD with respect to its coordinates only) to
the parent's motion, with the Coriolis and centripetal terms of the moving
parent frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Mapping

import casadi as ca
import numpy as np

from ..errors import ModelError
from ..model.types import GROUND, Joint, Model
from .spatial import (Frame, axis_angle, compose, constant_frame, identity_frame, inertia_matrix,
                      invert, skew, vec)


@dataclass(frozen=True)
class BodyState:
    """Pose and motion of a body frame, all in ground, at the body origin."""
    R: ca.SX
    p: ca.SX
    omega: ca.SX
    v: ca.SX
    alpha: ca.SX
    a: ca.SX

    def point(self, local) -> ca.SX:
        return self.p + ca.mtimes(self.R, vec(local))

    def point_velocity(self, local) -> ca.SX:
        r = ca.mtimes(self.R, vec(local))
        return self.v + ca.cross(self.omega, r)

    def point_acceleration(self, local) -> ca.SX:
        r = ca.mtimes(self.R, vec(local))
        return self.a + ca.cross(self.alpha, r) + ca.cross(self.omega, ca.cross(self.omega, r))


def _ddt(expr: ca.SX, q: ca.SX, qd: ca.SX, qdd: ca.SX | None = None) -> ca.SX:
    """Total time derivative of expr(q, qd) along (qd, qdd)."""
    out = ca.jtimes(expr, q, qd)
    if qdd is not None and ca.depends_on(expr, qd):
        out = out + ca.jtimes(expr, qd, qdd)
    return out


class Skeleton:
    """Symbolic kinematics of a :class:`~ocp.model.types.Model`."""

    def __init__(self, model: Model):
        self.model = model
        self.coordinates: tuple[str, ...] = model.independent_coordinates
        self.nq = len(self.coordinates)
        self._index = {n: i for i, n in enumerate(self.coordinates)}
        self.bodies: tuple[str, ...] = tuple(b.name for b in model.bodies)
        self._check_tree()
        # Primitive symbols used to build every Function of this skeleton.
        self.q = ca.SX.sym("q", self.nq)
        self.qd = ca.SX.sym("qd", self.nq)
        self.qdd = ca.SX.sym("qdd", self.nq)

    # ------------------------------------------------------------ structure
    def _check_tree(self) -> None:
        seen = {GROUND}
        for joint in self.model.joints:
            if joint.parent.body not in seen:
                raise ModelError(f"joint's parent body '{joint.parent.body}' is not defined before "
                                 f"its child '{joint.child.body}' (bodies must be in tree order)",
                                 source=self.model.name, where=f"joint {joint.name}")
            seen.add(joint.child.body)
        for c in self.model.couplers:
            for name in c.independent:
                if name not in self._index and name not in self.model.dependent_coordinates:
                    raise ModelError(f"coupler uses unknown coordinate '{name}'",
                                     source=self.model.name, where=f"constraint {c.name}")

    def index(self, coordinate: str) -> int:
        try:
            return self._index[coordinate]
        except KeyError:
            raise ModelError(f"'{coordinate}' is not an independent coordinate of the model",
                             source=self.model.name) from None

    @cached_property
    def parent_of(self) -> dict[str, str]:
        return {j.child.body: j.parent.body for j in self.model.joints}

    # ------------------------------------------------------------ positions
    def coordinate_values(self, q) -> dict[str, ca.SX]:
        """Values of all coordinates (dependent ones through their couplers)."""
        values: dict[str, ca.SX] = {n: q[i] for i, n in enumerate(self.coordinates)}
        pending = list(self.model.couplers)
        while pending:
            progressed = False
            for c in list(pending):
                if all(n in values for n in c.independent):
                    values[c.dependent] = c.scale_factor * c.function(*[values[n] for n in c.independent])
                    pending.remove(c)
                    progressed = True
            if not progressed:
                raise ModelError("coordinate couplers form a cycle",
                                 source=self.model.name,
                                 where=", ".join(c.name for c in pending))
        return values

    def joint_transform(self, joint: Joint, values: Mapping[str, ca.SX]) -> Frame:
        """X_FM of a joint: rotation axes body-fixed in order, translations in F."""
        R = ca.SX(ca.DM(np.eye(3)))
        p = ca.SX.zeros(3, 1)
        for ax in joint.axes:
            arg = [values[n] for n in ax.coordinates] or [0.0]
            amount = ax.function(*arg)
            if ax.kind == "rotation":
                R = ca.mtimes(R, axis_angle(ax.axis, amount))
            else:
                a = np.asarray(ax.axis, float)
                p = p + amount * vec(a / np.linalg.norm(a))
        return R, p

    def relative_frame(self, joint: Joint, values: Mapping[str, ca.SX]) -> Frame:
        """X_PB: the child body frame in the parent body frame."""
        x_pf = constant_frame(joint.parent.translation, joint.parent.orientation)
        x_bm = constant_frame(joint.child.translation, joint.child.orientation)
        return compose(compose(x_pf, self.joint_transform(joint, values)), invert(x_bm))

    def body_poses(self, q) -> dict[str, Frame]:
        """Every body frame in ground, ``{name: (R_GB, p_GB)}``, ground included."""
        if q is self.q:
            return dict(self._own_poses)
        return self._poses(q)

    @cached_property
    def _own_poses(self) -> dict[str, Frame]:
        # Of the skeleton's own q, which several expressions of one point
        # (paths, contacts, task metrics) build on: built once (~0.08 s).
        return self._poses(self.q)

    def _poses(self, q) -> dict[str, Frame]:
        values = self.coordinate_values(q)
        poses: dict[str, Frame] = {GROUND: identity_frame()}
        for joint in self.model.joints:
            poses[joint.child.body] = compose(poses[joint.parent.body],
                                              self.relative_frame(joint, values))
        return poses

    @staticmethod
    def point_position(poses: Mapping[str, Frame], body: str, local) -> ca.SX:
        R, p = poses[body]
        return p + ca.mtimes(R, vec(local))

    # ------------------------------------------------------------ motion
    def _relative_motion(self, joint: Joint, values: Mapping[str, ca.SX]):
        """Relative pose and motion of a joint's child body in its parent body,
        in closed form from the joint's axes (no AD through rotation matrices):

        ω_FM = Σ U_i θ̇_i with U_i = (R_1⋯R_{i−1}) a_i, ω̇_FM = Σ U_i θ̈_i + (ω_{<i} × U_i) θ̇_i,
        and the child origin c = R_FM p_MB moving with ω_FM.  Returns, in the
        parent body frame P: R_PB, p_PB, ω_rel, v_rel, ω̇_rel, a_rel and the
        partials ∂ω_rel/∂q̇, ∂v_rel/∂q̇ (3 × nq)."""
        q, qd, qdd = self.q, self.qd, self.qdd
        R = ca.SX(ca.DM(np.eye(3)))
        p = ca.SX.zeros(3, 1)
        w = ca.SX.zeros(3, 1)
        dw = ca.SX.zeros(3, 1)
        v = ca.SX.zeros(3, 1)
        dv = ca.SX.zeros(3, 1)
        Jw = ca.SX.zeros(3, self.nq)
        Jv = ca.SX.zeros(3, self.nq)
        for ax in joint.axes:
            arg = [values[n] for n in ax.coordinates] or [0.0]
            amount = ax.function(*arg)
            if isinstance(amount, (int, float)) or not ca.depends_on(ca.SX(amount), q):
                rate = acc = 0.0
                grad = ca.SX.zeros(1, self.nq)
            else:
                grad = ca.jacobian(amount, q)
                rate = ca.mtimes(grad, qd)
                acc = ca.mtimes(grad, qdd) + ca.jtimes(rate, q, qd)
            a = np.asarray(ax.axis, float)
            a = a / np.linalg.norm(a)
            if ax.kind == "rotation":
                U = ca.mtimes(R, vec(a))
                dw = dw + U * acc + ca.cross(w, U) * rate
                w = w + U * rate
                Jw = Jw + ca.mtimes(U, grad)
                R = ca.mtimes(R, axis_angle(a, amount))
            else:
                t = vec(a)
                p = p + amount * t
                v = v + t * rate
                dv = dv + t * acc
                Jv = Jv + ca.mtimes(t, grad)
        R_pf, p_pf = constant_frame(joint.parent.translation, joint.parent.orientation)
        R_mb, p_mb = invert(constant_frame(joint.child.translation, joint.child.orientation))
        c = ca.mtimes(R, p_mb)
        wc = ca.cross(w, c)
        v_f = v + wc
        a_f = dv + ca.cross(dw, c) + ca.cross(w, wc)
        Jv_f = Jv - ca.mtimes(skew(c), Jw)
        R_pb = ca.mtimes([R_pf, R, R_mb])
        p_pb = p_pf + ca.mtimes(R_pf, p + c)
        return (R_pb, p_pb, ca.mtimes(R_pf, w), ca.mtimes(R_pf, v_f), ca.mtimes(R_pf, dw),
                ca.mtimes(R_pf, a_f), ca.mtimes(R_pf, Jw), ca.mtimes(R_pf, Jv_f))

    @cached_property
    def _state_expressions(self) -> dict[str, BodyState]:
        values = self.coordinate_values(self.q)
        zero = ca.SX.zeros(3, 1)
        states = {GROUND: BodyState(ca.SX(ca.DM(np.eye(3))), zero, zero, zero, zero, zero)}
        partials = {}
        for joint in self.model.joints:
            parent = states[joint.parent.body]
            R_pb, p_pb, w_rel, v_rel, dw_rel, dv_rel, Jw, Jv = self._relative_motion(joint, values)
            Rg = parent.R
            r = ca.mtimes(Rg, p_pb)
            w_rel_g = ca.mtimes(Rg, w_rel)
            v_rel_g = ca.mtimes(Rg, v_rel)
            omega = parent.omega + w_rel_g
            v = parent.v + ca.cross(parent.omega, r) + v_rel_g
            alpha = parent.alpha + ca.cross(parent.omega, w_rel_g) + ca.mtimes(Rg, dw_rel)
            a = (parent.a + ca.cross(parent.alpha, r)
                 + ca.cross(parent.omega, ca.cross(parent.omega, r))
                 + 2 * ca.cross(parent.omega, v_rel_g) + ca.mtimes(Rg, dv_rel))
            states[joint.child.body] = BodyState(ca.mtimes(Rg, R_pb), parent.p + r,
                                                 omega, v, alpha, a)
            partials[joint.name] = (ca.mtimes(Rg, Jw), ca.mtimes(Rg, Jv))
        self._partials_cache = partials
        return states

    @cached_property
    def _state_function(self) -> ca.Function:
        names, outs = [], []
        for b, s in self._state_expressions.items():
            if b == GROUND:
                continue
            names.append(b)
            outs.append(ca.vertcat(ca.vec(s.R), s.p, s.omega, s.v, s.alpha, s.a))
        return ca.Function("body_states", [self.q, self.qd, self.qdd], [ca.vertcat(*outs)],
                           ["q", "qd", "qdd"], ["states"])

    def body_states(self, q, qd, qdd=None) -> dict[str, BodyState]:
        """Pose, velocity and acceleration of every body (ground included) for
        any q, qd, qdd expressions (qdd None = zero)."""
        if qdd is None:
            qdd = ca.SX.zeros(self.nq, 1)
        flat = self._state_function(q, qd, qdd)
        zero = ca.SX.zeros(3, 1)
        out = {GROUND: BodyState(ca.SX(ca.DM(np.eye(3))), zero, zero, zero, zero, zero)}
        k = 0
        for b in self.bodies:
            chunk = flat[k:k + 24]
            out[b] = BodyState(ca.reshape(chunk[0:9], 3, 3), chunk[9:12], chunk[12:15],
                               chunk[15:18], chunk[18:21], chunk[21:24])
            k += 24
        return out

    def joint_partials(self, joint: Joint) -> tuple[ca.SX, ca.SX]:
        """∂ω_rel/∂q̇ and ∂v_rel/∂q̇ of a joint, in ground (3 × nq each), as
        expressions of the skeleton's own symbols."""
        return self._partials[joint.name]

    @cached_property
    def _partials(self) -> dict[str, tuple[ca.SX, ca.SX]]:
        self._state_expressions  # noqa: B018 - fills the cache
        return self._partials_cache

    # ------------------------------------------------------------ mass
    def center_of_mass(self, poses: Mapping[str, Frame]) -> ca.SX:
        total = self.model.total_mass
        acc = ca.SX.zeros(3, 1)
        for b in self.model.bodies:
            acc = acc + b.mass * self.point_position(poses, b.name, b.mass_center)
        return acc / total

    def center_of_mass_velocity(self, states: Mapping[str, BodyState]) -> ca.SX:
        acc = ca.SX.zeros(3, 1)
        for b in self.model.bodies:
            acc = acc + b.mass * states[b.name].point_velocity(b.mass_center)
        return acc / self.model.total_mass

    def momentum(self, states: Mapping[str, BodyState]) -> tuple[ca.SX, ca.SX]:
        """Linear momentum and angular momentum about the whole-body COM (ground)."""
        com = ca.SX.zeros(3, 1)
        lin = ca.SX.zeros(3, 1)
        for b in self.model.bodies:
            com = com + b.mass * states[b.name].point(b.mass_center)
            lin = lin + b.mass * states[b.name].point_velocity(b.mass_center)
        com = com / self.model.total_mass
        ang = ca.SX.zeros(3, 1)
        for b in self.model.bodies:
            s = states[b.name]
            I_g = ca.mtimes([s.R, ca.SX(ca.DM(inertia_matrix(b.inertia))), s.R.T])
            c = s.point(b.mass_center)
            ang = ang + ca.mtimes(I_g, s.omega) + b.mass * ca.cross(c - com, s.point_velocity(b.mass_center))
        return lin, ang


def _vee_of(m: ca.SX) -> ca.SX:
    # Ṙ Rᵀ is skew-symmetric exactly; take its axial vector.
    return ca.vertcat(m[2, 1], m[0, 2], m[1, 0])
