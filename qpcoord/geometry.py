"""Planar geometry: distances from points (and moving points) to discs, polygons and segments.

Everything is vectorised over leading axes. Distances to polygons are *signed*: negative inside.
"""

from __future__ import annotations

import itertools

import numpy as np
from numba import njit
from numpy.typing import NDArray

Array = NDArray[np.float64]
#: Integer indices into an array, and a boolean mask over one.
Index = NDArray[np.intp]
Mask = NDArray[np.bool_]

#: Below this length (m) a direction is considered undefined.
EPS_LENGTH_M = 1e-12


@njit(cache=True)
def positive_part(x: float) -> float:
    """``np.maximum(x, 0.0)`` of one number, for compiled loops that must give numpy's values:
    ``x`` where ``x >= 0`` (a signed zero kept) or NaN, else 0."""
    return x if (x >= 0.0 or x != x) else 0.0


def norms(v: Array, *, keepdims: bool = False) -> Array:
    """Euclidean norms along the last axis of ``v``: what ``np.linalg.norm(v, axis=-1)``
    computes, bit for bit (the square root of ``np.add.reduce`` of the squares), without its
    per-call argument handling -- chord updates take norms of a few dozen vectors many times
    per sampling time."""
    squares = v * v
    if keepdims:
        return np.asarray(np.sqrt(np.add.reduce(squares, axis=-1, keepdims=True)))
    return np.asarray(np.sqrt(np.add.reduce(squares, axis=-1)))


#: The direction a zero-length vector is given by default (+y).
_UP = np.array([0.0, 1.0])
_UP.flags.writeable = False


def unit(v: Array, fallback: Array | None = None) -> Array:
    """Normalise the last axis of ``v``; zero-length vectors become ``fallback`` (default +y)."""
    return unit_given(v, norms(v, keepdims=True), fallback)


def unit_given(v: Array, n: Array, fallback: Array | None = None) -> Array:
    """:func:`unit` of ``v`` whose norms ``n`` (last axis kept) are known. ``np.where``
    broadcasts ``fallback`` itself: a chord update calls this thousands of times per sampling
    time."""
    safe = n > EPS_LENGTH_M
    return np.where(safe, v / np.where(safe, n, 1.0), _UP if fallback is None else fallback)


def closest_on_segments(points: Array, a: Array, b: Array) -> Array:
    """Closest points on segments ``a_k b_k`` to ``points``.

    ``points`` (N, 2), ``a`` and ``b`` (K, 2) -> (N, K, 2).
    """
    ab = b - a
    ab2 = np.einsum("kd,kd->k", ab, ab)
    t = np.einsum("nkd,kd->nk", points[:, None, :] - a[None], ab) / np.where(ab2 > 0, ab2, 1.0)
    t = np.minimum(np.maximum(t, 0.0), 1.0)  # np.clip's values, without its overhead
    return a[None] + t[..., None] * ab[None]


def next_vertices(vertices: Array) -> Array:
    """Each vertex's successor around the polygon (V, 2): ``np.roll(vertices, -1, axis=0)``,
    without its general-purpose overhead (chord updates measure against polygons thousands of
    times per sampling time)."""
    return np.concatenate([vertices[1:], vertices[:1]])


def point_in_polygon(points: Array, vertices: Array) -> NDArray[np.bool_]:
    """Even-odd rule inside test: ``points`` (N, 2), ``vertices`` (V, 2) -> (N,).

    An edge is crossed where its ends lie on either side of the point's height; a horizontal
    edge never is, so its crossing abscissa, a division by zero, is taken over a unit height
    instead and never looked at."""
    return _inside(points, vertices, next_vertices(vertices))


def _inside(points: Array, vertices: Array, ends: Array) -> NDArray[np.bool_]:
    """:func:`point_in_polygon` given each vertex's successor ``ends``."""
    x, y = points[:, 0:1], points[:, 1:2]
    x0, y0 = vertices[:, 0][None], vertices[:, 1][None]
    x1, y1 = ends[:, 0][None], ends[:, 1][None]
    crosses = (y0 > y) != (y1 > y)
    rise = y1 - y0
    x_at = x0 + (y - y0) * (x1 - x0) / np.where(rise != 0.0, rise, 1.0)
    hits = crosses & (x < x_at)
    return np.asarray(np.count_nonzero(hits, axis=1) % 2 == 1)


def polygon_distance(points: Array, vertices: Array) -> tuple[Array, Array]:
    """Signed distance from ``points`` (N, 2) to a polygon and the closest boundary points.

    Returns ``(d, c)``: ``d`` (N,) is negative inside, ``c`` (N, 2) the closest boundary points.
    """
    ends = next_vertices(vertices)
    c = closest_on_segments(points, vertices, ends)
    dist = norms(points[:, None, :] - c)
    k = np.argmin(dist, axis=1)
    rows = np.arange(points.shape[0])
    d = dist[rows, k]
    inside = _inside(points, vertices, ends)
    return np.where(inside, -d, d), c[rows, k]


