"""The real captures of the real-captures issue, imported and converted as a
user would (bench section "real").

Each capture is imported (``ocp motion import … --model M``) and converted
(``ocp convert BODY MOTION``, no other flag) by its own ``python -m ocp``
process; the conversion is timed whole — start-up, reading, detection,
building, solving and writing — against the issue's target of 30 s on 2
cores.  The four are the issue's: the Bandai kick (1–3 s), CMU 10_01 (the
whole clip: it holds one kick), subject01's walk from its .trc on its own
model (0.5–2.5 s) and walking2.c3d (2–3 s).  Without ``../shared`` the
section is skipped and says so.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from . import PROJECT, SHARED, table

TARGET_S = 30.0
TIMEOUT_S = 600
DATA = SHARED / "data"
#: name: (model, source, import arguments)
CAPTURES = {
    "bandai_kick": ("default", "bandai-namco-NC/dataset-1_kick_normal_001.bvh", ["--t0", "1.0", "--t1", "3.0"]),
    "cmu_10_01": ("default", "cmu-soccer-kick/10_01.amc", ["--skeleton", "{data}/cmu-soccer-kick/10.asf"]),
    "subject01_trc": ("{data}/opensim-models/models/gait2392_subject01_simbody.osim",
                      "opensim-models/gait2392_walk/subject01_walk1.trc", ["--t0", "0.5", "--t1", "2.5"]),
    "walking2_c3d": ("default", "opensim-core/c3d/walking2.c3d",
                     ["--mapping", "plug_in_gait_c3d", "--static", "{data}/opensim-core/c3d/walking2.c3d",
                      "--t0", "2", "--t1", "3"]),
}
KEYS = ("converged", "iterations", "tracking_rms_deg", "tau_ext_rms", "balance_residual_rms",
        "ground_penetration_max_m", "solve_wall_s")


def _ocp(args: list[str]) -> tuple[int | None, float, str]:
    """(exit code, None when it timed out; wall s; its last stderr line)."""
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "ocp", *args], cwd=PROJECT, capture_output=True, text=True,
                           timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return None, time.perf_counter() - t0, f"timed out after {TIMEOUT_S} s"
    return p.returncode, time.perf_counter() - t0, (p.stderr.strip().splitlines() or [""])[-1]


def _one(name: str, tmp: Path) -> dict:
    model, source, extra = CAPTURES[name]
    fill = lambda s: s.format(data=DATA)  # noqa: E731
    mot, body, out = tmp / f"{name}.mot", tmp / f"{name}.body.json", tmp / f"{name}.out"
    rc, import_s, last = _ocp(["motion", "import", str(DATA / source), *map(fill, extra), "--model", fill(model),
                               "--model-out", str(body), "-o", str(mot)])
    if rc != 0:
        return {"import_exit": rc, "import_s": import_s, "error": last}
    rc, wall, last = _ocp(["convert", str(body) if body.is_file() else fill(model), str(mot), "--out", str(out)])
    row = {"import_s": import_s, "convert_exit": rc, "convert_s": wall, "meets_target": rc == 0 and wall < TARGET_S}
    metrics = out / "metrics.json"
    if metrics.is_file():
        m = json.loads(metrics.read_text())
        row.update({k: m.get(k) for k in KEYS})
    else:
        row["error"] = last
    return row


def run(quick: bool = False) -> dict:
    if quick:
        return {"skipped": "not in a --quick run (four real conversions, about 4 minutes)"}
    if not DATA.is_dir():
        return {"skipped": f"{DATA} is absent (../shared not mounted)"}
    with tempfile.TemporaryDirectory(prefix="ocp-bench-real-") as tmp:
        rows = {name: _one(name, Path(tmp)) for name in CAPTURES}
    return {"target_s": TARGET_S, "captures": rows,
            "all_meet_target": all(r.get("meets_target") for r in rows.values())}


def report(r: dict) -> str:
    if "skipped" in r:
        return f"\n[11] Real captures: skipped — {r['skipped']}"
    head = ["capture", "convert s", f"< {r['target_s']:g} s", "exit", "converged", "iterations", "tracking °",
            "τ_ext RMS", "balance RMS", "penetration m", "import s"]
    rows = [[n, c.get("convert_s"), "yes" if c.get("meets_target") else "NO", c.get("convert_exit", c.get("import_exit")),
             c.get("converged"), c.get("iterations"), c.get("tracking_rms_deg"), c.get("tau_ext_rms"),
             c.get("balance_residual_rms"), c.get("ground_penetration_max_m"), c.get("import_s")]
            for n, c in r["captures"].items()]
    errors = [f"  {n}: {c['error']}" for n, c in r["captures"].items() if c.get("error")]
    return "\n".join([f"\n[11] Real captures imported and converted as a user would, each `ocp convert` a whole "
                      f"process (target < {r['target_s']:g} s each on 2 cores)", table(head, rows), *errors])
