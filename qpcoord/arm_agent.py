"""A mobile manipulator in a run: its chord, update, field and metrics.

``unified`` (paper Sect. 4): one chord over the whole configuration. ``parts``: the base is
planned as any base (its planar chord, then the base planner), and the arm has its own chord in
joint space whose base coordinates are, at every sampling time, the *executed* base pose (frozen
in the update), so the arm avoids obstacles around where the base really is.

The chord's way poses are whole configurations ``q = (x, y, yaw, q_arm)``; the update is the
paper's ``J^T f`` (:class:`~qpcoord.arm_chord.ArmForceUpdate`) or the mink QP
(:class:`~qpcoord.qp.arm_update.ArmQpUpdate`). The arm sees 3-D obstacles
(:class:`~qpcoord.obstacles3d.ObstacleField3D`): the other robots as vertical cylinders of their
catalog radius and height, static obstacles extruded to their ``height``, and the walls. The
robots it must avoid are the coordinator's (priority rule and reach); planar robots see the
manipulator as its base disc.

Repulsion ranges follow the planar rule: ``d_r`` for moving robots; for what does not move (static
obstacles, walls, parked robots) the clearance the robot's *goal configuration* has from it, at
most ``d_r`` -- its control points there, not only its base.

Control-point coefficients ``k_c``: the scenario's ``elastic`` map by control-point name without
the ``cp_`` prefix (``base``, ``ee``, ``upper_arm``, ...); points not named take ``base``'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.arm_chord import ArmChordParams, ArmForceUpdate
from qpcoord.arm_motion import ArmState, ManipulatorDrive
from qpcoord.base_motion import JointPlan
from qpcoord.chord import Chord, Modification
from qpcoord.errors import UnsupportedError
from qpcoord.geometry import Array, closest_on_segments
from qpcoord.obstacles3d import ObstacleField3D
from qpcoord.qp.arm_update import ArmQpUpdate
from qpcoord.qp.mink_tasks import EndEffectorLineTask
from qpcoord.robots.catalog import RobotModel
from qpcoord.robots.manipulator import CONTROL_POINT_PREFIX, END_EFFECTOR, Manipulator
from qpcoord.scenario.schema import Method, Pose, Robot, Scenario


def configuration(pose: Pose, arm: Manipulator) -> Array:
    """``(x, y, yaw, q_arm)`` of a scenario pose; an omitted arm is the zero configuration."""
    joints = pose.arm if pose.arm is not None else [0.0] * arm.arm_dof
    return np.array([*pose.base, *joints], dtype=float)


def control_point_k_c(robot: Robot, arm: Manipulator) -> Array:
    """``k_c`` of every control point from the scenario's ``elastic`` map."""
    base = robot.k_c_base
    names = [c.name.removeprefix(CONTROL_POINT_PREFIX) for c in arm.control_points]
    return np.array([robot.elastic.get(n, base) for n in names])


def static_field_3d(scenario: Scenario) -> ObstacleField3D:
    """Static obstacles (circles as cylinders, polygons as prisms) and the walls."""
    circles = [o for o in scenario.world.obstacles if o.circle is not None]
    return ObstacleField3D(
        centres=np.array([o.circle.center for o in circles if o.circle], float).reshape(-1, 2),
        radii_m=np.array([o.circle.radius for o in circles if o.circle], float),
        heights_m=np.array([o.height for o in circles], float),
        polygons=tuple(
            (np.asarray(o.polygon, float), o.height)
            for o in scenario.world.obstacles
            if o.polygon is not None
        ),
        bounds=np.asarray(scenario.world.bounds, float),
    )


