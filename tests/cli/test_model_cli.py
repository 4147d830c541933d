"""``ocp model import`` and ``ocp model info``, including their one-line errors."""
import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from ocp.cli.main import main
from ocp.model.native import load_native
from ocp.model.osim import import_osim
from tests.conftest import PROJECT, shared_file


@pytest.fixture(scope="module")
def arm26():
    return shared_file("data", "opensim-models", "models", "arm26.osim")


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_import_writes_native_model_and_refuses_to_overwrite(tmp_path, capsys, arm26):
    out = tmp_path / "arm26.json"
    rc, stdout, stderr = _run(capsys, "model", "import", str(arm26), "-o", str(out))
    assert (rc, stderr) == (0, "")
    assert stdout.count("\n") == 1 and "2 coordinates, 6 muscles" in stdout and "3.399 kg" in stdout
    assert load_native(out) == import_osim(arm26)
    before = out.read_bytes()
    rc, stdout, stderr = _run(capsys, "model", "import", str(arm26), "-o", str(out))
    assert rc == 2 and stdout == "" and stderr.count("\n") == 1
    assert str(out) in stderr and "--overwrite" in stderr
    assert out.read_bytes() == before
    rc, _, _ = _run(capsys, "model", "import", str(arm26), "-o", str(out), "--overwrite")
    assert rc == 0 and [p.name for p in tmp_path.iterdir()] == ["arm26.json"]


def test_import_with_function_based_paths(tmp_path, capsys):
    src = shared_file("data", "opensim-core", "moco_example3DWalking", "subject_walk_scaled.osim")
    fbp = src.with_name("subject_walk_scaled_FunctionBasedPathSet.xml")
    out = tmp_path / "walk.json"
    rc, _, _ = _run(capsys, "model", "import", str(src), "-o", str(out), "--function-based-paths", str(fbp))
    assert rc == 0
    rc, stdout, _ = _run(capsys, "model", "info", str(out), "--json")
    info = json.loads(stdout)
    assert (info["n_coordinates"], info["n_bodies"], info["n_muscles"], info["n_actuators"],
            info["n_markers"]) == (33, 22, 80, 13, 65)
    assert info["muscle_paths"] == {"function": 80}


def test_info_of_default_model_as_json(capsys):
    rc, stdout, stderr = _run(capsys, "model", "info", "default", "--json")
    assert (rc, stderr) == (0, "")
    info = json.loads(stdout)
    assert (info["name"], info["n_coordinates"], info["n_muscles"], info["n_bodies"]) == (
        "3DGaitModel2392", 23, 92, 12)
    assert info["total_mass_kg"] == pytest.approx(75.1646, abs=1e-9)
    assert len(info["coordinates"]) == 23 and info["coordinates"][0] == "pelvis_tilt"
    assert info["independent_coordinates"] == info["coordinates"] and info["dependent_coordinates"] == []
    assert len(info["muscles"]) == 92 and (info["n_markers"], info["n_actuators"]) == (0, 0)
    heel = info["contact_points"][0]
    assert (heel["name"], heel["body"], len(heel["location"])) == ("heel_medial_r", "calcn_r", 3)
    assert "ignored" not in info
    rc, stdout, _ = _run(capsys, "model", "info", "default", "--json", "--verbose")
    ignored = json.loads(stdout)["ignored"]
    assert any("attached_geometry" in i["path"] for i in ignored)


def test_info_text_of_osim_lists_ignored_when_verbose(capsys):
    raj = shared_file("data", "opensim-models", "models", "Rajagopal2016.osim")
    rc, stdout, _ = _run(capsys, "model", "info", str(raj), "--verbose")
    assert rc == 0
    assert "39 (37 independent)" in stdout and "knee_angle_r_beta, knee_angle_l_beta" in stdout
    assert "/OpenSimDocument/Model[@name='Rajagopal2016']/defaults: template objects" in stdout
    rc, stdout, _ = _run(capsys, "model", "info", str(raj))
    assert "/defaults" not in stdout and "--verbose lists them" in stdout


def _bad_models(tmp_path, arm26):
    """name -> (path, fragment the error line must contain)."""
    data = arm26.read_bytes()
    cut = tmp_path / "truncated.osim"
    cut.write_bytes(data[: len(data) * 2 // 3])

    def edited(name, edit):
        root = ET.fromstring(data)
        edit(root)
        path = tmp_path / name
        ET.ElementTree(root).write(path, encoding="UTF-8", xml_declaration=True)
        return path

    def joint(root):
        next(j for j in root.iter("CustomJoint") if j.get("name") == "r_elbow").tag = "EllipsoidJoint"

    def body(root):
        point = next(p for p in root.iter("PathPoint") if p.get("name") == "BIClong-P3")
        point.find("socket_parent_frame").text = "/bodyset/r_radius"
    return {
        "truncated": (cut, "line "),
        "joint": (edited("joint.osim", joint), "EllipsoidJoint[@name='r_elbow']"),
        "body": (edited("body.osim", body), "PathPoint[@name='BIClong-P3']"),
        "missing": (tmp_path / "absent.osim", "file not found"),
    }


@pytest.mark.parametrize("case", ["truncated", "joint", "body", "missing"])
def test_bad_models_give_one_line_and_exit_2(tmp_path, capsys, arm26, case):
    path, fragment = _bad_models(tmp_path, arm26)[case]
    out = tmp_path / "out.json"
    for argv in (("model", "import", str(path), "-o", str(out)), ("model", "info", str(path))):
        rc, stdout, stderr = _run(capsys, *argv)
        assert rc == 2 and stdout == ""
        assert stderr.count("\n") == 1 and stderr.startswith("ocp: error: ")
        assert str(path) in stderr and fragment in stderr
        assert not out.exists()


def test_bad_model_through_a_real_process(tmp_path, arm26):
    path, _ = _bad_models(tmp_path, arm26)["truncated"]
    out = tmp_path / "out.json"
    proc = subprocess.run([sys.executable, "-m", "ocp", "model", "import", str(path), "-o", str(out)],
                          cwd=PROJECT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "malformed XML" in lines[0]
    assert not out.exists() and not [p for p in tmp_path.iterdir() if ".json" in p.name]
