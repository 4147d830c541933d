"""`ocp motion export --whole-clip`: a converted window written back onto its
source rig and spliced into the whole clip — the Bandai kick through a real
`ocp convert` (BVH), the CMU 10_01 kick through AMC — re-imported, it is the
converted motion; outside the window it is the source, bit for bit.  The AMC
writer round-trips; bad input is one line with exit 2."""
import json

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.model import load_model
from ocp.motion.asf_amc import format_amc, read_amc, read_asf, write_amc
from ocp.motion.bvh import read_bvh
from ocp.motion.capture_window import (CLIP_KEY, SHIFT_KEY, WINDOW_KEY, off_ground,
                                       recorded_window)
from ocp.motion.coordinates import rotational_coordinates
from ocp.motion.sto import read_sto, write_sto
from tests.conftest import shared_file

BANDAI = ("data", "bandai-namco-NC", "dataset-1_kick_normal_001.bvh")
CMU_AMC, CMU_ASF = ("data", "cmu-soccer-kick", "10_01.amc"), ("data", "cmu-soccer-kick", "10.asf")


def _run(capsys, argv):
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out.strip().splitlines(), out.err.strip().splitlines()


def _ocp_keys(table):
    return {k: v for k, v in table.metadata.items() if k.startswith("ocp_")}


def _quiet(argv):
    assert main([str(a) for a in argv]) == 0, argv


@pytest.fixture(scope="module")
def bandai_run(tmp_path_factory):
    """The Bandai kick's 1.0–1.6 s imported and converted for real (about
    20 s on an idle core): its motion.mot records the window, the clip and
    the 4.6 cm the capture was lowered onto the ground plane."""
    d = tmp_path_factory.mktemp("bandai")
    bvh = shared_file(*BANDAI)
    _quiet(["motion", "import", bvh, "--model", "default", "--t0", "1.0", "--t1", "1.6",
            "-o", d / "k.mot"])
    _quiet(["convert", "default", d / "k.mot", "--out", d / "run"])
    return bvh, d


def _reimport(src, out, first, n, dt, tmp, extra=()):
    """`ocp motion import` of the written file over its written window."""
    t0, t1 = first * dt, (first + n - 1) * dt
    _quiet(["motion", "import", out, *extra, "--model", "default", "--t0", t0 - dt / 4,
            "--t1", t1 + dt / 4, "-o", tmp / "re.mot"])
    return read_sto(tmp / "re.mot")


def _errors(expected, times, re, model, skip=()):
    """Per coordinate: RMS of re-import − expected (degrees, metres), the
    expected table sampled at the written frames (the motion's own span
    from its first to its last instant, one written frame per source frame
    time, as apply_to_source samples it)."""
    rot = set(rotational_coordinates(model))
    tc = times[0] + (re.time - re.time[0]) / (re.time[-1] - re.time[0]) * (times[-1] - times[0])
    out = {}
    for k, c in enumerate(model.independent_coordinates):
        if c in skip:
            continue
        d = re.data[:, re.labels.index(c)] - np.interp(tc, times, expected[:, k])
        if c in rot:
            d = (d + 180.0) % 360.0 - 180.0
        out[c] = float(np.sqrt(np.mean(d ** 2)))
    return out, rot


