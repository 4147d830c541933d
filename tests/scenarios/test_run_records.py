"""``ocp run`` end to end on a cheap problem (the muscle pendulum's
impossible hold, tests/convert/test_known_cases.py): a sweep into one
record folder per run, manifest.json, metrics.json with every documented
key, ``--resume`` keeping finished runs and refusing changed inputs,
``--force`` replacing ocp's own runs, and Ctrl-C leaving no half-written
result."""
from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.convert.solution import Solution
from ocp.model.native import save_model
from ocp.motion.sto import write_sto
from ocp.motion.tables.coordinates import CoordinateTable
from ocp.scenario.load import load_scenario
from tests.convert.test_known_cases import HOLD_DEG, muscle_pendulum

SCENARIO = """\
description: the muscle pendulum asked to hold {hold}°, at full and half strength
model: pendulum.json
motion:
  file: hold.mot
options:
  transcription: {{muscle_paths: geometric, n_spans: 12}}
sweep:
  changes.muscles:
    - [{{select: lifter, scale: 1.0}}]
    - [{{select: lifter, scale: 0.5}}]
"""
#: Every key issue 14 item 3 asks of metrics.json.
METRICS = ("converged", "solver", "status", "iterations", "solve_wall_s", "objective", "tau_ext_rms",
           "tau_ext_max", "balance_residual_rms", "tracking_rms_deg", "ground_penetration_max_m",
           "duration_s", "n_coordinates", "n_muscles", "n_collocation")
TASK = ("effector", "effector_peak_height_m", "effector_peak_speed_m_s", "effector_min_height_m",
        "torso_sway_deg", "stance_time_s", "step_length_m")
RECORD = ["log.txt", "manifest.json", "metrics.json", "model.json", "motion.mot", "options.yaml",
          "problem.json", "scenario.yaml", "solution"]


def _run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _inputs(folder):
    folder.mkdir(parents=True, exist_ok=True)
    save_model(muscle_pendulum(), folder / "pendulum.json")
    t = np.linspace(0.0, 3.0, 151)
    write_sto(folder / "hold.mot", CoordinateTable(time=t, labels=("theta",),
                                                   data=np.full((151, 1), np.radians(HOLD_DEG)),
                                                   in_degrees=False), in_degrees=True, rotational=["theta"])
    path = folder / "hold.yaml"
    path.write_text(SCENARIO.format(hold=HOLD_DEG), encoding="utf-8")
    return path


def _snapshot(folder):
    return {p.relative_to(folder): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    root = tmp_path_factory.mktemp("scenario")
    path = _inputs(root)
    out = root / "results"
    rc = main(["run", str(path), "--out", str(out), "--quiet"])
    return path, out, rc


def test_a_sweep_writes_one_record_per_run(swept):
    path, out, rc = swept
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["muscles=1", "muscles=2", "sweep.json"]
    sweep = json.loads((out / "sweep.json").read_text())
    assert sweep["runs"] == ["muscles=1", "muscles=2"] and sweep["scenario"] == str(path)
    for run in ("muscles=1", "muscles=2"):
        assert set(RECORD) <= {p.name for p in (out / run).iterdir()}
        Solution.load(out / run / "solution")        # reloadable
    scales = [json.loads((out / r / "problem.json").read_text())["muscle_force_scale"]
              for r in ("muscles=1", "muscles=2")]
    assert scales == [{}, {"lifter": 0.5}]


def test_the_resolved_scenario_is_written_beside_each_result(swept):
    path, out, _ = swept
    loaded = load_scenario(path)
    for point in loaded.points:
        again = load_scenario(out / point.label / "scenario.yaml").points[0].scenario
        assert again == point.scenario


def test_manifest_names_versions_inputs_command_machine_and_stages(swept):
    path, out, _ = swept
    man = json.loads((out / "muscles=2" / "manifest.json").read_text())
    assert set(man["versions"]) >= {"ocp", "casadi", "ipopt", "numpy"}
    assert all(man["versions"][k] for k in ("ocp", "casadi", "ipopt", "numpy"))
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    assert man["inputs"][str(path)] == digest
    mot = path.parent / "hold.mot"
    assert man["inputs"][str(mot)] == hashlib.sha256(mot.read_bytes()).hexdigest()
    assert str(path.parent / "pendulum.json") in man["inputs"]
    assert man["command"][:2] == ["ocp", "run"] or man["command"][0] == "ocp"
    assert man["machine"]["cpus"] >= 1 and man["machine"]["hostname"]
    assert man["started"] <= man["finished"] and man["status"] == "finished"
    st = man["stages_s"]
    assert st["run_s"] > 0 and st["solve_s"] > 0 and st["build_s"] > 0
    assert st["total_s"] >= st["run_s"] >= st["solve_s"]


def test_metrics_have_every_key_and_null_for_what_cannot_be_computed(swept):
    _, out, _ = swept
    for run in ("muscles=1", "muscles=2"):
        m = json.loads((out / run / "metrics.json").read_text())
        for key in METRICS:
            assert key in m, key
        assert m["ground_penetration_max_m"] is None         # the pendulum has no feet
        assert set(m["task"]) == set(TASK)
        assert all(m["task"][k] is None for k in TASK)        # no foot points, no torso, no gait
        assert (m["n_coordinates"], m["n_muscles"]) == (1, 1)
    strong, weak = (json.loads((out / r / "metrics.json").read_text()) for r in ("muscles=1", "muscles=2"))
    # At half strength the hold is further out of reach: the motion strays further from it.
    assert weak["tracking_rms_deg"] > strong["tracking_rms_deg"] + 1.0


def test_resume_keeps_finished_runs(swept, capsys):
    path, out, _ = swept
    before = _snapshot(out)
    rc, stdout, _ = _run(capsys, "run", path, "--out", out, "--resume", "--quiet")
    assert rc == 0
    assert [json.loads(line)["status"] for line in stdout.splitlines()] == ["skipped", "skipped"]
    assert _snapshot(out) == before


def test_a_second_run_into_a_finished_folder_is_refused(swept, capsys):
    path, out, _ = swept
    before = _snapshot(out)
    rc, _, stderr = _run(capsys, "run", path, "--out", out)
    assert rc == 2 and stderr.count("\n") == 1 and "already holds a finished run" in stderr
    assert _snapshot(out) == before


def test_resume_after_a_comment_or_a_longer_sweep(swept, tmp_path, capsys):
    """The scenario file is compared by its settings, not its bytes: a
    comment keeps every run, and a value added to the sweep runs that one
    alone (a new user's extended sweep was refused)."""
    path, out, _ = swept
    copy = tmp_path / "copy"
    shutil.copytree(path.parent, copy, ignore=shutil.ignore_patterns("results"))
    shutil.copytree(out, copy / "results")
    scen = copy / "hold.yaml"
    scen.write_text(scen.read_text() + "# a note to myself\n")
    before = _snapshot(copy / "results")
    rc, stdout, stderr = _run(capsys, "run", scen, "--out", copy / "results", "--resume", "--quiet")
    assert rc == 0, stderr
    assert [json.loads(line)["status"] for line in stdout.splitlines()] == ["skipped", "skipped"]
    scen.write_text(scen.read_text().replace("    - [{select: lifter, scale: 0.5}]\n",
                                             "    - [{select: lifter, scale: 0.5}]\n"
                                             "    - [{select: lifter, scale: 0.75}]\n"))
    rc, stdout, stderr = _run(capsys, "run", scen, "--out", copy / "results", "--resume", "--quiet")
    assert rc == 0, stderr
    assert [json.loads(line)["status"] for line in stdout.splitlines()] == ["skipped", "skipped", "finished"]
    after = _snapshot(copy / "results")
    assert all(after[k] == v for k, v in before.items() if k.parts[0] in ("muscles=1", "muscles=2"))
    assert (copy / "results" / "muscles=3" / "metrics.json").is_file()
    # the value taken out again: its run is kept, and said to be no part of the sweep
    scen.write_text(scen.read_text().replace("    - [{select: lifter, scale: 0.75}]\n", ""))
    rc, stdout, stderr = _run(capsys, "run", scen, "--out", copy / "results", "--resume")
    assert rc == 0, stderr
    assert "kept 1 run folder(s) of values no longer in the sweep, not among its runs: muscles=3" in stderr
    sweep = json.loads((copy / "results" / "sweep.json").read_text())
    assert sweep["runs"] == ["muscles=1", "muscles=2"] and sweep["not_in_this_sweep"] == ["muscles=3"]
    assert _snapshot(copy / "results" / "muscles=3") == {k.relative_to("muscles=3"): v for k, v in
                                                        after.items() if k.parts[0] == "muscles=3"}


def test_resume_with_changed_inputs_is_refused(swept, tmp_path, capsys):
    path, out, _ = swept
    copy = tmp_path / "copy"
    shutil.copytree(path.parent, copy, ignore=shutil.ignore_patterns("results"))
    shutil.copytree(out, copy / "results")
    scen = copy / "hold.yaml"
    before = _snapshot(copy / "results")
    # The same files under other paths (the project moved or cloned): the runs are kept.
    rc, stdout, stderr = _run(capsys, "run", scen, "--out", copy / "results", "--resume", "--quiet")
    assert rc == 0, stderr
    assert [json.loads(line)["status"] for line in stdout.splitlines()] == ["skipped", "skipped"]
    # another description: words for people, the same runs
    scen.write_text(scen.read_text().replace("description: the", "description: now the"))
    rc, stdout, stderr = _run(capsys, "run", scen, "--out", copy / "results", "--resume", "--quiet")
    assert rc == 0, stderr
    assert [json.loads(line)["status"] for line in stdout.splitlines()] == ["skipped", "skipped"]
    # another setting: refused
    scen.write_text(scen.read_text().replace("n_spans: 12", "n_spans: 13"))
    rc, _, stderr = _run(capsys, "run", scen, "--out", copy / "results", "--resume")
    assert rc == 2 and "--resume refused" in stderr, stderr     # the copy's own scenario changed
    rc, _, stderr = _run(capsys, "run", path, "--out", copy / "results", "--resume")
    assert rc == 0          # the original file is unchanged: its runs are kept
    (path.parent / "hold.mot").touch()
    text = (path.parent / "hold.mot").read_text()
    try:
        (path.parent / "hold.mot").write_text(text.replace("endheader", "endheader\n", 1))
        rc, _, stderr = _run(capsys, "run", path, "--out", copy / "results", "--resume")
        assert rc == 2 and stderr.count("\n") == 1
        assert "--resume refused" in stderr and "hold.mot changed" in stderr, stderr
    finally:
        (path.parent / "hold.mot").write_text(text)
    # the runs are untouched; sweep.json names the scenario file last run
    after = _snapshot(copy / "results")
    assert after.pop(Path("sweep.json"))[0] == before.pop(Path("sweep.json"))[0]
    assert after == before


def test_force_replaces_ocps_own_run_and_ctrl_c_leaves_no_result(tmp_path, capsys, monkeypatch):
    path = _inputs(tmp_path)
    text = path.read_text()
    path.write_text(text[:text.index("sweep:")])           # one run, no sweep
    out = tmp_path / "one"
    import ocp.scenario.execute as execute

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(execute, "run_in", interrupted)
    rc, _, stderr = _run(capsys, "run", path, "--out", out)
    assert rc == 130 and not out.exists()                   # nothing half-written in its place
    assert "--resume" in stderr
    monkeypatch.undo()
    rc, stdout, _ = _run(capsys, "run", path, "--out", out, "--resume", "--quiet")
    assert rc == 0 and json.loads(stdout)["status"] == "finished"
    assert set(RECORD) <= {p.name for p in out.iterdir()}
    first = json.loads((out / "manifest.json").read_text())
    rc, stdout, _ = _run(capsys, "run", path, "--out", out, "--force", "--quiet")
    assert rc == 0 and json.loads(stdout)["status"] == "finished"
    again = json.loads((out / "manifest.json").read_text())
    assert again["started"] >= first["finished"]
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def tired_pendulum(tmp_path):
    """A three-repetition Giat series of the muscle pendulum's swing, as a scenario file."""
    save_model(muscle_pendulum(), tmp_path / "pendulum.json")
    t = np.linspace(0.0, 1.0, 51)
    write_sto(tmp_path / "swing.mot", CoordinateTable(time=t, labels=("theta",),
                                                      data=(np.radians(30.0) * np.sin(np.pi * t))[:, None],
                                                      in_degrees=False), in_degrees=True, rotational=["theta"])
    path = tmp_path / "tired.yaml"
    path.write_text("model: pendulum.json\nmotion: {file: swing.mot}\n"
                    "options: {transcription: {muscle_paths: geometric, n_spans: 8}}\n"
                    "changes:\n  fatigue: {model: giat, threshold: 0.3}\nrepetitions: 3\nreport: [1, 3]\n")
    return path


def test_a_fatigue_series_through_ocp_run(tmp_path, capsys, monkeypatch):
    """changes.fatigue + repetitions run as a repetition series (ocp.study.series);
    metrics.json lists every repetition, with the whole metrics of the kept ones."""
    path = tired_pendulum(tmp_path)
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, "run", path, "--out", out)
    assert rc == 0, stderr
    assert [line.split("] ")[1].split(":")[0] for line in stderr.splitlines() if "repetition" in line] == \
        ["repetition 1/3", "repetition 2/3", "repetition 3/3"]
    assert sorted(p.name for p in out.iterdir()) == ["log.txt", "manifest.json", "metrics.json",
                                                     "scenario.yaml", "series"]
    assert sorted(p.name for p in (out / "series").iterdir() if p.is_dir()) == ["rep-001", "rep-003"]
    m = json.loads((out / "metrics.json").read_text())
    reps = m["repetitions"]
    assert [r["index"] for r in reps] == [1, 2, 3] and m["converged"] is True
    for r in (reps[0], reps[2]):
        assert all(k in r for k in METRICS) and set(r["task"]) == set(TASK)
    assert reps[1]["task"] is None            # not kept: series.json's entry only
    assert 0.0 < reps[2]["min_force_scale"] <= reps[0]["min_force_scale"] <= 1.0
    # `ocp render` on the run's folder renders its series (a new user was told
    # "not a saved solution"); its unfinished staging folder is refused.
    import ocp.render.pipeline as pipeline
    seen = []
    monkeypatch.setattr(pipeline, "render_series", lambda folder, out, *a: seen.append((folder, out)) or [])
    assert main(["render", str(out)]) == 0
    assert seen == [(out / "series", out / "series" / "figures")]
    staging = tmp_path / ".out.partial"
    staging.mkdir()
    rc, _, stderr = _run(capsys, "render", staging)
    assert rc == 2 and "unfinished run's staging folder" in stderr


