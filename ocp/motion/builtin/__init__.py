"""Built-in motions for the embedded default model (no external data needed).

Each motion is made by the project itself, in two steps:

1. **Keyframes** of the model's coordinates (degrees, at given times, written
   below) are interpolated by cubic splines with zero end velocities.  The
   timing and ranges follow the usual descriptions of the movements: a
   standing front kick (chamber, snap, retract, ~1.3 s) and a side kick
   (hip abduction with the trunk leaning away, ~1.4 s).
2. **Grounding**: one least-squares problem over the whole clip (CasADi +
   IPOPT) stays close to the keyframes while holding each contact point in
   its stated phases on a footprint on the ground plane (footprints are
   unknowns, heights 0) and, for the standing motions, keeping the
   centre of mass over the stance foot (static balance, so that the
   conversion starts near a feasible motion).  Pelvis coordinates carry a
   small tracking weight: the feet decide where the pelvis is.

**The walk** is one gait cycle, right heel strike to the next (1.1 s, 109
steps/min, stride 1.32 m, 1.2 m/s), made the same way with these differences
(:func:`~ocp.motion.builtin.gait_grounding.ground_gait`,
 keyframes in :mod:`~ocp.motion.builtin.walk`):

* Keyframes are written in percent of the cycle for the right leg in the
  clinical convention (``_GAIT_SAGITTAL``: hip 30° at heel strike to −10°
  at 52 %, knee 2° → 19° loading response → 62° at 72 %, ankle 0° → −9° →
  10° in late stance → −18° after toe-off, after the usual normative curves)
  and repeated half a cycle later for the left; pelvis tilt −6° (so the
  thigh swings about 24° forward to 18° back), ±4° list and rotation, the
  armless trunk counter-rotating and upright (``_GAIT_TRUNK``).  They are
  periodic splines, and frontal/transverse angles, toes and subtalar joints
  carry lower weights than the sagittal ones (``_GAIT_WEIGHTS``).
* Rolling contact (``_gait_contacts``): heel points from heel strike to
  heel-off (36 %), metatarsal heads from foot flat (14 %) to 57 %, the toe
  tip while the foot is flat and again from 57 % to toe-off (62 %), so the
  support rolls heel → forefoot → toe; double support 0–12 % and 50–62 %.
  Three facts of the model and the spline decide these: the toe tip cannot
  stay put while the foot turns about the metatarsal heads (the toe joint
  axis is 24° off their line), so it rejoins for the final pivot; and a
  foot at rest over part of a spline span is at rest over all of it, so
  the phase boundaries that start or end a rest sit on knots (1/14 of the
  cycle), and the heel rocker gets two spans.
* The stride is an unknown held near its target; the pelvis progresses at
  stride/cycle; values, velocities and accelerations at the end equal those
  at the start with the pelvis one stride ahead (periodicity residuals), so
  the clip loops.
* A second pass adds balance for walking: the ZMP of the motion (inverse
  dynamics on the spline's exact derivatives, every frame) stays 1 cm inside
  the support polygon of the points in contact (hull order read off the
  first pass's footprints; on the segment itself when only two points are
  down), and among such motions a smooth one is preferred: small swings of
  the ground force about body weight (the lateral most) and a small free
  moment, which a foot on two points can resist only by friction.  The raw
  walk is then close to feasible for the conversion (its inverse solve needs
  residual forces of a few tenths of a N·m at most frames).

Contact phases are part of the motion (normalised time), so conversions of
built-in motions need no contact detection.  ``tools/make_builtin_motions.py``
regenerates the stored clips in ``data/`` (the walk takes a few minutes).

**Captured motions** (:mod:`.captured`): the CMU 10_01 soccer kick, as
captured (``soccer-kick-capture``) and converted once on the default body
(``soccer-kick``, the feasible baseline); stored clips only, with their
provenance in ``data/PROVENANCE.md``; ``tools/make_soccer_kick.py`` makes them.

**Repeated**: ``walk-two-cycles`` is the walk's cycle twice in a row
(:mod:`.cycles`), so that both feet strike after the start and both sides'
step lengths are measured.

Modules: :mod:`.recipe` (what a recipe holds), :mod:`.kicks` and
:mod:`.walk` (the recipes), :mod:`.grounding` and :mod:`.gait_grounding` (the
optimiser), :mod:`.captured` (the captured ones), :mod:`.stored` (the clips
shipped in ``data/``), :mod:`.clip` (the motion object).
"""
from __future__ import annotations

from functools import lru_cache

from ...errors import MotionError
from ...model.types import Model
from .captured import CAPTURED
from .clip import BuiltinMotion
from .cycles import repeated
from .gait_grounding import ground_gait
from .grounding import ground_standing
from .kicks import FRONT_KICK, SIDE_KICK
from .stored import load_stored
from .walk import WALK

RECIPES = {"front-kick": FRONT_KICK, "side-kick": SIDE_KICK, "walk": WALK}
#: name: (the looping motion repeated, how many times, description)
REPEATED = {"walk-two-cycles": ("walk", 2, "two level walking cycles at 1.2 m/s (the built-in walk "
                                "twice in a row), from right heel strike to the third")}
#: Every built-in motion's name: those made from recipes, their repetitions, then those taken from captures.
NAMES = tuple(RECIPES) + tuple(REPEATED) + tuple(CAPTURED)


def builtin_names() -> tuple[str, ...]:
    return NAMES


def make_motion(name: str, model: Model, *, regenerate: bool = False) -> BuiltinMotion:
    """The built-in motion ``name`` for ``model``: read from the package when
    it was made for this skeleton (the default model), otherwise generated
    (about two minutes)."""
    if name in CAPTURED:
        return _captured(name, model)
    if name in REPEATED:
        base, n, description = REPEATED[name]
        return repeated(make_motion(base, model, regenerate=regenerate), model, n, name, description)
    try:
        recipe = RECIPES[name]
    except KeyError:
        raise MotionError(f"unknown built-in motion '{name}'; choose one of: {', '.join(NAMES)}") from None
    points = {c.name: c for c in model.contact_points}
    missing = sorted({p for pts, _, _ in recipe.contacts for p in pts} - set(points))
    missing_coords = sorted(set(recipe.keys) - set(model.independent_coordinates))
    if missing or missing_coords:
        raise MotionError(f"built-in motion '{name}' is made for the default model; this model lacks "
                          + ", ".join(missing + missing_coords), source=model.name)
    if not regenerate:
        stored = load_stored(name, model)
        if stored is not None:
            return stored
    return _make(name, model)


def _captured(name: str, model: Model) -> BuiltinMotion:
    stored = load_stored(name, model)
    if stored is None:
        raise MotionError(f"built-in motion '{name}' is a capture stored for the default model's "
                          f"skeleton; for this one import the capture itself ({CAPTURED[name].source}) "
                          "with 'ocp motion import'", source=model.name)
    return stored


@lru_cache(maxsize=8)
def _make(name: str, model: Model) -> BuiltinMotion:
    recipe = RECIPES[name]
    if recipe.gait is not None:
        return ground_gait(name, recipe, model)
    return ground_standing(name, recipe, model)
