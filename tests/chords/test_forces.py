"""Eq. 2 and Eq. 3 against hand-computed values, and the free chord's analytic equilibrium."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.chords.chord import Chord, Modification
from qpcoord.chords.forces import (
    ChordParams,
    elastic_force,
    elastic_jacobian,
    force_residual,
    repulsive_force,
)
from qpcoord.updates.force import ForceUpdate
from qpcoord.world.obstacles import ObstacleField

PARAMS = ChordParams(k_c=1.0, k_r=4.0, d_r_m=0.8, alpha=0.2, radius_m=0.3)


def test_elastic_force_matches_hand_computation() -> None:
    # p0 = (0,0), p1 = (1,1), p2 = (3,0): d01 = sqrt 2, d12 = sqrt 5, w = sqrt2 / (sqrt2 + sqrt5).
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 0.0]])
    w = np.sqrt(2) / (np.sqrt(2) + np.sqrt(5))
    expected = 2.5 * (w * np.array([3.0, 0.0]) - np.array([1.0, 1.0]))
    np.testing.assert_allclose(elastic_force(pts, 2.5)[0], expected, rtol=1e-12)


def test_any_collinear_ordered_chord_is_in_elastic_equilibrium() -> None:
    s = np.array([0.0, 0.05, 0.4, 0.45, 0.9, 1.0])
    pts = np.stack([2.0 * s, -1.0 + 3.0 * s], axis=1)
    np.testing.assert_allclose(elastic_force(pts, 1.0), 0.0, atol=1e-14)


def bent_points(count: int, seed: int) -> np.ndarray:
    """A chord of ``count`` points from (0, 0) to (5, 1), bent and unevenly spaced."""
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0.0, 1.0, count))
    s[0], s[-1] = 0.0, 1.0
    return np.stack([5.0 * s, s + 0.4 * rng.normal(size=count)], axis=1)


def test_the_elastic_jacobian_matches_central_differences_of_eq2() -> None:
    """``d ef^j / d p^{j-1}, d p^j, d p^{j+1}`` against central differences of Eq. 2, the
    weights ``w_j`` differentiated too (step 1e-6 m: truncation ~1e-12, rounding ~1e-10)."""
    pts, k_c, h = bent_points(9, 0), 2.5, 1e-6
    J = elastic_jacobian(pts, k_c)
    for j in range(pts.shape[0] - 2):
        for k, node in enumerate((j, j + 1, j + 2)):
            for d in range(2):
                plus, minus = pts.copy(), pts.copy()
                plus[node, d] += h
                minus[node, d] -= h
                column = (elastic_force(plus, k_c)[j] - elastic_force(minus, k_c)[j]) / (2 * h)
                np.testing.assert_allclose(J[j, k, :, d], column, atol=1e-8)


def test_repulsion_matches_eq3_and_vanishes_at_and_beyond_range() -> None:
    d = np.array([[0.3, 0.8, 1.5]])
    n = np.array([[[1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]])
    np.testing.assert_allclose(repulsive_force(d, n, 4.0, 0.8), [[4.0 * 0.5, 0.0]])


def test_disc_repulsion_uses_configuration_space_clearance() -> None:
    field = ObstacleField(disc_centres=np.array([[1.0, 0.0]]), disc_radii_m=np.array([0.2]))
    d, n = field.clearance(np.array([[0.0, 0.0]]), radius_m=0.3)
    assert d[0, 0] == pytest.approx(1.0 - 0.3 - 0.2)
    np.testing.assert_allclose(n[0, 0], [-1.0, 0.0])
    np.testing.assert_allclose(repulsive_force(d, n, 4.0, 0.8)[0], [-4.0 * 0.3, 0.0])


def test_polygon_and_wall_normals_point_away() -> None:
    square = np.array([[1.0, -1.0], [3.0, -1.0], [3.0, 1.0], [1.0, 1.0]])
    field = ObstacleField(polygons=(square,), bounds=np.array([-5.0, -5.0, 5.0, 5.0]))
    d, n = field.clearance(np.array([[0.5, 0.0], [1.5, 0.0]]), radius_m=0.1)
    assert d[0, 0] == pytest.approx(0.4)
    np.testing.assert_allclose(n[0, 0], [-1.0, 0.0])
    assert d[1, 0] == pytest.approx(-0.6)  # inside: negative, pushed out through the near side
    np.testing.assert_allclose(n[1, 0], [-1.0, 0.0])
    assert d[0, 1] == pytest.approx(5.5 - 0.1)  # xmin wall


def test_free_chord_relaxes_to_the_straight_line_in_order() -> None:
    chord = Chord.straight(np.array([0.0, 0.0]), np.array([5.0, 0.0]), 20, Modification.FIRST)
    j = np.arange(1, 21)
    chord.poses[1:-1, 1] += 0.4 * np.sin(np.pi * j / 21)  # symmetric bulge, even spacing in x
    ForceUpdate().update(chord, ObstacleField(), PARAMS, 20000)
    assert force_residual(chord, ObstacleField(), PARAMS) < 1e-9
    np.testing.assert_allclose(chord.poses[:, 1], 0.0, atol=1e-8)
    assert np.diff(chord.poses[:, 0]).min() > 0.0  # no way pose folds back


def test_a_straight_chord_is_an_equilibrium_of_eq2_whatever_its_spacing() -> None:
    """``w_j`` puts the target at ``p^j``'s own share of the way between its neighbours, so a
    straight chord feels no elastic force, however unevenly spaced (Eq. 2 straightens a chord;
    it does not space it out: a midpoint rule, ``w_j = 1/2``, would)."""
    s = np.sort(np.random.default_rng(3).uniform(0.0, 1.0, 22))
    s[0], s[-1] = 0.0, 1.0
    points = np.stack([5.0 * s, 2.0 * s], axis=1)
    np.testing.assert_allclose(elastic_force(points, 1.7), 0.0, atol=1e-12)


def test_force_step_is_alpha_times_net_force() -> None:
    chord = Chord.straight(np.array([0.0, 0.0]), np.array([4.0, 0.0]), 3, Modification.BASIC)
    chord.poses[2, 1] = 0.5
    field = ObstacleField(disc_centres=np.array([[1.0, 0.6]]), disc_radii_m=np.array([0.2]))
    before = chord.poses.copy()
    interior = before[1:-1]
    d, n = field.clearance(interior, PARAMS.radius_m)
    expected = PARAMS.alpha * (elastic_force(before, 1.0) + repulsive_force(d, n, 4.0, 0.8))
    ForceUpdate().update(chord, field, PARAMS, 1)
    np.testing.assert_allclose(chord.poses[1:-1] - interior, expected, atol=1e-14)
    np.testing.assert_array_equal(chord.poses[[0, -1]], before[[0, -1]])
