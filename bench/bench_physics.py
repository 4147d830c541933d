"""Physics evaluation speed: inverse dynamics plus every muscle–tendon
length and moment arm of the default model (geometric paths, wrapping
included) at 100 frames, as ONE mapped casadi Function — evaluated by
CasADi's SX virtual machine, then as C code compiled with gcc -O2 (the
compile is timed separately).  Target: < 5 ms per call compiled.
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from . import table

FRAMES = 100
TARGET_MS = 5.0


def physics_function(model, frames: int = FRAMES) -> tuple[ca.Function, int]:
    """(q, qd, qdd) (nq × frames each) -> (τ, l_mt, moment arms), mapped."""
    from ocp.physics.dynamics import inverse_dynamics_expr
    from ocp.physics.paths import MusclePaths
    from ocp.physics.skeleton import Skeleton
    sk = Skeleton(model)
    tau = inverse_dynamics_expr(sk)
    paths = MusclePaths(model, sk)
    point = ca.Function("physics_point", [sk.q, sk.qd, sk.qdd],
                        [tau, paths.lengths(sk.q), paths.moment_arms(sk.q)],
                        ["q", "qd", "qdd"], ["tau", "l_mt", "r"])
    return point.map(frames), sk.nq


def _per_call(fn, args, *, min_calls: int, min_s: float) -> tuple[float, float, list]:
    """(best, median) seconds per call after one warm-up call, and the output."""
    out = fn(*args)
    times = []
    t_end = time.perf_counter() + min_s
    while len(times) < min_calls or time.perf_counter() < t_end:
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    return float(np.min(times)), float(np.median(times)), out


def run(quick: bool = False) -> dict:
    from ocp.model import load_model
    model = load_model("default")
    t0 = time.perf_counter()
    fn, nq = physics_function(model)
    build_s = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    q0 = np.array([model.coordinate(c).default_value for c in model.independent_coordinates])
    args = [q0[:, None] + 0.1 * rng.standard_normal((nq, FRAMES)),
            rng.standard_normal((nq, FRAMES)), rng.standard_normal((nq, FRAMES))]
    sx_best, sx_med, sx_out = _per_call(fn, args, min_calls=5, min_s=0.5 if quick else 2.0)
    out = {"frames": FRAMES, "n_coordinates": nq, "n_muscles": len(model.muscles),
           "build_s": build_s, "sx_ms": 1e3 * sx_best, "sx_median_ms": 1e3 * sx_med}
    gcc = shutil.which("gcc")
    if gcc is None:
        out["note"] = "gcc not found: compiled evaluation skipped"
        return out
    flags = ["-O2", "-shared", "-fPIC"]
    with tempfile.TemporaryDirectory(prefix="ocp-bench-cg-") as tmp:
        t0 = time.perf_counter()
        cg = ca.CodeGenerator("physics_map.c", {"with_header": False})
        cg.add(fn)
        cg.generate(tmp + "/")
        t1 = time.perf_counter()
        src, lib = Path(tmp) / "physics_map.c", Path(tmp) / "physics_map.so"
        subprocess.run([gcc, *flags, str(src), "-o", str(lib), "-lm"], check=True)
        t2 = time.perf_counter()
        compiled = ca.external(fn.name(), str(lib))
        c_best, c_med, c_out = _per_call(compiled, args, min_calls=20, min_s=0.5 if quick else 2.0)
        c_size = src.stat().st_size
    diff = max(float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) for a, b in zip(sx_out, c_out))
    out.update({"codegen_s": t1 - t0, "compile_s": t2 - t1, "c_source_mb": c_size / 1e6,
                "compiler": f"gcc {' '.join(flags)}", "compiled_ms": 1e3 * c_best,
                "compiled_median_ms": 1e3 * c_med, "speedup_compiled_vs_sx": sx_best / c_best,
                "max_abs_difference": diff, "target_ms": TARGET_MS, "meets_target": 1e3 * c_best < TARGET_MS})
    return out


def report(r: dict) -> str:
    lines = [f"\n[4] Physics: ID + {r['n_muscles']} muscle lengths and moment arms "
             f"({r['n_coordinates']} coordinates) at {r['frames']} frames, one mapped Function "
             f"(built in {r['build_s']:.2f} s)"]
    rows = [["SX virtual machine", r["sx_ms"], r["sx_median_ms"]]]
    if "compiled_ms" in r:
        rows.append([f"C ({r['compiler']})", r["compiled_ms"], r["compiled_median_ms"]])
    lines.append(table(["evaluation", "ms/call (best)", "ms/call (median)"], rows))
    if "compiled_ms" in r:
        lines.append(f"compiled / SX speed-up: {r['speedup_compiled_vs_sx']:.3g}×; code generation "
                     f"{r['codegen_s']:.2f} s, compile {r['compile_s']:.1f} s ({r['c_source_mb']:.1f} MB of C); "
                     f"max |difference| {r['max_abs_difference']:.2g}")
        lines.append(f"target < {r['target_ms']:g} ms per call compiled: {'MET' if r['meets_target'] else 'NOT MET'}")
    else:
        lines.append(r.get("note", ""))
    return "\n".join(lines)
