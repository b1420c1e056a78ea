"""Warehouses: generated racks and narrow aisles, qpcoord's two updates beside navground's
behaviours on the same worlds.

Members of the ``warehouse`` family (``qpcoord generate warehouse``): 12 to 20 racks, 12 to 24
mixed robots (Xaviers, Scouts, PeopleBots), aisles 1.4 to 2.0 m wide, every robot crossing from
its staging area to an aisle or a staging slot on the far side. One priority level, as in
navground (every robot avoids every other), so that nobody has the right of way by its index.

For every member and method: robots home, contacts and the smallest clearance (continuous time,
racks and walls included, by ``qpcoord.results.metrics``), the makespan against the lower bound
(each robot alone on its shortest path among the racks at top speed,
``qpcoord.planning.bounds``), and the compute per sampling time (qpcoord's whole cycle, median
and 95th percentile; a navground behaviour's step). navground's behaviours run as in
``vs_peers.py`` (each robot's radius, speed and tolerance, the racks as walls).

Run: ``pip install -e '.[bench]' -c constraints.txt && python benchmarks/warehouse.py
[--workers 2]`` (``--quick``: one small warehouse, qp and ORCA, no file).
"""

from __future__ import annotations

import os

# One BLAS and OpenMP thread, as in the other benchmarks that solve (see vs_peers.py).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402
from _report import Report  # noqa: E402

from qpcoord import solve  # noqa: E402
from qpcoord.planning.bounds import makespan_lower_bound_s  # noqa: E402
from qpcoord.scenario import Scenario  # noqa: E402
from qpcoord.scenario.generate import scenario as generated  # noqa: E402

#: (racks, aisle m, robots, seed) of every member.
MEMBERS = (
    ("3x4", 1.6, 18, 0),
    ("3x4", 1.4, 12, 1),
    ("4x4", 1.8, 20, 2),
    ("4x5", 2.0, 24, 3),
    ("3x5", 1.5, 16, 4),
    ("4x3", 1.6, 18, 5),
)
QUICK = (("2x2", 1.6, 4, 0),)
UPDATES = ("qp", "force")
#: The ratio of makespan to lower bound issue #44 asks for, and the cycle it allows.
RATIO_GOAL = 1.5
CYCLE_SHARE = 0.5

Outcome = tuple[int, int, float, float, float, float]


def member(racks: str, aisle: float, robots: int, seed: int) -> Scenario:
    return generated("warehouse", robots, seed, racks=racks, aisle=aisle, same_priority=True)


def qpcoord_run(job: tuple[Scenario, str]) -> Outcome:
    s, update = job
    r = solve(s, update)
    home = sum(m.reached for m in r.robot_metrics)
    cycle = np.asarray(r.cycle_ms, float)
    return (home, r.metrics.collisions, r.metrics.min_clearance_m, r.metrics.makespan_s,
            float(np.median(cycle)), float(np.percentile(cycle, 95)))  # fmt: skip


def navground_outcome(s: Scenario, behavior: str) -> Outcome:
    from vs_peers import navground_run

    m, ms, home = navground_run(s, behavior)
    return home, m.collisions, m.min_clearance_m, m.makespan_s, ms, float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one small warehouse, no file")
    parser.add_argument("--workers", type=int, default=1, help="processes for qpcoord's runs")
    args = parser.parse_args()
    members = QUICK if args.quick else MEMBERS
    updates = UPDATES[:1] if args.quick else UPDATES
    from vs_peers import NAVGROUND_BEHAVIORS

    behaviors = NAVGROUND_BEHAVIORS[:1] if args.quick else NAVGROUND_BEHAVIORS
    report = Report("warehouse", "Warehouses: qpcoord and navground", write=not args.quick)
    scenes = [member(*m) for m in members]
    with ProcessPoolExecutor(args.workers) as pool:
        ours = list(pool.map(qpcoord_run, [(s, u) for s in scenes for u in updates]))
    report("| warehouse | method | home | contacts | min clearance m | makespan s | bound s "
           "| ratio | cycle ms median | cycle ms p95 |")  # fmt: skip
    report("|" + "---|" * 10)
    verdicts: dict[str, list[tuple[bool, float, float]]] = {u: [] for u in updates}
    for k, s in enumerate(scenes):
        bound = makespan_lower_bound_s(s)
        rows = [(f"qpcoord {u}", ours[k * len(updates) + j]) for j, u in enumerate(updates)]
        rows += [(f"navground {b}", navground_outcome(s, b)) for b in behaviors]
        for method, (home, contacts, clearance, makespan, median, p95) in rows:
            everyone = home == len(s.robots) and contacts == 0
            ratio = makespan / bound if everyone else float("nan")
            report(f"| {s.name} | {method} | {home}/{len(s.robots)} | {contacts} | "
                   f"{clearance:.3f} | {makespan:.1f} | {bound:.1f} | {ratio:.2f} | "
                   f"{median:.3g} | {p95:.3g} |")  # fmt: skip
            if method.startswith("qpcoord"):
                verdicts[method.split()[1]].append((everyone, ratio, median))
    report()
    dt_ms = 1e3 * scenes[0].time.dt
    for u, runs in verdicts.items():
        clean = sum(ok for ok, _, _ in runs)
        ratios = [r for ok, r, _ in runs if ok]
        within = sum(r <= RATIO_GOAL for r in ratios)
        medians = [m for _, _, m in runs]
        fast = sum(m <= CYCLE_SHARE * dt_ms for m in medians)
        worst = f"{max(ratios):.2f}" if ratios else "none"
        report(f"qpcoord {u}: every robot home without contact in {clean} of {len(runs)}; "
               f"makespan within {RATIO_GOAL}x of the bound in {within} (worst {worst}); "
               f"cycle median within {CYCLE_SHARE:g} of the sampling time in {fast} "
               f"(largest {max(medians):.1f} ms).")  # fmt: skip
    report.close()


if __name__ == "__main__":
    main()
