"""`ocp motion import`: a .mot OpenSim can read, a JSON summary, and one-line
errors with exit status 2 that leave nothing behind."""
import json
import math

import numpy as np

from ocp.cli.main import main
from ocp.model import load_model
from ocp.model.native import load_native
from ocp.motion.coordinates import rotational_coordinates
from ocp.motion.sto import read_sto
from tests.conftest import shared_file


def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out.strip().splitlines(), out.err.strip().splitlines()


def test_import_cmu_window_writes_mot_and_json(tmp_path, capsys):
    amc = shared_file("data", "cmu-soccer-kick", "10_01.amc")
    asf = shared_file("data", "cmu-soccer-kick", "10.asf")
    out = tmp_path / "kick.mot"
    sized = tmp_path / "sized.json"
    rc, lines, err = _run(capsys, ["motion", "import", str(amc), "--skeleton", str(asf),
                                   "--model", "default", "--t0", "1", "--t1", "2",
                                   "-o", str(out), "--model-out", str(sized), "--json"])
    assert rc == 0 and err == []
    summary = json.loads(lines[-1])
    assert summary["frames"] == 121 and summary["output"] == str(out)
    assert summary["marker_rms_m"] < 0.03 and summary["marker_max_m"] < 0.06
    assert set(summary["scale_factors"]) >= {"pelvis", "femur_l", "tibia_r", "torso"}
    table = read_sto(out)
    default = load_model("default")
    assert table.in_degrees and table.labels == default.coordinate_names
    assert table.n_frames == 121 and table.time[0] == 1.0 and table.time[-1] == 2.0
    assert table.suspicious_columns == () and table.warnings == ()
    model = load_native(sized)
    assert model.total_mass == summary["total_mass_kg"]
    # degrees in the file: knee flexion of a kick is tens of degrees, not radians
    knee = table.column("knee_angle_r")
    assert -150 < knee.min() < -20
    # rerunning without --overwrite is refused and leaves the file alone
    before = out.read_bytes()
    rc, _, err = _run(capsys, ["motion", "import", str(amc), "--skeleton", str(asf),
                               "--model", "default", "-o", str(out)])
    assert rc == 2 and err == [f"ocp: error: {out}: already exists; pass --overwrite to "
                               "replace it"]
    assert out.read_bytes() == before


def test_text_summary(tmp_path, capsys):
    trc = shared_file("data", "opensim-models", "gait2392_walk", "subject01_walk1.trc")
    model = shared_file("data", "opensim-models", "models", "gait2392_subject01_simbody.osim")
    out = tmp_path / "walk.mot"
    rc, lines, err = _run(capsys, ["motion", "import", str(trc), "--model", str(model),
                                   "--t0", "0.5", "--t1", "1.0", "-o", str(out)])
    assert rc == 0 and err == []
    assert lines[0] == f"{out}: 31 frames, 23 coordinates (mapping opensim_subject01)"
    assert lines[1].startswith("  marker RMS ")
    assert lines[2].startswith("  sizing: none: marker data are used with the model as sized")
    table = read_sto(out).to_radians(rotational_coordinates(load_model(model)))
    assert math.isclose(float(np.mean(table.column("pelvis_ty"))), 1.03, abs_tol=0.03)


def _one_line_error(capsys, argv, out):
    rc, lines, err = _run(capsys, argv)
    assert rc == 2 and len(err) == 1 and lines == []
    assert not out.exists()
    return err[0]


def test_c3d_without_the_named_markers(tmp_path, capsys):
    c3d = shared_file("data", "opensim-core", "c3d", "walking2.c3d")
    model = shared_file("data", "opensim-models", "models", "gait2392_subject01_simbody.osim")
    out = tmp_path / "x.mot"
    line = _one_line_error(capsys, ["motion", "import", str(c3d), "--model", str(model),
                                    "-o", str(out)], out)
    assert line.startswith("ocp: error: ") and "opensim_subject01.yaml" in line
    assert f"the source {c3d} has no marker 'Sternum' (and 30 more" in line


def test_mapping_naming_a_joint_the_source_lacks(tmp_path, capsys):
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_walk_normal_001.bvh")
    mapping = tmp_path / "mine.yaml"
    mapping.write_text("format: ocp-motion-mapping\nversion: 1\nkind: skeleton\ntargets:\n"
                       "  - {source: UpperLeg_L, model: {joint: hip_l}}\n"
                       "  - {source: LeftKnee, model: {joint: knee_l}}\n")
    out = tmp_path / "x.mot"
    line = _one_line_error(capsys, ["motion", "import", str(bvh), "--model", "default",
                                    "--mapping", str(mapping), "-o", str(out)], out)
    assert line.startswith(f"ocp: error: {mapping}: targets[1].source: the source {bvh} has "
                           "no joint 'LeftKnee'")


def test_truncated_bvh_and_other_mistakes(tmp_path, capsys):
    cut = tmp_path / "cut.bvh"
    cut.write_text("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation "
                   "Yrotation\n}\nMOTION\nFrames: 3\nFrame Time: 0.1\n1 2 3\n")
    out = tmp_path / "x.mot"
    line = _one_line_error(capsys, ["motion", "import", str(cut), "--model", "default",
                                    "-o", str(out)], out)
    assert line == (f"ocp: error: {cut}: line 10: file ends after 1 frame rows but 'Frames:' "
                    "says 3; the file is truncated")
    amc = shared_file("data", "cmu-soccer-kick", "10_01.amc")
    line = _one_line_error(capsys, ["motion", "import", str(amc), "--model", "default",
                                    "-o", str(out)], out)
    assert "needs its skeleton" in line
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_walk_normal_001.bvh")
    line = _one_line_error(capsys, ["motion", "import", str(bvh), "--model", "default",
                                    "--mapping", "cmu_asf", "-o", str(out)], out)
    assert "has no joint 'lfemur'" in line
    line = _one_line_error(capsys, ["motion", "import", str(bvh), "--model", "default",
                                    "--mapping", "opensim_subject01", "-o", str(out)], out)
    assert "mapping is for markers data but the source holds a skeleton" in line


def test_overwrite_never_replaces_an_input(tmp_path, capsys):
    """--overwrite replaces an earlier import's files, never the capture, the
    model or a setup file (a new user's BVH became a .mot table, and the model
    given with --model the sized one); the motion must be a .mot or .sto."""
    import shutil
    bvh = tmp_path / "src.bvh"
    shutil.copy(shared_file("data", "bandai-namco-NC", "dataset-1_walk_normal_001.bvh"), bvh)
    model = tmp_path / "mine.json"
    model.write_text("{}")
    before = bvh.read_bytes()
    for argv, line in [
        (["-o", str(bvh)], f"ocp: error: {bvh}: the imported motion is written as model coordinates: give "
                           "a .mot or .sto file"),
        (["-o", str(tmp_path / "x.mot"), "--model-out", str(model)],
         f"ocp: error: {model}: is the --model it reads; give another output file (--overwrite never "
         "replaces an input)"),
    ]:
        (tmp_path / "x.mot").write_text("earlier\n")
        rc, lines, err = _run(capsys, ["motion", "import", str(bvh), "--model", str(model), *argv, "--overwrite"])
        assert rc == 2 and err == [line], err
    assert bvh.read_bytes() == before and model.read_text() == "{}"
