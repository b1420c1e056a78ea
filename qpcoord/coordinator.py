"""One run: sampling times, chord updates in priority order, robot motion, recording.

At each sampling time (DESIGN.md "One run"):

1. every robot, highest priority first, gathers what it must avoid -- static obstacles and the
   walls, robots of higher priority and robots of its own priority (the highest level ignores
   everyone else) -- and updates its chord ``iterations`` times. Obstacles are the other robots'
   poses at the start of the sampling time (``repulsion: current``, the paper's choice), or their
   chords' way poses matched by how far ahead of the robot they lie (``predicted``). A
   manipulator's arm chord is updated against 3-D obstacles (:mod:`qpcoord.arm_agent`);
2. nonholonomic bases get plans (:mod:`qpcoord.planning`, :mod:`qpcoord.base_motion`): from
   the CasADi level planner every ``replan_every`` sampling times, or from their chords;
3. every robot moves for ``dt``: a holonomic base along its chord within its limits, a
   nonholonomic one through its tracker and plant, a manipulator's arm along its chord.

Repulsion ranges: ``d_r`` for a moving robot; for what does not move -- static obstacles, the
walls, and robots settled at their goals -- ``min(d_r, c)`` with ``c`` the clearance the robot's
own goal has from it. A valid goal may lie closer than ``d_r`` to a wall or to another robot's
goal; with the full range the way poses that crowd the goal (``first``) would be pushed off it
for good, and the robot would hover instead of settling. Eq. 3 still pushes out of contact.

All robots see the same snapshot of poses, so robots of equal priority are treated alike
whatever their order in the file. Only robots within reach enter a robot's update
(:func:`robots_in_reach`): a KD-tree returns the robots that some way pose of the chord has
within ``d_r + r_i + r_max`` plus how far the way poses can move in this sampling time's
updates; any other robot exerts no force on the chord, so the result is the one with every
robot, at a cost per robot that does not grow with their number. The run ends when every robot
has settled at its goal, or at the time limit.
"""

from __future__ import annotations

import time as _time
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from qpcoord.agents import (
    Agent,
    arm_at_goal,
    executed_q,
    make_agents,
    move,
    prepare_arm_chord,
    settled,
    static_field,
)
from qpcoord.arm_agent import (
    ArmPart,
    min_clearance,
    static_field_3d,
    with_robots,
)
from qpcoord.arm_chord import control_point_paths
from qpcoord.base_motion import (
    configuration_plan,
    rollout,
)
from qpcoord.chord import Modification
from qpcoord.errors import RunTimeout
from qpcoord.geometry import Array
from qpcoord.metrics import Geometry, evaluate
from qpcoord.motion import UnicycleDrive
from qpcoord.nonholonomic import Obstacles, PlannerSettings
from qpcoord.obstacles import ObstacleField
from qpcoord.obstacles3d import ObstacleField3D
from qpcoord.planning import LevelPlanners, PlanningRobot, replan, static_planning_obstacles
from qpcoord.results import RunResult
from qpcoord.scenario.schema import Method, Scenario


def _predicted_centres(me: Agent, other_poses: Array, other_pursued: int) -> Array:
    """The other robot's way poses matched to my interior way poses by steps ahead: (M, 2)."""
    m = me.chord.poses.shape[0]
    ahead = np.arange(1, m - 1) - me.chord.pursued
    idx = np.clip(other_pursued + ahead, 0, other_poses.shape[0] - 1)
    return np.asarray(other_poses[idx])


def robots_in_reach(
    way_poses: Array, reach_m: float, tree: cKDTree, owner: NDArray[np.int_]
) -> set[int]:
    """The robots owning a point of ``tree`` within ``reach_m`` of some way pose.

    ``tree`` holds the points other robots repel from (present poses, or all their way poses for
    ``repulsion: predicted``) and ``owner`` the robot of each point.
    """
    hits = tree.query_ball_point(way_poses, reach_m)
    return {int(owner[k]) for near in hits for k in near}


def _reach_points(a: Agent) -> tuple[Array, float]:
    """The planar points of a chord that other robots can repel, and their largest radius."""
    if a.arm is None:
        return a.base_chord, a.model.radius_m
    chord = a.arm.chord if a.arm.chord is not None else a.chord
    points = control_point_paths(a.arm.arm, chord.poses)[:, :, :2].reshape(-1, 2)
    return points, max(c.radius_m for c in a.arm.arm.control_points)


