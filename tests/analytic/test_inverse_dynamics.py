"""Inverse dynamics against closed forms and against an independent Lagrangian."""
import casadi as ca
import numpy as np
import pytest

from ocp.physics.dynamics import (PointForce, Spring, ground_wrench_expr,
                                  inverse_dynamics_expr, inverse_dynamics_function)
from ocp.physics.skeleton import Skeleton
from ocp.physics.spatial import inertia_matrix

from .models import G, double_pendulum, pendulum, spatial_chain


def test_single_pendulum_closed_form():
    m, l, izz = 2.0, 0.7, 0.05
    sk = Skeleton(pendulum(m, l, izz))
    f = inverse_dynamics_function(sk)
    rng = np.random.default_rng(0)
    for _ in range(5):
        th, thd, thdd = rng.uniform(-2, 2, 3)
        expected = (izz + m * l**2) * thdd + m * G * l * np.sin(th)
        assert float(f(th, thd, thdd)) == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_double_pendulum_closed_form():
    m1, m2, l1, l2 = 1.5, 0.8, 0.6, 0.5
    sk = Skeleton(double_pendulum(m1, m2, l1, l2))
    f = inverse_dynamics_function(sk)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q1, q2, d1, d2, a1, a2 = rng.uniform(-2, 2, 6)
        c2, s2 = np.cos(q2), np.sin(q2)
        M = np.array([[m1 * l1**2 + m2 * (l1**2 + l2**2 + 2 * l1 * l2 * c2), m2 * (l2**2 + l1 * l2 * c2)],
                      [m2 * (l2**2 + l1 * l2 * c2), m2 * l2**2]])
        C = np.array([-m2 * l1 * l2 * s2 * (2 * d1 * d2 + d2**2), m2 * l1 * l2 * s2 * d1**2])
        Gv = np.array([(m1 + m2) * G * l1 * np.sin(q1) + m2 * G * l2 * np.sin(q1 + q2),
                       m2 * G * l2 * np.sin(q1 + q2)])
        expected = M @ [a1, a2] + C + Gv
        got = np.asarray(f([q1, q2], [d1, d2], [a1, a2])).ravel()
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12)


def lagrangian_id(sk):
    """τ = d/dt ∂L/∂q̇ − ∂L/∂q from energies: an independent derivation."""
    q, qd, qdd = sk.q, sk.qd, sk.qdd
    states = sk.body_states(q, qd)
    T = 0
    V = 0
    g = ca.DM(sk.model.gravity)
    for b in sk.model.bodies:
        s = states[b.name]
        vc = s.point_velocity(b.mass_center)
        I_g = ca.mtimes([s.R, ca.DM(inertia_matrix(b.inertia)), s.R.T])
        T += 0.5 * b.mass * ca.dot(vc, vc) + 0.5 * ca.dot(s.omega, ca.mtimes(I_g, s.omega))
        V += -b.mass * ca.dot(g, s.point(b.mass_center))
    L = T - V
    dLdqd = ca.gradient(L, qd)
    return ca.jtimes(dLdqd, q, qd) + ca.jtimes(dLdqd, qd, qdd) - ca.gradient(L, q)


def test_spatial_chain_matches_lagrangian():
    sk = Skeleton(spatial_chain())
    rnea = ca.Function("r", [sk.q, sk.qd, sk.qdd], [inverse_dynamics_expr(sk)])
    lag = ca.Function("l", [sk.q, sk.qd, sk.qdd], [lagrangian_id(sk)])
    rng = np.random.default_rng(2)
    for _ in range(4):
        q, qd, qdd = (rng.uniform(-1, 1, sk.nq) for _ in range(3))
        a = np.asarray(rnea(q, qd, qdd)).ravel()
        b = np.asarray(lag(q, qd, qdd)).ravel()
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10)


def test_point_force_and_spring_generalized_forces():
    # A horizontal force F at the pendulum's COM: τ changes by -r × F · z.
    m, l = 2.0, 0.7
    sk = Skeleton(pendulum(m, l))
    F = np.array([3.0, 0.0, 0.0])
    tau0 = ca.Function("t0", [sk.q, sk.qd, sk.qdd], [inverse_dynamics_expr(sk)])
    tau1 = ca.Function("t1", [sk.q, sk.qd, sk.qdd],
                       [inverse_dynamics_expr(sk, [PointForce("link", (0.0, -l, 0.0), F)])])
    th = 0.4
    d = float(tau1(th, 0, 0)) - float(tau0(th, 0, 0))
    assert d == pytest.approx(-(F[0] * l * np.cos(th)), rel=1e-12)
    # A zero-rest-length spring from the COM to a ground anchor straight below the pivot
    # at distance l: at theta, tension k*|d|; check against the potential k/2 |d|^2.
    k = 50.0
    spring = Spring("link", (0.0, -l, 0.0), "ground", (0.0, -l, 0.0), stiffness=k)
    tau2 = ca.Function("t2", [sk.q, sk.qd, sk.qdd], [inverse_dynamics_expr(sk, [spring])])
    d = float(tau2(th, 0, 0)) - float(tau0(th, 0, 0))
    # |d|^2 = 2 l^2 (1 - cos th): dV/dth = k l^2 sin th, and τ needed = -(-dV/dth)... generalized
    # force required = gravity-like term + dV/dth.
    assert d == pytest.approx(k * l**2 * np.sin(th), rel=1e-9)


def test_slope_by_tilted_gravity():
    m, l = 2.0, 0.7
    sk = Skeleton(pendulum(m, l, 0.0))
    tilt = np.radians(30)
    g = (G * np.sin(tilt), -G * np.cos(tilt), 0.0)
    f = inverse_dynamics_function(sk, gravity=g)
    # Equilibrium moves to theta = tilt (the pendulum hangs along the tilted gravity).
    assert abs(float(f(tilt, 0, 0))) < 1e-12
    assert float(f(0.0, 0, 0)) == pytest.approx(-m * G * np.sin(tilt) * l, rel=1e-12)


def test_ground_wrench_static_pendulum():
    m, l = 2.0, 0.7
    sk = Skeleton(pendulum(m, l))
    F, M = ground_wrench_expr(sk)
    f = ca.Function("w", [sk.q, sk.qd, sk.qdd], [F, M])
    Fv, Mv = (np.asarray(x).ravel() for x in f(0.3, 0, 0))
    assert np.allclose(Fv, [0, m * G, 0])
    # Moment about the origin of the needed support = -(r × m g).
    r = np.array([l * np.sin(0.3), -l * np.cos(0.3), 0.0])
    assert np.allclose(Mv, -np.cross(r, [0, -m * G, 0]))
