"""The paper's own method, kept for comparison (``solver.method: bfgs``).

Komura & Shinagawa minimise J(θ) = ∫ ‖τ_ext‖² + ‖s‖² dt over the B-spline
coefficients and the duration with BFGS, where at each sample a small QP
finds the least supplementary torque the muscles leave over.  Here, at each
collocation point, one bounded least-squares problem covers both terms:

    min_z ‖(r0(θ) − M(θ) z) / σ‖²,   z = (activations ∈ [0,1], actuator
    controls within their limits, ground reactions as non-negative
    combinations of the friction pyramid's corner edges —
    ocp.convert.closing_forces)

whose residual on the root coordinates is s and elsewhere τ_ext, exactly as
in the NLP — the same J on the same data.  Because the constraints on z do
not depend on θ, the envelope theorem gives dJ/dθ = ∂J/∂θ at the optimal z
(no finite differences unless asked).  The duration factor is optimised
through T/T_capture = lo + (hi − lo)(1 + tanh φ)/2, which keeps it inside
``duration_bounds`` (BFGS is unconstrained; equal bounds fix it); contact points in contact are kept on their
footprints by the NLP's footprint penalty (``weights.footprint``) and the
ground reactions carry the NLP's contact regulariser, so that BFGS minimises
exactly the objective of IPOPT with ``objective: paper`` and
``contact.footprints: penalty``; joint ranges are not enforced, as in the
paper.
"""
from __future__ import annotations

import time
from dataclasses import replace

import casadi as ca
import numpy as np
from scipy.optimize import minimize

from .closing_forces import ClosingForces
from .solution import Solution
from .transcription import FOOTPRINT_UNIT_M, BSplineCollocation


class _TimeUp(Exception):
    pass


