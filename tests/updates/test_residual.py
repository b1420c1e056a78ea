"""The compiled Eq. 2 and net force of a chord QP's linearisation against the vectorised
formulas, bit for bit: :func:`elastic_force` and ``ef + k_r einsum(max(g, 0), n)``."""

from __future__ import annotations

import numpy as np

from qpcoord.chords.forces import elastic_force
from qpcoord.updates.qp.residual import elastic_and_net_force


def test_compiled_residual_is_the_vectorised_one_bit_for_bit() -> None:
    """Random chords (wiggly, on a coarse grid with exact ties, with coinciding way poses), gaps
    in and out of range (and exactly at its edge), way poses that move and that do not."""
    rng = np.random.default_rng(6)
    for trial in range(400):
        M, K = int(rng.integers(1, 30)), int(rng.integers(0, 10))
        points = np.cumsum(rng.normal(scale=0.3, size=(M + 2, 2)), axis=0)
        if trial % 3 == 1:
            points = np.round(points * 2.0) / 2.0
        if trial % 3 == 2:
            points[2] = points[1] = points[0]
        gap = rng.normal(scale=0.2, size=(M, K))
        gap[rng.random((M, K)) < 0.1] = 0.0
        normals = rng.normal(size=(M, K, 2))
        moving = rng.random(M) < 0.8
        repulsion = bool((gap > 0).any())
        ef, largest = elastic_and_net_force(points, 1.3, gap, normals, 4.0, moving, repulsion)
        expected_ef = elastic_force(points, 1.3)
        net = expected_ef
        if repulsion:
            net = expected_ef + 4.0 * np.einsum("nk,nkd->nd", np.maximum(gap, 0.0), normals)
        expected = float(np.abs(np.where(moving[:, None], net, 0.0)).max(initial=0.0))
        assert ef.tobytes() == expected_ef.tobytes()
        assert largest == expected
