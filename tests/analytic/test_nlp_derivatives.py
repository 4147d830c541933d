"""The NLP's hand-assembled exact derivatives equal CasADi's own AD."""
import dataclasses

import casadi as ca
import numpy as np
import pytest

from ocp.convert.options import ContactOptions, ConversionOptions, MuscleOptions, SolverOptions
from ocp.convert.problem import ContactPhase, ConversionProblem
from ocp.convert.transcription import BSplineCollocation
from ocp.model.types import (ContactPoint, CoordinateActuator, GeometryPath, Muscle, PathPoint)
from ocp.motion.bspline import fit_trajectory
from ocp.physics.fatigue import MotionFatigueOptions

from .models import spatial_chain


def small_problem(footprints="fixed", objective="tracking", activation_dynamics="none", points=None,
                  fatigue=None, toe_slides=False):
    model = spatial_chain()
    muscle = Muscle("m1", "Thelen2003Muscle", 800.0, 0.1, 0.25, 0.1, 10.0,
                    GeometryPath((PathPoint("o", "pelvis", (0.02, -0.05, 0.05)),
                                  PathPoint("i", "shank", (0.03, -0.05, 0.0)))))
    model = dataclasses.replace(
        model, muscles=(muscle,),
        actuators=(CoordinateActuator("ah", "h2", 50.0, -1.0, 1.0),),
        contact_points=(ContactPoint("heel", "shank", (0.0, -0.4, 0.02)),
                        ContactPoint("toe", "shank", (0.1, -0.4, -0.02))))
    t = np.linspace(0, 0.6, 31)
    q = 0.2 * np.sin(np.outer(t, np.arange(1, 11)) * 2.0) + 0.05
    cap = fit_trajectory(t, q, model.independent_coordinates, n_spans=4)
    # The exact Hessian: these tests compare the NLP's exact derivatives with CasADi's own.
    opts = ConversionOptions(objective=objective, contact=ContactOptions(footprints=footprints),
                             muscles=MuscleOptions(activation_dynamics=activation_dynamics), fatigue=fatigue,
                             solver=SolverOptions(hessian="exact"))
    phases = (ContactPhase("heel", 0.0, 0.6, (0.1, 0.0, 0.05)), ContactPhase("toe", 0.3, 1.0, (0.2, 0.0, 0.0), toe_slides))
    return BSplineCollocation(ConversionProblem(model, cap, contacts=phases, options=opts), points=points)


FATIGUE = MotionFatigueOptions(sharpness=20.0)   # a soft switch, so that its curvature shows


@pytest.mark.parametrize("footprints, objective, dynamics, points, fatigue", [
    ("fixed", "tracking", "none", None, None), ("free", "paper", "none", None, None),
    ("fixed", "tracking", "first-order", None, None), ("fixed", "tracking", "first-order", 9, None),
    ("fixed", "tracking", "none", None, FATIGUE), ("fixed", "tracking", "first-order", None, FATIGUE),
    ("fixed", "tracking", "none", None, MotionFatigueOptions(model="3cc-r", sharpness=20.0))])
def test_custom_derivatives_match_automatic(footprints, objective, dynamics, points, fatigue):
    """Also with activation dynamics and fatigue, whose quadrature rows
    (Gauss–Legendre on Gauss points, trapezoidal on a uniform mesh) tie
    points together; fatigue also scales the muscle force."""
    _check_derivatives(small_problem(footprints, objective, dynamics, points, fatigue), fatigue)


@pytest.mark.parametrize("footprints", ["fixed", "penalty"])
def test_custom_derivatives_with_a_sliding_contact(footprints):
    """A sliding contact's footprint rows and drift are its height's alone."""
    _check_derivatives(small_problem(footprints, "tracking", toe_slides=True), None)


