"""Safety benchmark: the safety layer's time per sampling time for 4 to 256 robots, side by side.

Scenes: the ``circle`` and ``random`` families with Xavier robots (generated starts and goals).
Every robot's nominal command heads straight for its goal at full speed within its acceleration
bound -- blind to everyone, so the layer has conflicts to resolve every step -- and executes
whatever the layer returns. Measured over ``STEPS`` sampling times, in one process, on one core
(BLAS threads pinned to one):

* the layer's time per sampling time (rows, check, and the QP when one is needed), median and
  p95, and per robot; the QP alone when one is solved;
* the same with OSQP set up afresh for every QP (``reuse_solver=False``), and the ratio;
* how many times OSQP was set up, and the smallest clearance of the executed motion (>= 0:
  no contact, by the metrics code).

Then the share of the whole cycle (chord updates, planner, safety) the layer takes in real runs
of the ``random`` family with 16 and 64 robots.

Run: ``python benchmarks/safety.py`` (``--quick``: 4 and 16 robots, 60 steps).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402
from _report import Report  # noqa: E402

from qpcoord import solve  # noqa: E402
from qpcoord.agents.planar import moved_holonomic  # noqa: E402
from qpcoord.motion.base import BaseState  # noqa: E402
from qpcoord.motion.command import Command  # noqa: E402
from qpcoord.results.metrics import pair_clearance  # noqa: E402
from qpcoord.robots.catalog import CATALOG  # noqa: E402
from qpcoord.safety.bodies import holonomic_body  # noqa: E402
from qpcoord.safety.filter import SafetyFilter  # noqa: E402
from qpcoord.scenario.generate import scenario as generated  # noqa: E402
from qpcoord.world.static import StaticWorld  # noqa: E402

DT = 0.1
STEPS = 100
XAVIER = CATALOG["xavier"]


def go_to_goal(state: BaseState, goal: np.ndarray) -> BaseState:
    """The blind nominal command: full speed at the goal, within the acceleration bound."""
    rel = goal - state.position
    dist = float(np.linalg.norm(rel))
    speed = min(XAVIER.v_max_mps, np.sqrt(2 * XAVIER.a_max_mps2 * dist), dist / DT)
    want = rel / max(dist, 1e-12) * speed
    now = np.asarray(state.vel_mps)
    dv = want - now
    step = XAVIER.a_max_mps2 * DT
    if np.linalg.norm(dv) > step:
        dv *= step / np.linalg.norm(dv)
    v = now + dv
    p = state.position + v * DT
    return BaseState(float(p[0]), float(p[1]), 0.0, (float(v[0]), float(v[1])), float(np.hypot(*v)))


def realiser(state: BaseState, nominal: BaseState) -> Callable[[np.ndarray], Command]:
    """How a safe velocity becomes this robot's command."""
    return lambda u: Command(moved_holonomic(state, nominal, u, DT))


def run(family: str, robots: int, steps: int, reuse: bool) -> tuple[SafetyFilter, float]:
    s = generated(family, robots, 0, model="xavier")
    world = StaticWorld.from_spec(s.world)
    states = [BaseState(r.start.base[0], r.start.base[1], 0.0) for r in s.robots]
    goals = [np.array(r.goal.base[:2]) for r in s.robots]
    safety = SafetyFilter(world, robots, reuse_solver=reuse)
    track = [np.array([x.position for x in states])]
    for _ in range(steps):
        nominal = [go_to_goal(x, g) for x, g in zip(states, goals, strict=True)]
        bodies = [
            holonomic_body(XAVIER, x, n, DT, r.rank, realiser(x, n))
            for x, n, r in zip(states, nominal, s.robots, strict=True)
        ]
        commands = safety.filter(bodies, [Command(n) for n in nominal], DT)
        states = [c.state for c in commands]
        track.append(np.array([x.position for x in states]))
    clearance = float(pair_clearance(np.stack(track), np.full(robots, XAVIER.radius_m)).min())
    return safety, clearance


def pct(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 and 16 robots, 60 steps")
    args = parser.parse_args()
    sizes = (4, 16) if args.quick else (4, 16, 64, 256)
    steps = 60 if args.quick else STEPS
    out = Report("safety", "The safety layer per sampling time", write=not args.quick)
    out("| family | N | layer ms median | p95 | µs/robot | QP ms median | afresh ms median "
        "| afresh/updated | setups | QPs | min clearance m |")  # fmt: skip
    out("|" + "---|" * 11)
    for family in ("circle", "random"):
        for n in sizes:
            kept, clearance = run(family, n, steps, reuse=True)
            fresh, _ = run(family, n, steps, reuse=False)
            st, fr = kept.stats, fresh.stats
            med = statistics.median(st.filter_ms)
            fresh_med = statistics.median(fr.filter_ms)
            out(
                f"| {family} | {n} | {med:.3f} | {pct(st.filter_ms, 95):.3f} | "
                f"{1e3 * med / n:.1f} | {pct(st.qp_ms, 50):.3f} | {fresh_med:.3f} | "
                f"{fresh_med / med:.2f} | {st.setups} | {len(st.qp_ms)} | {clearance:.4f} |"
            )
    out()
    out("| scene | update | cycle ms median | layer ms median | layer share of cycle |")
    out("|---|---|---|---|---|")
    for n in (4,) if args.quick else (16, 64):
        s = generated("random", n, 0, model="xavier")
        s = s.model_copy(update={"time": s.time.model_copy(update={"limit": 10.0})})
        for update in ("force", "qp"):
            result = solve(s, update)
            cycle = float(np.median(result.cycle_ms))
            layer = float(np.median(result.safety_ms))
            share = float(result.safety_ms.sum() / result.cycle_ms.sum())
            out(f"| {s.name} | {update} | {cycle:.2f} | {layer:.3f} | {share:.1%} |")
    out.close()


if __name__ == "__main__":
    main()
