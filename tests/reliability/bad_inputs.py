"""The hostile inputs of the bad-inputs table, made from real files in
../shared (read in place, edited in memory) and from the project's own.

:func:`make_inputs` writes every file once into a folder; the table refers
to them by name (``{in}/neg_force.osim``).
"""
from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ocp.model import load_model
from ocp.model.native import dumps_model
from tests.conftest import shared_file


def _osim_edits(arm26: bytes) -> dict[str, bytes]:
    def edit(tag, name, prop, text):
        root = ET.fromstring(arm26)
        el = next(e for e in root.iter(tag) if e.get("name") == name)
        el.find(prop).text = text
        return ET.tostring(root, encoding="UTF-8", xml_declaration=True)

    return {
        "neg_force.osim": edit("Thelen2003Muscle", "BIClong", "max_isometric_force", "-271"),
        "nan_force.osim": edit("Thelen2003Muscle", "BIClong", "max_isometric_force", "NaN"),
        "zero_lopt.osim": edit("Thelen2003Muscle", "BIClong", "optimal_fiber_length", "0"),
        "zero_tsl.osim": edit("Thelen2003Muscle", "TRIlong", "tendon_slack_length", "0"),
        "penn90.osim": edit("Thelen2003Muscle", "TRIlat", "pennation_angle_at_optimal", "1.5708"),
        "slow.osim": edit("Thelen2003Muscle", "BRA", "max_contraction_velocity", "0"),
        "neg_mass.osim": edit("Body", "r_humerus", "mass", "-1.86"),
        "bad_inertia.osim": edit("Body", "r_humerus", "inertia", "0.01 0.01 0.05 0 0 0"),
        "range_reversed.osim": edit("Coordinate", "r_elbow_flex", "range", "2.2 0"),
        "truncated.osim": arm26[: len(arm26) // 2],
        "empty.osim": b"",
    }


def _native_edits() -> dict[str, str]:
    doc = json.loads(dumps_model(load_model("default")))
    out = {}
    bad = json.loads(json.dumps(doc))
    bad["actuators"] = [{"name": "lumbar_act", "coordinate": "lumbar_extension",
                         "optimal_force": 100.0, "min_control": 1.0, "max_control": -1.0}]
    out["actuator_minmax.json"] = json.dumps(bad)
    bad = json.loads(json.dumps(doc))
    bad["bodies"][2]["mass"] = -5.0
    out["neg_mass.json"] = json.dumps(bad)
    text = json.dumps(doc)
    out["nan.json"] = text.replace('"mass": ' + json.dumps(doc["bodies"][0]["mass"]),
                                   '"mass": NaN', 1)
    out["truncated.json"] = text[: len(text) // 3]
    return out


def _sto(labels, rows, *, in_degrees=True, header=None) -> str:
    head = header if header is not None else (
        f"arm\nversion=1\nnRows={len(rows)}\nnColumns={len(labels) + 1}\n"
        f"inDegrees={'yes' if in_degrees else 'no'}\nendheader\n")
    body = "\n".join("\t".join(repr(float(v)) for v in row) for row in rows)
    return head + "\t".join(("time",) + tuple(labels)) + "\n" + body + "\n"


ARM = ("r_shoulder_elev", "r_elbow_flex")


def _arm_rows(n=51):
    t = np.linspace(0.0, 1.0, n)
    return np.column_stack([t, 20 + 10 * np.sin(2 * np.pi * t), 60 + 30 * np.sin(np.pi * t)])


def _widen(text: str, k: int) -> str:
    lines = text.splitlines()
    lines[k] += "\t7.0"
    return "\n".join(lines) + "\n"


def _motions() -> dict[str, str]:
    rows = _arm_rows()
    dec = rows.copy()
    dec[20, 0], dec[21, 0] = dec[21, 0], dec[20, 0]
    dup = rows.copy()
    dup[30, 0] = dup[29, 0]
    nan_t = rows.copy()
    nan_t[10, 0] = np.nan
    nan_v = rows.copy()
    nan_v[12, 2] = np.nan
    good = _sto(ARM, rows)
    return {
        "arm.mot": good,
        "decreasing.mot": _sto(ARM, dec),
        "duplicate.mot": _sto(ARM, dup),
        "nan_time.mot": _sto(ARM, nan_t),
        "nan_values.mot": _sto(ARM, nan_v),
        "degrees_as_radians.mot": _sto(ARM, rows, in_degrees=False),
        "bad_indegrees.mot": good.replace("inDegrees=yes", "inDegrees=maybe"),
        "no_endheader.mot": good.replace("endheader\n", ""),
        "wide_row.mot": _widen(good, 20),
        "one_row.mot": _sto(ARM, rows[:1]),
        "empty.mot": "",
    }


def _trcs(trc: str) -> dict[str, str]:
    lines = trc.splitlines()
    dec = list(lines)
    a, b = dec[10].split("\t"), dec[11].split("\t")
    a[1], b[1] = b[1], a[1]
    dec[10], dec[11] = "\t".join(a), "\t".join(b)
    units = list(lines)
    units[2] = units[2].replace("\tmm\t", "\tfurlongs\t")
    rate = list(lines)
    rate[2] = re.sub(r"^60\.00\t60\.00", "0\t0", rate[2])
    return {"decreasing.trc": "\n".join(dec) + "\n", "bad_units.trc": "\n".join(units) + "\n",
            "zero_rate.trc": "\n".join(rate) + "\n"}


def _bvhs(bvh: str) -> dict[str, str]:
    lines = bvh.splitlines()
    motion = next(i for i, line in enumerate(lines) if line.strip().upper() == "MOTION")
    return {
        "frame_time_zero.bvh": re.sub(r"Frame Time:.*", "Frame Time: 0", bvh),
        "frame_time_negative.bvh": re.sub(r"Frame Time:.*", "Frame Time: -0.0333333", bvh),
        "truncated.bvh": "\n".join(lines[: motion + 3 + 50]) + "\n",
        "no_motion.bvh": "\n".join(lines[:motion]) + "\n",
    }


def _options() -> dict[str, str]:
    return {
        "empty.yaml": "",
        "unknown_key.yaml": "solver:\n  hesian: exact\n",
        "n_spans.yaml": "transcription:\n  n_spans: 200000\n",
        "knots.yaml": "transcription:\n  knot_spacing_s: 0.00008\n",
        "jit_yes.yaml": "solver:\n  jit: yes\n",
        "tolerance0.yaml": "solver:\n  tolerance: 0\n",
        "cap.yaml": "solver:\n  time_cap_s: 1e9\n",
        "malformed.yaml": "solver: [unclosed\n",
        "a_list.yaml": "- objective\n- paper\n",
        "bfgs.yaml": "objective: paper\nsolver:\n  method: bfgs\n",
    }


def _contacts() -> dict[str, str]:
    def phases(*entries):
        return "contact_phases:\n" + "".join(f"  - {json.dumps(e)}\n" for e in entries)
    return {
        "overlap.yaml": phases({"point": "heel_medial_r", "t_start": 0.1, "t_end": 0.5},
                               {"point": "heel_medial_r", "t_start": 0.4, "t_end": 0.8}),
        "high.yaml": phases({"point": "heel_medial_r", "t_start": 0.1, "t_end": 0.5,
                             "footprint": [0.1, 3.0, 0.1]}),
        "unknown_point.yaml": phases({"point": "heel_of_the_hand", "t_start": 0.1, "t_end": 0.5}),
        "reversed.yaml": phases({"point": "heel_medial_r", "t_start": 0.5, "t_end": 0.1}),
        "outside.yaml": phases({"point": "heel_medial_r", "t_start": 30.0, "t_end": 40.0}),
        "empty_contacts.yaml": "",
        "typo_key.yaml": "contact_phase:\n  - {point: heel_medial_r, t_start: 0.1, t_end: 0.5}\n",
    }


def make_inputs(folder: Path) -> Path:
    """Write every hostile input into ``folder``; returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    arm26 = shared_file("data", "opensim-models", "models", "arm26.osim").read_bytes()
    files: dict[str, str | bytes] = {"arm26.osim": arm26}
    files.update(_osim_edits(arm26))
    files.update(_native_edits())
    files.update(_motions())
    files.update(_trcs(shared_file("data", "opensim-models", "gait2392_walk",
                                   "subject01_walk1.trc").read_text()))
    files.update(_bvhs(shared_file("data", "bandai-namco-NC",
                                   "dataset-1_walk_normal_001.bvh").read_text()))
    files.update(_options())
    files.update(_contacts())
    c3d = shared_file("data", "opensim-core", "c3d", "walking2.c3d").read_bytes()
    files["truncated.c3d"] = c3d[: len(c3d) // 2]
    files["random.c3d"] = np.random.default_rng(7).bytes(4096)
    files["random.bvh"] = np.random.default_rng(8).bytes(4096)
    files["binary.yaml"] = b"\xff\xfe\x00\x01 not text"
    for name, data in files.items():
        path = folder / name
        if isinstance(data, bytes):
            path.write_bytes(data)
        else:
            path.write_text(data, encoding="utf-8")
    for name in ("folder.osim", "folder.mot", "folder.trc", "folder.yaml", "folder.bvh"):
        (folder / name).mkdir()
    return folder
