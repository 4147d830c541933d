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

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.sparse import csc_matrix, identity

from ..errors import MotionError
from ..model.types import Model
from ..physics.skeleton import Skeleton

RATE_HZ = 100.0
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
class _Recipe:
    description: str
    duration: float
    keys: dict[str, tuple[tuple[float, float], ...]]   # coordinate -> ((t, deg or m), ...)
    contacts: tuple[tuple[tuple[str, ...], float, float], ...]  # (points, t0, t1)
    balance: tuple[tuple[str, float, float], ...] = ()  # (side, t0, t1): COM over that foot
    progression: float = 0.0                            # m/s of pelvis_tx (walk)


def _stand(t):
    return ((0.0, 0.0), (t, 0.0))


_FRONT_KICK = _Recipe(
    description="standing front kick with the right leg (chamber, snap, retract), left leg in stance",
    duration=1.3,
    keys={
        "hip_flexion_r": ((0, 0), (0.25, 5), (0.45, 55), (0.62, 75), (0.78, 50), (1.05, 5), (1.3, 0)),
        "knee_angle_r": ((0, -3), (0.25, -10), (0.45, -95), (0.62, -15), (0.78, -90), (1.05, -15), (1.3, -3)),
        "ankle_angle_r": ((0, 3), (0.25, 0), (0.45, -15), (0.62, -30), (0.78, -15), (1.05, 0), (1.3, 3)),
        "hip_flexion_l": ((0, 0), (0.25, 3), (0.62, 8), (1.05, 3), (1.3, 0)),
        "knee_angle_l": ((0, -3), (0.25, -10), (0.62, -15), (1.05, -10), (1.3, -3)),
        "ankle_angle_l": ((0, 3), (0.25, 8), (0.62, 10), (1.05, 8), (1.3, 3)),
        "lumbar_extension": ((0, 0), (0.25, -2), (0.62, -12), (1.05, -2), (1.3, 0)),
        "hip_adduction_r": _stand(1.3), "hip_adduction_l": _stand(1.3),
        "hip_rotation_r": _stand(1.3), "hip_rotation_l": _stand(1.3),
        "subtalar_angle_r": _stand(1.3), "subtalar_angle_l": _stand(1.3),
        "mtp_angle_r": _stand(1.3), "mtp_angle_l": _stand(1.3),
        "lumbar_bending": _stand(1.3), "lumbar_rotation": _stand(1.3),
    },
    contacts=((FOOT_L, 0.0, 1.3), (FOOT_R, 0.0, 0.2), (FOOT_R, 1.12, 1.3)),
    balance=(("l", 0.2, 1.12),),
)

_SIDE_KICK = _Recipe(
    description="standing side kick with the right leg (hip abduction, trunk leaning left), left leg in stance",
    duration=1.4,
    keys={
        "hip_adduction_r": ((0, 0), (0.3, -5), (0.5, -35), (0.68, -55), (0.86, -35), (1.15, -3), (1.4, 0)),
        "hip_flexion_r": ((0, 0), (0.3, 5), (0.5, 40), (0.68, 25), (0.86, 40), (1.15, 5), (1.4, 0)),
        "hip_rotation_r": ((0, 0), (0.3, 0), (0.5, 15), (0.68, 25), (0.86, 15), (1.15, 0), (1.4, 0)),
        "knee_angle_r": ((0, -3), (0.3, -10), (0.5, -90), (0.68, -10), (0.86, -85), (1.15, -12), (1.4, -3)),
        "ankle_angle_r": ((0, 3), (0.3, 0), (0.68, -10), (1.15, 0), (1.4, 3)),
        "lumbar_bending": ((0, 0), (0.3, 3), (0.68, 20), (1.15, 3), (1.4, 0)),
        "hip_adduction_l": ((0, 0), (0.3, 3), (0.68, 8), (1.15, 3), (1.4, 0)),
        "knee_angle_l": ((0, -3), (0.3, -10), (0.68, -15), (1.15, -10), (1.4, -3)),
        "ankle_angle_l": ((0, 3), (0.3, 6), (0.68, 8), (1.15, 6), (1.4, 3)),
        "hip_flexion_l": ((0, 0), (0.3, 3), (0.68, 5), (1.15, 3), (1.4, 0)),
        "hip_rotation_l": _stand(1.4), "subtalar_angle_r": _stand(1.4), "subtalar_angle_l": _stand(1.4),
        "mtp_angle_r": _stand(1.4), "mtp_angle_l": _stand(1.4),
        "lumbar_extension": ((0, 0), (0.68, -4), (1.4, 0)), "lumbar_rotation": _stand(1.4),
    },
    contacts=((FOOT_L, 0.0, 1.4), (FOOT_R, 0.0, 0.24), (FOOT_R, 1.22, 1.4)),
    balance=(("l", 0.24, 1.22),),
)

