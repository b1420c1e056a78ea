"""Bullwinkle's MJCF model: MuJoCo and Pinocchio agree, and both match finite differences."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from qpcoord.robots.catalog import CATALOG
from qpcoord.robots.manipulator import Manipulator, bullwinkle
from qpcoord.robots.model import BULLWINKLE_MJCF

RNG = np.random.default_rng(5)


def random_q(arm: Manipulator) -> np.ndarray:
    base = np.array([RNG.uniform(-3, 3), RNG.uniform(-3, 3), RNG.uniform(-np.pi, np.pi)])
    return np.concatenate([base, RNG.uniform(arm.lower[3:], arm.upper[3:])])


def mujoco_sites(q: np.ndarray, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    model = mujoco.MjModel.from_xml_path(str(BULLWINKLE_MJCF))
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    positions, jacobians = [], []
    for name in names:
        sid = model.site(name).id
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, None, sid)
        positions.append(data.site_xpos[sid].copy())
        jacobians.append(jacp)
    return np.array(positions), np.array(jacobians)


def test_model_follows_the_conventions() -> None:
    arm = bullwinkle()
    assert arm.dof == 8 and arm.arm_dof == CATALOG["bullwinkle"].arm_dof == 5
    names = [c.name for c in arm.control_points]
    assert names[0] == "cp_base" and "cp_ee" in names and len(names) == 5
    assert arm.control_points[0].radius_m == pytest.approx(CATALOG["bullwinkle"].radius_m)


def test_mujoco_and_pinocchio_agree_on_positions_and_jacobians() -> None:
    arm = bullwinkle()
    names = [c.name for c in arm.control_points]
    for _ in range(25):
        q = random_q(arm)
        p_mj, j_mj = mujoco_sites(q, names)
        np.testing.assert_allclose(arm.positions(q), p_mj, atol=1e-10)
        np.testing.assert_allclose(arm.jacobians(q), j_mj, atol=1e-10)


def test_jacobians_match_finite_differences() -> None:
    arm = bullwinkle()
    h = 1e-6
    for _ in range(10):
        q = random_q(arm)
        fd = np.stack(
            [
                (arm.positions(q + h * e) - arm.positions(q - h * e)) / (2 * h)
                for e in np.eye(arm.dof)
            ],
            axis=-1,
        )
        np.testing.assert_allclose(arm.jacobians(q), fd, atol=1e-7)


def test_base_pose_moves_every_control_point_rigidly() -> None:
    arm = bullwinkle()
    q = random_q(arm)
    moved = q.copy()
    moved[:2] += [1.0, -2.0]
    np.testing.assert_allclose(
        arm.positions(moved) - arm.positions(q), np.tile([1.0, -2.0, 0.0], (5, 1)), atol=1e-12
    )
    np.testing.assert_allclose(arm.positions(q)[0], [q[0], q[1], 0.275], atol=1e-12)  # cp_base
