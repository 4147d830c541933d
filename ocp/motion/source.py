"""A motion argument — a built-in name or a coordinate file — resolved once.

Every command that takes a motion (convert, inverse, run) goes through
:func:`load_capture`: the built-in motions of the default model by name, or a
model-coordinate file (.mot/.sto), windowed, brought onto the model
(:func:`ocp.motion.coordinates.model_coordinates`), with its contact phases
— the built-in motion's own, given in a contact file
(:mod:`ocp.motion.contact_file`), or detected (:mod:`ocp.motion.contacts`).

A name is the built-in motion unless a *file* of that name exists: a folder
called ``walk`` in the working directory does not hide the built-in walk.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import MotionError
from ..model.types import Model
from .builtin import NAMES, make_motion
from .contact_file import contact_phases_from_file, far_footprints
from .contacts import (ContactDetection, ContactPhase, DetectedPhase, GroundFit, contact_point_tracks,
                       detect_contact_phases)
from .coordinates import model_coordinates
from .capture_window import CaptureWindow, recorded_window
from .floor import GroundedMotion, displaced, on_ground
from .sto import read_sto
from .tables.coordinates import CoordinateTable

COORDINATE_SUFFIXES = (".mot", ".sto")


@dataclass(frozen=True)
class MotionSpec:
    """Which motion: ``source`` a built-in name or a .mot/.sto path; the
    window ``t0``–``t1`` (s, the file's own times); ``contacts`` a contact
    phase file instead of the motion's own or detected phases;
    ``fill_missing`` holds coordinates the file lacks at their defaults."""
    source: str
    t0: float | None = None
    t1: float | None = None
    contacts: str | None = None
    fill_missing: bool = False


@dataclass(frozen=True)
class Capture:
    """A motion on a model: frame times, q (n, nq) in the model's
    independent-coordinate order, contact phases normalised over the
    window, notes for the user, and a label."""
    times: np.ndarray
    q: np.ndarray
    phases: tuple[ContactPhase, ...]
    notes: tuple[str, ...]
    label: str
    builtin: bool = False
    files: tuple[str, ...] = field(default=())     # the input files it came from
    ground: GroundedMotion | None = None          # how a file's capture was put on the ground
    # Its phases come from a capture file: detected, or a contact file's
    # (held by contact.detected_footprints), not a built-in motion's own.
    captured_phases: bool = False
    window: CaptureWindow | None = None           # the part of the capture it is (capture_window)
    # A window (--t0/--t1) shorter than the file it was read from, by more
    # than half a frame at either end: a file without an import's record is
    # its own clip, and a part of it is cut from it too.
    cut_from_file: bool = False

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])


def is_builtin(source: str) -> bool:
    return source in NAMES and not Path(source).is_file()


def phases_from_detected(detected, t0: float, duration: float) -> tuple[ContactPhase, ...]:
    """Phases in seconds as phases normalised over [t0, t0 + duration]."""
    return tuple(p for p in (d.normalised(t0, duration) for d in detected) if p is not None)


def window_phases(phases, a: float, b: float, w0: float, w1: float) -> tuple[ContactPhase, ...]:
    """Phases normalised over [a, b], renormalised over the window [w0, w1]."""
    if not phases or (w0, w1) == (a, b):
        return tuple(phases)
    timed = (DetectedPhase(p.point, a + p.start * (b - a), a + p.end * (b - a), p.footprint, p.slides)
             for p in phases)
    return phases_from_detected(timed, w0, w1 - w0)


def refoot(phases, model: Model, times, q) -> tuple[ContactPhase, ...]:
    """The same phases with their footprints where ``model``'s contact
    points are at each phase's middle frame of the motion (times, q) —
    after the motion moved onto another body."""
    names, pos = contact_point_tracks(model, np.asarray(times, float), np.asarray(q, float))
    t0, duration = float(times[0]), float(times[-1] - times[0])
    out = []
    for p in phases:
        mid = t0 + 0.5 * (p.start + p.end) * duration
        j = int(np.argmin(np.abs(np.asarray(times) - mid)))
        out.append(ContactPhase(p.point, p.start, p.end, tuple(float(v) for v in pos[j, names.index(p.point)]),
                                p.slides))
    return tuple(out)


def coordinate_table(path: str | Path) -> CoordinateTable:
    """A model-coordinate file, or a one-line error saying what to do first."""
    path = Path(path)
    if path.is_dir():
        raise MotionError("is a directory; expected a model-coordinate motion (.mot/.sto)", source=path)
    if not path.is_file():
        raise MotionError(f"no such motion file, and not a built-in motion ({', '.join(NAMES)})",
                          source=path)
    if path.suffix.lower() not in COORDINATE_SUFFIXES:
        raise MotionError("conversion needs model coordinates (.mot/.sto); import markers or skeletons "
                          "first with 'ocp motion import'", source=path)
    return read_sto(path)


def _raised(model: Model, source: str, q, phases, st: ContactDetection, move_floor: bool):
    """A built-in motion (it stands on y = 0) and its phases moved onto a
    ground plane elsewhere, as a capture's floor is moved onto it
    (``floor: capture``).  With ``floor: plane`` its heights stay, so its
    feet would stand off any plane but y = 0: refused (within the floor
    tolerance a capture's floor is fitted, but a built-in motion's own
    footprints are exact, and the front kick stalled 5 cm off them)."""
    h = float(st.ground_height_m)
    if not move_floor:
        raise MotionError(f"the built-in motion stands on y = 0 and the ground plane is at y = {h:g} m "
                          "(contact.ground_height_m) with contact.floor: plane; use floor: capture "
                          "to move the motion onto the plane", source=source)
    q = displaced(model, q, np.tile([0.0, h, 0.0], (len(q), 1)), source)
    return q, tuple(replace(ph, footprint=(ph.footprint[0], ph.footprint[1] + h, ph.footprint[2]))
                    for ph in phases)


def load_capture(model: Model, spec: MotionSpec, *, detect: bool = True,
                 detection: ContactDetection | None = None, move_floor: bool = True) -> Capture:
    """The motion of ``spec`` on ``model``.  ``detect``: put a file's
    capture on the ground plane (:func:`ocp.motion.floor.on_ground`: its
    floor moved onto the plane when ``move_floor``, a treadmill's belt taken
    out) and detect its contact phases there (convert mode); without it a
    file is taken as it is and has no phases unless ``spec.contacts`` gives
    them (inverse mode: the ground acts where it is told).  ``detection``:
    the ground plane and thresholds."""
    builtin = is_builtin(spec.source)
    if builtin:
        mo = make_motion(spec.source, model)
        table = mo.table()
        own, label = mo.contacts, spec.source
        files: tuple[str, ...] = ()
    else:
        table = coordinate_table(spec.source)
        own, label = (), Path(spec.source).stem
        files = (str(spec.source),)
    times, q, notes = model_coordinates(table, model, t0=spec.t0, t1=spec.t1, fill_missing=spec.fill_missing)
    if builtin:
        notes.insert(0, f"built-in motion '{spec.source}': {mo.description}")
    t0, duration = float(times[0]), float(times[-1] - times[0])
    ground = None
    st = detection or ContactDetection()
    if builtin and st.ground_height_m and not st.airborne:
        q, own = _raised(model, spec.source, q, own, st, move_floor)
        notes.append(f"the built-in motion raised by {st.ground_height_m:g} m onto the ground plane "
                     f"y = {st.ground_height_m:g} m (contact.ground_height_m)")
    # A model without contact points (a fixed-base arm) has no ground to meet.
    detected = not builtin and detect and spec.contacts is None and bool(model.contact_points)
    if detected:
        ground = on_ground(model, times, q, st, move_floor=move_floor, source=spec.source)
        q = ground.q
        notes.extend(ground.notes())
    if spec.contacts is not None:
        tracks = contact_point_tracks(model, times, q)
        given = contact_phases_from_file(spec.contacts, model, times, q, tracks)
        phases = phases_from_detected(given, t0, duration)
        if detect and not phases and not st.airborne and model.contact_points:
            # As for a capture that never touches the ground (ocp.motion.floor).
            raise MotionError("gives no contact phase: a motion without ground contact converts only "
                              "when it is airborne (--airborne, contact.airborne: true)", source=spec.contacts)
        notes.append(f"{len(phases)} contact phases from {spec.contacts}")
        notes.extend(far_footprints(spec.contacts, given, times, tracks))
        files += (str(spec.contacts),)
    elif builtin:
        phases = window_phases(own, float(table.time[0]), float(table.time[-1]), t0, float(times[-1]))
    elif detected:
        fit = GroundFit(st.ground_height_m, ground.floor_m, None, ground.fit.still_fraction)
        phases = phases_from_detected(detect_contact_phases(model, times, q, st, fit=fit), t0, duration)
        if not st.airborne:
            notes.append(f"detected {len(phases)} contact phases")
    else:
        phases = ()
    window = None
    if not builtin:
        # The capture's times are the file's (an import keeps them); a file
        # without a record is its own capture.
        whole = recorded_window(table.metadata, spec.source) or CaptureWindow(t0, float(times[-1]))
        window = whole.narrowed(t0, float(times[-1]),
                                shift_m=ground.shift_m if ground is not None else 0.0,
                                belt=ground.belt if ground is not None else None,
                                floor_profile=ground.profile if ground is not None else None)
    captured_phases = detected or (spec.contacts is not None and bool(phases))
    cut = False
    if not builtin and len(table.time) > 1:
        half = 0.5 * float(np.median(np.diff(table.time)))
        cut = bool(times[0] > table.time[0] + half or times[-1] < table.time[-1] - half)
    return Capture(times, q, phases, tuple(notes), label, builtin, files, ground, captured_phases, window,
                   cut)
