"""``ocp analyze``: inverse dynamics, muscle geometry, centre of mass and ZMP
along a motion, written as OpenSim storage tables."""
from __future__ import annotations

from pathlib import Path

from ..errors import OcpError
from . import numbers
from .fitted_model import AS_GIVEN_HELP, model_source


def register(subparsers) -> None:
    p = subparsers.add_parser("analyze", help="evaluate the physics along a motion and write "
                                              "OpenSim-style tables",
                              description="Evaluate inverse dynamics, muscle-tendon lengths, "
                              "moment arms and lengthening speeds, the centre of mass, body "
                              "origins and the ZMP at every frame of a motion, and write them as "
                              "OpenSim storage tables.")
    p.add_argument("model", metavar="MODEL", help="'default', a native .json or an .osim file")
    p.add_argument("motion", metavar="MOTION", nargs="?",
                   help="coordinates (.mot/.sto, degrees or radians); with --setup, default: "
                        "its coordinates_file")
    p.add_argument("--setup", metavar="ID_SETUP.xml",
                   help="OpenSim InverseDynamicsTool setup: time range, low-pass cut-off, "
                        "external loads (and coordinates when MOTION is not given)")
    p.add_argument("--lowpass", type=float, metavar="HZ",
                   help="low-pass cut-off for the coordinates, filtered and differentiated as "
                        "OpenSim's InverseDynamicsTool does")
    p.add_argument("--external-loads", metavar="XML",
                   help="OpenSim ExternalLoads .xml (forces and points in ground)")
    p.add_argument("--speeds", metavar="FILE",
                   help="coordinate speeds at the motion's frames (with --accelerations); "
                        "default: differentiate a cubic B-spline of the coordinates")
    p.add_argument("--accelerations", metavar="FILE", help="coordinate accelerations (with --speeds)")
    p.add_argument("--contacts", choices=("auto", "none"), default="auto",
                   help="auto: detect foot contacts on the model's contact points and write "
                        "zmp.sto (default); none: no ZMP")
    p.add_argument("--t0", type=numbers.seconds, metavar="S", help="first time of the window")
    p.add_argument("--t1", type=numbers.seconds, metavar="S", help="last time of the window")
    p.add_argument("--as-given", action="store_true", help=AS_GIVEN_HELP)
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="result folder")
    p.add_argument("--overwrite", action="store_true", help="replace an existing analysis in DIR")
    p.set_defaults(func=_analyze)


def _coordinates(path: str):
    from ..motion.sto import read_sto  # start-up
    if Path(path).suffix.lower() not in (".mot", ".sto"):
        raise OcpError("expected model coordinates (.mot/.sto); import markers or skeletons "
                       "first with 'ocp motion import'", source=path)
    return read_sto(path)


def _analyze(args) -> int:
    from ..analysis.analyze import analyze  # start-up
    from ..analysis.write import analysis_folder, write_tables  # start-up
    from ..model import load_model  # start-up
    from ..motion.external_loads import read_external_loads  # start-up

    setup = None
    if args.setup:
        from ..motion.opensim_setup import read_id_setup  # start-up
        setup = read_id_setup(args.setup)
        if setup.time_range is not None:
            args.t0 = setup.time_range[0] if args.t0 is None else args.t0
            args.t1 = setup.time_range[1] if args.t1 is None else args.t1
        if args.lowpass is None and setup.lowpass_hz is not None and args.speeds is None:
            args.lowpass = setup.lowpass_hz
        if args.external_loads is None and setup.external_loads_file is not None:
            args.external_loads = str(setup.external_loads_file)
        if args.motion is None:
            if setup.coordinates_file is None:
                raise OcpError("the ID setup names no coordinates_file; give MOTION",
                               source=args.setup)
            args.motion = str(setup.coordinates_file)
    if args.motion is None:
        raise OcpError("give the coordinates MOTION (or an ID --setup naming its "
                       "coordinates_file)")
    if (args.speeds is None) != (args.accelerations is None):
        raise OcpError("--speeds and --accelerations go together; give both or neither")
    out = Path(args.out)
    # Checked (a read-only or full disk, a user's folder) and locked before the
    # work; written all or nothing.
    with analysis_folder(args.out, overwrite=args.overwrite) as folder:
        model = load_model(model_source(args.model, args.motion, as_given=args.as_given,
                                        doing="analysing"))
        table = _coordinates(args.motion)
        if args.setup and setup.time_range is not None:
            # OpenSim's rule: the setup's time range is cut to the motion's.
            args.t0 = max(args.t0, float(table.time[0]))
            args.t1 = min(args.t1, float(table.time[-1]))
        speeds = _coordinates(args.speeds) if args.speeds else None
        accelerations = _coordinates(args.accelerations) if args.accelerations else None
        loads = read_external_loads(args.external_loads) if args.external_loads else None
        result = analyze(model, table, external_loads=loads, speeds=speeds,
                         accelerations=accelerations, contacts=args.contacts, t0=args.t0, t1=args.t1,
                         lowpass_hz=args.lowpass)
        write_tables(result, folder.path)
    info = result.info
    lo, hi = info["time_window_s"]
    print(f"{model.name}: {info['frames']} frames, {lo:.6g}-{hi:.6g} s")
    print(f"derivatives: {result.derivatives.description}")
    if loads is not None:
        print(f"external loads: {', '.join(info['external_forces_applied']) or 'none enabled'}")
    if result.zmp is not None:
        print(f"contacts: {len(result.contact_phases)} phases on "
              f"{len(info['contacts']['points'])} contact points")
    for note in info["notes"]:
        print(f"note: {note}")
    print(f"wrote {len(result.files()) + 1} files to {out}")
    return 0
