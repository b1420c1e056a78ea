"""The fields a chord update sees: ranges toward parked robots, predicted way poses, and the
direction Eq. 3 pushes away from robots that come on."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord import parse_scenario, solve
from qpcoord.agents.fields import all_predicted_centres, planar_field
from qpcoord.agents.protocol import Neighbour
from qpcoord.agents.time_matching import points_ahead
from qpcoord.chords.chord import Chord, Modification
from qpcoord.geometry import Array
from qpcoord.scenario.schema import Scenario
from qpcoord.world import obstacles
from tests.agents.fakes import neighbour, surroundings
from tests.conftest import scenario_dict


def test_a_parked_robot_repels_only_within_the_gap_its_goal_leaves() -> None:
    chord = Chord.straight(np.zeros(2), np.array([3.0, 0.0]), 10, Modification.FIRST)
    goal = np.array([3.0, 0.0])
    near = surroundings(neighbour(3.0, 0.9, parked=True), neighbour(1.0, 1.0))
    field = planar_field(near, chord, goal, 0.3, 1.0, np.full(4, 0.8))
    gap = 0.9 - 0.3 - 0.3
    np.testing.assert_allclose(field.ranges(0.8)[:2], [gap, 0.8])


def test_no_range_toward_a_robot_exceeds_the_clearance_between_our_goals() -> None:
    """A moving robot whose goal (its chord's last way pose) lies 0.1 m from mine, clearance,
    repels within 0.1 m, in either repulsion mode; one whose goal is far, within ``d_r``; a
    parked one within the smaller of its gap to my goal and our goals' clearance."""
    me = Chord.straight(np.zeros(2), np.array([3.0, 0.0]), 10, Modification.FIRST)
    coming = Neighbour(np.array([3.0, 3.0]), 0.3, 1.0, False,
                       np.linspace([3.0, 3.0], [3.0, 0.7], 12), 1, 0.6)  # fmt: skip
    far = Neighbour(np.array([1.0, 1.0]), 0.3, 1.0, False,
                    np.linspace([1.0, 1.0], [1.0, 4.0], 12), 1, 0.6)  # fmt: skip
    parked = neighbour(2.2, -0.7, parked=True)
    for repulsion in ("current", "predicted"):
        near = surroundings(coming, far, parked, repulsion=repulsion, d_r=0.8, travel=5.0)
        field = planar_field(near, me, me.goal, 0.3, 1.0, np.full(4, 0.8))
        parked_gap = float(np.hypot(0.8, 0.7)) - 0.6
        np.testing.assert_allclose(field.ranges(0.8)[:3], [0.1, 0.8, parked_gap], atol=1e-12)


@pytest.mark.parametrize("update", ["qp", "force"])
@pytest.mark.parametrize(
    "starts, goals",
    [
        ([[-3.0, 0.36], [-4.0, -0.36]], [[2.0, 0.36], [2.0, -0.36]]),  # one after the other
        ([[-3.0, 0.36], [3.0, -0.36]], [[0.0, 0.36], [0.0, -0.36]]),  # from either side
        ([[-3.0, -3.0], [3.0, -3.0]], [[0.0, 0.0], [0.5, -0.5]]),  # diagonal neighbours
    ],
)
def test_two_robots_of_one_priority_with_goals_closer_than_d_r_both_arrive(
    update: str, starts: list[list[float]], goals: list[list[float]]
) -> None:
    """Goals 0.1 m apart (clearance), both robots of the default priority: before the ranges
    were capped by the goals' clearance neither ever settled -- each pushed the other off its
    goal in turn -- in any of these scenes, with either update."""
    robots = [{"name": f"r{k}", "model": "xavier", "start": [*s, 0.0], "goal": [*g, 0.0]}
              for k, (s, g) in enumerate(zip(starts, goals, strict=True))]  # fmt: skip
    result = solve(parse_scenario(scenario_dict(robots=robots)), update)
    assert result.metrics.success and result.metrics.collisions == 0


def test_predicted_repulsion_matches_way_poses_by_time_at_top_speed() -> None:
    """My way poses 1 m apart at 1 m/s are reached at 1, 2, 3, 4 s; the other robot, at
    0.5 m/s along a chord of 0.25 m steps from the way pose before the one it pursues (y = 1),
    is then at y = 1.5, 2, 2.5 and at its goal, y = 2.75 (where it stays)."""
    me = Chord.straight(np.zeros(2), np.array([5.0, 0.0]), 4, Modification.FIRST)
    other_chord = 0.25 * np.arange(12, dtype=float)[:, None] * np.array([[0.0, 1.0]])
    other = Neighbour(other_chord[0], 0.3, 1.0, False, other_chord, 5, 0.5)
    expected = np.array([[0.0, 1.5], [0.0, 2.0], [0.0, 2.5], [0.0, 2.75]])
    np.testing.assert_allclose(predicted_centres(me, 1.0, other), expected)
    field = planar_field(
        surroundings(other, repulsion="predicted"), me, me.goal, 0.3, 1.0, np.zeros(4)
    )
    assert field.disc_centres.shape == (4, 1, 2)


def test_a_robot_whose_matched_centres_stay_out_of_reach_is_left_out() -> None:
    """Out of reach: clearance of every matched centre at least ``d_r`` plus the travel."""
    me = Chord.straight(np.zeros(2), np.array([5.0, 0.0]), 4, Modification.FIRST)
    near, far = neighbour(2.0, 0.6 + 0.8 + 0.49), neighbour(2.0, 0.6 + 0.8 + 0.51)
    field = planar_field(
        surroundings(near, far, repulsion="predicted", travel=0.5), me, me.goal, 0.3, 1.0,
        np.zeros(4),
    )  # fmt: skip
    assert field.disc_centres.shape == (4, 1, 2)
    np.testing.assert_array_equal(field.disc_centres[:, 0], np.tile([2.0, 1.89], (4, 1)))


def test_a_robot_near_its_goal_sees_where_the_others_are_soon_not_where_they_go() -> None:
    """My chord is 0.4 m long; another robot at my speed heads for my goal, 4 m away. Matched by
    index (my way pose k with its way pose k), my way poses would be repelled from my goal
    itself. Matched by time, from within 0.4 m of where it is now."""
    me = Chord.straight(np.zeros(2), np.array([0.4, 0.0]), 20, Modification.FIRST)
    other_chord = np.array([[3.0, -3.0]] + [[0.4, 0.0]] * 21)
    other = Neighbour(other_chord[0], 0.3, 1.0, False, other_chord, 1, 1.0)
    centres = predicted_centres(me, 1.0, other)
    assert np.linalg.norm(centres - other_chord[0], axis=1).max() <= 0.4 + 1e-12
    assert np.linalg.norm(centres - me.goal, axis=1).min() > 3.0


def test_after_a_reroute_a_parked_robot_repels_only_within_the_gap_the_route_leaves() -> None:
    """The route passes 0.5 m from a parked robot's footprint: that is its range (the goal's
    gap is larger), so the chord laid along the route is not pushed off it."""
    chord = Chord.straight(np.zeros(2), np.array([3.0, 0.0]), 10, Modification.FIRST)
    goal = np.array([3.0, 0.0])
    near = surroundings(neighbour(1.5, 1.1, parked=True), neighbour(1.5, -1.1))
    route = np.array([[0.0, 0.0], [1.5, 0.0], [3.0, 0.0]])
    with_route = planar_field(near, chord, goal, 0.3, 1.0, np.full(4, 0.8), route)
    without = planar_field(near, chord, goal, 0.3, 1.0, np.full(4, 0.8))
    np.testing.assert_allclose(with_route.ranges(0.8)[:2], [1.1 - 0.6, 0.8])
    np.testing.assert_allclose(without.ranges(0.8)[:2], [0.8, 0.8])  # goal's gap beyond d_r


def test_all_predicted_centres_stack_the_ones_of_each_robot() -> None:
    me = Chord.straight(np.zeros(2), np.array([5.0, 0.0]), 6, Modification.FIRST)
    me.pursued = 3
    rng = np.random.default_rng(0)
    others = [Neighbour(c[0], 0.3, 1.0, False, c, k + 1, 0.5 + k) for k, c in
              enumerate([rng.normal(size=(8, 2)), rng.normal(size=(5, 2))])]  # fmt: skip
    expected = np.stack([predicted_centres(me, 0.8, o) for o in others], axis=1)
    np.testing.assert_array_equal(all_predicted_centres(me, 0.8, 0.3, others).centres, expected)


def predicted_centres(me: Chord, speed_mps: float, other: Neighbour) -> Array:
    """The matched centres of one robot: (M, 2)."""
    return all_predicted_centres(me, speed_mps, 0.3, [other]).centres[:, 0]


def test_a_predicted_robot_heads_along_its_chord_and_stands_at_its_goal() -> None:
    """The robot of the matching test heads +y while it drives, and has no heading once its
    chord is behind it; the field carries those headings for it, none for a static disc."""
    me = Chord.straight(np.zeros(2), np.array([5.0, 0.0]), 4, Modification.FIRST)
    other_chord = 0.25 * np.arange(12, dtype=float)[:, None] * np.array([[0.0, 1.0]])
    other = Neighbour(other_chord[0], 0.3, 1.0, False, other_chord, 5, 0.5)
    legs = all_predicted_centres(me, 1.0, 0.3, [other]).legs
    np.testing.assert_array_equal(legs[:, 0], [[0.0, 0.25]] * 3 + [[0.0, 0.0]])
    headings = np.array([[0.0, 1.0]] * 3 + [[0.0, 0.0]])
    near = surroundings(other, repulsion="predicted")
    field = planar_field(near, me, me.goal, 0.3, 1.0, np.zeros(4))
    assert field.disc_headings is not None
    assert field.disc_headings.shape == (4, field.disc_radii_m.shape[0], 2)
    np.testing.assert_array_equal(field.disc_headings[:, 0], headings)
    np.testing.assert_array_equal(field.disc_headings[:, 1:], 0.0)  # static discs stand


def stream_crossing() -> Scenario:
    """Four higher-priority Xaviers in lanes 1 m apart driving east, and a fifth, lowest,
    driving north across all four lanes at x = 0; predicted repulsion."""
    robots = [
        {"name": f"h{k}", "model": "xavier", "priority": k + 1,
         "start": [-4.2, k - 1.5, 0.0], "goal": [4.2, k - 1.5, 0.0]}
        for k in range(4)
    ] + [{"name": "low", "model": "xavier", "priority": 5,
          "start": [0.0, -4.2, 1.5708], "goal": [0.0, 4.2, 1.5708]}]  # fmt: skip
    data = scenario_dict(
        name="stream", time={"dt": 0.1, "limit": 40.0}, robots=robots,
        method={"repulsion": "predicted"},
    )  # fmt: skip
    return parse_scenario(data)


@pytest.mark.parametrize("update", ["force", "qp"])
def test_a_robot_crossing_a_stream_is_not_swept_along_in_front_of_it(
    update: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Pushed aside by the robots it lies ahead of, the lowest robot crosses the stream within
    2.5 m of its line, and everyone arrives without contact. Pushed straight away from them
    instead (Eq. 3 along the gradient), it is swept along ahead of the stream, more than 4 m
    east (measured 4.4-4.7 m; with qp it has not arrived after 40 s)."""
    result = solve(stream_crossing(), update)
    assert result.metrics.success and result.metrics.collisions == 0
    assert np.abs(result.trajectory("low")[:, 0]).max() < 2.5
    if update == "qp":
        plain = obstacles.disc_clearance

        def straight_away(points: Array, centres: Array, radii_m: Array, radius_m: float,
                          headings: Array, aside: bool, bounds: Array,
                          walls: bool) -> tuple[Array, Array]:  # fmt: skip
            return plain(points, centres, radii_m, radius_m, headings, False, bounds, walls)

        monkeypatch.setattr(obstacles, "disc_clearance", straight_away)
        swept = solve(stream_crossing(), update)
        assert np.abs(swept.trajectory("low")[:, 0]).max() > 4.0


def vectorised_points_ahead(chords: Array, pursued: np.ndarray, s_m: Array) -> tuple[Array, Array]:
    """The matching as numpy computes it (the reference the compiled loops must reproduce)."""
    legs = np.linalg.norm(np.diff(chords, axis=1), axis=2)
    s = np.concatenate([np.zeros((chords.shape[0], 1)), np.cumsum(legs, axis=1)], axis=1)
    along = np.maximum(s - s[np.arange(chords.shape[0]), pursued - 1][:, None], 0.0)
    hi = np.sum(along[None] <= s_m[..., None], axis=2)
    beyond = hi == along.shape[1]
    hi = np.minimum(hi, along.shape[1] - 1)
    lo = hi - 1
    k = np.arange(chords.shape[0])[None]
    s_lo, s_hi = along[k, lo], along[k, hi]
    t = (s_m - s_lo) / np.where(beyond, 1.0, s_hi - s_lo)
    leg = chords[k, hi] - chords[k, lo]
    inside = chords[k, lo] + t[..., None] * leg
    return np.where(beyond[..., None], chords[k, -1], inside), np.where(beyond[..., None], 0.0, leg)


def test_compiled_matching_is_the_vectorised_one_bit_for_bit() -> None:
    """Random chords of different lengths (numpy pads them with their goals; some are mostly
    their goal already, some pursue their last way pose), arc lengths before, inside and beyond
    their ends; and each robot's smallest clearance from its matched way pose."""
    rng = np.random.default_rng(4)
    for _ in range(300):
        K = int(rng.integers(1, 8))
        lengths = rng.integers(2, 25, K)
        chords = [np.cumsum(rng.normal(scale=0.3, size=(P, 2)), axis=0) for P in lengths]
        chords[0][lengths[0] // 2 :] = chords[0][lengths[0] // 2]
        padded = np.stack([np.vstack([c, np.repeat(c[-1:], lengths.max() - len(c), 0)])
                           for c in chords])  # fmt: skip
        pursued = np.array([rng.integers(1, P) for P in lengths])
        pursued[-1] = lengths[-1] - 1
        s_m = rng.uniform(0.0, 1.5 * lengths.max() * 0.3, size=(int(rng.integers(1, 22)), K))
        s_m[0] = 0.0
        starts = np.concatenate([[0], np.cumsum(lengths)])
        got = points_ahead(np.concatenate(chords), starts, pursued, s_m)
        expected = vectorised_points_ahead(padded, pursued, s_m)
        assert got[0].tobytes() == expected[0].tobytes()
        assert got[1].tobytes() == expected[1].tobytes()
    me = Chord.straight(np.zeros(2), np.array([3.0, 1.0]), 12, Modification.FIRST)
    others = [Neighbour(c[0], 0.2 + 0.1 * k, 1.0, False, c, 1, 0.5 + k)
              for k, c in enumerate(chords)]  # fmt: skip
    matched = all_predicted_centres(me, 0.8, 0.3, others)
    radii = np.array([o.radius_m for o in others])
    d = np.linalg.norm(matched.centres - me.poses[1:-1, None], axis=2) - 0.3 - radii[None]
    assert matched.clearances_m.tobytes() == d.min(axis=0).tobytes()
