"""Every motion file in ../shared/data reads with the counts PROVENANCE.md declares,
values match the raw text, and ExternalLoads evaluation matches OpenSim 4.6."""
import math
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ocp.errors import MotionError
from ocp.motion.asf_amc import read_amc, read_asf
from ocp.motion.bvh import format_bvh, read_bvh
from ocp.motion.c3d import read_c3d
from ocp.motion.external_loads import read_external_loads
from ocp.motion.read import motion_info, read_motion
from ocp.motion.sto import read_sto
from ocp.motion.trc import read_trc
from tests.conftest import shared_file

OSM = "opensim-models"
MOCO3 = "opensim-core/moco_example3DWalking"
MOCO2 = "opensim-core/moco_example2DWalking"


def data(*parts):
    return shared_file("data", *parts)


# ----------------------------------------------------------------------------- .mot/.sto
# (file, rows, columns without time, rate Hz, first time, last time, inDegrees, spot checks)
STO = [
    (f"{OSM}/gait10dof18musc_walk/subject01_walk_IK.mot", 151, 10, 60, 0.0, 2.5, True,
     {"pelvis_tilt": 10.32995988, "lumbar_extension": -26.13945065}),
    (f"{OSM}/gait10dof18musc_walk/subject01_walk_grf.mot", 1501, 18, 600, 0.0, 2.5, True,
     {"ground_force_vy": 745.4661142, "1_ground_torque_z": 6.88030347}),
    (f"{OSM}/gait10dof18musc_walk/subject01_walk_ID.sto", 151, 10, 60, -5e-7, 2.5, False,
     {"pelvis_tilt_moment": 2.02122553}),
    (f"{OSM}/gait2392_walk/subject01_walk1_ik.mot", 211, 23, 60, 0.5, 4.0, True,
     {"pelvis_tilt": 4.76281529, "hip_flexion_r": 19.18693645}),
    (f"{OSM}/gait2392_walk/subject01_walk1_grf.mot", 1501, 18, 600, 0.0, 2.5, True,
     {"ground_force_vx": 101.5119767}),
    (f"{OSM}/gait2392_walk/subject01_walk1_InverseDynamics.sto", 73, 23, 60, 0.39999934,
     1.6, False, {"pelvis_tilt_moment": 19.87038755}),
    (f"{MOCO3}/coordinates.sto", 1350, 31, 1000, 0.45, 1.799, False,
     {"pelvis_tilt": 0.001606593553352076, "knee_angle_r_beta": 21.66554404}),
    (f"{MOCO3}/grf_walk.mot", 4778, 18, 2000, 0.0, 2.3885, False,
     {"ground_force_r_px": 331.7057913303967, "ground_force_l_pz": -495.9267010867398}),
    (f"{MOCO3}/id_walk.sto", 1350, 31, 1000, 0.45, 1.799, False,
     {"pelvis_tx_force": 142.61512767}),
    (f"{MOCO2}/referenceCoordinates.sto", 50, 10, None, 0.0, 0.47, False,
     {"pelvis_tilt": -0.263901172, "pelvis_ty": 0.88365423}),
    (f"{MOCO2}/referenceGRF.sto", 50, 18, None, 0.0, 0.47, False,
     {"ground_force_l_vy": 518.9919061}),
]


@pytest.fixture(scope="module")
def sto_tables():
    return {row[0]: read_sto(data(row[0])) for row in STO}


@pytest.mark.parametrize("row", STO, ids=[r[0].rsplit("/", 1)[1] for r in STO])
def test_sto_counts_and_first_row(sto_tables, row):
    name, rows, cols, rate, t0, t1, degrees, first = row
    tab = sto_tables[name]
    assert tab.n_frames == rows
    assert len(tab.labels) == cols
    assert tab.in_degrees is degrees
    assert tab.time[0] == pytest.approx(t0, abs=1e-6)
    assert tab.time[-1] == pytest.approx(t1, abs=1e-3)
    if rate is not None:
        assert tab.rate_hz == pytest.approx(rate, rel=1e-5)
    for label, value in first.items():
        assert tab.column(label)[0] == value


