"""The conversion solvers on the paper's problem (bench section "solvers").

The front kick with the right-leg muscles weakened (infeasible as captured,
so there is something to solve), from the capture, J of eq. 9 as the
objective (``objective: paper``), solved

* by IPOPT with the exact Hessian, footprints held by the footprint
  penalty alone — **the same formulation as the paper's BFGS**;
* by IPOPT with the exact Hessian, footprints as constraints (the paper:
  "the footprints are set as constraints") — IPOPT's best formulation;
* by IPOPT limited-memory, constraints (informational);
* by the paper's BFGS made competent (:mod:`ocp.convert.bfgs`: warm-
  started per-point active set with BVLS as the fallback, its per-point
  functions mapped on the same threads as IPOPT's, an initial inverse
  Hessian from the footprint penalty's Gauss–Newton curvature), which can
  hold footprints by the penalty only.

Every method runs ``repeats`` times (3) and the median time is kept.  The
comparisons are on J: the time each needs to reach the same J (within 1 %
of the best final J of its group), counting only iterates whose feet are
within 0.1 mm of their footprints: (a) IPOPT-penalty against BFGS, one
formulation; (b) IPOPT-constraints against BFGS, each on its best.  The
asymmetries that remain are listed in ``ASYMMETRIES`` and printed beside
the numbers.

How J is followed along the way (scaled J throughout): every BFGS
evaluation's (f, J) is recorded, and the history follows its incumbent —
the least f so far, what BFGS returns when stopped (a line-search trial
can reach J ≈ 0 by throwing the feet off their footprints, so J alone
would mislead).  IPOPT's iterates are recorded through an IPOPT
iteration callback; at an iterate the τ_ext that closes the dynamics is
e + g (the variable plus the violation of its defining constraint), and f
and J are evaluated with it — the iterate's motion and forces, as for
BFGS; an iterate counts only once its friction (and, with hard
footprints, footprint) rows hold to ``KINEMATIC_TOL``.
"""
from __future__ import annotations

import time
from contextlib import contextmanager

import casadi as ca
import numpy as np

from ocp.convert.assembly import THREADS

from . import table
from .bench_conversion import default_model, kick_problem, right_leg_scaled

WITHIN = 0.01            # "same J": within 1 % of the best
J_FLOOR = 1e-12          # scaled J below this (τ_ext rms ≈ 1 mN·m) counts as zero
KINEMATIC_TOL = 1e-4     # m (footprints), body weights (friction rows)
WEAK_SCALE = 0.3
# method: (solver, objective, footprints, time cap full, quick, repeats).
# BFGS runs last: it stops at the IPOPT methods' target (see run_solvers).
METHODS = {
    "exact-penalty": ("exact", "paper", "penalty", 120.0, 30.0, 3),
    "exact": ("exact", "paper", "fixed", 120.0, 30.0, 3),
    "limited-memory": ("limited-memory", "paper", "fixed", 60.0, 20.0, 1),
    "bfgs": ("bfgs", "paper", "penalty", 300.0, 30.0, 3),
}
#: What still differs between the methods once the formulation is the same.
ASYMMETRIES = (
    "objective: IPOPT's f is the NLP's; BFGS's adds the inner least squares' ridge 1e-10·z² on the "
    "friction-edge forces no goal regularises (needed for a unique inner optimum; ~1e-12 of J's scale)",
    "joint ranges: bounds in IPOPT's NLP, not enforced by BFGS (as in the paper)",
    "stopping: IPOPT runs to its own test (tol 1e-6); BFGS is stopped once it reaches the target J with "
    "the feet held — both are judged by the time to the same J, not by their own tests",
    "start: both from the capture; IPOPT from the closing forces' KKT point (that solve counted in its "
    "time), BFGS with the Gauss-Newton initial inverse Hessian (counted in its time)",
    "threads: both map their per-point CasADi functions on the same threads; the rest is one thread for "
    "both (IPOPT: MUMPS; BFGS: SciPy's BFGS update, the active set in NumPy with SciPy BVLS as fallback; "
    "BLAS pinned to one thread)",
    "building (the NLP with its exact Hessian; BFGS's SX functions) is outside 'solve s' for both",
)


