"""The solve watch's stall rule on iterate histories (ocp.convert.watch)."""
import numpy as np

from ocp.convert.ipopt import IpoptSolver
from ocp.convert.watch import PLATEAU_FLOOR, PlateauRule, SolveWatch, StallRule
from tests.analytic.test_nlp_derivatives import small_problem  # the NLP tests' small problem

RULE = StallRule(window=10, min_iterations=15, factor=2.0, objective_drop=0.02)


def _run(violations, objectives) -> tuple[SolveWatch, int]:
    """Feed a history (one constraint row, bounds [0, 0]); the iteration it stopped at, or -1."""
    w = SolveWatch(rule=RULE, plateau=None)
    w.start(np.zeros(1), np.zeros(1))
    for k, (v, f) in enumerate(zip(violations, objectives)):
        if w.observe(f, np.array([v])):
            return w, k
    return w, -1


def test_an_infeasible_plateau_stops_after_the_window():
    w, k = _run([1.0] * 5 + [0.3] * 40, [10.0] * 45)
    assert w.stopped == "stall" and k == 15            # the window holds no 2× fall any more


def test_a_falling_violation_or_objective_is_progress():
    v = np.geomspace(1.0, 1e-3, 60)                 # halves about every 6 iterations
    assert _run(v, [10.0] * 60)[1] == -1
    f = np.linspace(100.0, 10.0, 60)                # the objective falls 1.5 % an iteration
    assert _run([0.3] * 60, f)[1] == -1


def test_without_the_plateau_rule_a_feasible_solve_stalls_when_its_objective_stops_falling():
    f = list(np.linspace(100.0, 50.0, 20)) + [50.0] * 30
    w, k = _run([1e-6] * 50, f)
    assert w.stopped == "stall" and k == 29           # 20 + the window of 10 without a 2 % drop
    assert _run([1e-6] * 50, np.linspace(100.0, 10.0, 50))[1] == -1


def test_a_feasible_flat_objective_is_a_plateau_not_a_stall():
    w = SolveWatch(rule=RULE, plateau=PlateauRule(window=8, min_iterations=8))
    w.start(np.zeros(1), np.zeros(1))
    f = list(np.linspace(100.0, 50.0, 25)) + [50.0 - 1e-4 * k for k in range(40)]
    v = [1e-2] * 10 + [1e-6] * 55
    stop = next(k for k, (fk, vk) in enumerate(zip(f, v)) if w.observe(fk, np.array([vk])))
    assert w.stopped == "plateau" and stop == 24 + w.plateau.window
    # An infeasible last iterate is no plateau: the watch waits for a feasible one.
    w.start(np.zeros(1), np.zeros(1))
    assert not any(w.observe(50.0, np.array([v])) for v in [1e-6] * 7 + [1e-3] * 7)


def test_a_near_feasible_solve_gets_the_longer_window():
    """Within near_factor × the feasible violation the solve is given
    near_window iterations: a valley that dips under the threshold only
    now and then is not declared stalled after the short window."""
    rule = StallRule(window=10, min_iterations=15, factor=2.0, objective_drop=0.02,
                     near_factor=10.0, near_window=30)
    w = SolveWatch(rule=rule, plateau=None)
    w.start(np.zeros(1), np.zeros(1))
    v = [1e-2] * 5 + [3e-4] * 60                    # 3 × the feasible 1e-4: near feasible
    stops = [k for k, vk in enumerate(v) if w.observe(10.0, np.array([vk]))]
    assert w.stopped == "stall" and stops[0] == 35  # 5 + the long window of 30, not 5 + 10
    assert w.stall_window == 30                     # what the one-line reason names
    # Far from feasible the short window still holds.
    w = SolveWatch(rule=rule, plateau=None)
    w.start(np.zeros(1), np.zeros(1))
    stops = [k for k, vk in enumerate([1.0] * 5 + [0.3] * 60) if w.observe(10.0, np.array([vk]))]
    assert stops[0] == 15


def test_a_small_objective_is_judged_against_the_floor():
    """The paper objective's J is ~1e-6: against the tracking floor of 1 every
    feasible iterate would be a plateau; against its own floor (1e-12) a J
    still halving every few iterations is progress."""
    f = list(1e-6 * np.geomspace(1.0, 1e-3, 60))       # falls 11 % an iteration
    def stop(floor):
        w = SolveWatch(rule=RULE, plateau=PlateauRule(window=8, min_iterations=8, floor=floor))
        w.start(np.zeros(1), np.zeros(1))
        return next((k for k, fk in enumerate(f) if w.observe(fk, np.array([1e-6]))), -1)
    assert stop(1.0) == 8                                # the tracking floor: stopped at once
    assert stop(1e-12) == -1                             # the paper floor: still falling


def test_the_solver_judges_its_objective_against_the_objectives_floor():
    """IpoptSolver gives both rules the floor of its objective."""
    for objective in ("tracking", "paper"):
        w = IpoptSolver(small_problem(objective=objective)).watch
        assert w.rule.floor == w.plateau.floor == PLATEAU_FLOOR[objective]


def test_a_budget_stops_the_watch_after_so_many_iterations_or_seconds():
    """What is left of a solve's budget (the exact Hessian continuing a
    Gauss–Newton phase): the iteration budget counts iterations after the
    start; a spent time budget stops at the next iterate."""
    w = SolveWatch(rule=RULE, plateau=None)
    w.start(np.zeros(1), np.zeros(1), iterations=3)
    stops = [w.observe(1.0 / (k + 1), np.array([1.0 / (k + 1)])) for k in range(6)]
    assert stops == [0, 0, 0, 1, 1, 1] and w.stopped == "iterations"
    w.start(np.zeros(1), np.zeros(1), seconds=0.0)
    assert w.observe(1.0, np.array([1.0])) == 1 and w.stopped == "time"
    w.start(np.zeros(1), np.zeros(1))                  # no budget: the rules alone
    assert w.observe(1.0, np.array([1.0])) == 0 and w.iteration_budget is None
