"""Bring a coordinate table onto a model: names, units, window, NaNs.

The single place where a user's .mot/.sto meets a body model, so every
command reports mismatches the same way: missing and extra columns by name,
NaN frames by time, degrees converted for rotational coordinates only.
Columns of dependent (coupled) coordinates are dropped and recomputed from
their couplers — files get them wrong (see the Moco example's patella betas).
"""
from __future__ import annotations

import numpy as np

from ..errors import MotionError
from ..model.types import Model
from .tables.coordinates import CoordinateTable


def model_coordinates(table: CoordinateTable, model: Model, *, t0: float | None = None,
                      t1: float | None = None, allow_extra: bool = False,
                      fill_missing: bool = False) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(times, q (n, nq) in model.independent_coordinates order, notes).

    ``fill_missing`` holds coordinates the table lacks at their default
    values (noted) instead of refusing the table — how OpenSim users feed a
    motion of a model whose extra joints were welded."""
    src = table.source
    notes: list[str] = []
    labels = list(table.labels)
    indep = model.independent_coordinates
    dependent = set(model.dependent_coordinates)
    missing = [c for c in indep if c not in labels]
    extra = [c for c in labels if c not in indep and c not in dependent]
    filled = missing if fill_missing else []
    if filled:
        notes.append(f"held at their default values (not in the motion): {', '.join(filled)}")
        missing = []
    if missing or (extra and not allow_extra):
        parts = []
        if missing:
            parts.append(f"missing columns for model coordinates: {', '.join(missing)} ("
                         "'ocp convert' and 'ocp inverse' --fill-missing, or motion.fill_missing in a "
                         "scenario, hold them at their default values)")
        if extra and not allow_extra:
            parts.append(f"columns the model '{model.name}' lacks: {', '.join(extra)}")
        raise MotionError("; ".join(parts), source=src)
    if extra:
        notes.append(f"ignored columns the model lacks: {', '.join(extra)}")
    dropped = [c for c in labels if c in dependent]
    if dropped:
        notes.append(f"recomputed coupled coordinates from their constraints: {', '.join(dropped)}")
    if t0 is not None or t1 is not None:
        lo = table.time[0] if t0 is None else t0
        hi = table.time[-1] if t1 is None else t1
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise MotionError(f"time window {lo:g}–{hi:g} s is not finite", source=src)
        if hi <= lo:
            raise MotionError(f"time window {lo:g}–{hi:g} s is reversed or empty: t0 must be "
                              "before t1", source=src)
        if lo < table.time[0] - 1e-9 or hi > table.time[-1] + 1e-9:
            inside = hi > table.time[0] and lo < table.time[-1]
            raise MotionError(f"time window {lo:g}–{hi:g} s {'reaches past' if inside else 'is outside'} "
                              f"the motion ({table.time[0]:g}–{table.time[-1]:g} s); give a window (t0, t1) "
                              "within it", source=src)
        table = table.window(lo, hi)
    rotational = [c for c in indep if model.coordinate(c).motion_type == "rotational"]
    if not table.in_degrees:
        _check_radians(table, [c for c in rotational if c in labels])
    if table.in_degrees:
        table = table.to_radians(rotational)
    present = [c for c in indep if c not in filled]
    sub = table.select(present)
    sub.check_finite()
    if len(sub.time) < 4:
        raise MotionError(f"needs at least 4 frames, the window has {len(sub.time)}", source=src)
    q = np.empty((len(sub.time), len(indep)))
    for i, c in enumerate(indep):
        q[:, i] = model.coordinate(c).default_value if c in filled else sub.column(c)
    return np.asarray(sub.time, float), q, notes


_DERIVATIVE_WORDS = ("speed", "accel", "veloc", "qdot", "derivative")


def _check_radians(table: CoordinateTable, rotational: list[str]) -> None:
    """A rotational coordinate beyond one full turn in a file that says
    radians is in degrees: solving with it would be nonsense (and NaN).
    Speeds and accelerations (named so in their header) may exceed it."""
    if any(w in (table.name or "").lower() for w in _DERIVATIVE_WORDS):
        return
    for c in rotational:
        col = np.asarray(table.column(c), float)
        with np.errstate(invalid="ignore"):
            peak = np.nanmax(np.abs(col)) if np.isfinite(col).any() else 0.0
        if peak > 2 * np.pi:
            raise MotionError(f"rotational coordinate reaches {peak:.4g}, more than a full turn "
                              "(2π rad), although the file says radians (inDegrees=no); if it is "
                              "in degrees, set inDegrees=yes in its header",
                              source=table.source, where=f"column {c}")


def rotational_coordinates(model: Model) -> tuple[str, ...]:
    """Coordinates measured in radians (the ones a .mot in degrees converts).
    Coupled coordinates count as rotational when every joint axis they drive
    is a rotation."""
    out = []
    for c in model.coordinates:
        if c.motion_type == "rotational":
            out.append(c.name)
        elif c.motion_type == "coupled":
            kinds = {ax.kind for j in model.joints for ax in j.axes if c.name in ax.coordinates}
            if kinds == {"rotation"}:
                out.append(c.name)
    return tuple(out)


def independent_table(model: Model, table: CoordinateTable) -> np.ndarray:
    """The independent coordinates of ``table`` (radians), (n_frames, nq)."""
    t = table.to_radians(rotational_coordinates(model))
    return np.column_stack([t.column(n) for n in model.independent_coordinates])
