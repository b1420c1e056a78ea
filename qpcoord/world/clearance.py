"""Clearance of sampled trajectories in continuous time: pairs of robots, static obstacles, walls.

Between two samples every robot is taken to move on the straight segment joining them, and the
clearance (centre distance minus radii) is minimised over the whole interval, not only at the
samples. The run metrics (:mod:`qpcoord.results.metrics`) measure executed trajectories with these
functions, and the safety layer's shield (:mod:`qpcoord.safety.shield`) certifies the trajectories
it allows with the same ones, so what it certifies is what is measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.geometry import (
    Array,
    Index,
    min_norm_on_segment,
    next_vertices,
    point_in_polygon,
    polygon_distance,
    segment_segment_distance,
)
from qpcoord.world.static import StaticWorld


@dataclass(frozen=True)
class Geometry:
    """The static world and robot shapes the metrics need."""

    radii_m: Array
    circles: tuple[tuple[Array, float], ...]
    polygons: tuple[Array, ...]
    bounds: Array

    @classmethod
    def of(cls, world: StaticWorld, radii_m: Array) -> Geometry:
        """The static world's discs, polygons and walls, with the robots' radii."""
        circles = tuple(
            (world.circle_centres[k], float(world.circle_radii_m[k]))
            for k in range(world.circle_radii_m.shape[0])
        )
        return cls(np.asarray(radii_m, float), circles, world.polygons, world.bounds)


def pair_clearance(positions: Array, radii_m: Array) -> Array:
    """Continuous clearance per interval and robot pair.

    ``positions`` (T, R, 2) -> (T-1, R, R), ``inf`` on the diagonal.
    """
    rel = positions[:, :, None, :] - positions[:, None, :, :]
    gap = min_norm_on_segment(rel[:-1], rel[1:]) - radii_m[:, None] - radii_m[None, :]
    idx = np.arange(positions.shape[1])
    gap[:, idx, idx] = np.inf
    return np.asarray(gap)


def listed_pair_clearance(positions: Array, radii_m: Array, i: Index, j: Index) -> Array:
    """Continuous clearance per interval of the listed pairs ``(i[k], j[k])``: (T-1, K)."""
    rel = positions[:, i] - positions[:, j]
    return np.asarray(min_norm_on_segment(rel[:-1], rel[1:]) - radii_m[i] - radii_m[j])


def obstacle_clearance(positions: Array, geometry: Geometry) -> Array:
    """Continuous clearance per interval, robot and static obstacle (walls last): (T-1, R, K)."""
    T, R, _ = positions.shape
    p0 = positions[:-1].reshape(-1, 2)
    p1 = positions[1:].reshape(-1, 2)
    radii = np.tile(geometry.radii_m, T - 1)
    cols: list[Array] = []
    for centre, radius in geometry.circles:
        cols.append(min_norm_on_segment(p0 - centre, p1 - centre) - radius - radii)
    for vertices in geometry.polygons:
        edges = segment_segment_distance(p0, p1, vertices, next_vertices(vertices)).min(axis=1)
        inside = point_in_polygon(p0, vertices) | point_in_polygon(p1, vertices)
        depth = np.minimum(polygon_distance(p0, vertices)[0], polygon_distance(p1, vertices)[0])
        cols.append(np.where(inside, np.minimum(depth, 0.0), edges) - radii)
    xmin, ymin, xmax, ymax = geometry.bounds
    lo = np.minimum(p0, p1)
    hi = np.maximum(p0, p1)
    walls = np.stack([lo[:, 0] - xmin, lo[:, 1] - ymin, xmax - hi[:, 0], ymax - hi[:, 1]], axis=1)
    cols.append(walls.min(axis=1) - radii)
    return np.stack(cols, axis=1).reshape(T - 1, R, -1)
