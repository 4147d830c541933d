"""The ends goal (ocp/convert/goals/ends.py): the first and last poses of
the motion on the capture's, so that a converted window spliced back into
its clip does not jump at its seams."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from ocp.convert.bfgs import BfgsSolver
from ocp.convert.transcription import BSplineCollocation
from tests.analytic.test_nlp_derivatives import small_problem


def _with_ends(tr, weight):
    opts = dataclasses.replace(tr.problem.options, goals={**tr.problem.options.goals, "ends": weight})
    return BSplineCollocation(dataclasses.replace(tr.problem, options=opts))


def _random_point(tr, seed):
    rng = np.random.default_rng(seed)
    x = tr.initial_guess() + 0.05 * rng.standard_normal(tr.layout.n)
    x[tr.layout.slice("T")] = 1.1
    return x


@pytest.mark.parametrize("objective", ["tracking", "paper"])
def test_the_goal_is_the_squared_distance_of_the_end_poses(objective):
    """f with the goal minus f without it, at a random point: exactly
    weight · Σ_ends ‖(q(end) − q_capture(end)) / σ‖², the end poses being
    the clamped spline's first and last coefficients."""
    tr0 = small_problem("fixed", objective)
    tr = _with_ends(tr0, 0.5)
    x = _random_point(tr, 1)
    p = tr.parameters()
    C = tr.layout.split(x)["C"]
    q0, q1 = tr.basis.matrix([0.0, 1.0]) @ C            # the spline's own ends
    np.testing.assert_allclose(q0, C[0], atol=1e-12)
    # the capture's sampled first and last frames (small_problem's), not its spline's ends
    cap0, cap1 = tr.capture_end_poses
    k = np.arange(1, 11)
    np.testing.assert_allclose(cap0, np.full(10, 0.05), atol=1e-15)
    np.testing.assert_allclose(cap1, 0.2 * np.sin(1.2 * k) + 0.05, atol=1e-15)
    assert np.abs(tr.problem.capture.q(np.array([0.6])).ravel() - cap1).max() > 1e-4   # they differ
    expected = 0.5 * (np.sum(((q0 - cap0) / tr.q_scale) ** 2) + np.sum(((q1 - cap1) / tr.q_scale) ** 2))
    assert expected > 1e-3                                # the point is off the capture at its ends
    diff = float(tr.objective_function(x, p)) - float(tr0.objective_function(x, p))
    assert diff == pytest.approx(expected, rel=1e-9)           # a difference of two sums
    sol_goal = {g.name for g in tr.goals}
    assert "ends" in sol_goal and "ends" not in {g.name for g in tr0.goals}


def test_ipopts_derivatives_include_the_goal():
    """The assembled gradient and Hessian (terminal terms by CasADi's AD)
    against CasADi's own derivatives of the whole NLP."""
    tr = _with_ends(small_problem("fixed", "tracking"), 2.0)
    nlp = tr.nlp
    x, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    lam_f = ca.MX.sym("lf")
    lam_g = ca.MX.sym("lg", g.numel())
    auto = ca.Function("auto", [x, p, lam_f, lam_g],
                       [ca.gradient(f, x), ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0]])
    xv, pv = _random_point(tr, 2), tr.parameters()
    lg = np.random.default_rng(3).standard_normal(g.numel())
    gf, H = (np.asarray(ca.densify(v)) for v in auto(xv, pv, 0.7, lg))
    d = nlp["derivatives"]
    assert np.allclose(np.asarray(d["grad_f"](xv, pv)[1]).ravel(), gf.ravel(), rtol=1e-9, atol=1e-9)
    H2 = np.asarray(ca.densify(d["hess_lag"](xv, pv, 0.7, lg)))
    assert np.allclose(np.triu(H2), np.triu(H), rtol=1e-8, atol=1e-8)


def test_the_papers_bfgs_carries_the_goal_and_its_gradient():
    """The reduced objective of the paper's method: f includes the goal, and
    its gradient (in the coefficients and the duration) matches finite
    differences."""
    tr0 = small_problem("fixed", "paper")
    tr = _with_ends(tr0, 0.3)
    red, red0 = BfgsSolver(tr).reduced, BfgsSolver(tr0).reduced
    PP = tr.point_parameter_values(tr.parameters())
    rng = np.random.default_rng(5)
    theta = np.concatenate([tr.capture_coefficients.ravel(order="F"), [0.05]]) \
        + 0.02 * rng.standard_normal(tr.capture_coefficients.size + 1)
    ev, ev0 = red.evaluate(theta, PP, warm=False), red0.evaluate(theta, PP, warm=False)
    C = red.coefficients(theta)
    cap = tr.capture_end_poses
    expected = 0.3 * sum(np.sum(((q - c) / tr.q_scale) ** 2) for q, c in zip((C[0], C[-1]), cap))
    assert ev.f - ev0.f == pytest.approx(expected, rel=1e-6)      # each f to its inner BVLS's tolerance
    h = 1e-5
    f = lambda th: red.evaluate(th, PP, warm=False).f  # noqa: E731
    for _ in range(3):
        v = rng.standard_normal(theta.size)
        v /= np.linalg.norm(v)
        fd = (f(theta + h * v) - f(theta - h * v)) / (2 * h)
        assert ev.gradient @ v == pytest.approx(fd, rel=1e-6, abs=1e-6 * np.linalg.norm(ev.gradient))
