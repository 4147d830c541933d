"""``ocp run``, ``ocp validate`` and ``ocp list``: scenario files into jobs."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import OcpError


def _check_effector(loaded) -> None:
    from ..errors import ScenarioError  # start-up: scenario modules load CasADi
    from ..scenario.to_job import check  # start-up: scenario modules load CasADi
    for point in loaded.points:
        model = check(loaded, point)
        eff = point.scenario.outputs.effector
        if eff is not None and eff not in {p.name for p in tuple(model.contact_points) + tuple(model.markers)}:
            raise ScenarioError(f"no contact point or marker {eff!r} in model {model.name!r}",
                                source=loaded.path, where=loaded.where("outputs.effector"))


def _run(args) -> int:
    from ..scenario.execute import Progress, run_scenario  # start-up: loads CasADi
    from ..scenario.load import load_scenario, without_figures  # start-up: loads CasADi
    loaded = load_scenario(args.scenario)
    if args.no_figures:
        loaded = without_figures(loaded)
    _check_effector(loaded)
    if args.workers is not None and args.workers < 1:
        raise OcpError(f"--workers must be at least 1, got {args.workers}")
    progress = Progress(quiet=args.quiet, verbose=args.verbose)
    try:
        outcomes = run_scenario(loaded, Path(args.out) if args.out else None, resume=args.resume,
                                force=args.force, progress=progress, argv=["ocp"] + sys.argv[1:],
                                scheduler=args.scheduler, workers=args.workers)
    finally:
        progress.close()
    for o in outcomes:
        m = o.metrics
        print(json.dumps({"run": o.label or loaded.name, "status": o.status, "out": str(o.out),
                          "converged": m.get("converged"), "iterations": m.get("iterations"),
                          "tau_ext_rms": m.get("tau_ext_rms")}))
    return 0


def _validate(args) -> int:
    from ..scenario.load import load_scenario  # start-up: loads CasADi
    loaded = load_scenario(args.scenario)
    _check_effector(loaded)
    runs = [p.label for p in loaded.points if p.label]
    print(f"{loaded.path}: valid ({len(loaded.points)} run{'s' if len(loaded.points) != 1 else ''}"
          + (f": {', '.join(runs)}" if runs else "") + ")")
    return 0


def _from_here(path: Path) -> str:
    path = path.resolve()
    try:
        return str(path.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _list(args) -> int:
    from ..body.presets import PRESETS  # start-up
    from ..model.store import PROJECT_ROOT  # start-up
    from ..motion.builtin import NAMES  # start-up
    rows = {"models": ["default"] + sorted(p.stem for p in (PROJECT_ROOT / "models").glob("*.json")
                                           if p.stem != "default"),
            "motions": list(NAMES),
            "bodies": list(PRESETS),
            # runnable from here: relative to the current folder when inside it,
            # else absolute; the bases (a leading '_') are extended, not run
            "scenarios": sorted(_from_here(p) for folder in ("paper", "real")
                                for p in (PROJECT_ROOT / "scenarios" / folder).glob("*.yaml")
                                if not p.name.startswith("_"))}
    if args.json:
        print(json.dumps(rows))
        return 0
    for kind, names in rows.items():
        print(f"{kind}:")
        for n in names:
            print(f"  {n}")
    return 0


def _reproduce(args) -> int:
    from ..scenario.execute import Progress  # start-up: loads CasADi
    from ..scenario.reproduce import reproduce  # start-up: loads CasADi
    only = [n.strip() for n in args.only.split(",") if n.strip()] if args.only else None
    progress = Progress(quiet=args.quiet)
    try:
        entries = reproduce(Path(args.out), only=only, progress=progress, figures=not args.no_figures)
    finally:
        progress.close()
    passed = sum(e["pass"] is True for e in entries)
    failed = sum(e["pass"] is False for e in entries)
    print(json.dumps({"claims": len(entries), "pass": passed, "fail": failed,
                      "not_run": len(entries) - passed - failed,
                      "summary": str(Path(args.out) / "summary.json")}))
    return 0


def register(sub) -> None:
    p = sub.add_parser("run", help="run a scenario file: convert (or check) a motion on a changed "
                                   "body and write a record folder")
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file (YAML; docs/scenarios.md)")
    p.add_argument("-o", "--out", metavar="DIR",
                   help="result folder (default: results/<scenario>/<timestamp>/; a sweep "
                        "writes one sub-folder per run)")
    p.add_argument("--resume", action="store_true",
                   help="keep the runs already finished in --out (the latest results/<scenario>/ "
                        "folder without --out) and do the rest; refused if their inputs changed")
    p.add_argument("--force", action="store_true",
                   help="replace finished runs in --out (only folders ocp wrote)")
    p.add_argument("--scheduler", default="local", metavar="ADDRESS",
                   help="where a sweep's runs go: 'local' (default: a local Dask cluster), a Dask "
                        "scheduler's address (tcp://host:8786), or 'serial' (one after the other here)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local cluster (default: one per run, at most one "
                        "per CPU)")
    p.add_argument("--no-figures", action="store_true",
                   help="draw no figures (the scenario's outputs.figures ignored)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="print no progress (the result lines on stdout stay)")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="away from a terminal, print every IPOPT iteration (objective, "
                        "infeasibility), not one every 10 s")
    p.set_defaults(func=_run)

    v = sub.add_parser("validate", help="check a scenario file and the files it names, run nothing")
    v.add_argument("scenario", metavar="SCENARIO", help="scenario file (YAML; docs/scenarios.md)")
    v.set_defaults(func=_validate)

    r = sub.add_parser("reproduce", help="run every experiment of the paper (scenarios/paper/) and "
                                         "check its claims: summary.json and summary.md")
    r.add_argument("-o", "--out", default="results/paper", metavar="DIR",
                   help="results folder (default: results/paper); finished runs there are kept")
    r.add_argument("--only", metavar="NAMES", help="comma-separated experiments (file stems) to run")
    r.add_argument("--no-figures", action="store_true",
                   help="draw no figures (the scenarios' outputs.figures ignored)")
    r.add_argument("-q", "--quiet", action="store_true", help="print no progress lines")
    r.set_defaults(func=_reproduce)

    ls = sub.add_parser("list", help="list the models, built-in motions, bodies and scenarios")
    ls.add_argument("--json", action="store_true", help="print one JSON line")
    ls.set_defaults(func=_list)



