"""Motion data as plain, immutable NumPy-backed objects.

Every reader in :mod:`ocp.motion` returns one of these; nothing here knows a
body model.  Conventions:

* Time is in seconds, lengths in metres (readers convert), positions of
  markers are ``(n_frames, n_markers, 3)``; a missing marker sample is NaN.
* A :class:`CoordinateTable` keeps the file's angle unit (``in_degrees``)
  because only a body model knows which columns are rotational; convert with
  :meth:`CoordinateTable.to_radians`.
* Arrays are read-only views; "changing" a table returns a new one
  (:func:`dataclasses.replace` works too).
* ``warnings`` holds everything a reader noticed but did not refuse (a lying
  header, a column that looks like degrees in a radians file, a unit guess),
  one sentence each.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import MotionError

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
IDENTITY3: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))

#: Tolerance used when a time window is compared with time stamps that files
#: print with 4-8 decimals.
TIME_TOLERANCE = 1e-6


def _frozen(a, dtype=float) -> np.ndarray:
    a = np.array(a, dtype=dtype)  # a private copy, so freezing never touches the caller's array
    a.setflags(write=False)
    return a


def _fmt_time(t: float) -> str:
    return f"{t:.6g} s"


def _missing_message(kind: str, missing: Sequence[str], available: Sequence[str]) -> str:
    shown = ", ".join(available[:12]) + (", ..." if len(available) > 12 else "")
    return (f"has no {kind} {', '.join(repr(m) for m in missing)}; "
            f"it has {len(available)}: {shown}")


def _rate(time: np.ndarray) -> float:
    # Mean spacing, not the median: GRF files round their time stamps to 4
    # decimals (0.0017, 0.0033 ...), which makes single steps unrepresentative.
    if time.size < 2 or time[-1] == time[0]:
        return float("nan")
    return float((time.size - 1) / (time[-1] - time[0]))


def _window_mask(time: np.ndarray, t0: float, t1: float, source, kind: str) -> np.ndarray:
    if t1 < t0:
        raise MotionError(f"window [{t0}, {t1}] s is empty; give t0 <= t1", source=source)
    mask = (time >= t0 - TIME_TOLERANCE) & (time <= t1 + TIME_TOLERANCE)
    if not mask.any():
        raise MotionError(f"no {kind} lies in the window [{t0}, {t1}] s; the data cover "
                          f"{time[0]:.6g} - {time[-1]:.6g} s", source=source)
    return mask


# --------------------------------------------------------------------------- coordinates
@dataclass(frozen=True, eq=False)
class CoordinateTable:
    """Columns of numbers against time, as in an OpenSim .mot/.sto file.

    ``labels`` excludes ``time``.  ``in_degrees`` is the file's declaration
    and applies to the rotational columns only (which those are, the model
    decides).  ``name`` is the header's first line, ``metadata`` the other
    ``key=value`` header entries.  ``suspicious_columns`` lists columns whose
    values contradict the declared unit (see :mod:`ocp.motion.sto`); their
    reasons are in ``warnings``.  ``speeds`` holds ``/speed`` state columns
    when the file had any.
    """
    time: np.ndarray
    labels: tuple[str, ...]
    data: np.ndarray
    in_degrees: bool = False
    source: str | None = None
    name: str = ""
    metadata: Mapping[str, str] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    suspicious_columns: tuple[str, ...] = ()
    speeds: "CoordinateTable | None" = None

    def __post_init__(self):
        time = _frozen(self.time).reshape(-1)
        data = _frozen(self.data)
        if data.ndim == 1 and len(self.labels) == 1:
            data = _frozen(data.reshape(-1, 1))
        if data.shape != (time.size, len(self.labels)):
            raise ValueError(f"data shape {data.shape} does not match {time.size} times x "
                             f"{len(self.labels)} labels")
        if len(set(self.labels)) != len(self.labels):
            raise ValueError("labels must be unique")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "labels", tuple(self.labels))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "suspicious_columns", tuple(self.suspicious_columns))
        object.__setattr__(self, "metadata", dict(self.metadata))

    def __len__(self) -> int:
        return self.time.size

    @property
    def n_frames(self) -> int:
        return self.time.size

    @property
    def rate_hz(self) -> float:
        """Mean sampling rate, (n − 1) / (t_last − t_first); NaN for < 2 rows."""
        return _rate(self.time)

    @property
    def duration_s(self) -> float:
        return float(self.time[-1] - self.time[0]) if self.time.size else 0.0

    @cached_property
    def _col(self) -> dict[str, int]:
        return {label: i for i, label in enumerate(self.labels)}

    def has(self, label: str) -> bool:
        return label in self._col

    def column(self, label: str) -> np.ndarray:
        try:
            return self.data[:, self._col[label]]
        except KeyError:
            raise MotionError(_missing_message("column", [label], self.labels),
                              source=self.source) from None

    def select(self, labels: Sequence[str]) -> "CoordinateTable":
        """A table with just ``labels``, in that order."""
        missing = [lab for lab in labels if lab not in self._col]
        if missing:
            raise MotionError(_missing_message("column", missing, self.labels), source=self.source)
        idx = [self._col[lab] for lab in labels]
        keep = set(labels)
        return replace(self, labels=tuple(labels), data=self.data[:, idx],
                       suspicious_columns=tuple(c for c in self.suspicious_columns if c in keep),
                       speeds=self.speeds.select([s for s in labels if self.speeds.has(s)])
                       if self.speeds is not None else None)

    def window(self, t0: float, t1: float) -> "CoordinateTable":
        """Rows with t0 <= time <= t1 (1 µs tolerance for rounded time stamps)."""
        mask = _window_mask(self.time, t0, t1, self.source, "row")
        return replace(self, time=self.time[mask], data=self.data[mask],
                       speeds=self.speeds.window(t0, t1) if self.speeds is not None else None)

    def to_radians(self, rotational_labels: Sequence[str]) -> "CoordinateTable":
        """Convert the named columns from degrees to radians.

        Labels the table does not have are ignored (callers pass all the
        rotational coordinates of a model).  A table already in radians is
        returned unchanged.
        """
        if not self.in_degrees:
            return self
        scale = np.ones(len(self.labels))
        for lab in rotational_labels:
            if lab in self._col:
                scale[self._col[lab]] = math.pi / 180.0
        speeds = self.speeds.to_radians(rotational_labels) if self.speeds is not None else None
        return replace(self, data=self.data * scale, in_degrees=False, speeds=speeds)

    def check_finite(self) -> "CoordinateTable":
        """Raise :class:`MotionError` naming the first column with NaN/inf and
        the times of its first bad frames; return ``self`` otherwise."""
        bad = ~np.isfinite(self.data)
        if not bad.any():
            return self
        cols = np.flatnonzero(bad.any(axis=0))
        j = int(cols[0])
        rows = np.flatnonzero(bad[:, j])
        times = ", ".join(_fmt_time(self.time[r]) for r in rows[:5])
        more = f" and {rows.size - 5} more frames" if rows.size > 5 else ""
        others = (f"; {cols.size - 1} other column(s) too: "
                  + ", ".join(self.labels[c] for c in cols[1:6])) if cols.size > 1 else ""
        raise MotionError(f"value is NaN or infinite at t = {times}{more}{others}; "
                          "fill or trim the data", source=self.source,
                          where=f"column {self.labels[j]}")


# --------------------------------------------------------------------------- markers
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


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    if not mask.any():
        return []
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return list(zip(starts.tolist(), ends.tolist()))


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
        time = _frozen(self.time).reshape(-1)
        pos = _frozen(self.positions)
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
            raise MotionError(_missing_message("marker", [name], self.names),
                              source=self.source) from None

    def select(self, names: Sequence[str]) -> "MarkerTable":
        missing = [n for n in names if n not in self._idx]
        if missing:
            raise MotionError(_missing_message("marker", missing, self.names), source=self.source)
        return replace(self, names=tuple(names),
                       positions=self.positions[:, [self._idx[n] for n in names], :])

    def window(self, t0: float, t1: float) -> "MarkerTable":
        mask = _window_mask(self.time, t0, t1, self.source, "frame")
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


# --------------------------------------------------------------------------- analog
@dataclass(frozen=True, eq=False)
class AnalogTable:
    """Analog channels (force plates, EMG ...) at their own rate; scaled values."""
    time: np.ndarray
    labels: tuple[str, ...]
    data: np.ndarray
    rate_hz: float
    units: tuple[str, ...] = ()
    source: str | None = None

    def __post_init__(self):
        time = _frozen(self.time).reshape(-1)
        data = _frozen(self.data)
        if data.shape != (time.size, len(self.labels)):
            raise ValueError(f"data shape {data.shape} does not match "
                             f"({time.size}, {len(self.labels)})")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "labels", tuple(self.labels))
        object.__setattr__(self, "units", tuple(self.units))
        object.__setattr__(self, "rate_hz", float(self.rate_hz))

    @cached_property
    def _col(self) -> dict[str, int]:
        return {label: i for i, label in enumerate(self.labels)}

    def column(self, label: str) -> np.ndarray:
        try:
            return self.data[:, self._col[label]]
        except KeyError:
            raise MotionError(_missing_message("analog channel", [label], self.labels),
                              source=self.source) from None

    def unit(self, label: str) -> str:
        self.column(label)
        i = self._col[label]
        return self.units[i] if i < len(self.units) else ""


@dataclass(frozen=True, eq=False)
class ForcePlatform:
    """One C3D FORCE_PLATFORM entry, converted to metres.

    ``corners`` (4, 3) and ``origin`` (3,) as the C3D stores them: corners in
    the lab frame, origin = vector from the plate's surface centre to its
    sensor origin, in plate axes.  ``channels`` are the analog labels the plate
    uses (in FORCE_PLATFORM:CHANNEL order), ``channel_indices`` their 0-based
    columns in the :class:`AnalogTable`.
    """
    index: int
    type: int
    corners: np.ndarray
    origin: np.ndarray
    channels: tuple[str, ...]
    channel_indices: tuple[int, ...]
    cal_matrix: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class C3DRecord:
    """What a .c3d holds: markers, analog channels and force platforms."""
    markers: MarkerTable
    analog: AnalogTable | None
    force_platforms: tuple[ForcePlatform, ...] = ()


# --------------------------------------------------------------------------- external loads
@dataclass(frozen=True)
class ExternalForce:
    """One OpenSim ExternalForce.  Data columns are found by identifier prefix
    (``ground_force_v`` → ``ground_force_vx/vy/vz``); an empty point or torque
    identifier means the body origin / no torque."""
    name: str
    applied_to_body: str
    force_expressed_in_body: str = "ground"
    point_expressed_in_body: str = "ground"
    force_identifier: str = ""
    point_identifier: str = ""
    torque_identifier: str = ""
    data_source_name: str = ""
    applies_force: bool = True


@dataclass(frozen=True, eq=False)
class AppliedLoad:
    """An ExternalForce evaluated at given times.  ``force`` acts on ``body``
    at ``point``; ``force`` and ``torque`` are expressed in ``force_frame``,
    ``point`` in ``point_frame`` ("ground" for every file we know)."""
    name: str
    body: str
    force: np.ndarray
    point: np.ndarray
    torque: np.ndarray
    force_frame: str = "ground"
    point_frame: str = "ground"


def identifier_columns(data: CoordinateTable, identifier: str, what: str, force: ExternalForce,
                 source) -> list[int] | None:
    # OpenSim's rule: every label that starts with the identifier, in file
    # order, and it needs three of them; prefer exact <id>x/<id>y/<id>z.
    if not identifier:
        return None
    exact = [identifier + c for c in "xyz"]
    if all(data.has(e) for e in exact):
        return [data.labels.index(e) for e in exact]
    found = [i for i, lab in enumerate(data.labels) if lab.startswith(identifier)]
    if len(found) < 3:
        raise MotionError(f"{what}_identifier {identifier!r} matches {len(found)} data "
                          f"column(s), expected 3 ({identifier}x/y/z)", source=source,
                          where=f"ExternalForce {force.name}")
    return found[:3]


@dataclass(frozen=True, eq=False)
class ExternalLoads:
    """An OpenSim ExternalLoads file with its force data.

    The data table is used exactly as stored: ExternalForce ignores the
    ``inDegrees`` flag of GRF files, and so do we.
    """
    name: str
    forces: tuple[ExternalForce, ...]
    data: CoordinateTable
    datafile: str
    source: str | None = None
    warnings: tuple[str, ...] = ()

    def force(self, name: str) -> ExternalForce:
        for f in self.forces:
            if f.name == name:
                return f
        raise MotionError(_missing_message("ExternalForce", [name], [f.name for f in self.forces]),
                          source=self.source)

    @cached_property
    def _spline(self) -> CubicSpline:
        t = self.data.time
        if t.size < 2 or np.any(np.diff(t) <= 0):
            bad = np.flatnonzero(np.diff(t) <= 0)
            where = f"time {t[bad[0] + 1]:.6g} s" if bad.size else None
            raise MotionError("force data need at least 2 rows with strictly increasing time "
                              "to be interpolated", source=self.data.source, where=where)
        return CubicSpline(t, self.data.data, axis=0, bc_type="natural")

    def evaluate(self, times) -> dict[str, AppliedLoad]:
        """Each applied force at ``times`` (1-D, seconds), by OpenSim's rule.

        OpenSim fits a degree-3 GCVSpline with zero error variance to every
        data column: the natural cubic interpolating spline, used here.
        Disabled forces (``applies_force`` false) are left out.  Times outside
        the data are refused rather than extrapolated.
        """
        times = np.atleast_1d(np.asarray(times, float))
        t = self.data.time
        if times.size and (times.min() < t[0] - 1e-9 or times.max() > t[-1] + 1e-9):
            raise MotionError(f"times {times.min():.6g}-{times.max():.6g} s reach outside the "
                              f"force data ({t[0]:.6g}-{t[-1]:.6g} s); trim the motion to the "
                              "force window", source=self.data.source)
        out: dict[str, AppliedLoad] = {}
        active = [f for f in self.forces if f.applies_force]
        if not active:
            return out
        cols = {f.name: [identifier_columns(self.data, ident, what, f, self.source)
                         for ident, what in ((f.force_identifier, "force"),
                                             (f.point_identifier, "point"),
                                             (f.torque_identifier, "torque"))]
                for f in active}
        used = sorted({c for v in cols.values() for part in v if part for c in part})
        if used:
            self.data.select([self.data.labels[c] for c in used]).check_finite()
        values = self._spline(times)
        zeros = np.zeros((times.size, 3))
        for f in active:
            fc, pc, tc = cols[f.name]
            out[f.name] = AppliedLoad(
                f.name, f.applied_to_body,
                values[:, fc] if fc else zeros.copy(),
                values[:, pc] if pc else zeros.copy(),
                values[:, tc] if tc else zeros.copy(),
                f.force_expressed_in_body, f.point_expressed_in_body)
        return out


# --------------------------------------------------------------------------- skeletons
_AXES = {"X": 0, "Y": 1, "Z": 2}
POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")


def axis_rotation(axis: str, angle_rad) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about the X, Y or Z axis (right-handed)."""
    a = np.asarray(angle_rad, float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    if axis == "X":
        rows = ((one, zero, zero), (zero, c, -s), (zero, s, c))
    elif axis == "Y":
        rows = ((c, zero, s), (zero, one, zero), (-s, zero, c))
    elif axis == "Z":
        rows = ((c, -s, zero), (s, c, zero), (zero, zero, one))
    else:
        raise ValueError(f"axis must be X, Y or Z, not {axis!r}")
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def euler_matrix(order: str, angles_rad) -> np.ndarray:
    """R = R[order[0]](a0) @ R[order[1]](a1) @ ... (body-fixed sequence, the
    BVH convention).  ``angles_rad`` has shape (..., len(order))."""
    angles_rad = np.asarray(angles_rad, float)
    out = np.broadcast_to(np.eye(3), angles_rad.shape[:-1] + (3, 3)).copy()
    for k, ax in enumerate(order):
        out = out @ axis_rotation(ax, angles_rad[..., k])
    return out


@dataclass(frozen=True)
class SkeletonJoint:
    """One joint of a BVH/ASF skeleton.

    The joint frame J relative to its parent frame P is
    ``p_P = offset + pre_rotation @ R @ p_J``, with ``R = euler_matrix(
    rotation_order, angles)``.  ``channels`` are this joint's columns of the
    motion, in file order (BVH names: ``Xposition`` ... ``Zrotation``).
    Position channels give the translation from the parent directly and
    replace the matching ``offset`` component (the Blender/MotionBuilder
    reading, which the Bandai files need: their non-root position channels
    repeat the offsets).  ``pre_rotation`` is identity for BVH; ASF bones use
    it for their ``axis`` frame.  ``end_sites`` are BVH End Site offsets (or
    the tips of leaf ASF bones) in this joint's frame.  Lengths in metres.
    """
    name: str
    parent: str | None
    offset: Vec3
    channels: tuple[str, ...]
    rotation_order: str
    pre_rotation: Mat3 = IDENTITY3
    end_sites: tuple[Vec3, ...] = ()
    limits: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Skeleton:
    """Joints in file order (parents before children).

    ``length_unit`` is metres per file length unit (0.01 for centimetres),
    ``length_unit_name`` how it was chosen; writers use it to restore the
    file's numbers.
    """
    joints: tuple[SkeletonJoint, ...]
    length_unit: float = 1.0
    length_unit_name: str = "m"
    source: str | None = None
    format: str = "bvh"

    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @cached_property
    def _index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise MotionError(_missing_message("joint", [name], self.names),
                              source=self.source) from None

    def joint(self, name: str) -> SkeletonJoint:
        return self.joints[self.index(name)]

    @cached_property
    def parent_indices(self) -> tuple[int, ...]:
        return tuple(-1 if j.parent is None else self._index[j.parent] for j in self.joints)

    @cached_property
    def channel_slices(self) -> tuple[slice, ...]:
        """Columns of each joint in a frame row."""
        out, k = [], 0
        for j in self.joints:
            out.append(slice(k, k + len(j.channels)))
            k += len(j.channels)
        return tuple(out)

    @property
    def n_channels(self) -> int:
        return sum(len(j.channels) for j in self.joints)

    @cached_property
    def channel_labels(self) -> tuple[str, ...]:
        return tuple(f"{j.name}.{c}" for j in self.joints for c in j.channels)


@dataclass(frozen=True, eq=False)
class SkeletonMotion:
    """Frames of a skeleton: ``frames[i, k]`` is channel k (see
    :attr:`Skeleton.channel_labels`) at frame i.  Position channels are in
    metres, rotation channels in degrees (as BVH and AMC store them)."""
    skeleton: Skeleton
    frames: np.ndarray
    frame_time: float
    source: str | None = None
    warnings: tuple[str, ...] = ()

    def __post_init__(self):
        frames = _frozen(self.frames)
        if frames.ndim != 2 or frames.shape[1] != self.skeleton.n_channels:
            raise ValueError(f"frames shape {frames.shape} does not match "
                             f"{self.skeleton.n_channels} channels")
        object.__setattr__(self, "frames", frames)
        object.__setattr__(self, "frame_time", float(self.frame_time))
        object.__setattr__(self, "warnings", tuple(self.warnings))

    def __len__(self) -> int:
        return self.frames.shape[0]

    @property
    def n_frames(self) -> int:
        return self.frames.shape[0]

    @property
    def rate_hz(self) -> float:
        return 1.0 / self.frame_time if self.frame_time > 0 else float("nan")

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.n_frames) * self.frame_time

    @property
    def duration_s(self) -> float:
        return max(self.n_frames - 1, 0) * self.frame_time

    def channel(self, joint: str, channel: str) -> np.ndarray:
        j = self.skeleton.index(joint)
        chans = self.skeleton.joints[j].channels
        if channel not in chans:
            raise MotionError(f"joint {joint} has no channel {channel}; it has {', '.join(chans)}",
                              source=self.source)
        return self.frames[:, self.skeleton.channel_slices[j].start + chans.index(channel)]

    @cached_property
    def _fk(self) -> tuple[np.ndarray, np.ndarray]:
        sk, n = self.skeleton, self.n_frames
        pos = np.zeros((n, len(sk.joints), 3))
        rot = np.zeros((n, len(sk.joints), 3, 3))
        for j, (joint, parent, sl) in enumerate(zip(sk.joints, sk.parent_indices,
                                                    sk.channel_slices)):
            values = self.frames[:, sl]
            local_t = np.broadcast_to(np.asarray(joint.offset, float), (n, 3)).copy()
            angle = {ax: np.zeros(n) for ax in "XYZ"}  # degrees; absent channels stay 0
            for k, ch in enumerate(joint.channels):
                if ch in POSITION_CHANNELS:
                    local_t[:, _AXES[ch[0]]] = values[:, k]
                else:
                    angle[ch[0]] = values[:, k]
            seq = np.radians(np.stack([angle[ax] for ax in joint.rotation_order], axis=-1)
                             if joint.rotation_order else np.zeros((n, 0)))
            local_r = np.asarray(joint.pre_rotation, float) @ euler_matrix(joint.rotation_order, seq)
            if parent < 0:
                pos[:, j] = local_t
                rot[:, j] = local_r
            else:
                pos[:, j] = pos[:, parent] + np.einsum("nij,nj->ni", rot[:, parent], local_t)
                rot[:, j] = rot[:, parent] @ local_r
        pos.setflags(write=False)
        rot.setflags(write=False)
        return pos, rot

    def joint_positions(self) -> np.ndarray:
        """(n, n_joints, 3) world position of every joint centre, metres."""
        return self._fk[0]

    def joint_rotations(self) -> np.ndarray:
        """(n, n_joints, 3, 3) orientation of every joint frame in the world
        (v_world = R @ v_joint)."""
        return self._fk[1]

    def end_site_positions(self) -> tuple[tuple[str, ...], np.ndarray]:
        """Names (``<joint>.end`` / ``<joint>.end<k>``) and (n, n_sites, 3)
        world positions of the End Sites, metres."""
        pos, rot = self._fk
        names, cols = [], []
        for j, joint in enumerate(self.skeleton.joints):
            for k, off in enumerate(joint.end_sites):
                names.append(f"{joint.name}.end" + (str(k + 1) if len(joint.end_sites) > 1 else ""))
                cols.append(pos[:, j] + rot[:, j] @ np.asarray(off, float))
        if not cols:
            return (), np.zeros((self.n_frames, 0, 3))
        return tuple(names), np.stack(cols, axis=1)

    def all_points(self) -> np.ndarray:
        """Joint centres and end sites together, (n, n_joints + n_sites, 3)."""
        return np.concatenate([self.joint_positions(), self.end_site_positions()[1]], axis=1)
