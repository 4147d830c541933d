"""The paper's 50 kicks: a repetition series (``ocp.study.series.run_series``)
of the built-in front kick on the default model with the right leg's muscles
at 30 % (so that the kick needs them near their limit and fatigue shows),
Giat fatigue at threshold 0.5, 10 s of rest after each kick, the transcription of tests/physiology's
series (knot spacing 0.12 s).  Prints the first solve (from the capture,
exact Hessian), the mean of the later warm-started ones (Gauss–Newton
Hessian) with their iterations, and the total, on CasADi's virtual machine
and with the compiled per-point blocks (``solver.compiled``; their one-time
compile reported beside, never inside, the timed run).  Target: the 50
kicks in under 60 s on 2 cores.
"""
from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from . import table

REPETITIONS = 50
TARGET_S = 60.0
RIGHT_LEG_SCALE = 0.3
KNOT_SPACING_S = 0.12
REST_S = 10.0


def series_job(repetitions: int = REPETITIONS, compiled: bool = False):
    from ocp.body import BodyChanges, MuscleScale
    from ocp.convert.options import ConversionOptions, SolverOptions, TranscriptionOptions
    from ocp.model import load_model
    from ocp.motion.source import MotionSpec
    from ocp.physics.fatigue import FatigueOptions
    from ocp.study.jobs import ConvertJob, SeriesJob
    options = ConversionOptions(transcription=TranscriptionOptions(knot_spacing_s=KNOT_SPACING_S),
                                solver=SolverOptions(compiled=compiled))
    body = BodyChanges(muscles=(MuscleScale("right_leg", RIGHT_LEG_SCALE),))
    convert = ConvertJob(load_model("default"), MotionSpec("front-kick"), options=options, body=body)
    return SeriesJob(convert, FatigueOptions(threshold=0.5, rest_s=REST_S), repetitions,
                     report=tuple(sorted({1, min(20, repetitions), repetitions})))


def _measure(job) -> dict:
    from ocp.study.series import run_series
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="ocp-bench-series-") as tmp:
        t0 = time.perf_counter()
        rec = run_series(job, Path(tmp) / "series")
        total = time.perf_counter() - t0
    reps = rec.repetitions
    n = len(reps)
    later = [r["solve_wall_s"] for r in reps[1:]]
    toe = [r["peak_toe_height_m"] for r in reps]
    return {"total_s": total,
            "first_solve_s": reps[0]["solve_wall_s"], "first_wall_s": reps[0]["wall_s"],
            "later_solve_mean_s": float(np.mean(later)) if later else None,
            "later_wall_mean_s": float(np.mean([r["wall_s"] for r in reps[1:]])) if later else None,
            "later_iterations_mean": float(np.mean([r["iterations"] for r in reps[1:]])) if later else None,
            "iterations": [r["iterations"] for r in reps],
            "all_converged": rec.converged,
            "peak_toe_m": {str(i): toe[i - 1] for i in sorted({1, min(20, n), n})},
            "min_force_scale": float(np.min(rec.force_scale)),
            "load_average_start": load0, "load_average_end": os.getloadavg()[0]}


def _compile_once(job) -> float:
    """What ``solver.compiled`` costs the first time: building the series'
    NLP into an empty cache compiles its Jacobian and Hessian blocks."""
    from ocp.convert.transcription import BSplineCollocation
    from ocp.study.series import convert_problem
    tr = BSplineCollocation(convert_problem(job.convert)[2])
    tr.nlp
    return float(sum(c["compile_s"] for c in tr.compile_log))


def run(quick: bool = False) -> dict:
    """The series on CasADi's virtual machine, then with the compiled
    blocks: compiled once into an empty cache (untimed, its cost reported)
    and loaded by the timed run."""
    n = 10 if quick else REPETITIONS
    plain = _measure(series_job(n))
    saved = os.environ.get("OCP_CACHE_DIR")
    with tempfile.TemporaryDirectory(prefix="ocp-bench-cache-") as cache:
        os.environ["OCP_CACHE_DIR"] = cache
        try:
            compile_s = _compile_once(series_job(n, compiled=True))
            fast = _measure(series_job(n, compiled=True))
        finally:
            if saved is None:
                os.environ.pop("OCP_CACHE_DIR", None)
            else:
                os.environ["OCP_CACHE_DIR"] = saved
    same = plain["iterations"] == fast["iterations"]
    return dict(plain, repetitions=n, target_s=TARGET_S,
                meets_target=plain["total_s"] < TARGET_S if n == REPETITIONS else None,
                compiled=dict(fast, compile_once_s=compile_s, same_iterations_as_plain=same,
                              meets_target=fast["total_s"] < TARGET_S if n == REPETITIONS else None))


def _rows(r: dict) -> list:
    return [r["first_solve_s"], r["first_wall_s"], r["later_solve_mean_s"], r["later_wall_mean_s"],
            r["later_iterations_mean"], r["total_s"]]


def report(r: dict) -> str:
    c = r["compiled"]
    names = ["first solve (from the capture)", "first repetition, wall incl. building",
             "later warm-started solves, mean", "later repetitions, wall mean",
             "later solves' iterations, mean", "total"]
    lines = [f"\n[10] Repetition series: {r['repetitions']} front kicks, right leg × {RIGHT_LEG_SCALE}, Giat "
             f"fatigue (load average {r['load_average_start']:.1f} → {c['load_average_end']:.1f})",
             table(["", "virtual machine, s", "compiled blocks, s"],
                   [[k, a, b] for k, a, b in zip(names, _rows(r), _rows(c))]),
             f"compiled blocks: compiled once beforehand in {c['compile_once_s']:.1f} s (untimed, into an "
             f"empty cache), loaded by the timed run; same iterations at every repetition: "
             f"{'yes' if c['same_iterations_as_plain'] else 'NO'}",
             f"all converged: {'yes' if r['all_converged'] and c['all_converged'] else 'NO'}; peak kicking-toe "
             "height " + ", ".join(f"{k}: {v:.4f} m" for k, v in r["peak_toe_m"].items())
             + f"; lowest force scale {r['min_force_scale']:.3f}",
             f"target < {r['target_s']:g} s for {REPETITIONS}: "
             + {True: "MET", False: "NOT MET", None: "not measured (quick run)"}[r["meets_target"]]
             + " on the virtual machine, "
             + {True: "MET", False: "NOT MET", None: "not measured"}[c["meets_target"]]
             + " with the compiled blocks"]
    return "\n".join(lines)