def _arm_field(
    a: ArmPart,
    others: list[int],
    agents: list[Agent],
    present: Array,
    parked: Array,
    static: ObstacleField3D,
    d_r_m: float,
) -> ObstacleField3D:
    """The 3-D obstacles a manipulator's arm avoids: robots ``others``, static ones, walls."""
    radii = np.array([agents[j].model.radius_m for j in others]).reshape(-1)
    heights = np.array([agents[j].model.height_m for j in others]).reshape(-1)
    robots = with_robots(ObstacleField3D(), present[others], radii, heights)
    goal_gap = min_clearance(a.arm, a.goal_q, robots, base=True) if others else np.zeros(0)
    ranges = np.where(parked[others], np.clip(goal_gap, 0.0, d_r_m), d_r_m)
    return with_robots(static, present[others], radii, heights, ranges, a.static_ranges_m)


def _arm_clearance(
    agents: list[Agent], poses: Array, joints: dict[str, Array], static: ObstacleField3D
) -> Array:
    """Sampled clearance of every manipulator's arm points from everything: (T, R), inf else."""
    T, R = poses.shape[0], len(agents)
    out = np.full((T, R), np.inf)
    radii = np.array([a.model.radius_m for a in agents])
    heights = np.array([a.model.height_m for a in agents])
    for i, a in enumerate(agents):
        if a.arm is None:
            continue
        others = np.array([j for j in range(R) if j != i], dtype=int)
        for t in range(T):
            q = np.concatenate([poses[t, i], joints[a.spec.name][t]])
            field = with_robots(static, poses[t, others, :2], radii[others], heights[others])
            d = min_clearance(a.arm.arm, q, field, base=False)
            out[t, i] = d.min() if d.size else np.inf
    return out


def _replan(
    agents: list[Agent],
    t_s: float,
    dt_s: float,
    planners: LevelPlanners,
    static: Obstacles,
    m: Method,
    renew: bool,
) -> int:
    """Plans for the tracked bases; returns the failures.

    Plans of ``base_planner: chord`` bases follow their chords as the look-ahead law would,
    which reacts to the chord every sampling time, so they are renewed every sampling time.
    The levels' NLPs, and the whole-body plans of unified manipulators on nonholonomic bases,
    when ``renew`` (every ``replan_every``): between two, the tracker follows the plan.
    """
    if not any(a.base is not None for a in agents):
        return 0  # every base follows its chord itself
    N = m.plan_knots
    times: Array = t_s + dt_s * np.arange(N + 1, dtype=float)
    levels_due = (
        renew
        and m.base_planner == "casadi"
        and any(a.base is not None and not a.unified for a in agents)
    )
    robots = []
    for i, a in enumerate(agents):
        path = a.chord.path_from(a.position)
        r = PlanningRobot(i, a.spec.priority, a.model, a.state, path[:, :2], a.goal_heading_rad)
        robots.append(r)
        if a.unified and a.arm is not None and a.base is not None:
            if renew or a.arm.joint_plan is None:
                a.base.plan, a.arm.joint_plan = configuration_plan(
                    a.arm.drive, a.arm.state, path, t_s, dt_s, N
                )
            assert a.base.plan is not None
            r.future = a.base.plan.positions(times)
        elif a.base is not None and m.base_planner == "chord":
            law = UnicycleDrive(a.model, m.goal_tolerance)
            a.base.plan = rollout(law, a.state, path, a.goal_heading_rad, t_s, dt_s, N)
            r.future = a.base.plan.positions(times)
        elif a.base is not None:
            r.base = a.base
        elif not levels_due:
            continue
        elif a.unified and a.arm is not None:
            plan, _ = configuration_plan(a.arm.drive, a.arm.state, path, t_s, dt_s, N)
            r.future = plan.positions(times)
        else:
            assert a.drive is not None
            prediction = rollout(a.drive, a.state, path, a.goal_heading_rad, t_s, dt_s, N)
            r.future = prediction.states[:, :2]
    if not levels_due or not any(r.base is not None for r in robots):
        return 0
    return replan(robots, static, t_s, planners, m.goal_tolerance)


