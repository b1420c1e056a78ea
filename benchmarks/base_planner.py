"""Base planner benchmark: cold and warm solve times of one level's CasADi NLP, side by side.

For 1, 2 and 4 bases of one priority level (Bullwinkle, Scout, PeopleBot, Scout: skid-steer and
differential drives) crossing a 10 m square, horizons of 30, 50 and 60 knots (h = 0.1 s), and 0
or 3 higher-priority robots moving across the area:

* **cold**: building the solvers (``nlpsol`` with ``expand=True``) plus the first solve;
* **warm**: a replan 0.5 s later from the shifted previous solution, as the run does, with the
  bases moved along their first plans; median of ``REPLANS`` consecutive replans;

with the planner's default solver (Fatrop, the relaxed NLP and IPOPT as its fallbacks) and,
beside it, IPOPT alone on the same NLP (``nlp_solver="ipopt"``, warm-started from the shifted
primal-dual solution), and the ratio of their warm replans.

Then levels of 10 and 20 Scouts swapping across a circle (the ``circle`` family, one priority
level), planned as a run plans them (:func:`qpcoord.planning.levels.replan`), both ways a level
of more than four bases can be: in turn, one NLP per base (``large_levels: sequential``, the
default), and together by sequential convex programming (``scp``, :mod:`qpcoord.planning.scp`):
the wall time of one replan of the whole level, median and largest over ``LEVEL_REPLANS``
replans ``SHIFT`` sampling times apart, with the robots driven along their plans in between,
and the replans that failed; beside them, for 10 bases, the same level as one coupled IPOPT
NLP (the planner of levels of up to four bases) over ``IPOPT_REPLANS`` replans, the replans it
failed and those it planned only on its relaxed NLP (giving up some clearance).

Last, whole runs (qp update) of the circle, crossing and corridor families with 10 Scouts in
one level, three scenes (seeds) each, planned in turn and by SCP: whether all arrive, contacts,
makespan and the replans that failed.

Run: ``python benchmarks/base_planner.py``. Targets: warm replan <= 10 ms for one base, 50 knots
and 3 moving obstacles; <= 100 ms for a level of 10 bases.
"""

from __future__ import annotations

import os

# One BLAS and OpenMP thread, as in the safety benchmark: the compute per step is one core's, and
# the tables do not depend on the machine's core count (a threaded BLAS sums in another order,
# and IPOPT's MUMPS then can take other iterations: the coupled 10-Scout level below fails one
# replan of three with one thread and none with this machine's default).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from qpcoord import solve  # noqa: E402
from qpcoord.agents.factory import make_agents  # noqa: E402
from qpcoord.agents.protocol import Horizon  # noqa: E402
from qpcoord.planning.levels import (  # noqa: E402
    LevelPlanners,
    ReplanCounts,
    replan,
    static_planning_obstacles,
)
from qpcoord.planning.nlp import LevelPlanner  # noqa: E402
from qpcoord.planning.problem import (  # noqa: E402
    LargeLevels,
    NlpSolver,
    Obstacles,
    PlannerSettings,
    reference_path,
)
from qpcoord.robots.catalog import CATALOG  # noqa: E402
from qpcoord.scenario.generate import scenario as generated  # noqa: E402
from qpcoord.world.static import StaticWorld  # noqa: E402

H = 0.1
REPLANS = 8
SHIFT = 5
BOUNDS = np.array([-5.0, -5.0, 5.0, 5.0])
MODELS = ("bullwinkle", "scout2", "peoplebot", "scout2")
LEVEL_REPLANS = 8
#: The coupled IPOPT NLP of a level, the alternative to SCP, is run for levels up to this size
#: and over fewer replans (it takes over ten times as long).
IPOPT_BASES = 10
IPOPT_REPLANS = 3
RUN_FAMILIES = ("circle", "crossing", "corridor")
RUN_SEEDS = (0, 1, 2)
LARGE_LEVELS: tuple[LargeLevels, ...] = ("sequential", "scp")


