"""``ocp motion import``: retarget captured motion onto a body model.

    ocp motion import SRC --model MODEL [--mapping NAME|FILE] [--skeleton FILE.asf]
                      [--t0 S --t1 S] [--static FILE] [--no-scale] [--mass KG]
                      [--setup IK_SETUP.xml] [--model-out FILE.json] -o OUT.mot
                      [--json] [--overwrite]

SRC is markers (.trc, .c3d) or a skeleton motion (.bvh, or .amc with
--skeleton).  The model is sized to the performer (skeletons: from their bone
lengths; markers: from a --static trial, otherwise used as given), the
coordinates are found by whole-clip inverse kinematics and written as an
OpenSim motion (.mot, angles in degrees).  The sized model is written beside
it (OUT.body.json, or --model-out) and recorded in the motion's header, so
``ocp convert MODEL OUT.mot`` uses it; sizes far from a human's are reported.
--json prints one summary line: frames, marker RMS/max (m), the sizing used and
its scale factors, whether the IK converged, and the RMS/max error and frame
count of every mapped point (``per_target``).  --setup takes an OpenSim
InverseKinematicsTool setup: its marker weights, coordinate tasks and time
range (and its marker_file when SRC is not given); see
:mod:`ocp.motion.opensim_setup`.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import OcpError
from ..motion.capture_window import CaptureWindow
from ..motion.fitted_body import body_beside, header_entries, implausible_sizes
from . import json_out, numbers
from .inputs_kept import refuse_inputs


def register(actions) -> None:
    p = actions.add_parser("import", help="retarget markers or a skeleton motion onto a model "
                                          "(writes .mot)",
                           description=__doc__.splitlines()[0])
    p.add_argument("source", metavar="SRC", nargs="?",
                   help="markers (.trc, .c3d) or skeleton motion (.bvh, .amc); with --setup, "
                        "default: the setup's marker_file")
    p.add_argument("--model", required=True, metavar="MODEL",
                   help="'default', a native .json or an OpenSim .osim model")
    p.add_argument("--mapping", metavar="NAME|FILE",
                   help="packaged mapping name or a mapping .yaml (default: from the source type)")
    p.add_argument("--skeleton", metavar="FILE.asf", help="ASF skeleton (needed for .amc files)")
    p.add_argument("--t0", type=numbers.seconds, metavar="S", help="first time to use (s)")
    p.add_argument("--t1", type=numbers.seconds, metavar="S", help="last time to use (s)")
    p.add_argument("--static", metavar="FILE", help="static marker trial to size the model from")
    p.add_argument("--no-scale", action="store_true", help="use the model as it is sized")
    p.add_argument("--mass", type=numbers.mass_kg, metavar="KG",
                   help="total mass of the sized model (0 < KG ≤ 1000)")
    p.add_argument("--setup", metavar="SETUP.xml", action="append", default=[],
                   help="OpenSim setup, repeatable: an IK setup (marker weights, coordinate "
                        "tasks, time range) and/or a Scale setup (MODEL is the generic model: "
                        "measurements, manual scales, mass, marker placement)")
    p.add_argument("--model-out", metavar="FILE.json", help="where to write the sized model (default: OUT.body.json beside the motion)")
    p.add_argument("-o", "--out", "--output", dest="output", required=True, metavar="OUT.mot",
                   help="motion to write (--output is the older spelling)")
    p.add_argument("--json", action="store_true", help="print a final JSON summary line")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files")
    p.set_defaults(func=_import)


def _check_output(path: Path, overwrite: bool, option: str = "-o") -> None:
    from ..io.run_folder import check_writable  # start-up
    if path.exists() and not overwrite:
        raise OcpError("already exists; pass --overwrite to replace it", source=path)
    if path.exists() and path.is_dir():
        raise OcpError("is a directory; give a file name", source=path)
    check_writable(path, option=option)          # before the fit, not when writing its result


def _import(args: argparse.Namespace) -> int:
    from ..motion.coordinates import rotational_coordinates  # start-up
    from ..motion.retarget import retarget  # start-up
    from ..motion.sto import format_sto  # start-up
    from ..io import atomic_write_text  # start-up

    out = Path(args.output)
    if out.suffix.lower() not in (".mot", ".sto"):
        raise OcpError("the imported motion is written as model coordinates: give a .mot or .sto "
                       "file", source=out)
    _check_output(out, args.overwrite)
    inputs = {"source": args.source, "--model": args.model, "--mapping": args.mapping,
              "--skeleton": args.skeleton, "--static": args.static, "--setup": args.setup}
    refuse_inputs(out, inputs)
    model_out = Path(args.model_out) if args.model_out else None
    sizing = not args.no_scale or args.mass is not None
    if model_out is None and sizing:
        model_out = body_beside(out)
    if model_out is not None:
        _check_output(model_out, args.overwrite, "--model-out")
        refuse_inputs(model_out, inputs)
        if model_out.suffix.lower() != ".json":
            raise OcpError("the sized model is written in ocp's native format: give a .json "
                           "file", source=model_out)
    if args.mass is not None and not args.mass > 0:
        raise OcpError(f"--mass must be positive, got {args.mass}")
    if args.no_scale and args.static:
        raise OcpError("--static sizes the model; it cannot go with --no-scale")
    setup, scale_setup = None, None
    for path in args.setup:
        from ..motion.opensim_setup import setup_kind  # start-up
        kind = setup_kind(path)
        if kind == "ScaleTool" and scale_setup is None:
            from ..motion.opensim_scale import read_scale_setup  # start-up
            scale_setup = read_scale_setup(path)
        elif kind == "InverseKinematicsTool" and setup is None:
            from ..motion.opensim_setup import read_ik_setup  # start-up
            setup = read_ik_setup(path)
        else:
            raise OcpError(f"expected at most one IK and one Scale setup; this is another "
                           f"{kind}", source=path)
    if scale_setup is not None and (args.static or args.no_scale or args.mass is not None):
        raise OcpError("a Scale setup sizes the model; it cannot go with --static, --no-scale "
                       "or --mass")
    if setup is not None:
        if setup.time_range is not None:
            args.t0 = setup.time_range[0] if args.t0 is None else args.t0
            args.t1 = setup.time_range[1] if args.t1 is None else args.t1
        if args.source is None:
            if setup.marker_file is None:
                raise OcpError("the IK setup names no marker_file; give SRC", source=args.setup)
            args.source = str(setup.marker_file)
    model_arg = args.model
    scale_report = None
    if scale_setup is not None:
        from ..model import load_model  # start-up
        from ..motion.opensim_scale import scale_with_setup  # start-up
        model_arg, scale_report = scale_with_setup(load_model(args.model), scale_setup)
    if args.source is None:
        raise OcpError("give the captured motion SRC (or an IK --setup naming its marker_file)")
    result = retarget(args.source, model_arg, mapping=args.mapping, skeleton=args.skeleton,
                      t0=args.t0, t1=args.t1, scale=not args.no_scale and scale_setup is None,
                      static=args.static,
                      total_mass=args.mass, setup=setup)
    model, table, report = result
    warnings = implausible_sizes(report["total_mass_kg"], report["scale_factors"]) if sizing else []
    sized = model_out is not None and (report["scale_factors"] or args.mass is not None
                                       or scale_setup is not None)
    if not sized:
        model_out = None
    # Everything is computed before anything is written.
    meta = header_entries(model_out, out, args.model) if model_out is not None else {}
    clip = report.get("clip") or {}
    meta.update(CaptureWindow(float(table.time[0]), float(table.time[-1]), clip.get("frames"),
                              clip.get("frame_time")).header())
    text = format_sto(table, in_degrees=True, rotational=rotational_coordinates(model),
                      name=table.name, metadata=meta)
    if model_out is not None:
        from ..model.native import dumps_model  # start-up
        model_text = dumps_model(model)
        atomic_write_text(model_out, model_text)
    atomic_write_text(out, text)
    summary = {"frames": report["frames"], "marker_rms_m": report["marker_rms_m"],
               "marker_max_m": report["marker_max_m"],
               "worst_frame_rms_m": report["worst_frame_rms_m"], "output": str(out),
               "mapping": report["mapping"], "up": report["up"],
               "scale_factors": report["scale_factors"], "total_mass_kg": report["total_mass_kg"],
               "scaling": report["scaling"], "converged": report["converged"],
               # A point never measured in the window has no error: null, not NaN.
               "per_target": {k: {f: (None if isinstance(v, float) and v != v else v) for f, v in e.items()}
                              for k, e in report["per_target"].items()}}
    if model_out is not None:
        summary["model_output"] = str(model_out)
    if scale_report is not None:
        summary["scale_setup"] = scale_report
    summary["size_warnings"] = warnings
    for w in warnings:
        print(f"ocp: warning: {args.source}: the sized body looks implausible: {w}", file=sys.stderr)
    if args.json:
        print(json_out.dumps(summary))
        return 0
    print(f"{out}: {report['frames']} frames, {len(table.labels)} coordinates "
          f"(mapping {Path(report['mapping']).stem})")
    print(f"  marker RMS {report['marker_rms_m'] * 100:.2f} cm, max "
          f"{report['marker_max_m'] * 100:.2f} cm"
          + ("" if report["good"] else "  (OpenSim's guidance: RMS < 2 cm, max < 4 cm)"))
    if scale_report is not None:
        shown = ", ".join(f"{m} {f:.3f}" for m, f in scale_report.get("measurements", {}).items())
        placed = scale_report.get("marker_placement")
        print(f"  sized by {scale_report['setup']}: {shown}"
              + (f"; markers placed (static pose RMS {placed['rms_m'] * 100:.2f} cm)"
                 if placed else ""))
    elif report["scale_factors"]:
        shown = ", ".join(f"{b} {sum(f) / 3:.3f}" for b, f in report["scale_factors"].items())
        print(f"  sized from {report['scaling']}: {shown}")
    else:
        print(f"  sizing: {report['scaling']}")
    if model_out is not None:
        print(f"  sized model written to {model_out} (recorded in {out.name}: ocp convert "
              f"{args.model} {out.name} uses it)")
    return 0
