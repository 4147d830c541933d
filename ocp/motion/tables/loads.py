"""OpenSim ExternalLoads: external forces, their data table, and the loads
they apply at given times."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ...errors import MotionError
from ...numerics.natural_spline import NaturalSpline
from .common import missing_message
from .coordinates import CoordinateTable


@dataclass(frozen=True)
class ExternalForce:
    """One OpenSim ExternalForce.  Data columns are found by identifier prefix
    (``ground_force_v`` → ``ground_force_vx/vy/vz``); an empty point or torque
    identifier means the body origin / no torque."""
    name: str
    applied_to_body: str
    force_expressed_in_body: str = "ground"
    point_expressed_in_body: str = "ground"
    force_identifier: str = ""
    point_identifier: str = ""
    torque_identifier: str = ""
    data_source_name: str = ""
    applies_force: bool = True


@dataclass(frozen=True, eq=False)
class AppliedLoad:
    """An ExternalForce evaluated at given times.  ``force`` acts on ``body``
    at ``point``; ``force`` and ``torque`` are expressed in ``force_frame``,
    ``point`` in ``point_frame`` ("ground" for every file we know)."""
    name: str
    body: str
    force: np.ndarray
    point: np.ndarray
    torque: np.ndarray
    force_frame: str = "ground"
    point_frame: str = "ground"


def identifier_columns(data: CoordinateTable, identifier: str, what: str, force: ExternalForce,
                 source) -> list[int] | None:
    # OpenSim's rule: every label that starts with the identifier, in file
    # order, and it needs three of them; prefer exact <id>x/<id>y/<id>z.
    if not identifier:
        return None
    exact = [identifier + c for c in "xyz"]
    if all(data.has(e) for e in exact):
        return [data.labels.index(e) for e in exact]
    found = [i for i, lab in enumerate(data.labels) if lab.startswith(identifier)]
    if len(found) < 3:
        raise MotionError(f"{what}_identifier {identifier!r} matches {len(found)} data "
                          f"column(s), expected 3 ({identifier}x/y/z)", source=source,
                          where=f"ExternalForce {force.name}")
    return found[:3]


@dataclass(frozen=True, eq=False)
class ExternalLoads:
    """An OpenSim ExternalLoads file with its force data.

    The data table is used exactly as stored: ExternalForce ignores the
    ``inDegrees`` flag of GRF files, and so do we.
    """
    name: str
    forces: tuple[ExternalForce, ...]
    data: CoordinateTable
    datafile: str
    source: str | None = None
    warnings: tuple[str, ...] = ()

    def force(self, name: str) -> ExternalForce:
        for f in self.forces:
            if f.name == name:
                return f
        raise MotionError(missing_message("ExternalForce", [name], [f.name for f in self.forces]),
                          source=self.source)

    @cached_property
    def _spline(self) -> NaturalSpline:
        t = self.data.time
        if t.size < 2 or np.any(np.diff(t) <= 0):
            bad = np.flatnonzero(np.diff(t) <= 0)
            where = f"time {t[bad[0] + 1]:.6g} s" if bad.size else None
            raise MotionError("force data need at least 2 rows with strictly increasing time "
                              "to be interpolated", source=self.data.source, where=where)
        return NaturalSpline(t, self.data.data)

    def evaluate(self, times) -> dict[str, AppliedLoad]:
        """Each applied force at ``times`` (1-D, seconds), by OpenSim's rule.

        OpenSim fits a degree-3 GCVSpline with zero error variance to every
        data column: the natural cubic interpolating spline, used here.
        Disabled forces (``applies_force`` false) are left out.  Times outside
        the data are refused rather than extrapolated.
        """
        times = np.atleast_1d(np.asarray(times, float))
        t = self.data.time
        if times.size and (times.min() < t[0] - 1e-9 or times.max() > t[-1] + 1e-9):
            raise MotionError(f"times {times.min():.6g}-{times.max():.6g} s reach outside the "
                              f"force data ({t[0]:.6g}-{t[-1]:.6g} s); trim the motion to the "
                              "force window", source=self.data.source)
        out: dict[str, AppliedLoad] = {}
        active = [f for f in self.forces if f.applies_force]
        if not active:
            return out
        cols = {f.name: [identifier_columns(self.data, ident, what, f, self.source)
                         for ident, what in ((f.force_identifier, "force"),
                                             (f.point_identifier, "point"),
                                             (f.torque_identifier, "torque"))]
                for f in active}
        used = sorted({c for v in cols.values() for part in v if part for c in part})
        if used:
            self.data.select([self.data.labels[c] for c in used]).check_finite()
        values = self._spline(times)
        zeros = np.zeros((times.size, 3))
        for f in active:
            fc, pc, tc = cols[f.name]
            out[f.name] = AppliedLoad(
                f.name, f.applied_to_body,
                values[:, fc] if fc else zeros.copy(),
                values[:, pc] if pc else zeros.copy(),
                values[:, tc] if tc else zeros.copy(),
                f.force_expressed_in_body, f.point_expressed_in_body)
        return out
