"""The native JSON model format: exact round trips, strict reading, the default model."""
import json
import math
import struct
import time

import pytest

from ocp.errors import ModelError, OcpError
from ocp.model import load_model
from ocp.model.functions import (Constant, Linear, MultivariatePolynomial, Multiplier,
                                 NaturalCubicSpline, Polynomial, SimmSpline)
from ocp.model.native import dumps_model, load_native, loads_model, save_model
from ocp.model.store import DEFAULT_MODEL_PATH
from ocp.model.types import (Body, ConditionalPathPoint, ContactPoint, Coordinate,
                             CoordinateActuator, CoordinateCoupler, FunctionPath, GeometryPath,
                             Ignored, Joint, Marker, Model, MovingPathPoint, Muscle, Offset,
                             PathPoint, PathWrap, TransformAxis, WrapObject)

AWKWARD = (0.1 + 0.2, 5e-324, 1.7976931348623157e308, -0.0, 1 / 3, 2.0 ** -1074 * 3)


def _sample_model() -> Model:
    """A small model using every kind of element the format knows."""
    lin = Linear(1.0, 0.0)
    root = Joint("root", "FreeJoint", Offset("ground"), Offset("thigh", (0.0, 0.2, 0.0)),
                 axes=tuple(TransformAxis(k, a, (c,), lin) for k, a, c in
                            (("rotation", (1.0, 0.0, 0.0), "rx"), ("rotation", (0.0, 1.0, 0.0), "ry"),
                             ("rotation", (0.0, 0.0, 1.0), "rz"),
                             ("translation", (1.0, 0.0, 0.0), "tx"),
                             ("translation", (0.0, 1.0, 0.0), "ty"),
                             ("translation", (0.0, 0.0, 1.0), "tz"))),
                 coordinates=("rx", "ry", "rz", "tx", "ty", "tz"))
    knee = Joint("knee", "CustomJoint", Offset("thigh", (AWKWARD[0], -0.4, AWKWARD[1]), (0.1, 0.2, 0.3)),
                 Offset("shank"),
                 axes=(TransformAxis("rotation", (0.0, 0.0, 1.0), ("k",), lin),
                       TransformAxis("rotation", (1.0, 0.0, 0.0), ("k",),
                                     Multiplier(SimmSpline((0.0, 1.0, 2.0), (0.0, AWKWARD[4], 0.5)), 0.9)),
                       TransformAxis("rotation", (0.0, 1.0, 0.0), ("k",), Polynomial((0.01, -0.02, AWKWARD[5]))),
                       TransformAxis("translation", (1.0, 0.0, 0.0), ("k",),
                                     NaturalCubicSpline((-1.0, 0.0, 1.0), (0.0, 0.001, 0.0))),
                       TransformAxis("translation", (0.0, 1.0, 0.0), (), Constant(AWKWARD[3])),
                       TransformAxis("translation", (0.0, 0.0, 1.0), (), Multiplier(Constant(0.002), 1.1))),
                 coordinates=("k",))
    patella = Joint("pf", "CustomJoint", Offset("thigh"), Offset("patella"),
                    axes=(TransformAxis("rotation", (0.0, 0.0, 1.0), ("beta",), lin),),
                    coordinates=("beta",))
    coords = tuple(Coordinate(n, "root", "rotational" if n[0] == "r" else "translational")
                   for n in root.coordinates) + (
        Coordinate("k", "knee", "rotational", -0.1, (-2.0, 0.2), clamped=True, locked=False,
                   default_speed=AWKWARD[2]),
        Coordinate("beta", "pf", "coupled", 0.0, (-99999.9, 99999.9)))
    bodies = (Body("thigh", 8.0, (0.0, -0.17, 0.0), (0.1, 0.03, 0.1, 0.0, 0.001, 0.0)),
              Body("shank", 3.5, (0.0, -0.18, 0.0), (0.05, 0.005, 0.05, 0.0, 0.0, 0.0)),
              Body("patella", 0.1, (0.0, 0.0, 0.0), (1e-5, 1e-5, 1e-5, 0.0, 0.0, 0.0)))
    geometry = GeometryPath(
        points=(PathPoint("p1", "thigh", (0.01, -0.1, 0.02)),
                ConditionalPathPoint("p2", "thigh", (0.03, -0.4, 0.0), "k", (-2.6, -1.46)),
                MovingPathPoint("p3", "shank", (0.06, 0.02, 0.0),
                                x=("k", SimmSpline((-2.0, 0.0, 2.0), (0.015, 0.06, 0.057))),
                                z=("k", Constant(0.0014)))),
        wraps=(PathWrap("cyl", "hybrid", (2, 3)),))
    muscles = (
        Muscle("vas", "Thelen2003Muscle", 1000.0, 0.09, 0.15, 0.05, 10.0, geometry,
               properties=(("ActiveForceLengthCurve.minimum_value", 0.0), ("appliesForce", True),
                           ("curve", (0.0, 1.5, math.inf)), ("label", "some text"),
                           ("min_control", -math.inf))),
        Muscle("poly", "Millard2012EquilibriumMuscle", 300.0, 0.1, 0.2, 0.0, 10.0,
               FunctionPath(("k", "rx"), MultivariatePolynomial(2, 2, (0.1, 0.2, 0.3, 0.4, 0.5, AWKWARD[0]))),
               max_force_scale=0.5))
    return Model(
        name="sample", gravity=(0.0, -9.80665, 0.0), bodies=bodies, joints=(root, knee, patella),
        coordinates=coords,
        couplers=(CoordinateCoupler("pf_con", "beta", ("k",), Linear(-1.0, 0.0), 1.0),),
        muscles=muscles,
        wrap_objects=(WrapObject("cyl", "thigh", "cylinder", (0.0, -0.4, 0.0), (0.0, 0.1, 0.0),
                                 "-y", radius=0.025, length=0.1),
                      WrapObject("ell", "shank", "ellipsoid", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                 dimensions=(0.03, 0.04, 0.05), active=False)),
        actuators=(CoordinateActuator("tx_res", "tx", 100.0),
                   CoordinateActuator("k_act", "k", 50.0, -1.0, 1.0)),
        markers=(Marker("KNEE", "thigh", (0.0, -0.4, 0.05), fixed=True),),
        contact_points=(ContactPoint("heel", "shank", (0.0, -0.43, 0.0)),),
        source="line one\nline two: Delp 1990",
        ignored=(Ignored("/OpenSimDocument/Model/defaults", "template objects"),))


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def test_round_trip_is_equal_and_bit_exact():
    model = _sample_model()
    text = dumps_model(model)
    back = loads_model(text)
    assert back == model
    assert dumps_model(back) == text
    # floats survive bit for bit, including signed zero and subnormals
    ax = back.joints[1].parent.translation
    assert _bits(ax[0]) == _bits(0.1 + 0.2) and _bits(ax[2]) == _bits(5e-324)
    assert _bits(back.joints[1].axes[4].function.value) == _bits(-0.0)
    assert back.coordinate("k").default_speed == 1.7976931348623157e308
    # infinity is written as a string, never as the non-standard Infinity literal
    doc = json.loads(text)
    assert doc["actuators"][0]["min_control"] == "-inf" and doc["actuators"][0]["max_control"] == "inf"
    assert doc["muscles"][0]["properties"]["curve"] == [0.0, 1.5, "inf"]
    assert "Infinity" not in text and "NaN" not in text
    assert back.actuators[0].min_control == -math.inf
    assert dict(back.muscles[0].properties)["label"] == "some text"
    assert back.wrap_objects[1].active is False


