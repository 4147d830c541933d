"""The result of a conversion or inverse solve: everything per sample, saved
to disk and reloadable.

On disk a solution is a folder with ``solution.json`` (names, solver
statistics, objective terms, metrics) and ``solution.npz`` (the arrays), both
written atomically.
"""
from __future__ import annotations

import io
import json
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..errors import OcpError
from ..io import atomic_write_bytes, atomic_write_text
from ..motion.bspline import BSplineBasis, SplineTrajectory
from ..physics.balance import support_polygon

ARRAYS = ("t", "s", "weights", "q", "qd", "qdd", "q_capture", "coefficients", "activations", "excitations", "forces",
          "controls", "tau_ext", "contact_forces", "contact_positions", "contact_active",
          "foot_point_positions", "zmp",
          "cop", "ground_force", "ground_moment")


def _number(x) -> float | None:
    """A finite float, or None (JSON null) for a value that is missing or
    not a number."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


@dataclass
class Solution:
    coordinates: tuple[str, ...]
    rotational: tuple[bool, ...]
    root: tuple[bool, ...]
    muscles: tuple[str, ...]
    actuators: tuple[str, ...]
    contact_points: tuple[str, ...]
    n_spans: int
    t0: float
    duration: float
    duration_capture: float
    t: np.ndarray                 # (N,) collocation times
    s: np.ndarray                 # (N,) normalised times
    weights: np.ndarray           # (N,) quadrature weights on s
    q: np.ndarray                 # (N, nq)
    qd: np.ndarray
    qdd: np.ndarray
    q_capture: np.ndarray         # (N, nq) the capture at the same normalised times
    coefficients: np.ndarray      # (n_coef, nq)
    activations: np.ndarray       # (N, nm)
    excitations: np.ndarray       # (N, nm) what drives the muscles (= activations without activation dynamics)
    forces: np.ndarray            # (N, nm) N
    controls: np.ndarray          # (N, na)
    tau_ext: np.ndarray           # (N, nq); root entries are the balance term s
    contact_forces: np.ndarray    # (N, nc, 3) ground reaction at each contact point
    contact_positions: np.ndarray  # (N, nc, 3)
    contact_active: np.ndarray    # (N, nc) bool
    foot_point_positions: np.ndarray  # (N, n, 3) every contact point of the model (foot_points)
    zmp: np.ndarray               # (N, 3) ZMP of the ground wrench the motion needs
    cop: np.ndarray               # (N, 3) centre of pressure of the contact forces
    ground_force: np.ndarray      # (N, 3) net force the ground must supply
    ground_moment: np.ndarray     # (N, 3) about the ground origin
    foot_points: tuple[str, ...] = ()   # the model's contact points, touching or not
    ground_height: float = 0.0
    # Each contact phase's footprint (x, y, z) as solved, in the problem's
    # order, when the conversion placed them (footprints: free); () when
    # they were given.
    footprints: tuple = ()
    states: dict = field(default_factory=dict)   # name -> (N, size): states carried along the motion
    state_columns: dict = field(default_factory=dict)   # table name -> column labels (State.tables)
    solver: str = "ipopt"
    status: str = ""
    converged: bool = False
    iterations: int = 0
    stats: dict = field(default_factory=dict)
    objective: dict = field(default_factory=dict)
    mode: str = "convert"

    # ---------------------------------------------------------------- derived
    def trajectory(self) -> SplineTrajectory:
        return SplineTrajectory(self.coordinates, BSplineBasis(self.n_spans), self.coefficients,
                                self.t0, self.duration)

    def support_polygon(self, j: int) -> np.ndarray:
        on = self.contact_active[j]
        return support_polygon(self.contact_positions[j, on][:, [0, 2]])

    def ground_penetration_max(self) -> float | None:
        """Deepest any contact point of the model goes below the ground plane
        at the collocation points, in m (0 when none does; None without
        contact points)."""
        if not self.foot_point_positions.size:
            return None
        deepest = float(np.max(self.ground_height - self.foot_point_positions[..., 1]))
        return max(0.0, deepest) if np.isfinite(deepest) else None   # NaN: not known, not 0

    def metrics(self) -> dict:
        rot = np.asarray(self.rotational, bool)
        root = np.asarray(self.root, bool)
        tau = self.tau_ext[:, ~root]
        s = self.tau_ext[:, root]
        # A metric that cannot be computed (nothing to measure, or NaN in the
        # iterate) is None -- JSON null -- never a 0 that reads as a perfect fit.
        rms = lambda a: _number(np.sqrt(np.mean(a ** 2))) if a.size else None  # noqa: E731
        peak = lambda a: _number(np.max(np.abs(a))) if a.size else None  # noqa: E731
        dq = np.degrees(self.q[:, rot] - self.q_capture[:, rot])
        out = {
            "converged": bool(self.converged),
            "solver": self.solver,
            "mode": self.mode,
            "status": self.status,
            "iterations": int(self.iterations),
            "solve_wall_s": _number(self.stats.get("solve_wall_s")),
            "objective": _number(self.objective.get("J")),
            "objective_terms": {k: _number(v) for k, v in self.objective.items()},
            "tau_ext_rms": rms(tau),
            "tau_ext_max": peak(tau),
            "balance_residual_rms": rms(s),
            "balance_residual_max": peak(s),
            "tracking_rms_deg": rms(dq),
            "tracking_max_deg": peak(dq),
            "ground_penetration_max_m": _number(self.ground_penetration_max()),
            "duration_s": float(self.duration),
            "duration_capture_s": float(self.duration_capture),
            "n_coordinates": len(self.coordinates),
            "n_muscles": len(self.muscles),
            "n_collocation": int(len(self.t)),
            "n_spans": int(self.n_spans),
        }
        if "constraint_violation" in self.stats:
            out["constraint_violation"] = _number(self.stats["constraint_violation"])
        if self.mode == "inverse":
            out["reserve_rms"] = {c: rms(self.tau_ext[:, i]) for i, c in enumerate(self.coordinates)}
        return out

    # ---------------------------------------------------------------- disk
    def save(self, folder: str | Path) -> Path:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        arrays = {k: getattr(self, k) for k in ARRAYS}
        arrays.update({f"state_{k}": v for k, v in self.states.items()})
        # Stored, not deflated: zlib took 86 ms of a 1131-frame inverse run's 2 s
        # for 2.6 MB instead of 4.0 MB.
        np.savez(buf, **arrays)
        atomic_write_bytes(folder / "solution.npz", buf.getvalue())
        meta = {f.name: getattr(self, f.name) for f in fields(self)
                if f.name not in ARRAYS and f.name != "states"}
        meta["state_names"] = sorted(self.states)
        meta = json.loads(json.dumps(meta, default=_jsonable))
        meta["format"] = "ocp-solution"
        meta["version"] = 1
        atomic_write_text(folder / "solution.json", json.dumps(meta, indent=1))
        return folder

    @classmethod
    def load(cls, folder: str | Path) -> "Solution":
        folder = Path(folder)
        try:
            meta = json.loads((folder / "solution.json").read_text())
            arrays = np.load(folder / "solution.npz")
        except FileNotFoundError as exc:
            raise OcpError(f"not a saved solution ({exc.filename} missing)", source=folder) from None
        except (json.JSONDecodeError, ValueError) as exc:
            raise OcpError(f"corrupt saved solution: {exc}", source=folder) from None
        if meta.pop("format", None) != "ocp-solution":
            raise OcpError("not an ocp solution folder", source=folder)
        meta.pop("version", None)
        for k in ("coordinates", "rotational", "root", "muscles", "actuators", "contact_points", "foot_points"):
            meta.setdefault(k, ())
            meta[k] = tuple(meta[k])
        meta["footprints"] = tuple(tuple(float(v) for v in f) for f in meta.get("footprints", ()))
        states = {k: arrays[f"state_{k}"] for k in meta.pop("state_names", [])}
        meta["state_columns"] = {k: tuple(v) for k, v in meta.get("state_columns", {}).items()}
        data = {k: arrays[k] for k in ARRAYS if k in arrays.files}
        data.setdefault("excitations", data.get("activations"))   # saved before activation dynamics
        data.setdefault("foot_point_positions", np.zeros((len(data.get("t", ())), 0, 3)))
        missing = [k for k in ARRAYS if k not in data]
        if missing:
            raise OcpError(f"corrupt saved solution: no {', '.join(missing)}", source=folder)
        return cls(**meta, **data, states=states)


def _jsonable(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(type(o))
