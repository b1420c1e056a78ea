"""Arm benchmark: time per way-pose update of Bullwinkle's 8-DoF chord (M = 20), side by side.

One chord from (-3, 0) to (3, 0) with a fixed arm configuration passes a parked Scout (the
setting of paper Fig. 10). Measured, as medians over repeats in one process:

* ``force``: one Jᵀf iteration over the chord (Pinocchio kinematics), divided by M;
* ``mink+OSQP`` and ``mink+DAQP``: one way pose's mink QP (position tasks toward the Eq. 2
  targets, repulsion task, the end-effector line as a constraint, configuration and velocity
  limits), solved by the persistent OSQP (the default: set up once, then updated) or through
  qpsolvers (a fresh solver per QP), then projected back onto the line.

Then the mechanism of Fig. 10 on the same chord: the end effector's largest distance from its
start-goal line and the base's largest lateral detour after relaxing the chord with the QP
(30 iterations), with the force method at k_c,ee = 500 k_c (2000 iterations, alpha = 0.001, the
gain that keeps it stable) and with equal k_c (2000 iterations, alpha = 0.1); and the closed
loop: the whole ``fig10_task_consistent`` run with k_c,ee = 500 and with equal k_c, both
updates (end-effector deviation of the executed motion, base offset from its straight line).

Run: ``pip install -e '.[bench]' -c constraints.txt && python benchmarks/arm_update.py``
(``--quick``: the per-update timing only).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

from qpcoord import load_scenario, solve
from qpcoord.chords.arm_forces import ArmChordParams, control_point_paths
from qpcoord.chords.chord import Chord, Modification
from qpcoord.output.plots_arm import base_offset_m
from qpcoord.robots.manipulator import bullwinkle
from qpcoord.updates.force import ArmForceUpdate
from qpcoord.updates.protocol import ArmChordUpdate
from qpcoord.updates.qp.arm import ArmQpUpdate
from qpcoord.world.obstacles3d import ObstacleField3D

FIG10 = Path(__file__).resolve().parents[1] / "problems" / "paper" / "fig10_task_consistent.yaml"

M = 20
REPEATS = 5
ARM_Q = np.array([0.0, 0.9, -1.2, 0.3, 0.0])
START, GOAL = np.concatenate([[-3.0, 0.0, 0.0], ARM_Q]), np.concatenate([[3.0, 0.0, 0.0], ARM_Q])
SCOUT = ObstacleField3D(
    centres=np.array([[0.0, 0.05]]), radii_m=np.array([0.205]), heights_m=np.array([0.35])
)


def per_way_pose_ms(
    update: ArmForceUpdate | ArmQpUpdate, params: ArmChordParams, iterations: int
) -> tuple[float, int]:
    samples, failures = [], 0
    for _ in range(REPEATS):
        chord = Chord.straight(START, GOAL, M, Modification.FIRST)
        t0 = time.perf_counter()
        failures += update.update(chord, SCOUT, params, iterations).failures
        samples.append((time.perf_counter() - t0) * 1e3 / (iterations * M))
    return statistics.median(samples), failures


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="per-update timing only: seconds")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    arm = bullwinkle()
    ee = arm.index("cp_ee")
    line = (arm.positions(START)[ee], arm.positions(GOAL)[ee])
    k_c = np.ones(len(arm.control_points))
    k_c[ee] = 500.0
    print("| update | ms per way-pose update (median) | ratio to force | solver failures |")
    print("|---|---|---|---|")
    force_ms, _ = per_way_pose_ms(ArmForceUpdate(arm), ArmChordParams(k_c, 4.0, 0.8, 0.001), 50)
    print(f"| force (Jᵀf) | {force_ms:.3f} | 1.0 | 0 |")
    labels = {
        "osqp": "mink+OSQP, persistent (default)",
        "qpsolvers:osqp": "mink+OSQP through qpsolvers",
        "qpsolvers:daqp": "mink+DAQP through qpsolvers",
    }
    for solver, label in labels.items():
        qp_update = ArmQpUpdate(arm, ee_line=line, solver=solver)
        ms, failures = per_way_pose_ms(qp_update, ArmChordParams(k_c, 4.0, 0.8, 0.2), 5)
        print(f"| {label} | {ms:.3f} | {ms / force_ms:.1f} | {failures} |")
    if args.quick:
        return
    print("\n| update | EE distance from its line m | base lateral detour m |")
    print("|---|---|---|")
    equal = np.ones(len(arm.control_points))
    cases: list[tuple[str, ArmChordUpdate, ArmChordParams, int]] = [
        (
            "qp, EE line constraint",
            ArmQpUpdate(arm, ee_line=line),
            ArmChordParams(k_c, 4.0, 0.8, 0.2),
            30,
        ),
        ("force, k_c,ee = 500", ArmForceUpdate(arm), ArmChordParams(k_c, 4.0, 0.8, 0.001), 2000),
        ("force, equal k_c", ArmForceUpdate(arm), ArmChordParams(equal, 4.0, 0.8, 0.1), 2000),
    ]
    for label, update, params, iterations in cases:
        chord = Chord.straight(START, GOAL, M, Modification.FIRST)
        update.update(chord, SCOUT, params, iterations)
        paths = control_point_paths(arm, chord.poses)[:, ee]
        u = (line[1] - line[0]) / np.linalg.norm(line[1] - line[0])
        r = paths - line[0]
        deviation = np.linalg.norm(r - np.outer(r @ u, u), axis=1).max()
        print(f"| {label} | {deviation:.2e} | {np.abs(chord.poses[:, 1]).max():.3f} |")
    closed_loop()


def closed_loop() -> None:
    """The whole Fig. 10 run, as the batch solves it, and with equal k_c."""
    scenario = load_scenario(FIG10)
    equal = scenario.model_copy(
        update={
            "robots": [
                r.model_copy(update={"elastic": {"base": 1.0, "ee": 1.0}})
                if r.name == "bullwinkle"
                else r
                for r in scenario.robots
            ]
        }
    )
    print(f"\n## Closed loop: {FIG10.name}\n")
    print("| k_c,ee | update | success | collisions | EE deviation m | base offset m | ms/step |")
    print("|---|---|---|---|---|---|---|")
    for label, sc in (("500", scenario), ("equal", equal)):
        for update in ("force", "qp"):
            result = solve(sc, update)
            m = result.metrics
            print(
                f"| {label} | {update} | {m.success} | {m.collisions} | "
                f"{m.ee_line_dev_max_m:.2e} | {base_offset_m(result, 'bullwinkle'):.2f} | "
                f"{statistics.median(result.cycle_ms):.1f} |"
            )


if __name__ == "__main__":
    main()
