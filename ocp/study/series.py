"""A repetition series: the same motion performed again and again by a body
whose muscles fatigue (the paper's 50 kicks; docs/fatigue.md, "Repetition
series").

Repetition 1 is solved from the capture as ``ocp convert`` solves it.  After
each repetition every muscle's fatigue state is advanced over that solved
motion's activations (exactly, :meth:`~ocp.physics.fatigue.FatigueModel.advance`)
and over the rest after it; the new force scales (the model's
``force_scale(state)`` times whatever scale the body changes set) are the
NLP's muscle-scale parameters of the next repetition, which is re-solved
warm-started from the previous one's point and multipliers (with the
Gauss–Newton Hessian: the same NLP, cheaper iterations).

A series folder holds ``series.json`` (what the renderer reads: the muscles,
and per repetition its force scales, fatigue state and metrics),
``checkpoint.npz`` (the fatigue state after the last finished repetition
and that repetition's warm start) and the run folders ``rep-NNN/`` of the
repetitions named in ``report``, the series' last one and any that did not
converge.  Each repetition ends by writing its run folder where it gets one
(into a hidden folder renamed into place), then the checkpoint, then
``series.json``, each atomically, so
that a killed series resumes from its last checkpoint on the very inputs
the uninterrupted series used.
"""
from __future__ import annotations

import hashlib
import io
import json
import shutil
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..config import dump_yaml, to_dict
from ..convert.goals.presets import goals_of
from ..convert.ipopt import IpoptSolver, WarmStart
from ..convert.solution import Solution
from ..convert.solve import SUCCESS, solve_from_start
from ..convert.transcription import BSplineCollocation
from ..errors import OcpError, SolveError
from ..io import atomic_write_bytes, atomic_write_text, check_output_dir, prepare_output_dir
from ..io.solver_log import SOLVER_LOG, SolverEvents, SolverLog
from ..model.native import dumps_model
from ..physics.fatigue import FatigueModel, FatigueOptions
from ..physics.fatigue.options import MAX_REPETITIONS
from .jobs import SeriesJob
from .record import write_record
from .run import convert_problem

SERIES = "series.json"
CHECKPOINT = "checkpoint.npz"
FORMAT = 1
#: the goal that shares force among redundant muscles, and so decides which
#: of them cross the fatigue threshold (docs/fatigue.md)
SHARING_GOAL = "effort"

Progress = Callable[[int, int, dict], None]


@dataclass
class SeriesRecord:
    """A finished (or resumed-and-finished) series: the ``series.json``
    entries, the fatigue state and fatigue force scales after the last
    repetition and its rest, and the last repetition's solution (``None``
    when nothing was left to solve on resume)."""
    out: Path
    muscles: tuple[str, ...]
    repetitions: list[dict]
    state: np.ndarray
    force_scale: np.ndarray
    last: Solution | None = None
    resumed_after: int = 0

    @property
    def converged(self) -> bool:
        return all(r["converged"] for r in self.repetitions)


def rep_name(i: int) -> str:
    return f"rep-{i:03d}"


def check_series(job: SeriesJob) -> tuple[int, ...]:
    """The job's own checks (before anything is read or solved); returns the
    repetitions whose run folders are kept."""
    n = job.repetitions
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_REPETITIONS:
        raise OcpError(f"must be an integer between 1 and {MAX_REPETITIONS}, got {n!r}", where="repetitions")
    if not isinstance(job.fatigue, FatigueOptions):
        raise OcpError(f"fatigue must be FatigueOptions, got {type(job.fatigue).__name__}", where="fatigue")
    try:   # re-check: options may have been built around their own checks
        replace(job.fatigue)
    except ValueError as exc:
        raise OcpError(str(exc), where="fatigue") from None
    report = tuple(job.report) or (1, n)
    for r in report:
        if isinstance(r, bool) or not isinstance(r, int) or not 1 <= r <= n:
            raise OcpError(f"report lists repetition {r!r}; expected numbers from 1 to {n}", where="report")
    options = job.convert.options
    if options.solver.method != "ipopt":
        raise OcpError("a repetition series solves with IPOPT (warm starts); solver.method "
                       f"'{options.solver.method}' is for single conversions", where="solver.method")
    if options.fatigue is not None:
        raise OcpError("the series integrates fatigue between repetitions; fatigue inside the motion "
                       "(the options' fatigue section) is for single conversions: leave it out",
                       where="fatigue")
    if not any(g.name == SHARING_GOAL and g.weight > 0 for g in goals_of(options)):
        raise OcpError("a fatigue series needs a declared rule that shares force among the muscles: "
                       "objective 'tracking' with weights.effort > 0, or goals: {effort: WEIGHT}",
                       where="goals")
    return tuple(sorted(set(report)))


