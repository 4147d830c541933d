"""``ocp analyze`` against OpenSim 4.6 (../shared/reference): the written
tables, read back from disk, compared with OpenSim's own tables.

Driven by OpenSim's q, q̇, q̈ (kinematics_*.sto) the comparison tests the
physics and the table layout; driven by the motion file alone it tests the
spline differentiation, which differs from OpenSim's interpolating quintic
GCV spline (bounds stated below).
"""
from __future__ import annotations

import io
import json
from contextlib import redirect_stdout

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.motion.external_loads import read_external_loads
from ocp.motion.sto import read_sto

from tests.conftest import shared_file

MODELS = ("data", "opensim-models", "models")


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _run(out, model, motion, *extra) -> str:
    buf = io.StringIO()
    with redirect_stdout(buf):
        rc = main(["analyze", str(shared_file(*MODELS, model)), str(motion), "--out", str(out),
                   *map(str, extra)])
    assert rc == 0
    return buf.getvalue()


def _tables_args(ref):
    return ("--speeds", ref / "kinematics_qdot.sto", "--accelerations", ref / "kinematics_qddot.sto")


@pytest.fixture(scope="module")
def gait2392(tmp_path_factory):
    ref = shared_file("reference", "gait2392_walk")
    grf = shared_file("data", "opensim-models", "gait2392_walk", "subject01_walk1_grf.xml")
    out = tmp_path_factory.mktemp("gait2392")
    _run(out, "gait2392_subject01_simbody.osim", ref / "kinematics_q.sto", *_tables_args(ref),
         "--external-loads", grf)
    return ref, out, grf


@pytest.fixture(scope="module")
def arm26(tmp_path_factory):
    ref = shared_file("reference", "arm26_elbow_sweep")
    out = tmp_path_factory.mktemp("arm26")
    _run(out, "arm26.osim", ref / "kinematics_q.sto", *_tables_args(ref))
    return ref, out, None


@pytest.fixture(params=["gait2392", "arm26"])
def case(request):
    return request.getfixturevalue(request.param)


def _relative_id_errors(ref_file, out_file) -> dict[str, float]:
    """RMS difference per column as a share of OpenSim's peak |τ|."""
    ref, ours = read_sto(ref_file), read_sto(out_file)
    assert ours.labels == ref.labels          # OpenSim's labels, in multibody-tree order
    assert np.max(np.abs(ours.time - ref.time)) < 1e-8
    worst = {}
    for label in ref.labels:
        r = ref.column(label)
        worst[label] = _rms(ours.column(label) - r) / np.max(np.abs(r))
    return worst


def test_inverse_dynamics_matches_opensim(case):
    ref, out, grf = case
    name = "id_with_external_loads.sto" if grf else "id_without_external_loads.sto"
    rel = _relative_id_errors(ref / name, out / "inverse_dynamics.sto")
    worst = max(rel, key=rel.get)
    # 0.5 % of each coordinate's peak is the requirement; the engine reaches the
    # 8-decimal rounding of the ID tool's file (measured ≤ 1.2e-8 of peak)
    assert rel[worst] <= 0.005, (worst, rel[worst])
    assert rel[worst] < 1e-6, (worst, rel[worst])


def test_muscle_lengths_moment_arms_and_speeds(case):
    ref, out, _ = case
    lengths, ref_lengths = read_sto(out / "muscle_tendon_length.sto"), \
        read_sto(ref / "muscle_tendon_length.sto")
    assert set(lengths.labels) == set(ref_lengths.labels)
    err = max(_rms(lengths.column(m) - ref_lengths.column(m)) for m in ref_lengths.labels)
    assert err <= 0.5e-3                                    # gait2392 0.27 mm, arm26 0.01 mm
    fd = read_sto(ref / "moment_arms_fd.sto")
    spanned = {label.split(":")[1] for label in fd.labels}
    written = {p.name[len("moment_arm_"):-len(".sto")] for p in out.glob("moment_arm_*.sto")}
    assert written == spanned                               # one file per spanned coordinate
    tables = {c: read_sto(out / f"moment_arm_{c}.sto") for c in written}
    assert all(t.labels == lengths.labels for t in tables.values())
    errors = {label: _rms(tables[label.split(":")[1]].column(label.split(":")[0]) - fd.column(label))
              for label in fd.labels}
    worst = max(errors, key=errors.get)
    assert errors[worst] <= 1e-3, (worst, errors[worst])    # gait2392 0.13 mm, arm26 0.03 mm
    speeds = read_sto(out / "muscle_tendon_lengthening_speed.sto")
    ref_speeds = read_sto(ref / "muscle_tendon_lengthening_speed_fd.sto")
    assert max(_rms(speeds.column(m) - ref_speeds.column(m)) for m in ref_speeds.labels) <= 1e-3


