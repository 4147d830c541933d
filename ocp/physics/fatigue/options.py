"""Fatigue settings as one frozen options object, and the model registry.

Options come from YAML through :func:`ocp.config.from_dict` (an unknown key
or a wrong type is a one-line error naming the key and line); the checks
below raise ``ValueError`` messages that start with the key, which
``from_dict`` reports with the file and the options' key path.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from .base import FatigueModel, check_fraction, check_positive
from .giat import GiatModel
from .parameters import GIAT_SETS, THREE_COMPARTMENT_SETS, lookup
from .three_compartment import ThreeCompartmentModel

MODELS: dict[str, type[FatigueModel]] = {"giat": GiatModel, "3cc-r": ThreeCompartmentModel}
PARAMETER_SETS = {"giat": GIAT_SETS, "3cc-r": THREE_COMPARTMENT_SETS}


def fatigue_model(name: str, **settings) -> FatigueModel:
    """The fatigue model ``name`` ("giat" or "3cc-r") with its settings
    (see :class:`GiatModel`, :class:`ThreeCompartmentModel`)."""
    if name not in MODELS:
        raise ValueError(f"unknown fatigue model {name!r}; known: {', '.join(MODELS)}")
    return MODELS[name](**settings)


DEFAULT_THRESHOLD = 0.5
#: A series' repetitions at most (50 in the paper; 10 000 take about 1.5 h on 2 cores).
MAX_REPETITIONS = 10_000
DEFAULT_REST_ACTIVATION = 0.02


@dataclass(frozen=True)
class FatigueOptions:
    """How muscles fatigue (see docs/fatigue.md).

    model: "giat" (the paper's pH model) or "3cc-r" (Xia & Frey Law's
        three compartments with the rest multiplier of Looft et al.).
    parameter_set: a published set by name (null: the model's default —
        "giat1993" for Giat, "general" for 3CC-r; 3CC-r has ankle, knee,
        trunk, shoulder, elbow, hand, general).
    threshold: Giat: a muscle fatigues while its activation is above this,
        recovers below (the paper: 0.5); in (0, 1).
    rest_activation: 3CC-r: at or below this activation a muscle rests and
        recovers r times faster; in [0, 1).
    rest_s: rest between repetitions, s.
    sharpness: steepness of the smooth switches of the state law used
        inside an optimisation, per unit activation.
    """
    model: Literal["giat", "3cc-r"] = "giat"
    parameter_set: str | None = None
    threshold: float = DEFAULT_THRESHOLD
    rest_activation: float = DEFAULT_REST_ACTIVATION
    rest_s: float = 0.0
    sharpness: float = 200.0

    def __post_init__(self):
        check_fraction("threshold", self.threshold)
        check_fraction("rest_activation", self.rest_activation, open_low=False)
        check_positive("sharpness", self.sharpness)
        if not (math.isfinite(self.rest_s) and self.rest_s >= 0):
            raise ValueError(f"rest_s must be a finite number ≥ 0, got {self.rest_s!r}")
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {', '.join(MODELS)}, got {self.model!r}")
        # A key of the other model would be dropped without a word.
        if self.model != "giat" and self.threshold != DEFAULT_THRESHOLD:
            raise ValueError(f"threshold is the giat model's; {self.model} rests at or below "
                             "rest_activation instead")
        if self.model != "3cc-r" and self.rest_activation != DEFAULT_REST_ACTIVATION:
            raise ValueError(f"rest_activation is the 3cc-r model's; {self.model} fatigues above "
                             "threshold instead")
        if self.parameter_set is not None:
            lookup(PARAMETER_SETS[self.model], self.parameter_set, self.model)

    def build(self) -> FatigueModel:
        """The model these options describe."""
        settings = {"sharpness": self.sharpness}
        if self.parameter_set is not None:
            settings["parameter_set"] = self.parameter_set
        if self.model == "giat":
            settings["threshold"] = self.threshold
        else:
            settings["rest_activation"] = self.rest_activation
        return fatigue_model(self.model, **settings)


@dataclass(frozen=True)
class MotionFatigueOptions(FatigueOptions):
    """Fatigue inside one motion, as a state of the NLP (the conversion
    options' ``fatigue`` section; ocp.convert.states.fatigue).  The model's
    keys are :class:`FatigueOptions`'; ``rest_s`` belongs to a series and
    must stay 0 here.

    muscles: selectors (names, groups, globs; ocp.body.selectors) of the
        muscles that carry a fatigue state; empty: every muscle.
    initial: the state at the motion's start: null for rested, or the
        model's state variables (Giat: [pH]; 3CC-r: [active, fatigued]) for
        every chosen muscle, or all of them muscle by muscle (state-major:
        the first variable of each chosen muscle, then the second, ...).
    time_scale: fatigue's clock runs this many times faster than the
        motion's (1: as the model says); > 1 lets a short capture stand for a
        long effort, e.g. 20 for a 1.5 s kick held as 30 s of work; 1 … 1000.
    """
    muscles: str | tuple[str, ...] = ()     # a selector or a list of them, as changes.muscles[].select
    initial: tuple[float, ...] | None = None
    time_scale: float = 1.0

    def __post_init__(self):
        super().__post_init__()
        if isinstance(self.muscles, str):
            object.__setattr__(self, "muscles", (self.muscles,))
        if self.rest_s != 0:
            raise ValueError("rest_s is the rest between repetitions of a series; inside one motion "
                             f"it must be 0, got {self.rest_s!r}")
        if not (math.isfinite(self.time_scale) and 1.0 <= self.time_scale <= 1000.0):
            raise ValueError(f"time_scale must be between 1 and 1000, got {self.time_scale!r}")
        if any(not isinstance(m, str) or not m for m in self.muscles):
            raise ValueError(f"muscles must be a list of muscle names, groups or globs, got {list(self.muscles)!r}")
        if self.initial is not None:
            model = self.build()
            values = list(self.initial)
            if not values or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                                 for v in values):
                raise ValueError(f"initial must be null (rested) or a list of numbers, got {values!r}")
            if len(values) % model.n_states:
                raise ValueError(f"initial must hold the {model.n_states} state variable(s) "
                                 f"({', '.join(model.state_names)}), for all muscles or for each, "
                                 f"got {len(values)} numbers")
            lo, hi = model.bounds()
            per_state = [values[i * len(values) // model.n_states:(i + 1) * len(values) // model.n_states]
                         for i in range(model.n_states)]
            for name, v, a, b in zip(model.state_names, per_state, lo, hi):
                if min(v) < a or max(v) > b:
                    raise ValueError(f"initial {name} must lie in [{a:.6g}, {b:.6g}] (the {model.name} "
                                     f"state's range), got {v!r}")
