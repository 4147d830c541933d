"""The objective's terms, one file each, and the presets that expand into them.

To add a goal: write a :class:`~.base.Goal` subclass in a file of its own
(``name``, ``integrand`` and/or ``terminal``) and add it to :data:`GOALS` (in presets.py);
a preset or an options file can then name it.
"""
from __future__ import annotations

from .actuator import Actuator
from .base import End, Goal
from .contact import ContactDistribution
from .duration import Duration
from .effort import Effort
from .ends import Ends
from .footprint import FOOTPRINT_UNIT_M, Footprint
from .presets import GOALS, goals_of
from .residual import Residual
from .tracking import Tracking

__all__ = ["GOALS", "End", "Goal", "goals_of", "FOOTPRINT_UNIT_M", "Residual", "Tracking", "Effort",
           "Actuator", "ContactDistribution", "Footprint", "Duration", "Ends"]