def level(bases: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Starts on a circle of radius 3 and goals opposite: everyone crosses the centre."""
    angles = 2 * np.pi * np.arange(bases) / max(bases, 1) + 0.3
    starts = np.stack([3 * np.cos(angles), 3 * np.sin(angles), angles + np.pi], axis=1)
    goals = [-s[:2] for s in starts]
    return starts, goals


def moving(count: int, knots: int, t0: float) -> Obstacles:
    """Robots crossing the square along lines at 0.4 m/s, seen over the horizon from ``t0``."""
    t = t0 + H * np.arange(knots + 1)
    paths = []
    for k in range(count):
        direction = np.array([np.cos(1.0 + 2.1 * k), np.sin(1.0 + 2.1 * k)])
        start = -3.5 * direction + np.array([0.0, 0.8 * (k - 1)])
        paths.append(start + 0.4 * t[:, None] * direction)
    if not paths:
        return Obstacles.empty(knots)
    return Obstacles(np.stack(paths), np.full(count, 0.3))


def run(bases: int, knots: int, obstacles: int, solver: NlpSolver) -> tuple[float, float, int]:
    models = tuple(CATALOG[m] for m in MODELS[:bases])
    starts, goals = level(bases)
    settings = PlannerSettings(knots=knots, obstacle_slots=max(obstacles, 1), nlp_solver=solver)
    states, controls = starts.copy(), np.zeros((bases, 2))
    failures = 0
    warm: list[float] = []
    t_cold = time.perf_counter()
    planner = LevelPlanner(models, H, BOUNDS, settings)
    cold_ms = 0.0
    for k in range(REPLANS + 1):
        t0 = k * SHIFT * H
        refs = np.stack(
            [
                reference_path(np.stack([s[:2], g]), 0.8 * m.v_max_mps, H, knots)
                for s, g, m in zip(states, goals, models, strict=True)
            ]
        )
        plans, stats = planner.solve(
            t0, states, controls, refs, np.zeros(bases), np.zeros(bases),
            moving(obstacles, knots, t0),
        )  # fmt: skip
        if k == 0:
            cold_ms = (time.perf_counter() - t_cold) * 1e3
        else:
            warm.append(stats.wall_ms)
        if plans is None:
            failures += 1
            continue
        states = np.array([p.state_at(t0 + SHIFT * H) for p in plans])
        controls = np.array([p.input_at(t0 + SHIFT * H) for p in plans])
    return cold_ms, statistics.median(warm), failures


def level_replans(
    bases: int, replans: int, large_levels: LargeLevels, *, max_coupled: int | None = None
) -> tuple[float, float, ReplanCounts]:
    """Median and largest wall time (ms) of replanning a level of ``bases`` Scouts, and the
    failed and relaxed replans.
    ``max_coupled`` at least ``bases`` plans the level as one IPOPT NLP instead (IPOPT, as
    Fatrop fails every replan of this level, and takes longer)."""
    s = generated("circle", bases, 0, model="scout2", same_priority=True)
    world = StaticWorld.from_spec(s.world)
    agents = make_agents(s, "qp", world)
    settings = PlannerSettings(knots=s.method.plan_knots, goal_tolerance_m=s.method.goal_tolerance,
                               large_levels=large_levels)  # fmt: skip
    if max_coupled is not None:
        settings = dataclasses.replace(settings, max_coupled=max_coupled, nlp_solver="ipopt")
    planners = LevelPlanners(H, world.bounds, settings)
    static = static_planning_obstacles(world, settings)
    times, counts = [], ReplanCounts()
    for k in range(replans + 1):
        t = k * SHIFT * H
        for a in agents:
            a.prepare()
        requests = [a.plan_request(Horizon(t, H, settings.knots, True)) for a in agents]
        start = time.perf_counter()
        counts += replan(requests, static, t, planners, s.method.goal_tolerance)
        if k:  # the first replan builds the solvers
            times.append((time.perf_counter() - start) * 1e3)
        for step in range(SHIFT):
            tt = t + step * H
            for a in agents:
                a.apply(a.command(tt, H), tt, H)
    return statistics.median(times), max(times), counts


def level_runs(family: str, bases: int, seed: int, large_levels: LargeLevels
               ) -> dict[str, object]:  # fmt: skip
    """A whole run of ``bases`` Scouts of one level in ``family`` (the qp update)."""
    s = generated(family, bases, seed, model="scout2", same_priority=True)
    s = s.model_copy(update={"method": s.method.model_copy(update={"large_levels": large_levels})})
    return solve(s, "qp").run_row()


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one base, 30 knots: seconds")
    args = parser.parse_args()
    print("| bases | knots | moving obstacles | cold ms (build + solve) | warm replan ms (median) "
          "| failures | IPOPT warm replan ms (median) | IPOPT failures "
          "| IPOPT / Fatrop |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for bases in (1,) if args.quick else (1, 2, 4):
        for knots in (30,) if args.quick else (30, 50, 60):
            for obstacles in (0, 3):
                cold, warm, failures = run(bases, knots, obstacles, "fatrop")
                _, ipopt, ipopt_failures = run(bases, knots, obstacles, "ipopt")
                print(f"| {bases} | {knots} | {obstacles} | {cold:.0f} | {warm:.1f} | {failures} "
                      f"| {ipopt:.1f} | {ipopt_failures} | {ipopt / warm:.1f} |")  # fmt: skip
    print()
    print("| bases in the level | in turn replan ms (median) | in turn largest "
          "| in turn failed replans | SCP replan ms (median) | SCP largest | SCP failed replans "
          "| coupled IPOPT ms (median) | IPOPT failed | IPOPT relaxed |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for bases in (5,) if args.quick else (10, 20):
        replans = 2 if args.quick else LEVEL_REPLANS
        cells = []
        for large_levels in LARGE_LEVELS:
            median, largest, counts = level_replans(bases, replans, large_levels)
            cells.append(f"{median:.1f} | {largest:.1f} | {counts.failures}")
        if bases <= IPOPT_BASES:
            ipopt, _, coupled = level_replans(
                bases, 1 if args.quick else IPOPT_REPLANS, "scp", max_coupled=bases
            )
            cells.append(f"{ipopt:.1f} | {coupled.failures} | {coupled.relaxed}")
        else:
            cells.append("not run (minutes per replan) | |")
        print(f"| {bases} | " + " | ".join(cells) + " |")
    if args.quick:
        return
    print()
    print(
        "| run (10 Scouts, one level) | in turn: all arrive | contacts | makespan s "
        "| failed replans | SCP: all arrive | contacts | makespan s | failed replans |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for family in RUN_FAMILIES:
        for seed in RUN_SEEDS:
            cells = []
            for large_levels in LARGE_LEVELS:
                row = level_runs(family, 10, seed, large_levels)
                cells.append(f"{row['success']} | {row['collisions']} | "
                             f"{row['makespan_s']:.1f} | {row['solver_failures']}")  # fmt: skip
            print(f"| {row['scenario']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