def test_center_of_mass_and_body_origins(case):
    ref, out, _ = case
    com, ref_com = read_sto(out / "center_of_mass.sto"), read_sto(ref / "center_of_mass.sto")
    assert com.labels == ("com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz")
    assert max(np.max(np.abs(com.column(c) - ref_com.column(c))) for c in com.labels) <= 1e-4
    origins = read_sto(out / "body_origins.sto")
    ref_origins = read_sto(ref / "body_origins_in_ground.sto")
    assert set(ref_origins.labels) <= set(origins.labels) and len(ref_origins.labels) >= 9
    assert max(np.max(np.abs(origins.column(c) - ref_origins.column(c)))
               for c in ref_origins.labels) <= 1e-9


def test_analysis_json_lists_what_was_written(case):
    ref, out, grf = case
    info = json.loads((out / "analysis.json").read_text())
    assert sorted(info["files"]) == sorted(p.name for p in out.glob("*.sto"))
    assert info["frames"] == read_sto(ref / "kinematics_q.sto").n_frames
    assert info["derivatives"]["method"] == "tables"
    assert ("zmp.sto" in info["files"]) == (grf is not None)   # arm26 has no contact points


def test_gait2392_ground_wrench_and_contacts(gait2392):
    """Without measured loads, the pelvis residual forces are the whole
    external force the motion needs: exactly the ZMP table's ground force.
    Detected contacts agree with the force plates (> 50 N) on ≥ 85 % of the
    frames (measured 91 % right, 89 % left)."""
    ref, out, grf = gait2392
    zmp = read_sto(out / "zmp.sto")
    without = read_sto(ref / "id_without_external_loads.sto")
    for a in "xyz":
        assert np.max(np.abs(zmp.column(f"ground_force_{a}") - without.column(f"pelvis_t{a}_force"))) < 1e-6
    info = json.loads((out / "analysis.json").read_text())
    applied = read_external_loads(grf).evaluate(zmp.time)
    for side, force in (("r", "ExternalForce_1"), ("l", "ExternalForce_2")):
        assert applied[force].body == f"calcn_{side}"
        loaded = applied[force].force[:, 1] > 50.0
        on = np.zeros(zmp.n_frames, bool)
        for p in info["contacts"]["phases"]:
            if p["point"].endswith(f"_{side}"):
                on |= (zmp.time >= p["t_start"] - 1e-6) & (zmp.time <= p["t_end"] + 1e-6)
        assert np.mean(on == loaded) >= 0.85, side


# ------------------------------------------------------------------ spline derivatives

