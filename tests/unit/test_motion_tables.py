"""Motion data objects and the text readers/writers, on small hand-made files."""
import math

import ezc3d
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from ocp.errors import MotionError
from ocp.motion.c3d import read_c3d
from ocp.motion.csv_io import write_csv
from ocp.motion.external_loads import read_external_loads
from ocp.motion.sto import read_sto, write_sto
from ocp.motion.tables.coordinates import CoordinateTable
from ocp.motion.tables.markers import MarkerTable
from ocp.motion.trc import read_trc


def _table(**kw):
    t = np.linspace(0.0, 1.0, 11)
    data = np.column_stack([10 * t, np.sin(t), np.full_like(t, 0.5)])
    args = dict(time=t, labels=("hip", "knee", "pelvis_tx"), data=data, in_degrees=True,
                source="x.mot")
    args.update(kw)
    return CoordinateTable(**args)


# --------------------------------------------------------------------- CoordinateTable
def test_coordinate_table_access_and_window():
    tab = _table()
    assert tab.rate_hz == pytest.approx(10.0)
    assert tab.column("hip")[3] == pytest.approx(3.0)
    sub = tab.select(["pelvis_tx", "hip"])
    assert sub.labels == ("pelvis_tx", "hip")
    assert sub.data[5].tolist() == [0.5, 5.0]
    win = tab.window(0.2, 0.5)
    assert win.time.tolist() == pytest.approx([0.2, 0.3, 0.4, 0.5])
    with pytest.raises(ValueError):
        tab.data[0, 0] = 1.0  # read-only
    with pytest.raises(MotionError, match="'ankle', 'toe'") as err:
        tab.select(["hip", "ankle", "toe"])
    assert err.value.source == "x.mot"
    with pytest.raises(MotionError, match="no row lies in the window"):
        tab.window(3.0, 4.0)


def test_to_radians_converts_only_named_columns():
    tab = _table()
    rad = tab.to_radians(["hip", "knee", "not_in_table"])
    assert not rad.in_degrees
    assert rad.column("hip")[10] == pytest.approx(math.radians(10.0))
    assert rad.column("pelvis_tx")[0] == 0.5
    assert rad.to_radians(["hip"]) is rad  # already radians: unchanged


def test_check_finite_names_column_and_time():
    data = np.array(_table().data)
    data[4:7, 1] = np.nan
    tab = _table(data=data)
    with pytest.raises(MotionError) as err:
        tab.check_finite()
    assert err.value.where == "column knee"
    assert "t = 0.4 s, 0.5 s, 0.6 s" in err.value.what
    assert err.value.source == "x.mot"
    assert _table().check_finite() is not None


# --------------------------------------------------------------------- MarkerTable
def _markers():
    t = np.arange(50) / 100.0
    cubic = np.stack([t ** 3 - t, 2 * t ** 2 + 1, 0.5 * t], axis=1)
    pos = np.stack([cubic, cubic + 1.0], axis=1)  # (50, 2, 3)
    pos[10:13, 0] = np.nan          # short interior gap: 3 frames, bridges 0.04 s
    pos[20:40, 0] = np.nan          # long gap: 20 frames, bridges 0.21 s
    pos[0:2, 1, 2] = np.nan         # leading gap (one coordinate only)
    return MarkerTable(t, ("A", "B"), pos, 100.0, "m.trc"), cubic


def test_marker_gaps_report():
    tab, _ = _markers()
    gaps = tab.gaps()
    assert gaps["A"].missing_frames == 23
    assert gaps["A"].longest_gap_frames == 20
    assert (gaps["A"].longest_start, gaps["A"].longest_end) == (20, 39)
    assert gaps["A"].longest_span_s == pytest.approx((0.20, 0.39))
    assert gaps["B"].missing_frames == 2 and gaps["B"].longest_start == 0


def test_marker_fill_is_cubic_and_respects_the_limit():
    tab, cubic = _markers()
    filled = tab.filled(max_gap_s=0.1)
    # a cubic spline through samples of a cubic reproduces it inside the short gap
    assert np.max(np.abs(filled.positions[10:13, 0] - cubic[10:13])) < 1e-12
    assert np.isnan(filled.positions[20:40, 0]).all()       # too long: stays NaN
    assert np.isnan(filled.positions[0:2, 1, 2]).all()      # at the start: no extrapolation
    assert any("A: gap of 20 frames" in w and "max_gap_s=0.1" in w for w in filled.warnings)
    assert any("B: gap at the start" in w for w in filled.warnings)
    everything = tab.filled(max_gap_s=1.0)
    assert not np.isnan(everything.positions[:, 0]).any()


