"""Inverse mode (kinematics held, measured ground reactions) on real gait data:
reserves on the lower-limb coordinates below 1 N·m and root residuals no
larger than OpenSim's own inverse dynamics of the same data."""
import json

import numpy as np

from ocp.cli.main import main
from ocp.motion.sto import read_sto

from ..conftest import shared_file

LOWER_LIMB = ("hip_", "knee_", "ankle_", "subtalar_", "mtp_")


def run(tmp_path, args):
    out = tmp_path / "inv"
    assert main(["inverse", *map(str, args), "--out", str(out)]) == 0
    return json.loads((out / "metrics.json").read_text())


def opensim_root_rms(id_file, t0, t1):
    table = read_sto(id_file).window(t0, t1)
    return {c.rsplit("_", 1)[0]: float(np.sqrt(np.mean(table.column(c) ** 2)))
            for c in table.labels if c.startswith("pelvis_")}


def check(metrics, opensim, slack=1.0):
    assert metrics["converged"]
    reserves = metrics["reserve_rms"]
    lower = {c: v for c, v in reserves.items() if c.startswith(LOWER_LIMB)}
    assert len(lower) >= 10
    assert max(lower.values()) < 1.0, lower
    for coord, ref in opensim.items():
        assert reserves[coord] <= slack * ref, (coord, reserves[coord], ref)


def test_moco_3d_walking_example(tmp_path):
    d = shared_file("data", "opensim-core", "moco_example3DWalking")
    metrics = run(tmp_path, [d / "subject_walk_scaled.osim", d / "coordinates.sto",
                             "--function-based-paths", d / "subject_walk_scaled_FunctionBasedPathSet.xml",
                             "--external-loads", d / "grf_walk.xml", "--t0", 0.48, "--t1", 1.61,
                             "--points", 58, "--fill-missing"])
    assert metrics["n_collocation"] == 58
    # OpenSim's id_walk.sto differentiates the 1000 Hz data its own way; the
    # residual is a property of the data (PROVENANCE: ~10.8/8.3/5.1 N), so
    # allow 2 % for the differentiation scheme.
    check(metrics, opensim_root_rms(d / "id_walk.sto", 0.48, 1.61), slack=1.02)


def test_gait2392_subject01_walking(tmp_path):
    d = shared_file("data", "opensim-models")
    metrics = run(tmp_path, [d / "models" / "gait2392_subject01_simbody.osim",
                             d / "gait2392_walk" / "subject01_walk1_ik.mot",
                             "--external-loads", d / "gait2392_walk" / "subject01_walk1_grf.xml",
                             "--t0", 0.5, "--t1", 2.5])
    ref = shared_file("reference", "gait2392_walk", "id_with_external_loads.sto")
    check(metrics, opensim_root_rms(ref, 0.5, 2.5))


def test_lowpass_gives_opensims_own_root_residuals(tmp_path):
    """gait10dof18musc's subject01 walk with its ground reactions: with
    --lowpass 6 (the cut-off of OpenSim's own ID run) the root's residuals,
    which no muscle spans, are OpenSim's inverse dynamics time series
    (subject01_walk_ID.sto) within a tenth of their RMS, point for point.
    Unfiltered they are three times larger in x (a new user's finding), as
    differentiating the raw coordinates makes them."""
    d = shared_file("data", "opensim-models")
    args = [d / "models" / "gait10dof18musc_subject01.osim", d / "gait10dof18musc_walk" / "subject01_walk_IK.mot",
            "--external-loads", d / "gait10dof18musc_walk" / "subject01_walk_grf.xml"]
    reference = read_sto(d / "gait10dof18musc_walk" / "subject01_walk_ID.sto")
    rms = {}
    for lowpass in (None, 6):
        out = tmp_path / f"inv{lowpass}"
        extra = [] if lowpass is None else ["--lowpass", lowpass]
        assert main(["inverse", *map(str, args + extra), "--out", str(out)]) == 0
        ours = read_sto(out / "balance.sto")
        for c in ("pelvis_tx_force", "pelvis_ty_force", "pelvis_tilt_moment"):
            ref = np.interp(ours.time, reference.time, reference.column(c))
            diff = float(np.sqrt(np.mean((ours.column(c) - ref) ** 2)))
            rms[lowpass, c] = diff / float(np.sqrt(np.mean(ref ** 2)))
    for c in ("pelvis_tx_force", "pelvis_ty_force", "pelvis_tilt_moment"):
        assert rms[6, c] < 0.1, (c, rms[6, c])
        assert rms[None, c] > 3 * rms[6, c], (c, rms[None, c], rms[6, c])
    # A window is filtered as part of the whole file, as OpenSim filters it:
    # its ends agree too (filtered alone, they were up to 139 N apart).
    out = tmp_path / "window"
    assert main(["inverse", *map(str, args), "--lowpass", "6", "--t0", "0.5", "--t1", "1.5", "--out", str(out)]) == 0
    ours = read_sto(out / "balance.sto")
    for c in ("pelvis_tx_force", "pelvis_ty_force", "pelvis_tilt_moment"):
        ref = np.interp(ours.time, reference.time, reference.column(c))
        assert np.sqrt(np.mean((ours.column(c) - ref) ** 2)) < 0.2 * np.sqrt(np.mean(ref ** 2)), c
        assert np.max(np.abs(ours.column(c) - ref)) < 0.25 * np.max(np.abs(ref)), c


def test_lowpass_refuses_what_it_cannot_filter(tmp_path, capsys):
    """A cut-off at or above 0.49 × the frame rate (OpenSim's limit: it
    filtered at 29.4 Hz whatever was asked), and a built-in motion (smooth,
    a cycle whose ends the padding would break): one line each."""
    d = shared_file("data", "opensim-models")
    motion = d / "gait10dof18musc_walk" / "subject01_walk_IK.mot"
    assert main(["inverse", str(d / "models" / "gait10dof18musc_subject01.osim"), str(motion),
                 "--lowpass", "1e9", "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert err == (f"ocp: error: {motion}: --lowpass 1e+09 Hz: a cut-off must be below 29.4 Hz, 0.49 × "
                   "the frame rate (OpenSim's limit)\n")
    assert main(["inverse", "default", "walk", "--lowpass", "6", "--out", str(tmp_path / "b")]) == 2
    assert "the built-in motion 'walk' is smooth" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
