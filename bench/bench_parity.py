"""The problem-as-parts rewrite against the code before it, in the same run.

The conversion core was rebuilt from hand-wired code into goals,
constraints and states (issue "one problem declared as parts").  This
section extracts the commit before the rewrite (``BEFORE``) into a temporary
folder with ``git archive``, runs the bench problems through each tree's own
command line — alternately, so machine load falls on both alike — with
what the rewrite added switched off (ground clearance), and prints, per
problem, the objective of each (relative difference), the iteration counts,
and the ratio of the solve times (after / before; < 1 is faster).
"""
from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

from . import PROJECT, SHARED, table

BEFORE = "99164c9"     # the last commit before the rewrite
REPEATS = 2
QUICK_CASES = ("kick_full", "inverse_moco3d")


def _cases(tmp: Path) -> dict[str, list[str]]:
    m3 = SHARED / "data" / "opensim-core" / "moco_example3DWalking"
    g = SHARED / "data" / "opensim-models"
    paper = tmp / "paper.yaml"
    paper.write_text("objective: paper\n")
    cases = {
        "kick_full": ["convert", "default", "front-kick"],
        "kick_weak30": ["convert", str(tmp / "weak30.json"), "front-kick"],
        "kick_weak30_paper": ["convert", str(tmp / "weak30.json"), "front-kick", "--options", str(paper)],
        "walk": ["convert", "default", "walk"],
        "walk_limp": ["convert", str(tmp / "limp.json"), "walk"],
    }
    if m3.is_dir():
        cases["inverse_moco3d"] = ["inverse", str(m3 / "subject_walk_scaled.osim"), str(m3 / "coordinates.sto"),
                                   "--function-based-paths", str(m3 / "subject_walk_scaled_FunctionBasedPathSet.xml"),
                                   "--external-loads", str(m3 / "grf_walk.xml"), "--t0", "0.48", "--t1", "1.61",
                                   "--points", "58", "--fill-missing"]
        cases["inverse_gait2392"] = ["inverse", str(g / "models" / "gait2392_subject01_simbody.osim"),
                                     str(g / "gait2392_walk" / "subject01_walk1_ik.mot"), "--external-loads",
                                     str(g / "gait2392_walk" / "subject01_walk1_grf.xml"), "--t0", "0.5",
                                     "--t1", "2.5"]
    return cases


def _bodies(tmp: Path) -> None:
    from ocp.model import load_model
    from ocp.model.native import dumps_model
    model = load_model("default")

    def side(scale, suffix):
        doc = json.loads(dumps_model(dataclasses.replace(model, muscles=tuple(
            dataclasses.replace(m, max_force_scale=scale) if m.name.endswith(suffix) else m for m in model.muscles))))
        # No muscle groups: the reference commit's model reader predates them
        # (they name muscles for changes, and change nothing in the physics).
        doc.pop("muscle_groups", None)
        return json.dumps(doc)

    (tmp / "weak30.json").write_text(side(0.3, "_r"))
    (tmp / "limp.json").write_text(side(0.2, "_r"))


def _extract(commit: str, into: Path) -> Path:
    data = subprocess.run(["git", "archive", commit], cwd=PROJECT, capture_output=True, check=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(into, filter="data")
    return into


def _one(tree: Path, args: list[str], out: Path, options: Path | None) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    extra = []
    if options is not None:
        if "--options" in args:      # merge: the case's own options plus ground clearance off
            i = args.index("--options")
            merged = out.parent / f"{out.name}.yaml"
            merged.write_text(Path(args[i + 1]).read_text() + options.read_text())
            args = args[:i + 1] + [str(merged)] + args[i + 2:]
        else:
            extra = ["--options", str(options)]
    t0 = time.perf_counter()
    # cwd outside both trees: `python -m` puts the working directory first on sys.path
    proc = subprocess.run([sys.executable, "-m", "ocp", *args, *extra, "--out", str(out)],
                          env=env, capture_output=True, text=True, cwd=out.parent)
    wall = time.perf_counter() - t0
    m = json.loads((out / "metrics.json").read_text()) if (out / "metrics.json").exists() else {}
    return {"rc": proc.returncode, "wall_s": wall, "solve_s": m.get("solve_wall_s"),
            "iterations": m.get("iterations"), "objective": m.get("objective"),
            "error": proc.stderr.strip().splitlines()[-1] if proc.returncode else None}


def run(quick: bool = False) -> dict:
    if not (PROJECT / ".git").exists():
        return {"skipped": "not a git checkout (the code before the rewrite comes from git)"}
    with tempfile.TemporaryDirectory(prefix="ocp-parity-") as tmp:
        tmp = Path(tmp)
        try:
            before = _extract(BEFORE, tmp / "before")
        except subprocess.CalledProcessError as exc:
            return {"skipped": f"git archive {BEFORE} failed: {exc.stderr.decode().strip()[:200]}"}
        _bodies(tmp)
        off = tmp / "no_clearance.yaml"
        off.write_text("contact: {ground_clearance: false}\n")
        cases = _cases(tmp)
        if quick:
            cases = {k: v for k, v in cases.items() if k in QUICK_CASES}
        results = {}
        for name, args in cases.items():
            runs = {"before": [], "after": []}
            for r in range(REPEATS):
                for side, tree, opts in (("before", before, None), ("after", PROJECT, off)):
                    runs[side].append(_one(tree, args, tmp / f"{name}-{side}-{r}", opts))
            results[name] = _summary(runs)
    return {"before_commit": BEFORE, "repeats": REPEATS, "cases": results}


def _summary(runs: dict) -> dict:
    def median(xs):
        xs = sorted(x for x in xs if x is not None)
        return xs[len(xs) // 2] if xs else None
    b, a = runs["before"], runs["after"]
    ob, oa = b[0]["objective"], a[0]["objective"]
    sb, sa = median([r["solve_s"] for r in b]), median([r["solve_s"] for r in a])
    wb, wa = median([r["wall_s"] for r in b]), median([r["wall_s"] for r in a])
    return {"objective_before": ob, "objective_after": oa,
            "objective_rel_diff": (abs(oa - ob) / abs(ob) if ob and oa is not None else None),
            "iterations_before": b[0]["iterations"], "iterations_after": a[0]["iterations"],
            "solve_s_before": sb, "solve_s_after": sa, "solve_ratio_after_before": (sa / sb if sa and sb else None),
            "wall_s_before": wb, "wall_s_after": wa, "wall_ratio_after_before": (wa / wb if wa and wb else None),
            "errors": [r["error"] for r in b + a if r["error"]]}


def report(r: dict) -> str:
    if "skipped" in r:
        return f"\n[parity] Problem-as-parts against the code before it: skipped — {r['skipped']}"
    rows = [[k, c["iterations_before"], c["iterations_after"], c["objective_rel_diff"], c["solve_s_before"],
             c["solve_s_after"], c["solve_ratio_after_before"], c["wall_ratio_after_before"]]
            for k, c in r["cases"].items()]
    lines = [f"\n[parity] The conversion core as parts against commit {r['before_commit']} (before the rewrite), "
             f"same run, {r['repeats']} alternating repeats, medians; ground clearance off (the rewrite's new constraint)",
             table(["problem", "iter before", "iter after", "objective rel. diff", "solve s before",
                    "solve s after", "solve after/before", "wall after/before"], rows)]
    errors = [e for c in r["cases"].values() for e in c["errors"]]
    lines += [f"  error: {e}" for e in errors]
    return "\n".join(lines)
