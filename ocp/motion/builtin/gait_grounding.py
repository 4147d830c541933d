"""Grounding a gait cycle: the problem of :mod:`.grounding` with the stride
as one more unknown, periodicity, and a second pass that keeps the ZMP
inside the support polygon."""
from __future__ import annotations

import casadi as ca
import numpy as np

from ...model.types import Model
from ...numerics.least_squares import solve_least_squares
from ...physics.balance import zmp_on_ground
from ...physics.dynamics import ground_wrench_expr
from ...physics.skeleton import Skeleton
from ..bspline import BSplineBasis
from ..contacts import ContactPhase
from .clip import BuiltinMotion
from .grounding import (KNOT_SPACING_S, RATE_HZ, coefficient_bounds, contact_residuals,
                        first_footprints, spline_rows)
from .recipe import Gait, Recipe, keyframe_curves


def _ground_wrench_of_spline(sk: Skeleton, Cq, basis: BSplineBasis, s: np.ndarray, duration: float):
    """What the ground must supply for the motion at normalised times s
    (inverse dynamics on the spline's exact derivatives): the net force (3
    rows), the ZMP (x, z rows) and the free moment (the vertical moment about
    the ZMP, 1 row)."""
    Qs, Qds, Qdds = (ca.mtimes(Cq.T, spline_rows(basis, s, duration, d)) for d in (0, 1, 2))
    F, Mo = ground_wrench_expr(sk)
    zmp = zmp_on_ground(F, Mo)
    free = Mo[1] - (zmp[2] * F[0] - zmp[0] * F[2])
    fn = ca.Function("ground", [sk.q, sk.qd, sk.qdd], [F, zmp[[0, 2]], free]).map(len(s))
    return fn(Qs, Qds, Qdds)


def _periodicity_residuals(gait: Gait, Cq, basis: BSplineBasis, nq: int, i_tx: int, stride) -> list:
    """End state = start state (values, s-velocities, s-accelerations), the
    pelvis one stride further forward: the cycle loops seamlessly."""
    shift = ca.SX.zeros(nq)
    shift[i_tx] = stride
    out = []
    for d in (0, 1, 2):
        E = basis.matrix([0.0, 1.0], d)
        gap = ca.mtimes(Cq.T, ca.DM(E[1] - E[0]))
        if d == 0:
            gap = gap - shift
        out.append(np.sqrt(gait.periodicity_weight) * gap)
    return out


