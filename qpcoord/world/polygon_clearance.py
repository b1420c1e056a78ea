r"""Clearances and normals of points from polygons, compiled: the polygons' columns of
:meth:`qpcoord.world.obstacles.ObstacleField.clearance`.

For a point ``p`` of radius ``r`` and a polygon with boundary point ``q`` closest to ``p`` (over
its edges ``a b``: ``q = a + t (b - a)``, ``t`` the projection clipped to ``[0, 1]``; the first
edge wins a tie), ``d = +-|p - q| - r`` (negative inside, by the even-odd rule) and
``n = (p - q) / |p - q|`` (``+y`` where ``p = q``), reversed inside: the way out is toward the
closest boundary point (where ``d + r < 0``: on the boundary itself, ``n`` is as outside).

All polygons of a world are handed over at once, their vertices stacked (``offsets[k]`` to
``offsets[k + 1]`` are polygon ``k``'s). The loops perform the operations of
:func:`qpcoord.geometry.polygon_distance` and :func:`qpcoord.geometry.unit` on the same operands
in the same order (no fused multiply-add), so the values are theirs bit for bit (tested against
them); a chord update asks for a few dozen way poses and every rack of a warehouse many times per
sampling time, where numpy's per-call cost was a hundred times the arithmetic.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from qpcoord.geometry import EPS_LENGTH_M, Array, Index


def stacked(polygons: tuple[Array, ...]) -> tuple[Array, Index]:
    """The vertices of ``polygons`` stacked (V, 2) and each polygon's first index (P + 1,)."""
    if not polygons:
        return np.zeros((0, 2)), np.zeros(1, np.intp)
    sizes = [p.shape[0] for p in polygons]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.intp)
    return np.ascontiguousarray(np.concatenate(polygons), float), offsets


@njit(cache=True)
def polygon_clearance(
    points: Array, vertices: Array, offsets: Index, radius_m: float
) -> tuple[Array, Array]:
    """``d`` (N, P) and ``n`` (N, P, 2) of ``points`` (N, 2) from the ``P`` polygons stacked
    in ``vertices`` and ``offsets`` (:func:`stacked`)."""
    N, P = points.shape[0], offsets.shape[0] - 1
    d = np.empty((N, P))
    n = np.empty((N, P, 2))
    for i in range(N):
        px, py = points[i, 0], points[i, 1]
        for k in range(P):
            lo, hi = offsets[k], offsets[k + 1]
            best, qx, qy = np.inf, 0.0, 0.0
            crossings = 0
            for e in range(lo, hi):
                f = e + 1 if e + 1 < hi else lo
                ax, ay = vertices[e, 0], vertices[e, 1]
                bx, by = vertices[f, 0], vertices[f, 1]
                abx, aby = bx - ax, by - ay
                ab2 = abx * abx + aby * aby
                t = ((px - ax) * abx + (py - ay) * aby) / (ab2 if ab2 > 0 else 1.0)
                t = min(max(t, 0.0), 1.0)
                cx, cy = ax + t * abx, ay + t * aby
                rx, ry = px - cx, py - cy
                dist = np.sqrt(rx * rx + ry * ry)
                if dist < best:
                    best, qx, qy = dist, cx, cy
                if (ay > py) != (by > py):
                    rise = by - ay
                    if px < ax + (py - ay) * (bx - ax) / rise:
                        crossings += 1
            signed = -best if crossings % 2 == 1 else best
            rx, ry = px - qx, py - qy
            length = np.sqrt(rx * rx + ry * ry)
            if length > EPS_LENGTH_M:
                nx, ny = rx / length, ry / length
            else:
                nx, ny = 0.0, 1.0
            d[i, k] = signed - radius_m
            if signed < 0:
                nx, ny = -nx, -ny
            n[i, k, 0], n[i, k, 1] = nx, ny
    return d, n
