"""Run a loaded scenario into record folders, all or nothing.

Each run is done in a staging folder beside its target (``.NAME.partial``)
and renamed onto the target only when it is complete, so a result folder is
either a finished run or absent.  A finished run is never replaced unless
``force`` is given, and then only if it is one ocp wrote (it holds a
manifest.json); a folder holding anything else is refused.  ``resume`` skips
runs already finished with the same inputs (SHA-256 of the resolved
scenario and of every input file in manifest.json) and refuses runs whose
inputs changed.  Ctrl-C leaves the staging folder: ``--resume`` starts that
run again and keeps everything finished.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import importlib
import json
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..config import dump_yaml
from ..errors import InputsChanged, OcpError, ScenarioError, SolveError
from ..io import atomic_write_text
from ..io.atomic import KINDS
from ..io.solver_log import SOLVER_LOG
from ..study import jobs as study_jobs
from ..study.manifest import MANIFEST, input_hashes, new_manifest, now, read_manifest, sha256_text
from ..convert.solution import Solution
from ..motion.bvh import write_bvh
from ..numerics.compiled import cache_dir
from ..motion.to_source import apply_to_source
from ..render.pipeline import Settings, render_run, render_series
from ..render.run import load_run
from ..study.record import MARKER, motion_table
from ..study.run import run_in
from . import baseline as bl
from .cluster import dask_available, run_on_dask
from .folders import check_out, is_finished, is_ours, replaceable, run_files, runs_not_in
from .load import Loaded, Point
from .progress import Progress, eta_text
from .to_job import check, model_path, to_job

RESULTS = Path("results")


@dataclass
class Outcome:
    label: str
    out: Path
    status: str                  # "finished", "skipped", "not converged"
    metrics: dict = field(default_factory=dict)


def inputs_of(loaded: Loaded, point: Point) -> list[Path]:
    """Every file the run reads."""
    s = point.scenario
    files = list(loaded.files)
    if s.model != "default":
        files.append(Path(model_path(s.model)))
    m = s.motion
    for f in (m.file, m.contacts, s.external_loads):
        if f:
            files.append(Path(f))
    if m.import_ is not None:
        for f in (m.import_.source, m.import_.skeleton, m.import_.static, m.import_.mapping):
            if f and Path(f).is_file():
                files.append(Path(f))
    return files


def default_out(loaded: Loaded, *, resume: bool) -> Path:
    """results/<scenario>/<timestamp>; with ``resume`` the latest one."""
    base = RESULTS / loaded.name
    if resume:
        earlier = sorted(p for p in base.glob("*") if p.is_dir() and not p.name.startswith("."))
        if not earlier:
            raise ScenarioError(f"nothing to resume: no earlier run in {base}; give --out",
                                source=loaded.path)
        return earlier[-1]
    return base / _dt.datetime.now().strftime("%Y%m%d-%H%M%S")


def _plan(loaded: Loaded, point: Point, target: Path, hashes: dict, *, resume: bool, force: bool) -> str:
    """"run" or "skip" for ``target``, or a one-line refusal."""
    if target.exists() and not target.is_dir():
        raise OcpError("exists and is not a folder; give a folder for the results", source=target)
    _check_interrupted(loaded, target, hashes, resume=resume, force=force)
    if not target.exists() or not any(target.iterdir()):
        return "run"
    if is_finished(target):
        man = read_manifest(target) or {}
        if resume:
            changed = _changed(man, hashes, _settings(loaded))
            if changed:
                raise InputsChanged(f"--resume refused: {changed} changed since the run in {target} "
                                    "(its SHA-256 differs from manifest.json); use --force to run "
                                    "it again or choose another --out", source=loaded.path)
            return "skip"
        if force and is_ours(target):
            return replaceable(target)
        if force:
            raise OcpError("holds files ocp did not write (no manifest.json); --force only "
                           "replaces ocp's own runs: choose another --out", source=target)
        raise OcpError("already holds a finished run; pass --resume to keep it, --force to "
                       "replace it, or choose another --out", source=target)
    if is_ours(target) and (resume or force):
        return replaceable(target)
    kind = next((KINDS[p.name] for p in sorted(target.iterdir()) if p.name in KINDS and p.name != MANIFEST), None)
    if kind:
        raise OcpError(f"holds {kind}, which `ocp run` does not replace; choose another --out", source=target)
    raise OcpError("holds files that are not an ocp run; choose another --out (nothing a user "
                   "wrote is overwritten)", source=target)


def _staging(target: Path) -> Path:
    return target.parent / f".{target.name}.partial"


def _check_interrupted(loaded: Loaded, target: Path, hashes: dict, *, resume: bool, force: bool) -> None:
    """An interrupted series waits in the staging folder: only --resume
    (with the same inputs) continues it and only --force discards it, so
    that a re-run of the same command never throws its repetitions away."""
    staging = _staging(target)
    series = staging / "series"
    module = series_module()
    if module is None or force or not (series / module.CHECKPOINT).is_file():
        return
    done = module.checkpointed(series)
    held = "an interrupted series" + (f" ({done} finished repetition{'s' * (done != 1)})" if done else "")
    if not resume:
        raise OcpError(f"holds {held} in {staging.name}; pass --resume to continue it, --force to "
                       "start again, or choose another --out", source=target)
    changed = _changed(read_manifest(staging) or {}, hashes, _settings(loaded))
    if changed:
        raise InputsChanged(f"--resume refused: {changed} changed since {held} in {staging} began "
                            "(its SHA-256 differs from manifest.json); use --force to start again or "
                            "choose another --out", source=loaded.path)


SCENARIO_KEY = "(the resolved scenario)"
AS_WRITTEN_KEY = "(the resolved scenario, paths as written)"


def scenario_digests(point: Point, inputs: dict) -> dict:
    """The resolved scenario's SHA-256 — of the settings that differ from
    their defaults — with each input file's path replaced by that file's own
    SHA-256, so that a project moved or cloned elsewhere still resumes its
    runs; and (for records written before) its SHA-256 as dumped, paths and
    all."""
    text = dump_yaml(point.scenario)
    # The settings that differ from their defaults: a setting a later ocp
    # adds (at its default) changes no finished run.  Where the dump wraps
    # its lines depends on the paths' lengths: whitespace runs are one space.
    # The description is for people: rewording it changes no run.
    settings = dataclasses.replace(point.scenario, description="")
    portable = " ".join(dump_yaml(settings, changed_only=True).split())
    for path in sorted(inputs, key=len, reverse=True):
        portable = portable.replace(path, f"sha256:{inputs[path]}")
    return {SCENARIO_KEY: sha256_text(portable), AS_WRITTEN_KEY: sha256_text(text)}


def _changed(manifest: dict, hashes: dict, settings: frozenset = frozenset()) -> str | None:
    """The first input whose content differs from the run's record, or None.
    A file found under another path with the same SHA-256 (the project
    moved or cloned elsewhere) is the same input.  ``settings``: the
    scenario's own files (itself, what it extends, its options files),
    which the resolved scenario's digest covers setting by setting — a
    comment, a reordering or a value added to a sweep changes no finished
    run (manifest.json still records their SHA-256)."""
    old = dict(manifest.get("inputs") or {})
    old[SCENARIO_KEY] = manifest.get("scenario_sha256")
    digests = set(old.values())
    for name, digest in hashes.items():
        if name == AS_WRITTEN_KEY or name in settings:
            continue
        if old.get(name) == digest or (name not in old and digest in digests):
            continue
        if name == SCENARIO_KEY and old[SCENARIO_KEY] == hashes.get(AS_WRITTEN_KEY):
            continue
        return "the resolved scenario (its settings, or the paths its files resolve to)" \
            if name.startswith("(") else name
    return None


def _settings(loaded: Loaded) -> frozenset:
    """The keys of the scenario's own files among the input hashes."""
    return frozenset(str(f) for f in loaded.files)


