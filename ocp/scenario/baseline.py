"""The paper's two-pass protocol (§6) in a scenario: ``motion.baseline: true``.

"Unless the raw data were physiologically feasible, the conversion was first
applied to all the motions; after changing the muscle or physical parameters
it was applied again."  The raw motion is first converted on the scenario's
model *without* its changes (for an import: the body the import sized) into
a **baseline** run folder; every run of the scenario (each sweep point, each
repetition of a series) then converts that baseline on its changed body.
The baseline is computed once: a sweep's runs share ``<out>/baseline/``, a
single run keeps it in ``<run>/baseline/``; with ``--resume`` a finished
baseline whose inputs have not changed is kept.  A baseline that does not
converge stops the scenario (nothing feasible to change).

What the changed runs take from it: ``motion.mot`` (the converted motion),
``model.json`` (the unchanged, sized body the changes apply to) and its
contact phases (``contacts.yaml``, in the motion's own times; each footprint
where the baseline puts the point), so that they start from the same support.
"""
from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, replace
from pathlib import Path

from ..config import dump_yaml
from ..errors import SolveError
from ..io import atomic_write_text
from ..study.manifest import sha256_text
from ..study.record import MARKER
from ..study.run import run_in
from .load import Loaded, Point
from .schema import Changes, Outputs, Scenario
from .to_job import to_job

FOLDER = "baseline"
STAMP = "baseline.json"          # what the baseline was made from (its key)
CONTACTS = "contacts.yaml"


def is_baseline_folder(name: str) -> bool:
    """Is ``name`` a sweep's baseline folder ("baseline", or "baseline-<key>"
    when its runs need several)?"""
    return name == FOLDER or name.startswith(f"{FOLDER}-")


@dataclass(frozen=True)
class Baseline:
    folder: Path

    @property
    def motion(self) -> Path:
        return self.folder / "motion.mot"

    @property
    def model(self) -> Path:
        return self.folder / "model.json"

    @property
    def contacts(self) -> Path:
        return self.folder / CONTACTS


def baseline_scenario(s: Scenario) -> Scenario:
    """``s`` as its baseline runs it: no changes, no fatigue (neither a
    series nor the state inside the motion), no figures."""
    return replace(s, name=f"{s.name}-baseline", changes=Changes(), repetitions=None, report=(),
                   options=replace(s.options, fatigue=None), motion=replace(s.motion, baseline=False),
                   outputs=Outputs(effector=s.outputs.effector))


def key(s: Scenario) -> str:
    """What makes two runs' baselines the same one."""
    return sha256_text(dump_yaml(replace(baseline_scenario(s), name="baseline")))


def wanted(points: list[Point]) -> dict[str, Point]:
    """The distinct baselines the points need: key → the first point asking."""
    out: dict[str, Point] = {}
    for p in points:
        if p.scenario.motion.baseline:
            out.setdefault(key(p.scenario), p)
    return out


def ensure(loaded: Loaded, point: Point, model, folder: Path, progress, *, inputs: dict) -> Baseline:
    """The baseline of ``point`` in ``folder``: kept when a finished one with
    the same key and inputs is there, else converted (staged beside it and
    renamed, all or nothing)."""
    folder = Path(folder)
    stamp = {"key": key(point.scenario), "inputs": inputs}
    done = folder / STAMP
    if (folder / MARKER).is_file() and done.is_file() and json.loads(done.read_text()) == stamp:
        progress(f"[{point.title}] the baseline in {folder} has the same inputs: kept")
        return Baseline(folder)
    staging = folder.parent / f".{folder.name}.partial"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    base = Point(point.label, baseline_scenario(point.scenario), point.data)
    progress(f"[{point.title}] the baseline: {point.scenario.motion.label} converted on the unchanged "
             "body first (the paper's two-pass protocol)")
    job, _ = to_job(loaded, base, model, staging)
    record = run_in(job, staging, events=progress.solver_events(f"{point.title} (baseline)"))
    if not record.converged:
        m = record.metrics
        raise SolveError(f"the baseline (the motion on the unchanged body) did not converge "
                         f"({m.get('status')}, τ_ext RMS {m.get('tau_ext_rms')}); the changed bodies "
                         f"need a feasible baseline — its last iterate is in {staging}",
                         source=loaded.path)
    _write_contacts(staging)
    atomic_write_text(staging / STAMP, json.dumps(stamp, indent=1))
    if folder.exists():
        shutil.rmtree(folder)
    staging.rename(folder)
    return Baseline(folder)


def _write_contacts(folder: Path) -> None:
    """The baseline's contact phases as a contacts file in the times of its
    motion.mot (problem.json keeps them as fractions of the duration).  No
    footprints: each is where the baseline's motion puts the point in the
    middle of its phase (ocp.motion.contact_file), i.e. the solved one."""
    problem = json.loads((folder / "problem.json").read_text())
    metrics = json.loads((folder / MARKER).read_text())
    sol_t0 = json.loads((folder / "solution" / "solution.json").read_text())["t0"]
    T = float(metrics["duration_s"])
    phases = [{"point": c["point"], "t_start": sol_t0 + c["start"] * T, "t_end": sol_t0 + c["end"] * T,
               **({"slides": True} if c.get("slides") else {})} for c in problem["contacts"]]
    atomic_write_text(folder / CONTACTS, dump_yaml({"contact_phases": phases}))
