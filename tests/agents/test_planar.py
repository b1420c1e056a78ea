"""Planar bases through the Agent protocol: the update sees what the force reference sees,
commands do not move a robot until applied, tracked bases ask the planner only when due."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.agents.factory import make_agents
from qpcoord.agents.planar import HolonomicAgent, PlanarAgent, TrackedAgent
from qpcoord.agents.protocol import Command, Horizon
from qpcoord.motion.base import BaseState
from qpcoord.updates.force import ForceUpdate
from qpcoord.world.obstacles import ObstacleField
from tests.agents.fakes import WORLD, neighbour, one_robot, surroundings


def agent(model: str = "xavier", **method: object) -> PlanarAgent:
    (a,) = make_agents(
        one_robot(model, [-3.0, 0.0, 0.0], [3.0, 0.0, 0.0], **method), "force", WORLD
    )
    assert isinstance(a, PlanarAgent)
    return a


def test_the_update_sees_a_neighbour_as_the_force_reference_does() -> None:
    a = agent()
    reference = a.chord.poses.copy()
    a.update(surroundings(neighbour(0.0, 0.3)), iterations=5)
    field = ObstacleField(
        disc_centres=np.array([[0.0, 0.3]]),
        disc_radii_m=np.array([0.3]),
        bounds=WORLD.bounds,
        ranges_m=np.concatenate([[0.8], a.static_ranges_m]),
    )
    chord = type(a.chord)(reference, a.chord.modification)
    ForceUpdate().update(chord, field, a.params, 5)
    np.testing.assert_array_equal(a.chord.poses, chord.poses)
    assert a.chord.poses[1:-1, 1].min() < -1e-3  # bent away from the robot above the line


def test_a_robot_out_of_range_leaves_the_straight_chord_alone() -> None:
    a = agent()
    before = a.chord.poses.copy()
    a.update(surroundings(neighbour(0.0, 4.0)), iterations=5)
    np.testing.assert_allclose(a.chord.poses, before, atol=1e-12)


def test_a_command_moves_nothing_until_applied_and_apply_executes_it() -> None:
    a = agent()
    start = a.state
    command = a.command(0.0, 0.1)
    assert a.state == start and command.state.x_m > start.x_m
    held = Command(BaseState(start.x_m, start.y_m, start.theta_rad))  # a command changed to stop
    a.apply(held, 0.0, 0.1)
    assert a.state == held.state


def test_the_holonomic_base_reaches_its_goal_and_settles() -> None:
    a = agent()
    for step in range(200):
        a.prepare()
        a.update(surroundings(), 3)
        a.apply(a.command(step * 0.1, 0.1), step * 0.1, 0.1)
        if a.settled(0.1):
            break
    assert a.settled(0.1) and np.linalg.norm(a.state.position - a.goal) <= 0.05
    assert isinstance(a, HolonomicAgent)


def test_a_tracked_base_goes_to_the_level_planner_only_when_a_replan_is_due() -> None:
    a = agent("scout2")
    assert isinstance(a, TrackedAgent) and a.needs_plan()
    due = a.plan_request(Horizon(0.0, 0.1, 20, renew=True))
    assert due.base is a.base and due.future is None
    assert a.plan_request(Horizon(0.0, 0.1, 20, renew=False)).base is None


def test_a_chord_planned_base_renews_its_own_plan_every_sampling_time() -> None:
    a = agent("scout2", base_planner="chord")
    request = a.plan_request(Horizon(0.0, 0.1, 20, renew=False))
    assert isinstance(a, TrackedAgent) and a.base is not None and a.base.plan is not None
    assert request.base is None and request.future is not None
    assert request.future.shape == (21, 2) and not a.needs_plan()
    # The plan heads for the goal: its last knot is ahead of the start along x.
    assert request.future[-1, 0] > request.future[0, 0] + 0.5


@pytest.mark.parametrize("model", ["xavier", "scout2"])
def test_a_holonomic_prediction_is_computed_only_when_asked(model: str) -> None:
    a = agent(model)
    request = a.plan_request(Horizon(0.0, 0.1, 10, renew=True))
    if isinstance(a, HolonomicAgent):
        assert request.future is None and request.predict is not None
        future = request.predicted()
        assert future is not None and future.shape == (11, 2)
        assert np.all(np.diff(future[:, 0]) >= 0.0)  # it moves toward its goal
