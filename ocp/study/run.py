"""Do a job: read its inputs, build the problem, solve, write the run's folder.

:func:`run` writes the folder all or nothing (:func:`.record.result_folder`,
a :class:`~ocp.io.run_folder.RunFolder`): checked and locked before any
work, written into a staging folder, renamed into place when complete.
:func:`run_in` does the work into a folder someone else owns (a series'
member inside the series' staging folder).
"""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..body.apply import ChangedBody
from ..body.apply import apply as apply_changes
from ..convert.ipopt import IpoptSolver
from ..convert.held import pointwise_applies, solve_held
from ..convert.goals.footprint import CAPTURE_FOOTPRINT, MOTION_FOOTPRINT
from ..convert.options import WINDOW_ENDS
from ..convert.problem import ConversionProblem
from ..convert.solve import SUCCESS, capture_from_samples, held_capture, solve_problem
from ..convert.transcription import BSplineCollocation
from ..errors import OcpError, SolveError
from ..io.solver_log import SOLVER_LOG, SolverEvents, SolverLog
from ..motion.external_loads import read_external_loads
from ..motion.rebody import rebody
from ..motion.source import Capture, is_builtin, load_capture, refoot
from .jobs import ConvertJob, InverseJob
from .record import RunRecord, result_folder, write_record


def run(job: ConvertJob | InverseJob, out, *, overwrite: bool = False,
        events: SolverEvents | None = None) -> RunRecord:
    """Do ``job`` and write its folder ``out``, all or nothing: an error or a
    signal leaves the previous result (or nothing) in ``out``; a run that
    does not converge keeps its last iterate, marked ``converged: false``,
    and raises :class:`~ocp.errors.SolveError` once it is in place."""
    with result_folder(out, overwrite=overwrite) as folder:
        record = run_in(job, folder.path, events=events)
    record = record.moved(Path(out))
    if not record.converged:
        what = "conversion" if isinstance(job, ConvertJob) else "inverse solve"
        sol = record.solution
        why = sol.stats.get("stop_reason")
        raise SolveError(f"{what} did not converge ({sol.solver}: {why or sol.status}); the last "
                         f"iterate is kept in {out} and marked converged: false",
                         source=job.motion.source)
    return record


def run_in(job: ConvertJob | InverseJob, folder, *, events: SolverEvents | None = None) -> RunRecord:
    """Do ``job`` and write its files into the empty ``folder`` (made if
    missing), converged or not (:attr:`RunRecord.converged` says).  IPOPT's
    own output goes to the folder's ``solver.log`` and on to ``events``
    (a display)."""
    if not isinstance(job, (ConvertJob, InverseJob)):
        raise TypeError(f"not a job: {job!r}")
    Path(folder).mkdir(parents=True, exist_ok=True)
    with SolverLog(Path(folder) / SOLVER_LOG, target=events) as log:
        if isinstance(job, ConvertJob):
            record = _convert(job, Path(folder), log)
        else:
            record = _inverse(job, Path(folder), log)
    return replace(record, files=record.files + (Path(folder) / SOLVER_LOG,))


def changed_capture(job, *, detect: bool = True) -> tuple[ChangedBody, Capture]:
    """The changed body, and the capture on it: read on the body that made
    it, and — when the changes resize the skeleton — retargeted onto the new
    one (joint angles kept, the feet on the ground, footprints where the new
    feet are in each contact phase)."""
    changed = apply_changes(job.model, job.body)
    cap = load_capture(job.model, job.motion, detect=detect, detection=job.options.contact.detection(),
                       move_floor=job.options.contact.floor == "capture")
    if job.body.size is None and job.body.age is None:
        return changed, cap
    moved = rebody(job.model, changed.model, cap.times, cap.q)
    phases = refoot(cap.phases, changed.model, moved.times, moved.q)
    note = f"retargeted onto the changed body (leg length × {moved.leg_ratio:.3f}), footprints moved with its feet"
    return changed, replace(cap, q=moved.q, phases=phases, notes=cap.notes + (note,))


def convert_problem(job: ConvertJob) -> tuple[ChangedBody, Capture, ConversionProblem]:
    """The changed body, its capture and the checked conversion problem of
    ``job`` (everything a solve needs; nothing is solved or written)."""
    changed, cap = changed_capture(job)
    options = replace(job.options, contact=job.options.contact.for_detected()) if cap.captured_phases else job.options
    if options.weights.footprint is None:
        footprint = CAPTURE_FOOTPRINT if cap.captured_phases else MOTION_FOOTPRINT
        options = replace(options, weights=replace(options.weights, footprint=footprint))
    if options.weights.ends is None:
        cut = cap.cut_from_file or (cap.window is not None and cap.window.cut_from_clip())
        ends = WINDOW_ENDS if cut else 0.0
        options = replace(options, weights=replace(options.weights, ends=ends))
    spline = capture_from_samples(changed.model, cap.times, cap.q, transcription=options.transcription)
    problem = ConversionProblem(changed.model, spline, contacts=cap.phases, springs=changed.springs,
                                gravity=changed.gravity, loads=changed.forces, options=options,
                                name=job.name or cap.label).checked()
    return changed, cap, problem