def _support_residuals(gait: Gait, zmp, FP, active: list[list[int]], fp_values: np.ndarray) -> list:
    """Penalties that keep the ZMP of frame j inside the support polygon of
    the contact phases active there (``active[j]``: phase indices).  The
    polygon's vertices are the footprint unknowns; which of them form the
    hull, and in what order, is read off ``fp_values`` (a first solution).
    With two vertices the support is a segment: the ZMP sits on its line,
    within the margin of its ends."""
    from scipy.spatial import ConvexHull, QhullError  # start-up: built-in walks only
    w, m = np.sqrt(gait.zmp_weight), gait.zmp_margin_m
    out = []
    for j, ks in enumerate(active):
        if not ks:
            continue
        pts = fp_values[:, ks].T
        try:
            hull = [ks[v] for v in ConvexHull(pts).vertices]     # counter-clockwise in (x, z)
        except (QhullError, ValueError):
            d = pts - pts.mean(axis=0)
            t = d @ np.linalg.svd(d, full_matrices=False)[2][0]
            hull = [ks[int(np.argmin(t))], ks[int(np.argmax(t))]]
        p = zmp[:, j]
        if len(hull) == 2:
            a, b = FP[:, hull[0]], FP[:, hull[1]]
            e = b - a
            L = ca.norm_2(e)
            along = ca.dot(p - a, e) / L
            normal = (e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / L
            # On the line exactly (it is an equality, not a margin).
            out += [np.sqrt(gait.line_weight) * normal, w * ca.fmin(along - m, 0.0),
                    w * ca.fmin(L - m - along, 0.0)]
            continue
        for a_k, b_k in zip(hull, hull[1:] + hull[:1]):
            a, b = FP[:, a_k], FP[:, b_k]
            e = b - a
            inside = (e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / ca.norm_2(e)
            out.append(w * ca.fmin(inside - m, 0.0))
    return out


def ground_gait(name: str, recipe: Recipe, model: Model, *, support: bool = True) -> BuiltinMotion:
    """A gait cycle: the grounding problem of :func:`.grounding.ground_standing` with the stride
    as one more unknown, periodicity, and (second pass, ``support``) the ZMP
    kept inside the support polygon."""
    gait = recipe.gait
    sk = Skeleton(model)
    T = recipe.duration
    n = int(round(T * RATE_HZ)) + 1
    times = np.linspace(0.0, T, n)
    target, weight = keyframe_curves(recipe, model, times)
    nq = sk.nq
    i_tx = sk.coordinates.index("pelvis_tx")
    points = {c.name: c for c in model.contact_points}
    names = tuple(points)
    poses = sk.body_poses(sk.q)
    pos = ca.vertcat(*[sk.point_position(poses, points[p].body, points[p].location) for p in names])
    frame = ca.Function("frame", [sk.q], [pos]).map(n)
    phases = [(p, t0, t1) for pts, t0, t1 in recipe.contacts for p in pts]
    n_ph = len(phases)
    basis = BSplineBasis(max(4, int(round(T / KNOT_SPACING_S))))
    B = basis.matrix(times / T)
    nb = basis.n_coefficients
    x = ca.SX.sym("x", nq * nb + 2 * n_ph + 1)
    Cq = ca.reshape(x[:nq * nb], nb, nq)
    FP = ca.reshape(x[nq * nb:nq * nb + 2 * n_ph], 2, n_ph)     # footprint x, z; y = 0
    stride = x[-1]
    Q = ca.mtimes(Cq.T, spline_rows(basis, times / T, T, 0))
    Qdd = ca.mtimes(Cq.T, spline_rows(basis, times / T, T, 2))
    P = frame(Q)
    # Tracking; the pelvis progresses at the (unknown) stride per cycle.
    tgt = ca.DM(target.T)
    goal = ca.vertcat(tgt[:i_tx, :], stride * ca.DM(times / T).T, tgt[i_tx + 1:, :])
    res = [ca.vec(ca.repmat(ca.sqrt(ca.DM(weight) / n), 1, n) * (Q - goal)),
           ca.vec(Qdd) * np.sqrt(recipe.smoothing / n),
           np.sqrt(gait.stride_weight) * (stride - gait.stride_m)]
    res += contact_residuals(P, FP, names, phases, times, gait.contact_weight)
    res += _periodicity_residuals(gait, Cq, basis, nq, i_tx, stride)
    r = ca.vertcat(*res)
    lbx, ubx = coefficient_bounds(model, sk.coordinates, nb, x.numel())
    target[:, i_tx] = gait.stride_m * times / T
    C0 = np.linalg.lstsq(B, target, rcond=None)[0]
    fp0 = first_footprints(np.asarray(frame(target.T)), names, phases, times)
    x0 = np.clip(np.concatenate([C0.ravel(order="F"), fp0, [gait.stride_m]]), lbx + 1e-9, ubx - 1e-9)
    xs, info = solve_least_squares(r, x, x0, lbx, ubx)
    if support:
        # Second pass, from the grounded cycle: the ZMP inside the support
        # polygons, whose vertices are read off the first pass's footprints.
        active = [[k for k, (p, t0, t1) in enumerate(phases) if t0 - 1e-9 <= t <= t1 + 1e-9]
                  for t in times]
        force, zmp, free = _ground_wrench_of_spline(sk, Cq, basis, times / T, T)
        fp1 = xs[nq * nb:nq * nb + 2 * n_ph].reshape(2, n_ph, order="F")
        # Among the motions that keep the ZMP in support, prefer a smooth
        # centre of mass (small ground-force swings, the lateral one most)
        # and a small free moment: a foot on two points (heel, metatarsal
        # heads) resists twisting only by friction.
        bw = model.total_mass * float(np.linalg.norm(model.gravity))
        dev = (force - ca.DM([0.0, bw, 0.0])) / bw
        w_f = ca.DM(np.sqrt(np.asarray(gait.force_weights) / n))
        r = ca.vertcat(r, *_support_residuals(gait, zmp, FP, active, fp1),
                       ca.vec(ca.repmat(w_f, 1, n) * dev),
                       np.sqrt(gait.free_moment_weight / n) * free.T / (0.1 * bw))
        xs, info = solve_least_squares(r, x, xs, lbx, ubx, max_iter=500)
    q = B @ xs[:nq * nb].reshape(nb, nq, order="F")
    fps = xs[nq * nb:nq * nb + 2 * n_ph].reshape(2, n_ph, order="F")
    contacts = tuple(ContactPhase(p, t0 / T, t1 / T, (float(fps[0, k]), 0.0, float(fps[1, k])))
                     for k, (p, t0, t1) in enumerate(phases))
    return BuiltinMotion(name, recipe.description, sk.coordinates, times, q, contacts, None)
