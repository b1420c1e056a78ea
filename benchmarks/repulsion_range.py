"""Repulsion-range benchmark: how the range ``d_r`` of Eq. 3 trades arrivals against makespan.

The scenes are generated ones no other benchmark and no results file holds: every family (circle
swaps, crossings, corridors, random), all Xaviers or mixed catalog robots, 8 and 16 robots, seeds
1 and 2 (the scenes of ``tests/run/test_arrival.py``). Each update runs with its defaults but for
``d_r``. Printed per update and range: the scenes where every robot arrived, the robots that
arrived, the contacts (the metrics code, continuous time), and the geometric mean of the makespan
over the scenes every range of that update finishes, with its ratio to the paper's 0.8 m. The
default per update (``DEFAULT_D_R``) was chosen from this table, not from the scenes of
``vs_peers.py``.

Run: ``python benchmarks/repulsion_range.py [--workers 2]`` (``--quick``: one small scene at two
ranges, no file).
"""

from __future__ import annotations

import os

# One BLAS and OpenMP thread, as in the other benchmarks that solve (see base_planner.py).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import itertools  # noqa: E402
import math  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

from _report import Report  # noqa: E402

from qpcoord import solve  # noqa: E402
from qpcoord.scenario.generate import scenario as generated  # noqa: E402
from qpcoord.scenario.schema import DEFAULT_D_R, PAPER_D_R_M, UpdateName  # noqa: E402

UPDATES: tuple[UpdateName, ...] = ("force", "qp")
#: The ranges tried per update: force only at the QP's default and its own (below the paper's
#: range a force-update robot crossing a stream is swept along in front of it).
RANGES_M: dict[UpdateName, tuple[float, ...]] = {
    "force": (0.3, PAPER_D_R_M),
    "qp": (0.2, 0.3, 0.5, PAPER_D_R_M),
}
FAMILIES = ("circle", "crossing", "corridor", "random")
MODELS = ("xavier", None)  # None: the generator's mix of catalog robots

Scene = tuple[str, int, int, str | None]
#: Per run: whether every robot arrived, robots arrived, robots, contacts, makespan (s).
Outcome = tuple[bool, int, int, int, float]


def run(job: tuple[Scene, str, float]) -> Outcome:
    (family, robots, seed, model), update, d_r = job
    s = generated(family, robots, seed, model=model)
    s = s.model_copy(update={"method": s.method.model_copy(update={"d_r": d_r})})
    result = solve(s, update)
    m = result.metrics
    reached = sum(r.reached for r in result.robot_metrics)
    return bool(m.success), reached, robots, m.collisions, m.makespan_s


def geometric_mean(values: list[float]) -> float:
    return math.exp(sum(math.log(v) for v in values) / len(values)) if values else math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one small scene, no file")
    parser.add_argument("--workers", type=int, default=1, help="processes")
    args = parser.parse_args()
    scenes: list[Scene] = (
        [("crossing", 4, 1, "xavier")]
        if args.quick
        else list(itertools.product(FAMILIES, (8, 16), (1, 2), MODELS))
    )
    quick: dict[UpdateName, tuple[float, ...]] = dict.fromkeys(UPDATES, (0.3, PAPER_D_R_M))
    ranges = quick if args.quick else RANGES_M
    report = Report("repulsion_range", "Repulsion range d_r", write=not args.quick)
    seeds = " and ".join(str(seed) for seed in sorted({scene[2] for scene in scenes}))
    report(f"{len(scenes)} generated scene(s), seeds {seeds}, {args.workers} worker(s); "
           "defaults: " + ", ".join(f"{u} {DEFAULT_D_R[u]} m" for u in UPDATES))  # fmt: skip
    report()
    report("| update | d_r (m) | scenes all arrived | robots arrived | contacts | "
           "geo-mean makespan (s) | ratio to 0.8 m |")  # fmt: skip
    report("|---|---|---|---|---|---|---|")
    jobs = [(scene, u, d) for u in UPDATES for d in ranges[u] for scene in scenes]
    with ProcessPoolExecutor(args.workers) as pool:
        outcomes = dict(zip(((u, d, sc) for sc, u, d in jobs), pool.map(run, jobs), strict=True))
    for update in UPDATES:
        tried = ranges[update]
        finished = [sc for sc in scenes if all(outcomes[update, d, sc][0] for d in tried)]
        means = {d: geometric_mean([outcomes[update, d, sc][4] for sc in finished]) for d in tried}
        for d in tried:
            mine = [outcomes[update, d, sc] for sc in scenes]
            arrived = sum(o[0] for o in mine)
            robots = f"{sum(o[1] for o in mine)}/{sum(o[2] for o in mine)}"
            contacts = sum(o[3] for o in mine)
            report(f"| {update} | {d} | {arrived}/{len(scenes)} | {robots} | {contacts} | "
                   f"{means[d]:.2f} | {means[d] / means[PAPER_D_R_M]:.3f} |")  # fmt: skip
    report()
    common = {
        u: sum(all(outcomes[u, d, sc][0] for d in ranges[u]) for sc in scenes) for u in UPDATES
    }
    report("The makespan means are over the scenes every range of the update finishes: "
           + ", ".join(f"{u} {common[u]} of {len(scenes)}" for u in UPDATES) + ".")  # fmt: skip
    report.close()


if __name__ == "__main__":
    main()
