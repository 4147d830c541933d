"""The capture's floor on a body, the move onto the ground plane, the
floating body refused, a treadmill's belt taken out."""
import numpy as np
import pytest

from ocp.errors import MotionError
from ocp.model import load_model
from ocp.motion.builtin import make_motion
from ocp.motion.contacts import ContactDetection, contact_point_tracks, detect_contact_phases, fit_ground
from ocp.motion.floor import on_ground, to_lab


@pytest.fixture(scope="module")
def walk():
    model = load_model("default")
    mo = make_motion("walk", model)
    names = list(model.independent_coordinates)
    q = np.column_stack([mo.q[:, list(mo.coordinates).index(n)] for n in names])
    return model, np.asarray(mo.times, float), q, names


def _shift(q, names, col, d):
    out = q.copy()
    out[:, names.index(col)] += d
    return out


def test_floor_of_a_grounded_walk_is_the_plane(walk):
    model, t, q, _ = walk
    fit = fit_ground(model, t, q)
    assert abs(fit.offset_m) < 0.005 and fit.belt is None


def test_a_capture_4cm_high_is_lowered_onto_the_plane(walk):
    model, t, q, names = walk
    high = _shift(q, names, "pelvis_ty", 0.04)
    g = on_ground(model, t, high)
    base = fit_ground(model, t, q).floor_m
    assert g.fit.floor_m == pytest.approx(base + 0.04, abs=1e-9)
    assert g.shift_m == pytest.approx(-(base + 0.04), abs=1e-9)
    assert np.allclose(g.q[:, names.index("pelvis_ty")], q[:, names.index("pelvis_ty")] - base, atol=1e-9)
    # detection relative to the capture's floor finds the same phases at either height
    a = detect_contact_phases(model, t, q)
    b = detect_contact_phases(model, t, high)
    assert [(p.point, p.t_start, p.t_end) for p in a] == [(p.point, p.t_start, p.t_end) for p in b]
    assert all(p.footprint[1] == pytest.approx(base + 0.04) for p in b)


def test_a_floating_body_is_one_line_unless_airborne(walk):
    model, t, q, names = walk
    up = _shift(q, names, "pelvis_ty", 1.0)
    with pytest.raises(MotionError) as e:
        fit_ground(model, t, up, source="float.mot")
    line = e.value.line()
    assert "\n" not in line and "float.mot" in line and "+1.0" in line and "airborne" in line
    fit = fit_ground(model, t, up, ContactDetection(airborne=True))
    assert detect_contact_phases(model, t, up, ContactDetection(airborne=True)) == []
    assert fit.floor_m is not None     # measured, not used


def test_a_treadmill_walk_is_seen_from_the_belt(walk):
    model, t, q, names = walk
    tx = names.index("pelvis_tx")
    on_belt = q.copy()                      # the walk on a belt moving at -1.2 m/s along x
    on_belt[:, tx] += -1.2 * (t - t[0])
    g = on_ground(model, t, on_belt)
    assert g.belt == pytest.approx((-1.2, 0.0), abs=0.05)
    # seen from the belt: the walk as captured over fixed ground, but for the belt's error
    err = g.belt[0] + 1.2
    assert np.allclose(g.q[:, tx], q[:, tx] - err * (t - t[0]), atol=1e-9)
    assert len(detect_contact_phases(model, t, g.q)) == len(detect_contact_phases(model, t, q))
    back = to_lab(model, t, g.q, g.belt, float(t[0]))
    assert np.allclose(back[:, tx], on_belt[:, tx], atol=1e-9)


def test_a_foot_on_its_edge_has_its_other_side_in_the_air(walk):
    """The right foot rolled 25° (subtalar) through the walk stands on one
    edge: the points of that foot more than 2 cm above its lowest point are
    not on the ground, though within 2 cm of the floor; the left foot's
    phases are unchanged."""
    from ocp.motion.contacts import limbs

    model, t, q, names = walk
    rolled = _shift(q, names, "subtalar_angle_r", np.radians(25.0))
    pnames, pos = contact_point_tracks(model, t, rolled)
    fit = fit_ground(model, t, rolled)
    h = pos[:, :, 1] - fit.floor_m
    right = limbs(model, pnames) == limbs(model, pnames)[pnames.index("heel_medial_r")]
    lowest = h[:, right].min(axis=1, keepdims=True)
    raised = (h < 0.02) & (h - lowest > 0.025) & right          # near the floor, well above its edge
    assert raised.sum() >= 10                                    # the case arises
    phases = detect_contact_phases(model, t, rolled)
    inside = np.zeros_like(raised)
    for p in phases:
        inside[(t >= p.t_start) & (t <= p.t_end), pnames.index(p.point)] = True
    assert not (inside & raised).any()
    assert any(p.point.endswith("_r") for p in phases)          # the edge itself stands
    left = [(p.point, p.t_start, p.t_end) for p in phases if p.point.endswith("_l")]
    assert left == [(p.point, p.t_start, p.t_end) for p in detect_contact_phases(model, t, q)
                    if p.point.endswith("_l")]


