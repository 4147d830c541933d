"""Smooth wrapping of a straight path segment over OpenSim wrap surfaces.

Every function here returns CasADi expressions that are C³ in the segment's
end points (C² would do for lengths; lengthening speeds ``(∂l/∂q)·q̇`` need
one order more), so IPOPT can use exact Hessians.  Points are expressed in the wrap
object's own frame (the body frame moved by the object's ``translation`` and
body-fixed XYZ ``orientation``); :mod:`ocp.physics.paths` does the frame
changes.

Geometry
--------
All three surfaces reduce to one problem: a path from ``p1`` to ``p2`` around
a unit circle.  For a point outside the circle at distance ``r`` the tangent
half-angle is ``α = acos(1/r)``; going round the circle on a chosen side, the
angle swept from ``p1`` to ``p2`` seen from the centre is ``σ`` and the arc
angle between the tangent points is ``θ = σ − α₁ − α₂``.  The segment crosses
the circle exactly when ``θ > 0`` on the minor side (the side away from the
centre), which is OpenSim's intersection test.

* **WrapCylinder** (axis z): the exact geodesic over the infinite cylinder.
  In the projection on the xy plane the path is tangent–arc–tangent with
  horizontal length ``H = R(t₁ + θ + t₂)``, ``tᵢ = √(rᵢ² − 1)``; unrolling the
  cylinder turns the helix into a straight line, so the length is
  ``√(H² + Δz²)``.  OpenSim approaches the same path iteratively (tangency to
  0.1°) and is up to a few 10 µm longer.  ``length`` does not enter the
  wrapping itself (OpenSim's does not either) but OpenSim discards the wrap
  when both tangent points lie beyond ``±length/2``; that gate is reproduced,
  smoothed (``GATE_WIDTH``).
* **WrapSphere / WrapEllipsoid**: a planar wrap.  The plane contains the
  segment and the outward normal of the ellipsoid's level surface at ``q_m``,
  the point of the segment's line nearest the centre in the ellipsoid metric
  (the midpoint of the chord when the line cuts the surface).  The plane cuts
  the ellipsoid in an ellipse; an affine map turns it into the unit circle, so
  tangency, the on/off test and the side are those of the circle, and the arc
  length is integrated in 3-D with ``N_ARC_NODES``-point Gauss–Legendre.  For a
  sphere the plane passes through the centre: the exact great circle.
  OpenSim's WrapEllipsoid chooses its plane through a surface point ``c1``
  found by a heuristic ("hybrid": blends of a 2-D closest-point construction
  and a 300-sample "fan"); both planes lie close to the shortest planar path,
  whose length is stationary in the plane angle, so the lengths agree to
  second order (arm26 BIClong against OpenSim 4.6: 2 µm in length, 0.4 µm in
  moment arm).

Quadrants (OpenSim semantics: ``x``/``+x`` … ``-z``, ``all``)
-------------------------------------------------------------
* Cylinder (``±x``, ``±y``): the wrap must pass on the allowed side.  Let
  ``f`` be the foot of the perpendicular from the axis to the segment's line.
  When ``f`` lies on the allowed side the path takes the minor arc and wraps
  only when the segment crosses the cylinder.  Otherwise it takes the major
  arc round the allowed side, and does so even when the segment misses the
  cylinder unless both end points lie on the allowed side (OpenSim's
  "wrapped" result).  This follows OpenSim's WrapCylinder branches, except
  that OpenSim also forces a wrap when both end points are on the forbidden
  side while ``f`` is on the allowed one (the line's closest approach lies
  beyond the segment); here that case does not wrap.  A ``±z`` quadrant on a
  cylinder is treated as ``all``.
* Sphere and ellipsoid: wrapping happens only when the segment cuts the
  surface (OpenSim).  The side comes from ``c``, the surface point reached
  from ``q_m`` along the outward normal (OpenSim's ``c1`` lies close to it).
  When ``c`` is in the forbidden half, OpenSim mirrors ``c1``'s quadrant
  coordinate and pulls it towards the boundary plane by its "fan" weight
  (1 for a segment far from parallel to an ellipsoid axis, 0 near parallel);
  the same is done to ``c`` (weight ``1 − S`` of the largest direction
  component between OpenSim's 0.7073 and 0.9, without its "hybrid" end-point
  correction), the point is put back on the surface radially, and the plane
  is turned to contain it, so the path goes over the allowed half.  Against a
  port of OpenSim's construction on arm26's ellipsoids over the whole
  shoulder range: ≤ 0.2 mm unmirrored, ≤ 0.5 mm mirrored.  OpenSim's
  WrapSphere flips between two tangent pairs of the great circle instead (a
  jump); spheres use the ellipsoid rule here, which is continuous.

Smoothing (all compact: exact outside the stated band)
------------------------------------------------------
* On/off: weight ``S((θ + ε/2)/ε)`` with the C³ septic smoothstep ``S`` and
  ``ε = ON_OFF_WIDTH`` rad of unit-circle arc angle, centred on OpenSim's
  switch ``θ = 0``.  The wrapped-minus-straight excess vanishes with its
  slope at ``θ = 0`` (``g ≈ κθ²``), so the length error is below
  ``κ ε²/8`` and the Hessian stays ``O(κ)`` whatever ``ε``; with
  ``κ ≲ 0.1 m`` this is < 2 µm.
* Cylinder side switches: weight ``S`` over ``±QUADRANT_WIDTH`` of the quadrant
  component of ``f/|f|``, and of each end point divided by the radius — only
  where OpenSim itself jumps (``f`` or an end point crossing the quadrant
  plane while a forced wrap is possible).
* Ellipsoid/sphere mirror: ``|c_axis|`` replaced by a C³ even sextic within
  ``QUADRANT_WIDTH × mean semi-axis`` of the quadrant plane, so ``c`` moves by
  at most ``5/16`` of that, and only there.
* End point inside the surface (OpenSim: no wrap): weight ``S`` over
  ``INSIDE_WIDTH`` of relative radius, inside the surface only.
* Cylinder length gate: each tangent point counts as "on the cylinder" with
  weight ``S`` across ``±GATE_WIDTH/2`` m of the end planes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

import casadi as ca
import numpy as np

from ..errors import ModelError
from ..model.rotations import xyz_matrix
from ..model.types import WrapObject

ON_OFF_WIDTH = 0.01        # rad of unit-circle arc angle (total band, centred on θ = 0)
QUADRANT_WIDTH = 0.05      # half band: unit-vector component, or × radius / mean semi-axis
INSIDE_WIDTH = 0.02        # relative radius below the surface
GATE_WIDTH = 1e-3          # m, total band around each end of a cylinder
N_ARC_NODES = 12           # Gauss–Legendre nodes for ellipse arcs
MU_BLEND_MIN, MU_BLEND_MAX = 0.7073, 0.9   # OpenSim WrapEllipsoid's fan/Frans blend
_TINY = 1e-24              # inside square roots: keeps gradients finite at 0

Expr = Union[ca.SX, ca.MX, ca.DM]


# ---------------------------------------------------------------- smooth pieces

def smoothstep(x, lo: float, hi: float):
    """0 for x ≤ lo, 1 for x ≥ hi, the C³ septic 35u⁴ − 84u⁵ + 70u⁶ − 20u⁷
    between."""
    u = ca.fmin(ca.fmax((x - lo) / (hi - lo), 0.0), 1.0)
    return u ** 4 * (35.0 + u * (-84.0 + u * (70.0 - 20.0 * u)))


def smooth_abs(x, width: float):
    """|x| outside (−width, width); inside, the even sextic
    width·(5 + 15u² − 5u⁴ + u⁶)/16 matching |x| to third order at ±width
    (value 5·width/16 at 0)."""
    u2 = (x / width) ** 2
    inner = width * (5.0 + u2 * (15.0 + u2 * (-5.0 + u2))) / 16.0
    return ca.if_else(ca.fabs(x) >= width, ca.fabs(x), inner)


def smooth_max(x, floor: float, width: float):
    """max(x, floor), exact outside floor ± width, C³ inside."""
    d = x - floor
    return floor + 0.5 * (d + smooth_abs(d, width))


def norm(v):
    return ca.sqrt(ca.dot(v, v) + _TINY)


def _cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _perp(a):
    return ca.vertcat(-a[1], a[0])


def _rotate(u, c, s):
    """Rotate the 2-vector u by the angle with cosine c and sine s."""
    return c * u + s * _perp(u)


def _vec(x) -> ca.SX:
    if isinstance(x, (ca.SX, ca.MX, ca.DM)):
        return x
    return ca.DM(np.asarray(x, float).reshape(-1, 1))


_GL_T, _GL_W = np.polynomial.legendre.leggauss(N_ARC_NODES)
_GL_T = 0.5 * (_GL_T + 1.0)
_GL_W = 0.5 * _GL_W


# ---------------------------------------------------------------- circle core

@dataclass(frozen=True)
class _Circle:
    """Tangent–arc–tangent path round the unit circle on a chosen side."""
    theta: Expr         # arc angle on the chosen side (negative: no contact)
    theta_minor: Expr   # arc angle on the minor side (> 0 ⇔ segment cuts the circle)
    t1: Expr            # tangent lengths √(r² − 1)
    t2: Expr
    c1: Expr            # tangent points on the unit circle
    c2: Expr
    turn: Expr          # +1 counter-clockwise, −1 clockwise
    outside: Expr       # 1 when both end points are outside, smoothly 0 inside

    def point(self, t: float):
        """Point of the arc at fraction t (0 → c1, 1 → c2)."""
        a = self.turn * self.theta * t
        return _rotate(self.c1, ca.cos(a), ca.sin(a))


def _circle(y1, y2, side) -> _Circle:
    """Wrap of segment y1→y2 round the unit circle on the side of the line
    that ``side`` points to."""
    r1, r2 = norm(y1), norm(y2)
    outside = (smoothstep(r1, 1.0 - INSIDE_WIDTH, 1.0)
               * smoothstep(r2, 1.0 - INSIDE_WIDTH, 1.0))
    # keep tangency defined for points on or inside the surface (weight is 0 there)
    g1 = smooth_max(r1, 1.0 + 1e-4, 1e-4)
    g2 = smooth_max(r2, 1.0 + 1e-4, 1e-4)
    t1, t2 = ca.sqrt(g1 * g1 - 1.0), ca.sqrt(g2 * g2 - 1.0)
    a1, a2 = ca.atan2(t1, 1.0), ca.atan2(t2, 1.0)
    u1, u2 = y1 / r1, y2 / r2
    turn = ca.if_else(_cross2(y2 - y1, side) <= 0, 1.0, -1.0)
    cr, dt = _cross2(u1, u2), ca.dot(u1, u2)
    sweep = math.pi + ca.atan2(-turn * cr, -dt)          # in (0, 2π), cut at 0
    minor = ca.atan2(ca.sqrt(cr * cr + _TINY), dt)        # in [0, π]
    c1 = _rotate(u1, 1.0 / g1, turn * t1 / g1)
    c2 = _rotate(u2, 1.0 / g2, -turn * t2 / g2)
    return _Circle(sweep - a1 - a2, minor - a1 - a2, t1, t2, c1, c2, turn, outside)


def _on(theta):
    return smoothstep(theta, -0.5 * ON_OFF_WIDTH, 0.5 * ON_OFF_WIDTH)


# ---------------------------------------------------------------- results

@dataclass(frozen=True)
class WrapResult:
    """Wrap of one segment, in the wrap object's frame.

    ``weight`` is the smooth on/off (1 = wrapped, 0 = straight); ``t1`` and
    ``t2`` the tangent points nearest p1 and p2; ``arc`` the length on the
    surface between them.  The pieces are valid (finite, C²) for every
    weight, so chains of wraps can blend them.
    """
    weight: Expr
    t1: Expr
    t2: Expr
    arc: Expr

    def wrapped_length(self, p1, p2):
        return norm(self.t1 - _vec(p1)) + self.arc + norm(_vec(p2) - self.t2)

    def length(self, p1, p2):
        """Segment length with the smooth on/off applied."""
        p1, p2 = _vec(p1), _vec(p2)
        straight = norm(p2 - p1)
        return straight + self.weight * (self.wrapped_length(p1, p2) - straight)


Quadrant = tuple[int, int] | None   # (axis 0..2, sign ±1) or None for "all"


def parse_quadrant(text: str, *, where: str = "") -> Quadrant:
    """OpenSim's quadrant names: x, +x, X, +X, -x, -X (likewise y, z), all."""
    t = (text or "").strip()
    if t in ("all", "ALL", "All", "Unassigned", ""):
        return None
    sign = -1 if t.startswith("-") else 1
    name = t.lstrip("+-").lower()
    if name in ("x", "y", "z") and len(t.lstrip("+-")) == 1:
        return ("xyz".index(name), sign)
    raise ModelError(f"quadrant '{text}' is not one of all, x, +x, -x, y, +y, -y, z, +z, -z",
                     where=where or "wrap object quadrant")


