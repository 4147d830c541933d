"""Foot contact phases and footprints of a motion.

A contact point is *on the ground* at a frame when it is low and still:
height above the ground plane below ``height_m`` (default 2 cm above the
lowest height that point reaches in the clip, which absorbs a model whose
sole sits slightly off y = 0) and speed below ``speed_m_s`` (default
0.15 m/s).  Runs shorter than ``min_duration_s`` (default 50 ms) are dropped
and gaps shorter than that between two runs are bridged, so marker noise does
not chatter.  The footprint of a phase is where the point is at the middle
frame of the phase, exactly (not projected onto the plane), which keeps the
footprints of one rigid foot mutually consistent: pinning them is always
feasible.

Phases can also be given explicitly (scenario files, built-in motions); the
conversion treats both alike.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.types import Model
from ..physics.skeleton import Skeleton


@dataclass(frozen=True)
class ContactDetection:
    """Thresholds of contact detection.  ``belt_velocity`` (x, z in m/s) is
    the ground's own horizontal velocity — a treadmill belt — against which
    "still" is measured; ``None`` estimates it: when the points that are low
    move, in the median, faster than ``speed_m_s``, that median velocity is
    taken as the belt's."""
    height_m: float = 0.02
    speed_m_s: float = 0.15
    min_duration_s: float = 0.05
    ground_height_m: float = 0.0
    belt_velocity: tuple[float, float] | None = None


@dataclass(frozen=True)
class ContactPhase:
    """Contact point ``point`` is on the ground for normalised time
    ``start ≤ s ≤ end`` (0 … 1 over the clip) at ``footprint`` (ground
    coordinates, metres).  What the conversion, the built-in motions and
    scenario files use."""
    point: str
    start: float
    end: float
    footprint: tuple[float, float, float]


@dataclass(frozen=True)
class DetectedPhase:
    """A phase found in a clip, in the clip's own times (seconds)."""
    point: str
    t_start: float
    t_end: float
    footprint: tuple[float, float, float]

    def normalised(self, t0: float, duration: float) -> ContactPhase | None:
        """The phase over normalised time of the clip [t0, t0 + duration];
        None when it lies outside."""
        a = max(0.0, (self.t_start - t0) / duration)
        b = min(1.0, (self.t_end - t0) / duration)
        return ContactPhase(self.point, a, b, self.footprint) if b > a else None


def contact_point_tracks(model: Model, times: np.ndarray, q: np.ndarray) -> tuple[tuple[str, ...], np.ndarray]:
    """Ground positions of every contact point at every frame: (n, nc, 3)."""
    sk = Skeleton(model)
    poses = sk.body_poses(sk.q)
    names = tuple(c.name for c in model.contact_points)
    if not names:
        return names, np.zeros((len(times), 0, 3))
    pos = ca.vertcat(*[sk.point_position(poses, c.body, c.location) for c in model.contact_points])
    fn = ca.Function("cp", [sk.q], [pos]).map(len(times))
    out = np.asarray(fn(np.asarray(q, float).T)).T.reshape(len(times), len(names), 3)
    return names, out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    runs, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        if not m and start is not None:
            runs.append((start, i - 1))
            start = None
    if start is not None:
        runs.append((start, len(mask) - 1))
    return runs


def detect_contact_phases(model: Model, times, q, settings: ContactDetection | None = None,
                          notes: list[str] | None = None) -> list[DetectedPhase]:
    """Contact phases of each contact point, from coordinates ``q`` (n, nq)
    in the model's independent-coordinate order; what was assumed (a
    treadmill belt) is appended to ``notes``."""
    st = settings or ContactDetection()
    t = np.asarray(times, float)
    names, pos = contact_point_tracks(model, t, q)
    if len(t) < 2:
        return []
    vel = np.gradient(pos, t, axis=0)
    belt = st.belt_velocity
    if belt is None:
        h = pos[:, :, 1] - st.ground_height_m
        low = h < np.maximum(0.0, h.min(axis=0)) + st.height_m
        if low.any():
            median = np.median(vel[..., [0, 2]][low], axis=0)
            if np.linalg.norm(median) > st.speed_m_s:
                belt = (float(median[0]), float(median[1]))
                if notes is not None:
                    notes.append(f"the feet move at ({belt[0]:.3g}, {belt[1]:.3g}) m/s (x, z) while "
                                 "low: a treadmill? contact speed measured against that belt velocity")
    if belt is not None:
        vel = vel - np.array([belt[0], 0.0, belt[1]])
    speed = np.linalg.norm(vel, axis=2)
    out: list[DetectedPhase] = []
    dt = float(np.median(np.diff(t)))
    min_frames = max(1, int(round(st.min_duration_s / dt)))
    for k, name in enumerate(names):
        h = pos[:, k, 1] - st.ground_height_m
        floor = max(0.0, float(np.min(h)))
        on = (h < floor + st.height_m) & (speed[:, k] < st.speed_m_s)
        runs = _runs(on)
        merged: list[list[int]] = []
        for a, b in runs:
            if merged and a - merged[-1][1] - 1 < min_frames:
                merged[-1][1] = b
            else:
                merged.append([a, b])
        for a, b in merged:
            if b - a + 1 < min_frames:
                continue
            mid = (a + b) // 2
            fp = pos[mid, k]
            out.append(DetectedPhase(name, float(t[a]), float(t[b]), tuple(float(v) for v in fp)))
    return out
