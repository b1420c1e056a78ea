r"""The chord QP's vectors and constraint values at one linearisation, compiled
(:meth:`ChordQp.qp_of`).

With ``x = [delta, s]`` (the steps of the M way poses, one slack per pair with rows):

* ``q = [-ef, 0]``;
* ``A``'s entries, in the order of :meth:`ChordQp._pattern_entries` before its CSC permutation:
  a one per variable (the box rows), then per pair ``n_x, n_y, 1`` (the soft row
  ``n^T delta_j + s >= d_r - d``), then with a hard clearance per pair its gradient's
  ``n_x, n_y``;
* bounds: ``-rho <= delta <= rho`` (zero for a way pose that does not move), ``s >= 0``, the soft
  row's ``d_r - d`` for a pair in range (``-inf``, a free row, for one that has left it), and the
  hard row's ``d_safe - d`` likewise; every upper bound of a row is ``+inf``.

Only copies, negations and one subtraction, in numpy's order: the same values bit for bit as
the vectorised assembly (tested); it replaces a dozen numpy calls per QP.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from qpcoord.geometry import Array, Index, Mask


@njit(cache=True)
def qp_vectors(
    ef: Array, gap: Array, normals: Array, hard_normals: Array, clearances: Array,
    pairs: Index, moving: Mask, trust_region_m: float, d_safe_m: float, hard: bool,
    A_perm: Index,
) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """``q``, ``A``'s values in CSC order (``A_perm``), and the lower and upper bounds."""
    M, ns = ef.shape[0], pairs.shape[0]
    n = 2 * M + ns
    rows = n + (2 if hard else 1) * ns
    q = np.zeros(n)
    lower, upper = np.empty(rows), np.full(rows, np.inf)
    for j in range(M):
        box = trust_region_m if moving[j] else 0.0
        for a in range(2):
            q[2 * j + a] = -ef[j, a]
            lower[2 * j + a], upper[2 * j + a] = -box, box
    values = np.ones(n + 3 * ns + (2 * ns if hard else 0))
    for p in range(ns):
        pair = pairs[p]
        lower[2 * M + p] = 0.0
        in_range = gap[pair] > 0
        lower[n + p] = gap[pair] if in_range else -np.inf
        values[n + 3 * p], values[n + 3 * p + 1] = normals[pair, 0], normals[pair, 1]
        if hard:
            lower[n + ns + p] = d_safe_m - clearances[pair] if in_range else -np.inf
            h = n + 3 * ns + 2 * p
            values[h], values[h + 1] = hard_normals[pair, 0], hard_normals[pair, 1]
    A_data = np.empty(values.shape[0])
    for i in range(values.shape[0]):
        A_data[i] = values[A_perm[i]]
    return q, A_data, lower, upper
