"""``ocp motion``: look at captured motion files.

    ocp motion info FILE [--skeleton FILE.asf] [--json]

prints the format, frame count, rate, duration, channel names and every
warning the reader raised (a lying header, a column in the wrong unit, a
guessed length unit).
"""
from __future__ import annotations

import argparse
import importlib
import json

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

    info = sub.add_parser("info", help="summarise a .mot/.sto/.trc/.c3d/.bvh/.amc/.xml file")
    info.add_argument("file", help="motion file")
    info.add_argument("--skeleton", metavar="FILE.asf",
                      help="ASF skeleton (needed for .amc files)")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.add_argument("--model", help="a body model ('default', .json, .osim): adds the foot "
                                      "contact phases of the motion on that model (markers and "
                                      "skeletons are retargeted onto it first)")
    info.set_defaults(func=_info)

    for name in ACTION_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(sub)


def _info(args: argparse.Namespace) -> int:
    from ..motion.read import motion_info

    info = motion_info(args.file, skeleton=args.skeleton)
    if args.model:
        info["contact_phases"] = contact_phases(args.file, args.model, skeleton=args.skeleton)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"{info['path']}: {info['format']}")
    print(f"  frames      {info['frames']}")
    print(f"  rate        {info['rate_hz']:.6g} Hz")
    print(f"  duration    {info['duration_s']:.6g} s")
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
              + ", ".join(f"{v:.3f}" for v in ph["footprint"]))
    return 0


def contact_phases(path, model_spec, *, skeleton=None) -> list[dict]:
    """Contact phases of the motion in ``path`` on the model: coordinate files
    directly, markers and skeletons after retargeting."""
    from pathlib import Path

    from ..model import load_model
    from ..motion.contacts import detect_contact_phases
    from ..motion.coordinates import model_coordinates
    from ..motion.read import read_motion
    from ..motion.table import CoordinateTable

    model = load_model(model_spec)
    motion = read_motion(path, **({"skeleton": skeleton} if Path(path).suffix.lower() == ".amc" else {}))
    if isinstance(motion, CoordinateTable):
        times, q, _ = model_coordinates(motion, model, allow_extra=True)
    else:
        from ..motion.retarget import retarget
        sized, table, _ = retarget(path, model, skeleton=skeleton)
        model = sized
        times, q, _ = model_coordinates(table, model, allow_extra=True)
    return [{"point": d.point, "t_start": d.t_start, "t_end": d.t_end, "footprint": list(d.footprint)}
            for d in detect_contact_phases(model, times, q)]