# ---------------------------------------------------------------- surfaces

@dataclass(frozen=True)
class WrapCylinder:
    """Cylinder along z, centred at the origin (OpenSim WrapCylinder)."""
    radius: float
    length: float = math.inf
    quadrant: Quadrant = None

    def wrap(self, p1, p2) -> WrapResult:
        p1, p2 = _vec(p1), _vec(p2)
        R = float(self.radius)
        y1, y2 = p1[0:2] / R, p2[0:2] / R
        z1, dz = p1[2], p2[2] - p1[2]
        d = y2 - y1
        foot = y1 - (ca.dot(y1, d) / (ca.dot(d, d) + _TINY)) * d
        fhat = foot / norm(foot)
        c_minor = _circle(y1, y2, fhat)
        crosses = _on(c_minor.theta_minor) * c_minor.outside
        minor = self._path(c_minor, z1, dz)
        axis = None if self.quadrant is None else self.quadrant[0]
        if axis is None or axis == 2:
            weight, (t1, t2, arc) = crosses, minor
        else:
            sign = self.quadrant[1]

            def allowed(x):
                return smoothstep(sign * x, -QUADRANT_WIDTH, QUADRANT_WIDTH)

            c_major = _circle(y1, y2, -fhat)
            major = self._path(c_major, z1, dz)
            # OpenSim: the major arc is forced unless both end points are on
            # the allowed side and the segment misses the cylinder.
            forced = crosses + (1.0 - crosses) * (1.0 - allowed(y1[axis]) * allowed(y2[axis]))
            pick = allowed(fhat[axis])
            weight = pick * crosses + (1.0 - pick) * forced * c_major.outside
            t1, t2, arc = (pick * a + (1.0 - pick) * b for a, b in zip(minor, major))
        return WrapResult(weight * self._gate(t1[2], t2[2]), t1, t2, arc)

    def _path(self, c: _Circle, z1, dz):
        R = float(self.radius)
        H = smooth_max(c.t1 + c.t2 + c.theta, 1e-6, 1e-6)   # horizontal length / R
        slope = dz / (R * H)                                 # dz per horizontal metre
        stretch = ca.sqrt(1.0 + slope * slope)
        t1 = ca.vertcat(R * c.c1, z1 + dz * c.t1 / H)
        t2 = ca.vertcat(R * c.c2, z1 + dz * (c.t1 + c.theta) / H)
        return t1, t2, R * c.theta * stretch

    def _gate(self, z1, z2):
        if not math.isfinite(self.length):
            return 1.0
        h, w = 0.5 * self.length, 0.5 * GATE_WIDTH

        def on_cylinder(z):
            return smoothstep(z, -h - w, -h + w) * smoothstep(-z, -h - w, -h + w)

        return 1.0 - (1.0 - on_cylinder(z1)) * (1.0 - on_cylinder(z2))


