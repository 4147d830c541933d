"""Muscle fatigue: per-muscle state laws that scale the contractile element's
maximum force (see docs/fatigue.md).

* :class:`GiatModel` — the paper's appendix (Giat et al. 1993): one pH state.
* :class:`ThreeCompartmentModel` — 3CC-r (Xia & Frey Law 2008; Looft et al.
  2018): active and fatigued fractions of the motor units.

Both implement :class:`FatigueModel`: a smooth CasADi state law for an
optimal-control problem, the exact law integrated over a solved motion's
activations (:meth:`FatigueModel.advance`, :meth:`FatigueModel.rest`), and
the force scale.  :func:`fatigue_model` and :class:`FatigueOptions` pick one
by name.
"""
from .base import FatigueModel, smooth_relu, smooth_step
from .giat import GiatModel
from .options import MODELS, PARAMETER_SETS, FatigueOptions, MotionFatigueOptions, fatigue_model
from .parameters import (GIAT_SETS, THREE_COMPARTMENT_SETS, GiatParameters,
                         ThreeCompartmentParameters)
from .three_compartment import ThreeCompartmentModel

__all__ = ["FatigueModel", "GiatModel", "ThreeCompartmentModel", "FatigueOptions", "MotionFatigueOptions",
           "fatigue_model",
           "MODELS", "PARAMETER_SETS", "GIAT_SETS", "THREE_COMPARTMENT_SETS", "GiatParameters",
           "ThreeCompartmentParameters", "smooth_step", "smooth_relu"]
