"""Sphere-to-cylinder and sphere-to-prism clearances: hand values and finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.world.obstacles3d import ObstacleField3D

SCOUT = ObstacleField3D(
    centres=np.array([[0.0, 0.0]]), radii_m=np.array([0.2]), heights_m=np.array([0.35])
)
BOX = ObstacleField3D(
    polygons=((np.array([[1.0, -0.5], [2.0, -0.5], [2.0, 0.5], [1.0, 0.5]]), 0.8),)
)


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ([1.0, 0.0, 0.2], 0.8 - 0.1),  # beside the body
        ([0.0, 0.0, 0.85], 0.5 - 0.1),  # straight above the top
        ([0.5, 0.0, 0.75], 0.5 - 0.1),  # above and beside: distance to the rim
        ([0.1, 0.0, 0.2], -0.1 - 0.1),  # inside, nearer the side than the top
    ],
)
def test_cylinder_clearance_by_hand(point: list[float], expected: float) -> None:
    d, _ = SCOUT.clearance(np.array([point]), np.array([0.1]))
    assert d[0, 0] == pytest.approx(expected)


def test_normals_are_gradients_of_the_clearance() -> None:
    rng = np.random.default_rng(1)
    h = 1e-6
    for field in (SCOUT, BOX):
        pts = np.column_stack(
            [rng.uniform(-1.0, 3.0, 200), rng.uniform(-1.0, 1.0, 200), rng.uniform(0.0, 1.5, 200)]
        )
        radii = np.full(200, 0.05)
        n = field.clearance(pts, radii)[1]
        for axis in range(3):
            step = np.zeros(3)
            step[axis] = h
            fd = (field.clearance(pts + step, radii)[0] - field.clearance(pts - step, radii)[0]) / (
                2 * h
            )
            smooth = np.abs(fd - n[..., axis]) < 1e-4
            assert smooth.mean() > 0.97  # all but points on edges, where d is not differentiable
        np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-9)


def test_an_arm_over_a_short_robot_is_clear_of_it() -> None:
    over = np.array([[0.0, 0.0, 0.9]])
    d, _ = SCOUT.clearance(over, np.array([0.06]))
    assert d[0, 0] == pytest.approx(0.9 - 0.35 - 0.06)
