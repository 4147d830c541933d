"""step_length_m along the direction of travel (ocp.analysis.task.gait_block):
a new user's Bandai walk along −z reported 3 cm steps, measured along x."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from ocp.analysis.task import gait_block


def _walk(heading_deg: float):
    """Right foot down at 0 and 1.2 m, the left at 0.6 m between, along
    ``heading_deg`` from +x on the ground plane (x, z)."""
    on_r = np.array([1, 1, 1, 0, 0, 0, 1, 1, 1], bool)
    on_l = ~on_r
    along = np.where(np.arange(9) < 3, 0.0, 1.2)
    a = np.radians(heading_deg)
    pos = np.zeros((9, 2, 3))
    pos[:, 0, 0], pos[:, 0, 2] = along * np.cos(a), along * np.sin(a)
    pos[:, 1, 0], pos[:, 1, 2] = 0.6 * np.cos(a) + 0.1 * np.sin(a), 0.6 * np.sin(a) - 0.1 * np.cos(a)
    forces = np.zeros((9, 2, 3))
    forces[:, 0, 1], forces[:, 1, 1] = 700.0 * on_r, 700.0 * on_l
    sol = SimpleNamespace(contact_points=("heel_r", "heel_l"), contact_active=np.column_stack([on_r, on_l]),
                          contact_forces=forces, contact_positions=pos, weights=np.ones(9), duration=0.9)
    model = SimpleNamespace(total_mass=70.0, gravity=(0.0, -9.81, 0.0))
    return gait_block(model, sol)


@pytest.mark.parametrize("heading", [0.0, -90.0, 90.0, 180.0, 37.0])
def test_step_length_is_taken_along_the_direction_of_travel(heading):
    steps = _walk(heading)["step_length_m"]
    assert steps["r"] == pytest.approx(0.6) and steps["l"] == pytest.approx(0.6)
