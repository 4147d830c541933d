"""The paper's claims, checked on the metrics of its experiments.

Each claim reads the metrics.json of one or more experiments (the scenario
files of scenarios/paper/, by file stem) and returns what it measured and
whether the claim holds.  A difference smaller than the resolution below
counts as no difference — "lower" means lower by at least 1 mm, "slower"
by at least 1 cm/s, "more sway" by at least 0.1° — so a claim never passes
on solver noise.  A claim whose experiments did not run (or did not
produce the numbers) has ``pass: null``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..study.record import PERFORMED_BALANCE_RMS, PERFORMED_TAU_RMS

HEIGHT_M = 1e-3
SPEED_M_S = 1e-2
ANGLE_DEG = 0.1
TAU_RMS = PERFORMED_TAU_RMS           # N·m
BALANCE_RMS = PERFORMED_BALANCE_RMS
PENETRATION_M = 0.005


class Missing(Exception):
    """An experiment's number is not there."""


@dataclass(frozen=True)
class Claim:
    experiment: str
    claim: str
    needs: tuple[str, ...]
    check: Callable[[dict], tuple[dict, bool]]


def _task(metrics: dict, name: str, key: str, rep: int | None = None) -> float:
    m = metrics.get(name)
    if m is None:
        raise Missing(name)
    if rep is not None:
        reps = {r.get("index"): r for r in m.get("repetitions", [])}
        block = (reps.get(rep) or {}).get("task") or {}
    else:
        block = m.get("task") or {}
    value = block.get(key)
    if value is None:
        raise Missing(f"{name}: {key}")
    return value


def _less(a: float, b: float, tol: float) -> bool:
    return a < b - tol


def _fatigue(m):
    h = {r: _task(m, "front_kick_fatigue", "effector_peak_height_m", r) for r in (1, 20, 50)}
    sway = {r: _task(m, "front_kick_fatigue", "torso_sway_deg", r) for r in (1, 50)}
    measured = {"peak_height_m": h, "torso_sway_deg": sway}
    ok = _less(h[50], h[20], HEIGHT_M) and _less(h[20], h[1], HEIGHT_M) and _less(sway[1], sway[50], ANGLE_DEG)
    return measured, ok


def _spring(m):
    keys = ("effector_peak_height_m", "effector_min_height_m")
    free = {k: _task(m, "side_kick", k) for k in keys}
    pulled = {k: _task(m, "side_kick_spring", k) for k in keys}
    ok = all(_less(pulled[k], free[k], HEIGHT_M) for k in keys)
    return {"without_spring": free, "with_spring": pulled}, ok


def _bodies(*names):
    def get(m):
        return {n: {"peak_height_m": _task(m, f"kick_{n}", "effector_peak_height_m"),
                    "peak_speed_m_s": _task(m, f"kick_{n}", "effector_peak_speed_m_s")} for n in names}
    return get


def _skinny(m):
    b = _bodies("skinny", "default")(m)
    ok = (_less(b["skinny"]["peak_height_m"], b["default"]["peak_height_m"], HEIGHT_M)
          and _less(b["skinny"]["peak_speed_m_s"], b["default"]["peak_speed_m_s"], SPEED_M_S))
    return b, ok


def _macho(m):
    b = _bodies("macho", "skinny", "default")(m)
    ok = (_less(b["skinny"]["peak_height_m"], b["macho"]["peak_height_m"], HEIGHT_M)
          and _less(b["skinny"]["peak_speed_m_s"], b["macho"]["peak_speed_m_s"], SPEED_M_S)
          and b["macho"]["peak_height_m"] >= b["default"]["peak_height_m"] - HEIGHT_M)
    return b, ok


def _more_macho(m):
    b = _bodies("more_macho", "macho")(m)
    return b, _less(b["more_macho"]["peak_speed_m_s"], b["macho"]["peak_speed_m_s"], SPEED_M_S)


def _feasible(name):
    def check(m):
        mt = m.get(name)
        if mt is None or mt.get("tau_ext_rms") is None:
            raise Missing(name)
        return ({"converged": mt.get("converged"), "tau_ext_rms": mt["tau_ext_rms"]},
                bool(mt.get("converged")) and mt["tau_ext_rms"] < TAU_RMS)
    return check


def _asymmetry(m, name):
    out = {}
    for key in ("stance_time_s", "step_length_m"):
        sides = (m.get(name) or {}).get("task", {}).get(key) or {}
        r, l = sides.get("r"), sides.get("l")
        out[key] = None if r is None or l is None or (r + l) == 0 else abs(r - l) / (0.5 * (r + l))
    if all(v is None for v in out.values()):
        raise Missing(f"{name}: stance_time_s / step_length_m")
    return out


