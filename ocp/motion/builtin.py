"""Built-in motions for the embedded default model (no external data needed).

Each motion is made by the project itself, in two steps:

1. **Keyframes** of the model's coordinates (degrees, at given times, written
   below) are interpolated by cubic splines with zero end velocities.  The
   timing and ranges follow the usual descriptions of the movements: a
   standing front kick (chamber, snap, retract, ~1.3 s), a side kick
   (hip abduction with the trunk leaning away, ~1.4 s) and one walking cycle
   at about 1.2 m/s (hip 30°…−10°, knee peaking near 60° in swing, ankle
   10°…−15°, 1.1 s).
2. **Grounding**: one least-squares problem over the whole clip (CasADi +
   IPOPT) stays close to the keyframes while holding each contact point in
   its stated phases on a footprint on the ground plane (footprints are
   unknowns, heights 0) and, for the standing motions, keeping the
   centre of mass over the stance foot (static balance, so that the
   conversion starts near a feasible motion).  Pelvis coordinates carry a
   small tracking weight: the feet decide where the pelvis is.

Contact phases are part of the motion (normalised time), so conversions of
built-in motions need no contact detection.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import MotionError
from ..model.types import Model
from ..physics.balance import zmp_on_ground
from ..physics.dynamics import ground_wrench_expr
from ..physics.skeleton import Skeleton
from ..numerics.least_squares import solve_least_squares
from .bspline import BSplineBasis

RATE_HZ = 100.0
KNOT_SPACING_S = 0.08
ZMP_EVERY = 3
BALANCE_RAMP_S = 0.35
FOOT_R = ("heel_medial_r", "heel_lateral_r", "first_metatarsal_r", "fifth_metatarsal_r", "toe_tip_r")
FOOT_L = tuple(n.replace("_r", "_l") for n in FOOT_R)
HEELS = {"r": FOOT_R[:2], "l": FOOT_L[:2]}
FORE = {"r": FOOT_R[2:], "l": FOOT_L[2:]}


@dataclass(frozen=True)
class MotionPhase:
    point: str
    start: float   # normalised time
    end: float
    footprint: tuple[float, float, float]


@dataclass(frozen=True)
class BuiltinMotion:
    name: str
    description: str
    coordinates: tuple[str, ...]
    times: np.ndarray
    q: np.ndarray                 # (n, nq) radians / metres
    contacts: tuple[MotionPhase, ...]
    balance_over: str | None = None


@dataclass(frozen=True)
class _Gait:
    """What makes a recipe a gait cycle: it repeats with the pelvis
    ``stride_m`` further forward (keyframes are periodic splines, and the
    motion's values, velocities and accelerations at the end equal those at
    the start), and its ZMP stays ``zmp_margin_m`` inside the support polygon
    of the points in contact (or on the segment, when only two are)."""
    stride_m: float
    zmp_margin_m: float = 0.01
    zmp_weight: float = 30.0
    periodicity_weight: float = 100.0


@dataclass(frozen=True)
class _Recipe:
    description: str
    duration: float
    keys: dict[str, tuple[tuple[float, float], ...]]   # coordinate -> ((t, deg or m), ...)
    contacts: tuple[tuple[tuple[str, ...], float, float], ...]  # (points, t0, t1)
    balance: tuple[tuple[str, float, float], ...] = ()  # (side, t0, t1): COM over that foot
    progression: float = 0.0                            # m/s of pelvis_tx (walk)
    weights: tuple[tuple[str, float], ...] = ()         # tracking weights other than 1
    smoothing: float = 1e-5                             # weight of the mean squared q̈
    gait: _Gait | None = None


def _stand(t):
    return ((0.0, 0.0), (t, 0.0))


_FRONT_KICK = _Recipe(
    description="standing front kick with the right leg: weight shift, chamber, snap, retract, "
                "lower; left leg in stance",
    duration=1.8,
    keys={
        "hip_flexion_r": ((0, 0), (0.4, 3), (0.8, 50), (1.0, 58), (1.2, 45), (1.55, 5), (1.8, 0)),
        "knee_angle_r": ((0, -3), (0.4, -8), (0.8, -90), (1.0, -25), (1.2, -85), (1.55, -12), (1.8, -3)),
        "ankle_angle_r": ((0, 3), (0.4, 0), (0.8, -10), (1.0, -20), (1.2, -10), (1.55, 0), (1.8, 3)),
        "hip_flexion_l": ((0, 0), (0.4, 3), (1.0, 8), (1.55, 3), (1.8, 0)),
        "knee_angle_l": ((0, -3), (0.4, -10), (1.0, -15), (1.55, -10), (1.8, -3)),
        "ankle_angle_l": ((0, 3), (0.4, 7), (1.0, 9), (1.55, 7), (1.8, 3)),
        "lumbar_extension": ((0, 0), (0.4, -1), (1.0, -6), (1.55, -1), (1.8, 0)),
        "hip_adduction_r": _stand(1.8), "hip_adduction_l": _stand(1.8),
        "hip_rotation_r": _stand(1.8), "hip_rotation_l": _stand(1.8),
        "subtalar_angle_r": _stand(1.8), "subtalar_angle_l": _stand(1.8),
        "mtp_angle_r": _stand(1.8), "mtp_angle_l": _stand(1.8),
        "lumbar_bending": _stand(1.8), "lumbar_rotation": _stand(1.8),
    },
    contacts=((FOOT_L, 0.0, 1.8), (FOOT_R, 0.0, 0.45), (FOOT_R, 1.5, 1.8)),
    balance=(("l", 0.45, 1.5),),
)

_SIDE_KICK = _Recipe(
    description="standing side kick with the right leg (hip abduction, trunk leaning left), "
                "left leg in stance",
    duration=1.9,
    keys={
        "hip_adduction_r": ((0, 0), (0.45, -3), (0.8, -25), (1.0, -40), (1.2, -25), (1.6, -3), (1.9, 0)),
        "hip_flexion_r": ((0, 0), (0.45, 3), (0.8, 35), (1.0, 25), (1.2, 35), (1.6, 5), (1.9, 0)),
        "hip_rotation_r": ((0, 0), (0.45, 0), (0.8, 10), (1.0, 20), (1.2, 10), (1.6, 0), (1.9, 0)),
        "knee_angle_r": ((0, -3), (0.45, -8), (0.8, -85), (1.0, -20), (1.2, -80), (1.6, -12), (1.9, -3)),
        "ankle_angle_r": ((0, 3), (0.45, 0), (1.0, -10), (1.6, 0), (1.9, 3)),
        "lumbar_bending": ((0, 0), (0.45, 2), (1.0, 12), (1.6, 2), (1.9, 0)),
        "hip_adduction_l": ((0, 0), (0.45, 2), (1.0, 6), (1.6, 2), (1.9, 0)),
        "knee_angle_l": ((0, -3), (0.45, -10), (1.0, -15), (1.6, -10), (1.9, -3)),
        "ankle_angle_l": ((0, 3), (0.45, 6), (1.0, 8), (1.6, 6), (1.9, 3)),
        "hip_flexion_l": ((0, 0), (0.45, 3), (1.0, 5), (1.6, 3), (1.9, 0)),
        "hip_rotation_l": _stand(1.9), "subtalar_angle_r": _stand(1.9), "subtalar_angle_l": _stand(1.9),
        "mtp_angle_r": _stand(1.9), "mtp_angle_l": _stand(1.9),
        "lumbar_extension": ((0, 0), (1.0, -3), (1.9, 0)), "lumbar_rotation": _stand(1.9),
    },
    contacts=((FOOT_L, 0.0, 1.9), (FOOT_R, 0.0, 0.5), (FOOT_R, 1.55, 1.9)),
    balance=(("l", 0.5, 1.55),),
)

# ---------------------------------------------------------------- walking
# One gait cycle, written in percent of the cycle for the right side in the
# clinical sign convention (flexion, dorsiflexion, adduction positive); the
# left side is the same half a cycle later.  Values follow the usual
# normative descriptions of level walking at a comfortable speed (Perry;
# Winter): hip 30° at heel strike extending to −10° late in stance, knee 4°
# at heel strike, 18° loading-response flexion, 63° peak in swing, ankle 0°
# at heel strike, 9° plantarflexion in loading response, 10° dorsiflexion in
# terminal stance, 18° plantarflexion just after toe-off.
_GAIT_SAGITTAL = {
    "hip_flexion": ((0, 30), (10, 27), (20, 19), (30, 9), (40, 0), (50, -8), (56, -10), (62, -5),
                    (70, 8), (78, 21), (86, 30), (93, 31)),
    "knee_flexion": ((0, 4), (7, 12), (15, 18), (25, 13), (35, 6), (42, 5), (50, 12), (56, 25),
                     (62, 40), (68, 56), (73, 63), (78, 60), (86, 38), (93, 12), (97, 5)),
    "ankle_angle": ((0, 0), (7, -9), (14, -3), (25, 4), (35, 7), (45, 10), (51, 7), (56, 0),
                    (62, -14), (66, -18), (72, -10), (80, -3), (90, 0)),
    # Toe dorsiflexion while the heel rises and the foot rolls over the
    # metatarsal heads (light weight: the ground decides).
    "mtp_angle": ((0, 0), (40, 0), (50, 12), (57, 26), (62, 38), (68, 20), (76, 0)),
    "hip_adduction": ((0, 2), (12, 6), (30, 4), (50, -1), (62, -5), (75, -3), (88, 0)),
    "hip_rotation": ((0, 0), (50, 0)),
    "subtalar_angle": ((0, 0), (50, 0)),
}
# Pelvis and lumbar: small frontal/transverse motion.  Pelvis list: the
# swing side drops in loading response; pelvis rotation: the leading side
# forward at heel strike; the (rigid, armless) trunk counter-rotates and
# stays upright.
_GAIT_TRUNK = {
    "pelvis_tilt": ((0, -3), (12, -4), (30, -2.5), (50, -3), (62, -4), (80, -2.5)),
    "pelvis_list": ((0, 0), (12, -4), (30, -2), (50, 0), (62, 4), (80, 2)),
    "pelvis_rotation": tuple((p, 4 * np.cos(2 * np.pi * p / 100)) for p in range(0, 100, 10)),
    "lumbar_rotation": tuple((p, -2.5 * np.cos(2 * np.pi * p / 100)) for p in range(0, 100, 10)),
    "lumbar_bending": ((0, 0), (12, 3), (30, 1.5), (50, 0), (62, -3), (80, -1.5)),
    "lumbar_extension": ((0, 1), (50, 1)),
}
_GAIT_WEIGHTS = {"hip_flexion": 1.0, "knee_flexion": 1.0, "ankle_angle": 1.0, "mtp_angle": 0.05,
                 "hip_adduction": 0.3, "hip_rotation": 0.3, "subtalar_angle": 0.1,
                 "pelvis_tilt": 0.3, "pelvis_list": 0.3, "pelvis_rotation": 0.3,
                 "lumbar_rotation": 0.3, "lumbar_bending": 0.3, "lumbar_extension": 0.3}
# Contact events of the right foot (fractions of the cycle): heel strike at
# 0, foot flat, heel-off, toe-off; the left foot has them half a cycle later.
_HEEL_STRIKE, _FOOT_FLAT, _HEEL_OFF, _TOE_OFF = 0.0, 0.08, 0.40, 0.62
_T_WALK = 1.1      # s: 109 steps/min
_STRIDE = 1.32     # m: two steps of 0.66 m, 1.2 m/s


def _shifted(table, shift: float, sign: float = 1.0):
    """A periodic keyframe table (percent) half a cycle later, wrapped."""
    return tuple(sorted(((p + shift) % 100.0, sign * v) for p, v in table))


def _periodic_keys(table, duration: float):
    """Percent table → (t, value) keys over one period, closed (first key
    repeated one period later) so a periodic spline goes through them."""
    pts = sorted(table)
    pts = pts + [(pts[0][0] + 100.0, pts[0][1])]
    return tuple((p / 100.0 * duration, float(v)) for p, v in pts)


def _gait_keys(duration: float) -> dict:
    keys, weights = {}, {}
    for joint, table in _GAIT_SAGITTAL.items():
        sign = -1.0 if joint == "knee_flexion" else 1.0      # OpenSim knee: flexion negative
        coord = "knee_angle" if joint == "knee_flexion" else joint
        for side, shift in (("r", 0.0), ("l", 50.0)):
            keys[f"{coord}_{side}"] = _periodic_keys(_shifted(table, shift, sign), duration)
            weights[f"{coord}_{side}"] = _GAIT_WEIGHTS[joint]
    for coord, table in _GAIT_TRUNK.items():
        keys[coord] = _periodic_keys(table, duration)
        weights[coord] = _GAIT_WEIGHTS[coord]
    return keys, tuple(weights.items())


def _gait_contacts(duration: float):
    """Rolling contact: heel points from heel strike to heel-off, metatarsal
    heads from foot flat to toe-off, the toe tip while the foot is flat."""
    T = duration
    out = []
    for side, shift in (("r", 0.0), ("l", 0.5)):
        heel, fore = HEELS[side], FORE[side]
        for pts, a, b in ((heel, _HEEL_STRIKE, _HEEL_OFF), (fore[:2], _FOOT_FLAT, _TOE_OFF),
                          (fore[2:], _FOOT_FLAT, _HEEL_OFF)):
            a, b = a + shift, b + shift
            if b <= 1.0 + 1e-12:
                out.append((pts, a * T, b * T))
            else:   # wraps round: the end of this cycle and the start of the next
                out.append((pts, 0.0, (b - 1.0) * T))
                out.append((pts, a * T, T))
    return tuple(out)


_WALK_KEYS, _WALK_WEIGHTS = _gait_keys(_T_WALK)
_WALK = _Recipe(
    description="one level walking cycle at 1.2 m/s (step 0.66 m, 109 steps/min), from right heel "
                "strike to the next; loops",
    duration=_T_WALK,
    keys=_WALK_KEYS,
    contacts=_gait_contacts(_T_WALK),
    progression=_STRIDE / _T_WALK,
    weights=_WALK_WEIGHTS,
    gait=_Gait(stride_m=_STRIDE),
)

RECIPES = {"front-kick": _FRONT_KICK, "side-kick": _SIDE_KICK, "walk": _WALK}


def builtin_names() -> tuple[str, ...]:
    return tuple(RECIPES)


def _keyframe_curves(recipe: _Recipe, model: Model, times: np.ndarray):
    coords = model.independent_coordinates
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
        weight[i] = 1e-2
    return target, weight


DATA_DIR = Path(__file__).with_name("data")


def skeleton_fingerprint(model: Model) -> str:
    """Hash of what a motion depends on: bodies, joints, coordinates, contacts
    (not muscles: a weakened model moves the same captured motion)."""
    key = repr((model.bodies, model.joints, model.coordinates, model.contact_points))
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def save_motion(motion: BuiltinMotion, model: Model, path: Path) -> None:
    from ..io import atomic_write_text
    doc = {"format": "ocp-builtin-motion", "version": 1, "name": motion.name,
           "description": motion.description, "model_fingerprint": skeleton_fingerprint(model),
           "made_by": "ocp.motion.builtin (tools/make_builtin_motions.py)",
           "coordinates": list(motion.coordinates), "times": motion.times.tolist(),
           "q": motion.q.tolist(), "balance_over": motion.balance_over,
           "contacts": [{"point": c.point, "start": c.start, "end": c.end,
                         "footprint": list(c.footprint)} for c in motion.contacts]}
    atomic_write_text(path, json.dumps(doc) + "\n")


def _stored(name: str, model: Model) -> BuiltinMotion | None:
    path = DATA_DIR / f"{name}.json"
    if not path.is_file():
        return None
    doc = json.loads(path.read_text())
    if doc.get("model_fingerprint") != skeleton_fingerprint(model):
        return None
    return BuiltinMotion(doc["name"], doc["description"], tuple(doc["coordinates"]),
                         np.asarray(doc["times"], float), np.asarray(doc["q"], float),
                         tuple(MotionPhase(c["point"], c["start"], c["end"], tuple(c["footprint"]))
                               for c in doc["contacts"]), doc.get("balance_over"))


def make_motion(name: str, model: Model, *, regenerate: bool = False) -> BuiltinMotion:
    """The built-in motion ``name`` for ``model``: read from the package when
    it was made for this skeleton (the default model), otherwise generated
    (about two minutes)."""
    try:
        recipe = RECIPES[name]
    except KeyError:
        raise MotionError(f"unknown built-in motion '{name}'; choose one of: {', '.join(RECIPES)}") from None
    points = {c.name: c for c in model.contact_points}
    missing = sorted({p for pts, _, _ in recipe.contacts for p in pts} - set(points))
    missing_coords = sorted(set(recipe.keys) - set(model.independent_coordinates))
    if missing or missing_coords:
        raise MotionError(f"built-in motion '{name}' is made for the default model; this model lacks "
                          + ", ".join(missing + missing_coords), source=model.name)
    if not regenerate:
        stored = _stored(name, model)
        if stored is not None:
            return stored
    return _make(name, model)


def _spline_rows(basis: BSplineBasis, s: np.ndarray, duration: float, d: int) -> ca.DM:
    """Transposed basis matrix of the d-th time derivative at s, sparse."""
    return ca.sparsify(ca.DM(basis.matrix(s, d).T / duration ** d), 1e-14)


def _zmp_of_spline(sk: Skeleton, Cq, basis: BSplineBasis, s: np.ndarray, duration: float):
    """ZMP (x, z rows) of the motion at normalised times s, from inverse
    dynamics on the spline's exact derivatives."""
    Qs, Qds, Qdds = (ca.mtimes(Cq.T, _spline_rows(basis, s, duration, d)) for d in (0, 1, 2))
    F, Mo = ground_wrench_expr(sk)
    zmp = ca.Function("zmp", [sk.q, sk.qd, sk.qdd], [zmp_on_ground(F, Mo)]).map(len(s))(Qs, Qds, Qdds)
    return zmp[[0, 2], :]