def with_robots(
    static: ObstacleField3D,
    centres: Array,
    radii_m: Array,
    heights_m: Array,
    ranges_m: Array | None = None,
    static_ranges_m: Array | None = None,
) -> ObstacleField3D:
    """``static`` with robot cylinders in front (robots first, as in the planar field)."""
    ranges = None
    if ranges_m is not None and static_ranges_m is not None:
        ranges = np.concatenate([ranges_m, static_ranges_m])
    return ObstacleField3D(
        centres=np.concatenate([centres.reshape(-1, 2), static.centres]),
        radii_m=np.concatenate([radii_m, static.radii_m]),
        heights_m=np.concatenate([heights_m, static.heights_m]),
        polygons=static.polygons,
        bounds=static.bounds,
        ranges_m=ranges,
    )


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
    """Everything a run keeps for one manipulator beyond its planar base."""

    arm: Manipulator
    params: ArmChordParams
    updater: ArmForceUpdate | ArmQpUpdate
    drive: ManipulatorDrive
    state: ArmState
    goal_q: Array
    ee_segment: tuple[Array, Array]
    line: EndEffectorLineTask | None
    static_ranges_m: Array
    parts: bool = False
    chord: Chord | None = None
    joint_plan: JointPlan | None = None
    planned_q: Array | None = None
    ee_dev_max_m: float = 0.0
    ee_plan_dev_max_m: float = 0.0

    def ee_position(self, q: Array) -> Array:
        return np.asarray(self.arm.positions(q)[self.arm.index(END_EFFECTOR)])

    def ee_deviation(self, q: Array) -> float:
        """Distance of the end effector at ``q`` from its start-goal segment."""
        return distance_to_segment(self.ee_position(q), *self.ee_segment)

    def goal_ranges(self, field: ObstacleField3D, d_r_m: float) -> Array:
        """Ranges toward what does not move: the goal configuration's clearance, at most d_r."""
        return np.clip(min_clearance(self.arm, self.goal_q, field, base=True), 0.0, d_r_m)


def make_arm_part(
    spec: Robot, model: RobotModel, arm: Manipulator, scenario: Scenario, update: str
) -> ArmPart:
    """The arm part of a manipulator agent, for the ``force`` or ``qp`` update."""
    m: Method = scenario.method
    parts = m.application == "parts"
    if parts and spec.task.ee_line:
        raise UnsupportedError(
            f"robot {spec.name}: task.ee_line needs application 'unified' (the paper: "
            "task-consistent motion is not possible when base and arm are planned apart)"
        )
    if m.repulsion != "current":
        raise UnsupportedError(
            f"robot {spec.name}: a manipulator repels from present poses only (repulsion: current)"
        )
    q_start, q_goal = configuration(spec.start, arm), configuration(spec.goal, arm)
    ee = arm.index(END_EFFECTOR)
    segment = (arm.positions(q_start)[ee], arm.positions(q_goal)[ee])
    params = ArmChordParams(k_c=control_point_k_c(spec, arm), k_r=m.k_r, d_r_m=m.d_r, alpha=m.alpha)
    line = None
    updater: ArmForceUpdate | ArmQpUpdate
    if update == "force":
        updater = ArmForceUpdate(arm, frozen_base=parts)
    else:
        updater = ArmQpUpdate(
            arm,
            mu=m.mu,
            trust_region=m.trust_region,
            ee_line=segment if spec.task.ee_line else None,
            solver=m.qp_solver,
            frozen_base=parts,
        )
        line = updater.line
    project = (lambda q: line.project(arm, q)) if line is not None else None
    static = static_field_3d(scenario)
    part = ArmPart(
        arm=arm,
        params=params,
        updater=updater,
        drive=ManipulatorDrive(model, arm.lower, arm.upper, project),
        state=ArmState(q_start),
        goal_q=q_goal,
        ee_segment=segment,
        line=line,
        static_ranges_m=np.zeros(0),
        parts=parts,
        chord=Chord.straight(q_start, q_goal, m.way_poses, Modification(m.modification))
        if parts
        else None,
    )
    part.static_ranges_m = part.goal_ranges(static, m.d_r)
    return part