def test_bandai_converted_window_spliced_into_the_whole_clip(bandai_run, tmp_path, capsys):
    bvh, d = bandai_run
    motion = d / "run" / "motion.mot"
    conv = read_sto(motion)
    record = recorded_window(conv.metadata, motion)
    assert record.t0 == pytest.approx(1.0, abs=1e-5) and record.t1 == pytest.approx(1.6, abs=1e-5)
    assert (record.frames, record.frame_time) == (358, 0.0333333)
    assert record.shift_m < -0.02                           # lowered onto the plane
    problem = json.loads((d / "run" / "problem.json").read_text())
    assert problem["capture_window"][WINDOW_KEY] == conv.metadata[WINDOW_KEY]

    out = tmp_path / "whole.bvh"
    rc, lines, err = _run(capsys, ["motion", "export", motion, "--model", "default",
                                   "--source", bvh, "--whole-clip", "-o", out, "--json"])
    assert rc == 0 and err == []
    summary = json.loads(lines[-1])
    assert summary["window_from"] == "the motion's record" and summary["whole_clip"]
    first, last = summary["window_frames"]
    assert (first, last) == (30, 48)

    src, back = read_bvh(bvh), read_bvh(out)
    n = back.n_frames - src.n_frames + (last - first + 1)    # frames written in the window
    assert summary["frames"] == back.n_frames and back.frame_time == src.frame_time
    # outside the window: the source's frames, to the last printed digit
    assert np.array_equal(back.frames[:first], src.frames[:first])
    assert np.array_equal(back.frames[first + n:], src.frames[last + 1:])
    # the seams: the window's first and last frames as close to the capture as
    # its middle (the ends goal of a window cut from a clip, weights.ends): the
    # largest joint orientation change per written frame
    assert n == last - first + 1
    Ra, Rb = src.joint_rotations()[first:last + 1], back.joint_rotations()[first:first + n]
    cos = (np.einsum("fjik,fjik->fj", Ra, Rb) - 1.0) / 2.0
    per_frame = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max(axis=1)
    middle = float(np.median(per_frame[1:-1]))
    assert max(per_frame[0], per_frame[-1], *summary["seam_deg"]) < 0.5 * middle, \
        (per_frame[[0, -1]], summary["seam_deg"], middle)

    # re-imported over the written window: the converted motion, put back
    # where the capture was (the floor shift undone)
    model = load_model("default")
    cols = [conv.labels.index(c) for c in model.independent_coordinates]
    expected = off_ground(model, conv.time, conv.data[:, cols], record)
    re = _reimport(bvh, out, first, n, src.frame_time, tmp_path)
    # the Bandai mapping has no toe-tip target: an import cannot see mtp (checked below)
    rms, rot = _errors(expected, conv.time, re, model, skip=("mtp_angle_l", "mtp_angle_r"))
    worst = max((v, c) for c, v in rms.items() if c in rot)
    with capsys.disabled():
        print(f"\nBandai converted window re-imported: worst RMS {worst[1]} {worst[0]:.3f} deg; "
              f"translations {max(v for c, v in rms.items() if c not in rot) * 1000:.2f} mm; "
              f"seams {summary['seam_deg']} deg, {summary['seam_m']} m")
    assert worst[0] < 1.0
    assert all(v < 0.005 for c, v in rms.items() if c not in rot)
    # the toes: the written Toes joint turns from its captured pose by the change of mtp
    sk = src.skeleton
    ref = read_sto(d / "k.mot")
    for side in "lr":
        toes, foot = sk.index(f"Toes_{side.upper()}"), sk.index(f"Foot_{side.upper()}")
        rel = lambda m: np.einsum("nji,njk->nik", m.joint_rotations()[:, foot],   # noqa: E731
                                  m.joint_rotations()[:, toes])
        a, b = rel(src)[first:last + 1], rel(back)[first:first + n]
        turn = np.degrees(np.arccos(np.clip((np.einsum("nij,nij->n", a, b) - 1) / 2, -1, 1)))
        mtp = np.interp(conv.time[0] + np.linspace(0.0, 1.0, n) * (conv.time[-1] - conv.time[0]), conv.time,
                        conv.data[:, conv.labels.index(f"mtp_angle_{side}")])
        assert n == last - first + 1
        change = np.abs(mtp - ref.data[:, ref.labels.index(f"mtp_angle_{side}")])
        # (to 0.15° + 10 %: the capture is resampled by normalised time, the
        # converted duration being 0.599 s for the window's 0.600 s)
        assert np.allclose(turn, change, rtol=0.1, atol=0.15), (side, turn, change)

    # --blend: the seams cross-fade from the capture over 0.1 s (3 frames)
    blended = tmp_path / "blended.bvh"
    rc, lines, _ = _run(capsys, ["motion", "export", motion, "--model", "default", "--source", bvh,
                                 "--whole-clip", "--blend", "0.1", "-o", blended, "--json"])
    assert rc == 0 and json.loads(lines[-1])["blend_frames"] == 3
    bl = read_bvh(blended)
    assert np.array_equal(bl.frames[:first], src.frames[:first])
    assert np.array_equal(bl.frames[first + n:], src.frames[last + 1:])
    assert np.array_equal(bl.frames[first + 3:first + n - 3], back.frames[first + 3:first + n - 3])
    driven = [sk.index(j) for j in summary["driven_joints"]]

    def step(m, i):      # largest driven-joint turn from frame i - 1 to frame i (deg)
        R = m.joint_rotations()[:, driven]
        c = (np.einsum("jik,jik->j", R[i - 1], R[i]) - 1) / 2
        return float(np.degrees(np.arccos(np.clip(c, -1, 1))).max())

    for i in (first, first + n):
        with capsys.disabled():
            print(f"seam at frame {i}: step {step(back, i):.2f} deg spliced, "
                  f"{step(bl, i):.2f} deg blended, {step(src, i):.2f} deg in the capture")
        assert step(bl, i) < step(back, i)


