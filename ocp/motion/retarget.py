"""Captured motion onto the body model, and back.

:func:`retarget` takes markers (TRC, C3D) or a skeleton motion (BVH, ASF +
AMC) and a model and returns the model sized to the performer, the model's
coordinates over the clip and a report:

1. the mapping (chosen from the source type unless given) is checked against
   the data and the model;
2. the source's vertical axis is turned onto the model's (the mapping's
   ``up``, or detected: the source axis along which the targets' positions
   correlate best with their heights in the model's default pose);
3. sizing (paper, step 1): skeleton sources are measured on their own bone
   lengths; marker sources only with a static trial (``static=``), otherwise
   the model is taken as already sized (OpenSim's workflow: Scale once on a
   static trial, then IK);
4. inverse kinematics (:mod:`ocp.motion.ik`): a frame-by-frame pass; targets
   marked ``register`` in the mapping get their body-fixed locations
   re-estimated from it (the mean of their measured positions in the body
   frame) and the frames are solved again; then the whole clip is solved as
   one problem from there.

:func:`ocp.motion.to_source.apply_to_source` is the way back.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..errors import MotionError
from ..model import load_model
from ..model.scaling import ScaleMeasurement, factors_from_measurements, scale_model
from ..model.types import Model
from ..physics.muscle_scaling import scale_with_muscles
from .ik.evaluation import ModelPoses
from .ik.kinematics import InverseKinematics
from .ik.targets import IKSettings, IKTarget
from .mapping import MotionMapping, ResolvedMapping, choose_mapping, load_mapping
from .opensim_setup import IKSetup
from .read import read_motion
from .tables.c3d_record import C3DRecord
from .tables.common import TIME_TOLERANCE, window_mask
from .tables.coordinates import CoordinateTable
from .tables.markers import MarkerTable
from .tables.skeleton_motion import AXIS_INDEX, SkeletonMotion

REGISTRATION_ROUNDS = 1


@dataclass(frozen=True, eq=False)
class Retargeting:
    """What :func:`retarget` returns; unpacks as ``model, coordinates, report``."""
    model: Model
    coordinates: CoordinateTable
    report: dict
    mapping: ResolvedMapping
    up_rotation: np.ndarray        # p_model = up_rotation @ p_source
    source: str | None = None

    def __iter__(self):
        return iter((self.model, self.coordinates, self.report))


# --------------------------------------------------------------------------- sources
def _load_source(source, skeleton):
    if isinstance(source, C3DRecord):
        return source.markers
    if isinstance(source, (MarkerTable, SkeletonMotion)):
        if skeleton is not None:
            raise MotionError("skeleton= is only for .amc files", source=source.source)
        return source
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        kw = {}
        if path.suffix.lower() == ".amc":
            kw["skeleton"] = skeleton
        elif skeleton is not None:
            raise MotionError("--skeleton is only for .amc files", source=path)
        motion = read_motion(path, **kw)
        if isinstance(motion, (MarkerTable, SkeletonMotion)):
            return motion
        raise MotionError("is not captured motion: give markers (.trc, .c3d) or a skeleton "
                          "motion (.bvh, .amc)", source=path)
    raise MotionError(f"cannot retarget a {type(source).__name__}; give markers or a skeleton "
                      "motion")


def _kind(motion) -> str:
    if isinstance(motion, MarkerTable):
        return "markers"
    return "asf" if motion.skeleton.format == "asf" else "bvh"


def _times(motion) -> np.ndarray:
    return np.asarray(motion.time, float)


def window(motion, t0, t1):
    """``motion`` cut to ``t0``–``t1`` (None: its own ends); one line when the
    window reaches past the clip."""
    if t0 is None and t1 is None:
        return motion
    time = _times(motion)
    lo = time[0] if t0 is None else float(t0)
    hi = time[-1] if t1 is None else float(t1)
    # A window partly past the clip was silently cut to it: say so, as convert does.
    step = float(np.median(np.diff(time))) if len(time) > 1 else 0.0
    if hi > lo and (lo < time[0] - 0.5 * step or hi > time[-1] + 0.5 * step) \
            and hi > time[0] and lo < time[-1]:
        raise MotionError(f"time window {lo:g}–{hi:g} s reaches past the clip ({time[0]:g}–"
                          f"{time[-1]:.6g} s); give a window (t0, t1) within it", source=motion.source)
    if isinstance(motion, MarkerTable):
        return motion.window(lo, hi)
    # Frame times are k · frame_time, and files print the frame time rounded
    # (BVH: 0.0333333 for 1/30 s), so frame 60 of a 30 Hz clip lies at
    # 1.999998 s: a window from 2.0 s must still start there.  A hundredth
    # of a frame covers that rounding up to frame 10 000.
    tolerance = max(TIME_TOLERANCE, 0.01 * motion.frame_time)
    mask = window_mask(time, lo, hi, motion.source, "frame", tolerance)
    first = int(np.argmax(mask))
    return _WindowedSkeleton(replace(motion, frames=motion.frames[mask]), first)


@dataclass(frozen=True, eq=False)
class _WindowedSkeleton:
    """A skeleton motion cut to a window, remembering where it started."""
    motion: SkeletonMotion
    first_frame: int

    @property
    def time(self) -> np.ndarray:
        return (self.first_frame + np.arange(self.motion.n_frames)) * self.motion.frame_time


def _lead_in(ik, whole, time: np.ndarray, resolved, R_up, keep, settings):
    """The pose the frame-by-frame IK reaches at a window's first frame
    when it follows the clip from its own first frame (None for the whole
    clip).  A window cut mid-motion otherwise starts from a guess, and a
    leg caught there in a mirrored branch (the Bandai kick from 1.0 s: knee
    +15° past its range, hip rotated 120°) is followed through the window."""
    full = _times(whole)
    before = full < time[0] - 1e-9
    if not before.any():
        return None
    lead = window(whole, float(full[0]), float(full[before][-1]))
    pos = source_points(lead, resolved.source_names) @ R_up.T
    if keep is not None:
        pos = pos[:, keep]
    if not np.isfinite(pos).any():
        return None            # nothing measured before the window: start there
    q = ik.solve_frames(_times(lead), pos, settings=settings, tolerance=1e-4, max_iterations=8).q
    return q[-1]


def _skeleton_motion(m) -> SkeletonMotion:
    return m.motion if isinstance(m, _WindowedSkeleton) else m


def source_point_names(motion) -> tuple[str, ...]:
    if isinstance(motion, MarkerTable):
        return motion.names
    motion = _skeleton_motion(motion)
    return motion.skeleton.names + motion.end_site_positions()[0]


def source_points(motion, names: Sequence[str]) -> np.ndarray:
    """Positions (n_frames, len(names), 3), metres, of markers or of joint
    centres / end sites (``<joint>.end``) of a skeleton motion."""
    if isinstance(motion, MarkerTable):
        return np.array(motion.select(list(names)).positions)
    motion = _skeleton_motion(motion)
    site_names, sites = motion.end_site_positions()
    index = {n: ("joint", i) for i, n in enumerate(motion.skeleton.names)}
    index.update({n: ("site", i) for i, n in enumerate(site_names)})
    joints = motion.joint_positions()
    cols = []
    for n in names:
        kind, i = index[n]
        cols.append(joints[:, i] if kind == "joint" else sites[:, i])
    return np.stack(cols, axis=1)


# --------------------------------------------------------------------------- up axis
def model_up(model: Model) -> np.ndarray:
    g = np.asarray(model.gravity, float)
    return -g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 1.0, 0.0])


def rotation_between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The smallest rotation R with R u = v (unit vectors)."""
    u = u / np.linalg.norm(u)
    v = v / np.linalg.norm(v)
    c = float(u @ v)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:
        perp = np.eye(3)[int(np.argmin(np.abs(u)))]
        axis = np.cross(u, perp)
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    k = np.cross(u, v)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def detect_up(positions: np.ndarray, heights: np.ndarray) -> np.ndarray:
    """The signed source axis (unit vector) along which the targets'
    positions follow their model heights best (mean correlation over up to
    20 frames spread over the clip)."""
    n = positions.shape[0]
    frames = np.unique(np.linspace(0, n - 1, min(n, 20)).round().astype(int))
    best, best_score = np.array([0.0, 1.0, 0.0]), -np.inf
    for axis in range(3):
        scores = []
        for k in frames:
            x = positions[k, :, axis]
            ok = np.isfinite(x) & np.isfinite(heights)
            if ok.sum() < 3 or np.std(x[ok]) == 0 or np.std(heights[ok]) == 0:
                continue
            scores.append(np.corrcoef(x[ok], heights[ok])[0, 1])
        if not scores:
            continue
        s = float(np.mean(scores))
        for sign in (1.0, -1.0):
            if sign * s > best_score:
                best_score = sign * s
                best = sign * np.eye(3)[axis]
    return best


