"""The paper's own method, kept for comparison (``solver.method: bfgs``).

Komura & Shinagawa minimise J(θ) = ∫ ‖τ_ext‖² + ‖s‖² dt over the B-spline
coefficients and the duration with BFGS, where at each sample a small QP
finds the least supplementary torque the muscles leave over.  Here θ, f(θ)
and its envelope gradient are :class:`~.reduced.ReducedObjective`'s: at
each collocation point one bounded least squares (muscle activations in
[0, 1], actuator controls within their limits, ground reactions as
non-negative combinations of the friction pyramid's corner edges), warm-
started from the previous evaluation's active set, whose residual on the
root coordinates is s and elsewhere τ_ext, exactly as in the NLP.

BFGS itself is SciPy's (inverse-Hessian update, Wolfe line search) with
the initial inverse Hessian scaled to the problem (:func:`initial_inverse_hessian`):
the footprint penalty that holds the feet makes f far stiffer in the
directions that move a foot in contact than in any other, so the identity
(SciPy's default) takes steps that are too long in the first and far too
short in the others.

Unconstrained, BFGS holds footprints by the footprint goal alone, whatever
``contact.footprints`` says, so its goals are those of ``contact.footprints:
penalty``: BFGS minimises exactly the objective of IPOPT with ``objective:
paper`` and that setting (plus the least squares' ridge on the friction
edges, ~1e-12 of J's scale; :mod:`.closing_forces`).  Joint ranges are not
enforced, as in the paper.
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import Callable

import numpy as np
from scipy.optimize import approx_fprime, minimize

from .goals import goals_of
from .reduced import Evaluation, ReducedObjective
from .report import build_solution
from .solution import Solution
from .watch import PLATEAU_FLOOR, PlateauRule, SolveWatch, StallRule

#: μ of the initial Hessian G + μ I, relative to G's largest diagonal entry
#: (measured on the front kick, right leg at 30 %: μ from 5e-8 to 5e-6 of
#: it reach the same f in 300–400 evaluations; SciPy's identity needs
#: ~2000, a scaled identity ~800)
MU_RELATIVE = 1e-5
#: the first BFGS step moves no coefficient by more than this (rad or m;
#: on the kick it moves 0.017 without the cap)
MAX_FIRST_STEP = 0.1


class _TimeUp(Exception):
    pass


class _Stopped(Exception):
    pass


class _Plateau(Exception):
    pass


def plateau_watch() -> SolveWatch:
    """The watch that ends an IPOPT solve of the paper objective on its
    feasible plateau (:class:`.watch.PlateauRule`), for BFGS's iterations:
    BFGS has no rows, so every iterate is feasible, and the least objective
    so far is the iterate's.  The same rule and status on both sides: IPOPT's
    plateau counts as converged, and BFGS's now does too."""
    watch = SolveWatch(rule=StallRule(min_iterations=10 ** 9),
                       plateau=PlateauRule(floor=PLATEAU_FLOOR["paper"]))
    watch.start(np.zeros(0), np.zeros(0))
    return watch


def penalty_goals(options):
    """The goals of ``options`` with the footprints held by the penalty only."""
    return goals_of(replace(options, contact=replace(options.contact, footprints="penalty")))


