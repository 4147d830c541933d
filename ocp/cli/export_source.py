"""``ocp motion export`` onto the source skeleton: .bvh on a BVH, .amc on an
ASF/AMC (the rest of the action is in :mod:`ocp.cli.motion_cmd`, which imports
this module only when it writes one: start-up).

The source window is the one the motion records
(:mod:`ocp.motion.capture_window`: what ``ocp motion import`` imported and
``ocp convert`` converted), not the motion's own time span; --t0/--t1 name
another.  The import is redone on that window (same model, mapping and
sizing) to find how each source joint sits on its model body, and that is
carried onto the motion (:func:`ocp.motion.to_source.apply_to_source`), after
the converted motion is put back where the capture was (the floor shift and
belt a conversion applied, :func:`~ocp.motion.capture_window.off_ground`).
``--whole-clip`` writes the whole source clip with only the window replaced
(:func:`~ocp.motion.to_source.splice`): every frame outside it is the
source's, and the summary states how far the written window's first and
last frames are from the capture's (``seam_deg``, ``seam_m``).  Nothing is
blended unless ``--blend S`` asks for it: the window's first and last S
seconds then cross-fade from the capture's frames to the written ones.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import OcpError
from ..motion.asf_amc import format_amc
from ..motion.bvh import format_bvh
from ..motion.capture_window import off_ground, recorded_window
from ..motion.read import read_motion
from ..motion.retarget import retarget
from ..motion.tables.skeleton_motion import SkeletonMotion
from ..motion.to_source import apply_to_source, splice

#: output suffix → (the source suffix it needs, its name)
SOURCE_KIND = {".bvh": (".bvh", "BVH"), ".amc": (".amc", "AMC")}


def check_source_args(args, out: Path, fmt: str) -> Path:
    """The source of a write-back, its arguments checked before anything is
    read (one-line errors)."""
    want, name = SOURCE_KIND[fmt]
    if not args.source:
        raise OcpError(f"writing {fmt} needs --source, the {name} the motion was imported from"
                       + (" (and --skeleton, its ASF)" if fmt == ".amc" else ""), source=out)
    src = Path(args.source)
    kind = src.suffix.lower()
    if kind == ".asf":
        raise OcpError("is the skeleton; give the .amc motion as --source and the .asf as "
                       "--skeleton", source=src)
    if kind in SOURCE_KIND and kind != want:
        other = SOURCE_KIND[kind][1]
        raise OcpError(f"is {'an' if other == 'AMC' else 'a'} {other} motion: it is written back "
                       f"as {kind} (-o OUT{kind})", source=src)
    if kind != want:
        raise OcpError(f"is not {'an' if name == 'AMC' else 'a'} {name}; writing {fmt} needs the "
                       f"{name} the motion was imported from", source=src)
    if fmt == ".amc" and not args.skeleton:
        raise OcpError("an .amc source needs --skeleton, its ASF file", source=src)
    if fmt == ".bvh" and args.skeleton:
        raise OcpError("--skeleton is only for .amc sources", source=args.skeleton)
    if args.blend and not args.whole_clip:
        raise OcpError("--blend cross-fades the seams of --whole-clip; give both", source=out)
    if not (args.blend >= 0 and math.isfinite(args.blend)):
        raise OcpError(f"--blend must be a duration ≥ 0 s, got {args.blend:g}", source=out)
    return src


def _clip_span(motion: SkeletonMotion) -> float:
    return (motion.n_frames - 1) * motion.frame_time


def _window(args, table, record, source: SkeletonMotion, src: Path) -> tuple[float, float]:
    if record is not None:
        t0, t1 = record.t0, record.t1
    else:
        t0, t1 = float(table.time[0]), float(table.time[-1])
    t0 = t0 if args.t0 is None else args.t0
    t1 = t1 if args.t1 is None else args.t1
    half, end = 0.5 * source.frame_time, _clip_span(source)
    if not t1 >= t0:
        raise OcpError(f"the window ends ({t1:g} s) before it starts ({t0:g} s)", source=src)
    if t0 < -half or t1 > end + half:
        raise OcpError(f"the window {t0:g}–{t1:g} s lies outside the clip (0–{end:g} s); give "
                       "the source the motion was imported from, or --t0/--t1 inside it",
                       source=src)
    return t0, t1


def _check_clip(record, source: SkeletonMotion, src: Path, motion_path: Path) -> None:
    """The source must be the clip the record was cut from: on another clip
    the joints the conversion does not drive (arms, head) would come from
    it, and --whole-clip would splice into it."""
    if record is None or record.frames is None:
        return
    same_rate = math.isclose(record.frame_time, source.frame_time, rel_tol=1e-6)
    if record.frames != source.n_frames or not same_rate:
        raise OcpError(f"has {source.n_frames} frames at {1 / source.frame_time:.6g} Hz, but "
                       f"{motion_path.name} was cut from a clip of {record.frames} frames at "
                       f"{1 / record.frame_time:.6g} Hz; give the source it was imported from",
                       source=src)


def _seams(source: SkeletonMotion, back: SkeletonMotion, first: int, last: int,
           joints) -> tuple[list, list]:
    """Per seam (the window's first and last written frame): the largest
    angle (deg) between a driven joint's written and captured orientation,
    and the root-most driven joint's distance (m)."""
    sk = source.skeleton
    idx = [sk.index(j) for j in joints]
    R_src, p_src = source.joint_rotations(), source.joint_positions()
    R_new, p_new = back.joint_rotations(), back.joint_positions()
    deg, metres = [], []
    for k_src, k_new in ((first, 0), (last, back.n_frames - 1)):
        d = np.einsum("jik,jil->jkl", R_src[k_src, idx], R_new[k_new, idx])
        cos = np.clip((np.trace(d, axis1=1, axis2=2) - 1) / 2, -1, 1)
        deg.append(float(np.degrees(np.arccos(cos)).max()))
        metres.append(float(np.linalg.norm(p_src[k_src, idx[0]] - p_new[k_new, idx[0]])))
    return deg, metres


def _on_capture(table, model, record):
    """The motion with the floor shift and belt of its conversion undone."""
    if record is None or (not record.shift_m and record.belt is None and not record.floor_profile):
        return table
    names = list(model.independent_coordinates)
    cols = [table.labels.index(c) for c in names]
    data = np.array(table.data, float)
    q = data[:, cols]
    data[:, cols] = off_ground(model, table.time, q, record)
    return replace(table, data=data)


def write_back(args, table, model, motion_path: Path, src: Path, fmt: str) -> tuple[str, int, dict]:
    """(the output text, its frames, the summary's entries)."""
    missing = [c for c in model.independent_coordinates if c not in table.labels]
    if missing:
        raise OcpError(f"missing columns for model coordinates: {', '.join(missing)}",
                       source=motion_path)
    table.select(list(model.independent_coordinates)).check_finite()
    record = recorded_window(table.metadata, motion_path)
    source = read_motion(src, **({"skeleton": args.skeleton} if fmt == ".amc" else {}))
    if not isinstance(source, SkeletonMotion):
        raise OcpError("is not a skeleton motion", source=src)
    t0, t1 = _window(args, table, record, source, src)
    if args.whole_clip or (args.t0 is None and args.t1 is None):
        # --t0/--t1 choose the source's window themselves: any clip then
        _check_clip(record, source, src, motion_path)
    result = retarget(source, model, mapping=args.mapping, t0=t0, t1=t1, scale=not args.no_scale)
    back = apply_to_source(source, _on_capture(table, model, record), result)
    driven = [name for name, _ in result.mapping.segments]
    w0, w1 = result.report["time"]
    first = int(round(w0 / source.frame_time))
    last = int(round(w1 / source.frame_time))
    summary = {"source": str(src), "mapping": result.report["mapping"],
               "source_window": [w0, w1], "window_frames": [first, last],
               "window_from": ("--t0/--t1" if args.t0 is not None or args.t1 is not None
                               else "the motion's record" if record is not None
                               else "the motion's time span"),
               "reference_rms_m": result.report["marker_rms_m"], "frame_time": back.frame_time,
               "driven_joints": driven, "whole_clip": bool(args.whole_clip)}
    seam_deg, seam_m = _seams(source, back, first, last, driven)
    summary.update(seam_deg=seam_deg, seam_m=seam_m)
    if args.whole_clip:
        blend = int(round(args.blend / source.frame_time))
        summary["blend_frames"] = blend
        back = splice(source, back, first, last, blend_frames=blend)
    text = format_amc(back) if fmt == ".amc" else format_bvh(back)
    return text, back.n_frames, summary
