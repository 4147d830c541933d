"""The physics at one collocation point, as one casadi.Function.

Inputs (SI units):
    q, qd, qdd   coordinates and their time derivatives        (nq each)
    a            muscle activations in [0, 1]; the force is
                 f = f_min + a·(f_max − f_min), one-to-one       (nm)
    u            coordinate-actuator controls                   (na)
    tau_ext      supplementary generalized forces τ_ext         (nq)
    lam          ground reaction at each contact point, xyz     (3·nc)
    ext          measured loads: force, point (ground), torque  (9·ne)
    scale        per-muscle maximum-force scale (fatigue, injury) (nm)
    body_load    forces and torques on body points (ground axes) (6·nl)
Outputs:
    residual     ID(q, q̇, q̈; lam, ext, springs, g) − A(q)·f − B·u − τ_ext  (nq)
    f            muscle–tendon forces, within the Hill bounds of eq. 1  (nm)
    contact      ground positions of the contact points         (3·nc)
    points       ground positions of all the model's contact points (3·n)

The transcription maps this Function over its collocation points; the
function itself knows nothing of time grids.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..model.types import Model
from ..physics import hill
from ..physics.dynamics import BodyTorque, PointForce, Spring, inverse_dynamics_expr
from ..physics.paths import path_length
from ..physics.skeleton import Skeleton


def muscle_length_expr(model: Model, sk: Skeleton) -> ca.SX:
    """Muscle–tendon lengths as expressions of ``sk.q``."""
    if not model.muscles:
        return ca.SX.zeros(0, 1)
    poses = sk.body_poses(sk.q)
    values = sk.coordinate_values(sk.q)
    return ca.vertcat(*[path_length(model, m, poses, values) for m in model.muscles])


@dataclass
class PointPhysics:
    model: Model
    skeleton: Skeleton
    contact_points: tuple[str, ...] = ()
    springs: tuple[Spring, ...] = ()
    gravity: tuple[float, float, float] | None = None
    external_bodies: tuple[str, ...] = ()   # body of each measured load
    hill_settings: object = None             # ocp.physics.hill.HillSettings
    body_loads: tuple[tuple[str, tuple[float, float, float]], ...] = ()   # (body, point in its frame)

    @property
    def ne(self) -> int:
        return len(self.external_bodies)

    @property
    def nl(self) -> int:
        return len(self.body_loads)

    @property
    def nq(self) -> int:
        return self.skeleton.nq

    @property
    def nm(self) -> int:
        return len(self.model.muscles)

    @property
    def na(self) -> int:
        return len(self.model.actuators)

    @property
    def nc(self) -> int:
        return len(self.contact_points)

    @cached_property
    def actuator_matrix(self) -> np.ndarray:
        B = np.zeros((self.nq, self.na))
        for k, a in enumerate(self.model.actuators):
            if a.coordinate in self.skeleton.coordinates:
                B[self.skeleton.index(a.coordinate), k] = a.optimal_force
        return B

    @cached_property
    def function(self) -> ca.Function:
        sk, model = self.skeleton, self.model
        act = ca.SX.sym("a", self.nm)
        u = ca.SX.sym("u", self.na)
        tau_ext = ca.SX.sym("tau_ext", self.nq)
        lam = ca.SX.sym("lam", 3 * self.nc)
        ext = ca.SX.sym("ext", 9 * self.ne)
        scale = ca.SX.sym("scale", self.nm)
        body_load = ca.SX.sym("body_load", 6 * self.nl)
        by_name = {c.name: c for c in model.contact_points}
        loads = list(self.springs)
        for k, name in enumerate(self.contact_points):
            cp = by_name[name]
            loads.append(PointForce(cp.body, cp.location, lam[3 * k:3 * k + 3]))
        for k, body in enumerate(self.external_bodies):
            e = ext[9 * k:9 * k + 9]
            loads.append(PointForce(body, e[3:6], e[0:3], in_ground=True))
            loads.append(BodyTorque(body, e[6:9]))
        for k, (body, point) in enumerate(self.body_loads):
            bl = body_load[6 * k:6 * k + 6]
            loads.append(PointForce(body, point, bl[0:3]))
            loads.append(BodyTorque(body, bl[3:6]))
        tau_id = inverse_dynamics_expr(sk, loads, self.gravity)
        lmt = muscle_length_expr(model, sk)
        if self.nm:
            vmt = ca.jtimes(lmt, sk.q, sk.qd)
            fmin, fmax = hill.force_bounds(hill.MuscleSet.of(model.muscles), lmt, vmt, scale,
                                           settings=self.hill_settings or hill.DEFAULT_SETTINGS)
            f = fmin + act * (fmax - fmin)
            tau_m = -ca.jtimes(lmt, sk.q, f, True)  # A(q)·f = −(∂l/∂q)ᵀ f
        else:
            tau_m = ca.SX.zeros(self.nq, 1)
            f = ca.SX.zeros(0, 1)
        residual = tau_id - tau_m - ca.mtimes(ca.DM(self.actuator_matrix), u) - tau_ext
        poses = sk.body_poses(sk.q)
        contact = ca.vertcat(*[sk.point_position(poses, by_name[n].body, by_name[n].location)
                               for n in self.contact_points]) if self.nc else ca.SX.zeros(0, 1)
        points = ca.vertcat(*[sk.point_position(poses, c.body, c.location)
                              for c in model.contact_points]) if model.contact_points else ca.SX.zeros(0, 1)
        return ca.Function("point_physics",
                           [sk.q, sk.qd, sk.qdd, act, u, tau_ext, lam, ext, scale, body_load],
                           [residual, f, contact, points],
                           ["q", "qd", "qdd", "a", "u", "tau_ext", "lam", "ext", "scale", "body_load"],
                           ["residual", "f", "contact", "points"])

    @cached_property
    def contact(self) -> ca.Function:
        """The contact points' ground positions (3·nc) at a pose alone."""
        sk, by_name = self.skeleton, {c.name: c for c in self.model.contact_points}
        poses = sk.body_poses(sk.q)
        return ca.Function("contact_positions", [sk.q], [ca.vertcat(*[
            sk.point_position(poses, by_name[n].body, by_name[n].location) for n in self.contact_points])])

    @cached_property
    def lengths(self) -> ca.Function:
        return ca.Function("lmt", [self.skeleton.q], [muscle_length_expr(self.model, self.skeleton)])
