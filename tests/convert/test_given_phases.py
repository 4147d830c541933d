"""How contact phases are held, by where they come from: a built-in motion's
own by ``contact.footprints`` (fixed by default), a captured file's —
detected, or given in a ``--contacts`` file, footprints or not — by
``contact.detected_footprints`` (the footprint penalty by default)."""
from __future__ import annotations

from dataclasses import replace

import pytest

from ocp.convert.goals.footprint import CAPTURE_FOOTPRINT, MOTION_FOOTPRINT
from ocp.convert.goals.presets import goals_of
from ocp.convert.options import ContactOptions, ConversionOptions
from ocp.motion.contacts import detect_contact_phases
from ocp.motion.source import MotionSpec
from ocp.motion.sto import write_sto
from ocp.motion.tables.coordinates import CoordinateTable
from ocp.study.jobs import ConvertJob
from ocp.study.run import convert_problem
from tests.unit.test_ground_fit import walk  # noqa: F401,F811  (the fixture: the built-in walk on default)


@pytest.fixture
def files(tmp_path, walk):
    """The walk as a file, and a contact file of two of its detected phases:
    the first with its footprint moved 1 cm forward, the second without."""
    model, t, q, names = walk
    src = tmp_path / "walk.mot"
    write_sto(src, CoordinateTable(t, tuple(names), q, source="walk"))
    first, second = detect_contact_phases(model, t, q)[:2]
    moved = (first.footprint[0] + 0.01, first.footprint[1], first.footprint[2])
    given = tmp_path / "given.yaml"
    given.write_text(f"contact_phases:\n  - {{point: {first.point}, t_start: {first.t_start}, t_end: {first.t_end}, "
                     f"footprint: {list(moved)}}}\n  - {{point: {second.point}, t_start: {second.t_start}, "
                     f"t_end: {second.t_end}}}\n")
    return model, src, given, (first.point, second.point), moved


def _held(model, spec, options=ConversionOptions()):
    _, cap, problem = convert_problem(ConvertJob(model, spec, options=options))
    return cap, problem


def test_a_builtin_motions_phases_are_fixed(walk):
    model = walk[0]
    cap, problem = _held(model, MotionSpec("walk"))
    assert not cap.captured_phases and problem.options.contact.footprints == "fixed"
    assert problem.options.weights.footprint == MOTION_FOOTPRINT


def test_a_captures_footprints_weigh_less_unless_told(files):
    model, src = files[:2]
    _, problem = _held(model, MotionSpec(str(src)))
    assert problem.options.weights.footprint == CAPTURE_FOOTPRINT < MOTION_FOOTPRINT
    told = replace(ConversionOptions(), weights=replace(ConversionOptions().weights, footprint=4.0))
    _, problem = _held(model, MotionSpec(str(src)), told)
    assert problem.options.weights.footprint == 4.0
    assert [g.weight for g in goals_of(problem.options) if g.name == "footprint"] == [4.0]
    assert [g.weight for g in goals_of(ConversionOptions()) if g.name == "footprint"] == [MOTION_FOOTPRINT]


def test_a_files_phases_are_held_as_detected_ones(files):
    model, src, given, points, moved = files
    cap, problem = _held(model, MotionSpec(str(src)))
    assert cap.captured_phases and problem.options.contact.footprints == "penalty"
    cap, problem = _held(model, MotionSpec(str(src), contacts=str(given)))
    assert cap.captured_phases and problem.options.contact.footprints == "penalty"
    assert tuple(p.point for p in problem.contacts) == points
    assert problem.contacts[0].footprint == pytest.approx(moved)      # the file's own footprint is the target
    pinned = replace(ConversionOptions(), contact=ContactOptions(detected_footprints="fixed"))
    _, problem = _held(model, MotionSpec(str(src), contacts=str(given)), pinned)
    assert problem.options.contact.footprints == "fixed"


def test_a_contact_file_with_no_phases_gives_none(files, tmp_path):
    model, src = files[:2]
    empty = tmp_path / "none.yaml"
    empty.write_text("contact_phases: []\n")
    opts = replace(ConversionOptions(), contact=ContactOptions(airborne=True))
    cap, problem = _held(model, MotionSpec(str(src), contacts=str(empty)), opts)
    assert not cap.captured_phases and problem.contacts == ()


def test_a_footprint_far_from_its_point_gets_a_note(files, tmp_path):
    model, src, given, points, moved = files
    cap, _ = _held(model, MotionSpec(str(src), contacts=str(given)))
    assert not [n for n in cap.notes if "pulls it there" in n]           # 1 cm: as meant
    far = tmp_path / "far.yaml"
    far.write_text(given.read_text().replace(f"footprint: [{moved[0]}", f"footprint: [{moved[0] + 0.2}"))
    cap, _ = _held(model, MotionSpec(str(src), contacts=str(far)))
    (note,) = [n for n in cap.notes if "pulls it there" in n]
    assert f"contact_phases[0]: the footprint of '{points[0]}' is 0.21 m" in note and "\n" not in note
