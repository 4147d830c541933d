"""Which part of a capture a motion is: its window travels with it.

``ocp motion import --t0 --t1`` records in the motion's header the window it
imported (:data:`WINDOW_KEY`: first and last frame time, in the capture's
own time) and the clip it was cut from (:data:`CLIP_KEY`: the source's frame
count and frame time).  ``ocp convert`` carries the record into its
``motion.mot``, narrowed to the span it converted, and adds how it moved the
capture onto the ground plane (:data:`SHIFT_KEY`, :data:`BELT_KEY`, or for a
floor that is not level :data:`PROFILE_KEY`; :func:`ocp.motion.floor.on_ground`).  The converted motion's own times start
at the window's start but its duration may differ (a conversion with a free
duration); ``ocp motion export`` therefore takes the source window from the
record, not from the motion's time span, and puts the motion back where the
capture was before it went onto the plane (:func:`off_ground`).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import MotionError
from ..model.types import Model
from .floor import displaced, shift_at

WINDOW_KEY = "ocp_capture_window"
CLIP_KEY = "ocp_capture_clip"
SHIFT_KEY = "ocp_capture_shift_m"
BELT_KEY = "ocp_capture_belt"
PROFILE_KEY = "ocp_capture_floor_profile"


def _text(x: float) -> str:
    return repr(float(x))


@dataclass(frozen=True)
class CaptureWindow:
    """The capture's window [t0, t1] (s, the capture's times), the clip's
    frame count and frame time (None when the source has no frames: a
    coordinate file), and the floor shift and belt a conversion applied."""
    t0: float
    t1: float
    frames: int | None = None
    frame_time: float | None = None
    shift_m: float = 0.0
    belt: tuple[float, float] | None = None
    #: (capture time, vertical shift) knots of a floor that was not level
    #: (:func:`ocp.motion.floor.floor_profile`), instead of ``shift_m``
    floor_profile: tuple[tuple[float, float], ...] | None = None

    def header(self) -> dict[str, str]:
        out = {WINDOW_KEY: f"{_text(self.t0)} {_text(self.t1)}"}
        if self.frames is not None and self.frame_time is not None:
            out[CLIP_KEY] = f"{self.frames} {_text(self.frame_time)}"
        if self.shift_m:
            out[SHIFT_KEY] = _text(self.shift_m)
        if self.belt is not None:
            out[BELT_KEY] = f"{_text(self.belt[0])} {_text(self.belt[1])}"
        if self.floor_profile:
            out[PROFILE_KEY] = " ".join(f"{_text(t)} {_text(s)}" for t, s in self.floor_profile)
        return out

    def cut_from_clip(self) -> bool:
        """Is the window shorter than the clip it was cut from (by more than
        half a frame at either end)?  Unknown clips count as not."""
        if self.frames is None or not self.frame_time:
            return False
        end = (self.frames - 1) * self.frame_time
        half = 0.5 * self.frame_time
        return self.t0 > half or self.t1 < end - half

    def narrowed(self, t0: float, t1: float, *, shift_m: float = 0.0,
                 belt: tuple[float, float] | None = None,
                 floor_profile=None) -> "CaptureWindow":
        """The record of the part [t0, t1] of this window, moved as said on
        top of the moves it records already: a converted motion converted
        again (the baseline protocol's second pass, which detects nothing
        and moves nothing) keeps the first conversion's floor shift, belt and
        profile, so that export still finds the capture.  Two profiles add
        at the union of their knots."""
        shift = self.shift_m + float(shift_m)
        belts = [b for b in (self.belt, belt) if b is not None]
        total_belt = tuple(float(sum(b[k] for b in belts)) for k in range(2)) if belts else None
        profiles = [p for p in (self.floor_profile, floor_profile) if p]
        profile = None
        if profiles:
            knots = sorted({float(t) for p in profiles for t, _ in p})
            values = shift + sum(shift_at(p, knots) for p in profiles)
            profile, shift = tuple(zip(knots, map(float, values))), 0.0
        return CaptureWindow(float(t0), float(t1), self.frames, self.frame_time, shift, total_belt, profile)


def _numbers(metadata: Mapping[str, str], key: str, n: int, source) -> list[float] | None:
    raw = metadata.get(key)
    if raw is None:
        return None
    words = str(raw).split()
    try:
        values = [float(w) for w in words]
    except ValueError:
        values = []
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise MotionError(f"expected {n} number{'s' if n > 1 else ''}, got {raw!r}", source=source,
                          where=key)
    return values


def recorded_window(metadata: Mapping[str, str], source=None) -> CaptureWindow | None:
    """The record in a motion's header, or None when it has none."""
    window = _numbers(metadata, WINDOW_KEY, 2, source)
    if window is None:
        return None
    t0, t1 = window
    if not t1 >= t0:
        raise MotionError(f"the window ends ({t1:g} s) before it starts ({t0:g} s)", source=source,
                          where=WINDOW_KEY)
    clip = _numbers(metadata, CLIP_KEY, 2, source)
    frames = frame_time = None
    if clip is not None:
        if not (clip[0] >= 1 and clip[0] == int(clip[0]) and clip[1] > 0):
            raise MotionError(f"expected a frame count and a positive frame time, got "
                              f"{metadata[CLIP_KEY]!r}", source=source, where=CLIP_KEY)
        frames, frame_time = int(clip[0]), clip[1]
    shift = _numbers(metadata, SHIFT_KEY, 1, source)
    belt = _numbers(metadata, BELT_KEY, 2, source)
    return CaptureWindow(t0, t1, frames, frame_time, shift[0] if shift else 0.0,
                         tuple(belt) if belt else None, _profile(metadata, source))


def _profile(metadata: Mapping[str, str], source) -> tuple[tuple[float, float], ...] | None:
    raw = metadata.get(PROFILE_KEY)
    if raw is None:
        return None
    try:
        values = [float(w) for w in str(raw).split()]
    except ValueError:
        values = []
    times = values[::2]
    if (len(values) < 2 or len(values) % 2 or not all(math.isfinite(v) for v in values)
            or any(b <= a for a, b in zip(times, times[1:]))):
        raise MotionError(f"expected pairs of time and shift (m), times increasing, got {raw!r}",
                          source=source, where=PROFILE_KEY)
    return tuple(zip(times, values[1::2]))


def off_ground(model: Model, times, q: np.ndarray, record: CaptureWindow) -> np.ndarray:
    """q (n, nq) of a converted motion back where the capture was: the
    floor shift taken off and the treadmill's belt put back (the inverse of
    :func:`ocp.motion.floor.on_ground`)."""
    t = np.asarray(times, float)
    d = np.zeros((len(t), 3))
    d[:, 1] = -record.shift_m
    if record.floor_profile:
        # the converted motion's duration may differ: its times map onto the window's
        span = t[-1] - t[0] if len(t) > 1 else 0.0
        tc = record.t0 + (t - t[0]) * ((record.t1 - record.t0) / span if span > 0 else 0.0)
        d[:, 1] = -(record.shift_m + shift_at(record.floor_profile, tc))
    if record.belt is not None:
        d[:, 0] = record.belt[0] * (t - record.t0)
        d[:, 2] = record.belt[1] * (t - record.t0)
    if not d.any():
        return np.asarray(q, float)
    return displaced(model, q, d)
