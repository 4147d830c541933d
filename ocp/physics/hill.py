"""Rigid-tendon Hill muscle with the smooth curves of De Groote et al. (2016).

De Groote F, Kinney AL, Rao AV, Fregly BJ (2016) "Evaluation of direct
collocation optimal control problem formulations for solving the muscle
redundancy problem", Ann Biomed Eng 44:2922–2936.  The same curves are
OpenSim's DeGrooteFregly2016Muscle; every one is C^∞, so IPOPT can use exact
Hessians.

Normalised quantities: fibre length ``l̃ = l_M / l_opt``, fibre velocity
``ṽ = v_M / (v_max · l_opt)`` (positive = lengthening, ``v_max`` =
``max_contraction_velocity`` in optimal lengths per second), tendon length
``l̃_T = l_T / l_Ts``.

Curves
------
* Active force–length, a sum of three Gaussians::

      f_L(l̃) = Σᵢ b1ᵢ · exp(−½ (l̃ − b2ᵢ)² / (b3ᵢ + b4ᵢ l̃)²)

  ``b1 = (0.8150671134243542, 0.433004984392647, 0.1)``,
  ``b2 = (1.055033428970575, 0.716775413397760, 1.0)``,
  ``b3 = (0.162384573599574, −0.029947116970696, 0.353553390593274)``,
  ``b4 = (0.063303448465465, 0.200356847296188, 0.0)``; ``f_L(1) = 1.0000``.
* Passive force–length (exponential; OpenSim's offset makes it vanish at
  ``l̃_min = 0.2``)::

      f_PE(l̃) = (exp(k_PE (l̃ − 1)/e₀) − c) / (exp(k_PE) − c),
      c = exp(k_PE (l̃_min − 1)/e₀),  k_PE = 4,  e₀ = 0.6

  so ``f_PE(1) = 0.0182`` and ``f_PE(1 + e₀) = 1``.
* Force–velocity (the inverse-hyperbolic-sine form)::

      f_V(ṽ) = d1 · ln(d2 ṽ + d3 + √((d2 ṽ + d3)² + 1)) + d4

  ``d1 = −0.3211346127989808``, ``d2 = −8.149``, ``d3 = −0.374``,
  ``d4 = 0.8825327733249912``: ``f_V(0) = 1``, ``f_V(−1) ≈ 0``
  (shortening at ``v_max``), ``f_V(1) = 1.79`` (lengthening).
* Tendon force–length (for completeness; the tendon here is rigid)::

      f_T(l̃_T) = c1 · exp(k_T (l̃_T − c2)) − c3,  c1 = 0.2, c2 = 0.995,
      c3 = 0.25, k_T = 35.

Rigid tendon, constant-thickness pennation
------------------------------------------
The tendon stays at its slack length, so the fibre's projection on the line
of action is ``x = l_MT − l_Ts``, and constant thickness
``l_M sin α = l_opt sin α_opt = h`` gives ``l_M = √(x² + h²)``,
``cos α = x / l_M``.  With ``α_opt = 0`` a fibre would vanish (and
``cos α`` switch sign) at ``l_MT = l_Ts``; ``x`` is therefore replaced by
``max(x, FIBER_FLOOR·l_opt)`` smoothed (exact for
``x ≥ 2·FIBER_FLOOR·l_opt``, C³ below), so the fibre stays positive and
smooth for any ``l_MT``.  Because the width of a pennated fibre is
constant, ``v_M = cos α · v_MT`` (times the floor's slope).

Forces
------
``F_T = F0 · (scale · a · f_L · f_V + f_PE + β ṽ) · cos α`` with ``F0`` the
max isometric force, ``scale`` the multiplier of the contractile element's
maximum force (``muscle.max_force_scale`` by default: fatigue, injury) and
``β`` an optional linear fibre damping (De Groote et al. used 0.01; OpenSim's
default and ours is 0).  Eq. (1) of Komura & Shinagawa are the bounds
``f_min = F_T(a = 0) ≤ F_T ≤ f_max = F_T(a = 1)``.  ``F_T`` is affine in
``a``, so :func:`activation_from_force` inverts it exactly whenever
``f_max > f_min``, i.e. ``scale · f_L · f_V · cos α > 0``: always, except
when the fibre shortens at ``v_max`` or faster (``ṽ ≤ −1``), where ``f_V``
reaches 0 and then turns slightly negative (−0.03 at ``ṽ = −1.1``) and the
two bounds meet or swap.

Settings (:class:`HillSettings`) follow OpenSim's DeGrooteFregly2016Muscle
options: ``passive=False`` drops f_PE (``ignore_passive_fiber_force``) and
``active_width_scale`` w stretches the active curve about its peak,
``f_L((l̃ − 1)/w + 1)`` (``active_force_width_scale``).  With a rigid tendon,
models whose tendons were tuned for compliance (gait2392, Rajagopal) reach
fibre lengths far beyond 1.5 l_opt in walking, where the exponential passive
curve gives several F0 that no activation can cancel; Moco's MocoInverse
examples use exactly these two options for that reason.

The curve parameters stored in a Thelen or Millard muscle's ``properties``
are not used: every muscle gets these curves, with its own ``F0``, ``l_opt``,
``l_Ts``, ``α_opt`` and ``v_max``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from ..model.types import Muscle

B1 = (0.8150671134243542, 0.433004984392647, 0.1)
B2 = (1.055033428970575, 0.716775413397760, 1.0)
B3 = (0.162384573599574, -0.029947116970696, 0.353553390593274)
B4 = (0.063303448465465, 0.200356847296188, 0.0)
KPE = 4.0
E0 = 0.6
MIN_NORM_FIBER_LENGTH = 0.2
D1, D2, D3, D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912
C1, C2, C3, KT = 0.2, 0.995, 0.25, 35.0
FIBER_FLOOR = 0.05        # fraction of l_opt: smallest fibre projection kept
FIBER_DAMPING = 0.0       # β, normalised


@dataclass(frozen=True)
class HillSettings:
    passive: bool = True
    active_width_scale: float = 1.0

    def __post_init__(self):
        if self.active_width_scale <= 0:
            raise ValueError("active_width_scale must be > 0")


DEFAULT_SETTINGS = HillSettings()


@dataclass(frozen=True)
class MuscleSet:
    """Several muscles' parameters as column vectors, accepted wherever a
    :class:`~ocp.model.types.Muscle` is: the functions below then return one
    column, a muscle a row.  Building a model's forces this way costs one
    muscle's Python calls instead of one per muscle (the expressions, scalar
    operation by scalar operation, are the same)."""
    max_isometric_force: ca.DM
    optimal_fiber_length: ca.DM
    tendon_slack_length: ca.DM
    pennation_angle_at_optimal: ca.DM
    max_contraction_velocity: ca.DM
    max_force_scale: ca.DM

    @classmethod
    def of(cls, muscles) -> "MuscleSet":
        return cls(*(ca.DM([getattr(m, f) for m in muscles]) for f in cls.__dataclass_fields__))


def active_force_length(l_norm):
    out = 0.0
    for b1, b2, b3, b4 in zip(B1, B2, B3, B4):
        out = out + b1 * ca.exp(-0.5 * (l_norm - b2) ** 2 / (b3 + b4 * l_norm) ** 2)
    return out


def passive_force_length(l_norm):
    offset = math.exp(KPE * (MIN_NORM_FIBER_LENGTH - 1.0) / E0)
    return (ca.exp(KPE * (l_norm - 1.0) / E0) - offset) / (math.exp(KPE) - offset)


def force_velocity(v_norm):
    return D1 * ca.asinh(D2 * v_norm + D3) + D4


def tendon_force_length(lt_norm):
    return C1 * ca.exp(KT * (lt_norm - C2)) - C3


def _floor(x, floor):
    """max(x, floor): exact outside floor ± floor, the C³ even sextic
    (5 + 15u² − 5u⁴ + u⁶)/16 standing in for |u| inside."""
    d = x - floor
    u2 = (d / floor) ** 2
    inner = floor * (5.0 + u2 * (15.0 + u2 * (-5.0 + u2))) / 16.0
    return floor + 0.5 * (d + ca.if_else(ca.fabs(d) >= floor, ca.fabs(d), inner))


def _floor_slope(x, floor):
    """d/dx of :func:`_floor` (C²)."""
    d = x - floor
    u = d / floor
    u2 = u * u
    inner = 0.5 * (1.0 + u * (30.0 + u2 * (-20.0 + 6.0 * u2)) / 16.0)
    return ca.if_else(d >= floor, 1.0, ca.if_else(d <= -floor, 0.0, inner))


def fiber_state(muscle: Muscle, l_mt, v_mt):
    """(normalised fibre length, normalised fibre velocity, cos α) for
    muscle–tendon length ``l_mt`` and lengthening speed ``v_mt``."""
    l_opt = muscle.optimal_fiber_length
    h = l_opt * ca.sin(muscle.pennation_angle_at_optimal)
    floor = FIBER_FLOOR * l_opt
    x_raw = l_mt - muscle.tendon_slack_length
    x = _floor(x_raw, floor)
    l_m = ca.sqrt(x * x + h * h)
    cos_a = x / l_m
    v_m = cos_a * _floor_slope(x_raw, floor) * v_mt
    return l_m / l_opt, v_m / (muscle.max_contraction_velocity * l_opt), cos_a


def _parts(muscle: Muscle, l_mt, v_mt, scale, damping, settings: HillSettings):
    l_norm, v_norm, cos_a = fiber_state(muscle, l_mt, v_mt)
    s = muscle.max_force_scale if scale is None else scale
    f0 = muscle.max_isometric_force
    w = settings.active_width_scale
    l_active = l_norm if w == 1.0 else (l_norm - 1.0) / w + 1.0
    active = f0 * s * active_force_length(l_active) * force_velocity(v_norm) * cos_a
    f_pe = passive_force_length(l_norm) if settings.passive else 0.0
    passive = f0 * (f_pe + damping * v_norm) * cos_a
    return active, passive


def tendon_force(muscle: Muscle, l_mt, v_mt, activation, scale=None,
                 damping: float = FIBER_DAMPING, settings: HillSettings = DEFAULT_SETTINGS):
    """F0 · (scale · a · f_L · f_V + f_PE + β ṽ) · cos α  [N]."""
    active, passive = _parts(muscle, l_mt, v_mt, scale, damping, settings)
    return activation * active + passive


def force_bounds(muscle: Muscle, l_mt, v_mt, scale=None, damping: float = FIBER_DAMPING,
                 settings: HillSettings = DEFAULT_SETTINGS):
    """(f_min, f_max) = tendon force at a = 0 and a = 1 (paper eq. 1)."""
    active, passive = _parts(muscle, l_mt, v_mt, scale, damping, settings)
    return passive, passive + active


def activation_from_force(muscle: Muscle, l_mt, v_mt, force, scale=None,
                          damping: float = FIBER_DAMPING, settings: HillSettings = DEFAULT_SETTINGS):
    """The activation whose tendon force is ``force``: (F − f_min)/(f_max − f_min)."""
    active, passive = _parts(muscle, l_mt, v_mt, scale, damping, settings)
    return (force - passive) / active
