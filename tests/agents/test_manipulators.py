"""Manipulators through the Agent protocol, unified and parts (paper Sect. 4)."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.agents.factory import KINDS, kind_of, make_agents
from qpcoord.agents.parts import PartsAgent
from qpcoord.agents.planar import HolonomicAgent, TrackedAgent
from qpcoord.agents.protocol import Horizon
from qpcoord.agents.unified import UnifiedAgent
from qpcoord.chords.chord import Chord
from qpcoord.robots.catalog import robot_model
from qpcoord.scenario import parse_scenario
from qpcoord.scenario.schema import Scenario
from qpcoord.updates.force import ArmForceUpdate
from qpcoord.world.obstacles3d import ObstacleField3D
from tests.agents.fakes import WORLD, neighbour, surroundings
from tests.conftest import scenario_dict

ARM = [0.0, 0.9, -1.2, 0.3, 0.0]


def manipulator(application: str, drive: str | None = "holonomic", **task: bool) -> Scenario:
    robot = {
        "name": "b",
        "model": "bullwinkle",
        "start": {"base": [-3.0, 0.0, 0.0], "arm": ARM},
        "goal": {"base": [3.0, 0.0, 0.0], "arm": ARM},
        "elastic": {"base": 1.0, "ee": 50.0},
        **({"drive": drive} if drive else {}),
        **({"task": task} if task else {}),
    }
    method = {"update": "force", "application": application, "alpha": 0.005}
    return parse_scenario(scenario_dict(robots=[robot], method=method))


def test_the_unified_update_sees_a_robot_as_the_arm_reference_does() -> None:
    (a,) = make_agents(manipulator("unified"), "force", WORLD)
    assert isinstance(a, UnifiedAgent)
    reference = Chord(a.chord.poses.copy(), a.chord.modification)
    a.update(surroundings(neighbour(0.0, 0.2, 0.2, height=0.35)), iterations=4)
    field = ObstacleField3D(
        centres=np.array([[0.0, 0.2]]), radii_m=np.array([0.2]), heights_m=np.array([0.35]),
        bounds=WORLD.bounds, ranges_m=np.concatenate([[0.8], a.arm.static_ranges_m]),
    )  # fmt: skip
    ArmForceUpdate(a.arm.arm).update(reference, field, a.arm.params, 4)
    np.testing.assert_array_equal(a.chord.poses, reference.poses)
    assert not np.allclose(a.chord.poses[1:-1, 1], 0.0)  # the base detours


def test_a_unified_command_is_applied_as_given_and_the_base_follows_the_configuration() -> None:
    (a,) = make_agents(manipulator("unified"), "force", WORLD)
    assert isinstance(a, UnifiedAgent)
    q0 = a.arm.state.q.copy()
    command = a.command(0.0, 0.1)
    np.testing.assert_array_equal(a.arm.state.q, q0)  # nothing moved yet
    assert command.q is not None
    a.apply(command, 0.0, 0.1)
    np.testing.assert_array_equal(a.arm.state.q, command.q)
    assert (a.state.x_m, a.state.y_m) == (command.q[0], command.q[1])
    speed = np.hypot(*(command.q[:2] - q0[:2])) / 0.1
    assert 0.0 < speed <= a.model.v_max_mps + 1e-12
    sample = a.sample()
    assert sample.joints is not None and sample.joints.shape == (5,)


def test_a_unified_manipulator_on_a_unicycle_rolls_its_chord_out_as_a_plan() -> None:
    (a,) = make_agents(manipulator("unified", drive=None), "force", WORLD)
    assert isinstance(a, UnifiedAgent) and a.base is not None and a.needs_plan()
    request = a.plan_request(Horizon(0.0, 0.1, 15, renew=True))
    assert a.base.plan is not None and a.arm.joint_plan is not None
    assert request.future is not None and request.future.shape == (16, 2)
    assert request.base is None  # not one of the level NLP's bases


def test_parts_keep_the_arm_chord_on_the_executed_base() -> None:
    (a,) = make_agents(manipulator("parts", drive=None), "force", WORLD)
    assert isinstance(a, PartsAgent) and isinstance(a.base, TrackedAgent)
    assert a.arm.chord is not None
    a.prepare()
    base = np.array([a.state.x_m, a.state.y_m, a.state.theta_rad])
    np.testing.assert_array_equal(a.arm.chord.poses[:, :3], np.tile(base, (22, 1)))
    report = a.update(surroundings(neighbour(-2.0, 0.6)), iterations=2)
    assert report.failures == 0
    a.plan_request(Horizon(0.0, 0.1, 15, renew=False))  # no plan: the base stands
    a.apply(a.command(0.0, 0.1), 0.0, 0.1)
    np.testing.assert_allclose(a.arm.state.q[:3], [a.state.x_m, a.state.y_m, a.state.theta_rad])


def test_parts_on_a_holonomic_base_move_the_arm_too() -> None:
    s = manipulator("parts")
    robot = s.robots[0].model_copy(
        update={"goal": s.robots[0].goal.model_copy(update={"arm": [0.5, 0.9, -1.2, 0.3, 0.0]})}
    )
    (a,) = make_agents(s.model_copy(update={"robots": [robot]}), "force", WORLD)
    assert isinstance(a, PartsAgent) and isinstance(a.base, HolonomicAgent)
    q0 = a.arm.state.q[3:].copy()
    for step in range(3):
        a.prepare()
        a.apply(a.command(step * 0.1, 0.1), step * 0.1, 0.1)
    assert a.arm.state.q[3] > q0[0]  # the first joint turns toward its goal


@pytest.mark.parametrize(
    ("model", "arm", "application", "kind"),
    [
        ("xavier", False, "parts", "planar base"),
        ("scout2", False, "parts", "planar base"),
        ("bullwinkle", False, "unified", "planar base"),
        ("bullwinkle", True, "unified", "unified manipulator"),
        ("bullwinkle", True, "parts", "parts manipulator"),
    ],
)
def test_the_factory_picks_the_kind(model: str, arm: bool, application: str, kind: str) -> None:
    pose = {"base": [0.0, 0.0, 0.0], **({"arm": ARM} if arm else {})}
    robot = {"name": "r", "model": model, "start": pose, "goal": {**pose, "base": [1.0, 0, 0]}}
    s = parse_scenario(scenario_dict(robots=[robot], method={"application": application}))
    spec = s.robots[0]
    assert kind_of(spec, robot_model(spec.model, spec.drive), s.method).name == kind
    assert [k.name for k in KINDS][-1] == "planar base"  # the catch-all comes last
