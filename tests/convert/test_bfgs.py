"""The paper's method (BFGS on J(θ) with a bounded least squares per point)
against IPOPT's paper objective, its envelope gradient, and the time cap."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ocp.convert import bfgs as bfgs_module
from ocp.convert.bfgs import BfgsSolver
from ocp.convert.ipopt import IpoptSolver
from ocp.convert.options import ConversionOptions, SolverOptions, TranscriptionOptions
from ocp.convert.problem import ContactPhase, ConversionProblem
from ocp.convert.solve import capture_from_samples, solve_problem
from ocp.convert.transcription import BSplineCollocation
from ocp.model.functions import Linear
from ocp.model.types import Body, ContactPoint, Coordinate, Joint, Model, Offset, TransformAxis
from tests.analytic.models import G
from tests.analytic.test_nlp_derivatives import small_problem

from .test_known_cases import GEOMETRIC, hold, pendulum_problem


def _paper(method, **solver):
    return ConversionOptions(objective="paper", transcription=dataclasses.replace(GEOMETRIC, n_spans=6),
                             solver=SolverOptions(method=method, **solver))


def test_bfgs_and_ipopt_reach_the_same_J_from_the_capture():
    """The 65° pendulum hold (no contacts, so both methods minimise the very
    same J): from the capture's J both must reach feasibility, J ≈ 0."""
    start = IpoptSolver(BSplineCollocation(pendulum_problem(hold, 2.0, n_spans=6, options=_paper("ipopt"))))
    J0 = start.solve(fix_motion=True).solution.objective["J_scaled"]
    assert J0 > 0.05  # the capture is far from feasible
    results = {}
    for method in ("bfgs", "ipopt"):
        problem = pendulum_problem(hold, 2.0, n_spans=6, options=_paper(method))
        sol, tr = solve_problem(problem)
        assert sol.solver == method and sol.converged, (method, sol.status)
        lo, hi = problem.options.transcription.duration_bounds
        assert lo * 2.0 - 1e-9 <= sol.duration <= hi * 2.0 + 1e-9, method
        results[method] = sol.objective["J_scaled"]
    assert results["bfgs"] < 1e-6 * J0 and results["ipopt"] < 1e-6 * J0, results


def _block():
    """A planar block standing on two contact points 0.2 m apart, its centre
    of mass 0.3 m beside the origin: outside the support, so standing still
    needs a balance moment no motion on the pinned footprints can remove."""
    lin = Linear(1.0, 0.0)
    joint = Joint("free", "PlanarJoint", Offset("ground"), Offset("block"),
                  axes=(TransformAxis("rotation", (0, 0, 1), ("rz",), lin),
                        TransformAxis("translation", (1, 0, 0), ("tx",), lin),
                        TransformAxis("translation", (0, 1, 0), ("ty",), lin)),
                  coordinates=("rz", "tx", "ty"))
    return Model("block", (0.0, -G, 0.0), (Body("block", 10.0, (0.3, 0.2, 0.0), (0.1, 0.1, 0.1, 0, 0, 0)),),
                 (joint,), (Coordinate("rz", "free", "rotational"),
                            Coordinate("tx", "free", "translational"),
                            Coordinate("ty", "free", "translational")),
                 contact_points=(ContactPoint("A", "block", (-0.1, 0.0, 0.0)),
                                 ContactPoint("B", "block", (0.1, 0.0, 0.0))))


def test_bfgs_keeps_the_duration_within_its_bounds():
    """duration_bounds (1, 1) fix T.  For a posture that stays infeasible
    J = T·∫‖s‖² ds falls with T, so a method that lets T go shrinks the
    motion towards zero duration instead of making it feasible."""
    model = _block()
    opts = ConversionOptions(objective="paper",
                             transcription=TranscriptionOptions(n_spans=4, duration_bounds=(1.0, 1.0)),
                             solver=SolverOptions(method="bfgs", max_iterations=200))
    t = np.linspace(0.0, 1.0, 51)
    cap = capture_from_samples(model, t, np.zeros((51, 3)), transcription=opts.transcription)
    phases = (ContactPhase("A", 0.0, 1.0, (-0.1, 0.0, 0.0)), ContactPhase("B", 0.0, 1.0, (0.1, 0.0, 0.0)))
    sol, tr = solve_problem(ConversionProblem(model, cap, contacts=phases, options=opts, name="block"))
    assert sol.solver == "bfgs"
    assert sol.duration == pytest.approx(1.0, rel=1e-9)
    # Pinned exactly, the best is all the weight on B and a bit more: with
    # λ = m g (1 + 0.03/H²)/(1 + 0.01/H²) the scaled J is
    # (1 − λ/mg)² + ((0.3 − 0.1 λ/mg)/H)² (forces over m g, moments over m g H).
    # Footprints held by a penalty let the block shift a little, so less,
    # but far from zero.
    H = tr.height
    lam = (1 + 0.03 / H ** 2) / (1 + 0.01 / H ** 2)
    J_pinned = (1 - lam) ** 2 + ((0.3 - 0.1 * lam) / H) ** 2
    assert J_pinned == pytest.approx(0.1538, abs=1e-4)
    assert sol.objective["J_scaled"] > 0.5 * J_pinned