def _clear(folder: Path) -> None:
    if folder.exists():
        shutil.rmtree(folder)


def _commit(staging: Path, target: Path) -> None:
    """staging → target in one rename (a replaced run is moved aside first)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    old = None
    if target.exists():
        old = target.parent / f".{target.name}.old"
        _clear(old)
        target.rename(old)
    staging.rename(target)
    if old is not None:
        _clear(old)


def _one(loaded: Loaded, point: Point, model, target: Path, hashes: dict, progress: Progress,
         argv, resume: bool = False, baseline: bl.Baseline | None = None) -> Outcome:
    s = point.scenario
    staging = _staging(target)
    # A series interrupted with the same inputs continues from its checkpoint.
    man = read_manifest(staging) if s.series and resume else None
    resume_series = man is not None and not _changed(man, hashes, _settings(loaded))
    if not resume_series:
        _clear(staging)
    staging.mkdir(parents=True, exist_ok=True)
    text = dump_yaml(s)
    atomic_write_text(staging / "scenario.yaml", text)
    manifest = new_manifest(scenario=str(loaded.path), scenario_sha256=hashes[SCENARIO_KEY],
                            inputs={k: v for k, v in hashes.items() if not k.startswith("(")},
                            command=argv)
    atomic_write_text(staging / MANIFEST, json.dumps(manifest, indent=1))
    stages = manifest["stages_s"]
    t0 = time.perf_counter()
    if s.motion.baseline and baseline is None:       # a single run keeps its own baseline
        baseline = bl.ensure(loaded, point, model, staging / bl.FOLDER, progress,
                             inputs=_file_hashes(hashes))
        stages["baseline_s"] = time.perf_counter() - t0
    if baseline is not None:
        # the run's own (baseline/), or the sweep's (../baseline)
        inside = baseline.folder.parent == staging
        manifest["baseline"] = bl.FOLDER if inside else os.path.relpath(baseline.folder, target)
        progress(f"[{point.title}] from the baseline in {baseline.folder.name}/")
    elif s.motion.import_ is not None:
        progress(f"[{point.title}] importing {Path(s.motion.import_.source).name} (inverse kinematics)")
    t0i = time.perf_counter()
    job, retargeting = to_job(loaded, point, model, staging, baseline)
    stages["import_s"] = time.perf_counter() - t0i
    what = "checking the captured motion (inverse)" if s.mode == "inverse" else \
        f"converting {'the baseline of ' if baseline else ''}{s.motion.label} " \
        f"({s.options.solver.method}, {s.options.objective} objective)"
    if s.options.solver.compiled:
        progress(f"[{point.title}] solver.compiled: derivative blocks not yet in {cache_dir()} are "
                 "compiled first (about a minute on the default model, once)")
    progress(f"[{point.title}] {what}")
    t1 = time.perf_counter()
    status = "finished"
    record = None
    try:
        events = progress.solver_events(point.title)
        if s.series:
            done_here = []          # repetitions solved by this process (a resumed series)

            def each(i, total, entry):
                if not done_here and i > 1:
                    progress(f"[{point.title}] resumed: repetitions 1–{i - 1} kept from the checkpoint")
                done_here.append(i)
                eta = (time.perf_counter() - t1) / len(done_here) * (total - i)
                progress.overall(f"[{point.title}] repetition {i}/{total}: converged={entry.get('converged')} "
                                 f"{entry.get('iterations')} iterations, {eta_text(eta)}")
            series_module().run_series(job, staging / "series", resume=resume_series, progress=each,
                                       events=events)
        else:
            # The staging folder is this run's own (RunFolder-like, committed by
            # _commit): the job writes into it, converged or not.
            record = run_in(job, staging, events=events)
            if not record.converged:
                status = "not converged"
            # as `ocp convert` says them (a built-in motion's first note is its description)
            for note in record.notes[1 if s.motion.builtin else 0:]:
                progress(f"[{point.title}] note: {note}")
    except SolveError:
        status = "not converged"
        if not (is_finished(staging) or (staging / "series" / "series.json").is_file()):
            raise
    stages["run_s"] = time.perf_counter() - t1
    if s.series:
        atomic_write_text(staging / MARKER, json.dumps(series_metrics(staging / "series"), indent=1))
    elif retargeting is not None and Path(s.motion.import_.source).suffix.lower() == ".bvh":
        write_back_bvh(s.motion.import_.source, staging, retargeting)
    metrics = json.loads((staging / MARKER).read_text())
    if s.outputs.figures != "none":
        progress(f"[{point.title}] drawing the figures ({s.outputs.figures})")
        t2 = time.perf_counter()
        draw_figures(staging, s, progress)
        stages["figures_s"] = time.perf_counter() - t2
    sol_stats = record.solution.stats if record is not None else {}
    for key, name in (("build_s", "build_s"), ("solve_wall_s", "solve_s")):
        if key in sol_stats:
            stages[name] = float(sol_stats[key])
    stages["total_s"] = time.perf_counter() - t0
    manifest.update(finished=now(), status=status, solver_log=solver_logs(staging),
                    files=sorted(set(run_files(staging)) | {"log.txt", MANIFEST}))
    atomic_write_text(staging / MANIFEST, json.dumps(manifest, indent=1))
    progress(f"[{point.title}] {status}: converged={metrics.get('converged')} "
             f"{metrics.get('iterations')} iterations, tau_ext RMS {_num(metrics.get('tau_ext_rms'))} N·m, "
             f"{stages['total_s']:.1f} s")
    atomic_write_text(staging / "log.txt", "\n".join(progress.lines) + "\n")
    if baseline is not None and baseline.folder.parent == staging:
        _rebase(staging / "problem.json", staging, target)
    _commit(staging, target)
    return Outcome(point.label, target, status, metrics)


def solver_logs(folder: Path) -> list[str]:
    """The solver logs of a run folder (its own; a series' and its kept
    repetitions'), relative to it."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob(SOLVER_LOG)
                  if not any(part.startswith(".") for part in p.relative_to(folder).parts))


