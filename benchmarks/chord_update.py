"""Chord-update benchmark: force-based reference against the QP, side by side in one process.

Part 1 -- convergence. For M in {10, 20, 40, 80} way poses and 0, 2 or 8 nearby discs, a chord
starts from one fixed perturbed shape and is relaxed until the force-balance residual
``max_j |ef^j + rf^j|`` is <= 1e-6. Reported: iterations and wall time (median of repeats) of

* ``force``: the paper's update, alpha = 0.2;
* ``qp``: the default QP (exact Eq. 2 Hessian across the chord, damping 1/alpha along it);
* ``qp-newton``: the same QP with the small damping mu along the chord too (a full Newton step).

and, because the residual's slow part is way poses sliding *along* the chord (Eq. 2 keeps any
spacing), the iterations until the residual *across* the chord is <= 1e-6 as well.

Part 2 -- one QP update inside a real run of fig 6: median and p95 of a 20-way-pose QP iteration
that solved a QP, for OSQP's own persistent API and for qpsolvers.solve_problem (set up anew every
call), and how many iterations found the chord at rest and solved nothing.

Run: ``python benchmarks/chord_update.py`` (``--quick``: M = 10, at most two discs).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from qpcoord import load_scenario, solve
from qpcoord.chords.chord import Chord, Modification
from qpcoord.chords.forces import ChordParams, net_force
from qpcoord.scenario.schema import Method
from qpcoord.updates.force import ForceUpdate
from qpcoord.updates.protocol import ChordUpdate
from qpcoord.updates.qp import QpSettings, QpUpdate
from qpcoord.updates.registry import REGISTRY, UpdateMethod
from qpcoord.world.obstacles import ObstacleField

PARAMS = ChordParams(k_c=1.0, k_r=4.0, d_r_m=0.8, alpha=0.2, radius_m=0.3)
TOL = 1e-6
CAP = {"force": 200_000, "qp": 50_000, "qp-newton": 50_000}
ROOT = Path(__file__).resolve().parents[1]


def start_chord(M: int) -> Chord:
    chord = Chord.straight(np.zeros(2), np.array([6.0, 0.0]), M, Modification.FIRST)
    j = np.arange(1, M + 1) / (M + 1)
    chord.poses[1:-1, 1] += 0.3 * np.sin(np.pi * j) + 0.1 * np.sin(3 * np.pi * j)
    return chord


def obstacles(K: int) -> ObstacleField:
    if K == 0:
        return ObstacleField()
    rng = np.random.default_rng(K)
    x = np.linspace(1.0, 5.0, K)
    y = np.where(np.arange(K) % 2 == 0, 1.0, -0.8) + rng.uniform(-0.1, 0.1, K)
    return ObstacleField(disc_centres=np.stack([x, y], axis=1), disc_radii_m=np.full(K, 0.25))


def residuals(chord: Chord, field: ObstacleField) -> tuple[float, float]:
    """Full force-balance residual and its part across the chord."""
    force = net_force(chord, field, PARAMS)
    tangent = chord.poses[2:] - chord.poses[:-2]
    tau = tangent / np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    across = force - np.sum(force * tau, axis=1, keepdims=True) * tau
    return float(np.linalg.norm(force, axis=1).max()), float(np.linalg.norm(across, axis=1).max())


def converge(
    make: Callable[[], ForceUpdate | QpUpdate], M: int, K: int, cap: int
) -> tuple[int, int, float]:
    """Iterations to the full and the across-chord residual, and wall seconds to the full one."""
    update, chord, field = make(), start_chord(M), obstacles(K)
    across_it = -1
    t0 = time.perf_counter()
    for it in range(cap + 1):
        full, across = residuals(chord, field)
        if across_it < 0 and across <= TOL:
            across_it = it
        if full <= TOL:
            return it, across_it, time.perf_counter() - t0
        update.update(chord, field, PARAMS, 1)
    return -1, across_it, time.perf_counter() - t0


METHODS: dict[str, Callable[[], ForceUpdate | QpUpdate]] = {
    "force": ForceUpdate,
    "qp": lambda: QpUpdate(QpSettings()),
    "qp-newton": lambda: QpUpdate(QpSettings(tangent_damping=1e-3)),
}


def ratio(cells: dict[str, tuple[int, int, float]], a: str, b: str) -> str:
    ia, ib = cells[a][0], cells[b][0]
    return f"{ia / ib:.1f}" if ia > 0 and ib > 0 else "n/a"


def fmt_it(n: int, cap: int) -> str:
    return f">{cap}" if n < 0 else str(n)


def part_convergence(sizes: list[int], discs: tuple[int, ...]) -> None:
    print(f"## Convergence to residual <= {TOL:g} (iterations; wall ms, median of repeats)\n")
    head = "| M | discs | force it | force ms | qp it | qp ms | qp-newton it | qp-newton ms |"
    head += " it force/qp | it force/newton | across-chord it: force / qp / newton |"
    print(head)
    print("|" + "---|" * 11)
    for M in sizes:
        for K in discs:
            cells: dict[str, tuple[int, int, float]] = {}
            for name, make in METHODS.items():
                first = converge(make, M, K, CAP[name])
                repeats = 3 if first[2] < 2.0 else 1
                times = [first[2]] + [
                    converge(make, M, K, CAP[name])[2] for _ in range(repeats - 1)
                ]
                cells[name] = (first[0], first[1], statistics.median(times))

            row = [str(M), str(K)]
            for name in METHODS:
                row += [fmt_it(cells[name][0], CAP[name]), f"{cells[name][2] * 1e3:.1f}"]
            row += [ratio(cells, "force", "qp"), ratio(cells, "force", "qp-newton")]
            row.append(" / ".join(fmt_it(cells[n][1], CAP[n]) for n in METHODS))
            print("| " + " | ".join(row) + " |")
            sys.stdout.flush()


def part_real_run(solvers: tuple[str, ...]) -> None:
    print("\n## One QP iteration inside a real run of fig 6 (M = 20, 3 robots)\n")
    print("| backend | QPs solved | at rest, not solved | median ms | p95 ms |")
    print("|---|---|---|---|---|")
    scenario = load_scenario(ROOT / "problems" / "paper" / "fig6_priority.yaml")
    for solver in solvers:
        method = scenario.method.model_copy(update={"qp_solver": solver})
        made: list[QpUpdate] = []
        original = REGISTRY["qp"]

        def recording(
            m: Method, _made: list[QpUpdate] = made, _qp: UpdateMethod = original
        ) -> ChordUpdate:
            update = _qp.planar(m)
            assert isinstance(update, QpUpdate)
            _made.append(update)
            return update

        # The registry is the extension point: a recording "qp" for the length of one run.
        REGISTRY["qp"] = UpdateMethod(planar=recording, arm=original.arm)
        try:
            solve(scenario.model_copy(update={"method": method}), "qp")
        finally:
            REGISTRY["qp"] = original
        samples = np.array([t for u in made for t in u.iteration_s]) * 1e3
        med, p95 = np.median(samples), np.percentile(samples, 95)
        rest = sum(u.at_rest for u in made)
        print(f"| {solver} | {samples.size} | {rest} | {med:.3f} | {p95:.3f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="M = 10, at most 2 discs: seconds")
    args = parser.parse_args()
    if args.quick:
        part_convergence([10], (0, 2))
        part_real_run(("osqp",))
    else:
        part_convergence([10, 20, 40, 80], (0, 2, 8))
        part_real_run(("osqp", "qpsolvers:osqp", "qpsolvers:daqp"))


if __name__ == "__main__":
    main()