def test_gait10dof_spline_derivatives(tmp_path):
    """The IK file alone (degrees): q̇, q̈ from the least-squares cubic spline
    (75 spans, one per two frames).  OpenSim's interpolating quintic passes the
    60 Hz noise into q̈; the spline does not, so the two IDs differ, most where
    q̈ of the heavy trunk and pelvis dominates.  Stated bounds (RMS, share of
    each coordinate's peak |τ|; measured in brackets): knee and ankle ≤ 4 %
    (3.0 %, 0.1 %), hips ≤ 20 % (17 %), pelvis and lumbar ≤ 35 % (31 %).  The
    difference is that noise: against the low-pass filtered ID shipped with
    the trial, the spline ID is closer than OpenSim's unfiltered one for every
    pelvis, hip and lumbar coordinate."""
    data = ("data", "opensim-models", "gait10dof18musc_walk")
    ref = shared_file("reference", "gait10dof18musc_walk")
    stdout = _run(tmp_path, "gait10dof18musc_subject01.osim", shared_file(*data, "subject01_walk_IK.mot"),
                  "--external-loads", shared_file(*data, "subject01_walk_grf.xml"), "--contacts", "none")
    assert not (tmp_path / "zmp.sto").exists()
    assert ("derivatives: cubic B-spline, 75 spans (knot spacing 0.03333 s), least squares "
            "through 151 frames (0-2.5 s)") in stdout
    rel = _relative_id_errors(ref / "id_with_external_loads.sto", tmp_path / "inverse_dynamics.sto")
    for label, share in rel.items():
        bound = 0.04 if label.startswith(("knee", "ankle")) else 0.20 if label.startswith("hip") else 0.35
        assert share <= bound, (label, share)
    ours = read_sto(tmp_path / "inverse_dynamics.sto")
    opensim = read_sto(ref / "id_with_external_loads.sto")
    filtered = read_sto(shared_file(*data, "subject01_walk_ID.sto"))
    for label in ours.labels:
        if label.startswith(("pelvis", "hip", "lumbar")):
            f = np.interp(ours.time, filtered.time, filtered.column(label))
            assert _rms(ours.column(label) - f) < _rms(opensim.column(label) - f), label
    # positions are the motion's own: lengths as with OpenSim's q
    lengths = read_sto(tmp_path / "muscle_tendon_length.sto")
    ref_lengths = read_sto(ref / "muscle_tendon_length.sto")
    assert max(_rms(lengths.column(m) - ref_lengths.column(m)) for m in ref_lengths.labels) <= 0.5e-3


def test_gait2392_spline_window_and_zmp(tmp_path):
    """The 0.5–4.0 s IK file with --t0 0.5 --t1 2.5: the spline is fitted to all
    211 rows and evaluated in the window.  With smooth derivatives the ZMP
    follows the force plates' combined centre of pressure (RMS ≤ 0.1 m in x and
    z; measured 0.07, 0.05 m) and lies within 25 mm of the support polygon on
    the median frame (measured 12 mm)."""
    data = ("data", "opensim-models", "gait2392_walk")
    grf = shared_file(*data, "subject01_walk1_grf.xml")
    stdout = _run(tmp_path, "gait2392_subject01_simbody.osim", shared_file(*data, "subject01_walk1_ik.mot"),
                  "--t0", 0.5, "--t1", 2.5, "--external-loads", grf)
    assert "105 spans (knot spacing 0.03333 s), least squares through 211 frames (0.5-4 s)" in stdout
    zmp = read_sto(tmp_path / "zmp.sto")
    assert zmp.n_frames == 121 and zmp.time[0] == 0.5 and zmp.time[-1] == 2.5
    applied = read_external_loads(grf).evaluate(zmp.time).values()
    force = sum(a.force for a in applied)
    moment = sum(np.cross(a.point, a.force) + a.torque for a in applied)
    cop_x, cop_z = moment[:, 2] / force[:, 1], -moment[:, 0] / force[:, 1]
    assert _rms(zmp.column("zmp_x") - cop_x) <= 0.1
    assert _rms(zmp.column("zmp_z") - cop_z) <= 0.1
    assert np.nanmedian(zmp.column("zmp_outside_support")) <= 0.025


def test_arm26_spline_derivatives_of_a_smooth_sweep(tmp_path):
    """The synthetic elbow sweep is smooth, so the spline's derivatives are
    close to OpenSim's: ID within 0.05 % of peak (measured 0.012 %)."""
    ref = shared_file("reference", "arm26_elbow_sweep")
    _run(tmp_path, "arm26.osim", ref / "setup" / "elbow_sweep.mot")
    rel = _relative_id_errors(ref / "id_without_external_loads.sto",
                              tmp_path / "inverse_dynamics.sto")
    assert max(rel.values()) <= 5e-4, rel
