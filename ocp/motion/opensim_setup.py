"""OpenSim tool setup files: what ocp takes from them.

* InverseKinematicsTool (``ocp motion import --setup``): the IKTaskSet
  (IKMarkerTask weights, ``apply`` false drops the marker; IKCoordinateTask
  with ``default_value`` or ``manual_value``, a cost ``weight · (q − value)²``
  beside the markers' ``weight · distance²``), ``marker_file`` and
  ``time_range``.  ``constraint_weight`` and ``accuracy`` are solver details
  ocp does not need (it resolves couplers exactly and solves to convergence).
* InverseDynamicsTool (``ocp analyze --setup``): ``time_range``,
  ``lowpass_cutoff_frequency_for_coordinates``, ``external_loads_file``,
  ``coordinates_file``, ``forces_to_exclude`` (ocp's ID never includes
  muscles).

Both the OpenSim 3 (Version 20302, values padded with spaces) and 4 formats
are read.  File names are resolved against the setup file's folder, as
OpenSim's command-line tools do.  An element ocp would have to act on but
cannot (a ``from_file`` coordinate task, an ``output`` of a different kind)
is a one-line :class:`~ocp.errors.MotionError`.
"""
from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import MotionError


@dataclass(frozen=True)
class CoordinateTask:
    name: str
    weight: float
    value_type: str          # "default_value" or "manual_value"
    value: float = 0.0       # radians or metres (manual_value)


@dataclass(frozen=True)
class IKSetup:
    source: Path
    marker_weights: dict[str, float]          # applied marker tasks
    dropped_markers: tuple[str, ...]          # apply = false
    coordinate_tasks: tuple[CoordinateTask, ...]
    marker_file: Path | None = None
    model_file: Path | None = None
    time_range: tuple[float, float] | None = None
    notes: tuple[str, ...] = ()

    def coordinate_targets(self, model) -> dict[str, tuple[float, float]]:
        """``{coordinate: (value, weight)}`` on ``model`` for the IK."""
        out = {}
        names = {c.name: c for c in model.coordinates}
        for t in self.coordinate_tasks:
            if t.name not in names:
                raise MotionError(f"IKCoordinateTask {t.name!r}: the model has no such "
                                  "coordinate", source=self.source)
            value = names[t.name].default_value if t.value_type == "default_value" else t.value
            out[t.name] = (value, t.weight)
        return out


@dataclass(frozen=True)
class IDSetup:
    source: Path
    time_range: tuple[float, float] | None = None
    lowpass_hz: float | None = None           # None: no filter (OpenSim: a negative value)
    external_loads_file: Path | None = None
    coordinates_file: Path | None = None
    model_file: Path | None = None
    forces_to_exclude: tuple[str, ...] = ()
    notes: tuple[str, ...] = field(default=())


def _document(path: Path) -> ET.Element:
    """The setup file's XML root, or one line saying why it cannot be read."""
    if not path.exists():
        raise MotionError("setup file not found", source=path)
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise MotionError(f"not well-formed XML ({exc})", source=path) from None


def _root(path: Path, tool: str) -> ET.Element:
    root = _document(path)
    el = root if root.tag == tool else root.find(tool)
    if el is None:
        kinds = ", ".join(c.tag for c in root if isinstance(c.tag, str)) or root.tag
        raise MotionError(f"expected an OpenSim <{tool}> setup, found <{kinds}>", source=path)
    return el


def setup_kind(path: str | os.PathLike) -> str:
    """The tool an OpenSim setup file is for (``InverseKinematicsTool``,
    ``ScaleTool``, ``InverseDynamicsTool`` …)."""
    path = Path(path)
    root = _document(path)
    kids = [c.tag for c in root if isinstance(c.tag, str)] if root.tag == "OpenSimDocument" \
        else [root.tag]
    if len(kids) != 1:
        raise MotionError("expected one OpenSim tool setup in the document", source=path)
    return kids[0]


def _text(el: ET.Element, tag: str) -> str:
    child = el.find(tag)
    return " ".join((child.text or "").split()) if child is not None else ""