@pytest.fixture(scope="module")
def cmu_import(tmp_path_factory):
    """The CMU 10_01 kick's 4.81–5.84 s imported (the built-in kick's window)."""
    d = tmp_path_factory.mktemp("cmu")
    amc, asf = shared_file(*CMU_AMC), shared_file(*CMU_ASF)
    _quiet(["motion", "import", amc, "--skeleton", asf, "--model", "default", "--t0", "4.81",
            "--t1", "5.84", "-o", d / "k.mot"])
    return amc, asf, d


def test_cmu_window_through_amc(cmu_import, tmp_path, capsys):
    """A converted CMU window — here a documented edit of the import (the
    right hip flexed 10°, the knee bent 15° more, the ankle 8°, a sin² bump
    that vanishes at the window's ends) — written as AMC on the whole clip."""
    amc, asf, d = cmu_import
    tab = read_sto(d / "k.mot")
    data = np.array(tab.data)
    t = tab.time
    bump = np.sin(np.pi * (t - t[0]) / (t[-1] - t[0])) ** 2
    for c, a in (("hip_flexion_r", 10.0), ("knee_angle_r", -15.0), ("ankle_angle_r", 8.0)):
        data[:, tab.labels.index(c)] += a * bump
    edited = tmp_path / "edited.mot"
    write_sto(edited, type(tab)(t, tab.labels, data, in_degrees=True), metadata=_ocp_keys(tab))
    assert tab.metadata[CLIP_KEY] == "801 0.008333333333333333" and SHIFT_KEY not in tab.metadata

    out = tmp_path / "whole.amc"
    rc, lines, err = _run(capsys, ["motion", "export", edited, "--model", "default", "--source", amc,
                                   "--skeleton", asf, "--whole-clip", "-o", out, "--json"])
    assert rc == 0 and err == []
    summary = json.loads(lines[-1])
    assert summary["format"] == "amc" and summary["frames"] == 801
    assert set(summary["driven_joints"]) >= {"root", "rfemur", "rtibia", "rfoot", "lowerback"}
    first, last = summary["window_frames"]
    assert (first, last) == (578, 700)
    sk = read_asf(asf)
    src, back = read_amc(amc, sk), read_amc(out, sk)
    assert back.warnings == () and back.n_frames == src.n_frames
    assert np.array_equal(back.frames[:first], src.frames[:first])
    assert np.array_equal(back.frames[last + 1:], src.frames[last + 1:])
    assert np.abs(back.frames[first:last + 1] - src.frames[first:last + 1]).max() > 5.0
    assert max(summary["seam_deg"]) < 1e-3          # the edit vanishes at the ends

    model = load_model("default")
    re = _reimport(amc, out, first, last - first + 1, src.frame_time, tmp_path,
                   extra=("--skeleton", asf))
    cols = [tab.labels.index(c) for c in model.independent_coordinates]
    rms, rot = _errors(data[:, cols], t, re, model)
    worst = max((v, c) for c, v in rms.items() if c in rot)
    edited_from = {c: float(np.sqrt(np.mean((re.data[:, re.labels.index(c)]
                                             - tab.data[:, tab.labels.index(c)]) ** 2)))
                   for c in ("hip_flexion_r", "knee_angle_r")}
    with capsys.disabled():
        print(f"\nCMU edited window through AMC re-imported: worst RMS {worst[1]} {worst[0]:.3f} "
              f"deg; from the unedited import {edited_from}")
    assert worst[0] < 1.0
    assert all(v < 0.005 for c, v in rms.items() if c not in rot)
    assert all(v > 5.0 for v in edited_from.values())     # the edit is what was written


