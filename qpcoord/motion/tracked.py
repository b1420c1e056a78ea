"""Plans for bases that cannot follow a chord directly, and their execution through a tracker.

A nonholonomic base never follows its chord by itself. Every few sampling times it gets a
time-indexed :class:`~qpcoord.planning.nlp.Plan`, from one of two sources:

* ``casadi`` (default): the level's NLP (:mod:`qpcoord.planning.nlp`), which makes the chord
  feasible for the unicycle and keeps clear of higher levels' trajectories;
* ``chord``: the chord itself, as the look-ahead law would follow it (:func:`rollout`); for a
  whole-body chord of a manipulator, its configurations in time with the chord's own base yaw
  (:func:`configuration_plan`) -- what the unified application asks of the base (paper Fig. 11).

Between plans the base is driven by the LQR tracker (:mod:`qpcoord.motion.tracking`) through its
python-control plant. Robots that follow their chords directly (holonomic bases) are predicted
over the horizon by rolling their drive out along the present chord (:func:`rollout`).

A unicycle's rollout is an exact unicycle motion (arcs), so its tracker's error stays small;
the unified manipulator's is not, which is the point of Fig. 11.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qpcoord.geometry import Array, wrap_angle
from qpcoord.motion.arm import ArmState, ManipulatorDrive
from qpcoord.motion.base import BaseDrive, BaseState
from qpcoord.motion.plan import JointPlan, Plan
from qpcoord.motion.tracking import UnicycleTracker, plant, step_plant
from qpcoord.robots.model import RobotModel

#: A tracked base counts a way pose as passed within this distance (m).
PASS_RADIUS_TRACKED_M = 0.25
#: The chord plan heads for the path this far ahead (m), and backs up on a final stretch this
#: short that lies behind the base (m).
LOOKAHEAD_M = 0.25
REVERSE_M = 0.3


def _with_inputs(t0_s: float, step_s: float, states: Array) -> Plan:
    """A plan from states: inputs are the speed along the heading and the turn rate."""
    d = np.diff(states, axis=0)
    heading = states[:-1, 2]
    v = (d[:, 0] * np.cos(heading) + d[:, 1] * np.sin(heading)) / step_s
    w = d[:, 2] / step_s
    return Plan(t0_s, step_s, states, np.column_stack([v, w]))


def configuration_plan(
    drive: ManipulatorDrive, state: ArmState, path: Array, t0_s: float, step_s: float, knots: int
) -> tuple[Plan, JointPlan]:
    """A whole-body chord rolled out in time by the manipulator's drive: the base's plan (with
    the chord's own yaw, not the path's tangent) and the configurations the arm is to follow."""
    configurations, rates = [state.q], [state.rate]
    for _ in range(knots):
        state = drive.step(state, np.vstack([state.q[None], path[1:]]), step_s)
        configurations.append(state.q)
        rates.append(state.rate)
        # Drop the way poses reached, as the chord's bookkeeping would.
        while path.shape[0] > 2 and np.linalg.norm(state.q - path[1]) < 1e-9:
            path = np.vstack([path[:1], path[2:]])
    qs = np.array(configurations)
    plan = _with_inputs(t0_s, step_s, qs[:, :3].copy())
    return plan, JointPlan(t0_s, step_s, qs, np.array(rates))


def rollout(drive: BaseDrive, state: BaseState, path: Array, goal_heading_rad: float,
            t0_s: float, step_s: float, knots: int) -> Plan:  # fmt: skip
    """What ``drive`` does over the horizon along ``path`` (its chord held fixed), as a plan.

    For a holonomic base, the prediction other robots plan around; for a nonholonomic base with
    ``base_planner: chord``, its plan: the look-ahead law of
    :class:`~qpcoord.motion.base.UnicycleDrive` turns the chord into a motion the unicycle can
    make, which the tracker then executes.
    """
    states = [np.array([state.x_m, state.y_m, state.theta_rad])]
    inputs = []
    for _ in range(knots):
        state = drive.step(
            state, np.vstack([state.position[None], path[1:]]), goal_heading_rad, step_s
        )
        theta = states[-1][2] + float(wrap_angle(state.theta_rad - states[-1][2]))
        states.append(np.array([state.x_m, state.y_m, theta]))
        inputs.append([state.v_mps, state.omega_radps])
        # Drop the way poses reached or passed, as the chord's bookkeeping would.
        while path.shape[0] > 2 and (
            np.linalg.norm(state.position - path[1]) <= max(drive.pass_radius_m, 1e-6)
            or float(np.dot(state.position - path[1], path[2] - path[0])) > 0.0
        ):
            path = np.vstack([path[:1], path[2:]])
    return Plan(t0_s, step_s, np.array(states), np.array(inputs))


@dataclass
class TrackedBase:
    """A unicycle base executing plans through its LQR tracker and python-control plant."""

    model: RobotModel
    plan: Plan | None = None
    tracker: UnicycleTracker = field(init=False)

    def __post_init__(self) -> None:
        self.tracker = UnicycleTracker(self.model)
        self._plant = plant(self.model, "base")

    def plan_error(self, state: BaseState, t_s: float) -> float:
        """Distance of the base from where its plan has it at ``t_s``."""
        if self.plan is None:
            return 0.0
        ref = self.plan.state_at(t_s)
        return float(np.hypot(state.x_m - ref[0], state.y_m - ref[1]))

    def control(self, state: BaseState, t_s: float, dt_s: float) -> Array:
        """The tracker's input ``(v, w)`` for the step from ``t_s`` (stop without a plan)."""
        x = np.array([state.x_m, state.y_m, state.theta_rad])
        u_prev = np.array([state.v_mps, state.omega_radps])
        if self.plan is None:
            return self.tracker.saturate(np.zeros(2), u_prev, dt_s)
        return self.tracker.control(
            x, self.plan.state_at(t_s), self.plan.input_at(t_s), u_prev, dt_s
        )

    def integrate(self, state: BaseState, u: Array, dt_s: float) -> BaseState:
        """The plant's state after ``dt_s`` under the constant input ``u = (v, w)``."""
        x = np.array([state.x_m, state.y_m, state.theta_rad])
        x_new = step_plant(self._plant, x, u, dt_s)
        theta = float(wrap_angle(x_new[2]))
        v, w = float(u[0]), float(u[1])
        return BaseState(
            float(x_new[0]), float(x_new[1]), theta,
            (v * float(np.cos(theta)), v * float(np.sin(theta))), v, w,
        )  # fmt: skip

    def step(self, state: BaseState, t_s: float, dt_s: float) -> BaseState:
        """One sampling time tracking the plan."""
        return self.integrate(state, self.control(state, t_s, dt_s), dt_s)
