r"""Clearances and normals of points from discs, compiled: the discs' columns of
:meth:`qpcoord.world.obstacles.ObstacleField.clearance`.

For a point ``p`` of radius ``r`` and a disc of radius ``R`` at ``c``: ``d = |p - c| - r - R``
and ``n = (p - c) / |p - c|`` (``+y`` where ``p = c``). With ``aside``, for a moving disc of
heading ``h`` that ``p`` lies ahead of (``c_h = n . h > 0``), Eq. 3's direction
``n' = (n - c_h h) / |n - c_h h|``, or ``(h_y, -h_x)`` dead ahead
(:func:`qpcoord.world.obstacles.aside`, the module docstring there).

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
    points: Array, centres: Array, radii_m: Array, radius_m: float, headings: Array, aside: bool
) -> tuple[Array, Array]:
    """``d`` (N, K) and ``n`` (N, K, 2) of ``points`` (N, 2) from discs at ``centres`` (N, K, 2:
    one set per point) of ``radii_m`` (K,); with ``aside``, pushed aside from the discs'
    ``headings`` (N, K, 2) where a point lies ahead."""
    N, K = centres.shape[0], centres.shape[1]
    d = np.empty((N, K))
    n = np.empty((N, K, 2))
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
    return d, n