@dataclass(frozen=True)
class WrapEllipsoid:
    """Ellipsoid with semi-axes along x, y, z (OpenSim WrapEllipsoid)."""
    semi_axes: tuple[float, float, float]
    quadrant: Quadrant = None

    @property
    def _mean(self) -> float:
        return float(np.mean(self.semi_axes))

    def wrap(self, p1, p2) -> WrapResult:
        p1, p2 = _vec(p1), _vec(p2)
        Dv = ca.DM(1.0 / np.asarray(self.semi_axes, float) ** 2)
        d = p2 - p1
        length = norm(d)
        e1 = d / length
        Dd = Dv * d
        qm = p1 - (ca.dot(p1, Dd) / (ca.dot(d, Dd) + _TINY)) * d
        g = Dv * qm                      # outward normal direction at q_m, ⊥ d
        v = g / norm(g)
        if self.quadrant is not None:
            axis, sign = self.quadrant
            # c: surface point from q_m along the normal (OpenSim's c1 lies
            # close to it).  On the forbidden side its quadrant coordinate is
            # mirrored, and pulled towards the boundary by OpenSim's "fan"
            # weight (1 for a segment far from parallel to an axis, 0 near it).
            qa = ca.dot(Dv * v, v)
            qb = ca.dot(v, g)
            qc = ca.dot(Dv * qm, qm) - 1.0
            lam = (-qb + ca.sqrt(smooth_max(qb * qb - qa * qc, 1e-12, 1e-12))) / qa
            c_axis = qm[axis] + lam * v[axis]
            mu = sum(e1[i] ** 16 for i in range(3)) ** (1.0 / 16)
            fan = 1.0 - smoothstep(mu, MU_BLEND_MIN, MU_BLEND_MAX)
            a, s = smooth_abs(c_axis, QUADRANT_WIDTH * self._mean), sign * c_axis
            moved = sign * (0.5 * (a + s) + (1.0 - fan) * 0.5 * (a - s)) - c_axis
            # direction from q_m to the moved point, put back on the surface
            # (radially); λ is floored: at grazing incidence c → q_m and the
            # normal itself gives the side
            lam = smooth_max(lam, 1e-4 * self._mean, 1e-4 * self._mean)
            c = qm + lam * v

            def on_surface(x):
                return x / ca.sqrt(ca.dot(Dv * x, x))

            v = lam * v + on_surface(c + moved * ca.DM(np.eye(3)[:, axis])) - on_surface(c)
        v = v - ca.dot(v, e1) * e1
        e2 = v / norm(v)
        # The plane p1 + s·e1 + t·e2 cuts the ellipsoid in
        # (st − st0)ᵀ M (st − st0) = k; with M = L Lᵀ, y = Lᵀ(st − st0)/√k is the unit circle.
        m11, m12, m22 = ca.dot(Dv * e1, e1), ca.dot(Dv * e1, e2), ca.dot(Dv * e2, e2)
        b1, b2 = ca.dot(Dv * e1, p1), ca.dot(Dv * e2, p1)
        c0 = ca.dot(Dv * p1, p1) - 1.0
        det = m11 * m22 - m12 * m12
        s0 = -(m22 * b1 - m12 * b2) / det
        t0 = -(-m12 * b1 + m11 * b2) / det
        k = smooth_max(-(b1 * s0 + b2 * t0) - c0, 1e-9, 1e-9)
        l11 = ca.sqrt(m11)
        l21 = m12 / l11
        l22 = ca.sqrt(m22 - l21 * l21)
        rk = ca.sqrt(k)

        def to_circle(s, t):
            return ca.vertcat(l11 * (s - s0) + l21 * (t - t0), l22 * (t - t0)) / rk

        y1, y2 = to_circle(0.0, 0.0), to_circle(length, 0.0)
        side = ca.vertcat(l21, l22)
        # x = x0 + G y,  G = √k · E · L⁻ᵀ
        x0 = p1 + s0 * e1 + t0 * e2
        g1 = rk * e1 / l11
        g2 = rk * (e2 / l22 - e1 * l21 / (l11 * l22))

        def to_space(y):
            return x0 + g1 * y[0] + g2 * y[1]

        c = _circle(y1, y2, side)
        speed = 0.0
        for tk, wk in zip(_GL_T, _GL_W):
            tangent = _perp(c.point(float(tk)))
            speed = speed + float(wk) * norm(g1 * tangent[0] + g2 * tangent[1])
        arc = c.theta * speed
        weight = _on(c.theta_minor) * c.outside
        return WrapResult(weight, to_space(c.c1), to_space(c.c2), arc)


