"""The built-in motions shipped in ``data/``: saved for the default model,
and read back when they were made for the model's skeleton."""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from ...io import atomic_write_text
from ...model.types import Model
from ..contacts import ContactPhase
from .clip import BuiltinMotion

DATA_DIR = Path(__file__).with_name("data")


def skeleton_fingerprint(model: Model) -> str:
    """Hash of what a motion depends on: bodies, joints, coordinates, contacts
    (not muscles: a weakened model moves the same captured motion)."""
    key = repr((model.bodies, model.joints, model.coordinates, model.contact_points))
    return hashlib.sha256(key.encode()).hexdigest()[:16]


def save_motion(motion: BuiltinMotion, model: Model, path: Path, *,
                made_by: str = "ocp.motion.builtin (tools/make_builtin_motions.py)") -> None:
    doc = {"format": "ocp-builtin-motion", "version": 1, "name": motion.name,
           "description": motion.description, "model_fingerprint": skeleton_fingerprint(model),
           "made_by": made_by,
           "coordinates": list(motion.coordinates), "times": motion.times.tolist(),
           "q": motion.q.tolist(), "balance_over": motion.balance_over,
           "contacts": [{"point": c.point, "start": c.start, "end": c.end,
                         "footprint": list(c.footprint), "slides": c.slides} for c in motion.contacts]}
    atomic_write_text(path, json.dumps(doc) + "\n")


def load_stored(name: str, model: Model) -> BuiltinMotion | None:
    path = DATA_DIR / f"{name}.json"
    if not path.is_file():
        return None
    doc = json.loads(path.read_text())
    if doc.get("model_fingerprint") != skeleton_fingerprint(model):
        return None
    return BuiltinMotion(doc["name"], doc["description"], tuple(doc["coordinates"]),
                         np.asarray(doc["times"], float), np.asarray(doc["q"], float),
                         tuple(ContactPhase(c["point"], c["start"], c["end"], tuple(c["footprint"]),
                                            bool(c.get("slides", False)))
                               for c in doc["contacts"]), doc.get("balance_over"))