@pytest.fixture(scope="module")
def chain():
    """The small 3D problem of the derivative test (floating root, one muscle,
    one actuator, heel and toe contacts) with the paper's objective."""
    tr = small_problem("fixed", "paper")
    return tr, BfgsSolver(tr)


def _theta(tr, rng, spread=0.02):
    return np.concatenate([tr.capture_coefficients.ravel(order="F"), [0.05]]) + spread * rng.standard_normal(
        tr.capture_coefficients.size + 1)


def test_envelope_gradient_equals_finite_differences(chain):
    tr, b = chain
    red = b.reduced
    p = tr.parameters()
    PP = tr.point_parameter_values(p)
    rng = np.random.default_rng(7)
    theta = _theta(tr, rng)

    def f(th):
        return red.evaluate(th, PP, warm=False).f

    ev = red.evaluate(theta, PP, warm=False)
    Z = ev.Z
    # Premise: the inner problems have bounds both active and inactive.
    forces = Z[:b.forces.nm + b.forces.na]
    at_bound = np.isclose(forces, 0.0) | np.isclose(np.abs(forces), 1.0)
    assert at_bound.any() and (~at_bound).any()
    h = 1e-5
    for _ in range(4):
        v = rng.standard_normal(theta.size)
        v /= np.linalg.norm(v)
        fd = (f(theta + h * v) - f(theta - h * v)) / (2 * h)
        assert ev.gradient @ v == pytest.approx(fd, rel=1e-6, abs=1e-6 * np.linalg.norm(ev.gradient))
    # The duration component too (it enters every point's q̇, q̈).
    e = np.zeros(theta.size)
    e[-1] = 1.0
    assert ev.gradient[-1] == pytest.approx((f(theta + h * e) - f(theta - h * e)) / (2 * h), rel=1e-6)


def test_warm_active_set_gives_bvls_f_and_gradient(chain):
    """The warm-started inner problems (the last evaluation's active set,
    one least squares, a KKT check) give BVLS's f and ∇f, at points whose
    active sets change."""
    tr, b = chain
    red = b.reduced
    PP = tr.point_parameter_values(tr.parameters())
    rng = np.random.default_rng(11)
    theta = _theta(tr, rng)
    red.evaluate(theta, PP, warm=False)
    hits = 0
    for k in range(6):
        theta = theta + 10 ** -(k % 3 + 3) * rng.standard_normal(theta.size)
        before = red.inner.stats.warm
        warm = red.evaluate(theta, PP)
        hits += red.inner.stats.warm - before
        ref = red.evaluate(theta, PP, reference=True)
        assert warm.f == pytest.approx(ref.f, rel=1e-10, abs=1e-14)
        np.testing.assert_allclose(warm.gradient, ref.gradient, rtol=0, atol=1e-8 * np.abs(ref.gradient).max())
    assert hits > 0                       # the guess finished points at once


