"""Foot contact phases and footprints of a motion, relative to the ground plane.

The ground is a plane y = ``ground_height_m`` (+Y up).  A captured motion
retargeted onto a body rarely has its feet exactly on that plane: the rig's
ankle sits higher or lower than the model's sole (the Bandai rig's feet land
5 cm above a sized gait2392's), or the lab's floor is not at y = 0.  So the
**capture's floor on this body** is measured first (:func:`fit_ground`): the
median, over the frames, of the lowest contact point at rest (speed below
``speed_m_s``), among those within ``FLOOR_BAND_M`` of the lowest — a foot is still only when it is on the ground, but for an instant at the
top of a kick.  When no contact point is ever still, or the floor lies more
than ``floor_tolerance_m`` from the plane, the motion does not touch the
ground (a floating body): a one-line error, unless ``airborne`` says the
motion has no ground contact at all.

On a treadmill the feet in stance move with the belt: the belt velocity is
the median horizontal velocity of the lowest contact point of each frame
when that is faster than ``speed_m_s``, and "still" is measured against it.

A contact point is *on the ground* at a frame when it is low and still:
height above the floor below ``height_m`` (2 cm) and speed below
``speed_m_s`` (0.15 m/s), and not higher than ``height_m`` above the lowest
contact point of its own limb (the points under one child of the root body:
a foot) — a foot standing on its edge or its toe has its other points in
the air, however near the floor they are (the Bandai kick's support foot
rolls onto its lateral edge, 2.9 cm into the floor with its medial side
1.6 cm above it: both "on the ground", the foot had to be rolled flat,
43° of subtalar angle) — unless that leaves the frame with no support:
then the floor alone decides.  Runs shorter than ``min_duration_s`` (50 ms) are
dropped and gaps shorter than that between two runs are bridged, so marker
noise does not chatter.  A frame where no point is at rest but some are
near the floor is not a flight: a support foot pivoting on its ball in a kick
(the Bandai kick's forefoot turns at 0.2–0.9 m/s for 0.4 s, 1–3 cm from the
floor), or markers sliding on soft tissue; there the points lower than
``height_m`` and slower than ``PIVOT_SPEED_FACTOR`` × ``speed_m_s`` are on
the ground.  The footprint of a phase is where the point is at
the middle frame of the phase, on the floor (its height set to the floor's).
A phase whose point travels farther than ``slide_m`` (3 cm) along the
ground from that footprint *slides*: a pivoting or skating foot.  The
conversion then holds only its height on the ground, not where on the
ground it is (its forces stay inside the friction cone); held at one
footprint, the Bandai kick's pivoting support foot cost 27° of pelvis
rotation (docs/real_captures.md, item 5).

Phases can also be given explicitly (scenario files, built-in motions); the
conversion treats both alike.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import MotionError
from ..model.types import GROUND, Model
from ..physics.skeleton import Skeleton

#: still samples more than this above the lowest still sample do not measure
#: the floor (a foot at rest for an instant in the air)
FLOOR_BAND_M = 0.10
#: stances whose middles are closer than this count as one for the floor
STANCE_SPACING_S = 0.2
#: at a frame where no contact point is at rest, the points near the floor
#: slower than this × ``speed_m_s`` are on the ground (module doc)
PIVOT_SPEED_FACTOR = 4.0


@dataclass(frozen=True)
class ContactDetection:
    """Thresholds of contact detection and the ground.

    ``belt_velocity`` (x, z in m/s) is the ground's own horizontal velocity
    — a treadmill belt — against which "still" is measured; ``None``
    estimates it (module doc).  ``floor_tolerance_m``: how far the capture's
    floor may lie from the plane before the motion counts as not touching
    the ground.  ``airborne``: the motion has no ground contact (no phases;
    no error when nothing touches).  ``slide_m``: a phase whose point travels
    farther than this from its footprint slides (module doc)."""
    height_m: float = 0.02
    speed_m_s: float = 0.15
    min_duration_s: float = 0.05
    ground_height_m: float = 0.0
    belt_velocity: tuple[float, float] | None = None
    floor_tolerance_m: float = 0.10
    airborne: bool = False
    slide_m: float = 0.03


@dataclass(frozen=True)
class GroundFit:
    """Where a capture meets the ground: the capture's ``floor_m`` on this
    body (None when airborne and nothing is still), the ``belt`` velocity
    (x, z) or None, and the plane's height."""
    ground_height_m: float
    floor_m: float | None
    belt: tuple[float, float] | None
    still_fraction: float
    #: (mid time, height) of each stance — a run of frames whose lowest
    #: point at rest is on one limb — for a floor that is not level
    stances: tuple[tuple[float, float], ...] = ()

    @property
    def offset_m(self) -> float:
        """How far the capture's floor lies above the plane."""
        return 0.0 if self.floor_m is None else self.floor_m - self.ground_height_m


