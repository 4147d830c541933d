"""A Vicon C3D trial through `ocp motion import` onto the default model with the
packaged ``plug_in_gait_c3d`` mapping (computed hip/knee/ankle centres, pelvis,
condyle, malleolus, foot and trunk markers; lab frame Z up).

walking2.c3d (OpenSim's test data) is overground walking along the lab's +X at
about 1.65 m/s; most markers are labelled only from about 1.1-1.5 s, and the
computed joint centres only from 1.692 s to 3.344 s.  The main check uses the
fully measured window 2-3 s, sized from the trial itself as static trial (the
joint-centre distances are rigid, medians over its frames).  The bounds on the
angles are loose around the measured values (knee flexion range 71/73 deg, hip
flexion range 44/48 deg, pelvis height 0.99 m, progression 1.65 m/s) but fail
for a wrong vertical axis or a mirrored side.
"""
import json

import numpy as np

from ocp.cli.main import main
from ocp.motion.sto import read_sto
from tests.conftest import shared_file

JOINT_CENTRES = [f"{s}{j}JC" for s in "RL" for j in "HKA"]


def _trial():
    return shared_file("data", "opensim-core", "c3d", "walking2.c3d")


def _import(capsys, tmp_path, *extra):
    out = tmp_path / "walk.mot"
    rc = main(["motion", "import", str(_trial()), "--model", "default",
               "--mapping", "plug_in_gait_c3d", *extra, "-o", str(out), "--json"])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    return json.loads(captured.out.strip().splitlines()[-1]), read_sto(out)


def _degrees(table, name):
    x = np.asarray(table.data)[:, list(table.labels).index(name)]
    return x if table.in_degrees else np.degrees(x)


def _joint_centre_error(summary):
    per = summary["per_target"]
    n = np.array([per[k]["frames"] for k in JOINT_CENTRES])
    rms = np.array([per[k]["rms_m"] for k in JOINT_CENTRES])
    return float(np.sqrt((n * rms ** 2).sum() / n.sum())), max(per[k]["max_m"]
                                                                for k in JOINT_CENTRES)


def test_walking_c3d_sized_from_joint_centres(tmp_path, capsys):
    summary, table = _import(capsys, tmp_path, "--t0", "2", "--t1", "3",
                             "--static", str(_trial()))
    assert summary["converged"] is True
    assert summary["up"] == "+Z"
    assert abs(summary["frames"] - 250) <= 1 and table.n_frames == summary["frames"]
    # measured: all points RMS 0.68 cm / max 2.7 cm; joint centres 0.77 / 2.0 cm
    assert summary["marker_rms_m"] < 0.012 and summary["marker_max_m"] < 0.04
    jc_rms, jc_max = _joint_centre_error(summary)
    assert jc_rms < 0.012 and jc_max < 0.03
    assert all(summary["per_target"][k]["frames"] == summary["frames"] for k in JOINT_CENTRES)
    # sizing from hip-knee (0.45 m) and knee-ankle (0.41 m) centre distances
    f = summary["scale_factors"]
    assert 1.10 < f["femur_r"][0] < 1.18 and 1.10 < f["femur_l"][0] < 1.18
    assert 0.92 < f["tibia_r"][0] < 0.98 and 0.92 < f["tibia_l"][0] < 0.98
    assert 1.08 < f["pelvis"][2] < 1.17 and f["pelvis"][0] == 1.0
    assert summary["scaling"].startswith("static trial")

    for side in "rl":
        knee = _degrees(table, f"knee_angle_{side}")        # flexion is negative
        hip = _degrees(table, f"hip_flexion_{side}")
        assert 60 < np.ptp(knee) < 82 and 60 < -knee.min() < 82 and knee.max() < 8, side
        assert 35 < np.ptp(hip) < 58 and 25 < hip.max() < 42 and -20 < hip.min() < -5, side
        assert np.ptp(_degrees(table, f"ankle_angle_{side}")) < 45, side
    # the two knees flex at different times (a mirrored side would not show this)
    r, l = _degrees(table, "knee_angle_r"), _degrees(table, "knee_angle_l")
    assert abs(np.argmin(r) - np.argmin(l)) > 80
    # upright pelvis at hip height, walking forward along the model's +X
    assert np.all(np.abs(_degrees(table, "pelvis_tilt")) < 15)
    assert np.all(np.abs(_degrees(table, "pelvis_list")) < 15)
    columns = list(table.labels)
    ty = np.asarray(table.data)[:, columns.index("pelvis_ty")]
    tx = np.asarray(table.data)[:, columns.index("pelvis_tx")]
    assert 0.9 < ty.mean() < 1.1
    speed = (tx[-1] - tx[0]) / (table.time[-1] - table.time[0])
    assert 1.5 < speed < 1.8


def test_walking_c3d_window_with_gaps_unsized(tmp_path, capsys):
    # 1-2 s: no marker at all before 1.12 s, joint centres only from 1.692 s
    # (78 frames); marker data are not sized without a static trial.
    summary, _ = _import(capsys, tmp_path, "--t0", "1", "--t1", "2")
    assert summary["converged"] is True and summary["scale_factors"] == {}
    assert abs(summary["frames"] - 250) <= 1
    assert all(summary["per_target"][k]["frames"] == 78 for k in JOINT_CENTRES)
    # measured: all points 1.2 / 4.5 cm; joint centres (generic leg lengths) 2.3 / 4.5 cm
    assert summary["marker_rms_m"] < 0.015 and summary["marker_max_m"] < 0.055
    jc_rms, jc_max = _joint_centre_error(summary)
    assert jc_rms < 0.03 and jc_max < 0.055
