"""How far a scene's outcome moves when its starts move by a millimetre.

A dense scene is chaotic for a coordinator that decides who yields: a robot that starts a
millimetre further on can meet another a step earlier, take the other side of it, and the run
goes another way. One run of such a scene is one draw. This benchmark runs qpcoord on a scene
(by default navground's 32-agent corridor of ``vs_peers.py``) and on ``--copies`` copies of it
whose start positions are each shifted by a uniform draw in ``[-shift, shift]`` per axis
(``--shift``, 1 mm by default; copy ``k`` draws with seed ``k``, so the copies are the same on
every machine), and prints each run and the spread of the makespans: how much of a difference
between two versions on one scene is the version, and how much the draw.

Run: ``python benchmarks/sensitivity.py [--scene FILE] [--copies 10] [--shift 0.001]
[--update qp] [--reference S] [--ranked] [--workers 2]`` (``--reference``: a makespan to divide
by, as the best peer's in ``vs_peers.py``; ``--ranked``: every robot ``priority: auto``, written
to ``sensitivity-ranked.md``; ``--quick``: navground's 8-agent cross and two copies, no file).
"""

from __future__ import annotations

import os

# One BLAS and OpenMP thread, as in vs_peers.py: the tables do not depend on the core count.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import statistics  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402
from _report import ROOT, Report  # noqa: E402

from qpcoord import QpcoordError, ScenarioError, load_scenario, parse_scenario, solve  # noqa: E402
from qpcoord.results.metrics import RunMetrics  # noqa: E402

SCENES = ROOT / "benchmarks" / "scenes"


def shifted(data: dict[str, Any], copy_index: int, shift_m: float) -> dict[str, Any]:
    """The scene with every start position moved by a uniform draw in ``[-shift, shift]`` per
    axis (seed ``copy_index``); copy 0 is the scene itself."""
    out = copy.deepcopy(data)
    if copy_index == 0:
        return out
    rng = np.random.default_rng(copy_index)
    for robot in out["robots"]:
        for axis in (0, 1):
            robot["start"][axis] = float(robot["start"][axis] + rng.uniform(-shift_m, shift_m))
    out["name"] = f"{data['name']}-shift{copy_index}"
    return out


def run_copy(
    job: tuple[dict[str, Any], int, float, str],
) -> tuple[int, RunMetrics | None, int, int]:
    """One copy's run: its metrics (None if the shift made it invalid: a start too close to a
    wall or to another robot), how many robots reached their goals, of how many."""
    data, copy_index, shift_m, update = job
    scene = shifted(data, copy_index, shift_m)
    try:
        scenario = parse_scenario(scene, source=scene["name"])
    except ScenarioError:
        return copy_index, None, 0, len(scene["robots"])
    result = solve(scenario, update)
    reached = sum(m.reached for m in result.robot_metrics)
    return copy_index, result.metrics, reached, len(result.robot_metrics)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="8-agent cross, two copies, no file")
    parser.add_argument("--scene", type=Path, default=SCENES / "ng-corridor-n32.yaml")
    parser.add_argument("--copies", type=int, default=10, help="shifted copies besides the scene")
    parser.add_argument("--shift", type=float, default=0.001, help="largest shift per axis (m)")
    parser.add_argument("--update", default="qp", choices=("qp", "force"))
    parser.add_argument("--reference", type=float, default=None, help="makespan to divide by (s)")
    parser.add_argument(
        "--ranked", action="store_true",
        help="every robot priority: auto (to sensitivity-ranked.md)",
    )  # fmt: skip
    parser.add_argument("--workers", type=int, default=1, help="processes, one run each")
    args = parser.parse_args()
    if args.quick:
        args.scene, args.copies = SCENES / "ng-cross-n8.yaml", 2
    if args.copies < 1 or not 0.0 < args.shift <= 0.05:
        parser.error("--copies must be at least 1 and --shift in (0, 0.05] m")
    try:  # a file that is not a valid scenario is refused here, before any run
        load_scenario(args.scene)
    except QpcoordError as error:
        parser.error(str(error))
    data = yaml.safe_load(args.scene.read_text())
    if args.ranked:
        for robot in data["robots"]:
            robot["priority"] = "auto"
    ranked = ", every robot priority: auto" if args.ranked else ""
    report = Report(
        "sensitivity",
        f"{data['name']}{ranked}, {args.update}: the scene and {args.copies} copies with starts "
        f"shifted by up to {args.shift * 1e3:g} mm", write=not args.quick,
        stem="sensitivity-ranked" if args.ranked else None,
    )  # fmt: skip
    jobs = [(data, k, args.shift, args.update) for k in range(args.copies + 1)]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = sorted(pool.map(run_copy, jobs))
    ratio = "" if args.reference is None else f" | makespan / {args.reference:g} s"
    report(f"| copy | all goals, no contact | reached | contacts | makespan s{ratio} |")
    report("|---|---|---|---|---|" + ("---|" if ratio else ""))
    for k, m, reached, robots in runs:
        if m is None:
            report(f"| {k} | skipped: not a valid scenario | | | |" + (" |" if ratio else ""))
            continue
        cells = f"| {k} | {'yes' if m.success else 'no'} | {reached}/{robots} " \
                f"| {m.collisions} | {m.makespan_s:.1f} |"  # fmt: skip
        if args.reference is not None:
            cells += f" {m.makespan_s / args.reference:.2f} |"
        report(cells)
    finished = [m.makespan_s for _, m, _, _ in runs if m is not None and m.success]
    report()
    report("| runs | all goals, no contact | makespan min s | median s | max s |")
    report("|---|---|---|---|---|")
    spread = (
        f"{min(finished):.1f} | {statistics.median(finished):.1f} | {max(finished):.1f}"
        if finished
        else " | | "
    )
    report(f"| {len(runs)} | {len(finished)} | {spread} |")
    report.close()


if __name__ == "__main__":
    main()
