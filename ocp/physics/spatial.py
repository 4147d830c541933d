"""Rotation and frame helpers on CasADi SX (floats promote transparently)."""
from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np

from ..model.rotations import xyz_matrix

Frame = tuple[ca.SX, ca.SX]  # (R, p): v_parent = R v_child + p


def vec(v: Sequence[float] | ca.SX) -> ca.SX:
    return v if isinstance(v, ca.SX) else ca.SX(ca.DM(np.asarray(v, float).reshape(3, 1)))


def skew(v: ca.SX) -> ca.SX:
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]),
                      ca.horzcat(v[2], 0, -v[0]),
                      ca.horzcat(-v[1], v[0], 0))


def vee(m: ca.SX) -> ca.SX:
    """Axial vector of the skew part of ``m`` (exact for skew matrices)."""
    return 0.5 * ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])


def axis_angle(axis: Sequence[float], angle) -> ca.SX:
    """Rodrigues rotation about a constant axis (normalised, as Simbody's UnitVec3)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.SX(ca.DM(np.eye(3))) + s * ca.SX(ca.DM(K)) + (1 - c) * ca.SX(ca.DM(K @ K))


def euler_xyz(angles: Sequence[float]) -> np.ndarray:
    """Body-fixed X-Y-Z rotation (OpenSim frame orientations, wrap objects)."""
    return xyz_matrix(angles)


def compose(a: Frame, b: Frame) -> Frame:
    return (ca.mtimes(a[0], b[0]), a[1] + ca.mtimes(a[0], b[1]))


def invert(a: Frame) -> Frame:
    rt = a[0].T
    return (rt, -ca.mtimes(rt, a[1]))


def constant_frame(translation: Sequence[float], orientation: Sequence[float]) -> Frame:
    return (ca.SX(ca.DM(euler_xyz(orientation))), vec(translation))


def identity_frame() -> Frame:
    return (ca.SX(ca.DM(np.eye(3))), ca.SX.zeros(3, 1))


def inertia_matrix(i6: Sequence[float]) -> np.ndarray:
    ixx, iyy, izz, ixy, ixz, iyz = i6
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], float)