# ---------------------------------------------------------------- IPOPT iterates
class IterationLog(ca.Callback):
    """IPOPT iteration callback keeping (time, x, g) of every iterate, and
    the start time of every solver call."""

    def __init__(self):
        ca.Callback.__init__(self)
        self.sizes: dict[str, int] = {}
        self.records: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.calls: list[float] = []
        self._names = [ca.nlpsol_out(i) for i in range(ca.nlpsol_n_out())]

    def accepts(self, problem: dict) -> bool:
        """The first constrained NLP fixes the sizes; other NLPs (least
        squares helpers) are left alone."""
        if "g" not in problem or "p" not in problem:
            return False
        sizes = {"x": problem["x"].numel(), "g": problem["g"].numel(), "p": problem["p"].numel()}
        if not self.sizes:
            self.sizes = sizes
            self.construct("iteration_log", {})
        return sizes == self.sizes

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return self._names[i]

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = self._names[i]
        size = {"f": 1, "x": self.sizes["x"], "lam_x": self.sizes["x"], "g": self.sizes["g"],
                "lam_g": self.sizes["g"], "lam_p": self.sizes["p"]}[n]
        return ca.Sparsity.dense(size, 1)

    def eval(self, arg):
        now = time.perf_counter()
        self.records.append((now, np.array(arg[self._names.index("x")]).ravel(),
                             np.array(arg[self._names.index("g")]).ravel()))
        return [0]


class _TimedSolver:
    """The nlpsol Function, noting when each call starts."""

    def __init__(self, fn, log: IterationLog):
        self._fn, self._log = fn, log

    def __call__(self, *args, **kwargs):
        self._log.calls.append(time.perf_counter())
        return self._fn(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self._fn, name)


@contextmanager
def recording_iterations(log: IterationLog):
    """Give every IPOPT solver built inside the block the iteration callback
    ``log``.  IpoptSolver has no hook for one, so casadi.nlpsol is wrapped
    for the duration of the block (see the report: a hook would be better)."""
    original = ca.nlpsol

    def nlpsol(name, plugin, problem, opts=None):
        if not log.accepts(problem):
            return original(name, plugin, problem, opts or {})
        opts = dict(opts or {}, iteration_callback=log)
        return _TimedSolver(original(name, plugin, problem, opts), log)

    ca.nlpsol = nlpsol
    try:
        yield log
    finally:
        ca.nlpsol = original


def iterate_history(tr, log: IterationLog) -> list[tuple[float, float, float, np.ndarray]]:
    """(seconds since the first solver call, objective f, J_scaled, x) of the
    iterates whose footprint and friction rows hold, both evaluated with the
    τ_ext that closes the dynamics at the iterate."""
    if not log.calls:
        return []
    L = tr.layout
    n_dyn = tr.row_range("dynamics").stop      # the dynamics rows come first
    lbg, ubg = tr.nlp["lbg"][n_dyn:], tr.nlp["ubg"][n_dyn:]
    sl = L.slice("e")
    p = tr.parameters()
    t0 = log.calls[0]
    out = []
    for t, x, g in log.records:
        rest = g[n_dyn:]
        viol = float(max(np.max(lbg - rest, initial=0.0), np.max(rest - ubg, initial=0.0)))
        if viol > KINEMATIC_TOL:
            continue
        x = x.copy()
        x[sl] += g[:n_dyn]          # same (coordinate, point) order as the dynamics rows
        parts = L.split(x)
        J = float(parts["T"].squeeze()) * float(np.sum(tr.w * np.sum(parts["e"] ** 2, axis=0)))
        out.append((t - t0, float(tr.objective_function(x, p)), J, x))
    return out


class FootDrift:
    """Largest distance (per axis) of a contact point in contact from its
    footprint, over every collocation point, for an NLP point x — the same
    measure for every method's iterates."""

    def __init__(self, tr):
        self.tr, self.p = tr, tr.parameters()

    def __call__(self, x) -> float:
        tr = self.tr
        nc = tr.layout_counts.nc
        if not nc or not tr.active.any():
            return 0.0
        cp = np.asarray(tr.nlp["report"](x=x, p=self.p)["contact"]).T.reshape(tr.N, nc, 3)
        return float(np.abs(cp - tr.footprint)[tr.active].max())


