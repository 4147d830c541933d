"""Rotation matrices of OpenSim's frame conventions (NumPy only)."""
from __future__ import annotations

import math

import numpy as np


def xyz_matrix(angles) -> np.ndarray:
    """Body-fixed X-Y-Z rotation: R = Rx(a)·Ry(b)·Rz(c) (OpenSim frame
    ``orientation`` and wrap objects' ``xyz_body_rotation``)."""
    a, b, c = (float(v) for v in angles)
    ca_, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    cc, sc = math.cos(c), math.sin(c)
    rx = np.array([[1.0, 0, 0], [0, ca_, -sa], [0, sa, ca_]])
    ry = np.array([[cb, 0, sb], [0, 1.0, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1.0]])
    return rx @ ry @ rz


def xyz_angles(r: np.ndarray) -> tuple[float, float, float]:
    """The body-fixed X-Y-Z angles of a rotation matrix (inverse of xyz_matrix)."""
    b = math.asin(max(-1.0, min(1.0, r[0, 2])))
    a = math.atan2(-r[1, 2], r[2, 2])
    c = math.atan2(-r[0, 1], r[0, 0])
    return (float(a), float(b), float(c))