def WrapSphere(radius: float, quadrant: Quadrant = None) -> WrapEllipsoid:
    """Sphere of the given radius: the ellipsoid wrap with equal semi-axes
    (great-circle path when unconstrained)."""
    r = float(radius)
    return WrapEllipsoid((r, r, r), quadrant)


Surface = WrapCylinder | WrapEllipsoid


def surface_for(obj: WrapObject) -> Surface:
    """The smooth surface of a model wrap object."""
    where = f"wrap object {obj.name}"
    quadrant = parse_quadrant(obj.quadrant, where=where)
    if obj.shape == "cylinder":
        if obj.radius <= 0:
            raise ModelError(f"cylinder radius must be positive, got {obj.radius}", where=where)
        return WrapCylinder(obj.radius, obj.length if obj.length > 0 else math.inf, quadrant)
    if obj.shape == "sphere":
        if obj.radius <= 0:
            raise ModelError(f"sphere radius must be positive, got {obj.radius}", where=where)
        return WrapSphere(obj.radius, quadrant)
    if obj.shape == "ellipsoid":
        if min(obj.dimensions) <= 0:
            raise ModelError(f"ellipsoid dimensions must be positive, got {obj.dimensions}",
                             where=where)
        return WrapEllipsoid(tuple(float(x) for x in obj.dimensions), quadrant)
    raise ModelError(f"wrap surface '{obj.shape}' is not supported (cylinder, sphere, ellipsoid)",
                     where=where)


def rotation_xyz(angles) -> np.ndarray:
    """Body-fixed X-Y-Z rotation (OpenSim xyz_body_rotation)."""
    return xyz_matrix(angles)
