"""Scenario files read into frozen trees: YAML 1.2 numbers, did-you-mean,
extends, ${OCP_DATA}, relative paths, options files, sweeps — and the
resolved scenario written with a run reads back to the same tree."""
from __future__ import annotations

import dataclasses

import pytest

from ocp.body.changes import MuscleScale
from ocp.body.presets import PRESETS
from ocp.config import dump_yaml, load_yaml
from ocp.convert.solve import INVERSE_OPTIONS
from ocp.errors import ScenarioError
from ocp.scenario.load import load_scenario
from ocp.scenario.schema import Scenario
from tests.conftest import PROJECT


def write(folder, name, text):
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def test_yaml_1_2_numbers_and_booleans(tmp_path):
    data = load_yaml(write(tmp_path, "n.yaml", "a: 1e-6\nb: 1.0e6\nc: 010\nd: yes\ne: 0x1f\n"
                                                "f: 1:30\ng: 2001-12-14\nh: .inf\ni: -2.5E+3\nj: off\n"))
    assert data == {"a": 1e-6, "b": 1.0e6, "c": 10, "d": "yes", "e": 31, "f": "1:30",
                    "g": "2001-12-14", "h": float("inf"), "i": -2500.0, "j": "off"}
    assert type(data["a"]) is float and type(data["c"]) is int


def test_the_readme_options_example_now_loads(tmp_path):
    path = write(tmp_path, "s.yaml", "motion: front-kick\noptions:\n  weights: {residual: 1.0e6}\n"
                                     "  solver: {tolerance: 1e-6}\n")
    s = load_scenario(path).points[0].scenario
    assert s.options.weights.residual == 1.0e6 and s.options.solver.tolerance == 1e-6


def test_a_minimal_scenario_and_its_defaults(tmp_path):
    loaded = load_scenario(write(tmp_path, "kick.yaml", "motion: front-kick\n"))
    (point,) = loaded.points
    s = point.scenario
    assert (s.name, s.model, s.mode, s.motion.builtin, point.label) == ("kick", "default", "convert",
                                                                       "front-kick", "")
    assert s.changes.body().empty and not s.series


def test_inverse_mode_takes_inverse_defaults(tmp_path):
    s = load_scenario(write(tmp_path, "inv.yaml", "mode: inverse\nmotion: walk\n"
                                                  "options: {solver: {tolerance: 1e-5}}\n")).points[0].scenario
    assert s.options.muscles == INVERSE_OPTIONS.muscles and s.options.solver.tolerance == 1e-5


def test_changes_preset_and_keys_that_replace_its_own(tmp_path):
    s = load_scenario(write(tmp_path, "s.yaml", """\
motion: walk
changes:
  preset: limp
  gravity: {magnitude: 1.62}
""")).points[0].scenario
    body = s.changes.body()
    assert body.muscles == PRESETS["limp"].muscles and body.gravity.magnitude == 1.62
    s = load_scenario(write(tmp_path, "t.yaml", """\
motion: walk
changes:
  preset: limp
  muscles: [{select: leg_r, scale: 0.5}]
""")).points[0].scenario
    assert s.changes.body().muscles == (MuscleScale("leg_r", 0.5),)


def test_paths_are_relative_to_the_file_that_names_them(tmp_path):
    write(tmp_path, "base/data/kick.mot", "x")
    write(tmp_path, "base/opts/fine.yaml", "transcription: {points_per_span: 3}\n")
    write(tmp_path, "base/base.yaml", "motion:\n  file: data/kick.mot\n  t0: 0.5\noptions_file: opts/fine.yaml\n")
    child = write(tmp_path, "runs/child.yaml", "extends: ../base/base.yaml\nmodel: ../models/my.json\n")
    loaded = load_scenario(child)
    s = loaded.points[0].scenario
    assert s.motion.file == str((tmp_path / "base/data/kick.mot").resolve())
    assert s.model == str((tmp_path / "models/my.json").resolve())
    assert s.options.transcription.points_per_span == 3
    assert s.name == "child" and s.motion.t0 == 0.5
    assert set(loaded.files) == {child.resolve(), (tmp_path / "base/base.yaml").resolve(),
                                 (tmp_path / "base/opts/fine.yaml").resolve()}


