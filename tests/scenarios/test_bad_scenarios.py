"""Every mistake in a scenario is one line on stderr naming the file, the key
and its line, exit status 2, and no result folder — through ``ocp run``
and ``ocp validate`` alike."""
from __future__ import annotations

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.motion.sto import write_sto
from ocp.motion.tables.coordinates import CoordinateTable
from tests.conftest import shared_file


def _run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _mot(path, labels):
    t = np.linspace(0.0, 1.0, 11)
    write_sto(path, CoordinateTable(time=t, labels=tuple(labels), data=np.zeros((11, len(labels)))))
    return path


CASES = [
    ("malformed", "motion: {builtin: walk\nmodel: default\n", ["malformed YAML", "line 2, column 6"]),
    ("tabs", "motion:\n\tbuiltin: walk\n", ["line 2", "tab character", "spaces"]),
    ("a-list", "- motion: walk\n- model: default\n", ["line 1", "expected a mapping", "got a list"]),
    ("nothing", "", ["empty", "expected a mapping"]),
    ("only-a-comment", "# nothing here\n", ["empty"]),
    ("a-number", "42\n", ["line 1", "expected a mapping"]),
    ("unknown-key", "motion: walk\nchanegs:\n  preset: limp\n",
     ["chanegs (line 2)", "unknown key", "did you mean 'changes'"]),
    ("unknown-loader-key", "motion: walk\nswep:\n  model: [default]\n",
     ["swep (line 2)", "did you mean 'sweep'", "extends", "options_file"]),
    ("unknown-nested-key", "motion: walk\noptions:\n  solver:\n    tolerence: 1e-6\n",
     ["options.solver.tolerence (line 4)", "did you mean 'tolerance'"]),
    ("bad-choice", "motion: walk\noptions:\n  solver: {hessian: exakt}\n",
     ["options.solver.hessian (line 3)", "did you mean 'exact'"]),
    ("settings-at-odds", "motion: walk\noptions:\n  objective: paper\n  solver:\n    hessian: gauss-newton\n",
     ["options.solver.hessian (line 5)", "needs objective: tracking"]),
    ("wrong-type", "motion: walk\noptions:\n  transcription:\n    n_spans: many\n",
     ["options.transcription.n_spans (line 4)", "expected an integer"]),
    ("scale-not-positive", "motion: walk\nchanges:\n  muscles:\n    - {select: leg, scale: 0.5}\n"
                           "    - {select: leg_r, scale: 1}\n    - {select: limp, scale: 0}\n",
     ["changes.muscles[2].scale (line 6)", "must be a positive number, got 0"]),
    ("no-such-muscle", "motion: walk\nchanges:\n  muscles:\n    - {select: wing_r, scale: 0.5}\n",
     ["changes.muscles[0].select (line 4)", "wing_r"]),
    ("no-such-body", "motion: walk\nchanges:\n  masses:\n    - {body: tail, mass: 2}\n",
     ["changes.masses[0].body (line 4)", "no body 'tail'"]),
    ("gravity-as-a-list", "motion: walk\nchanges:\n  gravity: [0, 9.81, 0]\n",
     ["changes.gravity (line 3)", "expected a mapping with the keys magnitude, slope_deg, vector, got [0, 9.81, 0]"]),
    # Beyond any body the physics is for (a new user's 1e300 kg mass "converged" with overflows).
    ("huge-mass", "motion: walk\nchanges:\n  masses:\n    - {body: torso, mass: 1e300}\n",
     ["changes.masses[0].mass (line 4)", "must be at most 1000 kg, got 1e+300"]),
    ("huge-gravity", "motion: walk\nchanges:\n  gravity: {vector: [0, 1e5, 0]}\n",
     ["changes.gravity.vector (line 3)", "at most 100 m/s² in size"]),
    ("huge-size", "motion: walk\nchanges:\n  size: {uniform: 1e308}\n",
     ["changes.size.uniform (line 3)", "at most 10 ×"]),
    ("huge-spring", "motion: walk\nchanges:\n  springs:\n    - {body: toes_r, stiffness: 1e300}\n",
     ["changes.springs[0].stiffness (line 4)", "at most 1e+07 N/m"]),
    ("masses-in-all", "motion: walk\nchanges:\n  masses:\n    - {body: torso, mass: 600}\n"
                      "    - {body: pelvis, mass: 600}\n", ["changes.masses (line 3)", "at most 1000 kg in all, got 1200"]),
    ("size-in-all", "motion: walk\nchanges:\n  size: {uniform: 10, segments: [{body: tibia_r, length: 10}]}\n",
     ["changes.size (line 3)", "segments[0].length × uniform must lie within 0.1–10 ×, got 100"]),
    ("huge-muscle-scale", "motion: walk\nchanges:\n  muscles: [{select: leg, scale: 1e9}]\n",
     ["changes.muscles[0].scale (line 3)", "at most 10 ×"]),
    ("deep-nesting", "description: " + "[" * 3000 + "]" * 3000 + "\n", ["nested deeper than a scenario can be"]),
    ("complex-key", "motion: walk\n? [a, b]\n: 1\n", ["line 2", "a key must be a name, got a list"]),
    ("recursive-anchor", "motion: &a [*a]\n", ["alias contains itself"]),
    ("name-too-long", "name: " + "a" * 300 + "\nmotion: walk\n", ["name (line 1)", "at most 200 bytes"]),
    ("too-many-repetitions", "motion: front-kick\nchanges: {fatigue: {model: giat}}\nrepetitions: 100000\n",
     ["repetitions (line 3)", "must be between 1 and 10000, got 100000"]),
    ("bad-preset", "motion: walk\nchanges: {preset: macko}\n",
     ["changes.preset (line 2)", "did you mean 'macho'"]),
    ("no-motion", "model: default\n", ["missing required key(s): motion"]),
    ("two-motions", "motion: {builtin: walk, file: x.mot}\n",
     ["motion (line 1)", "exactly one of builtin, file or import"]),
    ("unknown-builtin", "motion: {builtin: back-flip}\n",
     ["motion.builtin (line 1)", "unknown built-in motion 'back-flip'"]),
    ("missing-motion-file", "model: default\nmotion:\n  file: nope.mot\n",
     ["motion.file (line 3)", "no such motion file", "nope.mot"]),
    ("missing-model-file", "model: bodies/mine.json\nmotion: walk\n",
     ["model (line 1)", "no such model file"]),
    ("unknown-model-name", "model: gait2354\nmotion: walk\n",
     ["model (line 1)", "no model named 'gait2354'"]),
    ("missing-options-file", "motion: walk\noptions_file: opts/none.yaml\n",
     ["options_file (line 2)", "no such options file"]),
    ("missing-contacts", "motion: {builtin: walk, contacts: c.yaml}\n",
     ["motion.contacts (line 1)", "no such file"]),
    ("effector", "motion: walk\noutputs: {effector: nose}\n",
     ["outputs.effector (line 2)", "no contact point or marker 'nose'"]),
    ("window", "motion: {builtin: walk, t0: 1.0, t1: 0.5}\n", ["motion.t1 (line 1)", "must be later than t0"]),
    ("report-without-fatigue", "motion: walk\nreport: [1]\n", ["report (line 2)", "needs changes.fatigue"]),
    ("in-motion-fatigue-selector", "motion: walk\noptions:\n  fatigue:\n    muscles: [wing_r]\n",
     ["options.fatigue.muscles (line 4)", "'wing_r' matches no muscle"]),
    ("series-and-in-motion-fatigue", "motion: walk\nrepetitions: 2\nchanges:\n  fatigue: {threshold: 0.5}\n"
                                     "options:\n  fatigue: {threshold: 0.5}\n",
     ["options.fatigue (line 6)", "leave one of them out"]),
    ("lowpass-in-convert", "motion: walk\nlowpass_hz: 6\n", ["lowpass_hz belong to mode: inverse"]),
    ("lowpass-not-positive", "motion: walk\nmode: inverse\nlowpass_hz: 0\n",
     ["lowpass_hz (line 3): must be a cut-off frequency > 0 Hz, got 0"]),
    ("baseline-in-inverse", "motion: {builtin: walk, baseline: true}\nmode: inverse\n",
     ["motion.baseline (line 1): is for mode: convert"]),
]


