"""Automatic priorities: the ordering rule, and the swap that revises it when a robot is stuck.

**Ordering rule** (longest path first, after van den Berg and Overmars, "Prioritized motion
planning for multiple robots", IROS 2005). Every robot to be ranked -- those with
``priority: auto``, or all with ``method.priority: auto`` -- is ordered by the length of its
guided path (the shortest path to its goal among the static obstacles grown by its radius, see
:mod:`qpcoord.planning.guidance`), longest first; ties by the larger footprint, then by the
order of the file. A robot with the longest way to go has the fewest alternatives, so the others
give way to it. The ranked robots take priorities ``p_0 + 1, p_0 + 2, ...`` below the highest
number any robot was given (``p_0``; 0 if none), so a number in the file always outranks auto.

**Revision on deadlock** (in the spirit of revised prioritized planning, Čáp, Novák, Kleiner and
Selecký, T-ASE 2015: priorities are a means, not a given). When the deadlock monitor finds a
ranked robot stuck, it swaps priorities with the highest-priority ranked robot among those that
block it, if that one outranks it and the two have not swapped before: the robot that was
giving way now has the right of way (see :mod:`qpcoord.run.deadlocks`). A blocker that is still
gaining on its own goal is passing, not blocking: it keeps its right of way for one more window.
Each pair swaps at most once, so the revision ends (at most ``n (n - 1) / 2`` swaps) instead of
handing the right of way back and forth. Priorities given in the file are never changed.
"""

from __future__ import annotations

import numpy as np

from qpcoord.geometry import polyline_length
from qpcoord.planning.guidance import Guidance
from qpcoord.scenario.schema import Scenario
from qpcoord.world.static import StaticWorld


def ranked(scenario: Scenario) -> list[bool]:
    """Which robots the ordering rule ranks."""
    everyone = scenario.method.priority == "auto"
    return [everyone or r.priority == "auto" for r in scenario.robots]


def guided_length_m(
    world: StaticWorld, radius_m: float, start: np.ndarray, goal: np.ndarray
) -> float:
    """Length of the shortest path among the static obstacles grown by ``radius_m``."""
    return polyline_length(Guidance.shared(world, radius_m).path(start, goal))


def resolve_priorities(scenario: Scenario, world: StaticWorld) -> Scenario:
    """``scenario`` with every ranked robot's priority a number (see the module docstring)."""
    rank = ranked(scenario)
    if not any(rank):
        return scenario
    given = [r.priority for r, auto in zip(scenario.robots, rank, strict=True) if not auto]
    top = max((p for p in given if p != "auto"), default=0)
    keys = []
    for k, (robot, auto) in enumerate(zip(scenario.robots, rank, strict=True)):
        if not auto:
            continue
        radius = robot.robot_model().radius_m
        start, goal = np.asarray(robot.start.base[:2]), np.asarray(robot.goal.base[:2])
        length = guided_length_m(world, radius, start, goal)
        keys.append((-round(length, 9), -radius, k))
    order = [k for *_, k in sorted(keys)]
    priority = {k: int(top) + 1 + n for n, k in enumerate(order)}
    robots = [
        r.model_copy(update={"priority": priority[k]}) if k in priority else r
        for k, r in enumerate(scenario.robots)
    ]
    return scenario.model_copy(update={"robots": robots})