def test_marker_select_lists_missing():
    tab, _ = _markers()
    assert tab.select(["B"]).positions.shape == (50, 1, 3)
    with pytest.raises(MotionError, match="'C', 'D'"):
        tab.select(["A", "C", "D"])


# --------------------------------------------------------------------- .sto
OLD_STYLE = """\
Coordinates
version=1
nRows=3
nColumns=3
inDegrees=yes

Units are S.I. units (second, meters, Newtons, ...)

endheader
time\thip_flexion_r\tpelvis_tx
      0.00000000\t     10.50000000\t      0.61213494
      0.01666667\t     11.00000000\t      0.62000000
      0.03333333\t     11.50000000\t      0.63000000
"""

NEW_STYLE = """\
Coordinates
inDegrees=no
nColumns=9
nRows=2
DataType=double
version=3
OpenSimVersion=4.5
endheader
time\t/jointset/hip_r/hip_flexion_r/value\t/jointset/hip_r/hip_flexion_r/speed\t/jointset/knee_r/knee_angle_r/value\t/jointset/pf_r/knee_beta_r/value\t/forceset/soleus_r/activation
0.5\t0.1\t1.5\t0.5\t28.64788975654116\t0.2
0.6\t0.2\t1.6\t0.6\t34.37746770784939\t0.3
"""


def test_read_old_style_header(tmp_path):
    p = tmp_path / "ik.mot"
    p.write_text(OLD_STYLE)
    tab = read_sto(p)
    assert tab.name == "Coordinates" and tab.in_degrees
    assert tab.labels == ("hip_flexion_r", "pelvis_tx")
    assert tab.column("pelvis_tx")[0] == 0.61213494
    assert tab.time[1] == 0.01666667
    assert tab.warnings == ()
    assert "Units are S.I." in tab.metadata["comments"]


def test_read_new_style_state_paths_and_units(tmp_path):
    p = tmp_path / "states.sto"
    p.write_text(NEW_STYLE)
    tab = read_sto(p)
    assert tab.labels == ("hip_flexion_r", "knee_angle_r", "knee_beta_r",
                          "/forceset/soleus_r/activation")
    assert tab.speeds is not None and tab.speeds.labels == ("hip_flexion_r",)
    assert tab.speeds.column("hip_flexion_r").tolist() == [1.5, 1.6]
    assert tab.metadata["OpenSimVersion"] == "4.5"
    assert any("nColumns=9" in w and "6 columns" in w for w in tab.warnings)
    assert tab.suspicious_columns == ("knee_beta_r",)
    assert any("knee_beta_r equals column knee_angle_r x 180/pi" in w for w in tab.warnings)


def test_wrong_field_count_names_the_line(tmp_path):
    p = tmp_path / "bad.mot"
    p.write_text(OLD_STYLE.replace("0.62000000\n", "0.62000000\t4.0\n"))
    with pytest.raises(MotionError) as err:
        read_sto(p)
    assert err.value.where == "line 12"
    assert "4 fields, expected 3" in err.value.what


def test_missing_endheader_and_non_number(tmp_path):
    p = tmp_path / "bad.sto"
    p.write_text("name\nversion=1\ntime\tq\n0\t1\n")
    with pytest.raises(MotionError, match="endheader"):
        read_sto(p)
    p.write_text(OLD_STYLE.replace("11.00000000", "eleven"))
    with pytest.raises(MotionError, match="'eleven' is not a number") as err:
        read_sto(p)
    assert err.value.where == "line 12"
    with pytest.raises(MotionError, match="file not found"):
        read_sto(tmp_path / "none.sto")


def test_write_sto_round_trip_and_header(tmp_path):
    t = np.array([0.0, 1 / 3, 2 / 3])
    tab = CoordinateTable(t, ("a", "b"), np.array([[0.1, 1e-17], [np.pi, -2.5], [1e6 / 7, 0]]),
                          in_degrees=False, name="my motion")
    out = write_sto(tmp_path / "w.sto", tab)
    lines = out.read_text().splitlines()
    assert lines[:7] == ["my motion", "version=1", "nRows=3", "nColumns=3", "inDegrees=no",
                         "endheader", "time\ta\tb"]
    back = read_sto(out)
    assert np.array_equal(back.data, tab.data) and np.array_equal(back.time, t)
    # unit change converts only the rotational columns
    deg = read_sto(write_sto(tmp_path / "d.sto", tab, in_degrees=True, rotational=["a"]))
    assert deg.in_degrees and deg.column("a")[1] == pytest.approx(180.0)
    assert deg.column("b")[1] == -2.5
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write leaves no temp file


