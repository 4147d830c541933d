"""The forces that close the dynamics of a given motion, point by point.

With the motion fixed, every collocation point's dynamics residual is
linear in its forces z = (activations ∈ [0, 1], actuator controls within
their limits, ground reactions as non-negative combinations of the friction
pyramid's corner edges): ρ(z) = r0 − M z, in the NLP's scaled τ_ext units.
The goals that are least squares in z — J's residual, and with the tracking
objective effort, actuator and contact distribution — then make one point's
objective a bounded least squares

    min_z  Σ_goals weight · ‖rows_goal(z)‖²   (rows affine in z, τ_ext = ρ(z))

built from the goals' own ``rows`` (:mod:`.goals`), so it is always the
objective the NLP minimises, restricted to one point.  It is the paper's
inner QP (the BFGS method solves it at every evaluation), and with the
tracking objective's goals it is the exact inverse-mode problem: the forces
the capture needs, in a fraction of a second instead of an IPOPT solve.
With :meth:`ClosingForces.kkt_multipliers` it is the paper objective's
starting point (``ocp.convert.solve.solve_problem``).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .active_set import WarmBoundedLeastSquares
from .assembly import buffered_points

#: Ridge (in the least squares' units: J's weight × duration factor) on the
#: forces no goal regularises; see ClosingForces.
RIDGE = 1e-10


def _diagonal_in(rows, z) -> bool:
    """Is every row c·z_i of one variable (nothing else, no constant)?"""
    jac = ca.jacobian(rows, z)
    one_each = sorted(jac.sparsity().row()) == list(range(rows.numel()))
    return (one_each and not ca.depends_on(jac, z)
            and bool(ca.substitute(rows, z, ca.DM.zeros(z.numel())).is_zero()))


def pyramid_edges(mu: float) -> np.ndarray:
    """The four corner edges (3 × 4) of the friction pyramid |λx|, |λz| ≤ μ λy:
    their non-negative combinations are exactly the NLP's friction rows."""
    return np.array([[mu, 1, mu], [mu, 1, -mu], [-mu, 1, mu], [-mu, 1, -mu]], float).T


