"""``ocp convert`` and ``ocp inverse``: arguments into a job."""
from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from ..convert.options import ConversionOptions, load_options
from ..convert.solve import INVERSE_OPTIONS
from ..model.store import load_model
from ..motion.source import MotionSpec, is_builtin
from ..study.jobs import ConvertJob, InverseJob
from ..study.run import run
from . import json_out, numbers
from .fitted_model import AS_GIVEN_HELP, model_source


def _options(path, defaults=None) -> ConversionOptions:
    """Options from ``path``; what it leaves out comes from ``defaults``."""
    if path is None:
        return defaults or ConversionOptions()
    return load_options(path, defaults=defaults)


def _convert(args) -> int:
    options = _options(args.options)
    if args.airborne:
        options = replace(options, contact=replace(options.contact, airborne=True))
    source = model_source(args.model, args.motion, as_given=args.as_given, doing="converting")
    job = ConvertJob(load_model(source), MotionSpec(args.motion, args.t0, args.t1, args.contacts,
                                                    fill_missing=args.fill_missing),
                     options=options, model_source=source)
    record = run(job, args.out, overwrite=args.overwrite)
    # What was done to a capture before solving (the floor it was moved onto,
    # a treadmill's belt taken out, the phases detected) changes the motion
    # the result is judged against: said on stderr as well as in problem.json.
    # A built-in motion's first note is its description, not news.
    _notes(record.notes[1:] if is_builtin(args.motion) else record.notes)
    _report(args.out, record.metrics)
    return 0


def _notes(notes) -> None:
    for note in notes:
        print(f"ocp: note: {note}", file=sys.stderr)


def _inverse(args) -> int:
    # Function-based paths are fitted to the model they came with, not to a sized body.
    source = args.model if args.function_based_paths else model_source(
        args.model, args.motion, as_given=args.as_given, doing="checking")
    job = InverseJob(load_model(source, function_based_paths=args.function_based_paths),
                     MotionSpec(args.motion, args.t0, args.t1, args.contacts, fill_missing=args.fill_missing),
                     # Settings an options file leaves out keep ocp inverse's own defaults.
                     options=_options(args.options, defaults=INVERSE_OPTIONS),
                     external_loads=args.external_loads, points=args.points, model_source=source,
                     lowpass_hz=args.lowpass)
    record = run(job, args.out, overwrite=args.overwrite)
    # Said where it is read: a motion checked without any ground (no loads,
    # no phases) has the root carry the body's weight, and "converged" alone
    # would read as a clean check.
    _notes(record.notes)
    _report(args.out, record.metrics)
    return 0


def _report(out, metrics: dict) -> None:
    keys = ("converged", "status", "iterations", "solve_wall_s", "objective", "tau_ext_rms",
            "balance_residual_rms", "tracking_rms_deg", "duration_s")
    print(json_out.dumps({k: metrics[k] for k in keys if k in metrics} | {"out": str(out)}))


def register(sub) -> None:
    p = sub.add_parser("convert", help="convert a motion into one the (changed) body can perform")
    p.add_argument("model", help="'default', a native model (.json) or an OpenSim model (.osim)")
    p.add_argument("motion", help="a built-in motion (front-kick, side-kick, walk, walk-two-cycles, soccer-kick, soccer-kick-capture) or a .mot/.sto file")
    p.add_argument("--options", help="conversion options (YAML)")
    p.add_argument("-o", "--out", required=True, help="result folder")
    p.add_argument("--t0", type=numbers.seconds, metavar="S", help="first time of the window")
    p.add_argument("--t1", type=numbers.seconds, metavar="S", help="last time of the window")
    p.add_argument("--overwrite", action="store_true", help="replace an existing result in --out")
    p.add_argument("--contacts", help="contact phases (YAML/JSON: the contact_phases list of 'ocp motion info --model --json', "
                        "times in s) instead of detecting them")
    p.add_argument("--as-given", action="store_true", help=AS_GIVEN_HELP)
    p.add_argument("--fill-missing", action="store_true",
                   help="hold coordinates the motion lacks at their default values")
    p.add_argument("--airborne", action="store_true",
                   help="the motion has no ground contact (contact.airborne: true): convert it "
                        "without a ground instead of refusing a body that never touches it")
    p.set_defaults(func=_convert)

    q = sub.add_parser("inverse", help="check a captured motion: muscle forces and reserves with the "
                                       "kinematics held fixed")
    q.add_argument("model", help="'default', a native model (.json) or an OpenSim model (.osim)")
    q.add_argument("motion", help="coordinates (.mot/.sto), or a built-in motion (checked with its "
                                  "own contact phases)")
    q.add_argument("--external-loads", help="OpenSim ExternalLoads .xml (measured ground reactions)")
    q.add_argument("--function-based-paths", help="OpenSim FunctionBasedPathSet .xml for the model")
    q.add_argument("--t0", type=numbers.seconds, metavar="S", help="first time of the window")
    q.add_argument("--t1", type=numbers.seconds, metavar="S", help="last time of the window")
    q.add_argument("--points", type=numbers.points, metavar="N",
                   help="number of evaluation points, 2…20000 (default: the frames, at most "
                        "two per 10 ms spline span: 200 per second of motion)")
    q.add_argument("--options", help="conversion options (YAML); default: MocoInverse's muscle "
                                     "settings (no passive fibre force, active curve 1.5× wider)")
    q.add_argument("--fill-missing", action="store_true",
                   help="hold coordinates the motion lacks at their default values")
    q.add_argument("--lowpass", type=numbers.cutoff_hz, metavar="HZ",
                   help="low-pass the coordinates first, as OpenSim's InverseDynamicsTool and "
                        "Static Optimization do with a cut-off (default: as captured)")
    q.add_argument("--contacts", help="contact phases (YAML/JSON, times in s; see 'ocp convert "
                                      "--contacts'): the ground acts at their points")
    q.add_argument("--as-given", action="store_true", help=AS_GIVEN_HELP + " (always with "
                   "--function-based-paths, which are fitted to MODEL)")
    q.add_argument("-o", "--out", required=True, help="result folder")
    q.add_argument("--overwrite", action="store_true", help="replace an existing result in --out")
    q.set_defaults(func=_inverse)