# --------------------------------------------------------------------- .trc
TRC = ("PathFileType  4\t(X/Y/Z)\tx.trc\n"
       "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
       "  100.0\t\t  100.0\t\t    3\t\t     2\t\t cm\t  100.0\t      1\t    3\n"
       "Frame#\tTime\tM1\t\t\tM2\t\t\t\n"
       "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n"
       "\n"
       "1\t0.00000\t1.0\t2.0\t3.0\t4.0\t5.0\t6.0\t\n"
       "2\t0.01001\t1.5\t2.5\t3.5\t\t\t\n"
       "3\t0.02000\t2.0\t3.0\t4.0\n")


def test_trc_quirks(tmp_path):
    p = tmp_path / "x.trc"
    p.write_text(TRC)
    tab = read_trc(p)
    assert tab.names == ("M1", "M2") and tab.rate_hz == 100.0 and tab.file_units == "cm"
    assert tab.time.tolist() == [0.0, 0.01001, 0.02]          # the Time column, as written
    assert tab.marker("M2")[0].tolist() == pytest.approx([0.04, 0.05, 0.06])
    assert np.isnan(tab.marker("M2")[1:]).all()                # blank and missing fields
    assert tab.marker("M1")[2].tolist() == pytest.approx([0.02, 0.03, 0.04])
    assert tab.gaps()["M2"].missing_frames == 2
    p.write_text(TRC.replace("3\t0.02000\t2.0", "3\t0.02000\t2.x"))
    with pytest.raises(MotionError, match="'2.x' is not a number") as err:
        read_trc(p)
    assert err.value.where == "line 9"


def test_trc_units_that_cannot_be_the_datas(tmp_path):
    """Millimetres under Units m: one line naming line 3 and the unit the
    values look like (a new user's subject01 walk imported at 54223 cm RMS)."""
    p = tmp_path / "x.trc"
    rows = "".join(f"{k + 1}\t{0.01 * k:.2f}\t0\t{900 + k}\t0\t120\t1700\t300\t\n" for k in range(3))
    p.write_text(TRC.split("1\t0.00000")[0].replace(" cm\t", " m\t") + rows)
    with pytest.raises(MotionError) as err:
        read_trc(p)
    assert err.value.where == "line 3" and "\n" not in str(err.value)
    assert "units 'm'" in str(err.value) and "look like mm" in str(err.value)
    assert "set Units on line 3" in str(err.value)
    p.write_text(TRC.split("1\t0.00000")[0].replace(" cm\t", " mm\t") + rows)
    assert read_trc(p).marker("M2")[0].tolist() == pytest.approx([0.12, 1.7, 0.3])


@pytest.mark.parametrize("declared, factor, looks", [
    ("cm", 1000.0, "mm"),      # millimetres under cm: 17 m
    ("mm", 1.0, "m"),          # metres under mm: 1.7 mm
    ("m", 100.0, "cm"),        # centimetres under m: 170 m
])
def test_trc_units_off_by_one_step(tmp_path, declared, factor, looks):
    """Each one-step unit mistake on a three-marker body 1.7 m tall is one
    line naming line 3 and the unit the values look like; the right unit
    reads."""
    def trc(unit):
        head = TRC.split("Frame#")[0].replace(" cm\t", f" {unit}\t").replace("     2\t", "     3\t")
        rows = "".join(f"{k + 1}\t{0.01 * k:.2f}\t" + "\t".join(
            f"{factor * v:.6g}" for v in (0, 0.9, 0, 0.1, 1.7, 0.3, 0.2, 0.05, 0.1)) + "\n" for k in range(3))
        return head + "Frame#\tTime\tA\t\t\tB\t\t\tC\t\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n" + rows
    p = tmp_path / "x.trc"
    p.write_text(trc(declared))
    with pytest.raises(MotionError) as err:
        read_trc(p)
    assert err.value.where == "line 3" and f"look like {looks}" in str(err.value)
    p.write_text(trc(looks))
    assert read_trc(p).marker("B")[0].tolist() == pytest.approx([0.1, 1.7, 0.3])



@pytest.mark.parametrize("declared, looks", [("m", "mm"), ("mm", None)])
def test_c3d_point_units_that_cannot_be_the_datas(tmp_path, declared, looks):
    """The same check on a C3D's POINT:UNITS: millimetres declared as metres
    name the unit they look like; declared right, they read (1.7 m)."""
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [100]
    c["parameters"]["POINT"]["LABELS"]["value"] = ("A", "B", "C")
    c.add_parameter("POINT", "UNITS", [declared])
    pts = np.ones((4, 3, 5))
    pts[:3] = np.array([[0, 900, 0], [100, 1700, 300], [200, 50, 100]], float).T[:, :, None]
    c["data"]["points"] = pts
    p = tmp_path / "x.c3d"
    c.write(str(p))
    if looks is None:
        assert read_c3d(p).markers.marker("B")[0].tolist() == pytest.approx([0.1, 1.7, 0.3])
        return
    with pytest.raises(MotionError) as err:
        read_c3d(p)
    assert err.value.where == "POINT:UNITS" and f"look like {looks}" in str(err.value)