def test_moco_coordinates_traps(sto_tables):
    tab = sto_tables[f"{MOCO3}/coordinates.sto"]
    assert tab.metadata["nColumns"] == "40"                       # the header lies ...
    assert any("nColumns=40" in w and "32 columns" in w for w in tab.warnings)  # ... noticed
    assert tab.labels[0] == "pelvis_tilt" and tab.labels[-1] == "knee_angle_l_beta"
    assert tab.speeds is None
    assert set(tab.suspicious_columns) == {"knee_angle_r_beta", "knee_angle_l_beta"}
    # the beta columns are the knee angles in degrees
    assert tab.column("knee_angle_r_beta")[0] == pytest.approx(
        math.degrees(tab.column("knee_angle_r")[0]), abs=1e-6)
    for label in ("hip_flexion_r", "knee_angle_r", "pelvis_tx"):
        assert label not in tab.suspicious_columns


def test_ik_window_matches_reference_frames(sto_tables):
    ik = sto_tables[f"{OSM}/gait2392_walk/subject01_walk1_ik.mot"].window(0.5, 2.5)
    assert ik.n_frames == 121                                     # reference case B
    rad = ik.to_radians(["pelvis_tilt", "hip_flexion_r"])
    assert rad.column("hip_flexion_r")[0] == pytest.approx(math.radians(19.18693645))
    assert rad.column("pelvis_tx")[0] == ik.column("pelvis_tx")[0]


# ----------------------------------------------------------------------------- .trc
TRC = [  # (file, frames, markers, rate, last time, first marker, its first-row mm)
    (f"{OSM}/gait10dof18musc_walk/subject01_walk.trc", 151, 41, 60, 2.5, "R.ASIS",
     (617.247620, 1055.275020, 170.781980)),
    (f"{OSM}/gait2392_walk/subject01_walk1.trc", 151, 41, 60, 2.5, "R.ASIS",
     (617.247620, 1055.275020, 170.781980)),
    (f"{OSM}/gait2392_walk/subject01_static.trc", 300, 49, 60, 4.983, "R.ASIS",
     (608.664310, 1072.713130, 157.442150)),
    (f"{OSM}/arm26/arm26_elbow_flex.trc", 121, 3, 120, 1.0, "r_acromion",
     (-13.05452443, 839.50547557, 169.5054756)),
    (f"{MOCO3}/markers_walk.trc", 238, 41, 100, 2.37, "R.Shoulder",
     (-652.630, 1529.542, -94.520)),
]


@pytest.mark.parametrize("row", TRC, ids=[r[0].rsplit("/", 1)[1] for r in TRC])
def test_trc_counts_units_and_first_row(row):
    name, frames, markers, rate, t1, first, mm = row
    tab = read_trc(data(name))
    assert (tab.n_frames, len(tab.names), tab.rate_hz) == (frames, markers, rate)
    assert tab.file_units == "mm"
    assert tab.names[0] == first
    assert tab.time[-1] == pytest.approx(t1, abs=1e-9)
    assert np.allclose(tab.marker(first)[0], np.array(mm) / 1000.0, rtol=0, atol=1e-12)
    assert tab.warnings == ()


def test_trc_time_column_is_used_as_written():
    tab = read_trc(data(f"{OSM}/gait10dof18musc_walk/subject01_walk.trc"))
    assert tab.time[1] == 0.017 and tab.time[149] == 2.483   # not k/60


# ----------------------------------------------------------------------------- .c3d
@pytest.fixture(scope="module")
def walking2():
    return read_c3d(data("opensim-core/c3d/walking2.c3d"))