def _fingerprint(job: SeriesJob, model) -> str:
    """What must not change between an interrupted series and its resumption."""
    m = job.convert.motion
    doc = {"model": hashlib.sha256(dumps_model(model).encode()).hexdigest(),
           "motion": [m.source, m.t0, m.t1, m.contacts, m.fill_missing],
           "options": dump_yaml(job.convert.options), "body": to_dict(job.convert.body),
           "fatigue": to_dict(job.fatigue)}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


def activation_samples(sol: Solution) -> tuple[np.ndarray, np.ndarray]:
    """(times from the motion's start, activations (n, nm)): the collocation
    samples, held flat to the motion's two ends."""
    t = np.concatenate([[0.0], sol.t - sol.t0, [sol.duration]])
    a = np.vstack([sol.activations[:1], sol.activations, sol.activations[-1:]])
    keep = np.concatenate([[True], np.diff(t) > 0])   # a sample at an end is not repeated
    return t[keep], np.clip(a[keep], 0.0, 1.0)


def peak_heights(sol: Solution) -> dict[str, float]:
    """Each contact point's highest height above the ground at the
    collocation points, m."""
    y = sol.foot_point_positions[..., 1] - sol.ground_height
    return {p: float(np.max(y[:, k])) for k, p in enumerate(sol.foot_points)}


def _entry(i: int, sol: Solution, fatigue_scale, state, wall: float) -> dict:
    m = sol.metrics()
    heights = peak_heights(sol)
    toes = {p: h for p, h in heights.items() if "toe" in p} or heights
    toe = max(toes, key=toes.get) if toes else None
    entry = {"index": i, "force_scale": [float(v) for v in fatigue_scale],
             "state": [float(v) for v in np.asarray(state)[0]],
             "state_all": np.asarray(state).tolist(),
             "converged": bool(sol.converged), "status": sol.status, "iterations": int(sol.iterations),
             "objective": m["objective"], "objective_terms": m["objective_terms"],
             "tracking_rms_deg": m["tracking_rms_deg"], "tau_ext_rms": m["tau_ext_rms"],
             "solve_wall_s": m["solve_wall_s"], "wall_s": wall,
             "peak_toe_point": toe, "peak_toe_height_m": heights.get(toe) if toe else None,
             "min_force_scale": float(np.min(fatigue_scale)), "run": rep_name(i)}
    return entry


def _write_rep(out: Path, i: int, sol: Solution, problem, scale, extra: dict, notes, effector: str | None = None,
               log: str = "") -> None:
    """The repetition's run folder (``log``: its part of the series'
    solver.log), written beside it and renamed into place."""
    final = out / rep_name(i)
    tmp = out / f".{rep_name(i)}.partial"
    for d in (tmp, final):
        if d.exists():
            shutil.rmtree(d)
    model = replace(problem.model, muscles=tuple(replace(m, max_force_scale=float(s))
                                                 for m, s in zip(problem.model.muscles, scale)))
    write_record(tmp, sol, replace(problem, model=model), extra, notes, effector=effector)
    atomic_write_text(tmp / SOLVER_LOG, log)
    tmp.rename(final)


def _save_checkpoint(out: Path, done: int, state, warm: WarmStart, entries, fingerprint: str) -> None:
    meta = {"format": FORMAT, "done": done, "fingerprint": fingerprint, "repetitions": entries}
    buf = io.BytesIO()
    np.savez(buf, state=np.asarray(state, float), x=warm.x, lam_x=warm.lam_x, lam_g=warm.lam_g,
             meta=np.array(json.dumps(meta)))
    atomic_write_bytes(out / CHECKPOINT, buf.getvalue())


def _load_checkpoint(out: Path):
    path = out / CHECKPOINT
    try:
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            return meta, np.array(z["state"]), WarmStart(np.array(z["x"]), np.array(z["lam_x"]),
                                                         np.array(z["lam_g"]))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError) as exc:
        raise OcpError(f"cannot read the series checkpoint: {exc}", source=path) from None


def checkpointed(out: Path) -> int | None:
    """How many repetitions the checkpoint in ``out`` holds; None without a
    readable one."""
    try:
        found = _load_checkpoint(Path(out))
        return None if found is None else int(found[0]["done"])
    except (OcpError, KeyError, TypeError, ValueError):
        return None


def _held(out: Path) -> str:
    """What the series in ``out`` is, for a refusal."""
    try:
        doc = json.loads((out / SERIES).read_text())
        return (f"a finished series of {doc['total']} repetitions" if doc.get("complete") else
                f"an unfinished series ({doc['done']} of {doc['total']} repetitions)")
    except (OSError, ValueError, KeyError, TypeError):
        return f"a series ({SERIES})"


