"""Fatigue inside the motion: the fatigue model's state carried by the NLP
(ocp.convert.states.fatigue; docs/fatigue.md, "Fatigue inside the motion").

The one-muscle pendulum of tests/convert/test_known_cases.py: with its
activation given at every point, the state is fixed by its own rows (its
dynamics and quadrature), so the end state must equal the exact law's
(`FatigueModel.advance`, closed form between switches) to the collocation's
accuracy; then a long hold near the muscle's limit, solved with and without
the state.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.cli.main import main
from ocp.convert.ipopt import IpoptSolver
from ocp.convert.options import ConversionOptions, TranscriptionOptions
from ocp.convert.report import build_solution
from ocp.convert.states import FatigueState
from ocp.convert.transcription import BSplineCollocation
from ocp.physics.fatigue import MotionFatigueOptions
from ocp.study.series import activation_samples

from ..convert.test_known_cases import max_holdable_angle, pendulum_problem


def _transcription(fatigue: MotionFatigueOptions, duration: float, *, knot_spacing_s: float, theta=0.3):
    opts = ConversionOptions(transcription=TranscriptionOptions(knot_spacing_s=knot_spacing_s,
                                                                muscle_paths="geometric"), fatigue=fatigue)
    return BSplineCollocation(pendulum_problem(lambda t: theta + 0.0 * t, duration, n_spans=4, options=opts))


def _held_activation_state(fatigue, duration, activation, *, knot_spacing_s=1.0):
    """The state along a motion whose activation is held at ``activation(t)``
    at every collocation point: the state's own rows of the NLP (its
    dynamics at the points and its quadrature), which fix it given the
    activations, solved by Newton's method to rounding — so that what is
    compared is the collocation, not where an optimiser stopped."""
    tr = _transcription(fatigue, duration, knot_spacing_s=knot_spacing_s)
    assert isinstance(tr.states[0], FatigueState) and "a" in tr.layout
    parts = tr.layout.split(tr.initial_guess())
    parts["a"][:] = activation(tr.s * duration)
    x = tr.layout.join(parts)
    lo, hi = tr.bounds()
    index = tr.layout.split(np.arange(tr.layout.n, dtype=float))
    cols = np.concatenate([index[b].ravel(order="F") for b in ("fatigue", "fatigue_rate", "fatigue_start")])
    cols = np.sort(cols.astype(int))
    cols = cols[lo[cols] < hi[cols]]                  # the initial value is given
    rows = np.r_[tuple(np.arange(r.start, r.stop) for r in (tr.row_range("state_fatigue"),
                                                           tr.row_range("quadrature_fatigue")))]
    assert len(rows) == len(cols)                     # as many rows as unknowns
    jac = tr.nlp["derivatives"]["jac_g"]
    p = tr.parameters()
    for _ in range(100):
        g, J = jac(x, p)
        r = np.asarray(g).ravel()[rows]
        if np.max(np.abs(r)) < 1e-13:
            break
        dx = np.linalg.solve(np.asarray(ca.densify(J))[np.ix_(rows, cols)], r)
        step = 1.0
        while step > 1e-4:                            # damped: the smooth switches are steep
            trial = x.copy()
            trial[cols] -= step * dx
            if np.max(np.abs(np.asarray(jac(trial, p)[0]).ravel()[rows])) < np.max(np.abs(r)):
                break
            step /= 2
        x = trial
    else:
        raise AssertionError(f"Newton did not converge: residual {np.max(np.abs(r)):.2e}")
    return tr, build_solution(tr, x, p, solver="newton", status="rows solved", converged=True,
                              iterations=0, stats={}, mode="inverse")


def _exact_end(model, duration, activation, n=4001):
    """The exact law's state after ``duration`` (activation linear between
    ``n`` samples: for a constant activation, the closed form itself)."""
    t = np.linspace(0.0, duration, n)
    return model.advance(model.initial_state(1), t, activation(t)[:, None])


@pytest.mark.parametrize("fatigue, duration, spacing", [
    (MotionFatigueOptions(), 60.0, 1.0),
    # 3CC-r's recruitment gain (10 /s) is stiff: shorter spans, and a sharper
    # switch (at k = 200 its smoothing alone moves the end state by 4e-5)
    (MotionFatigueOptions(model="3cc-r", parameter_set="knee", sharpness=2000.0), 40.0, 0.25)])
def test_held_activation_above_the_threshold_reaches_the_exact_end_state(fatigue, duration, spacing):
    """(a) A constant activation 0.8 for ``duration`` s.  Giat: the closed
    form of eq. 10 from rest (fatigue all the time, pH^F(T)); 3CC-r: its exact
    piecewise integration.  The state's rows are solved by Newton's method
    to rounding, so the tolerance is the collocation's (3 Gauss points per
    span, order 6) and the smooth switch's, not an optimiser's stopping
    point (measured: 3.0e-9 pH for Giat, 4.2e-7 for 3CC-r)."""
    const = lambda t: np.full_like(t, 0.8)   # noqa: E731
    tr, sol = _held_activation_state(fatigue, duration, const, knot_spacing_s=spacing)
    st = tr.states[0]
    model = st.model
    end_nlp = st.end_state(tr, sol)
    end_exact = _exact_end(model, duration, const)
    if model.name == "giat":
        assert end_exact[0, 0] == pytest.approx(model.fatigue_curve(duration), abs=1e-12)
        assert abs(end_nlp[0, 0] - model.fatigue_curve(duration)) < 1e-7
        # the force scale falls along the motion, to f^N(pH^F(T))
        f = st.force_scales(tr, sol.states["fatigue"])[:, 0]
        assert np.all(np.diff(f) < 0)
        closed = model.force_scale(np.array([[model.fatigue_curve(duration)]]))[0]
        assert closed == pytest.approx(0.181112, abs=1e-6)                # docs/fatigue.md
        assert model.force_scale(end_nlp)[0] == pytest.approx(closed, abs=1e-6)
    else:
        np.testing.assert_allclose(end_nlp, end_exact, atol=2e-6)
        assert end_exact[1, 0] > 0.4                  # a fatigued fraction to compare


def test_the_smooth_switch_converges_to_the_hard_switch():
    """The state's rate at a point (what the NLP's rows use) tends to the
    exact switched law's as the sharpness k of σ_k(a − threshold) grows:
    at a distance d from the threshold the phase is off by e^{−k d} at most
    (the switch is complete within ±4/k), so at d ≥ 0.02 the rate error
    falls from 45 % of the rate (k = 20) to 2 % (k = 200) and nothing (k = 2000)."""
    ph = np.array([7.12, 7.0, 6.8, 6.5, 6.3])
    a = 0.5 + np.array([-0.3, -0.1, -0.02, 0.02, 0.1, 0.3])
    errors = {}
    for k in (20.0, 200.0, 2000.0):
        tr = _transcription(MotionFatigueOptions(sharpness=k), 1.0, knot_spacing_s=0.5)
        st = tr.states[0]
        y, pp = tr.space.symbols()
        rate = ca.Function("rate", [y], [st.derivative(tr.space.point(y, pp))])
        worst = 0.0
        for p_ in ph:
            for a_ in a:
                v = tr.y_layout.split(np.zeros(tr.y_layout.n))
                v["a"][:], v["fatigue"][:] = a_, p_
                smooth = float(rate(tr.y_layout.join(v)))
                exact = float(st.model.exact_derivative(np.array([[p_]]), a_))
                scale = max(abs(float(st.model.exact_derivative(np.array([[p_]]), 1.0))),
                            abs(float(st.model.exact_derivative(np.array([[p_]]), 0.0))))
                worst = max(worst, abs(smooth - exact) / scale)
        errors[k] = worst
    assert errors[2000.0] < 1e-9 < errors[200.0] < 0.025 < 0.4 < errors[20.0], errors


@pytest.fixture(scope="module")
def held_near_the_limit():
    """(b) Holding the pendulum 3° below the largest angle its muscle can
    hold, for 8 s (activation 0.89), with the motion held (the inverse
    problem: the activations are free, the motion is the capture's):
    without and with fatigue.  (The full conversion with the state is not
    what is tested here.)"""
    theta = max_holdable_angle() - np.radians(3.0)
    out = {}
    for fatigue in (None, MotionFatigueOptions()):
        tr = _transcription(fatigue, 8.0, knot_spacing_s=0.5, theta=theta)
        sol = IpoptSolver(tr).solve(fix_motion=True).solution
        assert sol.converged, sol.status
        out["fatigue" if fatigue else "rested"] = (tr, sol)
    return out


def test_a_solve_with_the_state_is_reproducible():
    """The same NLP solved again takes the same path to the same point.
    (It did not: the gradient CasADi handed IPOPT left the entries of the
    variables no goal reads — the state's span starts — uninitialised, so
    the path changed from run to run and, on some CPUs, ended in
    Invalid_Number_Detected.)"""
    tr = _transcription(MotionFatigueOptions(), 8.0, knot_spacing_s=0.5,
                        theta=max_holdable_angle() - np.radians(3.0))
    solver = IpoptSolver(tr)
    runs = [solver.solve(fix_motion=True) for _ in range(4)]
    assert all(r.solution.converged for r in runs), [r.solution.status for r in runs]
    assert len({r.solution.iterations for r in runs}) == 1
    for r in runs[1:]:
        np.testing.assert_array_equal(r.warm.x, runs[0].warm.x)


def test_a_long_hold_fatigues_while_it_runs_and_changes_the_result(held_near_the_limit):
    (tr, sol), (_, rested) = held_near_the_limit["fatigue"], held_near_the_limit["rested"]
    f = tr.states[0].force_scales(tr, sol.states["fatigue"])[:, 0]
    assert np.all(np.diff(f) < 0) and f[-1] < 0.95           # falls along the motion (to 0.940)
    # The same hold needs the same force; the fatigued muscle needs ever
    # more activation for it, the rested one the same all along (measured:
    # 0.895 → 0.944 against a steady 0.894).
    np.testing.assert_allclose(sol.forces, rested.forces, rtol=1e-6)
    a, a0 = sol.activations[:, 0], rested.activations[:, 0]
    assert np.ptp(a0) < 1e-3
    assert np.all(np.diff(a) > 0) and a[-1] > a[0] + 0.04
    late = slice(3 * len(a) // 4, None)
    assert np.mean(a[late]) - np.mean(a0[late]) > 0.03
    # f^N · a is what makes the force: the product stays the rested activation
    np.testing.assert_allclose(f * a, a0, rtol=2e-3)


def test_in_motion_integration_agrees_with_the_between_repetition_one(held_near_the_limit):
    """(c) The series' integrator (exact law, activation linear between the
    collocation points, flat to the ends) over the solved activations gives
    the end state the NLP carried, to the difference between the two
    readings of the activation between the points."""
    tr, sol = held_near_the_limit["fatigue"]
    st = tr.states[0]
    t, a = activation_samples(sol)
    between = st.model.advance(st.model.initial_state(1), t, a)
    assert abs(st.end_state(tr, sol)[0, 0] - between[0, 0]) < 1e-6      # measured: < 1e-8
    assert st.model.initial_state(1)[0, 0] - between[0, 0] > 0.05   # and it did fatigue


def test_bad_fatigue_options_are_one_line_errors(tmp_path, capsys):
    cases = {"fatigue:\n  threshold: 1.5\n": "threshold",
             "fatigue:\n  muscles: [nothing_like_this]\n": "nothing_like_this",
             "fatigue:\n  initial: [9.0]\n": "initial",
             "fatigue:\n  rest_s: 10\n": "rest_s",
             "fatigue:\n  model: xia\n": "model"}
    for text, key in cases.items():
        opts = tmp_path / "o.yaml"
        opts.write_text(text)
        code = main(["convert", "default", "front-kick", "--options", str(opts), "-o", str(tmp_path / "r")])
        err = capsys.readouterr().err.strip()
        assert code == 2, (text, err)
        assert len(err.splitlines()) == 1 and key in err and "fatigue" in err, err


def test_the_run_folder_shows_the_state_along_the_motion(tmp_path):
    """``ocp convert`` with the state writes it beside activations.sto:
    each chosen muscle's pH (fatigue.sto) and its factor on the maximum
    force (fatigue_force_scale.sto), at the solution's points; saved and
    reloaded with the solution."""
    from ocp.convert.solution import Solution
    from ocp.motion.read import read_motion
    tr = _transcription(MotionFatigueOptions(), 8.0, knot_spacing_s=0.5,
                        theta=max_holdable_angle() - np.radians(3.0))
    sol = IpoptSolver(tr).solve(fix_motion=True).solution
    assert sol.state_columns == {"fatigue": ("lifter.pH",), "fatigue_force_scale": ("lifter",)}
    from ocp.study.opensim_files import write_opensim_files
    write_opensim_files(tmp_path, sol, tr.model)
    ph = read_motion(tmp_path / "fatigue.sto")
    f = read_motion(tmp_path / "fatigue_force_scale.sto")
    assert ph.labels == ("lifter.pH",) and f.labels == ("lifter",)
    np.testing.assert_allclose(ph.time, sol.t)
    np.testing.assert_allclose(ph.data[:, 0], sol.states["fatigue"][:, 0], rtol=1e-6)
    model = tr.states[0].model
    np.testing.assert_allclose(f.data[:, 0], model.force_scale(ph.data.T), rtol=1e-6)
    assert 0.99 < f.data[0, 0] < 1.0 and np.all(np.diff(f.data[:, 0]) < 0)   # the first point is past t = 0
    back = Solution.load(sol.save(tmp_path / "solution"))
    assert back.state_columns == sol.state_columns


def test_a_real_kick_fatigues_while_it_runs(tmp_path, capsys):
    """The CMU 10_01 soccer kick (a real capture, packaged) converted with
    the right leg's muscles fatiguing inside the motion, the clock sped up
    20 × (the 1 s kick fatigues as 20 s of work would): it converges, and
    the run folder shows the chosen muscles that work above the threshold
    losing force along the kick (measured: 0.96–0.99 at the end, those that
    never cross it stay at 1; docs/fatigue.md, "On the default model and a
    real kick")."""
    import json

    from ocp.motion.read import read_motion
    opts = tmp_path / "fatigue.yaml"
    opts.write_text("fatigue:\n  muscles: [right_leg]\n  time_scale: 20\n")
    out = tmp_path / "run"
    assert main(["convert", "default", "soccer-kick", "--options", str(opts), "-o", str(out)]) == 0
    capsys.readouterr()
    m = json.loads((out / "metrics.json").read_text())
    assert m["converged"] and m["tau_ext_rms"] < 0.1 and m["balance_residual_rms"] < 0.1
    assert m["ground_penetration_max_m"] < 0.005
    f = read_motion(out / "fatigue_force_scale.sto")
    assert f.labels and all(name.endswith("_r") for name in f.labels)     # the right leg's only
    assert np.all(f.data[-1] <= f.data[0] + 1e-9)                         # none gained force
    assert np.sum(f.data[-1] < 0.99) >= 5                                  # those that worked lost it
    assert np.min(f.data[-1]) < 0.97 and np.all(f.data > 0.5)
