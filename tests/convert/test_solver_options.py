"""The solver's options on the analytic muscle pendulum (tests/convert/
test_known_cases.py): the limited-memory Hessian, JIT-compiled NLP functions,
compiled per-point blocks and warm-started re-solves reach the solution the exact, cold, interpreted
solve reaches — the one the closed form predicts."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from ocp.convert import assembly
from ocp.convert.ipopt import IpoptSolver, WarmStart
from ocp.convert.options import ConversionOptions, SolverOptions, TranscriptionOptions
from ocp.convert.solve import solve_problem
from ocp.convert.transcription import BSplineCollocation
from tests.convert.test_known_cases import hold, max_holdable_angle, pendulum_problem, swing

TRANSCRIPTION = TranscriptionOptions(n_spans=8, muscle_paths="geometric")


def _hold(solver: SolverOptions):
    opts = ConversionOptions(transcription=TRANSCRIPTION, solver=solver)
    return pendulum_problem(hold, 3.0, n_spans=8, options=opts)


def _settled_deg(sol):
    return np.degrees(sol.q[sol.s >= 0.7, 0])


@pytest.fixture(scope="module")
def exact():
    sol, _ = solve_problem(_hold(SolverOptions(hessian="exact")))
    assert sol.converged, sol.status
    np.testing.assert_allclose(_settled_deg(sol), np.degrees(max_holdable_angle()), atol=0.3)
    return sol


def test_limited_memory_returns_a_feasible_swing_unchanged():
    """The feasible swing (no supplementary torque needed) comes back as
    captured with the limited-memory Hessian too.  (On the impossible hold
    it stops elsewhere: measured 43° against the analytic 50.8° at tolerance
    1e-4, not converged in 1000 iterations at 1e-6 — the exact Hessian is the
    default for that reason.)"""
    opts = ConversionOptions(transcription=TRANSCRIPTION,
                             solver=SolverOptions(hessian="limited-memory", max_iterations=1000))
    sol, _ = solve_problem(pendulum_problem(swing, 2.0, n_spans=8, options=opts))
    assert sol.converged, sol.status
    assert sol.stats["hessian"] == "limited-memory"
    m = sol.metrics()
    assert m["tracking_rms_deg"] < 0.1 and m["balance_residual_rms"] < 1e-3
    assert sol.duration == pytest.approx(2.0, rel=0.01)


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None, reason="no C compiler")
def test_jit_compiled_functions_give_the_same_solution(exact):
    sol, _ = solve_problem(_hold(SolverOptions(hessian="exact", jit=True)))
    assert sol.converged, sol.status
    assert sol.iterations == exact.iterations
    np.testing.assert_allclose(sol.q, exact.q, atol=1e-8)
    np.testing.assert_allclose(sol.forces, exact.forces, rtol=1e-6, atol=1e-6)


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None, reason="no C compiler")
def test_compiled_blocks_give_the_same_derivatives_and_solution(exact, tmp_path, monkeypatch):
    """solver.compiled: the Jacobian and Hessian blocks from the on-disk
    cache give IPOPT the derivatives the virtual machine gives, so it lands
    on the same solution; a second build loads them instead of compiling,
    and without building them (keyed by what they are derived from)."""
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    built = []
    real = assembly.compile_derived
    monkeypatch.setattr(assembly, "compile_derived", lambda name, key, build: real(
        name, key, lambda: built.append(name) or build()))
    plain = BSplineCollocation(_hold(SolverOptions(hessian="exact")))
    fast = BSplineCollocation(_hold(SolverOptions(hessian="exact", compiled=True)))
    d0, d1 = plain.nlp["derivatives"], fast.nlp["derivatives"]
    assert [c["function"] for c in fast.compile_log] == ["point_J", "point_H"] == built
    assert all(c["compile_s"] > 0 for c in fast.compile_log)
    rng = np.random.default_rng(3)
    x = plain.initial_guess() + 0.01 * rng.standard_normal(plain.layout.n)
    p = plain.parameters(None, None)
    lam = rng.standard_normal(plain.nlp["g"].numel())
    for a, b in [(d0["jac_g"](x, p)[1], d1["jac_g"](x, p)[1]),
                 (d0["hess_lag"](x, p, 0.7, lam), d1["hess_lag"](x, p, 0.7, lam))]:
        a, b = np.asarray(a.full()), np.asarray(b.full())
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))
    built.clear()
    sol, _ = solve_problem(_hold(SolverOptions(hessian="exact", compiled=True)))
    assert built == []                                                  # nor built
    assert sol.converged, sol.status
    assert all(c["compile_s"] == 0 for c in sol.stats["compiled"])     # from the cache
    np.testing.assert_allclose(_settled_deg(sol), _settled_deg(exact), atol=1e-3)


def test_warm_started_resolve_matches_a_cold_solve_in_fewer_iterations():
    """A fatigue step: the same solver re-solved with the muscle at 80 %,
    warm-started from the full-strength solution, lands where a cold solve of
    the weakened problem lands, in fewer iterations, and lower (a weaker
    muscle holds the link at a smaller angle)."""
    problem = _hold(SolverOptions(hessian="exact"))
    solver = IpoptSolver(BSplineCollocation(problem))
    strong, strong_warm = solver.solve(warm=solver.solve(fix_motion=True).warm)
    assert strong.converged, strong.status
    warm = solver.solve(scale=np.array([0.8]), warm=strong_warm).solution
    cold = solver.solve(scale=np.array([0.8])).solution
    assert warm.converged and cold.converged, (warm.status, cold.status)
    np.testing.assert_allclose(warm.q[:, 0], cold.q[:, 0], atol=np.radians(0.05))
    assert warm.iterations < cold.iterations
    assert _settled_deg(warm).mean() < _settled_deg(strong).mean() - 2.0
    assert warm.metrics()["balance_residual_rms"] < 1e-3


def test_gauss_newton_reaches_the_exact_solution():
    """Gauss–Newton changes only the Hessian, not the NLP: the point it stops
    at satisfies the same KKT conditions to tolerance, so the exact-Hessian
    solver warm-started there converges at once, no higher, without moving
    the motion beyond the flat optimum's width.  (Where two solvers stop
    inside their tolerance on this flat optimum depends on the floating-point
    path — BLAS, MUMPS, CPU: measured 1.7e-3 rad apart on one machine, 7e-4
    on another — so their points are not compared at a tighter tolerance.)"""
    problem = _hold(SolverOptions(hessian="gauss-newton"))
    gn = IpoptSolver(BSplineCollocation(problem))
    held = gn.solve(fix_motion=True).warm
    sol, warm = gn.solve(warm=WarmStart(held.x))
    assert sol.converged, sol.status
    assert sol.stats["hessian"] == "gauss-newton"
    np.testing.assert_allclose(_settled_deg(sol), np.degrees(max_holdable_angle()), atol=0.3)
    assert sol.metrics()["tau_ext_rms"] is None   # the pendulum has no non-root coordinate
    assert sol.metrics()["balance_residual_rms"] < 1e-3
    exact = IpoptSolver(BSplineCollocation(_hold(SolverOptions(hessian="exact"))))
    again = exact.solve(warm=warm).solution
    assert again.converged, again.status
    assert again.iterations <= 5
    assert again.objective["total"] <= sol.objective["total"] * (1 + 1e-9)
    assert again.objective["total"] == pytest.approx(sol.objective["total"], rel=1e-3)
    assert np.degrees(np.abs(again.q - sol.q).max()) < 0.3
    np.testing.assert_allclose(_settled_deg(again), np.degrees(max_holdable_angle()), atol=0.3)


def test_gauss_newton_needs_the_tracking_objective():
    with pytest.raises(ValueError, match="gauss-newton"):
        ConversionOptions(objective="paper", solver=SolverOptions(hessian="gauss-newton"))


def test_auto_starts_gauss_newton_on_tracking_and_exact_on_the_paper_objective():
    assert SolverOptions().hessian == "auto"
    assert ConversionOptions().first_hessian == "gauss-newton"
    assert ConversionOptions(objective="paper").first_hessian == "exact"
    assert ConversionOptions(solver=SolverOptions(hessian="exact")).first_hessian == "exact"
    sol, _ = solve_problem(_hold(SolverOptions()))
    assert sol.converged, sol.status
    assert sol.stats["hessian"] == "gauss-newton"
    np.testing.assert_allclose(_settled_deg(sol), np.degrees(max_holdable_angle()), atol=0.3)


def test_auto_continues_an_unconverged_gauss_newton_solve_with_the_exact_hessian():
    """A Gauss–Newton phase that stops unconverged (here made to stall after
    three iterations) is continued by the exact Hessian from its point and
    multipliers, and lands on the impossible hold's analytic angle; both
    phases are recorded and counted."""
    from ocp.convert.solve import solve_from_start
    from ocp.convert.watch import StallRule
    solver = IpoptSolver(BSplineCollocation(_hold(SolverOptions())))
    assert solver.continues_exact
    solver._first_rule = StallRule(window=1, min_iterations=3, factor=1e12, objective_drop=1e12,
                                   near_window=0, feasible_violation=0.0)
    sol = solve_from_start(solver).solution
    phases = sol.stats["hessian_phases"]
    assert [p["hessian"] for p in phases] == ["gauss-newton", "exact"]
    assert phases[0]["status"] == "Stalled" and phases[0]["iterations"] <= 4
    assert sol.converged and phases[1]["status"] == sol.status
    assert sol.iterations == sum(p["iterations"] for p in phases)
    assert sol.stats["solve_wall_s"] == pytest.approx(sum(p["solve_wall_s"] for p in phases))
    walls = [h[0] for h in sol.stats["history"]]
    assert walls == sorted(walls) and len(walls) >= sol.iterations
    np.testing.assert_allclose(_settled_deg(sol), np.degrees(max_holdable_angle()), atol=0.3)


def test_the_exact_continuation_keeps_within_the_options_iteration_budget():
    """max_iterations bounds the whole solve: the exact Hessian continues a
    stalled Gauss–Newton phase with what is left, and a phase stopped by
    the limit itself is not continued."""
    from ocp.convert.solve import solve_from_start
    from ocp.convert.watch import StallRule
    solver = IpoptSolver(BSplineCollocation(_hold(SolverOptions(max_iterations=5))))
    solver._first_rule = StallRule(window=1, min_iterations=3, factor=1e12, objective_drop=1e12,
                                   near_window=0, feasible_violation=0.0)
    sol = solve_from_start(solver).solution
    phases = sol.stats["hessian_phases"]
    assert [p["hessian"] for p in phases] == ["gauss-newton", "exact"]
    assert sol.iterations == sum(p["iterations"] for p in phases) <= 5
    assert sol.converged or sol.status == "Maximum_Iterations_Exceeded"
    if not sol.converged:       # the user's one line says the exact Hessian took over, and where each stopped
        assert f"after {sol.iterations} iterations" in sol.stats["stop_reason"]
        assert sol.stats["stop_reason"].endswith(
            f"(gauss-newton {phases[0]['iterations']}: Stalled, then exact {phases[1]['iterations']}: "
            "Maximum_Iterations_Exceeded)")
    limited = solve_problem(_hold(SolverOptions(max_iterations=2)))[0]
    assert limited.status == "Maximum_Iterations_Exceeded" and limited.iterations == 2
    assert "hessian_phases" not in limited.stats
