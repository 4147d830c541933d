"""Contact phases given explicitly, in a YAML (or JSON) file.

The format is the ``contact_phases`` list that ``ocp motion info FILE
--model MODEL --json`` prints, so detected phases can be saved, edited and
given back — that whole record, the list under its key, or the list alone::

    contact_phases:
      - {point: heel_medial_r, t_start: 0.00, t_end: 0.42}
      - {point: toe_tip_r, t_start: 0.10, t_end: 0.61, footprint: [0.21, 0.0, 0.08]}
      - {point: toe_tip_l, t_start: 0.50, t_end: 0.90, slides: true}

Times are the motion file's own (seconds).  ``point`` is one of the model's
contact points.  Without ``footprint`` (ground coordinates, metres) the
phase's footprint is where the point is at the middle frame of the phase, as
detection does; with it, that is the point's footprint.  A file's phases are
held like detected ones (``contact.detected_footprints``: the footprint
penalty by default, ``fixed`` pins them), since footprints taken from
mid-phase frames of a real capture contradict each other on one rigid foot
(:class:`ocp.convert.options.ContactOptions`).  With
``slides: true`` only the point's height is held on the ground, not where on
it (a pivoting or skating foot; :mod:`ocp.motion.contacts`).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import from_dict, load_yaml
from ..errors import ScenarioError
from ..model.types import Model
from .contacts import DetectedPhase, contact_point_tracks


@dataclass(frozen=True)
class ContactEntry:
    point: str
    t_start: float
    t_end: float
    footprint: tuple[float, float, float] | None = None
    slides: bool = False


@dataclass(frozen=True)
class ContactFile:
    contact_phases: tuple[ContactEntry, ...]


#: The other keys of an ``ocp motion info --json`` record, which a contacts
#: file may keep as they are (any other key is a mistake).
MOTION_INFO_KEYS = frozenset({
    "format", "path", "frames", "rate_hz", "duration_s", "channels", "warnings", "in_degrees",
    "suspicious_columns", "speeds", "file_units", "length_unit", "n_channels", "datafile",
    "bodies"})


def read_contact_file(path: str | Path) -> ContactFile:
    data = load_yaml(path)
    if isinstance(data, list):
        # the contact_phases list alone, as saved from that record
        data = {"contact_phases": data}
    if not isinstance(data, dict):
        raise ScenarioError("expected the contact_phases list, or a mapping with the key "
                            "'contact_phases'", source=path)
    if "contact_phases" in data and "format" in data:
        # the output of `ocp motion info FILE --model MODEL --json`, as it is
        for key in MOTION_INFO_KEYS:
            data.pop(key, None)
    return from_dict(ContactFile, data, source=path)


def _check_overlaps(phases, path) -> None:
    by_point: dict[str, list[tuple[int, ContactEntry]]] = {}
    for i, e in enumerate(phases):
        by_point.setdefault(e.point, []).append((i, e))
    for point, items in by_point.items():
        items.sort(key=lambda ie: ie[1].t_start)
        for (i, a), (j, b) in zip(items, items[1:]):
            if b.t_start < a.t_end:
                raise ScenarioError(f"phases {i} ({a.t_start:g}–{a.t_end:g} s) and {j} "
                                    f"({b.t_start:g}–{b.t_end:g} s) of point '{point}' overlap; "
                                    "a point is on the ground once at a time: merge them",
                                    source=path, where=f"contact_phases[{max(i, j)}]")


def contact_phases_from_file(path: str | Path, model: Model, times: np.ndarray,
                             q: np.ndarray, tracks=None) -> tuple[DetectedPhase, ...]:
    """The file's phases checked against the model and the clip (times, q);
    ``tracks``: :func:`contact_point_tracks` of the clip, when known."""
    spec = read_contact_file(path)
    names, pos = tracks if tracks is not None else contact_point_tracks(model, times, q)
    t0, t1 = float(times[0]), float(times[-1])
    tol = 1e-6 * max(1.0, t1 - t0)
    out = []
    for i, e in enumerate(spec.contact_phases):
        key = f"contact_phases[{i}]"
        if e.point not in names:
            raise ScenarioError(f"unknown contact point '{e.point}'; the model has: {', '.join(names)}",
                                source=path, where=f"{key}.point")
        if not e.t_start < e.t_end:
            raise ScenarioError(f"t_start ({e.t_start:g}) must be before t_end ({e.t_end:g}); "
                                "the phase is reversed or empty", source=path, where=key)
        if e.t_end < t0 - tol or e.t_start > t1 + tol:
            raise ScenarioError(f"the phase {e.t_start:g}–{e.t_end:g} s lies outside the motion "
                                f"({t0:g}–{t1:g} s)", source=path, where=key)
        if e.footprint is None:
            mid = 0.5 * (max(e.t_start, t0) + min(e.t_end, t1))
            footprint = tuple(float(v) for v in pos[int(np.argmin(np.abs(times - mid))), names.index(e.point)])
        else:
            footprint = tuple(float(v) for v in e.footprint)
        out.append(DetectedPhase(e.point, float(e.t_start), float(e.t_end), footprint, bool(e.slides)))
    _check_overlaps(spec.contact_phases, path)
    return tuple(out)


#: A given footprint this far from its point mid-phase is worth a note.
FAR_FOOTPRINT_M = 0.05


def far_footprints(path, phases, times: np.ndarray, tracks) -> list[str]:
    """Notes on the phases whose footprint lies more than FAR_FOOTPRINT_M from
    where the motion puts the point at the middle of the phase (``tracks``:
    :func:`contact_point_tracks` of the clip): the conversion pulls the foot
    there, which is seldom what a typo meant."""
    names, pos = tracks
    notes = []
    for i, ph in enumerate(phases):
        mid = 0.5 * (max(ph.t_start, float(times[0])) + min(ph.t_end, float(times[-1])))
        at = pos[int(np.argmin(np.abs(times - mid))), names.index(ph.point)]
        d = float(np.linalg.norm(np.asarray(ph.footprint) - at))
        if d > FAR_FOOTPRINT_M:
            notes.append(f"{path}: contact_phases[{i}]: the footprint of '{ph.point}' is {d:.3g} m from "
                         f"where the motion puts the point at {mid:.3g} s; the conversion pulls it there")
    return notes
