"""Solve a B-spline collocation NLP with IPOPT (Gauss–Newton, exact or limited-memory Hessian).

A :class:`IpoptSolver` is built once per transcription (building and, with
``jit``, compiling the derivative functions is the expensive part) and can
then be called many times with new parameters (muscle scales for a fatigue
series) and warm starts.  A solve that does not converge keeps its last
iterate, marked ``converged = False`` with IPOPT's status; nothing pretends
to be converged.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import numpy as np

from ..blas_threads import pin_casadi_blas
from ..io import signals
from ..io.solver_log import TABLE_PRINT_LEVEL, SolverEvents, captured
from .assembly import lagrangian_hessian
from .closing_forces import ClosingForces
from .effort_stage import effort_scaling, held_forces_bounds, resolves_effort
from .held import pointwise_applies, polish_forces
from .options import SolverOptions, resolved_hessian
from .report import build_solution
from .solution import Solution
from .transcription import BSplineCollocation
from .watch import PLATEAU_FLOOR, PlateauRule, SolveWatch, StallRule, WatchCallback, left_over

#: IPOPT's two, and the watch's feasible plateau (ocp.convert.watch.PlateauRule).
_SUCCESS = {"Solve_Succeeded", "Solved_To_Acceptable_Level", "Feasible_Objective_Plateau"}
#: The options' own limits: a solve they stopped is not continued.
_LIMITS = {"Maximum_Iterations_Exceeded", "Maximum_WallTime_Exceeded", "Maximum_CpuTime_Exceeded"}
START_MU_MAX = 1e-4   # IPOPT's mu_max for solves from a given start (see IpoptSolver)


@dataclass
class WarmStart:
    x: np.ndarray
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None


class Solved(NamedTuple):
    """A solve's solution, and the point with its multipliers to warm-start the next."""
    solution: Solution
    warm: WarmStart


class _Phase(NamedTuple):
    """One IPOPT call: its output, statistics, status (the watch's verdict
    where it stopped IPOPT), wall time, the Hessian it used and its
    iterates (wall s from the phase's start, objective, largest violation)."""
    out: dict
    stats: dict
    status: str
    wall_s: float
    hessian: str
    history: list


# MUMPS's orderings (its ICNTL(7)).
MUMPS_AMD, MUMPS_AMF = 0, 2


def mumps_ordering(tr) -> int:
    """Approximate minimum degree instead of MUMPS's automatic choice: the
    KKT matrix is block-banded (B-spline coefficients couple neighbouring
    points only), and AMD orders it as well at less cost.  With activation
    dynamics every point also holds a state per muscle tied to the next
    point's by the collocation rows, and approximate minimum fill orders
    that for half the factorisation time (measurements: docs/conversion.md)."""
    return MUMPS_AMF if tr.muscle_state is not None else MUMPS_AMD


