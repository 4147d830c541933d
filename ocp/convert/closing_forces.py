"""The forces that close the dynamics of a given motion, point by point.

With the motion fixed, every collocation point's dynamics residual is
linear in its forces z = (activations ∈ [0, 1], actuator controls within
their limits, ground reactions as non-negative combinations of the friction
pyramid's corner edges): ρ(z) = r0 − M z, in the NLP's scaled τ_ext units.
The conversion objective restricted to one point is then a bounded least
squares

    min_z  Tf‖ρ(z)‖² + ε_a‖a‖² + ε_u‖u‖² + ε_λ‖λ‖²,

the ε the objective's own effort, actuator and contact weights relative to
J's.  It is the paper's inner QP (the BFGS method solves it at every
evaluation), and with the objective's weights it is the exact inverse-mode
problem: the forces the capture needs, in a fraction of a second instead of
an IPOPT solve.  With :meth:`ClosingForces.kkt_multipliers` it is the paper
objective's starting point (``run.solve_problem``); for the tracking
objective it was measured no better than the IPOPT inverse solve, whose
full-solve iteration counts swing with tiny changes of the start.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.optimize import lsq_linear

from .transcription import BSplineCollocation


def pyramid_edges(mu: float) -> np.ndarray:
    """The four corner edges (3 × 4) of the friction pyramid |λx|, |λz| ≤ μ λy:
    their non-negative combinations are exactly the NLP's friction rows."""
    return np.array([[mu, 1, mu], [mu, 1, -mu], [-mu, 1, mu], [-mu, 1, -mu]], float).T