def _check_derivatives(tr, fatigue):
    nlp = tr.nlp
    x, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    lam_f = ca.MX.sym("lf")
    lam_g = ca.MX.sym("lg", g.numel())
    auto = ca.Function("auto", [x, p, lam_f, lam_g],
                       [ca.gradient(f, x), ca.jacobian(g, x),
                        ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0]])
    d = nlp["derivatives"]
    # CasADi hands IPOPT grad_f's nonzeros as its dense gradient: a sparse
    # output would leave the structural zeros' entries uninitialised.
    assert d["grad_f"].sparsity_out(1).is_dense()
    rng = np.random.default_rng(3)
    for _ in range(2):
        xv = tr.initial_guess() + 0.05 * rng.standard_normal(tr.layout.n)
        xv[tr.layout.slice("T")] = 1.1
        if fatigue is not None and fatigue.model == "giat":     # pH near the threshold's effect
            xv[tr.layout.slice("fatigue")] = 6.9 + 0.1 * rng.standard_normal(tr.layout.block("fatigue").size)
        pv = tr.parameters() + 0.01 * rng.standard_normal(len(tr.parameters()))
        lf = 0.7
        lg = rng.standard_normal(g.numel())
        gf, Jg, H = (np.asarray(ca.densify(v)) for v in auto(xv, pv, lf, lg))
        gf2 = np.asarray(d["grad_f"](xv, pv)[1]).ravel()
        Jg2 = np.asarray(ca.densify(d["jac_g"](xv, pv)[1]))
        H2 = np.asarray(ca.densify(d["hess_lag"](xv, pv, lf, lg)))
        assert np.allclose(gf2, gf.ravel(), rtol=1e-9, atol=1e-9)
        assert np.allclose(Jg2, Jg, rtol=1e-9, atol=1e-9)
        assert np.allclose(np.triu(H2), np.triu(H), rtol=1e-8, atol=1e-8)


def test_gauss_newton_hessian_is_the_exact_one_without_the_dynamics_curvature():
    """hessian: gauss-newton: the Hessian of the Lagrangian with the
    dynamics rows' multipliers set to zero — the objective's and the
    footprint rows' curvature exactly, at any multipliers."""
    tr0 = small_problem("fixed", "tracking")
    opts = dataclasses.replace(tr0.problem.options, solver=SolverOptions(hessian="gauss-newton"))
    tr = BSplineCollocation(dataclasses.replace(tr0.problem, options=opts))
    nlp = tr.nlp
    x, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    lam_f = ca.MX.sym("lf")
    lam_g = ca.MX.sym("lg", g.numel())
    dyn = tr.row_range("dynamics")
    n_dyn = dyn.stop
    assert dyn.start == 0 and tr.row_range("footprints").stop > n_dyn   # premise: footprint rows carry curvature
    mask = ca.DM([0.0] * n_dyn + [1.0] * (g.numel() - n_dyn))
    auto = ca.Function("auto", [x, p, lam_f, lam_g], [ca.hessian(lam_f * f + ca.dot(mask * lam_g, g), x)[0]])
    rng = np.random.default_rng(4)
    xv = tr.initial_guess() + 0.05 * rng.standard_normal(tr.layout.n)
    pv = tr.parameters()
    lg = rng.standard_normal(g.numel())
    H = np.asarray(ca.densify(auto(xv, pv, 0.7, lg)))
    H2 = np.asarray(ca.densify(nlp["derivatives"]["hess_lag"](xv, pv, 0.7, lg)))
    assert np.allclose(np.triu(H2), np.triu(H), rtol=1e-8, atol=1e-8)
    # ... and the dynamics multipliers do not enter it at all.
    lg2 = lg.copy()
    lg2[:n_dyn] = rng.standard_normal(n_dyn)
    H3 = np.asarray(ca.densify(nlp["derivatives"]["hess_lag"](xv, pv, 0.7, lg2)))
    assert np.allclose(H3, H2, rtol=0, atol=0)


