"""From a motion on a model to a solved problem: the spline of the capture,
the solve with its starting point, inverse mode's held capture.

Jobs (reading inputs, writing result folders) are :mod:`ocp.study`'s; this
module only turns samples into a problem and a problem into a solution.
"""
from __future__ import annotations

import time
from dataclasses import replace

from ..model.types import Model
from ..motion.bspline import fit_trajectory
from .ipopt import IpoptSolver, Solved, WarmStart
from .options import ConversionOptions, MuscleOptions, TranscriptionOptions
from .problem import ConversionProblem
from .solution import Solution
from .transcription import BSplineCollocation

#: MocoInverse's muscle settings for gait data (rigid tendon, no passive fibre
#: force, active curve 1.5 × wider): the default of ``ocp inverse``.
INVERSE_MUSCLES = MuscleOptions(passive=False, active_width_scale=1.5)
INVERSE_OPTIONS = ConversionOptions(muscles=INVERSE_MUSCLES)
INVERSE_KNOT_SPACING_S = 0.01
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Feasible_Objective_Plateau")


def capture_from_samples(model: Model, times, q, *, n_spans=None,
                         transcription: TranscriptionOptions | None = None):
    """The capture as a B-spline; with ``transcription`` given, on the very
    basis the conversion will use (so its refit is exact)."""
    rot = [not model.is_length(c) for c in model.independent_coordinates]
    if n_spans is None and transcription is not None:
        duration = float(times[-1] - times[0])
        n_spans = transcription.n_spans or max(4, int(round(duration / transcription.knot_spacing_s)))
    return fit_trajectory(times, q, model.independent_coordinates, rotational=rot, n_spans=n_spans)


def held_capture(model: Model, times, q, options: ConversionOptions):
    """Inverse mode's capture and options: checking a capture means using
    its own derivatives, so a near-interpolating spline (one span per two
    frames, or per INVERSE_KNOT_SPACING_S for densely sampled data), as
    OpenSim's ID tools interpolate; the motion is the capture itself, on the
    same basis, of the same duration."""
    duration = float(times[-1] - times[0])
    spans = max(4, min((len(times) - 1) // 2, int(round(duration / INVERSE_KNOT_SPACING_S))))
    cap = capture_from_samples(model, times, q, n_spans=spans)
    opts = replace(options, transcription=replace(options.transcription, duration_bounds=(1.0, 1.0),
                                                  n_spans=cap.basis.n_spans))
    return cap, opts


def solve_problem(problem: ConversionProblem, *, initialize: str | None = None, events=None
                  ) -> tuple[Solution, BSplineCollocation]:
    """Solve a conversion with the method its options name.

    IPOPT starts from the capture with the forces that close its dynamics:
    ``initialize`` "inverse" finds them by an IPOPT solve with the motion
    held (the point only: its multipliers belong to the fixed problem);
    "closing-point" takes that point from the per-point least squares of
    :mod:`.closing_forces` instead (the same problem, solved exactly);
    "closing-forces" by the per-point least squares of
    :mod:`.closing_forces`, with the multipliers that make it a KKT point of
    the held problem (the motion's dropped).  By default the tracking
    objective starts by "closing-point" ("inverse" with states: activation
    dynamics) and the paper objective by "closing-forces", whose IPOPT
    default initial multipliers are far off its scale (bound multipliers 1 against gradients ~1e-5), which costs ~10
    heavily regularised iterations (measurements: docs/conversion.md).
    ``stats["initial_point"]`` says which, and how long it took.
    ``events``: where IPOPT's output goes (:class:`~ocp.io.solver_log.SolverEvents`)."""
    tr = BSplineCollocation(problem)
    if problem.options.solver.method == "bfgs":
        from .bfgs import BfgsSolver  # start-up: the paper's BFGS (scipy.optimize) only when asked
        return BfgsSolver(tr).solve(), tr
    solved = solve_from_start(IpoptSolver(tr, events=events), initialize=initialize)
    return solved.solution, tr


def solve_from_start(solver: IpoptSolver, *, initialize: str | None = None, scale=None) -> Solved:
    """The first IPOPT solve of a problem, from the starting point that
    :func:`solve_problem` describes; ``scale`` the muscles' maximum-force
    scales (default: the model's own).  The solver stays usable for
    warm-started re-solves (a fatigue series)."""
    tr = solver.tr
    problem = tr.problem
    if initialize is None:
        # The closing forces need the forces as per-point variables: with a
        # state (activation dynamics) the held solve gives the start.
        if tr.states:
            initialize = "inverse"
        else:
            initialize = "closing-forces" if problem.options.objective == "paper" else "closing-point"
    build_s = solver.build_s
    if initialize == "closing-point":
        # The inverse solve's point without an IPOPT solve: with the motion
        # held the problem is the per-point least squares, solved exactly
        # (on the Bandai kick 4.7 s against 46 IPOPT iterations in 56–71 s
        # under load, the same full solve after it: docs/real_captures.md).
        t0 = time.perf_counter()
        forces = solver.closing_forces
        build_s += time.perf_counter() - t0
        t0 = time.perf_counter()
        warm = WarmStart(forces.capture_point(scale))
        start = {"method": "closing-point", "status": "Solve_Succeeded", "iterations": 0,
                 "solve_wall_s": time.perf_counter() - t0, "ipopt_call": False}
    elif initialize == "inverse":
        first, held = solver.solve(fix_motion=True, scale=scale,
                                   title="starting point: the capture held (inverse)")
        warm = WarmStart(held.x)
        m = first.metrics()
        start = {"method": "inverse", "status": first.status, "iterations": first.iterations,
                 "solve_wall_s": first.stats["solve_wall_s"], "ipopt_call": True,
                 "tau_ext_rms": m["tau_ext_rms"], "balance_residual_rms": m["balance_residual_rms"]}
    elif initialize == "closing-forces":
        t0 = time.perf_counter()
        forces = solver.closing_forces
        build_s += time.perf_counter() - t0
        t0 = time.perf_counter()
        x = forces.capture_point(scale)
        lam_x, lam_g = forces.kkt_multipliers(x, tr.parameters(scale))
        warm = WarmStart(x, lam_x, lam_g)
        start = {"method": "closing-forces", "status": "Solve_Succeeded", "iterations": 0,
                 "solve_wall_s": time.perf_counter() - t0, "ipopt_call": False}
    else:
        raise ValueError(f"unknown initial point {initialize!r}")
    solved = solver.solve(warm=warm, scale=scale, title="conversion")
    solved.solution.stats["build_s"] = build_s
    solved.solution.stats["initial_point"] = start
    return solved
