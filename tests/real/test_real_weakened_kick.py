"""The paper's protocol on a real kick, end to end through ``ocp run``: the
Bandai kick's 1–3 s window (scenarios/real/kick_weak_right_leg.yaml), its
baseline on the sized body, then the right leg at 50 % and at 20 %.  Both
weakened legs kick lower than the baseline: the kicking toe's peak and the
hip's peak flexion (measured figures: docs/real_captures.md)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.motion.read import read_motion
from tests.conftest import PROJECT


def _kick(folder):
    m = json.loads((folder / "metrics.json").read_text())
    mo = read_motion(folder / "motion.mot")
    hip = mo.data[:, mo.labels.index("hip_flexion_r")]
    hip = hip if mo.in_degrees else np.degrees(hip)
    return m, m["task"]["effector_peak_height_m"], float(np.max(hip))


def test_weakened_right_legs_kick_the_bandai_kick_lower(tmp_path, shared_data, capsys):
    path = tmp_path / "weak.yaml"            # the scenario as shipped, without its pictures
    path.write_text(f"extends: {PROJECT / 'scenarios/real/kick_weak_right_leg.yaml'}\n"
                    "outputs: {figures: none}\n", encoding="utf-8")
    mp = pytest.MonkeyPatch()
    mp.setenv("OCP_DATA", str(shared_data))
    try:
        rc = main(["run", str(path), "--out", str(tmp_path / "out"), "--scheduler", "serial", "--quiet"])
    finally:
        mp.undo()
    assert rc == 0, capsys.readouterr().err
    runs = {name: _kick(tmp_path / "out" / name) for name in ("baseline", "muscles=1", "muscles=2")}
    for name, (m, toe, hip) in runs.items():
        print(f"Bandai kick 1-3 s, {name}: toe {toe:.3f} m, hip flexion {hip:.1f} deg, "
              f"tracking {m['tracking_rms_deg']:.2f} deg, tau_ext {m['tau_ext_rms']:.2g}")
        assert m["converged"] and m["tau_ext_rms"] < 0.1 and m["balance_residual_rms"] < 0.1
        assert m["ground_penetration_max_m"] < 0.005
    (_, toe0, hip0), (_, toe50, hip50), (_, toe20, hip20) = runs.values()
    for toe, hip in ((toe50, hip50), (toe20, hip20)):
        assert toe < toe0 - 0.05 and hip < hip0 - 2.0            # 5 cm and 2° at least
