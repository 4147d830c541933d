"""Conversion benchmarks on the default model and the built-in front kick.

* :func:`run_kick` — one full conversion (tracking objective) through
  a ConvertJob, and a fatigue series of warm-started re-solves.
* :func:`run_scaling` — conversion time against the number of collocation
  points and of muscles.

The solvers on the paper's problem (IPOPT against the paper's BFGS) are in
:mod:`bench.bench_solvers`; the problems here serve both.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import PROJECT, fit_exponent, table

KICK_TARGET_S = 2.0                  # issue 16: the front kick converted in under 2 s
KICK_REPEATS = 3                     # each way; the median is kept
FATIGUE_SERIES = (0.8, 0.6, 0.5, 0.4, 0.3)   # the kick stays feasible down to about 0.5
N_SPANS = (12, 25, 50, 100)          # × 2 Gauss points: N = 24, 50, 100, 200
N_SPANS_QUICK = (12, 25)
MUSCLE_STEPS = (4, 2, 1)             # keep every 4th, every 2nd, all muscles
MUSCLE_STEPS_QUICK = (4, 1)
# Time caps per IPOPT solve, so that one slow case cannot eat the budget.
# Fewer muscles make the kick harder to track (hundreds of iterations), so
# the per-iteration time is the scaling measure there.
SCALING_CAP_S = 90.0
MUSCLE_CAP_S = 20.0
MUSCLE_CAP_S_QUICK = 10.0


# ---------------------------------------------------------------- problems
def default_model():
    from ocp.model import load_model
    return load_model("default")


def right_leg_scaled(model, scale: float):
    if scale == 1.0:
        return model
    return replace(model, muscles=tuple(replace(m, max_force_scale=scale) if m.name.endswith("_r") else m
                                        for m in model.muscles))


def kick_problem(model, options):
    from ocp.convert.problem import ConversionProblem
    from ocp.convert.solve import capture_from_samples
    from ocp.motion.source import MotionSpec, load_capture
    c = load_capture(model, MotionSpec("front-kick"))
    cap = capture_from_samples(model, c.times, c.q, transcription=options.transcription)
    return ConversionProblem(model, cap, contacts=c.phases, options=options, name=c.label)


# ---------------------------------------------------------------- 2. one kick, fatigue series
def run_kick(quick: bool = False) -> dict:
    from ocp.convert.ipopt import IpoptSolver, WarmStart
    from ocp.convert.options import ConversionOptions, SolverOptions
    from ocp.motion.source import MotionSpec
    from ocp.study.jobs import ConvertJob
    from ocp.study.run import run as run_job
    from ocp.convert.transcription import BSplineCollocation
    model = default_model()
    compiled = ConversionOptions(solver=SolverOptions(compiled=True))
    walls: dict[str, list[float]] = {"plain": [], "compiled": []}
    saved = os.environ.get("OCP_CACHE_DIR")
    with tempfile.TemporaryDirectory(prefix="ocp-bench-") as tmp:
        os.environ["OCP_CACHE_DIR"] = str(Path(tmp) / "cache")
        try:
            # The conversion in a process that has converted once before (untimed):
            # imports, the muscle-path fit (remembered in-process) and CasADi's
            # first calls are paid; every point function is built anew.  The
            # whole `ocp convert` process, which pays them, is timed too.
            run_job(ConvertJob(model, MotionSpec("front-kick")), Path(tmp) / "warm-up")
            # solver.compiled: its blocks compiled once into an empty cache
            # (untimed, the cost reported), then loaded by the timed runs.
            first = run_job(ConvertJob(model, MotionSpec("front-kick"), options=compiled), Path(tmp) / "compile")
            compile_s = float(sum(c["compile_s"] for c in first.solution.stats.get("compiled", [])))
            for k in range(KICK_REPEATS):            # alternating, so that load drifts hit both
                for kind, options in (("plain", ConversionOptions()), ("compiled", compiled)):
                    t0 = time.perf_counter()
                    rec = run_job(ConvertJob(model, MotionSpec("front-kick"), options=options),
                                  Path(tmp) / f"{kind}-{k}")
                    walls[kind].append(time.perf_counter() - t0)
                    if kind == "plain":
                        metrics = rec.metrics
        finally:
            if saved is None:
                os.environ.pop("OCP_CACHE_DIR", None)
            else:
                os.environ["OCP_CACHE_DIR"] = saved
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "ocp", "convert", "default", "front-kick", "--out",
                               str(Path(tmp) / "process")], capture_output=True, text=True, check=False, cwd=PROJECT)
        process_s = time.perf_counter() - t0 if proc.returncode == 0 else None
    wall, wall_compiled = float(np.median(walls["plain"])), float(np.median(walls["compiled"]))
    out = {"kick_conversion_s": wall, "kick_process_s": process_s, "target_s": KICK_TARGET_S,
           "meets_target": wall < KICK_TARGET_S, "walls_s": walls["plain"],
           "compiled": {"kick_conversion_s": wall_compiled, "walls_s": walls["compiled"],
                        "compile_once_s": compile_s, "meets_target": wall_compiled < KICK_TARGET_S},
           "converged": metrics["converged"], "status": metrics["status"],
           "iterations": metrics["iterations"], "solve_wall_s": metrics["solve_wall_s"],
           "n_collocation": metrics["n_collocation"], "tracking_rms_deg": metrics["tracking_rms_deg"],
           "tau_ext_rms": metrics["tau_ext_rms"]}
    # Fatigue series: one solver, the right leg weakening step by step,
    # each re-solve warm-started from the previous solution.
    t0 = time.perf_counter()
    tr = BSplineCollocation(kick_problem(model, ConversionOptions()))
    solver = IpoptSolver(tr)
    build = time.perf_counter() - t0
    # The first solve starts as solve_problem starts the tracking objective:
    # from the capture's own forces (kinematics held), the point only.
    t0 = time.perf_counter()
    held = solver.solve(fix_motion=True).warm
    first, prev = solver.solve(warm=WarmStart(held.x))
    first_s = time.perf_counter() - t0
    right = np.array([m.name.endswith("_r") for m in model.muscles])
    series = []
    for s in (FATIGUE_SERIES[::2] if quick else FATIGUE_SERIES):
        scale = np.where(right, s, 1.0)
        t0 = time.perf_counter()
        sol, prev = solver.solve(scale=scale, warm=prev)
        dt = time.perf_counter() - t0
        series.append({"right_leg_scale": s, "seconds": dt, "iterations": sol.iterations,
                       "converged": sol.converged, "status": sol.status,
                       "J_scaled": sol.objective["J_scaled"],
                       "tracking_rms_deg": sol.metrics()["tracking_rms_deg"]})
    times = [x["seconds"] for x in series]
    out["fatigue"] = {"build_s": build, "first_solve_s": first_s,
                      "first_status": first.status, "first_iterations": first.iterations,
                      "series": series, "per_resolve_mean_s": float(np.mean(times)),
                      "per_resolve_max_s": float(np.max(times))}
    return out


def report_kick(r: dict) -> str:
    f = r["fatigue"]
    lines = [f"\n[2] Full conversion of the front kick (tracking objective, default model, N={r['n_collocation']})",
             f"conversion job wall time incl. building, in a process that converted once before: "
             f"{r['kick_conversion_s']:.2f} s (target < {r['target_s']:g} s: "
             f"{'MET' if r['meets_target'] else 'NOT MET'}); {r['status']}, {r['iterations']} iterations, "
             f"solve {r['solve_wall_s']:.2f} s; the whole `ocp convert default front-kick` process (imports, "
             f"path fit): {_seconds(r.get('kick_process_s'))}",
             f"the same with solver.compiled, its blocks loaded from the cache: "
             f"{r['compiled']['kick_conversion_s']:.2f} s (median of {len(r['compiled']['walls_s'])}, alternating "
             f"with the plain runs; target: {'MET' if r['compiled']['meets_target'] else 'NOT MET'}); compiling "
             f"them once beforehand, untimed: {r['compiled']['compile_once_s']:.1f} s",
             f"fatigue series: solver built once in {f['build_s']:.2f} s, first solve "
             f"{f['first_solve_s']:.2f} s ({f['first_status']}, {f['first_iterations']} iter); each re-solve "
             f"warm-started from the previous one:",
             table(["right leg ×", "re-solve s", "iter", "status", "J scaled", "tracking rms °"],
                   [[x["right_leg_scale"], x["seconds"], x["iterations"], x["status"], x["J_scaled"],
                     x["tracking_rms_deg"]] for x in f["series"]]),
             f"per re-solve: mean {f['per_resolve_mean_s']:.2f} s, max {f['per_resolve_max_s']:.2f} s"]
    return "\n".join(lines)


def _seconds(x) -> str:
    return "failed" if x is None else f"{x:.2f} s"


# ---------------------------------------------------------------- 3. scaling
def _timed_conversion(model, options) -> dict:
    from ocp.convert.solve import solve_problem
    t0 = time.perf_counter()
    sol, tr = solve_problem(kick_problem(model, options))
    wall = time.perf_counter() - t0
    solve = float(sol.stats["solve_wall_s"]) + float(sol.stats.get("initial_point", {}).get("solve_wall_s", 0.0))
    its = sol.iterations + int(sol.stats.get("initial_point", {}).get("iterations", 0))
    return {"n_collocation": tr.N, "n_spans": tr.basis.n_spans, "n_muscles": tr.layout_counts.nm,
            "n_variables": int(tr.layout.n), "seconds": wall, "solve_s": solve, "build_s": wall - solve,
            "iterations": sol.iterations, "iterations_incl_initial": its,
            "solve_s_per_iteration": solve / max(its, 1),
            "converged": sol.converged, "status": sol.status}


def run_scaling(quick: bool = False) -> dict:
    from ocp.convert.options import ConversionOptions, SolverOptions, TranscriptionOptions
    model = default_model()
    capped = SolverOptions(time_cap_s=SCALING_CAP_S)
    by_n = [_timed_conversion(model, ConversionOptions(transcription=TranscriptionOptions(n_spans=ns),
                                                       solver=capped))
            for ns in (N_SPANS_QUICK if quick else N_SPANS)]
    cap_m = MUSCLE_CAP_S_QUICK if quick else MUSCLE_CAP_S
    by_m = [_timed_conversion(replace(model, muscles=model.muscles[::step]),
                              ConversionOptions(solver=SolverOptions(time_cap_s=cap_m)))
            for step in (MUSCLE_STEPS_QUICK if quick else MUSCLE_STEPS)]
    for rows in (by_n, by_m):
        for r in rows:
            r["seconds_per_point"] = r["seconds"] / r["n_collocation"]
    return {
        "scaling": by_n, "scaling_muscles": by_m,
        "exponent_N_total": fit_exponent([r["n_collocation"] for r in by_n], [r["seconds"] for r in by_n]),
        "exponent_N_solve": fit_exponent([r["n_collocation"] for r in by_n], [r["solve_s"] for r in by_n]),
        "exponent_N_build": fit_exponent([r["n_collocation"] for r in by_n], [r["build_s"] for r in by_n]),
        "exponent_N_per_iteration": fit_exponent([r["n_collocation"] for r in by_n],
                                                 [r["solve_s_per_iteration"] for r in by_n]),
        "exponent_muscles_total": fit_exponent([r["n_muscles"] for r in by_m], [r["seconds"] for r in by_m]),
        "exponent_muscles_per_iteration": fit_exponent([r["n_muscles"] for r in by_m],
                                                       [r["solve_s_per_iteration"] for r in by_m]),
        "time_cap_s": SCALING_CAP_S, "muscle_time_cap_s": cap_m,
    }


def report_scaling(r: dict) -> str:
    cols = ["N", "spans", "muscles", "variables", "build s", "solve s", "total s", "ms/point", "iter (+init)",
            "ms/iter", "status"]
    row = lambda x: [x["n_collocation"], x["n_spans"], x["n_muscles"], x["n_variables"], x["build_s"],  # noqa: E731
                     x["solve_s"], x["seconds"], 1e3 * x["seconds_per_point"],
                     f"{x['iterations']} (+{x['iterations_incl_initial'] - x['iterations']})",
                     1e3 * x["solve_s_per_iteration"], x["status"]]
    fmt = lambda k: "n/a" if r[k] is None else f"{r[k]:.2f}"  # noqa: E731
    return "\n".join([
        f"\n[3] Scaling of the kick conversion (tracking objective, 2 Gauss points per span, "
        f"cap {r['time_cap_s']:g} s each); ms/iter = solve time over IPOPT iterations incl. the initial inverse solve (the tracking objective's start)",
        table(cols, [row(x) for x in r["scaling"]]),
        f"time ~ N^k: k = {fmt('exponent_N_total')} (total), {fmt('exponent_N_solve')} (solve), "
        f"{fmt('exponent_N_build')} (build), {fmt('exponent_N_per_iteration')} (per iteration)",
        f"by number of muscles (every 4th / every 2nd / all; cap {r['muscle_time_cap_s']:g} s per solve):",
        table(cols, [row(x) for x in r["scaling_muscles"]]),
        f"time ~ muscles^k: k = {fmt('exponent_muscles_total')} (total), "
        f"{fmt('exponent_muscles_per_iteration')} (per iteration)",
    ])
