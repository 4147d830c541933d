"""Solve a B-spline collocation NLP with IPOPT (exact or limited-memory Hessian).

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
from .assembly import gauss_newton_hessian
from .closing_forces import ClosingForces
from .held import pointwise_applies, polish_forces
from .options import SolverOptions
from .report import build_solution
from .solution import Solution
from .transcription import BSplineCollocation
from .watch import PLATEAU_FLOOR, PlateauRule, SolveWatch, StallRule, WatchCallback, left_over

#: IPOPT's two, and the watch's feasible plateau (ocp.convert.watch.PlateauRule).
_SUCCESS = {"Solve_Succeeded", "Solved_To_Acceptable_Level", "Feasible_Objective_Plateau"}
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


class IpoptSolver:
    """``warm_hessian`` "gauss-newton": the warm-started solves (those given
    multipliers) use the Gauss–Newton Hessian (:func:`.assembly.gauss_newton_hessian`)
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
            # Approximate minimum degree instead of MUMPS's automatic choice:
            # the KKT matrix is block-banded (B-spline coefficients couple
            # neighbouring points only), and AMD orders it as well at less
            # cost (measurements: docs/conversion.md).
            ipopt["mumps_pivot_order"] = 0
        # Ctrl-C / SIGTERM, and a solve that has stalled, stop IPOPT through
        # this callback (ocp.convert.watch; CasADi does not own it: keep it).
        floor = PLATEAU_FLOOR[tr.problem.options.objective]
        self.watch = SolveWatch(rule=StallRule(floor=floor), plateau=PlateauRule(floor=floor))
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
        if warm_hessian == "gauss-newton" and o.hessian == "exact" and tr.problem.options.objective == "tracking":
            warm["hess_lag"] = gauss_newton_hessian(tr)
        self.warm_solver = ca.nlpsol("conversion_warm", "ipopt", problem, warm)
        self.build_s = time.perf_counter() - t0
        self._closing_forces: ClosingForces | None = None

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
        self.watch.start(lbg, ubg)
        t0 = time.perf_counter()
        if title is None:
            title = ("the motion held" if fix_motion else "conversion") + (" (warm start)" if warm else "")
        # a signal stops IPOPT, then raises Interrupted when leaving quiet()
        with signals.quiet(), captured(self.events, title):
            out = solver(**args)
        wall = time.perf_counter() - t0
        st = solver.stats()
        status = str(st.get("return_status", "unknown"))
        # the watch's own verdict when it stopped IPOPT (IPOPT says User_Requested_Stop)
        status = {"stall": "Stalled", "plateau": "Feasible_Objective_Plateau"}.get(self.watch.stopped, status)
        if self.events is not None:
            self.events.solve_finished(status, int(st.get("iter_count", 0)))
        stats = {
            "solve_wall_s": wall,
            "build_s": self.build_s,
            "compiled": list(tr.compile_log),
            "iterations": int(st.get("iter_count", 0)),
            "hessian": self.options.hessian,
            "n_variables": int(tr.layout.n),
            "n_constraints": int(tr.nlp["g"].numel()),
        }
        for key in ("t_wall_total", "t_wall_nlp_f", "t_wall_nlp_g", "t_wall_nlp_grad_f",
                    "t_wall_nlp_jac_g", "t_wall_nlp_hess_l", "t_wall_callback_fun"):
            if key in st:
                stats[key] = float(st[key])
        evals = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp"))
        stats["function_evaluation_s"] = evals
        stats["solver_internal_s"] = max(stats.get("t_wall_total", wall) - evals, 0.0)
        g = np.asarray(out["g"]).ravel()
        # Largest violation of any constraint row (scaled units: τ by body
        # weight × height, positions in m), so that nothing hides in it.
        stats["constraint_violation"] = float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))
        x = np.asarray(out["x"]).ravel()
        if status not in _SUCCESS and self.watch.stopped != "signal":
            # One line for the user: why, and what is left (ocp.convert.watch).
            last = self.watch.history[-1] if self.watch.history else None
            stats["stop_reason"] = (self.watch.reason(tr, x) if self.watch.stopped else
                                    f"{status} after {stats['iterations']} iterations; "
                                    f"{left_over(tr, x, last)}")
        # (wall s, objective, largest violation) per iteration, for the record
        stats["history"] = [[it.wall_s, it.objective, it.violation] for it in self.watch.history]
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
        sol = build_solution(tr, reported, p, solver="ipopt", status=status,
                             converged=status in _SUCCESS, iterations=stats["iterations"],
                             stats=stats, mode=mode or ("inverse" if fix_motion else "convert"))
        return Solved(sol, WarmStart(x, np.asarray(out["lam_x"]).ravel(), np.asarray(out["lam_g"]).ravel()))