def test_c3d_markers_analog_and_plates(walking2):
    m = walking2.markers
    assert (m.n_frames, len(m.names), m.rate_hz) == (1249, 44, 250.0)
    assert m.names[:3] == ("RTH1", "RFHD", "RTH3") and m.names[-1] == "RKJC"
    assert m.time[-1] == pytest.approx(1248 / 250)
    assert m.file_units == "mm"
    # mm → m: pelvis markers at about 1 m, heel markers near the floor (Z up in this lab)
    assert 0.9 < np.nanmedian(m.marker("RASI")[:, 2]) < 1.1
    assert 0.0 < np.nanmedian(m.marker("RCAL")[:, 2]) < 0.2
    assert m.gaps()["RASI"].missing_frames == 605
    a = walking2.analog
    assert a.data.shape == (9992, 12) and a.rate_hz == 2000.0
    assert a.labels[:3] == ("Fx1", "Fy1", "Fz1") and a.labels[-1] == "Mz2"
    assert a.unit("Fz1") == "N" and a.unit("Mx2") == "Nmm"
    plates = walking2.force_platforms
    assert [p.type for p in plates] == [2, 2]
    assert plates[0].channels == ("Fx1", "Fy1", "Fz1", "Mx1", "My1", "Mz1")
    assert plates[1].channel_indices == (6, 7, 8, 9, 10, 11)
    assert np.allclose(plates[0].corners[0], [0.6646, 0.37932, 0.0], atol=1e-5)
    assert np.allclose(plates[1].origin, [0.0, 0.0, 0.05715], atol=1e-7)


def test_c3d_marker_selection():
    path = data("opensim-core/c3d/walking2.c3d")
    sel = read_c3d(path, markers=["LASI", "RASI"]).markers
    assert sel.names == ("LASI", "RASI") and sel.positions.shape == (1249, 2, 3)
    with pytest.raises(MotionError, match=r"lacks the requested marker\(s\) R\.ASIS, XYZ") as err:
        read_c3d(path, markers=["RASI", "R.ASIS", "XYZ"])
    assert err.value.source == str(path)


# ----------------------------------------------------------------------------- ExternalLoads
@pytest.mark.parametrize("case,xml", [
    ("gait10dof18musc_walk", f"{OSM}/gait10dof18musc_walk/subject01_walk_grf.xml"),
    ("gait2392_walk", f"{OSM}/gait2392_walk/subject01_walk1_grf.xml"),   # old 20302 format
])
def test_external_loads_match_opensim(case, xml):
    loads = read_external_loads(data(xml))
    assert [f.applied_to_body for f in loads.forces] == ["calcn_r", "calcn_l"]
    ref = read_sto(shared_file("reference", case, "external_loads_applied.sto"))
    applied = loads.evaluate(ref.time)
    worst = {"force": 0.0, "point": 0.0, "torque": 0.0}
    for f in loads.forces:
        for part in worst:
            expected = np.column_stack([ref.column(f"{f.name}_{part}_{c}") for c in "xyz"])
            worst[part] = max(worst[part],
                              float(np.max(np.abs(getattr(applied[f.name], part) - expected))))
    assert worst["force"] < 1e-6      # N
    assert worst["point"] < 1e-6      # m
    assert worst["torque"] < 1e-6     # N·m


def test_moco_external_loads_read():
    loads = read_external_loads(data(f"{MOCO3}/grf_walk.xml"))
    assert [f.name for f in loads.forces] == ["Right_GRF", "Left_GRF"]
    assert loads.data.n_frames == 4778
    applied = loads.evaluate([0.0])
    assert applied["Right_GRF"].point[0, 0] == pytest.approx(331.7057913303967, abs=1e-9)
    two_d = read_external_loads(data(f"{MOCO2}/referenceGRF.xml"))
    assert two_d.data.n_frames == 50


# ----------------------------------------------------------------------------- CMU ASF/AMC
CMU = {"10_01.amc": 801, "10_02.amc": 590, "10_03.amc": 362, "10_05.amc": 436}


