"""Momentum and spring–dampers against closed forms computed independently in numpy.

Conventions checked here (from the module docstrings):

* ``Skeleton.momentum(states)`` returns ``(L, H)``: linear momentum and angular
  momentum about the *whole-body* centre of mass, both in ground axes.
* Inertia is about each body's mass centre, in body axes.
* Inverse dynamics reports ``τ = M q̈ + C − G − Jᵀ F_ext``: the generalized force
  that must act along +q.  A spring of tension ``T = k (L − L0) + c L̇`` (positive
  pulls its ends together) therefore adds ``Δτ = T ∂L/∂q`` — the generalized force
  it exerts is ``−T ∂L/∂q``.
"""
import casadi as ca
import numpy as np
import pytest

from ocp.model.functions import Linear
from ocp.model.types import Body, Coordinate, Joint, Model, Offset, TransformAxis
from ocp.physics.dynamics import Spring, ground_wrench_expr, inverse_dynamics_expr
from ocp.physics.skeleton import Skeleton

from .models import G, double_pendulum, free_joint, pendulum, pin, spatial_chain

TOL = dict(rtol=1e-11, atol=1e-11)
# Spring length is sqrt(|d|² + 1e-12) in ocp.physics.dynamics.spring_forces (a guard
# against L = 0): it shifts L by 5e-13/L, i.e. up to ~1e-10 in Δτ for L ≈ 0.15 m, k ≈ 100.
SPRING_TOL = dict(rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------- helpers

def momentum_function(sk):
    lin, ang = sk.momentum(sk.body_states(sk.q, sk.qd))
    return ca.Function("momentum", [sk.q, sk.qd], [lin, ang])


def momentum_at(sk, q, qd):
    f = momentum_function(sk)
    return tuple(np.asarray(v).ravel() for v in f(q, qd))


def spring_delta_tau(sk, spring):
    """Δτ of adding ``spring`` to the inverse dynamics, as a Function of (q, q̇, q̈)."""
    base = inverse_dynamics_expr(sk)
    with_spring = inverse_dynamics_expr(sk, [spring])
    return ca.Function("dtau", [sk.q, sk.qd, sk.qdd], [with_spring - base])


def rot2(th):
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s], [s, c]])


def cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def perp(v):
    """ẑ × v for a planar vector: the velocity of v rotating at unit rate about z."""
    return np.array([-v[1], v[0]])


def rot3(axis, th):
    a = np.asarray(axis, float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def closed_form_spring_dtau(p_a, J_a, p_b, J_b, qd, k, L0, c):
    """Δτ = T (J_b − J_a)ᵀ u with u from a to b and T = k (L − L0) + c L̇."""
    d = p_b - p_a
    L = np.linalg.norm(d)
    u = d / L
    dL_dq = (J_b - J_a).T @ u
    Ldot = dL_dq @ qd
    T = k * (L - L0) + c * Ldot
    return T * dL_dq, L, Ldot


# ---------------------------------------------------------------- momentum

def test_linear_momentum_is_total_mass_times_com_velocity():
    # 3D chain with a floating root, offsets, splined knee translations.
    sk = Skeleton(spatial_chain())
    com = sk.center_of_mass(sk.body_poses(sk.q))
    com_vel = ca.jtimes(com, sk.q, sk.qd)  # d/dt of the COM position, independent of body_states
    lin, _ = sk.momentum(sk.body_states(sk.q, sk.qd))
    f = ca.Function("f", [sk.q, sk.qd], [lin, com_vel])
    M = sk.model.total_mass
    assert M == pytest.approx(22.5)
    rng = np.random.default_rng(10)
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, sk.nq), rng.uniform(-2, 2, sk.nq)
        L, v = (np.asarray(x).ravel() for x in f(q, qd))
        assert np.linalg.norm(L) > 1.0  # non-trivial
        assert np.allclose(L, M * v, **TOL)


