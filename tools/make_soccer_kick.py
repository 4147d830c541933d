"""Make the built-in soccer kick (ocp/motion/builtin/data/soccer-kick*.json)
from the CMU 10_01 capture in the shared data (about three minutes).

    python tools/make_soccer_kick.py [SHARED_DATA]    # default ../shared/data

What it does, step by step, and the capture's provenance:
ocp/motion/builtin/data/PROVENANCE.md.  The conversion is the project's own
CLI, so the baseline is what a user's `ocp convert` gives."""
from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from ocp.model import load_model
from ocp.motion.builtin.captured import CAPTURED
from ocp.motion.builtin.clip import BuiltinMotion
from ocp.motion.builtin.stored import DATA_DIR, save_motion
from ocp.motion.contacts import ContactPhase
from ocp.motion.coordinates import independent_table
from ocp.motion.floor import on_ground
from ocp.motion.source import refoot
from ocp.motion.sto import read_sto, write_sto
from ocp.motion.tables.coordinates import CoordinateTable

WINDOW_S = (4.81, 5.84)          # the trial's own times: plant of the left foot → touch-down
TOUCH_DOWN_S = 5.55              # the right forefoot back on the ground
FOREFOOT = ("toe_tip", "first_metatarsal", "fifth_metatarsal")
MADE_BY = "tools/make_soccer_kick.py (see data/PROVENANCE.md)"


def _ocp(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "ocp", *args], check=True)


def _phases() -> tuple[tuple[str, float, float], ...]:
    """(point, start, end) in normalised time: the left forefoot throughout,
    the right forefoot from its touch-down."""
    s_down = (TOUCH_DOWN_S - WINDOW_S[0]) / (WINDOW_S[1] - WINDOW_S[0])
    return (tuple((f"{p}_l", 0.0, 1.0) for p in FOREFOOT)
            + tuple((f"{p}_r", s_down, 1.0) for p in FOREFOOT))


def _footprints(phases, model, times, q) -> tuple[ContactPhase, ...]:
    """Each phase's footprint where its point is at the phase's middle frame — as a contact
    file without footprints gives them, so the stored clip poses the problem it was converted
    on.  The capture's support foot stands on its toe tip; its metatarsal heads are 1–4 cm
    above the plane (ocp/motion/builtin/data/PROVENANCE.md)."""
    return refoot(tuple(ContactPhase(p, a, b, (0.0, 0.0, 0.0)) for p, a, b in phases), model, times, q)


def main(argv: list[str]) -> int:
    shared = Path(argv[0]) if argv else Path(__file__).resolve().parents[2] / "shared" / "data"
    src = shared / "cmu-soccer-kick"
    model = load_model("default")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        whole = tmp / "10_01.mot"
        _ocp("motion", "import", str(src / "10_01.amc"), "--skeleton", str(src / "10.asf"),
             "--model", "default", "--no-scale", "-o", str(whole))
        table = read_sto(whole)
        t, q = np.asarray(table.time), independent_table(model, table)
        keep = (t >= WINDOW_S[0] - 1e-9) & (t <= WINDOW_S[1] + 1e-9)
        t, q = t[keep] - t[keep][0], q[keep]
        q = on_ground(model, t, q).q
        phases = _phases()
        raw = BuiltinMotion("soccer-kick-capture", CAPTURED["soccer-kick-capture"].description,
                            model.independent_coordinates, t, q, _footprints(phases, model, t, q))
        save_motion(raw, model, DATA_DIR / "soccer-kick-capture.json", made_by=MADE_BY)

        window = tmp / "kick.mot"
        write_sto(window, CoordinateTable(t, model.independent_coordinates, q, source="soccer-kick-capture"))
        contacts = tmp / "contacts.yaml"
        contacts.write_text(yaml.safe_dump({"contact_phases": [
            {"point": p, "t_start": float(a * t[-1]), "t_end": float(b * t[-1])} for p, a, b in phases]}))
        # The stored clip was converted with the footprint weight of its day
        # (10; a captured file's phases now default to 1: docs/real_captures.md).
        options = tmp / "options.yaml"
        options.write_text("weights: {footprint: 10}\n")
        _ocp("convert", "default", str(window), "--contacts", str(contacts), "--options", str(options),
             "-o", str(tmp / "baseline"))
        conv = read_sto(tmp / "baseline" / "motion.mot")
        tc, qc = np.asarray(conv.time), independent_table(model, conv)
        base = BuiltinMotion("soccer-kick", CAPTURED["soccer-kick"].description,
                             model.independent_coordinates, tc, qc, _footprints(phases, model, tc, qc))
        save_motion(base, model, DATA_DIR / "soccer-kick.json", made_by=MADE_BY)
        print(f"soccer-kick-capture: {len(t)} frames, {t[-1]:.3f} s; soccer-kick: {len(tc)} frames, "
              f"{tc[-1]:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
