"""Acclaim ASF skeletons and AMC motions (the CMU motion-capture database).

Forward kinematics follow CMU's definition (the Acclaim spec as implemented
in CMU's mocap player).  For a bone b with parent p, in column-vector form:

* C_b is the rotation of the bone's ``axis`` line: angles about X, Y, Z with
  the order string giving the sequence about fixed axes, first letter first
  (``axis 0 0 20 XYZ`` → C = Rz(20)·Ry(0)·Rx(0));
* M_b is the AMC rotation built the same way from the ``dof`` list (``dof rx
  ry rz`` → M = Rz·Ry·Rx);
* the bone's world rotation is R_b = R_p · C_b · M_b · C_b⁻¹ (the "L = C⁻¹MC"
  rule), and the bone runs from its parent's tip to tip_b = tip_p + R_b ·
  direction_b · length_b.  The root is placed by TX TY TZ and turned by
  C_root · M_root · C_root⁻¹ (C_root from ``axis``/``orientation``).

The result is expressed as a
:class:`~ocp.motion.tables.skeleton_motion.SourceSkeleton` with one joint per
bone located at the bone's start; the joint frame is the bone's ``axis``
frame, so ``pre_rotation = C_p⁻¹·C_b``, ``offset = C_p⁻¹·
direction_p·length_p`` and leaf bones carry their tip as an end site.

Units: ASF lengths are inches divided by ``units: length`` (CMU files say
0.45), so metres = value × 0.0254 / length.  Angles are degrees unless
``units: angle rad``.  AMC has no frame rate; CMU captures at 120 Hz, the
default of :func:`read_amc`.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import MotionError
from ..io.atomic import atomic_write_text
from .bvh import resolve_length_unit
from .tables.common import read_lines
from .tables.skeleton_motion import SkeletonJoint, SkeletonMotion, SourceSkeleton, euler_matrix

_DOF_CHANNEL = {"rx": "Xrotation", "ry": "Yrotation", "rz": "Zrotation",
                "tx": "Xposition", "ty": "Yposition", "tz": "Zposition"}
CMU_FRAME_TIME = 1.0 / 120.0


@dataclass
class _Bone:
    name: str
    line: int
    direction: tuple[float, float, float] = (0.0, 0.0, 0.0)
    length: float = 0.0
    axis: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis_order: str = "XYZ"
    dof: list[str] = field(default_factory=list)
    limits: list[tuple[float, float]] = field(default_factory=list)


def _fixed_axes_rotation(order: str, angles_xyz, to_rad: float) -> np.ndarray:
    """Rotation about fixed axes in ``order`` (first letter applied first);
    ``angles_xyz`` are the angles about X, Y and Z."""
    by_axis = dict(zip("XYZ", angles_xyz))
    seq = order[::-1]
    return euler_matrix(seq, [by_axis[a] * to_rad for a in seq])


def _read(path: Path) -> list[str]:
    return read_lines(path, path.suffix.lower() or ".asf/.amc")


def _floats(words: list[str], n: int, path: Path, line: int, what: str) -> list[float]:
    if len(words) < n:
        raise MotionError(f"{what} needs {n} numbers", source=path, where=f"line {line}")
    try:
        values = [float(w) for w in words[:n]]
    except ValueError:
        raise MotionError(f"{what}: {' '.join(words[:n])!r} are not numbers", source=path,
                          where=f"line {line}") from None
    if not all(math.isfinite(v) for v in values):
        raise MotionError(f"{what}: {' '.join(words[:n])!r} are not finite numbers", source=path,
                          where=f"line {line}")
    return values


def _limit(text: str) -> float:
    low = text.lower()
    if low in ("inf", "+inf", "infinity"):
        return math.inf
    if low in ("-inf", "-infinity"):
        return -math.inf
    return float(text)


def read_asf(path: str | os.PathLike, *, length_unit: str | float = "auto") -> SourceSkeleton:
    """Read an ASF skeleton.  ``length_unit`` (metres per ASF length unit)
    defaults to CMU's rule 0.0254 / ``units: length``."""
    path = Path(path)
    lines = _read(path)
    section = None
    units: dict[str, str] = {}
    root = {"order": ["TX", "TY", "TZ", "RX", "RY", "RZ"], "axis": "XYZ",
            "position": [0.0, 0.0, 0.0], "orientation": [0.0, 0.0, 0.0]}
    bones: dict[str, _Bone] = {}
    bone: _Bone | None = None
    in_limits = False
    children: dict[str, list[str]] = {}
    parent_of: dict[str, str] = {}
    for k, raw in enumerate(lines, start=1):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        words = text.split()
        if text.startswith(":"):
            section = words[0][1:].lower()
            bone, in_limits = None, False
            if len(words) > 1 and section in ("version", "name"):
                units[section] = " ".join(words[1:])
            continue
        if section == "units":
            units[words[0].lower()] = words[1] if len(words) > 1 else ""
        elif section == "root":
            key = words[0].lower()
            if key == "order":
                root["order"] = [w.upper() for w in words[1:]]
            elif key == "axis":
                root["axis"] = words[1].upper() if len(words) > 1 else "XYZ"
            elif key in ("position", "orientation"):
                root[key] = _floats(words[1:], 3, path, k, f"root {key}")
            else:
                raise MotionError(f"unknown root entry {words[0]!r}", source=path,
                                  where=f"line {k}")
        elif section == "bonedata":
            key = words[0].lower()
            if key == "begin":
                bone, in_limits = _Bone("", k), False
            elif bone is None:
                raise MotionError(f"{words[0]!r} outside a begin/end bone block", source=path,
                                  where=f"line {k}")
            elif key == "end":
                if not bone.name:
                    raise MotionError("bone without a name", source=path, where=f"line {k}")
                if bone.name in bones or bone.name == "root":
                    raise MotionError(f"bone {bone.name} defined twice", source=path,
                                      where=f"line {k}")
                if len(bone.limits) not in (0, len(bone.dof)):
                    raise MotionError(f"bone {bone.name} has {len(bone.dof)} dof but "
                                      f"{len(bone.limits)} limits", source=path, where=f"line {k}")
                bones[bone.name] = bone
                bone = None
            elif key == "id":
                pass
            elif key == "name":
                bone.name = words[1]
            elif key == "direction":
                bone.direction = tuple(_floats(words[1:], 3, path, k, "direction"))
            elif key == "length":
                bone.length = _floats(words[1:], 1, path, k, "length")[0]
            elif key == "axis":
                bone.axis = tuple(_floats(words[1:], 3, path, k, "axis"))
                bone.axis_order = words[4].upper() if len(words) > 4 else "XYZ"
            elif key == "dof":
                for d in words[1:]:
                    if d.lower() not in _DOF_CHANNEL:
                        raise MotionError(f"dof {d!r} not supported; expected rx ry rz tx ty tz",
                                          source=path, where=f"line {k}")
                bone.dof = [d.lower() for d in words[1:]]
            elif key == "limits" or (in_limits and text.startswith("(")):
                in_limits = True
                body = text[len("limits"):] if key == "limits" else text
                for pair in body.replace(")", " ").split("("):
                    if pair.strip():
                        try:
                            lo, hi = pair.split()[:2]
                            bone.limits.append((_limit(lo), _limit(hi)))
                        except ValueError:
                            raise MotionError(f"limits {pair.strip()!r} are not numbers",
                                              source=path, where=f"line {k}") from None
                continue
            elif key in ("bodymass", "cofmass"):
                pass
            else:
                raise MotionError(f"unknown bone entry {words[0]!r}", source=path,
                                  where=f"line {k}")
            in_limits = False
        elif section == "hierarchy":
            if words[0].lower() in ("begin", "end"):
                continue
            for child in words[1:]:
                if child in parent_of:
                    raise MotionError(f"bone {child} has two parents", source=path,
                                      where=f"line {k}")
                parent_of[child] = words[0]
                children.setdefault(words[0], []).append(child)
    if not bones:
        raise MotionError("no :bonedata bones found", source=path)
    for child, parent in parent_of.items():
        for name in (child, parent):
            if name != "root" and name not in bones:
                raise MotionError(f"hierarchy names bone {name!r} that :bonedata lacks",
                                  source=path, where=":hierarchy")
    orphans = [b for b in bones if b not in parent_of]
    if orphans:
        raise MotionError(f"bones not in the :hierarchy: {', '.join(orphans)}", source=path,
                          where=":hierarchy")

    deg = units.get("angle", "deg").lower().startswith("deg")
    to_rad = math.pi / 180.0 if deg else 1.0
    to_deg = 1.0 if deg else 180.0 / math.pi
    if length_unit == "auto":
        try:
            per_unit = float(units.get("length", "1"))
        except ValueError:
            raise MotionError(f"units length {units.get('length')!r} is not a number",
                              source=path, where=":units") from None
        scale, unit_name = 0.0254 / per_unit, f"inch/{per_unit:g}"
    else:
        scale, unit_name = resolve_length_unit(length_unit, path)  # type: ignore[misc]

    c_root = _fixed_axes_rotation(root["axis"], root["orientation"], to_rad)
    frames_of = {"root": c_root}
    joints = []
    root_channels, root_rot = [], ""
    for entry in root["order"]:
        d = entry.lower()
        if d not in _DOF_CHANNEL:
            raise MotionError(f"root order entry {entry!r} not understood", source=path,
                              where=":root order")
        root_channels.append(_DOF_CHANNEL[d])
        if d[0] == "r":
            root_rot = d[1].upper() + root_rot
    joints.append(SkeletonJoint("root", None, tuple(scale * v for v in root["position"]),
                                tuple(root_channels), root_rot, _mat(c_root)))

    def add(parent: str) -> None:
        for name in children.get(parent, []):
            b = bones[name]
            c_b = _fixed_axes_rotation(b.axis_order, b.axis, to_rad)
            frames_of[name] = c_b
            c_p = frames_of[parent]
            if parent == "root":
                offset = np.zeros(3)
            else:
                pb = bones[parent]
                offset = c_p.T @ (np.asarray(pb.direction) * pb.length * scale)
            rot = "".join(d[1].upper() for d in b.dof if d[0] == "r")[::-1]
            tip = () if children.get(name) else (
                tuple((c_b.T @ (np.asarray(b.direction) * b.length * scale)).tolist()),)
            limits = tuple((lo * (to_deg if b.dof[i][0] == "r" else scale),
                            hi * (to_deg if b.dof[i][0] == "r" else scale))
                           for i, (lo, hi) in enumerate(b.limits))
            joints.append(SkeletonJoint(name, parent, tuple(offset.tolist()),
                                        tuple(_DOF_CHANNEL[d] for d in b.dof), rot,
                                        _mat(c_p.T @ c_b), tip, limits))
            add(name)

    add("root")
    return SourceSkeleton(tuple(joints), scale, unit_name, str(path), "asf")


