"""Sliding contacts: a phase whose point travels along the ground (a pivoting
or skating foot) holds only the point's height (ocp/motion/contacts.py).

Detection marks such phases, the footprint goal and rows then leave the
point's x and z free, the flag travels through contact files, problem.json
and stored motions, and a conversion keeps a captured skate instead of
fighting it."""
from __future__ import annotations

import json

import numpy as np
import pytest

from ocp.convert.constraints.footprints import Footprints
from ocp.convert.goals.footprint import FOOTPRINT_UNIT_M, Footprint
from ocp.convert.options import ContactOptions
from ocp.errors import ScenarioError
from ocp.motion.contact_file import read_contact_file
from ocp.motion.contacts import ContactDetection, contact_point_tracks, detect_contact_phases
from ocp.study.record import problem_info
from tests.analytic.test_nlp_derivatives import small_problem
from tests.unit.test_ground_fit import walk  # noqa: F401,F811  (the fixture: the built-in walk on default)

SKATE_M_S = 0.12     # below detection's 0.15 m/s: still "on the ground", yet travelling


def _travel(model, t, q, ph):
    """How far the phase's point gets along the ground from its footprint."""
    names, pos = contact_point_tracks(model, t, q)
    on = (t >= ph.t_start - 1e-12) & (t <= ph.t_end + 1e-12)
    d = pos[on, names.index(ph.point)][:, [0, 2]] - np.array(ph.footprint)[[0, 2]]
    return float(np.linalg.norm(d, axis=1).max())


def test_a_skating_walk_slides_and_the_walk_does_not(walk):
    model, t, q, names = walk
    still = detect_contact_phases(model, t, q)
    assert still and not any(p.slides for p in still)
    skate = q.copy()
    skate[:, names.index("pelvis_tx")] += SKATE_M_S * (t - t[0])     # the whole body drifts forward
    for slide_m in (0.03, 0.015):
        phases = detect_contact_phases(model, t, skate, ContactDetection(slide_m=slide_m))
        clear = [p for p in phases if abs(_travel(model, t, skate, p) - slide_m) > 0.003]
        assert len(clear) >= 4
        for p in clear:
            assert p.slides == (_travel(model, t, skate, p) > slide_m), p
    assert any(p.slides for p in clear) and not all(p.slides for p in clear)
    # the threshold is an option: 10 m holds every footprint
    held = detect_contact_phases(model, t, skate, ContactDetection(slide_m=10.0))
    assert not any(p.slides for p in held)
    assert ContactOptions(detection_slide_m=0.05).detection().slide_m == 0.05
    with pytest.raises(ValueError, match="detection_slide_m"):
        ContactOptions(detection_slide_m=0.0)


def test_the_goal_drops_the_horizontal_drift_of_a_sliding_point():
    """f(held) − f(sliding) at a random point is exactly the footprint
    goal's weight · Σ_points w · (dx² + dz²)/(1 cm)² of the toe while on
    the ground."""
    for footprints in ("penalty", "fixed"):
        held, slid = (small_problem(footprints, "tracking", toe_slides=s) for s in (False, True))
        rng = np.random.default_rng(5)
        x = held.initial_guess() + 0.05 * rng.standard_normal(held.layout.n)
        x[held.layout.slice("T")] = 1.1
        p = held.parameters()
        pts = np.asarray(held.nlp["report"](x=x, p=p)["points"])        # (3·nc_model, N)
        names = [c.name for c in held.model.contact_points]
        toe = names.index("toe")
        k = held.contact_points.index("toe")
        on = held.active[:, k]
        assert on.any() and not on.all() and np.array_equal(slid.sliding[:, k], on)
        d = pts[3 * toe:3 * toe + 3].T - held.footprint[:, k]
        weight = next(g.weight for g in held.goals if isinstance(g, Footprint))
        expected = weight * np.sum(held.w * on * (d[:, 0] ** 2 + d[:, 2] ** 2)) / FOOTPRINT_UNIT_M ** 2
        assert expected > 1e-3
        diff = float(held.objective_function(x, p)) - float(slid.objective_function(x, p))
        assert diff == pytest.approx(expected, rel=1e-9)


