"""The manipulator's chord update as mink QPs, one per way pose (targets frozen from neighbours).

Per way pose ``j``: a position-only ``FrameTask`` per control point toward its Eq. 2 target
``t_i = p_i^{j-1} + w_ij (p_i^{j+1} - p_i^{j-1})`` with cost ``sqrt(k_c,i)`` (mink squares
costs), the :class:`~qpcoord.updates.qp.mink_tasks.RepulsionTask` for the active pairs,
damping ``mu``, ``ConfigurationLimit`` and ``VelocityLimit`` (the step per iteration bounded
by the trust region), and -- when the scenario asks -- the end-effector line as a constraint.
Solved with one persistent OSQP instance
(:class:`PersistentOsqp`: mink builds the QP, OSQP only updates its values), or any solver of
qpsolvers through ``mink.solve_ik``. Without active pairs, the linear term is ``-sum_i J_i^T ef_i``,
so the fixed points are the force method's. With a line, every new way pose is then brought
back onto it by :class:`~qpcoord.updates.qp.line_hold.LineHold` (mink QPs with the line as their
only constraint, to ``1e-9`` m within the joint limits), which removes the second-order drift of
the linearised constraint; where that fails the way pose stays where it was, on the line, and is
counted in ``line_failures``. A QP that fails keeps its way pose and is counted in ``failures``
(the arm's force step, the planar fallback, is stable only for tiny step gains).
"""

from __future__ import annotations

import warnings
from typing import Any

import mink
import mujoco
import numpy as np
from qpsolvers.warnings import SparseConversionWarning

from qpcoord.chords.arm_forces import ArmChordParams, control_point_paths
from qpcoord.chords.chord import Chord
from qpcoord.geometry import Array
from qpcoord.robots.manipulator import END_EFFECTOR, Manipulator
from qpcoord.robots.model import BASE_DOF
from qpcoord.updates.protocol import UpdateReport
from qpcoord.updates.qp.line_hold import LineHold
from qpcoord.updates.qp.mink_osqp import PersistentOsqp
from qpcoord.updates.qp.mink_tasks import EndEffectorLineTask, RepulsionTask
from qpcoord.world.obstacles3d import ObstacleField3D

#: OSQP on the arm QPs: ill-conditioned (end-effector weights of hundreds) and small, so a
#: moderate tolerance with room to iterate; tighter ones make its infeasibility test misfire.
ARM_OSQP_SETTINGS: dict[str, Any] = {"eps_abs": 1e-6, "eps_rel": 1e-6, "max_iter": 20000}