def _write_series(out: Path, doc: dict, entries: list, done: int, final: dict) -> None:
    atomic_write_text(out / SERIES, json.dumps(dict(doc, done=done, complete=done == doc["total"],
                                                    repetitions=entries, final=final), indent=1))


def _series_files(out: Path) -> list[Path]:
    """What a series writes besides series.json: run folders, a partial
    one, the checkpoint."""
    found = [d for d in out.glob("rep-*") if d.is_dir() and d.name[4:].isdigit()]
    found += [d for d in out.glob(".rep-*.partial") if d.is_dir()]
    return sorted(found) + ([out / CHECKPOINT] if (out / CHECKPOINT).exists() else [])


def _clear(out: Path, keep_after: int | None = None) -> None:
    """Remove the series' own files (all of them, or the run folders of
    repetitions after ``keep_after``: an interrupted repetition's)."""
    for p in _series_files(out):
        if p.name == CHECKPOINT:
            if keep_after is None:
                p.unlink()
        elif keep_after is None or p.name.startswith(".") or int(p.name[4:]) > keep_after:
            shutil.rmtree(p)


def _final(model: FatigueModel, state) -> dict:
    """The state after the last finished repetition and its rest."""
    return {"state": np.asarray(state).tolist(), "force_scale": [float(v) for v in model.force_scale(state)]}


def _advance(model: FatigueModel, state, sol: Solution, rest_s: float) -> np.ndarray:
    t, a = activation_samples(sol)
    state = model.advance(state, t, a)
    return model.rest(state, rest_s) if rest_s > 0 else state


def run_series(job: SeriesJob, out, *, resume: bool = False, overwrite: bool = False,
               progress: Progress | None = None, events: SolverEvents | None = None) -> SeriesRecord:
    """Do the series ``job`` into the folder ``out`` (module doc).

    ``resume`` continues after the last checkpointed repetition of a series
    of the same job in ``out`` (or starts one when there is none) and ends
    with the result the uninterrupted series gives; ``overwrite`` replaces a
    series there.  ``progress(i, total, entry)`` is called after each
    repetition.  IPOPT's output goes to the series' ``solver.log`` (a
    section per repetition; each kept repetition's folder holds its own
    part) and on to ``events``.  Repetitions that do not converge keep their last iterate
    (marked ``converged: false``), the series goes on from it, and a
    :class:`~ocp.errors.SolveError` naming them is raised at the end."""
    out = Path(out)
    report = check_series(job)
    if resume and overwrite:
        raise OcpError("--resume and --overwrite exclude each other", source=out)
    if resume and out.is_dir() and [p.name for p in out.iterdir()] == [SOLVER_LOG]:
        (out / SOLVER_LOG).unlink()       # interrupted in its first repetition: it starts again
    if not (resume or overwrite) and (out / SERIES).is_file():
        raise OcpError(f"holds {_held(out)}; pass --resume to continue or extend it, --overwrite to "
                       "start again, or choose another --out", source=out)
    check_output_dir(out, overwrite=overwrite, resume=resume, marker=SERIES)
    wall0 = time.perf_counter()
    changed, cap, problem = convert_problem(job.convert)   # body and motion checks, before any solve
    fatigue = job.fatigue.build()
    muscles = tuple(m.name for m in problem.model.muscles)
    fingerprint = _fingerprint(job, changed.model)
    checkpoint = _load_checkpoint(out) if resume and out.is_dir() else None
    if resume and checkpoint is None and (out / SERIES).exists():
        raise OcpError(f"holds {SERIES} but no {CHECKPOINT} to resume from; pass --overwrite to start "
                       "the series again", source=out)
    leftovers = _series_files(out) if out.is_dir() else []
    if not (resume or overwrite) and leftovers:
        raise OcpError(f"holds files of an unfinished series ({', '.join(p.name for p in leftovers[:3])}); "
                       "pass --resume or --overwrite", source=out)
    if checkpoint is not None and checkpoint[0].get("fingerprint") != fingerprint:
        raise OcpError("holds a series of another job (model, motion, options, body or fatigue "
                       "differ); resume it with the same settings, or choose another --out", source=out)
    if checkpoint is not None and checkpoint[0]["done"] > job.repetitions:
        raise OcpError(f"holds {checkpoint[0]['done']} finished repetitions, more than the "
                       f"{job.repetitions} asked for", source=out)
    out = prepare_output_dir(out, overwrite=overwrite, resume=resume, marker=SERIES)
    if checkpoint is None:
        _clear(out)
        (out / SOLVER_LOG).unlink(missing_ok=True)
        done, state, warm, entries = 0, fatigue.initial_state(len(muscles)), None, []
    else:
        meta, state, warm = checkpoint
        done, entries = meta["done"], meta["repetitions"]
        _clear(out, keep_after=done)
        for e in entries:   # a folder pruned just before the interruption
            if "run" in e and not (out / e["run"]).is_dir():
                e.pop("run")

    sharing = next(g for g in goals_of(job.convert.options) if g.name == SHARING_GOAL)
    doc = {"format": FORMAT, "name": job.name or problem.name, "muscles": list(muscles),
           "total": job.repetitions, "report": list(report), "motion": job.convert.motion.source,
           "model_source": job.convert.model_source, "fatigue": fatigue.settings(),
           "rest_s": job.fatigue.rest_s,
           "force_sharing": {"goal": sharing.name, "weight": sharing.weight, "meaning": sharing.meaning},
           "body_changes": changed.record,
           "force_scale_meaning": "fatigue's factor on each muscle's maximum force at the start of the "
                                  "repetition (the body changes' own scales multiply it)"}
    if checkpoint is not None:   # series.json may lag the checkpoint by one repetition
        _write_series(out, doc, entries, done, _final(fatigue, state))
    log = SolverLog(out / SOLVER_LOG, target=events)
    try:
        return _repeat(job, out, problem, changed, cap, fatigue, state, warm, entries, done, report,
                       fingerprint, doc, log, progress, wall0, muscles)
    finally:
        log.close()


