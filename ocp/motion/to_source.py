"""A converted motion written back onto the source skeleton (the way back
of :mod:`ocp.motion.retarget`, for animators).

:func:`apply_to_source` writes a converted motion onto the original
skeleton: a BVH's, or an ASF's with its AMC motion.  For every source joint
the mapping ties to a model body (``segments``) it keeps, frame by frame,
the joint's orientation relative to that body in the original retargeting,
and applies it to the body's converted orientation; the root-most driven
joint takes the pelvis's displacement the same way.  A joint with fewer than
three rotation dof (ASF knees, ankles, toes) takes the nearest rotation it
can make (:func:`joint_angles`).  Joints not driven keep their original
local rotations (arms, hands, neck and head for gait2392).  An unchanged
motion therefore writes back the original channels (to round-off); a motion
of another duration is matched by normalised time.

:func:`splice` puts the written window back into the whole source clip:
the frames before and after it are the source's own.
"""
from __future__ import annotations

import math
import os

import numpy as np

from ..errors import MotionError
from ..model.types import Model
from .bvh import read_bvh
from .coordinates import independent_table, rotational_coordinates
from .ik.evaluation import ModelPoses
from .mapping import MotionMapping, load_mapping
from .retarget import (Retargeting, default_target_points, source_point_names, source_points,
                       up_rotation)
from .tables.coordinates import CoordinateTable
from .tables.skeleton_motion import (AXIS_INDEX, POSITION_CHANNELS, SkeletonMotion, axis_rotation,
                                     euler_matrix)


