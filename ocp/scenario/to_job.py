"""A checked scenario into a study job (ConvertJob, InverseJob, SeriesJob).

:func:`check` reads everything a run needs that is cheap to read — the
model, the body changes against it, the motion's coordinates against the
model, that every named file exists — so that a mistake is one line naming
the scenario's key and line before any folder is made.  :func:`to_job`
then builds the job; a motion to import is retargeted there (the IK is the
run's first stage) and written into the run's folder.
"""
from __future__ import annotations

from pathlib import Path

from ..body.apply import check_changes
from ..errors import OcpError, ScenarioError
from ..model.store import load_model
from ..model.types import Model
from ..motion.builtin import NAMES
from ..motion.mapping import load_mapping
from ..motion.read import read_motion
from ..motion.retarget import window
from ..motion.source import MotionSpec, load_capture
from ..study import jobs as study_jobs
from ..study.jobs import ConvertJob, InverseJob
from .load import MODELS_DIR, Loaded, Point, is_model_name
from .schema import Scenario

MODEL_SUFFIXES = (".json", ".osim")


def _at(loaded: Loaded, key: str, exc: OcpError | str) -> ScenarioError:
    """A problem with the input named at ``key``, as a one-line error at
    the scenario's key and line (the input's own message kept)."""
    what = exc if isinstance(exc, str) else exc.line()
    return ScenarioError(what, source=loaded.path, where=loaded.where(key))


def model_path(text: str) -> str:
    """'default', a models/ name's file, or the path as given."""
    if text != "default" and is_model_name(text):
        return str(MODELS_DIR / f"{text}.json")
    return text


def load_scenario_model(loaded: Loaded, s: Scenario) -> Model:
    text = s.model
    if text != "default" and is_model_name(text):
        path = MODELS_DIR / f"{text}.json"
        if not path.is_file():
            names = ", ".join(["default"] + sorted(p.stem for p in MODELS_DIR.glob("*.json")
                                                   if p.stem != "default"))
            raise _at(loaded, "model", f"no model named {text!r} in models/; expected one of: "
                                       f"{names}, or a .json/.osim path")
        text = str(path)
    elif text != "default":
        path = Path(text)
        if path.suffix.lower() not in MODEL_SUFFIXES:
            kind = " (a motion)" if path.suffix.lower() in (".mot", ".sto", ".bvh", ".trc", ".c3d",
                                                            ".amc") else ""
            raise _at(loaded, "model", f"{text} is not a body model{kind}; expected 'default', a "
                                       "name in models/, a native .json or an OpenSim .osim file")
        if not path.is_file():
            raise _at(loaded, "model", f"no such model file: {text}")
    try:
        return load_model(text)
    except OcpError as exc:
        raise _at(loaded, "model", exc) from None


def _need_file(loaded: Loaded, key: str, value: str | None) -> None:
    if value is not None and not Path(value).is_file():
        raise _at(loaded, key, f"no such file: {value}")


def motion_spec(s: Scenario) -> MotionSpec:
    m = s.motion
    source = m.builtin or m.file
    return MotionSpec(source, m.t0, m.t1, m.contacts, fill_missing=m.fill_missing)


def check(loaded: Loaded, point: Point) -> Model:
    """Everything cheap about ``point`` against the files it names; returns
    the model."""
    s = point.scenario
    model = load_scenario_model(loaded, s)
    try:
        check_changes(model, s.changes.body(), prefix="changes", source=loaded.path)
    except ScenarioError as exc:
        raise ScenarioError(exc.what, source=loaded.path,
                            where=loaded.where(exc.where or "changes")) from None
    _check_motion_fatigue(loaded, s, model)
    m = s.motion
    if m.builtin is not None and m.builtin not in NAMES:
        raise _at(loaded, "motion.builtin", f"unknown built-in motion {m.builtin!r}; expected one "
                                            f"of: {', '.join(NAMES)}")
    _need_file(loaded, "motion.contacts", m.contacts)
    _need_file(loaded, "external_loads", s.external_loads)
    if m.import_ is not None:
        for key in ("source", "skeleton", "static"):
            _need_file(loaded, f"motion.import.{key}", getattr(m.import_, key))
        if Path(m.import_.source).suffix.lower() == ".amc" and m.import_.skeleton is None:
            raise _at(loaded, "motion.import", "an .amc source needs its skeleton: add "
                                               "'skeleton: FILE.asf'")
        if Path(m.import_.source).suffix.lower() in (".mot", ".sto"):
            raise _at(loaded, "motion.import.source", "is model coordinates, which need no import: "
                                                      "give it as 'motion: {file: ...}'")
        if m.import_.mapping is not None:
            try:
                load_mapping(m.import_.mapping)
            except OcpError as exc:
                raise _at(loaded, "motion.import.mapping", exc) from None
        try:    # the capture readable, and the window on it
            skeleton = {"skeleton": m.import_.skeleton} if m.import_.skeleton else {}
            window(read_motion(m.import_.source, **skeleton), m.t0, m.t1)
        except OcpError as exc:
            in_skeleton = m.import_.skeleton is not None and exc.source is not None and \
                Path(exc.source) == Path(m.import_.skeleton)
            raise _at(loaded, "motion.import.skeleton" if in_skeleton else "motion.import.source", exc) from None
        return model
    key = "motion.builtin" if m.builtin else "motion.file"
    if m.file is not None and not Path(m.file).is_file():
        raise _at(loaded, key, f"no such motion file: {m.file}")
    try:
        cap = load_capture(model, motion_spec(s), detect=False)
    except OcpError as exc:
        in_contacts = m.contacts is not None and exc.source is not None and Path(exc.source) == Path(m.contacts)
        raise _at(loaded, "motion.contacts" if in_contacts else key, exc) from None
    if m.contacts is not None and not cap.phases and s.mode == "convert" and not s.options.contact.airborne:
        raise _at(loaded, "motion.contacts", f"{m.contacts} gives no contact phase: a motion without ground "
                                             "contact converts only when it is airborne (contact.airborne: true)")
    return model


