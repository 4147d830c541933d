"""First-order activation dynamics as a state along the motion.

The step responses of De Groote et al.'s activation dynamics have closed
forms once the switch between the activation and deactivation rates is sharp
(f = 1 while e > a, 0 while e < a):

    rise (e = 1 from a = 0):  t(a) = τ_a (−1.5 a − 2 ln(1 − a))
    fall (e = 0 from a = 1):  t(a) = 2 τ_d ln(0.5 (0.5 + 1.5 a) / a)

The NLP must reproduce them at its collocation points with the excitation
held and the initial activation given; and inverse mode with activation
dynamics must converge on a real gait (the Moco 3D walking example) with
activations that follow their excitations as the ODE says.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import interp1d

from ocp.cli.main import main
from ocp.convert.ipopt import MUMPS_AMD, MUMPS_AMF, IpoptSolver, mumps_ordering
from ocp.convert.options import ConversionOptions, MuscleOptions, TranscriptionOptions
from ocp.convert.problem import ConversionProblem
from ocp.convert.solve import capture_from_samples
from ocp.convert.states import ActivationDynamics
from ocp.convert.states.base import clamp_start
from ocp.convert.transcription import BSplineCollocation

from ..conftest import shared_file
from .test_known_cases import muscle_pendulum, pendulum_problem

TAU_A, TAU_D = 0.015, 0.060


def _held_excitation_solve(excitation: float, start: float, duration: float = 0.2):
    opts = ConversionOptions(transcription=TranscriptionOptions(n_spans=100, muscle_paths="geometric"),
                             muscles=MuscleOptions(activation_dynamics="first-order", activation_smoothing=1e4))
    problem = pendulum_problem(lambda t: 0.3 + 0.0 * t, duration, n_spans=100, options=opts)
    tr = BSplineCollocation(problem)
    assert isinstance(tr.muscle_state, ActivationDynamics) and "a" not in tr.layout
    bounds = tr.bounds

    def held(**kw):
        lo, hi = (tr.layout.split(v) for v in bounds(**kw))
        lo["activation_control"][:] = hi["activation_control"][:] = excitation
        clamp_start(lo, hi, "activation", start)
        return tr.layout.join(lo), tr.layout.join(hi)

    tr.bounds = held
    sol = IpoptSolver(tr).solve(fix_motion=True).solution
    assert sol.converged, sol.status
    np.testing.assert_allclose(sol.excitations, excitation)
    return sol.t - sol.t[0], sol.activations[:, 0]


def test_activation_states_are_ordered_by_minimum_fill():
    # A state per muscle and point, tied to the next point's: MUMPS's AMF
    # factorises that KKT matrix in half AMD's time (docs/conversion.md);
    # without states the block-banded matrix keeps AMD.
    with_states = ConversionOptions(transcription=TranscriptionOptions(n_spans=10, muscle_paths="geometric"),
                                    muscles=MuscleOptions(activation_dynamics="first-order"))
    without = ConversionOptions(transcription=TranscriptionOptions(n_spans=10, muscle_paths="geometric"))
    orders = [mumps_ordering(BSplineCollocation(pendulum_problem(lambda t: 0.3 + 0.0 * t, 0.2, n_spans=10,
                                                                 options=o)))
              for o in (with_states, without)]
    assert orders == [MUMPS_AMF, MUMPS_AMD]


def test_rise_follows_the_closed_form():
    t, a = _held_excitation_solve(1.0, 0.0)
    sel = a < 0.99
    expected_t = TAU_A * (-1.5 * a[sel] - 2 * np.log(1 - a[sel]))
    np.testing.assert_allclose(t[sel], expected_t, atol=5e-4)     # s
    assert a[np.searchsorted(t, 0.0488)] == pytest.approx(0.9, abs=0.01)   # t(0.9) = 48.8 ms


def test_fall_follows_the_closed_form():
    t, a = _held_excitation_solve(0.0, 1.0)
    sel = a > 0.02
    expected_t = 2 * TAU_D * np.log(0.5 * (0.5 + 1.5 * a[sel]) / a[sel])
    np.testing.assert_allclose(t[sel], expected_t, atol=1e-3)
    assert np.all(np.diff(a) < 0)
    assert a[np.searchsorted(t, 0.0268)] == pytest.approx(0.5, abs=0.01)   # t(0.5) = 26.8 ms


def test_inverse_mode_with_activation_dynamics_on_the_moco_example(tmp_path):
    d = shared_file("data", "opensim-core", "moco_example3DWalking")
    opts = tmp_path / "ad.yaml"
    opts.write_text("muscles: {activation_dynamics: first-order}\n")
    out = tmp_path / "inv"
    assert main(["inverse", str(d / "subject_walk_scaled.osim"), str(d / "coordinates.sto"),
                 "--function-based-paths", str(d / "subject_walk_scaled_FunctionBasedPathSet.xml"),
                 "--external-loads", str(d / "grf_walk.xml"), "--t0", "0.48", "--t1", "1.61",
                 "--points", "58", "--fill-missing", "--options", str(opts), "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["converged"] and metrics["n_collocation"] == 58
    assert metrics["solver"] == "ipopt"           # the states link the points: one NLP
    lower = {c: v for c, v in metrics["reserve_rms"].items() if c.startswith(("hip_", "knee_", "ankle_"))}
    assert max(lower.values()) < 1.0, lower
    from ocp.convert.solution import Solution
    sol = Solution.load(out / "solution")
    assert not np.allclose(sol.activations, sol.excitations)
    # The activations obey the ODE driven by the solved excitations (linear between points).
    e = interp1d(sol.t, sol.excitations, axis=0)
    smooth = 0.1          # muscles.activation_smoothing's default

    def rate(t, a):
        ex = e(np.clip(t, sol.t[0], sol.t[-1]))
        f = 0.5 + 0.5 * np.tanh(smooth * (ex - a))
        z = 0.5 + 1.5 * a
        return (f / (TAU_A * z) + (1 - f) * z / TAU_D) * (ex - a)

    ode = solve_ivp(rate, (sol.t[0], sol.t[-1]), sol.activations[0], t_eval=sol.t, rtol=1e-8, atol=1e-10)
    busy = sol.activations.max(axis=0) > 0.05
    err = np.sqrt(np.mean((ode.y.T - sol.activations)[:, busy] ** 2))
    assert err < 0.03, err


def _two_muscle_hold(points: int):
    model = muscle_pendulum()
    weak = model.muscles[0]
    strong = dataclasses.replace(weak, name="strong", max_isometric_force=2 * weak.max_isometric_force)
    model = dataclasses.replace(model, muscles=(weak, strong))
    opts = ConversionOptions(transcription=TranscriptionOptions(n_spans=4, muscle_paths="geometric"),
                             muscles=MuscleOptions(activation_dynamics="first-order"))
    t = np.linspace(0.0, 1.0, 121)
    cap = capture_from_samples(model, t, np.full((t.size, 1), np.radians(30.0)), transcription=opts.transcription)
    return BSplineCollocation(ConversionProblem(model, cap, options=opts), points=points, held_motion=True)


def test_inverse_effort_stage_splits_the_load_by_strength(monkeypatch):
    """Two muscles on one path, one twice as strong, hold the pendulum at 30°
    (activation dynamics, the motion held).  Least effort with steady
    activations splits the torque so that a ∝ F0: the strong muscle twice as
    active (after the first points, where the free initial activation
    decays).  The residual's tie-break leaves the first stage stopped before
    the effort decides that split; the effort stage, τ_ext held where the
    first stage put it, resolves it (ocp.convert.effort_stage)."""
    import ocp.convert.ipopt as ipopt_module
    tr = _two_muscle_hold(41)
    sol = IpoptSolver(tr).solve(fix_motion=True, mode="inverse").solution
    assert sol.converged, sol.status
    stage = sol.stats["effort_stage"]
    assert stage["used"] and stage["status"] == "Solve_Succeeded"
    steady = slice(10, -3)
    np.testing.assert_allclose(sol.activations[steady, 1] / sol.activations[steady, 0], 2.0, rtol=5e-3)
    # Without the stage the split is the start's, not the effort's.
    monkeypatch.setattr(ipopt_module, "resolves_effort", lambda tr: False)
    first = IpoptSolver(_two_muscle_hold(41)).solve(fix_motion=True, mode="inverse").solution
    assert "effort_stage" not in first.stats
    assert np.all(first.activations[steady, 1] / first.activations[steady, 0] < 1.5)
    np.testing.assert_allclose(first.tau_ext, sol.tau_ext, atol=1e-6)       # the residual is the same
    effort = lambda s: s.objective["effort"]  # noqa: E731
    assert effort(sol) < 0.99 * effort(first)                              # 0.0160 against 0.0169


def test_inverse_effort_stage_keeps_within_the_budget_and_the_first_point_when_cut():
    """The effort stage gets what the first stage left of max_iterations; cut
    short, it is reported and the first stage's point is kept."""
    tr = _two_muscle_hold(41)
    full = IpoptSolver(tr).solve(fix_motion=True, mode="inverse").solution
    n_first = full.iterations - full.stats["effort_stage"]["iterations"]
    solver = dataclasses.replace(tr.problem.options.solver, max_iterations=n_first + 2)
    cut = IpoptSolver(_two_muscle_hold(41), solver).solve(fix_motion=True, mode="inverse").solution
    stage = cut.stats["effort_stage"]
    assert stage["iterations"] <= 2 and not stage["used"] and stage["status"] == "Maximum_Iterations_Exceeded"
    assert cut.converged and cut.iterations <= n_first + 2
    assert np.all(cut.activations[10:-3, 1] / cut.activations[10:-3, 0] < 1.5)   # the first stage's split
