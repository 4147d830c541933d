"""Muscle fatigue while the motion runs: a state of the NLP.

The series (ocp.study.series) integrates fatigue between repetitions, over
each solved motion's activations, as the paper does; within a repetition
the force scales are constant.  This state lets a long motion fatigue while
it runs: each chosen muscle carries its fatigue model's state (Giat: pH;
3CC-r: the active and fatigued fractions) at every collocation point, the
quadrature rows integrate it, and its time derivative is the model's own
smooth state law, :meth:`~ocp.physics.fatigue.FatigueModel.derivative` —
the one copy of the law, the same one whose exact form
:meth:`~ocp.physics.fatigue.FatigueModel.advance` integrates between
repetitions — driven by the point's muscle activation (after activation
dynamics, when that is on).

The switches are smooth so that IPOPT can use exact Hessians: the phase is
σ_k(a − threshold) = ½ (1 + tanh(k (a − threshold)/2)) with k = the
options' ``sharpness`` (200 per unit activation by default: the switch is
complete within ±4/k = ±0.02 of activation), the clamps at the ends of the
tanh domains x σ(x / 1e-4) (docs/fatigue.md, "Smooth form").  Tested: the
in-NLP end state tends to the exact switched law's as k grows.

``apply`` multiplies the chosen muscles' maximum-force scale (the NLP's
parameter: the body changes' scale) by the model's normalised force
``force_scale(state)``, so ``F_T = F0 (scale · f^N · a f_L f_V + f_PE) cos α``.
The initial state is fixed: rested, or the options' ``initial`` (e.g. the
state a series carried in); the rest of the motion follows from the law.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import casadi as ca
import numpy as np

from ...body.selectors import select_all
from ...errors import ScenarioError
from ...physics.fatigue import FatigueModel, MotionFatigueOptions
from .base import State, clamp_start


@dataclass(frozen=True)
class FatigueState(State):
    name = "fatigue"
    meaning = "muscle fatigue state along the motion (scales the maximum force)"
    options: MotionFatigueOptions = None
    indices: tuple[int, ...] | None = None     # the chosen muscles (for_transcription)

    @classmethod
    def from_options(cls, options):
        return None if options.fatigue is None else cls(options.fatigue)

    def for_transcription(self, tr) -> "FatigueState":
        return replace(self, indices=self.muscles(tr))

    @cached_property
    def model(self) -> FatigueModel:
        return self.options.build()

    # ------------------------------------------------------------------ which muscles
    def muscles(self, tr) -> tuple[int, ...]:
        """Indices of the chosen muscles in the model's order."""
        return self.indices if self.indices is not None else self.chosen(tr.model)

    def chosen(self, model) -> tuple[int, ...]:
        names = model.muscle_names
        if not self.options.muscles:
            return tuple(range(len(names)))
        picked = set(select_all(model, self.options.muscles, where="fatigue.muscles"))
        return tuple(i for i, n in enumerate(names) if n in picked)

    def check(self, model) -> None:
        """The options' checks that need the model (ConversionProblem.checked,
        before anything is built): the selectors match, ``initial`` fits."""
        self._initial(len(self.chosen(model)), source=model.name)

    def size(self, tr) -> int:
        return self.model.n_states * len(self.muscles(tr))

    def initial_state(self, tr) -> np.ndarray:
        """The state at the motion's start, ``(n_states, n_chosen)``."""
        return self._initial(len(self.muscles(tr)))

    def _initial(self, m: int, source=None) -> np.ndarray:
        k = self.model.n_states
        if self.options.initial is None:
            return self.model.initial_state(m)
        v = np.asarray(self.options.initial, float)
        if v.size == k:
            return np.repeat(v[:, None], m, axis=1)
        if v.size != k * m:
            raise ScenarioError(f"initial holds {v.size} numbers; expected {k} (for every muscle) or "
                                f"{k} × {m} = {k * m} (for each of the {m} chosen muscles)",
                                source=source, where="fatigue.initial")
        return v.reshape(k, m)

    # ------------------------------------------------------------------ the law
    def _matrix(self, column):
        """A state column (n_states·m: state-major, as :meth:`label` says)
        as the model's (n_states, m) matrix."""
        m = column.shape[0] // self.model.n_states
        return ca.reshape(column, m, self.model.n_states).T

    @property
    def row_scale(self) -> float:
        # The rate is time_scale × the model's: its rows divided by it are
        # the model's own, however much the clock is sped up (at time_scale
        # 20 IPOPT stalled on the real soccer kick with the rows unscaled and
        # converged with them scaled; docs/fatigue.md).
        return 1.0 / self.options.time_scale

    def derivative(self, pt):
        a = ca.vertcat(*[pt.activation[i] for i in self.indices])
        d = self.model.derivative(self._matrix(pt.state(self.name)), a.T)
        return self.options.time_scale * ca.reshape(d.T, -1, 1)

    def force_factor(self, pt):
        """Each muscle's factor on its maximum force (1 for the unchosen)."""
        f = self.model.force_scale(self._matrix(pt.state(self.name)))
        factor = [1.0] * pt.counts.nm
        for j, i in enumerate(self.indices):
            factor[i] = f[j]
        return ca.vertcat(*factor)

    def apply(self, pt, inputs: dict) -> dict:
        return dict(inputs, scale=inputs["scale"] * self.force_factor(pt))

    # ------------------------------------------------------------------ the NLP's blocks
    def variable_bounds(self, tr, lo, hi) -> None:
        blo, bhi = self.model.bounds()
        m = len(self.muscles(tr))
        for block in (self.name, f"{self.name}_start"):
            lo[block][:] = np.repeat(blo, m)[:, None]
            hi[block][:] = np.repeat(bhi, m)[:, None]
        clamp_start(lo, hi, self.name, self.initial_state(tr).ravel())

    def initial_guess(self, tr) -> dict:
        x0 = self.initial_state(tr).ravel()[:, None]
        return {self.name: x0, f"{self.name}_start": x0, f"{self.name}_rate": 0.0}

    def label(self, tr, i: int) -> str:
        m = len(self.muscles(tr))
        return f"{tr.model.muscles[self.muscles(tr)[i % m]].name}.{self.model.state_names[i // m]}"

    def end_state(self, tr, sol) -> np.ndarray:
        """The state at the motion's end, ``(n_states, n_chosen)``, from a
        solution of ``tr``."""
        return np.asarray(sol.states[f"{self.name}_end"], float).reshape(self.model.n_states, -1)

    def tables(self, tr, values) -> dict:
        """The state (e.g. ``psoas_r.pH``), and each chosen muscle's factor
        on its maximum force (``fatigue_force_scale``: f^N, 1 at rest)."""
        out = super().tables(tr, values)
        names = tuple(tr.model.muscles[i].name for i in self.muscles(tr))
        out[f"{self.name}_force_scale"] = (names, self.force_scales(tr, out[self.name][1]))
        return out

    def force_scales(self, tr, values: np.ndarray) -> np.ndarray:
        """Each chosen muscle's normalised force at each point, ``(N, n_chosen)``,
        from the solution's state values ``(N, n_states·n_chosen)``."""
        k = self.model.n_states
        return np.array([self.model.force_scale(row.reshape(k, -1)) for row in np.atleast_2d(values)])