def test_linear_momentum_double_pendulum_closed_form():
    m1, m2, l1, l2 = 1.5, 0.8, 0.6, 0.5
    sk = Skeleton(double_pendulum(m1, m2, l1, l2))
    rng = np.random.default_rng(11)
    for _ in range(5):
        q1, q2, d1, d2 = rng.uniform(-2, 2, 4)
        v1 = l1 * d1 * np.array([np.cos(q1), np.sin(q1)])
        v2 = v1 + l2 * (d1 + d2) * np.array([np.cos(q1 + q2), np.sin(q1 + q2)])
        L, _ = momentum_at(sk, [q1, q2], [d1, d2])
        assert np.allclose(L, [*(m1 * v1 + m2 * v2), 0.0], **TOL)


def test_single_pendulum_angular_momentum():
    m, l, izz = 2.0, 0.7, 0.05
    sk = Skeleton(pendulum(m, l, izz))
    for th, thd in [(0.3, 1.7), (-1.2, -0.4), (2.5, 3.0)]:
        L, H = momentum_at(sk, th, thd)
        c = np.array([l * np.sin(th), -l * np.cos(th), 0.0])
        v = l * thd * np.array([np.cos(th), np.sin(th), 0.0])
        assert np.allclose(L, m * v, **TOL)
        # About the (single-body) COM only the spin term remains.
        assert np.allclose(H, [0.0, 0.0, izz * thd], **TOL)
        # Shifted to the pin: H_pin = H_com + c × L = (I_com + m l²) θ̇ ẑ.
        assert np.allclose(H + np.cross(c, L), [0.0, 0.0, (izz + m * l**2) * thd], **TOL)


def _inertial_double_pendulum():
    """Two links with offset mass centres, rotational inertia and (on link2)
    products of inertia, so H about the system COM has x, y components too."""
    l1 = 0.6
    b1 = Body("link1", 1.5, (0.04, -0.3, 0.0), (0.01, 0.02, 0.045, 0.0, 0.0, 0.0))
    b2 = Body("link2", 0.8, (-0.02, -0.25, 0.0), (0.02, 0.01, 0.017, 0.003, 0.004, -0.002))
    model = Model(name="dp", gravity=(0.0, -G, 0.0), bodies=(b1, b2),
                  joints=(pin("j1", "ground", "link1", "q1"),
                          pin("j2", "link1", "link2", "q2", parent_at=(0.0, -l1, 0.0))),
                  coordinates=(Coordinate("q1", "j1", "rotational"),
                               Coordinate("q2", "j2", "rotational")))
    return model, l1, b1, b2


def test_double_pendulum_angular_momentum_about_com_by_hand():
    model, l1, b1, b2 = _inertial_double_pendulum()
    sk = Skeleton(model)
    r1, r2 = np.array(b1.mass_center[:2]), np.array(b2.mass_center[:2])
    rng = np.random.default_rng(12)
    for _ in range(5):
        q1, q2, d1, d2 = rng.uniform(-2, 2, 4)
        R1, R12 = rot2(q1), rot2(q1 + q2)
        c1 = R1 @ r1
        v1 = d1 * perp(c1)
        o2 = R1 @ np.array([0.0, -l1])
        c2 = o2 + R12 @ r2
        v2 = d1 * perp(o2) + (d1 + d2) * perp(R12 @ r2)
        M = b1.mass + b2.mass
        com = (b1.mass * c1 + b2.mass * c2) / M
        w1, w2 = d1, d1 + d2
        Hz = (b1.mass * cross2(c1 - com, v1) + b2.mass * cross2(c2 - com, v2)
              + b1.inertia[2] * w1 + b2.inertia[2] * w2)
        # Spin term I_g ω ẑ = R I ẑ ω: products Ixz, Iyz give in-plane components.
        ixz, iyz = b2.inertia[4], b2.inertia[5]
        Hxy = (R12 @ np.array([ixz, iyz])) * w2
        L, H = momentum_at(sk, [q1, q2], [d1, d2])
        assert np.allclose(L, [*(b1.mass * v1 + b2.mass * v2), 0.0], **TOL)
        assert np.allclose(H, [Hxy[0], Hxy[1], Hz], **TOL)
        assert abs(Hz) > 1e-2


