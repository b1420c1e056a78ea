"""The compiled QP Hessian against the vectorised formulas it replaces, bit for bit, and its
meaning: the symmetric part of Eq. 2's Jacobian, shifted to diagonal dominance, plus damping."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.chords.forces import ChordParams, elastic_jacobian
from qpcoord.geometry import Array, norms
from qpcoord.updates.qp import ChordQp, QpSettings

PARAMS = ChordParams(k_c=1.7, k_r=4.0, d_r_m=0.3, alpha=0.2, radius_m=0.3)


def vectorised_values(
    points: Array, params: ChordParams, settings: QpSettings, n_slack: int
) -> Array:
    """The Hessian values as numpy computes them from :func:`elastic_jacobian` (the reference the
    compiled loop must reproduce bit for bit)."""
    M = points.shape[0] - 2
    if settings.coupling == "chord":
        J = elastic_jacobian(points, params.k_c)  # (M, 3, 2, 2): d/dp^{j-1}, d/dp^j, d/dp^{j+1}
        here = J[:, 1]
        d00, d11 = -here[:, 0, 0], -here[:, 1, 1]
        d01 = -0.5 * (here[:, 0, 1] + here[:, 1, 0])
        off = -0.5 * (J[:-1, 2] + np.swapaxes(J[1:, 0], 1, 2)).reshape(M - 1, 4)
    else:
        d00, d11, d01 = np.full(M, params.k_c), np.full(M, params.k_c), np.zeros(M)
        off = np.zeros((M - 1, 4))
    a = np.abs(off)
    row0, row1 = np.abs(d01), np.abs(d01)
    row0[:-1] += a[:, 0] + a[:, 1]
    row1[:-1] += a[:, 2] + a[:, 3]
    row0[1:] += a[:, 0] + a[:, 2]
    row1[1:] += a[:, 1] + a[:, 3]
    d00 = d00 + np.maximum(row0 - d00, 0.0)
    d11 = d11 + np.maximum(row1 - d11, 0.0)
    mu = settings.mu
    mu_t = settings.tangent_damping if settings.tangent_damping is not None else 1 / params.alpha
    tangent = points[2:] - points[:-2]
    norm = norms(tangent, keepdims=True)
    tau = np.where(norm > 1e-12, tangent / np.maximum(norm, 1e-12), 0.0)
    D = mu * np.eye(2) + max(mu_t - mu, 0.0) * tau[:, :, None] * tau[:, None, :]
    diagonal = np.stack([d00 + D[:, 0, 0], d01 + D[:, 0, 1], d11 + D[:, 1, 1]], axis=1)
    return np.concatenate([diagonal.ravel(), off.reshape(-1), np.full(n_slack, params.k_r)])


def chords(count: int, seed: int) -> list[Array]:
    """Random chords of 1 to 30 way poses: wiggly, coarse-grid (exact ties, right angles) and with
    coinciding way poses (zero legs)."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        M = int(rng.integers(1, 31))
        points = np.cumsum(rng.normal(scale=0.3, size=(M + 2, 2)), axis=0)
        if k % 3 == 1:
            points = np.round(points * 2.0) / 2.0
        if k % 3 == 2:
            points[1] = points[0]
            points[-1] = points[-2]
        out.append(points)
    return out


@pytest.mark.parametrize("coupling", ["chord", "pose"])
@pytest.mark.parametrize("tangent_damping", [None, 1e-4, 7.0])
def test_compiled_hessian_is_the_vectorised_one_bit_for_bit(
    coupling: str, tangent_damping: float | None
) -> None:
    settings = QpSettings(coupling=coupling, tangent_damping=tangent_damping)  # type: ignore[arg-type]
    for points in chords(300, 5):
        M = points.shape[0] - 2
        got = ChordQp(M, PARAMS, settings).hessian_values(points, 3)
        assert got.tobytes() == vectorised_values(points, PARAMS, settings, 3).tobytes()


def test_hessian_is_the_symmetric_jacobian_shifted_to_dominance_plus_damping() -> None:
    """As a dense matrix, ``P = -sym(d ef / d P) + S + D``: off the diagonal the symmetric part
    of Eq. 2's Jacobian plus the damping; on it each entry of ``-sym(J)`` raised to its row's sum
    of off-diagonal magnitudes where it falls short (Gershgorin), plus the damping."""
    mu, mu_t = 0.5, 2.0
    settings = QpSettings(mu=mu, tangent_damping=mu_t)
    none = np.zeros(0, np.int64)
    for points in chords(60, 11):
        M = points.shape[0] - 2
        qp = ChordQp(M, PARAMS, settings)
        pattern = qp.pattern(0, none).P
        upper = pattern.matrix(qp.hessian_values(points, 0)[pattern.perm]).toarray()
        P = upper + upper.T - np.diag(np.diag(upper))
        J = elastic_jacobian(points, PARAMS.k_c)
        dense = np.zeros((2 * M, 2 * M))
        for j in range(M):
            for b, k in ((0, j - 1), (1, j), (2, j + 1)):
                if 0 <= k < M:
                    dense[2 * j : 2 * j + 2, 2 * k : 2 * k + 2] = J[j, b]
        H = -(dense + dense.T) / 2
        D = np.zeros((2 * M, 2 * M))
        tangent = points[2:] - points[:-2]
        length = np.linalg.norm(tangent, axis=1, keepdims=True)
        tau = np.where(length > 1e-12, tangent / np.maximum(length, 1e-12), 0.0)
        for j in range(M):
            D[2 * j : 2 * j + 2, 2 * j : 2 * j + 2] = mu * np.eye(2) + (mu_t - mu) * np.outer(
                tau[j], tau[j]
            )
        off = ~np.eye(2 * M, dtype=bool)
        np.testing.assert_allclose(P[off], (H + D)[off], rtol=0, atol=1e-12)
        row_sums = np.where(off, np.abs(H), 0.0).sum(axis=1)
        expected = np.maximum(np.diag(H), row_sums) + np.diag(D)
        np.testing.assert_allclose(np.diag(P), expected, rtol=1e-12, atol=1e-12)
