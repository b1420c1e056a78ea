"""Drives respect their limits and bring the base to the goal."""

from __future__ import annotations

import itertools

import numpy as np

from qpcoord.geometry import wrap_angle
from qpcoord.motion.base import BaseState, HolonomicDrive, UnicycleDrive
from qpcoord.robots.catalog import CATALOG

DT = 0.1


def run(
    drive: HolonomicDrive | UnicycleDrive,
    state: BaseState,
    goal: np.ndarray,
    heading: float,
    steps: int,
) -> list[BaseState]:
    states = [state]
    for _ in range(steps):
        state = drive.step(state, np.vstack([state.position, goal]), heading, DT)
        states.append(state)
    return states


def test_unicycle_reaches_goal_behind_it_within_bounds() -> None:
    model = CATALOG["bullwinkle"]
    states = run(
        UnicycleDrive(model, 0.05), BaseState(0.0, 0.0, 0.0), np.array([-2.0, 1.0]), np.pi / 2, 400
    )
    final = states[-1]
    assert np.linalg.norm(final.position - [-2.0, 1.0]) <= 0.05
    assert abs(float(wrap_angle(final.theta_rad - np.pi / 2))) <= 0.1
    v = np.array([s.v_mps for s in states])
    w = np.array([s.omega_radps for s in states])
    assert np.all(np.abs(v) <= model.v_max_mps + 1e-12)
    assert np.all(np.abs(w) <= model.omega_max_radps + 1e-12)
    assert np.all(np.abs(v) + np.abs(w) * model.track_m / 2 <= model.wheel_speed_max_mps + 1e-12)
    assert np.all(np.abs(np.diff(v)) <= model.a_max_mps2 * DT + 1e-12)
    # Unicycle kinematics: the displacement of every step lies along the heading's arc.
    for s0, s1 in itertools.pairwise(states):
        d = s1.position - s0.position
        mid = s0.theta_rad + 0.5 * s1.omega_radps * DT
        assert abs(-np.sin(mid) * d[0] + np.cos(mid) * d[1]) < 1e-9


def test_holonomic_moves_sideways_with_bounded_acceleration() -> None:
    model = CATALOG["xavier"]
    states = run(HolonomicDrive(model), BaseState(0.0, 0.0, 0.0), np.array([0.0, 2.0]), 0.0, 100)
    assert np.linalg.norm(states[-1].position - [0.0, 2.0]) < 1e-3
    vel = np.array([s.vel_mps for s in states])
    assert np.all(np.linalg.norm(np.diff(vel, axis=0), axis=1) <= model.a_max_mps2 * DT + 1e-9)
    assert np.all(np.linalg.norm(vel, axis=1) <= model.v_max_mps + 1e-12)
