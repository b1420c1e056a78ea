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

``ef`` is Eq. 2 at the present chord; ``D`` the damping (``mu`` across the chord, the force
method's ``1/alpha`` along it; :mod:`qpcoord.updates.qp.hessian` builds ``P``). Two choices of
the elastic Hessian ``H_e``:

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

Only pairs in range have a slack and rows (:class:`QpPattern`): out of range a row would read
``-inf <= ...`` and its slack would stay at zero, so the QP is the same without them. A pattern
is kept while no new pair comes into range (the rows of pairs that leave it read ``-inf <= ...``),
and a persistent solver is updated instead of set up again; when a new pattern is set up, the
duals of the pairs in both carry over.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from qpcoord.chords.chord import Chord
from qpcoord.chords.forces import ChordParams
from qpcoord.geometry import Array, Mask
from qpcoord.updates.qp.assembly import qp_vectors
from qpcoord.updates.qp.hessian import chord_hessian_values
from qpcoord.updates.qp.residual import elastic_and_net_force
from qpcoord.world.obstacles import ObstacleField

Coupling = Literal["chord", "pose"]

#: Net force per way pose (N) below which a chord is at rest. ``delta = 0`` solves the QP iff
#: ``ef + rf = 0``; below this force the exact step is under ``AT_REST / mu`` = 1e-9 m at the
#: default ``mu``, within OSQP's own tolerance, so no QP is solved. Straight chords in free
#: space sit at about 1e-16 N.
AT_REST = 1e-12


@dataclass(frozen=True)
class QpSettings:
    """Settings of the chord QP.

    Attributes:
        mu: damping ``mu`` of the step (force per m).
        trust_region_m: bound ``rho`` on every coordinate of a way pose's step.
        d_safe_m: hard clearance, or ``None`` for none.
        coupling: ``chord`` (banded elastic Hessian) or ``pose`` (block-diagonal).
        tangent_damping: damping along the chord; ``None`` means ``1/alpha`` (see
            :mod:`qpcoord.updates.qp.hessian`).
    """

    mu: float = 1e-3
    trust_region_m: float = 0.3
    d_safe_m: float | None = None
    coupling: Coupling = "chord"
    tangent_damping: float | None = None


@dataclass(frozen=True)
class Sparsity:
    """A fixed CSC pattern, and where values produced in another order go in it.

    Attributes:
        shape: the matrix's shape.
        indices, indptr: CSC row indices and column pointers (rows sorted within a column).
        perm: ``values[perm]`` puts values given in entry order into CSC order.
    """

    shape: tuple[int, int]
    indices: NDArray[np.int64]
    indptr: NDArray[np.int64]
    perm: NDArray[np.int64]

    @classmethod
    def of(
        cls, rows: NDArray[np.int64], cols: NDArray[np.int64], shape: tuple[int, int]
    ) -> Sparsity:
        """The pattern of distinct entries ``(rows[e], cols[e])``."""
        perm = np.lexsort((rows, cols))
        counts = np.bincount(cols, minlength=shape[1])
        indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        return cls(shape, rows[perm].astype(np.int64), indptr, perm.astype(np.int64))

    def matrix(self, data: Array) -> sp.csc_matrix:
        """The matrix with values ``data`` in CSC order."""
        return sp.csc_matrix((data, self.indices, self.indptr), shape=self.shape)


@dataclass(frozen=True)
class QpPattern:
    """The sparsity of one chord QP: the pairs that have rows, and ``P``'s and ``A``'s pattern.

    A pair (way pose ``j``, obstacle ``k``) has a slack and rows only while it is in range
    (``d_jk < d_r``). Out of range its row would be ``-inf <= ...`` and its slack would sit at
    zero, so leaving both out changes nothing but the size: in a crowd most pairs are out of
    range, and a QP of all ``M K`` pairs is mostly empty rows. A pattern is kept while no new
    pair comes into range; the rows of pairs that left it meanwhile read ``-inf <= ...``.

    Attributes:
        obstacles: ``K``, the obstacles the pairs index.
        pairs: flat pair indices ``j K + k`` of the pairs with rows, ascending.
        P: ``P``'s upper triangle.
        A: the constraint matrix.
    """

    obstacles: int
    pairs: NDArray[np.int64]
    P: Sparsity
    A: Sparsity

    @property
    def n_slack(self) -> int:
        return int(self.pairs.size)

    @property
    def n(self) -> int:
        """Variables: the steps and one slack per pair."""
        return self.A.shape[1]

    @property
    def n_rows(self) -> int:
        return self.A.shape[0]

    def holds(self, obstacles: int, active: NDArray[np.int64]) -> bool:
        """Whether QPs whose pairs in range are ``active`` fit this pattern."""
        if obstacles != self.obstacles or active.size > self.pairs.size:
            return False
        at = np.minimum(np.searchsorted(self.pairs, active), max(self.pairs.size - 1, 0))
        return bool(np.all(self.pairs[at] == active)) if active.size else True

    def carried_duals(self, y: Array, before: QpPattern) -> Array:
        """The duals ``y`` of a QP of pattern ``before``, moved to this pattern's rows.

        Rows of pairs in both keep their duals, the steps' box rows too; new pairs start at
        zero. Obstacles are matched by index, so across a change of ``K`` only the steps' rows
        carry.
        """
        nd = self.n - self.n_slack
        out = np.zeros(self.n_rows)
        out[:nd] = y[:nd]
        if before.obstacles != self.obstacles or not self.n_slack:
            return out
        _, mine, theirs = np.intersect1d(self.pairs, before.pairs, return_indices=True)
        for b in range((self.n_rows - nd) // self.n_slack):
            out[nd + b * self.n_slack + mine] = y[nd + b * before.n_slack + theirs]
        return out


@dataclass(frozen=True)
class ChordQpData:
    """One QP in OSQP form ``min ½ x^T P x + q^T x, l <= A x <= u``; ``x = [delta, s]``.

    ``P_data`` and ``A_data`` are the values of ``pattern``'s matrices in CSC order.
    ``at_rest``: the zero step solves it (see :meth:`ChordQp.linearise`).
    """

    pattern: QpPattern
    q: Array
    P_data: Array
    A_data: Array
    lower: Array
    upper: Array
    at_rest: bool = False


@dataclass(frozen=True)
class Linearisation:
    """What one iteration's QP is built from: the chord ``points`` (N, 2), Eq. 2's ``ef``
    (M, 2), every pair's clearance, the direction Eq. 3 pushes it along and its normal (the
    clearance's gradient, for the hard clearance; flat, pair ``j K + k``) and ``gap = d_r - d``,
    the moving way poses (a mask), the pattern, and whether the chord is at rest."""

    points: Array
    ef: Array
    clearances: Array
    normals: Array
    hard_normals: Array
    gap: Array
    moving: Mask
    pattern: QpPattern
    at_rest: bool


class ChordQp:
    """Builds the QPs of one robot's chord; a pattern is built once and kept while it holds."""

    def __init__(self, way_poses: int, params: ChordParams, settings: QpSettings) -> None:
        self.M = way_poses
        self.params, self.settings = params, settings
        self.n_delta = 2 * way_poses
        self._pattern: QpPattern | None = None
        self._hessians: dict[int, Sparsity] = {}

    def pattern(self, obstacles: int, active: NDArray[np.int64]) -> QpPattern:
        """The pattern of the last QP if QPs with pairs ``active`` in range fit it, else anew."""
        last = self._pattern
        if last is not None and last.holds(obstacles, active):
            return last
        ns = active.size
        n = self.n_delta + ns
        if ns not in self._hessians:
            self._hessians[ns] = Sparsity.of(*self._hessian_pattern(ns), (n, n))
        rows = n + (2 if self.settings.d_safe_m is not None else 1) * ns
        A = Sparsity.of(*self._pattern_entries(obstacles, active), (rows, n))
        self._pattern = QpPattern(obstacles, active, self._hessians[ns], A)
        return self._pattern

    def _hessian_pattern(self, n_slack: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Upper triangle of the block-tridiagonal ``H_e`` (2x2 blocks), then the slack diagonal."""
        M = self.M
        j = np.arange(M)
        diag_r = np.stack([2 * j, 2 * j, 2 * j + 1], axis=1).ravel()
        diag_c = np.stack([2 * j, 2 * j + 1, 2 * j + 1], axis=1).ravel()
        i = np.arange(M - 1)
        off_r = np.stack([2 * i, 2 * i, 2 * i + 1, 2 * i + 1], axis=1).ravel()
        off_c = np.stack([2 * i + 2, 2 * i + 3, 2 * i + 2, 2 * i + 3], axis=1).ravel()
        slack = self.n_delta + np.arange(n_slack)
        return np.concatenate([diag_r, off_r, slack]), np.concatenate([diag_c, off_c, slack])

    def hessian_values(self, points: Array, n_slack: int) -> Array:
        """Values of ``P`` in the order of :meth:`_hessian_pattern` for the chord ``points``
        (:mod:`qpcoord.updates.qp.hessian`: Eq. 2's Jacobian, the Gershgorin shift, the
        damping)."""
        p, s = self.params, self.settings
        mu_t = s.tangent_damping if s.tangent_damping is not None else 1.0 / p.alpha
        return chord_hessian_values(
            np.ascontiguousarray(points, dtype=np.float64), p.k_c, s.mu, max(mu_t - s.mu, 0.0),
            p.k_r, n_slack, s.coupling == "chord",
        )  # fmt: skip

    def _pattern_entries(
        self, obstacles: int, active: NDArray[np.int64]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Rows and columns of A's entries, in the order ``A_data`` values are produced."""
        nd, ns = self.n_delta, active.size
        n = nd + ns
        box_r = np.arange(n)
        j = active // obstacles if ns else np.zeros(0, int)
        pair = np.arange(ns)
        soft_r = n + np.repeat(pair, 3)
        soft_c = np.stack([2 * j, 2 * j + 1, nd + pair], axis=1).ravel()
        rows, cols = [box_r, soft_r], [box_r, soft_c]
        if self.settings.d_safe_m is not None:
            rows.append(n + ns + np.repeat(pair, 2))
            cols.append(np.stack([2 * j, 2 * j + 1], axis=1).ravel())
        return np.concatenate(rows), np.concatenate(cols)

    def linearise(self, chord: Chord, field: ObstacleField) -> Linearisation:
        """Eq. 2 and the clearances at the present chord, the pattern, and whether it is at rest.

        At rest: ``ef + rf`` on every moving way pose is below :data:`AT_REST` and the zero step
        keeps the hard clearance, so the zero step solves the QP and it need not be built.
        """
        p, s = self.params, self.settings
        M, K = self.M, field.count
        if K:
            d, n = field.clearance(chord.poses[1:-1], p.radius_m, repulsion=True)
        else:
            d, n = np.zeros((M, 0)), np.zeros((M, 0, 2))
        # The hard clearance is linearised along the gradient, not Eq. 3's direction.
        hard = n
        if K and s.d_safe_m is not None and field.disc_headings is not None:
            hard = field.clearance(chord.poses[1:-1], p.radius_m)[1]
        gap = (field.ranges(p.d_r_m)[None, :] - d).ravel() if K else np.zeros(0)
        active = np.flatnonzero(gap > 0)
        pattern = self.pattern(K, active)
        moving = chord.movable()[1:-1]
        # Eq. 3 adds to Eq. 2 only with a pair in range.
        ef, largest = elastic_and_net_force(
            chord.poses, p.k_c, gap.reshape(M, K), n, p.k_r, moving, bool(active.size)
        )
        rest = largest <= AT_REST
        if s.d_safe_m is not None:
            rest = rest and bool(np.all(d.ravel()[active] >= s.d_safe_m))
        return Linearisation(
            chord.poses, ef, d.ravel(), n.reshape(-1, 2), hard.reshape(-1, 2), gap, moving,
            pattern, rest,
        )  # fmt: skip

    def build(self, chord: Chord, field: ObstacleField) -> ChordQpData:
        """The QP of one iteration at the present chord."""
        return self.qp_of(self.linearise(chord, field))

    def qp_of(self, at: Linearisation) -> ChordQpData:
        """The QP of one iteration at the linearisation ``at`` (:mod:`.assembly`)."""
        s, pattern = self.settings, at.pattern
        hard = s.d_safe_m is not None
        q, A_data, lower, upper = qp_vectors(
            at.ef, at.gap, at.normals, at.hard_normals, at.clearances, pattern.pairs, at.moving,
            s.trust_region_m, s.d_safe_m if s.d_safe_m is not None else 0.0, hard,
            pattern.A.perm,
        )  # fmt: skip
        return ChordQpData(
            pattern=pattern,
            q=q,
            P_data=self.hessian_values(at.points, pattern.n_slack)[pattern.P.perm],
            A_data=A_data,
            lower=lower,
            upper=upper,
            at_rest=at.at_rest,
        )

    @staticmethod
    def matrices(data: ChordQpData) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """``P`` (upper triangle) and ``A`` of one QP."""
        return data.pattern.P.matrix(data.P_data), data.pattern.A.matrix(data.A_data)

    def step(self, x: Array) -> Array:
        """The way-pose steps (M, 2) in a solution vector."""
        return np.asarray(x[: self.n_delta].reshape(self.M, 2))
