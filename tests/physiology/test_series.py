"""The paper's 50 kicks on the default model: a repetition series with Giat
fatigue (threshold 0.5) of the built-in front kick, performed by a body
whose right-leg muscles are at 30 % of their maximum force — the built-in
kick is mild (50 % leg strength performs it unchanged), and at 30 % its hip
flexors work above the fatigue threshold for over half the kick, so their
fatigue shows in the motion.  Ten seconds of rest follow each kick.  The transcription is coarser than the default
(knot spacing 0.12 s instead of 0.08 s) to keep the 50 solves affordable;
the properties below hold at both (docs/fatigue.md, "Repetition series").

Kill and resume: a series run by the CLI in another process is killed
(SIGKILL) after a few repetitions, resumed here, and compared with the
uninterrupted series.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ocp.body import BodyChanges, MuscleScale
from ocp.convert.options import ConversionOptions, TranscriptionOptions
from ocp.model import load_model
from ocp.motion.source import MotionSpec
from ocp.physics.fatigue import FatigueOptions
from ocp.study.jobs import ConvertJob, SeriesJob
from ocp.study.series import run_series

PROJECT = Path(__file__).resolve().parents[2]
REPETITIONS = 50
RIGHT_LEG = 0.3
KNOT_SPACING_S = 0.12
REST_S = 10.0           # between kicks: recovery balances part of the fatigue (docs/fatigue.md)
KILL_AFTER = 3          # repetitions the killed process has finished, at least
MORE = 2                # repetitions the resumed series adds after the kill


def series_job(repetitions: int = REPETITIONS) -> SeriesJob:
    options = ConversionOptions(transcription=TranscriptionOptions(knot_spacing_s=KNOT_SPACING_S))
    body = BodyChanges(muscles=(MuscleScale("right_leg", RIGHT_LEG),))
    return SeriesJob(ConvertJob(load_model("default"), MotionSpec("front-kick"), options=options, body=body),
                     FatigueOptions(threshold=0.5, rest_s=REST_S), repetitions,
                     report=tuple(sorted({1, min(20, repetitions), repetitions})))


@pytest.fixture(scope="session")
def kicks(tmp_path_factory):
    out = tmp_path_factory.mktemp("kicks") / "series"
    return run_series(series_job(), out)


def scales(rec) -> np.ndarray:
    return np.array([r["force_scale"] for r in rec.repetitions])


def test_the_fifty_kicks_run_to_completion_and_are_recorded(kicks):
    reps = kicks.repetitions
    assert [r["index"] for r in reps] == list(range(1, REPETITIONS + 1))
    assert all(r["converged"] for r in reps)
    doc = json.loads((kicks.out / "series.json").read_text())
    assert doc["complete"] and doc["done"] == REPETITIONS and doc["force_sharing"]["goal"] == "effort"
    # the run folders of the reported repetitions, and only those
    assert sorted(p.name for p in kicks.out.glob("rep-*")) == ["rep-001", "rep-020", "rep-050"]
    assert [r["index"] for r in doc["repetitions"] if "run" in r] == [1, 20, 50]
    for name in ("rep-001", "rep-020", "rep-050"):
        assert (kicks.out / name / "metrics.json").exists()
    # each run folder records the scales it was solved with: body × fatigue
    problem = json.loads((kicks.out / "rep-050" / "problem.json").read_text())
    k = kicks.muscles.index("psoas_r")
    assert problem["muscle_force_scale"]["psoas_r"] == pytest.approx(RIGHT_LEG * reps[-1]["force_scale"][k])


def test_the_kicking_toe_rises_less_after_20_and_50_kicks(kicks):
    toe = {r["index"]: r["peak_toe_height_m"] for r in kicks.repetitions}
    assert {r["peak_toe_point"] for r in kicks.repetitions} == {"toe_tip_r"}
    # visibly: at least 5 mm lower at each step (measured: docs/fatigue.md)
    assert toe[50] < toe[20] - 0.005 < toe[1] - 0.01


def test_the_fatigued_muscles_force_scales_fall_monotonically(kicks):
    s = np.vstack([scales(kicks), kicks.force_scale])       # at each start, and after the last
    # The muscles the kicks fatigue: below 0.8 after 50.
    fatigued = s[-1] < 0.8
    assert fatigued.sum() >= 5
    names = {kicks.muscles[k] for k in np.flatnonzero(fatigued)}
    assert {"psoas_r", "iliacus_r"} <= names                 # the kick's hip flexors
    assert s[-1][kicks.muscles.index("psoas_r")] < 0.5
    # Giat: fatigue is the fall of pH, and the scale is f_pH^N(pH)
    ph = np.vstack([[r["state"] for r in kicks.repetitions], kicks.state])
    # The hip flexors carry the kick in every repetition: they fall at each.
    flexors = [kicks.muscles.index(m) for m in ("psoas_r", "iliacus_r")]
    assert np.all(np.diff(s[:, flexors], axis=0) <= 0.0)
    assert np.all(np.diff(ph[:, flexors], axis=0) <= 0.0)
    # A muscle whose share of a kick falls recovers in the rest after it, as
    # Giat's recovery curve says (quad_fem_r, at 0.86, regains up to 0.003 in
    # a few repetitions; docs/fatigue.md); how much the others' shares move
    # between two repetitions depends on where each solve stops, so for them
    # the property is the fall over the series, with a rise in any one
    # repetition far below the fall of one kick (~1e-2 at the end).
    rises = np.diff(s[:, fatigued], axis=0)
    assert rises.max() < 1e-3
    assert np.all(s[-1, fatigued] < s[20, fatigued]) and np.all(s[20, fatigued] < s[0, fatigued])
    assert np.all(s[0] == 1.0)


def test_a_killed_series_resumes_to_the_uninterrupted_result(kicks, tmp_path):
    """The checkpoint holds the exact float64 fatigue state and warm start
    the uninterrupted series passes on in memory, so the resumed series
    makes the same solves on the same inputs; the tolerance (1e-9
    relative) only allows for rounding that might differ between the two
    processes, far below the change one repetition makes (~1e-3)."""
    out = tmp_path / "series"
    (tmp_path / "options.yaml").write_text(f"transcription:\n  knot_spacing_s: {KNOT_SPACING_S}\n")
    cmd = [sys.executable, "-m", "ocp", "series", "default", "front-kick", "-n", str(REPETITIONS),
           "--threshold", "0.5", "--rest", str(REST_S), "--muscle-scale", f"right_leg={RIGHT_LEG}",
           "--report", ",".join(map(str, series_job().report)),
           "--options", str(tmp_path / "options.yaml"), "-o", str(out)]
    proc = subprocess.Popen(cmd, cwd=PROJECT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    done = 0
    try:
        deadline = time.monotonic() + 900
        while done < KILL_AFTER:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "the series did not get going"
            time.sleep(0.2)
            try:
                done = json.loads((out / "series.json").read_text())["done"]
            except (FileNotFoundError, ValueError):
                pass
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
    killed_at = json.loads((out / "series.json").read_text())["done"]
    assert killed_at >= KILL_AFTER

    m = killed_at + MORE
    rec = run_series(series_job(m), out, resume=True)
    assert rec.resumed_after == killed_at
    assert [r["index"] for r in rec.repetitions] == list(range(1, m + 1))
    ref = kicks.repetitions
    for r, q in zip(rec.repetitions, ref[:m]):
        assert r["objective"] == pytest.approx(q["objective"], rel=1e-9, abs=1e-15)
        np.testing.assert_allclose(r["force_scale"], q["force_scale"], rtol=1e-9, atol=0)
    # the final force scales: after repetition m, as the uninterrupted series starts m + 1
    np.testing.assert_allclose(rec.force_scale, ref[m]["force_scale"], rtol=1e-9, atol=0)
    assert rec.force_scale.min() < 0.99        # the comparison is not between rested muscles
    # resuming a finished series solves nothing and changes nothing
    again = run_series(series_job(m), out, resume=True)
    assert again.last is None and again.repetitions == rec.repetitions
