"""C3D files through ``ezc3d`` (we do not parse C3D ourselves).

* Markers: POINT:LABELS (+ LABELS2, LABELS3 ... for large files), positions
  scaled by POINT:UNITS to metres, NaN where ezc3d reports a negative residual
  (a missing sample).  Points that Vicon lists under POINT:ANGLES, FORCES,
  MOMENTS, POWERS, SCALARS or REACTIONS are model outputs, not markers, and
  are left out (with a warning).
* Time: frame i (0-based) is at ``(first_frame + i) / rate`` with ezc3d's
  0-based first frame, so a trial that starts at C3D frame 1 starts at t = 0.
* Analog channels: ANALOG:LABELS/UNITS at ANALOG:RATE; ezc3d applies ANALOG
  SCALE, OFFSET and GEN_SCALE when reading, so values are in physical units.
* Force platforms: TYPE, CORNERS, ORIGIN (lengths converted with POINT:UNITS)
  and the analog channels of each plate (FORCE_PLATFORM:CHANNEL), with
  CAL_MATRIX when present, so that ground reactions can be assembled later.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import MotionError
from .c3d_check import announced, check_structure
from .tables.c3d_record import AnalogTable, C3DRecord, ForcePlatform
from .tables.markers import MarkerTable, check_marker_units, describe_gaps
from .trc import UNIT_TO_METRES

_NON_MARKER_GROUPS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def _value(params: dict, group: str, name: str, default=None):
    try:
        return params[group][name]["value"]
    except KeyError:
        return default


def _labels(params: dict, group: str, stem: str = "LABELS") -> list[str]:
    out = list(_value(params, group, stem, []) or [])
    k = 2
    while f"{stem}{k}" in params.get(group, {}):
        out += list(_value(params, group, f"{stem}{k}", []) or [])
        k += 1
    return [str(s).strip() for s in out]


def _load(path: Path):
    if not path.exists():
        raise MotionError("file not found", source=path)
    if not path.is_file():      # ezc3d never returns on a folder
        raise MotionError("is a directory, not a .c3d file", source=path)
    try:
        import ezc3d  # here, not at the top: ~0.1 s that only .c3d files need (read.py imports us)
    except ImportError:  # pragma: no cover - ezc3d is a declared dependency
        raise MotionError("reading .c3d needs the ezc3d package (pip install ezc3d)",
                          source=path) from None
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MotionError(f"cannot read: {(exc.strerror or str(exc)).lower()}", source=path) from None
    check_structure(path, data)     # ezc3d hangs on some broken parameter sections
    frames = announced(data)
    if frames is not None and len(data) < frames[1]:
        raise MotionError(f"the file is truncated: its header announces {frames[0]} frames "
                          f"({frames[1]} bytes), the file has {len(data)} bytes",
                          source=path, where="header")
    try:
        return ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises plain RuntimeError/IOError on bad files
        raise MotionError(f"ezc3d could not read the file: {exc}", source=path) from None


def read_c3d(path: str | os.PathLike, markers: Sequence[str] | None = None) -> C3DRecord:
    """Read a .c3d file.  With ``markers`` given, keep only those (in that
    order) and raise :class:`MotionError` listing any the file lacks."""
    path = Path(path)
    c = _load(path)
    params, data, header = c["parameters"], c["data"], c["header"]
    notes: list[str] = []

    unit = str((_value(params, "POINT", "UNITS", ["mm"]) or ["mm"])[0]).strip() or "mm"
    scale = UNIT_TO_METRES.get(unit.lower())
    if scale is None:
        raise MotionError(f"POINT:UNITS {unit!r} not understood; expected mm, cm or m",
                          source=path, where="POINT:UNITS")
    rate = float(header["points"]["frame_rate"])
    if not (np.isfinite(rate) and rate > 0):
        raise MotionError(f"the point frame rate is {rate:g}; expected a positive number of "
                          "frames per second", source=path, where="header")
    labels = _labels(params, "POINT")
    points = np.asarray(data["points"], float)  # (4, n_points, n_frames)
    n_points, n_frames = points.shape[1], points.shape[2]
    if len(labels) < n_points:
        labels += [f"POINT{k + 1}" for k in range(len(labels), n_points)]
        notes.append(f"POINT:LABELS names fewer points than the {n_points} stored; the rest "
                     "were named POINTk")
    labels = labels[:n_points]

    non_markers = set()
    for group in _NON_MARKER_GROUPS:
        non_markers.update(s for s in _labels(params, "POINT", group) if s)
    keep = [i for i, lab in enumerate(labels) if lab and lab not in non_markers]
    if len(keep) < n_points:
        notes.append(f"{n_points - len(keep)} points listed as angles/forces/moments/powers "
                     "(or unnamed) were left out")
    names = [labels[i] for i in keep]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise MotionError(f"duplicate marker labels {', '.join(dup)}", source=path,
                          where="POINT:LABELS")

    if markers is not None:
        missing = [m for m in markers if m not in names]
        if missing:
            raise MotionError(f"lacks the requested marker(s) {', '.join(missing)}; it has "
                              f"{len(names)}: {', '.join(names)}", source=path,
                              where="POINT:LABELS")
        keep = [keep[names.index(m)] for m in markers]
        names = list(markers)

    xyz = points[:3][:, keep, :].transpose(2, 1, 0) * scale  # (n_frames, n_markers, 3)
    residuals = data.get("meta_points", {}).get("residuals")
    if residuals is not None:
        xyz[np.asarray(residuals)[0][keep].T < 0] = np.nan
    check_marker_units(xyz, unit, scale, path, "POINT:UNITS", "POINT:UNITS")
    first = int(header["points"]["first_frame"])
    time = (first + np.arange(n_frames)) / rate
    gaps = describe_gaps(time, names, xyz)
    if gaps:
        notes.append(gaps)
    meta = {"first_frame": str(first)}
    subject = _value(params, "SUBJECTS", "NAMES")
    if subject:
        meta["subject"] = ", ".join(str(s).strip() for s in subject)
    marker_table = MarkerTable(time, tuple(names), xyz, rate, str(path), unit, meta, tuple(notes))

    analog = None
    raw = np.asarray(data["analogs"], float)  # (1, n_channels, n_samples)
    if raw.size:
        a_rate = float(header["analogs"]["frame_rate"])
        a_labels = _labels(params, "ANALOG")
        n_ch = raw.shape[1]
        a_labels = (a_labels + [f"ANALOG{k + 1}" for k in range(len(a_labels), n_ch)])[:n_ch]
        a_units = [str(u).strip() for u in (_value(params, "ANALOG", "UNITS", []) or [])]
        a_first = int(header["analogs"]["first_frame"])
        analog = AnalogTable((a_first + np.arange(raw.shape[2])) / a_rate, tuple(a_labels),
                             raw[0].T, a_rate, tuple(a_units[:n_ch]), str(path))

    return C3DRecord(marker_table, analog, _platforms(params, scale, analog, path))


def _platforms(params: dict, scale: float, analog: AnalogTable | None,
               path: Path) -> tuple[ForcePlatform, ...]:
    used = _value(params, "FORCE_PLATFORM", "USED")
    if used is None or int(np.asarray(used).reshape(-1)[0]) == 0:
        return ()
    n = int(np.asarray(used).reshape(-1)[0])
    types = np.asarray(_value(params, "FORCE_PLATFORM", "TYPE", []), int).reshape(-1)
    corners = np.asarray(_value(params, "FORCE_PLATFORM", "CORNERS", []), float)
    origin = np.asarray(_value(params, "FORCE_PLATFORM", "ORIGIN", []), float)
    channel = np.asarray(_value(params, "FORCE_PLATFORM", "CHANNEL", []), int)
    cal = np.asarray(_value(params, "FORCE_PLATFORM", "CAL_MATRIX", []), float)
    labels = analog.labels if analog is not None else ()
    out = []
    for p in range(n):
        try:
            c = corners[:, :, p].T * scale          # stored (3, 4, n): xyz, corner, plate
            o = origin[:, p] * scale                # stored (3, n)
            ch = channel[:, p] if channel.ndim == 2 else channel
        except IndexError:
            raise MotionError(f"FORCE_PLATFORM parameters describe fewer than USED={n} plates",
                              source=path, where=f"FORCE_PLATFORM plate {p + 1}") from None
        idx = tuple(int(k) - 1 for k in ch)
        bad = [k + 1 for k in idx if not 0 <= k < len(labels)]
        if bad:
            raise MotionError(f"plate {p + 1} uses analog channel(s) {bad} that the file does "
                              f"not have ({len(labels)} channels)", source=path,
                              where="FORCE_PLATFORM:CHANNEL")
        m = cal[..., p] if cal.ndim == 3 and cal.shape[-1] > p else None
        out.append(ForcePlatform(p + 1, int(types[p]) if p < types.size else 0, c, o,
                                 tuple(labels[k] for k in idx), idx, m))
    return tuple(out)
