"""A conversion's result folder: the saved solution reloads identically,
metrics.json (written last) holds the documented keys, motion.mot is the
solution's trajectory in degrees, options.yaml is the resolved options."""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from ocp.config import from_dict, load_yaml
from ocp.convert.bfgs import BfgsSolver
from ocp.convert.options import ConversionOptions
from ocp.convert.solve import solve_problem
from ocp.motion.source import MotionSpec
from ocp.study.jobs import ConvertJob, InverseJob
from ocp.study.run import run
from ocp.convert.solution import ARRAYS, Solution
from ocp.convert.transcription import BSplineCollocation
from ocp.errors import OcpError
from ocp.io.run_folder import MANIFEST, read_manifest
from ocp.motion.sto import read_sto, write_sto
from ocp.motion.tables.coordinates import CoordinateTable

from .test_known_cases import (GEOMETRIC, HOLD_DEG, force_bounds, gravity_torque, hold, moment_arm,
                               muscle_pendulum, pendulum_problem)

OPTIONS = ConversionOptions(transcription=dataclasses.replace(GEOMETRIC, n_spans=12))
# The pendulum has no non-root coordinate: its tau_ext metrics measure
# nothing and are null, never a 0 that would read as a perfect fit.
REQUIRED = {"converged": bool, "solver": str, "status": str, "iterations": int, "solve_wall_s": float,
            "objective": float, "tau_ext_rms": type(None), "tau_ext_max": type(None),
            "balance_residual_rms": float, "tracking_rms_deg": float, "duration_s": float,
            "n_coordinates": int, "n_muscles": int, "n_collocation": int}


@pytest.fixture(scope="module")
def hold_file(tmp_path_factory):
    """The impossible 65° hold of the muscle pendulum, 3 s, as a .mot (degrees)."""
    t = np.linspace(0.0, 3.0, 151)
    table = CoordinateTable(time=t, labels=("theta",), data=hold(t)[:, None], in_degrees=False)
    path = tmp_path_factory.mktemp("motion") / "hold.mot"
    write_sto(path, table, in_degrees=True, rotational=["theta"])
    return path


@pytest.fixture(scope="module")
def converted(hold_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "hold"
    run(ConvertJob(muscle_pendulum(), MotionSpec(str(hold_file)), options=OPTIONS), out)
    return out


def _fields_equal(a: Solution, b: Solution):
    for f in dataclasses.fields(Solution):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name in ARRAYS:
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            np.testing.assert_array_equal(x, y, err_msg=f.name)  # NaN (ZMP without load) == NaN
        else:
            assert x == y and type(x) is type(y), f.name


def test_save_then_load_is_identical(tmp_path):
    sol, _ = solve_problem(pendulum_problem(hold, 3.0, n_spans=12))
    assert sol.stats and sol.objective and sol.converged
    loaded = Solution.load(sol.save(tmp_path / "sol"))
    _fields_equal(sol, loaded)
    assert loaded.metrics() == sol.metrics()
    # Saving the reloaded solution writes the same bytes.
    loaded.save(tmp_path / "again")
    assert (tmp_path / "again" / "solution.json").read_bytes() == (tmp_path / "sol" / "solution.json").read_bytes()


def test_bfgs_solution_round_trips(tmp_path):
    tr = BSplineCollocation(pendulum_problem(hold, 2.0, n_spans=6,
                                             options=dataclasses.replace(OPTIONS, objective="paper")))
    sol = BfgsSolver(tr).solve()
    loaded = Solution.load(sol.save(tmp_path / "sol"))
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(loaded, name), getattr(sol, name), err_msg=name)
    assert (loaded.solver, loaded.status, loaded.converged, loaded.iterations) == (
        sol.solver, sol.status, sol.converged, sol.iterations)
    assert loaded.stats["J_history"] == [list(h) for h in sol.stats["J_history"]]
    assert loaded.metrics() == sol.metrics()


def test_load_rejects_a_folder_that_is_not_a_solution(tmp_path):
    with pytest.raises(OcpError, match="not a saved solution"):
        Solution.load(tmp_path)


def test_result_folder_holds_every_file(converted):
    assert sorted(p.name for p in converted.iterdir()) == [   # no contact points: no ground reactions
        ".ocp-run.json", "activations.sto", "balance.sto", "metrics.json", "model.json", "motion.mot", "muscle_forces.sto", "options.yaml",
        "problem.json", "solution", "solver.log", "tau_ext.sto"]
    assert sorted(p.name for p in (converted / "solution").iterdir()) == ["solution.json", "solution.npz"]


