"""Watch an IPOPT solve iteration by iteration: stop it on a signal, or
when it can no longer succeed, and say why in one line.

IPOPT calls the iteration callback after every iteration with the current
point (x, f, g, multipliers).  :class:`SolveWatch` keeps, per iteration, the
wall time, the objective and the largest constraint violation (the NLP's
scaled units) with its row, and returns 1 — IPOPT then stops with
``User_Requested_Stop`` — when

* a signal arrived (Ctrl-C, SIGTERM: :mod:`ocp.numerics.interrupt`), or
* the solve has stalled: for ``window`` iterations neither the constraint
  violation nor the objective got meaningfully better (a restoration phase
  that cannot restore, or a plateau far from feasible), or
* the point is feasible and the objective has stopped falling (a
  :class:`PlateauRule`): the solve has succeeded as far as it can, and
  says so (status ``Feasible_Objective_Plateau``).

:meth:`SolveWatch.reason` then names what is left: the worst constraint
row (which constraint, which coordinate, at which time) or the largest
τ_ext.  Measured behaviour on the real captures: docs/real_captures.md.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..io import signals
from ..numerics.interrupt import StopOnSignal

@dataclass(frozen=True)
class StallRule:
    """No progress for ``window`` iterations (after at least ``min_iterations``):
    the violation's best not ``factor``× below the best before the window,
    and the objective's best not ``objective_drop`` (relative) below it.
    A solve whose best recent violation is within ``near_factor`` × the
    feasible one is given ``near_window`` iterations instead: near feasible,
    the valley's steps bring the violation under it only now and then (the
    subject01 IK walk on gait2392 reaches its plateau 43 iterations after
    40 flat ones, docs/real_captures.md)."""
    window: int = 40
    min_iterations: int = 60
    factor: float = 2.0
    objective_drop: float = 0.02
    feasible_violation: float = 1e-4     # below this the solve is feasible: only the objective counts
    near_factor: float = 10.0
    near_window: int = 120
    #: objectives below this are judged against it (PLATEAU_FLOOR, as for the plateau)
    floor: float = 1.0


@dataclass(frozen=True)
class PlateauRule:
    """A feasible point on a flat objective: the iterate is feasible (every
    row within ``feasible_violation``, IPOPT's acceptable_constr_viol_tol
    here), and the best feasible objective fell less than ``drop``
    (relative) over the last ``window`` iterations.  Real captures end on
    such a plateau: the objective settles to 0.5 % while the iterates keep
    taking steps of ~0.1–0.4 along a nearly flat valley and the primal
    infeasibility those steps make (1e-5 … 2e-3) keeps IPOPT's own
    tolerances from ever holding (docs/real_captures.md)."""
    window: int = 20
    min_iterations: int = 20
    drop: float = 5e-3
    feasible_violation: float = 1e-4
    #: objectives below this are judged against it, not against themselves
    #: (``PLATEAU_FLOOR``: the size under which an objective counts as none)
    floor: float = 1.0


#: PlateauRule.floor per objective.  The tracking objective's unit is
#: meaningful (1 rad² of tracking over the motion), so a drop of 0.5 % of 1
#: is nothing; the paper's J is τ_ext² alone, whose whole value is ~1e-6 on
#: the penalty formulation, so a floor of 1 would call any feasible iterate
#: a plateau (the weak kick stopped at 27 iterations with τ_ext RMS
#: 0.62 N·m): there the floor is the bench's J_FLOOR (τ_ext ≈ 1 mN·m).
PLATEAU_FLOOR = {"tracking": 1.0, "paper": 1e-12}


@dataclass
class Iterate:
    k: int
    wall_s: float
    objective: float
    violation: float
    worst_row: int


@dataclass
class SolveWatch:
    """The state of one solve's watch (reset by :meth:`start`)."""
    rule: StallRule = field(default_factory=StallRule)
    plateau: PlateauRule | None = field(default_factory=PlateauRule)
    history: list = field(default_factory=list)
    stopped: str | None = None           # "signal", "stall", "plateau", "iterations", "time" or None
    stall_window: int = 0                # the window that judged the stall
    #: what is left of the solve's budget (a continued solve's second
    #: phase: the options' max_iterations and time_cap_s less the first's)
    iteration_budget: int | None = None
    time_budget_s: float | None = None
    _lbg: np.ndarray = field(default=None, repr=False)
    _ubg: np.ndarray = field(default=None, repr=False)
    _t0: float = 0.0

    def start(self, lbg, ubg, *, iterations: int | None = None, seconds: float | None = None) -> None:
        self._lbg, self._ubg = np.asarray(lbg, float), np.asarray(ubg, float)
        self.history = []
        self.stopped = None
        self.iteration_budget, self.time_budget_s = iterations, seconds
        self._t0 = time.perf_counter()

    def observe(self, f: float, g: np.ndarray) -> int:
        """Record one iterate; 1 to stop IPOPT."""
        if signals.received() is not None:
            self.stopped = "signal"
            return 1
        if self._lbg is None:
            return 0
        over = np.maximum(self._lbg - g, 0.0) + np.maximum(g - self._ubg, 0.0)
        worst = int(np.argmax(over)) if over.size else -1
        viol = float(over[worst]) if over.size else 0.0
        wall = time.perf_counter() - self._t0
        self.history.append(Iterate(len(self.history), wall, float(f), viol, worst))
        if self.iteration_budget is not None and len(self.history) > self.iteration_budget:
            self.stopped = "iterations"          # history[0] is the start: budget iterations done
            return 1
        if self.time_budget_s is not None and wall >= self.time_budget_s:
            self.stopped = "time"
            return 1
        if self._on_plateau():
            self.stopped = "plateau"
            return 1
        if self._stalled():
            self.stopped = "stall"
            return 1
        return 0

    def _on_plateau(self) -> bool:
        r, h = self.plateau, self.history
        if r is None or len(h) < max(r.min_iterations, r.window + 1) or h[-1].violation > r.feasible_violation:
            return False
        feasible = [it.objective for it in h[:-r.window] if it.violation <= r.feasible_violation]
        if not feasible:
            return False
        best_before = min(feasible)
        best = min([best_before] + [it.objective for it in h[-r.window:] if it.violation <= r.feasible_violation])
        scale = max(abs(best_before), r.floor)
        return best_before - best < r.drop * scale and h[-1].objective - best < r.drop * scale

    def _stalled(self) -> bool:
        r, h = self.rule, self.history
        if len(h) < max(r.min_iterations, r.window + 1):
            return False
        before, recent = h[:-r.window], h[-r.window:]
        v0 = min(it.violation for it in before)
        v1 = min(it.violation for it in recent)
        self.stall_window = r.window
        if r.feasible_violation < v1 <= r.near_factor * r.feasible_violation and r.near_window > r.window:
            if len(h) < r.near_window + 1:
                return False
            before, recent = h[:-r.near_window], h[-r.near_window:]
            v0 = min(it.violation for it in before)
            v1 = min(it.violation for it in recent)
            self.stall_window = r.near_window
        if v1 <= r.feasible_violation:
            # Feasible points in the window: not stalled; a flat objective
            # there is the plateau's to judge (without it, a stall).
            if self.plateau is not None or v0 > r.feasible_violation:
                return False
            f0 = min(it.objective for it in before if it.violation <= r.feasible_violation)
            f1 = min(it.objective for it in recent)
            return f1 > f0 - r.objective_drop * max(abs(f0), r.floor)
        f0 = min(it.objective for it in before)
        f1 = min(it.objective for it in recent)
        return v1 > v0 / r.factor and f1 > f0 - r.objective_drop * max(abs(f0), r.floor)

    def reason(self, tr, x: np.ndarray, iterations: int | None = None) -> str:
        """One line: why the solve stopped, and what was left at ``x``;
        ``iterations``: the whole solve's count (default this watch's: its
        history holds the start and then one iterate per iteration)."""
        h = self.history
        n = max(len(h) - 1, 0) if iterations is None else iterations
        why = {"stall": f"no progress in the last {self.stall_window or self.rule.window} of {n} iterations",
               "signal": "interrupted"}.get(self.stopped, f"stopped after {n} iterations")
        return f"{why}; {left_over(tr, x, h[-1] if h else None)}"


