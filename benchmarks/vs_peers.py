"""qpcoord against its peers on the same scenes: navground's ORCA, HRVO, HL and SocialForce, and
RVO2's ORCA (through pyrvo).

Scenes (written to ``benchmarks/scenes/`` as qpcoord scenario files, the peers read the same):

* navground's own ``Antipodal``, ``Cross`` and ``Corridor`` scenarios, made by navground
  (``navground.sim``, seed 0) with Xavier-sized agents (0.305 m, 0.6 m/s) and written out: the
  antipodal swap as it is (circle radius grown with N so that starts keep 0.8 m apart); the cross
  made one-way (each agent's first target is its goal; agents sharing a target get goals spread
  across its approach, 1 m apart); the corridor made finite (each agent's goal half the corridor's
  length ahead of its start, the corridor long enough for it; its walls the world's bounds).
  Their robots have no priorities, as navground's agents have none: qpcoord's default, one level
  in which every robot avoids every other.
* the ``circle``, ``crossing``, ``corridor`` and ``random`` families (seed 0), all Xavier
  (holonomic) and mixed catalog robots (differential and skid-steer bases, manipulators as bases).

Methods: qpcoord with the ``qp`` and ``force`` updates and every other setting at its default;
navground's behaviours with ``Omni`` kinematics for holonomic robots and ``2WDiff`` (the model's
track as wheel axis) for the others, each robot's radius, top speed and goal tolerance, no
safety margin, a 5 m sensing range; RVO2's ORCA on holonomic scenes. Peers have no acceleration
bound (qpcoord's robots keep theirs). Every method runs the scene's time step and time limit, and
every metric comes from ``qpcoord.results.metrics.evaluate`` (clearance in continuous time, walls
and obstacles included); compute per step is the peer's step and qpcoord's whole cycle.

The summary compares qpcoord (qp) with the best peer: the peers that reach every goal without a
contact, and qpcoord's makespan against the fastest of them.

Sizes: navground's scenes with 8, 16 and 32 agents, the families with 4, 8 and 16 robots.

Run: ``pip install -e '.[bench]' -c constraints.txt && python benchmarks/vs_peers.py
[--sizes 4,8,16,32] [--workers 2]`` (``--quick``: one 4-robot antipodal scene, no file).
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
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402
from _report import ROOT, Report  # noqa: E402

from qpcoord import parse_scenario, solve  # noqa: E402
from qpcoord.errors import ScenarioError  # noqa: E402
from qpcoord.results.metrics import Geometry, RunMetrics, evaluate  # noqa: E402
from qpcoord.robots.catalog import robot_model  # noqa: E402
from qpcoord.robots.model import Drive  # noqa: E402
from qpcoord.scenario import Scenario  # noqa: E402
from qpcoord.scenario.generate import FAMILIES  # noqa: E402
from qpcoord.scenario.generate import scenario as generated  # noqa: E402
from qpcoord.world.static import StaticWorld  # noqa: E402

SCENES = ROOT / "benchmarks" / "scenes"
NAVGROUND_BEHAVIORS = ("ORCA", "HRVO", "HL", "SocialForce")
#: The agents of navground's scenes: Xavier's footprint and speed.
AGENT_MODEL = "xavier"
#: Sensing range of the peers (m) and RVO2's parameters for robots of this size and speed.
RANGE_M = 5.0
MAX_NEIGHBORS, TIME_HORIZON_S, TIME_HORIZON_OBST_S = 10, 2.0, 2.0
#: Free space between footprints at the starts of navground's scenes (m).
GAP_M = 0.8

Row = dict[str, Any]


# --- scenes ---------------------------------------------------------------------------------


def _navground_world(kind: str, agents: int, properties: dict[str, float], seed: int) -> Any:
    from navground import sim

    model = robot_model(AGENT_MODEL)
    spec = {
        "type": kind,
        **properties,
        "groups": [
            {
                "type": "agent",
                "number": agents,
                "radius": model.radius_m,
                "kinematics": {"type": "Omni", "max_speed": model.v_max_mps},
                "behavior": {"type": "ORCA"},
                "state_estimation": {"type": "Bounded", "range": RANGE_M},
            }
        ],
    }
    scenario: Any = sim.load_scenario(yaml.safe_dump(spec))
    return scenario.make_world(seed=seed)


def _robot(k: int, start: Any, heading: float, goal: Any) -> dict[str, Any]:
    return {
        "name": f"a{k:02d}",
        "model": AGENT_MODEL,
        "start": [round(float(start[0]), 4), round(float(start[1]), 4), round(float(heading), 4)],
        "goal": [round(float(goal[0]), 4), round(float(goal[1]), 4), round(float(heading), 4)],
    }


def _scene(name: str, bounds: list[float], robots: list[dict[str, Any]], limit_s: float) -> dict:
    return {
        "name": name,
        "description": "written by benchmarks/vs_peers.py from navground's scenario of that name",
        "time": {"dt": 0.1, "limit": limit_s},
        "world": {"bounds": [round(b, 4) for b in bounds]},
        "robots": robots,
    }


def antipodal(agents: int, seed: int) -> dict:
    pitch = 2 * robot_model(AGENT_MODEL).radius_m + GAP_M
    radius = max(4.0, agents * pitch / (2 * math.pi))
    world = _navground_world("Antipodal", agents, {"radius": radius, "tolerance": 0.05}, seed)
    robots = [
        _robot(k, a.position, a.orientation, a.task.waypoints[0])
        for k, a in enumerate(world.agents)
    ]
    edge = radius + 2.0
    return _scene(f"ng-antipodal-n{agents}", [-edge, -edge, edge, edge], robots, 60.0 + radius * 4)


def cross(agents: int, seed: int) -> dict:
    side = 4.0 * max(1.0, math.sqrt(agents / 8.0))
    world = _navground_world("Cross", agents, {"side": side, "agent_margin": GAP_M}, seed)
    by_target: dict[tuple[float, float], list[int]] = {}
    for k, a in enumerate(world.agents):
        t = a.task.waypoints[0]
        by_target.setdefault((round(float(t[0]), 3), round(float(t[1]), 3)), []).append(k)
    goals: dict[int, np.ndarray] = {}
    for (tx, ty), members in by_target.items():
        across = np.array([0.0, 1.0]) if abs(tx) > abs(ty) else np.array([1.0, 0.0])
        for n, k in enumerate(members):
            goals[k] = np.array([tx, ty]) + (n - (len(members) - 1) / 2) * 1.0 * across
    robots = [_robot(k, a.position, a.orientation, goals[k]) for k, a in enumerate(world.agents)]
    edge = side / 2 + agents / 4 + 1.0
    return _scene(f"ng-cross-n{agents}", [-edge, -edge, edge, edge], robots, 90.0)


def corridor(agents: int, seed: int) -> dict:
    width = 2.0 if agents <= 8 else 3.0
    length = max(10.0, 1.25 * agents)
    world = _navground_world("Corridor", agents, {"length": length, "width": width}, seed)
    robots = []
    for k, a in enumerate(world.agents):
        direction = np.asarray(a.task.direction, dtype=float)
        goal = np.asarray(a.position, dtype=float) + length / 2 * direction
        robots.append(_robot(k, a.position, a.orientation, goal))
    bounds = [-length / 2, 0.0, 1.5 * length, width]
    return _scene(f"ng-corridor-n{agents}", bounds, robots, 90.0)


def navground_scene(
    make: Callable[[int, int], dict], agents: int, *, write: bool = True
) -> Scenario:
    """navground's scene (written out unless ``write`` is false): the first seed whose
    conversion is a valid scenario."""
    error: ScenarioError | None = None
    for seed in range(20):
        data = make(agents, seed)
        try:
            scenario = parse_scenario(data, source=data["name"])
        except ScenarioError as err:
            error = err
            continue
        if write:
            SCENES.mkdir(parents=True, exist_ok=True)
            (SCENES / f"{data['name']}.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
        return scenario
    raise RuntimeError(f"no valid conversion of {make.__name__} with {agents} agents: {error}")


def scenes(sizes: list[int], quick: bool) -> list[Scenario]:
    if quick:
        return [navground_scene(antipodal, 4, write=False)]
    out = []
    for n in [s for s in sizes if s >= 8]:
        out += [navground_scene(make, n) for make in (antipodal, cross, corridor)]
    for n in [s for s in sizes if s <= 16]:
        for family in FAMILIES:
            for label, model in (("xavier", AGENT_MODEL), ("mixed", None)):
                g = generated(family, n, 0, model=model)
                out.append(g.model_copy(update={"name": f"{g.name}-{label}"}))
    return out


# --- methods --------------------------------------------------------------------------------


def holonomic(s: Scenario) -> bool:
    return all(r.robot_model().drive is Drive.HOLONOMIC for r in s.robots)


def metrics(s: Scenario, positions: np.ndarray) -> tuple[RunMetrics, int]:
    """The same metrics code for every method, from positions (T, R, 2) at the scene's dt."""
    world = StaticWorld.from_spec(s.world)
    radii = np.array([r.robot_model().radius_m for r in s.robots])
    geometry = Geometry.of(world, radii)
    run, robots = evaluate(
        names=[r.name for r in s.robots],
        times=np.arange(positions.shape[0], dtype=float) * s.time.dt,
        positions=positions,
        starts=np.array([r.start.base[:2] for r in s.robots], float),
        goals=np.array([r.goal.base[:2] for r in s.robots], float),
        geometry=geometry,
        goal_tolerance_m=s.method.goal_tolerance,
        tracking_err_max_m=np.zeros(len(s.robots)),
        ee_line_dev_max_m=np.full(len(s.robots), np.nan),
    )
    return run, sum(r.reached for r in robots)


