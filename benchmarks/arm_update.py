"""Arm benchmark: time per way-pose update of Bullwinkle's 8-DoF chord (M = 20), side by side.

One chord from (-3, 0) to (3, 0) with a fixed arm configuration passes a parked Scout (the
setting of paper Fig. 10). Measured, as medians over repeats in one process:

* ``force``: one Jᵀf iteration over the chord (Pinocchio kinematics), divided by M;
* ``mink+OSQP`` and ``mink+DAQP``: one way pose's mink QP (position tasks toward the Eq. 2
  targets, repulsion task, the end-effector line as a constraint, configuration and velocity
  limits), solved through qpsolvers, then projected back onto the line.

Run: ``pip install -e '.[bench]' && python benchmarks/arm_update.py``.
"""

from __future__ import annotations

import statistics
import time
import warnings

import numpy as np

from qpcoord.arm_chord import ArmChordParams, ArmForceUpdate
from qpcoord.chord import Chord, Modification
from qpcoord.obstacles3d import ObstacleField3D
from qpcoord.qp.arm_update import ArmQpUpdate
from qpcoord.robots.manipulator import bullwinkle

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
    for solver in ("osqp", "daqp"):
        update = ArmQpUpdate(arm, ee_line=line, solver=solver)
        ms, failures = per_way_pose_ms(update, ArmChordParams(k_c, 4.0, 0.8, 0.2), 5)
        print(f"| mink+{solver.upper()} | {ms:.3f} | {ms / force_ms:.1f} | {failures} |")


if __name__ == "__main__":
    main()
