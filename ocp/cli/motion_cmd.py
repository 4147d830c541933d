"""``ocp motion``: look at captured motion files, and export model motions.

    ocp motion info FILE [--skeleton FILE.asf] [--json]

prints the format, frame count, rate, duration, channel names and every
warning the reader raised (a lying header, a column in the wrong unit, a
guessed length unit).

    ocp motion export MOTION.mot --model MODEL [--source SRC.bvh|SRC.amc [--skeleton FILE.asf]
                      [--mapping NAME|FILE] [--no-scale] [--whole-clip [--blend S]]] [--t0 S --t1 S]
                      -o OUT.(amc|bvh|csv|mot) [--overwrite] [--json]

writes a model-coordinate motion (``ocp motion import``'s or ``ocp convert``'s
motion.mot) in another form.  ``.csv``: time and one column per coordinate,
the unit in each header (``hip_flexion_r [deg]``, ``pelvis_tx [m]``).
``.mot``: the OpenSim motion again, in degrees (a window, a file in radians
normalised); for .csv/.mot, --t0/--t1 cut the rows written.  ``.bvh`` and
``.amc``: the motion applied back onto the source skeleton (``--source``, the
BVH or the AMC — with ``--skeleton``, its ASF — it was imported from) with
the hierarchy, channel layout and length unit of that file, over the source
window the motion records (--t0/--t1 name another), optionally spliced into
the whole clip (``--whole-clip``); see :mod:`ocp.cli.export_source`.
"""
from __future__ import annotations

import argparse
import importlib
import math
from pathlib import Path

from ..errors import MotionError
from . import json_out, numbers
from .inputs_kept import refuse_inputs

# Further `ocp motion` actions live in their own modules, each exposing
# ``register(actions)`` (``actions`` is the sub-parser group below); missing
# modules are skipped, as in ocp.cli.main.  `ocp motion import` goes here.
ACTION_MODULES = ("ocp.cli.motion_import_cmd",)


def register(subparsers) -> None:
    parser = subparsers.add_parser("motion", help="inspect captured motion files",
                                   description="Inspect captured motion files.")
    sub = parser.add_subparsers(dest="motion_command", metavar="ACTION",
                                parser_class=type(parser))
    sub.required = True

    info = sub.add_parser("info", help="summarise a .mot/.sto/.trc/.c3d/.bvh/.amc/.xml file, or a "
                                       "built-in motion")
    info.add_argument("file", help="motion file, or a built-in motion's name (its own contact "
                                   "phases are listed)")
    info.add_argument("--skeleton", metavar="FILE.asf",
                      help="ASF skeleton (needed for .amc files)")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.add_argument("--model", help="a body model ('default', .json, .osim): adds the foot "
                                      "contact phases of the motion on that model (markers and "
                                      "skeletons are retargeted onto it first)")
    info.set_defaults(func=_info)

    exp = sub.add_parser("export", help="write a model motion (.mot) as CSV, .mot, or BVH/AMC "
                                        "on its source skeleton",
                         description="Write a model-coordinate motion as .csv, .mot, or as "
                                     ".bvh/.amc on the source skeleton it was imported from.")
    exp.add_argument("motion", metavar="MOTION.mot", help="model coordinates (.mot/.sto), e.g. "
                                                          "a result folder's motion.mot")
    exp.add_argument("--model", required=True, metavar="MODEL",
                     help="the model of the motion: 'default', a native .json or an .osim "
                          "(for .bvh: the model given to 'ocp motion import')")
    exp.add_argument("--source", metavar="SRC.bvh|SRC.amc",
                     help="the BVH or AMC the motion was imported from (needed for .bvh/.amc "
                          "output)")
    exp.add_argument("--mapping", metavar="NAME|FILE",
                     help="the mapping the import used (default: chosen as import does)")
    exp.add_argument("--skeleton", metavar="FILE.asf", help="ASF skeleton of an .amc source")
    exp.add_argument("--no-scale", action="store_true",
                     help="the import used --no-scale (the model as it is sized)")
    exp.add_argument("--whole-clip", action="store_true",
                     help=".bvh/.amc: write the whole source clip with only the motion's window "
                          "replaced (the frames outside it are the source's)")
    exp.add_argument("--blend", type=numbers.seconds, metavar="S", default=0.0,
                     help="with --whole-clip: cross-fade the window's first and last S seconds "
                          "from the capture (default 0: the window is the motion as it is)")
    exp.add_argument("--t0", type=numbers.seconds, metavar="S",
                     help=".csv/.mot: first time written; .bvh/.amc: start of the source window "
                          "(default: the window the motion records)")
    exp.add_argument("--t1", type=numbers.seconds, metavar="S",
                     help=".csv/.mot: last time written; .bvh/.amc: end of the source window")
    exp.add_argument("-o", "--out", "--output", dest="output", required=True, metavar="OUT",
                     help="file to write: .amc, .bvh, .csv or .mot")
    exp.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    exp.add_argument("--json", action="store_true", help="print a final JSON summary line")
    exp.set_defaults(func=_export)

    for name in ACTION_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub)


