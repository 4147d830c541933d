"""Real captures imported and converted end to end, as a new user types them
(the file, its mapping, nothing else) — issue 13's "What it must show".  Only
the captures that pass today are here (the 2 s windows); docs/real_captures.md
records what each of the others measured and why it fails."""
import json

import numpy as np

from ocp.cli.main import main
from tests.conftest import shared_file


def _import_and_convert(tmp_path, capsys, src, *import_args, model="default") -> tuple[dict, dict]:
    mot = tmp_path / "capture.mot"
    assert main(["motion", "import", str(src), *map(str, import_args), "--model", str(model),
                 "-o", str(mot)]) == 0
    out = tmp_path / "run"
    capsys.readouterr()
    assert main(["convert", str(model), str(mot), "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    problem = json.loads((out / "problem.json").read_text())
    _notes_said(capsys.readouterr().err, problem)
    return metrics, problem


def _notes_said(stderr: str, problem: dict) -> None:
    """Every note of the record (the floor, the belt, the phases) is on stderr too."""
    assert problem["notes"]
    for note in problem["notes"]:
        assert f"ocp: note: {note}\n" in stderr, (note, stderr)


def _physically_performed(m: dict, problem: dict) -> None:
    print({k: m[k] for k in ("tau_ext_rms", "balance_residual_rms", "ground_penetration_max_m",
                             "tracking_rms_deg", "iterations", "wall_total_s")})
    assert m["converged"]
    assert m["tau_ext_rms"] < 0.1 and m["balance_residual_rms"] < 0.1
    assert m["ground_penetration_max_m"] < 0.005
    assert np.isfinite(m["tracking_rms_deg"])
    assert problem["contacts"] and all(c["footprint"][1] == 0.0 for c in problem["contacts"])
    assert any("onto the plane" in n for n in problem["notes"])


def test_walking2_c3d_2_to_3_s(tmp_path, capsys):
    c3d = shared_file("data", "opensim-core", "c3d", "walking2.c3d")
    m, problem = _import_and_convert(tmp_path, capsys, c3d, "--mapping", "plug_in_gait_c3d",
                                     "--static", c3d, "--t0", 2, "--t1", 3)
    _physically_performed(m, problem)
    assert "capture.body.json" in problem["model_source"]      # the body the import sized


def test_bandai_kick_window_1_to_3_s(tmp_path, capsys):
    """The window imported as part of its clip, started from the closing
    forces, ended on its feasible plateau (docs/real_captures.md)."""
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_kick_normal_001.bvh")
    m, problem = _import_and_convert(tmp_path, capsys, bvh, "--t0", 1.0, "--t1", 3.0)
    _physically_performed(m, problem)
    assert len(problem["contacts"]) > 10                        # both feet, not one toe


def test_subject01_trc_through_ik_0_5_to_2_5_s(tmp_path, capsys):
    """OpenSim's subject01 walk from its markers on the subject's own model
    (a treadmill: converted as seen from the belt)."""
    data = ("data", "opensim-models")
    osim = shared_file(*data, "models", "gait2392_subject01_simbody.osim")
    trc = shared_file(*data, "gait2392_walk", "subject01_walk1.trc")
    m, problem = _import_and_convert(tmp_path, capsys, trc, "--t0", 0.5, "--t1", 2.5, model=osim)
    _physically_performed(m, problem)


def test_subject01_ik_mot_0_5_to_2_5_s(tmp_path, capsys):
    """OpenSim's own IK result of the subject01 walk (a model-coordinate
    motion: converted directly, no import) on the subject's model."""
    data = ("data", "opensim-models")
    osim = shared_file(*data, "models", "gait2392_subject01_simbody.osim")
    mot = shared_file(*data, "gait2392_walk", "subject01_walk1_ik.mot")
    out = tmp_path / "run"
    assert main(["convert", str(osim), str(mot), "--t0", "0.5", "--t1", "2.5", "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    problem = json.loads((out / "problem.json").read_text())
    _notes_said(capsys.readouterr().err, problem)
    _physically_performed(m, problem)
    assert any("treadmill" in n for n in problem["notes"])
    assert len(problem["contacts"]) >= 8                        # both feet, several steps
