"""Results: the ``RunResult`` of one run, its files, and the batch tables.

Files are written atomically: a run's folder is filled under a temporary name and renamed into
place, and tables are written to a temporary file and renamed, so a reader never sees half of
one.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from qpcoord.geometry import Array
from qpcoord.results.metrics import RobotMetrics, RunMetrics
from qpcoord.scenario.schema import Scenario
from qpcoord.version import __version__

if TYPE_CHECKING:
    from matplotlib.figure import Figure

RUN_COLUMNS = (
    "scenario", "update", "success", "collisions", "min_clearance_m", "makespan_s",
    "path_ratio_mean", "path_ratio_max", "jerk_mean", "ee_line_dev_max_m", "ee_line_failures",
    "cycle_ms_median", "cycle_ms_p95", "solver_failures", "relaxed_plans", "safety_active_frac",
    "safety_infeasible", "safety_brakes", "margin_recoveries", "deadlocks_resolved",
    "priority_swaps", "shortcuts", "planner_obstacles_dropped", "wall_s", "error",
)  # fmt: skip
ROBOT_COLUMNS = (
    "scenario", "update", "robot", "model", "priority", "reached", "time_to_goal_s",
    "path_length_m", "path_ratio", "min_clearance_m", "jerk", "ee_line_dev_max_m",
    "tracking_err_max_m", "ee_plan_dev_max_m", "safety_active_frac", "safety_infeasible",
    "safety_brakes", "margin_recoveries", "deadlocks_resolved",
)  # fmt: skip


def run_key(scenario: Scenario, update: str) -> str:
    """What makes a run's result: the scenario's content, the update and qpcoord's version
    (a hash; a stored run with another key is stale)."""
    content = json.dumps(scenario.model_dump(mode="json"), sort_keys=True)
    return hashlib.sha256(f"{content}\n{update}\n{__version__}".encode()).hexdigest()


@dataclass(frozen=True)
class RunResult:
    """Everything one run produced.

    Attributes:
        times_s: (T,) sample times.
        poses: (T, R, 3) base poses ``x, y, theta`` of every robot, in scenario order.
        chord_times_s: (S,) times of the chord snapshots.
        chords: (S, R, M+2, 2) chord snapshots.
        cycle_ms: (T-1,) compute time of each sampling time (updates, planner, safety layer).
        safety_active, safety_infeasible: per robot, sampling times whose command the safety
            layer changed, and those it found infeasible (``None`` with ``safety: off``).
        safety_brakes: per robot, sampling times the shield made it brake (``None`` with
            ``safety: off``).
        margin_recoveries: per robot, sampling times the shield steered it out from inside a
            margin (``None`` with ``safety: off``).
        safety_events: (T, R) what the safety layer did to each robot in the sampling time that
            ended at each sample: 0 nothing, 1 its command changed, 2 braked by the shield,
            3 steered out of a margin (``qpcoord.run.recorder.SAFETY_*``; ``None`` with
            ``safety: off``).
        safety_ms: (T-1,) the safety layer's compute time per sampling time (empty if off).
        ee_line_failures: way-pose updates whose end-effector line could not be held within
            the limits (the way pose kept where it was, on the line).
        arm_joints: per manipulator (by robot name), its arm joints at every sample (T, n).
        planned_configurations: per manipulator, the configuration its plan had for every
            sample (T, 3 + n); the executed one where the robot follows its chord itself.
    """

    scenario: Scenario
    update: str
    times_s: Array
    poses: Array
    chord_times_s: Array
    chords: Array
    cycle_ms: Array
    solver_failures: int
    metrics: RunMetrics
    robot_metrics: list[RobotMetrics]
    wall_s: float
    arm_joints: dict[str, Array] = field(default_factory=dict)
    planned_configurations: dict[str, Array] = field(default_factory=dict)
    safety_active: Array | None = None
    safety_infeasible: Array | None = None
    safety_brakes: Array | None = None
    margin_recoveries: Array | None = None
    safety_events: Array | None = None
    safety_ms: Array = field(default_factory=lambda: np.zeros(0))
    deadlocks_resolved: Array | None = None
    planner_obstacles_dropped: int = 0
    relaxed_plans: int = 0
    ee_line_failures: int = 0
    priority_swaps: int = 0
    shortcuts: int = 0

    @property
    def steps(self) -> int:
        """Sampling times run."""
        return int(self.times_s.shape[0] - 1)

    def safety_active_frac(self) -> Array:
        """Per robot, the share of sampling times whose command the safety layer changed
        (NaN with ``safety: off``)."""
        if self.safety_active is None:
            return np.full(len(self.robot_names), np.nan)
        return np.asarray(self.safety_active / max(self.steps, 1))

    @property
    def robot_names(self) -> list[str]:
        return [r.name for r in self.scenario.robots]

    def trajectory(self, robot: str) -> Array:
        """(T, 3) poses of one robot."""
        return np.asarray(self.poses[:, self.robot_names.index(robot)])

    def configurations(self, robot: str) -> Array:
        """(T, 3 + n) base poses and arm joints of a manipulator."""
        return np.hstack([self.trajectory(robot), self.arm_joints[robot]])

    def run_row(self) -> dict[str, Any]:
        cyc = self.cycle_ms if self.cycle_ms.size else np.array([np.nan])
        return {
            "scenario": self.scenario.name,
            "update": self.update,
            **asdict(self.metrics),
            "ee_line_failures": self.ee_line_failures,
            "cycle_ms_median": float(np.median(cyc)),
            "cycle_ms_p95": float(np.percentile(cyc, 95)),
            "solver_failures": self.solver_failures,
            "relaxed_plans": self.relaxed_plans,
            "safety_active_frac": float(np.mean(self.safety_active_frac())),
            "safety_infeasible": ""
            if self.safety_infeasible is None
            else int(self.safety_infeasible.sum()),
            "safety_brakes": "" if self.safety_brakes is None else int(self.safety_brakes.sum()),
            "margin_recoveries": ""
            if self.margin_recoveries is None
            else int(self.margin_recoveries.sum()),
            "deadlocks_resolved": ""
            if self.deadlocks_resolved is None
            else int(self.deadlocks_resolved.sum()),
            "priority_swaps": self.priority_swaps,
            "shortcuts": self.shortcuts,
            "planner_obstacles_dropped": self.planner_obstacles_dropped,
            "wall_s": self.wall_s,
            "error": "",
        }

    def robot_rows(self) -> list[dict[str, Any]]:
        rows = []
        active = self.safety_active_frac()
        for k, (spec, rm) in enumerate(zip(self.scenario.robots, self.robot_metrics, strict=True)):
            row = asdict(rm)
            row["robot"] = row.pop("name")
            infeasible = "" if self.safety_infeasible is None else int(self.safety_infeasible[k])
            brakes = "" if self.safety_brakes is None else int(self.safety_brakes[k])
            resolved = "" if self.deadlocks_resolved is None else int(self.deadlocks_resolved[k])
            recoveries = "" if self.margin_recoveries is None else int(self.margin_recoveries[k])
            rows.append(
                {"scenario": self.scenario.name, "update": self.update, "model": spec.model,
                 "priority": spec.rank, **row, "safety_active_frac": float(active[k]),
                 "safety_infeasible": infeasible, "safety_brakes": brakes,
                 "margin_recoveries": recoveries, "deadlocks_resolved": resolved}
            )  # fmt: skip
        return rows

    def plot(self, path: str | Path | None = None) -> Figure:
        """The paper-style figure of the paths; saved to ``path`` when given."""
        from qpcoord.output.plots_paths import plot_paths

        fig = plot_paths(self)
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig
