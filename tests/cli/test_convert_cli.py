"""``ocp convert`` and ``ocp inverse``: the result folder, refusing to
overwrite, one-line errors (exit 2) for bad options, motions and columns, and
exit 3 for a solve that does not converge."""
from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.convert.solution import Solution
from ocp.motion.sto import read_sto, write_sto
from ocp.motion.tables.coordinates import CoordinateTable
from tests.conftest import PROJECT


def _run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _snapshot(folder):
    return {p.relative_to(folder): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _nothing_written(folder):
    # The folder may have been created, but nothing may be in it.
    return not folder.exists() or not any(folder.iterdir())


@pytest.fixture(scope="module")
def kick_run(tmp_path_factory):
    """One real ``python -m ocp convert`` in a subprocess."""
    out = tmp_path_factory.mktemp("cli") / "kick"
    proc = subprocess.run([sys.executable, "-m", "ocp", "convert", "default", "front-kick", "--out", str(out)],
                          cwd=PROJECT, capture_output=True, text=True, timeout=600)
    return out, proc


def test_convert_writes_a_result_folder(kick_run):
    out, proc = kick_run
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    summary = json.loads(proc.stdout)  # one JSON line
    assert summary["converged"] is True and summary["out"] == str(out)
    assert sorted(p.name for p in out.iterdir()) == [
        ".ocp-run.json", "activations.sto", "balance.sto", "ground_reactions.mot", "ground_reactions.xml",
        "metrics.json", "model.json", "motion.mot", "muscle_forces.sto", "options.yaml",
        "problem.json", "solution", "solver.log", "tau_ext.sto"]
    assert sorted(p.name for p in (out / "solution").iterdir()) == ["solution.json", "solution.npz"]
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["converged"] is True
    assert metrics["constraint_violation"] < 1e-4        # IPOPT's feasibility tolerance
    assert (metrics["n_coordinates"], metrics["n_muscles"]) == (23, 92)
    problem = json.loads((out / "problem.json").read_text())
    assert problem["motion"] == "front-kick" and problem["contacts"]
    # each phase in the capture's seconds too (the front kick: 0 … 1.8 s, the left foot throughout)
    left = [c for c in problem["contacts"] if c["point"].endswith("_l")]
    assert left and all(c["t_start_s"] == pytest.approx(0.0) and c["t_end_s"] == pytest.approx(1.8)
                        for c in left), left


def test_motion_mot_has_degrees_and_metres(kick_run):
    out, _ = kick_run
    sol = Solution.load(out / "solution")
    table = read_sto(out / "motion.mot")
    assert table.in_degrees and table.labels == sol.coordinates
    q = sol.trajectory().q(table.time)
    rot = np.array(sol.rotational)
    assert not rot.all()  # pelvis translations are metres
    np.testing.assert_allclose(table.data[:, rot], np.degrees(q[:, rot]), atol=1e-9)
    np.testing.assert_allclose(table.data[:, ~rot], q[:, ~rot], atol=1e-12)


def test_existing_run_is_refused_and_left_untouched(kick_run, capsys):
    out, proc = kick_run
    assert proc.returncode == 0
    before = _snapshot(out)
    rc, stdout, stderr = _run(capsys, "convert", "default", "front-kick", "--out", out)
    assert rc == 2 and stdout == ""
    assert stderr.count("\n") == 1 and stderr.startswith("ocp: error: ")
    assert str(out) in stderr and "--overwrite" in stderr
    assert _snapshot(out) == before


@pytest.mark.parametrize("text, names", [
    ("solver: {max_iterations: 3\n", ["line 2"]),                               # malformed YAML
    ("solver:\n  hesian: exact\n", ["solver.hesian", "line 2", "hessian"]),      # unknown key
    ("solver: {hesian: exact}\n", ["solver.hesian", "line 1"]),
    ("transcription:\n  n_spans: many\n", ["transcription.n_spans", "line 2"]),  # wrong type
    ("solver:\n  hessian: exakt\n", ["solver.hessian", "line 2", "limited-memory"]),
    ("- just\n- a list\n", ["mapping"]),
    ("solver: {max_iterations: -3}\n", ["solver.max_iterations (line 1)", "is -3; expected 1 … 100000"]),    # IPOPT would refuse
    ("solver: {tolerance: 0}\n", ["solver.tolerance (line 1)", "is 0; expected 1e-14 … 1"]),
    ("solver: {linear_solver: ma99}\n", ["solver.linear_solver", "mumps"]),
    ("solver: {time_cap_s: .inf}\n", ["solver.time_cap_s (line 1)", "must be a finite number"]),
    ("contact: {friction: .inf}\n", ["contact.friction (line 1)", "must be a finite number"]),
    ("weights: {residual: .inf}\n", ["weights", "finite"]),
    ("transcription: {duration_bounds: [1.0, .inf]}\n", ["transcription.duration_bounds (line 1)", "must be a finite"]),
    ("objective: paper\nsolver: {hessian: gauss-newton}\n", ["gauss-newton", "objective: tracking"]),
    # a check across two settings names the key it is about, at its own line
    ("weights: {residual: 1.0e6}\nsolver:\n  max_iterations: 100\n  hessian: gauss-newton\nobjective: paper\n",
     ["solver.hessian (line 4): 'gauss-newton' needs objective: tracking"]),
    ("objective: tracking\nsolver:\n  method: bfgs\n", ["solver.method (line 3): 'bfgs'", "set objective: paper"]),
], ids=["malformed", "unknown-key", "unknown-key-flow", "wrong-type", "bad-choice", "not-a-mapping",
        "iterations", "tolerance", "linear-solver", "infinite-cap", "infinite-friction", "infinite-weight",
        "infinite-duration", "gauss-newton-paper", "gauss-newton-paper-lines", "bfgs-tracking-lines"])
def test_bad_options_are_one_line_and_write_nothing(tmp_path, capsys, text, names):
    opts = tmp_path / "run.yaml"
    opts.write_text(text)
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, "convert", "default", "front-kick", "--out", out, "--options", opts)
    assert rc == 2 and stdout == ""
    assert stderr.count("\n") == 1 and stderr.startswith(f"ocp: error: {opts}: ")
    for name in names:
        assert name in stderr, (name, stderr)
    assert not out.exists()


