"""One run: the paper's procedure, sampling time by sampling time (docs/design.md "One run").

Every sampling time ``dt``:

1. every robot does its way-pose bookkeeping (paper Sect. 3) and then, highest priority first,
   relaxes its chord ``iterations`` times against what it must avoid (Eq. 2, Eq. 3;
   :mod:`qpcoord.run.neighbours`);
2. bases that execute plans get them (:mod:`qpcoord.planning.levels`): the CasADi level
   planner every ``replan_every`` sampling times, highest level first;
3. every robot gives its nominal command for the sampling time; the safety layer
   (:mod:`qpcoord.safety`, ``safety: on``) turns them into safe ones, changing as few as it
   can; every robot executes its command.

The run ends when every robot has settled at its goal, or at the time limit. Robot kinds differ
only behind :class:`~qpcoord.agents.protocol.Agent`; this loop never asks what a robot is.
"""

from __future__ import annotations

import time

import numpy as np

from qpcoord.agents.factory import make_agents
from qpcoord.agents.protocol import Horizon
from qpcoord.errors import RunTimeout
from qpcoord.planning.levels import LevelPlanners, replan, static_planning_obstacles
from qpcoord.planning.priorities import ranked as ranked_robots
from qpcoord.planning.priorities import resolve_priorities
from qpcoord.planning.problem import PlannerSettings
from qpcoord.results.run import RunResult
from qpcoord.run.deadlocks import DeadlockMonitor, DeadlockSettings
from qpcoord.run.neighbours import NeighbourIndex, Snapshot
from qpcoord.run.recorder import Recorder, RunCounts
from qpcoord.run.shortcuts import ShortcutMonitor
from qpcoord.safety.filter import SafetyFilter, SafetySettings
from qpcoord.scenario.schema import Scenario
from qpcoord.world.static import StaticWorld


def solve(
    scenario: Scenario,
    update: str | None = None,
    *,
    timeout_s: float | None = None,
    spatial_index: bool = True,
) -> RunResult:
    """Run a scenario with the ``force`` or ``qp`` chord update (default: the scenario's).

    ``timeout_s`` bounds the wall-clock time; a run that exceeds it raises :class:`RunTimeout`
    (it never changes a result). ``spatial_index=False`` hands every robot to every update
    (for benchmarks: same result).
    """
    wall_start = time.perf_counter()
    m, dt = scenario.method, scenario.time.dt
    update = update or m.update
    iterations = m.iterations_for(update)
    world = StaticWorld.from_spec(scenario.world)
    world_3d = world.field_3d()
    ranked = ranked_robots(scenario)
    scenario = resolve_priorities(scenario, world)
    agents = make_agents(scenario, update, world)
    planner_settings = PlannerSettings(knots=m.plan_knots, goal_tolerance_m=m.goal_tolerance)
    planners = LevelPlanners(dt, world.bounds, planner_settings)
    static_obstacles = static_planning_obstacles(world, planner_settings)
    # How far a way pose can move in this sampling time's updates: exact for the QP (its
    # trust region); the force step alpha |ef + rf| stays below it but deep inside obstacles.
    travel = iterations * m.trust_region * np.sqrt(2.0)
    d_r = m.d_r_for(update)
    settings = SafetySettings(margin_m=m.safety_margin, lookahead_m=m.safety_lookahead)
    safety = SafetyFilter(world, len(agents), settings) if m.safety else None
    deadlocks = (
        DeadlockMonitor(len(agents), d_r, DeadlockSettings(window_s=m.deadlock_window), ranked)
        if m.deadlock_window > 0
        else None
    )
    shortcuts = ShortcutMonitor(len(agents), dt) if m.deadlock_window > 0 else None
    recorder = Recorder(agents)
    recorder.record(0.0)
    recorder.snapshot(0.0)
    counts = RunCounts()

    for step in range(1, int(np.ceil(scenario.time.limit / dt - 1e-9)) + 1):
        t = (step - 1) * dt
        if timeout_s is not None and time.perf_counter() - wall_start > timeout_s:
            raise RunTimeout(f"timed out after {timeout_s:g} s at t = {t:.1f} s")
        snapshot = Snapshot.take(agents, dt)
        cycle_start = time.perf_counter()
        for a in agents:
            a.prepare()
        index = NeighbourIndex(
            agents, snapshot, world, world_3d, m.repulsion, d_r, travel, spatial_index
        )
        # Highest priority first (priorities change only when an automatic one is revised).
        for i in sorted(range(len(agents)), key=lambda i: agents[i].priority):
            report = agents[i].update(index.around(i), iterations)
            counts.solver_failures += report.failures
            counts.ee_line_failures += report.line_failures
        renew = (step - 1) % m.replan_every == 0 or any(a.needs_plan() for a in agents)
        horizon = Horizon(t, dt, m.plan_knots, renew)
        requests = [a.plan_request(horizon) for a in agents]
        planned = replan(requests, static_obstacles, t, planners, m.goal_tolerance)
        counts.solver_failures += planned.failures
        counts.relaxed_plans += planned.relaxed
        commands = [a.command(t, dt) for a in agents]
        if safety is not None:
            pairs = zip(agents, commands, strict=True)
            bodies = [a.safety_body(c, dt, settings.lookahead_m) for a, c in pairs]
            commands = safety.filter(bodies, commands, dt)
        recorder.cycle_ms.append((time.perf_counter() - cycle_start) * 1e3)

        for a, command in zip(agents, commands, strict=True):
            a.apply(command, t, dt)

        recorder.record(step * dt)
        if deadlocks is not None:
            deadlocks.check(step * dt, agents, dt)
        if shortcuts is not None:
            shortcuts.check(step, agents)
        done = all(a.settled(dt) for a in agents)
        if step % m.snapshot_every == 0 or done:
            recorder.snapshot(step * dt)
        if done:
            break
    wall_s = time.perf_counter() - wall_start
    resolved = None if deadlocks is None else deadlocks.resolved
    counts.planner_obstacles_dropped = planners.dropped
    counts.priority_swaps = 0 if deadlocks is None else deadlocks.swaps
    counts.shortcuts = 0 if shortcuts is None else int(shortcuts.taken.sum())
    return recorder.result(scenario, update, world, counts, wall_s, safety, resolved)