def euler_angles(order: str, R: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
    """Angles (radians, shape (..., 3)) with ``euler_matrix(order, a) == R``
    for a body-fixed sequence of three different axes.  Of the two solutions
    (and their 2π shifts) the one closest to ``near`` is returned."""
    i, j, k = (AXIS_INDEX[c] for c in order)
    if len({i, j, k}) != 3:
        raise ValueError(f"rotation order {order!r} must name three different axes")
    sign = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    R = np.asarray(R, float)
    b = np.arcsin(np.clip(sign * R[..., i, k], -1.0, 1.0))
    a = np.arctan2(-sign * R[..., j, k], R[..., k, k])
    c = np.arctan2(-sign * R[..., i, j], R[..., i, i])
    first = np.stack([a, b, c], axis=-1)
    second = np.stack([a + math.pi, math.pi - b, c + math.pi], axis=-1)
    if near is None:
        return _wrap(first)
    near = np.asarray(near, float)
    s1 = _closest(first, near)
    s2 = _closest(second, near)
    pick = (np.abs(s1 - near).sum(axis=-1) <= np.abs(s2 - near).sum(axis=-1))[..., None]
    return np.where(pick, s1, s2)


def _one_axis(axis: str, L: np.ndarray) -> np.ndarray:
    """The angle about ``axis`` whose rotation is closest to L (..., 3, 3):
    it maximises trace(R(a)ᵀ L), i.e. minimises the angle between them."""
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    return np.arctan2(L[..., j, i] - L[..., i, j], L[..., i, i] + L[..., j, j])


def joint_angles(order: str, R: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Angles (radians, (..., len(order))) of a body-fixed sequence of one,
    two or three axes whose rotation is ``R`` — or, with fewer than three
    axes (ASF knees and ankles), closest to it (the nearest rotation the
    joint can make; alternating exact one-axis solutions, which converge for
    the small out-of-axis parts of a retargeted motion).  Each angle is the
    2π shift closest to ``near``."""
    if len(order) == 3:
        return euler_angles(order, R, near)
    R = np.asarray(R, float)
    near = np.asarray(near, float)
    if len(order) == 1:
        return _closest(_one_axis(order, R)[..., None], near)
    a, b = near[..., 0].copy(), near[..., 1].copy()
    for _ in range(30):
        Rb = axis_rotation(order[1], b)
        a = _one_axis(order[0], R @ np.swapaxes(Rb, -1, -2))
        Ra = axis_rotation(order[0], a)
        b = _one_axis(order[1], np.swapaxes(Ra, -1, -2) @ R)
    return _closest(np.stack([a, b], axis=-1), near)


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _closest(a: np.ndarray, near: np.ndarray) -> np.ndarray:
    return near + _wrap(a - near)


def _orthonormal(R: np.ndarray) -> np.ndarray:
    u, _, vt = np.linalg.svd(R)
    return u @ vt


def _sample(values: np.ndarray, x: np.ndarray) -> np.ndarray:
    """values (n, ...) at fractional frame indices x (linear)."""
    n = values.shape[0]
    x = np.clip(x, 0, n - 1)
    lo = np.floor(x).astype(int)
    hi = np.minimum(lo + 1, n - 1)
    w = (x - lo).reshape((-1,) + (1,) * (values.ndim - 1))
    return (1 - w) * values[lo] + w * values[hi]


def apply_to_source(source_motion: SkeletonMotion | str | os.PathLike,
                    converted: CoordinateTable, mapping: Retargeting | MotionMapping | str, *,
                    model: Model | None = None,
                    reference: CoordinateTable | None = None) -> SkeletonMotion:
    """Write ``converted`` (model coordinates) onto the source BVH skeleton.

    ``mapping`` is the :class:`Retargeting` that produced the reference
    motion (it carries the sized model, the reference coordinates, the mapping
    and the up rotation); with a plain mapping, give ``model`` (sized) and
    ``reference`` (the unconverted retargeted coordinates) too.  Returns a
    :class:`SkeletonMotion` over the converted motion's duration, at the
    source's frame rate, ready for :func:`ocp.motion.bvh.write_bvh`.
    """
    if isinstance(source_motion, (str, os.PathLike)):
        source_motion = read_bvh(source_motion)
    if not isinstance(source_motion, SkeletonMotion) or \
            source_motion.skeleton.format not in ("bvh", "asf"):
        raise MotionError("writing back needs the source skeleton motion (BVH, or AMC with its ASF)",
                          source=getattr(source_motion, "source", None))
    if isinstance(mapping, Retargeting):
        model = mapping.model if model is None else model
        reference = mapping.coordinates if reference is None else reference
        resolved = mapping.mapping
        R_up = mapping.up_rotation
    else:
        if model is None or reference is None:
            raise MotionError("apply_to_source with a plain mapping needs model= (the sized "
                              "model) and reference= (the retargeted coordinates)")
        mp = load_mapping(mapping)
        resolved = mp.resolve(model, source_point_names(source_motion),
                              source=source_motion.source)
        positions = source_points(source_motion, resolved.source_names)
        R_up, _ = up_rotation(mp, model, positions,
                               default_target_points(model, resolved.ik_targets))
    if not resolved.segments:
        raise MotionError("the mapping ties no source joint to a model body (segments); "
                          "nothing can be written back", source=resolved.mapping.label)
    sk = source_motion.skeleton
    for name, _ in resolved.segments:
        j = sk.joint(name)
        if not j.rotation_order:
            raise MotionError(f"joint {name} has no rotation channels; a joint the mapping "
                              "drives (segments) needs at least one", source=source_motion.source)

    rot = rotational_coordinates(model)
    ref = reference.to_radians(rot)
    conv = converted.to_radians(rot)
    for table in (ref, conv):
        table.select(list(model.independent_coordinates)).check_finite()
    dt = source_motion.frame_time
    t_ref = ref.time
    # Output frames: the converted duration at the source's frame rate, the
    # first and last on the converted motion's first and last instants (a
    # stretch of at most half a frame over the window), so that a window
    # spliced into its clip ends on its own last pose, not a fraction of a
    # frame before it.
    n_out = int(round((conv.time[-1] - conv.time[0]) / dt)) + 1 if conv.n_frames > 1 else 1
    phase = np.linspace(0.0, 1.0, n_out) if n_out > 1 else np.zeros(1)
    t_out = conv.time[0] + phase * (conv.time[-1] - conv.time[0])
    t_ref_out = t_ref[0] + phase * (t_ref[-1] - t_ref[0])
    x_src = t_ref_out / dt                               # fractional source frame
    x_ref = np.interp(t_ref_out, t_ref, np.arange(t_ref.size))
    x_conv = np.interp(t_out, conv.time, np.arange(conv.n_frames))

    Q_ref = _sample(independent_table(model, ref), x_ref)
    Q_new = _sample(independent_table(model, conv), x_conv)
    poses = ModelPoses(model)
    P_ref, P_new = poses(Q_ref), poses(Q_new)
    Rt = R_up.T

    frames_src = _sample(np.asarray(source_motion.frames), x_src)
    R_world = _sample(np.asarray(source_motion.joint_rotations()), x_src)
    R_world = np.stack([_orthonormal(R) for R in R_world.reshape(-1, 3, 3)]).reshape(R_world.shape)
    p_world = _sample(np.asarray(source_motion.joint_positions()), x_src)

    driven = {name: body for name, body in resolved.segments}
    order = list(sk.names)
    top = min((sk.index(n) for n in driven), key=lambda i: _depth(sk, i))
    out = frames_src.copy()
    new_R = np.zeros_like(R_world)
    new_p = np.zeros_like(p_world)
    for i, j in enumerate(sk.joints):
        sl = sk.channel_slices[i]
        parent = sk.parent_indices[i]
        name = order[i]
        if name in driven:
            body = driven[name]
            B_ref = Rt @ P_ref[body][0]
            B_new = Rt @ P_new[body][0]
            offset = np.einsum("nji,njk->nik", B_ref, R_world[:, i])
            Rw = B_new @ offset
            pre = np.asarray(j.pre_rotation, float)
            if parent < 0:
                local = pre.T @ Rw
            else:
                local = pre.T @ np.einsum("nji,njk->nik", new_R[:, parent], Rw)
            chans = list(j.channels)
            rot_idx = [chans.index(c + "rotation") for c in j.rotation_order]
            near = np.radians(out[:, sl][:, rot_idx])
            angles = joint_angles(j.rotation_order, local, near)
            block = out[:, sl].copy()
            block[:, rot_idx] = np.degrees(angles)
            if i == top:
                o_ref = P_ref[body][1] @ R_up
                o_new = P_new[body][1] @ R_up
                d = np.einsum("nji,nj->ni", B_ref, p_world[:, i] - o_ref)
                p_new = o_new + np.einsum("nij,nj->ni", B_new, d)
                if parent < 0:
                    local_t = p_new
                else:
                    local_t = np.einsum("nji,nj->ni", new_R[:, parent], p_new - new_p[:, parent])
                for axis, c in enumerate(POSITION_CHANNELS):
                    if c in chans:
                        block[:, chans.index(c)] = local_t[:, axis]
            out[:, sl] = block
        # forward kinematics of the new frame values, for the children
        values = out[:, sl]
        local_t = np.broadcast_to(np.asarray(j.offset, float), (n_out, 3)).copy()
        angle = {ax: np.zeros(n_out) for ax in "XYZ"}
        for k, ch in enumerate(j.channels):
            if ch in POSITION_CHANNELS:
                local_t[:, "XYZ".index(ch[0])] = values[:, k]
            else:
                angle[ch[0]] = values[:, k]
        seq = np.radians(np.stack([angle[a] for a in j.rotation_order], axis=-1)) \
            if j.rotation_order else np.zeros((n_out, 0))
        local_R = np.asarray(j.pre_rotation, float) @ euler_matrix(j.rotation_order, seq)
        if parent < 0:
            new_R[:, i], new_p[:, i] = local_R, local_t
        else:
            new_R[:, i] = new_R[:, parent] @ local_R
            new_p[:, i] = new_p[:, parent] + np.einsum("nij,nj->ni", new_R[:, parent], local_t)
    notes = (f"written back by ocp from {resolved.mapping.label}; driven joints: "
             + ", ".join(driven),)
    return SkeletonMotion(sk, out, dt, source_motion.source, notes)


def _depth(sk, i: int) -> int:
    d = 0
    while sk.parent_indices[i] >= 0:
        i = sk.parent_indices[i]
        d += 1
    return d


def splice(source_motion: SkeletonMotion, window: SkeletonMotion, first: int, last: int, *,
           blend_frames: int = 0) -> SkeletonMotion:
    """The whole ``source_motion`` with its frames ``first..last`` (both
    included) replaced by ``window``'s frames (which may be more or fewer:
    a conversion that changed the duration lengthens or shortens the clip).
    The frames outside are the source's, unchanged.  ``blend_frames`` > 0
    cross-fades the window's first and last that many frames from the
    capture's (a smoothstep weight, channel by channel, angles the short way
    round), so the seams do not jump; the window's middle is the written
    motion."""
    n = source_motion.n_frames
    if not 0 <= first <= last < n:
        raise MotionError(f"frames {first}–{last} are not inside the clip's 0–{n - 1}",
                          source=source_motion.source)
    if window.skeleton is not source_motion.skeleton and \
            window.skeleton.channel_labels != source_motion.skeleton.channel_labels:
        raise MotionError("the window is not on the source's skeleton", source=window.source)
    frames = np.asarray(source_motion.frames)
    written = np.array(window.frames, float)
    m = written.shape[0]
    k = min(int(blend_frames), m // 2, last - first + 1)
    if k > 0:
        rot = np.array([c.endswith("rotation") for c in source_motion.skeleton.channel_labels])
        x = (np.arange(k) + 1.0) / (k + 1)
        w = (x * x * (3 - 2 * x))[:, None]           # 0 → 1, the capture's side first
        for rows, captured in ((np.arange(k), frames[first:first + k]),
                               (np.arange(m - 1, m - 1 - k, -1), frames[last - np.arange(k)])):
            d = written[rows] - captured
            d[:, rot] = (d[:, rot] + 180.0) % 360.0 - 180.0
            written[rows] = captured + w * d
    out = np.concatenate([frames[:first], written, frames[last + 1:]])
    notes = tuple(window.warnings) + (f"frames {first}–{last} of {n} replaced by {m} written "
                                      f"frames" + (f", {k} blended at each seam" if k else ""),)
    return SkeletonMotion(source_motion.skeleton, out, source_motion.frame_time,
                          source_motion.source, notes)
