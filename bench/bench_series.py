"""The paper's 50 kicks: a repetition series (``ocp.study.series.run_series``)
of the built-in front kick on the default model with the right leg's muscles
at 30 % (so that the kick needs them near their limit and fatigue shows),
Giat fatigue at threshold 0.5, 10 s of rest after each kick, the transcription of tests/physiology's
series (knot spacing 0.12 s).  Prints the first solve (from the capture,
exact Hessian), the mean of the later warm-started ones (Gauss–Newton
Hessian) with their iterations, and the total.  Target: the 50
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


def series_job(repetitions: int = REPETITIONS):
    from ocp.body import BodyChanges, MuscleScale
    from ocp.convert.options import ConversionOptions, TranscriptionOptions
    from ocp.model import load_model
    from ocp.motion.source import MotionSpec
    from ocp.physics.fatigue import FatigueOptions
    from ocp.study.jobs import ConvertJob, SeriesJob
    options = ConversionOptions(transcription=TranscriptionOptions(knot_spacing_s=KNOT_SPACING_S))
    body = BodyChanges(muscles=(MuscleScale("right_leg", RIGHT_LEG_SCALE),))
    convert = ConvertJob(load_model("default"), MotionSpec("front-kick"), options=options, body=body)
    return SeriesJob(convert, FatigueOptions(threshold=0.5, rest_s=REST_S), repetitions,
                     report=tuple(sorted({1, min(20, repetitions), repetitions})))


def run(quick: bool = False) -> dict:
    from ocp.study.series import run_series
    n = 10 if quick else REPETITIONS
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="ocp-bench-series-") as tmp:
        t0 = time.perf_counter()
        rec = run_series(series_job(n), Path(tmp) / "series")
        total = time.perf_counter() - t0
    reps = rec.repetitions
    later = [r["solve_wall_s"] for r in reps[1:]]
    toe = [r["peak_toe_height_m"] for r in reps]
    return {"repetitions": n, "target_s": TARGET_S, "total_s": total,
            "first_solve_s": reps[0]["solve_wall_s"], "first_wall_s": reps[0]["wall_s"],
            "later_solve_mean_s": float(np.mean(later)) if later else None,
            "later_wall_mean_s": float(np.mean([r["wall_s"] for r in reps[1:]])) if later else None,
            "later_iterations_mean": float(np.mean([r["iterations"] for r in reps[1:]])) if later else None,
            "all_converged": rec.converged,
            "peak_toe_m": {str(i): toe[i - 1] for i in sorted({1, min(20, n), n})},
            "min_force_scale": float(np.min(rec.force_scale)),
            "load_average_start": load0, "load_average_end": os.getloadavg()[0],
            "meets_target": total < TARGET_S if n == REPETITIONS else None}


def report(r: dict) -> str:
    lines = [f"\n[10] Repetition series: {r['repetitions']} front kicks, right leg × {RIGHT_LEG_SCALE}, Giat "
             f"fatigue (load average {r['load_average_start']:.1f} → {r['load_average_end']:.1f})",
             table(["", "s"], [["first solve (from the capture)", r["first_solve_s"]],
                               ["first repetition, wall incl. building", r["first_wall_s"]],
                               ["later warm-started solves, mean", r["later_solve_mean_s"]],
                               ["later repetitions, wall mean", r["later_wall_mean_s"]],
                               ["total", r["total_s"]]]),
             f"later solves: {r['later_iterations_mean']:.1f} iterations on average; all converged: "
             f"{'yes' if r['all_converged'] else 'NO'}; peak kicking-toe height "
             + ", ".join(f"{k}: {v:.4f} m" for k, v in r["peak_toe_m"].items())
             + f"; lowest force scale {r['min_force_scale']:.3f}",
             f"target < {r['target_s']:g} s for {REPETITIONS}: "
             + {True: "MET", False: "NOT MET", None: "not measured (quick run)"}[r["meets_target"]]]
    return "\n".join(lines)
