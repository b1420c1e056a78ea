"""Eq. 3's direction away from moving discs: aside, out of their way, not ahead of them."""

from __future__ import annotations

import numpy as np

from qpcoord.geometry import norms, polygon_distance, unit, unit_given
from qpcoord.world.obstacles import ObstacleField, aside
from qpcoord.world.polygon_clearance import stacked

EAST = np.array([1.0, 0.0])


def moving_disc(heading: np.ndarray, points: int) -> ObstacleField:
    """A disc of radius 0.3 at the origin, matched to every one of ``points`` way poses, with
    ``heading`` at the matched time."""
    return ObstacleField(
        disc_centres=np.zeros((points, 1, 2)),
        disc_radii_m=np.array([0.3]),
        disc_headings=np.tile(heading, (points, 1, 1)),
    )


def test_a_way_pose_ahead_of_a_moving_disc_is_pushed_aside_by_the_same_amount() -> None:
    """Ahead (and left) of a disc heading east: pushed north, the component along the disc's
    heading removed; behind it or beside it: straight away, as Eq. 3; the clearances are the
    same either way."""
    points = np.array([[0.5, 0.2], [-0.5, 0.2], [0.0, 0.6], [0.5, -0.2]])
    field = moving_disc(EAST, 4)
    d, n = field.clearance(points, 0.2)
    d_rep, push = field.clearance(points, 0.2, repulsion=True)
    np.testing.assert_array_equal(d_rep, d)
    np.testing.assert_allclose(push[:, 0], [[0.0, 1.0], n[1, 0], n[2, 0], [0.0, -1.0]])
    np.testing.assert_allclose(np.linalg.norm(push, axis=-1), 1.0)


def test_dead_ahead_of_a_moving_disc_is_pushed_to_its_right() -> None:
    field = moving_disc(EAST, 1)
    _, push = field.clearance(np.array([[0.8, 0.0]]), 0.2, repulsion=True)
    np.testing.assert_allclose(push[0, 0], [0.0, -1.0])


def test_what_stands_repels_straight_away() -> None:
    """A disc without a heading (at its goal, or static), or a field without headings."""
    points = np.array([[0.5, 0.2], [0.8, 0.0]])
    standing = moving_disc(np.zeros(2), 2)
    _, n = standing.clearance(points, 0.2)
    np.testing.assert_array_equal(standing.clearance(points, 0.2, repulsion=True)[1], n)
    plain = ObstacleField(disc_centres=np.zeros((1, 2)), disc_radii_m=np.array([0.3]))
    np.testing.assert_array_equal(plain.clearance(points, 0.2, repulsion=True)[1], n)


def test_aside_keeps_the_side_of_the_normal_and_never_points_ahead() -> None:
    """Over random normals and headings: unit length, no component along the heading once the
    normal has one ahead, and equal to the normal where it does not."""
    rng = np.random.default_rng(3)
    n = rng.normal(size=(500, 2))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    h = rng.normal(size=(500, 2))
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    out = aside(n, h)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0)
    ahead = np.sum(n * h, axis=1) > 0
    np.testing.assert_allclose(np.sum(out[ahead] * h[ahead], axis=1), 0.0, atol=1e-12)
    np.testing.assert_array_equal(out[~ahead], n[~ahead])
    # The side kept is the normal's own.
    side = np.sign(h[:, 0] * out[:, 1] - h[:, 1] * out[:, 0])
    assert np.all(side[ahead] == np.sign(h[:, 0] * n[:, 1] - h[:, 1] * n[:, 0])[ahead])


