"""``ocp series``: a motion repeated by a fatiguing body — arguments into a
:class:`~ocp.study.jobs.SeriesJob`, one line per repetition."""
from __future__ import annotations

import json
import sys
from dataclasses import replace

from ..body.changes import BodyChanges, MuscleScale
from ..body.presets import PRESETS, preset
from ..convert.options import ConversionOptions, load_options
from ..errors import OcpError
from ..io import signals
from ..model.store import load_model
from ..motion.source import MotionSpec
from ..physics.fatigue import MODELS, FatigueOptions
from ..study.jobs import ConvertJob, SeriesJob
from ..study.series import run_series


def _muscle_scale(text: str) -> MuscleScale:
    select, sep, value = text.rpartition("=")
    if not sep or not select:
        raise OcpError(f"--muscle-scale takes SELECTOR=SCALE (e.g. right_leg=0.3), got {text!r}")
    try:
        return MuscleScale(select, float(value))
    except ValueError as exc:
        raise OcpError(f"--muscle-scale {text}: {exc}") from None


def _body(args) -> BodyChanges:
    body = preset(args.body) if args.body else BodyChanges()
    extra = tuple(_muscle_scale(t) for t in args.muscle_scale or ())
    return replace(body, muscles=body.muscles + extra) if extra else body


def _fatigue(args) -> FatigueOptions:
    settings = {"model": args.fatigue_model, "parameter_set": args.parameter_set, "rest_s": args.rest}
    if args.threshold is not None:
        settings["threshold"] = args.threshold
    try:
        return FatigueOptions(**settings)
    except ValueError as exc:
        raise OcpError(str(exc), where="fatigue") from None


def _report(text: str | None) -> tuple[int, ...]:
    if not text:
        return ()
    try:
        return tuple(int(v) for v in text.split(","))
    except ValueError:
        raise OcpError(f"--report takes repetition numbers separated by commas, got {text!r}") from None


def _series(args) -> int:
    fatigue = _fatigue(args)
    body = _body(args)
    report = _report(args.report)
    options = load_options(args.options) if args.options else ConversionOptions()
    job = SeriesJob(ConvertJob(load_model(args.model), MotionSpec(args.motion, args.t0, args.t1),
                               options=options, body=body, model_source=args.model),
                    fatigue, args.repetitions, report)

    def line(i, total, e):
        toe = "" if e["peak_toe_height_m"] is None else f", {e['peak_toe_point']} peak {e['peak_toe_height_m']:.4f} m"
        print(f"repetition {i}/{total}: {e['status']}, {e['iterations']} iterations, "
              f"{e['solve_wall_s']:.2f} s{toe}, tracking rms {e['tracking_rms_deg']:.2f}°, "
              f"lowest force scale {e['min_force_scale']:.4f}", flush=True)

    try:
        rec = run_series(job, args.out, resume=args.resume, overwrite=args.overwrite, progress=line)
    except (KeyboardInterrupt, signals.Interrupted):
        # every finished repetition is checkpointed: say how to go on
        print(f"ocp: the series in {args.out} keeps its finished repetitions; the same command with "
              "--resume goes on from the last", file=sys.stderr)
        raise
    weakest = sorted(zip(rec.force_scale, rec.muscles))[:5]
    print(json.dumps({"out": str(args.out), "repetitions": len(rec.repetitions), "resumed_after": rec.resumed_after,
                      "converged": rec.converged,
                      "weakest_after": {m: round(float(f), 6) for f, m in weakest}}))
    return 0


def register(sub) -> None:
    p = sub.add_parser("series", help="repeat a motion N times with fatiguing muscles (the paper's 50 kicks)",
                       description="Solve the motion, let every muscle fatigue over the solved activations "
                                   "(and the rest after them), re-solve with the weaker muscles warm-started "
                                   "from the previous repetition, N times; each repetition is checkpointed "
                                   "in the output folder (see docs/fatigue.md).")
    p.add_argument("model", help="'default', a native model (.json) or an OpenSim model (.osim)")
    p.add_argument("motion", help="a built-in motion (front-kick, side-kick, walk, walk-two-cycles, soccer-kick, soccer-kick-capture) or a .mot/.sto file")
    p.add_argument("--repetitions", "-n", type=int, required=True, help="number of repetitions (≥ 1)")
    p.add_argument("--fatigue-model", choices=list(MODELS), default="giat",
                   help="giat: the paper's pH model; 3cc-r: three compartments with rest recovery")
    p.add_argument("--parameter-set", help="a published parameter set by name (default: giat1993 / "
                                           "general; 3cc-r also ankle, knee, trunk, shoulder, elbow, hand)")
    p.add_argument("--threshold", type=float,
                   help="giat: a muscle fatigues while its activation is above this, in (0, 1) (default 0.5)")
    p.add_argument("--rest", type=float, default=0.0, help="rest between repetitions, s (default 0)")
    p.add_argument("--body", choices=list(PRESETS), help="start from one of the paper's bodies")
    p.add_argument("--muscle-scale", action="append", metavar="SELECTOR=SCALE",
                   help="multiply the maximum force of the muscles a name, glob or group selects "
                        "(e.g. right_leg=0.3); repeatable, after --body")
    p.add_argument("--options", help="conversion options (YAML); the series needs the effort goal")
    p.add_argument("--report", help="repetitions whose run folders are kept, e.g. 1,20,50 "
                                    "(default: the first and the last)")
    p.add_argument("--t0", type=float, help="first time of the window (s)")
    p.add_argument("--t1", type=float, help="last time of the window (s)")
    p.add_argument("-o", "--out", required=True, help="series folder")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted series in --out after its last finished repetition")
    p.add_argument("--overwrite", action="store_true", help="replace a series in --out")
    p.set_defaults(func=_series)