# --------------------------------------------------------------------- ExternalLoads
OLD_XML = """\
<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="20302">
  <ExternalLoads name="Ex">
    <objects>
      <ExternalForce name="right">
        <isDisabled> false </isDisabled>
        <applied_to_body> calcn_r </applied_to_body>
        <force_expressed_in_body> ground </force_expressed_in_body>
        <point_expressed_in_body> ground </point_expressed_in_body>
        <force_identifier> f_v </force_identifier>
        <point_identifier> f_p </point_identifier>
        <torque_identifier> t_ </torque_identifier>
      </ExternalForce>
      <ExternalForce name="off">
        <isDisabled> true </isDisabled>
        <applied_to_body> calcn_l </applied_to_body>
        <force_identifier> f_v </force_identifier>
      </ExternalForce>
    </objects>
    <groups/>
    <datafile> grf.mot </datafile>
    <defaults><CoordinateActuator name="default"><optimal_force> 300.0 </optimal_force></CoordinateActuator></defaults>
  </ExternalLoads>
</OpenSimDocument>
"""


def _grf_file(folder):
    t = np.linspace(0.0, 1.0, 21)
    cols = {"f_vx": 3 * t ** 3 - t, "f_vy": 700 + 10 * t, "f_vz": np.cos(3 * t),
            "f_px": t, "f_py": 0 * t, "f_pz": t ** 2, "t_x": 0 * t, "t_y": np.sin(t),
            "t_z": 0 * t}
    tab = CoordinateTable(t, tuple(cols), np.column_stack(list(cols.values())), in_degrees=True,
                          name="grf")
    write_sto(folder / "grf.mot", tab)
    return tab


def test_external_loads_old_format_and_spline(tmp_path):
    data = _grf_file(tmp_path)
    (tmp_path / "loads.xml").write_text(OLD_XML)
    loads = read_external_loads(tmp_path / "loads.xml")
    assert [f.name for f in loads.forces] == ["right", "off"]
    assert loads.forces[0].applied_to_body == "calcn_r" and loads.forces[1].applies_force is False
    times = np.array([0.0, 0.123, 0.5, 0.987, 1.0])
    applied = loads.evaluate(times)
    assert list(applied) == ["right"]                      # disabled force left out
    right = applied["right"]
    spline = CubicSpline(data.time, data.data, axis=0, bc_type="natural")(times)
    assert np.max(np.abs(right.force - spline[:, 0:3])) < 1e-12
    assert right.force[:, 1] == pytest.approx(700 + 10 * times, abs=1e-9)  # linear: exact
    assert np.max(np.abs(right.torque[:, 1] - np.sin(times))) < 1e-4
    assert right.body == "calcn_r" and right.force_frame == "ground"
    with pytest.raises(MotionError, match="outside the force data"):
        loads.evaluate([1.5])


def test_external_loads_errors(tmp_path):
    _grf_file(tmp_path)
    p = tmp_path / "loads.xml"
    p.write_text(OLD_XML.replace("<isDisabled> false </isDisabled>", "<colour>red</colour>"))
    with pytest.raises(MotionError, match="unknown element <colour>") as err:
        read_external_loads(p)
    assert err.value.where == "ExternalForce right"
    p.write_text(OLD_XML.replace("<torque_identifier> t_ </torque_identifier>",
                                 "<torque_identifier> m_ </torque_identifier>"))
    with pytest.raises(MotionError, match="torque_identifier 'm_' matches 0"):
        read_external_loads(p)
    p.write_text(OLD_XML.replace("grf.mot", "elsewhere/grf.mot"))
    with pytest.raises(MotionError, match="relative to the .xml's folder"):
        read_external_loads(p)


# --------------------------------------------------------------------- CSV
def test_csv_writer(tmp_path):
    tab, _ = _markers()
    text = write_csv(tmp_path / "m.csv", tab).read_text().splitlines()
    assert text[0] == "time,A_x,A_y,A_z,B_x,B_y,B_z"
    assert text[11].split(",")[1] == ""           # NaN → empty field
    assert float(text[1].split(",")[2]) == 1.0
    coords = write_csv(tmp_path / "c.csv", _table()).read_text().splitlines()
    assert coords[0] == "time,hip,knee,pelvis_tx" and len(coords) == 12