def left_over(tr, x: np.ndarray, last: Iterate | None) -> str:
    """What keeps the point ``x`` from being a performed motion, in words:
    the worst constraint row if it is violated, else the largest τ_ext."""
    if last is not None and last.violation > 1e-4 and last.worst_row >= 0:
        return f"largest violation {last.violation:.2g} (scaled) in {tr.g_lookup(last.worst_row)}"
    e = tr.layout.split(x)["e"] * tr.tau_scale[:, None]        # (nq, N), N·m or N
    i, j = np.unravel_index(int(np.argmax(np.abs(e))), e.shape)
    t = tr.problem.capture.t0 + tr.s[j] * tr.T_capture
    root = tr.root[i]
    what = "balance residual" if root else "τ_ext"
    return (f"largest {what} {abs(e[i, j]):.3g} {'N' if not tr.rotational[i] else 'N·m'} "
            f"on {tr.sk.coordinates[i]} at t = {t:.3f} s")


class WatchCallback(StopOnSignal):
    """The nlpsol iteration callback that feeds a :class:`SolveWatch` (which
    also stops on a signal); its inputs are the nlpsol outputs at the
    current iterate."""

    def __init__(self, watch: SolveWatch, nx: int, ng: int, np_: int, name: str = "solve_watch"):
        super().__init__(nx, ng, np_, name)
        self.watch = watch

    def eval(self, arg):
        names = [ca.nlpsol_out(i) for i in range(ca.nlpsol_n_out())]
        f = float(arg[names.index("f")])
        g = np.asarray(arg[names.index("g")]).ravel()
        return [self.watch.observe(f, g)]
