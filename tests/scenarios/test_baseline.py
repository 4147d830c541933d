"""The paper's two-pass protocol in a scenario (``motion.baseline: true``,
ocp/scenario/baseline.py): the raw motion converted once on the unchanged
body, every changed body converting that baseline.

On the muscle pendulum (cheap): one baseline for a whole sweep, named in
every run's manifest and problem, kept when its inputs are unchanged; a
single run keeps its own; the inverse mode refuses it.  On a real capture
(the CMU 10_01 soccer kick as captured, packaged with ocp): the right leg at
20 % kicks lower than the baseline in toe height and hip flexion, the 50 %
leg no higher — issue 13's "weakened bodies on the real kicks"."""
from __future__ import annotations

import json

import numpy as np

from ocp.cli.main import main
from ocp.motion.read import read_motion
from tests.scenarios.test_run_records import _inputs, _run, _snapshot

BASELINE = "motion:\n  file: hold.mot\n  baseline: true\n"


def _with_baseline(folder, sweep=True):
    path = _inputs(folder)
    text = path.read_text().replace("motion:\n  file: hold.mot\n", BASELINE)
    if not sweep:
        text = text.split("sweep:")[0] + "changes:\n  muscles: [{select: lifter, scale: 0.5}]\n"
    path.write_text(text)
    return path


def _hold(folder):
    """The held angle (degrees)."""
    m = read_motion(folder / "motion.mot")
    theta = m.data[:, m.labels.index("theta")]
    return theta if m.in_degrees else np.degrees(theta)


def test_a_sweep_converts_its_baseline_once_and_every_run_starts_from_it(tmp_path, capsys):
    path = _with_baseline(tmp_path)
    out = tmp_path / "results"
    rc, stdout, stderr = _run(capsys, "run", path, "--out", out, "--scheduler", "serial")
    assert rc == 0, stderr
    assert sorted(p.name for p in out.iterdir()) == ["baseline", "muscles=1", "muscles=2", "sweep.json"]
    base = out / "baseline"
    assert json.loads((base / "metrics.json").read_text())["converged"]
    assert stderr.count("the baseline:") == 1                     # converted once
    for run in ("muscles=1", "muscles=2"):
        man = json.loads((out / run / "manifest.json").read_text())
        assert man["baseline"] == "../baseline"
        problem = json.loads((out / run / "problem.json").read_text())
        assert problem["motion"].endswith("baseline/motion.mot")
        assert problem["model_source"].endswith("baseline/model.json")
    # The raw hold is impossible; the baseline is what the full-strength
    # muscle can do, so the full-strength run performs it as it is, and the
    # half-strength one cannot hold even that.
    b, full, half = _hold(base), _hold(out / "muscles=1"), _hold(out / "muscles=2")
    assert np.max(np.abs(full - b)) < 0.5           # refitted from its 100 Hz samples (0.23°)
    assert np.mean(half) < np.mean(b) - 1.0

    # Again with --force: the runs are redone, the baseline (same inputs) kept.
    before = _snapshot(base)
    rc, _, stderr = _run(capsys, "run", path, "--out", out, "--scheduler", "serial", "--force")
    assert rc == 0, stderr
    assert "has the same inputs: kept" in stderr and "the baseline:" not in stderr
    assert _snapshot(base) == before
    assert json.loads((out / "sweep.json").read_text())["not_in_this_sweep"] == []   # the baseline is ours
    assert "no longer in the sweep" not in stderr


def test_a_single_run_keeps_its_baseline_in_its_folder(tmp_path, capsys):
    path = _with_baseline(tmp_path, sweep=False)
    out = tmp_path / "run"
    rc, _, stderr = _run(capsys, "run", path, "--out", out, "--quiet")
    assert rc == 0, stderr
    assert (out / "baseline" / "metrics.json").is_file() and (out / "baseline" / "contacts.yaml").is_file()
    assert json.loads((out / "manifest.json").read_text())["baseline"] == "baseline"
    problem = json.loads((out / "problem.json").read_text())
    assert problem["motion"] == str(out / "baseline" / "motion.mot")      # where it is, not where it was made
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())