def _mat(m: np.ndarray):
    return tuple(tuple(float(v) for v in row) for row in np.asarray(m))


def read_amc(path: str | os.PathLike, skeleton: SourceSkeleton | str | os.PathLike, *,
             frame_time: float = CMU_FRAME_TIME) -> SkeletonMotion:
    """Read an AMC motion for ``skeleton`` (a :class:`SourceSkeleton` from
    :func:`read_asf`, or the .asf path).  Angles are stored in degrees and
    translations in metres, like every :class:`SkeletonMotion`."""
    path = Path(path)
    if not (math.isfinite(frame_time) and frame_time > 0):
        raise MotionError(f"frame time {frame_time:g} s is not a positive duration", source=path)
    if not isinstance(skeleton, SourceSkeleton):
        skeleton = read_asf(skeleton)
    if skeleton.format != "asf":
        raise MotionError("an .amc motion needs an ASF skeleton", source=path)
    lines = _read(path)
    index = {j.name: i for i, j in enumerate(skeleton.joints)}
    slices = skeleton.channel_slices
    radians = False
    frames: list[np.ndarray] = []
    seen: set[str] = set()
    notes: list[str] = []
    missing_total: dict[str, int] = {}
    current: np.ndarray | None = None
    expected = {j.name for j in skeleton.joints if j.channels}

    def close() -> None:
        if current is not None:
            for name in expected - seen:
                missing_total[name] = missing_total.get(name, 0) + 1

    for k, raw in enumerate(lines, start=1):
        text = raw.strip()
        if not text or text.startswith("#"):
            continue
        if text.startswith(":"):
            if text.upper().startswith(":RADIANS"):
                radians = True
            continue
        words = text.split()
        if len(words) == 1 and words[0].isdigit():
            close()
            current = np.zeros(skeleton.n_channels)
            frames.append(current)
            seen = set()
            continue
        if current is None:
            raise MotionError(f"{words[0]!r} before the first frame number", source=path,
                              where=f"line {k}")
        name = words[0]
        if name not in index:
            raise MotionError(f"bone {name!r} is not in the skeleton {skeleton.source}",
                              source=path, where=f"line {k}")
        j = skeleton.joints[index[name]]
        if len(words) - 1 != len(j.channels):
            raise MotionError(f"bone {name} has {len(words) - 1} values, the skeleton gives it "
                              f"{len(j.channels)} dof ({' '.join(j.channels) or 'none'})",
                              source=path, where=f"line {k}")
        try:
            values = np.array([float(w) for w in words[1:]])
        except ValueError:
            raise MotionError("values are not numbers", source=path, where=f"line {k}") from None
        is_pos = np.array([c.endswith("position") for c in j.channels], bool)
        values = np.where(is_pos, values * skeleton.length_unit,
                          np.degrees(values) if radians else values)
        current[slices[index[name]]] = values
        seen.add(name)
    close()
    if not frames:
        raise MotionError("no frames (expected a frame number line followed by bone lines)",
                          source=path)
    for name, count in missing_total.items():
        notes.append(f"bone {name} is missing from {count} frame(s); its angles were set to 0")
    return SkeletonMotion(skeleton, np.array(frames), frame_time, str(path), tuple(notes))


