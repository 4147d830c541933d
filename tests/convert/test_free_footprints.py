"""``contact.footprints: free``: each phase's footprint is a variable on the
ground — its x and z free, its height the ground's — and the foot stays on
it between the rows (the drift goal) and out of the floor (clearance)."""
from __future__ import annotations

import json

import casadi as ca
import numpy as np

from ocp.convert.constraints.clearance import GroundClearance
from ocp.convert.constraints.footprints import Footprints
from ocp.convert.goals.footprint import FOOTPRINT_UNIT_M, Footprint
from ocp.convert.report import build_solution
from ocp.convert.solution import Solution
from ocp.study.record import write_record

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
    points of that phase, and the same at the clip's end that the phase
    holds, weighed like one point (1 / N), exactly."""
    tr = small_problem("free", "tracking")
    goal = next(g for g in tr.goals if isinstance(g, Footprint))
    rng = np.random.default_rng(3)
    x = tr.initial_guess() + 0.02 * rng.standard_normal(tr.layout.n)
    x[tr.layout.slice("T")] = 1.0
    p = tr.parameters()
    parts = tr.layout.split(x)
    pts = np.asarray(tr.nlp["report"](x=x, p=p)["points"])
    names = [c.name for c in tr.model.contact_points]
    for phase, d in ((0, 0.004), (1, -0.003)):
        moved = {**parts, "fp": parts["fp"].copy()}
        moved["fp"][0, phase] += d
        f0, f1 = (float(tr.objective_function(tr.layout.join(v), p)) for v in (parts, moved))
        ph = tr.problem.contacts[phase]
        k, row = tr.contact_points.index(ph.point), 3 * names.index(ph.point)
        on = tr.phase_of[:, k] == phase
        assert on.any()
        e = pts[row] - parts["fp"][0, phase]
        expected = np.sum(tr.w * on * ((e - d) ** 2 - e ** 2))
        # the end the phase holds: heel at s = 0, toe at s = 1
        end = 0 if ph.start == 0.0 else -1
        assert (ph.start == 0.0) != (ph.end == 1.0)
        x_end = float(tr.physics.contact(parts["C"][end])[3 * k]) - parts["fp"][0, phase]
        expected += ((x_end - d) ** 2 - x_end ** 2) / tr.N
        expected *= goal.weight / FOOTPRINT_UNIT_M ** 2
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


def test_the_record_holds_the_footprints_as_solved(tmp_path):
    """problem.json and the saved solution say where the conversion put each
    free footprint, the captured one beside it (they were the captured ones
    alone: a limp's record showed footprints its feet never stood on)."""
    tr = small_problem("free", "tracking")
    x = tr.initial_guess()
    parts = tr.layout.split(x)
    parts["fp"][0] += np.linspace(0.01, 0.03, parts["fp"].shape[1])      # placed 1–3 cm ahead
    x = tr.layout.join(parts)
    sol = build_solution(tr, x, tr.parameters(), solver="ipopt", status="test", converged=False,
                         iterations=0, stats={})
    np.testing.assert_array_equal(np.array(sol.footprints), parts["fp"].T)
    write_record(tmp_path / "run", sol, tr.problem)
    contacts = json.loads((tmp_path / "run" / "problem.json").read_text())["contacts"]
    np.testing.assert_allclose([c["footprint"] for c in contacts], parts["fp"].T, rtol=0, atol=1e-15)
    np.testing.assert_allclose([c["footprint_captured"] for c in contacts], tr.captured_footprints.T,
                               rtol=0, atol=1e-15)
    assert Solution.load(tmp_path / "run" / "solution").footprints == sol.footprints
    # given footprints: the record keeps them, with nothing beside them
    fixed = small_problem("fixed", "tracking")
    sol = build_solution(fixed, fixed.initial_guess(), fixed.parameters(), solver="ipopt", status="test",
                         converged=False, iterations=0, stats={})
    assert sol.footprints == ()
    write_record(tmp_path / "fixed", sol, fixed.problem)
    contacts = json.loads((tmp_path / "fixed" / "problem.json").read_text())["contacts"]
    assert [c["footprint"] for c in contacts] == [list(c.footprint) for c in fixed.problem.contacts]
    assert not any("footprint_captured" in c for c in contacts)


def test_the_ends_are_held_to_free_footprints_only():
    """The end term exists where a phase holds an end and the footprints
    are free; fixed footprints (a few mm at the ends, for more iterations)
    and the penalty (a capture's estimated footprints) have none."""
    tr = small_problem("free", "tracking")
    C = tr.capture_coefficients
    drift = [tr.end_footprint_drift(ca.DM(C[end]), s) for end, s in ((0, 0.0), (-1, 1.0))]
    assert all(d is not None and d.numel() == 3 for d in drift)        # heel at s = 0, toe at s = 1
    for mode in ("fixed", "penalty"):
        tr = small_problem(mode, "tracking")
        assert tr.end_footprint_drift(ca.DM(tr.capture_coefficients[0]), 0.0) is None