def polygon_area(vertices: Array) -> float:
    """Signed area (shoelace formula), positive for counter-clockwise vertices."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def min_norm_on_segment(r0: Array, r1: Array) -> Array:
    """``min_{tau in [0,1]} |r0 + tau (r1 - r0)|`` over the last axis, vectorised.

    The distance between two points that move linearly over one sampling interval is this
    function of their relative positions at the interval's ends.
    """
    dr = r1 - r0
    dr2 = np.sum(dr * dr, axis=-1)
    tau = -np.sum(r0 * dr, axis=-1) / np.where(dr2 > 0, dr2, 1.0)
    tau = np.clip(tau, 0.0, 1.0)
    return np.asarray(np.linalg.norm(r0 + tau[..., None] * dr, axis=-1))


def segment_segment_distance(p0: Array, p1: Array, q0: Array, q1: Array) -> Array:
    """Distance between segments ``p0 p1`` (N, 2) and ``q0 q1`` (K, 2) -> (N, K).

    Zero where they intersect; otherwise the smallest endpoint-to-segment distance.
    """

    def cross(u: Array, v: Array) -> Array:
        return np.asarray(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])

    P0, P1 = p0[:, None, :], p1[:, None, :]
    Q0, Q1 = q0[None], q1[None]
    d1 = cross(Q1 - Q0, P0 - Q0)
    d2 = cross(Q1 - Q0, P1 - Q0)
    d3 = cross(P1 - P0, Q0 - P0)
    d4 = cross(P1 - P0, Q1 - P0)
    intersect = (d1 * d2 < 0) & (d3 * d4 < 0)
    candidates = [
        np.linalg.norm(p0[:, None] - closest_on_segments(p0, q0, q1), axis=-1),
        np.linalg.norm(p1[:, None] - closest_on_segments(p1, q0, q1), axis=-1),
        np.linalg.norm(q0[:, None] - closest_on_segments(q0, p0, p1), axis=-1).T,
        np.linalg.norm(q1[:, None] - closest_on_segments(q1, p0, p1), axis=-1).T,
    ]
    d = np.minimum.reduce(candidates)
    return np.where(intersect, 0.0, d)


def polyline_length(path: Array) -> float:
    """Length of a polyline (P, D)."""
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def point_along(path: Array, s: float) -> Array:
    """The point at arc length ``s`` along a polyline (P, 2), clamped to its ends."""
    seg = norms(np.diff(path, axis=0))
    if path.shape[0] == 1 or s <= 0.0:
        return np.array(path[0], dtype=float)
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    if s >= cum[-1]:
        return np.array(path[-1], dtype=float)
    k = int(np.searchsorted(cum, s, side="right") - 1)
    t = (s - cum[k]) / seg[k] if seg[k] > 0 else 0.0
    return np.asarray(path[k] + t * (path[k + 1] - path[k]))


def first_point_beyond(path: Array, centre: Array, radius: float) -> Array:
    """The first point of a polyline (P, 2) at distance ``radius`` from ``centre`` (pure pursuit).

    Walks the segments in order and returns where the path first leaves the circle; the last
    vertex if it never does.
    """
    for a, b in itertools.pairwise(path):
        if np.linalg.norm(b - centre) < radius:
            continue
        # Solve |a + t (b - a) - centre| = radius for the largest t in [0, 1].
        d, f = b - a, a - centre
        qa, qb, qc = float(d @ d), 2.0 * float(f @ d), float(f @ f) - radius**2
        if qa <= EPS_LENGTH_M**2:
            return np.asarray(b, dtype=float)
        disc = max(qb * qb - 4.0 * qa * qc, 0.0)
        t = float(np.clip((-qb + np.sqrt(disc)) / (2.0 * qa), 0.0, 1.0))
        return np.asarray(a + t * d)
    return np.asarray(path[-1], dtype=float)


def points_at_arc_lengths(path: Array, s: Array) -> Array:
    """Points of a polyline (P, D) at arc lengths ``s`` from its start, clipped to its ends."""
    seg = norms(np.diff(path, axis=0))
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    if cum[-1] <= EPS_LENGTH_M:
        return np.repeat(path[:1], np.size(s), axis=0).astype(float)
    keep = np.concatenate(([True], seg > EPS_LENGTH_M))
    cum, pts = cum[keep], path[keep]
    return np.stack([np.interp(s, cum, pts[:, k]) for k in range(pts.shape[1])], axis=1)


def resample(path: Array, n: int) -> Array:
    """``n`` points evenly spaced by arc length along a polyline (P, D), ends included."""
    return points_at_arc_lengths(path, np.linspace(0.0, polyline_length(path), n))


def resample_through(path: Array, keep: Mask, n: int) -> tuple[Array, Mask]:
    """``n`` points along a polyline (P, D), ends included, among them the interior vertices
    flagged in ``keep`` (P,), and which of the points those are.

    Between two kept points (or an end) the polyline is resampled evenly; the ``n - 2 - V``
    free points go to the pieces in proportion to their lengths (largest remainders, the
    earlier piece first on a tie). Of more than ``n - 2`` flagged vertices the first are kept.
    With none flagged this is :func:`resample`.
    """
    flagged = (np.flatnonzero(keep[1:-1]) + 1)[: max(n - 2, 0)]
    if flagged.size == 0:
        return resample(path, n), np.zeros(n, bool)
    cuts = [0, *flagged.tolist(), path.shape[0] - 1]
    pieces = [path[a : b + 1] for a, b in itertools.pairwise(cuts)]
    lengths = np.array([polyline_length(piece) for piece in pieces])
    free = n - 2 - flagged.size
    total = float(lengths.sum())
    share = free * (lengths / total if total > 0.0 else np.full(len(pieces), 1.0 / len(pieces)))
    counts = np.floor(share).astype(int)
    order = np.argsort(-(share - counts), kind="stable")
    counts[order[: free - int(counts.sum())]] += 1
    points, kept = [path[:1].astype(float)], [False]
    for piece, count in zip(pieces, counts, strict=True):
        points.append(resample(piece, int(count) + 2)[1:])
        kept += [False] * int(count) + [True]
    kept[-1] = False  # the polyline's end
    return np.concatenate(points), np.array(kept)


def wrap_angle(a: Array | float) -> Array:
    """Wrap angles to ``[-pi, pi)``."""
    return np.asarray((np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi)