def draw_figures(folder: Path, s, progress) -> None:
    """The figures the scenario asks for, into the run's own figures/ (a
    series: its repetitions and fatigue panels).  A picture that cannot be
    drawn does not undo a finished run: it is said, and the run is kept."""
    try:
        if s.series:
            render_series(folder / "series", folder / "series" / "figures", None, Settings())
        else:
            render_run(load_run(folder), folder / "figures", s.outputs.figures, Settings())
    except OcpError as exc:
        progress(f"figures not drawn: {exc.line()}")
    except Exception as exc:  # noqa: BLE001 — a drawing bug must not lose a finished solve
        progress(f"figures not drawn ({type(exc).__name__}: {exc}); the run is kept — "
                 "please report this")


def write_back_bvh(source: str, folder: Path, retargeting) -> Path:
    """motion.bvh: the converted motion on the source's own BVH skeleton."""
    sol = Solution.load(folder / "solution")
    return write_bvh(folder / "motion.bvh", apply_to_source(source, motion_table(sol), retargeting))


def _num(v) -> str:
    return "null" if v is None else f"{v:.2e}"


def run_scenario(loaded: Loaded, out: Path | None = None, *, resume: bool = False, force: bool = False,
                 progress: Progress | None = None, argv=None, scheduler: str = "local",
                 workers: int | None = None) -> list[Outcome]:
    """Run every point of ``loaded`` into ``out`` (one folder, or one
    sub-folder per sweep point); nothing is created before every point is
    checked.  A sweep's runs go to Dask (``scheduler`` "local": a local
    cluster of ``workers`` processes; or a scheduler's address; "serial":
    one after the other here).  Raises :class:`SolveError` after all runs
    when one did not converge (its record is kept, marked converged: false)."""
    progress = progress or Progress()
    if resume and force:
        raise OcpError("--resume and --force exclude each other")
    out = Path(out) if out is not None else default_out(loaded, resume=resume)
    made = not out.exists()
    sweep = len(loaded.points) > 1 or bool(loaded.sweep)
    check_out(out, sweep=sweep)
    plans = []
    for point in loaded.points:
        model = check(loaded, point)
        if point.scenario.series:
            to_job_refusal(loaded, point)
        target = out / point.label if sweep else out
        hashes = input_hashes(inputs_of(loaded, point))
        hashes.update(scenario_digests(point, hashes))
        plans.append((point, model, target, hashes, _plan(loaded, point, target, hashes,
                                                          resume=resume, force=force)))
    if sweep:
        labels = [p.label for p in loaded.points]
        earlier = runs_not_in(out, labels)
        if earlier:
            progress(f"{out}: kept {len(earlier)} run folder(s) of values no longer in the sweep, "
                     f"not among its runs: {', '.join(earlier)}")
        out.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"scenario": str(loaded.path), "sweep": loaded.sweep, "runs": labels,
                           "not_in_this_sweep": earlier}, indent=1, default=str)
        if not (out / "sweep.json").is_file() or (out / "sweep.json").read_text() != text:
            atomic_write_text(out / "sweep.json", text)
    outcomes = []
    todo = [p for p in plans if p[4] == "run"]
    baselines = _baselines(loaded, plans, out, progress) if sweep else {}
    if sweep and len(todo) > 1 and scheduler != "serial":
        if dask_available():
            try:
                return _on_dask(loaded, plans, out, progress, argv, resume, scheduler, workers, baselines)
            except OcpError:
                if made and [p.name for p in out.iterdir()] == ["sweep.json"]:
                    (out / "sweep.json").unlink()      # nothing ran: leave nothing
                    _remove_empty(out)
                raise
        progress("dask is not installed: the sweep's runs go one after the other")
    started, ran = time.perf_counter(), 0
    for point, model, target, hashes, plan in plans:
        if plan == "skip":
            progress(f"[{point.title}] already finished with the same inputs: kept")
            outcomes.append(Outcome(point.label, target, "skipped",
                                    json.loads((target / MARKER).read_text())))
            continue
        try:
            outcomes.append(_one(loaded, point, model, target, hashes, progress, argv, resume,
                                 baselines.get(point.label)))
            ran += 1
            if sweep:
                left = len(todo) - ran
                progress.overall(f"[{loaded.name}] {len(outcomes)}/{len(plans)} runs done, "
                                 f"{eta_text((time.perf_counter() - started) / ran * left)}")
        except KeyboardInterrupt:
            progress(f"[{point.title}] interrupted; 'ocp run {loaded.path} --out {out} "
                     "--resume' starts this run again and keeps the finished ones")
            raise
        except OcpError:
            _clear(target.parent / f".{target.name}.partial")
            if made:
                _remove_empty(out)
            raise
    bad = [o for o in outcomes if o.status == "not converged"]
    if bad:
        raise SolveError(f"{len(bad)} of {len(outcomes)} runs did not converge (kept, marked "
                         f"converged: false): {', '.join(str(o.out) for o in bad)}", source=loaded.path)
    return outcomes


