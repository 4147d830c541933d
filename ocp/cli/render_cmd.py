"""``ocp render``: pictures of a run folder — strobe, animation, plots and a
self-contained HTML report (see :mod:`ocp.render.pipeline`)."""
from __future__ import annotations

import os
from pathlib import Path

from ..errors import OcpError

FIGURES = "figures"


def register(subparsers) -> None:
    p = subparsers.add_parser("render", help="draw a run: strobe, animation, plots, HTML report",
                              description="Render a result folder of 'ocp convert' or 'ocp inverse' "
                              "off-screen: a strobe picture, an MP4 and GIF animation at real time, "
                              "plots of torques, activations, angles, ground reactions and the ZMP, "
                              "and report.html holding all of it.  A fatigue series folder "
                              "(series.json) gets its fatigue plot, its repetitions side by side and "
                              "a report.")
    p.add_argument("run", metavar="RUN_DIR", help="result folder (or fatigue series folder)")
    p.add_argument("--what", choices=("strobe", "animation", "plots", "report", "all"), default="all",
                   help="what to make (default all)")
    p.add_argument("--camera", choices=("front", "side", "three-quarter", "follow"), default=None,
                   help="camera of the animation (default three-quarter) and of the strobe "
                        "(default side)")
    p.add_argument("--model", metavar="MODEL",
                   help="the body to draw instead of RUN_DIR/model.json (the body the run solved): 'default', .json, .osim")
    p.add_argument("-o", "--out", metavar="DIR", help=f"figures folder (default RUN_DIR/{FIGURES})")
    p.add_argument("--compare", nargs="+", metavar="RUN_DIR",
                   help="other runs to show beside this one (panels.png), e.g. the same motion "
                        "on other bodies")
    p.add_argument("--labels", nargs="+", metavar="TEXT", help="panel labels, this run first")
    p.add_argument("--fps", type=float, default=30.0, help="animation frame rate (default 30)")
    p.add_argument("--size", type=int, nargs=2, metavar=("W", "H"), default=(640, 480),
                   help="animation frame size in pixels (default 640 480)")
    p.add_argument("--poses", type=int, default=6, help="poses in the strobe (default 6)")
    p.add_argument("--bench", metavar="JSON", help="benchmark results for the solver timing bars "
                                                    "(e.g. results/bench/latest.json)")
    p.add_argument("--emg", metavar="STO", help="measured EMG to plot beside the activations "
                                                "(default: electromyography.sto beside the motion)")
    p.set_defaults(func=_render)


def _render(args) -> int:
    # pyvista and matplotlib load only for this command (start-up time of the others).
    from ..render.pipeline import Settings, render_run, render_series  # start-up
    from ..render.run import load_run  # start-up

    folder = Path(args.run)
    if any(part.startswith(".") and part.endswith(".partial") for part in Path(os.path.realpath(folder)).parts):
        raise OcpError("is an unfinished run's staging folder (ocp moves it into place when the run "
                       "ends); render the finished run, or finish it with 'ocp run ... --resume'",
                       source=folder)
    if not (folder / "series.json").exists() and (folder / "series" / "series.json").exists() \
            and not (folder / "solution").exists():
        folder = folder / "series"            # an `ocp run` series: its repetitions are there
    out = Path(args.out) if args.out else folder / FIGURES
    if args.fps <= 0 or min(args.size) < 16 or args.poses < 1:
        raise OcpError("--fps must be positive, --size at least 16 × 16 pixels, --poses at least 1")
    if args.bench and not Path(args.bench).exists():
        raise OcpError("no such benchmark file", source=args.bench)
    if args.emg and not Path(args.emg).exists():
        raise OcpError("no such EMG file", source=args.emg)
    settings = Settings(fps=args.fps, size=tuple(args.size), poses=args.poses,
                        bench=Path(args.bench) if args.bench else None,
                        emg=Path(args.emg) if args.emg else None)
    if args.camera:
        settings.camera = settings.strobe_camera = args.camera
    if (folder / "series.json").exists():
        written = render_series(folder, out, args.model, settings)
    else:
        run = load_run(folder, args.model, label=args.labels[0] if args.labels else None)
        labels = list(args.labels or [])[1:]
        settings.compare = [load_run(d, args.model, label=labels[k] if k < len(labels) else None)
                            for k, d in enumerate(args.compare or [])]
        written = render_run(run, out, args.what, settings)
    for path in written:
        print(path)
    return 0
