"""Deadlocks: detected when a robot stops gaining on its goal, resolved by a detour."""

from __future__ import annotations

import numpy as np

from qpcoord import parse_scenario, solve
from qpcoord.agents.factory import make_agents
from qpcoord.agents.planar import PlanarAgent
from qpcoord.run.deadlocks import DeadlockMonitor, DeadlockSettings
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict


def parked_crowd(window: float) -> dict:
    """A robot whose way is barred by three higher-priority robots parked in a row."""
    wall = [[0.0, y] for y in (-0.65, 0.0, 0.65)]
    robots = [
        {"name": f"p{k}", "model": "xavier", "priority": 1, "start": [*c, 0.0], "goal": [*c, 0.0]}
        for k, c in enumerate(wall)
    ]
    robots.append({"name": "mover", "model": "xavier", "priority": 2,
                   "start": [-3.0, 0.0, 0.0], "goal": [3.0, 0.0, 0.0]})  # fmt: skip
    return scenario_dict(
        name="crowd", time={"dt": 0.1, "limit": 40.0}, robots=robots,
        method={"deadlock_window": window, "repulsion": "current"},
    )  # fmt: skip


def test_a_robot_barred_by_a_parked_crowd_is_rerouted_and_arrives() -> None:
    stuck = solve(parse_scenario(parked_crowd(window=0.0)))
    assert not stuck.robot_metrics[3].reached  # the chord alone balances in front of them
    freed = solve(parse_scenario(parked_crowd(window=3.0)))
    assert freed.robot_metrics[3].reached and freed.metrics.collisions == 0
    assert freed.run_row()["deadlocks_resolved"] >= 1


def test_the_monitor_waits_for_its_window_and_counts_only_what_progressed() -> None:
    s = parse_scenario(parked_crowd(window=3.0))
    world = StaticWorld.from_spec(s.world)
    agents = make_agents(s, "force", world)
    monitor = DeadlockMonitor(len(agents), s.method.d_r, DeadlockSettings(window_s=3.0))
    mover = agents[3]
    assert isinstance(mover, PlanarAgent)
    # Standing still in front of the crowd: nothing for 3 s, then a reroute around it.
    mover.state = type(mover.state)(-1.0, 0.0, 0.0)
    for step in range(30):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[3] == 0
    monitor.check(3.05, agents, 0.1)
    assert monitor.detected[3] == 1 and monitor.resolved[3] == 0
    assert np.abs(mover.chord.poses[:, 1]).max() > 0.9  # the new chord goes around the row
    mover.state = type(mover.state)(-0.5, 1.2, 0.0)  # progress after the reroute
    monitor.check(3.2, agents, 0.1)
    assert monitor.resolved[3] == 1
    assert monitor.detected[:3].sum() == 0  # parked robots are settled, never stuck