def up_rotation(mapping: MotionMapping, model: Model, positions: np.ndarray,
                 default_points: np.ndarray) -> tuple[np.ndarray, str]:
    up_m = model_up(model)
    if mapping.up is not None:
        sign = -1.0 if mapping.up[0] == "-" else 1.0
        u = sign * np.eye(3)[AXIS_INDEX[mapping.up[1]]]
        label = mapping.up
    else:
        u = detect_up(positions, default_points @ up_m)
        k = int(np.argmax(np.abs(u)))
        label = ("+" if u[k] > 0 else "-") + "XYZ"[k] + " (detected)"
    return rotation_between(u, up_m), label


# --------------------------------------------------------------------------- sizing
def _scaled_point(spec_body_point: bool, point, factors, body):
    if not spec_body_point or body not in factors:
        return point
    return tuple(float(a * b) for a, b in zip(point, factors[body]))


def _targets_on(model: Model, resolved: ResolvedMapping, factors: Mapping) -> list[IKTarget]:
    """The mapping's targets resolved on ``model`` (a sized model: joint,
    marker and contact points come from it; explicit body points are scaled
    by their body's factors)."""
    again = resolved.mapping.resolve(model, resolved.source_names)
    out = []
    for t in again.targets:
        is_body_point = t.spec.model.body is not None
        out.append(replace(t.target, point=_scaled_point(is_body_point, t.target.point,
                                                          factors, t.target.body)))
    return out


