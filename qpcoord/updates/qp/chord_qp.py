r"""The chord update as one sparse QP per iteration: the QP reformulation of paper Eq. 2-3.

For the interior way poses of one robot (M of them, planar, ``J = I``) find steps ``delta_j``
and slacks ``s_jk`` (way pose j, obstacle k):

.. math::

    \min_{\delta, s}\ \tfrac12 \delta^T (H_e + D) \delta - ef^T \delta
                     + \tfrac12 k_r \lVert s \rVert^2

    \text{s.t.}\quad n_{jk}^T \delta_j + s_{jk} \ge d_r - d_{jk},\ s_{jk} \ge 0
                     \quad (\text{soft repulsion, pairs with } d_{jk} < d_r)

    \phantom{\text{s.t.}}\quad n_{jk}^T \delta_j \ge d_{safe} - d_{jk}
                     \quad (\text{optional hard clearance})

    \phantom{\text{s.t.}}\quad |\delta_j|_\infty \le \rho,\quad
                     \delta_j = 0 \text{ for frozen way poses}

``ef`` is Eq. 2 at the present chord; ``D`` the damping (:func:`damping_blocks`: ``mu`` across
the chord, the force method's ``1/alpha`` along it). Two choices of the elastic Hessian ``H_e``:

* ``pose``: ``H_e = k_c I``. Then ``½ k_c |delta|² - ef^T delta = ½ k_c |p + delta - t|² + const``
  with the frozen target ``t_j = p^{j-1} + w_j (p^{j+1} - p^{j-1})``: one small QP per way pose,
  block-diagonal -- the per-way-pose form of docs/qp.md.
* ``chord`` (default): ``H_e = -sym(d ef / d P) + S``, the symmetric part of the exact Jacobian
  of Eq. 2 (:func:`~qpcoord.chords.forces.elastic_jacobian`, block tridiagonal, the weights ``w_j``
  differentiated too), plus the smallest diagonal shift ``S`` that makes it diagonally dominant
  and so positive semidefinite (Gershgorin). The step is then a Newton step for the whole
  chord: long bends relax in a few iterations instead of the ``O(M^2)`` a local update needs.
  (The even-spacing Laplacian is no substitute: Eq. 2 has almost no tangential stiffness, and a
  Hessian that has some drives way poses along the chord.)

Facts both rest on (tested):

* The slack term is the paper's potential: at the optimum ``s = d_r - d - n^T delta`` for active
  pairs, so ``½ k_r s^2`` has gradient ``-k_r (d_r - d) n = -rf`` at ``delta = 0`` (Eq. 3).
* The linear term is exactly ``-ef``, so ``delta = 0`` solves the QP iff ``ef + rf = 0``: the QP
  and the force method have the same fixed points, whatever ``H_e`` and ``mu``.
* Without active inequalities ``delta = (H_e + mu I)^{-1} ef``; with ``mu = 1/alpha`` this is
  ``alpha ef - alpha^2 H_e ef + O(alpha^3)``: the force step to first order.

The equilibria of Eq. 2 + 3 are not isolated once M >= 2: Eq. 2 keeps any spacing along a
straight stretch, and repulsion's tangential component slides way poses to the edge of its range,
where they are free. Run to convergence, either method stops somewhere on that set, and where
depends on the path taken; a fast Newton step along the chord even makes way poses bunch. That
is why the damping along the chord is the force method's.

The sparsity pattern is fixed for a given (M, K): every pair has its rows, inactive ones with a
lower bound of ``-inf``, so a persistent solver can be updated instead of set up again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp

from qpcoord.chords.chord import Chord
from qpcoord.chords.forces import ChordParams, elastic_force, elastic_jacobian
from qpcoord.geometry import Array
from qpcoord.world.obstacles import ObstacleField

Coupling = Literal["chord", "pose"]


@dataclass(frozen=True)
class QpSettings:
    """Settings of the chord QP.

    Attributes:
        mu: damping ``mu`` of the step (force per m).
        trust_region_m: bound ``rho`` on every coordinate of a way pose's step.
        d_safe_m: hard clearance, or ``None`` for none.
        coupling: ``chord`` (banded elastic Hessian) or ``pose`` (block-diagonal).
        tangent_damping: damping along the chord; ``None`` means ``1/alpha`` (see
            :func:`damping_blocks`).
    """

    mu: float = 1e-3
    trust_region_m: float = 0.3
    d_safe_m: float | None = None
    coupling: Coupling = "chord"
    tangent_damping: float | None = None


@dataclass(frozen=True)
class ChordQpData:
    """One QP in OSQP form ``min ½ x^T P x + q^T x, l <= A x <= u``; ``x = [delta, s]``.

    ``A_data`` are the values of ``A``'s fixed pattern in CSC order; ``P`` and ``A`` themselves
    are shared by every QP of the same shape.
    """

    q: Array
    P_data: Array
    A_data: Array
    lower: Array
    upper: Array


class ChordQp:
    """Builds the QPs of one robot's chord; the matrices' pattern is built once per shape."""

    def __init__(
        self, way_poses: int, obstacles: int, params: ChordParams, settings: QpSettings
    ) -> None:
        M, K = way_poses, obstacles
        self.M, self.K = M, K
        self.params, self.settings = params, settings
        self.n_delta = 2 * M
        self.n_slack = M * K
        self.n = self.n_delta + self.n_slack
        self.P, self._p_perm = _fixed_pattern(*self._hessian_pattern(), (self.n, self.n))
        self.A, self._a_perm = _fixed_pattern(*self._pattern(), (self.n_rows, self.n))

    @property
    def n_rows(self) -> int:
        hard = self.n_slack if self.settings.d_safe_m is not None else 0
        return self.n + self.n_slack + hard

    def _hessian_pattern(self) -> tuple[Array, Array]:
        """Upper triangle of the block-tridiagonal ``H_e`` (2x2 blocks), then the slack diagonal."""
        M = self.M
        j = np.arange(M)
        diag_r = np.stack([2 * j, 2 * j, 2 * j + 1], axis=1).ravel()
        diag_c = np.stack([2 * j, 2 * j + 1, 2 * j + 1], axis=1).ravel()
        i = np.arange(M - 1)
        off_r = np.stack([2 * i, 2 * i, 2 * i + 1, 2 * i + 1], axis=1).ravel()
        off_c = np.stack([2 * i + 2, 2 * i + 3, 2 * i + 2, 2 * i + 3], axis=1).ravel()
        slack = self.n_delta + np.arange(self.n_slack)
        return np.concatenate([diag_r, off_r, slack]), np.concatenate([diag_c, off_c, slack])

    def hessian_values(self, points: Array) -> Array:
        """Values of ``P`` in the order of :meth:`_hessian_pattern` for the chord ``points``."""
        p, s, M = self.params, self.settings, self.M
        if s.coupling == "chord":
            J = elastic_jacobian(points, p.k_c)
            diag = -0.5 * (J[:, 1] + np.swapaxes(J[:, 1], 1, 2))
            off = -0.5 * (J[:-1, 2] + np.swapaxes(J[1:, 0], 1, 2))
        else:
            diag = np.broadcast_to(p.k_c * np.eye(2), (M, 2, 2)).copy()
            off = np.zeros((M - 1, 2, 2))
        # Gershgorin: a row's diagonal must cover the magnitudes of its off-diagonal entries.
        row_off = np.abs(diag[:, [0, 1], [1, 0]])
        row_off += np.concatenate([np.abs(off).sum(axis=2), np.zeros((1, 2))])
        row_off += np.concatenate([np.zeros((1, 2)), np.abs(off).sum(axis=1)])
        dominance = np.maximum(row_off - diag[:, [0, 1], [0, 1]], 0.0)
        diag[:, [0, 1], [0, 1]] += dominance
        mu_t = s.tangent_damping if s.tangent_damping is not None else 1.0 / p.alpha
        diag += damping_blocks(points, s.mu, mu_t)
        values = [
            np.stack([diag[:, 0, 0], diag[:, 0, 1], diag[:, 1, 1]], axis=1).ravel(),
            off.reshape(-1),
            np.full(self.n_slack, p.k_r),
        ]
        return np.concatenate(values)

    def _pattern(self) -> tuple[Array, Array]:
        """Rows and columns of A's entries, in the order ``A_data`` values are produced."""
        M, K, nd = self.M, self.K, self.n_delta
        box_r = np.arange(self.n)
        j = np.arange(M * K) // K if K else np.zeros(0, int)
        pair = np.arange(M * K)
        soft_r = self.n + np.repeat(pair, 3)
        soft_c = np.stack([2 * j, 2 * j + 1, nd + pair], axis=1).ravel()
        rows, cols = [box_r, soft_r], [box_r, soft_c]
        if self.settings.d_safe_m is not None:
            rows.append(self.n + self.n_slack + np.repeat(pair, 2))
            cols.append(np.stack([2 * j, 2 * j + 1], axis=1).ravel())
        return np.concatenate(rows), np.concatenate(cols)

    def build(self, chord: Chord, field: ObstacleField) -> ChordQpData:
        """The QP of one iteration at the present chord."""
        p, s = self.params, self.settings
        M, K = self.M, self.K
        interior = chord.poses[1:-1]
        ef = elastic_force(chord.poses, p.k_c)
        if K:
            d, n = field.clearance(interior, p.radius_m)
        else:
            d, n = np.zeros((M, 0)), np.zeros((M, 0, 2))
        ranges = field.ranges(p.d_r_m)[None, :] if K else np.zeros((1, 0))
        active = d < ranges
        moving = chord.movable()[1:-1]

        q = np.concatenate([-ef.ravel(), np.zeros(self.n_slack)])
        values = [np.ones(self.n), np.concatenate([n, np.ones((M, K, 1))], axis=2).ravel()]
        box = np.repeat(np.where(moving, s.trust_region_m, 0.0), 2)
        lower = [-box, np.zeros(self.n_slack), np.where(active, ranges - d, -np.inf).ravel()]
        upper = [box, np.full(self.n_slack, np.inf), np.full(self.n_slack, np.inf)]
        if s.d_safe_m is not None:
            values.append(n.ravel())
            lower.append(np.where(active, s.d_safe_m - d, -np.inf).ravel())
            upper.append(np.full(self.n_slack, np.inf))
        return ChordQpData(
            q=q,
            P_data=self.hessian_values(chord.poses)[self._p_perm],
            A_data=np.concatenate(values)[self._a_perm],
            lower=np.concatenate(lower),
            upper=np.concatenate(upper),
        )

    def matrices(self, data: ChordQpData) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """``P`` (upper triangle) and ``A`` of one QP."""
        P, A = self.P.copy(), self.A.copy()
        P.data, A.data = data.P_data, data.A_data
        return P, A

    def step(self, x: Array) -> Array:
        """The way-pose steps (M, 2) in a solution vector."""
        return np.asarray(x[: self.n_delta].reshape(self.M, 2))