def time_to(history, target: float, column: int = 1, drift=None) -> float | None:
    """First time ``history[k][column]`` (1: f, 2: J) is at or below target;
    with ``drift`` (a FootDrift), only at iterates whose feet are within
    KINEMATIC_TOL of their footprints (rows carry x, or a function giving it,
    as their last entry)."""
    for row in history:
        if row[column] <= target:
            if drift is not None:
                x = row[-1]() if callable(row[-1]) else row[-1]
                if drift(x) > KINEMATIC_TOL:
                    continue
            return float(row[0])
    return None



# ---------------------------------------------------------------- 1. solvers
def _options(method: str, cap_s: float):
    """The method's options: the paper objective (J, and the regularisers at
    their tracking sizes beside it); footprints as the method holds them."""
    from ocp.convert.options import MAX_ITERATIONS, ContactOptions, ConversionOptions, SolverOptions
    solver_name, objective, footprints = METHODS[method][:3]
    if solver_name == "bfgs":
        # The time cap (or the target, see _solve_bfgs), not an iteration
        # count, is what stops the baseline.
        solver = SolverOptions(method="bfgs", time_cap_s=cap_s, max_iterations=MAX_ITERATIONS)
    else:
        solver = SolverOptions(hessian=solver_name, time_cap_s=cap_s)
    return ConversionOptions(objective=objective, contact=ContactOptions(footprints=footprints), solver=solver)


def _solve_bfgs(problem, stop_J: float | None):
    """BfgsSolver as solve_problem runs it; the history follows the
    incumbent (least f so far), which is what BFGS returns when stopped — a
    line-search trial can have J ≈ 0 with the feet thrown off their
    footprints.  With ``stop_J`` the solve stops at the first incumbent with
    J ≤ stop_J and its feet within KINEMATIC_TOL (only the time to a target
    is measured; running on would not change it).  That check runs inside
    BFGS's clock, so its own time is taken off every later time stamp."""
    from ocp.convert.bfgs import BfgsSolver
    from ocp.convert.transcription import BSplineCollocation
    tr = BSplineCollocation(problem)
    solver = BfgsSolver(tr)
    drift = FootDrift(tr)
    L = tr.layout
    n_c = L.block("C").size
    drift(tr.initial_guess())           # builds the report function outside the clock

    def motion_x(theta):
        # Only the motion matters for the feet: C and T, the rest zero.
        C = theta[:n_c].reshape(L.shape("C"), order="F")
        return lambda: L.join({"C": C, "T": float(solver.duration_factor(theta[n_c:]))})

    history, best, spent = [], {"f": np.inf}, [0.0]

    def seen(t, ev, theta):
        if ev.f < best["f"]:
            best.update(f=ev.f, J=ev.J, x=motion_x(theta))
        history.append((t - spent[0], best["f"], best["J"], best["x"]))
        if stop_J is None or best["J"] > stop_J:
            return False
        t0 = time.perf_counter()
        done = drift(best["x"]()) <= KINEMATIC_TOL
        spent[0] += time.perf_counter() - t0
        return done

    sol = solver.solve(on_evaluation=seen, plateau=False)      # to the target, not to a plateau
    sol.stats["solve_wall_s"] -= spent[0]
    sol.stats["stop_check_s"] = spent[0]
    return sol, tr, history