def test_save_and_load_file(tmp_path):
    model = _sample_model()
    out = save_model(model, tmp_path / "m.json")
    assert load_native(out) == model
    assert load_model(out) == model
    assert [p.name for p in tmp_path.iterdir()] == ["m.json"]  # no temporary left behind


def _doc():
    return json.loads(dumps_model(_sample_model()))


def _error(doc) -> ModelError:
    with pytest.raises(ModelError) as info:
        loads_model(json.dumps(doc), source="bad.json")
    return info.value


def test_unknown_key_is_named_by_its_path():
    doc = _doc()
    doc["muscles"][0]["path"]["points"][1]["colour"] = "red"
    err = _error(doc)
    assert err.source == "bad.json"
    assert err.where == "muscles[0].path.points[1].colour"
    assert "unknown key" in err.what


def test_wrong_type_is_named_by_its_path():
    doc = _doc()
    doc["muscles"][0]["path"]["points"][2]["body"] = 5
    err = _error(doc)
    assert (err.where, err.what) == ("muscles[0].path.points[2].body", "expected a string, got a number")
    doc = _doc()
    doc["bodies"][1]["mass"] = "heavy"
    assert _error(doc).where == "bodies[1].mass"
    doc = _doc()
    doc["bodies"][1]["mass_center"] = [0.0, 1.0]
    assert _error(doc).where == "bodies[1].mass_center"
    doc = _doc()
    doc["coordinates"][6]["clamped"] = 1
    assert _error(doc).where == "coordinates[6].clamped"


