"""The manipulator's chord: Jᵀf reference and the mink QP with the end-effector line (Fig. 10)."""

from __future__ import annotations

import numpy as np
import pytest

from qpcoord.chords.arm_forces import ArmChordParams, arm_force_residual, control_point_paths
from qpcoord.chords.chord import Chord, Modification
from qpcoord.robots.manipulator import bullwinkle
from qpcoord.updates.force import ArmForceUpdate
from qpcoord.updates.qp.arm import ArmQpUpdate
from qpcoord.world.obstacles3d import ObstacleField3D

ARM_Q = np.array([0.0, 0.9, -1.2, 0.3, 0.0])
START = np.concatenate([[-3.0, 0.0, 0.0], ARM_Q])
GOAL = np.concatenate([[3.0, 0.0, 0.0], ARM_Q])
SCOUT = ObstacleField3D(
    centres=np.array([[0.0, 0.05]]), radii_m=np.array([0.205]), heights_m=np.array([0.35])
)


def params(k_ee: float, alpha: float) -> ArmChordParams:
    k_c = np.ones(len(bullwinkle().control_points))
    k_c[bullwinkle().index("cp_ee")] = k_ee
    return ArmChordParams(k_c=k_c, k_r=4.0, d_r_m=0.8, alpha=alpha)


def ee_line_deviation(chord: Chord) -> float:
    arm = bullwinkle()
    ee = arm.index("cp_ee")
    a, b = arm.positions(START)[ee], arm.positions(GOAL)[ee]
    u = (b - a) / np.linalg.norm(b - a)
    r = control_point_paths(arm, chord.poses)[:, ee] - a
    return float(np.linalg.norm(r - np.outer(r @ u, u), axis=1).max())


def relaxed(update: ArmForceUpdate | ArmQpUpdate, p: ArmChordParams, iterations: int) -> Chord:
    chord = Chord.straight(START, GOAL, 20, Modification.FIRST)
    update.update(chord, SCOUT, p, iterations)
    return chord


@pytest.fixture(scope="module")
def qp_chord() -> Chord:
    arm = bullwinkle()
    ee = arm.index("cp_ee")
    line = (arm.positions(START)[ee], arm.positions(GOAL)[ee])
    return relaxed(ArmQpUpdate(arm, ee_line=line), params(500.0, 0.2), 30)


def test_force_step_is_alpha_jt_f() -> None:
    arm = bullwinkle()
    chord = Chord.straight(START, GOAL, 6, Modification.FIRST)
    chord.poses[2:5, 1] += 0.2
    p = params(1.0, 0.05)
    before = chord.poses.copy()
    ArmForceUpdate(arm).update(chord, SCOUT, p, 1)
    j = 3
    paths = control_point_paths(arm, before)
    ef = p.k_c[:, None] * (
        (
            np.linalg.norm(paths[j] - paths[j - 1], axis=1)
            / (
                np.linalg.norm(paths[j] - paths[j - 1], axis=1)
                + np.linalg.norm(paths[j + 1] - paths[j], axis=1)
            )
        )[:, None]
        * (paths[j + 1] - paths[j - 1])
        - (paths[j] - paths[j - 1])
    )
    radii = np.array([c.radius_m for c in arm.control_points])
    d, n = SCOUT.clearance(paths[j], radii)
    rf = (4.0 * np.maximum(0.8 - d, 0.0))[..., None] * n
    expected = 0.05 * np.einsum("cdn,cd->n", arm.jacobians(before[j]), ef + rf.sum(axis=1))
    np.testing.assert_allclose(chord.poses[j] - before[j], expected, atol=1e-12)


def test_qp_keeps_the_end_effector_on_its_line_while_the_base_detours(qp_chord: Chord) -> None:
    assert ee_line_deviation(qp_chord) <= 1e-4
    assert np.abs(qp_chord.poses[:, 1]).max() >= 0.3  # the base went round the Scout
    arm = bullwinkle()
    assert np.all(qp_chord.poses >= arm.lower - 1e-9) and np.all(qp_chord.poses <= arm.upper + 1e-9)


def test_force_with_500x_ee_stiffness_only_approximates_the_line(qp_chord: Chord) -> None:
    force = relaxed(ArmForceUpdate(bullwinkle()), params(500.0, 0.001), 2000)
    assert ee_line_deviation(force) >= 10 * max(ee_line_deviation(qp_chord), 1e-6)


def test_equal_stiffness_lets_the_end_effector_deviate() -> None:
    stiff = relaxed(ArmForceUpdate(bullwinkle()), params(500.0, 0.001), 2000)
    equal = relaxed(ArmForceUpdate(bullwinkle()), params(1.0, 0.1), 2000)
    assert ee_line_deviation(equal) > 5 * ee_line_deviation(stiff)
    assert ee_line_deviation(equal) > 0.1


def test_qp_leaves_a_force_equilibrium_where_it_is() -> None:
    """The straight chord with a fixed arm: every control point moves on a straight line with
    equal spacing, so Eq. 2 vanishes exactly; without obstacles in range the QP must not move it."""
    arm = bullwinkle()
    p = params(500.0, 0.2)
    chord = Chord.straight(START, GOAL, 10, Modification.FIRST)
    assert arm_force_residual(arm, chord, ObstacleField3D(), p) < 1e-12
    before = chord.poses.copy()
    ArmQpUpdate(arm).update(chord, ObstacleField3D(), p, 3)
    np.testing.assert_allclose(chord.poses, before, atol=1e-6)


def test_persistent_osqp_agrees_with_a_fresh_solver_per_qp() -> None:
    arm = bullwinkle()
    ee = arm.index("cp_ee")
    line = (arm.positions(START)[ee], arm.positions(GOAL)[ee])
    chords = {
        solver: relaxed(ArmQpUpdate(arm, ee_line=line, solver=solver), params(500.0, 0.2), 1)
        for solver in ("osqp", "qpsolvers:osqp")
    }
    # Both stop at OSQP's tolerance on an ill-conditioned QP (k_c,ee = 500): about 2e-3 from the
    # exact solution, against steps of 0.1 and more.
    np.testing.assert_allclose(chords["osqp"].poses, chords["qpsolvers:osqp"].poses, atol=3e-3)
    assert np.abs(chords["osqp"].poses[:, 1]).max() > 0.05