def solve(
    scenario: Scenario,
    update: str | None = None,
    *,
    timeout_s: float | None = None,
    spatial_index: bool = True,
) -> RunResult:
    """Run a scenario with the ``force`` or ``qp`` chord update (default: the scenario's).

    ``timeout_s`` bounds the wall-clock time; a run that exceeds it raises :class:`RunTimeout`.
    ``spatial_index=False`` hands every robot to every update (for benchmarks: same result).
    """
    wall_start = _time.perf_counter()
    m = scenario.method
    update = update or m.update
    iterations = m.iterations_for(update)
    agents = make_agents(scenario, update)
    R = len(agents)
    dt = scenario.time.dt
    n_steps = int(np.ceil(scenario.time.limit / dt - 1e-9))
    order = sorted(range(R), key=lambda i: agents[i].spec.priority)
    s_centres, s_radii, s_polygons, bounds = static_field(scenario)
    static_3d = static_field_3d(scenario)
    radii = np.array([a.model.radius_m for a in agents])
    priorities = np.array([a.spec.priority for a in agents])
    arms = [a for a in agents if a.arm is not None]

    times = [0.0]
    poses = [np.array([[a.state.x_m, a.state.y_m, a.state.theta_rad] for a in agents])]
    joints = {a.spec.name: [a.arm.state.q[3:].copy()] for a in arms if a.arm is not None}
    planned = {a.spec.name: [executed_q(a)] for a in arms}
    planners = LevelPlanners(dt, bounds, PlannerSettings(knots=m.plan_knots))
    static_obstacles = static_planning_obstacles(scenario, m.plan_knots)
    snap_times: list[float] = [0.0]
    snaps: list[Array] = [np.stack([a.base_chord.copy() for a in agents])]
    cycle_ms: list[float] = []
    failures = 0

    for step in range(1, n_steps + 1):
        if timeout_s is not None and _time.perf_counter() - wall_start > timeout_s:
            raise RunTimeout(f"timed out after {timeout_s:g} s at t = {times[-1]:.1f} s")
        present = np.array([a.state.position for a in agents])
        parked = np.array([settled(a, m.goal_tolerance, m.heading_tolerance, dt) for a in agents])
        before = [(a.base_chord.copy(), a.chord.pursued) for a in agents]
        cycle_start = _time.perf_counter()
        for a in agents:
            if a.arm is not None and a.arm.chord is not None:
                prepare_arm_chord(a, m.reach)
            if a.chord.modification is Modification.FIRST:
                a.chord.reanchor(a.position, max(m.reach, a.pass_radius_m))
                if a.unified and a.arm is not None and a.arm.line is not None:
                    # Resampling in configuration space leaves the line to second order.
                    for j in range(1, a.chord.poses.shape[0] - 1):
                        a.chord.poses[j] = a.arm.line.project(a.arm.arm, a.chord.poses[j])
        if m.repulsion == "predicted":
            points = np.concatenate([a.base_chord for a in agents])
            owner = np.repeat(np.arange(R), [a.chord.poses.shape[0] for a in agents])
        else:
            points, owner = present, np.arange(R)
        tree = cKDTree(points)
        # How far a way pose can move in this sampling time's updates: exact for the QP (its
        # trust region); the force step alpha |ef + rf| stays below it but deep inside obstacles.
        travel = iterations * m.trust_region * np.sqrt(2.0)
        for i in order:
            a = agents[i]
            if spatial_index:
                reach_points, reach_radius = _reach_points(a)
                reach = m.d_r + reach_radius + radii.max() + travel
                near: Iterable[int] = robots_in_reach(reach_points, reach, tree, owner)
            else:
                near = range(R)
            others = sorted(j for j in near if j != i and priorities[j] <= priorities[i])
            if a.arm is not None:
                field_3d = _arm_field(a.arm, others, agents, present, parked, static_3d, m.d_r)
                arm_chord = a.arm.chord if a.arm.chord is not None else a.chord
                failures += a.arm.updater.update(
                    arm_chord, field_3d, a.arm.params, iterations
                ).failures
                if a.unified:
                    continue
            if m.repulsion == "predicted" and others:
                per_pose = []
                for j in others:
                    # Higher levels were updated already this sampling time; peers were not.
                    src = (
                        (agents[j].chord.poses, agents[j].chord.pursued)
                        if priorities[j] < priorities[i]
                        else before[j]
                    )
                    per_pose.append(_predicted_centres(a, src[0], src[1]))
                moving = np.stack(per_pose, axis=1)
                fixed = np.broadcast_to(s_centres, (moving.shape[0], *s_centres.shape))
                centres = np.concatenate([moving, fixed], axis=1)
            else:
                centres = np.concatenate([present[others].reshape(-1, 2), s_centres])
            goal_gap = np.linalg.norm(present[others] - a.goal, axis=1) - radii[i] - radii[others]
            robot_ranges = np.where(parked[others], np.clip(goal_gap, 0.0, m.d_r), m.d_r)
            field = ObstacleField(
                disc_centres=centres,
                disc_radii_m=np.concatenate([radii[others], s_radii]),
                polygons=s_polygons,
                bounds=bounds,
                ranges_m=np.concatenate([robot_ranges, a.static_ranges_m]),
            )
            failures += a.updater.update(a.chord, field, a.params, iterations).failures
        t_prev = (step - 1) * dt
        renew = (step - 1) % m.replan_every == 0 or any(
            a.base is not None and a.base.plan is None for a in agents
        )
        failures += _replan(agents, t_prev, dt, planners, static_obstacles, m, renew)
        cycle_ms.append((_time.perf_counter() - cycle_start) * 1e3)

        for a in agents:
            move(a, t_prev, dt)
            if a.chord.modification is not Modification.FIRST:
                a.chord.mark_passed(a.position, max(m.reach, a.pass_radius_m))

        t = step * dt
        times.append(t)
        poses.append(np.array([[a.state.x_m, a.state.y_m, a.state.theta_rad] for a in agents]))
        for a in arms:
            assert a.arm is not None
            joints[a.spec.name].append(a.arm.state.q[3:].copy())
            planned[a.spec.name].append(
                a.arm.planned_q.copy() if a.arm.planned_q is not None else executed_q(a)
            )
        done = all(settled(a, m.goal_tolerance, m.heading_tolerance, dt) for a in agents)
        if step % m.snapshot_every == 0 or done:
            snap_times.append(t)
            snaps.append(np.stack([a.base_chord.copy() for a in agents]))
        if done:
            break

    times_arr = np.asarray(times)
    poses_arr = np.stack(poses)
    arm_joints = {name: np.stack(q) for name, q in joints.items()}
    planned_configurations = {name: np.stack(q) for name, q in planned.items()}
    geometry = Geometry(
        radii_m=radii,
        circles=tuple((s_centres[k], float(s_radii[k])) for k in range(s_radii.shape[0])),
        polygons=s_polygons,
        bounds=bounds,
    )
    names = [a.spec.name for a in agents]
    run_metrics, robot_metrics = evaluate(
        names=names,
        times=times_arr,
        positions=poses_arr[:, :, :2],
        starts=np.array([a.spec.start.base[:2] for a in agents], float),
        goals=np.array([a.goal for a in agents]),
        geometry=geometry,
        goal_tolerance_m=m.goal_tolerance,
        tracking_err_max_m=np.array([a.tracking_err_max_m for a in agents]),
        ee_line_dev_max_m=np.array(
            [a.arm.ee_dev_max_m if a.arm is not None else np.nan for a in agents]
        ),
        arm_clearance_m=_arm_clearance(agents, poses_arr, arm_joints, static_3d) if arms else None,
        arm_at_goal=np.array([arm_at_goal(a, m.heading_tolerance) for a in agents]),
        ee_plan_dev_max_m=np.array(
            [a.arm.ee_plan_dev_max_m if a.arm is not None else np.nan for a in agents]
        ),
    )
    return RunResult(
        scenario=scenario,
        update=update,
        times_s=times_arr,
        poses=poses_arr,
        chord_times_s=np.asarray(snap_times),
        chords=np.stack(snaps),
        arm_joints=arm_joints,
        planned_configurations=planned_configurations,
        cycle_ms=np.asarray(cycle_ms),
        solver_failures=failures,
        metrics=run_metrics,
        robot_metrics=robot_metrics,
        wall_s=_time.perf_counter() - wall_start,
    )
