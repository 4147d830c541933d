"""The ``make bench`` runner (see bench/__init__.py)."""
from __future__ import annotations

import os

from ocp.blas_threads import pin_before_numpy

# Before anything imports numpy: threaded BLAS is 10–100× slower when both
# cores are busy (CasADi maps over two threads during the solves).
pin_before_numpy()

import argparse  # noqa: E402
import compileall  # noqa: E402
import inspect  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
from datetime import datetime, timezone  # noqa: E402

from . import PROJECT, SHARED, table  # noqa: E402

# The sections took 18 min on 2 cores (2026-12-18); the real captures add ~5.
BUDGET_S = 25 * 60


def _sections():
    from . import bench_conversion as conv
    from . import (bench_fatigue, bench_ik, bench_inverse, bench_parity, bench_peers, bench_physics, bench_real,
                   bench_render, bench_series, bench_solvers)
    return {
        "solvers": (bench_solvers.run_solvers, bench_solvers.report_solvers),
        "kick": (conv.run_kick, conv.report_kick),
        "scaling": (conv.run_scaling, conv.report_scaling),
        "physics": (bench_physics.run, bench_physics.report),
        "inverse": (bench_inverse.run, bench_inverse.report),
        "ik": (_run_ik(bench_ik.run), _report_ik),
        "fatigue": (bench_fatigue.run, bench_fatigue.report),
        "render": (bench_render.run, bench_render.report),
        "parity": (bench_parity.run, bench_parity.report),
        "peers": (bench_peers.run, bench_peers.report),
        "series": (bench_series.run, bench_series.report),
        "real": (bench_real.run, bench_real.report),
    }


def _run_ik(run):
    def go(quick: bool = False) -> dict:
        if not (SHARED / "data" / "opensim-models").is_dir():
            return {"skipped": f"{SHARED / 'data' / 'opensim-models'} is absent (../shared not mounted)"}
        return run()
    return go


def _report_ik(r: dict) -> str:
    if "skipped" in r:
        return f"\n[6] IK: skipped — {r['skipped']}"
    return "\n".join([
        f"\n[6] Whole-clip IK of subject01 walk ({r['frames']} frames, {r['coordinates']} coordinates, "
        f"{r['targets']} marker targets)",
        table(["phase", "s"], [["build", r["build_s"]], ["frame by frame (baseline)", r["frame_by_frame_s"]],
                               ["whole clip", r["whole_clip_s"]],
                               ["whole clip incl. build", r["whole_clip_with_build_s"]]]),
        f"whole clip / frame by frame: {r['ratio_whole_to_frames']:.3g}; marker rms {1e3 * r['marker_rms_m']:.2f} mm "
        f"(baseline {1e3 * r['baseline_marker_rms_m']:.2f} mm); target < {r['target_s']:g} s incl. build: "
        f"{'MET' if r['meets_target'] else 'NOT MET'}",
    ])


