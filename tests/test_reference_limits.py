"""Every run of the reference set keeps every robot's limits exactly (to rounding): base speed,
turn rate and arm joint speeds, read from the files the main job writes (results/)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from qpcoord.robots.catalog import robot_model
from tests.conftest import ROOT

RUNS = sorted((ROOT / "results").glob("*/*/trajectory.npz"))
#: The code lets a step reach its bound times 1 + 1e-9 (a planned step at the bound is not
#: clipped for its rounding); the speeds here are recomputed from stored poses, which rounds
#: once more.
TOL = 1.0 + 1e-9 + 1e-12


def test_the_reference_set_is_there() -> None:
    assert len(RUNS) >= 24


@pytest.mark.parametrize(
    "path", RUNS, ids=[f"{p.parent.parent.name}-{p.parent.name}" for p in RUNS]
)
def test_limits_hold_in_every_reference_run(path) -> None:  # type: ignore[no-untyped-def]
    data = np.load(path)
    scenario = json.loads((path.parent / "summary.json").read_text())["scenario"]
    dt = scenario["time"]["dt"]
    poses = data["poses"]
    for k, robot in enumerate(scenario["robots"]):
        model = robot_model(robot["model"], robot["drive"])
        step = np.diff(poses[:, k], axis=0)
        speed = np.linalg.norm(step[:, :2], axis=1) / dt
        assert speed.max() <= model.v_max_mps * TOL, (robot["name"], speed.max())
        turn = np.abs(np.angle(np.exp(1j * step[:, 2]))) / dt
        assert turn.max() <= model.omega_max_radps * TOL, (robot["name"], turn.max())
        joints = f"arm_joints_{robot['name']}"
        if joints in data.files:
            rate = np.abs(np.diff(data[joints], axis=0)) / dt
            assert rate.max() <= model.arm_speed_max_radps * TOL, (robot["name"], rate.max())
