r"""Where other robots will be when I reach each of my way poses, compiled: the matching of
``repulsion: predicted`` (:func:`qpcoord.agents.fields.all_predicted_centres`).

Every chord is taken as travelled at top speed from the way pose before the one it pursues. My
way pose at arc length ``s`` (from mine) is reached at ``s / v``; robot ``k``, of top speed
``v_k``, is then at arc length ``s v_k / v`` along its chord, on its leg from way pose ``lo`` to
``hi = lo + 1``, where ``s_lo <= s v_k / v < s_hi``:

.. math::

    c_k(s) = p_k^{lo} + \frac{s v_k / v - s_{lo}}{s_{hi} - s_{lo}} (p_k^{hi} - p_k^{lo})

and at its last way pose (its goal) beyond the chord's end, where its leg is zero.

The loops perform numpy's operations on the same operands in the same order (arc lengths as
running sums, no fused multiply-add), so the points are those of the vectorised formulas bit for
bit (tested against them); every update matches a few dozen chords of about 20 way poses, where
numpy's per-call cost was several times the arithmetic.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from qpcoord.geometry import Array, Index, positive_part


@njit(cache=True)
def arc_lengths_ahead(chord: Array, pursued: int) -> Array:
    """Arc length along ``chord`` (P, 2) from the way pose before the one it pursues, at every
    way pose; zero there and before (``max(s - s_{pursued-1}, 0)``)."""
    P = chord.shape[0]
    s = np.empty(P)
    s[0] = 0.0
    for i in range(P - 1):
        dx = chord[i + 1, 0] - chord[i, 0]
        dy = chord[i + 1, 1] - chord[i, 1]
        s[i + 1] = s[i] + np.sqrt(dx * dx + dy * dy)
    start = s[pursued - 1] if pursued >= 1 else s[P - 1]  # numpy's index -1 when pursued is 0
    out = np.empty(P)
    for i in range(P):
        out[i] = positive_part(s[i] - start)
    return out


@njit(cache=True)
def points_ahead(chords: Array, starts: Index, pursued: Index, s_m: Array) -> tuple[Array, Array]:
    """The point of chord ``k`` -- way poses ``starts[k]`` to ``starts[k+1]`` of ``chords``
    (sum P_k, 2) -- at arc length ``s_m[i, k]`` (M, K) from the way pose before the one it
    pursues, its last way pose (its goal) beyond its end: (M, K, 2); and its leg there, zero
    beyond its end: (M, K, 2)."""
    K, M = starts.shape[0] - 1, s_m.shape[0]
    points, legs = np.empty((M, K, 2)), np.empty((M, K, 2))
    for k in range(K):
        chord = chords[starts[k] : starts[k + 1]]
        P = chord.shape[0]
        along = arc_lengths_ahead(chord, pursued[k])
        for i in range(M):
            s = s_m[i, k]
            hi = 0
            for p in range(P):  # along is nondecreasing: the way poses at or before s
                if along[p] <= s:
                    hi += 1
            if hi == P:
                points[i, k, 0], points[i, k, 1] = chord[P - 1, 0], chord[P - 1, 1]
                legs[i, k, 0], legs[i, k, 1] = 0.0, 0.0
                continue
            lo = hi - 1
            t = (s - along[lo]) / (along[hi] - along[lo])
            for a in range(2):
                leg = chord[hi, a] - chord[lo, a]
                points[i, k, a] = chord[lo, a] + t * leg
                legs[i, k, a] = leg
    return points, legs


@njit(cache=True)
def matched_centres(
    mine: Array, my_pursued: int, radius_m: float, chords: Array, starts: Index,
    pursued: Index, speed_ratios: Array, radii_m: Array,
) -> tuple[Array, Array, Array]:  # fmt: skip
    """Where each robot of ``chords`` (:func:`points_ahead`) is when I reach each interior way
    pose of ``mine`` (M+2, 2), and its leg there: (M, K, 2) each; ``speed_ratios`` (K,) is
    ``v_k / v``. And each robot's smallest clearance ``|c_k - p| - r - R_k`` from the way pose
    it is matched to (K,)."""
    s = arc_lengths_ahead(mine, my_pursued)
    M, K = mine.shape[0] - 2, starts.shape[0] - 1
    s_m = np.empty((M, K))
    for i in range(M):
        for k in range(K):
            s_m[i, k] = s[i + 1] * speed_ratios[k]
    centres, legs = points_ahead(chords, starts, pursued, s_m)
    closest = np.full(K, np.inf)
    for i in range(M):
        for k in range(K):
            dx = centres[i, k, 0] - mine[i + 1, 0]
            dy = centres[i, k, 1] - mine[i + 1, 1]
            d = np.sqrt(dx * dx + dy * dy) - radius_m - radii_m[k]
            if d < closest[k]:
                closest[k] = d
    return centres, legs, closest
