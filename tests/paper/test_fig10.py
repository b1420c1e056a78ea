"""Paper Fig. 10 (task-consistent motion) on problems/paper/fig10_task_consistent.yaml.

Bullwinkle's base must detour around a parked Scout while its end effector moves straight over
it: with ``qp`` the line is a hard constraint, with ``force`` the end effector's k_c is 500 times
the others' (the paper's setting), which only approximates it.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from qpcoord import RunResult, load_scenario, solve
from qpcoord.errors import UnsupportedError
from qpcoord.output.plots_arm import base_offset_m
from qpcoord.robots.manipulator import bullwinkle
from qpcoord.scenario.schema import Scenario
from tests.conftest import PAPER

ROBOT = "bullwinkle"


def scenario() -> Scenario:
    return load_scenario(PAPER / "fig10_task_consistent.yaml")


def with_elastic(elastic: dict[str, float]) -> Scenario:
    sc = scenario()
    robots = [
        r.model_copy(update={"elastic": elastic}) if r.name == ROBOT else r for r in sc.robots
    ]
    return sc.model_copy(update={"robots": robots})


@cache
def run(update: str, equal_k_c: bool = False) -> RunResult:
    sc = with_elastic({"base": 1.0, "ee": 1.0}) if equal_k_c else scenario()
    return solve(sc, update)


def ee_deviation(result: RunResult) -> float:
    return result.robot_metrics[result.robot_names.index(ROBOT)].ee_line_dev_max_m


def test_qp_keeps_the_end_effector_on_its_line_while_the_base_detours() -> None:
    result = run("qp")
    assert ee_deviation(result) <= 1e-9 + 1e-12  # mink's line hold, to its tolerance
    assert result.ee_line_failures == 0
    assert base_offset_m(result, ROBOT) >= 0.3
    assert result.metrics.collisions == 0
    assert result.metrics.success
    assert result.solver_failures == 0


def test_force_with_500x_end_effector_approximates_the_line_only() -> None:
    force, qp = run("force"), run("qp")
    assert force.metrics.collisions == 0
    assert force.metrics.success
    assert np.isfinite(force.metrics.ee_line_dev_max_m)
    assert ee_deviation(force) >= 10.0 * max(ee_deviation(qp), 1e-6)
    assert base_offset_m(force, ROBOT) >= 0.3


def test_equal_k_c_lets_the_end_effector_deviate() -> None:
    stiff, equal = run("force"), run("force", equal_k_c=True)
    assert equal.metrics.collisions == 0
    assert ee_deviation(equal) >= 3.0 * ee_deviation(stiff)
    assert ee_deviation(equal) >= 0.5


@pytest.mark.parametrize("update", ["force", "qp"])
def test_joint_limits_and_speed_bounds_hold(update: str) -> None:
    result = run(update)
    arm = bullwinkle()
    q = result.configurations(ROBOT)
    assert np.all(q >= arm.lower) and np.all(q <= arm.upper)
    dt = result.scenario.time.dt
    step = np.abs(np.diff(q, axis=0))
    slack = 1.0 + 1e-9  # exactly, to rounding, though the QP's motion is held on the line
    assert np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1).max() <= 0.5 * dt * slack
    assert step[:, 3:].max() <= 1.0 * dt * slack


def test_the_arm_ends_at_its_goal_joints() -> None:
    for update in ("force", "qp"):
        q = run(update).configurations(ROBOT)[-1]
        goal = scenario().robots[1].goal
        assert goal.arm is not None
        np.testing.assert_allclose(
            q[3:], np.asarray(goal.arm), atol=scenario().method.heading_tolerance
        )


def test_the_arm_clearance_counts_in_the_metrics() -> None:
    # The Scout is 0.35 m tall and the end effector passes 0.10 m over it: the tightest gap of
    # the QP run is the arm's, not the base's.
    result = run("qp")
    arm_over_top = result.metrics.min_clearance_m
    assert 0.0 < arm_over_top < 0.2  # the end effector passes over the Scout's top
    bases = np.linalg.norm(
        result.trajectory("bullwinkle")[:, :2] - result.trajectory("scout")[:, :2], axis=1
    )
    assert bases.min() - 0.45 - 0.205 > arm_over_top  # the bases keep more room than the arm


def test_the_end_effector_line_needs_the_unified_application() -> None:
    sc = scenario()
    sc = sc.model_copy(update={"method": sc.method.model_copy(update={"application": "parts"})})
    with pytest.raises(UnsupportedError, match="unified"):
        solve(sc, "qp")