@dataclass(frozen=True)
class ContactPhase:
    """Contact point ``point`` is on the ground for normalised time
    ``start ≤ s ≤ end`` (0 … 1 over the clip) at ``footprint`` (ground
    coordinates, metres); with ``slides`` only its height is held (module
    doc).  What the conversion, the built-in motions and scenario files use."""
    point: str
    start: float
    end: float
    footprint: tuple[float, float, float]
    slides: bool = False


@dataclass(frozen=True)
class DetectedPhase:
    """A phase found in a clip, in the clip's own times (seconds)."""
    point: str
    t_start: float
    t_end: float
    footprint: tuple[float, float, float]
    slides: bool = False

    def normalised(self, t0: float, duration: float) -> ContactPhase | None:
        """The phase over normalised time of the clip [t0, t0 + duration];
        None when it lies outside."""
        a = max(0.0, (self.t_start - t0) / duration)
        b = min(1.0, (self.t_end - t0) / duration)
        return ContactPhase(self.point, a, b, self.footprint, self.slides) if b > a else None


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


def limbs(model: Model, names) -> np.ndarray:
    """Each contact point's limb (an index): the child of the root body
    its body hangs from (the root body itself for a point on the root)."""
    parent = {j.child.body: j.parent.body for j in model.joints}
    by = {c.name: c.body for c in model.contact_points}
    keys = []
    for n in names:
        body = by[n]
        while parent.get(body) not in (None, GROUND) and parent.get(parent[body]) not in (None, GROUND):
            body = parent[body]
        keys.append(body)
    order = list(dict.fromkeys(keys))
    return np.array([order.index(k) for k in keys], int)


def _on_ground(low: np.ndarray, speed: np.ndarray, speed_m_s: float) -> np.ndarray:
    """(frames, points): low and at rest; at a frame with no point at rest,
    low and slower than PIVOT_SPEED_FACTOR × ``speed_m_s`` — no flight."""
    on = low & (speed < speed_m_s)
    return on | (~on.any(axis=1, keepdims=True) & low & (speed < PIVOT_SPEED_FACTOR * speed_m_s))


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


def _stances(t, lowest, limb, band: float, min_duration_s: float) -> tuple[tuple[float, float], ...]:
    """(mid time, median height) of each stance: a run of frames whose
    lowest point at rest is within the floor band and on one limb, gaps
    shorter than ``min_duration_s`` bridged (a frame not at rest, the other
    foot lowest for an instant in double support), lasting at least
    ``min_duration_s``: where each stance meets the capture's floor."""
    ok = np.isfinite(lowest) & (lowest <= band)
    out = []
    for one in np.unique(limb[ok]):
        mask = ok & (limb == one)
        runs: list[tuple[int, int]] = []
        for a, b in _runs(mask):
            if runs and t[a] - t[runs[-1][1]] < min_duration_s:
                runs[-1] = (runs[-1][0], b)
            else:
                runs.append((a, b))
        for a, b in runs:
            if t[b] - t[a] >= min_duration_s - 1e-9:
                heights = lowest[a:b + 1][mask[a:b + 1]]
                out.append((float(0.5 * (t[a] + t[b])), float(np.median(heights))))
    out.sort()
    # Knots closer than STANCE_SPACING_S (two feet down together) merge: a
    # floor does not change that fast, and close knots of slightly different
    # heights would put a steep step into the shift.
    merged: list[list[float]] = []                  # [time sum, height sum, count]
    for tm, h in out:
        if merged and tm - merged[-1][0] / merged[-1][2] < STANCE_SPACING_S:
            merged[-1] = [merged[-1][0] + tm, merged[-1][1] + h, merged[-1][2] + 1]
        else:
            merged.append([tm, h, 1])
    return tuple((ts / n, hs / n) for ts, hs, n in merged)