def test_missing_options_file(tmp_path, capsys):
    rc, _, stderr = _run(capsys, "convert", "default", "front-kick", "--out", tmp_path / "out",
                         "--options", tmp_path / "nope.yaml")
    assert rc == 2 and stderr.count("\n") == 1 and "nope.yaml" in stderr and "not found" in stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("motion", ["back-flip", "missing.mot"])
def test_unknown_motion_is_one_line(tmp_path, capsys, motion):
    out = tmp_path / "out"
    arg = motion if motion == "back-flip" else tmp_path / motion
    rc, stdout, stderr = _run(capsys, "convert", "default", arg, "--out", out)
    assert rc == 2 and stdout == ""
    assert stderr.count("\n") == 1 and str(arg) in stderr
    assert "front-kick" in stderr  # names the built-in motions
    assert _nothing_written(out)


def test_inverse_names_the_missing_columns(tmp_path, capsys):
    from ocp.model import load_model
    coords = list(load_model("default").independent_coordinates)
    kept = [c for c in coords if c not in ("knee_angle_r", "ankle_angle_l")]
    t = np.linspace(0.0, 0.5, 11)
    path = tmp_path / "partial.mot"
    write_sto(path, CoordinateTable(time=t, labels=tuple(kept), data=np.zeros((11, len(kept)))))
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, "inverse", "default", path, "--out", out)
    assert rc == 2 and stdout == ""
    assert stderr.count("\n") == 1 and str(path) in stderr
    assert "missing columns" in stderr and "knee_angle_r" in stderr and "ankle_angle_l" in stderr
    assert _nothing_written(out)


def test_inverse_of_a_missing_file(tmp_path, capsys):
    rc, _, stderr = _run(capsys, "inverse", "default", tmp_path / "none.mot", "--out", tmp_path / "out")
    assert rc == 2 and stderr.count("\n") == 1 and "none.mot" in stderr


def test_solve_that_does_not_converge_exits_3_and_keeps_the_iterate(tmp_path, capsys):
    opts = tmp_path / "one.yaml"
    opts.write_text("solver:\n  max_iterations: 1\n")
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, "convert", "default", "front-kick", "--out", out, "--options", opts)
    assert rc == 3 and stdout == ""
    assert stderr.count("\n") == 1 and "did not converge" in stderr and str(out) in stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["converged"] is False and metrics["status"] == "Maximum_Iterations_Exceeded"
    assert metrics["iterations"] == 1
    # what the line says is left is what metrics.json says: the largest row violation of
    # IPOPT's last point (2 digits), else the largest τ_ext of the reported point (3 digits)
    row = re.search(r"largest violation ([0-9.e+-]+) \(scaled\)", stderr)
    tau = re.search(r"largest τ_ext ([0-9.e+-]+) N·m", stderr)
    assert row or tau, stderr
    if row:
        assert float(row.group(1)) == pytest.approx(metrics["constraint_violation"], rel=0.05)
    else:
        assert float(tau.group(1)) == pytest.approx(metrics["tau_ext_max"], rel=5e-3)
    assert Solution.load(out / "solution").converged is False
    assert (out / "motion.mot").is_file()


