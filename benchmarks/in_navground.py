"""qpcoord inside navground: behaviour type ``qpcoord`` beside navground's ORCA, HRVO, HL and
SocialForce, in navground's simulator, judged by navground's own records.

Every scene is a navground experiment (YAML, one run), the same world for every behaviour:

* ``antipodal``: navground's ``Antipodal`` scenario (agents on a circle swap places);
* ``cross``: four one-way streams crossing a square, every agent with its own goal;
* ``doorway``: agents from both sides of a wall through a 1.6 m doorway;
* ``discs``: agents crossing a field of round posts.

Agents: radius 0.25 m; ``Omni`` kinematics at 0.6 m/s, or ``2WDiff`` (0.8 m/s wheel speed, 0.4 m
axis, backwards allowed at the same speed); a waypoint task with tolerance 0.15 m; ``Bounded``
state estimation (range 6 m). navground's behaviours get ``optimal_speed`` at the top speed and a
6 m horizon. Twice each: as navground's agents are (commands executed at once), and with
``LimitAcceleration`` (1.5 m/s^2, 6 rad/s^2) on every behaviour, qpcoord declaring the same
bounds. (navground's ``Odometry`` estimates an agent's own pose in a frame that starts at the
origin, not the world's, so no behaviour can use it with world-frame targets: the pose-noise
variant is left out.)

Counted from navground's records: collision events (``record_collisions``), agents whose task is
done, and the time at which the last one was done (the run stops when every agent is idle).
The summary compares qpcoord with the peers that finish every task without a collision.

Run: ``python benchmarks/in_navground.py [--seeds 2] [--workers 2]`` (``--quick``: one 6-agent
antipodal scene, noise-free, no file).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402
from _report import Report  # noqa: E402

BEHAVIORS = ("qpcoord", "ORCA", "HRVO", "HL", "SocialForce")
RADIUS_M = 0.25
TOLERANCE_M = 0.15
RANGE_M = 6.0
DT_S = 0.1
OMNI = {"type": "Omni", "max_speed": 0.6}
WHEELS = {"type": "2WDiff", "max_speed": 0.8, "wheel_axis": 0.4, "max_backward_speed": 0.8}
ACCELERATION = {"max_acceleration": 1.5, "max_angular_acceleration": 6.0}
LIMIT_S = 90.0

Agent = tuple[tuple[float, float], float, tuple[float, float]]  # start, heading, goal


def antipodal(n: int, rng: np.random.Generator) -> tuple[list[Agent], dict[str, Any]]:
    radius = max(3.0, n * (2 * RADIUS_M + 0.5) / (2 * math.pi))
    phase = rng.uniform(0, 2 * math.pi)
    agents = []
    for k in range(n):
        a = phase + 2 * math.pi * k / n
        start = (radius * math.cos(a), radius * math.sin(a))
        agents.append((start, a + math.pi, (-start[0], -start[1])))
    return agents, {}


def cross(n: int, rng: np.random.Generator) -> tuple[list[Agent], dict[str, Any]]:
    """Four streams, ``n / 4`` agents each, from the sides of a 10 m square to the opposite one."""
    agents = []
    per = max(1, n // 4)
    for side in range(4):
        a = side * math.pi / 2
        d, t = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
        for k in range(per):
            lateral = (k - (per - 1) / 2) * 1.0 + rng.uniform(-0.1, 0.1)
            start = -5.0 * d + lateral * t
            goal = 5.0 * d + lateral * t
            agents.append(((float(start[0]), float(start[1])), a, (float(goal[0]), float(goal[1]))))
    return agents, {}


def doorway(n: int, rng: np.random.Generator) -> tuple[list[Agent], dict[str, Any]]:
    agents = []
    per = max(1, n // 2)
    for side in (-1, 1):
        for k in range(per):
            y = (k - (per - 1) / 2) * 1.2 + rng.uniform(-0.1, 0.1)
            start = (side * 4.0, y)
            goal = (-side * 4.0, -y)
            agents.append((start, 0.0 if side < 0 else math.pi, goal))
    walls = [{"line": [[0.0, -8.0], [0.0, -0.8]]}, {"line": [[0.0, 0.8], [0.0, 8.0]]}]
    return agents, {"walls": walls}


def discs(n: int, rng: np.random.Generator) -> tuple[list[Agent], dict[str, Any]]:
    agents, _ = antipodal(n, rng)
    posts = []
    for k in range(6):
        a = 2 * math.pi * k / 6 + rng.uniform(-0.2, 0.2)
        posts.append({"position": [1.4 * math.cos(a), 1.4 * math.sin(a)], "radius": 0.2})
    return agents, {"obstacles": posts}


SCENES = {"antipodal": antipodal, "cross": cross, "doorway": doorway, "discs": discs}


def experiment(scene: str, n: int, seed: int, drive: str, behavior: str, noisy: bool) -> str:
    """The navground experiment (YAML) of one scene, drive and behaviour."""
    agents, world = SCENES[scene](n, np.random.default_rng(seed))
    if behavior == "qpcoord":
        b: dict[str, Any] = {"type": "qpcoord"}
        if noisy:
            b |= ACCELERATION
    else:
        speed = OMNI["max_speed"] if drive == "Omni" else WHEELS["max_speed"]
        b = {"type": behavior, "optimal_speed": speed, "horizon": RANGE_M, "safety_margin": 0.0}
    if noisy:
        b["modulations"] = [{"type": "LimitAcceleration", **ACCELERATION}]
    estimations: list[dict[str, Any]] = [{"type": "Bounded", "range": RANGE_M}]
    groups = [{
        "type": "agent", "number": 1, "radius": RADIUS_M, "control_period": DT_S,
        "position": list(start), "orientation": heading,
        "kinematics": dict(OMNI if drive == "Omni" else WHEELS), "behavior": b,
        "task": {"type": "Waypoints", "loop": False, "tolerance": TOLERANCE_M,
                 "waypoints": [list(goal)]},
        "state_estimations": estimations,
    } for start, heading, goal in agents]  # fmt: skip
    return yaml.safe_dump({
        "steps": int(LIMIT_S / DT_S), "time_step": DT_S, "runs": 1, "run_index": seed,
        "record_collisions": True, "record_task_events": True,
        "terminate_when_all_idle_or_stuck": False,
        "scenario": {**world, "groups": groups},
    })  # fmt: skip


Job = tuple[str, int, int, str, str, bool]


def run(job: Job) -> tuple[Job, dict[str, Any]]:
    """One experiment in navground's simulator: its own collision and task records."""
    from navground import sim

    import qpcoord.adapters.navground  # noqa: F401  (registers the behaviour, as the plugin does)
    from qpcoord import QpcoordError

    exp = sim.load_experiment(experiment(*job))
    assert exp is not None, "navground did not load the experiment"
    done_at: list[float] = []

    def all_done(world: Any) -> bool:
        if all(a.task is not None and a.task.done() for a in world.agents):
            if not done_at:
                done_at.append(float(world.time))
            return True
        return False

    exp.scenario.add_init(lambda world, seed: world.set_termination_condition(all_done))
    start = time.perf_counter()
    try:
        exp.run()
    except QpcoordError as error:  # a world qpcoord refuses: reported, not fatal
        return job, {"error": str(error)}
    wall = time.perf_counter() - start
    record = exp.runs[exp.run_index if exp.run_index in exp.runs else next(iter(exp.runs))]
    world = record.world
    done = sum(bool(a.task is not None and a.task.done()) for a in world.agents)
    collisions = record.collisions
    events = 0 if collisions is None else len(collisions)
    pairs = set() if collisions is None else {tuple(sorted(c[1:])) for c in np.asarray(collisions)}
    steps = max(record.recorded_steps, 1)
    return job, {
        "collisions": events, "pairs": len(pairs), "done": done, "agents": len(world.agents),
        "time": done_at[0] if done_at and done == len(world.agents) else float("nan"),
        "ms": wall / steps * 1e3,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one small scene, no file")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--workers", type=int, default=1, help="processes, one run each")
    args = parser.parse_args()
    if args.quick:
        cases = [("antipodal", 6, 0, "Omni", False)]
    else:
        sizes = {"antipodal": (8, 16), "cross": (8, 16), "doorway": (8,), "discs": (12,)}
        cases = [(scene, n, seed, drive, noisy)
                 for scene, ns in sizes.items() for n in ns for seed in range(args.seeds)
                 for drive in ("Omni", "2WDiff") for noisy in (False, True)]  # fmt: skip
    jobs = [(s, n, seed, d, b, noisy) for s, n, seed, d, noisy in cases for b in BEHAVIORS]
    report = Report("in_navground", "qpcoord as a navground behaviour beside navground's, by "
                    "navground's records", write=not args.quick)  # fmt: skip
    with ProcessPoolExecutor(args.workers) as pool:
        results = dict(pool.map(run, jobs))
    report("| scene | agents | seed | drive | acceleration bound | behaviour | collision events "
           "| pairs | tasks done | time s | ms per step |")  # fmt: skip
    report("|---|---|---|---|---|---|---|---|---|---|---|")
    summary: dict[bool, list[tuple[bool, bool, float]]] = {False: [], True: []}
    for s, n, seed, d, noisy in cases:
        best = math.inf
        for b in BEHAVIORS:
            r = results[(s, n, seed, d, b, noisy)]
            if "error" in r:
                report(f"| {s} | {n} | {seed} | {d} | {'limited' if noisy else 'none'} | {b} "
                       f"| error: {r['error']} | | | | |")  # fmt: skip
                continue
            report(f"| {s} | {n} | {seed} | {d} | {'limited' if noisy else 'none'} | {b} "
                   f"| {r['collisions']} | {r['pairs']} | {r['done']}/{r['agents']} "
                   f"| {r['time']:.1f} | {r['ms']:.2f} |")  # fmt: skip
            if b != "qpcoord" and r["collisions"] == 0 and r["done"] == r["agents"]:
                best = min(best, r["time"])
        q = results[(s, n, seed, d, "qpcoord", noisy)]
        clean = "error" not in q and q["collisions"] == 0 and q["done"] == q["agents"]
        ratio = q["time"] / best if clean else math.nan
        summary[noisy].append((clean, math.isfinite(best), ratio))
    report()
    report("| acceleration bound | worlds | qpcoord: no collision, all done | a peer: the same "
           "| qpcoord within 1.2x of the best such peer | median ratio | worst |")  # fmt: skip
    report("|---|---|---|---|---|---|---|")
    for noisy, rows in summary.items():
        if not rows:
            continue
        ratios = [r for clean, peer, r in rows if clean and peer and math.isfinite(r)]
        peers = sum(peer for _, peer, _ in rows)
        within = sum(ratio <= 1.2 for ratio in ratios)
        spread = f"{np.median(ratios):.2f} | {max(ratios):.2f}" if ratios else " | "
        report(f"| {'limited' if noisy else 'none'} | {len(rows)} | {sum(c for c, _, _ in rows)} "
               f"| {peers} | {within} of {peers} | {spread} |")  # fmt: skip
    report.close()


if __name__ == "__main__":
    main()
