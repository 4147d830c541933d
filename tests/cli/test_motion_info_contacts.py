import json

import numpy as np

from ocp.cli.main import main
from ocp.model import load_model
from ocp.motion.builtin import make_motion
from ocp.motion.sto import write_sto
from ocp.motion.tables.coordinates import CoordinateTable
from tests.conftest import shared_file


def test_motion_info_reports_contact_phases_on_a_model(tmp_path, capsys):
    model = load_model("default")
    mo = make_motion("front-kick", model)
    path = tmp_path / "kick.mot"
    write_sto(path, CoordinateTable(time=mo.times, labels=mo.coordinates, data=mo.q),
              in_degrees=True, rotational=[c.name for c in model.coordinates if c.motion_type == "rotational"])
    assert main(["motion", "info", str(path), "--model", "default", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    phases = info["contact_phases"]
    by_point = {}
    for ph in phases:
        by_point.setdefault(ph["point"], []).append(ph)
    # The stance (left) foot is down throughout; the kicking foot lifts off and lands again.
    left = by_point["heel_medial_l"]
    assert len(left) == 1 and left[0]["t_start"] < 0.02 and left[0]["t_end"] > 1.78
    right = sorted(by_point["heel_medial_r"], key=lambda p: p["t_start"])
    assert len(right) == 2
    assert 0.35 < right[0]["t_end"] < 0.6 and 1.35 < right[1]["t_start"] < 1.6
    stored = [c for c in mo.contacts if c.point == "heel_medial_r"]
    assert abs(right[0]["footprint"][0] - stored[0].footprint[0]) < 0.01
    assert all(abs(p["footprint"][1]) < 0.005 for p in phases)
    assert info["frames"] == len(mo.times) and np.isclose(info["rate_hz"], 100.0)


def test_motion_info_on_a_capture_that_turns_round(capsys):
    """The Bandai kick's performer turns round (pelvis rotation past 2π):
    our own IK's radians are no unit mistake, and the pivot's phases slide."""
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_kick_normal_001.bvh")
    assert main(["motion", "info", str(bvh), "--model", "default", "--json"]) == 0
    phases = json.loads(capsys.readouterr().out)["contact_phases"]
    assert len(phases) > 50 and any(p["slides"] for p in phases)
    assert not all(p["slides"] for p in phases)
