"""Geometry kernels against brute-force sampling."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.geometry import (
    first_point_beyond,
    min_norm_on_segment,
    norms,
    point_along,
    point_in_polygon,
    polygon_distance,
    resample,
    resample_through,
    segment_segment_distance,
)

RNG = np.random.default_rng(7)
TRIANGLE = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 1.5]])


def _boundary_samples(vertices: np.ndarray, n: int = 4000) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    b = np.roll(vertices, -1, axis=0)
    return np.concatenate([a + t * (bb - a) for a, bb in zip(vertices, b, strict=True)])


def test_polygon_distance_matches_sampled_boundary_and_sign() -> None:
    pts = RNG.uniform(-1.0, 3.0, size=(200, 2))
    d, closest = polygon_distance(pts, TRIANGLE)
    samples = _boundary_samples(TRIANGLE)
    brute = np.min(np.linalg.norm(pts[:, None] - samples[None], axis=-1), axis=1)
    np.testing.assert_allclose(np.abs(d), brute, atol=2e-3)
    np.testing.assert_allclose(np.linalg.norm(pts - closest, axis=1), np.abs(d), atol=1e-12)
    inside = (pts[:, 1] > 0) & (pts[:, 1] < 1.5 * pts[:, 0]) & (pts[:, 1] < 1.5 * (2.0 - pts[:, 0]))
    assert np.array_equal(d < 0, inside)


def test_the_inside_test_agrees_with_shapely_on_horizontal_edges_and_vertex_heights() -> None:
    """An L-shaped room (four horizontal edges) and points at the heights of its vertices, where
    the even-odd rule meets edges end on: no division by zero is even attempted."""
    import shapely

    ell = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]])
    pts = RNG.uniform(-0.5, 3.5, size=(400, 2))
    pts[::4, 1] = RNG.choice([0.0, 1.0, 2.0], size=pts[::4].shape[0])
    with np.errstate(all="raise"):
        inside = point_in_polygon(pts, ell)
    region = shapely.Polygon(ell)
    on_boundary = shapely.distance(region.boundary, shapely.points(pts)) < 1e-12
    expected = shapely.contains_xy(region, pts[:, 0], pts[:, 1])
    assert np.array_equal(inside[~on_boundary], expected[~on_boundary])


def test_min_norm_on_segment_matches_sampling() -> None:
    r0, r1 = RNG.normal(size=(100, 2)), RNG.normal(size=(100, 2))
    tau = np.linspace(0.0, 1.0, 5001)[:, None, None]
    brute = np.linalg.norm(r0 + tau * (r1 - r0), axis=-1).min(axis=0)
    np.testing.assert_allclose(min_norm_on_segment(r0, r1), brute, atol=1e-6)


def test_segment_segment_distance_matches_sampling_and_detects_crossing() -> None:
    p0, p1 = RNG.normal(size=(8, 2)), RNG.normal(size=(8, 2))
    q0, q1 = RNG.normal(size=(6, 2)), RNG.normal(size=(6, 2))
    t = np.linspace(0.0, 1.0, 1201)[:, None]
    brute = np.array(
        [[np.linalg.norm((a0 + t * (a1 - a0))[:, None] - (b0 + t * (b1 - b0))[None], axis=-1).min()
          for b0, b1 in zip(q0, q1, strict=True)] for a0, a1 in zip(p0, p1, strict=True)]
    )  # fmt: skip
    np.testing.assert_allclose(segment_segment_distance(p0, p1, q0, q1), brute, atol=5e-3)
    assert (
        segment_segment_distance(
            np.array([[0.0, -1]]), np.array([[0.0, 1]]), np.array([[-1.0, 0]]), np.array([[1.0, 0]])
        )[0, 0]
        == 0.0
    )


def test_arc_length_helpers() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    np.testing.assert_allclose(point_along(path, 2.0), [1.0, 1.0])
    np.testing.assert_allclose(point_along(path, 99.0), [1.0, 2.0])
    np.testing.assert_allclose(resample(path, 4), [[0, 0], [1, 0], [1, 1], [1, 2]])
    np.testing.assert_allclose(
        first_point_beyond(path, np.array([0.0, 0.0]), 1.0), [1.0, 0.0], atol=1e-12
    )
    far = first_point_beyond(path, np.array([0.0, 0.0]), np.sqrt(2.0))
    assert np.linalg.norm(far) == pytest.approx(np.sqrt(2.0))
    np.testing.assert_allclose(far, [1.0, 1.0])


@pytest.mark.parametrize("shape", [(7, 2), (20, 9, 2), (5, 3), (0, 2), (4, 6, 3)])
def test_norms_are_numpys_bit_for_bit(shape: tuple[int, ...]) -> None:
    v = RNG.normal(size=shape) * 10.0 ** RNG.integers(-8, 8, size=shape)
    np.testing.assert_array_equal(norms(v), np.linalg.norm(v, axis=-1))
    np.testing.assert_array_equal(
        norms(v, keepdims=True), np.linalg.norm(v, axis=-1, keepdims=True)
    )


L_PATH = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0]])  # legs of 3 m and 1 m


def test_resampling_through_a_vertex_keeps_it_and_shares_the_rest_by_length() -> None:
    points, kept = resample_through(L_PATH, np.array([False, True, False]), 10)
    assert points.shape == (10, 2) and kept.tolist() == [False] * 6 + [True] + [False] * 3
    np.testing.assert_array_equal(points[6], [3.0, 0.0])
    # 7 free points, 3 : 1 by length -> 5.25 and 1.75, the larger remainder rounds up: 5, 2.
    np.testing.assert_allclose(np.diff(points[:7, 0]), 0.5)
    np.testing.assert_allclose(np.diff(points[6:, 1]), 1.0 / 3.0)
    np.testing.assert_array_equal(points[[0, -1]], L_PATH[[0, -1]])


def test_resampling_through_no_vertex_is_resampling() -> None:
    points, kept = resample_through(L_PATH, np.zeros(3, bool), 7)
    np.testing.assert_array_equal(points, resample(L_PATH, 7))
    assert not kept.any()


def test_resampling_through_more_vertices_than_points_keeps_the_first() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0], [2.0, 2.0]])
    points, kept = resample_through(path, np.array([False, True, True, True, False]), 4)
    np.testing.assert_array_equal(points, path[[0, 1, 2, 4]])
    assert kept.tolist() == [False, True, True, False]
