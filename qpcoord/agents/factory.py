"""Which kind of agent a scenario robot becomes: the first row of :data:`KINDS` that matches.

A new kind is one module in :mod:`qpcoord.agents` and one row here (``docs/extending.md``).
Builders are named by module so that a kind's heavy dependencies (MuJoCo and Pinocchio for a
manipulator) are imported only when a scenario has such a robot.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from qpcoord.agents.protocol import Agent
from qpcoord.robots.model import RobotModel
from qpcoord.scenario.schema import Method, Robot, Scenario
from qpcoord.world.static import StaticWorld

#: ``build(index, robot, model, update, method, world)``, the signature of every builder.
Builder = Callable[[int, Robot, RobotModel, str, Method, StaticWorld], Agent]


def _has_arm(robot: Robot, model: RobotModel) -> bool:
    """A manipulator model whose start and goal give arm joints (without them, its base)."""
    return bool(model.arm_dof) and robot.start.arm is not None


@dataclass(frozen=True)
class Kind:
    """One row: when a robot is of this kind, and what builds it -- a builder, or the
    ``module:function`` of one, imported when a robot of the kind is built."""

    name: str
    matches: Callable[[Robot, RobotModel, Method], bool]
    builder: str | Builder

    def build(self) -> Builder:
        if not isinstance(self.builder, str):
            return self.builder
        module, function = self.builder.split(":")
        built: Builder = getattr(importlib.import_module(module), function)
        return built


KINDS: tuple[Kind, ...] = (
    Kind(
        "unified manipulator",
        lambda r, model, m: _has_arm(r, model) and m.application == "unified",
        "qpcoord.agents.unified:make_unified",
    ),
    Kind(
        "parts manipulator",
        lambda r, model, m: _has_arm(r, model) and m.application == "parts",
        "qpcoord.agents.parts:make_parts",
    ),
    Kind("planar base", lambda r, model, m: True, "qpcoord.agents.planar:make_planar"),
)


def kind_of(
    robot: Robot, model: RobotModel, method: Method, kinds: tuple[Kind, ...] | None = None
) -> Kind:
    return next(k for k in (KINDS if kinds is None else kinds) if k.matches(robot, model, method))


def make_agents(
    scenario: Scenario, update: str, world: StaticWorld, kinds: tuple[Kind, ...] | None = None
) -> list[Agent]:
    """One agent per scenario robot, in file order, of the first of ``kinds`` (default
    :data:`KINDS`) that matches."""
    agents = []
    for index, robot in enumerate(scenario.robots):
        model = robot.robot_model()
        build = kind_of(robot, model, scenario.method, kinds).build()
        agents.append(build(index, robot, model, update, scenario.method, world))
    return agents
