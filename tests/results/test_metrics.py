"""Metrics are computed from trajectories alone; check them on constructed motions."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from qpcoord.results.metrics import (
    Geometry,
    count_events,
    evaluate,
    jerk_integral,
    obstacle_clearance,
    pair_clearance,
    time_to_goal,
)

OPEN = Geometry(
    radii_m=np.array([0.3, 0.3]),
    circles=(),
    polygons=(),
    bounds=np.array([-10.0, -10.0, 10.0, 10.0]),
)


def test_continuous_clearance_catches_discs_passing_through_each_other_between_samples() -> None:
    # Two discs swap places in one sampling period: at both samples they are 4 m apart.
    positions = np.array([[[-2.0, 0.0], [2.0, 0.0]], [[2.0, 0.0], [-2.0, 0.0]]])
    sampled = np.linalg.norm(positions[:, 0] - positions[:, 1], axis=1) - 0.6
    assert sampled.min() > 3.0
    gap = pair_clearance(positions, OPEN.radii_m)
    assert gap[0, 0, 1] == pytest.approx(-0.6)
    assert count_events(gap[:, [0], [1]]) == 1


def test_continuous_clearance_to_a_thin_polygon_crossed_between_samples() -> None:
    wall = np.array([[-0.05, -3.0], [0.05, -3.0], [0.05, 3.0], [-0.05, 3.0]])
    geometry = Geometry(radii_m=np.array([0.2]), circles=(), polygons=(wall,), bounds=OPEN.bounds)
    positions = np.array([[[-1.0, 0.0]], [[1.0, 0.0]]])
    assert obstacle_clearance(positions, geometry)[0, 0, 0] == pytest.approx(-0.2)


def test_collision_events_count_separate_intervals() -> None:
    clearance = np.array([1.0, -0.1, -0.2, 0.5, -0.1, 0.3])[:, None]
    assert count_events(clearance) == 2


def test_constant_velocity_has_zero_jerk_and_a_kink_has_some() -> None:
    t = np.arange(50) * 0.1
    straight = np.stack([0.5 * t, 0.2 * t], axis=1)[:, None]
    assert jerk_integral(straight, 0.1)[0] == pytest.approx(0.0, abs=1e-18)
    kinked = straight.copy()
    kinked[25:, 0, 1] += 0.3 * (t[25:] - t[25])
    assert jerk_integral(kinked, 0.1)[0] > 1.0


def test_time_to_goal_is_the_last_entry_into_the_tolerance() -> None:
    t = np.arange(6.0)
    assert time_to_goal(t, np.array([3.0, 0.01, 0.5, 0.02, 0.01, 0.0]), 0.05) == 3.0
    assert np.isnan(time_to_goal(t, np.array([3.0, 2.0, 1.0, 0.5, 0.2, 0.1]), 0.05))


def test_evaluate_path_ratio_and_success() -> None:
    t = np.linspace(0.0, 2.0, 21)
    a = np.stack([-1.0 + t, np.zeros_like(t)], axis=1)
    b = np.stack([np.full_like(t, 5.0), 5.0 - 0.5 * t], axis=1)
    run, robots = evaluate(
        names=["a", "b"],
        times=t,
        positions=np.stack([a, b], axis=1),
        starts=np.array([[-1.0, 0.0], [5.0, 5.0]]),
        goals=np.array([[1.0, 0.0], [5.0, 3.0]]),
        geometry=OPEN,
        goal_tolerance_m=0.05,
        tracking_err_max_m=np.zeros(2),
        ee_line_dev_max_m=np.full(2, np.nan),
    )
    assert robots[0].path_ratio == pytest.approx(1.0)
    assert not robots[1].reached and not run.success
    assert run.collisions == 0 and np.isnan(run.makespan_s)


def test_an_arm_in_contact_is_a_collision_and_its_clearance_counts() -> None:
    t = np.linspace(0.0, 2.0, 21)
    a = np.stack([-1.0 + t, np.zeros_like(t)], axis=1)
    b = np.stack([np.full_like(t, 5.0), np.full_like(t, 5.0)], axis=1)
    arm = np.full((21, 2), np.inf)
    arm[:, 0] = 0.4
    arm[5:8, 0] = -0.02  # one contact interval of robot a's arm
    arm[12:14, 0] = -0.01  # and a second one
    kwargs: dict[str, Any] = dict(
        names=["a", "b"],
        times=t,
        positions=np.stack([a, b], axis=1),
        starts=np.array([[-1.0, 0.0], [5.0, 5.0]]),
        goals=np.array([[1.0, 0.0], [5.0, 5.0]]),
        geometry=OPEN,
        goal_tolerance_m=0.05,
        tracking_err_max_m=np.zeros(2),
        ee_line_dev_max_m=np.array([0.01, np.nan]),
    )
    run, robots = evaluate(**kwargs, arm_clearance_m=arm)
    assert run.collisions == 2 and not run.success
    assert robots[0].min_clearance_m == pytest.approx(-0.02)
    assert run.ee_line_dev_max_m == pytest.approx(0.01)
    _, robots = evaluate(**kwargs, arm_at_goal=np.array([False, True]))
    assert not robots[0].reached and robots[1].reached


def test_a_manipulator_arrives_when_its_arm_does() -> None:
    """Robot b's base stands at its goal from the start while its arm moves until t = 1.5 s:
    its time to goal is when every joint is within the tolerance (1.4 s), not 0; a bare
    base's is untouched."""
    t = np.linspace(0.0, 2.0, 21)
    a = np.stack([-1.0 + t, np.zeros_like(t)], axis=1)
    b = np.stack([np.full_like(t, 5.0), np.full_like(t, 5.0)], axis=1)
    error = np.zeros((21, 2))
    error[:, 1] = np.clip(1.5 - t, 0.0, None)  # b's largest joint error from its goal (rad)
    kwargs: dict[str, Any] = dict(
        names=["a", "b"], times=t, positions=np.stack([a, b], axis=1),
        starts=np.array([[-1.0, 0.0], [5.0, 5.0]]), goals=np.array([[1.0, 0.0], [5.0, 5.0]]),
        geometry=OPEN, goal_tolerance_m=0.05, tracking_err_max_m=np.zeros(2),
        ee_line_dev_max_m=np.full(2, np.nan),
    )  # fmt: skip
    _, base_only = evaluate(**kwargs)
    assert base_only[1].time_to_goal_s == 0.0
    run, robots = evaluate(**kwargs, arm_goal_error=error, arm_tolerance_rad=0.1)
    assert robots[1].time_to_goal_s == pytest.approx(1.4)  # the first sample with error <= 0.1
    assert robots[0].time_to_goal_s == pytest.approx(2.0) and run.makespan_s == pytest.approx(2.0)
