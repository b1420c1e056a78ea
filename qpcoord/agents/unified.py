"""A mobile manipulator in the unified application (paper Sect. 4): one chord over its whole
configuration ``q = (x, y, yaw, q_arm)``, relaxed by the arm's update against 3-D obstacles.

On a holonomic base the configuration moves along the chord on straight configuration-space
segments in the least time the bounds allow (:class:`~qpcoord.motion.arm.ManipulatorDrive`). On a
nonholonomic base the chord is rolled out in time every ``replan_every`` sampling times
(:func:`~qpcoord.motion.tracked.configuration_plan`); the tracker follows its base motion and the
joints its arm motion, and ``ee_plan_dev_max_m`` measures how far the end effector gets from
where that plan puts it -- what the unified application asks of a unicycle (paper Fig. 11).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from qpcoord.agents.arm import ArmPart, make_arm_part
from qpcoord.agents.planar import (
    at_goal_pose,
    distance_to_polyline,
    goal_heading,
    near_goal_pose,
    start_state,
    tracked_body,
)
from qpcoord.agents.protocol import AgentOutcome, Command, Horizon, Sample, Surroundings
from qpcoord.chords.chord import Chord, Modification
from qpcoord.geometry import Array, wrap_angle
from qpcoord.motion.arm import ArmState
from qpcoord.motion.base import BaseState
from qpcoord.motion.tracked import PASS_RADIUS_TRACKED_M, TrackedBase, configuration_plan
from qpcoord.planning.levels import PlanningRobot
from qpcoord.robots.manipulator import manipulator_for
from qpcoord.robots.model import RobotModel
from qpcoord.safety.bodies import SafetyBody, holonomic_body
from qpcoord.scenario.schema import Method, Robot
from qpcoord.updates.protocol import UpdateReport
from qpcoord.world.static import StaticWorld


def base_state_after(old: Array, q: Array, dt_s: float) -> BaseState:
    """The base state of a manipulator whose configuration moved from ``old`` to ``q``."""
    vel = (q[:2] - old[:2]) / dt_s
    return BaseState(
        float(q[0]), float(q[1]), float(wrap_angle(q[2])), (float(vel[0]), float(vel[1])),
        float(np.linalg.norm(vel)), float((q[2] - old[2]) / dt_s),
    )  # fmt: skip


def configured(old: Array, q: Array, rate: float, dt_s: float) -> Command:
    """The command that takes a manipulator's configuration from ``old`` to ``q``."""
    return Command(base_state_after(old, q, dt_s), q, rate, joints=q[3:].copy())