class IpoptSolver:
    """The options' Hessian "auto" (the default, tracking objective): each
    solve of the motion runs with the Gauss–Newton Hessian, and one that
    does not converge is continued from its last point and multipliers
    with the exact Hessian (built the first time it is needed); the
    solution's ``stats["hessian_phases"]`` then lists both.

    ``warm_hessian`` "gauss-newton": the warm-started solves (those given
    multipliers) use the Gauss–Newton Hessian (:func:`.assembly.lagrangian_hessian`)
    where the options ask for the exact one — the same NLP and the same
    solutions to the tolerance, each iteration cheaper (a fatigue series'
    re-solves; measured in docs/fatigue.md).  Ignored unless the options'
    Hessian is "exact" and the objective "tracking" (Gauss–Newton needs the
    tracking terms' curvature)."""

    def __init__(self, tr: BSplineCollocation, options: SolverOptions | None = None, *,
                 events: SolverEvents | None = None, warm_hessian: str | None = None):
        """``events``: where IPOPT's output goes while it solves (its lines
        and iterations, :mod:`ocp.io.solver_log`); IPOPT then prints at
        least its iteration table.  None: IPOPT prints at the options'
        print level to stdout."""
        self.tr = tr
        self.options = options or tr.problem.options.solver
        self.events = events
        t0 = time.perf_counter()
        pin_casadi_blas()
        nlp = tr.nlp
        o = self.options
        objective = tr.problem.options.objective
        self.hessian = resolved_hessian(o.hessian, objective)
        self.continues_exact = o.hessian == "auto" and self.hessian == "gauss-newton"
        ipopt = {
            # Gauss–Newton is our own Hessian of the Lagrangian, given as "exact".
            "hessian_approximation": "limited-memory" if o.hessian == "limited-memory" else "exact",
            "max_iter": int(o.max_iterations),
            "tol": float(o.tolerance),
            "acceptable_tol": max(10 * float(o.tolerance), 1e-4),
            # "Acceptable" is no looser on feasibility than "succeeded" (the
            # default 1e-2 would allow ~13 N·m of unclosed dynamics).
            "acceptable_constr_viol_tol": 1e-4,
            "print_level": max(int(o.print_level), TABLE_PRINT_LEVEL) if events is not None
            else int(o.print_level),
            "linear_solver": o.linear_solver,
            "max_wall_time": float(o.time_cap_s),
            "mu_strategy": "adaptive",
            "nlp_scaling_method": "gradient-based",
            "fixed_variable_treatment": "make_parameter",
            "sb": "yes",
        }
        if o.linear_solver == "mumps":
            ipopt["mumps_pivot_order"] = mumps_ordering(tr)
        # Ctrl-C / SIGTERM, and a solve that has stalled, stop IPOPT through
        # this callback (ocp.convert.watch; CasADi does not own it: keep it).
        floor = PLATEAU_FLOOR[objective]
        self._rule = StallRule(floor=floor)
        # The first phase is judged by the same rule: a window of 30
        # iterations handed the CMU kicks over to the exact Hessian while
        # Gauss–Newton was still on its way (52.8 against 42.6 s; docs/conversion.md).
        self._first_rule = self._rule
        self.watch = SolveWatch(rule=self._rule, plateau=PlateauRule(floor=floor))
        self._stop = WatchCallback(self.watch, nlp["x"].numel(), nlp["g"].numel(), nlp["p"].numel())
        opts = {"ipopt": ipopt, "print_time": False, "error_on_fail": False,
                "iteration_callback": self._stop}
        opts.update(nlp["derivatives"])
        if o.jit:
            opts.update({"jit": True, "compiler": "shell",
                         "jit_options": {"flags": ["-O1"], "verbose": False}})
        problem = {"x": nlp["x"], "p": nlp["p"], "f": nlp["f"], "g": nlp["g"]}
        self.solver = ca.nlpsol("conversion", "ipopt", problem, opts)
        # From a given start (the capture with its closing forces, or a
        # previous solution) the barrier parameter is capped: adaptive μ
        # otherwise raises it to ~1e-2 in the first iterations, pushing the
        # start back into the interior, and the exact Hessian's large inertia
        # corrections then crawl back (measurements: docs/conversion.md).
        # Not for solves without a start: inverse mode is slower with it.
        capped = dict(ipopt, mu_max=START_MU_MAX)
        self.start_solver = ca.nlpsol("conversion_start", "ipopt", problem, dict(opts, ipopt=capped))
        # Warm starts keep the point and its multipliers: a small barrier
        # parameter and tiny bound pushes, so IPOPT does not first push a
        # good solution back into the interior.
        warm = dict(opts, ipopt=dict(capped, warm_start_init_point="yes", mu_init=1e-5,
                                     warm_start_bound_push=1e-9, warm_start_bound_frac=1e-9,
                                     warm_start_slack_bound_push=1e-9,
                                     warm_start_slack_bound_frac=1e-9,
                                     warm_start_mult_bound_push=1e-9))
        self._problem, self._warm_options = problem, dict(warm)
        self._warm_hessian = self.hessian
        if warm_hessian == "gauss-newton" and self.hessian == "exact" and objective == "tracking":
            warm["hess_lag"] = lagrangian_hessian(tr, "gauss-newton")
            self._warm_hessian = "gauss-newton"
        self.warm_solver = ca.nlpsol("conversion_warm", "ipopt", problem, warm)
        self._exact_solver = None
        self._effort_solver = None
        self.build_s = time.perf_counter() - t0
        self._closing_forces: ClosingForces | None = None

    @property
    def exact_solver(self):
        """The warm-started solver with the exact Hessian that continues an
        unconverged Gauss–Newton solve (built on first use: most solves
        never need it, and the exact Hessian's graph is the costliest to build)."""
        if self._exact_solver is None:
            t0 = time.perf_counter()
            opts = dict(self._warm_options, hess_lag=lagrangian_hessian(self.tr, "exact"))
            self._exact_solver = ca.nlpsol("conversion_exact", "ipopt", self._problem, opts)
            self.build_s += time.perf_counter() - t0
        return self._exact_solver

    @property
    def effort_solver(self):
        """The warm-started solver of inverse mode's effort stage (built on
        first use): the objective scaled by 1 / the effort goal's weight."""
        if self._effort_solver is None:
            t0 = time.perf_counter()
            ipopt = dict(self._warm_options["ipopt"], obj_scaling_factor=effort_scaling(self.tr))
            self._effort_solver = ca.nlpsol("inverse_effort", "ipopt", self._problem,
                                            dict(self._warm_options, ipopt=ipopt))
            self.build_s += time.perf_counter() - t0
        return self._effort_solver

    @property
    def closing_forces(self) -> ClosingForces:
        """Each point's least squares in its forces (built on first use, then
        kept for every solve of this problem: a series' re-solves)."""
        if self._closing_forces is None:
            self._closing_forces = ClosingForces(self.tr)
        return self._closing_forces

    def solve(self, *, fix_motion: bool = False, scale=None, ext=None,
              warm: WarmStart | None = None, mode: str | None = None, title: str | None = None) -> Solved:
        """``title``: what this solve is, for the events' log (default:
        from the arguments)."""
        tr = self.tr
        if tr.held_motion and not fix_motion:
            raise ValueError("this transcription's derivatives leave out the motion (held_motion): "
                             "it solves with fix_motion=True only")
        lbx, ubx = tr.bounds(fix_motion=fix_motion)
        lbg, ubg = tr.row_bounds(fix_motion=fix_motion)
        x0 = tr.initial_guess() if warm is None else np.asarray(warm.x, float)
        x0 = np.clip(x0, lbx, ubx)
        p = tr.parameters(scale, ext)
        args = dict(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        solver = self.solver if warm is None else self.start_solver
        if warm is not None and warm.lam_x is not None:
            args["lam_x0"] = warm.lam_x
            args["lam_g0"] = warm.lam_g
            solver = self.warm_solver
        if title is None:
            title = ("the motion held" if fix_motion else "conversion") + (" (warm start)" if warm else "")
        first = self._warm_hessian if solver is self.warm_solver else self.hessian
        phases = [self._ipopt(solver, args, lbg, ubg, title, self._first_rule, first)]
        last = phases[0]
        # The exact Hessian continues within what is left of the options'
        # budget: a solve stopped by max_iterations or time_cap_s stays stopped.
        left, seconds = self._budget_left(phases)
        if (self.continues_exact and not fix_motion and last.status not in _SUCCESS | _LIMITS
                and left > 0 and seconds > 0 and np.all(np.isfinite(np.asarray(last.out["x"])))):
            resume = dict(args, x0=last.out["x"], lam_x0=last.out["lam_x"], lam_g0=last.out["lam_g"])
            phases.append(self._ipopt(self.exact_solver, resume, lbg, ubg,
                                      f"{title}: the exact Hessian from the Gauss–Newton point",
                                      self._rule, "exact", budget=(left, seconds)))
            last = phases[-1]
        effort = None
        left, seconds = self._budget_left(phases)
        if (fix_motion and resolves_effort(tr) and last.status in _SUCCESS and left > 0 and seconds > 0
                and np.all(np.isfinite(np.asarray(last.out["x"])))):
            effort = self._effort_phase(args, last, title, budget=(left, seconds))
            phases.append(effort)
            if effort.status in _SUCCESS:
                last = effort
        out, status = last.out, last.status
        wall = sum(ph.wall_s for ph in phases)
        stats = {
            "solve_wall_s": wall,
            "build_s": self.build_s,
            "compiled": list(tr.compile_log),
            "iterations": sum(int(ph.stats.get("iter_count", 0)) for ph in phases),
            "hessian": first,
            "n_variables": int(tr.layout.n),
            "n_constraints": int(tr.nlp["g"].numel()),
        }
        if effort is not None:
            stats["effort_stage"] = {"status": effort.status, "iterations": int(effort.stats.get("iter_count", 0)),
                                     "solve_wall_s": effort.wall_s, "used": last is effort,
                                     "objective_scaling": effort_scaling(tr)}
        elif len(phases) > 1:
            stats["hessian_phases"] = [{"hessian": ph.hessian, "status": ph.status,
                                        "iterations": int(ph.stats.get("iter_count", 0)),
                                        "solve_wall_s": ph.wall_s} for ph in phases]
        for key in ("t_wall_total", "t_wall_nlp_f", "t_wall_nlp_g", "t_wall_nlp_grad_f",
                    "t_wall_nlp_jac_g", "t_wall_nlp_hess_l", "t_wall_callback_fun"):
            if any(key in ph.stats for ph in phases):
                stats[key] = float(sum(ph.stats.get(key, 0.0) for ph in phases))
        evals = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp"))
        stats["function_evaluation_s"] = evals
        stats["solver_internal_s"] = max(stats.get("t_wall_total", wall) - evals, 0.0)
        g = np.asarray(out["g"]).ravel()
        # Largest violation of any constraint row (scaled units: τ by body
        # weight × height, positions in m), so that nothing hides in it.
        stats["constraint_violation"] = float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))
        x = np.asarray(out["x"]).ravel()
        # (wall s, objective, largest violation) per iteration, for the record
        stats["history"], offset = [], 0.0
        for ph in phases:
            stats["history"] += [[offset + w, f, v] for w, f, v in ph.history]
            offset += ph.wall_s
        reported = x
        if not fix_motion and pointwise_applies(tr) and np.all(np.isfinite(x)):
            # The solved motion's own forces: each point's least squares (ocp.convert.held).
            t1 = time.perf_counter()
            # From BVLS's start every time, never from the last solve's active
            # set: the forces then depend on the motion alone, so a resumed
            # series repeats the uninterrupted one (the least squares leaves
            # some activations free within its tolerance: docs/fatigue.md).
            reported, stats["forces"] = polish_forces(self.closing_forces, x, p)
            stats["forces"]["objective_ipopt"] = float(tr.objective_function(x, p))
            stats["forces"]["wall_s"] = time.perf_counter() - t1
        if status not in _SUCCESS and self.watch.stopped != "signal":
            # One line for the user: why, and what is left (ocp.convert.watch) —
            # at the point reported, with its own forces, as metrics.json has it.
            last = self.watch.history[-1] if self.watch.history else None
            stats["stop_reason"] = (self.watch.reason(tr, reported, stats["iterations"])
                                    if self.watch.stopped == "stall"
                                    else f"{status} after {stats['iterations']} iterations; "
                                         f"{left_over(tr, reported, last)}")
            if "hessian_phases" in stats:
                # Say that the exact Hessian took over, and how far each got.
                stats["stop_reason"] += " (" + ", then ".join(
                    f"{p['hessian']} {p['iterations']}: {p['status']}" for p in stats["hessian_phases"]) + ")"
        sol = build_solution(tr, reported, p, solver="ipopt", status=status,
                             converged=status in _SUCCESS, iterations=stats["iterations"],
                             stats=stats, mode=mode or ("inverse" if fix_motion else "convert"))
        return Solved(sol, WarmStart(x, np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel()))

    def _budget_left(self, phases: list[_Phase]) -> tuple[int, float]:
        """(iterations, seconds) of the options' budget that ``phases`` left."""
        used = sum(int(ph.stats.get("iter_count", 0)) for ph in phases)
        return (int(self.options.max_iterations) - used,
                float(self.options.time_cap_s) - sum(ph.wall_s for ph in phases))

    def _effort_phase(self, args: dict, first: _Phase, title: str, *, budget: tuple[int, float]) -> _Phase:
        """Inverse mode's effort stage: from the first stage's point and
        multipliers, τ_ext held at its values there, the objective scaled so
        that the effort goal counts at weight 1 (ocp.convert.effort_stage).
        The objective is then a large constant plus the effort: the watch's
        objective rules would call it flat at once, so only IPOPT's own test
        and the options' budget end it (and a signal)."""
        lbx, ubx = held_forces_bounds(self.tr, first.out["x"], args["lbx"], args["ubx"])
        resume = dict(args, x0=np.clip(np.asarray(first.out["x"]).ravel(), lbx, ubx), lbx=lbx, ubx=ubx,
                      lam_x0=first.out["lam_x"], lam_g0=first.out["lam_g"])
        plateau, self.watch.plateau = self.watch.plateau, None
        try:
            return self._ipopt(self.effort_solver, resume, args["lbg"], args["ubg"],
                               f"{title}: the effort, τ_ext held", StallRule(min_iterations=10 ** 9),
                               self._warm_hessian, budget=budget)
        finally:
            self.watch.plateau = plateau

    def _ipopt(self, solver, args: dict, lbg, ubg, title: str, rule: StallRule, hessian: str, *,
               budget: tuple[int, float] | None = None) -> _Phase:
        """One IPOPT call under the watch's ``rule``; ``budget`` (iterations,
        seconds) stops it earlier than its options would."""
        self.watch.rule = rule
        self.watch.start(lbg, ubg, iterations=budget[0] if budget else None,
                         seconds=budget[1] if budget else None)
        t0 = time.perf_counter()
        # a signal stops IPOPT, then raises Interrupted when leaving quiet()
        with signals.quiet(), captured(self.events, title):
            out = solver(**args)
        wall = time.perf_counter() - t0
        st = solver.stats()
        status = str(st.get("return_status", "unknown"))
        # the watch's own verdict when it stopped IPOPT (IPOPT says User_Requested_Stop)
        status = {"stall": "Stalled", "plateau": "Feasible_Objective_Plateau",
                  "iterations": "Maximum_Iterations_Exceeded",
                  "time": "Maximum_WallTime_Exceeded"}.get(self.watch.stopped, status)
        if self.events is not None:
            self.events.solve_finished(status, int(st.get("iter_count", 0)))
        history = [[it.wall_s, it.objective, it.violation] for it in self.watch.history]
        return _Phase(out, st, status, wall, hessian, history)
