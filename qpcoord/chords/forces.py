"""The paper's force-based chord update (Sect. 2.2): elastic force Eq. 2, repulsion Eq. 3, Jᵀf.

For control point i of way pose j, with ``p^j = p_i(q^j)``:

.. math::

    ef^j = k_c \\left( w_j (p^{j+1} - p^{j-1}) - (p^j - p^{j-1}) \\right),
    \\qquad w_j = \\frac{d_{j-1,j}}{d_{j-1,j} + d_{j,j+1}}            \\quad (2)

    rf^j = k_r (d_r - d) \\, n \\quad \\text{if } d < d_r,\\ 0 \\text{ otherwise}   \\quad (3)

    \\Delta q^j = \\alpha \\sum_i J_i(q^j)^T (ef_i^j + rf_i^j)

``w_j`` is the fraction of the path from ``p^{j-1}`` to ``p^{j+1}`` (via ``p^j``) covered by its
first leg, so ``ef = 0`` for *any* collinear, ordered chord: Eq. 2 straightens a chord but keeps
its spacing. For a disc base the control point is the base centre and ``J = I``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.chords.chord import Chord
from qpcoord.geometry import Array, norms
from qpcoord.world.obstacles import ObstacleField


@dataclass(frozen=True)
class ChordParams:
    """Coefficients of one robot's chord update.

    Attributes:
        k_c: elastic coefficient of the base control point (Eq. 2).
        k_r: repulsive coefficient (Eq. 3), force per metre inside the range.
        d_r_m: range of the repulsive potential.
        alpha: step gain of the force update, metres per unit force.
        radius_m: the control point's radius (the robot's footprint).
    """

    k_c: float
    k_r: float
    d_r_m: float
    alpha: float
    radius_m: float


def elastic_force(points: Array, k_c: float | Array) -> Array:
    """Eq. 2 on the interior way poses of ``points`` (N, D) -> (N-2, D)."""
    prev, here, nxt = points[:-2], points[1:-1], points[2:]
    d_prev = norms(here - prev, keepdims=True)
    d_next = norms(nxt - here, keepdims=True)
    total = d_prev + d_next
    w = np.where(total > 0.0, d_prev / np.where(total > 0.0, total, 1.0), 0.5)
    return np.asarray(k_c * (w * (nxt - prev) - (here - prev)))


def _weight_derivatives(points: Array) -> tuple[Array, Array, tuple[Array, Array, Array]]:
    """What :func:`elastic_jacobian` is made of: ``w`` (N-2, 1), ``c = p^{j+1} - p^{j-1}``
    (N-2, D), and ``d w / d p^{j-1}, d p^j, d p^{j+1}`` (N-2, D) each."""
    prev, here, nxt = points[:-2], points[1:-1], points[2:]
    va, vb = here - prev, nxt - here
    a = norms(va, keepdims=True)
    b = norms(vb, keepdims=True)
    total = np.maximum(a + b, 1e-12)
    ua = va / np.maximum(a, 1e-12)
    ub = vb / np.maximum(b, 1e-12)
    dw_prev = -(b / total**2) * ua
    dw_here = (b * ua + a * ub) / total**2
    dw_next = -(a / total**2) * ub
    return a / total, nxt - prev, (dw_prev, dw_here, dw_next)


def elastic_jacobian(points: Array, k_c: float) -> Array:
    r"""Exact Jacobian of Eq. 2, ``d ef^j / d p^{j-1}, d p^j, d p^{j+1}``: (N-2, 3, D, D).

    With ``a = |p^j - p^{j-1}|``, ``b = |p^{j+1} - p^j|``, unit vectors ``u_a, u_b`` along those
    legs, ``c = p^{j+1} - p^{j-1}`` and ``w = a / (a + b)``:

    .. math::

        \frac{\partial w}{\partial p^{j-1}} = -\frac{b\,u_a}{(a+b)^2},\quad
        \frac{\partial w}{\partial p^{j}} = \frac{b\,u_a + a\,u_b}{(a+b)^2},\quad
        \frac{\partial w}{\partial p^{j+1}} = -\frac{a\,u_b}{(a+b)^2}

        \frac{\partial ef}{\partial p^{j-1}} = k_c\left((1 - w) I + c\,\partial_{j-1} w^T\right),\
        \frac{\partial ef}{\partial p^{j}} = k_c\left(-I + c\,\partial_j w^T\right),\
        \frac{\partial ef}{\partial p^{j+1}} = k_c\left(w I + c\,\partial_{j+1} w^T\right)
    """
    w, c, (dw_prev, dw_here, dw_next) = _weight_derivatives(points)
    w, c = w[..., None], c[..., :, None]
    eye = np.eye(points.shape[1])
    blocks = np.stack(
        [
            (1.0 - w) * eye + c * dw_prev[..., None, :],
            -eye + c * dw_here[..., None, :],
            w * eye + c * dw_next[..., None, :],
        ],
        axis=1,
    )
    return np.asarray(k_c * blocks)


def repulsive_force(clearance: Array, normals: Array, k_r: float, d_r_m: float | Array) -> Array:
    """Eq. 3 summed over obstacles: ``clearance`` (N, K), ``normals`` (N, K, D) -> (N, D).

    ``d_r_m`` is one range, or one per obstacle (K,).
    """
    magnitude = k_r * np.maximum(d_r_m - clearance, 0.0)
    return np.asarray(np.einsum("nk,nkd->nd", magnitude, normals))


def net_force(chord: Chord, field: ObstacleField, params: ChordParams) -> Array:
    """``ef + rf`` on the interior way poses (M, 2); zero rows for way poses that do not move."""
    interior = chord.poses[1:-1]
    force = elastic_force(chord.poses, params.k_c)
    if field.count:
        d, n = field.clearance(interior, params.radius_m, repulsion=True)
        force = force + repulsive_force(d, n, params.k_r, field.ranges(params.d_r_m))
    return np.where(chord.movable()[1:-1, None], force, 0.0)


def force_residual(chord: Chord, field: ObstacleField, params: ChordParams) -> float:
    """The force-balance residual ``max_j |ef^j + rf^j|`` over the moving way poses."""
    force = net_force(chord, field, params)
    return float(np.max(np.linalg.norm(force, axis=1))) if force.size else 0.0