def _free_body():
    root = free_joint("free", Offset("ground"), Offset("box"))
    box = Body("box", 4.0, (0.1, -0.05, 0.2), (0.3, 0.2, 0.25, 0.02, -0.03, 0.01))
    coords = (*(Coordinate(n, "free", "rotational") for n in ("rz", "rx", "ry")),
              *(Coordinate(n, "free", "translational") for n in ("tx", "ty", "tz")))
    return Model(name="free", gravity=(0.0, -G, 0.0), bodies=(box,), joints=(root,),
                 coordinates=coords), box


def test_free_body_momentum_by_hand():
    model, box = _free_body()
    sk = Skeleton(model)
    I_b = np.array([[0.3, 0.02, -0.03], [0.02, 0.2, 0.01], [-0.03, 0.01, 0.25]])
    rc = np.array(box.mass_center)
    ex, ey, ez = np.eye(3)

    def R_of(a):
        return rot3(ez, a[0]) @ rot3(ex, a[1]) @ rot3(ey, a[2])  # body-fixed z-x-y

    rng = np.random.default_rng(13)
    for _ in range(5):
        q, qd = rng.uniform(-1.5, 1.5, 6), rng.uniform(-2, 2, 6)
        ang, angd = q[:3], qd[:3]
        R = R_of(ang)
        # ω from Ṙ Rᵀ by central differences: independent of any kinematic formula.
        h = 1e-6
        W = (R_of(ang + h * angd) - R_of(ang - h * angd)) / (2 * h) @ R.T
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        # ... and agrees with the body-fixed composition ω = ṙz ẑ + ṙx Rz x̂ + ṙy Rz Rx ŷ.
        omega_cf = (angd[0] * ez + angd[1] * rot3(ez, ang[0]) @ ex
                    + angd[2] * rot3(ez, ang[0]) @ rot3(ex, ang[1]) @ ey)
        assert np.allclose(omega, omega_cf, atol=1e-8)
        v_c = qd[3:] + np.cross(omega_cf, R @ rc)
        L, H = momentum_at(sk, q, qd)
        assert np.allclose(L, box.mass * v_c, **TOL)
        assert np.allclose(H, R @ I_b @ R.T @ omega_cf, **TOL)


def test_two_free_bodies_angular_momentum_sum_r_cross_mv_plus_I_omega():
    # Two identical free bodies hanging off ground by separate free joints, so the
    # whole-body COM differs from either body's: H = Σ (c_i − com) × m v_i + I_i ω_i.
    model, box = _free_body()
    lin = Linear(1.0, 0.0)
    j2 = Joint("free2", "CustomJoint", Offset("ground", (0.5, 0.0, 0.0)), Offset("box2"),
               axes=(TransformAxis("rotation", (0, 0, 1), ("rz2",), lin),
                     TransformAxis("translation", (0, 1, 0), ("ty2",), lin)),
               coordinates=("rz2", "ty2"))
    box2 = Body("box2", 2.5, (0.0, 0.3, 0.0), (0.05, 0.06, 0.07, 0.0, 0.0, 0.0))
    model = Model(name="two", gravity=model.gravity, bodies=(box, box2),
                  joints=(*model.joints, j2),
                  coordinates=(*model.coordinates, Coordinate("rz2", "free2", "rotational"),
                               Coordinate("ty2", "free2", "translational")))
    sk = Skeleton(model)
    I_b = np.array([[0.3, 0.02, -0.03], [0.02, 0.2, 0.01], [-0.03, 0.01, 0.25]])
    I_2 = np.diag([0.05, 0.06, 0.07])
    ex, ey, ez = np.eye(3)
    rng = np.random.default_rng(14)
    for _ in range(5):
        q, qd = rng.uniform(-1.5, 1.5, 8), rng.uniform(-2, 2, 8)
        Rz = rot3(ez, q[0])
        R1 = Rz @ rot3(ex, q[1]) @ rot3(ey, q[2])
        w1 = qd[0] * ez + qd[1] * Rz @ ex + qd[2] * Rz @ rot3(ex, q[1]) @ ey
        c1 = q[3:6] + R1 @ np.array(box.mass_center)
        v1 = qd[3:6] + np.cross(w1, R1 @ np.array(box.mass_center))
        R2 = rot3(ez, q[6])
        w2 = qd[6] * ez
        c2 = np.array([0.5, q[7], 0.0]) + R2 @ np.array(box2.mass_center)
        v2 = np.array([0.0, qd[7], 0.0]) + np.cross(w2, R2 @ np.array(box2.mass_center))
        m1, m2 = box.mass, box2.mass
        com = (m1 * c1 + m2 * c2) / (m1 + m2)
        H_hand = (np.cross(c1 - com, m1 * v1) + R1 @ I_b @ R1.T @ w1
                  + np.cross(c2 - com, m2 * v2) + R2 @ I_2 @ R2.T @ w2)
        L, H = momentum_at(sk, q, qd)
        assert np.allclose(L, m1 * v1 + m2 * v2, **TOL)
        assert np.allclose(H, H_hand, **TOL)