def test_a_floor_that_drifts_is_levelled_stance_by_stance(walk):
    """A capture whose floor rises 5 cm over the cycle (a drifting rig, a
    tilted lab floor): one shift cannot put both stances on the plane; a
    smooth shift through the stances does, the record carries it, and
    off_ground takes it off again (a converted motion of another duration
    too)."""
    from ocp.motion.capture_window import CaptureWindow, off_ground, recorded_window
    model, t, q, names = walk
    assert on_ground(model, t, q).profile is None          # level: one shift
    ty = names.index("pelvis_ty")
    drift = 0.05 * (t - t[0]) / (t[-1] - t[0])
    tilted = _shift(q, names, "pelvis_ty", drift)
    heights = [h for _, h in fit_ground(model, t, tilted).stances]
    assert len(heights) >= 2 and max(heights) - min(heights) > 0.02
    g = on_ground(model, t, tilted)
    assert g.profile is not None and g.shift_m == 0.0 and g.floor_m == 0.0
    assert "not level" in g.notes()[0] and "\n" not in g.notes()[0]
    levelled = fit_ground(model, t, g.q).stances
    assert len(levelled) == len(heights) and all(abs(h) < 0.002 for _, h in levelled)
    # the shift's velocity is continuous, into the held ends too (their slope
    # is 0): no frame-to-frame step above 1 cm/s at 100 Hz (1 m/s²)
    v = np.gradient(g.q[:, ty] - tilted[:, ty], t)
    assert np.abs(np.diff(v)).max() < 0.01
    # an airborne motion has no stances to level
    assert on_ground(model, t, tilted, ContactDetection(airborne=True)).profile is None
    # between the stances the shift takes most of the drift off (with two knots
    # and flat ends the cubic is an S, not the drift's straight line)
    mid = (t > g.profile[0][0]) & (t < g.profile[-1][0])
    err = np.abs(g.q[mid, ty] - q[mid, ty])
    assert err.max() < 0.005 and err.max() < 0.25 * np.ptp(drift[mid])
    # the level walk's phases, to two frames (before the first stance's middle and after
    # the last's the shift is held, and what drift is there is left)
    a = detect_contact_phases(model, t, q)
    b = detect_contact_phases(model, t, g.q)
    assert [p.point for p in a] == [p.point for p in b]
    assert np.allclose([(p.t_start, p.t_end) for p in a], [(p.t_start, p.t_end) for p in b], atol=0.021)
    # the record round-trips and takes the shift off again
    rec = recorded_window(CaptureWindow(t[0], t[-1]).narrowed(t[0], t[-1], floor_profile=g.profile).header())
    assert rec.floor_profile == g.profile                 # repr: exact
    assert np.allclose(off_ground(model, t, g.q, rec), tilted, atol=1e-12)
    slower = t[0] + 1.2 * (t - t[0])                        # a conversion 20 % longer
    assert np.allclose(off_ground(model, slower, g.q, rec), tilted, atol=1e-12)


def test_a_stance_is_not_split_by_an_instant():
    """One frame not at rest, or the other foot lowest for one frame, does
    not split a stance into two knots of noisy heights; a stance shorter
    than the minimum duration is none."""
    from ocp.motion.contacts import _stances
    t = np.arange(0.0, 1.0, 0.01)
    low = np.where(t < 0.5, 0.03, 0.0)
    limb = np.where(t < 0.5, 0, 1)
    low[20], limb[70] = np.inf, 0                     # an instant not at rest; a limb flip
    st = _stances(t, low, limb, 0.1, 0.05)
    assert [round(tm, 3) for tm, _ in st] == [0.245, 0.745] and [h for _, h in st] == [0.03, 0.0]
    assert _stances(t[:4], low[:4], limb[:4], 0.1, 0.05) == ()      # 30 ms: too short
