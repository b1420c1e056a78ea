"""Runs keep every robot's limits exactly (to rounding): base speed, turn rate and arm joint
speeds, recomputed from the executed poses of fresh runs -- one of every robot kind and drive
of the reference set (a unified holonomic manipulator at its bounds, a parts skid-steer
manipulator among differential bases, holonomic and mixed crowds) -- and of the files the
main job wrote (results/)."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from qpcoord import load_scenario, solve
from qpcoord.results.run import RunResult
from tests.conftest import ROOT

RUNS = sorted((ROOT / "results").glob("*/*/trajectory.npz"))
FRESH = (
    ("paper/fig10_task_consistent.yaml", "qp"), ("paper/fig11_parts.yaml", "qp"),
    ("families/circle-n4-s0.yaml", "force"), ("families/crossing-n4-s0.yaml", "qp"),
)  # fmt: skip
#: The code lets a step reach its bound times 1 + 1e-9 (a planned step at the bound is not
#: clipped for its rounding); the speeds here are recomputed from stored poses, which rounds
#: once more.
TOL = 1.0 + 1e-9 + 1e-12


def check_limits(scenario: Any, poses: np.ndarray, joints: dict[str, np.ndarray]) -> None:
    """Every robot's speed, turn rate and arm joint rates between samples within its model's."""
    dt = scenario.time.dt
    for k, robot in enumerate(scenario.robots):
        model = robot.robot_model()
        step = np.diff(poses[:, k], axis=0)
        speed = np.linalg.norm(step[:, :2], axis=1) / dt
        assert speed.max() <= model.v_max_mps * TOL, (robot.name, speed.max())
        turn = np.abs(np.angle(np.exp(1j * step[:, 2]))) / dt
        assert turn.max() <= model.omega_max_radps * TOL, (robot.name, turn.max())
        if robot.name in joints:
            rate = np.abs(np.diff(joints[robot.name], axis=0)) / dt
            assert rate.max() <= model.arm_speed_max_radps * TOL, (robot.name, rate.max())


def test_the_reference_set_is_there() -> None:
    assert len(RUNS) >= 24


@pytest.mark.parametrize(("problem", "update"), FRESH)
def test_limits_hold_in_a_fresh_run(problem: str, update: str) -> None:
    result: RunResult = solve(load_scenario(ROOT / "problems" / problem), update)
    check_limits(result.scenario, result.poses, result.arm_joints)
    assert result.metrics.success


@pytest.mark.parametrize(
    "path", RUNS, ids=[f"{p.parent.parent.name}-{p.parent.name}" for p in RUNS]
)
def test_limits_hold_in_every_stored_reference_run(path) -> None:  # type: ignore[no-untyped-def]
    from qpcoord import parse_scenario

    data = np.load(path)
    scenario = parse_scenario(json.loads((path.parent / "summary.json").read_text())["scenario"])
    names = [r.name for r in scenario.robots]
    joints = {n: data[f"arm_joints_{n}"] for n in names if f"arm_joints_{n}" in data.files}
    check_limits(scenario, data["poses"], joints)
