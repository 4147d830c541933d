import casadi as ca
import numpy as np
import pytest

from ocp.physics.balance import (distance_outside, ground_wrench_function, support_polygon,
                                 zmp_on_ground)
from ocp.physics.skeleton import Skeleton

from .models import G, pendulum


def inverted_pendulum(m=60.0, l=0.9):
    # COM above the pivot: the pendulum model with the mass centre at +l.
    model = pendulum(m, -l, 0.0)
    return model


def test_zmp_of_static_inverted_pendulum_is_below_com():
    l = 0.9
    sk = Skeleton(inverted_pendulum(l=l))
    f = ground_wrench_function(sk)
    for th in (-0.2, 0.0, 0.15):
        F, M, zmp = (np.asarray(v).ravel() for v in f(th, 0.0, 0.0))
        com_x = -l * np.sin(th)  # rotation about +z moves (0, l) to (-l sin th, l cos th)
        assert F[1] == pytest.approx(60.0 * G)
        assert zmp[0] == pytest.approx(com_x, abs=1e-12)
        assert zmp[2] == pytest.approx(0.0, abs=1e-12)


def test_zmp_moves_with_acceleration():
    # Swinging the inverted pendulum: ZMP = x_c - (y_c/g_eff) * x_c'' ... check the
    # cart-table relation x_zmp = x_c - y_c * a_x / (g + a_y) at the instant.
    m, l = 60.0, 0.9
    sk = Skeleton(inverted_pendulum(m, l))
    f = ground_wrench_function(sk)
    th, thd, thdd = 0.1, 0.5, -2.0
    _, _, zmp = f(th, thd, thdd)
    x_c, y_c = -l * np.sin(th), l * np.cos(th)
    a_x = -l * (np.cos(th) * thdd - np.sin(th) * thd**2)
    a_y = -l * (np.sin(th) * thdd + np.cos(th) * thd**2)
    assert float(zmp[0]) == pytest.approx(x_c - y_c * a_x / (G + a_y), rel=1e-10)


def test_support_polygon_and_distance():
    feet = np.array([[0.0, 0.1], [0.2, 0.1], [0.2, -0.1], [0.0, -0.1], [0.1, 0.0]])
    hull = support_polygon(feet)
    assert len(hull) == 4
    assert distance_outside([0.1, 0.05], hull) == 0.0
    assert distance_outside([0.3, 0.0], hull) == pytest.approx(0.1)
    assert distance_outside([-0.03, 0.14], hull) == pytest.approx(0.05)


def test_support_polygon_is_scipys_hull_counter_clockwise():
    """ocp's own monotone chain against Qhull (scipy.spatial), on random
    contact sets with repeated points: the same corners, counter-clockwise;
    collinear sets keep their two extremes."""
    from scipy.spatial import ConvexHull
    rng = np.random.default_rng(3)
    for trial in range(200):
        n = int(rng.integers(3, 12))
        pts = rng.normal(size=(n, 2)) * rng.uniform(0.01, 1.0)
        if trial % 4 == 0:
            pts[: n // 2] = pts[0]
        hull = support_polygon(pts)
        assert {tuple(p) for p in hull} == {tuple(p) for p in pts[ConvexHull(pts).vertices]}
        x, z = hull[:, 0], hull[:, 1]
        assert np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z) > 0
    line = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.5, 0.5]])
    assert {tuple(p) for p in support_polygon(line)} == {(0.0, 0.0), (2.0, 2.0)}


def test_zmp_symbolic():
    F = ca.SX.sym("F", 3)
    M = ca.SX.sym("M", 3)
    z = ca.Function("z", [F, M], [zmp_on_ground(F, M)])
    out = np.asarray(z([1.0, 100.0, 2.0], [-5.0, 3.0, 10.0])).ravel()
    assert np.allclose(out, [0.1, 0.0, 0.05])
