"""The capture window record (header round trip, one-line errors), the way
back off the ground plane, and the nearest angles of a joint with fewer
than three rotation dof."""
import math

import numpy as np
import pytest

from ocp.convert.options import ContactOptions, ConversionOptions
from ocp.errors import MotionError
from ocp.model import load_model
from ocp.motion.capture_window import (BELT_KEY, CLIP_KEY, PROFILE_KEY, SHIFT_KEY, WINDOW_KEY,
                                       CaptureWindow, off_ground, recorded_window)
from ocp.motion.bvh import read_bvh
from ocp.motion.floor import displaced
from ocp.motion.retarget import window
from ocp.motion.tables.skeleton_motion import SkeletonMotion, axis_rotation, euler_matrix
from ocp.motion.to_source import joint_angles
from tests.conftest import shared_file


def test_header_round_trip():
    rec = CaptureWindow(1.0333333, 2.5, 358, 1 / 30, -0.0458, (0.1, -0.02))
    assert recorded_window(rec.header()) == rec
    part = CaptureWindow(1.0333333, 2.5, 358, 1 / 30).narrowed(1.5, 2.0)
    assert (part.t0, part.t1, part.frames, part.shift_m, part.belt) == (1.5, 2.0, 358, 0.0, None)
    assert set(part.header()) == {WINDOW_KEY, CLIP_KEY}
    assert recorded_window({"other": "1"}) is None
    assert set(CaptureWindow(0.0, 1.0).header()) == {WINDOW_KEY}


def test_a_converted_motion_converted_again_keeps_the_first_moves():
    """The baseline protocol's second pass moves nothing: the record keeps
    the first conversion's shift and belt (export must still find the
    capture); a second move adds to the first, a profile takes the shift."""
    first = CaptureWindow(1.0, 3.0, 358, 1 / 30).narrowed(1.0, 3.0, shift_m=-0.045, belt=(1.15, 0.0))
    again = recorded_window(first.header()).narrowed(1.0, 2.9)
    assert (again.shift_m, again.belt, again.floor_profile) == (-0.045, (1.15, 0.0), None)
    more = again.narrowed(1.0, 2.9, shift_m=0.002, belt=(0.01, -0.02))
    assert more.shift_m == pytest.approx(-0.043) and more.belt == pytest.approx((1.16, -0.02))
    tilted = again.narrowed(1.0, 2.9, floor_profile=((1.2, 0.01), (2.5, -0.02)))
    assert tilted.shift_m == 0.0
    assert [t for t, _ in tilted.floor_profile] == [1.2, 2.5]
    assert [s for _, s in tilted.floor_profile] == pytest.approx([-0.035, -0.065])
    # off_ground takes off both a shift and a profile, should a record hold both
    model = load_model("default")
    names = list(model.independent_coordinates)
    t = np.linspace(1.0, 2.9, 20)
    q = np.zeros((t.size, len(names)))
    rec = CaptureWindow(1.0, 2.9, shift_m=0.01, floor_profile=((1.2, 0.02), (2.5, 0.02)))
    assert np.allclose(off_ground(model, t, q, rec)[:, names.index("pelvis_ty")], -0.03)
    both = tilted.narrowed(1.0, 2.9, floor_profile=((2.0, 0.001),))
    assert [t for t, _ in both.floor_profile] == [1.2, 2.0, 2.5]
    assert [s for _, s in both.floor_profile][0] == pytest.approx(-0.034)


@pytest.mark.parametrize("key, value, expected", [
    (WINDOW_KEY, "1 2 3", "expected 2 numbers, got '1 2 3'"),
    (WINDOW_KEY, "2 1", "the window ends (1 s) before it starts (2 s)"),
    (CLIP_KEY, "0 0.01", "expected a frame count and a positive frame time, got '0 0.01'"),
    (SHIFT_KEY, "nan", "expected 1 number, got 'nan'"),
    (BELT_KEY, "1", "expected 2 numbers, got '1'"),
    (PROFILE_KEY, "0.1 0.02 0.3", "expected pairs of time and shift (m), times increasing, got '0.1 0.02 0.3'"),
    (PROFILE_KEY, "0.3 0.02 0.1 0.01", "expected pairs of time and shift (m), times increasing, got "
                                       "'0.3 0.02 0.1 0.01'"),
])
def test_bad_records_name_their_key(key, value, expected):
    header = {WINDOW_KEY: "1 2", key: value}
    with pytest.raises(MotionError) as e:
        recorded_window(header, "m.mot")
    assert e.value.line() == f"m.mot: {key}: {expected}"