class ClosingForces:
    """Per-point bounded least squares for the forces of a motion, weighted
    as the transcription's objective weighs them: with ``objective: paper``
    J and the contact regulariser (what the BFGS method minimises), with
    ``tracking`` also the effort and actuator terms."""

    def __init__(self, tr: BSplineCollocation):
        self.tr = tr
        L = tr.layout
        self.nm, self.na, self.nc = L.nm, L.na, L.nc
        self.edges = pyramid_edges(tr.problem.options.contact.friction)
        self.edge_block = np.kron(np.eye(L.nc), self.edges)          # λ̃ = E β, (3nc × 4nc)
        self.nz = L.nm + L.na + 4 * L.nc
        q, qd, qdd = (ca.SX.sym(n, L.nq) for n in ("q", "qd", "qdd"))
        z = ca.SX.sym("z", self.nz)
        a, u, beta = z[:L.nm], z[L.nm:L.nm + L.na], z[L.nm + L.na:]
        lam = ca.mtimes(ca.DM(self.edge_block), beta) if L.nc else ca.SX.zeros(0, 1)
        scale = ca.SX.sym("scale", L.nm)
        ext = ca.SX.sym("ext", 9 * tr.physics.ne)
        res, _, cpos = tr.physics.function(q, qd, qdd, a, u, ca.DM.zeros(L.nq), lam * tr.weight, ext, scale)
        rho = res / ca.DM(tr.tau_scale)
        #: ρ (scaled τ_ext) and the contact positions at one point, of z.
        self.residual = ca.Function("closing_residual", [q, qd, qdd, z, scale, ext], [rho, cpos])
        r0 = ca.substitute(rho, z, ca.DM.zeros(self.nz))
        self.data = ca.Function("closing_data", [q, qd, qdd, scale, ext],
                                [r0, -ca.jacobian(rho, z)]).map(tr.N)
        opts = tr.problem.options
        w = opts.weights
        reg_contact, _ = opts.regulariser_scales
        self.contact_weight = reg_contact * w.contact / max(L.nc, 1)
        if opts.objective == "paper":
            self.j_weight, self.effort_weight, self.actuator_weight = 1.0, 0.0, 0.0
        else:
            self.j_weight = w.residual
            self.effort_weight = w.effort / max(L.nm, 1)
            self.actuator_weight = w.actuator / max(L.na, 1)
        lo_u = [act.min_control for act in tr.model.actuators]
        hi_u = [act.max_control for act in tr.model.actuators]
        self.lower = np.concatenate([np.zeros(L.nm), lo_u, np.zeros(4 * L.nc)])
        self.upper = np.concatenate([np.ones(L.nm), hi_u, np.full(4 * L.nc, np.inf)])

    def _regulariser_rows(self, Tf: float) -> np.ndarray:
        """Rows R with ‖R z‖² = (ε_a‖a‖² + ε_u‖u‖² + ε_λ‖λ‖²) / (j_weight·Tf)."""
        k = 1.0 / (self.j_weight * Tf)
        blocks = [np.sqrt(k * self.effort_weight) * np.eye(self.nm) if self.effort_weight else np.zeros((0, self.nm)),
                  np.sqrt(k * self.actuator_weight) * np.eye(self.na) if self.actuator_weight else np.zeros((0, self.na)),
                  np.sqrt(k * self.contact_weight) * self.edge_block if self.nc else np.zeros((0, 0))]
        R = np.zeros((sum(b.shape[0] for b in blocks), self.nz))
        r = c = 0
        for b in blocks:
            R[r:r + b.shape[0], c:c + b.shape[1]] = b
            r, c = r + b.shape[0], c + b.shape[1]
        return R

    def solve(self, Q, Qd, Qdd, scale, ext, Tf: float):
        """Z* (nz × N), r0 (nq × N) and M (nq × nz·N) of the motion (Q, Q̇, Q̈)."""
        tr = self.tr
        r0, M = self.data(Q, Qd, Qdd, np.repeat(np.asarray(scale, float)[:, None], tr.N, 1), ext)
        r0, M = np.asarray(r0), np.asarray(M)
        R = self._regulariser_rows(Tf)
        first = self.nm + self.na
        Z = np.zeros((self.nz, tr.N))
        for j in range(tr.N):
            # Ground reaction only at the contact points on the ground.
            cols = np.concatenate([np.arange(first)] + [first + 4 * k + np.arange(4)
                                                       for k in np.flatnonzero(tr.active[j])]).astype(int)
            if not cols.size:
                continue
            A = np.vstack([M[:, j * self.nz + cols], R[:, cols]])
            b = np.concatenate([r0[:, j], np.zeros(R.shape[0])])
            Z[cols, j] = lsq_linear(A, b, bounds=(self.lower[cols], self.upper[cols]), method="bvls").x
        return Z, r0, M

    def contact_forces(self, Z) -> np.ndarray:
        """λ (3nc × N), in body weights, of the edge weights in Z."""
        beta = Z[self.nm + self.na:]
        return self.edge_block @ beta if self.nc else np.zeros((0, Z.shape[1]))

    def nlp_point(self, C, Tf: float, Z, r0, M) -> np.ndarray:
        """(C, Tf, Z) as an NLP point, τ_ext what the forces leave over."""
        tr = self.tr
        e = np.column_stack([r0[:, j] - M[:, j * self.nz:(j + 1) * self.nz] @ Z[:, j] for j in range(tr.N)])
        return tr.layout.join({"C": C, "T": Tf, "a": Z[:self.nm], "u": Z[self.nm:self.nm + self.na],
                               "e": e, "lam": self.contact_forces(Z), "fp": tr.captured_footprints})

    def capture_point(self, scale=None, ext=None) -> np.ndarray:
        """The NLP point of the capture (duration as captured) with its
        closing forces: the inverse-mode solution, IPOPT's start."""
        tr = self.tr
        C = tr.capture_coefficients
        basis = [tr.basis.matrix(tr.s, d) for d in (0, 1, 2)]
        T = tr.T_capture
        Q, Qd, Qdd = (basis[0] @ C).T, (basis[1] @ C).T / T, (basis[2] @ C).T / T ** 2
        Z, r0, M = self.solve(Q, Qd, Qdd, tr.muscle_scales(scale), tr.external_loads(ext), 1.0)
        return self.nlp_point(C, 1.0, Z, r0, M)

    def kkt_multipliers(self, x: np.ndarray, p: np.ndarray):
        """Multipliers consistent with the point ``x`` of closing forces, as
        IPOPT's warm start for the full problem.

        The dynamics rows' multipliers are exact: τ_ext is free and enters
        its row alone, so stationarity in e gives λ = ∂φ/∂e = 2·w·(J
        weight)·T·e.  The bounds active at x take the rest of the
        Lagrangian's gradient (the force variables' reduced gradients); the
        motion's (C, T) and all other rows start at zero, as the motion is
        free in the full problem.  Returns (lam_x, lam_g) in CasADi's sign
        convention."""
        tr = self.tr
        L = tr.layout
        n_dyn = tr.nlp["n_pointwise_rows"]
        parts = L.split(x)
        lam_g = np.zeros(tr.nlp["g"].numel())
        lam_g[:n_dyn] = (2.0 * self.j_weight * float(parts["T"].squeeze()) * parts["e"]
                         * tr.w[None, :]).ravel(order="F")
        d = tr.nlp["derivatives"]
        grad = np.asarray(d["grad_f"](x, p)[1]).ravel()
        grad += np.asarray(ca.mtimes(d["jac_g"](x, p)[1].T, ca.DM(lam_g))).ravel()
        lbx, ubx = tr.bounds()
        active = (np.isclose(x, lbx) | np.isclose(x, ubx)) & (lbx < ubx)
        lam_x = np.where(active, -grad, 0.0)
        for block in ("C", "T"):
            lam_x[L.slices[block][0]] = 0.0
        return lam_x, lam_g
