"""Run metrics, computed from the executed trajectories alone -- this module trusts no planner.

Definitions (docs/metrics.md):

* **clearance** of a pair = centre distance minus radii. Between two samples every robot is taken
  to move on the straight segment joining them, and the clearance is minimised over the whole
  interval (continuous time), not only at the samples. Pairs: every two robots (one of them must
  avoid the other whatever their priorities), every robot and every static obstacle, every robot
  and the world's walls.
* **collision**: an interval of consecutive sampling periods with clearance < 0, per pair.
* **path_ratio** = travelled length / straight start-goal length (NaN when start = goal).
* **jerk** = ``int |d^3 p / dt^3|^2 dt`` by third finite differences of the sampled positions.
* **time_to_goal**: the first sample time after which the robot stays within the goal tolerance
  (a manipulator: its base, and every arm joint within ``heading_tolerance`` of its goal).
* **ee_line_dev_max** (a manipulator): the largest distance of the executed end effector from
  its start-goal segment; its arm's clearance is sampled (3-D, see
  :mod:`qpcoord.agents.arm`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.geometry import Array
from qpcoord.world.clearance import Geometry, obstacle_clearance, pair_clearance

__all__ = ["Geometry", "RobotMetrics", "RunMetrics", "evaluate", "obstacle_clearance",
           "pair_clearance"]  # fmt: skip

#: Clearances below this (m) count as contact; tolerates round-off of exact grazing.
COLLISION_TOLERANCE_M = 1e-9


@dataclass(frozen=True)
class RobotMetrics:
    name: str
    reached: bool
    time_to_goal_s: float
    path_length_m: float
    path_ratio: float
    min_clearance_m: float
    jerk: float
    ee_line_dev_max_m: float
    tracking_err_max_m: float
    ee_plan_dev_max_m: float = float("nan")


@dataclass(frozen=True)
class RunMetrics:
    success: bool
    collisions: int
    min_clearance_m: float
    makespan_s: float
    path_ratio_mean: float
    path_ratio_max: float
    jerk_mean: float
    ee_line_dev_max_m: float


def count_events(clearance: Array) -> int:
    """Number of separate contact intervals along axis 0, summed over the other axes."""
    hit = clearance.reshape(clearance.shape[0], -1) < -COLLISION_TOLERANCE_M
    starts = hit & ~np.vstack([np.zeros((1, hit.shape[1]), bool), hit[:-1]])
    return int(np.count_nonzero(starts))


def jerk_integral(positions: Array, dt_s: float) -> Array:
    """``int |d^3 p/dt^3|^2 dt`` per robot from (T, R, 2) samples."""
    if positions.shape[0] < 4:
        return np.zeros(positions.shape[1])
    third = np.diff(positions, n=3, axis=0) / dt_s**3
    return np.asarray(np.sum(np.sum(third**2, axis=-1), axis=0) * dt_s)


def time_to_goal(times: Array, distance_to_goal: Array, tolerance_m: float) -> float:
    """First time after which the distance stays within tolerance; NaN if it never does."""
    outside = np.nonzero(distance_to_goal > tolerance_m)[0]
    if outside.size == 0:
        return float(times[0])
    last = int(outside[-1])
    return float(times[last + 1]) if last + 1 < times.shape[0] else float("nan")


def evaluate(
    names: list[str],
    times: Array,
    positions: Array,
    starts: Array,
    goals: Array,
    geometry: Geometry,
    goal_tolerance_m: float,
    tracking_err_max_m: Array,
    ee_line_dev_max_m: Array,
    arm_clearance_m: Array | None = None,
    arm_at_goal: Array | None = None,
    ee_plan_dev_max_m: Array | None = None,
    arm_goal_error: Array | None = None,
    arm_tolerance_rad: float = 0.0,
) -> tuple[RunMetrics, list[RobotMetrics]]:
    """All metrics of one run from its sampled trajectories (T, R, 2).

    A manipulator adds ``arm_clearance_m`` (T, R): the clearance of its arm's control points
    from everything, at the samples (``inf`` for a bare base), whose contact intervals count
    as collisions; ``arm_at_goal`` (R,): whether its arm ended at the goal joints; and
    ``ee_plan_dev_max_m`` (R,): how far its end effector got from where its plan put it; and
    ``arm_goal_error`` (T, R): its largest joint error from the goal joints at each sample, so
    that its time to goal is when base *and* arm stay within their tolerances (the base within
    ``goal_tolerance_m``, every joint within ``arm_tolerance_rad``).
    """
    dt = float(times[1] - times[0]) if times.shape[0] > 1 else 1.0
    collisions, per_robot_clear = contacts(positions, geometry, arm_clearance_m)
    lengths = np.sum(np.linalg.norm(np.diff(positions, axis=0), axis=-1), axis=0)
    straight = np.linalg.norm(goals - starts, axis=1)
    ratios = np.where(straight > 1e-9, lengths / np.where(straight > 1e-9, straight, 1.0), np.nan)
    jerk = jerk_integral(positions, dt)
    final_gap = np.linalg.norm(positions[-1] - goals, axis=1)
    robots: list[RobotMetrics] = []
    for i, name in enumerate(names):
        reached = bool(final_gap[i] <= goal_tolerance_m) and (
            arm_at_goal is None or bool(arm_at_goal[i])
        )
        ttg = time_to_goal(
            times, np.linalg.norm(positions[:, i] - goals[i], axis=1), goal_tolerance_m
        )
        if arm_goal_error is not None:
            ttg = max(ttg, time_to_goal(times, arm_goal_error[:, i], arm_tolerance_rad))
        robots.append(
            RobotMetrics(
                name=name,
                reached=reached,
                time_to_goal_s=ttg if reached else float("nan"),
                path_length_m=float(lengths[i]),
                path_ratio=float(ratios[i]),
                min_clearance_m=float(per_robot_clear[i]),
                jerk=float(jerk[i]),
                ee_line_dev_max_m=float(ee_line_dev_max_m[i]),
                tracking_err_max_m=float(tracking_err_max_m[i]),
                ee_plan_dev_max_m=float(ee_plan_dev_max_m[i])
                if ee_plan_dev_max_m is not None
                else float("nan"),
            )
        )
    run = _run_metrics(robots, collisions, per_robot_clear, ratios, jerk, ee_line_dev_max_m)
    return run, robots


def contacts(
    positions: Array, geometry: Geometry, arm_clearance_m: Array | None = None
) -> tuple[int, Array]:
    """The contact intervals of a run's samples (T, R, 2) -- between robots, with static
    obstacles and (``arm_clearance_m``, T x R) of arms -- and every robot's least clearance
    (``inf`` from a single sample, which has no interval)."""
    R = positions.shape[1]
    if positions.shape[0] > 1:
        pairs = pair_clearance(positions, geometry.radii_m)
        static = obstacle_clearance(positions, geometry)
        iu = np.triu_indices(R, 1)
        collisions = count_events(pairs[:, iu[0], iu[1]]) + count_events(static)
        per_robot_clear = np.minimum(pairs.min(axis=(0, 2)), static.min(axis=(0, 2)))
    else:
        collisions = 0
        per_robot_clear = np.full(R, np.inf)
    if arm_clearance_m is not None:
        collisions += count_events(arm_clearance_m)
        per_robot_clear = np.minimum(per_robot_clear, arm_clearance_m.min(axis=0))
    return collisions, per_robot_clear


def _run_metrics(
    robots: list[RobotMetrics],
    collisions: int,
    clearances_m: Array,
    ratios: Array,
    jerk: Array,
    ee_dev_m: Array,
) -> RunMetrics:
    """The run's row from its robots' rows, contacts, least clearances, path ratios, jerks and
    end-effector deviations (NaN where a robot has none: its ratio for no straight line, its
    deviation for no arm)."""
    all_reached = all(r.reached for r in robots)
    finite_ratios = ratios[np.isfinite(ratios)]
    ee = ee_dev_m[np.isfinite(ee_dev_m)]
    return RunMetrics(
        success=all_reached and collisions == 0,
        collisions=collisions,
        min_clearance_m=float(clearances_m.min()),
        makespan_s=max(r.time_to_goal_s for r in robots) if all_reached else float("nan"),
        path_ratio_mean=float(finite_ratios.mean()) if finite_ratios.size else float("nan"),
        path_ratio_max=float(finite_ratios.max()) if finite_ratios.size else float("nan"),
        jerk_mean=float(jerk.mean()),
        ee_line_dev_max_m=float(ee.max()) if ee.size else float("nan"),
    )
