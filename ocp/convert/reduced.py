"""The paper's J(θ): the objective as a function of the motion alone.

Komura & Shinagawa optimise over the B-spline coefficients C and the
duration only; the forces at each sample are the solution of a small QP
given the motion.  Here θ = (vec C, φ) with the duration factor
T/T_capture = lo + (hi − lo)(1 + tanh φ)/2 (BFGS is unconstrained; equal
bounds fix T and drop φ), and at each collocation point the forces z are
the bounded least squares of :mod:`.closing_forces` — solved warm from the
previous evaluation's active set (:mod:`.active_set`).  The value is the
NLP's objective at the point built from (θ, z*), every goal included
(:mod:`.goals`), plus the least squares' ridge on the forces no goal
regularises, so that f is exactly the inner problems' optimum and the
envelope theorem holds: the bounds on z do not depend on θ, so

    df/dθ = ∂f/∂θ (θ, z*).

That gradient is assembled as IPOPT's is (:mod:`.assembly`): one point's
φ and its derivatives in (q, q̇, q̈, T) as an SX function of the point,
mapped over the points on the worker threads, then the chain rule through
the B-spline matrices (q = B₀C, q̇ = B₁C/T, q̈ = B₂C/T²).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .assembly import buffered_points, objective_density, terminal_expr
from .closing_forces import RIDGE, ClosingForces


@dataclass
class Evaluation:
    f: float
    gradient: np.ndarray
    J: float              # J scaled (eq. 9): T/T_capture ∫ ‖τ_ext‖² ds
    Z: np.ndarray         # the forces, nz × N
    ridge: float          # the least squares' ridge in f (not an NLP goal): f − ridge is the NLP's f


class ReducedObjective:
    """f(θ) and its envelope gradient for the goals ``goals``."""

    def __init__(self, tr, goals):
        self.tr = tr
        self.goals = goals
        self.forces = cf = ClosingForces(tr, goals)
        self.inner = cf.active_set()
        L = tr.layout
        self.n_coef, self.nq = L.shape("C")
        lo, hi = tr.problem.options.transcription.duration_bounds
        self.duration_bounds = (lo, hi)
        self.free_duration = hi > lo
        self.n = self.n_coef * self.nq + (1 if self.free_duration else 0)
        self.B = [tr.basis.matrix(tr.s, d) for d in (0, 1, 2)]      # N × n_coef each
        self.w = np.asarray(tr.w, float)
        self._point = buffered_points(tr, self._point_function())
        motion_rows = self._motion_rows_function()
        self._motion_rows = None if motion_rows is None else buffered_points(tr, motion_rows)
        Tf = ca.MX.sym("Tf")
        C = ca.MX.sym("C", tr.basis.n_coefficients, tr.layout_counts.nq)
        end = terminal_expr(tr, {"T": Tf, "C": C}, goals)
        self._terminal = None if end is None else ca.Function(
            "terminal", [C, Tf], [end, ca.gradient(end, C), ca.gradient(end, Tf)])

    def _point_symbols(self):
        """One point's symbols: q, q̇, q̈, the closing forces' z, T/T_capture, the point parameters."""
        nq = self.tr.layout_counts.nq
        q, qd, qdd = (ca.SX.sym(n, nq) for n in ("q", "qd", "qdd"))
        _, pp = self.tr.space.symbols()
        return q, qd, qdd, ca.SX.sym("z", self.forces.nz), ca.SX.sym("Tf"), pp

    def _point_function(self) -> ca.Function:
        """One point's φ (every goal, at τ_ext = ρ(z), plus the ridge) and
        its gradient in (q, q̇, q̈, T/T_capture) at fixed z."""
        tr, cf = self.tr, self.forces
        q, qd, qdd, z, Tf, pp = self._point_symbols()
        rho, _ = cf._residual(q, qd, qdd, z, Tf, pp)
        y = cf._local(q, qd, qdd, z, Tf, pp, rho)
        phi = objective_density(tr.space.point(y, pp), self.goals)
        if cf.ridge_columns.size:
            j_weight = next((g.weight for g in self.goals if g.name == "residual"), 1.0)
            w = tr.pp_layout.split_sym(pp)["w"]
            phi = phi + w * j_weight * Tf * RIDGE * ca.sumsqr(z[cf.ridge_columns.tolist()])
        grads = [ca.gradient(phi, v) for v in (q, qd, qdd, Tf)]
        return ca.Function("reduced_point", [q, qd, qdd, Tf, z, pp], [phi, *grads])

    def _motion_rows_function(self) -> ca.Function | None:
        """The weighted rows (φ_goal = ‖rows‖²) of the least-squares goals
        that do not involve the forces — the footprint drift, tracking — and
        their Jacobians in (q, q̇, q̈): the exact Gauss–Newton curvature of
        those goals, BFGS's initial Hessian (None when there are none)."""
        tr, cf = self.tr, self.forces
        q, qd, qdd, z, Tf, pp = self._point_symbols()
        e = ca.SX.sym("e", tr.layout_counts.nq)
        pt = tr.space.point(cf._local(q, qd, qdd, z, Tf, pp, e), pp)
        rows = []
        for g in self.goals:
            parts = g.rows_parts(pt)
            if parts is None or not parts[0].numel() or ca.depends_on(parts[0], ca.vertcat(z, e, Tf)):
                continue
            rows.append(ca.sqrt(pt.weight * (g.weight / parts[1])) * parts[0])
        if not rows:
            return None
        R = ca.vertcat(*rows)
        return ca.Function("motion_rows", [q, qd, qdd, pp],
                           [ca.densify(R)] + [ca.densify(ca.jacobian(R, v)) for v in (q, qd, qdd)])

    def motion_rows(self, theta, PP) -> np.ndarray:
        """The force-free goals' weighted rows at θ (r × N): Σ ‖rows‖² is their part of f."""
        Q, Qd, Qdd, _ = self.motion(theta)
        return np.array(self._motion_rows(Q, Qd, Qdd, PP)[0])

    def gauss_newton(self, theta, PP) -> np.ndarray:
        """∇²f's Gauss–Newton part from the force-free goals at θ (n × n;
        zero where they do not reach, as on the duration)."""
        H = np.zeros((self.n, self.n))
        if self._motion_rows is None:
            return H
        Q, Qd, Qdd, Tf = self.motion(theta)
        T = self.tr.T_capture * Tf
        Jq, Jqd, Jqdd = (np.array(v) for v in self._motion_rows(Q, Qd, Qdd, PP)[1:])    # r × (nq·N)
        N, nq = self.tr.N, self.nq
        r = Jq.shape[0]
        B0, B1, B2 = self.B
        # ∂rows_j/∂C[i, c] = Jq_j[:, c] B0[j, i] + Jq̇_j[:, c] B1[j, i]/T + Jq̈_j[:, c] B2[j, i]/T²
        Jt = sum(np.einsum("rjc,ji->jrci", Jx.reshape(r, N, nq), Bx) / T ** d
                 for d, (Jx, Bx) in enumerate(((Jq, B0), (Jqd, B1), (Jqdd, B2))))
        Jt = Jt.reshape(N * r, nq * self.n_coef)
        k = nq * self.n_coef
        H[:k, :k] = Jt.T @ Jt
        return H

    # ------------------------------------------------------------------ θ
    def duration_factor(self, theta) -> float:
        if not self.free_duration:
            return float(self.duration_bounds[0])
        lo, hi = self.duration_bounds
        return lo + (hi - lo) * (1 + np.tanh(theta[-1])) / 2

    def coefficients(self, theta) -> np.ndarray:
        return np.asarray(theta[:self.n_coef * self.nq]).reshape(self.n_coef, self.nq, order="F")

    def start(self) -> np.ndarray:
        """θ of the capture (duration as captured)."""
        th0 = self.tr.capture_coefficients.ravel(order="F")
        if self.free_duration:
            lo, hi = self.duration_bounds
            th0 = np.concatenate([th0, [np.arctanh(np.clip(2 * (1 - lo) / (hi - lo) - 1, -0.999, 0.999))]])
        return th0

    def motion(self, theta):
        """(Q, Q̇, Q̈) (nq × N each) and T/T_capture."""
        C, Tf = self.coefficients(theta), self.duration_factor(theta)
        T = self.tr.T_capture * Tf
        B0, B1, B2 = self.B
        return (B0 @ C).T, (B1 @ C).T / T, (B2 @ C).T / T ** 2, Tf

    # ------------------------------------------------------------------ f, ∇f
    def evaluate(self, theta, PP, *, warm: bool = True, reference: float | bool = False) -> Evaluation:
        """f, ∇f and J at θ; the forces from the warm active set (``warm``
        False: without a guess), or with ``reference`` by SciPy's BVLS at
        every point from scratch (the check of the warm start; a number is
        BVLS's tolerance, True its default)."""
        theta = np.asarray(theta, float)
        Q, Qd, Qdd, Tf = self.motion(theta)
        r0, M, c2 = stacked = self.forces.stacked(Q, Qd, Qdd, PP, Tf)
        if not (np.all(np.isfinite(r0)) and np.all(np.isfinite(M))):
            # A line-search trial far outside the motion's domain: an
            # infinite f sends the line search back.
            return Evaluation(np.inf, np.zeros(self.n), np.inf, np.zeros((self.forces.nz, self.tr.N)), 0.0)
        if reference:
            Z = self.inner.bvls(*stacked, **({} if reference is True else {"tol": float(reference)}))
        else:
            Z = self.inner.solve(*stacked, warm=warm)                  # N × nz
        phi, gq, gqd, gqdd, gT = self._point(Q, Qd, Qdd, Tf, Z.T, PP)
        f = float(phi.sum())
        T = self.tr.T_capture * Tf
        B0, B1, B2 = self.B
        dC = B0.T @ gq.T + B1.T @ gqd.T / T + B2.T @ gqdd.T / T ** 2
        grad = dC.ravel(order="F")
        dTf = float(gT.sum() - (np.sum(gqd * Qd) + 2 * np.sum(gqdd * Qdd)) / Tf)
        if self._terminal is not None:
            v, dvC, dv = self._terminal(self.coefficients(theta), Tf)
            f += float(v)
            grad = grad + np.asarray(dvC).ravel(order="F")
            dTf += float(dv)
        if self.free_duration:
            lo, hi = self.duration_bounds
            grad = np.concatenate([grad, [dTf * (hi - lo) / 2 * (1 - np.tanh(theta[-1]) ** 2)]])
        nq = self.nq
        rho = r0[:, :nq] - np.einsum("nrk,nk->nr", M[:, :nq, :], Z)
        J = Tf * float(self.w @ np.sum(rho ** 2, axis=1))
        ridge = 0.0
        if self.forces.ridge_columns.size:
            j_weight = next((g.weight for g in self.goals if g.name == "residual"), 1.0)
            ridge = j_weight * Tf * RIDGE * float(self.w @ np.sum(Z[:, self.forces.ridge_columns] ** 2, axis=1))
        return Evaluation(f, grad, J, Z.T, ridge)

    def nlp_point(self, theta, Z, PP) -> np.ndarray:
        """(θ, z*) as an NLP point, so that both methods report alike."""
        Q, Qd, Qdd, Tf = self.motion(theta)
        return self.forces.nlp_point(self.coefficients(theta), Tf, Z, Q, Qd, Qdd, PP)
