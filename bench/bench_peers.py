"""ocp's inverse mode beside OpenSim's own tools, measured in the same run.

Needs the peer environment (``make peers-env``: the ``opensim`` 4.6 wheel in
.venv-peers); without it the section is skipped and says so.  Every tool
runs as its own process (``import opensim`` and ``import casadi`` cannot
share one) and is timed whole, start-up and reading included:

* against **MocoInverse** (Moco's 3D walking example, its own settings,
  :mod:`bench.opensim_peers`): ``ocp inverse`` with first-order activation
  dynamics on the same window and mesh (0.48–1.61 s, 58 mesh points);
* against **Static Optimization** (same processed model, coordinates and
  loads; every frame of the window, 1131 at 1 kHz): ``ocp inverse`` without
  activation dynamics on the same 1131 frames.

Solutions are compared too: the RMS difference of the activations over
every muscle and time (ocp's interpolated linearly onto the peer's times),
the reserves and residuals each needed.  What still differs between the
tools is in ``ASYMMETRIES`` and printed beside the numbers.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import PROJECT, SHARED, table

EXAMPLE = SHARED / "data" / "opensim-core" / "moco_example3DWalking"
PEER_PYTHON = PROJECT / ".venv-peers" / "bin" / "python"
DRIVER = PROJECT / "bench" / "opensim_peers.py"
T0, T1 = 0.48, 1.61
MOCO_POINTS = 58          # Moco's mesh: 0.02 s over 1.13 s → 57 intervals
SO_FRAMES = 1131          # coordinates.sto's frames in the window (1 kHz)
TIMEOUT_S = 3600
GOALS = {"mocoinverse": 30.0, "static_optimization": 50.0}   # ocp ≤ 1/30, ≤ 1/50 of the peer's time

OCP_REPEATS = 3

ASYMMETRIES = (
    "muscles: MocoInverse and SO use DeGroote–Fregly muscles (rigid tendon, no passive force, active "
    "curve ×1.5); ocp its own Hill model with the same settings (passive off, width ×1.5), rigid tendon",
    "MocoInverse: Hermite–Simpson on the 58-point mesh (115 times), tolerance 1e-3, squared excitations "
    "plus reserves and pelvis residuals (250 N·m, 50 N); ocp: its inverse problem with activation dynamics "
    "on 58 uniform points (Hermite–Simpson rows for the states), IPOPT tol 1e-6 (the Gauss–Newton Hessian, "
    "which with the motion held is the exact one), τ_ext on every coordinate",
    "SO: one QP per frame, activation² + actuator controls², its own spline of the coordinates; ocp: one NLP "
    "of independent per-point problems on the same frames, a B-spline of the coordinates (knots every 10 ms)",
    "mtp joints: welded in the peers' model; ocp holds them at their defaults (coordinates.sto lacks them)",
    "threads: each tool's defaults (Moco: its parallel evaluation on all cores; ocp: 2 threads, BLAS pinned "
    "to one; SO: one thread)",
    f"repeats: ocp's whole process {OCP_REPEATS} times, the median kept (a 2–7 s process varies by "
    "±15 % from run to run on these machines); each peer once (a minute or more)",
    "start-up: every tool from compiled bytecode (ocp's modules byte-compiled before the run, as an install "
    "would have them)",
)


def _run(cmd: list[str], env: dict | None = None, cwd: Path = PROJECT) -> tuple[float, subprocess.CompletedProcess]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, env=env, cwd=cwd)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        raise RuntimeError(f"{cmd[1:4]} failed ({proc.returncode}): {' | '.join(tail)}")
    return wall, proc


def _peer(tool: str, out: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}   # the peer's defaults
    out.mkdir(parents=True)
    # cwd: OpenSim writes its opensim.log there.
    wall, _ = _run([str(PEER_PYTHON), str(DRIVER), tool, str(EXAMPLE), str(T0), str(T1), str(out)], env, cwd=out)
    res = json.loads((out / "result.json").read_text())
    res["wall_s"] = wall
    return res


def _ocp(points: int, activation_dynamics: bool, out: Path) -> dict:
    options: list[str] = []
    if activation_dynamics:
        # ocp inverse's own defaults otherwise: an empty options file is refused.
        opts = out.parent / f"{out.name}.yaml"
        opts.write_text("muscles:\n  activation_dynamics: first-order\n")
        options = ["--options", str(opts)]
    wall, _ = _run([sys.executable, "-m", "ocp", "inverse", str(EXAMPLE / "subject_walk_scaled.osim"),
                    str(EXAMPLE / "coordinates.sto"), "--external-loads", str(EXAMPLE / "grf_walk.xml"),
                    "--function-based-paths", str(EXAMPLE / "subject_walk_scaled_FunctionBasedPathSet.xml"),
                    "--t0", str(T0), "--t1", str(T1), "--points", str(points), "--fill-missing",
                    *options, "-o", str(out)])
    from ocp.convert.solution import Solution
    sol = Solution.load(out / "solution")
    metrics = json.loads((out / "metrics.json").read_text())
    return {"wall_s": wall, "sol": sol, "converged": metrics["converged"], "status": metrics["status"],
            "iterations": metrics["iterations"], "solve_wall_s": metrics["solve_wall_s"],
            "n_points": len(sol.t), "tau_ext_rms": metrics["tau_ext_rms"],
            "balance_residual_rms": metrics["balance_residual_rms"]}


def activation_rms(sol, peer: dict) -> dict:
    """RMS difference of the activations (ocp's interpolated linearly onto the
    peer's times inside ocp's window), over all muscles and times, and per
    muscle (the largest and the median)."""
    t = np.asarray(peer["times"], float)
    A = np.asarray(peer["activations"], float)
    idx = {m: i for i, m in enumerate(sol.muscles)}
    common = [j for j, m in enumerate(peer["muscles"]) if m in idx]
    inside = (t >= sol.t[0] - 1e-9) & (t <= sol.t[-1] + 1e-9)
    ours = np.column_stack([np.interp(t[inside], sol.t, sol.activations[:, idx[peer["muscles"][j]]])
                            for j in common])
    diff = ours - A[inside][:, common]
    per = np.sqrt(np.mean(diff ** 2, axis=0))
    worst = int(np.argmax(per))
    return {"rms": float(np.sqrt(np.mean(diff ** 2))), "per_muscle_median": float(np.median(per)),
            "per_muscle_max": float(per[worst]), "worst_muscle": peer["muscles"][common[worst]],
            "muscles_compared": len(common), "muscles_peer": len(peer["muscles"]), "times_compared": int(inside.sum()),
            "mean_activation_ocp": float(np.mean(ours)), "mean_activation_peer": float(np.mean(A[inside][:, common]))}


def _rms_of(series: dict) -> float | None:
    vals = [np.asarray(v, float) for v in series.values()]
    return float(np.sqrt(np.mean(np.concatenate(vals) ** 2))) if vals else None


def run(quick: bool = False) -> dict:
    if not EXAMPLE.is_dir():
        return {"skipped": f"{EXAMPLE} is absent (../shared not mounted)"}
    if not PEER_PYTHON.exists():
        return {"skipped": "no peer environment (make peers-env: the opensim 4.6 wheel in .venv-peers)"}
    out = {"asymmetries": list(ASYMMETRIES), "window_s": [T0, T1]}
    with tempfile.TemporaryDirectory(prefix="ocp-peers-") as tmp:
        tmp = Path(tmp)
        pairs = (("mocoinverse", MOCO_POINTS, True), ("static-optimization", SO_FRAMES, False))
        for tool, points, dyn in pairs:
            key = tool.replace("-", "_")
            runs = sorted((_ocp(points, dyn, tmp / f"ocp_{key}_{i}") for i in range(OCP_REPEATS)),
                          key=lambda run: run["wall_s"])
            ours = runs[len(runs) // 2]
            ours["walls_s"] = [run["wall_s"] for run in runs]
            peer = _peer(tool, tmp / key)
            sol = ours.pop("sol")
            out[key] = {
                "peer_wall_s": peer["wall_s"], "peer_solve_s": peer["solve_s"],
                "peer_status": peer.get("status", "done"), "peer_iterations": peer.get("iterations"),
                "peer_frames": len(peer["times"]), "ocp": ours, "ocp_wall_s": ours["wall_s"],
                "ratio_peer_to_ocp": peer["wall_s"] / ours["wall_s"], "goal_ratio": GOALS[key],
                "meets_goal": peer["wall_s"] / ours["wall_s"] >= GOALS[key],
                "activations": activation_rms(sol, peer),
                "peer_reserves_rms": _rms_of(peer["reserves"]), "peer_residuals_rms": _rms_of(peer["residuals"]),
                "opensim": peer.get("opensim"),
            }
    return out


def report(r: dict) -> str:
    if "skipped" in r:
        return f"\n[10] Peers (MocoInverse, Static Optimization): skipped — {r['skipped']}"
    labels = {"mocoinverse": "MocoInverse (Moco 3D walking example)", "static_optimization": "Static Optimization"}
    rows = []
    for key, label in labels.items():
        x = r[key]
        a = x["activations"]
        rows.append([label, x["peer_frames"], x["peer_wall_s"], x["ocp"]["n_points"], x["ocp_wall_s"],
                     f"1/{x['ratio_peer_to_ocp']:.3g}", f"1/{x['goal_ratio']:g}: {'MET' if x['meets_goal'] else 'NOT MET'}",
                     a["rms"], f"{a['per_muscle_max']:.3g} ({a['worst_muscle']})", x["ocp"]["status"],
                     x["ocp"]["iterations"]])
    return "\n".join([
        f"\n[10] ocp inverse beside OpenSim's tools, whole processes, same run, window {r['window_s'][0]}–"
        f"{r['window_s'][1]} s (against MocoInverse with activation dynamics on the same mesh, against SO "
        f"without, on the same frames)",
        table(["peer", "peer times", "peer s", "ocp points", "ocp s", "ocp/peer", "goal", "activation rms",
               "worst muscle rms", "ocp status", "ocp iter"], rows),
        "reserves / residuals rms (peer controls): " + "; ".join(
            f"{labels[k]} {r[k]['peer_reserves_rms']:.3g} / {r[k]['peer_residuals_rms']:.3g}" for k in labels)
        + "; ocp τ_ext rms / balance rms: " + "; ".join(
            f"{r[k]['ocp']['tau_ext_rms']:.3g} / {r[k]['ocp']['balance_residual_rms']:.3g}" for k in labels),
        "asymmetries: " + "; ".join(r["asymmetries"]),
    ])
