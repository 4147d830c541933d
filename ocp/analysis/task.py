"""What a motion does, in the task's own terms: the ``task`` block of metrics.json.

- the effector (a contact point or marker of the model — the kicking toe):
  its peak height above the ground, its peak speed, and its lowest height
  during the middle half of its swing (the swing: the samples where no
  contact point on the effector's foot — its body, the body's parent and
  children — is in contact; the middle half, because at lift-off and
  touch-down every foot point is at the ground);
- torso sway: the range (max − min) over the motion of the angle between the
  trunk body's +Y axis and the vertical, in degrees;
- for gait (a foot comes down at least 10 cm from where it left — a kicking
  foot returns to its footprint, which is no step), per side (contact
  points named ``*_r`` / ``*_l``): stance time (the time the side's points
  are in contact and carry more than 5 % of body weight) and step length
  (the forward (x) distance from the other foot's footprint to this foot's
  at each of its strikes after the start, averaged).

A number that cannot be computed (no effector named or found, no trunk, no
swing, no two-sided contact) is ``None`` — written as ``null``, never 0.
Positions come from the solution's coordinates through the model's own
kinematics (:class:`ocp.physics.skeleton.Skeleton`), speeds from the exact
Jacobian times q̇.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.types import Model
from ..physics.skeleton import Skeleton

KEYS = ("effector", "effector_peak_height_m", "effector_peak_speed_m_s", "effector_min_height_m",
        "torso_sway_deg", "stance_time_s", "step_length_m")
SIDES = ("r", "l")
STANCE_LOAD_SHARE = 0.05
STEP_MIN_M = 0.1


def _point(model: Model, name: str):
    for p in tuple(model.contact_points) + tuple(model.markers):
        if p.name == name:
            return p
    return None


def default_effector(model: Model, sol, sk: Skeleton | None = None) -> str | None:
    """The model's contact point that rises highest in the captured motion
    (the kicking toe of a kick); None without contact points."""
    if not sol.foot_points:
        return None
    pos = point_tracks(sk or Skeleton(model), sol, list(sol.foot_points), sol.q_capture)
    heights = [float(np.max(p[:, 1])) for p in pos]
    return sol.foot_points[int(np.argmax(heights))]


def _q_of_model(model: Model, sol, q: np.ndarray) -> np.ndarray:
    order = list(sol.coordinates)
    return np.column_stack([q[:, order.index(c)] for c in model.independent_coordinates])


def point_tracks(sk: Skeleton, sol, names, q, qd=None):
    """The named contact points' or markers' positions at the
    solution-ordered poses ``q`` — with ``qd`` each followed by its velocity —
    as a list of (n, 3) arrays."""
    model = sk.model
    qs, qds = sk.q, sk.qd
    poses = sk.body_poses(qs)
    outs = []
    for name in names:
        pt = _point(model, name)
        x = sk.point_position(poses, pt.body, pt.location)
        outs.append(x)
        if qd is not None:
            outs.append(ca.mtimes(ca.jacobian(x, qs), qds))
    fn = ca.Function("task_points", [qs, qds], outs).map(len(q))
    qm = _q_of_model(model, sol, q).T
    qdm = _q_of_model(model, sol, qd).T if qd is not None else np.zeros_like(qm)
    res = fn(qm, qdm)
    res = res if isinstance(res, (list, tuple)) else [res]
    return [np.asarray(r).T for r in res]


def _foot_bodies(model: Model, body: str) -> set[str]:
    parent = {j.child.body: j.parent.body for j in model.joints}
    children = {c for c, p in parent.items() if p == body}
    return {body, parent.get(body, body)} | children


def _swing_middle(sol, model: Model, effector_body: str) -> np.ndarray | None:
    foot = _foot_bodies(model, effector_body)
    bodies = {p.name: p.body for p in model.contact_points}
    on_foot = [i for i, n in enumerate(sol.contact_points) if bodies.get(n) in foot]
    if not on_foot or not sol.contact_active.size:
        swing = np.ones(len(sol.t), bool)
    else:
        swing = ~np.any(sol.contact_active[:, on_foot], axis=1)
    if not swing.any():
        return None
    idx = np.flatnonzero(swing)
    # The longest run of swing samples, and its middle half in time.
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    run = max(runs, key=lambda r: sol.t[r[-1]] - sol.t[r[0]])
    a, b = sol.t[run[0]], sol.t[run[-1]]
    mid = run[(sol.t[run] >= a + 0.25 * (b - a)) & (sol.t[run] <= a + 0.75 * (b - a))]
    return mid if mid.size else run


def effector_block(model: Model, sol, effector: str | None, sk: Skeleton | None = None) -> dict:
    sk = sk or Skeleton(model)
    out = dict.fromkeys(KEYS[:4])
    name = effector or default_effector(model, sol, sk)
    if name is None or _point(model, name) is None or not len(sol.t):
        out["effector"] = name
        return out
    pos, vel = point_tracks(sk, sol, [name], sol.q, sol.qd)
    height = pos[:, 1] - sol.ground_height
    out.update(effector=name, effector_peak_height_m=float(np.max(height)),
               effector_peak_speed_m_s=float(np.max(np.linalg.norm(vel, axis=1))))
    mid = _swing_middle(sol, model, _point(model, name).body)
    if mid is not None:
        out["effector_min_height_m"] = float(np.min(height[mid]))
    return out


def torso_sway_deg(model: Model, sol, trunk: str = "torso", sk: Skeleton | None = None) -> float | None:
    if trunk not in {b.name for b in model.bodies} or not len(sol.t):
        return None
    sk = sk or Skeleton(model)
    qs = sk.q
    R, _ = sk.body_poses(qs)[trunk]
    fn = ca.Function("trunk_up", [qs], [R[1, 1]]).map(len(sol.t))
    cos = np.clip(np.asarray(fn(_q_of_model(model, sol, sol.q).T)).ravel(), -1.0, 1.0)
    angle = np.degrees(np.arccos(cos))
    return float(np.max(angle) - np.min(angle))


def _side(name: str) -> str | None:
    for s in SIDES:
        if name.endswith(f"_{s}"):
            return s
    return None


def _is_step(prints) -> bool:
    """A strike after the start, at least STEP_MIN_M from the side's
    previous footprint (a kicking foot returns to where it left)."""
    for (k0, x0, z0), (k1, x1, z1) in zip(prints, prints[1:]):
        if k1 > 0 and np.hypot(x1 - x0, z1 - z0) >= STEP_MIN_M:
            return True
    return bool(prints) and prints[0][0] > 0


def gait_block(model: Model, sol) -> dict:
    """stance_time_s and step_length_m per side; None each unless the
    motion is gait (a foot strikes the ground after the start and both
    sides touch it); a side that never strikes has no step length."""
    names = list(sol.contact_points)
    sides = {s: [i for i, n in enumerate(names) if _side(n) == s] for s in SIDES}
    none = {"stance_time_s": None, "step_length_m": None}
    if not all(sides.values()) or not sol.contact_active.size:
        return none
    w = np.asarray(sol.weights, float)
    w = w / w.sum() * sol.duration            # quadrature weights as seconds
    weight = model.total_mass * float(np.linalg.norm(model.gravity))
    stance, strikes = {}, {}
    for s, idx in sides.items():
        on = np.any(sol.contact_active[:, idx], axis=1)
        # Stance: the side bears weight (vertical ground reaction > 5 % of body weight), so a
        # foot that touches but carries nothing — a limp's weak leg — does not count.
        load = sol.contact_forces[:, idx, 1].sum(axis=1)
        stance[s] = float(np.sum(w[on & (load > STANCE_LOAD_SHARE * weight)]))
        starts = np.flatnonzero(on & ~np.r_[False, on[:-1]])
        prints = []
        for k in starts:
            end = k
            while end + 1 < len(on) and on[end + 1]:
                end += 1
            act = sol.contact_active[k:end + 1][:, idx]
            pts = sol.contact_positions[k:end + 1][:, idx][act]
            prints.append((int(k), float(np.mean(pts[:, 0])), float(np.mean(pts[:, 2]))))
        strikes[s] = prints
    if not any(_is_step(strikes[s]) for s in SIDES):
        return none            # no foot comes down somewhere new: not gait
    forward = _progression(strikes)
    steps = {}
    for s in SIDES:
        other = "l" if s == "r" else "r"
        lengths = []
        for k, x, z in strikes[s]:
            before = [(xo, zo) for ko, xo, zo in strikes[other] if ko < k]
            if k > 0 and before:
                lengths.append(abs(float(np.dot((x - before[-1][0], z - before[-1][1]), forward))))
        steps[s] = float(np.mean(lengths)) if lengths else None
    return {"stance_time_s": stance, "step_length_m": steps}


def _progression(strikes: dict) -> np.ndarray:
    """The horizontal direction of travel (x, z): from the first footprint
    to the last, both sides together; +x when they do not travel (a gait
    on the spot)."""
    prints = sorted(p for side in strikes.values() for p in side)
    if len(prints) >= 2:
        d = np.array([prints[-1][1] - prints[0][1], prints[-1][2] - prints[0][2]])
        if np.linalg.norm(d) >= STEP_MIN_M:
            return d / np.linalg.norm(d)
    return np.array([1.0, 0.0])


def task_metrics(model: Model, sol, *, effector: str | None = None, trunk: str = "torso") -> dict:
    """The ``task`` block (module docstring); ``model`` is the body that
    performed ``sol`` (the changed body)."""
    sk = Skeleton(model)          # one set of pose expressions for all of them
    out = effector_block(model, sol, effector, sk)
    out["torso_sway_deg"] = torso_sway_deg(model, sol, trunk, sk)
    out.update(gait_block(model, sol))
    return out
