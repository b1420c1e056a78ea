"""Automatic priorities: the ordering rule, and the swap that revises it on deadlock."""

from __future__ import annotations

from typing import Any

import pytest

from qpcoord import parse_scenario, solve
from qpcoord.agents.factory import make_agents
from qpcoord.agents.planar import PlanarAgent
from qpcoord.agents.protocol import Agent
from qpcoord.errors import ScenarioError
from qpcoord.planning.priorities import resolve_priorities
from qpcoord.run.deadlocks import DeadlockMonitor, DeadlockSettings
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict


def robot(name: str, start: list[float], goal: list[float], **extra: Any) -> dict[str, Any]:
    return {"name": name, "model": "xavier", "start": [*start, 0.0], "goal": [*goal, 0.0], **extra}


def resolved(data: dict[str, Any]) -> list[int]:
    s = parse_scenario(data)
    return [r.rank for r in resolve_priorities(s, StaticWorld.from_spec(s.world)).robots]


def test_the_longest_path_goes_first_and_a_given_number_outranks_auto() -> None:
    robots = [
        robot("short", [0.0, -3.0], [0.0, -1.0], priority="auto"),
        robot("long", [-4.0, 3.0], [4.0, 3.0], priority="auto"),
        robot("given", [-4.0, 0.0], [-3.0, 0.0], priority=2),
        robot("middle", [-2.0, -4.0], [2.0, -4.0], priority="auto"),
    ]
    assert resolved(scenario_dict(robots=robots)) == [5, 3, 2, 4]


def test_the_guided_path_not_the_straight_line_decides() -> None:
    # Equal straight distances; a wall across b's way makes b's guided path the longer.
    wall = {"polygon": [[-0.2, -4.0], [0.2, -4.0], [0.2, 1.0], [-0.2, 1.0]]}
    robots = [
        robot("a", [-3.0, 3.0], [3.0, 3.0], priority="auto"),
        robot("b", [-3.0, -2.0], [3.0, -2.0], priority="auto"),
    ]
    data = scenario_dict(robots=robots, world={"bounds": [-5, -5, 5, 5], "obstacles": [wall]})
    assert resolved(data) == [2, 1]
    open_field = scenario_dict(robots=robots)
    assert resolved(open_field) == [1, 2]  # a tie: the file's order


def test_method_priority_auto_ranks_everyone_whatever_the_file_says() -> None:
    robots = [robot("a", [0.0, 0.0], [1.0, 0.0], priority=1), robot("b", [0.0, 2.0], [4.0, 2.0])]
    data = scenario_dict(robots=robots, method={"priority": "auto"})
    assert resolved(data) == [2, 1]


def test_a_priority_that_is_neither_a_number_nor_auto_is_refused() -> None:
    with pytest.raises(ScenarioError, match="priority"):
        parse_scenario(scenario_dict(robots=[robot("a", [0.0, 0.0], [1.0, 0.0], priority="top")]))


def test_a_stuck_automatic_robot_takes_its_blockers_right_of_way() -> None:
    # "mover" has the shorter way and so the lower priority; stuck in front of the parked
    # robot "p", which is ranked too, it swaps priorities with it. A given priority never moves.
    robots = [
        robot("p", [0.0, 0.0], [0.5, 0.0], priority="auto"),
        robot("mover", [-0.9, 0.0], [-0.5, 0.0], priority="auto"),
        robot("fixed", [-0.9, 0.8], [-0.9, 0.8], priority=1),
    ]
    s = parse_scenario(scenario_dict(robots=robots))
    world = StaticWorld.from_spec(s.world)
    ranked = [True, True, False]
    agents = make_agents(resolve_priorities(s, world), "force", world)
    assert [a.priority for a in agents] == [2, 3, 1]
    monitor = DeadlockMonitor(3, s.method.d_r_for("force"), DeadlockSettings(window_s=1.0), ranked)
    for step in range(12):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.swaps >= 1
    assert agents[1].priority == 2 and agents[0].priority == 3 and agents[2].priority == 1


def two_ranked(robots: list[dict[str, Any]]) -> tuple[list[Agent], DeadlockMonitor]:
    """Two robots ranked automatically (the first has the higher priority) and a deadlock monitor
    with a 1 s window that may revise them."""
    s = parse_scenario(scenario_dict(robots=robots))
    world = StaticWorld.from_spec(s.world)
    agents = make_agents(resolve_priorities(s, world), "force", world)
    assert [a.priority for a in agents] == [1, 2]
    window = DeadlockSettings(window_s=1.0)
    return agents, DeadlockMonitor(2, s.method.d_r_for("force"), window, [True, True])


def test_a_blocker_that_is_moving_on_keeps_its_right_of_way_for_a_window() -> None:
    # "passer" (the longer way, so the higher priority) drives on toward its goal past "mover",
    # which stands stuck within reach of it. At the first detection the passer is moving on:
    # no swap, the reroute alone. The passer then stops; a window later the mover, still
    # stuck, takes its right of way.
    robots = [
        robot("passer", [0.0, 0.0], [4.0, 0.0], priority="auto"),
        robot("mover", [-1.0, 0.8], [-0.5, 0.8], priority="auto"),
    ]
    agents, monitor = two_ranked(robots)
    passer = agents[0]
    assert isinstance(passer, PlanarAgent)
    for step in range(11):  # 0.2 m/s: 0.1 m closer to its goal every half second
        passer.state = type(passer.state)(0.02 * step, 0.0, 0.0)
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[1] == 1 and monitor.swaps == 0
    for step in range(11, 22):  # the passer stands; the mover is still stuck
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[1] == 2 and monitor.swaps == 1
    assert [a.priority for a in agents] == [2, 1]


def test_two_ranked_robots_that_block_each_other_swap_once() -> None:
    # Nose to nose, each with its goal behind the other, and never moved: every window both are
    # stuck. The lower one takes the right of way; the one that lost it, stuck in its turn, does
    # not take it back (else the two would trade it every window and neither get through).
    robots = [
        robot("a", [-0.4, 0.0], [3.0, 0.0], priority="auto"),
        robot("b", [0.4, 0.0], [-2.0, 0.0], priority="auto"),
    ]
    agents, monitor = two_ranked(robots)
    for step in range(100):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected.min() >= 4, monitor.detected
    assert monitor.swaps == 1 and [a.priority for a in agents] == [2, 1]


def test_a_file_without_priorities_runs_with_automatic_ones() -> None:
    robots = [robot("a", [-3.0, 0.5], [3.0, 0.5]), robot("b", [3.0, -0.5], [-2.0, -0.5])]
    for r in robots:
        r["priority"] = "auto"
    result = solve(parse_scenario(scenario_dict(robots=robots)), "qp")
    assert result.metrics.success and result.metrics.collisions == 0
    assert [row["priority"] for row in result.robot_rows()] == [1, 2]
