"""Marker trajectories, their gaps and gap filling."""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np
from scipy.interpolate import CubicSpline

from ...errors import MotionError
from .common import frozen_array, missing_message, window_mask


@dataclass(frozen=True)
class MarkerGaps:
    """Missing samples of one marker.  The longest gap runs from frame
    ``longest_start`` to ``longest_end`` inclusive, at times ``longest_span_s``."""
    name: str
    missing_frames: int
    longest_gap_frames: int
    longest_start: int | None = None
    longest_end: int | None = None
    longest_span_s: tuple[float, float] | None = None


#: A body's markers span between these in one frame (the median over the
#: frames): an arm's three markers 0.34–0.57 m, a walking body 1.5–1.8 m (the
#: shared .trc files).  Millimetres read as metres span ~1700 m, millimetres
#: read as centimetres 17 m, metres read as millimetres 1.7 mm.
MARKER_SPAN_M = (0.02, 10.0)
#: Markers it takes to say a span is too small (two may sit 2 cm apart) or
#: too large.
MARKERS_FOR_SMALL, MARKERS_FOR_LARGE = 3, 2


def check_marker_units(positions: np.ndarray, unit_text: str, scale: float, source, where: str,
                       key: str) -> None:
    """One line when the declared unit cannot be the data's: the markers'
    median extent in a frame (``positions`` in metres, frames × markers × 3)
    lies outside :data:`MARKER_SPAN_M`.  ``key`` names the declaration
    ("Units on line 3", "POINT:UNITS") for the fix."""
    if positions.ndim != 3:
        return
    seen = np.isfinite(positions).all(axis=2).sum(axis=1)
    if not np.any(seen >= MARKERS_FOR_LARGE):
        return
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)          # markers missing in a frame
        P = positions[seen >= MARKERS_FOR_LARGE]
        extent = np.nanmax(np.nanmax(P, axis=1) - np.nanmin(P, axis=1), axis=1)
    span = float(np.median(extent))
    lo, hi = MARKER_SPAN_M
    if span <= hi and (span >= lo or np.median(seen) < MARKERS_FOR_SMALL):
        return
    raw = span / scale                                            # in the file's own numbers
    fits = [u for u, k in (("mm", 1e-3), ("cm", 1e-2), ("m", 1.0)) if 0.2 <= raw * k <= 5.0]
    hint = f"; the values look like {fits[0]}" if fits else ""
    size = "larger than any body" if span > hi else "smaller than any body"
    raise MotionError(f"with units {unit_text!r} the markers span {span:.4g} m in a frame (the "
                      f"median), {size}{hint}: set {key} to the data's unit",
                      source=source, where=where)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


def describe_gaps(time: np.ndarray, names, positions: np.ndarray) -> str | None:
    """One line on the missing samples (NaN) of marker trajectories, with the
    times of the longest gap; None when nothing is missing."""
    missing = np.isnan(positions).any(axis=2)
    if not missing.any():
        return None
    longest = (0, None, None)
    for j, name in enumerate(names):
        for a, b in _runs(missing[:, j]):
            if b - a + 1 > longest[0]:
                longest = (b - a + 1, name, (a, b))
    n, name, (a, b) = longest
    with_gaps = int(missing.any(axis=0).sum())
    return (f"{int(missing.sum())} marker samples are missing (NaN) in {with_gaps} of "
            f"{len(names)} markers; the longest gap is {name} at {time[a]:.6g}–{time[b]:.6g} s "
            f"({n} frames)")