_T_WALK = 1.1
_WALK = _Recipe(
    description="one walking cycle at about 1.2 m/s, from right heel strike to the next",
    duration=_T_WALK,
    keys={
        # Right heel strike at 0, left toe-off 0.11, left heel strike 0.55, right toe-off 0.66.
        "hip_flexion_r": ((0, 28), (0.16, 25), (0.5, -8), (0.62, -10), (0.8, 18), (0.95, 30), (1.1, 28)),
        "knee_angle_r": ((0, -3), (0.14, -17), (0.4, -5), (0.6, -35), (0.78, -62), (0.98, -10), (1.1, -3)),
        "ankle_angle_r": ((0, 0), (0.08, -6), (0.45, 10), (0.6, 0), (0.7, -15), (0.85, 0), (1.1, 0)),
        "hip_flexion_l": ((0, -8), (0.07, -10), (0.25, 18), (0.4, 30), (0.55, 28), (0.71, 25), (1.05, -8), (1.1, -8)),
        "knee_angle_l": ((0, -20), (0.05, -35), (0.23, -62), (0.43, -10), (0.55, -3), (0.69, -17), (0.95, -5), (1.1, -20)),
        "ankle_angle_l": ((0, 5), (0.05, 0), (0.15, -15), (0.3, 0), (0.55, 0), (0.63, -6), (1.0, 10), (1.1, 5)),
        "lumbar_extension": ((0, -3), (0.55, -3), (1.1, -3)),
        "pelvis_tilt": ((0, 0), (1.1, 0)),
        "hip_adduction_r": ((0, 0), (0.2, 4), (0.55, 0), (0.8, -3), (1.1, 0)),
        "hip_adduction_l": ((0, -3), (0.25, 0), (0.55, 0), (0.75, 4), (1.1, -3)),
        "hip_rotation_r": _stand(_T_WALK), "hip_rotation_l": _stand(_T_WALK),
        "subtalar_angle_r": _stand(_T_WALK), "subtalar_angle_l": _stand(_T_WALK),
        "mtp_angle_r": ((0, 0), (0.55, 0), (0.66, 25), (0.75, 0), (1.1, 0)),
        "mtp_angle_l": ((0, 5), (0.11, 20), (0.2, 0), (1.1, 5)),
        "lumbar_bending": _stand(_T_WALK), "lumbar_rotation": _stand(_T_WALK),
    },
    contacts=(
        (HEELS["r"], 0.0, 0.50), (FORE["r"], 0.10, 0.64),
        (FORE["l"], 0.0, 0.10), (HEELS["l"], 0.55, 1.05), (FORE["l"], 0.65, 1.1),
    ),
    progression=1.2,
)

def _sparse(m: ca.DM) -> csc_matrix:
    sp = m.sparsity()
    return csc_matrix((np.asarray(m.nonzeros()), sp.row(), sp.colind()), shape=m.shape)


