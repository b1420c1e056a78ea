"""The fields a chord update sees: ranges toward parked robots, predicted way poses."""

from __future__ import annotations

import numpy as np

from qpcoord.agents.fields import all_predicted_centres, planar_field, predicted_centres
from qpcoord.agents.protocol import Neighbour
from qpcoord.chords.chord import Chord, Modification
from tests.agents.fakes import neighbour, surroundings


def test_a_parked_robot_repels_only_within_the_gap_its_goal_leaves() -> None:
    chord = Chord.straight(np.zeros(2), np.array([3.0, 0.0]), 10, Modification.FIRST)
    goal = np.array([3.0, 0.0])
    near = surroundings(neighbour(3.0, 0.9, parked=True), neighbour(1.0, 1.0))
    field = planar_field(near, chord, goal, 0.3, np.full(4, 0.8))
    gap = 0.9 - 0.3 - 0.3
    np.testing.assert_allclose(field.ranges(0.8)[:2], [gap, 0.8])


def test_predicted_repulsion_matches_way_poses_by_steps_ahead() -> None:
    me = Chord.straight(np.zeros(2), np.array([5.0, 0.0]), 4, Modification.FIRST)
    me.pursued = 2
    other_chord = np.arange(12, dtype=float)[:, None] * np.array([[0.0, 1.0]])
    other = Neighbour(other_chord[0], 0.3, 1.0, False, other_chord, 3)
    centres = predicted_centres(me, other)
    # my interior way poses 1..4 are -1, 0, 1, 2 steps ahead; the other pursues index 3
    np.testing.assert_array_equal(centres[:, 1], [2.0, 3.0, 4.0, 5.0])
    field = planar_field(surroundings(other, repulsion="predicted"), me, me.goal, 0.3, np.zeros(4))
    assert field.disc_centres.shape == (4, 1, 2)


def test_after_a_reroute_a_parked_robot_repels_only_within_the_gap_the_route_leaves() -> None:
    """The route passes 0.5 m from a parked robot's footprint: that is its range (the goal's
    gap is larger), so the chord laid along the route is not pushed off it."""
    chord = Chord.straight(np.zeros(2), np.array([3.0, 0.0]), 10, Modification.FIRST)
    goal = np.array([3.0, 0.0])
    near = surroundings(neighbour(1.5, 1.1, parked=True), neighbour(1.5, -1.1))
    route = np.array([[0.0, 0.0], [1.5, 0.0], [3.0, 0.0]])
    with_route = planar_field(near, chord, goal, 0.3, np.full(4, 0.8), route)
    without = planar_field(near, chord, goal, 0.3, np.full(4, 0.8))
    np.testing.assert_allclose(with_route.ranges(0.8)[:2], [1.1 - 0.6, 0.8])
    np.testing.assert_allclose(without.ranges(0.8)[:2], [0.8, 0.8])  # goal's gap beyond d_r


def test_all_predicted_centres_stack_the_ones_of_each_robot() -> None:
    me = Chord.straight(np.zeros(2), np.array([5.0, 0.0]), 6, Modification.FIRST)
    me.pursued = 3
    rng = np.random.default_rng(0)
    same = [Neighbour(c[0], 0.3, 1.0, False, c, k) for k, c in
            enumerate(rng.normal(size=(4, 8, 2)))]  # fmt: skip
    mixed = [*same, Neighbour(np.zeros(2), 0.3, 1.0, False, rng.normal(size=(5, 2)), 4)]
    for others in (same, mixed):
        expected = np.stack([predicted_centres(me, o) for o in others], axis=1)
        np.testing.assert_array_equal(all_predicted_centres(me, others), expected)