def _rebase(path: Path, staging: Path, target: Path) -> None:
    """problem.json names the run's own baseline by where it was made: name
    it where the run is committed."""
    text = path.read_text()
    atomic_write_text(path, text.replace(json.dumps(str(staging))[1:-1], json.dumps(str(target))[1:-1]))


def _file_hashes(hashes: dict) -> dict:
    """The input files' hashes (not the resolved scenario's: a baseline's
    key covers what of the scenario it depends on)."""
    return {k: v for k, v in hashes.items() if not k.startswith("(")}


def _baselines(loaded: Loaded, plans, out: Path, progress: Progress) -> dict:
    """A sweep's baselines, computed once before its runs (ocp.scenario.baseline):
    run label → Baseline."""
    todo = [p for p in plans if p[4] == "run"]
    need = bl.wanted([p[0] for p in todo])
    out_of = {}
    for k, point in need.items():
        _, model, _, hashes, _ = next(p for p in todo if p[0] is point)
        folder = out / (bl.FOLDER if len(need) == 1 else f"{bl.FOLDER}-{k[:8]}")
        out_of[k] = bl.ensure(loaded, point, model, folder, progress, inputs=_file_hashes(hashes))
    return {p[0].label: out_of[bl.key(p[0].scenario)] for p in todo if p[0].scenario.motion.baseline}


