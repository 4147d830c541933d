"""Ground clearance between the collocation points (ocp.convert.between):
which contact points are checked where, and at what bound.  Its rows'
derivatives are in tests/analytic/test_nlp_derivatives.py (the small
problem has them), the feet of a converted limp in motion.mot's frames in
tests/scenarios/test_paper_claims.py."""
from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from ocp.convert.between import CHECK_BAND_M
from ocp.convert.constraints.clearance import BETWEEN_TOLERANCE_M, BetweenClearance
from ocp.convert.transcription import BSplineCollocation

from ..analytic.test_nlp_derivatives import small_problem


def _between(tr):
    return next(c for c in tr.global_constraints if isinstance(c, BetweenClearance))


def test_the_check_points_are_the_spans_ends_and_middles():
    tr = small_problem("fixed", "tracking")
    chk = tr.check_points
    np.testing.assert_allclose(chk.s, np.linspace(0.0, 1.0, 2 * tr.basis.n_spans + 1))
    assert chk.s[0] == 0.0 and chk.s[-1] == 1.0            # the clip's first and last frames


def test_points_in_contact_or_near_the_floor_are_checked():
    tr = small_problem("fixed", "tracking")
    chk = tr.check_points
    names = [c.name for c in tr.model.contact_points]
    H = np.asarray(chk.height.map(chk.n)(ca.mtimes(chk.B, ca.DM(tr.capture_coefficients)).T))
    on = np.zeros_like(H, bool)
    for ph in tr.problem.contacts:
        on[names.index(ph.point)] |= (chk.s >= ph.start) & (chk.s <= ph.end)
    expected = on | (H < CHECK_BAND_M)
    assert (on & ~(H < CHECK_BAND_M)).any() or (~on & (H < CHECK_BAND_M)).any()   # both reasons count
    np.testing.assert_array_equal(chk.rows(tr), expected)
    c = _between(tr)
    assert c.size(tr) == int(expected.sum()) > 0
    lo, hi = c.bounds(tr)
    np.testing.assert_allclose(lo, -BETWEEN_TOLERANCE_M)
    assert np.all(np.isposinf(hi))
    # the rows are those heights, in the order of the labels
    x = tr.initial_guess()
    g = np.asarray(ca.Function("g", [], [c.rows(tr, tr.layout.split(ca.DM(x)))])()["o0"]).ravel()
    kept = np.flatnonzero(expected.T.ravel())
    np.testing.assert_allclose(g, H.T.ravel()[kept], atol=1e-12)
    j, k = divmod(int(kept[0]), chk.n_feet)
    assert c.row_label(tr, 0) == f"{names[k]}.y at s = {chk.s[j]:.3f}"


def test_the_bound_follows_the_ground_and_the_option():
    tr = small_problem("fixed", "tracking")
    opts = tr.problem.options
    raised = replace(opts, contact=replace(opts.contact, ground_height_m=0.05, clearance_m=0.01))
    c = BetweenClearance.from_options(raised)
    assert (c.ground_height_m, c.clearance_m) == (0.05, 0.01)
    off = replace(opts, contact=replace(opts.contact, ground_clearance=False))
    assert BetweenClearance.from_options(off) is None


def test_a_held_motion_has_no_rows_between_the_points():
    """Inverse mode holds the motion: its feet are data there, not solved for."""
    tr = small_problem("fixed", "tracking")
    held = BSplineCollocation(tr.problem, held_motion=True)
    assert not any(isinstance(c, BetweenClearance) for c in held.global_constraints)
