"""qpcoord (qp) against its peers on navground's own scenarios made with other seeds.

``vs_peers.py`` makes navground's ``Antipodal``, ``Cross`` and ``Corridor`` scenarios with the first
seed whose conversion is a valid scenario (seed 0 for all of them); nothing in qpcoord was chosen
on any other. This benchmark makes the ``Cross`` and the ``Corridor``, converted the same way
(``vs_peers``'s ``cross`` and ``corridor``), with seeds ``1 .. --seeds``, and runs qpcoord's ``qp``
update with its defaults beside navground's ORCA, HRVO, HL and SocialForce and RVO2's ORCA, with
the same metrics code (``vs_peers``'s runs). The ``Antipodal`` scenario is left out: its agents
stand evenly on a circle whatever the seed, so every seed makes seed 0's scene. A seed whose
conversion is not a valid scenario (a goal beyond the corridor's ends, two starts too close) is
skipped and counted.

Per scene: whether qp reaches every goal without contact, which peers do, and qp's makespan over
the fastest of those. Per scenario and size, and over all: how often qp finishes, how often some
peer does, and the median and largest ratio.

Run: ``pip install -e '.[bench]' -c constraints.txt && python benchmarks/navground_seeds.py
[--seeds 4] [--sizes 8,16,32] [--workers 2]`` (``--quick``: the 8-agent cross of seed 1, no
file).
"""

from __future__ import annotations

import os

# One BLAS and OpenMP thread, as in vs_peers.py: the tables do not depend on the core count.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from dataclasses import dataclass  # noqa: E402

from _report import Report  # noqa: E402
from vs_peers import (  # noqa: E402
    NAVGROUND_BEHAVIORS,
    corridor,
    cross,
    holonomic,
    navground_run,
    qpcoord_run,
    rvo2_run,
)

from qpcoord import parse_scenario  # noqa: E402
from qpcoord.errors import ScenarioError  # noqa: E402
from qpcoord.results.metrics import RunMetrics  # noqa: E402

KINDS: dict[str, Callable[[int, int], dict]] = {"cross": cross, "corridor": corridor}
#: A makespan within this factor of the fastest clean peer's counts as "within" (the issue's bar).
WITHIN = 1.2


@dataclass(frozen=True)
class Outcome:
    """One scene: qp's run and the peers' that reach every goal without contact."""

    kind: str
    agents: int
    seed: int
    qp: RunMetrics | None  # None: the seed's conversion is not a valid scenario
    clean_peers: dict[str, float]  # peer -> makespan (s)

    @property
    def qp_clean(self) -> bool:
        return self.qp is not None and self.qp.success

    @property
    def best_s(self) -> float | None:
        """The fastest clean peer's makespan."""
        return min(self.clean_peers.values(), default=None)

    @property
    def ratio(self) -> float | None:
        best = self.best_s
        if self.qp is None or not self.qp_clean or best is None:
            return None
        return self.qp.makespan_s / best


def run_scene(job: tuple[str, int, int, tuple[str, ...]]) -> Outcome:
    """qp and the ``behaviors`` on ``kind`` with ``agents`` agents, made with ``seed``."""
    kind, agents, seed, behaviors = job
    data = KINDS[kind](agents, seed)
    try:
        scenario = parse_scenario(data, source=data["name"])
    except ScenarioError:
        return Outcome(kind, agents, seed, None, {})
    qp = qpcoord_run((scenario, "qp"))[0]
    peers = {f"navground {b}": navground_run(scenario, b)[0] for b in behaviors}
    if holonomic(scenario):
        peers["RVO2 ORCA"] = rvo2_run(scenario)[0]
    clean = {name: m.makespan_s for name, m in peers.items() if m.success}
    return Outcome(kind, agents, seed, qp, clean)


def summary_line(label: str, outcomes: list[Outcome]) -> str:
    valid = [o for o in outcomes if o.qp is not None]
    qp_clean = sum(o.qp_clean for o in valid)
    peer_clean = sum(o.best_s is not None for o in valid)
    both = [o.ratio for o in valid if o.ratio is not None]
    missed = sum(o.best_s is not None and not o.qp_clean for o in valid)
    within = sum(r <= WITHIN for r in both)
    median = f"{statistics.median(both):.2f}" if both else ""
    largest = f"{max(both):.2f}" if both else ""
    return (
        f"| {label} | {len(valid)} | {len(outcomes) - len(valid)} | {qp_clean} | {peer_clean} "
        f"| {missed} | {within}/{len(both)} | {median} | {largest} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one 8-agent cross, no file")
    parser.add_argument("--seeds", type=int, default=4, help="seeds 1 .. SEEDS")
    parser.add_argument("--sizes", default="8,16,32", help="agents per scene")
    parser.add_argument("--workers", type=int, default=1, help="processes, one scene each")
    args = parser.parse_args()
    try:
        import navground  # noqa: F401
        import pyrvo  # noqa: F401
    except ImportError:
        sys.exit("navground_seeds.py needs navground and pyrvo: pip install -e '.[bench]'")
    if args.seeds < 1:
        parser.error("--seeds must be at least 1")
    report = Report(
        "navground_seeds", "qpcoord qp against its peers on navground's scenarios, other seeds",
        write=not args.quick,
    )  # fmt: skip
    jobs: list[tuple[str, int, int, tuple[str, ...]]]
    if args.quick:
        jobs = [("cross", 8, 1, NAVGROUND_BEHAVIORS[:1])]
    else:
        sizes = [int(n) for n in args.sizes.split(",")]
        jobs = [
            (kind, n, seed, NAVGROUND_BEHAVIORS)
            for kind in KINDS
            for n in sizes
            for seed in range(1, args.seeds + 1)
        ]
    with ProcessPoolExecutor(args.workers) as pool:
        outcomes = list(pool.map(run_scene, jobs))
    report("| scenario | agents | seed | qp all goals, no contact | qp makespan s "
           "| peers all goals, no contact | best peer makespan s | qp / best |")  # fmt: skip
    report("|---|---|---|---|---|---|---|---|")
    for o in outcomes:
        if o.qp is None:
            report(f"| {o.kind} | {o.agents} | {o.seed} | skipped: not a valid scenario "
                   "| | | | |")  # fmt: skip
            continue
        best = "" if o.best_s is None else f"{o.best_s:.1f}"
        ratio = "" if o.ratio is None else f"{o.ratio:.2f}"
        peers = ", ".join(sorted(o.clean_peers)) or "none"
        report(f"| {o.kind} | {o.agents} | {o.seed} | {'yes' if o.qp_clean else 'no'} "
               f"| {o.qp.makespan_s:.1f} | {peers} | {best} | {ratio} |")  # fmt: skip
    report()
    report("| scenes | valid | skipped | qp all goals, no contact | some peer does | a peer does, "
           f"qp not | qp within {WITHIN}x of the best | median qp / best | largest |")  # fmt: skip
    report("|---|---|---|---|---|---|---|---|---|")
    groups: dict[str, list[Outcome]] = {}
    for o in outcomes:
        groups.setdefault(f"{o.kind} {o.agents}", []).append(o)
    for label, group in groups.items():
        report(summary_line(label, group))
    report(summary_line("all", outcomes))
    report.close()


if __name__ == "__main__":
    main()
