r"""Eq. 2 and the net force at the present chord, compiled: what a chord QP's linearisation needs
to build the QP and to tell whether the chord is at rest (:meth:`ChordQp.linearise`).

For interior way pose ``j`` (paper Eq. 2 and Eq. 3):

.. math::

    ef^j = k_c \left( w_j (p^{j+1} - p^{j-1}) - (p^j - p^{j-1}) \right),\quad
    w_j = \frac{d_{j-1,j}}{d_{j-1,j} + d_{j,j+1}}\ (\tfrac12 \text{ if both are zero})

    ef^j + rf^j = ef^j + k_r \sum_k \max(g_{jk}, 0)\, n_{jk},\quad g_{jk} = d_{r,k} - d_{jk}

The chord is at rest when ``max |ef + rf|`` over the way poses that move is at most
:data:`~qpcoord.updates.qp.chord_qp.AT_REST`. The loop performs numpy's operations on the same
operands in the same order (the sum over obstacles running, as ``einsum`` runs it here; no fused
multiply-add), so its values are those of :func:`~qpcoord.chords.forces.elastic_force` and the
vectorised sum bit for bit (tested).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from qpcoord.geometry import Array, Mask, positive_part


@njit(cache=True)
def elastic_and_net_force(
    points: Array, k_c: float, gap: Array, normals: Array, k_r: float, moving: Mask,
    repulsion: bool,
) -> tuple[Array, float]:  # fmt: skip
    """``ef`` (M, 2) on the interior way poses of ``points`` (M+2, 2), and the largest magnitude
    of a coordinate of ``ef + rf`` over the ``moving`` way poses (0 if none moves); ``gap``
    (M, K) and ``normals`` (M, K, 2) give ``rf`` where ``repulsion`` (else ``rf = 0``)."""
    M, K = points.shape[0] - 2, gap.shape[1]
    ef = np.empty((M, 2))
    largest = 0.0
    for j in range(M):
        ax, ay = points[j + 1, 0] - points[j, 0], points[j + 1, 1] - points[j, 1]
        bx, by = points[j + 2, 0] - points[j + 1, 0], points[j + 2, 1] - points[j + 1, 1]
        d_prev = np.sqrt(ax * ax + ay * ay)
        d_next = np.sqrt(bx * bx + by * by)
        total = d_prev + d_next
        w = d_prev / total if total > 0.0 else 0.5
        cx, cy = points[j + 2, 0] - points[j, 0], points[j + 2, 1] - points[j, 1]
        e0, e1 = k_c * (w * cx - ax), k_c * (w * cy - ay)
        ef[j, 0], ef[j, 1] = e0, e1
        if repulsion:
            s0, s1 = 0.0, 0.0
            for k in range(K):
                g = positive_part(gap[j, k])
                s0 += g * normals[j, k, 0]
                s1 += g * normals[j, k, 1]
            e0, e1 = e0 + k_r * s0, e1 + k_r * s1
        if moving[j]:
            largest = max(largest, abs(e0), abs(e1))
    return ef, largest
