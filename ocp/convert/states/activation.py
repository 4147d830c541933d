"""First-order activation dynamics: activation follows an excitation.

De Groote F, Kinney AL, Rao AV, Fregly BJ (2016), Ann Biomed Eng 44:2922 —
the activation dynamics of OpenSim's DeGrooteFregly2016Muscle, which
MocoInverse uses:

    ȧ = ( f / (τ_a (0.5 + 1.5a)) + (1 − f)(0.5 + 1.5a) / τ_d ) · (e − a),
    f = ½ + ½ tanh(b (e − a)),   b = 0.1 (``muscles.activation_smoothing``),

so activation rises with time constant τ_a (0.015 s) scaled by the activation
reached, and falls with τ_d (0.060 s).  The activation is a state in [0, 1];
the excitation e ∈ [0, 1] is its control at every point, and what the effort
goal measures.  The initial activation is free, as in MocoInverse.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .base import State


@dataclass(frozen=True)
class ActivationDynamics(State):
    name = "activation"
    meaning = "muscle activation following excitation (first-order dynamics)"
    drives_muscles = True
    activation_time_s: float = 0.015
    deactivation_time_s: float = 0.060
    smoothing: float = 0.1

    @classmethod
    def from_options(cls, options):
        m = options.muscles
        if m.activation_dynamics != "first-order":
            return None
        return cls(m.activation_time_s, m.deactivation_time_s, m.activation_smoothing)

    def size(self, tr) -> int:
        return tr.layout_counts.nm

    def control_size(self, tr) -> int:
        return tr.layout_counts.nm

    def derivative(self, pt):
        a, e = pt.state(self.name), self.control(pt)
        f = 0.5 + 0.5 * ca.tanh(self.smoothing * (e - a))
        z = 0.5 + 1.5 * a
        return (f / (self.activation_time_s * z) + (1 - f) * z / self.deactivation_time_s) * (e - a)

    def variable_bounds(self, tr, lo, hi) -> None:
        for block in (self.name, f"{self.name}_start", f"{self.name}_control"):
            lo[block][:], hi[block][:] = 0.0, 1.0

    def initial_guess(self, tr) -> dict:
        return {self.name: 0.05, f"{self.name}_start": 0.05, f"{self.name}_control": 0.05}

    def apply(self, pt, inputs: dict) -> dict:
        return dict(inputs, a=pt.state(self.name))

    def label(self, tr, i: int) -> str:
        return tr.model.muscles[i].name

    def tables(self, tr, values) -> dict:
        return {}     # the run folder's activations.sto is this state