def navground_run(s: Scenario, behavior: str) -> tuple[RunMetrics, float, int]:
    from navground import core, sim

    world = sim.World()
    goals = np.array([r.goal.base[:2] for r in s.robots], float)
    for r in s.robots:
        model = r.robot_model()
        agent = sim.Agent(radius=model.radius_m)
        if model.drive is Drive.HOLONOMIC:
            kinematics: Any = core.Kinematics.make_type("Omni")
        else:
            kinematics = core.Kinematics.make_type("2WDiff")
            kinematics.wheel_axis = model.track_m
        kinematics.max_speed = model.v_max_mps
        agent.kinematics = kinematics
        b: Any = core.Behavior.make_type(behavior)
        b.optimal_speed, b.horizon, b.safety_margin = model.v_max_mps, RANGE_M, 0.0
        agent.behavior = b
        task: Any = sim.Task.make_type("Waypoints")
        task.waypoints = [np.asarray(r.goal.base[:2], float)]
        task.tolerance, task.loop = s.method.goal_tolerance, False
        agent.task = task
        estimation: Any = sim.StateEstimation.make_type("Bounded")
        estimation.range = RANGE_M
        agent.state_estimation = estimation
        agent.pose = core.Pose2(np.asarray(r.start.base[:2], float), float(r.start.base[2]))
        agent.control_period = s.time.dt
        world.add_agent(agent)
    static = StaticWorld.from_spec(s.world)
    for c, radius in zip(static.circle_centres, static.circle_radii_m, strict=True):
        world.add_obstacle(sim.Obstacle(core.Disc(np.asarray(c, float), float(radius))))
    x0, y0, x1, y1 = (float(v) for v in static.bounds)
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    for polygon in (*static.polygons, corners):
        for a, b_ in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
            world.add_wall(sim.Wall(np.asarray(a, float), np.asarray(b_, float)))
    positions, step_ms = [np.array([a.position for a in world.agents], float)], []
    for _ in range(int(np.ceil(s.time.limit / s.time.dt - 1e-9))):
        t0 = time.perf_counter()
        world.update(s.time.dt)
        step_ms.append((time.perf_counter() - t0) * 1e3)
        positions.append(np.array([a.position for a in world.agents], float))
        if np.all(np.linalg.norm(positions[-1] - goals, axis=1) <= s.method.goal_tolerance):
            break
    run, reached = metrics(s, np.stack(positions))
    return run, float(np.median(step_ms)), reached