class ClosingForces:
    """Per-point bounded least squares for the forces of a motion, weighted
    as ``goals`` (default: the transcription's) weigh them."""

    def __init__(self, tr, goals=None):
        if tr.states:
            raise ValueError("closing forces need the forces as per-point variables; states "
                             f"({', '.join(s.name for s in tr.states)}) make them part of the motion")
        self.tr = tr
        goals = tr.goals if goals is None else goals
        c = tr.layout_counts
        self.nm, self.na, self.nc = c.nm, c.na, c.nc
        self.edges = pyramid_edges(tr.problem.options.contact.friction)
        self.edge_block = np.kron(np.eye(c.nc), self.edges)          # λ̃ = E β, (3nc × 4nc)
        self.nz = c.nm + c.na + 4 * c.nc
        q, qd, qdd = (ca.SX.sym(n, c.nq) for n in ("q", "qd", "qdd"))
        z = ca.SX.sym("z", self.nz)
        Tf = ca.SX.sym("Tf")
        _, pp = tr.space.symbols()
        rho, cpos = self._residual(q, qd, qdd, z, Tf, pp)
        #: ρ (scaled τ_ext) and the contact positions at one point, of z.
        self.residual = ca.Function("closing_residual", [q, qd, qdd, z, pp], [rho, cpos])
        pt = tr.space.point(self._local(q, qd, qdd, z, Tf, pp, rho), pp)
        # The least squares is divided by J's weight × Tf, so that J's rows
        # are ρ itself (they come first: rows :nq are the dynamics residual),
        # and the others are √(weight / (J's weight · Tf · normaliser)) · raw:
        # the same problem, at Tf = 1 exactly the paper's inner QP.
        j_weight = next((g.weight for g in goals if g.name == "residual"), 1.0)
        k = 1.0 / (j_weight * Tf)
        general, diagonal = [pt.tau_ext], []
        for g in goals:
            parts = None if g.name == "residual" else g.rows_parts(pt)
            if parts is not None and parts[0].numel() and ca.depends_on(parts[0], z):
                rows = ca.sqrt(k * (g.weight / parts[1])) * parts[0]
                (diagonal if _diagonal_in(rows, z) else general).append(rows)
        D = ca.vertcat(*diagonal) if diagonal else ca.SX(0, 1)
        # A ridge on the variables no goal regularises (the friction
        # pyramid's edges: four span the three components of a ground
        # reaction, so one combination of them is free; activations and
        # controls when the goals leave them out), so that every point's
        # least squares is strictly convex: its minimiser unique and smooth
        # in the motion, which the envelope gradient needs.
        covered = np.zeros(self.nz, bool)
        if D.numel():
            covered[np.unique(ca.jacobian(D, z).sparsity().get_col())] = True
        self.ridge_columns = np.flatnonzero(~covered)
        ridge = np.sqrt(RIDGE) * z[self.ridge_columns.tolist()] if self.ridge_columns.size else ca.SX(0, 1)
        D = ca.vertcat(D, ridge)
        R = ca.vertcat(*general)
        M = -ca.jacobian(R, z)
        r0 = ca.substitute(R, z, ca.DM.zeros(self.nz))
        # Each diagonal row is c·z_i: its coefficients, summed in squares per variable.
        c2 = ca.sum1(ca.jacobian(D, z) ** 2).T
        self.n_general = R.numel()
        #: (r0, M, c²) of one point: its objective is ‖r0 − M z‖² + Σ c²_i z_i²
        #: (+ what z does not change); rows :nq of r0 − M z are ρ.
        self.point_least_squares = ca.Function("closing_ls", [q, qd, qdd, Tf, pp], [r0, ca.densify(M), ca.densify(c2)])
        self._least_squares = buffered_points(tr, self.point_least_squares)
        lo_u = [act.min_control for act in tr.model.actuators]
        hi_u = [act.max_control for act in tr.model.actuators]
        self.lower = np.concatenate([np.zeros(c.nm), lo_u, np.zeros(4 * c.nc)])
        self.upper = np.concatenate([np.ones(c.nm), hi_u, np.full(4 * c.nc, np.inf)])
        self.last_stats = None                 # of the last solve (ActiveSetStats)
        first = c.nm + c.na
        self.columns = np.zeros((tr.N, self.nz), bool)
        self.columns[:, :first] = True
        for j in range(tr.N):
            # Ground reaction only at the contact points on the ground.
            for kk in np.flatnonzero(tr.active[j]):
                self.columns[j, first + 4 * kk:first + 4 * kk + 4] = True

    def active_set(self) -> WarmBoundedLeastSquares:
        """A warm-started solver of this motion's per-point least squares
        (keeps the active set from one call to the next)."""
        return WarmBoundedLeastSquares(self.lower, self.upper, self.columns)

    def stacked(self, Q, Qd, Qdd, PP, Tf: float):
        """(r0, M, c²) of every point: (N, m), (N, m, nz), (N, nz) — views of
        buffers the next call overwrites."""
        r0, M, c2 = self._least_squares(Q, Qd, Qdd, Tf, PP)
        N, m = self.tr.N, self.n_general
        # M is m × (nz·N), column-major: as (N, nz, m) in C order.
        return r0.T, M.T.reshape(N, self.nz, m).transpose(0, 2, 1), c2.T

    def _local(self, q, qd, qdd, z, Tf, pp, e):
        """A point's y with the forces z and τ_ext = e."""
        tr = self.tr
        nm, na = self.nm, self.na
        blocks = {"q": q, "qd": qd, "qdd": qdd, "a": z[:nm], "u": z[nm:nm + na], "e": e,
                  "lam": ca.mtimes(ca.DM(self.edge_block), z[nm + na:]) if self.nc else ca.SX(0, 1),
                  "T": Tf}
        if "fp" in tr.y_layout:
            blocks["fp"] = tr.pp_layout.split_sym(pp)["fp"]
        return tr.y_layout.join_sym(blocks)

    def _residual(self, q, qd, qdd, z, Tf, pp):
        tr = self.tr
        pt = tr.space.point(self._local(q, qd, qdd, z, Tf, pp, ca.SX.zeros(tr.layout_counts.nq)), pp)
        return pt.dynamics_residual / ca.DM(tr.tau_scale), pt.contact_positions

    def solve(self, Q, Qd, Qdd, PP, Tf: float, warm: WarmBoundedLeastSquares | None = None) -> np.ndarray:
        """Z* (nz × N) of the motion (Q, Q̇, Q̈) with point parameters PP;
        ``warm`` reuses (and updates) its active set, else BVLS at every point."""
        return self._solve(self.stacked(Q, Qd, Qdd, PP, Tf), warm)

    def closing_point(self, C, Tf: float, Q, Qd, Qdd, PP) -> np.ndarray:
        """The NLP point of the motion with coefficients C and its closing
        forces: :meth:`solve` then :meth:`nlp_point`, the least squares built once."""
        ls = self.stacked(Q, Qd, Qdd, PP, Tf)
        return self._point(C, Tf, self._solve(ls, None), ls)

    def _solve(self, ls, warm) -> np.ndarray:
        solver = warm or self.active_set()
        Z = solver.solve(*ls, warm=warm is not None).T
        self.last_stats = solver.stats          # how the points' active sets were found
        return Z

    def contact_forces(self, Z) -> np.ndarray:
        """λ (3nc × N), in body weights, of the edge weights in Z."""
        beta = Z[self.nm + self.na:]
        return self.edge_block @ beta if self.nc else np.zeros((0, Z.shape[1]))

    def nlp_point(self, C, Tf: float, Z, Q, Qd, Qdd, PP) -> np.ndarray:
        """(C, Tf, Z) as an NLP point, τ_ext what the forces leave over."""
        return self._point(C, Tf, Z, self.stacked(Q, Qd, Qdd, PP, Tf))

    def _point(self, C, Tf: float, Z, ls) -> np.ndarray:
        tr = self.tr
        nq = tr.layout_counts.nq
        r0, M, _ = ls
        e = (r0[:, :nq] - np.einsum("nrk,kn->nr", M[:, :nq, :], Z)).T
        return tr.layout.join({"C": C, "T": Tf, "a": Z[:self.nm], "u": Z[self.nm:self.nm + self.na],
                               "e": e, "lam": self.contact_forces(Z), "fp": tr.captured_footprints})

    def capture_point(self, scale=None, ext=None) -> np.ndarray:
        """The NLP point of the capture (duration as captured) with its
        closing forces: the inverse-mode solution, IPOPT's start."""
        tr = self.tr
        C = tr.capture_coefficients
        Q, Qd, Qdd = tr.motion_samples(C, 1.0)
        PP = tr.point_parameter_values(tr.parameters(scale, ext))
        return self.closing_point(C, 1.0, Q, Qd, Qdd, PP)

    def kkt_multipliers(self, x: np.ndarray, p: np.ndarray):
        """Multipliers consistent with the point ``x`` of closing forces, as
        IPOPT's warm start for the full problem.

        The dynamics rows' multipliers are exact: τ_ext is free and enters
        its row alone (with coefficient −1), so stationarity in e gives
        λ = ∂f/∂e.  The bounds active at x take the rest of the
        Lagrangian's gradient (the force variables' reduced gradients); the
        motion's (C, T) and all other rows start at zero, as the motion is
        free in the full problem.  Returns (lam_x, lam_g) in CasADi's sign
        convention."""
        tr = self.tr
        L = tr.layout
        d = tr.nlp["derivatives"]
        grad = np.asarray(d["grad_f"](x, p)[1]).ravel()
        lam_g = np.zeros(tr.nlp["g"].numel())
        lam_g[tr.row_range("dynamics")] = L.split(grad)["e"].ravel(order="F")
        grad += np.asarray(ca.mtimes(d["jac_g"](x, p)[1].T, ca.DM(lam_g))).ravel()
        lbx, ubx = tr.bounds()
        active = (np.isclose(x, lbx) | np.isclose(x, ubx)) & (lbx < ubx)
        lam_x = np.where(active, -grad, 0.0)
        for block in ("C", "T"):
            lam_x[L.slice(block)] = 0.0
        return lam_x, lam_g