def _measure(resolved: ResolvedMapping, measured_points: np.ndarray,
             model_points: np.ndarray):
    out = []
    for m in resolved.measurements:
        meas, mod = [], []
        for a, b in m.pairs:
            d = np.linalg.norm(measured_points[:, a] - measured_points[:, b], axis=1)
            d = d[np.isfinite(d)]
            meas.append(float(np.median(d)) if d.size else math.nan)
            mod.append(float(np.linalg.norm(model_points[a] - model_points[b])))
        out.append(ScaleMeasurement(m.name, m.bodies, tuple(meas), tuple(mod), m.axes))
    return out


def _static_trial(static) -> MarkerTable:
    if isinstance(static, C3DRecord):
        return static.markers
    if isinstance(static, MarkerTable):
        return static
    table = read_motion(static)
    if not isinstance(table, MarkerTable):
        raise MotionError("a static trial must hold markers (.trc or .c3d)", source=static)
    return table


def default_target_points(model: Model, targets: Sequence[IKTarget]) -> np.ndarray:
    """Ground positions (m, 3) of targets with the model at its default pose."""
    poses = ModelPoses(model)
    q = np.array([model.coordinate(c).default_value for c in model.independent_coordinates])
    P = poses(q[None, :])
    return np.array([P[t.body][0][0] @ np.asarray(t.point, float) + P[t.body][1][0]
                     for t in targets])