@dataclass(frozen=True, eq=False)
class MarkerTable:
    """Marker trajectories: ``positions[frame, marker, xyz]`` in metres, NaN = gap.

    ``rate_hz`` is the rate the file declares; ``time`` the file's own time
    stamps (which need not be exact multiples of 1/rate).  ``file_units`` is
    the length unit the file used before conversion.
    """
    time: np.ndarray
    names: tuple[str, ...]
    positions: np.ndarray
    rate_hz: float
    source: str | None = None
    file_units: str = "m"
    metadata: Mapping[str, str] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    def __post_init__(self):
        time = frozen_array(self.time).reshape(-1)
        pos = frozen_array(self.positions)
        if pos.shape != (time.size, len(self.names), 3):
            raise ValueError(f"positions shape {pos.shape} does not match "
                             f"({time.size}, {len(self.names)}, 3)")
        if len(set(self.names)) != len(self.names):
            raise ValueError("marker names must be unique")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "metadata", dict(self.metadata))
        object.__setattr__(self, "rate_hz", float(self.rate_hz))

    def __len__(self) -> int:
        return self.time.size

    @property
    def n_frames(self) -> int:
        return self.time.size

    @property
    def duration_s(self) -> float:
        return float(self.time[-1] - self.time[0]) if self.time.size else 0.0

    @cached_property
    def _idx(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    def marker(self, name: str) -> np.ndarray:
        """(n, 3) trajectory of one marker, metres."""
        try:
            return self.positions[:, self._idx[name], :]
        except KeyError:
            raise MotionError(missing_message("marker", [name], self.names),
                              source=self.source) from None

    def select(self, names: Sequence[str]) -> "MarkerTable":
        missing = [n for n in names if n not in self._idx]
        if missing:
            raise MotionError(missing_message("marker", missing, self.names), source=self.source)
        return replace(self, names=tuple(names),
                       positions=self.positions[:, [self._idx[n] for n in names], :])

    def window(self, t0: float, t1: float) -> "MarkerTable":
        mask = window_mask(self.time, t0, t1, self.source, "frame")
        return replace(self, time=self.time[mask], positions=self.positions[mask])

    def gaps(self) -> dict[str, MarkerGaps]:
        """Per marker (file order): missing frames and the longest gap.

        A frame counts as missing when any of x, y, z is NaN.
        """
        out: dict[str, MarkerGaps] = {}
        missing = np.isnan(self.positions).any(axis=2)
        for j, name in enumerate(self.names):
            runs = _runs(missing[:, j])
            if not runs:
                out[name] = MarkerGaps(name, 0, 0)
                continue
            a, b = max(runs, key=lambda r: r[1] - r[0])
            out[name] = MarkerGaps(name, int(missing[:, j].sum()), b - a + 1, a, b,
                                   (float(self.time[a]), float(self.time[b])))
        return out

    def filled(self, max_gap_s: float = 0.1) -> "MarkerTable":
        """Fill interior gaps by cubic interpolation through the valid samples.

        A gap is filled when the interval it bridges (from the last valid
        sample before it to the first valid one after it) is at most
        ``max_gap_s``.  Longer gaps and gaps at either end of the trial stay
        NaN and are listed in ``warnings`` of the returned table.
        """
        pos = np.array(self.positions)
        notes = list(self.warnings)
        missing = np.isnan(pos).any(axis=2)
        for j, name in enumerate(self.names):
            runs = _runs(missing[:, j])
            if not runs:
                continue
            valid = ~missing[:, j]
            if valid.sum() < 2:
                notes.append(f"marker {name}: fewer than 2 valid samples; not filled")
                continue
            spline = CubicSpline(self.time[valid], pos[valid, j, :], axis=0)
            for a, b in runs:
                if a == 0 or b == pos.shape[0] - 1:
                    notes.append(f"marker {name}: gap at the {'start' if a == 0 else 'end'} "
                                 f"({b - a + 1} frames, {self.time[a]:.6g}-{self.time[b]:.6g} s) "
                                 "left NaN (no extrapolation)")
                    continue
                span = float(self.time[b + 1] - self.time[a - 1])
                if span > max_gap_s + 1e-12:
                    notes.append(f"marker {name}: gap of {b - a + 1} frames "
                                 f"({self.time[a]:.6g}-{self.time[b]:.6g} s, "
                                 f"bridging {span:.4g} s) "
                                 f"is longer than max_gap_s={max_gap_s:g}; left NaN")
                    continue
                pos[a:b + 1, j, :] = spline(self.time[a:b + 1])
        return replace(self, positions=pos, warnings=tuple(notes))