def test_momentum_rates_match_ground_wrench_on_spatial_chain():
    # Newton–Euler for the whole system: dL/dt = F_ground + M g and
    # dH_com/dt = M_ground(origin) − com × F_ground (gravity has no moment about the COM).
    sk = Skeleton(spatial_chain())
    lin, ang = sk.momentum(sk.body_states(sk.q, sk.qd))
    dlin = ca.jtimes(lin, sk.q, sk.qd) + ca.jtimes(lin, sk.qd, sk.qdd)
    dang = ca.jtimes(ang, sk.q, sk.qd) + ca.jtimes(ang, sk.qd, sk.qdd)
    com = sk.center_of_mass(sk.body_poses(sk.q))
    F, M_o = ground_wrench_expr(sk)
    f = ca.Function("f", [sk.q, sk.qd, sk.qdd], [dlin, dang, com, F, M_o])
    g = np.array(sk.model.gravity)
    Mtot = sk.model.total_mass
    rng = np.random.default_rng(15)
    for _ in range(4):
        q, qd, qdd = rng.uniform(-1, 1, sk.nq), rng.uniform(-2, 2, sk.nq), rng.uniform(-3, 3, sk.nq)
        dL, dH, c, Fv, Mv = (np.asarray(x).ravel() for x in f(q, qd, qdd))
        assert np.allclose(dL, Fv + Mtot * g, rtol=1e-10, atol=1e-10)
        assert np.allclose(dH, Mv - np.cross(c, Fv), rtol=1e-10, atol=1e-10)
        assert np.linalg.norm(dH) > 1e-1


# ---------------------------------------------------------------- springs

def test_spring_between_links_of_double_pendulum():
    m1, m2, l1, l2 = 1.5, 0.8, 0.6, 0.5
    sk = Skeleton(double_pendulum(m1, m2, l1, l2))
    pa, pb = np.array([0.1, -0.3]), np.array([-0.05, -0.4])  # on link1, on link2
    k, L0, c = 80.0, 0.15, 3.0
    spring = Spring("link1", (*pa, 0.0), "link2", (*pb, 0.0), stiffness=k, rest_length=L0, damping=c)
    dtau = spring_delta_tau(sk, spring)
    rng = np.random.default_rng(20)
    for _ in range(6):
        q, qd, qdd = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        R1, R12 = rot2(q[0]), rot2(q[0] + q[1])
        p_a = R1 @ pa
        J_a = np.column_stack([perp(p_a), [0.0, 0.0]])
        o2 = R1 @ np.array([0.0, -l1])
        p_b = o2 + R12 @ pb
        J_b = np.column_stack([perp(p_b), perp(p_b - o2)])
        expected, L, Ldot = closed_form_spring_dtau(p_a, J_a, p_b, J_b, qd, k, L0, c)
        got = np.asarray(dtau(q, qd, qdd)).ravel()
        assert np.allclose(got, expected, **SPRING_TOL)
        # An internal spring across joint 2 cannot load q1.
        assert abs(got[0]) < 1e-9
        assert abs(got[1]) > 1e-3 and abs(c * Ldot) > 1e-3  # damping term actually exercised


