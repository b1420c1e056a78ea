"""ORCA (RVO2, through pyrvo) and qpcoord (force and QP) on the same holonomic scenarios.

Scenarios: the ``circle``, ``crossing`` and ``random`` families with N in {4, 8, 16} Xavier
robots (radius 0.305 m, 0.6 m/s), seed 0, the same time step (0.1 s) and time limit. ORCA steers
every robot toward its goal at top speed (slowing for the last step) and avoids reciprocally,
without priorities and without qpcoord's 1.5 m/s^2 acceleration bound; qpcoord uses the
generated priorities (1..N by index), with repulsion from present poses (the paper's) and from
the other chords' way poses (``predicted``, ours). Generated robots keep d_r = 0.8 m between
footprints at start and goal. Every metric comes from ``qpcoord.results.metrics.evaluate``, the
same planner-independent code for all three (clearance in continuous time, walls included).
Compute per step is ORCA's ``do_step`` and qpcoord's cycle (chord updates, level planner and
safety layer of one sampling time).

Run: ``pip install -e '.[bench]' && python benchmarks/vs_orca.py``; the table is printed and
written to ``results/bench/vs_orca.md``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from qpcoord import solve
from qpcoord.results.metrics import Geometry, RunMetrics, evaluate
from qpcoord.robots.catalog import CATALOG
from qpcoord.scenario import Scenario
from qpcoord.scenario.generate import scenario as generated

ROOT = Path(__file__).resolve().parents[1]
FAMILIES = ("circle", "crossing", "random")
SIZES = (4, 8, 16)
#: ORCA parameters (RVO2's usual values for robots of this size and speed).
NEIGHBOR_DIST_M, MAX_NEIGHBORS, TIME_HORIZON_S, TIME_HORIZON_OBST_S = 5.0, 10, 2.0, 2.0


def orca(s: Scenario) -> tuple[RunMetrics, float]:
    import pyrvo

    model = CATALOG[s.robots[0].model]
    dt, tol = s.time.dt, s.method.goal_tolerance
    sim = pyrvo.RVOSimulator(
        dt,
        NEIGHBOR_DIST_M,
        MAX_NEIGHBORS,
        TIME_HORIZON_S,
        TIME_HORIZON_OBST_S,
        model.radius_m,
        model.v_max_mps,
    )
    goals = np.array([r.goal.base[:2] for r in s.robots])
    starts = np.array([r.start.base[:2] for r in s.robots])
    for p in starts:
        sim.add_agent((float(p[0]), float(p[1])))
    positions, step_ms = [starts.copy()], []
    for _ in range(int(np.ceil(s.time.limit / dt))):
        here = positions[-1]
        to_goal = goals - here
        dist = np.linalg.norm(to_goal, axis=1)
        speed = np.minimum(model.v_max_mps, dist / dt)
        pref = np.where(
            dist[:, None] > 1e-9, to_goal / np.maximum(dist, 1e-9)[:, None] * speed[:, None], 0.0
        )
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
    P = np.stack(positions)
    R = P.shape[1]
    geometry = Geometry(
        radii_m=np.full(R, model.radius_m),
        circles=(),
        polygons=(),
        bounds=np.asarray(s.world.bounds),
    )
    run, _ = evaluate(
        names=[r.name for r in s.robots],
        times=np.arange(P.shape[0], dtype=float) * dt,
        positions=P,
        starts=starts,
        goals=goals,
        geometry=geometry,
        goal_tolerance_m=tol,
        tracking_err_max_m=np.zeros(R),
        ee_line_dev_max_m=np.full(R, np.nan),
    )
    return run, float(np.median(step_ms))


def row(name: str, method: str, m: RunMetrics, ms: float) -> str:
    ok = "yes" if m.success else "no"
    cells = [name, method, ok, str(m.collisions), f"{m.min_clearance_m:.2e}"]
    cells += [f"{m.path_ratio_mean:.3f}", f"{m.makespan_s:.1f}", f"{ms:.3f}"]
    return "| " + " | ".join(cells) + " |"


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one 4-robot crossing, no file")
    args = parser.parse_args()
    try:
        import pyrvo  # noqa: F401
    except ImportError:
        sys.exit("vs_orca.py needs pyrvo: pip install -e '.[bench]'")
    head = ["scenario", "method", "success", "collisions", "min clearance m", "path ratio mean"]
    head += ["makespan s", "compute ms/step"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    print("\n".join(lines), flush=True)
    for family in ("crossing",) if args.quick else FAMILIES:
        for n in (4,) if args.quick else SIZES:
            s = generated(family, n, 0, model="xavier")
            results = [("orca", *orca(s))]
            current, predicted = (
                s.model_copy(update={"method": s.method.model_copy(update={"repulsion": rep})})
                for rep in ("current", "predicted")
            )
            for label, variant, update in (
                ("force, current", current, "force"),
                ("qp, current", current, "qp"),
                ("force, predicted", predicted, "force"),
                ("qp, predicted", predicted, "qp"),
            ):
                r = solve(variant, update)
                results.append((label, r.metrics, float(np.median(r.cycle_ms))))
            for method, m, ms in results:
                lines.append(row(s.name, method, m, ms))
                print(lines[-1], flush=True)
    if args.quick:
        return
    out = ROOT / "results" / "bench" / "vs_orca.md"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        "# ORCA against qpcoord (python benchmarks/vs_orca.py)\n\n" + "\n".join(lines) + "\n"
    )


if __name__ == "__main__":
    main()
