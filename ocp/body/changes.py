"""What can be changed about a body: frozen, typed change objects.

Each object checks its own numbers when it is made (``__post_init__``), so a
mistake is one line naming the field — through :func:`ocp.config.from_dict`
a scenario file gets ``scenario.yaml: body.muscles[0] (line 12): scale must
be a positive number, got 0``.  What needs the model (does this body exist,
does this selector match a muscle) is checked by
:func:`ocp.body.apply.check_changes` before anything is computed.

The laws behind each change, the data and their sources are in
``docs/body.md``; :func:`ocp.body.apply.apply` applies a :class:`BodyChanges`
in the documented order.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

Vec3 = tuple[float, float, float]
Selector = str | tuple[str, ...]


def _finite(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def _positive(value, what: str) -> float:
    v = _finite(value, what.split(" ")[0])
    if not v > 0:
        raise ValueError(f"{what} must be a positive number, got {value!r}")
    return v


def _nonnegative(value, what: str) -> float:
    v = _finite(value, what)
    if v < 0:
        raise ValueError(f"{what} must be zero or positive, got {value!r}")
    return v


# Beyond these a change describes no body the physics is meant for, and
# the solver's numbers overflow (a new user's 1e300 kg mass "converged").
MAX_SIZE_FACTOR = 10.0            # segment or body size, × (the giant is 1.5)
MAX_ADDED_MASS_KG = 1000.0
MAX_GRAVITY_M_S2 = 100.0          # about 10 g
MAX_STIFFNESS_N_M = 1.0e7
MAX_DAMPING_N_S_M = 1.0e5
MAX_FORCE_N = 1.0e5


def _at_most(value: float, limit: float, what: str, unit: str, *, vector: bool = False) -> float:
    if abs(value) > limit:
        size = " in size" if vector else ""
        raise ValueError(f"{what} must be at most {limit:g} {unit}{size}, got {value:g}")
    return value


def _vec3(value, what: str) -> Vec3:
    if not isinstance(value, (tuple, list)) or len(value) != 3:
        raise ValueError(f"{what} must be three numbers, got {value!r}")
    return tuple(_finite(v, what) for v in value)  # type: ignore[return-value]


def _selectors(select, what: str = "select") -> tuple[str, ...]:
    items = (select,) if isinstance(select, str) else tuple(select)
    if not items or not all(isinstance(s, str) and s.strip() for s in items):
        raise ValueError(f"{what} must name muscles: a name, a glob or a group (or a list of "
                         f"them), got {select!r}")
    return tuple(s.strip() for s in items)


def _set(obj, name, value) -> None:
    object.__setattr__(obj, name, value)


# ---------------------------------------------------------------- muscles

@dataclass(frozen=True)
class MuscleScale:
    """Injury, weakness, training of the muscles ``select`` chooses.

    ``quantity = "max_force"``: the contractile element's maximum force is
    multiplied by ``scale`` (``Muscle.max_force_scale``); nothing else
    changes — weakness, injury, the paper's limp.  ``"pcsa"``: the
    physiological cross-section and so ``max_isometric_force`` are multiplied
    by ``scale`` at unchanged fibre length, which is a volume change: the
    muscle's mass changes the segments it lies on (training, atrophy).
    """
    select: Selector
    scale: float
    quantity: Literal["max_force", "pcsa"] = "max_force"

    def __post_init__(self):
        _set(self, "select", _selectors(self.select))
        _set(self, "scale", _at_most(_positive(self.scale, "scale"), MAX_SIZE_FACTOR, "scale", "×"))
        if self.quantity not in ("max_force", "pcsa"):
            raise ValueError(f"quantity must be 'max_force' or 'pcsa', got {self.quantity!r}")


@dataclass(frozen=True)
class MuscleVolume:
    """The volume of the selected muscles × ``factor`` with bones and
    attachments unchanged (fibre length kept): PCSA and maximum isometric
    force × ``factor`` (eq. 5–6), and the segments gain (or lose) the
    muscle's mass, ρ·Δv, where the muscle lies on them.  The paper's skinny
    body is 0.5, macho 1.4, more macho 1.7 (legs)."""
    select: Selector
    factor: float

    def __post_init__(self):
        _set(self, "select", _selectors(self.select))
        _set(self, "factor", _at_most(_positive(self.factor, "factor"), MAX_SIZE_FACTOR, "factor", "×"))


# ---------------------------------------------------------------- size

@dataclass(frozen=True)
class SegmentSize:
    """One segment's size: ``length`` along its length axis, ``width`` along
    the other two (factors, 1 = unchanged).  ``axis`` overrides the length
    axis chosen from the skeleton (docs/body.md: the body axis along its
    bone)."""
    body: str
    length: float = 1.0
    width: float = 1.0
    axis: Literal["x", "y", "z"] | None = None

    def __post_init__(self):
        if not isinstance(self.body, str) or not self.body:
            raise ValueError(f"body must name a body of the model, got {self.body!r}")
        _set(self, "length", _at_most(_positive(self.length, "length"), MAX_SIZE_FACTOR, "length", "×"))
        _set(self, "width", _at_most(_positive(self.width, "width"), MAX_SIZE_FACTOR, "width", "×"))
        if self.axis not in (None, "x", "y", "z"):
            raise ValueError(f"axis must be 'x', 'y' or 'z', got {self.axis!r}")


@dataclass(frozen=True)
class SizeChange:
    """Body size (the paper's §4.1): every segment × ``uniform`` (the giant
    is 1.5), then the listed segments × their own factors."""
    uniform: float = 1.0
    segments: tuple[SegmentSize, ...] = ()

    def __post_init__(self):
        _set(self, "uniform", _at_most(_positive(self.uniform, "uniform"), MAX_SIZE_FACTOR, "uniform", "×"))
        _set(self, "segments", tuple(self.segments))
        for i, sg in enumerate(self.segments):        # the segment's factors on top of the uniform one
            for axis in ("length", "width"):
                f = self.uniform * getattr(sg, axis)
                if not 1 / MAX_SIZE_FACTOR <= f <= MAX_SIZE_FACTOR:
                    raise ValueError(f"segments[{i}].{axis} × uniform must lie within "
                                     f"{1 / MAX_SIZE_FACTOR:g}–{MAX_SIZE_FACTOR:g} ×, got {f:g}")
        names = [s.body for s in self.segments]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"segments lists body {dupes[0]!r} twice")


@dataclass(frozen=True)
class AgeChange:
    """The proportions of a boy of ``years`` (2–21) relative to a young adult
    of ``reference_years``: segment lengths from the Dutch growth references
    (sitting height, leg length), widths so that the total mass is the
    reference's ratio of body masses (``ocp/body/data/growth_dutch_boys.json``,
    docs/body.md)."""
    years: float
    reference_years: float = 21.0

    def __post_init__(self):
        _set(self, "years", _finite(self.years, "years"))
        _set(self, "reference_years", _finite(self.reference_years, "reference_years"))
        for name in ("years", "reference_years"):
            v = getattr(self, name)
            if not 2.0 <= v <= 21.0:
                raise ValueError(f"{name} must lie in 2–21 (the growth data's range), got {v:g}")


# ---------------------------------------------------------------- masses

@dataclass(frozen=True)
class AddedMass:
    """A point mass ``mass`` (kg) fixed at ``point`` on ``body`` (body frame):
    a backpack, an ankle weight.  The body's mass, mass centre and inertia
    (parallel-axis theorem) change."""
    body: str
    mass: float
    point: Vec3 = (0.0, 0.0, 0.0)
    name: str = ""

    def __post_init__(self):
        if not isinstance(self.body, str) or not self.body:
            raise ValueError(f"body must name a body of the model, got {self.body!r}")
        _set(self, "mass", _at_most(_positive(self.mass, "mass"), MAX_ADDED_MASS_KG, "mass", "kg"))
        _set(self, "point", _vec3(self.point, "point"))


# ---------------------------------------------------------------- environment

@dataclass(frozen=True)
class GravityChange:
    """Gravity of ``magnitude`` (m/s², default the model's) rotated for a
    slope of ``slope_deg`` rising towards +x: gravity is the model's turned
    by −slope about +z, so it gains a −x component g·sin(slope) and walking
    towards +x is uphill.  Or give the whole ``vector`` (ground axes)."""
    magnitude: float | None = None
    slope_deg: float = 0.0
    vector: Vec3 | None = None

    def __post_init__(self):
        if self.magnitude is not None:
            _set(self, "magnitude", _at_most(_nonnegative(self.magnitude, "magnitude"), MAX_GRAVITY_M_S2,
                                             "magnitude", "m/s²"))
        _set(self, "slope_deg", _finite(self.slope_deg, "slope_deg"))
        if not -90.0 < self.slope_deg < 90.0:
            raise ValueError(f"slope_deg must lie between -90 and 90, got {self.slope_deg:g}")
        if self.vector is not None:
            _set(self, "vector", _vec3(self.vector, "vector"))
            _at_most(math.hypot(*self.vector), MAX_GRAVITY_M_S2, "vector", "m/s²", vector=True)
            if self.magnitude is not None or self.slope_deg != 0.0:
                raise ValueError("vector gives the whole gravity: leave magnitude and "
                                 "slope_deg out")


@dataclass(frozen=True)
class SpringSpec:
    """A linear spring–damper from ``point`` on ``body`` to ``other_point``
    on ``other`` ("ground": a ground anchor, ground coordinates); tension
    k(L − L0) + c·L̇ (:class:`ocp.physics.dynamics.Spring`)."""
    body: str
    stiffness: float
    point: Vec3 = (0.0, 0.0, 0.0)
    other: str = "ground"
    other_point: Vec3 = (0.0, 0.0, 0.0)
    rest_length: float = 0.0
    damping: float = 0.0

    def __post_init__(self):
        for name in ("body", "other"):
            v = getattr(self, name)
            if not isinstance(v, str) or not v:
                raise ValueError(f"{name} must name a body of the model or 'ground', got {v!r}")
        if self.body == self.other:
            raise ValueError(f"a spring needs two different bodies, got {self.body!r} twice")
        _set(self, "stiffness", _at_most(_nonnegative(self.stiffness, "stiffness"), MAX_STIFFNESS_N_M,
                                         "stiffness", "N/m"))
        _set(self, "point", _vec3(self.point, "point"))
        _set(self, "other_point", _vec3(self.other_point, "other_point"))
        _set(self, "rest_length", _nonnegative(self.rest_length, "rest_length"))
        _set(self, "damping", _at_most(_nonnegative(self.damping, "damping"), MAX_DAMPING_N_S_M,
                                       "damping", "N·s/m"))


@dataclass(frozen=True)
class SineForce:
    """``amplitude`` (N, ground) × sin(2π·frequency_hz·t + phase)."""
    amplitude: Vec3
    frequency_hz: float
    phase_deg: float = 0.0

    def __post_init__(self):
        _set(self, "amplitude", _vec3(self.amplitude, "amplitude"))
        _at_most(math.hypot(*self.amplitude), MAX_FORCE_N, "amplitude", "N", vector=True)
        _set(self, "frequency_hz", _nonnegative(self.frequency_hz, "frequency_hz"))
        _set(self, "phase_deg", _finite(self.phase_deg, "phase_deg"))


@dataclass(frozen=True)
class ExternalForceSpec:
    """A force (ground axes, N) at ``point`` on ``body`` (body frame), plus a
    free ``torque`` (ground, N·m): ``force`` constant, plus ``sine``, plus the
    piecewise-linear ``samples`` ``[t, fx, fy, fz]`` (zero outside their time
    span unless ``hold`` keeps the end values).  Times are those of the
    motion (seconds).  :func:`ocp.body.loads.external_load_rows` evaluates it
    to the transcription's measured-load layout force(3) + point(3, ground)
    + torque(3)."""
    body: str
    point: Vec3 = (0.0, 0.0, 0.0)
    force: Vec3 = (0.0, 0.0, 0.0)
    torque: Vec3 = (0.0, 0.0, 0.0)
    sine: SineForce | None = None
    samples: tuple[tuple[float, float, float, float], ...] = ()
    hold: bool = False
    name: str = ""

    def __post_init__(self):
        if not isinstance(self.body, str) or not self.body:
            raise ValueError(f"body must name a body of the model, got {self.body!r}")
        _set(self, "point", _vec3(self.point, "point"))
        _set(self, "force", _vec3(self.force, "force"))
        _at_most(math.hypot(*self.force), MAX_FORCE_N, "force", "N", vector=True)
        _set(self, "torque", _vec3(self.torque, "torque"))
        _at_most(math.hypot(*self.torque), MAX_FORCE_N, "torque", "N·m", vector=True)
        rows = []
        for i, row in enumerate(self.samples):
            if not isinstance(row, (tuple, list)) or len(row) != 4:
                raise ValueError(f"samples[{i}] must be [t, fx, fy, fz], got {row!r}")
            rows.append(tuple(_finite(v, f"samples[{i}]") for v in row))
            _at_most(math.hypot(*rows[-1][1:]), MAX_FORCE_N, f"samples[{i}]", "N", vector=True)
        if any(b[0] <= a[0] for a, b in zip(rows, rows[1:])):
            raise ValueError("samples must have increasing times")
        _set(self, "samples", tuple(rows))


# ---------------------------------------------------------------- all of it

@dataclass(frozen=True)
class BodyChanges:
    """Every change made to a body, applied by :func:`ocp.body.apply.apply`
    in this order: size (age, then uniform and segment factors; eq. 2–6),
    muscle volumes and PCSA (with the muscles' masses), force scales, added
    masses; gravity, springs and forces act on the changed body."""
    muscles: tuple[MuscleScale, ...] = ()
    size: SizeChange | None = None
    age: AgeChange | None = None
    volume: tuple[MuscleVolume, ...] = ()
    masses: tuple[AddedMass, ...] = ()
    gravity: GravityChange | None = None
    springs: tuple[SpringSpec, ...] = ()
    forces: tuple[ExternalForceSpec, ...] = ()

    def __post_init__(self):
        for name in ("muscles", "volume", "masses", "springs", "forces"):
            _set(self, name, tuple(getattr(self, name)))
        # the bounds hold for the whole change too, not only for each entry
        total = sum(m.mass for m in self.masses if isinstance(m, AddedMass))
        if total > MAX_ADDED_MASS_KG:
            raise ValueError(f"masses must add at most {MAX_ADDED_MASS_KG:g} kg in all, got {total:g}")

    @property
    def empty(self) -> bool:
        return self == BodyChanges()