def _info(args: argparse.Namespace) -> int:
    from ..motion.read import motion_info  # start-up
    from ..motion.builtin import builtin_names  # start-up
    from ..motion.source import is_builtin  # start-up

    if is_builtin(args.file):
        info = builtin_info(args.file, args.model or "default")
    elif not Path(args.file).suffix and not Path(args.file).exists():
        raise MotionError("no such file, nor a built-in motion (" + ", ".join(builtin_names()) + ")",
                          source=args.file)
    else:
        info = motion_info(args.file, skeleton=args.skeleton)
        if args.model:
            info["contact_phases"] = contact_phases(args.file, args.model, skeleton=args.skeleton)
    if args.json:
        print(json_out.dumps(info, indent=2))
        return 0
    print(f"{info['path']}: {info['format']}")
    if info.get("description"):
        print(f"  {info['description']}")
    print(f"  frames      {info['frames']}")
    for key, label, unit in (("rate_hz", "rate", "Hz"), ("duration_s", "duration", "s")):
        value = info[key]
        print(f"  {label:<11} " + ("n/a" if value is None else f"{value:.6g} {unit}"))
    for key in ("in_degrees", "file_units", "length_unit", "datafile"):
        if key in info:
            print(f"  {key:<11} {info[key]}")
    channels = info["channels"]
    shown = ", ".join(channels[:20]) + (f", ... ({len(channels) - 20} more)"
                                        if len(channels) > 20 else "")
    print(f"  channels    {len(channels)}: {shown}")
    if info.get("suspicious_columns"):
        print(f"  suspicious  {', '.join(info['suspicious_columns'])}")
    for w in info["warnings"]:
        print(f"  warning: {w}")
    for ph in info.get("contact_phases", []):
        print(f"  contact     {ph['point']}: {ph['t_start']:.3f}–{ph['t_end']:.3f} s at "
              + ", ".join(f"{v:.3f}" for v in ph["footprint"]) + (" (slides)" if ph.get("slides") else ""))
    return 0


def builtin_info(name: str, model_spec) -> dict:
    """The summary of a built-in motion on the model (the default one): as
    a file's, with its description and its own contact phases, in seconds."""
    from ..model import load_model  # start-up
    from ..motion.builtin import make_motion  # start-up

    motion = make_motion(name, load_model(model_spec))
    t = motion.times
    duration = float(t[-1] - t[0])
    return {"format": "built-in motion", "path": name, "description": motion.description,
            "frames": int(len(t)), "rate_hz": (len(t) - 1) / duration if duration > 0 else None,
            "duration_s": duration, "channels": list(motion.coordinates), "warnings": [],
            "contact_phases": [{"point": c.point, "t_start": float(t[0] + c.start * duration),
                                "t_end": float(t[0] + c.end * duration), "footprint": list(c.footprint),
                                "slides": c.slides} for c in motion.contacts]}


def contact_phases(path, model_spec, *, skeleton=None) -> list[dict]:
    """Contact phases of the motion in ``path`` on the model: coordinate files
    directly, markers and skeletons after retargeting."""
    from pathlib import Path  # start-up

    from ..model import load_model  # start-up
    from ..motion.contacts import detect_contact_phases  # start-up
    from ..motion.coordinates import independent_table, model_coordinates  # start-up
    from ..motion.read import read_motion  # start-up
    from ..motion.tables.coordinates import CoordinateTable  # start-up

    model = load_model(model_spec)
    motion = read_motion(path, **({"skeleton": skeleton} if Path(path).suffix.lower() == ".amc" else {}))
    if isinstance(motion, CoordinateTable):
        times, q, _ = model_coordinates(motion, model, allow_extra=True)
    else:
        from ..motion.retarget import retarget  # start-up
        sized, table, _ = retarget(path, model, skeleton=skeleton)
        model = sized
        # Our own IK's radians, not a file's: a performer who turns round
        # (the Bandai kick's pelvis, 3.6 turns) is not a unit mistake.
        times, q = table.time, independent_table(model, table)
    return [{"point": d.point, "t_start": d.t_start, "t_end": d.t_end, "footprint": list(d.footprint),
             "slides": d.slides}
            for d in detect_contact_phases(model, times, q)]


