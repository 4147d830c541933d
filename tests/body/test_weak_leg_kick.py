"""A weakened right leg kicks the built-in soccer kick lower (issue 13, item 6).

The soccer kick is the CMU 10_01 capture made feasible on the default body
(ocp/motion/builtin/data/PROVENANCE.md).  With the right leg's maximum
forces at 20 % the conversion must lower the kick: the toe's peak height
and the hip's peak flexion fall, and the strike is slower.  At 50 % the
right leg still performs the baseline (the motion stays feasible with its
muscles at half force, so it hardly moves; docs/body.md, "The demanding
kick"), so the half-strength leg is only asserted not to kick higher or
faster.  One conversion per body, at
coarse knots (0.12 s) to stay cheap; the margins are several times what a
change of CPU or solver path moves."""
from __future__ import annotations

import json

import numpy as np
import pytest

from ocp.cli.main import main
from ocp.model import load_model
from ocp.motion.coordinates import independent_table
from ocp.motion.sto import read_sto

SCENARIO = """\
description: the soccer kick with the right leg at full, half and a fifth of its strength
model: default
motion: soccer-kick
outputs: {effector: toe_tip_r}
options:
  transcription: {knot_spacing_s: 0.12}
  contact: {footprints: penalty}      # as scenarios/paper/_soccer_kick.yaml
sweep:
  changes.muscles:
    - [{select: right_leg, scale: 1.0}]
    - [{select: right_leg, scale: 0.5}]
    - [{select: right_leg, scale: 0.2}]
"""
RUNS = {"full": "muscles=1", "half": "muscles=2", "fifth": "muscles=3"}
HEIGHT_MARGIN_M = 0.05          # measured: 0.418 → 0.212 m at a fifth of the strength
HIP_MARGIN_DEG = 4.0            # 49.8° → 39.2°
SPEED_MARGIN_M_S = 0.5          # 8.83 → 7.02 m/s
SAME_M, SAME_DEG, SAME_M_S = 0.005, 1.0, 0.05    # "not higher, not faster"


@pytest.fixture(scope="module")
def kicks(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("weak_leg")
    path = tmp / "weak_leg.yaml"
    path.write_text(SCENARIO)
    out = tmp / "runs"
    assert main(["run", str(path), "--out", str(out), "--scheduler", "serial", "--quiet"]) == 0
    model = load_model("default")
    hip = model.independent_coordinates.index("hip_flexion_r")
    result = {}
    for body, run in RUNS.items():
        metrics = json.loads((out / run / "metrics.json").read_text())
        q = independent_table(model, read_sto(out / run / "motion.mot"))
        result[body] = dict(metrics, hip_flexion_peak_deg=float(np.degrees(q[:, hip].max())))
    return result


def test_every_strength_converts_feasibly(kicks):
    for body, m in kicks.items():
        assert m["converged"] is True, body
        assert m["tau_ext_rms"] < 0.1 and m["balance_residual_rms"] < 0.1, body
        assert m["ground_penetration_max_m"] < 0.005, body


def test_a_weaker_right_leg_kicks_lower(kicks):
    h = {b: m["task"]["effector_peak_height_m"] for b, m in kicks.items()}
    hip = {b: m["hip_flexion_peak_deg"] for b, m in kicks.items()}
    print("toe peak height (m):", h, "hip flexion peak (deg):", hip)
    assert kicks["full"]["task"]["effector"] == "toe_tip_r"
    assert h["fifth"] < h["half"] - HEIGHT_MARGIN_M and h["fifth"] < h["full"] - HEIGHT_MARGIN_M
    assert hip["fifth"] < hip["half"] - HIP_MARGIN_DEG and hip["fifth"] < hip["full"] - HIP_MARGIN_DEG
    assert h["half"] < h["full"] + SAME_M and hip["half"] < hip["full"] + SAME_DEG


def test_a_weaker_right_leg_kicks_slower(kicks):
    v = {b: m["task"]["effector_peak_speed_m_s"] for b, m in kicks.items()}
    print("toe peak speed (m/s):", v)
    assert v["fifth"] < v["half"] - SPEED_MARGIN_M_S and v["fifth"] < v["full"] - SPEED_MARGIN_M_S
    assert v["half"] < v["full"] + SAME_M_S
