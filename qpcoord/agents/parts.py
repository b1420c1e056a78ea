"""A mobile manipulator in the parts application (paper Sect. 4, Fig. 11): base and arm apart.

The base is planned and moved as any base of its drive (a :class:`~qpcoord.agents.planar.
PlanarAgent`: its planar chord, then the level planner and the tracker for a nonholonomic
base). The arm has a chord of its own in joint space whose base coordinates are, every sampling
time, the *executed* base pose (frozen in the update: mink's ``DofFreezingTask``, or zero base
torques in ``J^T f``), so the arm avoids obstacles around where the base really is; after the
base has moved, the joints move along that chord on the executed base.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from qpcoord.agents.arm import ArmPart, make_arm_part
from qpcoord.agents.planar import PlanarAgent, make_planar
from qpcoord.agents.protocol import AgentOutcome, Command, Horizon, Sample, Surroundings
from qpcoord.chords.chord import Chord, Modification
from qpcoord.geometry import Array, wrap_angle
from qpcoord.motion.arm import ArmState
from qpcoord.motion.base import BaseState
from qpcoord.planning.levels import PlanningRobot
from qpcoord.robots.manipulator import manipulator_for
from qpcoord.robots.model import RobotModel
from qpcoord.safety.bodies import HolonomicStopping, SafetyBody
from qpcoord.scenario.schema import Method, Robot
from qpcoord.updates.protocol import UpdateReport
from qpcoord.world.static import StaticWorld


@dataclass
class PartsAgent:
    """A base agent carrying an arm with its own joint-space chord."""

    base: PlanarAgent
    arm: ArmPart
    method: Method

    @property
    def name(self) -> str:
        return self.base.name

    @property
    def index(self) -> int:
        return self.base.index

    @index.setter
    def index(self, value: int) -> None:
        self.base.index = value

    @property
    def priority(self) -> int:
        return self.base.priority

    @priority.setter
    def priority(self, value: int) -> None:
        self.base.priority = value

    @property
    def model(self) -> RobotModel:
        return self.base.model

    @property
    def state(self) -> BaseState:
        return self.base.state

    @property
    def chord(self) -> Chord:
        return self.base.chord

    @property
    def goal(self) -> Array:
        return self.base.goal

    @property
    def base_chord(self) -> Array:
        return self.base.base_chord

    def _arm_chord(self) -> Chord:
        assert self.arm.chord is not None
        return self.arm.chord

    def _q_on_base(self) -> Array:
        s = self.base.state
        return np.concatenate([[s.x_m, s.y_m, s.theta_rad], self.arm.state.q[3:]])

    def reach_points(self) -> tuple[Array, float]:
        return self.arm.reach_points(self._arm_chord())

    def prepare(self) -> None:
        chord, q_now = self._arm_chord(), self._q_on_base()
        if chord.modification is Modification.FIRST:
            chord.reanchor(q_now, self.method.reach)
        else:
            chord.mark_passed(q_now, self.method.reach)
        chord.poses[:, :3] = q_now[:3]
        self.base.prepare()

    def update(self, near: Surroundings, iterations: int) -> UpdateReport:
        arm = self.arm.update(self._arm_chord(), near, iterations)
        base = self.base.update(near, iterations)
        return UpdateReport(iterations, arm.failures + base.failures, arm.line_failures)

    def needs_plan(self) -> bool:
        return self.base.needs_plan()

    def plan_request(self, horizon: Horizon) -> PlanningRobot:
        return self.base.plan_request(horizon)

    def command(self, t_s: float, dt_s: float) -> Command:
        # The joints' step along the arm chord does not depend on where the base goes (the
        # chord's base coordinates are the base's, so only the joints set the segment times).
        q_now = self._q_on_base()
        path = self._arm_chord().path_from(q_now)
        path[:, :3] = q_now[:3]
        moved = self.arm.drive.step(ArmState(q_now, self.arm.state.rate), path, dt_s)
        return replace(self.base.command(t_s, dt_s), joints=moved.q[3:], rate=moved.rate)

    def safety_body(self, command: Command, dt_s: float, lookahead_m: float) -> SafetyBody:
        body = self.base.safety_body(command, dt_s, lookahead_m)
        if not isinstance(body.stopping, HolonomicStopping):
            return self.arm.safety(body, command)
        # A holonomic base turns toward its goal heading within its turn acceleration: its
        # backup also brakes the turn (the arm turns with it), at that acceleration.
        alpha, state = self.model.alpha_max_radps2, self.base.state
        stopping = replace(body.stopping, turn_brake_radps2=alpha)
        w = float(np.sign(state.omega_radps) * max(abs(state.omega_radps) - alpha * dt_s, 0.0))
        heading = float(wrap_angle(state.theta_rad + w * dt_s))

        def hold(braked: Command) -> Command:
            turned = replace(braked.state, theta_rad=heading, omega_radps=w)
            return self.arm.hold(replace(braked, state=turned))

        return self.arm.safety(replace(body, stopping=stopping), command, hold)

    def apply(self, command: Command, t_s: float, dt_s: float) -> None:
        assert command.joints is not None, "a manipulator's command carries its joints"
        self.base.apply(command, t_s, dt_s)
        s = self.base.state
        q = np.concatenate([[s.x_m, s.y_m, s.theta_rad], command.joints])
        self.arm.state = ArmState(q, command.rate)
        self.arm.track_deviation(self.arm.state.q)

    def place(self, state: BaseState, joints: Array | None) -> None:
        self.base.place(state, None)
        arm = self.arm.state.q[3:] if joints is None else np.asarray(joints, float)
        q = np.concatenate([[state.x_m, state.y_m, state.theta_rad], arm])
        self.arm.state = ArmState(q, self.arm.state.rate)

    def home(self, slack_m: float) -> bool:
        return self.base.home(slack_m) and self.arm.at_goal(self.method.heading_tolerance)

    def settled(self, dt_s: float) -> bool:
        return self.base.settled(dt_s) and self.arm.at_goal(self.method.heading_tolerance)

    def reroute(self, centres: Array, radii_m: Array, *, fallback: bool = True) -> bool:
        return self.base.reroute(centres, radii_m, fallback=fallback)

    def shortcut(self, accept: Callable[[Array], bool], slack: float, min_gain_m: float,
                 centres: Array, radii_m: Array) -> bool:  # fmt: skip
        return self.base.shortcut(accept, slack, min_gain_m, centres, radii_m)

    def sample(self) -> Sample:
        return Sample(self.base.sample().pose, self.arm.state.q[3:].copy(), self._q_on_base())

    def outcome(self) -> AgentOutcome:
        return self.arm.outcome(self.base.tracking_err_max_m, self.method.heading_tolerance)

    def arm_clearance(
        self, poses: Array, joints: Array | None, others: Array, radii_m: Array, heights_m: Array
    ) -> Array | None:
        return self.arm.clearance_series(poses, joints, others, radii_m, heights_m)


def make_parts(index: int, spec: Robot, model: RobotModel, update: str, method: Method,
               world: StaticWorld) -> PartsAgent:  # fmt: skip
    """A parts manipulator: its base as a planar agent of its drive, its arm apart."""
    arm = make_arm_part(
        spec, model, manipulator_for(model), method, update, world.field_3d(), parts=True
    )
    base = make_planar(index, spec, model, update, method, world)
    return PartsAgent(base=base, arm=arm, method=method)
