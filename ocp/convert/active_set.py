"""Bounded least squares of every point's forces, warm-started from an active set.

The paper's BFGS solves, at every evaluation of J(θ), one bounded least
squares per collocation point (:mod:`.closing_forces`):

    min_z ‖b − A z‖²   subject to   lo ≤ z ≤ hi.

From one evaluation to the next θ moves a little, and which forces sit at
their bounds (muscles off or fully active, friction-pyramid edges unused)
rarely changes.  :class:`WarmBoundedLeastSquares` therefore guesses the
active set of the previous evaluation, solves the one least squares on the
free variables that guess leaves, and checks the KKT conditions (free
variables inside their bounds, fixed ones with a gradient pointing outwards);
only points that fail the check are solved from scratch by BVLS (SciPy's
``lsq_linear``), whose solution gives the next guess.  A KKT point of a
convex problem is its minimum, so the answer is BVLS's to its tolerance.

The rows split into *general* rows b − A z = r0 − M z (the dynamics
residual, the ground reactions' distribution: few, dense) and *diagonal*
rows c_i·z_i of one variable each (the effort and actuator regularisers, a
ridge on the friction edges).  Every variable has a diagonal row (the
problem is strictly convex, so its minimiser is unique), which gives the
free-set least squares a small dual form solved for all points at once:
with D = diag(c²), G = M D^-1/2 (fixed columns zeroed) and r the general
rows' right-hand side less the fixed variables' part,

    (I + G Gᵀ) v = r,   w = Gᵀ v,   z_free = D^-1/2 w,

where v is the general rows' residual — an m × m system (m = nq + 3·nc
rows) per point instead of an (m + n) × n least squares, solved for all
points in one batched call (with a step of iterative refinement).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FREE, LOWER, UPPER = 0, -1, 1
PDAS_STEPS = 3           # primal–dual active-set steps before BVLS's safe loops
KKT_TOL = 1e-10          # of the gradient's scale (BVLS's own tolerance is 1e-10 absolute)


@dataclass
class ActiveSetStats:
    """Points solved by the guessed active set at once, after active-set
    steps from it, and by BVLS from scratch."""
    warm: int = 0
    refined: int = 0
    fallback: int = 0
    history: list = field(default_factory=list)

    def record(self, warm: int, refined: int, fallback: int) -> None:
        self.warm += warm
        self.refined += refined
        self.fallback += fallback
        self.history.append((warm, refined, fallback))


class WarmBoundedLeastSquares:
    """Per-point bounded least squares with a warm-started active set.

    A point's problem is given as its general rows (r0, M) and the squared
    coefficients c² of its diagonal rows: min ‖r0 − M z‖² + Σ c²_i z_i²
    within ``lower`` ≤ z ≤ ``upper`` (the same bounds at every point);
    ``columns`` (N × nz) says which variables exist at each point (ground
    reactions only at the contact points on the ground: the others stay
    at 0, their lower bound)."""

    def __init__(self, lower: np.ndarray, upper: np.ndarray, columns: np.ndarray):
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.columns = np.asarray(columns, bool)            # (N, nz)
        self.state: np.ndarray | None = None                 # (N, nz) of FREE / LOWER / UPPER
        self.stats = ActiveSetStats()

    def reset(self) -> None:
        self.state = None

    # ------------------------------------------------------------------ one evaluation
    def solve(self, r0: np.ndarray, M: np.ndarray, c2: np.ndarray, *, warm: bool = True) -> np.ndarray:
        """Z* (N × nz) of the stacked problems r0 (N × m), M (N × m × nz), c² (N × nz).

        From the guessed active set, all points in lockstep (one batched
        least squares per step): the free set's least squares and the KKT
        check — with the right guess that finishes a point; else a few
        primal–dual active-set steps (every violated bound fixed, every
        wrong-signed multiplier freed at once), then BVLS's two loops
        (Stark & Parker 1995) from there, which cannot cycle: with the free
        set's least squares z feasible, free the variable with the worst
        multiplier; with z infeasible, step from the feasible x towards z up
        to the first bound met and fix that variable.  SciPy's BVLS from
        scratch is the last resort."""
        N, _, nz = M.shape
        if not warm or self.state is None:
            self.state = np.where(self.columns, FREE, LOWER).astype(np.int8)   # BVLS's own start
        state = self.state
        lo, hi = self.lower, self.upper
        span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
        movable = self.columns & (lo < hi)             # absent variables stay at 0
        tol = self._tolerance(r0, M)
        X = np.zeros((N, nz))
        todo = np.arange(N)
        steps = np.zeros(N, int)
        feasible_start = False
        freed = np.full(N, -1)                         # the variable each point's loop A freed last
        for it in range(PDAS_STEPS + 4 * nz + 10):
            Zt = self._guess(r0[todo], M[todo], c2[todo], state[todo], self.columns[todo])
            st = state[todo]
            free = st == FREE
            below = free & (Zt < lo - 1e-12 * span)
            above = free & (Zt > hi + 1e-12 * span)
            infeasible = (below | above).any(axis=1)
            idx = todo
            res = r0[idx] - np.einsum("nrk,nk->nr", M[idx], np.clip(Zt, lo, hi))
            g = -np.einsum("nrk,nr->nk", M[idx], res) + c2[idx] * np.clip(Zt, lo, hi)
            wrong = ((st == LOWER) & movable[idx] & (g < -tol[idx, None])) | \
                    ((st == UPPER) & movable[idx] & (g > tol[idx, None]))
            finished = ~infeasible & ~wrong.any(axis=1)
            X[idx[finished]] = Zt[finished]
            if it < PDAS_STEPS:
                # Primal–dual active-set step (all changes at once): fast
                # from a close guess, but it can cycle, hence the limit.
                st = st.copy()
                st[below], st[above] = LOWER, UPPER
                st[wrong] = FREE
                state[todo] = st
            elif (below | above)[~finished].any() and not feasible_start:
                # BVLS's initialisation: fix every violated bound until the
                # free set's least squares is feasible (the free set only
                # shrinks, so this ends), which starts its loops.
                st = st.copy()
                st[below], st[above] = LOWER, UPPER
                state[todo] = st
            else:
                if not feasible_start:
                    feasible_start = True
                    X[todo] = np.clip(Zt, lo, hi)
                finished |= self._bvls_step(r0, M, c2, todo, Zt, X, state, below, above, infeasible,
                                            movable, tol, freed)
            steps[todo] += 1
            todo = todo[~finished]
            if not todo.size:
                break
        for j in todo:                      # no convergence: BVLS from scratch
            X[j], state[j] = self._bvls_point(r0[j], M[j], c2[j], self.columns[j])
        warm_hits = int(np.sum(steps == 1))
        self.stats.record(warm_hits, N - warm_hits - todo.size, todo.size)
        return X

    def _bvls_step(self, r0, M, c2, todo, Zt, X, state, below, above, infeasible, movable, tol,
                   freed) -> np.ndarray:
        """One step of BVLS's loops for the points ``todo`` (X, state and
        freed in place); returns which of them are done."""
        lo, hi = self.lower, self.upper
        free = state[todo] == FREE
        done = np.zeros(todo.size, bool)
        # Loop B: towards z up to the first bound, which fixes its variable.
        for k in np.flatnonzero(infeasible):
            j = todo[k]
            x, z = X[j], Zt[k]
            with np.errstate(divide="ignore", invalid="ignore"):
                a = np.where(below[k], (lo - x) / (z - x), np.where(above[k], (hi - x) / (z - x), np.inf))
            i = int(np.argmin(a))
            state[j, i] = LOWER if below[k, i] else UPPER
            if i == freed[j] and a[i] <= 1e-12:
                # The variable loop A just freed goes straight back to its
                # bound: its multiplier's sign was roundoff (BVLS's own
                # safeguard against cycling). x is the minimum.
                done[k] = True
                continue
            X[j] = np.where(free[k], x + np.clip(a[i], 0.0, 1.0) * (z - x), x)
            X[j, i] = lo[i] if below[k, i] else hi[i]
        # Loop A: at the free set's minimum; the worst multiplier frees its variable.
        ok = np.flatnonzero(~infeasible)
        if ok.size:
            idx = todo[ok]
            X[idx] = Zt[ok]
            st = state[idx]
            res = r0[idx] - np.einsum("nrk,nk->nr", M[idx], X[idx])
            g = -np.einsum("nrk,nr->nk", M[idx], res) + c2[idx] * X[idx]
            viol = (np.where((st == LOWER) & movable[idx], -g, 0.0)
                    + np.where((st == UPPER) & movable[idx], g, 0.0))
            worst = np.argmax(viol, axis=1)
            bad = viol[np.arange(ok.size), worst] > tol[idx]
            state[idx[bad], worst[bad]] = FREE
            freed[idx[bad]] = worst[bad]
        return done

    def _fixed_values(self, state: np.ndarray) -> np.ndarray:
        lo = np.broadcast_to(self.lower, state.shape)
        hi = np.broadcast_to(self.upper, state.shape)
        return np.where(state == LOWER, lo, np.where(state == UPPER, hi, 0.0))

    def _guess(self, r0, M, c2, state, cols) -> np.ndarray:
        """The least squares on the free variables the guess leaves, all
        points at once (dual form, see the module docstring)."""
        free = (state == FREE) & cols & (c2 > 0)
        zx = np.where(free, 0.0, self._fixed_values(state))
        r = r0 - np.einsum("nrk,nk->nr", M, zx)
        inv_sqrt_d = np.where(free, 1.0 / np.sqrt(np.where(free, c2, 1.0)), 0.0)
        G = M * inv_sqrt_d[:, None, :]                       # fixed columns zeroed
        m = r.shape[1]
        K = np.matmul(G, np.transpose(G, (0, 2, 1)))
        K[:, np.arange(m), np.arange(m)] += 1.0                # I + G Gᵀ, symmetric positive definite
        v = np.linalg.solve(K, r[..., None])
        # One step of iterative refinement: K's condition (up to ~1e8 with
        # the smallest regularisers) would otherwise cost digits of v, the
        # residual, whose sign decides the active set.
        v += np.linalg.solve(K, r[..., None] - np.matmul(K, v))
        v = v[..., 0]
        w = np.einsum("nmk,nm->nk", G, v)
        return np.where(free, inv_sqrt_d * w, zx)

    @staticmethod
    def _tolerance(r0, M) -> np.ndarray:
        """Per point: the multipliers' tolerance, KKT_TOL of the gradient's
        own scale (its size at z = 0, ‖M‖ · ‖r0‖)."""
        # max(M.max, −M.min): |M| would copy the whole stack (1131 points × 40 × 130 in inverse mode).
        m = np.maximum(M.max(axis=(1, 2)), -M.min(axis=(1, 2)))
        return KKT_TOL * m * np.abs(r0).max(axis=1)

    def _bvls_point(self, r0, M, c2, columns, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
        """SciPy's BVLS from scratch for one point (the last resort)."""
        from scipy.optimize import lsq_linear  # start-up: scipy.optimize only for the last resort
        nz = M.shape[1]
        z_all = np.zeros(nz)
        state = np.full(nz, LOWER, np.int8)                   # absent variables: at 0, their lower bound
        cols = np.flatnonzero(columns)
        if cols.size:
            lo, hi = self.lower[cols], self.upper[cols]
            A = np.vstack([M[:, cols], np.diag(np.sqrt(c2[cols]))])
            b = np.concatenate([r0, np.zeros(cols.size)])
            z = lsq_linear(A, b, bounds=(lo, hi), method="bvls", tol=tol).x
            z_all[cols] = z
            st = np.full(cols.size, FREE, np.int8)
            st[z <= lo] = LOWER
            st[z >= hi] = UPPER
            state[cols] = st
        return z_all, state

    def bvls(self, r0, M, c2, tol: float = 1e-10) -> np.ndarray:
        """Every point by SciPy's BVLS from scratch (the reference; ``tol``
        its absolute optimality tolerance, 1e-10 SciPy's default)."""
        return np.array([self._bvls_point(r0[j], M[j], c2[j], self.columns[j], tol)[0]
                         for j in range(M.shape[0])])
