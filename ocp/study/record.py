"""A run's folder: what was solved, the solution, the motion, the metrics.

A result folder holds ``motion.mot`` (the converted or checked motion,
degrees, OpenSim-readable), ``solution/`` (everything per sample, reloadable
with :meth:`ocp.convert.solution.Solution.load`), ``model.json`` (the exact
body that produced it, ocp's native format), ``options.yaml`` (the resolved
options), the results as OpenSim files (ground reactions as ExternalLoads,
activations, muscle forces, τ_ext and the balance term as ``.sto``; see
:mod:`ocp.study.opensim_files`), ``problem.json`` (inputs, contact phases, body changes) and,
written last, ``metrics.json``: the solver's and the motion's numbers
(:meth:`~ocp.convert.solution.Solution.metrics`) and the ``task`` block
(:mod:`ocp.analysis.task`); a number that could not be computed is
``null``, never 0 or NaN.  :func:`result_folder` makes the folder all
or nothing (:class:`~ocp.io.run_folder.RunFolder`), its manifest
``.ocp-run.json`` listing these files.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..analysis.frames import frame_feet, frame_times
from ..analysis.task import task_metrics
from ..config import dump_yaml
from ..convert.goals.presets import goals_of
from ..convert.held import METHOD as HELD_METHOD
from ..convert.problem import ConversionProblem
from ..convert.solution import Solution
from ..io import atomic_write_text
from ..io.run_folder import RunFolder
from ..model.native import dumps_model
from ..motion.contacts import ContactPhase
from ..motion.sto import write_sto
from ..motion.tables.coordinates import CoordinateTable
from .opensim_files import write_opensim_files

MARKER = "metrics.json"
#: What a result folder holds (``figures/`` is ``ocp render``'s, itself a
#: result folder); a folder of these and ``metrics.json`` without a
#: manifest is a run of an ocp that wrote no manifests.
RESULT_FILES = ("motion.mot", "solution", "model.json", "options.yaml", "problem.json", MARKER,
                "figures", "solver.log")


def result_folder(out, *, overwrite: bool = False, **kw) -> RunFolder:
    """The all-or-nothing result folder ``out`` (checked now, before any
    work; ``kw``: see :class:`~ocp.io.run_folder.RunFolder`)."""
    return RunFolder(out, overwrite=overwrite, legacy_files=RESULT_FILES, legacy_marker=MARKER, **kw)


@dataclass
class RunRecord:
    out: Path
    solution: Solution
    metrics: dict
    files: tuple[Path, ...] = ()
    notes: tuple[str, ...] = field(default=())

    @property
    def converged(self) -> bool:
        return bool(self.metrics.get("converged"))

    def moved(self, out: Path) -> "RunRecord":
        """The record of the same files in ``out`` (a staging folder renamed)."""
        return replace(self, out=out, files=tuple(out / f.relative_to(self.out) for f in self.files))


def motion_table(sol: Solution, n: int | None = None) -> CoordinateTable:
    """The solution's motion sampled on a uniform grid (radians)."""
    tr = sol.trajectory()
    t = tr.times(n) if n else frame_times(sol)
    return CoordinateTable(time=t, labels=sol.coordinates, data=tr.q(t), in_degrees=False,
                           name=f"ocp {sol.mode}")


def solved_phases(problem: ConversionProblem, sol: Solution) -> list[ContactPhase]:
    """The problem's contact phases as solved: whether each slides, and its
    footprint where the conversion placed it (``footprints: free``)."""
    placed = sol.footprints if len(sol.footprints) == len(problem.contacts) else [None] * len(problem.contacts)
    return [replace(ph, slides=problem.options.contact.slides(ph),
                    footprint=tuple(fp) if fp is not None else ph.footprint)
            for ph, fp in zip(problem.contacts, placed)]


def problem_info(problem: ConversionProblem, extra: dict | None = None, phases=None) -> dict:
    """``phases``: the contact phases as solved (:func:`solved_phases`;
    default the problem's own); a footprint the conversion moved keeps the
    captured one beside it."""
    phases = phases if phases is not None else problem.contacts
    cap = problem.capture
    contacts = []
    for given, c in zip(problem.contacts, phases):
        # start, end: fractions of the motion's duration; t_start_s, t_end_s: the capture's times
        entry = {"point": c.point, "start": c.start, "end": c.end,
                 "t_start_s": cap.t0 + c.start * cap.duration, "t_end_s": cap.t0 + c.end * cap.duration,
                 "footprint": list(c.footprint), "slides": problem.options.contact.slides(c)}
        if tuple(c.footprint) != tuple(given.footprint):
            entry["footprint_captured"] = list(given.footprint)
        contacts.append(entry)
    info = {
        "model": problem.model.name,
        "name": problem.name,
        "coordinates": list(problem.model.independent_coordinates),
        "contacts": contacts,
        "springs": [s.__dict__ for s in problem.springs],
        "gravity": list(problem.gravity_vector),
        "muscle_force_scale": {m.name: m.max_force_scale for m in problem.model.muscles
                               if m.max_force_scale != 1.0},
    }
    info.update(extra or {})
    return info