@pytest.mark.parametrize("text, names", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
@pytest.mark.parametrize("command", ["run", "validate"])
def test_bad_scenarios_are_one_line_exit_2_and_write_nothing(tmp_path, capsys, command, text, names):
    path = tmp_path / "scenario.yaml"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    argv = [command, path] + (["--out", out] if command == "run" else [])
    rc, stdout, stderr = _run(capsys, *argv)
    assert rc == 2 and stdout == "", stderr
    assert stderr.count("\n") == 1 and stderr.startswith(f"ocp: error: {path}: "), stderr
    for name in names:
        assert name in stderr, (name, stderr)
    assert not out.exists()


def _refused(tmp_path, capsys, command, path) -> str:
    """``ocp run`` (into tmp_path/out) or ``ocp validate`` on ``path``: exit 2,
    one line on stderr, nothing on stdout, no result folder; the line."""
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, command, path, *(["--out", out] if command == "run" else []))
    assert rc == 2 and stdout == "" and stderr.count("\n") == 1, stderr
    assert not out.exists()
    return stderr


@pytest.mark.parametrize("command", ["run", "validate"])
def test_an_amc_import_without_its_skeleton(tmp_path, capsys, command):
    """Refused by validate as by run, at the scenario's key (not a CLI flag)."""
    (tmp_path / "k.amc").write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\n")
    path = tmp_path / "s.yaml"
    path.write_text("model: default\nmotion:\n  import:\n    source: k.amc\n")
    stderr = _refused(tmp_path, capsys, command, path)
    assert stderr == (f"ocp: error: {path}: motion.import (line 3): an .amc source needs its "
                      "skeleton: add 'skeleton: FILE.asf'\n"), stderr