def test_off_ground_undoes_the_floor_shift_and_belt():
    model = load_model("default")
    names = list(model.independent_coordinates)
    t = np.linspace(2.0, 3.0, 11)
    rng = np.random.default_rng(3)
    q = rng.normal(size=(t.size, len(names)))
    rec = CaptureWindow(2.0, 3.0, shift_m=-0.046, belt=(1.15, -0.1))
    # what ocp.motion.floor.on_ground does: lowered by the shift, the belt taken out
    d = np.zeros((t.size, 3))
    d[:, 1] = rec.shift_m
    d[:, 0], d[:, 2] = -1.15 * (t - 2.0), 0.1 * (t - 2.0)
    on_plane = displaced(model, q, d)
    back = off_ground(model, t, on_plane, rec)
    assert np.allclose(back, q, atol=1e-12)
    ty = names.index("pelvis_ty")
    assert np.allclose(on_plane[:, ty] - q[:, ty], -0.046)
    assert np.array_equal(off_ground(model, t, q, CaptureWindow(2.0, 3.0)), q)   # nothing moved


@pytest.mark.parametrize("order", ["X", "Z", "XZ", "ZX", "YX", "XYZ", "ZYX"])
def test_joint_angles_exact_when_the_joint_can_make_the_rotation(order):
    rng = np.random.default_rng(len(order) * 7 + ord(order[0]))
    a = rng.uniform(-1.2, 1.2, size=(50, len(order)))
    R = euler_matrix(order, a)
    assert np.allclose(joint_angles(order, R, a + 0.3), a, atol=1e-9)
    # the 2π shift nearest to `near`
    assert np.allclose(joint_angles(order, R, a + 2 * math.pi), a + 2 * math.pi, atol=1e-9)


def test_joint_angles_nearest_rotation_with_fewer_dof():
    rng = np.random.default_rng(5)
    a = rng.uniform(-1.0, 1.0, size=(40, 2))
    tilt = axis_rotation("Y", rng.uniform(-0.1, 0.1, size=40))    # what an XZ joint cannot do
    R = euler_matrix("XZ", a) @ tilt
    got = joint_angles("XZ", R, np.zeros((40, 2)))

    def gap(b):
        d = np.einsum("nji,njk->nik", euler_matrix("XZ", b), R)
        return np.arccos(np.clip((np.trace(d, axis1=1, axis2=2) - 1) / 2, -1, 1))

    # no nearby pair of angles is closer to R
    base = gap(got)
    for step in ([1e-4, 0], [-1e-4, 0], [0, 1e-4], [0, -1e-4]):
        assert np.all(gap(got + np.array(step)) >= base - 1e-12)
    assert base.max() <= 0.1 + 1e-9
    # one axis: the closed form is the nearest angle
    R1 = axis_rotation("X", a[:, 0]) @ tilt
    one = joint_angles("X", R1, np.zeros((40, 1)))[:, 0]
    grid = one[:, None] + np.linspace(-1e-3, 1e-3, 21)[None, :]
    g = [np.arccos(np.clip((np.trace(np.einsum("nji,njk->nik", axis_rotation("X", grid[:, k]), R1),
                                     axis1=1, axis2=2) - 1) / 2, -1, 1)) for k in range(21)]
    assert np.all(np.argmin(np.array(g), axis=0) == 10)


def test_a_window_is_cut_from_its_clip_unless_it_spans_it():
    """``cut_from_clip`` decides the ends goal's default (weights.ends):
    a window inside its clip, not the whole clip, not an unknown one."""
    dt = 0.0333333
    assert CaptureWindow(1.0, 1.6, 358, dt).cut_from_clip()
    assert CaptureWindow(0.0, 357 * dt, 358, dt).cut_from_clip() is False          # the whole clip
    assert CaptureWindow(0.4 * dt, 357 * dt, 358, dt).cut_from_clip() is False     # within half a frame
    assert CaptureWindow(0.0, 300 * dt, 358, dt).cut_from_clip()                   # ends early
    assert CaptureWindow(1.0, 1.6).cut_from_clip() is False                        # clip unknown (a .mot)