def _nulls(value):
    """NaN (not computed) as None, everywhere in the metrics."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _nulls(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_nulls(v) for v in value]
    return value


def run_metrics(sol: Solution, model, *, effector: str | None = None, phases=()) -> dict:
    """metrics.json's content: the solution's metrics, the feet in the
    written frames (ocp.analysis.frames; ``phases`` the contact phases as
    solved) and the task block."""
    metrics = {}
    for key, value in sol.metrics().items():
        metrics[key] = value
        if key == "ground_penetration_max_m":
            metrics.update(frame_feet(model, sol, phases))
    metrics["task"] = task_metrics(model, sol, effector=effector)
    return _nulls(metrics)


#: A converted motion the body performs: what ocp adds (τ_ext, the support
#: foot's extra moment s) stays below these RMS values (issue 13's criteria).
PERFORMED_TAU_RMS = 0.1          # N·m
PERFORMED_BALANCE_RMS = 0.1


def unperformed_note(metrics: dict) -> str | None:
    """A line for a conversion whose body does not perform the motion it
    returns — the solver may still call it converged (the feasible-set
    minimum of an impossible change) — or None."""
    tau, bal = metrics.get("tau_ext_rms"), metrics.get("balance_residual_rms")
    if tau is not None and tau < PERFORMED_TAU_RMS and bal is not None and bal < PERFORMED_BALANCE_RMS:
        return None
    shown = lambda v: "not computable" if v is None else f"{v:.3g}"     # noqa: E731
    return (f"the body does not perform this motion: τ_ext RMS {shown(tau)} N·m, balance residual RMS "
            f"{shown(bal)} (performed: both below {PERFORMED_TAU_RMS:g}); what ocp adds does part of the work")


def options_text(options, solver: str, mode: str = "convert") -> str:
    """options.yaml: the resolved options, after comments that say what they
    came to — the goals as solved (``goals:`` overrides ``weights:``), in
    inverse mode which of them measure the held motion alone and,
    when no NLP solver ran, that ``solver:`` went unused."""
    goals = ", ".join(f"{g.name} {g.weight:g}" for g in goals_of(options))
    head = [f"# goals as solved (name, weight; 'goals:' overrides 'weights:'): {goals}"]
    still = [g.name for g in goals_of(options) if g.of_motion]
    if mode == "inverse" and still:
        head.append(f"# the motion held (inverse mode): {', '.join(still)} measure the motion alone "
                    "and did not change the forces")
    if solver == HELD_METHOD:
        head.append("# solved by each point's bounded least squares (the motion held, no states): "
                    "'solver:' was not used")
    return "\n".join(head) + "\n" + dump_yaml(options)


def write_record(out: Path, sol: Solution, problem: ConversionProblem, extra: dict | None = None,
                 notes=(), *, effector: str | None = None,
                 motion_header: dict[str, str] | None = None) -> RunRecord:
    """Write a run's folder, ``metrics.json`` last; ``effector`` names the
    task block's effector point (None: the foot point that rises highest);
    ``motion_header``: extra entries of motion.mot's header (the capture's
    window, :mod:`ocp.motion.capture_window`)."""
    out = Path(out)
    rotational = [c for c, r in zip(sol.coordinates, sol.rotational) if r]
    files = [write_sto(out / "motion.mot", motion_table(sol), in_degrees=True, rotational=rotational,
                       metadata=motion_header),
             sol.save(out / "solution"),
             atomic_write_text(out / "model.json", dumps_model(problem.model)),
             atomic_write_text(out / "options.yaml", options_text(problem.options, sol.solver, sol.mode))]
    files += write_opensim_files(out, sol, problem.model)
    solved = solved_phases(problem, sol)
    metrics = run_metrics(sol, problem.model, effector=effector, phases=solved)
    unperformed = unperformed_note(metrics) if sol.mode != "inverse" else None
    notes = tuple(notes) + ((unperformed,) if unperformed else ())
    info = problem_info(problem, dict(extra or {}, notes=list(notes)), solved)
    files.append(atomic_write_text(out / "problem.json", json.dumps(info, indent=1, default=list)))
    metrics.update({k: v for k, v in (extra or {}).items() if k.startswith("wall_")})
    files.append(atomic_write_text(out / MARKER, json.dumps(metrics, indent=1)))
    return RunRecord(out, sol, metrics, tuple(Path(f) for f in files), tuple(notes))
