"""What a built-in motion is made from: keyframes, contact phases, balance
and, for a gait, what makes it a cycle; and the keyframe curves a recipe
gives on a model."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.types import Model

FOOT_R = ("heel_medial_r", "heel_lateral_r", "first_metatarsal_r", "fifth_metatarsal_r", "toe_tip_r")
FOOT_L = tuple(n.replace("_r", "_l") for n in FOOT_R)
HEELS = {"r": FOOT_R[:2], "l": FOOT_L[:2]}
FORE = {"r": FOOT_R[2:], "l": FOOT_L[2:]}


@dataclass(frozen=True)
class Gait:
    """What makes a recipe a gait cycle: it repeats with the pelvis
    ``stride_m`` further forward (keyframes are periodic splines, and the
    motion's values, velocities and accelerations at the end equal those at
    the start), and its ZMP stays ``zmp_margin_m`` inside the support polygon
    of the points in contact (or on the segment, when only two are)."""
    stride_m: float
    stride_weight: float = 1e4
    contact_weight: float = 1e3
    zmp_margin_m: float = 0.01
    zmp_weight: float = 30.0
    line_weight: float = 1000.0
    force_weights: tuple[float, float, float] = (0.03, 0.1, 1.0)   # (ground force − weight)², x y z
    free_moment_weight: float = 1.0
    periodicity_weight: float = 1e4


@dataclass(frozen=True)
class Recipe:
    description: str
    duration: float
    keys: dict[str, tuple[tuple[float, float], ...]]   # coordinate -> ((t, deg or m), ...)
    contacts: tuple[tuple[tuple[str, ...], float, float], ...]  # (points, t0, t1)
    balance: tuple[tuple[str, float, float], ...] = ()  # (side, t0, t1): COM over that foot
    progression: float = 0.0                            # m/s of pelvis_tx (walk)
    weights: tuple[tuple[str, float], ...] = ()         # tracking weights other than 1
    smoothing: float = 1e-5                             # weight of the mean squared q̈
    gait: Gait | None = None


def stand(t):
    return ((0.0, 0.0), (t, 0.0))


def keyframe_curves(recipe: Recipe, model: Model, times: np.ndarray):
    coords = model.independent_coordinates
    from scipy.interpolate import CubicSpline  # start-up: built-in motions only (file conversions skip it)
    target = np.zeros((len(times), len(coords)))
    weight = np.zeros(len(coords))
    for i, c in enumerate(coords):
        coord = model.coordinate(c)
        if c in recipe.keys:
            kt, kv = np.array(recipe.keys[c], float).T
            if coord.motion_type == "rotational":
                kv = np.radians(kv)
            if len(kt) == 2 and kv[0] == kv[1]:
                target[:, i] = kv[0]
            elif recipe.gait is not None:
                target[:, i] = CubicSpline(kt, kv, bc_type="periodic")(times)
            else:
                target[:, i] = CubicSpline(kt, kv, bc_type="clamped")(times)
            weight[i] = dict(recipe.weights).get(c, 1.0)
        else:
            target[:, i] = coord.default_value
            weight[i] = 1e-3
    if recipe.progression:
        i = coords.index("pelvis_tx")
        target[:, i] = recipe.progression * (times - times[0])
        weight[i] = dict(recipe.weights).get("pelvis_tx", 1e-2)
    return target, weight