@pytest.fixture(scope="module")
def cmu():
    skeleton = read_asf(data("cmu-soccer-kick/10.asf"))
    return skeleton, {name: read_amc(data("cmu-soccer-kick", name), skeleton) for name in CMU}


def test_cmu_counts_and_plausibility(cmu):
    skeleton, motions = cmu
    assert len(skeleton.joints) == 31 and skeleton.names[0] == "root"   # root + 30 bones
    assert skeleton.length_unit == pytest.approx(0.0254 / 0.45)
    for name, frames in CMU.items():
        m = motions[name]
        assert m.n_frames == frames and m.rate_hz == pytest.approx(120.0)
        sites, tips = m.end_site_positions()
        points = np.concatenate([m.joint_positions()[0], tips[0]])
        labels = skeleton.names + sites
        height = points[:, 1].max() - points[:, 1].min()               # +Y is up
        assert 1.4 < height < 2.0, (name, height)
        assert labels[int(np.argmax(points[:, 1]))] == "head.end"
        assert "toes" in labels[int(np.argmin(points[:, 1]))] or \
               "foot" in labels[int(np.argmin(points[:, 1]))]
        assert 0.0 < points[:, 1].min() < 0.1                          # feet near the floor


def _cmu_reference_tips(asf_text, amc_frame):
    """Bone tips by CMU's rule written out directly in world form:
    R_b = R_parent · C · M · C⁻¹,  tip_b = tip_parent + R_b · direction · length."""
    bones = {}
    for block in re.findall(r"begin(.*?)end", asf_text.split(":bonedata")[1].split(":hierarchy")[0],
                            re.S):
        fields = {ln.split()[0]: ln.split()[1:] for ln in block.strip().splitlines() if ln.split()}
        bones[fields["name"][0]] = {
            "dir": np.array(fields["direction"][:3], float),
            "len": float(fields["length"][0]),
            "C": Rotation.from_euler("ZYX", [float(a) for a in fields["axis"][:3]][::-1],
                                     degrees=True).as_matrix(),
            "dof": fields.get("dof", []),
        }
    hierarchy = asf_text.split(":hierarchy")[1].split("begin")[1].split("end")[0]
    children = {ln.split()[0]: ln.split()[1:] for ln in hierarchy.strip().splitlines()}
    scale = 0.0254 / 0.45
    root = amc_frame["root"]
    R = {"root": Rotation.from_euler("ZYX", root[3:][::-1], degrees=True).as_matrix()}
    tip = {"root": np.array(root[:3]) * scale}
    stack = ["root"]
    while stack:
        parent = stack.pop()
        for b in children.get(parent, []):
            bone = bones[b]
            angles = dict(zip(bone["dof"], amc_frame.get(b, [])))
            M = Rotation.from_euler("ZYX", [angles.get("rz", 0), angles.get("ry", 0),
                                            angles.get("rx", 0)], degrees=True).as_matrix()
            R[b] = R[parent] @ bone["C"] @ M @ bone["C"].T
            tip[b] = tip[parent] + R[b] @ (bone["dir"] * bone["len"] * scale)
            stack.append(b)
    return tip, children


def test_cmu_forward_kinematics_matches_the_definition(cmu):
    skeleton, motions = cmu
    asf_text = data("cmu-soccer-kick/10.asf").read_text()
    amc_lines = data("cmu-soccer-kick/10_01.amc").read_text().splitlines()
    m = motions["10_01.amc"]
    for frame in (0, 400):
        start = amc_lines.index(str(frame + 1))
        values = {}
        for ln in amc_lines[start + 1:]:
            if ln.strip().isdigit():
                break
            values[ln.split()[0]] = [float(v) for v in ln.split()[1:]]
        tips, children = _cmu_reference_tips(asf_text, values)
        pos = m.joint_positions()[frame]
        sites, ends = m.end_site_positions()
        for bone, expected in tips.items():
            if bone == "root":
                continue
            kids = children.get(bone)
            ours = pos[skeleton.index(kids[0])] if kids else ends[frame, sites.index(f"{bone}.end")]
            assert np.allclose(ours, expected, atol=1e-9), (frame, bone)