def _clean(o):
    """JSON-safe: numpy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if hasattr(o, "tolist"):
        return _clean(o.tolist())
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def _headline(results: dict) -> dict:
    """The flat keys every consumer of latest.json reads."""
    out = {}
    sol = results.get("solvers")
    if sol and "methods" in sol:
        m, c = sol["methods"], sol["comparisons"]
        for key, name in (("exact", "ipopt_exact"), ("exact-penalty", "ipopt_exact_penalty"),
                          ("limited-memory", "ipopt_lbfgs"), ("bfgs", "bfgs")):
            if key not in m:
                continue
            # Median over the repeats of the time to the comparison's J
            # (below); these are the kept run's solve and wall times.
            out[f"{name}_solve_s"] = m[key]["solve_s"]
            out[f"{name}_wall_s"] = m[key]["wall_s"]
            out[f"J_scaled_{name}"] = m[key]["J_scaled"]
            out[f"iterations_{name}"] = m[key]["iterations"]
            out[f"converged_{name}"] = m[key]["converged"]
        same, best = c["same_formulation"], c["best_formulations"]
        # Times to the same J (medians of the repeats, feet within 0.1 mm).
        out["bfgs_s"] = same["t_to_s"]["bfgs"]["J"]
        out["ipopt_exact_penalty_s"] = same["t_to_s"]["exact-penalty"]["J"]
        out["ipopt_exact_s"] = best["t_to_s"]["exact"]["J"]
        out["speedup_same_formulation"] = same["speedups"]["bfgs_J"]["ratio"]
        out["speedup_same_formulation_bound"] = same["speedups"]["bfgs_J"]["relation"]
        out["speedup_same_formulation_to_ipopt_final_J"] = same["speedups"]["bfgs_exact_J"]["ratio"]
        out["speedup_best_formulations"] = best["speedups"]["bfgs_J"]["ratio"]
        out["speedup_best_formulations_bound"] = best["speedups"]["bfgs_J"]["relation"]
        out["meets_target_50x_same_formulation"] = same["meets_target_50x"]
        out["meets_target_50x_best_formulations"] = best["meets_target_50x"]
    kick = results.get("kick")
    if kick and "kick_conversion_s" in kick:
        out["kick_conversion_s"] = kick["kick_conversion_s"]
        out["kick_process_s"] = kick.get("kick_process_s")
        out["kick_conversion_compiled_s"] = kick.get("compiled", {}).get("kick_conversion_s")
        out["fatigue_resolve_mean_s"] = kick["fatigue"]["per_resolve_mean_s"]
    sc = results.get("scaling")
    if sc and "scaling" in sc:
        out["scaling"] = [{"n_collocation": r["n_collocation"], "seconds": r["seconds"]} for r in sc["scaling"]]
        out["scaling_exponent"] = sc["exponent_N_total"]
        out["scaling_muscles"] = [{"n_muscles": r["n_muscles"], "seconds": r["seconds"]}
                                  for r in sc["scaling_muscles"]]
    ph = results.get("physics")
    if ph and "sx_ms" in ph:
        out["physics_sx_ms"] = ph["sx_ms"]
        out["physics_compiled_ms"] = ph.get("compiled_ms")
        out["physics_compile_s"] = ph.get("compile_s")
    inv = results.get("inverse")
    if inv:
        out["inverse_moco3d_s"] = inv.get("inverse_moco3d_s")
    peers = results.get("peers")
    if peers and "mocoinverse" in peers:
        mo, so = peers["mocoinverse"], peers["static_optimization"]
        # Whole processes, same run: ocp with activation dynamics on Moco's
        # mesh, and without on SO's frames.
        out["inverse_moco3d_s"] = mo["ocp_wall_s"]
        out["inverse_so_frames_s"] = so["ocp_wall_s"]
        out["mocoinverse_s"] = mo["peer_wall_s"]
        out["static_optimization_s"] = so["peer_wall_s"]
        out["ratio_mocoinverse_to_ocp"] = mo["ratio_peer_to_ocp"]
        out["ratio_static_optimization_to_ocp"] = so["ratio_peer_to_ocp"]
        out["activation_rms_vs_moco"] = mo["activations"]["rms"]
        out["activation_rms_vs_so"] = so["activations"]["rms"]
    rd = results.get("render")
    if rd and "render_mp4_s" in rd:
        out["render_mp4_2s_30fps_s"] = rd["render_mp4_s"]
    ik = results.get("ik")
    if ik and "whole_clip_s" in ik:
        out["ik_whole_clip_s"] = ik["whole_clip_s"]
    se = results.get("series")
    if se and "total_s" in se:
        out["series_total_s"] = se["total_s"]
        out["series_first_solve_s"] = se["first_solve_s"]
        out["series_later_solve_mean_s"] = se["later_solve_mean_s"]
        if "compiled" in se:
            out["series_compiled_total_s"] = se["compiled"]["total_s"]
            out["series_compile_once_s"] = se["compiled"]["compile_once_s"]
    real = results.get("real")
    if real and "captures" in real:
        for name, c in real["captures"].items():
            out[f"real_{name}_s"] = c.get("convert_s")
        out["real_all_under_30_s"] = real["all_meet_target"]
    return out


def _git_commit() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=PROJECT, capture_output=True, text=True,
                              timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def main(argv=None) -> int:
    sections = _sections()
    ap = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    ap.add_argument("--quick", action="store_true", help="smoke run: small N list, short time caps")
    ap.add_argument("--only", nargs="+", choices=list(sections), help="run these sections only")
    ap.add_argument("--out", help="JSON file (default results/bench/latest.json; quick.json with --quick, "
                                  "partial.json with --only)")
    args = ap.parse_args(argv)
    from ocp.io import atomic_write_text
    import casadi
    default = "quick.json" if args.quick else ("partial.json" if args.only else "latest.json")
    out_path = args.out or str(PROJECT / "results" / "bench" / default)
    names = args.only or list(sections)
    # Whole-process timings (peers, real captures) start ocp from its
    # bytecode, as an installed package does (pip compiles what it
    # installs; OpenSim's Python is installed compiled).  An editable
    # install under PYTHONDONTWRITEBYTECODE would otherwise re-compile every
    # module at every start: about 0.3 s of each run.
    bytecode = compileall.compile_dir(str(PROJECT / "ocp"), quiet=1)
    doc = {
        "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "quick": args.quick, "sections_run": names, "complete": False,
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                    "casadi": casadi.__version__, "commit": _git_commit(),
                    "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"),
                    "load_average_start": list(os.getloadavg()),
                    "ocp_bytecode_compiled": bool(bytecode)},
        "results": {}, "errors": {},
    }
    print(f"ocp benchmarks{' (quick)' if args.quick else ''} — {doc['started']}, {os.cpu_count()} cpus, "
          f"load average {doc['machine']['load_average_start'][0]:.2f}, casadi {casadi.__version__}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}", flush=True)
    t_all = time.perf_counter()
    for name in names:
        run, report = sections[name]
        t0 = time.perf_counter()
        try:
            res = run(quick=args.quick) if "quick" in inspect.signature(run).parameters else run()
            res["section_s"] = time.perf_counter() - t0
            doc["results"][name] = res
            print(report(res), flush=True)
            print(f"({name}: {res['section_s']:.0f} s)", flush=True)
        except Exception as exc:  # a benchmark that breaks must not lose the others
            doc["errors"][name] = f"{type(exc).__name__}: {exc}"
            print(f"\n[{name}] FAILED after {time.perf_counter() - t0:.0f} s: {type(exc).__name__}: {exc}",
                  flush=True)
            traceback.print_exc()
        doc.update(_headline(doc["results"]))
        doc["total_s"] = time.perf_counter() - t_all
        atomic_write_text(out_path, json.dumps(_clean(doc), indent=1) + "\n")
    total = time.perf_counter() - t_all
    doc.update({"complete": True, "total_s": total, "within_budget": total < BUDGET_S})
    doc["machine"]["load_average_end"] = list(os.getloadavg())
    atomic_write_text(out_path, json.dumps(_clean(doc), indent=1) + "\n")
    print(f"\ntotal {total:.0f} s (budget {BUDGET_S} s: {'ok' if total < BUDGET_S else 'EXCEEDED'}); "
          f"load average now {doc['machine']['load_average_end'][0]:.2f}; results in {out_path}", flush=True)
    return 1 if doc["errors"] else 0


if __name__ == "__main__":
    sys.exit(main())