@pytest.mark.parametrize("fatigue", [None, FATIGUE])
def test_the_warm_solves_gauss_newton_hessian_is_the_gauss_newton_problems(fatigue):
    """The series' warm re-solves use ``lagrangian_hessian(tr, "gauss-newton")`` of the exact
    problem: the same function as the Hessian a Gauss–Newton problem
    assembles for itself."""
    from ocp.convert.assembly import lagrangian_hessian
    tr = small_problem("fixed", "tracking", fatigue=fatigue)
    opts = dataclasses.replace(tr.problem.options, solver=SolverOptions(hessian="gauss-newton"))
    gn = BSplineCollocation(dataclasses.replace(tr.problem, options=opts))
    rng = np.random.default_rng(5)
    xv = tr.initial_guess() + 0.05 * rng.standard_normal(tr.layout.n)
    pv = tr.parameters()
    lg = rng.standard_normal(tr.nlp["g"].numel())
    H = np.asarray(ca.densify(lagrangian_hessian(tr, "gauss-newton")(xv, pv, 0.7, lg)))
    H_gn = np.asarray(ca.densify(gn.nlp["derivatives"]["hess_lag"](xv, pv, 0.7, lg)))
    H_exact = np.asarray(ca.densify(tr.nlp["derivatives"]["hess_lag"](xv, pv, 0.7, lg)))
    assert np.allclose(H, H_gn, rtol=1e-12, atol=1e-12)
    assert not np.allclose(H, H_exact, rtol=1e-3, atol=1e-6)     # it is not the exact one


@pytest.mark.parametrize("dynamics, points", [("none", None), ("first-order", 9)])
def test_held_motion_derivatives_are_the_exact_ones_in_the_free_variables(dynamics, points):
    """held_motion (inverse mode): gradient, Jacobian and Hessian equal
    CasADi's own AD in every variable but the motion's (B-spline
    coefficients and duration, fixed in every solve of such an NLP), whose
    columns are structurally empty — and such an NLP refuses a free motion."""
    from ocp.convert.ipopt import IpoptSolver
    tr0 = small_problem("fixed", "tracking", dynamics, points)
    tr = BSplineCollocation(tr0.problem, points=points, held_motion=True)
    nlp = tr.nlp
    x, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    lam_f, lam_g = ca.MX.sym("lf"), ca.MX.sym("lg", g.numel())
    auto = ca.Function("auto", [x, p, lam_f, lam_g],
                       [ca.gradient(f, x), ca.jacobian(g, x), ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0]])
    held = np.zeros(tr.layout.n, bool)
    held[tr.layout.slice("C")] = held[tr.layout.slice("T")] = True
    free = ~held
    d = nlp["derivatives"]
    # The point rows' motion columns are structurally empty (the states' quadrature rows, built
    # by CasADi's own AD over x, keep their duration column).
    n_point_rows = sum(int(c.active(tr).sum()) for c in tr.constraints)
    sp = d["jac_g"].sparsity_out(1)
    point_cols = {c for r, c in zip(sp.row(), sp.get_col()) if r < n_point_rows}
    assert not point_cols & set(np.flatnonzero(held).tolist())
    assert sp.nnz() < tr0.nlp["derivatives"]["jac_g"].sparsity_out(1).nnz()
    rng = np.random.default_rng(6)
    xv = tr.initial_guess() + 0.05 * rng.standard_normal(tr.layout.n)
    pv, lg = tr.parameters(), rng.standard_normal(g.numel())
    gf, Jg, H = (np.asarray(ca.densify(v)) for v in auto(xv, pv, 0.7, lg))
    gf2 = np.asarray(d["grad_f"](xv, pv)[1]).ravel()
    Jg2 = np.asarray(ca.densify(d["jac_g"](xv, pv)[1]))
    H2 = np.asarray(ca.densify(d["hess_lag"](xv, pv, 0.7, lg)))
    assert np.allclose(gf2[free], gf.ravel()[free], rtol=1e-9, atol=1e-9)
    assert np.allclose(Jg2[:, free], Jg[:, free], rtol=1e-9, atol=1e-9)
    assert np.allclose(np.triu(H2)[np.ix_(free, free)], np.triu(H)[np.ix_(free, free)], rtol=1e-8, atol=1e-8)
    assert np.abs(Jg[:, held]).max() > 1e-3          # the motion does move g: its columns were left out
    with pytest.raises(ValueError, match="fix_motion"):
        IpoptSolver(tr).solve()