def test_compiled_disc_clearance_is_the_vectorised_one_bit_for_bit() -> None:
    """The discs' and walls' columns of the clearance against numpy's ``|p - c| - r - R``,
    :func:`~qpcoord.geometry.unit_given` and :func:`aside`, and ``x - xmin - r`` etc.: random
    points, discs and headings, points on disc centres (the +y fallback), headings dead ahead
    (the right turn) and zero headings (a robot at its goal); with walls and without, with a
    polygon between discs and walls and without."""
    rng = np.random.default_rng(8)
    square = np.array([[3.0, 3.0], [4.0, 3.0], [4.0, 4.0], [3.0, 4.0]])
    bounds = np.array([-2.5, -3.0, 2.0, 3.5])
    for trial in range(200):
        N, K = int(rng.integers(1, 25)), int(rng.integers(0, 12))
        points = rng.normal(size=(N, 2))
        centres = points[:, None, :] + rng.normal(scale=0.8, size=(N, K, 2))
        if K:
            centres[0, 0] = points[0]
        radii = rng.uniform(0.1, 0.5, K)
        headings = rng.normal(size=(N, K, 2))
        headings /= np.linalg.norm(headings, axis=2, keepdims=True)
        if K:
            headings[:, -1] = 0.0
        rel = points[:, None, :] - centres
        if trial % 2 and K:
            ahead = rel[1:, 0]  # point 0 sits on disc 0's centre
            headings[1:, 0] = ahead / np.linalg.norm(ahead, axis=1, keepdims=True)
        box = bounds if trial % 3 else None
        polygons = (square,) if trial % 5 == 0 else ()
        field = ObstacleField(disc_centres=centres, disc_radii_m=radii, disc_headings=headings,
                              bounds=box, polygons=polygons)  # fmt: skip
        dist = norms(rel, keepdims=True)
        normal = unit_given(rel, dist)
        plain_d = dist[..., 0] - 0.3 - radii[None]
        for repulsion, disc_n in ((False, normal), (True, aside(normal, headings))):
            d, n = field.clearance(points, 0.3, repulsion=repulsion)
            assert d[:, :K].tobytes() == plain_d.tobytes()
            assert n[:, :K].tobytes() == disc_n.tobytes()
            if box is not None:
                walls_d = (
                    np.stack(
                        [
                            points[:, 0] - box[0],
                            points[:, 1] - box[1],
                            box[2] - points[:, 0],
                            box[3] - points[:, 1],
                        ],
                        1,
                    )
                    - 0.3
                )
                walls_n = np.broadcast_to([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]],
                                          (N, 4, 2))  # fmt: skip
                assert d[:, -4:].tobytes() == walls_d.tobytes()
                assert n[:, -4:].tobytes() == np.ascontiguousarray(walls_n).tobytes()
            assert d.shape[1] == K + len(polygons) + (4 if box is not None else 0)


def _numpy_polygon_columns(
    points: np.ndarray, polygons: tuple[np.ndarray, ...], radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """The polygons' columns as numpy computes them: :func:`polygon_distance`, then
    :func:`unit` of ``p - q``, reversed where the signed distance is negative."""
    ds, ns = [], []
    for vertices in polygons:
        distance, closest = polygon_distance(points, vertices)
        away = unit(points - closest)
        away = np.where((distance < 0)[:, None], -away, away)
        ds.append((distance - radius)[:, None])
        ns.append(away[:, None, :])
    return np.concatenate(ds, axis=1), np.concatenate(ns, axis=1)


def test_compiled_polygon_clearance_is_numpy_s_bit_for_bit() -> None:
    """The polygons' columns against :func:`polygon_distance` and :func:`unit`: random convex
    and non-convex polygons (a U), random points inside and outside, points on vertices and on
    edges (distance zero: the +y fallback, not reversed), points level with a vertex (the
    even-odd rule's horizontal edges)."""
    rng = np.random.default_rng(9)
    u_shape = np.array([[0, 0], [3, 0], [3, 2], [2, 2], [2, 1], [1, 1], [1, 2], [0, 2]], float)
    for _ in range(300):
        polygons = []
        for _ in range(int(rng.integers(1, 6))):
            if rng.random() < 0.3:
                polygons.append(u_shape + rng.normal(scale=2.0, size=2))
                continue
            angles = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(3, 8))))
            radii = rng.uniform(0.3, 1.5)
            polygons.append(rng.normal(scale=2.0, size=2) + radii * np.stack(
                [np.cos(angles), np.sin(angles)], 1))  # fmt: skip
        N = int(rng.integers(1, 30))
        points = rng.normal(scale=2.5, size=(N, 2))
        edge = polygons[0]
        points[0] = edge[0]  # on a vertex
        if N > 1:
            points[1] = 0.5 * (edge[0] + edge[1])  # on an edge
        if N > 2:
            points[2] = (edge[0, 0] - 1.0, edge[0, 1])  # level with a vertex
        field = ObstacleField(polygons=tuple(polygons))
        d, n = field.clearance(points, 0.25)
        want_d, want_n = _numpy_polygon_columns(points, tuple(polygons), 0.25)
        assert d.tobytes() == want_d.tobytes()
        assert n.tobytes() == want_n.tobytes()
        stacked_field = ObstacleField(
            polygons=tuple(polygons), polygon_stack=stacked(tuple(polygons))
        )
        assert stacked_field.clearance(points, 0.25)[0].tobytes() == want_d.tobytes()
