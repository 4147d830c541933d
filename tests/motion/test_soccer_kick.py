"""The built-in soccer kick (CMU 10_01): it loads from the package without
being regenerated, its provenance is recorded beside it, its contact phases
are given (no detection), and it is the demanding kick issue 13 asks for —
far higher and faster than the keyframed front kick."""
from __future__ import annotations

import json

import numpy as np
import pytest

import ocp.motion.builtin as builtin
from ocp.errors import MotionError
from ocp.model import load_model
from ocp.model.scaling import scale_model
from ocp.motion.builtin.stored import DATA_DIR, skeleton_fingerprint
from ocp.motion.contacts import contact_point_tracks
from ocp.motion.source import MotionSpec, load_capture

NAMES = ("soccer-kick", "soccer-kick-capture")
TOL_M = 0.002
#: the baseline's feet about their footprints: its phases are held by the footprint penalty
#: (as a capture's are), not pinned
SLIDE_TOL_M = 0.005
LIFT_TOL_M = 0.04


@pytest.fixture(scope="module")
def model():
    return load_model("default")


@pytest.fixture(scope="module")
def kicks(model):
    mp = pytest.MonkeyPatch()
    mp.setattr(builtin, "_make", lambda *a, **k: pytest.fail("built-in motion was regenerated"))
    try:
        yield {name: builtin.make_motion(name, model) for name in NAMES + ("front-kick",)}
    finally:
        mp.undo()


def _toe_and_hip(model, mo):
    names, pos = contact_point_tracks(model, mo.times, mo.q)
    toe = pos[:, names.index("toe_tip_r")]
    speed = np.linalg.norm(np.gradient(toe, mo.times, axis=0), axis=1)
    hip = np.degrees(mo.q[:, model.independent_coordinates.index("hip_flexion_r")])
    return toe[:, 1].max(), speed.max(), hip.max()


@pytest.mark.parametrize("name", NAMES)
def test_the_soccer_kick_is_a_stored_builtin(model, kicks, name):
    mo = kicks[name]
    doc = json.loads((DATA_DIR / f"{name}.json").read_text())
    assert name in builtin.builtin_names()
    assert doc["model_fingerprint"] == skeleton_fingerprint(model)
    assert mo.coordinates == model.independent_coordinates
    np.testing.assert_array_equal(mo.q, np.asarray(doc["q"]))
    assert 0.9 < mo.times[-1] - mo.times[0] < 1.2
    assert np.all(np.diff(mo.times) > 0)
    # the support forefoot throughout, the kicking forefoot from its touch-down: given, on the plane
    assert {(c.point, c.start) for c in mo.contacts if c.end == 1.0} >= {
        ("toe_tip_l", 0.0), ("first_metatarsal_l", 0.0), ("fifth_metatarsal_l", 0.0)}
    assert {c.point for c in mo.contacts if c.start > 0.5} == {"toe_tip_r", "first_metatarsal_r",
                                                              "fifth_metatarsal_r"}
    # footprints where the points are at each phase's middle: about the plane, never far
    assert all(-0.02 < c.footprint[1] < LIFT_TOL_M for c in mo.contacts)
    capture = load_capture(model, MotionSpec(name))
    assert capture.builtin and not capture.captured_phases and len(capture.phases) == len(mo.contacts)


def test_the_baseline_keeps_its_feet_on_their_footprints(model, kicks):
    """The feet in contact stay within 5 mm of their footprints; the toe tips' footprints
    are on the plane, the metatarsal heads' above it where the capture's are (the support
    foot stands on its toe tip and the lateral edge of its forefoot: first metatarsal head
    3.3 cm up, fifth 1.0 cm); no point goes below the plane."""
    mo = kicks["soccer-kick"]
    names, pos = contact_point_tracks(model, mo.times, mo.q)
    s = (mo.times - mo.times[0]) / (mo.times[-1] - mo.times[0])
    for c in mo.contacts:
        sel = (s >= c.start + 1e-9) & (s <= c.end)
        drift = pos[sel, names.index(c.point)] - np.array(c.footprint)
        assert np.abs(drift).max() < SLIDE_TOL_M, c.point
        if c.point.startswith("toe_tip"):
            assert abs(c.footprint[1]) < SLIDE_TOL_M, c.point
    assert pos[:, :, 1].min() > -TOL_M


def test_the_soccer_kick_is_demanding(model, kicks):
    """Toe peak (m), toe speed (m/s), hip flexion peak (°): the capture and its
    feasible baseline against the keyframed front kick (0.12 m, 3.2 m/s)."""
    front = _toe_and_hip(model, kicks["front-kick"])
    for name in NAMES:
        height, speed, hip = _toe_and_hip(model, kicks[name])
        print(name, round(height, 3), round(speed, 2), round(hip, 1), "front-kick", front)
        assert height > 0.35 > 2 * front[0]
        assert speed > 8.0 > 2 * front[1]
        assert hip > 40.0


def test_the_baseline_stays_close_to_the_capture(model, kicks):
    base, raw = kicks["soccer-kick"], kicks["soccer-kick-capture"]
    s_raw = (raw.times - raw.times[0]) / (raw.times[-1] - raw.times[0])
    s_base = (base.times - base.times[0]) / (base.times[-1] - base.times[0])
    rot = [i for i, c in enumerate(model.independent_coordinates) if model.coordinate(c).motion_type == "rotational"]
    diff = np.array([np.interp(s_raw, s_base, base.q[:, i]) - raw.q[:, i] for i in rot])
    rms = float(np.degrees(np.sqrt(np.mean(diff ** 2))))
    print("baseline vs capture, RMS over the rotational coordinates:", round(rms, 2), "deg")
    assert rms < 6.0


def test_the_provenance_is_recorded_in_the_package():
    text = (DATA_DIR / "PROVENANCE.md").read_text()
    for needed in ("soccer-kick.json", "soccer-kick-capture.json", "mocap.cs.cmu.edu", "10_01.amc",
                   "NSF EIA-0196217", "may not be resold", "tools/make_soccer_kick.py"):
        assert needed in text
    for name in NAMES:
        assert "PROVENANCE.md" in json.loads((DATA_DIR / f"{name}.json").read_text())["made_by"]


def test_another_skeleton_is_told_to_import_the_capture(model):
    other = scale_model(model, {"femur_r": (1.1, 1.1, 1.1)})
    with pytest.raises(MotionError, match="ocp motion import"):
        builtin.make_motion("soccer-kick", other)
