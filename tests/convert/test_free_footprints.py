"""``contact.footprints: free``: each phase's footprint is a variable on the
ground — its x and z free, its height the ground's — and the foot stays on
it between the rows (the drift goal) and out of the floor (clearance)."""
from __future__ import annotations

import numpy as np

from ocp.convert.constraints.clearance import GroundClearance
from ocp.convert.constraints.footprints import Footprints
from ocp.convert.goals.footprint import FOOTPRINT_UNIT_M, Footprint

from ..analytic.test_nlp_derivatives import small_problem


def test_a_free_footprints_height_is_the_grounds_not_a_variable():
    tr = small_problem("free", "tracking")
    lo, hi = (tr.layout.split(b) for b in tr.bounds())
    fp = tr.captured_footprints
    assert fp.shape == (3, len(tr.problem.contacts)) == lo["fp"].shape
    np.testing.assert_array_equal(lo["fp"][1], fp[1])
    np.testing.assert_array_equal(hi["fp"][1], fp[1])
    assert np.all(np.isneginf(lo["fp"][[0, 2]])) and np.all(np.isposinf(hi["fp"][[0, 2]]))


def test_the_drift_is_measured_from_the_free_footprint():
    """Moving a phase's free footprint by d (x) while the motion stays adds
    the goal's weight · Σ w · ((x − fp − d)² − (x − fp)²) / (1 cm)² over the
    points of that phase, exactly."""
    tr = small_problem("free", "tracking")
    goal = next(g for g in tr.goals if isinstance(g, Footprint))
    rng = np.random.default_rng(3)
    x = tr.initial_guess() + 0.02 * rng.standard_normal(tr.layout.n)
    x[tr.layout.slice("T")] = 1.0
    p = tr.parameters()
    parts = tr.layout.split(x)
    phase, d = 1, 0.004
    moved = {**parts, "fp": parts["fp"].copy()}
    moved["fp"][0, phase] += d
    f0, f1 = (float(tr.objective_function(tr.layout.join(v), p)) for v in (parts, moved))
    pts = np.asarray(tr.nlp["report"](x=x, p=p)["points"])
    names = [c.name for c in tr.model.contact_points]
    point = tr.problem.contacts[phase].point
    k, row = tr.contact_points.index(point), 3 * names.index(point)
    on = tr.phase_of[:, k] == phase
    assert on.any()
    e = pts[row] - parts["fp"][0, phase]
    expected = goal.weight * np.sum(tr.w * on * ((e - d) ** 2 - e ** 2)) / FOOTPRINT_UNIT_M ** 2
    assert abs(expected) > 1e-3
    assert abs((f1 - f0) - expected) <= 1e-9 * abs(expected)


def test_a_point_in_contact_is_kept_out_of_the_floor_between_its_rows():
    tr = small_problem("free", "tracking")
    clear = next(c for c in tr.constraints if isinstance(c, GroundClearance)).active(tr)
    held = Footprints().held_points(tr)
    names = [c.name for c in tr.model.contact_points]
    for k, point in enumerate(tr.contact_points):
        on = tr.active[:, k]
        row = clear[names.index(point)]
        assert (on & ~held).any() and (on & held).any()
        assert row[~on].all() and row[on & ~held].all() and not row[on & held].any()
    # with fixed footprints a point in contact is held by its footprint alone, as before
    fixed = small_problem("fixed", "tracking")
    clear = next(c for c in fixed.constraints if isinstance(c, GroundClearance)).active(fixed)
    for k, point in enumerate(fixed.contact_points):
        assert not clear[names.index(point)][fixed.active[:, k]].any()
