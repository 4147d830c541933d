"""Contact points in contact stay on their footprints (the paper: "the footprints are set as constraints")."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .base import PointConstraint


@dataclass(frozen=True)
class Footprints(PointConstraint):
    """p_k − footprint_k = 0 for the contact points in contact, at one
    collocation point per span (the span's middle Gauss point), on an
    independent subset of the point coordinates chosen by pivoted QR at the
    captured pose — heights first.  Pinning a foot at *every* point would
    over-determine the spline coefficients of the legs in double support
    (12 rows per point against ~20 coordinates × 4 local coefficients shared
    by neighbouring points), and the redundant rows of a flat foot would
    break IPOPT's constraint qualification; in between, the footprint goal
    keeps the foot still.  ``footprints: penalty`` drops the rows (the
    paper's BFGS can hold footprints by the penalty only).  A sliding
    point's row is its height alone."""
    name = "footprints"
    meaning = "contact points in contact on their footprints"
    binds_held_motion = False
    mode: str = "fixed"

    @classmethod
    def from_options(cls, options):
        return cls(mode=options.contact.footprints)

    def size(self, tr) -> int:
        return 3 * tr.layout_counts.nc

    def rows(self, pt):
        return pt.contact_positions - pt.footprint_target

    def held_points(self, tr) -> np.ndarray:
        """Points where the footprints are rows: one per span (every point
        of a uniform sampling)."""
        per = tr.points_per_span
        if per is None:
            return np.ones(tr.N, bool)
        return (np.arange(tr.N) % per) == per // 2

    def active(self, tr) -> np.ndarray:
        nc = tr.layout_counts.nc
        out = np.zeros((3 * nc, tr.N), bool)
        if not nc or self.mode == "penalty":
            return out
        sk = tr.sk
        q = sk.q
        poses = sk.body_poses(q)
        by = {c.name: c for c in tr.model.contact_points}
        pos = ca.vertcat(*[sk.point_position(poses, by[n].body, by[n].location) for n in tr.contact_points])
        jac = ca.Function("contact_jacobian", [q], [ca.jacobian(pos, q)])
        import scipy.linalg  # start-up: its QR with pivoting only where footprints are held
        chosen: dict[tuple, list[tuple[int, int]]] = {}
        held = self.held_points(tr)
        for j in range(tr.N):
            ks = tuple(np.flatnonzero(tr.active[j]))
            if not held[j] or not ks:
                continue
            key = (ks, tuple(tr.sliding[j, list(ks)]))
            if key not in chosen:
                J = np.asarray(jac(tr.q_capture[:, j]))
                cand = [(k, ax) for k in ks for ax in ((1,) if tr.sliding[j, k] else (1, 0, 2))]  # heights first
                M = np.array([J[3 * k + ax] for k, ax in cand])
                _, R, piv = scipy.linalg.qr(M.T, mode="economic", pivoting=True)
                d = np.abs(np.diag(R))
                rank = int(np.sum(d > 1e-8 * max(d.max(), 1e-300)))
                chosen[key] = sorted(cand[i] for i in piv[:rank])
            for k, ax in chosen[key]:
                out[3 * k + ax, j] = True
        return out

    def row_label(self, tr, i: int) -> str:
        k, ax = divmod(i, 3)
        return f"{tr.contact_points[k]}.{'xyz'[ax]}"