def rvo2_run(s: Scenario) -> tuple[RunMetrics, float, int]:
    import pyrvo

    model = s.robots[0].robot_model()
    dt, tol = s.time.dt, s.method.goal_tolerance
    sim = pyrvo.RVOSimulator(
        dt, RANGE_M, MAX_NEIGHBORS, TIME_HORIZON_S, TIME_HORIZON_OBST_S, model.radius_m,
        model.v_max_mps,
    )  # fmt: skip
    static = StaticWorld.from_spec(s.world)
    x0, y0, x1, y1 = (float(v) for v in static.bounds)
    # The walls as an obstacle enclosing the world (RVO2: clockwise vertices for the inside).
    sim.add_obstacle([(x0, y0), (x0, y1), (x1, y1), (x1, y0)])
    for polygon in static.polygons:
        sim.add_obstacle([(float(p[0]), float(p[1])) for p in polygon])
    sim.process_obstacles()
    goals = np.array([r.goal.base[:2] for r in s.robots], float)
    starts = np.array([r.start.base[:2] for r in s.robots], float)
    for p in starts:
        sim.add_agent((float(p[0]), float(p[1])))
    positions, step_ms = [starts.copy()], []
    for _ in range(int(np.ceil(s.time.limit / dt - 1e-9))):
        to_goal = goals - positions[-1]
        dist = np.linalg.norm(to_goal, axis=1)
        speed = np.minimum(model.v_max_mps, dist / dt)
        pref = to_goal / np.maximum(dist, 1e-9)[:, None] * speed[:, None]
        t0 = time.perf_counter()
        for i, v in enumerate(pref):
            sim.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))
        sim.do_step()
        step_ms.append((time.perf_counter() - t0) * 1e3)
        positions.append(
            np.array(
                [
                    [sim.get_agent_position(i).x, sim.get_agent_position(i).y]
                    for i in range(len(starts))
                ]
            )
        )
        if np.all(np.linalg.norm(positions[-1] - goals, axis=1) <= tol):
            break
    run, reached = metrics(s, np.stack(positions))
    return run, float(np.median(step_ms)), reached