def _two_pendulums(d=0.8, l=0.7):
    a = Body("a", 2.0, (0.0, -l, 0.0), (0.0, 0.0, 0.03, 0.0, 0.0, 0.0))
    b = Body("b", 1.0, (0.0, -l, 0.0), (0.0, 0.0, 0.02, 0.0, 0.0, 0.0))
    return Model(name="two_pendulums", gravity=(0.0, -G, 0.0), bodies=(a, b),
                 joints=(pin("ja", "ground", "a", "qa"),
                         pin("jb", "ground", "b", "qb", parent_at=(d, 0.0, 0.0))),
                 coordinates=(Coordinate("qa", "ja", "rotational"),
                              Coordinate("qb", "jb", "rotational")))


def test_spring_between_two_pendulums_with_rest_length_and_damping():
    d = 0.8
    sk = Skeleton(_two_pendulums(d))
    pa, pb = np.array([0.05, -0.5]), np.array([-0.1, -0.6])
    k, L0, c = 120.0, 0.35, 6.0
    spring = Spring("a", (*pa, 0.0), "b", (*pb, 0.0), stiffness=k, rest_length=L0, damping=c)
    swapped = Spring("b", (*pb, 0.0), "a", (*pa, 0.0), stiffness=k, rest_length=L0, damping=c)
    dtau = spring_delta_tau(sk, spring)
    dtau_swapped = spring_delta_tau(sk, swapped)
    pivot_b = np.array([d, 0.0])
    rng = np.random.default_rng(21)
    for _ in range(6):
        q, qd, qdd = rng.uniform(-1.5, 1.5, 2), rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        p_a = rot2(q[0]) @ pa
        p_b = pivot_b + rot2(q[1]) @ pb
        J_a = np.column_stack([perp(p_a), [0.0, 0.0]])
        J_b = np.column_stack([[0.0, 0.0], perp(p_b - pivot_b)])
        expected, L, Ldot = closed_form_spring_dtau(p_a, J_a, p_b, J_b, qd, k, L0, c)
        got = np.asarray(dtau(q, qd, qdd)).ravel()
        assert np.allclose(got, expected, **SPRING_TOL)
        assert np.allclose(np.asarray(dtau_swapped(q, qd, qdd)).ravel(), expected, **SPRING_TOL)
        assert np.all(np.abs(got) > 1e-3)


def test_spring_to_ground_anchor_with_rest_length_and_damping():
    m, l = 2.0, 0.7
    sk = Skeleton(pendulum(m, l))
    p, anchor = np.array([0.1, -0.5]), np.array([0.4, -0.9])
    k, L0, c = 60.0, 0.2, 4.0
    spring = Spring("link", (*p, 0.0), "ground", (*anchor, 0.0), stiffness=k, rest_length=L0, damping=c)
    reverse = Spring("ground", (*anchor, 0.0), "link", (*p, 0.0), stiffness=k, rest_length=L0, damping=c)
    dtau, dtau_rev = spring_delta_tau(sk, spring), spring_delta_tau(sk, reverse)
    for th, thd, thdd in [(0.3, 1.1, -2.0), (-0.9, -2.5, 0.7), (1.7, 0.4, 3.0)]:
        p_g = rot2(th) @ p
        expected, _, _ = closed_form_spring_dtau(p_g, perp(p_g)[:, None], anchor, np.zeros((2, 1)),
                                                 np.array([thd]), k, L0, c)
        assert float(dtau(th, thd, thdd)) == pytest.approx(expected[0], rel=1e-9, abs=1e-9)
        assert float(dtau_rev(th, thd, thdd)) == pytest.approx(expected[0], rel=1e-9, abs=1e-9)