# --------------------------------------------------------------------------- export
EXPORT_FORMATS = (".amc", ".bvh", ".csv", ".mot")
SOURCE_FORMATS = (".amc", ".bvh")       # written back onto the source skeleton


def _coordinate_units(model, labels) -> dict[str, str]:
    from ..motion.coordinates import rotational_coordinates  # start-up

    rotational = set(rotational_coordinates(model))
    units = {}
    for label in labels:
        if label in rotational:
            units[label] = "deg"
        elif model.is_length(label):
            units[label] = "m"
        else:
            units[label] = "-"
    return units


def _export(args: argparse.Namespace) -> int:
    from pathlib import Path  # start-up

    from ..errors import OcpError  # start-up
    from ..io import atomic_write_text  # start-up
    from ..model import load_model  # start-up
    from ..motion.coordinates import rotational_coordinates  # start-up
    from ..motion.read import read_motion  # start-up
    from ..motion.tables.coordinates import CoordinateTable  # start-up

    out = Path(args.output)
    fmt = out.suffix.lower()
    if fmt not in EXPORT_FORMATS:
        raise OcpError(f"unknown output type {out.suffix or '(no extension)'!r}; give "
                       f"{', '.join(EXPORT_FORMATS[:-1])} or {EXPORT_FORMATS[-1]}", source=out)
    if out.is_dir():
        raise OcpError("is a directory; give a file name", source=out)
    if out.exists() and not args.overwrite:
        raise OcpError("already exists; pass --overwrite to replace it", source=out)
    refuse_inputs(out, {"motion": args.motion, "--source": args.source, "--mapping": args.mapping,
                        "--skeleton": args.skeleton})
    if fmt in SOURCE_FORMATS:
        from .export_source import check_source_args  # start-up (retargeting, the writers)
        src = check_source_args(args, out, fmt)
    else:
        extra = [flag for flag, v in (("--source", args.source), ("--mapping", args.mapping),
                                      ("--skeleton", args.skeleton),
                                      ("--no-scale", args.no_scale),
                                      ("--whole-clip", args.whole_clip),
                                      ("--blend", args.blend)) if v]
        if extra:
            raise OcpError(f"{', '.join(extra)} {'is' if len(extra) == 1 else 'are'} only for "
                           ".bvh or .amc output", source=out)

    motion_path = Path(args.motion)
    table = read_motion(motion_path)
    if not isinstance(table, CoordinateTable):
        raise OcpError("is not a model-coordinate motion; give a .mot or .sto", source=motion_path)
    if table.n_frames == 0:
        raise OcpError("holds no rows", source=motion_path)
    model = load_model(args.model)
    known = set(model.coordinate_names)
    lacks = [c for c in table.labels if c not in known]
    if lacks:
        raise OcpError(f"columns the model '{model.name}' lacks: {', '.join(lacks)}; give the "
                       "model the motion belongs to", source=motion_path)

    summary: dict = {}
    if fmt in SOURCE_FORMATS:
        from .export_source import write_back  # start-up
        text, frames, written = write_back(args, table, model, motion_path, src, fmt)
        summary.update(written)
    else:
        if args.t0 is not None or args.t1 is not None:
            lo = float(table.time[0]) if args.t0 is None else args.t0
            hi = float(table.time[-1]) if args.t1 is None else args.t1
            table = table.window(lo, hi)
        rotational = rotational_coordinates(model)
        if fmt == ".csv":
            from ..motion.csv_io import format_csv  # start-up
            if not table.in_degrees:      # angles are written in degrees
                from dataclasses import replace  # start-up
                scale = [180.0 / math.pi if c in rotational else 1.0 for c in table.labels]
                table = replace(table, data=table.data * scale, in_degrees=True)
            text = format_csv(table, units=_coordinate_units(model, table.labels))
        else:
            from ..motion.sto import format_sto  # start-up
            text = format_sto(table, in_degrees=True, rotational=rotational,
                              name=table.name or "ocp motion export")
        frames = table.n_frames
        summary["columns"] = len(table.labels)
    atomic_write_text(out, text)
    summary = {"output": str(out), "frames": frames, "format": fmt[1:],
               "motion": str(motion_path), **summary, "warnings": list(table.warnings)}
    if args.json:
        print(json_out.dumps(summary))
        return 0
    line = f"{out}: {frames} frames as {fmt[1:]}"
    if fmt in SOURCE_FORMATS:
        line += (f" on {src.name} (mapping {Path(summary['mapping']).stem}; driven joints: "
                 f"{', '.join(summary['driven_joints'])})")
    else:
        line += f", {summary['columns']} coordinates"
    print(line)
    for w in summary["warnings"]:
        print(f"  warning: {w}")
    return 0
