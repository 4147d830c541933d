"""A point of the NLP as a :class:`~.solution.Solution`: everything per sample, in SI units."""
from __future__ import annotations

import numpy as np

from ..numerics.buffered import Buffered
from .solution import Solution


def build_solution(tr, x: np.ndarray, p: np.ndarray, **meta) -> Solution:
    """Evaluate every per-sample quantity of the NLP at ``x``.  ``objective``
    holds J in SI units (``J``: ∫ ‖τ_ext‖² dt), J scaled as the NLP has it,
    the NLP's objective (``total``), and each goal's unweighted value by
    its name."""
    report = tr.evaluation["report"]
    # Straight into NumPy: DM → array element by element costs more than the evaluation.
    v = dict(zip(report.name_out(), (o.copy() for o in Buffered(report)(x, p))))
    parts = tr.layout.split(x)
    N, nc = tr.N, tr.layout_counts.nc
    T = float(v["T"].squeeze())
    tau_ext = (parts["e"] * tr.tau_scale[:, None]).T
    lam = (parts["lam"] * tr.weight).T.reshape(N, nc, 3)
    cpos = v["contact"].T.reshape(N, nc, 3) if nc else np.zeros((N, 0, 3))
    feet = tuple(c.name for c in tr.model.contact_points)
    fpos = v["points"].T.reshape(N, len(feet), 3) if feet else np.zeros((N, 0, 3))
    gF, gM, zmp = ground_wrench(tr, v["q"], v["qd"], v["qdd"])
    cop = np.full((N, 3), np.nan)
    for j in range(N):
        fy = lam[j, :, 1].sum() if nc else 0.0
        if fy > 1e-6:
            cop[j] = lam[j, :, 1] @ cpos[j] / fy
    J_scaled = float(parts["T"].squeeze()) * float(np.sum(tr.w * np.sum(parts["e"] ** 2, axis=0)))
    objective = {"J": T * float(np.sum(tr.w * np.sum(tau_ext ** 2, axis=1))), "J_scaled": J_scaled,
                 "total": float(tr.objective_function(x, p))}
    objective.update({g.name: float(v[f"goal_{g.name}"].squeeze()) for g in tr.goals})
    sk = tr.sk
    states = {s.name: v[f"state_{s.name}"].T for s in tr.states}
    state_columns = {}
    for s in tr.states:
        for name, (labels, values) in s.tables(tr, states[s.name]).items():
            states[name], state_columns[name] = values, labels
    states.update({f"{s.name}_end": v[f"state_{s.name}_end"].T for s in tr.states})
    return Solution(
        coordinates=sk.coordinates, rotational=tuple(bool(r) for r in tr.rotational),
        root=tuple(bool(r) for r in tr.root), muscles=tr.model.muscle_names,
        actuators=tuple(a.name for a in tr.model.actuators), contact_points=tr.contact_points,
        n_spans=tr.basis.n_spans, t0=tr.problem.capture.t0, duration=T,
        duration_capture=tr.T_capture, t=tr.problem.capture.t0 + tr.s * T, s=tr.s.copy(),
        weights=tr.w.copy(), q=v["q"].T, qd=v["qd"].T, qdd=v["qdd"].T, q_capture=tr.q_capture.T.copy(),
        coefficients=parts["C"], activations=v["activation"].T, excitations=v["excitation"].T,
        forces=v["f"].T, controls=parts["u"].T, tau_ext=tau_ext, contact_forces=lam,
        contact_positions=cpos, contact_active=tr.active.copy(), foot_points=feet,
        foot_point_positions=fpos, ground_height=tr.problem.options.contact.ground_height_m,
        footprints=tuple(tuple(float(v) for v in f) for f in np.asarray(parts["fp"]).T) if tr.free_footprints else (),
        zmp=zmp, cop=cop, ground_force=gF,
        ground_moment=gM, states=states, state_columns=state_columns, objective=objective, **meta)


def ground_wrench(tr, Q, Qd, Qdd):
    """The ground wrench the motion needs (ID with no contacts) at each
    point, and its ZMP (NaN where the vertical force vanishes)."""
    F, M, Z = (np.asarray(a).T for a in tr.ground_wrench_function(Q, Qd, Qdd))
    Z = Z.copy()
    Z[np.abs(F[:, 1]) < 1e-6] = np.nan
    return F, M, Z