def _repeat(job, out, problem, changed, cap, fatigue, state, warm, entries, done, report, fingerprint,
            doc, log, progress, wall0, muscles) -> SeriesRecord:
    tr = BSplineCollocation(problem)
    # The re-solves start next to their solution: Gauss–Newton iterations
    # get there in about as many steps as exact ones, at half the cost each
    # (docs/fatigue.md, "Speed"); repetition 1 is solved as ocp convert does.
    solver = IpoptSolver(tr, events=log, warm_hessian="gauss-newton")
    body_scale = tr.muscle_scales()
    notes = list(cap.notes)
    sol = None
    for i in range(done + 1, job.repetitions + 1):
        log.mark(f"repetition {i} of {job.repetitions}")
        t0 = time.perf_counter()
        fatigue_scale = np.asarray(fatigue.force_scale(state), float)
        scale = body_scale * fatigue_scale
        if warm is None:
            solved = solve_from_start(solver, scale=scale)
        else:
            solved = solver.solve(scale=scale, warm=warm)
        sol, warm = solved
        rep_notes = notes if i == 1 else []
        init = sol.stats.get("initial_point")
        if init and init["status"] not in SUCCESS:
            rep_notes = rep_notes + [f"the initial {init['method']} solve (the starting point) ended "
                                     f"with {init['status']}"]
        entry = _entry(i, sol, fatigue_scale, state, time.perf_counter() - t0)
        state = _advance(fatigue, state, sol, job.fatigue.rest_s)
        extra = {"wall_total_s": time.perf_counter() - t0, "motion": job.convert.motion.source,
                 "model_source": job.convert.model_source, "body_changes": changed.record,
                 "series": {"repetition": i, "of": job.repetitions, "fatigue": fatigue.settings(),
                            "fatigue_force_scale": entry["force_scale"]}}
        # A run folder costs nearly as much as a warm re-solve (the OpenSim files
        # and the task metrics; measured in docs/fatigue.md), so only the
        # reported repetitions, the last one and any that did not converge
        # get one; resume needs only the checkpoint.
        if i in report or i == job.repetitions or not sol.converged:
            _write_rep(out, i, sol, problem, scale, extra, rep_notes, job.convert.effector, log.since_mark())
            # the previous last folder (of a series extended on resume) goes
            if entries and "run" in entries[-1] and entries[-1]["index"] not in report \
                    and entries[-1]["converged"]:
                shutil.rmtree(out / entries[-1].pop("run"), ignore_errors=True)
        else:
            entry.pop("run")
        entries.append(entry)
        _save_checkpoint(out, i, state, warm, entries, fingerprint)
        _write_series(out, doc, entries, i, _final(fatigue, state))
        if progress is not None:
            progress(i, job.repetitions, entry)
    record = SeriesRecord(out, muscles, entries, np.asarray(state), np.asarray(fatigue.force_scale(state)),
                          sol, done)
    failed = [e["index"] for e in entries if not e["converged"]]
    if failed:
        raise SolveError(f"repetitions {', '.join(map(str, failed))} did not converge; their last "
                         f"iterates are kept and marked converged: false ({time.perf_counter() - wall0:.0f} s)",
                         source=out)
    return record