def test_stretched_spring_pulls_points_together():
    # Both pendulums hang straight down, spring between the bobs (horizontal, length d).
    d, l = 0.8, 0.7
    sk = Skeleton(_two_pendulums(d, l))
    bob = (0.0, -l, 0.0)
    for L0, sign in [(0.3, +1.0), (1.2, -1.0)]:  # stretched, then compressed
        k = 50.0
        dtau = spring_delta_tau(sk, Spring("a", bob, "b", bob, stiffness=k, rest_length=L0))
        got = np.asarray(dtau([0.0, 0.0], [0.0, 0.0], [0.0, 0.0])).ravel()
        # +qa swings bob a towards +x (towards b), +qb swings bob b towards +x (away from a).
        # Stretched: the spring drives qa positive and qb negative, so holding the pendulums
        # still needs τ_a < 0, τ_b > 0 — magnitude k (d − L0) l.
        T = k * (d - L0)
        assert np.allclose(got, [-T * l, T * l], **SPRING_TOL)
        assert sign * got[0] < 0 and sign * got[1] > 0
    # Damping: bobs separating (qȧ < 0 moves a away from b) at rest length → resists separation.
    c = 5.0
    dtau = spring_delta_tau(sk, Spring("a", bob, "b", bob, stiffness=50.0, rest_length=d, damping=c))
    got = np.asarray(dtau([0.0, 0.0], [-1.0, 0.0], [0.0, 0.0])).ravel()
    Ldot = l * 1.0  # bob a moves at l·|qȧ| in −x, directly away from b
    assert np.allclose(got, [-c * Ldot * l, c * Ldot * l], **SPRING_TOL)
    # The spring's own generalized force (−Δτ) opposes the motion qȧ < 0.
    assert -got[0] > 0


def test_spring_on_spatial_chain_matches_potential_gradient_and_is_internal():
    # 3D: a spring from the pelvis to the shank.  Δτ = (k (L − L0) + c L̇) ∂L/∂q with L
    # from body_poses alone (no velocities, no Newton–Euler pass); an internal spring
    # must not change the wrench the ground supplies.
    sk = Skeleton(spatial_chain())
    pa, pb = (0.05, -0.02, 0.1), (0.02, -0.3, 0.03)
    k, L0, c = 300.0, 0.25, 12.0
    spring = Spring("pelvis", pa, "shank", pb, stiffness=k, rest_length=L0, damping=c)
    poses = sk.body_poses(sk.q)
    L = ca.norm_2(sk.point_position(poses, "shank", pb) - sk.point_position(poses, "pelvis", pa))
    gradL = ca.gradient(L, sk.q)
    Ldot = ca.dot(gradL, sk.qd)
    expected = (k * (L - L0) + c * Ldot) * gradL
    F0, M0 = ground_wrench_expr(sk)
    F1, M1 = ground_wrench_expr(sk, [spring])
    f = ca.Function("f", [sk.q, sk.qd, sk.qdd],
                    [inverse_dynamics_expr(sk, [spring]) - inverse_dynamics_expr(sk), expected,
                     F1 - F0, M1 - M0])
    rng = np.random.default_rng(22)
    for _ in range(4):
        q, qd, qdd = rng.uniform(-1, 1, sk.nq), rng.uniform(-2, 2, sk.nq), rng.uniform(-3, 3, sk.nq)
        got, exp, dF, dM = (np.asarray(x).ravel() for x in f(q, qd, qdd))
        assert np.allclose(got, exp, rtol=1e-10, atol=1e-10)
        assert np.linalg.norm(exp) > 1.0
        assert np.allclose(dF, 0.0, atol=1e-10) and np.allclose(dM, 0.0, atol=1e-10)
