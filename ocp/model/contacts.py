"""Default foot contact points for models whose file defines none.

Balance, ZMP and footprint computations need a few points of each foot that
can touch the ground.  OpenSim gait models (the Delp 1990 lineage: gait2392,
gait10dof18musc, Rajagopal 2016 …) have no such points, so ocp places five per
foot from the model's own foot geometry.

Recognised feet: bodies ``calcn_<s>`` and ``toes_<s>`` (s = ``r`` or ``l``)
joined by a joint whose parent frame is on ``calcn_<s>``.  Its parent offset
``m = (m_x, m_y, m_z)`` is the metatarsophalangeal (MTP) joint centre in the
calcaneus frame (x forward, y up, z to the subject's right), and
``L = m_x`` is the heel-to-MTP length (0.179 m in gait2392, 0.184 m in its
subject01 scaling).  With ``λ = +1`` for the right foot and ``-1`` for the
left (the lateral direction is ``λ·z``) and the sole plane at
``y_s = -0.2·L`` in the calcaneus frame, the points are, in the calcn frame:

======================  =========================================  =========
name                    location (calcaneus frame)                 body
======================  =========================================  =========
heel_medial_<s>         (0.05 L, y_s, -0.10 L λ)                   calcn_<s>
heel_lateral_<s>        (0.05 L, y_s, +0.10 L λ)                   calcn_<s>
first_metatarsal_<s>    (1.05 L, y_s, m_z - 0.17 L λ)              calcn_<s>
fifth_metatarsal_<s>    (0.95 L, y_s, m_z + 0.33 L λ)              calcn_<s>
toe_tip_<s>             (1.45 L, y_s, m_z), stored in toes frame   toes_<s>
======================  =========================================  =========

The toe tip is converted into the toes frame through the MTP joint at the
coordinates' default values, so all five points lie on one sole plane when
the model stands in its default pose.  The proportions were checked against
the model files themselves: the subject01 foot markers (R.Heel, R.Toe.Med,
R.Toe.Lat, R.Toe.Tip, on the shoe) lie within 0.6–4 cm (horizontally) of the
corresponding points and 2–6 cm above the sole plane, and ``y_s`` sits
between OpenSim's own foot-contact spheres of these models (lowest points at
−0.025…−0.035 m in the Moco examples) and the centre-of-pressure plane of the
subject01 treadmill trial, which includes the shoe (about −0.05 m).

Models without recognisable feet (arm26) get no points.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .rotations import xyz_matrix
from .types import ContactPoint, Joint, Model

SOLE_DEPTH = 0.2      # sole plane below the calcaneus origin, in units of L
# name, x / L, z offset in units of L·λ, and what the z offset is from (heel: z = 0; mtp: m_z)
_POINTS = (
    ("heel_medial", 0.05, -0.10, "heel"),
    ("heel_lateral", 0.05, +0.10, "heel"),
    ("first_metatarsal", 1.05, -0.17, "mtp"),
    ("fifth_metatarsal", 0.95, +0.33, "mtp"),
    ("toe_tip", 1.45, 0.0, "mtp"),
)


def default_contact_points(model: Model) -> tuple[ContactPoint, ...]:
    out: list[ContactPoint] = []
    for side, lateral in (("r", 1.0), ("l", -1.0)):
        mtp = _mtp_joint(model, side)
        if mtp is None:
            continue
        m = mtp.parent.translation
        length = m[0]
        y_sole = -SOLE_DEPTH * length
        for name, fx, fz, ref in _POINTS:
            z0 = 0.0 if ref == "heel" else m[2]
            p = (fx * length, y_sole, z0 + fz * length * lateral)
            if name == "toe_tip":
                out.append(ContactPoint(f"{name}_{side}", mtp.child.body,
                                        _to_child(model, mtp, p)))
            else:
                out.append(ContactPoint(f"{name}_{side}", mtp.parent.body, p))
    return tuple(out)


def with_default_contacts(model: Model) -> Model:
    """``model`` with :func:`default_contact_points` if it has no contact points."""
    if model.contact_points:
        return model
    points = default_contact_points(model)
    if not points:
        return model
    note = ("Contact points: ocp defaults placed from the foot geometry "
            "(ocp.model.contacts).")
    return dataclasses.replace(model, contact_points=points,
                               source=f"{model.source}\n{note}" if model.source else note)


def _mtp_joint(model: Model, side: str) -> Joint | None:
    names = {b.name for b in model.bodies}
    calcn, toes = f"calcn_{side}", f"toes_{side}"
    if calcn not in names or toes not in names:
        return None
    joint = model.joint_of_body.get(toes)
    if joint is None or joint.parent.body != calcn or joint.parent.translation[0] <= 0.0:
        return None
    return joint


def _axis_rotation(axis, angle) -> np.ndarray:
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def _to_child(model: Model, joint: Joint, p_parent) -> tuple[float, float, float]:
    """A point given in the parent body frame, in the child body frame, with
    the joint at its coordinates' default values."""
    q = {c.name: c.default_value for c in model.coordinates}
    r_fm, p_fm = np.eye(3), np.zeros(3)
    for ax in joint.axes:
        value = float(ax.function(*[q[c] for c in ax.coordinates]) if ax.coordinates
                      else ax.function(0.0))
        if ax.kind == "rotation":
            r_fm = r_fm @ _axis_rotation(ax.axis, value)
        else:
            p_fm = p_fm + value * np.asarray(ax.axis, float) / np.linalg.norm(ax.axis)
    r_pf = xyz_matrix(joint.parent.orientation)
    r_cm = xyz_matrix(joint.child.orientation)
    p_f = r_pf.T @ (np.asarray(p_parent) - np.asarray(joint.parent.translation))
    p_m = r_fm.T @ (p_f - p_fm)
    p_c = np.asarray(joint.child.translation) + r_cm @ p_m
    return tuple(float(v) for v in p_c)
