"""A mobile manipulator's arm in a run: its kinematics, chord update, 3-D field and metrics.

Shared by both applications (paper Sect. 4): ``unified`` (:mod:`qpcoord.agents.unified`) relaxes
one chord over the whole configuration ``q = (x, y, yaw, q_arm)``; ``parts``
(:mod:`qpcoord.agents.parts`) gives the arm a chord of its own whose base coordinates are the
executed base pose. The update is the paper's ``J^T f`` or the mink QP (the registry of
:mod:`qpcoord.updates.registry`). The arm sees 3-D obstacles
(:class:`~qpcoord.world.obstacles3d.ObstacleField3D`): the other robots as vertical cylinders
of their catalog radius and height, static obstacles extruded to their ``height``, and the
walls. Planar robots see the manipulator as its base disc.

The arm repels from the other robots' present poses whatever ``repulsion`` says (their
cylinders where they stand); robots without an arm see the manipulator's chord as any chord.
Repulsion ranges follow the planar rule (:mod:`qpcoord.agents.fields`): ``d_r`` for moving
robots; for what does not move the clearance the robot's *goal configuration* has from it, at
most ``d_r`` -- its control points there, not only its base.

Control-point coefficients ``k_c``: the scenario's ``elastic`` map by control-point name without
the ``cp_`` prefix (``base``, ``ee``, ``upper_arm``, ...); points not named take ``base``'s.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from qpcoord.agents.fields import robot_cylinders, robot_ranges, with_robots
from qpcoord.agents.protocol import AgentOutcome, Surroundings
from qpcoord.chords.arm_forces import ArmChordParams, control_point_paths
from qpcoord.chords.chord import Chord, Modification
from qpcoord.errors import UnsupportedError
from qpcoord.geometry import Array, closest_on_segments
from qpcoord.motion.arm import ArmState, ManipulatorDrive
from qpcoord.motion.command import Command
from qpcoord.motion.plan import JointPlan
from qpcoord.robots.manipulator import CONTROL_POINT_PREFIX, END_EFFECTOR, Manipulator
from qpcoord.robots.model import RobotModel
from qpcoord.safety.arm import arm_body, with_arm
from qpcoord.safety.bodies import SafetyBody
from qpcoord.scenario.schema import Method, Pose, Robot
from qpcoord.updates.protocol import ArmChordUpdate, LineConstraint, UpdateReport
from qpcoord.updates.registry import ArmOptions, make_arm_update
from qpcoord.world.obstacles3d import ObstacleField3D


def configuration(pose: Pose, arm: Manipulator) -> Array:
    """``(x, y, yaw, q_arm)`` of a scenario pose; an omitted arm is the zero configuration."""
    joints = pose.arm if pose.arm is not None else [0.0] * arm.arm_dof
    return np.array([*pose.base, *joints], dtype=float)


def control_point_k_c(robot: Robot, arm: Manipulator) -> Array:
    """``k_c`` of every control point from the scenario's ``elastic`` map."""
    base = robot.k_c_base
    names = [c.name.removeprefix(CONTROL_POINT_PREFIX) for c in arm.control_points]
    return np.array([robot.elastic.get(n, base) for n in names])


def min_clearance(arm: Manipulator, q: Array, field: ObstacleField3D, *, base: bool) -> Array:
    """Clearance of the control points at ``q`` from every obstacle, minimised over points (K,).

    ``base=False`` leaves the base control point out (the planar disc covers it).
    """
    points = arm.positions(q)
    radii = np.array([c.radius_m for c in arm.control_points])
    keep = np.ones(len(radii), bool) if base else ~np.isin(np.arange(len(radii)), [0])
    d, _ = field.clearance(points[keep], radii[keep])
    return np.asarray(d.min(axis=0)) if d.shape[1] else np.zeros(0)


def distance_to_segment(point: Array, a: Array, b: Array) -> float:
    """Distance of a 3-D point from the segment ``a b``."""
    c = closest_on_segments(point[None], a[None], b[None])[0, 0]
    return float(np.linalg.norm(point - c))


