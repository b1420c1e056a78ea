"""The paper's force-based update (Sect. 2.2), planar and for a manipulator: a step along Jᵀf."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from qpcoord.chords.arm_forces import ArmChordParams, joint_forces
from qpcoord.chords.chord import Chord
from qpcoord.chords.forces import ChordParams, net_force
from qpcoord.robots.model import BASE_DOF
from qpcoord.updates.protocol import UpdateReport
from qpcoord.world.obstacles import ObstacleField
from qpcoord.world.obstacles3d import ObstacleField3D

if TYPE_CHECKING:
    from qpcoord.robots.manipulator import Manipulator


class ForceUpdate:
    """The paper's update: ``q^j <- q^j + alpha (ef^j + rf^j)`` (J = I for a disc base)."""

    name = "force"

    def update(
        self, chord: Chord, field: ObstacleField, params: ChordParams, iterations: int
    ) -> UpdateReport:
        for _ in range(iterations):
            chord.poses[1:-1] += params.alpha * net_force(chord, field, params)
        return UpdateReport(iterations=iterations)


class ArmForceUpdate:
    """The paper's update for a manipulator chord, within the joint limits."""

    name = "force"
    #: The force update holds no line exactly (a large ``k_c,ee`` only approximates one).
    line = None

    def __init__(self, arm: Manipulator, *, frozen_base: bool = False) -> None:
        self.arm = arm
        self.frozen_base = frozen_base

    def update(
        self, chord: Chord, field: ObstacleField3D, params: ArmChordParams, iterations: int
    ) -> UpdateReport:
        for _ in range(iterations):
            step = params.alpha * joint_forces(self.arm, chord, field, params)
            if self.frozen_base:
                step[:, :BASE_DOF] = 0.0
            chord.poses[1:-1] += step
            chord.poses[1:-1] = np.clip(chord.poses[1:-1], self.arm.lower, self.arm.upper)
        return UpdateReport(iterations=iterations)
