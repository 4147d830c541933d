"""Built-in motions taken from a real capture rather than made from
keyframes: the CMU 10_01 soccer kick on the default model.

They exist only as the stored clips in ``data/`` (made by
``tools/make_soccer_kick.py`` from ``shared/data/cmu-soccer-kick``; where the
capture comes from and on what terms it is shipped: ``data/PROVENANCE.md``).
A model with another skeleton cannot regenerate them: the capture would have
to be imported onto it (``ocp motion import``) — the error says so.

* ``soccer-kick-capture``: one kick of the capture as imported onto the
  default body and put on the ground plane, with its contact phases given
  (the support foot's forefoot throughout, the kicking foot's from its
  touch-down): the raw data, not feasible as it is.
* ``soccer-kick``: that capture converted once on the default body (the
  paper's §6 protocol: "unless the raw data were physiologically feasible,
  the conversion was first applied to all the motions; after changing the
  muscle or physical parameters it was applied again") — the feasible
  baseline that changed bodies convert again.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CapturedMotion:
    description: str
    source: str          # the capture and window it was taken from


_SOURCE = "CMU Graphics Lab Motion Capture Database, subject 10 trial 01 (10_01.amc, 10.asf), 4.81–5.84 s"

CAPTURED = {
    "soccer-kick": CapturedMotion(
        "soccer kick with the right leg (CMU 10_01), made feasible on the default body: plant of "
        "the left foot, backswing, strike, follow-through, touch-down", _SOURCE),
    "soccer-kick-capture": CapturedMotion(
        "soccer kick with the right leg (CMU 10_01) as captured, on the default body: the raw "
        "data of the built-in 'soccer-kick'", _SOURCE),
}
