"""States carried along the motion, one file each.

To add a state: write a :class:`~.base.State` subclass in a file of its own,
with ``from_options`` saying when and how the options ask for it, and
register it in :data:`STATES`.
"""
from __future__ import annotations

from .activation import ActivationDynamics
from .base import State, StateDynamics, StateQuadrature, clamp_start
from .fatigue import FatigueState

# Order matters: a state's ``apply`` sees the inputs its predecessors set
# (fatigue reads the activation that activation dynamics makes).
STATES: tuple[type[State], ...] = (ActivationDynamics, FatigueState)


def states_of(options, tr=None) -> tuple[State, ...]:
    """The states the options ask for (bound to the transcription ``tr``,
    when given: :meth:`State.for_transcription`)."""
    found = tuple(s for s in (k.from_options(options) for k in STATES) if s is not None)
    return found if tr is None else tuple(s.for_transcription(tr) for s in found)


__all__ = ["STATES", "ActivationDynamics", "FatigueState", "State", "StateDynamics", "StateQuadrature", "clamp_start",
           "states_of"]