def damping_blocks(points: Array, mu: float, mu_tangent: float) -> Array:
    """``D_j = mu I + max(mu_t - mu, 0) tau_j tau_j^T`` per interior way pose: (N-2, 2, 2).

    ``tau_j`` is the chord's unit tangent ``(p^{j+1} - p^{j-1}) / |...|``. Eq. 2 has (almost) no
    stiffness along the chord -- any collinear spacing is at rest -- so a Newton step there would
    slide way poses far along the chord to cancel tiny tangential residuals, and they bunch up.
    Along the chord the QP is therefore damped like the force method (``mu_t = 1/alpha``), across
    it like a Newton step (``mu``). With ``mu = 1/alpha`` this is ``mu I``.
    """
    tangent = points[2:] - points[:-2]
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    tau = np.where(norm > 1e-12, tangent / np.maximum(norm, 1e-12), 0.0)
    extra = max(mu_tangent - mu, 0.0)
    return np.asarray(mu * np.eye(2) + extra * tau[:, :, None] * tau[:, None, :])


def _fixed_pattern(rows: Array, cols: Array, shape: tuple[int, int]) -> tuple[sp.csc_matrix, Array]:
    """A CSC matrix of the given entries and the permutation from entry order to CSC order."""
    order = sp.csc_matrix((np.arange(1, rows.size + 1, dtype=float), (rows, cols)), shape=shape)
    return order, order.data.astype(np.int64) - 1
