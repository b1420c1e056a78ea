r"""The chord QP's Hessian ``P = H_e + D`` (upper triangle, slack diagonal), one compiled loop.

``H_e = -sym(d ef / d P) + S`` (:mod:`qpcoord.updates.qp.chord_qp`): for interior way pose ``j``
with ``a = |p^j - p^{j-1}|``, ``b = |p^{j+1} - p^j|``, unit legs ``u_a, u_b``,
``c = p^{j+1} - p^{j-1}`` and ``w = a / (a + b)`` (Eq. 2's weight), the exact Jacobian of Eq. 2
has the blocks (:func:`qpcoord.chords.forces.elastic_jacobian`)

.. math::

    J^j_{j-1} = k_c\left((1 - w) I + c\,\partial_{j-1} w^T\right),\quad
    J^j_j = k_c\left(-I + c\,\partial_j w^T\right),\quad
    J^j_{j+1} = k_c\left(w I + c\,\partial_{j+1} w^T\right)

    \partial_{j-1} w = -\frac{b\,u_a}{(a+b)^2},\quad
    \partial_j w = \frac{b\,u_a + a\,u_b}{(a+b)^2},\quad
    \partial_{j+1} w = -\frac{a\,u_b}{(a+b)^2}

The diagonal blocks of ``H_e`` are ``-sym(J^j_j)``, the upper off-diagonal ones
``o^j = -(J^j_{j+1} + (J^{j+1}_j)^T) / 2``; each diagonal entry is raised to the sum of its row's
off-diagonal magnitudes where it falls short (Gershgorin: positive semidefinite). The damping is
``D_j = mu I + max(mu_t - mu, 0) tau_j tau_j^T``, ``tau_j = c / |c|`` the chord's unit tangent.
Eq. 2 has (almost) no stiffness along the chord -- any collinear spacing is at rest -- so a
Newton step there would slide way poses far along the chord to cancel tiny tangential residuals,
and they bunch up. Along the chord the QP is therefore damped like the force method
(``mu_t = 1/alpha``), across it like a Newton step (``mu``). With ``mu = 1/alpha`` this is
``mu I``. With ``coupling: pose`` ``H_e = k_c I`` (no off-diagonal blocks).

Values come in the order of :meth:`ChordQp._hessian_pattern`: per way pose ``00, 01, 11`` of its
diagonal block, then per pair of neighbours ``00, 01, 10, 11`` of ``o^j``, then ``k_r`` per
slack. The loop performs numpy's operations on the same operands in the same order (no fused
multiply-add, no reassociation), so its values are those of the vectorised formulas bit for bit
(tested against them); at a chord's size (M = 20) numpy's per-call cost was 70 times the
arithmetic, a seventh of a 64-robot sampling time.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from qpcoord.geometry import EPS_LENGTH_M, Array, positive_part


@njit(cache=True)
def _elastic_jacobian_blocks(points: Array, k_c: float) -> tuple[Array, Array, Array, Array]:
    """The entries ``00, 01, 10, 11`` of ``J^j_{j-1}, J^j_j, J^j_{j+1}`` (M, 4) each, and
    ``tau`` (M, 2)."""
    n_points = points.shape[0]
    M = n_points - 2
    length = np.empty(n_points - 1)
    along = np.empty((n_points - 1, 2))
    for i in range(n_points - 1):
        vx = points[i + 1, 0] - points[i, 0]
        vy = points[i + 1, 1] - points[i, 1]
        leg = np.sqrt(vx * vx + vy * vy)
        length[i] = leg
        safe = EPS_LENGTH_M if leg < EPS_LENGTH_M else leg  # np.maximum: NaN stays NaN
        along[i, 0], along[i, 1] = vx / safe, vy / safe
    before, here, after = np.empty((M, 4)), np.empty((M, 4)), np.empty((M, 4))
    tau = np.empty((M, 2))
    for j in range(M):
        a, b = length[j], length[j + 1]
        ua0, ua1, ub0, ub1 = along[j, 0], along[j, 1], along[j + 1, 0], along[j + 1, 1]
        total = a + b
        if total < EPS_LENGTH_M:
            total = EPS_LENGTH_M
        total2 = total * total
        f_prev, f_next = -(b / total2), -(a / total2)
        dp0, dp1 = f_prev * ua0, f_prev * ua1
        dh0, dh1 = (b * ua0 + a * ub0) / total2, (b * ua1 + a * ub1) / total2
        dn0, dn1 = f_next * ub0, f_next * ub1
        w = a / total
        c0, c1 = points[j + 2, 0] - points[j, 0], points[j + 2, 1] - points[j, 1]
        # ``x I + c dw^T`` with I's entry first, its off-diagonal a signed zero (``x * 0.0``).
        one_minus_w = 1.0 - w
        z_prev, z_next = one_minus_w * 0.0, w * 0.0
        before[j, 0] = k_c * (one_minus_w + c0 * dp0)
        before[j, 1] = k_c * (z_prev + c0 * dp1)
        before[j, 2] = k_c * (z_prev + c1 * dp0)
        before[j, 3] = k_c * (one_minus_w + c1 * dp1)
        here[j, 0] = k_c * (-1.0 + c0 * dh0)
        here[j, 1] = k_c * (-0.0 + c0 * dh1)
        here[j, 2] = k_c * (-0.0 + c1 * dh0)
        here[j, 3] = k_c * (-1.0 + c1 * dh1)
        after[j, 0] = k_c * (w + c0 * dn0)
        after[j, 1] = k_c * (z_next + c0 * dn1)
        after[j, 2] = k_c * (z_next + c1 * dn0)
        after[j, 3] = k_c * (w + c1 * dn1)
        norm = np.sqrt(c0 * c0 + c1 * c1)
        if norm > EPS_LENGTH_M:
            tau[j, 0], tau[j, 1] = c0 / norm, c1 / norm
        else:
            tau[j, 0], tau[j, 1] = 0.0, 0.0
    return before, here, after, tau


@njit(cache=True)
def chord_hessian_values(
    points: Array, k_c: float, mu: float, mu_extra: float, k_r: float, n_slack: int,
    exact: bool,
) -> Array:  # fmt: skip
    """``P``'s values for the chord ``points`` (M+2, 2): see the module docstring.

    ``mu_extra = max(mu_t - mu, 0)``, the damping's share along the chord; ``exact``: ``H_e``
    from Eq. 2's Jacobian (``coupling: chord``), else ``k_c I`` (``pose``).
    """
    M = points.shape[0] - 2
    before, here, after, tau = _elastic_jacobian_blocks(points, k_c)
    out = np.empty(3 * M + 4 * (M - 1) + n_slack)
    first_off = 3 * M
    # o^j's entry rs pairs J^j_{j+1}'s rs with J^{j+1}_j's sr.
    transposed = (0, 2, 1, 3)
    for j in range(M - 1):
        for e in range(4):
            out[first_off + 4 * j + e] = (
                -0.5 * (after[j, e] + before[j + 1, transposed[e]]) if exact else 0.0
            )
    for j in range(M):
        if exact:
            d00, d11 = -here[j, 0], -here[j, 3]
            d01 = -0.5 * (here[j, 1] + here[j, 2])
        else:
            d00, d11, d01 = k_c, k_c, 0.0
        row0, row1 = abs(d01), abs(d01)
        if j < M - 1:  # the block to the next way pose: a row of o^j
            o = first_off + 4 * j
            row0 += abs(out[o]) + abs(out[o + 1])
            row1 += abs(out[o + 2]) + abs(out[o + 3])
        if j > 0:  # the block to the previous one: a column of o^{j-1}
            o = first_off + 4 * (j - 1)
            row0 += abs(out[o]) + abs(out[o + 2])
            row1 += abs(out[o + 1]) + abs(out[o + 3])
        d00 = d00 + positive_part(row0 - d00)
        d11 = d11 + positive_part(row1 - d11)
        extra0, extra1 = mu_extra * tau[j, 0], mu_extra * tau[j, 1]
        out[3 * j] = d00 + (mu + extra0 * tau[j, 0])
        out[3 * j + 1] = d01 + (0.0 + extra0 * tau[j, 1])
        out[3 * j + 2] = d11 + (mu + extra1 * tau[j, 1])
    for i in range(n_slack):
        out[first_off + 4 * (M - 1) + i] = k_r
    return out