def _num(x: float) -> str:
    # Ten significant digits: a value read from a CMU file (six digits) prints back unchanged.
    text = format(float(x), ".10g")
    return "0" if text == "-0" else text


def format_amc(motion: SkeletonMotion) -> str:
    """The AMC text of ``motion`` (an ASF skeleton's): ``:FULLY-SPECIFIED``,
    ``:DEGREES``, then per frame its number (from 1) and one line per bone
    that has dof, its values in the ASF's dof order (angles in degrees,
    translations in ASF length units).  :func:`read_amc` reads it back."""
    sk = motion.skeleton
    if sk.format != "asf":
        raise MotionError("an AMC motion needs an ASF skeleton; this one is "
                          f"{sk.format.upper()}", source=motion.source)
    frames = np.asarray(motion.frames, float)
    if not np.all(np.isfinite(frames)):
        raise MotionError("the motion holds non-finite values; nothing written",
                          source=motion.source)
    scale = np.array([sk.length_unit if c.endswith("position") else 1.0
                      for j in sk.joints for c in j.channels])
    values = frames / scale
    bones = [(j.name, sk.channel_slices[i]) for i, j in enumerate(sk.joints) if j.channels]
    out = [f"# written by ocp from {motion.source}", ":FULLY-SPECIFIED", ":DEGREES"]
    for k, row in enumerate(values.tolist(), start=1):
        out.append(str(k))
        out += [f"{name} " + " ".join(_num(v) for v in row[sl]) for name, sl in bones]
    return "\n".join(out) + "\n"


def write_amc(path: str | os.PathLike, motion: SkeletonMotion) -> Path:
    """Write ``motion`` as AMC (:func:`format_amc`), atomically."""
    return atomic_write_text(path, format_amc(motion))