def qpcoord_run(job: tuple[Scenario, str]) -> tuple[RunMetrics, float, int]:
    s, update = job
    r = solve(s, update)
    reached = sum(m.reached for m in r.robot_metrics)
    return r.metrics, float(np.median(r.cycle_ms)), reached


# --- report ---------------------------------------------------------------------------------


def row(s: Scenario, method: str, m: RunMetrics, ms: float, reached: int) -> Row:
    return {
        "scene": s.name, "method": method, "success": m.success,
        "reached": f"{reached}/{len(s.robots)}",
        "contacts": m.collisions, "clearance": m.min_clearance_m, "makespan": m.makespan_s,
        "path_ratio": m.path_ratio_mean, "ms": ms,
    }  # fmt: skip


def line(r: Row) -> str:
    cells = [r["scene"], r["method"], "yes" if r["success"] else "no", r["reached"],
             str(r["contacts"]), f"{r['clearance']:.3g}", f"{r['makespan']:.1f}",
             f"{r['path_ratio']:.3f}", f"{r['ms']:.3f}"]  # fmt: skip
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one 4-robot antipodal, no file")
    parser.add_argument(
        "--sizes", default="4,8,16,32", help="robots per scene: navground's from 8, families to 16"
    )
    parser.add_argument("--workers", type=int, default=1, help="processes for qpcoord's runs")
    args = parser.parse_args()
    try:
        import navground  # noqa: F401
        import pyrvo  # noqa: F401
    except ImportError:
        sys.exit("vs_peers.py needs navground and pyrvo: pip install -e '.[bench]'")
    report = Report("vs_peers", "qpcoord against navground and RVO2", write=not args.quick)
    all_scenes = scenes([int(n) for n in args.sizes.split(",")], args.quick)
    updates = ("qp",) if args.quick else ("qp", "force")
    with ProcessPoolExecutor(args.workers) as pool:
        ours = list(pool.map(qpcoord_run, [(s, u) for s in all_scenes for u in updates]))
    head = ["scene", "method", "success", "reached", "contacts", "min clearance m", "makespan s",
            "path ratio", "compute ms/step"]  # fmt: skip
    report("| " + " | ".join(head) + " |")
    report("|" + "---|" * len(head))
    summary = []
    for k, s in enumerate(all_scenes):
        rows = [row(s, f"qpcoord {u}", *ours[k * len(updates) + j]) for j, u in enumerate(updates)]
        behaviors = NAVGROUND_BEHAVIORS[:1] if args.quick else NAVGROUND_BEHAVIORS
        for b in behaviors:
            rows.append(row(s, f"navground {b}", *navground_run(s, b)))
        if holonomic(s):
            rows.append(row(s, "RVO2 ORCA", *rvo2_run(s)))
        for r in rows:
            report(line(r))
        summary.append((s, rows))
    report()
    report("| scene | qpcoord qp | peers reaching all goals without contact | best peer makespan s "
           "| qp makespan / best |")  # fmt: skip
    report("|---|---|---|---|---|")
    for s, rows in summary:
        qp = rows[0]
        clean = [r for r in rows[len(updates) :] if r["success"]]
        best = min(clean, key=lambda r: r["makespan"]) if clean else None
        ours_cell = "all goals, no contact" if qp["success"] else f"{qp['reached']} reached"
        ratio = f"{qp['makespan'] / best['makespan']:.2f}" if best and qp["success"] else ""
        peers = ", ".join(r["method"] for r in clean) or "none"
        fastest = "" if best is None else f"{best['makespan']:.1f}"
        report(f"| {s.name} | {ours_cell} | {peers} | {fastest} | {ratio} |")
    report()
    ours_rows = [r for _, rows in summary for r in rows[: len(updates)]]
    peer_rows = [r for _, rows in summary for r in rows[len(updates) :]]
    qp_clean = [s for s, rows in summary if rows[0]["success"]]
    peer_clean = [s for s, rows in summary if any(r["success"] for r in rows[len(updates) :])]
    missed = [s for s in peer_clean if s not in qp_clean]
    within = 0
    for _, rows in summary:
        clean = [r for r in rows[len(updates) :] if r["success"]]
        if rows[0]["success"] and clean:
            within += rows[0]["makespan"] <= 1.2 * min(r["makespan"] for r in clean)
    touching = sum(r["contacts"] > 0 for r in ours_rows)
    report(f"Scenes: {len(summary)}. qpcoord runs with a contact: {touching} of {len(ours_rows)}; "
           f"peer runs with a contact: {sum(r['contacts'] > 0 for r in peer_rows)} of "
           f"{len(peer_rows)}.")  # fmt: skip
    report(f"qpcoord qp reaches every goal without contact in {len(qp_clean)} scenes; some peer "
           f"does in {len(peer_clean)}; a peer does and qp does not in {len(missed)} "
           f"({', '.join(s.name for s in missed) or 'none'}); qp within 1.2x of the best such "
           f"peer's makespan in {within}.")  # fmt: skip
    report.close()


if __name__ == "__main__":
    main()
