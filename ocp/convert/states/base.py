"""What a state along the motion is: a quantity carried through the motion.

A state is carried by its values and its rates (time derivatives) at the
collocation points, and, where it has one, a control at every point; the
quadrature rows of :mod:`.quadrature` integrate the rates.  It declares:

* ``size`` (values per state, e.g. one per muscle) and ``control_size``;
* ``derivative(pt)`` — its time derivative from the point's quantities (its
  own value ``pt.state(name)`` and control ``pt.state(name + "_control")``
  among them), a CasADi expression; the transcription adds the point rows
  ``rate − derivative = 0`` (:class:`StateDynamics`);
* ``variable_bounds`` — bounds of its values (at the points and the span
  boundaries) and controls, and its initial value (:func:`clamp_start`);
* ``initial_guess`` — starting values of its blocks;
* ``apply(pt, inputs)`` — how it enters the physics: the inputs of
  :class:`ocp.convert.pointwise.PointPhysics` (activation dynamics sets the
  muscles' activation ``a``, fatigue scales the force ``scale``).

A state whose ``drives_muscles`` is true replaces the per-point activation
variables; its control is what the effort goal measures.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from ..constraints.base import GlobalConstraint, PointConstraint
from .quadrature import Quadrature


@dataclass(frozen=True)
class State:
    name: ClassVar[str] = ""
    meaning: ClassVar[str] = ""
    drives_muscles: ClassVar[bool] = False

    @property
    def row_scale(self) -> float:
        """The factor on the state's dynamics rows (rate − derivative), so
        that they are of the state's own order whatever its clock."""
        return 1.0

    @classmethod
    def from_options(cls, options) -> "State | None":
        """The state as ``options`` (ConversionOptions) set it, or None."""
        return None

    def for_transcription(self, tr) -> "State":
        """The state bound to the transcription ``tr`` — e.g. with the model's
        muscles its selectors name resolved — before any point is made."""
        return self

    def size(self, tr) -> int:
        raise NotImplementedError

    def control_size(self, tr) -> int:
        return 0

    def derivative(self, pt) -> ca.SX:
        raise NotImplementedError

    def control(self, pt):
        return pt.state(f"{self.name}_control")

    def variable_bounds(self, tr, lo: dict, hi: dict) -> None:
        """Tighten the bounds of the state's blocks in place: ``lo[name]``
        (values at the points), ``lo[name + "_start"]`` (at the span
        boundaries; empty on a uniform mesh), ``lo[name + "_control"]``."""

    def initial_guess(self, tr) -> dict:
        return {}

    def apply(self, pt, inputs: dict) -> dict:
        return inputs

    def label(self, tr, i: int) -> str:
        return f"{self.name}[{i}]"

    def tables(self, tr, values) -> dict[str, tuple[tuple[str, ...], np.ndarray]]:
        """What a run folder shows of the state: table name → (column labels,
        values (N, columns)) at the points; written as ``<name>.sto``."""
        values = np.asarray(values, float).reshape(tr.N, -1)
        return {self.name: (tuple(self.label(tr, i) for i in range(values.shape[1])), values)}


@dataclass(frozen=True)
class StateDynamics(PointConstraint):
    """rate − derivative = 0 at every point, for one state."""
    state: State = None
    meaning = "a state's time derivative equals its dynamics"

    @property
    def name(self) -> str:          # one constraint per state, named for it
        return f"state_{self.state.name}"

    def size(self, tr) -> int:
        return self.state.size(tr)

    def rows(self, pt):
        return self.state.row_scale * (pt.state(f"{self.state.name}_rate") - self.state.derivative(pt))

    def row_label(self, tr, i: int) -> str:
        return self.state.label(tr, i)


@dataclass(frozen=True)
class StateQuadrature(GlobalConstraint):
    """The quadrature rows of one state (:mod:`.quadrature`)."""
    state: State = None
    meaning = "a state's values are the integral of its rates"

    @property
    def name(self) -> str:
        return f"quadrature_{self.state.name}"

    def size(self, tr) -> int:
        return Quadrature.of(tr).n_rows(self.state.size(tr))

    def rows(self, tr, parts):
        n = self.state.name
        return Quadrature.of(tr).rows(parts[n], parts[f"{n}_rate"], parts[f"{n}_start"],
                                      tr.T_capture * parts["T"])


def clamp_start(lo: dict, hi: dict, name: str, value) -> None:
    """Fix a state's initial value: its first span boundary (Gauss points)
    or its value at the first point (a uniform mesh, which starts at s = 0)."""
    block = f"{name}_start" if lo[f"{name}_start"].size else name
    v = np.broadcast_to(np.asarray(value, float), lo[block][:, 0].shape)
    lo[block][:, 0] = v
    hi[block][:, 0] = v