def test_the_baseline_is_the_unchanged_body_without_fatigue():
    """What the baseline drops of a scenario: the body changes, the series,
    the fatigue state inside the motion; what it keeps: the motion and the
    other options (so a sweep over a body change shares one baseline)."""
    from dataclasses import replace

    from ocp.body import MuscleScale
    from ocp.convert.options import ConversionOptions, TranscriptionOptions
    from ocp.physics.fatigue import MotionFatigueOptions
    from ocp.scenario import baseline as bl
    from ocp.scenario.schema import Changes, MotionBlock, Scenario
    s = Scenario("k", MotionBlock(builtin="soccer-kick-capture", baseline=True),
                 changes=Changes(muscles=(MuscleScale("right_leg", 0.5),)),
                 options=ConversionOptions(transcription=TranscriptionOptions(knot_spacing_s=0.1),
                                           fatigue=MotionFatigueOptions()))
    b = bl.baseline_scenario(s)
    assert b.changes == Changes() and b.options.fatigue is None and not b.motion.baseline
    assert b.options.transcription.knot_spacing_s == 0.1 and b.motion.builtin == "soccer-kick-capture"
    weaker = replace(s, changes=Changes(muscles=(MuscleScale("right_leg", 0.2),)))
    assert bl.key(weaker) == bl.key(s)                                  # shared by a body sweep
    finer = replace(s, options=replace(s.options, transcription=TranscriptionOptions(knot_spacing_s=0.05)))
    assert bl.key(finer) != bl.key(s)


def test_a_baseline_in_inverse_mode_is_a_one_line_error(tmp_path, capsys):
    path = _with_baseline(tmp_path, sweep=False)
    path.write_text(path.read_text() + "mode: inverse\n")
    rc, _, stderr = _run(capsys, "run", path, "--out", tmp_path / "r")
    assert rc == 2
    assert len(stderr.strip().splitlines()) == 1 and "motion.baseline" in stderr, stderr
    assert not (tmp_path / "r").exists()


SOCCER = """\
name: weak_soccer
motion:
  builtin: soccer-kick-capture
  baseline: true
outputs:
  effector: toe_tip_r
options:
  contact: {footprints: penalty}     # a capture's phases, as scenarios/paper/_soccer_kick.yaml holds them
sweep:
  changes.muscles:
    - [{select: right_leg, scale: 0.5}]
    - [{select: right_leg, scale: 0.2}]
"""


def _kick(folder):
    m = json.loads((folder / "metrics.json").read_text())
    mo = read_motion(folder / "motion.mot")
    hip = mo.data[:, mo.labels.index("hip_flexion_r")]
    hip = np.degrees(hip) if not mo.in_degrees else hip
    return m, m["task"]["effector_peak_height_m"], float(np.max(hip))


def test_weakened_right_legs_kick_a_real_capture_lower_than_its_baseline(tmp_path, capsys):
    """Measured (docs/real_captures.md, "The baseline protocol"): toe peak
    0.398 m (baseline) → 0.394 (50 %) → 0.256 (20 %), hip flexion peak
    49.0° → 49.1° → 41.2°.  The 50 % leg almost performs the baseline (it
    needs about half of the right leg's strength): its toe is 3 mm lower and
    its hip flexion the same to 0.1°, so it is held to "no higher"; the 20 %
    leg kicks clearly lower."""
    path = tmp_path / "weak.yaml"
    path.write_text(SOCCER)
    out = tmp_path / "out"
    rc, _, stderr = _run(capsys, "run", path, "--out", out, "--scheduler", "serial", "--quiet")
    assert rc == 0, stderr
    runs = {name: _kick(out / name) for name in ("baseline", "muscles=1", "muscles=2")}
    for m, _, _ in runs.values():
        assert m["converged"] and m["tau_ext_rms"] < 0.1 and m["balance_residual_rms"] < 0.1
        assert m["ground_penetration_max_m"] < 0.005
    (_, toe0, hip0), (_, toe50, hip50), (_, toe20, hip20) = runs.values()
    assert toe20 < toe50 - 0.05 and toe20 < toe0 - 0.05                # 5 cm at least
    assert hip20 < hip50 - 2.0 and hip20 < hip0 - 2.0
    assert toe50 < toe0 + 0.001 and hip50 < hip0 + 0.5                 # no higher (1 mm, 0.5°)
