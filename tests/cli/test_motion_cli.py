"""`ocp motion info`: summaries, JSON, and one-line errors with exit status 2."""
import json

from ocp.cli.main import main
from tests.conftest import shared_file

MOT = """\
Coordinates
version=1
nRows=2
nColumns=3
inDegrees=yes
endheader
time\thip_flexion_r\tknee_angle_r
0.0\t10.0\t-5.0
0.5\t11.0
"""


def test_info_text_and_json(capsys):
    path = shared_file("data", "opensim-core", "moco_example3DWalking", "coordinates.sto")
    assert main(["motion", "info", str(path)]) == 0
    rows = {ln.split(None, 1)[0]: ln.split(None, 1)[1] for ln in
            capsys.readouterr().out.splitlines()[1:]}
    assert rows["frames"] == "1350" and rows["rate"] == "1000 Hz"
    assert rows["suspicious"] == "knee_angle_r_beta, knee_angle_l_beta"
    assert rows["channels"].startswith("31: pelvis_tilt, pelvis_list")
    assert main(["motion", "info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["frames"] == 1350 and len(info["channels"]) == 31
    assert any("nColumns=40" in w for w in info["warnings"])


def test_info_amc_with_skeleton(capsys):
    amc = shared_file("data", "cmu-soccer-kick", "10_02.amc")
    asf = shared_file("data", "cmu-soccer-kick", "10.asf")
    assert main(["motion", "info", str(amc), "--skeleton", str(asf), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (info["format"], info["frames"], info["rate_hz"]) == ("amc", 590, 120.0)


def _error(capsys, argv):
    rc = main(argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    return rc, lines


def test_bad_mot_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.mot"
    bad.write_text(MOT)
    rc, lines = _error(capsys, ["motion", "info", str(bad)])
    assert rc == 2 and len(lines) == 1
    assert lines[0] == (f"ocp: error: {bad}: line 9: row has 2 fields, expected 3 (one per "
                        "column label, time included)")


def test_truncated_bvh_and_missing_skeleton(tmp_path, capsys):
    bvh = tmp_path / "cut.bvh"
    bvh.write_text("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation "
                   "Yrotation\n}\nMOTION\nFrames: 4\nFrame Time: 0.1\n0 0 0\n1 2 3\n")
    rc, lines = _error(capsys, ["motion", "info", str(bvh)])
    assert rc == 2 and len(lines) == 1
    assert f"{bvh}: line 11: file ends after 2 frame rows" in lines[0]
    amc = shared_file("data", "cmu-soccer-kick", "10_02.amc")
    rc, lines = _error(capsys, ["motion", "info", str(amc)])
    assert rc == 2 and len(lines) == 1 and "needs its skeleton" in lines[0]


def test_unknown_and_missing_files(tmp_path, capsys):
    rc, lines = _error(capsys, ["motion", "info", str(tmp_path / "walk.fbx")])
    assert rc == 2 and len(lines) == 1 and "unknown motion file type '.fbx'" in lines[0]
    rc, lines = _error(capsys, ["motion", "info", str(tmp_path / "nothing.trc")])
    assert rc == 2 and lines == [f"ocp: error: {tmp_path / 'nothing.trc'}: file not found"]


def test_info_describes_a_built_in_motion(capsys):
    """A built-in motion's name: its description, frames and its own contact
    phases (in seconds), as a file's summary; a name that is neither a file
    nor a built-in is one line naming the built-ins."""
    assert main(["motion", "info", "walk-two-cycles", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == "built-in motion" and info["frames"] == 221
    assert abs(info["duration_s"] - 2.2) < 1e-9 and len(info["channels"]) == 23
    right_heels = [p for p in info["contact_phases"] if p["point"] == "heel_medial_r"]
    assert [round(p["t_start"], 3) for p in right_heels] == [0.0, 1.1]       # a strike each cycle
    assert main(["motion", "info", "walk"]) == 0
    assert "one level walking cycle" in capsys.readouterr().out
    assert main(["motion", "info", "no-such-motion"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "walk-two-cycles" in err[0] and "no-such-motion" in err[0]
