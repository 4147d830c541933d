"""Balance: the ground's wrench, the zero-moment point and the support polygon.

The ground plane is ``y = height`` with +Y up (OpenSim's convention).  A slope
is modelled by tilting gravity, so the plane stays horizontal in model axes.

The ZMP is the point of the ground plane about which the ground's wrench has
no horizontal moment.  The paper's balance term s (eq. 7) is zero exactly
when the ZMP lies in the support polygon of the feet in contact; otherwise it
is the smallest extra moment that would make the posture sustainable.  In
the NLP that term is the residual wrench at the root once unilateral contact
forces at the foot points have done what they can; here we provide the
geometric pieces, valid for numbers and CasADi expressions alike.
"""
from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np

from .dynamics import Load, ground_wrench_expr
from .skeleton import Skeleton


def zmp_on_ground(force, moment, height: float = 0.0):
    """ZMP (x, height, z) of a ground wrench given as force and moment about
    the ground origin.  Undefined (division by zero) when the vertical force
    vanishes; callers guard flight phases."""
    fx, fy, fz = force[0], force[1], force[2]
    mx, mz = moment[0], moment[2]
    x = (mz + height * fx) / fy
    z = (height * fz - mx) / fy
    if isinstance(x, (ca.SX, ca.MX)):
        return ca.vertcat(x, height, z)
    return np.array([float(x), height, float(z)])


def ground_wrench_function(sk: Skeleton, loads: Sequence[Load] = (), gravity=None) -> ca.Function:
    """``(q, qd, qdd) -> (force, moment_about_origin, zmp)`` for a motion with
    no ground contact modelled (the ground supplies everything)."""
    F, M = ground_wrench_expr(sk, loads, gravity)
    return ca.Function("ground_wrench", [sk.q, sk.qd, sk.qdd], [F, M, zmp_on_ground(F, M)],
                       ["q", "qd", "qdd"], ["force", "moment", "zmp"])


def support_polygon(points_xz: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise in the x–z plane) of the contact points
    on the ground.  Degenerate sets (one point, a line) are returned as they
    are, ordered."""
    pts = np.asarray(points_xz, float).reshape(-1, 2)
    if len(pts) < 3:
        return pts
    hull = _convex_hull(pts)
    if len(hull) < 3:  # collinear: keep the two extremes
        d = pts - pts.mean(axis=0)
        axis = np.linalg.svd(d, full_matrices=False)[2][0]
        t = d @ axis
        return pts[[int(np.argmin(t)), int(np.argmax(t))]]
    return pts[hull]


def _convex_hull(pts: np.ndarray) -> list[int]:
    """Indices of the hull's corners, counter-clockwise (Andrew's monotone
    chain; collinear points on an edge are not corners).  A few contact
    points a frame: its own loop is cheaper than importing scipy.spatial."""
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    scale = max(float(np.ptp(pts, axis=0).max()), 1e-300)

    def turn(o, a, b) -> float:
        return ((pts[a, 0] - pts[o, 0]) * (pts[b, 1] - pts[o, 1])
                - (pts[a, 1] - pts[o, 1]) * (pts[b, 0] - pts[o, 0]))

    def chain(idx) -> list[int]:
        out: list[int] = []
        for k in idx:
            while len(out) >= 2 and turn(out[-2], out[-1], k) <= 1e-12 * scale ** 2:
                out.pop()
            out.append(int(k))
        return out

    lower, upper = chain(order), chain(order[::-1])
    return lower[:-1] + upper[:-1]


def distance_outside(point_xz: Sequence[float], polygon: np.ndarray) -> float:
    """Distance from a point to a convex polygon (0 inside)."""
    p = np.asarray(point_xz, float)
    poly = np.asarray(polygon, float).reshape(-1, 2)
    if len(poly) == 0:
        return float("inf")
    if len(poly) == 1:
        return float(np.linalg.norm(p - poly[0]))

    def seg_dist(a, b):
        ab = b - a
        t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0)
        return float(np.linalg.norm(p - (a + t * ab)))

    edges = [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]
    if len(poly) >= 3:
        # Inside test for a convex, counter-clockwise polygon.
        cross = [(b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) for a, b in edges]
        if all(c >= 0 for c in cross) or all(c <= 0 for c in cross):
            return 0.0
    return min(seg_dist(a, b) for a, b in edges)