def test_metrics_json_is_written_last_with_the_documented_keys(converted):
    metrics = json.loads((converted / "metrics.json").read_text())
    for key, tp in REQUIRED.items():
        assert key in metrics, key
        assert type(metrics[key]) is tp, (key, metrics[key])
    assert (metrics["converged"], metrics["solver"], metrics["mode"]) == (True, "ipopt", "convert")
    assert (metrics["n_coordinates"], metrics["n_muscles"], metrics["n_collocation"]) == (1, 1, 24)
    assert "reserve_rms" not in metrics
    assert metrics["tau_ext_rms"] is None and metrics["balance_residual_rms"] < 1e-3
    # Recomputing the metrics from the saved solution gives the same numbers.
    again = Solution.load(converted / "solution").metrics()
    for key, value in again.items():
        assert metrics[key] == value or (isinstance(value, float) and math.isnan(value)
                                         and math.isnan(metrics[key])), key
    last = (converted / "metrics.json").stat().st_mtime_ns
    # (the manifest is written after them all, when the folder is committed)
    others = [p for p in converted.rglob("*") if p.is_file() and p.name not in ("metrics.json", MANIFEST)]
    assert len(others) == 11   # with the OpenSim tables (ocp.study.opensim_files) and solver.log
    assert all(p.stat().st_mtime_ns <= last for p in others)
    manifest = read_manifest(converted)
    assert manifest["state"] == "complete" and "metrics.json" in manifest["files"]
    assert (converted / MANIFEST).stat().st_mtime_ns >= last


def test_options_yaml_reloads_to_the_options_used(converted):
    """The options as used: weights.ends resolved (0: a whole motion, not a window cut from a clip),
    weights.footprint too (a motion without contact phases from a capture: the motions' weight)."""
    import dataclasses
    from ocp.convert.goals.footprint import MOTION_FOOTPRINT
    used = dataclasses.replace(OPTIONS, weights=dataclasses.replace(OPTIONS.weights, ends=0.0,
                                                                  footprint=MOTION_FOOTPRINT))
    assert OPTIONS.weights.ends is None and OPTIONS.weights.footprint is None
    assert from_dict(ConversionOptions, load_yaml(converted / "options.yaml")) == used


def test_options_yaml_says_which_goals_were_solved_and_when_no_solver_ran(converted, tmp_path):
    """Comments first: the goals with their weights as solved (a goals:
    override shown at its value), and for an inverse run held by the
    per-point least squares, that the solver options went unused."""
    from ocp.convert.goals.presets import goals_of
    from ocp.study.record import options_text
    head = (converted / "options.yaml").read_text().splitlines()[0]
    expected = ", ".join(f"{g.name} {g.weight:g}" for g in goals_of(OPTIONS))
    assert head.startswith("# goals as solved") and head.endswith(expected)
    assert "not used" not in (converted / "options.yaml").read_text()
    over = ConversionOptions(goals={"effort": 0.25})
    text = options_text(over, "least-squares")
    assert "effort 0.25" in text.splitlines()[0] and "'solver:' was not used" in text.splitlines()[1]
    (tmp_path / "o.yaml").write_text(text)
    assert from_dict(ConversionOptions, load_yaml(tmp_path / "o.yaml")) == over
    held = options_text(over, "least-squares", "inverse").splitlines()[1]
    assert held.startswith("# the motion held") and "tracking" in held and "effort" not in held
    assert "motion held" not in options_text(over, "ipopt", "convert")


def test_motion_mot_is_the_solution_trajectory_in_degrees(converted):
    sol = Solution.load(converted / "solution")
    table = read_sto(converted / "motion.mot")
    assert table.in_degrees and table.labels == sol.coordinates == ("theta",)
    assert table.time[0] == pytest.approx(sol.t0, abs=1e-12)
    assert table.time[-1] == pytest.approx(sol.t0 + sol.duration, abs=1e-9)
    assert len(table.time) == round(sol.duration * 100) + 1
    np.testing.assert_allclose(table.data, np.degrees(sol.trajectory().q(table.time)), rtol=0, atol=1e-9)
    assert abs(table.data[-1, 0] - HOLD_DEG) > 5.0  # it is the converted motion, not the capture


def test_inverse_metrics_add_the_reserve_of_each_coordinate(hold_file, tmp_path):
    out = tmp_path / "inverse"
    run(InverseJob(muscle_pendulum(), MotionSpec(str(hold_file)), options=ConversionOptions(transcription=GEOMETRIC)),
        out)
    metrics = json.loads((out / "metrics.json").read_text())
    for key, tp in REQUIRED.items():
        assert type(metrics[key]) is tp, key
    assert metrics["mode"] == "inverse" and metrics["n_collocation"] == 151
    th = np.radians(HOLD_DEG)
    deficit = gravity_torque(th) - moment_arm(th) * force_bounds(th)[1]
    assert set(metrics["reserve_rms"]) == {"theta"}
    assert metrics["reserve_rms"]["theta"] == pytest.approx(deficit, rel=1e-6)
    sol = Solution.load(out / "solution")
    assert metrics["reserve_rms"]["theta"] == pytest.approx(float(np.sqrt(np.mean(sol.tau_ext[:, 0] ** 2))),
                                                            rel=1e-12)
    assert metrics["tracking_rms_deg"] < 1e-9  # the kinematics were held
