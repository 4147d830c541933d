"""Contact phases given explicitly, in a YAML (or JSON) file.

The format is the ``contact_phases`` list that ``ocp motion info FILE
--model MODEL --json`` prints, so detected phases can be saved, edited and
given back::

    contact_phases:
      - {point: heel_medial_r, t_start: 0.00, t_end: 0.42}
      - {point: toe_tip_r, t_start: 0.10, t_end: 0.61, footprint: [0.21, 0.0, 0.08]}

Times are the motion file's own (seconds).  ``point`` is one of the model's
contact points.  Without ``footprint`` (ground coordinates, metres) the
phase's footprint is where the point is at the middle frame of the phase, as
detection does; with it, the conversion holds the point there.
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


@dataclass(frozen=True)
class ContactFile:
    contact_phases: tuple[ContactEntry, ...]


def read_contact_file(path: str | Path) -> ContactFile:
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ScenarioError("expected a mapping with the key 'contact_phases'", source=path)
    return from_dict(ContactFile, data, source=path)


def contact_phases_from_file(path: str | Path, model: Model, times: np.ndarray,
                             q: np.ndarray) -> tuple[DetectedPhase, ...]:
    """The file's phases checked against the model and the clip (times, q)."""
    spec = read_contact_file(path)
    names, pos = contact_point_tracks(model, times, q)
    t0, t1 = float(times[0]), float(times[-1])
    tol = 1e-6 * max(1.0, t1 - t0)
    out = []
    for i, e in enumerate(spec.contact_phases):
        key = f"contact_phases[{i}]"
        if e.point not in names:
            raise ScenarioError(f"unknown contact point '{e.point}'; the model has: {', '.join(names)}",
                                source=path, where=f"{key}.point")
        if not e.t_start < e.t_end:
            raise ScenarioError(f"t_start ({e.t_start:g}) must be before t_end ({e.t_end:g})",
                                source=path, where=key)
        if e.t_end < t0 - tol or e.t_start > t1 + tol:
            raise ScenarioError(f"the phase {e.t_start:g}–{e.t_end:g} s lies outside the motion "
                                f"({t0:g}–{t1:g} s)", source=path, where=key)
        if e.footprint is None:
            mid = 0.5 * (max(e.t_start, t0) + min(e.t_end, t1))
            footprint = tuple(float(v) for v in pos[int(np.argmin(np.abs(times - mid))), names.index(e.point)])
        else:
            footprint = tuple(float(v) for v in e.footprint)
        out.append(DetectedPhase(e.point, float(e.t_start), float(e.t_end), footprint))
    return tuple(out)