def test_a_sweep_on_a_local_dask_cluster_of_two_workers_matches_the_serial_runs(swept, tmp_path, capsys):
    path, out, _ = swept
    serial = tmp_path / "serial"
    rc, _, _ = _run(capsys, "run", path, "--out", serial, "--scheduler", "serial", "--quiet")
    assert rc == 0
    dask = tmp_path / "dask"
    rc, stdout, stderr = _run(capsys, "run", path, "--out", dask, "--scheduler", "local", "--workers", "2")
    assert rc == 0, stderr
    assert "2 runs on a local Dask cluster" in stderr
    assert [json.loads(line)["status"] for line in stdout.splitlines()] == ["finished", "finished"]
    for run in ("muscles=1", "muscles=2"):
        a, b = (json.loads((d / run / "metrics.json").read_text()) for d in (serial, dask))
        assert set(RECORD) <= {p.name for p in (dask / run).iterdir()}
        # the same problem solved in another process: the same answer
        assert a["converged"] and b["converged"]
        assert b["tracking_rms_deg"] == pytest.approx(a["tracking_rms_deg"], rel=1e-6, abs=1e-9)


def test_an_unreachable_scheduler_is_one_line_and_leaves_nothing(swept, tmp_path, capsys):
    path, _, _ = swept
    out = tmp_path / "nowhere"
    rc, _, stderr = _run(capsys, "run", path, "--out", out, "--scheduler", "tcp://127.0.0.1:9", "--quiet")
    assert rc == 2 and stderr.count("\n") == 1 and "cannot reach the Dask scheduler" in stderr, stderr
    assert not out.exists()


