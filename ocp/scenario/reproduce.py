"""``make reproduce``: every experiment of the paper, run and checked.

Runs every scenario of scenarios/paper/ (files starting with ``_`` are
bases) into ``results/paper/<name>/`` — keeping runs already finished with
the same inputs — and writes ``results/paper/summary.json`` (one entry per
claim: experiment, claim, measured, pass) and ``results/paper/summary.md``
(a table per experiment: its metrics beside the paper's claim).
"""
from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputsChanged, OcpError, SolveError
from ..io import atomic_write_text
from ..model.store import PROJECT_ROOT
from .claims import evaluate
from .execute import Progress, run_scenario
from .load import load_scenario, without_figures

PAPER = PROJECT_ROOT / "scenarios" / "paper"
SHOWN = ("converged", "iterations", "solve_wall_s", "objective", "tau_ext_rms", "balance_residual_rms",
         "tracking_rms_deg", "ground_penetration_max_m", "duration_s")
TASK_SHOWN = ("effector_peak_height_m", "effector_peak_speed_m_s", "effector_min_height_m", "torso_sway_deg",
              "stance_time_s", "step_length_m")


def experiments(folder: Path = PAPER, only=None) -> list[Path]:
    files = sorted(p for p in Path(folder).glob("*.yaml") if not p.name.startswith("_"))
    if only:
        wanted = set(only)
        unknown = wanted - {p.stem for p in files}
        if unknown:
            raise OcpError(f"no experiment {sorted(unknown)[0]!r} in {folder}; expected one of: "
                           + ", ".join(p.stem for p in files))
        files = [p for p in files if p.stem in wanted]
    return files


def collect(out: Path, names) -> dict:
    """{experiment (or experiment/sweep point): metrics.json} of what is there."""
    metrics = {}
    for name in names:
        folder = out / name
        if (folder / "metrics.json").is_file():
            metrics[name] = json.loads((folder / "metrics.json").read_text())
        for sub in sorted(folder.glob("*/metrics.json")) if (folder / "sweep.json").is_file() else ():
            metrics[f"{name}/{sub.parent.name}"] = json.loads(sub.read_text())
    return metrics


def _fmt(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())
    return str(v)


def summary_md(entries: list[dict], metrics: dict) -> str:
    lines = ["# The paper's experiments, reproduced", "",
             "Written by `make reproduce` (ocp/scenario/reproduce.py) from results/paper/*/metrics.json; "
             "each claim is checked by ocp/scenario/claims.py (a difference under 1 mm, 1 cm/s or "
             "0.1° counts as none).", ""]
    by = {}
    for e in entries:
        by.setdefault(e["experiment"].split("#")[0].split("/")[0], []).append(e)
    for exp, items in by.items():
        lines += [f"## {exp}", "", "| claim | measured | pass |", "|---|---|---|"]
        for e in items:
            verdict = {True: "pass", False: "FAIL", None: "not run"}[e["pass"]]
            lines.append(f"| {e['claim']} | {_fmt(e['measured'])} | {verdict} |")
        runs = [k for k in metrics if k == exp or k.startswith(exp + "/")]
        if runs:
            lines += ["", "| run | " + " | ".join(SHOWN + TASK_SHOWN) + " |",
                      "|---" * (1 + len(SHOWN) + len(TASK_SHOWN)) + "|"]
            for k in runs:
                m = metrics[k]
                task = m.get("task") or {}
                lines.append(f"| {k} | " + " | ".join(_fmt(m.get(c)) for c in SHOWN) + " | "
                             + " | ".join(_fmt(task.get(c)) for c in TASK_SHOWN) + " |")
        lines.append("")
    return "\n".join(lines)


def reproduce(out: Path = Path("results/paper"), *, folder: Path = PAPER, only=None,
              progress: Progress | None = None, figures: bool = True) -> list[dict]:
    """Run (or keep) every experiment, then write the summary; returns its
    entries.  ``figures=False``: no run draws its figures."""
    progress = progress or Progress()
    files = experiments(folder, only)
    out = Path(out)
    failed = []
    for path in files:
        loaded = load_scenario(path)
        if not figures:
            loaded = without_figures(loaded)
        target = out / path.stem
        resume = target.exists()
        try:
            try:
                run_scenario(loaded, target, resume=resume, progress=progress,
                             argv=["ocp", "reproduce", str(path)])
            except InputsChanged:
                # Its results are of other inputs (or another ocp's settings):
                # claims must not be judged on them.  Run it again.
                progress(f"[{path.stem}] its inputs changed since its last run: running it again")
                run_scenario(loaded, target, force=True, progress=progress,
                             argv=["ocp", "reproduce", str(path)])
        except SolveError as exc:
            failed.append(exc.line())
        except OcpError as exc:
            progress(f"[{path.stem}] not run: {exc.line()}")
    names = [p.stem for p in experiments(folder)]
    metrics = collect(out, names)
    entries = evaluate(metrics)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(entries, indent=1))
    atomic_write_text(out / "summary.md", summary_md(entries, metrics))
    return entries
