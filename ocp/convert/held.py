"""Forces point by point: inverse mode without an NLP solver, and the forces of a solved motion.

With the motion held and no state linking the points (no activation
dynamics, no fatigue inside the motion), the held problem falls apart into
one bounded least squares per point in that point's forces, the problem of
:mod:`.closing_forces`; its rows are the goals' own, so its minimum is the
held NLP's minimum (up to the ridge of :data:`.closing_forces.RIDGE` on the
variables no goal regularises), found to each point's KKT conditions within
the active set's tolerance rather than to IPOPT's tolerance on the whole.
It is the class of OpenSim's Static Optimization — one small problem per
frame — and needs neither the NLP's derivative blocks nor its solver,
which is where an IPOPT solve of the held problem spent most of its time
on densely sampled captures (docs/comparisons.md).

The same holds for a conversion's forces once its motion is solved: for
that motion the forces are each point's least squares.  IPOPT stops (at its
tolerance, or on the watch's plateau) long before it resolves the effort
goal, whose share of the objective is tiny, so its activations can be far
from the motion's sharing (on the front kick with the right leg at 30 %:
a mean of 0.33 against the least squares' 0.16, up to 1.0 apart) — and a
fatigue series fatigues the body by them.  :func:`polish_forces` replaces
them.

Neither resolves every activation.  A muscle that barely changes any
joint's residual in a pose (tiny moment arms) is decided by the effort goal
alone, whose gradient there (~1e-13 of the least squares' scale) is below
the active set's KKT tolerance (1e-10 of the gradient's scale): two solves
of nearly the same motion, one warm-started, gave objectives equal to
1e-13 and activations up to 0.94 apart (docs/fatigue.md).
"""
from __future__ import annotations

import time

import numpy as np

from ..io.solver_log import SolverEvents
from .closing_forces import ClosingForces
from .report import build_solution
from .solution import Solution

METHOD = "least-squares"


def polish_forces(forces: ClosingForces, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, dict]:
    """``x`` with its forces (activations, controls, τ_ext, ground
    reactions) replaced by each point's least squares at x's motion; the
    motion, the duration and any free footprints stay as they are.  τ_ext
    then closes the dynamics exactly.  Each point starts from BVLS's
    start, never from an earlier solve's active set, so the forces depend
    on the motion alone (within the least squares' tolerance a warm start
    can land elsewhere, which a resumed series could not repeat).  Returns
    (x, what changed)."""
    tr = forces.tr
    L = tr.layout
    parts = L.split(x)
    Tf = float(np.asarray(parts["T"]).squeeze())
    Q, Qd, Qdd = tr.motion_samples(parts["C"], Tf)
    PP = tr.point_parameter_values(p)
    y = L.split(forces.closing_point(parts["C"], Tf, Q, Qd, Qdd, PP))
    out = dict(parts)
    for block in ("a", "u", "e", "lam"):
        out[block] = y[block]
    change = np.abs(np.asarray(y["a"]) - np.asarray(parts["a"]))
    record = {"method": "each point's bounded least squares at the solved motion",
              "activation_change_max": float(change.max()) if change.size else 0.0,
              "activation_change_rms": float(np.sqrt(np.mean(change ** 2))) if change.size else 0.0}
    return L.join(out), record


def pointwise_applies(tr) -> bool:
    """Does the held problem split into independent points?"""
    return not tr.states


def solve_held(tr, *, ext=None, scale=None, events: SolverEvents | None = None,
               title: str = "inverse: the captured motion held, point by point") -> Solution:
    """The held problem's solution (``mode`` "inverse"), each point's forces
    by its bounded least squares; ``ext`` the measured loads at the points,
    ``scale`` the muscles' maximum-force scales (default: the model's)."""
    if not pointwise_applies(tr):
        raise ValueError("the held problem has states linking its points "
                         f"({', '.join(s.name for s in tr.states)}): it needs the NLP solver")
    if events is not None:
        events.solve_started(title)
    t0 = time.perf_counter()
    forces = ClosingForces(tr)
    build_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    x = forces.capture_point(scale, ext)
    solve_s = time.perf_counter() - t0
    p = tr.parameters(scale, ext)
    counts = forces.last_stats
    stats = {"solve_wall_s": solve_s, "build_s": build_s, "iterations": 0, "method": METHOD,
             "n_variables": int(tr.layout.n),
             # how each point's active set was found: guessed right, after
             # active-set steps, or by SciPy's BVLS from scratch
             "points_by_active_set": {"first_guess": counts.warm, "refined": counts.refined,
                                      "bvls": counts.fallback}}
    status = "Solve_Succeeded" if np.all(np.isfinite(x)) else "Invalid_Number_Detected"
    if events is not None:
        events.line(f"{tr.N} points, each a bounded least squares in its forces: {counts.warm} solved "
                    f"by the first active set, {counts.refined} after active-set steps, "
                    f"{counts.fallback} by BVLS; {solve_s:.3f} s")
        events.solve_finished(status, 0)
    return build_solution(tr, x, p, solver=METHOD, status=status, converged=status == "Solve_Succeeded",
                          iterations=0, stats=stats, mode="inverse")