def test_an_inverse_scenario_checks_the_captured_motion(tmp_path, capsys):
    path = _inputs(tmp_path)
    path.write_text("mode: inverse\nmodel: pendulum.json\nmotion: {file: hold.mot}\n"
                    "options: {transcription: {muscle_paths: geometric}}\n")
    out = tmp_path / "inverse"
    rc, stdout, stderr = _run(capsys, "run", path, "--out", out, "--quiet")
    assert rc == 0, stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["mode"] == "inverse" and set(m["reserve_rms"]) == {"theta"}
    assert m["tracking_rms_deg"] < 1e-9            # the kinematics were held
    assert m["reserve_rms"]["theta"] > 0.1         # the 65° hold is out of the muscle's reach
    # lowpass_hz filters the coordinates first (ocp inverse --lowpass): a hold stays a hold
    path.write_text(path.read_text() + "lowpass_hz: 6\n")
    rc, _, stderr = _run(capsys, "run", path, "--out", tmp_path / "filtered", "--quiet")
    assert rc == 0, stderr
    notes = json.loads((tmp_path / "filtered" / "problem.json").read_text())["notes"]
    assert any(n.startswith("coordinates low-pass filtered at 6 Hz") for n in notes), notes
    filtered = json.loads((tmp_path / "filtered" / "metrics.json").read_text())
    assert filtered["reserve_rms"]["theta"] == pytest.approx(m["reserve_rms"]["theta"], rel=1e-3)