# ----------------------------------------------------------------------------- Bandai BVH
BANDAI = {"dataset-1_kick_normal_001.bvh": 358, "dataset-1_walk_normal_001.bvh": 195}


@pytest.fixture(scope="module")
def bandai():
    return {name: read_bvh(data("bandai-namco-NC", name)) for name in BANDAI}


def test_bandai_counts_units_and_pose(bandai):
    for name, frames in BANDAI.items():
        m = bandai[name]
        sk = m.skeleton
        assert m.n_frames == frames and m.rate_hz == pytest.approx(30.0, rel=1e-5)
        assert len(sk.joints) == 22 and all(len(j.channels) == 6 for j in sk.joints)
        assert sk.length_unit_name == "cm"                            # guessed from its size
        pos = m.joint_positions()[0]
        y = dict(zip(sk.names, pos[:, 1]))
        # joint_Root stays on the floor; the skeleton ends at the head joint (its End Site
        # has zero length), so the head joint, not the crown, is the top
        assert y["joint_Root"] == 0.0
        assert 1.25 < y["Head"] < 1.6 and max(y, key=y.get) == "Head"
        assert 0.8 < y["Hips"] < 1.0
        body = {k: v for k, v in y.items() if k != "joint_Root"}
        assert min(body, key=body.get).startswith(("Toes", "Foot"))
        assert min(body.values()) < 0.15
    walk = bandai["dataset-1_walk_normal_001.bvh"]
    assert walk.channel("Hips", "Yposition")[0] == pytest.approx(0.902704)   # raw 90.2704 cm
    assert walk.channel("Hips", "Zrotation")[0] == pytest.approx(86.4939)


def test_bandai_round_trip(bandai, tmp_path):
    for name, m in bandai.items():
        out = tmp_path / name
        out.write_text(format_bvh(m))
        back = read_bvh(out)
        assert back.skeleton.names == m.skeleton.names
        assert [j.channels for j in back.skeleton.joints] == [j.channels for j in m.skeleton.joints]
        file_units = np.abs(back.frames - m.frames) / np.where(
            [c.endswith("position") for c in m.skeleton.channel_labels], 0.01, 1.0)
        assert file_units.max() < 1e-6


# ----------------------------------------------------------------------------- dispatch
INFO = [  # (file, format, frames, rate, channel count)
    (f"{OSM}/gait10dof18musc_walk/subject01_walk.trc", "trc", 151, 60, 41),
    (f"{OSM}/gait10dof18musc_walk/subject01_walk_grf.xml", "external_loads", 1501, 600, 2),
    (f"{MOCO3}/coordinates.sto", "sto", 1350, 1000, 31),
    ("opensim-core/c3d/walking2.c3d", "c3d", 1249, 250, 44),
    ("bandai-namco-NC/dataset-1_walk_normal_001.bvh", "bvh", 195, 30, 22),
]


@pytest.mark.parametrize("row", INFO, ids=[r[1] for r in INFO])
def test_motion_info(row):
    name, fmt, frames, rate, channels = row
    info = motion_info(data(name))
    assert {"format", "frames", "rate_hz", "duration_s", "channels", "warnings"} <= set(info)
    assert (info["format"], info["frames"], len(info["channels"])) == (fmt, frames, channels)
    assert info["rate_hz"] == pytest.approx(rate, rel=1e-5)
    assert info["duration_s"] == pytest.approx((frames - 1) / rate, rel=1e-4)


def test_read_motion_amc_needs_skeleton():
    with pytest.raises(MotionError, match="needs its skeleton"):
        read_motion(data("cmu-soccer-kick/10_03.amc"))
    info = motion_info(data("cmu-soccer-kick/10_03.amc"),
                       skeleton=data("cmu-soccer-kick/10.asf"))
    assert info["frames"] == 362 and info["rate_hz"] == 120.0
