r"""Clearances and normals of points from discs and walls, compiled: the discs' and the walls'
columns of :meth:`qpcoord.world.obstacles.ObstacleField.clearance`.

For a point ``p`` of radius ``r`` and a disc of radius ``R`` at ``c``: ``d = |p - c| - r - R``
and ``n = (p - c) / |p - c|`` (``+y`` where ``p = c``). With ``aside``, for a moving disc of
heading ``h`` that ``p`` lies ahead of (``c_h = n . h > 0``), Eq. 3's direction
``n' = (n - c_h h) / |n - c_h h|``, or ``(h_y, -h_x)`` dead ahead
(:func:`qpcoord.world.obstacles.aside`, the module docstring there). The walls of the box
``(xmin, ymin, xmax, ymax)``, in the order left, bottom, right, top: ``d = x - xmin - r``,
``y - ymin - r``, ``xmax - x - r``, ``ymax - y - r``, their normals pointing inward.

One loop over way poses and discs performs numpy's operations on the same operands in the same
order (no fused multiply-add), so the values are those of the vectorised formulas bit for bit
(tested against them); a chord update asks for a few dozen discs of about 20 way poses every
iteration, where numpy's per-call cost was ten times the arithmetic.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from qpcoord.geometry import EPS_LENGTH_M, Array


@njit(cache=True)
def disc_clearance(
    points: Array, centres: Array, radii_m: Array, radius_m: float, headings: Array,
    aside: bool, bounds: Array, walls: bool,
) -> tuple[Array, Array]:  # fmt: skip
    """``d`` (N, K (+4)) and ``n`` (N, K (+4), 2) of ``points`` (N, 2) from discs at ``centres``
    (N, K, 2: one set per point) of ``radii_m`` (K,); with ``aside``, pushed aside from the discs'
    ``headings`` (N, K, 2) where a point lies ahead; with ``walls``, the four walls of ``bounds``
    after the discs."""
    N, K = centres.shape[0], centres.shape[1]
    columns = K + 4 if walls else K
    d = np.empty((N, columns))
    n = np.zeros((N, columns, 2))
    for i in range(N):
        for k in range(K):
            rx = points[i, 0] - centres[i, k, 0]
            ry = points[i, 1] - centres[i, k, 1]
            dist = np.sqrt(rx * rx + ry * ry)
            d[i, k] = dist - radius_m - radii_m[k]
            if dist > EPS_LENGTH_M:
                nx, ny = rx / dist, ry / dist
            else:
                nx, ny = 0.0, 1.0
            if aside:
                hx, hy = headings[i, k, 0], headings[i, k, 1]
                c = nx * hx + ny * hy
                if c > 0.0:
                    sx, sy = nx - c * hx, ny - c * hy
                    length = np.sqrt(sx * sx + sy * sy)
                    if length > EPS_LENGTH_M:
                        inverse = 1.0 / length
                        nx, ny = sx * inverse, sy * inverse
                    else:
                        nx, ny = hy, -hx
            n[i, k, 0], n[i, k, 1] = nx, ny
        if walls:
            # x * sign + bound * -sign - r, as the vectorised form sums it (sign = 1, 1, -1, -1).
            for w in range(4):
                axis = w % 2
                sign = 1.0 if w < 2 else -1.0
                d[i, K + w] = points[i, axis] * sign + bounds[w] * -sign - radius_m
                n[i, K + w, axis] = sign
    return d, n