class BfgsSolver:
    def __init__(self, tr):
        self.tr = tr
        self.goals = penalty_goals(tr.problem.options)
        self.reduced = ReducedObjective(tr, self.goals)
        self.forces = self.reduced.forces

    def start(self) -> np.ndarray:
        """θ of the capture (duration as captured)."""
        return self.reduced.start()

    def duration_factor(self, theta) -> float:
        return self.reduced.duration_factor(theta)

    def solve(self, *, scale=None, ext=None, theta0=None, time_cap_s: float | None = None,
              gradient: str | None = None, plateau: bool = True,
              on_evaluation: Callable[[float, Evaluation, np.ndarray], bool | None] | None = None) -> Solution:
        """Minimise from ``theta0`` (the capture); ``on_evaluation(t, ev, θ)``
        sees every evaluation (seconds since the start) and stops the
        solve by returning True (status "Stopped_By_Caller": a benchmark
        that only needs the time to a target).  ``plateau``: stop on the
        objective's plateau as IPOPT's solves do (:func:`plateau_watch`;
        status "Feasible_Objective_Plateau", converged) — off for a benchmark
        that measures the time to a target, which a slow stretch of BFGS may
        still reach."""
        tr, red = self.tr, self.reduced
        opts = tr.problem.options.solver
        cap = opts.time_cap_s if time_cap_s is None else time_cap_s
        grad_mode = gradient or opts.bfgs_gradient
        p = tr.parameters(scale, ext)
        PP = tr.point_parameter_values(p)
        th0 = self.start() if theta0 is None else np.asarray(theta0, float)
        red.inner.reset()
        t_start = time.perf_counter()
        best = {"f": np.inf, "theta": th0.copy(), "evals": 0, "history": []}

        def evaluate(theta) -> Evaluation:
            if time.perf_counter() - t_start > cap:
                raise _TimeUp()
            ev = red.evaluate(theta, PP)
            best["evals"] += 1
            if ev.f < best["f"]:
                best.update(f=ev.f, theta=np.array(theta, float), Z=ev.Z, J=ev.J)
            t = time.perf_counter() - t_start
            best["history"].append((t, ev.J))
            if on_evaluation is not None and on_evaluation(t, ev, np.array(theta, float)):
                raise _Stopped()
            return ev

        if grad_mode == "envelope":
            fun = _Memo(lambda th: (lambda ev: (ev.f, ev.gradient))(evaluate(th)))
        else:
            def fd(th):
                f = evaluate(th).f
                return f, approx_fprime(th, lambda x: evaluate(x).f, 1e-7)
            fun = _Memo(fd)
        iterations = [0]
        watch = plateau_watch() if plateau else None

        def count(_):           # also when the time cap stops it mid-run
            iterations[0] += 1
            if watch is not None and watch.observe(best["f"], np.zeros(0)):
                raise _Plateau() if watch.stopped == "plateau" else _Stopped()

        bfgs_options = {"maxiter": opts.max_iterations, "gtol": opts.tolerance}
        try:
            H0 = initial_inverse_hessian(red.gauss_newton(th0, PP), fun(th0)[1])
            if H0 is not None:
                bfgs_options["hess_inv0"] = H0
            res = minimize(fun, th0, jac=True, method="BFGS", callback=count, options=bfgs_options)
            status = "Solve_Succeeded" if res.success else f"BFGS: {res.message}"
            converged = bool(res.success)
        except _TimeUp:
            status, converged = "Maximum_WallTime_Exceeded", False
        except _Stopped:
            status, converged = "Stopped_By_Caller", False
        except _Plateau:
            status, converged = "Feasible_Objective_Plateau", True
        wall = time.perf_counter() - t_start
        theta = best["theta"]
        Z = best["Z"] if "Z" in best else red.evaluate(theta, PP).Z
        x = red.nlp_point(theta, Z, PP)
        st = red.inner.stats
        stats = {"solve_wall_s": wall, "function_evaluations": best["evals"],
                 "J_history": best["history"], "gradient": grad_mode,
                 "inner_warm_points": st.warm, "inner_refined_points": st.refined,
                 "inner_bvls_points": st.fallback}
        sol = build_solution(tr, x, p, solver="bfgs", status=status, converged=converged,
                             iterations=iterations[0], stats=stats, mode="convert")
        fp_weight = next((g.weight for g in self.goals if g.name == "footprint"), 0.0)
        sol.stats["footprint_penalty"] = fp_weight * sol.objective.get("footprint", 0.0)
        return sol

    def nlp_x(self, theta, Z, PP) -> np.ndarray:
        """Express (θ, z*) as an NLP point so both methods report alike."""
        return self.reduced.nlp_point(theta, Z, PP)


class _Memo:
    """f and ∇f of the last θ asked for."""

    def __init__(self, fun):
        self.fun, self.key, self.value = fun, None, None

    def __call__(self, theta):
        key = np.asarray(theta, float).tobytes()
        if key != self.key:
            self.key, self.value = key, self.fun(theta)
        return self.value


def initial_inverse_hessian(gauss_newton: np.ndarray, gradient: np.ndarray) -> np.ndarray | None:
    """H0 = (G + μ I)⁻¹, G the exact Gauss–Newton curvature of the goals
    that do not involve the forces — the footprint penalty, by far the
    stiffest part of the problem — and μ = MU_RELATIVE · max diag G for the
    rest (the curvature J keeps once the forces have adapted, which no
    cheap formula gives), scaled down if need be so that the first step
    −H0 ∇f moves no coefficient by more than MAX_FIRST_STEP (rad or m).
    None (SciPy's identity) without such goals."""
    top = float(np.max(np.diag(gauss_newton), initial=0.0))
    if top <= 0:
        return None
    B = gauss_newton + MU_RELATIVE * top * np.eye(len(gauss_newton))
    Li = np.linalg.solve(np.linalg.cholesky(B), np.eye(len(B)))
    H0 = Li.T @ Li
    step = float(np.max(np.abs(H0 @ gradient), initial=0.0))
    return H0 * min(1.0, MAX_FIRST_STEP / step) if step > 0 else H0
