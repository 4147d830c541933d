"""``objective: tracking | paper`` and ``weights:`` as goal lists.

* tracking (``ocp convert``'s default): J dominant (``weights.residual``),
  plus tracking, effort, actuator, contact distribution, footprint drift and
  duration, each at its weight; the ends goal at ``weights.ends`` (a
  window cut from a longer clip: ocp.study.run.convert_problem).
* paper: J alone with weight 1 — the paper's eq. 9 — plus the regularisers
  the problem needs at their tracking-objective sizes relative to J, i.e.
  divided by ``weights.residual`` (actuator, contact distribution,
  footprint drift), and an effort term of PAPER_EFFORT: J alone leaves
  the sharing of force among redundant muscles free, so the inner least
  squares of the paper's method would have no unique minimiser and J(θ) no
  gradient; except
  the footprint drift with ``contact.footprints: penalty``, where it stands
  in for the footprint constraints and keeps its full weight.

With ``contact.footprints: free`` the footprints are variables, and the drift
is taken from them: a foot that stays on its (free) footprint at the rows,
once per span, stays there in between too.  Goals of weight 0 are
left out.  ``goals:`` in the options adds goals by name or changes a
preset goal's weight.
"""
from __future__ import annotations

from dataclasses import replace

from .actuator import Actuator
from .base import Goal
from .contact import ContactDistribution
from .duration import Duration
from .effort import Effort
from .ends import Ends
from .footprint import MOTION_FOOTPRINT, Footprint
from .residual import Residual
from .tracking import Tracking

#: The paper objective's effort weight (relative to J's 1): the smallest that
#: makes the sharing of force among redundant muscles numerically unique —
#: its curvature per activation (1e-8 / 92 muscles ≈ 1e-10) against the
#: dynamics rows' (~1e-3) must stay well above double precision's reach in
#: the inner least squares; the tracking objective's ratio (1e-11) does not.
PAPER_EFFORT = 1e-8

GOALS: dict[str, type[Goal]] = {g.name: g for g in (
    Residual, Tracking, Effort, Actuator, ContactDistribution, Footprint, Duration, Ends)}


def goals_of(options) -> tuple[Goal, ...]:
    """The goal list of :class:`ocp.convert.options.ConversionOptions`."""
    w = options.weights
    if w.footprint is None:
        w = replace(w, footprint=MOTION_FOOTPRINT)
    footprints = options.contact.footprints
    if options.objective == "paper":
        r = 1.0 / w.residual
        goals = [Residual(1.0), Effort(PAPER_EFFORT), Actuator(r * w.actuator), ContactDistribution(r * w.contact)]
        goals.append(Footprint(w.footprint if footprints == "penalty" else r * w.footprint))
    else:
        goals = [Residual(w.residual), Tracking(w.tracking), Effort(w.effort), Actuator(w.actuator),
                 ContactDistribution(w.contact)]
        goals.append(Footprint(w.footprint))
        goals.append(Duration(w.duration))
    if w.ends:
        # relative to J as in the tracking objective (the paper's: J alone at weight 1)
        goals.append(Ends(w.ends / w.residual if options.objective == "paper" else w.ends))
    for name, weight in options.goals.items():
        goals = [g for g in goals if g.name != name] + [GOALS[name](weight)]
    return tuple(g for g in goals if g.weight > 0)