def _convert(job: ConvertJob, out: Path, events: SolverEvents) -> RunRecord:
    wall0 = time.perf_counter()
    changed, cap, problem = convert_problem(job)
    notes = list(cap.notes)
    sol, _ = solve_problem(problem, events=events)
    init = sol.stats.get("initial_point")
    if init and init["status"] not in SUCCESS:
        notes.append(f"the initial {init['method']} solve (the starting point) ended with {init['status']}")
    extra = {"wall_total_s": time.perf_counter() - wall0, "motion": job.motion.source,
             "model_source": job.model_source, "body_changes": changed.record}
    header = cap.window.header() if cap.window is not None else None
    if header:
        extra["capture_window"] = header
    return write_record(out, sol, problem, extra, notes, effector=job.effector,
                        motion_header=header)


def _external_loads(model, loads_file, times):
    """(bodies, the applied loads or None) of the measured loads."""
    if loads_file is None:
        return (), None
    loads = list(loads_file.evaluate(times[[0]]).values())
    if not loads:
        raise OcpError("no ExternalForce here applies a force (all have appliesForce false); "
                       "expected at least one", source=loads_file.source)
    bodies = {b.name for b in model.bodies}
    for load in loads:
        if load.body not in bodies:
            raise OcpError(f"external force '{load.name}' acts on body '{load.body}', which the model "
                           "lacks", source=loads_file.source)
        if load.force_frame != "ground" or load.point_frame != "ground":
            raise OcpError(f"external force '{load.name}' is not expressed in ground; only ground-"
                           "expressed loads are supported", source=loads_file.source)
    return tuple(load.body for load in loads), loads


def _filtered(job: InverseJob, cap: Capture):
    """The capture's coordinates low-pass filtered as OpenSim's ID tool does
    it: the whole file (a window's own ends would be padded, and differed
    from OpenSim's by up to 139 N at the pelvis in its first and last
    fifths), then taken at the window's frames."""
    from ..analysis.derivatives import lowpass  # start-up: SciPy's splines (0.5 s) only for a filter
    source = job.motion.source
    if is_builtin(source):
        raise OcpError(f"--lowpass filters captured coordinates: the built-in motion '{source}' is "
                       "smooth, and a cycle whose ends the filter's padding would break", source=source)
    _, whole = changed_capture(replace(job, motion=replace(job.motion, t0=None, t1=None)), detect=False)
    dt = float(np.median(np.diff(whole.times)))
    if not job.lowpass_hz < 0.49 / dt:
        raise OcpError(f"--lowpass {job.lowpass_hz:g} Hz: a cut-off must be below {0.49 / dt:.4g} Hz, "
                       f"0.49 × the frame rate (OpenSim's limit)", source=source)
    grid, q = lowpass(whole.times, whole.q, job.lowpass_hz)
    return np.column_stack([np.interp(cap.times, grid, q[:, j]) for j in range(q.shape[1])])


def _inverse(job: InverseJob, out: Path, events: SolverEvents) -> RunRecord:
    wall0 = time.perf_counter()
    if job.options.solver.method != "ipopt":
        raise OcpError("inverse mode solves with IPOPT; solver.method 'bfgs' is for 'ocp convert'",
                       source=job.motion.source)
    if job.external_loads is not None and (job.motion.contacts or is_builtin(job.motion.source)):
        given = job.motion.contacts or f"the built-in motion '{job.motion.source}'"
        source = getattr(job.external_loads, "source", job.external_loads)
        raise OcpError(f"measured ground reactions and contact phases (from {given}) cannot be used "
                       "together", source=source)
    loads_file = job.external_loads
    if isinstance(loads_file, (str, Path)):
        loads_file = read_external_loads(loads_file)
    changed, cap = changed_capture(job, detect=False)
    model = changed.model
    notes = list(cap.notes)
    q = cap.q
    if job.lowpass_hz is not None:
        q = _filtered(job, cap)
        notes.append(f"coordinates low-pass filtered at {job.lowpass_hz:g} Hz (third-order Butterworth, "
                     "forward and backward, the whole file padded each side: OpenSim's filter)")
    spline, opts = held_capture(model, cap.times, q, job.options)
    problem = ConversionProblem(model, spline, contacts=cap.phases, springs=changed.springs,
                                gravity=changed.gravity, loads=changed.forces, options=opts,
                                name=job.name or str(job.motion.source)).checked()
    if not cap.phases and loads_file is None:
        notes.append("no ground contact given (--external-loads or --contacts): the root's "
                     "residual carries the whole ground reaction")
    bodies, loads = _external_loads(model, loads_file, cap.times)
    # At most two evaluation points per span (the spline has no more detail):
    # densely sampled data (Moco's 1000 Hz) is not solved at every frame.
    points = job.points or min(len(cap.times), 2 * spline.basis.n_spans + 1)
    tr = BSplineCollocation(problem, external_bodies=bodies, points=points, held_motion=True)
    ext = None
    if loads is not None:
        ev = loads_file.evaluate(spline.t0 + tr.s * spline.duration)
        ext = np.vstack([np.vstack([ev[ld.name].force.T, ev[ld.name].point.T, ev[ld.name].torque.T])
                         for ld in loads])
    if pointwise_applies(tr):
        sol = solve_held(tr, ext=ext, events=events)
    else:
        # States (activation dynamics) link the points: one NLP.
        solver = IpoptSolver(tr, events=events)
        sol = solver.solve(fix_motion=True, ext=ext, mode="inverse",
                           title="inverse: the captured motion held").solution
        sol.stats["build_s"] = solver.build_s
    extra = {"wall_total_s": time.perf_counter() - wall0, "model_source": job.model_source,
             "external_loads": str(loads_file.source) if loads_file else None,
             "body_changes": changed.record}
    return write_record(out, sol, problem, extra, notes)
