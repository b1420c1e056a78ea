"""A lower bound on a scenario's makespan: every robot alone, on its shortest path, at top speed.

For robot ``i`` of top speed ``v_i`` whose shortest path among the static obstacles (grown by its
radius, :mod:`qpcoord.planning.guidance` without a margin) has length ``L_i``, no run can bring it
home before ``L_i / v_i``; the makespan is at least ``max_i L_i / v_i``. Turning, accelerating
and every other robot only add to it.
"""

from __future__ import annotations

import numpy as np

from qpcoord.geometry import polyline_length
from qpcoord.planning.guidance import Guidance
from qpcoord.scenario.schema import Scenario
from qpcoord.world.static import StaticWorld


def alone_times_s(scenario: Scenario) -> list[float]:
    """Each robot's time alone on its shortest path at top speed (s)."""
    world = StaticWorld.from_spec(scenario.world)
    times = []
    for robot in scenario.robots:
        model = robot.robot_model()
        start, goal = np.asarray(robot.start.base[:2]), np.asarray(robot.goal.base[:2])
        path = Guidance.shared(world, model.radius_m, margin_m=0.0).path(start, goal)
        times.append(polyline_length(path) / model.v_max_mps)
    return times


def makespan_lower_bound_s(scenario: Scenario) -> float:
    """``max_i L_i / v_i`` (see the module docstring)."""
    return max(alone_times_s(scenario))
