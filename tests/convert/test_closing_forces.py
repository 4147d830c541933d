"""The per-point least squares for the forces of a given motion: the BFGS
method's inner problem, and the inverse-mode optimum."""
import numpy as np
import pytest

from ocp.convert.closing_forces import ClosingForces, pyramid_edges
from ocp.convert.ipopt import IpoptSolver

from ..analytic.test_nlp_derivatives import small_problem


def test_pyramid_corner_edges_span_exactly_the_friction_rows():
    from scipy.optimize import nnls
    mu = 0.8
    E = pyramid_edges(mu)
    # Every edge lies on two faces, |λx| = μλy and |λz| = μλy ...
    assert np.allclose(np.abs(E[0]), mu * E[1]) and np.allclose(np.abs(E[2]), mu * E[1])
    # ... so the cone they span is the whole pyramid: its corners and a point
    # inside are non-negative combinations, a point outside is not.
    for lam, inside in (([mu, 1.0, -mu], True), ([0.5 * mu, 1.0, -0.9 * mu], True),
                        ([1.1 * mu, 1.0, 0.0], False)):
        _, residual = nnls(E, np.array(lam))
        assert (residual < 1e-12) == inside, lam


@pytest.mark.parametrize("objective", ["tracking", "paper"])
def test_closing_forces_are_the_inverse_mode_optimum(objective):
    """With the motion held at the capture, the NLP is a convex QP in the
    forces, separable by point; the bounded least squares of every point
    must reach IPOPT's optimum of that QP (and never go below it)."""
    tr = small_problem("fixed", objective)
    x = ClosingForces(tr).capture_point()
    p = tr.parameters()
    f_ls = float(tr.objective_function(x, p))
    lbx, ubx = tr.bounds(fix_motion=True)
    assert np.all(x >= lbx - 1e-12) and np.all(x <= ubx + 1e-12)
    g = np.asarray(tr.nlp["report"](x=x, p=p)["residual"]) / tr.tau_scale[:, None]
    assert np.abs(g).max() < 1e-10                  # τ_ext closes the dynamics
    rows = np.asarray(_constraints(tr, x, p))[tr.row_range("friction")]
    assert rows.size and rows.min() >= -1e-12        # inside the friction pyramid
    ipopt = IpoptSolver(tr).solve(fix_motion=True).solution
    assert ipopt.converged
    f_ip = float(ipopt.objective["total"])
    assert f_ls == pytest.approx(f_ip, rel=1e-5, abs=1e-12)


def _constraints(tr, x, p):
    import casadi as ca
    return ca.Function("g", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["g"]])(x, p)


def test_kkt_multipliers_make_the_forces_stationary():
    """kkt_multipliers make the closing forces a stationary point of
    the held problem in τ_ext (exactly) and in the activations (as the
    bounded least squares' own optimality): ∇f + Jᵀλ_g + λ_x = 0 there."""
    import casadi as ca

    tr = small_problem("fixed", "paper")
    forces = ClosingForces(tr)
    x = forces.capture_point()
    p = tr.parameters()
    lam_x, lam_g = forces.kkt_multipliers(x, p)
    d = tr.nlp["derivatives"]
    r = (np.asarray(d["grad_f"](x, p)[1]).ravel()
         + np.asarray(ca.mtimes(d["jac_g"](x, p)[1].T, ca.DM(lam_g))).ravel() + lam_x)
    scale = np.abs(lam_g).max()
    assert scale > 0
    for block in ("e", "a"):
        sl = tr.layout.slice(block)
        assert np.abs(r[sl]).max() < 1e-6 * scale, block
    # The motion starts free: no bound multipliers on it.
    assert not lam_x[tr.layout.slice("C")].any()


def test_inverse_mode_point_by_point_never_builds_the_nlp():
    """``solve_held`` (ocp inverse without states): the closing forces as a
    solution — the held optimum, reported as every solution is — without the
    NLP's derivative blocks or its solver."""
    from ocp.convert.held import solve_held
    tr = small_problem("fixed", "tracking")
    sol = solve_held(tr)
    assert "nlp" not in tr.__dict__                       # no Jacobian or Hessian blocks built
    assert sol.mode == "inverse" and sol.solver == "least-squares" and sol.converged
    x = ClosingForces(tr).capture_point()
    assert sol.objective["total"] == pytest.approx(float(tr.objective_function(x, tr.parameters())), rel=1e-12)
    np.testing.assert_allclose(sol.q, sol.q_capture, atol=1e-12)          # the motion held
    counts = sol.stats["points_by_active_set"]
    assert sum(counts.values()) == tr.N
    ipopt = IpoptSolver(tr).solve(fix_motion=True).solution
    # The same optimum (the least squares' ridge of 1e-10 on the friction
    # edges is the only difference in the problems).
    assert sol.objective["total"] == pytest.approx(ipopt.objective["total"], rel=1e-7)


def test_a_conversion_reports_its_motions_own_forces():
    """After IPOPT (no states): the motion is IPOPT's, the forces each
    point's least squares at that motion (ocp.convert.held.polish_forces),
    so τ_ext closes the dynamics rows exactly and the friction rows hold."""
    tr = small_problem("fixed", "tracking")
    solved = IpoptSolver(tr).solve()
    sol, x_ipopt = solved.solution, solved.warm.x
    assert sol.converged and "forces" in sol.stats
    parts = tr.layout.split(x_ipopt)
    np.testing.assert_allclose(sol.coefficients, parts["C"], rtol=0, atol=0)      # the motion untouched
    # the reported point, rebuilt from the solution: its dynamics rows vanish
    x = tr.layout.join({**parts, "a": sol.activations.T, "u": sol.controls.T,
                        "e": (sol.tau_ext / tr.tau_scale).T, "lam": (sol.contact_forces / tr.weight).reshape(tr.N, -1).T})
    p = tr.parameters()
    g = np.asarray(_constraints(tr, x, p)).ravel()
    assert np.abs(g[tr.row_range("dynamics")]).max() < 1e-10
    assert g[tr.row_range("friction")].min() >= -1e-12
    Q, Qd, Qdd = tr.motion_samples(parts["C"], float(np.asarray(parts["T"]).squeeze()))
    cf = ClosingForces(tr)
    Z = cf.solve(Q, Qd, Qdd, tr.point_parameter_values(p), float(np.asarray(parts["T"]).squeeze()))
    np.testing.assert_allclose(sol.activations, Z[:cf.nm].T, atol=1e-9)
    assert sol.stats["forces"]["activation_change_max"] >= 0.0
    assert sol.objective["total"] == pytest.approx(float(tr.objective_function(x, p)), rel=1e-12)
