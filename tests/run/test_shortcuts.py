"""Shortcuts: a chord gives up a detour once nothing needs it, and keeps it while something does."""

from __future__ import annotations

import numpy as np

from qpcoord import parse_scenario, solve
from qpcoord.agents.factory import make_agents
from qpcoord.agents.planar import PlanarAgent
from qpcoord.chords.chord import Chord
from qpcoord.geometry import polyline_length
from qpcoord.motion.base import BaseState
from qpcoord.run.shortcuts import ShortcutMonitor
from qpcoord.scenario.generate import scenario as generated
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict

DT = 0.1


def looped(other: dict | None = None) -> tuple[list[PlanarAgent], ShortcutMonitor]:
    """A robot at (-3, 0) bound for (3, 0) whose chord swings 3 m out to the side, and maybe
    another robot; the monitor checks the first robot at step 0."""
    robots = [{"name": "a", "model": "xavier", "priority": 2, "start": [-3.0, 0.0, 0.0],
               "goal": [3.0, 0.0, 0.0]}]  # fmt: skip
    if other is not None:
        robots.append(other)
    s = parse_scenario(scenario_dict(robots=robots))
    made = make_agents(s, "force", StaticWorld.from_spec(s.world))
    agents = [a for a in made if isinstance(a, PlanarAgent)]
    assert len(agents) == len(made)
    a = agents[0]
    x = np.linspace(-3.0, 3.0, a.chord.poses.shape[0])
    a.chord = Chord(np.column_stack([x, 3.0 * np.sin(np.pi * (x + 3.0) / 6.0)]),
                    a.chord.modification)  # fmt: skip
    return agents, ShortcutMonitor(len(agents), DT)


def test_a_detour_nothing_needs_is_given_up() -> None:
    agents, monitor = looped()
    monitor.check(0, agents)
    assert monitor.taken.tolist() == [1]
    chord = agents[0].chord.path_from(agents[0].state.position)
    assert abs(polyline_length(chord) - 6.0) < 1e-6  # straight to the goal


def test_a_detour_around_a_robot_in_the_way_is_kept() -> None:
    """A higher robot drives along the straight line toward the looped one: the straight path
    is not clear in time, so the chord keeps its detour."""
    oncoming = {"name": "b", "model": "xavier", "priority": 1, "start": [2.0, 0.0, np.pi],
                "goal": [-4.0, 0.0, np.pi]}  # fmt: skip
    agents, monitor = looped(oncoming)
    b = agents[1]
    b.state = BaseState(2.0, 0.0, np.pi, (-0.6, 0.0), 0.6)
    before = agents[0].chord.poses.copy()
    monitor.check(0, agents)
    assert monitor.taken[0] == 0
    np.testing.assert_array_equal(agents[0].chord.poses, before)
    # The same robot going away on a parallel lane leaves the line clear.
    b.state = BaseState(2.0, 1.5, 0.0, (0.6, 0.0), 0.6)
    b.chord = Chord(np.linspace([2.0, 1.5], [4.0, 1.5], b.chord.poses.shape[0]),
                    b.chord.modification)  # fmt: skip
    monitor.check(0, agents)
    assert monitor.taken[0] == 1


def test_a_settled_robot_is_an_obstacle_of_the_shortcut() -> None:
    """A robot parked on the straight line: the new chord goes around it."""
    parked = {"name": "p", "model": "xavier", "priority": 1, "start": [0.0, 0.0, 0.0],
              "goal": [0.0, 0.0, 0.0]}  # fmt: skip
    agents, monitor = looped(parked)
    monitor.check(0, agents)
    assert monitor.taken[0] == 1
    chord = agents[0].chord.poses
    gap = np.linalg.norm(chord - np.zeros(2), axis=1).min() - 2 * 0.305
    assert gap > 0.05  # around the parked robot, not through it


def test_a_circle_swap_no_longer_drives_the_loop() -> None:
    """Four holonomic robots swapping across a circle of 3 m: without shortcuts (and with
    predictions matched by index) one of them drove 16.5 m around the others' goals (27.9 s, a
    path ratio of 2.75). Now no robot goes more than half as far again as straight, and the
    last arrives within half as long again as a straight drive (6 m at 0.6 m/s is 10 s)."""
    result = solve(generated("circle", 4, 0, model="xavier"), "qp")
    assert result.metrics.success and result.metrics.collisions == 0
    assert result.metrics.makespan_s < 15.0
    assert max(r.path_ratio for r in result.robot_metrics) < 1.5


def test_a_chord_through_a_parked_robot_is_rerouted_without_waiting_to_be_stuck() -> None:
    """The two lanes of tests/run/test_deadlocks.py: at its first check the Scout, whose chord
    runs along the upper lane through the Xavier parked beside the rack, is rerouted along the
    lower lane. With the lower lane closed too there is no way round, and its chord is kept;
    without the rack (nothing beside the Xavier but the world's wall) the rule leaves the chord
    to repulsion, as before."""
    from tests.run.test_deadlocks import two_lanes

    for case in ("open lane", "both closed", "no rack"):
        data = two_lanes("qp")
        if case == "both closed":
            data["world"]["obstacles"].append(
                {"polygon": [[-0.2, -1.6], [0.2, -1.6], [0.2, -0.4], [-0.2, -0.4]]}
            )
        if case == "no rack":
            data["world"]["obstacles"] = []
        scenario = parse_scenario(data)
        world = StaticWorld.from_spec(scenario.world)
        agents = make_agents(scenario, "qp", world)
        monitor = ShortcutMonitor(len(agents), 0.1, world=world)
        scout = agents[1]
        before = scout.chord
        assert np.abs(before.poses[:, 1] - 1.0).max() < 1e-9  # along the upper lane
        monitor.check(monitor._every - 1, agents)  # the Scout's turn
        if case == "open lane":
            assert scout.chord.poses[:, 1].min() < -0.4 and monitor.taken[1] == 1
        else:
            assert scout.chord is before and monitor.taken[1] == 0