def _check_motion_fatigue(loaded: Loaded, s: Scenario, model: Model) -> None:
    """The options' fatigue inside the motion: not with a series (which
    integrates fatigue between repetitions), and its selectors against the
    model — at the scenario's key and line, before anything runs."""
    fatigue = s.options.fatigue
    if fatigue is None:
        return
    if s.series:
        raise _at(loaded, "options.fatigue", "a series (changes.fatigue) integrates fatigue between "
                                             "repetitions; fatigue inside the motion is for single "
                                             "conversions: leave one of them out")
    from ..convert.states.fatigue import FatigueState  # start-up: only with the fatigue state
    try:
        FatigueState(fatigue).check(model)
    except OcpError as exc:
        raise ScenarioError(exc.what, source=loaded.path,
                            where=loaded.where(f"options.{exc.where or 'fatigue'}")) from None


def imported_motion(loaded: Loaded, s: Scenario, model: Model, folder: Path):
    """Retarget the scenario's import onto ``model``: the sized model, the
    coordinates written to ``folder``/imported.mot, and the retargeting."""
    from ..motion.coordinates import rotational_coordinates  # start-up: IK only when importing
    from ..motion.retarget import retarget  # start-up: IK only when importing
    from ..motion.sto import format_sto  # start-up: IK only when importing
    from ..io import atomic_write_text  # start-up: IK only when importing
    im = s.motion.import_
    try:
        result = retarget(im.source, model, mapping=im.mapping, skeleton=im.skeleton,
                          t0=s.motion.t0, t1=s.motion.t1, scale=im.scale, static=im.static,
                          total_mass=im.mass)
    except OcpError as exc:
        raise _at(loaded, "motion.import", exc) from None
    sized, table, _ = result
    path = folder / "imported.mot"
    atomic_write_text(path, format_sto(table, in_degrees=True, rotational=rotational_coordinates(sized),
                                       name=table.name))
    return sized, path, result


def to_job(loaded: Loaded, point: Point, model: Model, folder: Path, baseline=None):
    """(the job of ``point``, the retargeting of its import or None); a
    motion import is done here, into ``folder``.  With ``baseline``
    (ocp.scenario.baseline.Baseline) the job converts the baseline's motion
    on its body, with its contact phases, instead of the raw motion."""
    s = point.scenario
    retargeting = None
    model_source = model_path(s.model)
    if baseline is not None:      # the schema keeps a baseline to mode: convert
        model, model_source = load_model(str(baseline.model)), str(baseline.model)
        spec = MotionSpec(str(baseline.motion), None, None, str(baseline.contacts))
    elif s.motion.import_ is not None:
        model, path, retargeting = imported_motion(loaded, s, model, folder)
        # The imported window is the whole of imported.mot.
        spec = MotionSpec(str(path), None, None, s.motion.contacts, fill_missing=s.motion.fill_missing)
    else:
        spec = motion_spec(s)
    common = dict(options=s.options, body=s.changes.body(), name=point.title, model_source=model_source)
    if s.mode == "inverse":
        return InverseJob(model, spec, external_loads=s.external_loads, points=s.points,
                          lowpass_hz=s.lowpass_hz, **common), retargeting
    job = ConvertJob(model, spec, effector=s.outputs.effector, **common)
    if s.series:
        return series_job(job, s), retargeting
    return job, retargeting


def series_job(job: ConvertJob, s: Scenario):
    """The fatigue series of ``s`` (ocp.study.jobs.SeriesJob)."""
    series = getattr(study_jobs, "SeriesJob", None)
    if series is None:
        raise ScenarioError("fatigue series (changes.fatigue with repetitions) cannot run yet: "
                            "this build has no repetition series (ocp.study.series)",
                            where="changes.fatigue")
    return series(job, s.changes.fatigue, s.repetitions, tuple(s.report), name=job.name)
