"""``solve``: the online :class:`~qpcoord.run.coordinator.Coordinator` closed by qpcoord's own
simulated plants (:mod:`qpcoord.run.plants`), sampling time by sampling time.

Every sampling time the plants report what the robots are observed at, the coordinator turns
that into setpoints, and the plants execute them. The run ends when every robot has settled at
its goal, or at the time limit. The record and its metrics hold the plants' true states.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from qpcoord.errors import RunTimeout
from qpcoord.results.run import RunResult
from qpcoord.run.coordinator import Coordinator
from qpcoord.run.plants import SimulatedPlant
from qpcoord.scenario.schema import PlantSpec, Scenario


def solve(
    scenario: Scenario,
    update: str | None = None,
    *,
    timeout_s: float | None = None,
    spatial_index: bool = True,
    plant: PlantSpec | None = None,
    progress: Callable[[float, int, int], None] | None = None,
) -> RunResult:
    """Run a scenario with the ``force`` or ``qp`` chord update (default: the scenario's).

    ``plant``: simulate with these errors (default the scenario's ``plant``, else exact).
    ``timeout_s`` bounds the wall-clock time; a run that exceeds it raises :class:`RunTimeout`
    (it never changes a result). ``spatial_index=False`` hands every robot to every update
    (for benchmarks: same result). ``progress(t_s, robots home, robots)`` is called every
    simulated second.
    """
    wall_start = time.perf_counter()
    dt = scenario.time.dt
    coordinator = Coordinator(scenario, update, spatial_index=spatial_index)
    robots = SimulatedPlant(scenario, plant if plant is not None else scenario.plant)
    truth = None if robots.exact else robots.samples
    coordinator.observe(0.0, robots.observations(0.0), truth and truth())
    every = max(1, round(1.0 / dt))
    for step in range(1, int(np.ceil(scenario.time.limit / dt - 1e-9)) + 1):
        t = (step - 1) * dt
        if timeout_s is not None and time.perf_counter() - wall_start > timeout_s:
            raise RunTimeout(f"timed out after {timeout_s:g} s at t = {t:.1f} s")
        robots.execute(coordinator.decide(t), dt)
        coordinator.observe(step * dt, robots.observations(step * dt), truth and truth())
        if progress is not None and (step % every == 0 or coordinator.done):
            home = sum(a.settled(dt) for a in coordinator.agents)
            progress(step * dt, home, len(coordinator.agents))
        if coordinator.done:
            break
    return coordinator.result(time.perf_counter() - wall_start)
