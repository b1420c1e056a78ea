r"""The force-based reference for a mobile manipulator's chord (paper Sect. 2.2, Jᵀf).

The chord's way poses are whole configurations ``q^j = (x, y, yaw, q_arm)``. Every control
point ``i`` (``cp_*`` sites: base, arm links, end effector) traces its own path
``p_i^j = p_i(q^j)`` through the chord; Eq. 2 acts on each of those paths with the point's own
``k_c,i`` and Eq. 3 on each point against 3-D obstacles (other robots as vertical cylinders,
static obstacles extruded, walls). The joints move by the torques these forces induce:

.. math::

    \Delta q^j = \alpha \sum_i J_i(q^j)^T \left(ef_i^j + rf_i^j\right),
    \qquad J_i = \partial p_i / \partial q

With ``k_c,ee`` large the end effector's path straightens while the other points detour
(task-consistent motion, paper Sect. 2.3); the step gain must then be small
(``alpha k_c,ee |J_ee|^2 < 1``), which is what the QP update does without.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from qpcoord.chords.chord import Chord
from qpcoord.chords.forces import elastic_force, repulsive_force
from qpcoord.geometry import Array
from qpcoord.world.obstacles3d import ObstacleField3D

if TYPE_CHECKING:
    from qpcoord.robots.manipulator import Manipulator


@dataclass(frozen=True)
class ArmChordParams:
    """Coefficients of a manipulator's chord update.

    Attributes:
        k_c: (C,) elastic coefficient of every control point (Eq. 2).
        k_r: repulsive coefficient (Eq. 3).
        d_r_m: range of the repulsive potential.
        alpha: step gain of the force update.
    """

    k_c: Array
    k_r: float
    d_r_m: float
    alpha: float


def control_point_paths(arm: Manipulator, poses: Array) -> Array:
    """Positions of every control point at every way pose: (N, C, 3)."""
    return np.stack([arm.positions(q) for q in poses])


def control_point_forces(
    arm: Manipulator, poses: Array, field: ObstacleField3D, params: ArmChordParams
) -> Array:
    """``ef + rf`` on every control point of the interior way poses: (M, C, 3)."""
    paths = control_point_paths(arm, poses)
    force = elastic_force(paths, params.k_c[:, None])
    if field.count:
        interior = paths[1:-1]
        M, C, _ = interior.shape
        radii = np.tile([c.radius_m for c in arm.control_points], M)
        d, n = field.clearance(interior.reshape(-1, 3), radii)
        ranges = field.ranges(params.d_r_m)
        force = force + repulsive_force(d, n, params.k_r, ranges).reshape(M, C, 3)
    return np.asarray(force)


def joint_forces(
    arm: Manipulator, chord: Chord, field: ObstacleField3D, params: ArmChordParams
) -> Array:
    """``sum_i J_i^T (ef_i + rf_i)`` per interior way pose: (M, n), zero for frozen ones."""
    forces = control_point_forces(arm, chord.poses, field, params)
    torques = np.stack(
        [
            np.einsum("cdn,cd->n", arm.jacobians(q), f)
            for q, f in zip(chord.poses[1:-1], forces, strict=True)
        ]
    )
    return np.where(chord.movable()[1:-1, None], torques, 0.0)


def arm_force_residual(
    arm: Manipulator, chord: Chord, field: ObstacleField3D, params: ArmChordParams
) -> float:
    """``max_j |sum_i J_i^T (ef_i + rf_i)|``, the manipulator's force-balance residual."""
    return float(np.max(np.linalg.norm(joint_forces(arm, chord, field, params), axis=1)))
