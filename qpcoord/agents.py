"""The robots of a run: their state, chords and parts, how they are built and how they move.

An :class:`Agent` holds one robot's chord (planar, or over the whole configuration for a
unified manipulator), its base state, and what moves it: a holonomic drive that follows the
chord (:class:`~qpcoord.motion.HolonomicDrive`), or a tracked base executing plans
(:class:`~qpcoord.base_motion.TrackedBase`); a manipulator adds its arm part
(:class:`~qpcoord.arm_agent.ArmPart`). :func:`move` advances one robot by one sampling time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.arm_agent import ArmPart, make_arm_part
from qpcoord.arm_motion import ArmState
from qpcoord.base_motion import PASS_RADIUS_TRACKED_M, TrackedBase
from qpcoord.chord import Chord, Modification
from qpcoord.forces import ChordParams
from qpcoord.geometry import Array, closest_on_segments, wrap_angle
from qpcoord.motion import BaseDrive, BaseState, HolonomicDrive
from qpcoord.obstacles import ObstacleField
from qpcoord.robots.catalog import RobotModel, robot_model
from qpcoord.robots.manipulator import manipulator_for
from qpcoord.scenario.schema import Robot, Scenario
from qpcoord.updates import ChordUpdate, make_update


@dataclass
class Agent:
    spec: Robot
    model: RobotModel
    drive: BaseDrive | None
    chord: Chord
    state: BaseState
    params: ChordParams
    updater: ChordUpdate
    goal: Array
    goal_heading_rad: float
    static_ranges_m: Array
    arm: ArmPart | None = None
    base: TrackedBase | None = None
    tracking_err_max_m: float = 0.0

    @property
    def pass_radius_m(self) -> float:
        """Way poses this close count as passed: exact for a holonomic disc; for a tracked base
        and a configuration-space chord, a margin that keeps crowded way poses from stalling."""
        if self.drive is not None and not self.unified:
            return self.drive.pass_radius_m
        return PASS_RADIUS_TRACKED_M

    @property
    def unified(self) -> bool:
        """A manipulator whose chord covers its whole configuration."""
        return self.arm is not None and not self.arm.parts

    @property
    def base_chord(self) -> Array:
        """The chord's base positions (M+2, 2): what other robots see of it."""
        return np.asarray(self.chord.poses[:, :2])

    @property
    def position(self) -> Array:
        """The present pose in the chord's coordinates: base position, or configuration."""
        return self.arm.state.q if self.unified and self.arm is not None else self.state.position


def distance_to_polyline(point: Array, path: Array) -> float:
    if path.shape[0] < 2:
        return float(np.linalg.norm(point - path[0]))
    c = closest_on_segments(point[None], path[:-1], path[1:])[0]
    return float(np.min(np.linalg.norm(c - point, axis=1)))


def _goal_ranges(scenario: Scenario, goal: Array, radius_m: float) -> Array:
    """Ranges toward the static obstacles and walls, in ObstacleField column order."""
    centres, radii, polygons, bounds = static_field(scenario)
    field = ObstacleField(
        disc_centres=centres, disc_radii_m=radii, polygons=polygons, bounds=bounds
    )
    clearance, _ = field.clearance(goal[None], radius_m)
    return np.asarray(np.clip(clearance[0], 0.0, scenario.method.d_r))


def make_agents(scenario: Scenario, update: str) -> list[Agent]:
    m = scenario.method
    agents = []
    for spec in scenario.robots:
        model = robot_model(spec.model, spec.drive)
        start = np.asarray(spec.start.base[:2], float)
        goal = np.asarray(spec.goal.base[:2], float)
        arm = (
            make_arm_part(spec, model, manipulator_for(model), scenario, update)
            if model.arm_dof and spec.start.arm is not None
            else None
        )
        tracked = model.drive.is_nonholonomic
        agents.append(
            Agent(
                spec=spec,
                model=model,
                drive=HolonomicDrive(model) if not tracked else None,
                base=TrackedBase(model) if tracked else None,
                chord=Chord.straight(
                    start if arm is None or arm.parts else arm.state.q,
                    goal if arm is None or arm.parts else arm.goal_q,
                    m.way_poses,
                    Modification(m.modification),
                ),
                state=BaseState(
                    float(start[0]), float(start[1]), float(wrap_angle(spec.start.base[2]))
                ),
                params=ChordParams(
                    k_c=spec.k_c_base,
                    k_r=m.k_r,
                    d_r_m=m.d_r,
                    alpha=m.alpha,
                    radius_m=model.radius_m,
                ),
                updater=make_update(update, m),
                goal=goal,
                goal_heading_rad=float(wrap_angle(spec.goal.base[2])),
                static_ranges_m=_goal_ranges(scenario, goal, model.radius_m),
                arm=arm,
            )
        )
    return agents


def static_field(scenario: Scenario) -> tuple[Array, Array, tuple[Array, ...], Array]:
    circles = [o.circle for o in scenario.world.obstacles if o.circle is not None]
    centres = np.array([c.center for c in circles], float).reshape(-1, 2)
    radii = np.array([c.radius for c in circles], float)
    polygons = tuple(
        np.asarray(o.polygon, float) for o in scenario.world.obstacles if o.polygon is not None
    )
    return centres, radii, polygons, np.asarray(scenario.world.bounds, float)


