"""The scenario file's tree, as frozen dataclasses read by :func:`ocp.config.from_dict`.

Every key of docs/scenarios.md is a field here; a field's own checks raise
``ValueError`` messages that start with the field's name, which
:func:`~ocp.config.from_dict` reports at that key's line.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

from ..body.changes import (AddedMass, AgeChange, BodyChanges, ExternalForceSpec, GravityChange,
                            MuscleScale, MuscleVolume, SizeChange, SpringSpec)
from ..body.presets import PRESETS
from ..config import did_you_mean
from ..convert.options import ConversionOptions
from ..physics.fatigue.options import MAX_REPETITIONS, FatigueOptions


@dataclass(frozen=True)
class MotionImport:
    """A capture retargeted onto the model first (``ocp motion import``):
    markers (.trc/.c3d) or a skeleton motion (.bvh, or .amc with
    ``skeleton``); the model is sized to the performer (``static``: a static
    marker trial; ``scale: false`` keeps the model as it is)."""
    source: str
    mapping: str | None = None
    skeleton: str | None = None
    static: str | None = None
    scale: bool = True
    mass: float | None = None

    def __post_init__(self):
        if self.mass is not None and not self.mass > 0:
            raise ValueError(f"mass must be a positive number (kg), got {self.mass!r}")
        if self.static is not None and not self.scale:
            raise ValueError("static sizes the model; it cannot go with scale: false")


@dataclass(frozen=True)
class MotionBlock:
    """Exactly one of ``builtin`` (front-kick, side-kick, walk, walk-two-cycles, soccer-kick, soccer-kick-capture), ``file``
    (model coordinates, .mot/.sto) or ``import``; the window ``t0``–``t1``
    (s, the capture's own times), a contact phase file, whether
    coordinates the file lacks are held at their defaults, and ``baseline``:
    the paper's two-pass protocol — the motion first converted on the
    unchanged body, the changed body converting that (ocp.scenario.baseline)."""
    builtin: str | None = None
    file: str | None = None
    import_: MotionImport | None = None
    t0: float | None = None
    t1: float | None = None
    contacts: str | None = None
    fill_missing: bool = False
    baseline: bool = False

    def __post_init__(self):
        given = [k for k in ("builtin", "file", "import_") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of builtin, file or import, got "
                             + (", ".join(k.rstrip("_") for k in given) or "none"))
        if self.t0 is not None and self.t1 is not None and not self.t1 > self.t0:
            raise ValueError(f"t1 must be later than t0, got t0={self.t0:g}, t1={self.t1:g}")

    @property
    def label(self) -> str:
        return self.builtin or self.file or self.import_.source


@dataclass(frozen=True)
class Changes:
    """What is changed about the body (ocp.body.changes; docs/body.md) and
    how its muscles fatigue.  ``preset`` starts from one of the paper's
    bodies (ocp.body.presets); each other key given replaces the preset's."""
    preset: str | None = None
    muscles: tuple[MuscleScale, ...] | None = None
    size: SizeChange | None = None
    age: AgeChange | None = None
    volume: tuple[MuscleVolume, ...] | None = None
    masses: tuple[AddedMass, ...] | None = None
    gravity: GravityChange | None = None
    springs: tuple[SpringSpec, ...] | None = None
    forces: tuple[ExternalForceSpec, ...] | None = None
    fatigue: FatigueOptions | None = None

    def __post_init__(self):
        if self.preset is not None and self.preset not in PRESETS:
            raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {self.preset!r}"
                             + did_you_mean(self.preset, PRESETS))
        self.body()         # the whole change's own bounds (ocp.body.changes: "masses must add ...")

    def body(self) -> BodyChanges:
        """The body changes: the preset's, with every key given replacing its own."""
        base = PRESETS[self.preset] if self.preset else BodyChanges()
        given = {k: getattr(self, k) for k in ("muscles", "size", "age", "volume", "masses",
                                               "gravity", "springs", "forces")
                 if getattr(self, k) is not None}
        return replace(base, **given)