def test_missing_references_are_named_by_their_path():
    doc = _doc()
    doc["muscles"][0]["path"]["points"][2]["body"] = "femur_x"
    err = _error(doc)
    assert err.where == "muscles[0].path.points[2].body" and "femur_x" in err.what
    doc = _doc()
    doc["muscles"][0]["path"]["wraps"][0]["wrap_object"] = "nowhere"
    assert _error(doc).where == "muscles[0].path.wraps[0].wrap_object"
    doc = _doc()
    doc["muscles"][1]["path"]["coordinates"][1] = "q9"
    assert _error(doc).where == "muscles[1].path.coordinates[1]"
    doc = _doc()
    doc["actuators"][1]["coordinate"] = "q9"
    assert _error(doc).where == "actuators[1].coordinate"
    doc = _doc()
    doc["joints"][2]["parent"]["body"] = "patella"  # a body that comes later: not a tree order
    assert _error(doc).where == "joints[2].parent.body"


def test_union_tags_and_structure_are_checked():
    doc = _doc()
    doc["joints"][1]["axes"][1]["function"]["kind"] = "gcv_spline"
    err = _error(doc)
    assert err.where == "joints[1].axes[1].function.kind" and "simm_spline" in err.what
    doc = _doc()
    del doc["bodies"][0]["inertia"]
    assert (_error(doc).where, _error(doc).what) == ("bodies[0].inertia", "missing key")
    doc = _doc()
    doc["muscles"][1]["path"]["length"]["coefficients"].pop()
    assert _error(doc).where == "muscles[1].path.length"
    doc = _doc()
    doc["coordinates"][0]["motion_type"] = "spinning"
    assert _error(doc).where == "coordinates[0].motion_type"


def test_header_errors():
    doc = _doc()
    doc["format"] = "something-else"
    assert _error(doc).where == "format"
    doc = _doc()
    doc["version"] = 2
    assert "version 1" in _error(doc).what
    with pytest.raises(ModelError) as info:
        loads_model('{"format": "ocp-model",\n "version": 1, "name": ', source="cut.json")
    assert info.value.where == "line 2:24" and "malformed JSON" in info.value.what
    text = dumps_model(_sample_model()).replace('"-inf"', "-Infinity", 1)
    with pytest.raises(ModelError, match="not allowed"):
        loads_model(text)


def test_missing_file(tmp_path):
    with pytest.raises(OcpError) as info:
        load_native(tmp_path / "absent.json")
    assert info.value.source.endswith("absent.json") and info.value.what == "file not found"
    with pytest.raises(ModelError, match="unknown model"):
        load_model(tmp_path / "model.yaml")


def test_default_model_content():
    model = load_model("default")
    assert model.name == "3DGaitModel2392"
    assert (len(model.bodies), len(model.coordinates), len(model.muscles)) == (12, 23, 92)
    assert {m.type for m in model.muscles} == {"Thelen2003Muscle"}
    # 43 muscles per leg (Delp 1990) plus the three lumbar pairs
    assert sum(m.name.endswith("_r") for m in model.muscles) == 46
    assert {m.name for m in model.muscles if m.name[:-2] in ("ercspn", "intobl", "extobl")} == {
        "ercspn_r", "ercspn_l", "intobl_r", "intobl_l", "extobl_r", "extobl_l"}
    assert model.total_mass == pytest.approx(75.1646, abs=1e-9)
    assert [c.name for c in model.contact_points] == [
        f"{n}_{s}" for s in "rl" for n in
        ("heel_medial", "heel_lateral", "first_metatarsal", "fifth_metatarsal", "toe_tip")]
    assert {c.body for c in model.contact_points} == {"calcn_r", "calcn_l", "toes_r", "toes_l"}
    for needle in ("Delp", "37(8):757-767", "Anderson F.C., Pandy M.G.", "20a888b9",
                   "CC BY 3.0", "License: Creative Commons (CCBY 3.0)"):
        assert needle in model.source


def test_default_model_loads_in_under_a_second():
    load_native(DEFAULT_MODEL_PATH)  # warm the file cache and imports
    start = time.perf_counter()
    load_native(DEFAULT_MODEL_PATH)
    assert time.perf_counter() - start < 1.0