@dataclass
class UnifiedAgent:
    """A manipulator planned as one configuration-space chord."""

    index: int
    name: str
    priority: int
    model: RobotModel
    state: BaseState
    chord: Chord
    goal: Array
    goal_heading_rad: float
    arm: ArmPart
    method: Method
    base: TrackedBase | None = None
    tracking_err_max_m: float = 0.0
    _path: Array | None = None

    @property
    def base_chord(self) -> Array:
        return np.asarray(self.chord.poses[:, :2])

    def _reach_m(self) -> float:
        return max(self.method.reach, PASS_RADIUS_TRACKED_M)

    def reach_points(self) -> tuple[Array, float]:
        return self.arm.reach_points(self.chord)

    def prepare(self) -> None:
        if self.chord.modification is Modification.FIRST:
            # The resampled way poses are off the end-effector line to second order; the
            # update's first QP step and its line hold bring each back.
            self.chord.reanchor(self.arm.state.q, self._reach_m())

    def update(self, near: Surroundings, iterations: int) -> UpdateReport:
        return self.arm.update(self.chord, near, iterations)

    def needs_plan(self) -> bool:
        return self.base is not None and self.base.plan is None

    def plan_request(self, horizon: Horizon) -> PlanningRobot:
        arm, path = self.arm, self.chord.path_from(self.arm.state.q)
        robot = PlanningRobot(
            self.index, self.priority, self.model, self.state, path[:, :2], self.goal_heading_rad
        )
        times, h, knots = horizon.times_s, horizon.dt_s, horizon.knots
        if self.base is not None:
            if horizon.renew or arm.joint_plan is None:
                self.base.plan, arm.joint_plan = configuration_plan(
                    arm.drive, arm.state, path, horizon.t_s, h, knots
                )
            assert self.base.plan is not None
            robot.future = self.base.plan.positions(times)
        else:
            state, t0 = arm.state, horizon.t_s
            robot.predict = lambda: configuration_plan(arm.drive, state, path, t0, h, knots)[
                0
            ].positions(times)
        return robot

    def command(self, t_s: float, dt_s: float) -> Command:
        if self.base is not None:
            assert self.arm.joint_plan is not None
            planned = self.arm.joint_plan.at(t_s + dt_s)
            joints = self._toward(planned.q[3:], dt_s)
            return Command(self.base.step(self.state, t_s, dt_s), rate=planned.rate, joints=joints)
        self._path = self.chord.path_from(self.arm.state.q)
        moved = self.arm.drive.step(self.arm.state, self._path, dt_s)
        return configured(self.arm.state.q, moved.q, moved.rate, dt_s)

    def _toward(self, joints: Array, dt_s: float) -> Array:
        """The joints moved toward ``joints`` within their speed bound (the plan's own steps
        are; after the shield held the arm, the plan is ahead of it)."""
        now = self.arm.state.q[3:]
        bound = self.model.arm_speed_max_radps * dt_s * (1.0 + 1e-9)
        return np.asarray(now + np.clip(joints - now, -bound, bound))

    def safety_body(self, command: Command, dt_s: float, lookahead_m: float) -> SafetyBody:
        if self.base is not None:
            body = tracked_body(self.model, self.base, self.state, command, dt_s, lookahead_m,
                                self.priority)  # fmt: skip
            return self.arm.safety(body, command)
        old, q = self.arm.state.q, command.q
        assert q is not None

        def realise(u: Array) -> Command:
            # The base takes the safe velocity; yaw and joints move as planned.
            moved = q.copy()
            moved[:2] = old[:2] + u * dt_s
            return configured(old, moved, command.rate, dt_s)

        def hold(braked: Command) -> Command:
            # The drive can stop the yaw and the joints at once: they stay, the base brakes.
            assert braked.q is not None
            held = np.concatenate([braked.q[:2], old[2:]])
            return configured(old, held, 0.0, dt_s)

        body = holonomic_body(self.model, self.state, command.state, dt_s, self.priority, realise)
        return self.arm.safety(body, command, hold)

    def apply(self, command: Command, t_s: float, dt_s: float) -> None:
        arm, old = self.arm, self.arm.state.q
        self.state = command.state
        if self.base is None:
            assert command.q is not None and self._path is not None
            arm.state = ArmState(command.q, command.rate)
            error = distance_to_polyline(command.q[:2], self._path[:, :2])
        else:
            assert arm.joint_plan is not None and command.joints is not None
            planned = arm.joint_plan.at(t_s + dt_s)
            yaw = old[2] + float(wrap_angle(self.state.theta_rad - old[2]))
            q = np.concatenate([[self.state.x_m, self.state.y_m, yaw], command.joints])
            arm.state = ArmState(q, command.rate)
            arm.planned_q = planned.q
            gap = float(np.linalg.norm(arm.ee_position(q) - arm.ee_position(planned.q)))
            arm.ee_plan_dev_max_m = max(arm.ee_plan_dev_max_m, gap)
            error = self.base.plan_error(self.state, t_s + dt_s)
        arm.track_deviation(arm.state.q)
        self.tracking_err_max_m = max(self.tracking_err_max_m, error)
        if self.chord.modification is not Modification.FIRST:
            self.chord.mark_passed(arm.state.q, self._reach_m())

    def place(self, state: BaseState, joints: Array | None) -> None:
        self.state = state
        arm = self.arm.state.q[3:] if joints is None else np.asarray(joints, float)
        old = self.arm.state.q
        yaw = old[2] + float(wrap_angle(state.theta_rad - old[2]))
        q = np.concatenate([[state.x_m, state.y_m, yaw], arm])
        self.arm.state = ArmState(q, self.arm.state.rate)

    def home(self, slack_m: float) -> bool:
        return near_goal_pose(
            self.state, self.goal, self.goal_heading_rad, self.method, slack_m
        ) and self.arm.at_goal(self.method.heading_tolerance)

    def settled(self, dt_s: float) -> bool:
        return at_goal_pose(
            self.state, self.goal, self.goal_heading_rad, self.model, self.method, dt_s
        ) and self.arm.at_goal(self.method.heading_tolerance)

    def reroute(self, centres: Array, radii_m: Array, *, fallback: bool = True) -> bool:
        """A configuration chord keeps its shape: the arm's posture along it is the plan."""
        return False

    def shortcut(self, accept: Callable[[Array], bool], slack: float, min_gain_m: float,
                 centres: Array, radii_m: Array) -> bool:  # fmt: skip
        """A configuration chord keeps its shape (as for :meth:`reroute`)."""
        return False

    def _executed_q(self) -> Array:
        s = self.state
        return np.concatenate([[s.x_m, s.y_m, s.theta_rad], self.arm.state.q[3:]])

    def sample(self) -> Sample:
        s = self.state
        planned = self.arm.planned_q if self.arm.planned_q is not None else self._executed_q()
        return Sample(
            np.array([s.x_m, s.y_m, s.theta_rad]), self.arm.state.q[3:].copy(), planned.copy()
        )

    def outcome(self) -> AgentOutcome:
        return self.arm.outcome(self.tracking_err_max_m, self.method.heading_tolerance)

    def arm_clearance(
        self, poses: Array, joints: Array | None, others: Array, radii_m: Array, heights_m: Array
    ) -> Array | None:
        return self.arm.clearance_series(poses, joints, others, radii_m, heights_m)


def make_unified(index: int, spec: Robot, model: RobotModel, update: str, method: Method,
                 world: StaticWorld) -> UnifiedAgent:  # fmt: skip
    """A unified manipulator: tracked if its base is nonholonomic."""
    arm = make_arm_part(
        spec, model, manipulator_for(model), method, update, world.field_3d(), parts=False
    )
    return UnifiedAgent(
        index=index,
        name=spec.name,
        priority=spec.rank,
        model=model,
        state=start_state(spec),
        chord=Chord.straight(
            arm.state.q, arm.goal_q, method.way_poses, Modification(method.modification)
        ),
        goal=np.asarray(spec.goal.base[:2], float),
        goal_heading_rad=goal_heading(spec),
        arm=arm,
        method=method,
        base=TrackedBase(model) if model.drive.is_nonholonomic else None,
    )