def _solve_method(model, method: str, cap_s: float, stop_J: float | None = None) -> dict:
    """One method on the kick; wall time includes building."""
    from ocp.convert.solve import solve_problem
    problem = kick_problem(model, _options(method, cap_s))
    footprints = problem.options.contact.footprints
    log = IterationLog()
    t0 = time.perf_counter()
    if method == "bfgs":
        sol, tr, history = _solve_bfgs(problem, stop_J)
    else:
        with recording_iterations(log):
            sol, tr = solve_problem(problem)
    wall = time.perf_counter() - t0
    st = sol.stats
    if method == "bfgs":
        solve_s = float(st["solve_wall_s"])
        wall -= float(st["stop_check_s"])
        extra = {"function_evaluations": st["function_evaluations"], "stop_J": stop_J,
                 "stop_check_s": st["stop_check_s"], "footprint_penalty": st["footprint_penalty"],
                 "inner_warm_points": st.get("inner_warm_points"), "inner_refined_points": st.get("inner_refined_points"),
                 "inner_bvls_points": st.get("inner_bvls_points")}
    else:
        history = iterate_history(tr, log)
        feasible = len(history)
        init = st.get("initial_point", {})
        init_s = float(init.get("solve_wall_s", 0.0))
        if not init.get("ipopt_call", True):
            # Found before the first IPOPT call, so not in the iterates' clock.
            history = [(t + init_s, *rest) for t, *rest in history]
        solve_s = float(st["solve_wall_s"]) + init_s
        polish = st.get("forces")
        if polish and history:
            # What ocp delivers is IPOPT's motion with each point's least-squares
            # forces (ocp.convert.held.polish_forces), which lowers J below any
            # iterate's: the polished point is the last of the history, once
            # the polish is done (the same motion, so the same feet).
            solve_s += float(polish["wall_s"])
            history.append((solve_s, float(sol.objective["total"]), float(sol.objective["J_scaled"]),
                            history[-1][-1]))
        extra = {"initial_point": init.get("method"), "initial_point_s": init_s,
                 "initial_point_iterations": init.get("iterations"),
                 "initial_point_status": init.get("status"),
                 "iterates_recorded": len(log.records), "iterates_kinematically_feasible": feasible,
                 "function_evaluation_s": st.get("function_evaluation_s"),
                 "solver_internal_s": st.get("solver_internal_s"),
                 "polish_s": float(polish["wall_s"]) if polish else 0.0}
    m = sol.metrics()
    rows = [(t, f, J) for t, f, J, *_ in history]
    on = sol.contact_active
    drift = np.abs(sol.contact_positions - tr.footprint)[on] if on.any() else np.zeros(1)
    return {
        "method": method, "objective": problem.options.objective, "wall_s": wall, "solve_s": solve_s, "other_s": wall - solve_s,
        "f": float(sol.objective["total"]), "J": float(sol.objective["J"]),
        "J_scaled": float(sol.objective["J_scaled"]),
        "iterations": int(sol.iterations), "converged": bool(sol.converged), "status": sol.status,
        "time_cap_s": cap_s, "n_collocation": tr.N, "n_variables": int(tr.layout.n),
        "footprints": footprints, "footprint_drift_max_m": float(drift.max()),
        "tracking_rms_deg": m["tracking_rms_deg"], "tau_ext_rms": m["tau_ext_rms"],
        "balance_residual_rms": m["balance_residual_rms"], "duration_s": m["duration_s"],
        "history": rows, "_history": history, "_drift": FootDrift(tr), **extra,
    }


