"""`ocp motion export`: a model motion as CSV (units in the header), as .mot
again, and as BVH on the source skeleton it was imported from; one-line
errors with exit status 2 that leave nothing behind."""
import csv
import json
import math

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.motion.bvh import read_bvh
from ocp.motion.sto import read_sto, write_sto
from ocp.motion.tables.coordinates import CoordinateTable
from tests.conftest import shared_file

LABELS = ("hip_flexion_r", "knee_angle_r", "pelvis_tx", "pelvis_ty")
UNITS = ("deg", "deg", "m", "m")


def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out.strip().splitlines(), out.err.strip().splitlines()


def _synthetic(tmp_path, *, degrees=True, name="synthetic.mot"):
    """Five rows of four default-model coordinates; returns the path and the
    values in degrees/metres."""
    time = np.linspace(0.0, 0.4, 5)
    values = np.column_stack([30 * np.sin(time * 5), -10 - 40 * time, 0.1 * time,
                              0.93 + 0.01 * time])
    data = values.copy()
    if not degrees:
        data[:, :2] = np.radians(data[:, :2])
    path = tmp_path / name
    write_sto(path, CoordinateTable(time, LABELS, data, in_degrees=degrees, name="synthetic"))
    return path, time, values


def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], float)


@pytest.mark.parametrize("degrees", [True, False])
def test_csv_export_values_and_units(tmp_path, capsys, degrees):
    mot, time, values = _synthetic(tmp_path, degrees=degrees)
    out = tmp_path / "out.csv"
    rc, lines, err = _run(capsys, ["motion", "export", str(mot), "--model", "default",
                                   "-o", str(out), "--json"])
    assert rc == 0 and err == []
    summary = json.loads(lines[-1])
    assert summary["output"] == str(out) and summary["frames"] == 5
    assert summary["format"] == "csv" and summary["columns"] == 4
    header, rows = _read_csv(out)
    assert header == ["time [s]"] + [f"{c} [{u}]" for c, u in zip(LABELS, UNITS)]
    assert np.array_equal(rows[:, 0], time)
    # angles always in degrees, whatever the file's unit; lengths in metres
    assert np.allclose(rows[:, 1:], values, rtol=0, atol=1e-12)


def test_text_summary_and_mot_window(tmp_path, capsys):
    mot, time, values = _synthetic(tmp_path, degrees=False)
    out = tmp_path / "cut.mot"
    rc, lines, err = _run(capsys, ["motion", "export", str(mot), "--model", "default",
                                   "--t0", "0.1", "--t1", "0.3", "-o", str(out)])
    assert rc == 0 and err == []
    assert lines == [f"{out}: 3 frames as mot, 4 coordinates"]
    table = read_sto(out)
    assert table.in_degrees and table.labels == LABELS       # normalised to degrees
    assert np.allclose(table.time, time[1:4])
    assert np.allclose(table.data, values[1:4], rtol=0, atol=1e-12)


def _channel_errors(a, b, labels):
    d = np.asarray(a) - np.asarray(b)
    rot = np.array(["rotation" in c for c in labels])
    d[:, rot] = (d[:, rot] + 180.0) % 360.0 - 180.0
    return np.abs(d), rot


def _angle_deg(Ra, Rb):
    d = np.einsum("nij,nkj->nik", Ra, Rb)
    return np.degrees(np.arccos(np.clip((np.trace(d, axis1=1, axis2=2) - 1) / 2, -1, 1)))


def test_bvh_round_trip_on_the_bandai_kick(tmp_path, capsys):
    bvh = shared_file("data", "bandai-namco-NC", "dataset-1_kick_normal_001.bvh")
    mot = tmp_path / "kick.mot"
    rc, _, err = _run(capsys, ["motion", "import", str(bvh), "--model", "default",
                               "--t0", "2", "--t1", "4", "-o", str(mot)])
    assert rc == 0 and all("the sized body looks implausible" in e for e in err)   # the rig's torso
    out = tmp_path / "back.bvh"
    rc, lines, err = _run(capsys, ["motion", "export", str(mot), "--model", "default",
                                   "--source", str(bvh), "-o", str(out), "--json"])
    assert rc == 0 and err == []
    summary = json.loads(lines[-1])
    assert summary["output"] == str(out) and summary["format"] == "bvh"
    assert summary["mapping"].endswith("bandai_bvh.yaml")

    src = read_bvh(bvh)
    back = read_bvh(out)
    table = read_sto(mot)
    first = int(round(table.time[0] / src.frame_time))
    # frames 60 … 120 of the 30 Hz clip: 2 … 4 s with both ends (frame 60 lies at 1.999998 s,
    # the file's frame time being rounded to 0.0333333)
    assert first == 60 and summary["frames"] == back.n_frames == table.n_frames == 61
    assert back.frame_time == src.frame_time
    sk, bk = src.skeleton, back.skeleton
    # the source's hierarchy, channel layout and length unit
    assert bk.names == sk.names and bk.length_unit_name == sk.length_unit_name == "cm"
    assert [j.channels for j in bk.joints] == [j.channels for j in sk.joints]
    assert [j.parent for j in bk.joints] == [j.parent for j in sk.joints]
    assert np.allclose([j.offset for j in bk.joints], [j.offset for j in sk.joints], atol=1e-9)

    original = src.frames[first:first + back.n_frames]
    err_, rot = _channel_errors(back.frames, original, sk.channel_labels)
    driven = summary["driven_joints"]
    assert set(driven) == {"Hips", "Spine"} | {f"{j}_{s}" for j in
                                               ("UpperLeg", "LowerLeg", "Foot", "Toes")
                                               for s in "LR"}
    cols = np.concatenate([np.arange(sk.channel_slices[sk.index(j)].start,
                                     sk.channel_slices[sk.index(j)].stop) for j in driven])
    with capsys.disabled():
        print("\nCLI round trip, driven joints: max", err_[:, cols][:, rot[cols]].max(), "deg,",
              err_[:, cols][:, ~rot[cols]].max(), "m; all channels", err_.max())
    assert err_[:, cols][:, rot[cols]].max() < 1e-3       # degrees; < 1 required
    assert err_[:, cols][:, ~rot[cols]].max() < 1e-6      # metres
    assert err_.max() < 1e-3                              # undriven joints are copied

    # a changed motion is followed: the left knee bent 10 degrees more
    data = np.array(table.data)
    data[:, table.labels.index("knee_angle_l")] += 10.0
    bent = tmp_path / "bent.mot"
    write_sto(bent, CoordinateTable(table.time, table.labels, data, in_degrees=True))
    out2 = tmp_path / "bent.bvh"
    rc, _, err = _run(capsys, ["motion", "export", str(bent), "--model", "default",
                               "--source", str(bvh), "-o", str(out2)])
    assert rc == 0 and err == []
    moved = read_bvh(out2)
    Rn, Ro = moved.joint_rotations(), back.joint_rotations()
    assert np.allclose(_angle_deg(Rn[:, sk.index("LowerLeg_L")], Ro[:, sk.index("LowerLeg_L")]),
                       10.0, atol=1e-4)
    for joint in ("Hips", "UpperLeg_L", "UpperLeg_R", "LowerLeg_R", "Spine", "Head"):
        assert _angle_deg(Rn[:, sk.index(joint)], Ro[:, sk.index(joint)]).max() < 1e-4