def test_active_set_solves_random_bounded_least_squares():
    """Against SciPy's BVLS on random strictly convex problems, from a cold
    start, from the right active set and from a wrong one; every answer is
    a KKT point."""
    from scipy.optimize import lsq_linear

    from ocp.convert.active_set import WarmBoundedLeastSquares
    rng = np.random.default_rng(2)
    N, m, nz = 6, 8, 20
    lo = np.concatenate([np.zeros(12), -np.ones(4), np.zeros(4)])
    hi = np.concatenate([np.ones(12), np.ones(4), np.full(4, np.inf)])
    solver = WarmBoundedLeastSquares(lo, hi, np.ones((N, nz), bool))
    for trial in range(4):
        r0 = rng.standard_normal((N, m))
        M = rng.standard_normal((N, m, nz))
        c2 = 10.0 ** rng.uniform(-6, -2, (N, nz))
        Z = solver.solve(r0, M, c2, warm=trial % 2 == 1)
        for j in range(N):
            A = np.vstack([M[j], np.diag(np.sqrt(c2[j]))])
            b = np.concatenate([r0[j], np.zeros(nz)])
            ref = lsq_linear(A, b, bounds=(lo, hi), method="bvls", tol=1e-14).x
            cost = lambda z: np.sum((b - A @ z) ** 2)  # noqa: E731
            assert cost(Z[j]) == pytest.approx(cost(ref), rel=1e-9)
            assert np.all(Z[j] >= lo - 1e-12) and np.all(Z[j] <= hi + 1e-12)
            g = A.T @ (A @ Z[j] - b)
            assert np.all(g[np.isclose(Z[j], lo)] >= -1e-9) and np.all(g[np.isclose(Z[j], hi)] <= 1e-9)
            free = ~np.isclose(Z[j], lo) & ~np.isclose(Z[j], hi)
            assert np.abs(g[free]).max(initial=0.0) < 1e-9
        # the same problems again from their own active sets: all at once
        before = solver.stats.warm
        solver.solve(r0, M, c2)
        assert solver.stats.warm - before == N


def test_initial_hessian_is_the_footprint_penalty_curvature():
    """BFGS's initial Hessian G is the Gauss–Newton curvature JᵀJ of the
    goals that do not involve the forces (here the footprint penalty):
    their rows square to the goal's value, and G's quadratic form is the
    squared directional derivative of those rows (by differences)."""
    from ocp.convert.options import ContactOptions
    tr0 = small_problem("fixed", "paper")
    opts = dataclasses.replace(tr0.problem.options, contact=ContactOptions(footprints="penalty"))
    tr = BSplineCollocation(dataclasses.replace(tr0.problem, options=opts))
    red = BfgsSolver(tr).reduced
    p = tr.parameters()
    PP = tr.point_parameter_values(p)
    rng = np.random.default_rng(4)
    theta = red.start() + 0.01 * rng.standard_normal(red.n)
    fp = next(g for g in red.goals if g.name == "footprint")
    x = red.nlp_point(theta, red.evaluate(theta, PP, warm=False).Z, PP)
    value = fp.weight * float(tr.nlp["report"](x=x, p=p)["goal_footprint"])
    assert np.sum(red.motion_rows(theta, PP) ** 2) == pytest.approx(value, rel=1e-10)
    G = red.gauss_newton(theta, PP)
    h = 1e-6
    for _ in range(3):
        v = rng.standard_normal(theta.size)
        Jv = (red.motion_rows(theta + h * v, PP) - red.motion_rows(theta - h * v, PP)) / (2 * h)
        assert v @ G @ v == pytest.approx(np.sum(Jv ** 2), rel=1e-6)
    assert np.allclose(G, G.T) and not G[-1].any()       # the duration does not move a foot


def test_bfgs_time_cap_keeps_the_best_iterate(chain, monkeypatch):
    """The cap is made to fall just after a line-search trial worse than the
    best point so far, so keeping the last point and keeping the best
    differ.  The solver's clock is a fake that moves only when the test
    says (past the cap at that trial): on a loaded machine a real cap can
    fall before any worse trial."""
    tr0, _ = chain
    cap_s = 1.0
    problem = dataclasses.replace(tr0.problem, options=dataclasses.replace(
        tr0.problem.options, solver=SolverOptions(method="bfgs", time_cap_s=cap_s, max_iterations=100000,
                                                  tolerance=1e-14)))
    tr = BSplineCollocation(problem)
    b = BfgsSolver(tr)
    seen = []
    clock = [0.0]
    monkeypatch.setattr(bfgs_module.time, "perf_counter", lambda: clock[0])

    def watch(t, ev, theta):
        seen.append(ev.f - ev.ridge)
        if len(seen) > 2 and seen[-1] > min(seen[:-1]):
            clock[0] += 2 * cap_s

    sol = b.solve(on_evaluation=watch)
    assert sol.status == "Maximum_WallTime_Exceeded"
    assert sol.converged is False and sol.metrics()["converged"] is False
    assert sol.stats["solve_wall_s"] >= cap_s
    assert sol.stats["function_evaluations"] == len(seen) < 100
    assert seen[-1] > min(seen)                     # the cap fell after a worse trial
    # The solution is the best point evaluated (J + footprint penalty, the
    # rest of BFGS's objective is below 1e-6 of it here).
    kept = sol.objective["J_scaled"] + sol.stats["footprint_penalty"]
    assert kept == pytest.approx(min(seen), rel=1e-6)
    assert min(seen) < seen[0]