# --------------------------------------------------------------------------- registration
def _register(ik: InverseKinematics, Q: np.ndarray, positions: np.ndarray,
              locals_: np.ndarray, which: Sequence[int]) -> np.ndarray:
    poses = ik.body_poses(Q)
    out = locals_.reshape(-1, 3).copy()
    for i in which:
        body = ik.targets[i].body
        R, p = poses[body]
        x = positions[:, i]
        ok = np.isfinite(x).all(axis=1)
        if ok.sum() == 0:
            continue
        local = np.einsum("nji,nj->ni", R[ok], x[ok] - p[ok])
        out[i] = local.mean(axis=0)
    return out.reshape(-1)


def _with_setup_weights(targets: Sequence[IKTarget], setup: IKSetup):
    """The targets with the setup's marker weights (markers it does not list
    keep the mapping's), without those it does not apply or weighs 0; and
    the indices kept."""
    keep, out = [], []
    for i, t in enumerate(targets):
        if t.name in setup.dropped_markers:
            continue
        weight = setup.marker_weights.get(t.name, t.weight)
        if weight > 0:
            keep.append(i)
            out.append(replace(t, weight=weight))
    if not out:
        raise MotionError("the IK setup leaves no marker to track", source=setup.source)
    return out, keep


# --------------------------------------------------------------------------- retarget
def retarget(source, model: Model | str | os.PathLike, *, mapping=None, skeleton=None,
             t0: float | None = None, t1: float | None = None, scale: bool = True,
             static: MarkerTable | str | os.PathLike | None = None,
             total_mass: float | None = None, prescribed: Mapping[str, float] | None = None,
             settings: IKSettings | None = None, setup: IKSetup | None = None) -> Retargeting:
    """Retarget ``source`` (markers or a skeleton motion, a path or an object)
    onto ``model`` (a Model, ``"default"`` or a model file).  See the module
    doc; ``prescribed`` holds coordinates at fixed values (radians/metres)
    besides the mapping's ``locked`` ones; ``total_mass`` (kg) sets the sized
    model's mass.  ``setup`` (an OpenSim IK setup) sets the marker weights,
    drops the markers it does not apply and adds its coordinate tasks.
    Returns a :class:`Retargeting` (``model, coordinates, report =
    retarget(...)``)."""
    if not isinstance(model, Model):
        model = load_model(model)
    whole = _load_source(source, skeleton)
    motion = window(whole, t0, t1)
    base = _skeleton_motion(motion)
    label = base.source
    kind = _kind(base)
    names = source_point_names(motion)
    if mapping is None:
        mp = choose_mapping(kind, names, model=model, source=label)
    else:
        mp = load_mapping(mapping)
    want = "markers" if kind == "markers" else "skeleton"
    if mp.kind != want:
        raise MotionError(f"mapping is for {mp.kind} data but the source holds "
                          f"{'markers' if want == 'markers' else 'a skeleton'}", source=mp.label)
    resolved = mp.resolve(model, names, source=label)
    positions = source_points(motion, resolved.source_names)
    time = _times(motion)
    if not np.isfinite(positions).any():
        raise MotionError("no mapped point is measured in any frame", source=label)

    default_points = default_target_points(model, resolved.ik_targets)
    R_up, up_label = up_rotation(mp, model, positions, default_points)
    positions = positions @ R_up.T

    factors: dict = {}
    scaling_note = "not requested"
    measurements = []
    if kind != "markers" and static is not None:
        # A skeleton motion is sized by its own bones; a static trial would be ignored.
        raise MotionError("a static trial sizes the model for marker data (.trc, .c3d); a skeleton "
                          "motion is sized by its own bone lengths: leave the static trial out",
                          source=getattr(static, "source", static))
    if scale:
        if kind == "markers" and static is None:
            scaling_note = ("none: marker data are used with the model as sized (give a static "
                            "trial to scale)")
        else:
            if kind == "markers":
                static = _static_trial(static)
                # The static trial may hold markers the clip lacks (epicondyles).
                measured_map = mp.resolve(model, static.names, source=static.source)
                measured = np.array(static.select(list(measured_map.source_names)).positions)
                measured = measured @ R_up.T
                model_points = default_target_points(model, measured_map.ik_targets)
                scaling_note = f"static trial {static.source}"
            else:
                measured_map, measured, model_points = resolved, positions, default_points
                scaling_note = "source bone lengths"
            measurements = _measure(measured_map, measured, model_points)
            factors = factors_from_measurements(measurements)
    if factors:
        model = scale_with_muscles(model, factors, total_mass=total_mass)
    elif total_mass is not None:
        model = scale_model(model, {}, total_mass=total_mass)

    targets = _targets_on(model, resolved, factors)
    keep_columns = None
    kept = list(resolved.targets)
    tasks = None
    if setup is not None:
        targets, keep = _with_setup_weights(targets, setup)
        positions = positions[:, keep]
        keep_columns = keep
        kept = [kept[i] for i in keep]
        tasks = setup.coordinate_targets(model)
    locked = dict(resolved.locked)
    locked.update(prescribed or {})
    ik = InverseKinematics(model, targets, prescribed=locked, coordinate_tasks=tasks)
    registered = [i for i, t in enumerate(kept) if t.register]
    locals_ = ik.default_locals
    start = _lead_in(ik, whole, time, resolved, R_up, keep_columns, settings)
    warm = ik.solve_frames(time, positions, settings=settings, tolerance=1e-4, max_iterations=8,
                           initial=start)
    for _ in range(REGISTRATION_ROUNDS if registered else 0):
        # Registration from the frame-by-frame solution: the whole-clip solve
        # below then starts from it with the registered locations.
        locals_ = _register(ik, warm.q, positions, locals_, registered)
        warm = ik.solve_frames(time, positions, settings=settings, locals_=locals_,
                               tolerance=1e-4, max_iterations=8, initial=warm.q[0])
    result = ik.solve(time, positions, settings=settings, locals_=locals_, warm_start=warm.q)
    iterations = result.report.iterations
    seconds = result.report.seconds + warm.report.seconds

    rep = result.report
    report = {
        "source": label,
        "mapping": mp.label,
        "frames": rep.frames,
        "time": [float(time[0]), float(time[-1])],
        # the clip the window was cut from (export splices back into it)
        "clip": ({"frames": whole.n_frames, "frame_time": whole.frame_time}
                 if isinstance(whole, SkeletonMotion) else None),
        "marker_rms_m": rep.rms_m,
        "marker_max_m": rep.max_m,
        "worst_frame_rms_m": rep.worst_frame_rms_m,
        "good": rep.good,
        "per_target": {k: {"rms_m": v.rms_m, "max_m": v.max_m, "frames": v.frames}
                       for k, v in rep.per_target.items()},
        "scale_factors": {b: [float(x) for x in f] for b, f in factors.items()},
        "scaling": scaling_note,
        "measurements": {m.name: m.factor for m in measurements},
        "total_mass_kg": model.total_mass,
        "up": up_label,
        "registered": {kept[i].source: [float(v) for v in locals_[3 * i:3 * i + 3]]
                       for i in registered},
        "skipped_targets": list(resolved.skipped),
        "locked": {k: float(v) for k, v in locked.items()},
        "iterations": iterations,
        "seconds": seconds,
        "converged": rep.converged,
    }
    if setup is not None:
        report["setup"] = {"file": str(setup.source), "coordinate_tasks": {
            k: {"value": v, "weight": w} for k, (v, w) in tasks.items()},
            "dropped_markers": sorted({t.target.name for t in resolved.targets}
                                      - {t.target.name for t in kept}),
            "notes": list(setup.notes)}
    table = replace(result.coordinates, source=label, name=f"ocp motion import {mp.name}")
    return Retargeting(model, table, report, resolved, R_up, label)