def test_a_window_of_a_file_without_a_record_is_cut_from_it(tmp_path):
    """--t0/--t1 inside a coordinate file that records no clip: the file is
    its own clip, so the window is cut from it and the ends goal holds its
    seams (a new user's subject01 limp, 0.5–2.5 s of a 0.5–4.0 s file, whipped
    its ankle through 1500°/s in its first frames without it)."""
    from ocp.convert.options import WINDOW_ENDS
    from ocp.motion.source import MotionSpec, load_capture
    from ocp.motion.sto import write_sto
    from ocp.motion.tables.coordinates import CoordinateTable
    from ocp.study.jobs import ConvertJob
    from ocp.study.run import convert_problem
    model = load_model("default")
    t = np.linspace(0.5, 4.0, 351)
    names = tuple(model.independent_coordinates)
    path = tmp_path / "still.mot"
    write_sto(path, CoordinateTable(time=t, labels=names, data=np.zeros((t.size, len(names)))))
    for t0, t1, cut in ((0.5, 2.5, True), (1.0, 4.0, True), (None, None, False), (0.5, 4.0, False)):
        cap = load_capture(model, MotionSpec(str(path), t0, t1), detect=False)
        assert cap.cut_from_file is cut, (t0, t1)
    _, _, problem = convert_problem(ConvertJob(model, MotionSpec(str(path), 0.5, 2.5),
                                               options=ConversionOptions(contact=ContactOptions(airborne=True))))
    assert problem.options.weights.ends == WINDOW_ENDS


def test_a_frame_window_takes_frames_whose_printed_times_round_below_it():
    """A BVH prints its frame time rounded (0.0333333 for 1/30 s): frame 60
    lies at 1.999998 s, and ``--t0 2.0`` starts there (it started a frame
    later, at 2.0333 s, with the files' 1e-6 s time tolerance)."""
    motion = read_bvh(shared_file("data", "bandai-namco-NC", "dataset-1_kick_normal_001.bvh"))
    assert isinstance(motion, SkeletonMotion) and motion.frame_time == pytest.approx(0.0333333)
    cut = window(motion, 2.0, 2.8)
    assert cut.first_frame == 60 and cut.motion.n_frames == 25           # frames 60 … 84 (2.799997 s)
    assert window(motion, 2.01, 2.8).first_frame == 61                  # a real hundredth of a second later


def test_a_built_in_motion_stands_on_a_raised_ground():
    """contact.ground_height_m ≠ 0 on a built-in motion (it stands on y = 0):
    the motion and its footprints move onto the plane, as a capture's floor
    does (the front kick at 0.1 m stalled with its feet 10 cm under the
    ground); with floor: plane, which keeps the heights, any other plane is
    one line."""
    from ocp.motion.contacts import ContactDetection
    from ocp.motion.source import MotionSpec, load_capture
    model = load_model("default")
    flat = load_capture(model, MotionSpec("front-kick"))
    up = load_capture(model, MotionSpec("front-kick"), detection=ContactDetection(ground_height_m=0.1))
    ty = list(model.independent_coordinates).index("pelvis_ty")
    np.testing.assert_allclose(up.q[:, ty] - flat.q[:, ty], 0.1, atol=1e-12)
    others = [i for i in range(up.q.shape[1]) if i != ty]
    np.testing.assert_array_equal(up.q[:, others], flat.q[:, others])
    assert [p.footprint[1] - f.footprint[1] for p, f in zip(up.phases, flat.phases)] == pytest.approx(
        [0.1] * len(flat.phases))
    assert any("raised by 0.1 m" in n for n in up.notes)
    for h in (0.5, 0.05):            # beyond and within a capture's floor tolerance
        with pytest.raises(MotionError, match=f"stands on y = 0 and the ground plane is at y = {h:g} m"):
            load_capture(model, MotionSpec("front-kick"), detection=ContactDetection(ground_height_m=h),
                         move_floor=False)