def test_bfgs_stops_when_the_caller_says_and_keeps_the_best(chain):
    tr0, _ = chain
    problem = dataclasses.replace(tr0.problem, options=dataclasses.replace(
        tr0.problem.options, solver=SolverOptions(method="bfgs", max_iterations=100000, tolerance=1e-14)))
    b = BfgsSolver(BSplineCollocation(problem))
    seen = []

    def stop_at_five(t, ev, theta):
        seen.append(ev.f - ev.ridge)
        return len(seen) == 5

    sol = b.solve(on_evaluation=stop_at_five)
    assert sol.status == "Stopped_By_Caller" and sol.converged is False
    assert sol.stats["function_evaluations"] == len(seen) == 5
    assert sol.objective["J_scaled"] + sol.stats["footprint_penalty"] == pytest.approx(min(seen), rel=1e-6)


def test_ipopt_time_cap_is_reported_not_converged():
    tr = small_problem("fixed", "tracking")
    sol = IpoptSolver(tr, SolverOptions(time_cap_s=0.05, max_iterations=100000)).solve().solution
    assert sol.status == "Maximum_WallTime_Exceeded"
    assert sol.converged is False and sol.metrics()["converged"] is False


def test_bfgs_minimises_the_nlp_paper_objective_exactly():
    """At any θ, the BFGS objective (every goal at the inner optimum, less
    the least squares' ridge) equals the NLP's objective f at the point
    built from (θ, z*): one objective for both methods."""
    from ocp.convert.options import ContactOptions

    tr0 = small_problem("fixed", "paper")
    opts = dataclasses.replace(tr0.problem.options, contact=ContactOptions(footprints="penalty"))
    tr = BSplineCollocation(dataclasses.replace(tr0.problem, options=opts))
    red = BfgsSolver(tr).reduced
    rng = np.random.default_rng(5)
    p = tr.parameters()
    PP = tr.point_parameter_values(p)
    for _ in range(3):
        theta = np.concatenate([tr.capture_coefficients.ravel(order="F") + 0.02 * rng.standard_normal(
            tr.capture_coefficients.size), [0.3 * rng.standard_normal()]])
        ev = red.evaluate(theta, PP, warm=False)
        x = red.nlp_point(theta, ev.Z, PP)
        assert ev.ridge <= 1e-9 * ev.f
        assert float(tr.objective_function(x, p)) == pytest.approx(ev.f - ev.ridge, rel=1e-9, abs=1e-14)


def test_bfgs_ends_on_the_objectives_plateau_as_ipopt_does(chain):
    """With SciPy's own test out of reach (tolerance 1e-14), BFGS ends on the
    watch's plateau rule — converged, as IPOPT's plateau is — long before its
    iteration budget; without the rule it runs on to that budget."""
    from ocp.convert.watch import PlateauRule
    tr0, _ = chain
    problem = dataclasses.replace(tr0.problem, options=dataclasses.replace(
        tr0.problem.options, solver=SolverOptions(method="bfgs", max_iterations=2000, tolerance=1e-14,
                                                  time_cap_s=300)))
    b = BfgsSolver(BSplineCollocation(problem))
    fs = []
    sol = b.solve(on_evaluation=lambda t, ev, theta: fs.append(ev.f) and False)
    assert sol.status == "Feasible_Objective_Plateau" and sol.converged is True
    assert PlateauRule().window < sol.iterations < 2000
    assert min(fs) < fs[0]
    short = dataclasses.replace(problem, options=dataclasses.replace(
        problem.options, solver=dataclasses.replace(problem.options.solver, max_iterations=sol.iterations + 5)))
    longer = BfgsSolver(BSplineCollocation(short)).solve(plateau=False)
    assert longer.converged is False and longer.iterations == sol.iterations + 5