def test_a_run_draws_the_figures_its_scenario_asks_for(tmp_path, capsys):
    path = _inputs(tmp_path)
    text = path.read_text().split("sweep:")[0] + "outputs:\n  figures: plots\n"
    path.write_text(text)
    out = tmp_path / "one"
    rc, _, err = _run(capsys, "run", path, "--out", out, "--quiet")
    assert rc == 0, err
    figures = sorted(p.name for p in (out / "figures").iterdir())
    assert {"residuals.png", "activations.png", "joint_angles.png"} <= set(figures), figures
    assert json.loads((out / "manifest.json").read_text())["stages_s"]["figures_s"] > 0
    # --no-figures overrides the scenario
    rc, _, err = _run(capsys, "run", path, "--out", tmp_path / "two", "--quiet", "--no-figures")
    assert rc == 0, err
    assert not (tmp_path / "two" / "figures").exists()


def test_an_interrupted_series_is_kept_until_resumed_or_forced(tmp_path, capsys, monkeypatch):
    """Re-running the command of an interrupted series without --resume
    must not throw its repetitions away: it is refused, --resume continues
    it, and only --force would start again."""
    import ocp.study.series as series
    path = tired_pendulum(tmp_path)
    out = tmp_path / "out"
    save = series._save_checkpoint

    def stop_after_two(folder, done, *args):
        save(folder, done, *args)
        if done == 2:
            raise KeyboardInterrupt
    monkeypatch.setattr(series, "_save_checkpoint", stop_after_two)
    rc, _, stderr = _run(capsys, "run", path, "--out", out)
    assert rc == 130 and not out.exists()
    monkeypatch.undo()
    partial = tmp_path / ".out.partial"
    before = _snapshot(partial)
    rc, _, stderr = _run(capsys, "run", path, "--out", out)
    assert rc == 2 and stderr.count("\n") == 1, stderr
    assert "holds an interrupted series (2 finished repetitions) in .out.partial; pass --resume" in stderr
    assert _snapshot(partial) == before
    rc, _, stderr = _run(capsys, "run", path, "--out", out, "--resume")
    assert rc == 0, stderr
    assert "resumed: repetitions 1–2 kept from the checkpoint" in stderr
    m = json.loads((out / "metrics.json").read_text())
    assert [r["index"] for r in m["repetitions"]] == [1, 2, 3]
