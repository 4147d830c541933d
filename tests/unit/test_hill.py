"""Rigid-tendon Hill muscle with De Groote et al. (2016) curves."""
from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from ocp.model.types import GeometryPath, Muscle, PathPoint
from ocp.physics import hill
from ocp.physics.hill import (active_force_length, activation_from_force, fiber_state,
                              force_bounds, force_velocity, passive_force_length,
                              tendon_force, tendon_force_length)


def muscle(pennation=0.0, scale=1.0, **kw) -> Muscle:
    path = GeometryPath((PathPoint("o", "ground", (0, 0, 0)), PathPoint("i", "ground", (0, 0.3, 0))))
    return Muscle("m", "Thelen2003Muscle", max_isometric_force=kw.get("f0", 800.0),
                  optimal_fiber_length=0.1, tendon_slack_length=0.25,
                  pennation_angle_at_optimal=pennation, max_contraction_velocity=10.0,
                  path=path, max_force_scale=scale)


def num(x) -> float:
    return float(ca.DM(x))


def test_curves_at_published_points():
    # active force–length: peak 1 at optimal length, ~zero beyond the plateau
    assert num(active_force_length(1.0)) == pytest.approx(1.0, abs=1e-6)
    grid = np.linspace(0.4, 1.8, 1401)
    fl = np.array([num(active_force_length(x)) for x in grid])
    assert abs(grid[np.argmax(fl)] - 1.0) < 0.05 and fl.max() < 1.01
    assert fl[0] < 0.15 and fl[-1] < 0.15                      # 0.4 and 1.8 l_opt
    assert 0.5 < num(active_force_length(0.7)) < 0.7           # ascending limb
    assert 0.3 < num(active_force_length(1.4)) < 0.5           # descending limb
    # passive: OpenSim's offset form, zero at 0.2 l_opt, 1 at 1 + e0
    assert num(passive_force_length(1.0)) == pytest.approx(0.0182288, abs=1e-6)
    assert num(passive_force_length(1.6)) == pytest.approx(1.0, abs=1e-12)
    assert num(passive_force_length(0.2)) == pytest.approx(0.0, abs=1e-15)
    # force–velocity: isometric 1, zero at −v_max, eccentric plateau ≈ 1.8
    assert num(force_velocity(0.0)) == pytest.approx(1.0, abs=1e-9)
    assert abs(num(force_velocity(-1.0))) < 1e-3
    assert num(force_velocity(1.0)) == pytest.approx(1.794, abs=1e-3)
    fv = np.array([num(force_velocity(v)) for v in np.linspace(-1, 1, 201)])
    assert np.all(np.diff(fv) > 0)
    # tendon: c1·exp(kT(l − c2)) − c3 reaches 1 at l = c2 + ln(6.25)/kT
    assert num(tendon_force_length(0.995 + math.log(6.25) / 35.0)) == pytest.approx(1.0, abs=1e-12)
    assert num(tendon_force_length(1.0)) == pytest.approx(-0.01175, abs=1e-5)


def test_bounds_at_optimal_length_and_rest():
    m = muscle()
    l_mt = m.tendon_slack_length + m.optimal_fiber_length
    fmin, fmax = (num(x) for x in force_bounds(m, l_mt, 0.0))
    f_pe1 = num(passive_force_length(1.0))
    assert fmax == pytest.approx(m.max_isometric_force * (1.0 + f_pe1), rel=1e-6)
    assert fmin == pytest.approx(m.max_isometric_force * f_pe1, rel=1e-12)
    fmin5, fmax5 = (num(x) for x in force_bounds(m, l_mt, 0.0, scale=0.5))
    assert fmax5 - fmin5 == pytest.approx(0.5 * (fmax - fmin), rel=1e-12)   # active part halves
    assert fmin5 == fmin
    # the muscle's own max_force_scale is the default scale
    assert num(force_bounds(muscle(scale=0.5), l_mt, 0.0)[1]) == pytest.approx(fmax5, rel=1e-14)


def test_fmin_below_fmax_everywhere_and_inverse():
    rng = np.random.default_rng(7)
    for pennation in (0.0, 0.3):
        m = muscle(pennation)
        for _ in range(200):
            l_mt = m.tendon_slack_length + rng.uniform(-0.05, 0.2)
            v_mt = rng.uniform(-1.0, 1.0)
            fmin, fmax = (num(x) for x in force_bounds(m, l_mt, v_mt))
            assert fmin <= fmax
            a = rng.uniform(0, 1)
            f = num(tendon_force(m, l_mt, v_mt, a))
            assert fmin - 1e-9 <= f <= fmax + 1e-9
            if fmax - fmin > 1e-6:
                assert num(activation_from_force(m, l_mt, v_mt, f)) == pytest.approx(a, abs=1e-9)