@pytest.mark.parametrize("command", ["run", "validate"])
@pytest.mark.parametrize("source, extra, expect", [
    ("k.bvh", "    mapping: bandia_bvh\n", "motion.import.mapping (line 5): bandia_bvh: unknown mapping 'bandia_bvh'"),
    ("k.mot", "", "motion.import.source (line 4): is model coordinates, which need no import"),
    ("k.bvh", "  t0: 1\n", "motion.import.source (line 4): "),       # an empty .bvh: read, refused
])
def test_what_run_would_refuse_of_an_import_validate_refuses(tmp_path, capsys, command, source, extra, expect):
    """An unknown mapping and a .mot to import passed validate and failed run."""
    (tmp_path / source).write_text("")
    path = tmp_path / "s.yaml"
    path.write_text(f"model: default\nmotion:\n  import:\n    source: {source}\n{extra}")
    stderr = _refused(tmp_path, capsys, command, path)
    assert expect in stderr, stderr


def test_an_import_window_past_the_clip_is_refused_by_validate(tmp_path, capsys):
    """validate reads the capture and its window as run does (it said "valid"
    to 5–50 s of a 6.5 s clip)."""
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_walk_normal_001.bvh")
    path = tmp_path / "s.yaml"
    path.write_text(f"motion:\n  import: {{source: {bvh}}}\n  t0: 5\n  t1: 50\n")
    rc, _, stderr = _run(capsys, "validate", path)
    assert rc == 2 and stderr.count("\n") == 1
    assert "motion.import.source (line 2)" in stderr and "reaches past the clip (0–6.46666 s)" in stderr


@pytest.mark.parametrize("command", ["run", "validate"])
def test_an_empty_contacts_file_is_refused_by_validate_as_by_run(tmp_path, capsys, command):
    (tmp_path / "c0.yaml").write_text("[]\n")
    path = tmp_path / "s.yaml"
    path.write_text("motion: {builtin: front-kick, contacts: c0.yaml}\n")
    stderr = _refused(tmp_path, capsys, command, path)
    assert "motion.contacts (line 1)" in stderr and "gives no contact phase" in stderr


def test_a_skeleton_that_is_not_one_is_named_at_its_key(tmp_path, capsys):
    (tmp_path / "k.amc").write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\n")
    (tmp_path / "s.asf").write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\n")
    path = tmp_path / "s.yaml"
    path.write_text("motion:\n  import: {source: k.amc, skeleton: s.asf}\n")
    rc, _, stderr = _run(capsys, "validate", path)
    assert rc == 2 and stderr.count("\n") == 1 and "motion.import.skeleton (line 2)" in stderr, stderr


