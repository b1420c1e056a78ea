"""The run: priorities, resuming motion, static obstacles, symmetry, time limit."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from qpcoord import load_scenario, parse_scenario, solve
from qpcoord.scenario import Scenario
from tests.conftest import scenario_dict


def _intruder_scenario(modification: str) -> Scenario:
    """b sits at its goal; a (priority 1) drives straight through that spot and on."""
    data: dict[str, Any] = scenario_dict(
        name=f"intruder-{modification}",
        # The paper's raw method: the safety layer would keep the intruder off b.
        method={
            "modification": modification,
            "safety": False,
            "deadlock_window": 0,
            "repulsion": "current",
        },
        robots=[
            {
                "name": "a",
                "model": "xavier",
                "priority": 1,
                "start": [-4.0, 0.0, 0.0],
                "goal": [4.0, 0.0, 0.0],
            },
            {
                "name": "b",
                "model": "xavier",
                "priority": 2,
                "start": [0.0, 0.05, 0.0],
                "goal": [0.0, 0.05, 0.0],
            },
        ],
    )
    return parse_scenario(data)


def test_highest_priority_ignores_the_others(paper_dir: Path) -> None:
    full = load_scenario(paper_dir / "fig6_priority.yaml")
    alone = full.model_copy(update={"robots": [r for r in full.robots if r.priority == 1]})
    with_others = solve(full).trajectory("bullwinkle")
    by_itself = solve(alone).trajectory("bullwinkle")
    n = min(len(with_others), len(by_itself))
    assert n > 100
    np.testing.assert_array_equal(with_others[:n], by_itself[:n])
    # Where the shorter run stopped, the top robot had settled; the longer one keeps it there.
    tail = with_others[n:, :2]
    np.testing.assert_allclose(tail, np.broadcast_to(by_itself[-1, :2], tail.shape), atol=1e-9)


def test_first_modification_resumes_motion_after_an_intruder_leaves() -> None:
    result = solve(_intruder_scenario("first"))
    b = result.trajectory("b")[:, :2]
    pushed = np.linalg.norm(b - [0.0, 0.05], axis=1).max()
    assert pushed > 0.4  # had to make way
    assert result.metrics.collisions == 0
    assert result.robot_metrics[1].reached  # and came back


def test_basic_modification_does_not_resume_motion() -> None:
    result = solve(_intruder_scenario("basic"))
    b = result.trajectory("b")[:, :2]
    assert np.linalg.norm(b - [0.0, 0.05], axis=1).max() < 0.05  # its way poses were all passed
    assert result.metrics.collisions >= 1


def test_static_obstacles_are_avoided() -> None:
    # The goal lies beyond d_r of the box (docs/limitations.md).
    data = scenario_dict(
        name="obstacles",
        world={
            "bounds": [-5.0, -3.0, 5.0, 3.0],
            "obstacles": [
                {"circle": {"center": [-1.0, 0.1], "radius": 0.5}},
                {"polygon": [[1.5, -0.8], [2.2, -0.8], [2.2, 0.6], [1.5, 0.6]]},
            ],
        },
    )
    data["robots"][0]["model"] = "peoplebot"
    data["robots"][0]["goal"] = [3.5, 0.0, 0.0]
    result = solve(parse_scenario(data))
    assert result.metrics.success
    assert result.metrics.min_clearance_m > 0.0
    assert result.robot_metrics[0].path_ratio > 1.02  # it detoured


def test_equal_priorities_are_treated_alike_whatever_their_order() -> None:
    robots = [
        {
            "name": "left",
            "model": "xavier",
            "priority": 1,
            "start": [-3.0, 0.0, 0.0],
            "goal": [3.0, 0.0, 0.0],
        },
        {
            "name": "right",
            "model": "xavier",
            "priority": 1,
            "start": [3.0, 0.0, np.pi - 1e-9],
            "goal": [-3.0, 0.0, np.pi - 1e-9],
        },
    ]
    forward = solve(parse_scenario(scenario_dict(name="swap", robots=robots)))
    backward = solve(parse_scenario(scenario_dict(name="swap", robots=robots[::-1])))
    np.testing.assert_allclose(
        forward.trajectory("left")[:, :2], backward.trajectory("left")[:, :2], atol=1e-9
    )
    assert forward.metrics.collisions == 0
    # The chord updates keep the swap's point symmetry; a deadlock detour picks its side in
    # world coordinates (docs/limitations.md), so that claim is the rule-free method's.
    rule_free = scenario_dict(name="swap", robots=robots, method={"deadlock_window": 0})
    symmetric = solve(parse_scenario(rule_free))
    left, right = symmetric.trajectory("left")[:, :2], symmetric.trajectory("right")[:, :2]
    np.testing.assert_allclose(left, -right, atol=1e-6)  # point symmetry of the swap


def test_a_run_that_cannot_finish_stops_at_the_time_limit() -> None:
    result = solve(parse_scenario(scenario_dict(time={"dt": 0.1, "limit": 2.0})))
    assert result.times_s[-1] == pytest.approx(2.0)
    assert not result.metrics.success and not result.robot_metrics[0].reached


def test_robots_out_of_reach_are_left_out() -> None:
    from scipy.spatial import cKDTree

    from qpcoord.run.neighbours import robots_in_reach

    chord = np.stack([np.linspace(0.0, 4.0, 9), np.zeros(9)], axis=1)
    others = np.array([[2.0, 1.0], [2.0, 1.9], [6.0, 0.0], [-1.5, 0.0]])
    found = robots_in_reach(chord, 1.5, cKDTree(others), np.arange(4))
    assert found == {0, 3}


@pytest.mark.parametrize(
    ("repulsion", "model"), [("current", "xavier"), ("predicted", "xavier"), ("predicted", None)]
)
def test_the_spatial_index_changes_the_motion_by_rounding_only(repulsion: str, model: str | None
                                                               ) -> None:  # fmt: skip
    """Xavier robots, and mixed catalog robots (other radii and top speeds, unicycle bases).

    Not bit for bit: without the index every robot's field holds every other robot, the far ones
    adding exact zeros, and numpy's pairwise sums group the terms by the arrays' lengths, so
    they round differently in the last digit (1e-15 m in a step); over 80 steps of present-pose
    repulsion that grows to 4e-8 m. A neighbour the index missed moves robots by centimetres."""
    from qpcoord.scenario.generate import scenario as generated

    s = generated("random", 12, 2, model=model)
    s = s.model_copy(
        update={
            "time": s.time.model_copy(update={"limit": 8.0}),
            # The chord updates' claim; the safety layer's iterative QP would turn summation-order
            # differences (1e-16) into 1e-6 ones.
            "method": s.method.model_copy(update={"repulsion": repulsion, "safety": False}),
        }
    )
    for update in ("force", "qp"):
        indexed = solve(s, update)
        every = solve(s, update, spatial_index=False)
        np.testing.assert_allclose(indexed.poses, every.poses, rtol=0.0, atol=1e-6)


def test_goals_closer_than_d_r_to_walls_and_to_each_other_are_reached() -> None:
    """Two robots whose goals are 0.3 m apart (edge to edge), one of them 0.5 m from a wall."""
    a = {"name": "a", "model": "xavier", "priority": 1, "start": [-3.0, 1.5, 0.0]}
    b = {"name": "b", "model": "peoplebot", "priority": 2, "start": [-3.0, -1.0, 0.0]}
    robots = [{**a, "goal": [2.0, 0.0, 0.0]}, {**b, "goal": [2.0, -0.91, 0.0]}]
    world = {"bounds": [-5.0, -1.71, 5.0, 3.0]}  # b's goal: 0.5 m from the lower wall
    result = solve(parse_scenario(scenario_dict(name="close-goals", world=world, robots=robots)))
    assert result.metrics.success
    assert all(r.reached for r in result.robot_metrics)
