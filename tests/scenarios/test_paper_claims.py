"""The paper's claims that hold on the built-in motions, each measured by
``ocp reproduce`` (the same scenario files, claims and summary as ``make
reproduce``): the spring pulls the side kick down, the child and the giant
convert feasibly, the limp steps asymmetrically, and every converted motion
is feasible.  The task block's
effector numbers are checked against the solution's own foot points."""
from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest

from ocp.cli.main import main
from ocp.convert.solution import Solution
from ocp.model.store import load_model
from ocp.motion.sto import read_sto
from ocp.physics.skeleton import Skeleton
from ocp.scenario.claims import HEIGHT_M

RUN = ("side_kick", "side_kick_spring", "kick_child", "kick_giant", "gait_normal", "gait_limp")


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    rc = main(["reproduce", "--out", str(out), "--only", ",".join(RUN), "--quiet", "--no-figures"])
    assert rc == 0
    entries = json.loads((out / "summary.json").read_text())
    return out, entries


def _entry(entries, experiment, claim_start=""):
    (e,) = [e for e in entries if e["experiment"] == experiment and e["claim"].startswith(claim_start)]
    return e


def test_the_summary_has_one_entry_per_claim(reproduced):
    out, entries = reproduced
    assert all(set(e) == {"experiment", "claim", "measured", "pass"} for e in entries)
    assert _entry(entries, "front_kick_fatigue")["pass"] is None      # not run here
    md = (out / "summary.md").read_text()
    assert "## side_kick_spring" in md and "| claim | measured | pass |" in md


def test_the_spring_pulls_the_kicking_leg_down(reproduced):
    _, entries = reproduced
    e = _entry(entries, "side_kick_spring", "with the spring")
    free, pulled = e["measured"]["without_spring"], e["measured"]["with_spring"]
    print("side kick without / with the spring:", free, pulled)
    assert e["pass"] is True
    assert pulled["effector_peak_height_m"] < free["effector_peak_height_m"] - HEIGHT_M
    assert pulled["effector_min_height_m"] < free["effector_min_height_m"] - HEIGHT_M


@pytest.mark.parametrize("body", ["child", "giant"])
def test_child_and_giant_convert_feasibly(reproduced, body):
    _, entries = reproduced
    e = _entry(entries, f"kick_{body}", "converges")
    assert e["pass"] is True and e["measured"]["tau_ext_rms"] < 0.1


@pytest.mark.parametrize("name", RUN)
def test_every_converted_motion_is_feasible(reproduced, name):
    _, entries = reproduced
    e = _entry(entries, name, "converged, ")
    m = e["measured"]
    assert e["pass"] is True, m
    assert m["converged"] is True and m["tau_ext_rms"] < 0.1 and m["balance_residual_rms"] < 0.1
    assert m["ground_penetration_max_m"] < 0.005


def test_the_limp_steps_asymmetrically_with_its_feet_still(reproduced):
    """The walk's footprints are free (scenarios/paper/_gait.yaml): with the
    right leg at a fifth, the steps come out unequal where the default
    body's are equal, and every contact point still stays on one spot of
    the ground through each of its phases (without the drift goal on free
    footprints the limp's feet slid 23 mm RMS)."""
    out, entries = reproduced
    e = _entry(entries, "gait_limp", "right/left")
    normal, limp = e["measured"]["asymmetry_normal"], e["measured"]["asymmetry_limp"]
    print("step-length asymmetry normal / limp:", normal, limp)
    assert e["pass"] is True
    assert normal["step_length_m"] < 0.02 and limp["step_length_m"] > normal["step_length_m"] + 0.05
    for name in ("gait_normal", "gait_limp"):
        sol = Solution.load(out / name / "solution")
        for ph in json.loads((out / name / "problem.json").read_text())["contacts"]:
            on = (sol.s >= ph["start"]) & (sol.s <= ph["end"])
            xz = sol.contact_positions[on, sol.contact_points.index(ph["point"])][:, [0, 2]]
            assert np.linalg.norm(xz - xz.mean(axis=0), axis=1).max() < 0.002, (name, ph)