def _one_line_error(capsys, argv, out):
    rc, lines, err = _run(capsys, argv)
    assert rc == 2 and len(err) == 1 and lines == []
    assert not out.exists()
    assert [p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")] == []
    return err[0]


def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys):
    mot, _, _ = _synthetic(tmp_path)
    missing, amc, alien = tmp_path / "nothing.mot", tmp_path / "kick.amc", tmp_path / "alien.mot"
    write_sto(alien, CoordinateTable([0.0, 0.1], ("elbow_flex",), [[1.0], [2.0]],
                                     in_degrees=True))
    bvh, csv, fbx = (tmp_path / f"x.{ext}" for ext in ("bvh", "csv", "fbx"))
    # (motion, extra arguments, output, the line expected — whole, or its start when it ends in …)
    cases = [
        (mot, [], bvh, f"ocp: error: {bvh}: writing .bvh needs --source, the BVH the motion was imported from"),
        (missing, [], csv, f"ocp: error: {missing}: file not found"),
        (mot, [], fbx, f"ocp: error: {fbx}: unknown output type '.fbx'; give .amc, .bvh, .csv or .mot"),
        # an AMC source is written back as AMC (checked before anything is read)
        (mot, ["--source", amc, "--skeleton", tmp_path / "s.asf"], bvh,
         f"ocp: error: {amc}: is an AMC motion: it is written back as .amc (-o OUT.amc)"),
        # BVH-only options with another output, and a motion the model does not fit
        (mot, ["--source", tmp_path / "s.bvh"], csv, f"ocp: error: {csv}: --source is only for .bvh or .amc output"),
        (alien, [], csv, f"ocp: error: {alien}: columns the model '3DGaitModel2392' lacks: elbow_flex…"),
    ]
    for motion, extra, out, expected in cases:
        argv = ["motion", "export", str(motion), "--model", "default", *map(str, extra), "-o", str(out)]
        line = _one_line_error(capsys, argv, out)
        if expected.endswith("…"):
            assert line.startswith(expected[:-1]), (line, expected)
        else:
            assert line == expected, (line, expected)


def test_existing_output_refused_without_overwrite(tmp_path, capsys):
    mot, _, values = _synthetic(tmp_path)
    out = tmp_path / "out.csv"
    out.write_text("keep me\n")
    rc, lines, err = _run(capsys, ["motion", "export", str(mot), "--model", "default",
                                   "-o", str(out)])
    assert rc == 2 and lines == []
    assert err == [f"ocp: error: {out}: already exists; pass --overwrite to replace it"]
    assert out.read_text() == "keep me\n"
    rc, _, err = _run(capsys, ["motion", "export", str(mot), "--model", "default",
                               "-o", str(out), "--overwrite"])
    assert rc == 0 and err == []
    assert np.allclose(_read_csv(out)[1][:, 1:], values)
    assert math.isclose(_read_csv(out)[1][-1, 0], 0.4)


def test_overwrite_never_replaces_an_input(tmp_path, capsys):
    """--overwrite replaces an earlier export; an output that is the motion
    or the --source it exports from is refused and the file kept (a new
    user's capture became a 60-frame window)."""
    mot, _, _ = _synthetic(tmp_path)
    before = mot.read_bytes()
    rc, lines, err = _run(capsys, ["motion", "export", str(mot), "--model", "default",
                                   "-o", str(mot), "--overwrite"])
    assert rc == 2 and lines == []
    assert err == [f"ocp: error: {mot}: is the motion it reads; give another output file "
                   "(--overwrite never replaces an input)"]
    src = tmp_path / "capture.bvh"
    src.write_text("HIERARCHY\n")
    rc, _, err = _run(capsys, ["motion", "export", str(mot), "--model", "default", "--source", str(src),
                               "-o", str(tmp_path / "." / "capture.bvh"), "--overwrite"])
    assert rc == 2 and len(err) == 1 and "is the --source it reads" in err[0]
    assert mot.read_bytes() == before and src.read_text() == "HIERARCHY\n"
