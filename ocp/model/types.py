"""The body model as plain, frozen data (no CasADi here).

Conventions are OpenSim's, so imported numbers can be used unchanged:

* Ground is the implicit root frame named ``ground``; +Y is up in the gait models.
* A frame offset is a translation (in the parent frame) and a body-fixed
  X-Y-Z rotation sequence (radians).
* Every joint is stored in CustomJoint form: up to three rotation axes applied
  as successive body-fixed rotations, then up to three translation axes
  expressed in the joint's parent frame F; each axis carries a function of its
  coordinates.  PinJoint, UniversalJoint, BallJoint, FreeJoint, WeldJoint … are
  normalised to that form on import and keep their original type in
  ``Joint.type``.
* Inertia is ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` about the body's mass centre,
  in body axes.
* Lengths in metres, angles in radians, forces in newtons, masses in kg.

Collections are tuples so a model is hashable, comparable and safe to share;
change one with :func:`dataclasses.replace` (or the helpers in ``ocp.model``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

from .functions import Function

Vec3 = tuple[float, float, float]
GROUND = "ground"


@dataclass(frozen=True)
class Body:
    name: str
    mass: float
    mass_center: Vec3
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class Offset:
    """A frame fixed on ``body`` (or ground): translation in the body frame and
    body-fixed XYZ Euler orientation."""
    body: str
    translation: Vec3 = (0.0, 0.0, 0.0)
    orientation: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class TransformAxis:
    """One axis of a CustomJoint SpatialTransform.

    The displacement along (translation) or about (rotation) ``axis`` is
    ``function(*coordinate values)``.  An axis with no coordinates is constant.
    """
    kind: Literal["rotation", "translation"]
    axis: Vec3
    coordinates: tuple[str, ...]
    function: Function


@dataclass(frozen=True)
class Joint:
    name: str
    type: str                       # the OpenSim class it came from, e.g. "CustomJoint"
    parent: Offset                  # frame F, fixed on the parent body
    child: Offset                   # frame M, fixed on the child body
    axes: tuple[TransformAxis, ...]  # rotations first (body-fixed order), then translations
    coordinates: tuple[str, ...]    # the coordinates this joint owns


@dataclass(frozen=True)
class Coordinate:
    name: str
    joint: str
    motion_type: Literal["rotational", "translational", "coupled"]
    default_value: float = 0.0
    range: tuple[float, float] = (-1e3, 1e3)
    clamped: bool = False
    locked: bool = False
    default_speed: float = 0.0


@dataclass(frozen=True)
class CoordinateCoupler:
    """``dependent = scale_factor * function(*independent)`` (OpenSim
    CoordinateCouplerConstraint)."""
    name: str
    dependent: str
    independent: tuple[str, ...]
    function: Function
    scale_factor: float = 1.0


# ---------------------------------------------------------------- muscle paths

@dataclass(frozen=True)
class PathPoint:
    name: str
    body: str
    location: Vec3
    kind: Literal["fixed"] = "fixed"


@dataclass(frozen=True)
class ConditionalPathPoint:
    """Active only while ``range[0] <= coordinate <= range[1]``."""
    name: str
    body: str
    location: Vec3
    coordinate: str
    range: tuple[float, float]
    kind: Literal["conditional"] = "conditional"


@dataclass(frozen=True)
class MovingPathPoint:
    """Each location component is a function of one coordinate (None keeps the
    fixed ``location`` component)."""
    name: str
    body: str
    location: Vec3
    x: tuple[str, Function] | None = None
    y: tuple[str, Function] | None = None
    z: tuple[str, Function] | None = None
    kind: Literal["moving"] = "moving"


AnyPathPoint = PathPoint | ConditionalPathPoint | MovingPathPoint


@dataclass(frozen=True)
class PathWrap:
    """Wrapping of the path over ``wrap_object`` between path points
    ``range`` (1-based, inclusive, OpenSim's convention; (-1, -1) = whole path)."""
    wrap_object: str
    method: str = "hybrid"
    range: tuple[int, int] = (-1, -1)


@dataclass(frozen=True)
class GeometryPath:
    points: tuple[AnyPathPoint, ...]
    wraps: tuple[PathWrap, ...] = ()
    kind: Literal["geometry"] = "geometry"


@dataclass(frozen=True)
class FunctionPath:
    """Muscle–tendon length as a function of coordinates (OpenSim
    FunctionBasedPath)."""
    coordinates: tuple[str, ...]
    length: Function
    kind: Literal["function"] = "function"


@dataclass(frozen=True)
class WrapObject:
    """A wrap surface fixed on a body.  ``shape`` is cylinder (radius, length),
    sphere (radius), ellipsoid (dimensions = semi-axes) or torus
    (inner_radius of the tube, outer_radius of its core circle).
    ``quadrant`` is OpenSim's ("all", "+x", "-y", …)."""
    name: str
    body: str
    shape: Literal["cylinder", "sphere", "ellipsoid", "torus"]
    translation: Vec3
    orientation: Vec3               # body-fixed XYZ (OpenSim xyz_body_rotation)
    quadrant: str = "all"
    radius: float = 0.0
    length: float = 0.0
    dimensions: Vec3 = (0.0, 0.0, 0.0)
    inner_radius: float = 0.0
    outer_radius: float = 0.0
    active: bool = True             # OpenSim <active>; an inactive object is never wrapped over


@dataclass(frozen=True)
class Muscle:
    """A Hill-type muscle–tendon unit.

    ``max_force_scale`` multiplies the contractile element's maximum isometric
    force: it is the hook through which fatigue and injury act (1 = intact).
    ``properties`` keeps every other numeric property of the source file (curve
    parameters, tendon strain …) so nothing is lost on a round trip.
    """
    name: str
    type: str
    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_angle_at_optimal: float
    max_contraction_velocity: float
    path: GeometryPath | FunctionPath
    max_force_scale: float = 1.0
    properties: tuple[tuple[str, float | str | bool | tuple[float, ...]], ...] = ()


@dataclass(frozen=True)
class CoordinateActuator:
    name: str
    coordinate: str
    optimal_force: float
    min_control: float = -float("inf")
    max_control: float = float("inf")


@dataclass(frozen=True)
class Marker:
    name: str
    body: str
    location: Vec3
    fixed: bool = False


@dataclass(frozen=True)
class ContactPoint:
    """A point of a foot that can touch the ground (balance, ZMP, footprints)."""
    name: str
    body: str
    location: Vec3


@dataclass(frozen=True)
class MuscleGroup:
    """Named set of muscles (``hip_flexors``, ``right_leg`` …) that body
    changes can select by name; ``description`` says what it holds and why."""
    name: str
    muscles: tuple[str, ...]
    description: str = ""


@dataclass(frozen=True)
class Ignored:
    """Something in the source file that was deliberately not imported."""
    path: str      # XML path, e.g. /OpenSimDocument/Model/BodySet/objects/Body[@name='pelvis']/attached_geometry
    reason: str


@dataclass(frozen=True)
class Model:
    name: str
    gravity: Vec3
    bodies: tuple[Body, ...]               # topological order: parents before children
    joints: tuple[Joint, ...]              # one per body, same order as bodies
    coordinates: tuple[Coordinate, ...]    # OpenSim CoordinateSet order
    couplers: tuple[CoordinateCoupler, ...] = ()
    muscles: tuple[Muscle, ...] = ()
    wrap_objects: tuple[WrapObject, ...] = ()
    actuators: tuple[CoordinateActuator, ...] = ()
    markers: tuple[Marker, ...] = ()
    contact_points: tuple[ContactPoint, ...] = ()
    source: str = ""                       # provenance / citation text
    ignored: tuple[Ignored, ...] = ()
    muscle_groups: tuple[MuscleGroup, ...] = ()

    # -- lookups (cached; the model is immutable)
    @cached_property
    def _index(self) -> dict[str, dict[str, object]]:
        return {
            "body": {b.name: b for b in self.bodies},
            "joint": {j.name: j for j in self.joints},
            "coordinate": {c.name: c for c in self.coordinates},
            "muscle": {m.name: m for m in self.muscles},
            "wrap": {w.name: w for w in self.wrap_objects},
            "marker": {m.name: m for m in self.markers},
            "group": {g.name: g for g in self.muscle_groups},
        }

    def body(self, name: str) -> Body:
        return self._index["body"][name]  # type: ignore[return-value]

    def joint(self, name: str) -> Joint:
        return self._index["joint"][name]  # type: ignore[return-value]

    def coordinate(self, name: str) -> Coordinate:
        return self._index["coordinate"][name]  # type: ignore[return-value]

    def muscle(self, name: str) -> Muscle:
        return self._index["muscle"][name]  # type: ignore[return-value]

    def wrap_object(self, name: str) -> WrapObject:
        return self._index["wrap"][name]  # type: ignore[return-value]

    def marker(self, name: str) -> Marker:
        return self._index["marker"][name]  # type: ignore[return-value]

    def muscle_group(self, name: str) -> MuscleGroup:
        return self._index["group"][name]  # type: ignore[return-value]

    @cached_property
    def joint_of_body(self) -> dict[str, Joint]:
        return {j.child.body: j for j in self.joints}

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.coordinates)

    @property
    def dependent_coordinates(self) -> tuple[str, ...]:
        return tuple(c.dependent for c in self.couplers)

    @property
    def independent_coordinates(self) -> tuple[str, ...]:
        """Coordinates that are free variables (not set by a coupler), in
        CoordinateSet order.  Physics and the NLP work in this order."""
        dep = set(self.dependent_coordinates)
        return tuple(c.name for c in self.coordinates if c.name not in dep)

    @property
    def muscle_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.muscles)

    @cached_property
    def _lengths(self) -> frozenset[str]:
        drives: dict[str, set[str]] = {}
        for j in self.joints:
            for ax in j.axes:
                for c in ax.coordinates:
                    drives.setdefault(c, set()).add(ax.kind)
        # gait2392's pelvis translations are "coupled" (a MultiplierFunction
        # wraps their LinearFunction) yet they are metres all the same
        return frozenset(c.name for c in self.coordinates if c.motion_type == "translational"
                         or (c.motion_type == "coupled" and drives.get(c.name) == {"translation"}))

    def is_length(self, name: str) -> bool:
        """Whether coordinate ``name`` is measured in metres: translational,
        or coupled and driving translation axes only.  Everything else is an
        angle (radians) for scaling, tracking and unwrapping."""
        self.coordinate(name)
        return name in self._lengths

    @property
    def total_mass(self) -> float:
        return float(sum(b.mass for b in self.bodies))