def test_constant_thickness_pennation_and_velocity():
    m = muscle(pennation=0.25)
    l_mt, v_mt = 0.34, 0.3
    l_norm, v_norm, cos_a = (num(x) for x in fiber_state(m, l_mt, v_mt))
    l_m = l_norm * m.optimal_fiber_length
    sin_a = math.sqrt(1 - cos_a ** 2)
    assert l_m * sin_a == pytest.approx(m.optimal_fiber_length * math.sin(0.25), rel=1e-12)
    assert l_m * cos_a == pytest.approx(l_mt - m.tendon_slack_length, rel=1e-12)
    # v_M = cos α · v_MT (the fibre's width stays constant)
    assert v_norm * m.max_contraction_velocity * m.optimal_fiber_length == pytest.approx(
        cos_a * v_mt, rel=1e-12)
    # at the optimal fibre length the angle is the optimal one
    l_opt_mt = m.tendon_slack_length + m.optimal_fiber_length * math.cos(0.25)
    assert num(fiber_state(m, l_opt_mt, 0.0)[0]) == pytest.approx(1.0, abs=1e-12)
    assert num(fiber_state(m, l_opt_mt, 0.0)[2]) == pytest.approx(math.cos(0.25), abs=1e-12)


def test_short_path_keeps_fibre_positive_and_force_smooth():
    """l_MT below the tendon slack length: fibre length stays positive, the
    force and its Hessian stay finite and continuous (C² through the floor)."""
    m = muscle()
    l, v, a = ca.SX.sym("l"), ca.SX.sym("v"), ca.SX.sym("a")
    F = tendon_force(m, l, v, a)
    z = ca.vertcat(l, v, a)
    grad = ca.jacobian(F, z)
    H = ca.jacobian(grad, z)
    f = ca.Function("f", [l, v, a], [F, ca.vec(H), fiber_state(m, l, v)[0]])
    floor = hill.FIBER_FLOOR * m.optimal_fiber_length
    jumps = []
    for n in (1001, 4001):
        ls = np.linspace(m.tendon_slack_length - 0.05, m.tendon_slack_length + 3 * floor, n)
        Fs, Hs, lm = (np.asarray(x, float) for x in f.map(ls.size)(ls, 0.2, 0.7))
        assert np.all(lm > 0) and lm.min() == pytest.approx(floor / m.optimal_fiber_length)
        assert np.all(np.isfinite(Fs)) and np.all(np.isfinite(Hs))
        jumps.append(np.max(np.abs(np.diff(Hs, axis=1))))
    # the Hessian is continuous: its largest step shrinks with the sampling step
    assert jumps[1] < jumps[0] / 3
    # beyond 2·floor the projection is exact
    x = m.tendon_slack_length + 2.5 * floor
    assert num(fiber_state(m, x, 0.0)[0]) == pytest.approx(2.5 * floor / m.optimal_fiber_length,
                                                          rel=1e-14)


def test_damping_term_enters_the_passive_part_only():
    m = muscle()
    l_mt = m.tendon_slack_length + m.optimal_fiber_length
    v_norm = num(fiber_state(m, l_mt, 0.5)[1])
    fmin0 = num(force_bounds(m, l_mt, 0.5)[0])
    fmin1 = num(force_bounds(m, l_mt, 0.5, damping=0.01)[0])
    assert fmin1 - fmin0 == pytest.approx(m.max_isometric_force * 0.01 * v_norm, rel=1e-12)
    span0 = np.diff([num(x) for x in force_bounds(m, l_mt, 0.5)])
    span1 = np.diff([num(x) for x in force_bounds(m, l_mt, 0.5, damping=0.01)])
    assert span1 == pytest.approx(span0, rel=1e-14)


def test_scale_field_is_used_through_dataclass_replace():
    m = muscle()
    weak = dataclasses.replace(m, max_force_scale=0.2)
    l_mt = m.tendon_slack_length + m.optimal_fiber_length
    full = np.diff([num(x) for x in force_bounds(m, l_mt, 0.0)])[0]
    assert np.diff([num(x) for x in force_bounds(weak, l_mt, 0.0)])[0] == pytest.approx(0.2 * full)


def test_muscle_set_gives_each_muscle_its_own_values_exactly():
    # Muscles of different shapes, one inside the fibre floor (l_MT < l_Ts):
    # the vector form must be the scalar form, muscle by muscle, to the bit.
    muscles = [dataclasses.replace(muscle(pennation=p, scale=s, f0=f0), optimal_fiber_length=lo,
                                   tendon_slack_length=ls, max_contraction_velocity=vmax)
               for p, s, f0, lo, ls, vmax in [(0.0, 1.0, 800.0, 0.10, 0.25, 10.0),
                                              (0.3, 0.5, 1500.0, 0.05, 0.30, 8.0),
                                              (0.1, 0.2, 300.0, 0.20, 0.10, 12.0)]]
    l_mt = ca.DM([0.36, 0.302, 0.33])
    v_mt = ca.DM([-0.4, 0.2, 0.0])
    act = ca.DM([0.3, 0.9, 0.0])
    settings = hill.HillSettings(passive=False, active_width_scale=1.5)
    group = hill.MuscleSet.of(muscles)
    for kw in ({}, {"settings": settings}, {"damping": 0.01}):
        lo_v, hi_v = (np.array(ca.DM(b)).ravel() for b in force_bounds(group, l_mt, v_mt, **kw))
        f_v = np.array(ca.DM(tendon_force(group, l_mt, v_mt, act, **kw))).ravel()
        for i, m in enumerate(muscles):
            lo, hi = force_bounds(m, l_mt[i], v_mt[i], **kw)
            assert (lo_v[i], hi_v[i]) == (num(lo), num(hi))
            assert f_v[i] == num(tendon_force(m, l_mt[i], v_mt[i], act[i], **kw))
    assert hi_v[0] != hi_v[1] != hi_v[2]                      # three different muscles, not one
