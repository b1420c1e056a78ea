"""Scaling benchmark: compute per robot and sampling time as the number of robots grows.

For N in {2, 4, 8, 16, 32, 64} on the ``circle`` and ``random`` families (Xavier robots,
priorities by index), each run simulates the first 5 s (50 sampling times) with the force and the
QP update, with the spatial filter that hands each robot only the robots within reach
(``qpcoord.run.neighbours``: bounding circles of the chords, for the default predicted
repulsion), and without it (every robot sees every robot of higher or equal priority).
Printed: the median cycle time divided by N, in ms per robot, and the ratio to N = 2.

Run: ``python benchmarks/scaling.py`` (``--max-robots 16`` for a quick look).
"""

from __future__ import annotations

import argparse

import numpy as np
from _report import Report

from qpcoord import solve
from qpcoord.scenario.generate import scenario as generated

SIZES = (2, 4, 8, 16, 32, 64)
SIMULATED_S = 5.0


def per_robot_ms(family: str, n: int, update: str, spatial_index: bool) -> tuple[float, int]:
    s = generated(family, n, 0, model="xavier")
    s = s.model_copy(update={"time": s.time.model_copy(update={"limit": SIMULATED_S})})
    result = solve(s, update, spatial_index=spatial_index)
    return float(np.median(result.cycle_ms)) / n, result.metrics.collisions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-robots", type=int, default=64)
    parser.add_argument("--quick", action="store_true", help="up to 4 robots: seconds")
    args = parser.parse_args()
    sizes = [n for n in SIZES if n <= (4 if args.quick else args.max_robots)]
    title = "Scaling: median cycle time per robot over the first 5 s, ratio to N = 2"
    out = Report("scaling", title, write=not args.quick)
    out("| family | N | force ms/robot | force, all pairs | qp ms/robot | qp, all pairs |")
    out("|---|---|---|---|---|---|")
    for family in ("circle", "random"):
        base: dict[str, float] = {}
        for n in sizes:
            cells = []
            for update in ("force", "qp"):
                for index in (True, False):
                    ms, _ = per_robot_ms(family, n, update, index)
                    key = f"{update}{index}"
                    base.setdefault(key, ms)
                    cells.append(f"{ms:.3f} ({ms / base[key]:.1f}x)")
            out(f"| {family} | {n} | " + " | ".join(cells) + " |")
    out.close()


if __name__ == "__main__":
    main()