def remote_one(loaded, point, model, target, hashes, argv, resume, baseline=None):
    """One run on a Dask worker: (outcome, None) or (None, the error's line)."""
    try:
        return _one(loaded, point, model, target, hashes, Progress(quiet=True), argv, resume,
                    baseline), None
    except OcpError as exc:
        _clear(target.parent / f".{target.name}.partial")
        return None, exc.line()


def _on_dask(loaded, plans, out, progress, argv, resume, scheduler, workers, baselines) -> list[Outcome]:
    outcomes = {}
    tasks = []
    for point, model, target, hashes, plan in plans:
        if plan == "skip":
            progress(f"[{point.title}] already finished with the same inputs: kept")
            outcomes[point.label] = Outcome(point.label, target, "skipped",
                                            json.loads((target / MARKER).read_text()))
        else:
            tasks.append((loaded, point, model, target, hashes, argv, resume, baselines.get(point.label)))
    where = "a local Dask cluster" if scheduler == "local" else f"the Dask scheduler at {scheduler}"
    progress(f"[{loaded.name}] {len(tasks)} runs on {where}")
    errors = []
    started, finished = time.perf_counter(), []

    def done(result):
        outcome, error = result
        finished.append(outcome)
        if error is not None:
            errors.append(error)
            progress(f"[{loaded.name}] a run failed: {error}")
        else:
            m = outcome.metrics
            progress(f"[{loaded.name}/{outcome.label}] {outcome.status}: converged={m.get('converged')} "
                     f"{m.get('iterations')} iterations, tau_ext RMS {_num(m.get('tau_ext_rms'))} N·m")
        # runs go side by side: the mean time per finished run is the pace
        pace = (time.perf_counter() - started) / len(finished)
        progress.overall(f"[{loaded.name}] {len(outcomes) + len(finished)}/{len(plans)} runs done, "
                         f"{eta_text(pace * (len(tasks) - len(finished)))}")
    try:
        results = run_on_dask(remote_one, tasks, scheduler=scheduler, workers=workers, on_done=done)
    except KeyboardInterrupt:
        kept = sum(is_finished(plan[2]) for plan in plans)
        progress(f"[{loaded.name}] interrupted with {kept} of {len(plans)} runs finished (the others "
                 f"leave no result folder); 'ocp run {loaded.path} --out {out} --resume' keeps the "
                 "finished runs and does the rest")
        raise
    for outcome, _ in results:
        if outcome is not None:
            outcomes[outcome.label] = outcome
    if errors:
        raise OcpError(errors[0])
    ordered = [outcomes[p.label] for p in loaded.points]
    bad = [o for o in ordered if o.status == "not converged"]
    if bad:
        raise SolveError(f"{len(bad)} of {len(ordered)} runs did not converge (kept, marked "
                         f"converged: false): {', '.join(str(o.out) for o in bad)}", source=loaded.path)
    return ordered