class BfgsSolver:
    def __init__(self, tr: BSplineCollocation):
        self.tr = tr
        self.forces = ClosingForces(tr)
        self._build()

    def _build(self):
        tr = self.tr
        L = tr.layout
        cf = self.forces
        # J(θ, z*) and its gradient in θ.
        C = ca.MX.sym("C", L.n_coef, L.nq)
        lo, hi = tr.problem.options.transcription.duration_bounds
        self.duration_bounds = (lo, hi)
        self.free_duration = hi > lo
        # BFGS is unconstrained: the duration factor is lo + (hi − lo)(1 + tanh φ)/2.
        phi = ca.MX.sym("phi", 1 if self.free_duration else 0)
        Tf = lo + (hi - lo) * (1 + ca.tanh(phi)) / 2 if self.free_duration else ca.MX(lo)
        self.duration_factor = ca.Function("Tf", [phi], [Tf])
        Z = ca.MX.sym("Z", cf.nz, tr.N)
        P_scale = ca.MX.sym("scale", L.nm)
        P_ext = ca.MX.sym("ext", 9 * tr.physics.ne, tr.N)
        T = tr.T_capture * Tf
        B0, B1, B2 = (ca.sparsify(ca.DM(tr.basis.matrix(tr.s, d)), 1e-14) for d in (0, 1, 2))
        Q = ca.mtimes(C.T, B0.T)
        Qd = ca.mtimes(C.T, B1.T) / T
        Qdd = ca.mtimes(C.T, B2.T) / T**2
        R, CP = cf.residual.map(tr.N)(Q, Qd, Qdd, Z, ca.repmat(P_scale, 1, tr.N), P_ext)
        w = ca.DM(tr.w).T
        J = Tf * ca.mtimes(w, ca.sum1(R ** 2).T)
        # The NLP's own regularisers, so both methods minimise one objective:
        # the footprint penalty, and the contact-force term of the inner problem.
        # Unconstrained, BFGS holds footprints by the penalty alone, whatever
        # contact.footprints says: the penalty keeps its "penalty" weight.
        opts = tr.problem.options
        _, reg_fp = replace(opts, contact=replace(opts.contact, footprints="penalty")).regulariser_scales
        pen = 0
        idx, target, wts = [], [], []
        for j in range(tr.N):
            for k in np.flatnonzero(tr.active[j]):
                for ax in range(3):
                    idx.append(j * 3 * L.nc + 3 * k + ax)
                    target.append(tr.footprint[j, k, ax])
                    wts.append(tr.w[j])
        if idx:
            d = ca.vec(CP)[idx] - ca.DM(target)
            pen = (reg_fp * tr.problem.options.weights.footprint / FOOTPRINT_UNIT_M ** 2
                   * ca.dot(ca.DM(wts), d ** 2))
        first = L.nm + L.na
        lam_all = ca.mtimes(ca.DM(cf.edge_block), Z[first:, :]) if L.nc else ca.MX(0, tr.N)
        reg = cf.contact_weight * ca.mtimes(w, ca.sum1(lam_all ** 2).T) if L.nc else 0
        theta = ca.vertcat(ca.vec(C), phi)
        total = J + reg + pen
        self.objective = ca.Function("J", [theta, Z, P_scale, P_ext], [total, ca.gradient(total, theta), J, pen])
        self.kinematics = ca.Function("kin", [theta], [Q, Qd, Qdd])

    def _inner(self, theta, scale, ext):
        """The per-point bounded least squares at θ; returns Z* (nz × N)."""
        Q, Qd, Qdd = self.kinematics(theta)
        n_c = self.tr.layout.n_coef * self.tr.layout.nq
        return self.forces.solve(Q, Qd, Qdd, scale, ext, float(self.duration_factor(theta[n_c:])))[0]

    def solve(self, *, scale=None, ext=None, theta0=None, time_cap_s: float | None = None,
              gradient: str | None = None) -> Solution:
        tr = self.tr
        opts = tr.problem.options.solver
        cap = opts.time_cap_s if time_cap_s is None else time_cap_s
        grad_mode = gradient or opts.bfgs_gradient
        sc, ex = tr.muscle_scales(scale), tr.external_loads(ext)
        if theta0 is None:
            th0 = tr.capture_coefficients.ravel(order="F")
            if self.free_duration:
                lo, hi = self.duration_bounds
                th0 = np.concatenate([th0, [np.arctanh(np.clip(2 * (1 - lo) / (hi - lo) - 1, -0.999, 0.999))]])
        else:
            th0 = theta0
        t_start = time.perf_counter()
        best = {"f": np.inf, "theta": th0.copy(), "evals": 0, "history": []}

        def fun(theta):
            if time.perf_counter() - t_start > cap:
                raise _TimeUp()
            Z = self._inner(theta, sc, ex)
            f, g, J, pen = self.objective(theta, Z, sc, ex)
            f = float(f)
            best["evals"] += 1
            if f < best["f"]:
                best.update(f=f, theta=theta.copy(), Z=Z, J=float(J), pen=float(pen))
            best["history"].append((time.perf_counter() - t_start, float(J)))
            return f, np.asarray(g).ravel()

        def fun_fd(theta):
            f, _ = fun(theta)
            return f

        status, iterations = "unknown", [0]

        def count(_):           # also when the time cap stops it mid-run
            iterations[0] += 1

        try:
            if grad_mode == "envelope":
                res = minimize(fun, th0, jac=True, method="BFGS", callback=count,
                               options={"maxiter": opts.max_iterations, "gtol": opts.tolerance})
            else:
                res = minimize(fun_fd, th0, jac=None, method="BFGS", callback=count,
                               options={"maxiter": opts.max_iterations, "gtol": opts.tolerance})
            status = "Solve_Succeeded" if res.success else f"BFGS: {res.message}"
            converged = bool(res.success)
        except _TimeUp:
            status, converged = "Maximum_WallTime_Exceeded", False
        wall = time.perf_counter() - t_start
        theta = best["theta"]
        Z = best.get("Z", self._inner(theta, sc, ex))
        p = tr.parameters(sc, ext)
        x = self._to_nlp_x(theta, Z, sc, ex)
        from .ipopt import build_solution
        stats = {"solve_wall_s": wall, "function_evaluations": best["evals"],
                 "footprint_penalty": best.get("pen", float("nan")), "J_history": best["history"],
                 "gradient": grad_mode}
        return build_solution(tr, x, p, solver="bfgs", status=status,
                              converged=converged, iterations=iterations[0], stats=stats, mode="convert")

    def _to_nlp_x(self, theta, Z, scale, ext) -> np.ndarray:
        """Express (θ, z*) as an NLP point so both methods report alike."""
        tr = self.tr
        L = tr.layout
        n_c = L.n_coef * L.nq
        C = theta[:n_c].reshape((L.n_coef, L.nq), order="F")
        Tf = float(self.duration_factor(theta[n_c:]))
        Q, Qd, Qdd = self.kinematics(theta)
        r0, M = (np.asarray(v) for v in self.forces.data(Q, Qd, Qdd, np.repeat(scale[:, None], tr.N, 1), ext))
        return self.forces.nlp_point(C, Tf, Z, r0, M)
