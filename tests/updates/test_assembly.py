"""The compiled assembly of a chord QP's vectors against the vectorised one, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.chords.chord import Chord, Modification
from qpcoord.chords.forces import ChordParams
from qpcoord.updates.qp import ChordQp, QpSettings
from qpcoord.updates.qp.chord_qp import Linearisation
from qpcoord.world.obstacles import ObstacleField

PARAMS = ChordParams(k_c=1.0, k_r=4.0, d_r_m=0.8, alpha=0.2, radius_m=0.3)


def vectorised(at: Linearisation, settings: QpSettings) -> tuple[np.ndarray, ...]:
    """``q``, ``A``'s values (CSC order) and the bounds as numpy assembles them."""
    pattern = at.pattern
    pairs, ns = pattern.pairs, pattern.n_slack
    in_range = at.gap[pairs] > 0
    normals = at.normals[pairs]
    q = np.concatenate([-at.ef.ravel(), np.zeros(ns)])
    values = [np.ones(pattern.n), np.concatenate([normals, np.ones((ns, 1))], axis=1).ravel()]
    box = np.repeat(np.where(at.moving, settings.trust_region_m, 0.0), 2)
    lower = [-box, np.zeros(ns), np.where(in_range, at.gap[pairs], -np.inf)]
    upper = [box, np.full(ns, np.inf), np.full(ns, np.inf)]
    if settings.d_safe_m is not None:
        values.append(at.hard_normals[pairs].ravel())
        lower.append(np.where(in_range, settings.d_safe_m - at.clearances[pairs], -np.inf))
        upper.append(np.full(ns, np.inf))
    return q, np.concatenate(values)[pattern.A.perm], np.concatenate(lower), np.concatenate(upper)


@pytest.mark.parametrize("d_safe", [None, 0.05])
def test_compiled_assembly_is_the_vectorised_one_bit_for_bit(d_safe: float | None) -> None:
    """Random chords among moving discs and walls, some way poses frozen, one QP pattern kept
    over several linearisations (pairs that left the range read ``-inf``)."""
    rng = np.random.default_rng(2)
    settings = QpSettings(d_safe_m=d_safe)
    for _ in range(40):
        M, K = int(rng.integers(2, 22)), int(rng.integers(1, 6))
        qp = ChordQp(M, PARAMS, settings)
        for _ in range(4):
            chord = Chord.straight(np.zeros(2), np.array([4.0, 0.0]), M, Modification.SECOND)
            chord.poses[1:-1] += rng.normal(scale=0.3, size=(M, 2))
            chord.pursued = int(rng.integers(1, M // 2 + 2))
            heading = rng.normal(size=(M, K, 2))
            field = ObstacleField(
                disc_centres=rng.uniform([-0.5, -1.5], [4.5, 1.5], size=(M, K, 2)),
                disc_radii_m=rng.uniform(0.2, 0.4, K),
                disc_headings=heading / np.linalg.norm(heading, axis=2, keepdims=True),
                bounds=np.array([-1.0, -1.2, 5.0, 1.2]),
            )
            at = qp.linearise(chord, field)
            data = qp.qp_of(at)
            for got, expected in zip(
                (data.q, data.A_data, data.lower, data.upper), vectorised(at, settings), strict=True
            ):
                assert got.tobytes() == expected.tobytes()
