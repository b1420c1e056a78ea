"""The spatial filter's bounding circles against numpy's, bit for bit."""

from __future__ import annotations

import numpy as np

from qpcoord.geometry import norms
from qpcoord.run.neighbours import bounding_circle, chord_circle


def test_compiled_circles_are_numpys_bit_for_bit() -> None:
    """Random chords (one of a single point) with and without their robot's position: the box
    centre ``(min + max) / 2`` and the largest distance from it."""
    rng = np.random.default_rng(1)
    for k in range(300):
        chord = rng.normal(scale=3.0, size=(int(rng.integers(1, 25)), 2))
        position = rng.normal(scale=3.0, size=2)
        for points, (centre, radius) in (
            (chord, bounding_circle(chord)),
            (np.vstack([chord, position]), chord_circle(chord, position)),
        ):
            expected = 0.5 * (points.min(axis=0) + points.max(axis=0))
            assert centre.tobytes() == expected.tobytes()
            assert radius == float(norms(points - expected).max())
        if k == 0:
            assert bounding_circle(chord[:1])[1] == 0.0