class ArmQpUpdate:
    """Relaxes a manipulator chord with mink QPs; keeps the end effector on a line if given."""

    name = "qp"

    def __init__(
        self,
        arm: Manipulator,
        *,
        mu: float = 1e-3,
        trust_region: float = 0.3,
        ee_line: tuple[Array, Array] | None = None,
        solver: str = "osqp",
        frozen_base: bool = False,
    ) -> None:
        self.arm = arm
        self.mj = mujoco.MjModel.from_xml_path(str(arm.path))
        self.configuration = mink.Configuration(self.mj)
        self.mu = mu
        # "osqp": one persistent OSQP; "qpsolvers:<name>": mink.solve_ik through qpsolvers.
        self.persistent = PersistentOsqp(ARM_OSQP_SETTINGS) if solver == "osqp" else None
        self.solver = solver.removeprefix("qpsolvers:")
        names = [self.mj.joint(i).name for i in range(self.mj.njnt)]
        self.limits = [
            mink.ConfigurationLimit(self.mj),
            mink.VelocityLimit(self.mj, {n: trust_region for n in names}),
        ]
        self.cp_names = [c.name for c in arm.control_points]
        self.frame_tasks = [
            mink.FrameTask(n, "site", position_cost=1.0, orientation_cost=0.0)
            for n in self.cp_names
        ]
        self.repulsion: RepulsionTask | None = None
        self.line_task = (
            EndEffectorLineTask(END_EFFECTOR, *ee_line) if ee_line is not None else None
        )
        self.line = (
            LineHold(self.mj, self.line_task, arm.lower, arm.upper, step_max=trust_region, mu=mu)
            if self.line_task is not None
            else None
        )
        # Parts application: the base coordinates are the executed base pose, not variables.
        self.freeze = mink.DofFreezingTask(self.mj, list(range(BASE_DOF))) if frozen_base else None

    def _step(
        self, q: Array, targets: Array, field: ObstacleField3D, params: ArmChordParams
    ) -> Array:
        self.configuration.update(q)
        for task, target, k in zip(self.frame_tasks, targets, params.k_c, strict=True):
            task.set_position_cost(np.sqrt(k))
            rotation = mink.SO3.from_matrix(
                self.configuration.get_transform_frame_to_world(task.frame_name, "site")
                .rotation()
                .as_matrix()
            )
            task.set_target(mink.SE3.from_rotation_and_translation(rotation, target))
        tasks: list[mink.Task] = list(self.frame_tasks)
        if field.count:
            if self.repulsion is None:
                self.repulsion = RepulsionTask(params.k_r)
            points = self.arm.positions(q)
            radii = np.array([c.radius_m for c in self.arm.control_points])
            d, n = field.clearance(points, radii)
            ranges = field.ranges(params.d_r_m)
            i, k = np.nonzero(d < ranges[None, :])
            self.repulsion.set_pairs([self.cp_names[c] for c in i], n[i, k], d[i, k], ranges[k])
            if i.size:
                tasks.append(self.repulsion)
        constraints = [c for c in (self.line_task, self.freeze) if c is not None] or None
        if self.persistent is not None:
            problem = mink.build_ik(
                self.configuration, tasks, dt=1.0, damping=self.mu, limits=self.limits,
                constraints=constraints,
            )  # fmt: skip
            step = self.persistent.solve(problem)
            if step is None:
                raise mink.NoSolutionFound("osqp")
            return step
        tolerance: dict[str, Any] = ARM_OSQP_SETTINGS if self.solver == "osqp" else {}
        with warnings.catch_warnings():
            # mink hands qpsolvers dense matrices; the conversion warning is about speed only.
            warnings.simplefilter("ignore", SparseConversionWarning)
            # OSQP's notice that it will raise on failure one day: we check the result.
            warnings.filterwarnings("ignore", "The default value of raise_error", Warning)
            velocity = mink.solve_ik(
                self.configuration, tasks, dt=1.0, solver=self.solver, damping=self.mu,
                limits=self.limits, constraints=constraints, **tolerance,
            )  # fmt: skip
        return np.asarray(velocity)

    def update(
        self, chord: Chord, field: ObstacleField3D, params: ArmChordParams, iterations: int
    ) -> UpdateReport:
        failures = line_failures = 0
        for _ in range(iterations):
            paths = control_point_paths(self.arm, chord.poses)
            prev, here, nxt = paths[:-2], paths[1:-1], paths[2:]
            a = np.linalg.norm(here - prev, axis=-1, keepdims=True)
            b = np.linalg.norm(nxt - here, axis=-1, keepdims=True)
            w = np.where(a + b > 0, a / np.maximum(a + b, 1e-12), 0.5)
            targets = prev + w * (nxt - prev)
            steps = np.zeros_like(chord.poses[1:-1])
            moving = chord.movable()[1:-1]
            for j in np.nonzero(moving)[0]:
                try:
                    steps[j] = self._step(chord.poses[1 + j], targets[j], field, params)
                except (mink.NoSolutionFound, mink.NotWithinConfigurationLimits):
                    # Keep the way pose: the arm's force step is stable only for a step gain
                    # far below 1/k_c,ee, which a QP scenario has no reason to set.
                    failures += 1
            for j in np.nonzero(moving)[0]:
                q = chord.poses[1 + j] + steps[j]
                if self.line is not None:
                    held = self.line.hold(q)
                    if held is None:
                        # The line is out of reach within the limits from here: keep the way
                        # pose, which is on it, and count it.
                        line_failures += 1
                        continue
                    q = held
                else:
                    q = np.clip(q, self.arm.lower, self.arm.upper)  # OSQP's rounding only
                chord.poses[1 + j] = q
        return UpdateReport(iterations=iterations, failures=failures, line_failures=line_failures)