def test_a_sliding_points_footprint_rows_are_its_height():
    held, slid = (small_problem("fixed", "tracking", toe_slides=s) for s in (False, True))
    a, b = (next(c for c in tr.constraints if isinstance(c, Footprints)).active(tr) for tr in (held, slid))
    k = held.contact_points.index("toe")
    on_rows = held.active[:, k] & Footprints().held_points(held)
    assert on_rows.any()
    assert np.array_equal(b[3 * k + 1], a[3 * k + 1]) and a[3 * k + 1][on_rows].all()
    assert not b[3 * k][on_rows].any() and not b[3 * k + 2][on_rows].any()
    # the heel, which does not slide, keeps its rows; free footprints hold every point still
    np.testing.assert_array_equal(a[:3 * k], b[:3 * k]) if k else np.testing.assert_array_equal(a[3:], b[3:])
    free = small_problem("free", "paper", toe_slides=True)
    assert not free.sliding.any()
    # and problem.json says what was solved
    assert [c["slides"] for c in problem_info(free.problem)["contacts"]] == [False, False]
    assert [c["slides"] for c in problem_info(slid.problem)["contacts"]] == [False, True]


def test_the_flag_travels_through_contact_files(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("contact_phases:\n  - {point: toe_tip_r, t_start: 0.1, t_end: 0.5, slides: true}\n"
                 "  - {point: toe_tip_l, t_start: 0.1, t_end: 0.5}\n")
    spec = read_contact_file(f)
    assert [e.slides for e in spec.contact_phases] == [True, False]
    # the list alone, as saved from `ocp motion info --json`'s contact_phases (JSON is YAML)
    f.write_text('[{"point": "toe_tip_r", "t_start": 0.1, "t_end": 0.5, "slides": true}]\n')
    assert read_contact_file(f).contact_phases[0].slides is True
    f.write_text("contact_phases:\n  - {point: toe_tip_r, t_start: 0.1, t_end: 0.5, slides: maybe}\n")
    with pytest.raises(ScenarioError) as e:
        read_contact_file(f)
    assert "slides" in e.value.line() and "\n" not in e.value.line()


def test_a_conversion_keeps_a_captured_skate(tmp_path, walk):
    """The skating walk converted with its phases detected (sliding beyond
    1.5 cm): the sliding feet travel along the ground as captured instead of
    being pinned, on the ground, and the motion stays on the capture."""
    from ocp.cli.main import main
    from ocp.convert.solution import Solution
    from ocp.motion.sto import write_sto
    from ocp.motion.tables.coordinates import CoordinateTable

    model, t, q, names = walk
    skate = q.copy()
    skate[:, names.index("pelvis_tx")] += SKATE_M_S * (t - t[0])
    src = tmp_path / "skate.mot"
    write_sto(src, CoordinateTable(t, tuple(names), skate, source="skate"))
    opts = tmp_path / "options.yaml"
    opts.write_text("contact: {detection_slide_m: 0.015}\n")
    out = tmp_path / "out"
    assert main(["convert", "default", str(src), "--options", str(opts), "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["converged"] and m["tau_ext_rms"] < 0.1 and m["ground_penetration_max_m"] < 0.005
    assert m["tracking_rms_deg"] < 1.0     # measured 0.23°; held (slide_m 10 m): 1.9°
    sol = Solution.load(out / "solution")
    pnames, pos = contact_point_tracks(model, sol.s, sol.q)
    sliding = [c for c in json.loads((out / "problem.json").read_text())["contacts"] if c["slides"]]
    assert sliding
    for c in sliding:
        on = (sol.s >= c["start"]) & (sol.s <= c["end"])
        p = pos[on, pnames.index(c["point"])]
        travel = np.linalg.norm(p[:, [0, 2]] - p[len(p) // 2, [0, 2]], axis=1).max()
        assert travel > 0.018, c["point"]     # along the ground as captured (2.1–3.5 cm; held ≤ 1.2 cm)
        assert np.abs(p[:, 1] - c["footprint"][1]).max() < 0.005   # on the ground all along