@dataclass(frozen=True)
class Outputs:
    """What the record measures: ``effector`` a contact point or marker of
    the model whose height and speed the ``task`` block of metrics.json
    reports (the kicking toe, e.g. toe_tip_r; null: the foot point that
    rises highest in the capture).  ``figures``: what ``ocp render`` draws
    into the run's ``figures/`` when the run is done (docs/pictures.md):
    none, plots, strobe, animation, report (strobe, animation, plots and
    report.html) or all (also the MP4 and the 3D viewer); a series draws its
    repetitions side by side and the fatigue panels."""
    effector: str | None = None
    figures: Literal["none", "plots", "strobe", "animation", "report", "all"] = "none"


#: A scenario's name is a folder name under results/ (file systems allow 255
#: bytes, and the staging folder ".NAME.partial" needs nine more).
NAME_BYTES = 200


@dataclass(frozen=True)
class Scenario:
    """One scenario: the model (``default``, a name in models/, or a .json
    or .osim path), the motion, the changes, the problem options, and — with
    ``changes.fatigue`` — the number of repetitions and those to report."""
    name: str
    motion: MotionBlock
    model: str = "default"
    description: str = ""
    mode: Literal["convert", "inverse"] = "convert"
    changes: Changes = field(default_factory=Changes)
    options: ConversionOptions = field(default_factory=ConversionOptions)
    external_loads: str | None = None
    points: int | None = None
    lowpass_hz: float | None = None
    repetitions: int | None = None
    report: tuple[int, ...] = ()
    outputs: Outputs = field(default_factory=Outputs)

    def __post_init__(self):
        if not self.name or any(c in self.name for c in "/\\\0") or self.name.startswith("."):
            raise ValueError(f"name must be a plain folder name (no '/', not starting with '.'), "
                             f"got {self.name!r}")
        if len(self.name.encode()) > NAME_BYTES:
            raise ValueError(f"name must be at most {NAME_BYTES} bytes (it names the result folder, "
                             f"with the run's time stamp), got {len(self.name.encode())}")
        if self.motion.baseline and self.mode == "inverse":
            raise ValueError("motion.baseline is for mode: convert (the inverse mode holds the "
                             "captured motion as it is)")
        fatigue = self.changes.fatigue is not None
        if fatigue and self.repetitions is None:
            raise ValueError("repetitions must be given with changes.fatigue (how many times "
                             "the motion is repeated)")
        if self.repetitions is not None:
            if not fatigue:
                raise ValueError("repetitions needs changes.fatigue (a series repeats the motion "
                                 "on a fatiguing body)")
            if not 1 <= self.repetitions <= MAX_REPETITIONS:
                raise ValueError(f"repetitions must be between 1 and {MAX_REPETITIONS}, got {self.repetitions:g}")
        if self.report and not fatigue:
            raise ValueError("report needs changes.fatigue and repetitions")
        bad = [r for r in self.report if not 1 <= r <= (self.repetitions or 0)]
        if bad:
            raise ValueError(f"report must list repetitions between 1 and {self.repetitions}, got {bad[0]}")
        if self.mode == "inverse" and fatigue:
            raise ValueError("mode 'inverse' checks one captured motion; a fatigue series "
                             "converts (mode: convert)")
        if self.mode == "convert" and (self.external_loads is not None or self.points is not None
                                       or self.lowpass_hz is not None):
            raise ValueError("external_loads, points and lowpass_hz belong to mode: inverse")
        if self.points is not None and self.points < 2:
            raise ValueError(f"points must be at least 2, got {self.points}")
        if self.lowpass_hz is not None and not (0 < self.lowpass_hz < float("inf")):
            raise ValueError(f"lowpass_hz must be a cut-off frequency > 0 Hz, got {self.lowpass_hz:g}")

    @property
    def series(self) -> bool:
        return self.changes.fatigue is not None
