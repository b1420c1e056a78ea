"""The obstacle fields a chord update sees: planar for a base, 3-D for a manipulator's arm.

Repulsion ranges: ``d_r`` for a moving robot; for what does not move -- static obstacles, the
walls, and robots settled at their goals -- ``min(d_r, c)`` with ``c`` the clearance the robot's
own goal has from it. A valid goal may lie closer than ``d_r`` to a wall or to another robot's
goal; with the full range the way poses that crowd the goal (``first`` modification) would be
pushed off it for good, and the robot would hover instead of settling. Eq. 3 still pushes out
of contact. Likewise for the way there: static obstacles take the clearance of the robot's
guidance path (:meth:`~qpcoord.world.static.StaticWorld.ranges_along`), and once a reroute or a
shortcut has laid the chord along a new path (its *route*), parked robots take the smaller of
the goal's clearance and the route's -- a gap between a parked robot and a wall narrower than
``2 d_r`` plus the robot's diameter would otherwise push the way poses back out of it.

Moving robots are repelled from where they are (``repulsion: current``, the paper's choice), or
from their chords' way poses matched by how far ahead of the robot they lie (``predicted``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qpcoord.agents.protocol import Neighbour, Surroundings
from qpcoord.chords.chord import Chord
from qpcoord.geometry import Array, closest_on_segments
from qpcoord.world.obstacles import ObstacleField
from qpcoord.world.obstacles3d import ObstacleField3D


def predicted_centres(me: Chord, other: Neighbour) -> Array:
    """The other robot's way poses matched to my interior way poses by steps ahead: (M, 2)."""
    ahead = np.arange(1, me.poses.shape[0] - 1) - me.pursued
    idx = np.clip(other.pursued + ahead, 0, other.chord.shape[0] - 1)
    return np.asarray(other.chord[idx])


def all_predicted_centres(me: Chord, others: Sequence[Neighbour]) -> Array:
    """:func:`predicted_centres` of every robot in ``others``, stacked: (M, K, 2)."""
    if len({o.chord.shape[0] for o in others}) != 1:
        return np.stack([predicted_centres(me, o) for o in others], axis=1)
    chords = np.stack([o.chord for o in others])
    ahead = np.arange(1, me.poses.shape[0] - 1) - me.pursued
    pursued = np.array([o.pursued for o in others])
    idx = np.clip(pursued[None, :] + ahead[:, None], 0, chords.shape[1] - 1)
    return np.asarray(chords[np.arange(len(others))[None, :], idx])


def robot_ranges(near: Surroundings, gaps_m: Array) -> Array:
    """Ranges toward the robots of ``near``: ``d_r``, or the goal's gap ``gaps_m`` if parked."""
    parked = np.array([n.parked for n in near.robots], bool)
    return np.where(parked, np.clip(gaps_m, 0.0, near.d_r_m), near.d_r_m)


def route_gaps(route: Array, centres: Array, radius_m: float, radii_m: Array) -> Array:
    """Clearance of a robot of ``radius_m`` moving along ``route`` (P, 2) from discs (K,)."""
    if route.shape[0] < 2:
        d = np.linalg.norm(centres - route[0], axis=1)
    else:
        closest = closest_on_segments(centres, route[:-1], route[1:])
        d = np.linalg.norm(closest - centres[:, None], axis=2).min(axis=1)
    return np.asarray(d - radius_m - radii_m)


def planar_field(near: Surroundings, chord: Chord, goal: Array, radius_m: float,
                 static_ranges_m: Array, route: Array | None = None) -> ObstacleField:  # fmt: skip
    """The field of a planar chord: robots (present or predicted), static discs, polygons and
    walls, with the ranges of the module docstring."""
    world = near.world
    present = np.array([n.position for n in near.robots], float).reshape(-1, 2)
    radii = np.array([n.radius_m for n in near.robots], float)
    if near.repulsion == "predicted" and near.robots:
        moving = all_predicted_centres(chord, near.robots)
        fixed = np.broadcast_to(
            world.circle_centres, (moving.shape[0], *world.circle_centres.shape)
        )
        centres = np.concatenate([moving, fixed], axis=1)
    else:
        centres = np.concatenate([present, world.circle_centres])
    gaps = np.linalg.norm(present - goal, axis=1) - radius_m - radii
    if route is not None and near.robots:
        gaps = np.minimum(gaps, route_gaps(route, present, radius_m, radii))
    return ObstacleField(
        disc_centres=centres,
        disc_radii_m=np.concatenate([radii, world.circle_radii_m]),
        polygons=world.polygons,
        bounds=world.bounds,
        ranges_m=np.concatenate([robot_ranges(near, gaps), static_ranges_m]),
    )


def with_robots(
    static: ObstacleField3D,
    centres: Array,
    radii_m: Array,
    heights_m: Array,
    ranges_m: Array | None = None,
    static_ranges_m: Array | None = None,
) -> ObstacleField3D:
    """``static`` with robot cylinders in front (robots first, as in the planar field)."""
    ranges = None
    if ranges_m is not None and static_ranges_m is not None:
        ranges = np.concatenate([ranges_m, static_ranges_m])
    return ObstacleField3D(
        centres=np.concatenate([centres.reshape(-1, 2), static.centres]),
        radii_m=np.concatenate([radii_m, static.radii_m]),
        heights_m=np.concatenate([heights_m, static.heights_m]),
        polygons=static.polygons,
        bounds=static.bounds,
        ranges_m=ranges,
    )


def robot_cylinders(near: Surroundings) -> tuple[Array, Array, Array]:
    """Present centres (K, 2), radii (K,) and heights (K,) of the robots of ``near``."""
    return (
        np.array([n.position for n in near.robots], float).reshape(-1, 2),
        np.array([n.radius_m for n in near.robots], float),
        np.array([n.height_m for n in near.robots], float),
    )
