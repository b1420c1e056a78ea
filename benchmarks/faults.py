"""Faults benchmark: qpcoord on plants that are not its model -- noisy, late observations and
executed velocities off their setpoints -- at 0, 1x and 2x the bounds it declares.

Every scene runs with both updates at three levels, on qpcoord's simulated plants
(:mod:`qpcoord.run.plants`), contacts and arrivals counted by the metrics code on the plants'
*true* states:

* ``0``: the exact plant (the fault-free run, the makespan the others are divided by);
* ``1x``: ``method.uncertainty`` declared at the bounds below and the plant's errors drawn up to
  them: the safety layer's guarantee says no contact;
* ``2x``: the same declaration, the plant's errors up to twice the bounds and 5 % of setpoints
  dropped (the robot executes its previous one): outside the guarantee, reported as it is.

Bounds: observed positions off by up to ``POSITION_M``, headings by ``HEADING_RAD``, executed
velocities, turn and joint rates by ``VELOCITY_FRAC`` of their size, observations one sampling
time late (stamped). Draws seeded by the scene's seed.

Scenes: the stress set's families, sizes and seeds (:mod:`qpcoord.scenario.stress`) with the
default method (``--scenes`` of them), and vs_peers' navground scenes with 8 and 16 agents.

Then ``Coordinator.step`` itself for 64 robots of the ``random`` family at 1x (all Xavier, as in
``benchmarks/safety.py`` and ``benchmarks/scaling.py``, and the mixed fleet), driven by an
outside loop through a whole run: its wall-clock time per call, median and p95, against half
the sampling time.

Run: ``python benchmarks/faults.py [--scenes 12] [--workers 2]`` (``--quick``: two small
scenes, 16 robots for the step timing, no file; ``--step-only``: the step timing alone, to
``results/bench/faults-step.md``, on an otherwise idle machine).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from _report import Report  # noqa: E402

from qpcoord import Coordinator, load_scenario, solve  # noqa: E402
from qpcoord.run.plants import SimulatedPlant  # noqa: E402
from qpcoord.scenario.generate import scenario as generated  # noqa: E402
from qpcoord.scenario.schema import PlantSpec, Scenario, Uncertainty  # noqa: E402
from qpcoord.scenario.stress import stress_set  # noqa: E402

SCENES = Path(__file__).resolve().parent / "scenes"
NAVGROUND = ("ng-antipodal-n8", "ng-cross-n8", "ng-corridor-n8",
             "ng-antipodal-n16", "ng-cross-n16", "ng-corridor-n16")  # fmt: skip
POSITION_M = 0.01
HEADING_RAD = 0.02
VELOCITY_FRAC = 0.10
LATENCY_STEPS = 1
DROP_RATE_2X = 0.05
LEVELS = ("0", "1x", "2x")

Job = tuple[str, str, str]  # scene source, update, level


def declared(scenario: Scenario) -> Scenario:
    """``scenario`` declaring the benchmark's bounds."""
    bounds = Uncertainty(position_m=POSITION_M, heading_rad=HEADING_RAD,
                         velocity_frac=VELOCITY_FRAC,
                         latency_s=LATENCY_STEPS * scenario.time.dt)  # fmt: skip
    method = scenario.method.model_copy(update={"uncertainty": bounds})
    return scenario.model_copy(update={"method": method})


def plant(level: str, seed: int) -> PlantSpec | None:
    """The plant of a level: exact, at the bounds, or at twice them with drops."""
    if level == "0":
        return None
    k = 1 if level == "1x" else 2
    return PlantSpec(
        position_noise_m=k * POSITION_M, heading_noise_rad=k * HEADING_RAD,
        velocity_error_frac=k * VELOCITY_FRAC, latency_steps=k * LATENCY_STEPS,
        drop_rate=DROP_RATE_2X if k == 2 else 0.0, seed=seed,
    )  # fmt: skip


def scene(source: str) -> tuple[Scenario, int]:
    """A scene by name (``family:robots:seed``, or a vs_peers scene file's stem) and its seed."""
    if ":" in source:
        family, robots, seed = source.split(":")
        return generated(family, int(robots), int(seed)), int(seed)
    return load_scenario(SCENES / f"{source}.yaml"), 0


def run(job: Job) -> tuple[Job, dict[str, float]]:
    source, update, level = job
    base, seed = scene(source)
    scenario = base if level == "0" else declared(base)
    result = solve(scenario, update, plant=plant(level, seed))
    m = result.metrics
    reached = sum(r.reached for r in result.robot_metrics)
    return job, {
        "contacts": m.collisions, "clearance": m.min_clearance_m, "reached": reached,
        "robots": len(result.robot_metrics), "makespan": m.makespan_s,
        "brakes": int(0 if result.safety_brakes is None else result.safety_brakes.sum()),
        "recoveries": int(
            0 if result.margin_recoveries is None else result.margin_recoveries.sum()
        ),
    }  # fmt: skip


