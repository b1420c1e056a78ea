"""The level NLP's static obstacles: convex pieces, and the half-planes a knot keeps behind."""

from __future__ import annotations

import numpy as np

from qpcoord.geometry import polygon_distance
from qpcoord.planning.problem import FAR_M, Obstacles, convex_pieces

RACK = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 0.8], [0.0, 0.8]])
U_SHAPE = np.array([[0, 0], [3, 0], [3, 2], [2, 2], [2, 1], [1, 1], [1, 2], [0, 2]], float)


def test_convex_polygons_are_pieces_whole_and_others_their_edges() -> None:
    pieces = convex_pieces((RACK, U_SHAPE, RACK[::-1]))
    assert len(pieces) == 1 + 8 + 1
    np.testing.assert_array_equal(pieces[0], RACK)
    np.testing.assert_array_equal(pieces[9], RACK[::-1])  # clockwise: convex too
    for k, edge in enumerate(pieces[1:9]):
        np.testing.assert_array_equal(edge, [U_SHAPE[k], U_SHAPE[(k + 1) % 8]])


def test_a_plane_supports_its_piece_and_puts_the_guess_at_its_clearance() -> None:
    """For guesses around, on and inside a rack and near a U's notch (its edges as pieces):
    the piece lies wholly behind the plane (every vertex), and the guess stands in front of it
    by its signed distance from the piece -- so a guess that keeps its clearance keeps its
    plane's, and the plane never lets a knot into the piece."""
    rng = np.random.default_rng(3)
    pieces = (RACK, *convex_pieces((U_SHAPE + np.array([6.0, 0.0]),)))
    obstacles = Obstacles(np.zeros((0, 5, 2)), np.zeros(0), pieces=pieces)
    guesses = rng.uniform([-2.0, -2.0], [10.0, 3.0], (3, 5, 2))
    guesses[0, 0] = (2.0, 0.4)  # inside the rack
    guesses[0, 1] = (4.0, 0.3)  # on its edge
    planes = obstacles.planes(guesses, piece_slots=len(pieces) + 2)
    assert planes.shape == (3, 5, len(pieces) + 2, 3)
    for j, piece in enumerate(pieces):
        n, c = planes[:, :, j, :2], planes[:, :, j, 2]
        np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0)
        behind = np.einsum("rkd,vd->rkv", n, piece) - c[..., None]
        assert behind.max() <= 1e-12
        d, _ = polygon_distance(guesses.reshape(-1, 2), piece)
        front = np.einsum("rkd,rkd->rk", n, guesses) - c
        np.testing.assert_allclose(front.ravel(), d, atol=1e-12)
    assert (planes[:, :, len(pieces) :] == [1.0, 0.0, -FAR_M]).all()  # unused slots
