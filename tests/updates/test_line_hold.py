"""The end-effector line held by mink QPs (Newton's method within the limits), no projection."""

from __future__ import annotations

import mujoco
import numpy as np

from qpcoord.chords.arm_forces import ArmChordParams
from qpcoord.chords.chord import Chord, Modification
from qpcoord.robots.manipulator import END_EFFECTOR, bullwinkle
from qpcoord.updates.qp.arm import ArmQpUpdate
from qpcoord.updates.qp.line_hold import LineHold
from qpcoord.updates.qp.mink_tasks import EndEffectorLineTask
from qpcoord.world.obstacles3d import ObstacleField3D

ARM = np.array([0.0, 0.9, -1.2, 0.3, 0.0])
START = np.array([-1.0, 0.0, 0.0, *ARM])
GOAL = np.array([1.0, 0.0, 0.0, *ARM])
TOL_M = 1e-9


def line_hold(step_max: float = 0.3) -> LineHold:
    arm = bullwinkle()
    ee = arm.index(END_EFFECTOR)
    line = EndEffectorLineTask(END_EFFECTOR, arm.positions(START)[ee], arm.positions(GOAL)[ee])
    mj = mujoco.MjModel.from_xml_path(str(arm.path))
    return LineHold(mj, line, arm.lower, arm.upper, step_max=step_max, tol_m=TOL_M)


def test_a_configuration_off_the_line_is_brought_back_to_its_tolerance() -> None:
    hold, arm = line_hold(), bullwinkle()
    off = START + np.array([0.9, -0.35, 0.2, 0.15, -0.1, 0.2, 0.0, 0.1])
    assert hold.error(off) > 1e-2
    held = hold.hold(off)
    assert held is not None
    assert hold.error(held) <= TOL_M
    assert np.all(held >= arm.lower) and np.all(held <= arm.upper)
    # Near the start: a correction, not a jump to another branch.
    assert np.abs(held - off).max() < 0.5


def test_the_joint_limits_are_constraints_not_clipping() -> None:
    # A joint just outside its limit (the main QP's rounding): the hold moves it inside and
    # still ends on the line.
    hold, arm = line_hold(), bullwinkle()
    q = START.copy()
    q[5] = arm.upper[5] + 4e-8
    q[0] += 0.3
    q[1] -= 0.1
    held = hold.hold(q)
    assert held is not None
    assert held[5] <= arm.upper[5]
    assert hold.error(held) <= TOL_M


def test_a_line_out_of_reach_within_the_step_bound_is_refused() -> None:
    hold = line_hold(step_max=1e-4)
    off = START + np.array([0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert hold.hold(off) is None


def test_the_qp_update_keeps_every_way_pose_on_the_line_and_in_the_limits() -> None:
    arm = bullwinkle()
    ee = arm.index(END_EFFECTOR)
    segment = (arm.positions(START)[ee], arm.positions(GOAL)[ee])
    update = ArmQpUpdate(arm, ee_line=segment)
    chord = Chord.straight(START, GOAL, 10, Modification.FIRST)
    # A post on the base's straight path, lower than the end effector: the base detours.
    field = ObstacleField3D(
        centres=np.array([[0.0, 0.1]]), radii_m=np.array([0.25]), heights_m=np.array([0.3])
    )
    k_c = np.ones(len(arm.control_points))
    k_c[ee] = 500.0
    params = ArmChordParams(k_c=k_c, k_r=4.0, d_r_m=0.8, alpha=0.01)
    report = update.update(chord, field, params, 10)
    assert report.failures == 0 and report.line_failures == 0
    assert np.abs(chord.poses[1:-1, 1]).max() > 0.05  # the base moved off its line
    assert update.line is not None
    rounding = 1e-12
    for q in chord.poses:
        assert update.line.error(q) <= TOL_M
        assert np.all(q >= arm.lower - rounding) and np.all(q <= arm.upper + rounding)
