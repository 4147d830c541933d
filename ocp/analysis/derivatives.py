"""q̇ and q̈ of a motion for the analysis: from a spline of the coordinates, or from tables."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from scipy.interpolate import make_interp_spline

from ..errors import MotionError
from ..model.types import Model
from ..motion.bspline import fit_trajectory
from ..motion.coordinates import model_coordinates
from ..motion.tables.common import TIME_TOLERANCE
from ..motion.tables.coordinates import CoordinateTable

#: Knots of the derivative spline: one span per two frames, at most this rate.
SPLINE_MAX_KNOT_RATE_HZ = 100.0


@dataclass(frozen=True, eq=False)
class Derivatives:
    """q̇ and q̈ (n, nq) at the frames, and how they were obtained; ``q``
    replaces the motion's coordinates when the method smooths them too."""
    qd: np.ndarray
    qdd: np.ndarray
    description: str
    settings: Mapping[str, object] = field(default_factory=dict)
    q: np.ndarray | None = None


def spline_derivatives(model: Model, times, q, at=None, *, source=None) -> Derivatives:
    """Derivatives of a least-squares cubic B-spline through ``(times, q)``,
    evaluated at ``at`` (default: ``times``).

    One span per two frames (a near-interpolating fit that does not follow
    frame-to-frame noise into q̈), with knots at most ``SPLINE_MAX_KNOT_RATE_HZ``
    apart for densely sampled data."""
    times = np.asarray(times, float)
    at = times if at is None else np.asarray(at, float)
    duration = float(times[-1] - times[0])
    spans = max(1, min((len(times) - 1) // 2, int(round(duration * SPLINE_MAX_KNOT_RATE_HZ))))
    rotational = [not model.is_length(c) for c in model.independent_coordinates]
    spline = fit_trajectory(times, q, model.independent_coordinates, rotational=rotational,
                            n_spans=spans, source=source)
    spans = spline.basis.n_spans
    spacing = duration / spans
    text = (f"cubic B-spline, {spans} spans (knot spacing {spacing:.4g} s), least squares "
            f"through {len(times)} frames ({times[0]:.6g}-{times[-1]:.6g} s)")
    return Derivatives(spline.qd(at), spline.qdd(at), text,
                       {"method": "cubic B-spline, least squares", "n_spans": spans,
                        "knot_spacing_s": spacing, "fitted_frames": len(times),
                        "fitted_window_s": [float(times[0]), float(times[-1])]})


def table_derivatives(model: Model, speeds: CoordinateTable, accelerations: CoordinateTable,
                      times, *, t0=None, t1=None) -> Derivatives:
    """q̇ and q̈ read from tables that must hold every independent coordinate
    at exactly the motion's frame ``times`` (degrees are converted for
    rotational coordinates, as for the motion)."""
    out = []
    for table in (speeds, accelerations):
        t, values, _ = model_coordinates(table, model, t0=t0, t1=t1)
        if len(t) != len(times) or np.max(np.abs(t - times)) > TIME_TOLERANCE:
            raise MotionError(f"its frames ({len(t)}, {t[0]:.6g}-{t[-1]:.6g} s) are not the "
                              f"motion's ({len(times)}, {times[0]:.6g}-{times[-1]:.6g} s); give "
                              "speeds and accelerations at the motion's time stamps",
                              source=table.source)
        out.append(values)
    return Derivatives(out[0], out[1],
                       f"from tables: speeds {speeds.source}, accelerations {accelerations.source}",
                       {"method": "tables", "speeds": str(speeds.source),
                        "accelerations": str(accelerations.source)})


# ------------------------------------------------------------ OpenSim's low-pass pipeline

def _uniform(times: np.ndarray, q: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The samples on a uniform grid: as they are when the steps agree to
    1e-6 of a step (text files round the times), else resampled at the
    smallest step by a quintic interpolating spline, as OpenSim's Storage
    does before filtering."""
    steps = np.diff(times)
    dt = float(np.mean(steps))
    if np.max(np.abs(steps - dt)) <= 1e-6 * dt:
        return dt, times, q
    dt = float(np.min(steps))
    grid = times[0] + dt * np.arange(int(np.floor((times[-1] - times[0]) / dt + 1e-9)) + 1)
    return dt, grid, make_interp_spline(times, q, k=5, axis=0)(grid)


def _odd_pad(x: np.ndarray, n: int) -> np.ndarray:
    """``n`` points each side, reflected through the end values (keeps the
    value and slope at the ends; OpenSim's Signal::Pad)."""
    head = 2.0 * x[0] - x[n:0:-1]
    tail = 2.0 * x[-1] - x[-2:-n - 2:-1]
    return np.concatenate([head, x, tail])


def butterworth3_forward_backward(x: np.ndarray, dt: float, cutoff_hz: float) -> np.ndarray:
    """Third-order Butterworth low-pass (bilinear transform with prewarping)
    run forward, then backward, along axis 0; each pass starts from its
    first four samples unfiltered (OpenSim's Signal::LowpassIIR)."""
    fc = min(cutoff_hz, 0.49 / dt)
    wa = math.tan(math.pi * fc * dt)
    w2, w3 = wa * wa, wa ** 3
    den = (wa + 1.0) * (w2 + wa + 1.0)
    a = np.array([1.0, 3.0, 3.0, 1.0]) * w3 / den
    b = np.array([(3 * w3 + 2 * w2 - 2 * wa - 3) / den, (3 * w3 - 2 * w2 - 2 * wa + 3) / den,
                  (wa - 1.0) * (w2 - wa + 1.0) / den])

    def one_pass(s):
        y = s.copy()
        for i in range(3, len(s)):
            y[i] = (a[0] * s[i] + a[1] * s[i - 1] + a[2] * s[i - 2] + a[3] * s[i - 3]
                    - b[0] * y[i - 1] - b[1] * y[i - 2] - b[2] * y[i - 3])
        return y

    return one_pass(one_pass(np.asarray(x, float))[::-1])[::-1]


def _filtered(times: np.ndarray, q, cutoff_hz: float):
    """(dt, the uniform grid, the padding n, the padded grid, the filtered
    padded values) of OpenSim's low-pass of the coordinates."""
    dt, grid, values = _uniform(times, np.asarray(q, float))
    n = len(grid) // 2
    return dt, grid, n, _odd_pad(grid, n), butterworth3_forward_backward(_odd_pad(values, n), dt, cutoff_hz)


def lowpass(times, q, cutoff_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(times, q) low-pass filtered as OpenSim's tools filter coordinates
    (:func:`lowpass_derivatives`): on the uniform grid it returns, padded by
    half its length each side and filtered forward and backward."""
    dt, grid, n, _, filtered = _filtered(np.asarray(times, float), q, cutoff_hz)
    return grid, filtered[n:n + len(grid)]


def lowpass_derivatives(model: Model, times, q, at, cutoff_hz: float) -> Derivatives:
    """q, q̇ and q̈ as OpenSim's InverseDynamicsTool makes them with a
    low-pass cut-off: the whole motion on a uniform grid, padded by half its
    length each side, filtered (:func:`butterworth3_forward_backward`), and
    a quintic interpolating spline with natural ends through the result,
    evaluated at ``at``.  ``q`` is returned too: the dynamics use the
    filtered coordinates."""
    times = np.asarray(times, float)
    dt, grid, n, padded_t, filtered = _filtered(times, q, cutoff_hz)
    zero = np.zeros(filtered.shape[1:])
    natural = ([(3, zero), (4, zero)], [(3, zero), (4, zero)])
    spline = make_interp_spline(padded_t, filtered, k=5, bc_type=natural, axis=0)
    at = np.asarray(at, float)
    text = (f"low-pass {cutoff_hz:g} Hz (third-order Butterworth, forward and backward, "
            f"after padding {n} frames each side), quintic interpolating spline")
    return Derivatives(spline(at, 1), spline(at, 2), text,
                       {"method": "OpenSim low-pass", "cutoff_hz": float(cutoff_hz),
                        "sample_interval_s": dt, "padding_frames": n,
                        "resampled": len(grid) != len(times) or not np.allclose(grid, times)},
                       q=spline(at))
