"""``ocp analyze``: what it writes and prints, and its one-line errors (exit 2,
nothing written)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.motion.sto import read_sto

from tests.conftest import shared_file

HEADER = "Coordinates\nversion=1\nnRows={n}\nnColumns={c}\ninDegrees=yes\nendheader\n"


@pytest.fixture(scope="module")
def arm26():
    return str(shared_file("data", "opensim-models", "models", "arm26.osim"))


def _motion(path, labels, rows):
    text = HEADER.format(n=len(rows), c=len(labels) + 1) + "\t".join(("time",) + tuple(labels)) + "\n"
    text += "".join("\t".join(repr(float(v)) for v in row) + "\n" for row in rows)
    path.write_text(text)
    return str(path)


def _sweep(n=41):
    """Elbow 0 → 130° and back to rest (degrees), shoulder at 20°."""
    t = np.linspace(0.0, 1.0, n)
    return t, np.column_stack([t, np.full(n, 20.0), 65.0 * (1 - np.cos(np.pi * t))])


def _run(capsys, *argv):
    rc = main(["analyze", *map(str, argv)])
    out, err = capsys.readouterr()
    return rc, out, err.strip().splitlines()


def test_writes_the_tables_and_prints_the_spline(tmp_path, capsys, arm26):
    t, rows = _sweep()
    motion = _motion(tmp_path / "sweep.mot", ("r_shoulder_elev", "r_elbow_flex"), rows)
    out = tmp_path / "res"
    rc, stdout, err = _run(capsys, arm26, motion, "--out", out)
    assert (rc, err) == (0, [])
    assert ("derivatives: cubic B-spline, 20 spans (knot spacing 0.05 s), least squares through "
            "41 frames (0-1 s)") in stdout
    info = json.loads((out / "analysis.json").read_text())
    assert info["files"] == ["inverse_dynamics.sto", "muscle_tendon_length.sto",
                             "moment_arm_r_shoulder_elev.sto", "moment_arm_r_elbow_flex.sto",
                             "muscle_tendon_lengthening_speed.sto", "center_of_mass.sto",
                             "body_origins.sto"]
    assert sorted(p.name for p in out.iterdir()) == sorted(info["files"] + ["analysis.json", ".ocp-run.json"])
    tau = read_sto(out / "inverse_dynamics.sto")
    assert tau.labels == ("r_shoulder_elev_moment", "r_elbow_flex_moment") and not tau.in_degrees
    com = read_sto(out / "center_of_mass.sto")
    assert com.n_frames == 41 and np.ptp(com.column("com_x")) > 0.01   # the forearm swung
    speeds = read_sto(out / "muscle_tendon_lengthening_speed.sto")
    assert speeds.labels == read_sto(out / "muscle_tendon_length.sto").labels


def test_spline_derivatives_agree_with_analytic_ones(tmp_path, capsys, arm26):
    """Driving the same sweep with its analytic q̇ = 65°·π·sin πt and
    q̈ = 65°·π²·cos πt (tables in degrees) changes the elbow torque by < 0.3 %
    of its peak away from the ends, < 0.5 % at them (measured 0.06 %, 0.08 %)."""
    t, rows = _sweep()
    labels = ("r_shoulder_elev", "r_elbow_flex")
    motion = _motion(tmp_path / "sweep.mot", labels, rows)
    zeros = np.zeros_like(t)
    qd = _motion(tmp_path / "qd.sto", labels, np.column_stack([t, zeros, 65.0 * np.pi * np.sin(np.pi * t)]))
    qdd = _motion(tmp_path / "qdd.sto", labels,
                  np.column_stack([t, zeros, 65.0 * np.pi ** 2 * np.cos(np.pi * t)]))
    assert _run(capsys, arm26, motion, "--out", tmp_path / "spline")[0] == 0
    assert _run(capsys, arm26, motion, "--speeds", qd, "--accelerations", qdd,
                "--out", tmp_path / "exact")[0] == 0
    spline, exact = (read_sto(tmp_path / d / "inverse_dynamics.sto").column("r_elbow_flex_moment")
                     for d in ("spline", "exact"))
    peak = np.max(np.abs(exact))
    assert np.max(np.abs(spline - exact)[4:-4]) < 0.003 * peak
    assert np.max(np.abs(spline - exact)) < 0.005 * peak


def test_missing_and_extra_columns_are_named(tmp_path, capsys, arm26):
    t, rows = _sweep()
    motion = _motion(tmp_path / "one.mot", ("r_shoulder_elev", "wrist_dev"), rows)
    out = tmp_path / "res"
    rc, stdout, err = _run(capsys, arm26, motion, "--out", out)
    assert rc == 2 and len(err) == 1 and stdout == ""
    assert err[0] == (f"ocp: error: {motion}: missing columns for model coordinates: r_elbow_flex "
                      "('ocp convert' and 'ocp inverse' --fill-missing, or motion.fill_missing in a "
                      "scenario, hold them at their default values); "
                      "columns the model 'arm26' lacks: wrist_dev")
    assert not out.exists()


def test_nan_frame_is_reported_with_its_time(tmp_path, capsys, arm26):
    t, rows = _sweep()
    rows[12, 2] = math.nan
    motion = _motion(tmp_path / "gap.mot", ("r_shoulder_elev", "r_elbow_flex"), rows)
    out = tmp_path / "res"
    rc, _, err = _run(capsys, arm26, motion, "--out", out)
    assert rc == 2 and len(err) == 1
    assert err[0].startswith(f"ocp: error: {motion}: column r_elbow_flex: value is NaN or infinite "
                             "at t = 0.3 s")
    assert not out.exists()


def test_existing_result_needs_overwrite(tmp_path, capsys, arm26):
    t, rows = _sweep()
    motion = _motion(tmp_path / "sweep.mot", ("r_shoulder_elev", "r_elbow_flex"), rows)
    out = tmp_path / "res"
    assert _run(capsys, arm26, motion, "--out", out)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    rc, _, err = _run(capsys, arm26, motion, "--out", out)
    assert rc == 2 and len(err) == 1 and "--overwrite" in err[0] and str(out) in err[0]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _run(capsys, arm26, motion, "--out", out, "--overwrite", "--t0", 0.25, "--t1", 0.75)[0] == 0
    assert read_sto(out / "inverse_dynamics.sto").n_frames == 21


def test_speed_tables_are_checked(tmp_path, capsys, arm26):
    t, rows = _sweep()
    labels = ("r_shoulder_elev", "r_elbow_flex")
    motion = _motion(tmp_path / "sweep.mot", labels, rows)
    out = tmp_path / "res"
    rc, _, err = _run(capsys, arm26, motion, "--speeds", motion, "--out", out)
    assert rc == 2 and err == ["ocp: error: --speeds and --accelerations go together; give both "
                               "or neither"]
    shifted = rows.copy()
    shifted[:, 0] += 0.01
    other = _motion(tmp_path / "shifted.sto", labels, shifted)
    rc, _, err = _run(capsys, arm26, motion, "--speeds", motion, "--accelerations", other,
                      "--out", out)
    assert rc == 2 and len(err) == 1 and err[0].startswith(f"ocp: error: {other}: its frames")
    assert not out.exists()
    # tables at the motion's frames are used as given (zero speeds: no lengthening)
    still = rows.copy()
    still[:, 1:] = 0.0
    zero = _motion(tmp_path / "zero.sto", labels, still)
    rc, stdout, _ = _run(capsys, arm26, motion, "--speeds", zero, "--accelerations", zero,
                         "--out", out)
    assert rc == 0 and f"derivatives: from tables: speeds {zero}" in stdout
    speeds = read_sto(out / "muscle_tendon_lengthening_speed.sto")
    assert np.max(np.abs(speeds.data)) == 0.0


def test_overwrite_leaves_only_the_new_run(tmp_path, capsys, arm26):
    """Tables an earlier run wrote and the new one does not (moment arms of a
    coordinate no longer spanned) go with the old run; a folder holding a
    file no run wrote is never written, and the old analysis stays whole."""
    from dataclasses import replace

    from ocp.analysis.analyze import analyze
    from ocp.analysis.write import write_analysis
    from ocp.errors import OcpError
    from ocp.model import load_model
    t, rows = _sweep()
    motion = _motion(tmp_path / "sweep.mot", ("r_shoulder_elev", "r_elbow_flex"), rows)
    out = tmp_path / "res"
    result = analyze(load_model(arm26), read_sto(motion))
    write_analysis(result, out)
    assert (out / "moment_arm_r_shoulder_elev.sto").exists()
    before = sorted(p.name for p in out.iterdir())
    fewer = replace(result, moment_arms={"r_elbow_flex": result.moment_arms["r_elbow_flex"]})
    (out / "mine.txt").write_text("keep")
    with pytest.raises(OcpError, match=r"holds files no ocp run wrote \(mine.txt\)"):
        write_analysis(fewer, out, overwrite=True)
    assert sorted(p.name for p in out.iterdir()) == sorted(before + ["mine.txt"])
    assert (out / "mine.txt").read_text() == "keep"
    (out / "mine.txt").unlink()
    write_analysis(fewer, out, overwrite=True)
    assert not (out / "moment_arm_r_shoulder_elev.sto").exists()
    assert (out / "moment_arm_r_elbow_flex.sto").exists()
    assert "moment_arm_r_shoulder_elev.sto" not in json.loads((out / "analysis.json").read_text())["files"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res", "sweep.mot"]   # no staging left


def test_loads_on_a_body_the_model_lacks(tmp_path, capsys, arm26):
    grf = shared_file("data", "opensim-models", "gait2392_walk", "subject01_walk1_grf.xml")
    t, rows = _sweep()
    motion = _motion(tmp_path / "sweep.mot", ("r_shoulder_elev", "r_elbow_flex"), rows)
    out = tmp_path / "res"
    rc, _, err = _run(capsys, arm26, motion, "--external-loads", grf, "--out", out)
    assert rc == 2 and err == [f"ocp: error: {grf}: ExternalForce ExternalForce_1: external force "
                               "'ExternalForce_1' acts on body 'calcn_r', which the model 'arm26' lacks"]
    assert not out.exists()