def _limp(m):
    normal, limp = _asymmetry(m, "gait_normal"), _asymmetry(m, "gait_limp")
    ok = any(limp[k] is not None and normal[k] is not None and limp[k] > normal[k] + 0.01
             for k in limp)
    return {"asymmetry_normal": normal, "asymmetry_limp": limp}, ok


def _slope(m):
    mt = m.get("gait_slope")
    if mt is None:
        raise Missing("gait_slope")
    return {"converged": mt.get("converged"), "tau_ext_rms": mt.get("tau_ext_rms"),
            "footprints": "fixed"}, bool(mt.get("converged"))


def _ipopt_vs_bfgs(m):
    ip, bf = m.get("kick_ipopt_vs_bfgs/method=ipopt"), m.get("kick_ipopt_vs_bfgs/method=bfgs")
    if ip is None or bf is None:
        raise Missing("kick_ipopt_vs_bfgs")
    measured = {s: {"converged": r.get("converged"), "objective": r.get("objective"),
                    "solve_wall_s": r.get("solve_wall_s"), "iterations": r.get("iterations")}
                for s, r in (("ipopt", ip), ("bfgs", bf))}
    ok = (bool(ip.get("converged")) and ip.get("objective") is not None and bf.get("objective") is not None
          and ip["objective"] <= bf["objective"] * (1 + 1e-6) + 1e-12)
    return measured, ok


CLAIMS = (
    Claim("front_kick_fatigue", "peak effector height at repetition 50 < at 20 < at 1; torso sway "
          "at 50 > at 1", ("front_kick_fatigue",), _fatigue),
    Claim("side_kick_spring", "with the spring the effector's peak height is lower, and its lowest "
          "height in mid-swing is lower (passes close to the ground)", ("side_kick", "side_kick_spring"),
          _spring),
    Claim("kick_skinny", "the skinny body kicks lower and slower than the default body",
          ("kick_skinny", "kick_default"), _skinny),
    Claim("kick_macho", "macho kicks higher and faster than skinny, and at least as high as the "
          "default body", ("kick_macho", "kick_skinny", "kick_default"), _macho),
    Claim("kick_more_macho", "more macho kicks slower than macho (the added leg mass)",
          ("kick_more_macho", "kick_macho"), _more_macho),
    Claim("kick_child", "converges with τ_ext RMS < 0.1 N·m", ("kick_child",), _feasible("kick_child")),
    Claim("kick_giant", "converges with τ_ext RMS < 0.1 N·m", ("kick_giant",), _feasible("kick_giant")),
    Claim("gait_limp", "right/left asymmetry of stance time or step length larger than in the normal "
          "gait", ("gait_limp", "gait_normal"), _limp),
    Claim("gait_slope", "converges on the 30° slope with the footprints held", ("gait_slope",), _slope),
    Claim("kick_ipopt_vs_bfgs", "IPOPT (exact Hessian) converges to an objective no worse than the "
          "paper's BFGS on the same problem", ("kick_ipopt_vs_bfgs",), _ipopt_vs_bfgs),
)


def every_motion(name: str, metrics: dict) -> dict:
    """The claim every converted motion must meet."""
    keys = ("converged", "tau_ext_rms", "balance_residual_rms", "ground_penetration_max_m")
    measured = {k: metrics.get(k) for k in keys}
    ok = (metrics.get("converged") is True
          and (metrics.get("tau_ext_rms") is not None and metrics["tau_ext_rms"] < TAU_RMS)
          and (metrics.get("balance_residual_rms") is not None and metrics["balance_residual_rms"] < BALANCE_RMS)
          and (metrics.get("ground_penetration_max_m") is None
               or metrics["ground_penetration_max_m"] < PENETRATION_M))
    return {"experiment": name, "claim": "converged, τ_ext RMS < 0.1 N·m, balance residual RMS < 0.1, "
            "ground penetration < 5 mm", "measured": measured, "pass": ok}


def evaluate(metrics: dict) -> list[dict]:
    """Every claim on ``metrics`` ({experiment: metrics.json}); then the
    claim every converted motion meets, per experiment run."""
    out = []
    for c in CLAIMS:
        try:
            measured, ok = c.check(metrics)
        except Missing as exc:
            measured, ok = {"missing": str(exc)}, None
        out.append({"experiment": c.experiment, "claim": c.claim, "measured": measured, "pass": ok})
    for name, m in sorted(metrics.items()):
        if "repetitions" in m:
            for r in m["repetitions"]:
                if r.get("task") is not None:
                    entry = every_motion(f"{name}#{r['index']}", r)
                    out.append(entry)
            continue
        out.append(every_motion(name, m))
    return out