def _median_time(runs: list[dict], target: float, feet: bool = True) -> tuple[float | None, str | None, list]:
    """Median over the repeats of the time to J ≤ target (feet within
    KINEMATIC_TOL with ``feet``); a run that never got there counts with its
    whole solve time as a lower bound.  (median, "=" or "≥", per-run times)."""
    per = [time_to(r["_history"], target, 2, r["_drift"] if feet else None) for r in runs]
    pairs = sorted(((t, True) if t is not None else (r["solve_s"], False) for t, r in zip(per, runs)),
                   key=lambda p: p[0])
    t, reached = pairs[len(pairs) // 2]
    return float(t), "=" if reached else "≥", per


def _final_J(runs: list[dict]) -> float:
    """The J a method ends at with its feet held (median over its repeats;
    inf when no repeat held them)."""
    held = [r["J_scaled"] for r in runs if r["footprint_drift_max_m"] <= KINEMATIC_TOL]
    return float(np.median(held)) if held else np.inf


def _compare(runs: dict[str, list[dict]], ex_key: str, others: tuple[str, ...]) -> dict:
    """Median time of ``ex_key`` and of each of ``others`` to the best J any
    of them ended at with the feet on their footprints."""
    group = {k: runs[k] for k in (ex_key, *others)}
    finals = {k: _final_J(rs) for k, rs in group.items()}
    J_best = min(finals.values())
    if not np.isfinite(J_best):
        J_best = min(r["J_scaled"] for rs in group.values() for r in rs)
    ex_final = finals[ex_key] if np.isfinite(finals[ex_key]) else float(np.median([r["J_scaled"] for r in group[ex_key]]))
    targets = {"J": max(J_best * (1 + WITHIN), J_FLOOR), "exact_J": max(ex_final * (1 + WITHIN), J_FLOOR)}
    out = {"methods": [ex_key, *others], "J_best_scaled": J_best, "J_final_scaled": finals,
           "targets": targets, "speedups": {}, "t_to_s": {}, "t_to_s_runs": {}}
    for k, rs in group.items():
        med = {name: _median_time(rs, value) for name, value in targets.items()}
        out["t_to_s"][k] = {name: (t if rel == "=" else None) for name, (t, rel, _) in med.items()}
        out["t_to_s"][k]["J_feet_anywhere"] = _median_time(rs, targets["J"], feet=False)[0] \
            if _median_time(rs, targets["J"], feet=False)[1] == "=" else None
        out["t_to_s_runs"][k] = {name: per for name, (_, _, per) in med.items()}
        out.setdefault("_med", {})[k] = med
    med = out.pop("_med")
    for other in others:
        for name in targets:
            ex_t, ex_rel, _ = med[ex_key][name]
            o_t, o_rel, _ = med[other][name]
            ratio = None if ex_rel != "=" else o_t / max(ex_t, 1e-9)
            out["speedups"][f"{other}_{name}"] = {"ratio": ratio, "relation": None if ratio is None else o_rel}
    ok = finals[ex_key] <= min(finals[o] for o in others) * (1 + WITHIN) or finals[ex_key] <= J_FLOOR
    sp = out["speedups"][f"{others[0]}_J"]["ratio"]
    out["exact_J_at_or_below_others"] = bool(ok)
    out["meets_target_50x"] = bool(ok and sp is not None and sp >= 50)
    return out


def run_solvers(quick: bool = False) -> dict:
    """The IPOPT methods first; BFGS then runs until it reaches the best
    final J of IPOPT's two paper formulations (feet held), or its cap."""
    model = right_leg_scaled(default_model(), WEAK_SCALE)
    caps = {m: v[4] if quick else v[3] for m, v in METHODS.items()}
    repeats = {m: 1 if quick else v[5] for m, v in METHODS.items()}
    runs = {m: [_solve_method(model, m, caps[m]) for _ in range(repeats[m])] for m in METHODS if m != "bfgs"}
    stop = min(_final_J(runs["exact"]), _final_J(runs["exact-penalty"]))
    stop_J = max(stop * (1 + WITHIN), J_FLOOR) if np.isfinite(stop) else None
    runs["bfgs"] = [_solve_method(model, "bfgs", caps["bfgs"], stop_J) for _ in range(repeats["bfgs"])]
    comparisons = {
        # (a) one formulation for both: J of eq. 9 with the footprint penalty.
        "same_formulation": _compare(runs, "exact-penalty", ("bfgs",)),
        # (b) each method on its best: IPOPT with the footprints as
        # constraints, BFGS (unconstrained) with the penalty.
        "best_formulations": _compare(runs, "exact", ("bfgs",)),
        # Informational: IPOPT limited-memory on the constraint formulation.
        "limited_memory": _compare(runs, "exact", ("limited-memory",)),
    }
    res = {}
    for m, rs in runs.items():
        for r in rs:            # not data: the iterates and the drift measure
            del r["_history"], r["_drift"]
        kept = sorted(rs, key=lambda r: r["solve_s"])[len(rs) // 2]
        res[m] = dict(kept, repeats_solve_s=[r["solve_s"] for r in rs], repeats_J_scaled=[r["J_scaled"] for r in rs])
    return {"within": WITHIN, "J_floor_scaled": J_FLOOR, "kinematic_tol": KINEMATIC_TOL,
            "right_leg_scale": WEAK_SCALE, "time_caps_s": caps, "repeats": repeats, "bfgs_stop_J_scaled": stop_J,
            "threads": THREADS, "asymmetries": ASYMMETRIES, "methods": res, "comparisons": comparisons}


def _fmt_ratio(val, rel):
    """exact's speed-up; below 1 the other method was faster."""
    if val is None:
        return "n/a (IPOPT never got there)"
    text = f"{'≥ ' if rel == '≥' else ''}{val:.3g}×"
    return text + (f" (the other method {1 / val:.3g}× faster)" if val < 1 and rel == "=" else "")


LABELS = {"exact": "IPOPT exact, footprints as constraints", "exact-penalty": "IPOPT exact, footprint penalty",
          "limited-memory": "IPOPT limited-memory, constraints", "bfgs": "BFGS (paper), footprint penalty"}


def report_solvers(r: dict) -> str:
    cols = ["method", "footprints", "cap s", "runs", "build+post s", "solve s", "iter", "status",
            "f", "J scaled", "τ_ext rms", "foot drift mm"]
    meth = r["methods"]
    any_m = next(iter(meth.values()))
    rows = [[LABELS[k], m["footprints"], m["time_cap_s"], len(m["repeats_solve_s"]), m["other_s"], m["solve_s"],
             m["iterations"], m["status"], m["f"], m["J_scaled"], m["tau_ext_rms"],
             1e3 * m["footprint_drift_max_m"]] for k, m in meth.items()]
    lines = [f"\n[1] Conversion solvers on the paper's problem (J of eq. 9) — the front kick with the right-leg "
             f"muscles ×{r['right_leg_scale']}, from the capture; N={any_m['n_collocation']}, "
             f"{any_m['n_variables']} NLP variables; {r['threads']} threads for the per-point functions of both",
             table(cols, rows),
             "each row is the median-solve-time run of its repeats (solve s): "
             + "; ".join(f"{LABELS[k]} " + ", ".join(f"{t:.3g}" for t in m["repeats_solve_s"]) for k, m in meth.items()),
             f"BFGS stops at J ≤ {r['bfgs_stop_J_scaled']} (the better IPOPT paper formulation's final J + "
             f"{100 * r['within']:g} %) with the feet held, or at its cap",
             f"times to a J count an iterate only with its feet within {1e3 * r['kinematic_tol']:g} mm of their "
             f"footprints (all methods alike); 'same J' = within {100 * r['within']:g} % of the best final J "
             f"(below {r['J_floor_scaled']:g} scaled counts as zero); times are medians over the repeats",
             "asymmetries: " + "; ".join(r["asymmetries"])]
    titles = {"same_formulation": "(a) the same formulation (footprint penalty) both ways",
              "best_formulations": "(b) each on its best formulation: IPOPT constraints, BFGS penalty",
              "limited_memory": "informational: IPOPT exact against limited-memory, both with constraints"}
    for name, c in r["comparisons"].items():
        ex_key, *others = c["methods"]
        lines.append(f"-- {titles[name]}: best final J (scaled) {c['J_best_scaled']:.4g}, target J ≤ "
                     f"{c['targets']['J']:.4g}")
        lines.append(table(["method", "final J", "t→best J s (median)", "per run", "(feet anywhere)",
                            "t→IPOPT's own J s"],
                           [[LABELS[k], c["J_final_scaled"][k], c["t_to_s"][k]["J"],
                             ", ".join("—" if t is None else f"{t:.3g}" for t in c["t_to_s_runs"][k]["J"]),
                             c["t_to_s"][k]["J_feet_anywhere"], c["t_to_s"][k]["exact_J"]] for k in c["methods"]]))
        for other in others:
            sp, sp2 = c["speedups"][f"{other}_J"], c["speedups"][f"{other}_exact_J"]
            lines.append(f"{LABELS[ex_key]} vs {LABELS[other]}: to the best J {_fmt_ratio(sp['ratio'], sp['relation'])};"
                         f"  to IPOPT's own final J {_fmt_ratio(sp2['ratio'], sp2['relation'])}")
        if name == "limited_memory":
            continue
        verdict = "MET" if c["meets_target_50x"] else "NOT MET"
        bound = c["speedups"]["bfgs_J"]["relation"] == "≥"
        lines.append(f"goal ≥ 50× faster than BFGS to the same J, at equal or lower J: {verdict}"
                     + (" — a lower bound: BFGS never got there within its cap" if bound else "")
                     + ("" if c["exact_J_at_or_below_others"] else " (IPOPT ends at a higher J than BFGS)"))
    return "\n".join(lines)