def test_extends_lays_the_file_over_its_base(tmp_path):
    write(tmp_path, "base.yaml", """\
description: base
motion: front-kick
changes:
  preset: skinny
options:
  solver: {tolerance: 1e-5, max_iterations: 100}
outputs: {effector: toe_tip_r}
""")
    child = write(tmp_path, "child.yaml", """\
extends: base.yaml
options:
  solver: {max_iterations: 50}
changes:
  preset: macho
""")
    s = load_scenario(child).points[0].scenario
    assert (s.name, s.description, s.changes.preset) == ("child", "base", "macho")
    assert (s.options.solver.tolerance, s.options.solver.max_iterations) == (1e-5, 50)
    assert s.outputs.effector == "toe_tip_r"


def test_an_error_in_the_base_names_the_base(tmp_path):
    write(tmp_path, "base.yaml", "motion: front-kick\nchanges:\n  muscles:\n    - {select: leg, scale: -1}\n")
    child = write(tmp_path, "child.yaml", "extends: base.yaml\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(child)
    line = exc.value.line()
    assert "changes.muscles[0].scale (line 4 of base.yaml)" in line and "positive" in line


def test_extends_cycles_and_missing_bases_are_one_line(tmp_path):
    write(tmp_path, "a.yaml", "extends: b.yaml\nmotion: walk\n")
    write(tmp_path, "b.yaml", "extends: a.yaml\n")
    with pytest.raises(ScenarioError, match=r"extends \(line 1\): extends a.yaml, which extends"):
        load_scenario(tmp_path / "a.yaml")
    with pytest.raises(ScenarioError, match=r"extends \(line 1\): no such scenario file"):
        load_scenario(write(tmp_path, "c.yaml", "extends: nope.yaml\nmotion: walk\n"))


def test_ocp_data_is_expanded(tmp_path, monkeypatch, shared_data):
    monkeypatch.setenv("OCP_DATA", str(shared_data))
    path = write(tmp_path, "walk.yaml", "motion:\n  file: ${OCP_DATA}/opensim-models/gait2392_walk/"
                                        "subject01_walk1_ik.mot\n")
    s = load_scenario(path).points[0].scenario
    assert s.motion.file == str(shared_data / "opensim-models/gait2392_walk/subject01_walk1_ik.mot")


def test_an_unset_ocp_data_is_one_line_at_its_key(tmp_path, monkeypatch):
    monkeypatch.delenv("OCP_DATA", raising=False)
    path = write(tmp_path, "walk.yaml", "model: default\nmotion:\n  file: ${OCP_DATA}/walk.mot\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert exc.value.line().startswith(f"{path}: motion.file (line 3): ${{OCP_DATA}} is used but")


def test_a_sweep_expands_into_every_combination(tmp_path):
    path = write(tmp_path, "sw.yaml", """\
motion: front-kick
changes: {preset: skinny}
sweep:
  changes.preset: [skinny, macho, more_macho]
  options.solver.hessian: [exact, gauss-newton]
""")
    loaded = load_scenario(path)
    labels = [p.label for p in loaded.points]
    assert labels == [f"preset={b},hessian={h}" for b in ("skinny", "macho", "more_macho")
                      for h in ("exact", "gauss-newton")]
    got = {(p.scenario.changes.preset, p.scenario.options.solver.hessian) for p in loaded.points}
    assert len(got) == 6
    assert all(p.scenario.name == "sw" for p in loaded.points)
    assert loaded.points[0].title == "sw/preset=skinny,hessian=exact"


def test_every_run_of_a_sweep_has_its_own_folder(tmp_path):
    """Values whose short labels meet (two files named k.mot, texts alike in
    their first 40 characters) are told apart by their place; the same value
    twice is refused (a new user's two runs went into one folder, the first
    lost)."""
    for sub in ("a", "b"):
        write(tmp_path, f"{sub}/k.mot", "")
    long = "x" * 45
    write(tmp_path, "k2.mot", "")
    path = write(tmp_path, "sw.yaml", f"""\
motion: {{file: a/k.mot}}
sweep:
  motion.file: [a/k.mot, b/k.mot, k2.mot]
  description: ["{long}1", "{long}2"]
""")
    labels = [p.label for p in load_scenario(path).points]
    assert len(set(labels)) == len(labels) == 6
    assert labels[:2] == [f"file=k.mot-1,description={'x' * 40}-1", f"file=k.mot-1,description={'x' * 40}-2"]
    assert labels[4].startswith("file=k2.mot,")
    # many long values: a folder name still (a new user's nine keys made one past 255 bytes)
    keys = "".join(f"  description{k}: [{'q' * 60}1, {'q' * 60}2]\n" for k in range(1)) + \
        "".join(f"  options.solver.tolerance: [1.0e-6, 2.0e-6]\n" for _ in range(1)) + \
        "  outputs.effector: [" + ", ".join(f"{'e' * 45}{k}" for k in range(2)) + "]\n" + \
        "  motion.t1: [1.5, 1.6]\n  changes.preset: [skinny, macho]\n"
    path = write(tmp_path, "long.yaml", "motion: front-kick\nsweep:\n" + keys.replace("description0", "description"))
    labels = [p.label for p in load_scenario(path).points]
    assert len(set(labels)) == len(labels) == 32 and max(len(x.encode()) for x in labels) <= 160
    # a place appended that meets another value's own label
    path = write(tmp_path, "meet.yaml", "motion: walk\nsweep:\n  description: [k-2, a/k, b/k]\n")
    labels = [p.label for p in load_scenario(path).points]
    assert labels == ["description=k-2-1", "description=k-2-2", "description=k-3"], labels
    path = write(tmp_path, "twice.yaml", "motion: walk\nsweep:\n  changes.preset: [limp, slope, limp]\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    assert exc.value.line().count("\n") == 0
    assert "sweep.changes.preset (line 3): lists 'limp' twice (values 1 and 3)" in exc.value.line()


def test_a_sweep_over_whole_motions_takes_the_short_forms(tmp_path):
    """``sweep: {motion: [front-kick, walk.mot]}`` as the top-level
    ``motion:`` takes them (a new user's was refused: "expected a mapping")."""
    write(tmp_path, "data/walk.mot", "")
    path = write(tmp_path, "sw.yaml", "sweep:\n  motion: [front-kick, data/walk.mot]\n")
    points = load_scenario(path).points
    assert [p.label for p in points] == ["motion=front-kick", "motion=walk.mot"]
    assert points[0].scenario.motion.builtin == "front-kick"
    assert points[1].scenario.motion.file == str(tmp_path / "data" / "walk.mot")


def test_a_bad_sweep_value_names_the_sweep_entry(tmp_path):
    path = write(tmp_path, "sw.yaml", "motion: walk\nsweep:\n  changes.preset: [limp, lame]\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    line = exc.value.line()
    assert "changes.preset (line 3, sweep.changes.preset[1])" in line and "'lame'" in line
    with pytest.raises(ScenarioError, match=r"sweep.name \(line 3\): 'name' cannot be swept"):
        load_scenario(write(tmp_path, "sx.yaml", "motion: walk\nsweep:\n  name: [a, b]\n"))
    with pytest.raises(ScenarioError, match=r"sweep.changes.preset \(line 3\): expected a non-empty list"):
        load_scenario(write(tmp_path, "sy.yaml", "motion: walk\nsweep:\n  changes.preset: limp\n"))


def test_the_written_scenario_reads_back_to_the_same_tree(tmp_path):
    path = write(tmp_path, "s.yaml", """\
motion: {builtin: walk, t0: 0.1}
changes:
  preset: slope
  springs: [{body: tibia_r, stiffness: 100, point: [0, -0.43, 0]}]
  fatigue: {model: giat, threshold: 0.4}
repetitions: 3
report: [1, 3]
options: {solver: {max_iterations: 100}}
""")
    s = load_scenario(path).points[0].scenario
    again = write(tmp_path, "again/scenario.yaml", dump_yaml(s))
    assert load_scenario(again).points[0].scenario == s
    assert isinstance(s, Scenario) and dataclasses.is_dataclass(s)


def test_fatigue_blocks_are_checked(tmp_path):
    with pytest.raises(ScenarioError, match=r"a.yaml: repetitions: must be given with changes.fatigue"):
        load_scenario(write(tmp_path, "a.yaml", "motion: front-kick\nchanges: {fatigue: {model: giat}}\n"))
    with pytest.raises(ScenarioError, match=r"report \(line 4\): must list repetitions between 1 and 5"):
        load_scenario(write(tmp_path, "b.yaml", "motion: front-kick\nchanges: {fatigue: {model: giat}}\n"
                                                "repetitions: 5\nreport: [1, 6]\n"))
    with pytest.raises(ScenarioError, match=r"changes.fatigue.threshold \(line 4\): must lie in"):
        load_scenario(write(tmp_path, "c.yaml", "motion: front-kick\nrepetitions: 2\nchanges:\n"
                                                "  fatigue: {threshold: 2}\n"))


SHIPPED = sorted((PROJECT / "scenarios" / "paper").glob("*.yaml"))


def test_the_paper_scenarios_are_all_there():
    names = {p.stem for p in SHIPPED}
    assert {"front_kick_fatigue", "side_kick_spring", "kick_skinny", "kick_macho", "kick_more_macho",
            "kick_child", "kick_giant", "gait_normal", "gait_limp", "gait_slope",
            "kick_ipopt_vs_bfgs"} <= names


def test_the_paper_scenarios_say_what_they_do():
    by = {p.stem: load_scenario(p) for p in SHIPPED}
    s = {k: v.points[0].scenario for k, v in by.items()}
    fat = s["front_kick_fatigue"]
    assert (fat.changes.fatigue.model, fat.repetitions, fat.report) == ("giat", 50, (1, 20, 50))
    assert fat.changes.fatigue.threshold == 0.5
    assert s["side_kick_spring"].changes.body().springs[0].body == "tibia_r"
    for body in ("skinny", "macho", "more_macho", "child", "giant"):
        assert s[f"kick_{body}"].changes.body() == PRESETS[body]
    # the body comparisons on the demanding captured kick, the child and the giant on the front kick
    for body in ("default", "skinny", "macho", "more_macho"):
        assert s[f"kick_{body}"].motion.builtin == "soccer-kick"
        assert s[f"kick_{body}"].options.contact.footprints == "penalty"
    for body in ("child", "giant"):
        assert s[f"kick_{body}"].motion.builtin == "front-kick"
    assert s["gait_limp"].changes.body() == PRESETS["limp"]
    slope = s["gait_slope"]
    assert slope.changes.body().gravity.slope_deg == 30.0 and slope.options.contact.footprints == "fixed"
    assert [p.scenario.options.solver.method for p in by["kick_ipopt_vs_bfgs"].points] == ["ipopt", "bfgs"]
    assert all(p.scenario.options.objective == "paper" for p in by["kick_ipopt_vs_bfgs"].points)


REAL = sorted((PROJECT / "scenarios" / "real").glob("*.yaml"))


def _validate(capsys, path):
    from ocp.cli.main import main
    rc = main(["validate", str(path)])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_ocp_validate_accepts_every_paper_scenario(capsys, path):
    rc, out, err = _validate(capsys, path)
    assert rc == 0 and err == "" and out.startswith(f"{path}: valid")


@pytest.mark.parametrize("path", REAL, ids=[p.stem for p in REAL])
def test_ocp_validate_accepts_every_real_scenario(capsys, monkeypatch, shared_data, path):
    monkeypatch.setenv("OCP_DATA", str(shared_data))
    rc, out, err = _validate(capsys, path)
    assert rc == 0 and err == "" and out.startswith(f"{path}: valid")


def test_the_real_scenarios_name_the_three_captures(monkeypatch, shared_data):
    monkeypatch.setenv("OCP_DATA", str(shared_data))
    sources = set()
    for path in REAL:
        m = load_scenario(path).points[0].scenario.motion
        sources.add(m.import_.source if m.import_ else m.file)
    assert sources == {str(shared_data / "bandai-namco-NC/dataset-1_kick_normal_001.bvh"),
                       str(shared_data / "cmu-soccer-kick/10_01.amc"),
                       str(shared_data / "opensim-models/gait2392_walk/subject01_walk1_ik.mot")}
    assert {p.stem for p in REAL} >= {p.stem for p in SHIPPED if not p.stem.startswith("_")} - {"kick_default", "side_kick"}
