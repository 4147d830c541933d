"""Every setting of a conversion, as one frozen tree (see docs/conversion.md).

Options come from YAML through :func:`ocp.config.from_dict`, so an unknown
key or a wrong type is a one-line error naming the key; the resolved tree is
written next to every result.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

from ..config import from_dict, load_yaml, to_dict
from ..errors import ScenarioError
from ..motion.contacts import ContactDetection
from ..physics.fatigue.options import MotionFatigueOptions
from .goals import GOALS


#: Upper bounds that keep a typo from running for minutes or from making the
#: NLP meaningless (the ranges are listed in docs/conversion.md, "Option ranges").
MAX_WEIGHT = 1e12
#: weights.ends of a motion cut from a longer clip (weights.ends None); the
#: trade-off between the seams and tracking is measured in docs/export.md
WINDOW_ENDS = 3.0
MAX_SPANS = 2000
MIN_KNOT_SPACING_S, MAX_KNOT_SPACING_S = 0.005, 10.0
MAX_ITERATIONS = 100_000
MIN_TOLERANCE = 1e-14
MAX_TIME_CAP_S = 86_400.0


def _finite(**values: float) -> None:
    for name, v in values.items():
        if not math.isfinite(v):
            raise ValueError(f"{name} must be a finite number")


def _within(name: str, value, lo, hi, unit: str = "") -> None:
    """lo ≤ value ≤ hi, else a one-line ValueError naming the range."""
    if not lo <= value <= hi:
        shown = str(value) if isinstance(value, int) else f"{value:g}"
        raise ValueError(f"{name} is {shown}{unit}; expected {lo:g} … {hi:g}{unit}")


@dataclass(frozen=True)
class Weights:
    """Objective weights, applied to scaled, dimensionless terms.

    residual: ∫‖τ_ext‖² + ‖s‖² dt — the paper's J (eq. 9), τ scaled by body
        weight × height; it must dominate so that the result is feasible.
    tracking: ∫‖q − q_capture‖² ds, angles in rad, translations in m / 0.1 m.
    effort: ∫ mean activation² ds — resolves muscle redundancy.
    actuator: ∫ mean (coordinate actuator control)² ds.
    contact: ∫ mean (ground reaction / body weight)² ds over the contact
        points — picks one distribution of the ground reaction among the
        points of a foot (otherwise free, which leaves the NLP singular).
    footprint: ∫ (drift of contact points in contact from their footprints
        / 1 cm)² ds, between the points where footprints are hard constraints.
        None (the default): ``goals.footprint.MOTION_FOOTPRINT``, and
        ``CAPTURE_FOOTPRINT`` for the phases of a captured file, whose
        footprints (each point's own mid-phase position) a real foot never
        meets all at once.
    duration: (T / T_capture − 1)² — keeps the duration near the captured one
        unless feasibility needs otherwise (tracking objective only).
    ends: ‖q − q_capture‖² at the motion's first and last instants (the
        capture's sampled frames there; units as tracking) — a window
        spliced back into its clip meets it at its seams.  None (the
        default): WINDOW_ENDS for a motion cut from a longer clip (its
        import recorded the window, or --t0/--t1 cut it from its file),
        0 otherwise; a whole motion keeps its ends free, as the paper's
        fatigued kick ends lower.

    Every weight is in 0 … 1e12.
    """
    residual: float = 1.0e6
    tracking: float = 1.0
    effort: float = 1.0e-5
    actuator: float = 1.0e-3
    contact: float = 1.0e-3
    footprint: float | None = None
    duration: float = 1.0
    ends: float | None = None

    def __post_init__(self):
        for name in ("residual", "tracking", "effort", "actuator", "contact", "footprint", "duration", "ends"):
            if name in ("ends", "footprint") and getattr(self, name) is None:
                continue
            _finite(**{f"weight '{name}'": getattr(self, name)})
            _within(f"weight '{name}'", getattr(self, name), 0.0, MAX_WEIGHT)


@dataclass(frozen=True)
class TranscriptionOptions:
    """How the motion becomes finite-dimensional.

    n_spans: B-spline spans of every coordinate (None: duration divided by
        knot_spacing_s, at least 4). points_per_span: Gauss–Legendre
        collocation points per span. duration_bounds: the duration T may vary within these factors
        of the captured duration (equal factors fix T).

    Ranges: n_spans 1 … 2000; knot_spacing_s 0.005 … 10 s; points_per_span
    1 … 6; duration_bounds 0.1 ≤ low ≤ 1 ≤ high ≤ 10.
    """
    n_spans: int | None = None
    knot_spacing_s: float = 0.08
    points_per_span: int = 2
    duration_bounds: tuple[float, float] = (0.8, 1.25)
    muscle_paths: Literal["polynomial", "geometric"] = "polynomial"

    def __post_init__(self):
        _finite(knot_spacing_s=self.knot_spacing_s, duration_bounds=sum(self.duration_bounds))
        if self.n_spans is not None:
            _within("n_spans", self.n_spans, 1, MAX_SPANS)
        _within("knot_spacing_s", self.knot_spacing_s, MIN_KNOT_SPACING_S, MAX_KNOT_SPACING_S, " s")
        if not 1 <= self.points_per_span <= 6:
            raise ValueError("points_per_span must be between 1 and 6")
        lo, hi = self.duration_bounds
        if not 0.1 <= lo <= 1 <= hi <= 10:
            raise ValueError(f"duration_bounds [{lo:g}, {hi:g}] must satisfy 0.1 ≤ low ≤ 1 ≤ high ≤ 10")


@dataclass(frozen=True)
class MuscleOptions:
    """The Hill muscle's options (ocp.physics.hill.HillSettings): keep the
    passive fibre force, and the width scale of the active force–length
    curve.  ``ocp inverse`` uses Moco's MocoInverse settings for gait data
    (passive off, width 1.5) unless told otherwise.

    active_width_scale: 0 < scale ≤ 10.
    activation_dynamics: "none" (activation is a free variable at every
        point, the paper's way) or "first-order" (activation a state that
        follows an excitation with ``activation_time_s`` and
        ``deactivation_time_s``, each 0.0001…10 s, De Groote et al. 2016 — the
        model MocoInverse uses; the effort goal then measures excitations).
    activation_smoothing: b of the smooth switch between the activation and
        deactivation rates, ½ + ½ tanh(b (e − a)), 0.001…1e6.  0.1 as De Groote
        et al. published it and OpenSim's DeGrooteFregly2016Muscle (what
        MocoInverse uses) defaults to — it mixes the two rates almost evenly;
        OpenSim recommends 10 for rates closer to the time constants, at the
        cost of a sharply nonlinear switch (measured: on the Moco 3D example
        IPOPT finds the optimum but then wanders, 60+ iterations without
        meeting the tolerance, against 20 iterations with 0.1).
    """
    passive: bool = True
    active_width_scale: float = 1.0
    activation_dynamics: Literal["none", "first-order"] = "none"
    activation_time_s: float = 0.015
    deactivation_time_s: float = 0.060
    activation_smoothing: float = 0.1

    def __post_init__(self):
        _finite(active_width_scale=self.active_width_scale, activation_time_s=self.activation_time_s,
                deactivation_time_s=self.deactivation_time_s)
        if not 0 < self.active_width_scale <= 10:
            raise ValueError(f"active_width_scale is {self.active_width_scale:g}; expected "
                             "0 < scale ≤ 10")
        if not 1e-3 <= self.activation_smoothing <= 1e6:
            raise ValueError("activation_smoothing must be between 0.001 and 1e6")
        for name in ("activation_time_s", "deactivation_time_s"):
            if not 1e-4 <= getattr(self, name) <= 10.0:
                raise ValueError(f"{name} must be between 0.0001 and 10 s")


@dataclass(frozen=True)
class ContactOptions:
    """Ground contact: μ of the friction pyramid, and the footprints: "fixed"
    where the capture put them (the paper's constraint; hard constraints once
    per span plus the footprint penalty), "free" (each phase's footprint a
    variable on the ground: x and z free, its height its own; held once per
    span, the penalty measuring the drift from it and ground clearance
    keeping the point out of the floor in between), or "penalty" (only the penalty — what the paper's BFGS
    can do, so the two methods can be compared on one objective).  These
    hold a built-in motion's own phases; ``detected_footprints`` holds the
    phases of a captured file — detected, or given in a ``--contacts`` file
    (whose footprints, where it gives them, are the targets) — "penalty" by
    default: each point's footprint is where it is at the
    middle of its own phase, so the footprints of one rigid foot come from
    different frames and a support foot pivots or slides on real captures —
    pinned, they contradict each other (the Bandai kick went into IPOPT's
    restoration phase and stayed there); with the penalty every contact
    point is also kept out of the floor (ground clearance at all points).

    ground_height_m: height of the ground plane (y, +Y up).
    ground_clearance: keep every contact point of the model that is off the
        ground at or above the plane (plus ``clearance_m``) at every
        collocation point — no penetration.
    floor: where a captured file's feet meet the ground
        (:mod:`ocp.motion.contacts`): "capture" (default) measures the
        capture's floor on the body — the feet at rest — and moves the
        motion vertically onto the plane; "plane" takes the heights as they
        are (contacts are then detected relative to the capture's floor).
    floor_tolerance_m: a capture whose floor lies farther than this from
        the plane does not touch the ground (a floating body): an error,
        unless ``airborne``.
    airborne: the motion has no ground contact at all (a jump's flight, a
        swimmer): no contact phases are detected and none is required.
    detection_height_m, detection_speed_m_s: a contact point is on the
        ground when lower than this above the floor and slower than this
        (relative to a treadmill's belt, which is estimated).
    detection_slide_m: a detected phase whose point travels farther than
        this from its footprint slides: only its height is held
        (:mod:`ocp.motion.contacts`; a large value holds every footprint).

    Ranges: friction 0 < μ ≤ 10; ground_height_m within ±10 m; clearance_m
    0 … 0.5 m.
    """
    friction: float = 0.8
    footprints: Literal["fixed", "free", "penalty"] = "fixed"
    detected_footprints: Literal["fixed", "free", "penalty"] = "penalty"
    ground_height_m: float = 0.0
    ground_clearance: bool = True
    clearance_m: float = 0.0
    floor: Literal["capture", "plane"] = "capture"
    floor_tolerance_m: float = 0.10
    airborne: bool = False
    detection_height_m: float = 0.02
    detection_speed_m_s: float = 0.15
    detection_slide_m: float = 0.03

    def __post_init__(self):
        _finite(friction=self.friction, ground_height_m=self.ground_height_m, clearance_m=self.clearance_m)
        if not 0 < self.friction <= 10:
            raise ValueError(f"friction is {self.friction:g}; expected 0 < μ ≤ 10")
        if not 0.0 <= self.clearance_m <= 0.5:
            raise ValueError("clearance_m must be between 0 and 0.5 m")
        if abs(self.ground_height_m) > 10.0:
            raise ValueError("ground_height_m must be within ±10 m")
        _finite(floor_tolerance_m=self.floor_tolerance_m, detection_height_m=self.detection_height_m,
                detection_speed_m_s=self.detection_speed_m_s)
        if not 0.0 < self.floor_tolerance_m <= 2.0:
            raise ValueError("floor_tolerance_m must be more than 0 and at most 2 m")
        if not 0.0 < self.detection_height_m <= 0.2:
            raise ValueError("detection_height_m must be more than 0 and at most 0.2 m")
        if not 0.0 < self.detection_speed_m_s <= 2.0:
            raise ValueError("detection_speed_m_s must be more than 0 and at most 2 m/s")
        _finite(detection_slide_m=self.detection_slide_m)
        if not 0.0 < self.detection_slide_m <= 10.0:
            raise ValueError("detection_slide_m must be more than 0 and at most 10 m")

    def slides(self, phase) -> bool:
        """Whether ``phase`` slides as solved: free footprints are variables
        held still, so nothing slides there."""
        return phase.slides and self.footprints != "free"

    def for_detected(self) -> "ContactOptions":
        """These options for phases detected in a capture."""
        return replace(self, footprints=self.detected_footprints)

    def detection(self) -> ContactDetection:
        """The motion layer's ground and contact-detection settings."""
        return ContactDetection(height_m=self.detection_height_m, speed_m_s=self.detection_speed_m_s,
                                ground_height_m=self.ground_height_m,
                                floor_tolerance_m=self.floor_tolerance_m, airborne=self.airborne,
                                slide_m=self.detection_slide_m)


@dataclass(frozen=True)
class SolverOptions:
    """method "ipopt" (one symbolic NLP) or "bfgs" (the paper's method).

    hessian: "auto" (the default): "gauss-newton" for the tracking
        objective, continued by "exact" from its last point and multipliers
        when that solve does not converge; "exact" for the paper objective.
        Gauss–Newton's Hessian costs about a tenth of the exact one's, an
        iteration about half, and on the real captures measured it took
        about as many iterations; it converges only linearly where the
        dynamics' multipliers are large (docs/conversion.md, "Solve").  Or
        "exact" (second derivatives of the SX graph), "limited-memory"
        (IPOPT's L-BFGS), or "gauss-newton" alone: the exact Hessian of the
        objective and of the footprint rows, without the curvature of the
        dynamics rows.  It changes the Hessian only, not the NLP: a point it
        converges to satisfies the same KKT conditions.  Leaving out the
        dynamics' curvature (which makes the exact Hessian strongly
        indefinite away from a feasible motion) makes a point's block 15×
        cheaper (30k against 450k SX instructions on the default model); the
        dynamics multipliers ∂φ/∂τ_ext do not vanish in general (on an
        impossible motion they tend to the shadow price of what cannot be
        done), so the iterates differ from the exact Hessian's.  Tracking
        objective only (the paper objective has no curvature in the motion
        of its own).
    jit: compile the NLP functions to C with the system compiler.  Off by
        default: on the 92-muscle default model one point's Hessian block
        (~450k SX instructions) takes about 4 minutes to compile at -O1 for a
        1.9× faster evaluation, which a single conversion never pays back.
    compiled: compile the expensive per-point blocks (the constraint
        Jacobian and the exact Hessian) to C at -O0 and
        keep them in an on-disk cache under a key of their content
        (ocp.numerics.compiled; $OCP_CACHE_DIR), so that the compiling —
        60–70 s on the default model, once per model, motion fit and
        problem shape — is paid once and later runs, and every repetition
        of a series, load them.  Needs a C compiler.  Measured in
        docs/compiled.md.
    time_cap_s: wall-time limit of each solve (BFGS baseline and IPOPT
        alike; a conversion's initial inverse solve and its full solve each
        get it).
    linear_solver: IPOPT's linear solver, "mumps" or "spral" (both ship
        with CasADi).

    Ranges: max_iterations 1 … 100000; tolerance 1e-14 … 1; time_cap_s
    0 < cap ≤ 86400 s (a day); print_level 0 … 12.
    """
    method: Literal["ipopt", "bfgs"] = "ipopt"
    hessian: Literal["auto", "exact", "limited-memory", "gauss-newton"] = "auto"
    max_iterations: int = 500
    tolerance: float = 1e-6
    jit: bool = False
    compiled: bool = False
    time_cap_s: float = 600.0
    print_level: int = 0
    linear_solver: Literal["mumps", "spral"] = "mumps"
    bfgs_gradient: Literal["envelope", "finite-difference"] = "envelope"

    def __post_init__(self):
        _finite(tolerance=self.tolerance, time_cap_s=self.time_cap_s)
        _within("max_iterations", self.max_iterations, 1, MAX_ITERATIONS)
        _within("tolerance", self.tolerance, MIN_TOLERANCE, 1.0)
        if not 0 < self.time_cap_s <= MAX_TIME_CAP_S:
            raise ValueError(f"time_cap_s is {self.time_cap_s:g} s; expected 0 < cap ≤ "
                             f"{MAX_TIME_CAP_S:g} s")
        if not 0 <= self.print_level <= 12:
            raise ValueError("print_level must be between 0 and 12")


@dataclass(frozen=True)
class ConversionOptions:
    """objective "tracking" (J dominant + tracking + effort) or "paper" (J
    only, starting from the capture, with the contact and footprint
    regularisers at their tracking-objective sizes relative to J): presets
    that expand into goal lists (:mod:`ocp.convert.goals.presets`).
    ``goals`` adds goals by name, or changes a preset goal's weight, e.g.
    ``goals: {effort: 1.0e-3}`` beside the paper's J.  ``fatigue`` (null:
    none) makes the chosen muscles fatigue while the motion runs, a state of
    the NLP that scales their maximum force (ocp.convert.states.fatigue;
    docs/fatigue.md, "Fatigue inside the motion")."""
    objective: Literal["tracking", "paper"] = "tracking"
    weights: Weights = field(default_factory=Weights)
    transcription: TranscriptionOptions = field(default_factory=TranscriptionOptions)
    contact: ContactOptions = field(default_factory=ContactOptions)
    muscles: MuscleOptions = field(default_factory=MuscleOptions)
    solver: SolverOptions = field(default_factory=SolverOptions)
    goals: dict[str, float] = field(default_factory=dict)
    fatigue: MotionFatigueOptions | None = None

    @property
    def first_hessian(self) -> str:
        """The Hessian a solve starts with: ``solver.hessian``, with "auto"
        resolved by the objective (Gauss–Newton needs the tracking terms'
        curvature)."""
        return resolved_hessian(self.solver.hessian, self.objective)

    def __post_init__(self):
        for name, weight in self.goals.items():
            if name not in GOALS:
                raise ValueError(f"unknown goal '{name}'; expected one of: {', '.join(GOALS)}")
            _finite(**{f"goal '{name}'": weight})
            _within(f"goal '{name}'", weight, 0.0, MAX_WEIGHT)
        if self.objective == "paper" and self.weights.residual <= 0:
            raise ValueError("the paper objective needs weights.residual > 0")
        if self.solver.hessian == "gauss-newton" and self.objective == "paper":
            raise ValueError("solver.hessian 'gauss-newton' needs objective: tracking (the paper "
                             "objective gives the motion no curvature of its own)")
        if self.solver.method == "bfgs" and self.objective != "paper":
            raise ValueError("solver.method 'bfgs' (the paper's method) minimises the paper objective: "
                             "set objective: paper")


def resolved_hessian(hessian: str, objective: str) -> str:
    """``hessian`` with "auto" resolved: Gauss–Newton on the tracking
    objective, exact on the paper's."""
    if hessian != "auto":
        return hessian
    return "gauss-newton" if objective == "tracking" else "exact"


def load_options(path, *, defaults: ConversionOptions | None = None) -> ConversionOptions:
    """Conversion options from a YAML file (any subset of the tree; unknown
    keys and wrong types are one-line errors naming the key and line).
    What the file leaves out comes from ``defaults`` (key by key, at every
    depth), else from the dataclass defaults."""
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ScenarioError("expected a mapping of conversion options at the top level", source=path)
    if not data:
        raise ScenarioError("is empty: give at least one option (e.g. 'objective: paper'), or "
                            "leave out --options for the defaults", source=path)
    if defaults is not None:
        _fill_missing(data, to_dict(defaults))
    return from_dict(ConversionOptions, data, source=path)


def _fill_missing(data: dict, defaults: dict) -> None:
    """Insert ``defaults``' keys that ``data`` lacks, in place (so the
    file's own keys keep their line numbers)."""
    for key, value in defaults.items():
        if key not in data:
            data[key] = value
        elif isinstance(data[key], dict) and isinstance(value, dict):
            _fill_missing(data[key], value)