def test_a_model_path_that_is_a_motion(tmp_path, capsys):
    _mot(tmp_path / "walk.mot", ["hip_flexion_r"])
    path = tmp_path / "s.yaml"
    path.write_text("model: walk.mot\nmotion: walk\n")
    rc, _, stderr = _run(capsys, "run", path, "--out", tmp_path / "out")
    assert rc == 2 and stderr.count("\n") == 1
    assert f"{path}: model (line 1): {tmp_path / 'walk.mot'} is not a body model (a motion)" in stderr
    assert not (tmp_path / "out").exists()


def test_a_motion_with_the_wrong_coordinates(tmp_path, capsys):
    _mot(tmp_path / "arm.mot", ["shoulder_elv", "elbow_flexion"])
    path = tmp_path / "s.yaml"
    path.write_text("model: default\nmotion:\n  file: arm.mot\n")
    rc, _, stderr = _run(capsys, "run", path, "--out", tmp_path / "out")
    assert rc == 2 and stderr.count("\n") == 1
    assert stderr.startswith(f"ocp: error: {path}: motion.file (line 3): {tmp_path / 'arm.mot'}")
    assert "shoulder_elv" in stderr or "coordinate" in stderr
    assert not (tmp_path / "out").exists()


def test_an_unwritable_output_folder(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text("motion: front-kick\n")
    blocker = tmp_path / "results.txt"
    blocker.write_text("a user's file\n")
    rc, _, stderr = _run(capsys, "run", path, "--out", blocker / "kick")
    assert rc == 2 and stderr.count("\n") == 1
    assert "is a file, not a folder" in stderr and str(blocker) in stderr
    assert blocker.read_text() == "a user's file\n"


@pytest.mark.parametrize("held,expect", [
    ("notes.txt", "not an ocp run"),
    ("series.json", "holds a repetition series (series.json), which `ocp run` does not replace")])
def test_a_folder_that_is_not_an_ocp_run_is_never_written_into(tmp_path, capsys, held, expect):
    """A user's folder, or another kind of ocp result (named in the refusal)."""
    path = tmp_path / "s.yaml"
    path.write_text("motion: front-kick\n")
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / held).write_text("keep\n")
    for extra in ([], ["--force"], ["--resume"]):
        rc, _, stderr = _run(capsys, "run", path, "--out", folder, *extra)
        assert rc == 2 and stderr.count("\n") == 1 and expect in stderr, stderr
    assert sorted(p.name for p in folder.iterdir()) == [held]
    assert (folder / held).read_text() == "keep\n"


def test_a_missing_scenario_file(tmp_path, capsys):
    rc, _, stderr = _run(capsys, "validate", tmp_path / "nope.yaml")
    assert rc == 2 and stderr.count("\n") == 1 and "nope.yaml" in stderr and "not found" in stderr


def test_a_fatigue_series_without_the_series_module_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    import ocp.scenario.execute as execute
    monkeypatch.setattr(execute, "series_module", lambda: None)
    path = tmp_path / "s.yaml"
    path.write_text("motion: front-kick\nchanges:\n  fatigue: {model: giat}\nrepetitions: 3\n")
    rc, _, stderr = _run(capsys, "run", path, "--out", tmp_path / "out")
    assert rc == 2 and stderr.count("\n") == 1 and "changes.fatigue (line 3)" in stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("motion", ["builtin: walk", "file: walk.mot"])
def test_a_mistake_in_the_contacts_file_is_named_at_motion_contacts(tmp_path, capsys, motion):
    from ocp.model import load_model
    model = load_model("default")
    _mot(tmp_path / "walk.mot", model.independent_coordinates)
    (tmp_path / "c.yaml").write_text("contact_phases:\n  - {point: toe_tip_r, t_start: 0, t_end: 0.5, "
                                     "slides: yes}\n")
    path = tmp_path / "s.yaml"
    path.write_text(f"model: default\nmotion:\n  {motion}\n  contacts: c.yaml\n")
    rc, _, stderr = _run(capsys, "validate", path)
    assert rc == 2 and stderr.count("\n") == 1, stderr
    assert stderr.startswith(f"ocp: error: {path}: motion.contacts (line 4): {tmp_path / 'c.yaml'}"), stderr
    assert "contact_phases[0].slides (line 2): expected true or false, got 'yes'" in stderr