def _periodicity_residuals(gait: _Gait, Cq, basis: BSplineBasis, nq: int, i_tx: int) -> list:
    """End state = start state (values, s-velocities, s-accelerations), the
    pelvis one stride further forward: the cycle loops seamlessly."""
    shift = np.zeros(nq)
    shift[i_tx] = gait.stride_m
    out = []
    for d in (0, 1, 2):
        E = basis.matrix([0.0, 1.0], d)
        gap = ca.mtimes(Cq.T, ca.DM(E[1] - E[0]))
        if d == 0:
            gap = gap - shift
        out.append(np.sqrt(gait.periodicity_weight) * gap)
    return out


def _support_residuals(gait: _Gait, zmp, FP, active: list[list[int]], fp_values: np.ndarray) -> list:
    """Penalties that keep the ZMP of frame j inside the support polygon of
    the contact phases active there (``active[j]``: phase indices).  The
    polygon's vertices are the footprint unknowns; which of them form the
    hull, and in what order, is read off ``fp_values`` (a first solution).
    With two vertices the support is a segment: the ZMP sits on its line,
    within the margin of its ends."""
    from scipy.spatial import ConvexHull, QhullError
    w, m = np.sqrt(gait.zmp_weight), gait.zmp_margin_m
    out = []
    for j, ks in enumerate(active):
        if not ks:
            continue
        pts = fp_values[:, ks].T
        try:
            hull = [ks[v] for v in ConvexHull(pts).vertices]     # counter-clockwise in (x, z)
        except (QhullError, ValueError):
            d = pts - pts.mean(axis=0)
            t = d @ np.linalg.svd(d, full_matrices=False)[2][0]
            hull = [ks[int(np.argmin(t))], ks[int(np.argmax(t))]]
        p = zmp[:, j]
        if len(hull) == 2:
            a, b = FP[:, hull[0]], FP[:, hull[1]]
            e = b - a
            L = ca.norm_2(e)
            along = ca.dot(p - a, e) / L
            normal = (e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / L
            out += [w * normal, w * ca.fmin(along - m, 0.0), w * ca.fmin(L - m - along, 0.0)]
            continue
        for a_k, b_k in zip(hull, hull[1:] + hull[:1]):
            a, b = FP[:, a_k], FP[:, b_k]
            e = b - a
            inside = (e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / ca.norm_2(e)
            out.append(w * ca.fmin(inside - m, 0.0))
    return out


@lru_cache(maxsize=8)
def _make(name: str, model: Model) -> BuiltinMotion:
    recipe = RECIPES[name]
    sk = Skeleton(model)
    n = int(round(recipe.duration * RATE_HZ)) + 1
    times = np.linspace(0.0, recipe.duration, n)
    target, weight = _keyframe_curves(recipe, model, times)
    nq = sk.nq
    points = {c.name: c for c in model.contact_points}
    poses = sk.body_poses(sk.q)
    com = sk.center_of_mass(poses)
    names = tuple(points)
    pos = ca.vertcat(*[sk.point_position(poses, points[p].body, points[p].location) for p in names])
    frame = ca.Function("frame", [sk.q], [pos, com]).map(n)
    phases = [(p, t0, t1) for pts, t0, t1 in recipe.contacts for p in pts]
    # The motion is a cubic B-spline (smooth by construction: no frame jitter
    # that would throw the ZMP about), sampled at RATE_HZ.
    basis = BSplineBasis(max(4, int(round(recipe.duration / KNOT_SPACING_S))))
    B = basis.matrix(times / recipe.duration)
    B2 = basis.matrix(times / recipe.duration, 2) / recipe.duration ** 2
    nb = basis.n_coefficients
    x = ca.SX.sym("x", nq * nb + 2 * len(phases))
    Cq = ca.reshape(x[:nq * nb], nb, nq)
    Q = ca.mtimes(Cq.T, ca.sparsify(ca.DM(B.T), 1e-14))
    Qdd = ca.mtimes(Cq.T, ca.sparsify(ca.DM(B2.T), 1e-14))
    FP = ca.reshape(x[nq * nb:], 2, len(phases))     # footprint x, z; y = 0
    P, COM = frame(Q)
    # Residuals of one nonlinear least-squares problem (Gauss–Newton friendly).
    res = [ca.vec(ca.repmat(ca.sqrt(ca.DM(weight) / n), 1, n) * (Q - target.T)),
           ca.vec(Qdd) * np.sqrt(recipe.smoothing / n)]
    # Footprint targets: point k of frame j sits on the footprint of the phase
    # that covers it (x, z unknown, y = 0).
    nc = len(names)
    mask = np.zeros((nc, n))
    sel = np.zeros((nc * n, len(phases)))
    for k, (p, t0, t1) in enumerate(phases):
        i = names.index(p)
        on = np.flatnonzero((times >= t0 - 1e-9) & (times <= t1 + 1e-9))
        mask[i, on] = 1.0
        sel[on * nc + i, k] = 1.0
    Px, Py, Pz = P[0::3, :], P[1::3, :], P[2::3, :]
    M = ca.DM(mask)
    Tx = ca.reshape(ca.mtimes(ca.DM(sel), FP[0, :].T), nc, n)
    Tz = ca.reshape(ca.mtimes(ca.DM(sel), FP[1, :].T), nc, n)
    on_idx = np.flatnonzero(mask.ravel(order="F"))
    w_fp = np.sqrt(1e3)
    res += [w_fp * ca.vec(Px - Tx)[on_idx], w_fp * ca.vec(Py)[on_idx], w_fp * ca.vec(Pz - Tz)[on_idx]]
    # Points off the ground stay above it.
    off_idx = np.flatnonzero(mask.ravel(order="F") == 0)
    res.append(w_fp * ca.fmin(ca.vec(Py)[off_idx], 0.0))
    if recipe.balance:
        # Static balance: the COM over the stance foot while the other is up,
        # moving there (and back) smoothly over BALANCE_RAMP_S of double support.
        side, b0, b1 = recipe.balance[0]
        stance = [names.index(p) for p in (FOOT_L if side == "l" else FOOT_R)]
        both = [names.index(p) for p in FOOT_L + FOOT_R]
        ramp = np.clip(np.minimum((times - (b0 - BALANCE_RAMP_S)) / BALANCE_RAMP_S,
                                  ((b1 + BALANCE_RAMP_S) - times) / BALANCE_RAMP_S), 0.0, 1.0)
        ramp = ca.DM(ramp * ramp * (3 - 2 * ramp)).T
        # Dynamic balance: the ZMP of the motion (from inverse dynamics on the
        # spline's exact accelerations) follows the same target, every
        # ZMP_EVERY-th frame.
        sub = np.arange(0, n, ZMP_EVERY)
        Bd = basis.matrix(times[sub] / recipe.duration, 1) / recipe.duration
        Qs = ca.mtimes(Cq.T, ca.sparsify(ca.DM(B[sub].T), 1e-14))
        Qds = ca.mtimes(Cq.T, ca.sparsify(ca.DM(Bd.T), 1e-14))
        Qdds = ca.mtimes(Cq.T, ca.sparsify(ca.DM(B2[sub].T), 1e-14))
        F, Mo = ground_wrench_expr(sk)
        zmp = ca.Function("zmp", [sk.q, sk.qd, sk.qdd], [zmp_on_ground(F, Mo)]).map(len(sub))(Qs, Qds, Qdds)
        for axis, Pa in ((0, Px), (2, Pz)):
            c_st = sum(Pa[i, :] for i in stance) / len(stance)
            c_both = sum(Pa[i, :] for i in both) / len(both)
            goal = c_both + ramp * (c_st - c_both)
            res.append(3.0 * (COM[axis, :] - goal).T)
            res.append(3.0 * (zmp[axis, :] - goal[0, sub]).T)
    if recipe.gait is not None:
        res += _periodicity_residuals(recipe.gait, Cq, basis, nq, sk.coordinates.index("pelvis_tx"))
    r = ca.vertcat(*res)
    lbx = np.full(x.numel(), -np.inf)
    ubx = np.full(x.numel(), np.inf)
    for i, c in enumerate(sk.coordinates):
        lo, hi = model.coordinate(c).range
        lbx[i * nb:(i + 1) * nb], ubx[i * nb:(i + 1) * nb] = lo, hi
    C0 = np.linalg.lstsq(B, target, rcond=None)[0]
    x0 = np.concatenate([C0.ravel(order="F"), np.zeros(2 * len(phases))])
    x0_pos = np.asarray(frame(target.T)[0])
    fp0 = []
    for p, t0, t1 in phases:
        i = names.index(p)
        j = int(np.argmin(np.abs(times - t0)))
        fp0 += [x0_pos[3 * i, j], x0_pos[3 * i + 2, j]]
    x0[nq * nb:] = fp0
    x0 = np.clip(x0, lbx + 1e-9, ubx - 1e-9)
    xs, info = solve_least_squares(r, x, x0, lbx, ubx)
    if recipe.gait is not None:
        # Second pass, from the grounded cycle: add the ZMP-in-support terms
        # (their polygons are read off the first pass's footprints).
        active = [[k for k, (p, t0, t1) in enumerate(phases) if t0 - 1e-9 <= t <= t1 + 1e-9]
                  for t in times]
        zmp = _zmp_of_spline(sk, Cq, basis, times / recipe.duration, recipe.duration)
        fp1 = xs[nq * nb:].reshape(2, len(phases), order="F")
        r = ca.vertcat(r, *_support_residuals(recipe.gait, zmp, FP, active, fp1))
        print("stage1", info)  # DEBUG
        xs, info = solve_least_squares(r, x, xs, lbx, ubx, max_iter=500)
        print("stage2", info)  # DEBUG
    q = B @ xs[:nq * nb].reshape(nb, nq, order="F")
    fps = xs[nq * nb:].reshape(2, len(phases), order="F")
    contacts = []
    for k, (p, t0, t1) in enumerate(phases):
        contacts.append(MotionPhase(p, t0 / recipe.duration, t1 / recipe.duration,
                                    (float(fps[0, k]), 0.0, float(fps[1, k]))))
    side = recipe.balance[0][0] if recipe.balance else None
    return BuiltinMotion(name, recipe.description, sk.coordinates, times, q, tuple(contacts), side)
