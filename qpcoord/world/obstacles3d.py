r"""3-D clearance of control-point spheres (an arm) to vertical cylinders and extruded prisms.

Other robots are vertical cylinders standing on the floor (radius ``R``, height ``h``), and
static obstacles are their footprints extruded to a height. For a sphere of radius ``r`` at
``p = (x, y, z)`` and a cylinder of axis ``c`` (the footprint's centre):

.. math::

    \rho = |(x, y) - c| - R,\qquad \zeta = z - h

    d = \sqrt{\max(\rho, 0)^2 + \max(\zeta, 0)^2} - r \quad (\rho > 0 \text{ or } \zeta > 0),
    \qquad d = \max(\rho, \zeta) - r \quad (\text{inside})

with the unit normal ``n = grad_p d`` pointing away from the closest point. A point above a short
robot's top (``z > h``) is therefore repelled only by the top's rim or face, not by the body:
an arm may reach over a Scout. Points are assumed above the floor (``z >= 0``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qpcoord.geometry import Array, polygon_distance, unit


def _extruded(rho: Array, horizontal_n: Array, z: Array, height: Array) -> tuple[Array, Array]:
    """Distance and normal to a prism of signed footprint distance ``rho`` and height ``h``."""
    zeta = z - height
    outside = (rho > 0) | (zeta > 0)
    rho_out, zeta_out = np.maximum(rho, 0.0), np.maximum(zeta, 0.0)
    dist_out = np.hypot(rho_out, zeta_out)
    dir_out = np.concatenate([rho_out[..., None] * horizontal_n, zeta_out[..., None]], axis=-1)
    n_out = dir_out / np.maximum(dist_out, 1e-12)[..., None]
    # Inside: leave through the nearer of the side (horizontal) and the top.
    through_side = rho >= zeta
    n_in = np.where(
        through_side[..., None],
        np.concatenate([horizontal_n, np.zeros_like(rho)[..., None]], axis=-1),
        np.broadcast_to(np.array([0.0, 0.0, 1.0]), (*rho.shape, 3)),
    )
    d = np.where(outside, dist_out, np.maximum(rho, zeta))
    n = np.where(outside[..., None], n_out, n_in)
    return d, n


@dataclass(frozen=True)
class ObstacleField3D:
    """Vertical cylinders and extruded polygons seen by one robot's control points.

    Attributes:
        centres: (K, 2) cylinder axes; ``radii_m`` (K,), ``heights_m`` (K,).
        polygons: static footprints with their heights, ``(vertices (V, 2), height_m)``.
        bounds: the world's walls (vertical planes, unbounded height), or ``None``.
        ranges_m: repulsion range per obstacle, in :meth:`clearance`'s column order
            (cylinders, polygons, the four walls); ``None`` means ``d_r`` for all.
    """

    centres: Array = field(default_factory=lambda: np.zeros((0, 2)))
    radii_m: Array = field(default_factory=lambda: np.zeros(0))
    heights_m: Array = field(default_factory=lambda: np.zeros(0))
    polygons: tuple[tuple[Array, float], ...] = ()
    bounds: Array | None = None
    ranges_m: Array | None = None

    def ranges(self, d_r_m: float) -> Array:
        """The repulsion range of every obstacle (K,)."""
        return np.full(self.count, d_r_m) if self.ranges_m is None else self.ranges_m

    @property
    def count(self) -> int:
        walls = 4 if self.bounds is not None else 0
        return int(self.radii_m.shape[0]) + len(self.polygons) + walls

    def clearance(self, points: Array, radii_m: Array) -> tuple[Array, Array]:
        """Clearances (N, K) and unit normals (N, K, 3) of spheres at ``points`` (N, 3)."""
        ds: list[Array] = []
        ns: list[Array] = []
        z = points[:, 2]
        if self.radii_m.shape[0]:
            rel = points[:, None, :2] - self.centres[None]
            rho = np.linalg.norm(rel, axis=-1) - self.radii_m[None]
            d, n = _extruded(rho, unit(rel), z[:, None], self.heights_m[None])
            ds.append(d)
            ns.append(n)
        for vertices, height in self.polygons:
            rho, closest = polygon_distance(points[:, :2], vertices)
            away = unit(points[:, :2] - closest)
            away = np.where((rho < 0)[:, None], -away, away)
            d, n = _extruded(rho, away, z, np.asarray(height))
            ds.append(d[:, None])
            ns.append(n[:, None])
        if self.bounds is not None:
            xmin, ymin, xmax, ymax = self.bounds
            x, y = points[:, 0], points[:, 1]
            ds.append(np.stack([x - xmin, y - ymin, xmax - x, ymax - y], axis=1))
            walls = np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0], [0, -1.0, 0]])
            ns.append(np.broadcast_to(walls, (points.shape[0], 4, 3)))
        if not ds:
            return np.zeros((points.shape[0], 0)), np.zeros((points.shape[0], 0, 3))
        return np.concatenate(ds, axis=1) - radii_m[:, None], np.concatenate(ns, axis=1)


def cylinder_clearance(
    points: Array, radii_m: Array, centres: Array, radius_m: float, height_m: float
) -> Array:
    """Clearance of spheres at ``points`` (T, N, 3) of radii ``radii_m`` (N,) from one vertical
    cylinder whose axis stands at ``centres`` (T, 2) at each sample: (T, N)."""
    rel = points[..., :2] - centres[:, None, :]
    rho = np.linalg.norm(rel, axis=-1) - radius_m
    d, _ = _extruded(rho, unit(rel), points[..., 2], np.asarray(height_m))
    return np.asarray(d - radii_m[None, :])
