"""ocp's natural cubic spline of force data against SciPy's CubicSpline
(bc_type="natural"), the reference it replaced."""
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from ocp.numerics.natural_spline import NaturalSpline


@pytest.mark.parametrize("n", [2, 3, 4, 50, 2001])
def test_matches_scipys_natural_cubic_spline(n):
    rng = np.random.default_rng(n)
    t = np.cumsum(rng.uniform(0.2, 1.8, n)) * 1e-3           # uneven steps, ~1 kHz
    Y = np.column_stack([np.sin(40 * t), rng.normal(size=n) * 300.0, np.full(n, 2.5)])
    x = np.concatenate([t, rng.uniform(t[0], t[-1], 300), [t[0], t[-1]]])
    expected = CubicSpline(t, Y, axis=0, bc_type="natural")(x)
    got = NaturalSpline(t, Y)(x)
    assert got.shape == expected.shape
    assert np.abs(got - expected).max() <= 1e-9 * np.abs(Y).max()
    assert np.allclose(got[:n], Y, rtol=0, atol=1e-12 * np.abs(Y).max())   # it interpolates


def test_reproduces_a_cubic_with_zero_end_curvature_and_refuses_bad_times():
    t = np.linspace(0.0, 1.0, 9)
    line = 3.0 * t - 1.0                                      # natural ends: lines are exact
    assert np.allclose(NaturalSpline(t, line)(np.linspace(0, 1, 31))[:, 0], 3.0 * np.linspace(0, 1, 31) - 1.0)
    with pytest.raises(ValueError):
        NaturalSpline([0.0, 0.0, 1.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        NaturalSpline([0.0], [1.0])
