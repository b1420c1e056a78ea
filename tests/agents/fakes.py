"""Small hand-made surroundings for testing robot kinds without a run loop."""

from __future__ import annotations

import numpy as np

from qpcoord.agents.protocol import Neighbour, Surroundings
from qpcoord.scenario import parse_scenario
from qpcoord.scenario.schema import Scenario
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict

WORLD = StaticWorld.from_spec(parse_scenario(scenario_dict()).world)


def neighbour(
    x: float, y: float, radius: float = 0.3, *, parked: bool = False, height: float = 1.0
) -> Neighbour:
    """A robot standing at ``(x, y)`` whose chord is that point."""
    chord = np.tile([x, y], (22, 1))
    return Neighbour(np.array([x, y]), radius, height, parked, chord, 1, 0.6)


def surroundings(
    *robots: Neighbour, repulsion: str = "current", d_r: float = 0.8, travel: float = 1.0
) -> Surroundings:
    return Surroundings(tuple(robots), WORLD, WORLD.field_3d(), repulsion, d_r, travel)


def one_robot(model: str, start: list[float], goal: list[float], **method: object) -> Scenario:
    robot = {"name": "a", "model": model, "start": start, "goal": goal}
    return parse_scenario(scenario_dict(robots=[robot], method={"update": "force", **method}))