def test_inverse_of_a_built_in_motion_uses_its_contact_phases(tmp_path, capsys):
    """The built-in walk checked with its own contact phases: the ground
    carries the body (the vertical root residual is a small fraction of body
    weight, not all of it) and the legs need almost no reserves — the walk
    was made close to feasible."""
    out = tmp_path / "walk"
    rc, stdout, stderr = _run(capsys, "inverse", "default", "walk", "--points", "56", "--out", out)
    assert rc == 0, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["converged"] and metrics["mode"] == "inverse" and metrics["n_collocation"] == 56
    # No state links the points: each point's least squares, no NLP solver.
    assert metrics["solver"] == "least-squares" and metrics["iterations"] == 0
    reserve = metrics["reserve_rms"]
    weight = 75.0 * 9.80665
    assert reserve["pelvis_ty"] < 0.01 * weight
    for side in "rl":
        for joint in ("hip_flexion", "hip_adduction", "knee_angle", "ankle_angle"):
            assert reserve[f"{joint}_{side}"] < 0.5, (joint, side, reserve[f"{joint}_{side}"])
    problem = json.loads((out / "problem.json").read_text())
    assert len(problem["contacts"]) > 0


def test_inverse_refuses_contacts_and_external_loads_together(tmp_path, capsys):
    loads = tmp_path / "grf.xml"
    loads.write_text("<OpenSimDocument/>")
    rc, stdout, stderr = _run(capsys, "inverse", "default", "walk", "--external-loads", loads,
                              "--out", tmp_path / "out")
    assert rc == 2 and stderr.count("\n") == 1
    assert "cannot be used together" in stderr and str(loads) in stderr


# ------------------------------------------------------------ contact phases given in a file
@pytest.fixture(scope="module")
def walk_file(tmp_path_factory):
    """The built-in walk as a coordinate file, and its contact phases in the
    format of ``ocp motion info --json`` (times in s), footprints left out."""
    from ocp.model import load_model
    from ocp.motion.builtin import make_motion
    folder = tmp_path_factory.mktemp("walkfile")
    mo = make_motion("walk", load_model("default"))
    path = folder / "walk.mot"
    write_sto(path, CoordinateTable(time=mo.times, labels=mo.coordinates, data=mo.q))
    T = float(mo.times[-1])
    phases = [{"point": c.point, "t_start": c.start * T, "t_end": c.end * T} for c in mo.contacts]
    contacts = folder / "phases.json"
    contacts.write_text(json.dumps({"contact_phases": phases}))
    return path, contacts, mo


def test_inverse_with_contact_phases_from_a_file(walk_file, tmp_path, capsys):
    path, contacts, mo = walk_file
    weight = 75.16 * 9.80665
    out = tmp_path / "with"
    rc, _, stderr = _run(capsys, "inverse", "default", path, "--contacts", contacts, "--points", 40, "--out", out)
    assert rc == 0, stderr
    metrics = json.loads((out / "metrics.json").read_text())
    problem = json.loads((out / "problem.json").read_text())
    assert len(problem["contacts"]) == len(mo.contacts)
    # The footprints taken at mid-phase are the walk's own (it keeps to them within 2 mm).
    own = {(c.point, round(c.start, 6)): c.footprint for c in mo.contacts}
    for c in problem["contacts"]:
        np.testing.assert_allclose(c["footprint"], own[(c["point"], round(c["start"], 6))], atol=0.003)
    assert metrics["reserve_rms"]["pelvis_ty"] < 0.01 * weight
    # Without the phases the root carries the body's weight.
    out2 = tmp_path / "without"
    rc, _, stderr = _run(capsys, "inverse", "default", path, "--points", 40, "--out", out2)
    assert rc == 0, stderr
    assert "ocp: note: no ground contact given (--external-loads or --contacts)" in stderr
    assert json.loads((out2 / "metrics.json").read_text())["reserve_rms"]["pelvis_ty"] > 0.5 * weight


@pytest.mark.parametrize("entry, expected", [
    ({"point": "heel_of_the_hand", "t_start": 0.0, "t_end": 0.5}, "contact_phases[0].point"),
    ({"point": "heel_medial_r", "t_start": 0.5, "t_end": 0.2}, "must be before t_end"),
    ({"point": "heel_medial_r", "t_start": 3.0, "t_end": 4.0}, "lies outside the motion"),
    ({"point": "heel_medial_r", "t_begin": 0.0, "t_end": 0.5}, "unknown key"),
    ({"point": "heel_medial_r", "t_start": 0.0, "t_end": 0.5, "footprint": [0.1, 0.0]}, "3 items"),
])
def test_bad_contact_files_are_one_line_and_write_nothing(walk_file, tmp_path, capsys, entry, expected):
    path, _, _ = walk_file
    bad = tmp_path / "bad.yaml"
    bad.write_text("contact_phases:\n  - " + json.dumps(entry) + "\n")
    for command in ("inverse", "convert"):
        out = tmp_path / command
        rc, stdout, stderr = _run(capsys, command, "default", path, "--contacts", bad, "--out", out)
        assert rc == 2 and stdout == "", stderr
        assert stderr.count("\n") == 1 and str(bad) in stderr and expected in stderr, stderr
        assert _nothing_written(out)


