"""Way-pose bookkeeping of the three modifications (paper Sect. 3) on scripted cases."""

from __future__ import annotations

import numpy as np

from qpcoord.chords.chord import Chord, Modification
from qpcoord.chords.forces import ChordParams
from qpcoord.updates.force import ForceUpdate
from qpcoord.world.obstacles import ObstacleField

START, GOAL = np.array([0.0, 0.0]), np.array([6.0, 0.0])
PARAMS = ChordParams(k_c=1.0, k_r=4.0, d_r_m=0.8, alpha=0.2, radius_m=0.3)
PUSH = ObstacleField(disc_centres=np.array([[1.5, 0.4]]), disc_radii_m=np.array([0.3]))


def walk(chord: Chord, xs: list[float], reach: float = 0.1) -> None:
    for x in xs:
        if chord.modification is Modification.FIRST:
            chord.reanchor(np.array([x, 0.0]), reach)
        else:
            chord.mark_passed(np.array([x, 0.0]), reach)


def test_straight_chord_is_evenly_spaced_with_fixed_ends() -> None:
    chord = Chord.straight(START, GOAL, 5, Modification.BASIC)
    np.testing.assert_allclose(chord.poses[:, 0], np.arange(7.0))
    assert chord.way_poses == 5 and chord.pursued == 1


def test_basic_passes_way_poses_in_sequence_and_keeps_moving_them() -> None:
    chord = Chord.straight(START, GOAL, 5, Modification.BASIC)
    walk(chord, [0.5, 0.95, 1.5, 2.2])
    assert chord.pursued == 3  # q1 and q2 passed
    np.testing.assert_array_equal(chord.poses[0], START)  # anchor stays at the initial pose
    assert chord.movable()[1:-1].all()  # passed way poses still move
    before = chord.poses.copy()
    ForceUpdate().update(chord, PUSH, PARAMS, 5)
    assert np.linalg.norm(chord.poses[1] - before[1]) > 1e-3


def test_second_freezes_passed_way_poses() -> None:
    chord = Chord.straight(START, GOAL, 5, Modification.SECOND)
    walk(chord, [0.5, 0.95, 1.5, 2.2])
    assert chord.pursued == 3
    mask = chord.movable()
    assert not mask[:3].any() and mask[3:-1].all() and not mask[-1]
    before = chord.poses.copy()
    push_ahead = ObstacleField(disc_centres=np.array([[3.5, 0.4]]), disc_radii_m=np.array([0.3]))
    ForceUpdate().update(chord, push_ahead, PARAMS, 5)
    np.testing.assert_array_equal(chord.poses[:3], before[:3])
    assert np.abs(chord.poses[3:-1] - before[3:-1]).max() > 0.0


def test_first_resets_the_anchor_keeps_m_and_narrows_the_spacing() -> None:
    chord = Chord.straight(START, GOAL, 5, Modification.FIRST)
    walk(chord, [0.5, 1.7, 3.0])
    np.testing.assert_allclose(chord.poses[0], [3.0, 0.0])
    assert chord.way_poses == 5 and chord.pursued == 1
    np.testing.assert_allclose(np.diff(chord.poses[:, 0]), 0.5)  # (6 - 3) / 6
    np.testing.assert_array_equal(chord.poses[-1], GOAL)


def test_a_way_pose_beyond_the_robot_counts_as_passed() -> None:
    chord = Chord.straight(START, GOAL, 5, Modification.SECOND)
    chord.mark_passed(np.array([1.2, 0.5]), reach_m=0.1)  # beside and past q1
    assert chord.pursued == 2


def test_path_from_starts_at_the_robot_and_ends_at_the_goal() -> None:
    chord = Chord.straight(START, GOAL, 5, Modification.BASIC)
    walk(chord, [2.05])
    path = chord.path_from(np.array([2.05, 0.1]))
    np.testing.assert_allclose(path[0], [2.05, 0.1])
    np.testing.assert_allclose(path[1], chord.poses[3])
    np.testing.assert_array_equal(path[-1], GOAL)


def test_first_keeps_a_pinned_way_pose_until_the_robot_passes_it() -> None:
    """Resampled every step, the pinned corner stays a way pose (and no update moves it); the
    free way poses are spread evenly between it and the ends."""
    poses = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.0, 1.0], [3.0, 2.0]])
    pinned = np.array([False, False, False, True, False, False])
    chord = Chord(poses, Modification.FIRST, pinned=pinned)
    assert chord.movable().tolist() == [False, True, True, False, True, False]
    for x in (0.4, 1.1, 2.3):
        chord.reanchor(np.array([x, 0.0]), 0.1)
        assert chord.way_poses == 4
        k = int(np.flatnonzero(chord.pinned)[0])
        np.testing.assert_array_equal(chord.poses[k], [3.0, 0.0])
    ForceUpdate().update(chord, PUSH, PARAMS, 5)
    np.testing.assert_array_equal(chord.poses[chord.pinned][0], [3.0, 0.0])
    chord.reanchor(np.array([3.0, 0.05]), 0.1)  # within reach: passed
    assert not chord.pinned.any()
    np.testing.assert_allclose(chord.poses[:, 0], 3.0)
