"""What a run is asked to do, as typed, frozen data."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..body.changes import BodyChanges
from ..convert.options import ConversionOptions
from ..convert.solve import INVERSE_OPTIONS
from ..model.types import Model
from ..physics.fatigue.options import FatigueOptions
from ..motion.source import MotionSpec
from ..motion.tables.loads import ExternalLoads


@dataclass(frozen=True)
class ConvertJob:
    """Convert ``motion`` (captured by the body ``model``) into one the body
    changed by ``body`` can perform.  ``model_source`` says where the model
    came from (for the record)."""
    model: Model
    motion: MotionSpec
    options: ConversionOptions = field(default_factory=ConversionOptions)
    body: BodyChanges = field(default_factory=BodyChanges)
    name: str | None = None
    model_source: str = ""
    effector: str | None = None     # the task block's effector point (None: the highest-rising foot point)


@dataclass(frozen=True)
class InverseJob:
    """Check a captured motion: muscle forces and reserves with the
    kinematics held.  The ground acts through ``external_loads`` (measured)
    or at the contact phases of the motion (a built-in motion's own, or a
    contact file), not both; ``points`` evaluation points (default: the
    frames).  ``external_loads`` may be the path of an OpenSim ExternalLoads
    file, read when the job runs."""
    model: Model
    motion: MotionSpec
    options: ConversionOptions = field(default_factory=lambda: INVERSE_OPTIONS)
    external_loads: ExternalLoads | str | None = None      # loads, or an ExternalLoads .xml
    points: int | None = None
    body: BodyChanges = field(default_factory=BodyChanges)
    lowpass_hz: float | None = None   # the coordinates low-pass filtered first (OpenSim's ID filter)
    name: str | None = None
    model_source: str = ""


@dataclass(frozen=True)
class SeriesJob:
    """Perform ``convert`` ``repetitions`` times in a row, each muscle
    fatiguing (``fatigue``) over every solved repetition's activations and
    the rest after it; each repetition is re-solved with the force scales
    the fatigue leaves (see :func:`ocp.study.series.run_series`).
    ``report`` names the repetitions (1-based) whose full run folders are
    kept (default: the first and the last)."""
    convert: ConvertJob
    fatigue: FatigueOptions
    repetitions: int                       # >= 1
    report: tuple[int, ...] = ()
    name: str | None = None
