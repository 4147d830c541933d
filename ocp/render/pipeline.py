"""Everything ``ocp render`` makes of a run folder (or a fatigue series
folder), written into a figures folder.

=====================  ==================================================
strobe.png             several poses of the motion in one picture
panels.png             strobes of this run and the ``compare`` runs, stacked
animation.mp4 / .gif   the motion at real time, labelled with variant and time
residuals.png          τ_ext and the balance residual over time
activations.png        activation heat map, grouped by side and function
joint_angles.png       converted against captured
ground_reactions.png   per foot, in body weights
zmp.png                the ZMP path in the support polygons (top view)
convergence.png        IPOPT per iteration (when the solution logged it)
emg.png                activations beside measured EMG (when given/found)
solver_timing.png      benchmark wall times (when a benchmark file is given)
fatigue.png            series: fatigue state and force scale per repetition
viewer.html            the converted motion in 3D in the browser (WebGL: orbit, zoom, play)
report.html            all of it in one self-contained page
=====================  ==================================================
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..errors import OcpError
from . import plots, plots_solver
from .animation import FPS, SIZE, gif_bytes, render_frames, write_mp4
from .files import FigureFolder, png_bytes
from .report import build_report
from .run import Run, load_run
from .strobe import N_POSES, panels_image, strobe_image
from .viewer import viewer_data, viewer_html, viewer_page

WHAT = ("strobe", "animation", "plots", "report", "all")
EMG_FILE = "electromyography.sto"


@dataclass
class Settings:
    camera: str = "three-quarter"
    strobe_camera: str = "side"
    fps: float = FPS
    size: tuple[int, int] = SIZE
    strobe_size: tuple[int, int] = (1280, 520)
    poses: int = N_POSES
    bench: Path | None = None
    emg: Path | None = None
    compare: list[Run] = field(default_factory=list)


def plot_products(run: Run, s: Settings) -> list[tuple[str, str, bytes]]:
    """(title, file name, png) of every plot that applies to the run."""
    out = [("External torques and balance residual", "residuals.png", plots.residuals(run)),
           ("Muscle activations", "activations.png", plots.activation_heatmap(run)),
           ("Joint angles, converted vs captured", "joint_angles.png", plots.joint_angles(run)),
           ("Ground reactions", "ground_reactions.png", plots.ground_reactions(run)),
           ("ZMP and support polygon", "zmp.png", plots.zmp_path(run))]
    log = plots_solver.iteration_log(run)
    if log is not None:
        out.append(("IPOPT convergence", "convergence.png", plots_solver.convergence(log)))
    emg = s.emg or find_emg(run)
    if emg is not None:
        out.append(("Activations beside measured EMG", "emg.png",
                    plots_solver.emg_beside_activations(run, plots_solver.read_emg(emg))))
    if s.bench is not None:
        out.append(("Solver timing (benchmark)", "solver_timing.png",
                    plots_solver.solver_timing(plots_solver.read_bench(s.bench))))
    return [(title, name, plots.png(fig)) for title, name, fig in out]


def find_emg(run: Run) -> Path | None:
    """``electromyography.sto`` beside the run's motion or external loads, if any."""
    for key in ("motion", "external_loads"):
        src = run.problem.get(key)
        if src and Path(src).parent.joinpath(EMG_FILE).exists():
            return Path(src).parent / EMG_FILE
    return None


def names_for(what: str, run: Run, s: Settings) -> list[str]:
    names = []
    if what in ("strobe", "all"):
        names.append("strobe.png")
        if s.compare:
            names.append("panels.png")
    if what in ("animation", "all"):
        names += ["animation.mp4", "animation.gif"]
    if what in ("plots", "all"):
        names += ["residuals.png", "activations.png", "joint_angles.png", "ground_reactions.png", "zmp.png",
                  "convergence.png", "emg.png", "solver_timing.png"]
    if what in ("report", "all"):
        names.append("report.html")
    if what == "all":
        names.append("viewer.html")
    return names