def arm_at_goal(a: Agent, tol_rad: float) -> bool:
    return a.arm is None or bool(np.all(np.abs(a.arm.state.q[3:] - a.arm.goal_q[3:]) <= tol_rad))


def settled(a: Agent, tol_m: float, tol_rad: float, dt_s: float) -> bool:
    s = a.state
    return (
        float(np.linalg.norm(s.position - a.goal)) <= tol_m
        and abs(float(wrap_angle(s.theta_rad - a.goal_heading_rad))) <= tol_rad
        and abs(s.v_mps) <= a.model.a_max_mps2 * dt_s
        and arm_at_goal(a, tol_rad)
    )


def _move_arm(a: Agent, path: Array, dt_s: float) -> None:
    """One sampling time of a unified manipulator on a holonomic base."""
    assert a.arm is not None
    old = a.arm.state.q
    a.arm.state = a.arm.drive.step(a.arm.state, path, dt_s)
    _follow_configuration(a, old, dt_s)


def _move_arm_on_tracked_base(a: Agent, t_s: float, dt_s: float) -> None:
    """Unified manipulator on a nonholonomic base: the base tracks the whole-body plan's base
    motion, the joints follow its arm motion; the end effector is where both put it."""
    assert a.arm is not None and a.base is not None and a.arm.joint_plan is not None
    old = a.arm.state.q
    a.state = a.base.step(a.state, t_s, dt_s)
    planned = a.arm.joint_plan.at(t_s + dt_s)
    yaw = old[2] + float(wrap_angle(a.state.theta_rad - old[2]))
    q = np.concatenate([[a.state.x_m, a.state.y_m, yaw], planned.q[3:]])
    a.arm.state = ArmState(q, planned.rate)
    a.arm.planned_q = planned.q
    a.arm.ee_dev_max_m = max(a.arm.ee_dev_max_m, a.arm.ee_deviation(q))
    gap = float(np.linalg.norm(a.arm.ee_position(q) - a.arm.ee_position(planned.q)))
    a.arm.ee_plan_dev_max_m = max(a.arm.ee_plan_dev_max_m, gap)


def _move_arm_joints(a: Agent, dt_s: float) -> None:
    """Parts application: the joints move along the arm chord on the executed base."""
    assert a.arm is not None and a.arm.chord is not None
    base = np.array([a.state.x_m, a.state.y_m, a.state.theta_rad])
    q_now = np.concatenate([base, a.arm.state.q[3:]])
    path = a.arm.chord.path_from(q_now)
    path[:, :3] = base
    a.arm.state = a.arm.drive.step(ArmState(q_now, a.arm.state.rate), path, dt_s)
    a.arm.ee_dev_max_m = max(a.arm.ee_dev_max_m, a.arm.ee_deviation(a.arm.state.q))


def _follow_configuration(a: Agent, old: Array, dt_s: float) -> None:
    """The base state of a manipulator whose configuration just moved from ``old``."""
    assert a.arm is not None
    q = a.arm.state.q
    vel = (q[:2] - old[:2]) / dt_s
    a.state = BaseState(
        float(q[0]),
        float(q[1]),
        float(wrap_angle(q[2])),
        (float(vel[0]), float(vel[1])),
        float(np.linalg.norm(vel)),
        float((q[2] - old[2]) / dt_s),
    )
    a.arm.ee_dev_max_m = max(a.arm.ee_dev_max_m, a.arm.ee_deviation(q))


def prepare_arm_chord(a: Agent, reach_m: float) -> None:
    """Parts application: the arm chord's base coordinates become the executed base pose."""
    assert a.arm is not None and a.arm.chord is not None
    chord = a.arm.chord
    q_now = np.concatenate([[a.state.x_m, a.state.y_m, a.state.theta_rad], a.arm.state.q[3:]])
    if chord.modification is Modification.FIRST:
        chord.reanchor(q_now, reach_m)
    else:
        chord.mark_passed(q_now, reach_m)
    chord.poses[:, :3] = q_now[:3]


def executed_q(a: Agent) -> Array:
    """A manipulator's configuration: executed base pose and arm joints."""
    assert a.arm is not None
    return np.concatenate([[a.state.x_m, a.state.y_m, a.state.theta_rad], a.arm.state.q[3:]])


def move(a: Agent, t_s: float, dt_s: float) -> None:
    """One sampling time of a robot's motion, and its tracking error."""
    path = a.chord.path_from(a.position)
    if a.unified and a.base is None:
        _move_arm(a, path, dt_s)
    elif a.unified:
        _move_arm_on_tracked_base(a, t_s, dt_s)
    elif a.base is not None:
        a.state = a.base.step(a.state, t_s, dt_s)
        if a.arm is not None:
            _move_arm_joints(a, dt_s)
    else:
        assert a.drive is not None
        a.state = a.drive.step(a.state, path, a.goal_heading_rad, dt_s)
    error = (
        a.base.plan_error(a.state, t_s + dt_s)
        if a.base is not None
        else distance_to_polyline(a.position[:2], path[:, :2])
    )
    a.tracking_err_max_m = max(a.tracking_err_max_m, error)