def test_contacts_and_external_loads_together_are_refused(walk_file, tmp_path, capsys):
    path, contacts, _ = walk_file
    rc, _, stderr = _run(capsys, "inverse", "default", path, "--contacts", contacts,
                         "--external-loads", tmp_path / "grf.xml", "--out", tmp_path / "out")
    assert rc == 2 and "cannot be used together" in stderr and str(contacts) in stderr


def test_convert_window_of_a_built_in_motion():
    """--t0/--t1 cut a built-in motion as they cut a file: the window's
    samples, its contact phases renormalised; a window outside the clip or
    reversed is a one-line error."""
    from ocp.errors import OcpError
    from ocp.model import load_model
    from ocp.motion.source import MotionSpec, load_capture
    model = load_model("default")
    full = load_capture(model, MotionSpec("front-kick"))
    full_t, full_phases = full.times, full.phases
    w = load_capture(model, MotionSpec("front-kick", t0=0.2, t1=1.0))
    t, phases = w.times, w.phases
    assert t[0] >= 0.2 - 1e-9 and t[-1] <= 1.0 + 1e-9 and len(t) < len(full_t)
    a, b = full_t[0], full_t[-1]
    # The standing foot's phase covers the whole window, renormalised.
    stance = [p for p in full_phases if p.start == 0.0 and p.end == 1.0]
    assert stance and all(any(w.point == p.point and (w.start, w.end) == (0.0, 1.0) for w in phases)
                          for p in stance)
    # A phase ending inside the window ends at the same absolute time.
    for p in full_phases:
        end = a + p.end * (b - a)
        if t[0] < end < t[-1]:
            w = [w for w in phases if w.point == p.point and abs(t[0] + w.end * (t[-1] - t[0]) - end) < 1e-9]
            assert w, p
    with pytest.raises(OcpError):
        load_capture(model, MotionSpec("front-kick", t0=0.5, t1=0.2))


def test_inverse_options_file_keeps_the_inverse_defaults_it_leaves_out(tmp_path):
    from ocp.convert.options import ConversionOptions, load_options
    from ocp.convert.solve import INVERSE_MUSCLES
    opts = tmp_path / "inv.yaml"
    opts.write_text("solver: {max_iterations: 200}\nmuscles: {passive: true}\n")
    loaded = load_options(opts, defaults=ConversionOptions(muscles=INVERSE_MUSCLES))
    assert loaded.solver.max_iterations == 200
    assert loaded.muscles.passive is True                                     # the file's
    assert loaded.muscles.active_width_scale == INVERSE_MUSCLES.active_width_scale   # the default's


def test_out_below_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "sub"
    rc, stdout, stderr = _run(capsys, "inverse", "default", "walk", "--points", "10", "--out", out)
    # (a long path is shortened in the message's source; the folder is named in full)
    assert rc == 2 and stderr.count("\n") == 1 and f"'{tmp_path / 'file'}' is a file, not a folder" in stderr


def test_external_loads_that_apply_no_force_are_one_line(tmp_path, capsys):
    from ..unit.test_motion_tables import OLD_XML, _grf_file
    _grf_file(tmp_path)
    xml = tmp_path / "loads.xml"
    xml.write_text(OLD_XML.replace("<isDisabled> false </isDisabled>", "<isDisabled> true </isDisabled>"))
    from ocp.model import load_model
    coords = load_model("default").independent_coordinates
    t = np.linspace(0.0, 1.0, 21)
    motion = tmp_path / "still.mot"
    write_sto(motion, CoordinateTable(time=t, labels=tuple(coords), data=np.zeros((21, len(coords)))))
    out = tmp_path / "out"
    rc, stdout, stderr = _run(capsys, "inverse", "default", motion, "--external-loads", xml, "--out", out)
    assert rc == 2 and stderr.count("\n") == 1 and str(xml) in stderr and "appliesForce" in stderr
    assert _nothing_written(out)


def test_contacts_with_no_phase_need_airborne(tmp_path, capsys):
    """An empty contact-phase list stalled for a minute; it is refused as a
    capture that never touches the ground is, unless airborne."""
    empty = tmp_path / "none.yaml"
    empty.write_text("[]\n")
    rc, stdout, stderr = _run(capsys, "convert", "default", "front-kick", "--contacts", empty,
                              "--out", tmp_path / "out")
    assert rc == 2 and stdout == "" and stderr.count("\n") == 1, stderr
    assert str(empty) in stderr and "no contact phase" in stderr and "--airborne" in stderr
    assert not (tmp_path / "out").exists()
