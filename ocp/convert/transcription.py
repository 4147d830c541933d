"""B-spline collocation: the one symbolic NLP of a conversion.

This strategy object owns the knots, the collocation points and every
decision variable; the physics comes from :class:`PointPhysics`, mapped over
the points.  Variables (all scaled to be O(1)):

* ``C``   B-spline coefficients of every independent coordinate (rad, m)
* ``T``   duration as a factor of the captured duration
* ``a``   muscle activations at each point, in [0, 1] (f = f_min + a·(f_max − f_min))
* ``u``   coordinate-actuator controls at each point
* ``e``   τ_ext at each point, divided by body weight × height (N for
          translational coordinates: by body weight)
* ``lam`` ground reaction at each contact point and point, divided by body weight
* ``fp``  footprint positions (only with ``footprints: free``)

Constraints: dynamics residual = 0 at every point (scaled like ``e``);
contact points in contact stay on their footprints (an independent subset of
their coordinates, chosen by pivoted QR at the capture, so redundant rows of
a flat foot do not break constraint qualification); friction pyramid
|λ_x|, |λ_z| ≤ μ λ_y with λ_y ≥ 0; no force at points out of contact; joint
ranges bound the coefficients (a spline lies in the hull of its
coefficients).  Parameters (changeable without rebuilding): muscle force
scales, the captured q at the points, measured loads.

See docs/conversion.md for the objective and its weights.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import scipy.linalg

from ..model.types import GROUND
from ..motion.bspline import BSplineBasis, SplineTrajectory
from ..physics.skeleton import Skeleton
from .pointwise import PointPhysics
from .problem import ConversionProblem


def body_scales(model, sk: Skeleton) -> tuple[float, float]:
    """(body weight in N, body height in m) used to scale forces and torques.

    Height is estimated as the default-pose centre-of-mass height over 0.55
    (the COM of a standing adult sits at about 55 % of stature), measured from
    the lowest contact point; 1 m when the model has no contact points."""
    g = float(np.linalg.norm(model.gravity)) or 9.81
    weight = model.total_mass * g
    q0 = np.array([model.coordinate(c).default_value for c in sk.coordinates])
    poses = sk.body_poses(ca.DM(q0))
    com = np.asarray(ca.evalf(sk.center_of_mass(poses))).ravel()
    if model.contact_points:
        low = min(float(np.asarray(ca.evalf(sk.point_position(poses, c.body, c.location)))[1])
                  for c in model.contact_points)
        height = max((com[1] - low) / 0.55, 0.5)
    else:
        height = 1.0
    return weight, height


@dataclass(frozen=True)
class Layout:
    """Where each block of variables sits in the NLP vector x."""
    n_coef: int
    nq: int
    nm: int
    na: int
    nc: int
    N: int
    n_fp: int

    @property
    def sizes(self) -> list[tuple[str, tuple[int, int]]]:
        return [("C", (self.n_coef, self.nq)), ("T", (1, 1)), ("a", (self.nm, self.N)),
                ("u", (self.na, self.N)), ("e", (self.nq, self.N)), ("lam", (3 * self.nc, self.N)),
                ("fp", (3, self.n_fp))]

    @cached_property
    def slices(self) -> dict[str, tuple[slice, tuple[int, int]]]:
        out, k = {}, 0
        for name, shape in self.sizes:
            n = shape[0] * shape[1]
            out[name] = (slice(k, k + n), shape)
            k += n
        return out

    @property
    def n(self) -> int:
        return sum(s[0] * s[1] for _, s in self.sizes)

    def split(self, x) -> dict[str, np.ndarray]:
        x = np.asarray(x, float).ravel()
        return {name: x[sl].reshape(shape, order="F") for name, (sl, shape) in self.slices.items()}

    def join(self, parts: dict[str, np.ndarray]) -> np.ndarray:
        x = np.zeros(self.n)
        for name, (sl, shape) in self.slices.items():
            if name in parts:
                x[sl] = np.broadcast_to(np.asarray(parts[name], float), shape).ravel(order="F")
        return x


class BSplineCollocation:
    """Builds the NLP of a checked :class:`ConversionProblem`."""

    def __init__(self, problem: ConversionProblem, *, external_bodies: tuple[str, ...] = (),
                 points: int | None = None):
        """``points`` replaces the Gauss points by that many uniformly spaced
        samples with trapezoidal weights (inverse mode's "mesh points")."""
        self.problem = problem.checked()
        opts = problem.options.transcription
        self.model = problem.model
        self.sk = Skeleton(self.model)
        cap = problem.capture
        self.basis = BSplineBasis(opts.n_spans or cap.basis.n_spans)
        if points is None:
            self.s, self.w = self.basis.collocation(opts.points_per_span)
        else:
            self.s = np.linspace(0.0, 1.0, int(points))
            self.w = np.full(len(self.s), 1.0 / (len(self.s) - 1))
            self.w[[0, -1]] *= 0.5
        self.N = len(self.s)
        self.T_capture = cap.duration
        # Contact points that ever touch, and where/when.
        self.contact_points = tuple(dict.fromkeys(ph.point for ph in problem.contacts))
        self.active = np.zeros((self.N, len(self.contact_points)), bool)
        self.footprint = np.zeros((self.N, len(self.contact_points), 3))
        self.phase_of = -np.ones((self.N, len(self.contact_points)), int)
        for p, ph in enumerate(problem.contacts):
            k = self.contact_points.index(ph.point)
            on = (self.s >= ph.start) & (self.s <= ph.end)
            self.active[on, k] = True
            self.footprint[on, k] = ph.footprint
            self.phase_of[on, k] = p
        self.physics = PointPhysics(self.model, self.sk, self.contact_points, problem.springs,
                                    problem.gravity_vector, external_bodies)
        self.weight, self.height = body_scales(self.model, self.sk)
        rot = np.array([self.model.coordinate(c).motion_type != "translational" for c in self.sk.coordinates])
        self.rotational = rot
        self.tau_scale = np.where(rot, self.weight * self.height, self.weight)
        self.q_scale = np.where(rot, 1.0, 0.1)
        self.root = np.array([c in problem.root_coordinates for c in self.sk.coordinates])
        n_fp = len(problem.contacts) if problem.options.contact.footprints == "free" else 0
        self.layout = Layout(self.basis.n_coefficients, self.sk.nq, self.physics.nm, self.physics.na,
                             len(self.contact_points), self.N, n_fp)
        self.capture_coefficients = self._refit_capture()
        self.q_capture = cap.q(cap.t0 + self.s * cap.duration).T  # (nq, N)

    # ------------------------------------------------------------------ helpers
    def _refit_capture(self) -> np.ndarray:
        cap = self.problem.capture
        s_fine = np.linspace(0.0, 1.0, max(200, 8 * self.basis.n_spans))
        B = self.basis.matrix(s_fine)
        return np.linalg.lstsq(B, cap.q(cap.t0 + s_fine * cap.duration), rcond=None)[0]

    def _footprint_rows(self) -> list[tuple[int, int, int]]:
        """(point j, contact k, axis) triples constrained to the footprint:
        an independent subset at the capture pose (pivoted QR)."""
        rows: list[tuple[int, int, int]] = []
        if not self.contact_points:
            return rows
        q_sym = self.sk.q
        poses = self.sk.body_poses(q_sym)
        by = {c.name: c for c in self.model.contact_points}
        pos = ca.vertcat(*[self.sk.point_position(poses, by[n].body, by[n].location)
                           for n in self.contact_points])
        jac = ca.Function("jc", [q_sym], [ca.jacobian(pos, q_sym)])
        cache: dict[tuple, list[tuple[int, int]]] = {}
        for j in range(self.N):
            ks = tuple(np.flatnonzero(self.active[j]))
            if not ks:
                continue
            J = np.asarray(jac(self.q_capture[:, j]))
            cand = [(k, ax) for k in ks for ax in (1, 0, 2)]  # heights first
            key = ks
            if key not in cache:
                M = np.array([J[3 * k + ax] for k, ax in cand])
                _, R, piv = scipy.linalg.qr(M.T, mode="economic", pivoting=True)
                d = np.abs(np.diag(R))
                rank = int(np.sum(d > 1e-8 * max(d.max(), 1e-300)))
                cache[key] = sorted(cand[i] for i in piv[:rank])
            rows.extend((j, k, ax) for k, ax in cache[key])
        return rows

    # ------------------------------------------------------------------ the NLP
    @cached_property
    def nlp(self) -> dict:
        L = self.layout
        x = ca.MX.sym("x", L.n)
        parts = {name: ca.reshape(x[sl], *shape) for name, (sl, shape) in L.slices.items()}
        scale = ca.MX.sym("scale", L.nm)
        qcap = ca.MX.sym("qcap", L.nq, self.N)
        ext = ca.MX.sym("ext", 9 * self.physics.ne, self.N)
        p = ca.vertcat(scale, ca.vec(qcap), ca.vec(ext))
        C, Tf = parts["C"], parts["T"]
        T = self.T_capture * Tf
        B0, B1, B2 = (ca.DM(self.basis.matrix(self.s, d)) for d in (0, 1, 2))
        Q = ca.mtimes(C.T, B0.T)
        Qd = ca.mtimes(C.T, B1.T) / T
        Qdd = ca.mtimes(C.T, B2.T) / T**2
        tau_s = ca.DM(self.tau_scale)
        E = parts["e"] * ca.repmat(tau_s, 1, self.N)
        lam = parts["lam"] * self.weight
        fn = self.physics.function.map(self.N)
        res, F, CP = fn(Q, Qd, Qdd, parts["a"], parts["u"], E, lam, ext, ca.repmat(scale, 1, self.N))
        g = [ca.vec(res / ca.repmat(tau_s, 1, self.N))]
        lbg = [np.zeros(L.nq * self.N)]
        ubg = [np.zeros(L.nq * self.N)]
        # Footprints.
        rows = self._footprint_rows()
        self.footprint_rows = rows
        if rows:
            flat = ca.vec(CP)
            idx = [j * 3 * L.nc + 3 * k + ax for j, k, ax in rows]
            pos = flat[idx]
            if L.n_fp:
                fpv = parts["fp"]
                target = ca.vertcat(*[fpv[ax, self.phase_of[j, k]] if ax != 1 else 0 * fpv[0, 0]
                                      + self.footprint[j, k, 1] for j, k, ax in rows])
                g.append(pos - target)
                lbg.append(np.zeros(len(rows)))
                ubg.append(np.zeros(len(rows)))
            else:
                g.append(pos)
                tgt = np.array([self.footprint[j, k, ax] for j, k, ax in rows])
                lbg.append(tgt)
                ubg.append(tgt)
        # Friction pyramid on active contacts: mu*ly ± lx >= 0, mu*ly ± lz >= 0.
        mu = self.problem.options.contact.friction
        fr = []
        lam_s = parts["lam"]
        for j in range(self.N):
            for k in np.flatnonzero(self.active[j]):
                ly = lam_s[3 * k + 1, j]
                for ax in (0, 2):
                    fr.append(mu * ly + lam_s[3 * k + ax, j])
                    fr.append(mu * ly - lam_s[3 * k + ax, j])
        if fr:
            g.append(ca.vertcat(*fr))
            lbg.append(np.zeros(len(fr)))
            ubg.append(np.full(len(fr), np.inf))
        # Objective.
        w = ca.DM(self.w).T
        wts = self.problem.options.weights
        paper = self.problem.options.objective == "paper"
        J_res = Tf * ca.mtimes(w, ca.sum1(parts["e"] ** 2).T)
        dq = (Q - qcap) / ca.repmat(ca.DM(self.q_scale), 1, self.N)
        J_track = ca.mtimes(w, ca.sum1(dq ** 2).T)
        J_eff = ca.mtimes(w, ca.sum1(parts["a"] ** 2).T) / max(L.nm, 1)
        J_act = ca.mtimes(w, ca.sum1(parts["u"] ** 2).T) / max(L.na, 1)
        if paper:
            f = J_res
        else:
            f = (wts.residual * J_res + wts.tracking * J_track + wts.effort * J_eff
                 + wts.actuator * J_act)
        terms = ca.Function("terms", [x, p], [J_res, J_track, J_eff, J_act, T, res, F, CP, Q, Qd, Qdd],
                            ["x", "p"], ["J_res", "J_track", "J_effort", "J_actuator", "T",
                                         "residual", "f", "contact", "q", "qd", "qdd"])
        return {"x": x, "p": p, "f": f, "g": ca.vertcat(*g),
                "lbg": np.concatenate(lbg), "ubg": np.concatenate(ubg), "terms": terms}

    # ------------------------------------------------------------------ bounds and guesses
    def bounds(self, *, fix_motion: bool = False) -> tuple[np.ndarray, np.ndarray]:
        L = self.layout
        lo = {k: np.full(shape, -np.inf) for k, (_, shape) in L.slices.items()}
        hi = {k: np.full(shape, np.inf) for k, (_, shape) in L.slices.items()}
        cap = self.capture_coefficients
        for i, name in enumerate(self.sk.coordinates):
            c = self.model.coordinate(name)
            r0, r1 = c.range
            if not self.root[i] and np.isfinite(r0) and np.isfinite(r1) and r1 - r0 < 100:
                lo["C"][:, i] = min(r0, cap[:, i].min())
                hi["C"][:, i] = max(r1, cap[:, i].max())
        d0, d1 = self.problem.options.transcription.duration_bounds
        lo["T"][:], hi["T"][:] = d0, d1
        lo["a"][:], hi["a"][:] = 0.0, 1.0
        for k, act in enumerate(self.model.actuators):
            lo["u"][k, :], hi["u"][k, :] = act.min_control, act.max_control
        lam_lo = np.zeros((3 * L.nc, self.N))
        lam_hi = np.zeros((3 * L.nc, self.N))
        for j in range(self.N):
            for k in np.flatnonzero(self.active[j]):
                lam_lo[3 * k + 0, j] = lam_lo[3 * k + 2, j] = -np.inf
                lam_hi[3 * k:3 * k + 3, j] = np.inf
        lo["lam"], hi["lam"] = lam_lo, lam_hi
        if fix_motion:
            lo["C"] = hi["C"] = cap
            lo["T"][:] = hi["T"][:] = 1.0
        return L.join(lo), L.join(hi)

    def initial_guess(self) -> np.ndarray:
        L = self.layout
        lam = np.zeros((3 * L.nc, self.N))
        n_on = self.active.sum(axis=1)
        for j in range(self.N):
            for k in np.flatnonzero(self.active[j]):
                lam[3 * k + 1, j] = 1.0 / n_on[j]
        fp = np.zeros((3, L.n_fp))
        for p, ph in enumerate(self.problem.contacts[:L.n_fp]):
            fp[:, p] = ph.footprint
        return L.join({"C": self.capture_coefficients, "T": 1.0, "a": 0.05, "lam": lam, "fp": fp})

    def parameters(self, scale=None, ext=None) -> np.ndarray:
        L = self.layout
        sc = np.array([m.max_force_scale for m in self.model.muscles]) if scale is None else np.asarray(scale, float)
        ex = np.zeros((9 * self.physics.ne, self.N)) if ext is None else np.asarray(ext, float)
        return np.concatenate([sc, self.q_capture.ravel(order="F"), ex.ravel(order="F")])