def _velocities(pos: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.gradient(pos, t, axis=0) if len(t) > 1 else np.zeros_like(pos)


def estimate_belt(pos: np.ndarray, vel: np.ndarray, speed_m_s: float) -> tuple[float, float] | None:
    """The treadmill belt's (x, z) velocity, or None on fixed ground: the
    median horizontal velocity of each frame's lowest contact point, when
    that is faster than ``speed_m_s``."""
    if pos.shape[1] == 0 or pos.shape[0] < 3:
        return None
    lowest = np.argmin(pos[:, :, 1], axis=1)
    v = vel[np.arange(len(lowest)), lowest][:, [0, 2]]
    median = np.median(v, axis=0)
    if np.linalg.norm(median) <= speed_m_s:
        return None
    return float(median[0]), float(median[1])


def fit_ground(model: Model, times, q, settings: ContactDetection | None = None, *,
               source=None, tracks=None) -> GroundFit:
    """The capture's floor on ``model`` and the belt (module doc).  Raises a
    one-line :class:`MotionError` when nothing ever touches the ground,
    unless ``settings.airborne``."""
    st = settings or ContactDetection()
    t = np.asarray(times, float)
    names, pos = tracks if tracks is not None else contact_point_tracks(model, t, q)
    if not names:
        if st.airborne:
            return GroundFit(st.ground_height_m, None, None, 0.0)
        raise MotionError("the model has no foot contact points, so the ground cannot act on it; "
                          "give a model with contact points, or set contact.airborne: true for a "
                          "motion without ground contact", source=source or model.name)
    vel = _velocities(pos, t)
    belt = st.belt_velocity if st.belt_velocity is not None else estimate_belt(pos, vel, st.speed_m_s)
    if belt is not None:
        vel = vel - np.array([belt[0], 0.0, belt[1]])
    still = np.linalg.norm(vel, axis=2) < st.speed_m_s
    h = pos[:, :, 1]
    lowest = float(np.min(h))
    where = f"lowest contact point {lowest - st.ground_height_m:+.3f} m from the ground plane y = " \
            f"{st.ground_height_m:g} m"
    if not still.any():
        if st.airborne:
            return GroundFit(st.ground_height_m, None, belt, 0.0)
        raise MotionError(f"no contact point is ever at rest ({where}): the motion never touches the "
                          "ground; for a motion without ground contact set contact.airborne: true "
                          "(ocp convert --airborne)", source=source)
    # Each frame's lowest point at rest: the other points of a planted foot
    # (a heel while the toe is down) stand higher and would raise the median.
    at_rest = np.where(still, h, np.inf)
    lowest_each = at_rest.min(axis=1)
    hs = lowest_each[np.isfinite(lowest_each)]
    band = hs.min() + FLOOR_BAND_M
    floor = float(np.median(hs[hs <= band]))
    limb = limbs(model, names)[np.argmin(at_rest, axis=1)]
    stances = _stances(t, lowest_each, limb, band, st.min_duration_s)
    fit = GroundFit(st.ground_height_m, floor, belt, float(still.mean()), stances)
    if abs(fit.offset_m) > st.floor_tolerance_m and not st.airborne:
        raise MotionError(f"the feet never come near the ground: contact points at rest stand "
                          f"{fit.offset_m:+.3f} m from the ground plane y = {st.ground_height_m:g} m "
                          f"(tolerance {st.floor_tolerance_m:g} m) — a floating body?  Set "
                          "contact.ground_height_m to the capture's floor, or for a motion without "
                          "ground contact contact.airborne: true (ocp convert --airborne)", source=source)
    return fit


def detect_contact_phases(model: Model, times, q, settings: ContactDetection | None = None,
                          notes: list[str] | None = None, *, fit: GroundFit | None = None,
                          source=None) -> list[DetectedPhase]:
    """Contact phases of each contact point, from coordinates ``q`` (n, nq)
    in the model's independent-coordinate order, relative to the capture's
    floor (``fit``, else :func:`fit_ground`); what was assumed (a treadmill
    belt, the floor) is appended to ``notes``.  Airborne: none."""
    st = settings or ContactDetection()
    t = np.asarray(times, float)
    tracks = contact_point_tracks(model, t, q)
    names, pos = tracks
    if len(t) < 2 or not names:
        return []
    if fit is None:
        fit = fit_ground(model, t, q, st, source=source, tracks=tracks)
    if st.airborne or fit.floor_m is None:
        return []
    vel = _velocities(pos, t)
    if fit.belt is not None:
        vel = vel - np.array([fit.belt[0], 0.0, fit.belt[1]])
        if notes is not None and st.belt_velocity is None:
            notes.append(f"the feet move at ({fit.belt[0]:.3g}, {fit.belt[1]:.3g}) m/s (x, z) while "
                         "low: a treadmill? contact speed measured against that belt velocity")
    speed = np.linalg.norm(vel, axis=2)
    out: list[DetectedPhase] = []
    dt = float(np.median(np.diff(t)))
    min_frames = max(1, int(round(st.min_duration_s / dt)))
    height = pos[:, :, 1]
    limb = limbs(model, names)
    lowest = np.empty_like(height)
    for g in np.unique(limb):
        lowest[:, limb == g] = height[:, limb == g].min(axis=1, keepdims=True)
    near_floor = height - fit.floor_m < st.height_m
    on_all = _on_ground(near_floor & (height - lowest < st.height_m), speed, st.speed_m_s)
    # Where that leaves no support, the foot's lowest point is the capture's
    # artefact (the Bandai pivot's toe tip 3.2 cm into the floor, sweeping at
    # 0.6–0.9 m/s, its first metatarsal still): the floor alone decides.
    bare = ~on_all.any(axis=1)
    on_all[bare] = _on_ground(near_floor, speed, st.speed_m_s)[bare]
    for k, name in enumerate(names):
        on = on_all[:, k]
        merged: list[list[int]] = []
        for a, b in _runs(on):
            if merged and a - merged[-1][1] - 1 < min_frames:
                merged[-1][1] = b
            else:
                merged.append([a, b])
        for a, b in merged:
            if b - a + 1 < min_frames:
                continue
            mid = (a + b) // 2
            fp = (float(pos[mid, k, 0]), fit.floor_m, float(pos[mid, k, 2]))
            travel = np.linalg.norm(pos[a:b + 1, k][:, [0, 2]] - pos[mid, k][[0, 2]], axis=1).max()
            out.append(DetectedPhase(name, float(t[a]), float(t[b]), fp, bool(travel > st.slide_m)))
    return out