def render_run(run: Run, out: str | Path, what: str = "all", settings: Settings | None = None) -> list[Path]:
    """Write ``what`` for ``run`` into the figures folder ``out``; returns the files written."""
    if what not in WHAT:
        raise OcpError(f"unknown output '{what}'; expected one of {', '.join(WHAT)}")
    s = settings or Settings()
    folder = FigureFolder(out)
    folder.check(names_for(what, run, s))
    with folder:     # all or nothing: an error or Ctrl-C leaves the previous figures
        strobe = panels = anim = None
        figures: list[tuple[str, str, bytes]] = []
        if what in ("strobe", "report", "all"):
            strobe = png_bytes(strobe_image(run, n=s.poses, camera=s.strobe_camera, size=s.strobe_size))
            if s.compare:
                panels = png_bytes(panels_image([run] + s.compare, n=s.poses, camera=s.strobe_camera,
                                                size=(s.strobe_size[0], int(s.strobe_size[1] * 0.8))))
        if what in ("animation", "report", "all"):
            anim = render_frames(run, fps=s.fps, camera=s.camera, size=s.size)
        if what in ("plots", "report", "all"):
            figures = plot_products(run, s)
        if what in ("strobe", "all"):
            folder.write_bytes("strobe.png", strobe)
            if panels is not None:
                folder.write_bytes("panels.png", panels)
        if what in ("animation", "all"):
            folder.write_with("animation.mp4", lambda p: write_mp4(anim, p))
            gif = gif_bytes(anim)
            folder.write_bytes("animation.gif", gif)
        if what in ("plots", "all"):
            for _, name, data in figures:
                folder.write_bytes(name, data)
        if what in ("report", "all"):
            shown = [("Strobe: poses of the motion", "strobe.png", strobe)]
            if panels is not None:
                shown.append(("Variants side by side", "panels.png", panels))
            if what != "all":
                gif = gif_bytes(anim)
            view = viewer_data(run, s.fps)
            page = build_report(run, shown + figures, ("animation.gif", gif), viewer=viewer_html(view))
            folder.write_bytes("report.html", page.encode("utf-8"))
            if what == "all":
                folder.write_bytes("viewer.html", viewer_page(run, s.fps, view).encode("utf-8"))
    return folder.written


def render_series(folder: str | Path, out: str | Path, model=None, settings: Settings | None = None) -> list[Path]:
    """A fatigue series: the fatigue plot, the first / middle / last
    repetitions side by side, and a report holding both."""
    folder = Path(folder)
    s = settings or Settings()
    doc = plots_solver.read_series(folder)
    reps = sorted(doc["repetitions"], key=lambda r: r.get("index", 0))
    # A series keeps the run folders of a few repetitions only (ocp.study.series)
    kept = [r for r in reps if r.get("run")]
    if not kept:
        raise OcpError("no repetition here keeps its run folder ('run')", source=folder / "series.json")
    pick = sorted({0, len(kept) // 2, len(kept) - 1})
    runs = []
    for k in pick:
        r = kept[k]
        runs.append(load_run(folder / str(r["run"]), model, label=f"repetition {r.get('index', k)}"))
    figs = FigureFolder(out)
    figs.check(["fatigue.png", "panels.png", "report.html"])
    with figs:
        fatigue = plots.png(plots_solver.fatigue_series(doc))
        panels = png_bytes(panels_image(runs, n=s.poses, camera=s.strobe_camera,
                                        size=(s.strobe_size[0], int(s.strobe_size[1] * 0.8))))
        figs.write_bytes("fatigue.png", fatigue)
        figs.write_bytes("panels.png", panels)
        page = build_report(runs[-1], [("Fatigue across repetitions", "fatigue.png", fatigue),
                                       ("Repetitions side by side", "panels.png", panels)],
                            notes=[f"fatigue series {folder}: {len(reps)} repetitions; this page's metrics are "
                                   f"those of the last one kept ({kept[-1]['run']})"])
        figs.write_bytes("report.html", page.encode("utf-8"))
    return figs.written
