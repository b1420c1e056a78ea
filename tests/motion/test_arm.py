"""The manipulator's configuration-space motion: least-time segments, bounds, the line held."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from qpcoord.geometry import resample
from qpcoord.motion.arm import ArmState, ManipulatorDrive, point_at_time, segment_times
from qpcoord.robots.catalog import CATALOG
from qpcoord.robots.manipulator import END_EFFECTOR, bullwinkle
from qpcoord.updates.qp.line_hold import LineHold
from qpcoord.updates.qp.mink_tasks import EndEffectorLineTask

MODEL = CATALOG["bullwinkle"]
ARM = np.array([0.0, 0.9, -1.2, 0.3, 0.0])


def test_segment_time_is_set_by_the_slowest_axis() -> None:
    path = np.zeros((4, 8))
    path[1, :2] = [0.3, 0.4]  # 0.5 m of base: 1 s at 0.5 m/s
    path[2] = path[1]
    path[2, 2] = 2.4  # 2.4 rad of yaw: 2 s at 1.2 rad/s
    path[3] = path[2]
    path[3, 5] = -3.0  # 3 rad of one joint: 3 s at 1 rad/s
    np.testing.assert_allclose(segment_times(MODEL, path), [1.0, 2.0, 3.0])


def test_point_at_time_interpolates_within_a_segment_and_stops_at_the_end() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    times = np.array([1.0, 4.0])
    np.testing.assert_allclose(point_at_time(path, times, 0.5), [0.5, 0.0])
    np.testing.assert_allclose(point_at_time(path, times, 3.0), [1.0, 1.0])
    np.testing.assert_allclose(point_at_time(path, times, 9.0), [1.0, 2.0])


def test_drive_respects_every_speed_bound_and_arrives() -> None:
    arm = bullwinkle()
    drive = ManipulatorDrive(MODEL, arm.lower, arm.upper)
    start = np.array([0.0, 0.0, 0.0, *ARM])
    goal = np.array([2.0, 1.0, 1.0, 1.5, 0.2, -0.4, 0.0, 1.0])
    state, dt = ArmState(start), 0.1
    trajectory = [state.q]
    for _ in range(200):
        state = drive.step(state, np.stack([state.q, goal]), dt)
        trajectory.append(state.q)
    q = np.array(trajectory)
    step = np.abs(np.diff(q, axis=0))
    assert np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1).max() <= MODEL.v_max_mps * dt + 1e-12
    assert step[:, 2].max() <= MODEL.omega_max_radps * dt + 1e-12
    assert step[:, 3:].max() <= MODEL.arm_speed_max_radps * dt + 1e-12
    np.testing.assert_allclose(q[-1], goal, atol=1e-12)
    # Straight in configuration space: every sample is on the start-goal segment.
    s = (q - start) @ (goal - start) / np.dot(goal - start, goal - start)
    np.testing.assert_allclose(q, start + s[:, None] * (goal - start), atol=1e-12)


def test_drive_starts_at_rest_and_ramps_up() -> None:
    arm = bullwinkle()
    drive = ManipulatorDrive(MODEL, arm.lower, arm.upper)
    start = np.array([0.0, 0.0, 0.0, *ARM])
    goal = start + np.array([4.0, 0, 0, 0, 0, 0, 0, 0])
    first = drive.step(ArmState(start), np.stack([start, goal]), 0.1)
    assert first.q[0] == pytest.approx(MODEL.a_max_mps2 * 0.1 * 0.1)


def test_held_drive_keeps_the_end_effector_on_its_line_within_every_bound() -> None:
    arm = bullwinkle()
    start = np.array([-1.0, 0.0, 0.0, *ARM])
    goal = np.array([1.0, 0.0, 0.0, *ARM])
    ee = arm.index(END_EFFECTOR)
    line = EndEffectorLineTask(END_EFFECTOR, arm.positions(start)[ee], arm.positions(goal)[ee])
    mj = mujoco.MjModel.from_xml_path(str(arm.path))
    hold = LineHold(mj, line, arm.lower, arm.upper, step_max=0.3)
    drive = ManipulatorDrive(MODEL, arm.lower, arm.upper, hold.hold)
    # A detour whose middle way pose is on the line but whose interpolation is not.
    middle = hold.hold(np.array([0.0, -0.4, 0.0, *ARM]))
    assert middle is not None
    path = np.stack([start, middle, goal])
    dt = 0.1
    state = ArmState(start)
    for _ in range(80):
        before = state.q
        state = drive.step(state, np.vstack([state.q[None], path[1:]]), dt)
        if len(path) == 3 and np.linalg.norm(state.q - middle) < 0.05:  # passed
            path = path[[0, 2]]
        p = arm.positions(state.q)[ee]
        assert np.linalg.norm(line.E @ (p - line.start)) <= 1e-9
        assert drive.within_bounds(before, state.q, dt)
    np.testing.assert_allclose(state.q, goal, atol=1e-6)


def test_resample_works_in_any_dimension() -> None:
    path = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.0, 1.0]])
    np.testing.assert_allclose(
        resample(path, 4), [[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 0, 1]], atol=1e-12
    )