def _float(text: str, path: Path, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise MotionError(f"expected a number, got {text!r}", source=path, where=where) from None


def _bool(text: str, path: Path, where: str, default: bool = True) -> bool:
    low = text.strip().lower()
    if not low:
        return default
    if low in ("true", "false"):
        return low == "true"
    raise MotionError(f"expected true or false, got {text!r}", source=path, where=where)


def _file(el: ET.Element, tag: str, path: Path) -> Path | None:
    text = _text(el, tag)
    if not text or text == "Unassigned":
        return None
    p = Path(text)
    return p if p.is_absolute() else path.parent / p


def _time_range(el: ET.Element, path: Path, tag: str = "time_range") -> tuple[float, float] | None:
    text = _text(el, tag)
    if not text:
        return None
    parts = text.split()
    if len(parts) != 2:
        raise MotionError(f"expected two times, got {text!r}", source=path, where=tag)
    t0, t1 = (_float(p, path, tag) for p in parts)
    if not t1 > t0:
        raise MotionError(f"the end time {t1} must be after the start time {t0}", source=path,
                          where=tag)
    return t0, t1


def ik_task_set(tasks: ET.Element | None, path: Path):
    """An IKTaskSet: (applied marker weights, markers not applied,
    coordinate tasks)."""
    weights, dropped, coords = {}, [], []
    objects = tasks.find("objects") if tasks is not None else None
    for task in (objects if objects is not None else []):
        if not isinstance(task.tag, str):
            continue
        name = task.get("name", "").strip()
        where = f"IKTaskSet/{task.tag}[@name='{name}']"
        if not name:
            raise MotionError(f"<{task.tag}> without a name", source=path, where="IKTaskSet")
        apply = _bool(_text(task, "apply"), path, f"{where}/apply")
        weight = _float(_text(task, "weight") or "0", path, f"{where}/weight")
        if not (weight >= 0 and math.isfinite(weight)):
            raise MotionError(f"weight must be finite and >= 0, got {weight}", source=path,
                              where=where)
        if task.tag == "IKMarkerTask":
            if apply:
                weights[name] = weight
            else:
                dropped.append(name)
        elif task.tag == "IKCoordinateTask":
            if not apply:
                continue
            kind = _text(task, "value_type") or "default_value"
            if kind not in ("default_value", "manual_value"):
                raise MotionError(f"value_type {kind!r} is not supported (default_value or "
                                  "manual_value; from_file needs per-frame targets)",
                                  source=path, where=f"{where}/value_type")
            value = _float(_text(task, "value") or "0", path, f"{where}/value")
            coords.append(CoordinateTask(name, weight, kind, value))
        else:
            raise MotionError(f"<{task.tag}> is not an IK task (IKMarkerTask or "
                              "IKCoordinateTask)", source=path, where="IKTaskSet")
    return weights, tuple(dropped), tuple(coords)


def read_ik_setup(path: str | os.PathLike) -> IKSetup:
    path = Path(path)
    tool = _root(path, "InverseKinematicsTool")
    weights, dropped, coords = ik_task_set(tool.find("IKTaskSet"), path)
    notes = []
    for tag in ("constraint_weight", "accuracy"):
        if _text(tool, tag):
            notes.append(f"{tag} {_text(tool, tag)} not used (ocp solves couplers exactly and "
                         "to convergence)")
    if _file(tool, "coordinate_file", path) is not None:
        notes.append("coordinate_file not used (no from_file coordinate tasks)")
    return IKSetup(path, weights, dropped, coords,
                   marker_file=_file(tool, "marker_file", path),
                   model_file=_file(tool, "model_file", path),
                   time_range=_time_range(tool, path), notes=tuple(notes))


def read_id_setup(path: str | os.PathLike) -> IDSetup:
    path = Path(path)
    tool = _root(path, "InverseDynamicsTool")
    cutoff_text = _text(tool, "lowpass_cutoff_frequency_for_coordinates")
    cutoff = _float(cutoff_text, path, "lowpass_cutoff_frequency_for_coordinates") \
        if cutoff_text else -1.0
    notes = []
    for tag in ("states_file", "speeds_file"):
        if _text(tool, tag):
            raise MotionError(f"<{tag}> is not supported; give the coordinates as "
                              "<coordinates_file>", source=path, where=tag)
    return IDSetup(path, time_range=_time_range(tool, path),
                   lowpass_hz=cutoff if cutoff > 0 else None,
                   external_loads_file=_file(tool, "external_loads_file", path),
                   coordinates_file=_file(tool, "coordinates_file", path),
                   model_file=_file(tool, "model_file", path),
                   forces_to_exclude=tuple(_text(tool, "forces_to_exclude").split()),
                   notes=tuple(notes))
