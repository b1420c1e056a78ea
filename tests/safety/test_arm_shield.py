"""The shield keeps a manipulator's arm clear in 3-D: lever bounds that hold, a continuous-time
bound below the true clearance, and arms driven blind into posts and robots that stop short."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from qpcoord import parse_scenario, solve
from qpcoord.geometry import Array
from qpcoord.motion.base import BaseState, arc_step
from qpcoord.motion.command import Command
from qpcoord.robots.catalog import CATALOG
from qpcoord.robots.manipulator import Manipulator, bullwinkle
from qpcoord.safety.arm import arm_body, arm_trajectory, clearance_from_robot, with_arm
from qpcoord.safety.bodies import SafetyBody
from qpcoord.safety.shield import shield
from qpcoord.world.obstacles3d import cylinder_clearance
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict

from .test_shield import DT, holonomic, unicycle

#: Bullwinkle's arm straight out along the base's heading, 0.7 m above the floor.
STRETCHED = np.zeros(5)


def empty_world(circles: list[tuple[float, float, float, float]] | None = None) -> StaticWorld:
    """A 10 m field with posts ``(x, y, radius, height)``."""
    c = np.array(circles or [], float).reshape(-1, 4)
    return StaticWorld(c[:, :2], c[:, 2], c[:, 3], (), (), np.array([-5.0, -5.0, 5.0, 5.0]))


def test_levers_bound_every_jacobian_column() -> None:
    """``|d p_i / d q_k| <= l_ik`` at random configurations within the limits, and the bound is
    not loose by more than a factor of two somewhere for the yaw and the hinges that swing the
    end effector (so it can fail, and it is useful; the wrist roll turns the end effector about
    an axis 2 cm away while its lever is the distance from the joint's origin)."""
    arm = bullwinkle()
    levers = arm.levers()
    rng = np.random.default_rng(0)
    ratios = []
    for _ in range(200):
        q = rng.uniform(np.maximum(arm.lower, -3.0), np.minimum(arm.upper, 3.0))
        norms = np.linalg.norm(arm.jacobians(q), axis=1)  # (C, n)
        assert np.all(norms <= levers + 1e-9)
        ratios.append(np.where(levers > 0, norms / np.where(levers > 0, levers, 1.0), 0.0))
    assert np.max(ratios, axis=0)[arm.index("cp_ee"), 2:-1].min() > 0.5


def bullwinkle_body(state: BaseState, vw: Array, joints: Array, joints_next: Array,
                    priority: int) -> SafetyBody:  # fmt: skip
    """The catalog Bullwinkle (skid steer, through its plant) with its arm moving as given."""
    body = unicycle(CATALOG["bullwinkle"], state, vw, priority)

    def hold(command: Command) -> Command:
        return replace(command, joints=joints.copy(), rate=0.0)

    return with_arm(body, arm_body(bullwinkle(), joints, joints_next, 0.0, hold))


def true_points(arm: Manipulator, start: BaseState, vw: Array, joints0: Array, joints1: Array,
                fine: int = 200) -> Array:  # fmt: skip
    """The arm's non-base control points along one step at constant ``(v, w)`` and joint rates."""
    out = []
    for s in np.linspace(0.0, 1.0, fine + 1):
        x, y, th = arc_step(start.x_m, start.y_m, start.theta_rad, vw[0], vw[1], s * DT)
        q = np.concatenate([[x, y, th], joints0 + s * (joints1 - joints0)])
        out.append(arm.positions(q)[1:])
    return np.stack(out)


def test_the_continuous_bound_is_below_and_near_the_true_clearance() -> None:
    """Base on an arc and every joint at full speed: the bound on the step is below the true
    smallest clearance from a post (sampled 200 times) and within 2 cm of it."""
    arm = bullwinkle()
    state = BaseState(0.0, 0.0, 0.3, v_mps=0.4, omega_radps=0.8)
    vw = np.array([0.45, 1.0])
    j0 = np.array([0.3, -0.2, 0.4, 0.1, 0.0])
    j1 = j0 + DT * np.array([1.0, -1.0, 1.0, 1.0, -1.0])
    body = bullwinkle_body(state, vw, j0, j1, 1)
    command = body.realise(vw)
    post = np.array([[0.9, 0.9]])
    traj = arm_trajectory(body, command, DT)
    radii = body.arm.radii_m if body.arm else np.zeros(0)
    steps = int(np.flatnonzero(traj.times <= 1.0 + 1e-12)[-1]) + 1
    step_only = replace(traj, times=traj.times[:steps], points=traj.points[:steps],
                        travel=traj.travel[: steps - 1], sag=traj.sag[: steps - 1])  # fmt: skip
    bound = clearance_from_robot(step_only, radii, post, 0.15, 2.0)
    truth = true_points(arm, state, np.array([command.state.v_mps, command.state.omega_radps]),
                        j0, j1)  # fmt: skip
    true_min = cylinder_clearance(truth, radii, np.repeat(post, truth.shape[0], 0), 0.15, 2.0)
    assert bound <= true_min.min()
    assert true_min.min() - bound < 0.02


def sweep(*, shielded: bool, other: str | None, steps: int = 40) -> tuple[Array, Array]:
    """Bullwinkle at rest with its arm stretched along +x: alone, it swings the arm about its
    first joint at full speed toward a post at (0.1, 1.0), blind; with ``other``, it holds the
    arm still while that robot drives across under its forearm, blind too. Returns the smallest
    clearance of the arm from the post or robot (sampled finely in every step) and where the
    other robot ended."""
    arm, dt = bullwinkle(), DT
    base = BaseState(0.0, 0.0, 0.0)
    joints = STRETCHED.copy()
    world = empty_world(None if other else [(0.1, 1.0, 0.15, 1.5)])
    other_state = BaseState(0.85, -1.6, np.pi / 2)
    clear = []
    for _ in range(steps):
        target = joints + np.array([0.0 if other else dt * 1.0, 0, 0, 0, 0])
        bodies = [bullwinkle_body(base, np.zeros(2), joints, target, 2)]
        if other:
            model = CATALOG[other]
            bodies.append(holonomic(model, other_state, np.array([0.0, 0.5]), 1))
        commands = [bodies[0].realise(np.zeros(2))] + [b.realise(b.nominal_mps) for b in bodies[1:]]
        if shielded:
            commands = shield(bodies, commands, world, dt, 1e-3).commands
        new_joints = commands[0].joints
        assert new_joints is not None
        points = true_points(arm, base, np.zeros(2), joints, new_joints, fine=10)
        radii = bodies[0].arm.radii_m if bodies[0].arm else np.zeros(0)
        if other:
            model = CATALOG[other]
            path = np.linspace(other_state.position, commands[1].state.position, 11)
            d = cylinder_clearance(points, radii, path, model.radius_m, model.height_m)
            other_state = commands[1].state
        else:
            d = cylinder_clearance(points, radii, np.repeat([[0.1, 1.0]], 11, 0), 0.15, 1.5)
        clear.append(d.min())
        joints = new_joints
    return np.array(clear), other_state.position


def test_an_arm_swung_blind_at_a_post_stops_short() -> None:
    clear, _ = sweep(shielded=True, other=None)
    assert clear.min() >= 0.0
    unshielded, _ = sweep(shielded=False, other=None)
    assert unshielded.min() < -0.05


@pytest.mark.parametrize(("other", "passes"), [("scout2", True), ("peoplebot", False)])
def test_a_robot_drives_under_the_arm_only_if_it_is_short_enough(other: str, passes: bool) -> None:
    """A Scout (0.35 m tall) drives under the arm (0.7 m up) unhindered; a PeopleBot (1.1 m) on
    the same line is stopped short of it (it is the higher priority, but the arm, already
    still, cannot give way). No contact either way; unshielded, the PeopleBot hits the arm."""
    clear, reached = sweep(shielded=True, other=other)
    assert clear.min() >= 0.0
    free, free_reached = sweep(shielded=False, other=other)
    assert (reached[1] > 0.3) == passes
    assert free_reached[1] > 0.3  # blind, it drives the whole way
    if not passes:
        assert free.min() < -0.05  # unshielded, the PeopleBot runs into the arm


def swing_through_post(application: str, drive: str, *, safety: bool) -> dict[str, object]:
    """A run: Bullwinkle stands still and swings its stretched arm from -1 to +1 rad about its
    first joint, through a post at (1, 0), with the chord's repulsion all but off (range 1 cm)
    so that nothing but the safety layer keeps the arm out of the post."""
    s = scenario_dict(
        time={"dt": 0.1, "limit": 6.0},
        world={"bounds": [-3.0, -3.0, 3.0, 3.0],
               "obstacles": [{"circle": {"center": [1.0, 0.0], "radius": 0.1}, "height": 1.5}]},
        method={"update": "force", "application": application, "d_r": 0.01, "safety": safety,
                "repulsion": "current"},
        robots=[{"name": "b", "model": "bullwinkle", "priority": 1, "drive": drive,
                 "start": {"base": [0.0, 0.0, 0.0], "arm": [-1.0, 0.0, 0.0, 0.0, 0.0]},
                 "goal": {"base": [0.0, 0.0, 0.0], "arm": [1.0, 0.0, 0.0, 0.0, 0.0]}}],
    )  # fmt: skip
    return solve(parse_scenario(s)).run_row()


@pytest.mark.parametrize("drive", ["skid-steer", "holonomic"])
@pytest.mark.parametrize("application", ["parts", "unified"])
def test_in_a_run_the_shield_holds_an_arm_before_a_post(application: str, drive: str) -> None:
    """Through the whole pipeline (the agent's command carries its joints, the shield holds
    them, the agent executes the hold): no contact by the metrics, and the shield acted; the
    layer off, the arm goes into the post."""
    on = swing_through_post(application, drive, safety=True)
    assert on["collisions"] == 0 and float(on["min_clearance_m"]) >= 0.0  # type: ignore[arg-type]
    assert int(on["safety_brakes"]) > 0  # type: ignore[call-overload]
    off = swing_through_post(application, drive, safety=False)
    assert int(off["collisions"]) > 0  # type: ignore[call-overload]