@dataclass
class ArmPart:
    """Everything a run keeps for one manipulator's arm.

    ``state`` is the whole configuration; ``chord`` the arm's own chord (parts application)
    or ``None`` where the robot's chord is the configuration chord (unified).
    """

    arm: Manipulator
    params: ArmChordParams
    updater: ArmChordUpdate
    drive: ManipulatorDrive
    state: ArmState
    goal_q: Array
    ee_segment: tuple[Array, Array]
    static_ranges_m: Array
    world_3d: ObstacleField3D
    chord: Chord | None = None
    joint_plan: JointPlan | None = None
    planned_q: Array | None = None
    ee_dev_max_m: float = 0.0
    ee_plan_dev_max_m: float = 0.0

    @property
    def line(self) -> LineConstraint | None:
        return self.updater.line

    def ee_position(self, q: Array) -> Array:
        return np.asarray(self.arm.positions(q)[self.arm.index(END_EFFECTOR)])

    def ee_deviation(self, q: Array) -> float:
        """Distance of the end effector at ``q`` from its start-goal segment."""
        return distance_to_segment(self.ee_position(q), *self.ee_segment)

    def track_deviation(self, q: Array) -> None:
        self.ee_dev_max_m = max(self.ee_dev_max_m, self.ee_deviation(q))

    def reach_points(self, chord: Chord) -> tuple[Array, float]:
        """The planar footprint of every control point along ``chord``, and their top radius."""
        points = control_point_paths(self.arm, chord.poses)[:, :, :2].reshape(-1, 2)
        return points, max(c.radius_m for c in self.arm.control_points)

    def hold(self, command: Command) -> Command:
        """``command`` with the arm's joints held where they are (the shield's backup)."""
        return replace(command, joints=self.state.q[3:].copy(), rate=0.0)

    def safety(self, body: SafetyBody, command: Command,
               hold: Callable[[Command], Command] | None = None) -> SafetyBody:  # fmt: skip
        """The base's ``body`` carrying this arm, whose joints move as ``command`` says;
        ``hold`` is its backup (default :meth:`hold`)."""
        assert command.joints is not None, "a manipulator's command carries its joints"
        arm = arm_body(self.arm, self.state.q[3:], command.joints, command.rate,
                       hold or self.hold)  # fmt: skip
        return with_arm(body, arm)

    def field(self, near: Surroundings) -> ObstacleField3D:
        """The 3-D obstacles: the robots of ``near`` as cylinders, static ones, walls."""
        centres, radii, heights = robot_cylinders(near)
        robots = with_robots(ObstacleField3D(), centres, radii, heights)
        gaps = (
            min_clearance(self.arm, self.goal_q, robots, base=True) if near.robots else np.zeros(0)
        )
        ranges = robot_ranges(near.robots, near.d_r_m, gaps)
        return with_robots(near.world_3d, centres, radii, heights, ranges, self.static_ranges_m)

    def update(self, chord: Chord, near: Surroundings, iterations: int) -> UpdateReport:
        return self.updater.update(chord, self.field(near), self.params, iterations)

    def at_goal(self, tol_rad: float) -> bool:
        """Every arm joint within ``tol_rad`` of its goal."""
        return bool(np.all(np.abs(self.state.q[3:] - self.goal_q[3:]) <= tol_rad))

    def outcome(self, tracking_err_max_m: float, tol_rad: float) -> AgentOutcome:
        return AgentOutcome(
            tracking_err_max_m, self.ee_dev_max_m, self.ee_plan_dev_max_m, self.at_goal(tol_rad)
        )

    def clearance_series(
        self, poses: Array, joints: Array | None, others: Array, radii_m: Array, heights_m: Array
    ) -> Array:
        """Sampled clearance (T,) of the arm's points (not the base disc) from the robots
        ``others`` (T, K, 2) and the static world."""
        assert joints is not None, "a manipulator records its joints"
        out = np.full(poses.shape[0], np.inf)
        for t in range(poses.shape[0]):
            q = np.concatenate([poses[t], joints[t]])
            field = with_robots(self.world_3d, others[t], radii_m, heights_m)
            d = min_clearance(self.arm, q, field, base=False)
            out[t] = d.min() if d.size else np.inf
        return out


def make_arm_part(
    spec: Robot,
    model: RobotModel,
    arm: Manipulator,
    method: Method,
    update: str,
    world: ObstacleField3D,
    *,
    parts: bool,
) -> ArmPart:
    """The arm part of a manipulator, for the ``force`` or ``qp`` update."""
    if parts and spec.task.ee_line:
        raise UnsupportedError(
            f"robot {spec.name}: task.ee_line needs application 'unified' (the paper: "
            "task-consistent motion is not possible when base and arm are planned apart)"
        )
    q_start, q_goal = configuration(spec.start, arm), configuration(spec.goal, arm)
    ee = arm.index(END_EFFECTOR)
    segment = (arm.positions(q_start)[ee], arm.positions(q_goal)[ee])
    params = ArmChordParams(
        k_c=control_point_k_c(spec, arm),
        k_r=method.k_r,
        d_r_m=method.d_r_for(update),
        alpha=method.alpha,
    )
    options = ArmOptions(frozen_base=parts, ee_line=segment if spec.task.ee_line else None)
    updater = make_arm_update(update, method, arm, options)
    line = updater.line
    hold = line.hold if line is not None else None
    return ArmPart(
        arm=arm,
        params=params,
        updater=updater,
        drive=ManipulatorDrive(model, arm.lower, arm.upper, hold),
        state=ArmState(q_start),
        goal_q=q_goal,
        ee_segment=segment,
        static_ranges_m=np.clip(
            min_clearance(arm, q_goal, world, base=True), 0.0, method.d_r_for(update)
        ),
        world_3d=world,
        chord=Chord.straight(q_start, q_goal, method.way_poses, Modification(method.modification))
        if parts
        else None,
    )
