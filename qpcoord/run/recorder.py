"""What a run records -- every sample, chord snapshots, cycle times -- and its result.

The metrics are computed afterwards from the executed trajectories only
(:func:`qpcoord.results.metrics.evaluate`), by code that does not trust the planner.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from qpcoord.agents.protocol import Agent, Sample
from qpcoord.geometry import Array
from qpcoord.results.metrics import Geometry, evaluate
from qpcoord.results.run import RunResult
from qpcoord.safety.filter import SafetyFilter, SafetyStats
from qpcoord.scenario.schema import Scenario
from qpcoord.world.static import StaticWorld


@dataclass
class RunCounts:
    """What a run counts beside its trajectories (see docs/metrics.md)."""

    solver_failures: int = 0
    relaxed_plans: int = 0
    ee_line_failures: int = 0
    planner_obstacles_dropped: int = 0
    priority_swaps: int = 0
    shortcuts: int = 0


#: What the safety layer did to a robot in a sampling time (``RunResult.safety_events``), in
#: rising precedence: nothing, its command changed by the QP, braked by the shield, steered out
#: from inside a margin.
SAFETY_NONE, SAFETY_CHANGED, SAFETY_BRAKED, SAFETY_RECOVERED = 0, 1, 2, 3


@dataclass
class Recorder:
    """Samples of every robot, in scenario order."""

    agents: Sequence[Agent]
    times: list[float] = field(default_factory=list)
    poses: list[Array] = field(default_factory=list)
    joints: dict[str, list[Array]] = field(default_factory=dict)
    planned: dict[str, list[Array]] = field(default_factory=dict)
    snap_times: list[float] = field(default_factory=list)
    snaps: list[Array] = field(default_factory=list)
    cycle_ms: list[float] = field(default_factory=list)
    events: list[Array] = field(default_factory=list)
    _acted: NDArray[np.int64] | None = None

    def record(self, t_s: float, truth: Sequence[Sample] | None = None,
               safety: SafetyStats | None = None) -> None:  # fmt: skip
        """Every robot's sample at ``t_s``; ``truth``: the true poses and joints where a
        simulator knows them (the plans stay the agents'); ``safety``: the layer's counters,
        whose growth since the last sample is what it did in the step that ended here."""
        self.events.append(self._safety_events(safety))
        samples = [a.sample() for a in self.agents]
        if truth is not None:
            samples = [
                replace(s, pose=true.pose, joints=s.joints if true.joints is None else true.joints)
                for s, true in zip(samples, truth, strict=True)
            ]
        self.times.append(t_s)
        self.poses.append(np.stack([s.pose for s in samples]))
        for a, s in zip(self.agents, samples, strict=True):
            if s.joints is not None and s.planned is not None:
                self.joints.setdefault(a.name, []).append(s.joints)
                self.planned.setdefault(a.name, []).append(s.planned)

    def _safety_events(self, stats: SafetyStats | None) -> Array:
        """Per robot, the ``SAFETY_*`` code of the step that ended at this sample (nothing at
        the first sample, and with the layer off)."""
        if stats is None:
            return np.zeros(len(self.agents), np.int8)
        acted = np.stack([stats.active, stats.braking, stats.recoveries]).astype(np.int64)
        grew = acted > (acted if self._acted is None else self._acted)
        self._acted = acted
        codes = np.array([SAFETY_CHANGED, SAFETY_BRAKED, SAFETY_RECOVERED], np.int8)[:, None]
        return np.asarray(np.max(np.where(grew, codes, SAFETY_NONE), axis=0), np.int8)

    def snapshot(self, t_s: float) -> None:
        self.snap_times.append(t_s)
        self.snaps.append(np.stack([a.base_chord.copy() for a in self.agents]))

    def _arm_clearance(self, poses: Array, joints: dict[str, Array]) -> Array | None:
        """Sampled clearance (T, R) of every manipulator's arm points; inf for bare bases."""
        R = len(self.agents)
        radii = np.array([a.model.radius_m for a in self.agents])
        heights = np.array([a.model.height_m for a in self.agents])
        out = np.full((poses.shape[0], R), np.inf)
        found = False
        for i, a in enumerate(self.agents):
            others = np.array([j for j in range(R) if j != i], dtype=int)
            series = a.arm_clearance(
                poses[:, i], joints.get(a.name), poses[:, others, :2], radii[others],
                heights[others],
            )  # fmt: skip
            if series is not None:
                out[:, i], found = series, True
        return out if found else None

    def _arm_goal_error(self, scenario: Scenario, samples: int, joints: dict[str, Array]
                        ) -> Array:  # fmt: skip
        """(T, R): every arm's largest joint error from its goal joints (0 for a bare base)."""
        out = np.zeros((samples, len(self.agents)))
        for i, (a, spec) in enumerate(zip(self.agents, scenario.robots, strict=True)):
            if a.name in joints and spec.goal.arm is not None:
                goal = np.asarray(spec.goal.arm, float)
                out[:, i] = np.abs(joints[a.name] - goal).max(axis=1)
        return out

    def result(
        self,
        scenario: Scenario,
        update: str,
        world: StaticWorld,
        counts: RunCounts,
        wall_s: float,
        safety: SafetyFilter | None,
        deadlocks_resolved: Array | None = None,
    ) -> RunResult:
        m = scenario.method
        times = np.asarray(self.times)
        poses = np.stack(self.poses)
        joints = {name: np.stack(q) for name, q in self.joints.items()}
        outcomes = [a.outcome() for a in self.agents]
        geometry = Geometry.of(world, np.array([a.model.radius_m for a in self.agents]))
        run_metrics, robot_metrics = evaluate(
            names=[a.name for a in self.agents],
            times=times,
            positions=poses[:, :, :2],
            starts=np.array([r.start.base[:2] for r in scenario.robots], float),
            goals=np.array([a.goal for a in self.agents]),
            geometry=geometry,
            goal_tolerance_m=m.goal_tolerance,
            tracking_err_max_m=np.array([o.tracking_err_max_m for o in outcomes]),
            ee_line_dev_max_m=np.array([o.ee_line_dev_max_m for o in outcomes]),
            arm_clearance_m=self._arm_clearance(poses, joints),
            arm_at_goal=np.array([o.arm_at_goal for o in outcomes]),
            ee_plan_dev_max_m=np.array([o.ee_plan_dev_max_m for o in outcomes]),
            arm_goal_error=self._arm_goal_error(scenario, times.shape[0], joints),
            arm_tolerance_rad=m.heading_tolerance,
        )
        return RunResult(
            scenario=scenario,
            update=update,
            times_s=times,
            poses=poses,
            chord_times_s=np.asarray(self.snap_times),
            chords=np.stack(self.snaps),
            arm_joints=joints,
            planned_configurations={n: np.stack(q) for n, q in self.planned.items()},
            cycle_ms=np.asarray(self.cycle_ms),
            solver_failures=counts.solver_failures,
            relaxed_plans=counts.relaxed_plans,
            metrics=run_metrics,
            robot_metrics=robot_metrics,
            wall_s=wall_s,
            safety_active=None if safety is None else safety.stats.active.copy(),
            safety_infeasible=None if safety is None else safety.stats.infeasible.copy(),
            safety_brakes=None if safety is None else safety.stats.braking.copy(),
            margin_recoveries=None if safety is None else safety.stats.recoveries.copy(),
            safety_events=None if safety is None else np.stack(self.events),
            safety_ms=np.zeros(0) if safety is None else np.asarray(safety.stats.filter_ms),
            deadlocks_resolved=deadlocks_resolved,
            planner_obstacles_dropped=counts.planner_obstacles_dropped,
            ee_line_failures=counts.ee_line_failures,
            priority_swaps=counts.priority_swaps,
            shortcuts=counts.shortcuts,
        )