def series_module():
    """ocp.study.series, or None in a build without the repetition series."""
    try:
        return importlib.import_module("ocp.study.series")
    except ImportError:
        return None


def to_job_refusal(loaded: Loaded, point: Point) -> None:
    """A fatigue series needs ocp.study.series; without it, refuse before
    anything is made."""
    if not hasattr(study_jobs, "SeriesJob") or series_module() is None:
        raise ScenarioError("fatigue series (changes.fatigue with repetitions) cannot run in this "
                            "build yet: it has no repetition series (ocp.study.series); "
                            "'ocp validate' checks the file", source=loaded.path,
                            where=loaded.where("changes.fatigue"))


def series_metrics(folder: Path) -> dict:
    """metrics.json of a series: the last repetition's metrics, and
    ``repetitions``: every repetition's entry of series.json with, for
    those whose run folder is kept, that folder's task block."""
    doc = json.loads((folder / "series.json").read_text())
    reps = []
    for entry in doc.get("repetitions", []):
        run = folder / entry["run"] / MARKER if entry.get("run") else None
        kept = json.loads(run.read_text()) if run is not None and run.is_file() else {"task": None}
        # A kept repetition has its run folder's whole metrics; the others series.json's.
        e = {**kept, **{k: v for k, v in entry.items() if k != "state_all"}}
        reps.append(e)
    last = reps[-1] if reps else {}
    last_run = folder / last.get("run", "") / MARKER if last.get("run") else None
    metrics = json.loads(last_run.read_text()) if last_run is not None and last_run.is_file() else {}
    metrics["converged"] = bool(reps) and all(r.get("converged") for r in reps)
    metrics["repetitions"] = reps
    return metrics


def _remove_empty(folder: Path) -> None:
    """A result folder this run made and left empty is removed."""
    try:
        folder.rmdir()
    except OSError:
        pass