def test_amc_round_trip_is_exact(tmp_path):
    sk = read_asf(shared_file(*CMU_ASF))
    motion = read_amc(shared_file(*CMU_AMC), sk)
    path = write_amc(tmp_path / "again.amc", motion)
    again = read_amc(path, sk)
    assert again.warnings == () and again.n_frames == motion.n_frames == 801
    assert np.array_equal(again.frames, motion.frames)
    text = path.read_text()
    assert text.splitlines()[1:4] == [":FULLY-SPECIFIED", ":DEGREES", "1"]
    assert format_amc(again) == text.replace(str(shared_file(*CMU_AMC)), str(path))


def _one_line(capsys, argv, out):
    rc, lines, err = _run(capsys, argv)
    assert rc == 2 and lines == [] and len(err) == 1, (rc, lines, err)
    assert not out.exists()
    assert [p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")] == []
    return err[0]


def test_bad_input_is_one_line(bandai_run, cmu_import, tmp_path, capsys):
    bvh, d = bandai_run
    amc, asf, c = cmu_import
    motion = d / "run" / "motion.mot"
    walk = shared_file("data", "bandai-namco-NC", "dataset-1_walk_normal_001.bvh")
    out_bvh, out_amc = tmp_path / "x.bvh", tmp_path / "x.amc"
    base = ["motion", "export", motion, "--model", "default"]
    # another clip than the record says (same rig, 195 frames)
    line = _one_line(capsys, base + ["--source", walk, "--whole-clip", "-o", out_bvh], out_bvh)
    assert line == (f"ocp: error: {walk}: has 195 frames at 30 Hz, but motion.mot was cut from a "
                    "clip of 358 frames at 30 Hz; give the source it was imported from")
    # the same without --whole-clip: the window's undriven joints would come from the walk
    line = _one_line(capsys, base + ["--source", walk, "-o", out_bvh], out_bvh)
    assert line.startswith(f"ocp: error: {walk}: has 195 frames at 30 Hz, but motion.mot was cut from")
    # an .amc without its skeleton
    line = _one_line(capsys, ["motion", "export", c / "k.mot", "--model", "default",
                              "--source", amc, "-o", out_amc], out_amc)
    assert line == f"ocp: error: {amc}: an .amc source needs --skeleton, its ASF file"
    # a window outside the clip (11.9 s)
    line = _one_line(capsys, base + ["--source", bvh, "--t0", "20", "--t1", "21", "-o", out_bvh],
                     out_bvh)
    assert line.startswith(f"ocp: error: {bvh}: the window 20–21 s lies outside the clip (0–11.9")
    # a window that ends before it starts, --blend without --whole-clip, a BVH for .amc
    line = _one_line(capsys, base + ["--source", bvh, "--t0", "2", "--t1", "1", "-o", out_bvh],
                     out_bvh)
    assert line == f"ocp: error: {bvh}: the window ends (1 s) before it starts (2 s)"
    line = _one_line(capsys, base + ["--source", bvh, "--blend", "0.1", "-o", out_bvh], out_bvh)
    assert line == f"ocp: error: {out_bvh}: --blend cross-fades the seams of --whole-clip; give both"
    line = _one_line(capsys, base + ["--source", bvh, "-o", out_amc], out_amc)
    assert line == f"ocp: error: {bvh}: is a BVH motion: it is written back as .bvh (-o OUT.bvh)"
    # a broken record is named by its key
    tab = read_sto(motion)
    broken = tmp_path / "broken.mot"
    write_sto(broken, tab, metadata={**_ocp_keys(tab), WINDOW_KEY: "1.0 soon"})
    line = _one_line(capsys, ["motion", "export", broken, "--model", "default", "--source", bvh,
                              "-o", out_bvh], out_bvh)
    assert line == f"ocp: error: {broken}: {WINDOW_KEY}: expected 2 numbers, got '1.0 soon'"
    # nothing a user wrote is overwritten
    out_bvh.write_text("keep\n")
    rc, _, err = _run(capsys, base + ["--source", bvh, "-o", out_bvh])
    assert rc == 2 and err == [f"ocp: error: {out_bvh}: already exists; pass --overwrite to replace it"]
    assert out_bvh.read_text() == "keep\n"
