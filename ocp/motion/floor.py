"""A capture put on the ground plane: its floor moved onto the plane, a
treadmill's belt taken out.

:func:`ocp.motion.contacts.fit_ground` measures where the capture's feet
meet the ground on a body; :func:`on_ground` then moves the root's vertical
translation so that floor lies on the plane (the rig's ankle height differs
from the model's sole by a constant; the lab floor may not be at y = 0) —
by one shift, or, where the stances do not share one floor (their heights
span more than the detection height: CMU's captures rise and fall by
3.6–5.7 cm over a clip), by a smooth shift through each stance's height
(:func:`floor_profile`) — and
on a treadmill takes the belt's displacement off the root's horizontal
translations: the motion seen from the belt, on which the stance foot is at
rest.  Newton's laws hold alike in a frame moving at constant velocity, so
the dynamics of the motion are unchanged; :func:`to_lab` turns a motion back
into the capture's frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MotionError
from ..model.rotations import xyz_matrix
from ..model.types import GROUND, Model
from .contacts import ContactDetection, GroundFit, fit_ground


def floor_profile(fit: GroundFit, tolerance_m: float) -> tuple[tuple[float, float], ...] | None:
    """(time, vertical shift) at each stance that puts it on the plane, when
    the capture's stances do not share one floor: their heights span more
    than ``tolerance_m`` — the detection height, beyond which a stance on
    the high part of the floor would not be detected (a tilted or drifting
    floor, a rig whose height drifts).  None when one shift serves."""
    if fit.floor_m is None or len(fit.stances) < 2:
        return None
    heights = [h for _, h in fit.stances]
    if max(heights) - min(heights) <= tolerance_m:
        return None
    return tuple((t, fit.ground_height_m - h) for t, h in fit.stances)


def shift_at(profile, times) -> np.ndarray:
    """The profile's vertical shift at ``times``: monotone cubic (PCHIP)
    between the stances — no overshoot — and held before the first and
    after the last.  The ends are padded with their own values, so PCHIP's
    slope there is 0 and the velocity stays continuous into the held parts."""
    tk, sk = np.asarray(profile, float).T
    t = np.clip(np.asarray(times, float), tk[0], tk[-1])
    if len(tk) == 1:
        return np.full(len(t), sk[0])
    pad = max(tk[-1] - tk[0], 1.0)
    from scipy.interpolate import PchipInterpolator  # start-up: only for a floor that is not level
    return PchipInterpolator(np.r_[tk[0] - pad, tk, tk[-1] + pad], np.r_[sk[0], sk, sk[-1]])(t)


@dataclass(frozen=True)
class GroundedMotion:
    """``q`` on the ground plane; ``fit`` the capture's ground as measured
    before the move, ``shift_m`` how far the motion was raised (negative:
    lowered), or, where its floor is not level, ``profile`` the shift at
    each stance (:func:`floor_profile`; ``shift_m`` is then 0); ``belt`` the
    treadmill velocity (x, z) taken out, or None."""
    q: np.ndarray
    fit: GroundFit
    shift_m: float
    belt: tuple[float, float] | None
    profile: tuple[tuple[float, float], ...] | None = None

    @property
    def floor_m(self) -> float | None:
        """The floor of the moved motion (the plane's height once moved)."""
        if self.fit.floor_m is None:
            return None
        return self.fit.ground_height_m if self.profile else self.fit.floor_m + self.shift_m

    def notes(self) -> list[str]:
        f = self.fit
        out = []
        if f.floor_m is None:
            out.append(f"airborne: no ground contact (ground plane y = {f.ground_height_m:g} m)")
            return out
        text = (f"ground plane y = {f.ground_height_m:g} m (contact.ground_height_m); the capture's "
                f"floor on this body at y = {f.floor_m:.3f} m (feet at rest)")
        if self.profile:
            shifts = [sh for _, sh in self.profile]
            text += (f", but not level: its {len(shifts)} stances stand at y = "
                     f"{f.ground_height_m - max(shifts):.3f} … {f.ground_height_m - min(shifts):.3f} m; "
                     f"the motion was moved vertically by {100 * min(shifts):+.1f} … "
                     f"{100 * max(shifts):+.1f} cm, a monotone cubic between the stances, so that "
                     "each stance is on the plane")
        elif self.shift_m:
            text += f": the motion was {'raised' if self.shift_m > 0 else 'lowered'} by " \
                    f"{abs(self.shift_m) * 100:.1f} cm onto the plane"
        out.append(text)
        if self.belt is not None:
            out.append(f"treadmill: the feet in stance move at ({self.belt[0]:.3g}, {self.belt[1]:.3g}) "
                       "m/s (x, z); converted as seen from the belt (the belt's displacement taken "
                       "off the root's horizontal translations; motion.mot is as seen from the belt)")
        return out


def root_translations(model: Model) -> list[tuple[int, np.ndarray]]:
    """(index among the independent coordinates, unit ground direction) of
    each translational coordinate of the joint(s) to ground."""
    names = model.independent_coordinates
    out = []
    for j in model.joints:
        if j.parent.body != GROUND:
            continue
        R = xyz_matrix(j.parent.orientation)     # translations are along axes of frame F
        for ax in j.axes:
            if ax.kind == "translation" and len(ax.coordinates) == 1 and ax.coordinates[0] in names:
                # not "== translational": OpenSim 3 files call these "coupled"
                if model.coordinate(ax.coordinates[0]).motion_type != "rotational":
                    a = R @ np.asarray(ax.axis, float)
                    out.append((names.index(ax.coordinates[0]), a / np.linalg.norm(a)))
    return out


def _displace(model: Model, q: np.ndarray, d: np.ndarray, source) -> np.ndarray:
    """q with the root moved by ground vectors d (n, 3), through the root's
    translational coordinates (least squares over their directions)."""
    axes = root_translations(model)
    if not axes:
        raise MotionError("the model's root has no translational coordinates: the motion cannot "
                          "be moved onto the ground plane", source=source)
    A = np.array([a for _, a in axes]).T                    # (3, k)
    coef = np.linalg.lstsq(A, d.T, rcond=None)[0]            # (k, n)
    out = np.array(q, float, copy=True)
    for (i, _), c in zip(axes, coef):
        out[:, i] += c
    return out


def displaced(model: Model, q: np.ndarray, d: np.ndarray, source=None) -> np.ndarray:
    """q (n, nq) with the root moved by the ground vectors d (n, 3)."""
    return _displace(model, q, d, source if source is not None else model.name)


def on_ground(model: Model, times, q, settings: ContactDetection | None = None, *,
              move_floor: bool = True, source=None) -> GroundedMotion:
    """The capture ``q`` (n, nq) put on the ground plane (module doc);
    ``move_floor`` False leaves the heights as captured (detection is then
    relative to the capture's floor)."""
    st = settings or ContactDetection()
    t = np.asarray(times, float)
    fit = fit_ground(model, t, q, st, source=source)
    d = np.zeros((len(t), 3))
    # an airborne motion's lowest points are no stances (nothing is on a floor)
    profile = floor_profile(fit, st.height_m) if move_floor and not st.airborne else None
    shift = -fit.offset_m if move_floor and fit.floor_m is not None and profile is None else 0.0
    d[:, 1] = shift_at(profile, t) if profile else shift
    if fit.belt is not None:
        d[:, 0] = -fit.belt[0] * (t - t[0])
        d[:, 2] = -fit.belt[1] * (t - t[0])
    moved = _displace(model, q, d, source) if d.any() else np.array(q, float)
    return GroundedMotion(moved, fit, shift, fit.belt, profile)


def to_lab(model: Model, times, q, belt: tuple[float, float] | None, t0: float) -> np.ndarray:
    """A motion seen from the belt (``on_ground``) back in the capture's
    frame: the belt's displacement since ``t0`` put back on the root."""
    if belt is None:
        return np.asarray(q, float)
    t = np.asarray(times, float)
    d = np.zeros((len(t), 3))
    d[:, 0] = belt[0] * (t - t0)
    d[:, 2] = belt[1] * (t - t0)
    return _displace(model, q, d, model.name)