def step_times(robots: int, model: str | None, steps: int) -> list[float]:
    """Wall-clock ms of ``Coordinator.step`` for ``robots`` random-family robots at 1x through a
    run (at most ``steps`` sampling times) of an outside loop; qpcoord's faulty plant stands for
    the robots."""
    scenario = declared(generated("random", robots, 0, model=model))
    coordinator = Coordinator(scenario, "qp")
    robots_ = SimulatedPlant(scenario, plant("1x", 0))
    dt, out = scenario.time.dt, []
    for k in range(steps):
        observations = robots_.observations(k * dt)
        start = time.perf_counter()
        setpoints = coordinator.step(k * dt, observations)
        out.append((time.perf_counter() - start) * 1e3)
        if coordinator.done:
            break
        robots_.execute(setpoints, dt)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two small scenes, no file")
    parser.add_argument("--scenes", type=int, default=12, help="scenes of the stress set")
    parser.add_argument("--workers", type=int, default=1, help="processes, one run each")
    parser.add_argument("--step-only", action="store_true", help="the step timing alone")
    args = parser.parse_args()
    if args.step_only:
        report = Report("faults", "Coordinator.step at 1x, alone", write=True, stem="faults-step")
        step_table(report, 64, 2000)
        report.close()
        return
    if args.quick:
        sources = ["circle:4:1", "ng-cross-n8"]
        timed_robots, timed_steps = 16, 10
    else:
        sources = [f"{f}:{n}:{s}" for f, n, s in stress_set(args.scenes)] + list(NAVGROUND)
        timed_robots, timed_steps = 64, 2000
    report = Report(
        "faults",
        f"faulty plants at 0, 1x and 2x the declared bounds (position {POSITION_M} m, heading "
        f"{HEADING_RAD} rad, velocity {VELOCITY_FRAC:.0%}, latency {LATENCY_STEPS} step)",
        write=not args.quick,
    )
    jobs = [(s, u, level) for s in sources for u in ("force", "qp") for level in LEVELS]
    with ProcessPoolExecutor(args.workers) as pool:
        results = dict(pool.map(run, jobs))
    report("| scene | update | level | contacts | min clearance m | reached | makespan s "
           "| / fault-free | shield brakes | recoveries |")  # fmt: skip
    report("|---|---|---|---|---|---|---|---|---|---|")
    ratios: dict[str, list[float]] = {level: [] for level in LEVELS}
    for source, update, level in jobs:
        r = results[(source, update, level)]
        free = results[(source, update, "0")]["makespan"]
        ratio = r["makespan"] / free if np.isfinite(free) else np.nan
        if np.isfinite(ratio):
            ratios[level].append(ratio)
        report(
            f"| {source} | {update} | {level} | {r['contacts']} | {r['clearance']:.4f} "
            f"| {r['reached']}/{r['robots']} | {r['makespan']:.1f} | {ratio:.2f} "
            f"| {r['brakes']} | {r['recoveries']} |"
        )
    report()
    report("| level | update | runs | runs with contact | runs all home | makespan / fault-free "
           "median | max |")  # fmt: skip
    report("|---|---|---|---|---|---|---|")
    for level in LEVELS:
        for update in ("force", "qp"):
            rows = [results[(s, update, level)] for s in sources]
            frees = [results[(s, update, "0")]["makespan"] for s in sources]
            rs = [r["makespan"] / f for r, f in zip(rows, frees, strict=True)
                  if np.isfinite(r["makespan"]) and np.isfinite(f)]  # fmt: skip
            touched = sum(r["contacts"] > 0 for r in rows)
            home = sum(r["reached"] == r["robots"] for r in rows)
            spread = f"{statistics.median(rs):.2f} | {max(rs):.2f}" if rs else " | "
            report(f"| {level} | {update} | {len(rows)} | {touched} | {home} | {spread} |")
    report()
    step_table(report, timed_robots, timed_steps)
    report.close()


def step_table(report: Report, robots: int, steps: int) -> None:
    """The table of ``Coordinator.step``'s time, all Xavier and a mixed fleet."""
    half = 0.5 * 1e3 * generated("random", robots, 0).time.dt
    report("| Coordinator.step, qp, 1x | robots | steps | median ms | p95 ms "
           "| half the sampling time ms |")  # fmt: skip
    report("|---|---|---|---|---|---|")
    for model in ("xavier", None):
        times = step_times(robots, model, steps)
        report(f"| random, {model or 'mixed'} | {robots} | {len(times)} "
               f"| {statistics.median(times):.2f} | {float(np.percentile(times, 95)):.2f} "
               f"| {half:.0f} |")  # fmt: skip


if __name__ == "__main__":
    main()
