import casadi as ca
import numpy as np
import pytest

from ocp.model.functions import (Constant, Linear, MultivariatePolynomial, Multiplier,
                                 NaturalCubicSpline, Polynomial, SimmSpline,
                                 polynomial_exponents)


def test_simm_spline_interpolates_and_is_c2():
    x = (-2.0944, -1.74533, -1.39626, -1.0472, -0.698132, -0.349066, -0.174533, 0.197344)
    y = (-0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031, -0.005227)
    f = SimmSpline(x, y)
    assert np.allclose(f(np.array(x)), y, atol=1e-15)
    s = ca.SX.sym("s")
    d1 = ca.Function("d1", [s], [ca.jacobian(f(s), s)])
    d2 = ca.Function("d2", [s], [ca.hessian(f(s), s)[0]])
    for k in x[1:-1]:  # continuity of first and second derivatives at interior knots
        assert abs(float(d1(k - 1e-9)) - float(d1(k + 1e-9))) < 1e-6
        assert abs(float(d2(k - 1e-9)) - float(d2(k + 1e-9))) < 1e-4
    # linear extrapolation with the end slope
    b0 = float(d1(x[0] + 1e-12))
    assert f(x[0] - 0.1) == pytest.approx(y[0] - 0.1 * b0, rel=1e-9)


def test_simm_spline_reproduces_cubic_exactly():
    # FMM end conditions match the third derivative of the data: a cubic is exact.
    x = np.linspace(-1, 2, 7)
    y = 0.3 * x**3 - x**2 + 0.5 * x - 2
    f = SimmSpline(tuple(x), tuple(y))
    t = np.linspace(-1, 2, 101)
    assert np.max(np.abs(f(t) - (0.3 * t**3 - t**2 + 0.5 * t - 2))) < 1e-12


def test_symbolic_and_numeric_agree():
    f = SimmSpline((0, 1, 2, 3.5), (0, 1, 0.5, 2))
    s = ca.SX.sym("s")
    F = ca.Function("F", [s], [f(s)])
    for t in (-0.5, 0, 0.3, 1, 2.7, 3.5, 4.0):
        assert float(F(t)) == pytest.approx(f(t), abs=1e-14)


def test_natural_spline_has_zero_end_curvature():
    f = NaturalCubicSpline((0, 1, 2, 3), (0, 1, 0, 1))
    s = ca.SX.sym("s")
    d2 = ca.Function("d2", [s], [ca.hessian(f(s), s)[0]])
    assert abs(float(d2(1e-9))) < 1e-6 and abs(float(d2(3 - 1e-9))) < 1e-6
    assert np.allclose(f(np.array([0, 1, 2, 3.0])), [0, 1, 0, 1])


def test_polynomial_highest_order_first():
    assert Polynomial((2.0, 0.0, 1.0))(3.0) == pytest.approx(19.0)
    assert Linear(2.0, 1.0)(3.0) == 7.0
    assert Constant(4.0)(1.0) == 4.0
    assert Multiplier(Linear(1.0, 0.0), 1.5)(2.0) == 3.0


def test_multivariate_polynomial_order_matches_opensim_table():
    e = polynomial_exponents(3, 3)
    assert len(e) == 20
    assert e[6] == (0, 1, 2) and e[10] == (1, 0, 0) and e[19] == (3, 0, 0)
    coef = [0.0] * 20
    coef[6] = 2.0  # 2 * y * z^2
    f = MultivariatePolynomial(3, 3, tuple(coef))
    assert f(5.0, 2.0, 3.0) == pytest.approx(36.0)