def _levenberg_marquardt(fun, jac, x, lo, hi, iterations: int = 100) -> np.ndarray:
    """Sparse Levenberg–Marquardt with projection onto the bounds (sparse
    Cholesky of the damped normal equations; the pattern never changes)."""
    r = np.asarray(fun(x)).ravel()
    cost = r @ r
    mu = 1e-6
    eye = identity(len(x), format="csc")
    solver = None
    for _ in range(iterations):
        J = _sparse(jac(x))
        g = J.T @ r
        H = (J.T @ J).tocoo()
        if solver is None:
            pattern = (abs(J).T @ abs(J) + eye).tocsc()
            pattern.sort_indices()
            sp = ca.Sparsity(pattern.shape[0], pattern.shape[1], pattern.indptr.tolist(),
                             pattern.indices.tolist())
            solver = ca.Linsol("lm", "csparsecholesky", sp)
            solver.sfact(ca.DM(sp, 1.0))
        Hdm = ca.project(ca.DM.triplet(H.row.tolist(), H.col.tolist(), ca.DM(H.data), len(x), len(x)),
                         solver.sparsity())
        while True:
            A = Hdm + mu * ca.DM.eye(len(x))
            A = ca.project(A, solver.sparsity())
            try:
                solver.nfact(A)
                step = -np.asarray(solver.solve(A, ca.DM(g))).ravel()
            except RuntimeError:  # numerically indefinite: damp more
                step = np.full(len(x), np.nan)
            cand = np.clip(x + step, lo, hi)
            rc = np.asarray(fun(cand)).ravel()
            if np.all(np.isfinite(step)) and rc @ rc < cost:
                break
            mu *= 10.0
            if mu > 1e8:
                return x
        improvement = cost - rc @ rc
        x, r, cost = cand, rc, rc @ rc
        mu = max(mu / 10.0, 1e-10)
        if improvement < 1e-10 * max(cost, 1e-300) or np.max(np.abs(step)) < 1e-10:
            break
    return x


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
            else:
                target[:, i] = CubicSpline(kt, kv, bc_type="clamped")(times)
            weight[i] = 1.0
        else:
            target[:, i] = coord.default_value
            weight[i] = 1e-3
    if recipe.progression:
        i = coords.index("pelvis_tx")
        target[:, i] = recipe.progression * (times - times[0])
        weight[i] = 1e-2
    return target, weight


def make_motion(name: str, model: Model) -> BuiltinMotion:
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
    return _make(name, model)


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
    x = ca.SX.sym("x", nq * n + 2 * len(phases))
    Q = ca.reshape(x[:nq * n], nq, n)
    FP = ca.reshape(x[nq * n:], 2, len(phases))     # footprint x, z; y = 0
    P, COM = frame(Q)
    # Residuals of one nonlinear least-squares problem (Gauss–Newton friendly).
    res = [ca.vec(ca.repmat(ca.sqrt(ca.DM(weight) / n), 1, n) * (Q - target.T)),
           ca.vec(Q[:, 2:] - 2 * Q[:, 1:-1] + Q[:, :-2]) * np.sqrt(1e2 / n)]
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
        # Static balance: the COM over the centre of the points in contact.
        count = ca.DM(np.maximum(mask.sum(axis=0), 1.0)).T
        res += [10.0 * (COM[0, :] - ca.sum1(M * Px) / count).T,
                10.0 * (COM[2, :] - ca.sum1(M * Pz) / count).T]
    r = ca.vertcat(*res)
    fun = ca.Function("r", [x], [r])
    jac = ca.Function("J", [x], [ca.jacobian(r, x)])
    lbx = np.full(x.numel(), -np.inf)
    ubx = np.full(x.numel(), np.inf)
    for i, c in enumerate(sk.coordinates):
        lo, hi = model.coordinate(c).range
        lbx[i:nq * n:nq], ubx[i:nq * n:nq] = lo, hi
    x0 = np.concatenate([target.T.ravel(order="F"), np.zeros(2 * len(phases))])
    x0_pos = np.asarray(frame(target.T)[0])
    fp0 = []
    for p, t0, t1 in phases:
        i = names.index(p)
        j = int(np.argmin(np.abs(times - t0)))
        fp0 += [x0_pos[3 * i, j], x0_pos[3 * i + 2, j]]
    x0[nq * n:] = fp0
    x0 = np.clip(x0, lbx + 1e-9, ubx - 1e-9)
    xs = _levenberg_marquardt(fun, jac, x0, lbx, ubx)
    q = xs[:nq * n].reshape(nq, n, order="F").T
    fps = xs[nq * n:].reshape(2, len(phases), order="F")
    contacts = []
    for k, (p, t0, t1) in enumerate(phases):
        contacts.append(MotionPhase(p, t0 / recipe.duration, t1 / recipe.duration,
                                    (float(fps[0, k]), 0.0, float(fps[1, k]))))
    side = recipe.balance[0][0] if recipe.balance else None
    return BuiltinMotion(name, recipe.description, sk.coordinates, times, q, tuple(contacts), side)
