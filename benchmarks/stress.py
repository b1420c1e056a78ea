"""Stress benchmark: the safety layer on the generated stress set, both updates side by side.

The scenes of :mod:`qpcoord.scenario.stress` (present-pose repulsion, one chord update per
sampling time, mixed catalog robots): for every scene and update, the contacts and the smallest
clearance by the metrics code (continuous time), the robot-steps the safety QP found infeasible,
and how many robots arrived. Then per update: runs without contact, the smallest clearance, the
scenes with a contact.

Run: ``python benchmarks/stress.py [--count 200] [--workers 2]`` (``--quick``: one small
scene, no file).
"""

from __future__ import annotations

import os

# One BLAS and OpenMP thread, as in the other benchmarks that solve: the tables do not depend on
# the machine's core count (see base_planner.py).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

from _report import Report  # noqa: E402

from qpcoord import solve  # noqa: E402
from qpcoord.scenario.stress import Scene, aggressive, stress_set  # noqa: E402

UPDATES = ("force", "qp")

Outcome = tuple[int, str, int, float, int, int, int]


def run(job: tuple[int, Scene, str]) -> Outcome:
    index, (family, robots, seed), update = job
    result = solve(aggressive(family, robots, seed), update)
    m = result.metrics
    infeasible = 0 if result.safety_infeasible is None else int(result.safety_infeasible.sum())
    reached = sum(r.reached for r in result.robot_metrics)
    return index, update, m.collisions, m.min_clearance_m, infeasible, reached, robots


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one small scene, no file")
    parser.add_argument("--count", type=int, default=200, help="scenes of the stress set")
    parser.add_argument("--workers", type=int, default=1, help="processes")
    args = parser.parse_args()
    scenes = [("random", 4, 0)] if args.quick else stress_set(args.count)
    report = Report("stress", "Safety layer on the stress set", write=not args.quick)
    report(f"{len(scenes)} scenes, updates {', '.join(UPDATES)}, {args.workers} worker(s)")
    report()
    report(
        "| seed | family | robots | update | contacts | min clearance (m) | infeasible | reached |"
    )
    report("|---|---|---|---|---|---|---|---|")
    jobs = [(k, scene, u) for k, scene in enumerate(scenes) for u in UPDATES]
    with ProcessPoolExecutor(args.workers) as pool:
        outcomes = list(pool.map(run, jobs))
    for index, update, contacts, clearance, infeasible, reached, robots in outcomes:
        family, _, seed = scenes[index]
        report(f"| {seed} | {family} | {robots} | {update} | {contacts} | {clearance:.3g} | "
               f"{infeasible} | {reached}/{robots} |")  # fmt: skip
    report()
    report("| update | runs | without contact | smallest clearance (m) | seeds with contact |")
    report("|---|---|---|---|---|")
    for update in UPDATES:
        mine = [o for o in outcomes if o[1] == update]
        touched = [str(scenes[o[0]][2]) for o in mine if o[2] > 0]
        clean = len(mine) - len(touched)
        smallest = min(o[3] for o in mine)
        report(f"| {update} | {len(mine)} | {clean} | {smallest:.3g} | "
               f"{', '.join(touched) or 'none'} |")  # fmt: skip
    report.close()


if __name__ == "__main__":
    main()