def test_the_task_block_measures_the_effector_on_the_solution(reproduced):
    out, _ = reproduced
    run = out / "side_kick"
    task = json.loads((run / "metrics.json").read_text())["task"]
    sol = Solution.load(run / "solution")
    toe = sol.foot_points.index("toe_tip_r")
    height = sol.foot_point_positions[:, toe, 1] - sol.ground_height
    assert task["effector"] == "toe_tip_r"
    assert task["effector_peak_height_m"] == pytest.approx(float(height.max()), abs=1e-9)
    # the Jacobian's speed against central differences of the toe's position along the
    # solution's own trajectory, at the collocation points
    model = load_model(run / "model.json")
    sk = Skeleton(model)
    q = ca.SX.sym("q", len(model.independent_coordinates))
    pt = next(c for c in model.contact_points if c.name == "toe_tip_r")
    toe_at = ca.Function("toe", [q], [sk.point_position(sk.body_poses(q), pt.body, pt.location)])
    order = [sol.coordinates.index(c) for c in model.independent_coordinates]
    traj, h = sol.trajectory(), 1e-6
    pos = lambda t: np.array([np.asarray(toe_at(traj.q(np.array([ti]))[0, order])).ravel() for ti in t])  # noqa: E731
    speed = np.linalg.norm((pos(sol.t + h) - pos(sol.t - h)) / (2 * h), axis=1)
    assert task["effector_peak_speed_m_s"] == pytest.approx(float(speed.max()), rel=1e-4)
    assert 0.0 < task["effector_min_height_m"] < task["effector_peak_height_m"]
    assert 0.0 < task["torso_sway_deg"] < 90.0
    assert task["stance_time_s"] is None and task["step_length_m"] is None     # a kick is not gait


@pytest.mark.parametrize("name", ["side_kick", "gait_limp"])
def test_the_feet_in_the_written_frames_are_reported(reproduced, name):
    """metrics.json's frame numbers (ocp.analysis.frames) are those of
    motion.mot itself: its frames read back, through the model's own
    kinematics, the lowest contact point and the farthest a held point
    moves over its phase."""
    out, _ = reproduced
    run = out / name
    metrics = json.loads((run / "metrics.json").read_text())
    model = load_model(run / "model.json")
    sol = Solution.load(run / "solution")
    table = read_sto(run / "motion.mot").to_radians(
        [c for c, r in zip(sol.coordinates, sol.rotational) if r])
    q = np.column_stack([table.column(c) for c in model.independent_coordinates])
    sk = Skeleton(model)
    qs = ca.SX.sym("q", len(model.independent_coordinates))
    poses = sk.body_poses(qs)
    feet = ca.Function("feet", [qs], [ca.horzcat(*[sk.point_position(poses, c.body, c.location)
                                                    for c in model.contact_points])])
    P = np.stack([np.asarray(feet(row)) for row in q])            # (frames, 3, points)
    deepest = max(0.0, sol.ground_height - float(P[:, 1, :].min()))
    assert metrics["ground_penetration_frames_max_m"] == pytest.approx(deepest, abs=1e-6)
    s = (table.time - table.time[0]) / (table.time[-1] - table.time[0])
    names = [c.name for c in model.contact_points]
    drift = 0.0
    for ph in json.loads((run / "problem.json").read_text())["contacts"]:
        on = (s >= ph["start"]) & (s <= ph["end"])
        if ph["slides"] or on.sum() < 2:
            continue
        xz = P[on][:, [0, 2], names.index(ph["point"])]
        drift = max(drift, float(np.linalg.norm(xz - xz.mean(axis=0), axis=1).max()))
    assert metrics["footprint_drift_frames_max_m"] == pytest.approx(drift, abs=1e-6)
    # held out of the floor between the collocation points too (ocp.convert.between):
    # without, the limp's right toe stood 42 mm below it at the first frame
    assert deepest < 0.005
