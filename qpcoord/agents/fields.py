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

No range toward another robot, moving or parked, exceeds the clearance between the two robots'
goals: with every robot home no pair may be in range, or the configuration the run ends in is
no equilibrium of Eq. 3. Robots of one priority level see each other, and two of them with goals
closer than ``d_r`` pushed each other off their goals in turn -- one settles, the other arrives
and pushes it off, and so on -- until the time limit: navground's corridors and 32-agent cross
with every priority equal (robots hovering 0.2 m from goals 0.1 m apart). The parked range
covers a robot that has settled; this cap covers two that are still arriving.

Moving robots are repelled from where they are (``repulsion: current``, the paper's choice), or
from where they will be (``predicted``): each of my way poses from the point of the other's chord
it reaches when I reach that way pose, both chords travelled at top speed. Matching by time, not
by index, matters where chords differ in length: a robot near its goal has its way poses a few
centimetres apart, reached within a second, and matched by index they would be repelled from the
whole of a long chord -- from where the other robot will be in ten seconds.

A predicted robot also has a heading at the matched time (its chord's leg there; none at its
goal), and a way pose that lies ahead of it is pushed aside, out of its way, not ahead of it
(:meth:`~qpcoord.world.obstacles.ObstacleField.clearance`). Pushed straight away from where the
other will be, a robot whose chord crosses a higher-priority robot's path a little ahead of it
is pushed along that path, ahead of it, for as long as the other comes on: a lower robot meeting
a stream of them is swept along in front of the stream, metres past where it meant to cross.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from qpcoord.agents.protocol import Neighbour, Surroundings
from qpcoord.agents.time_matching import matched_centres
from qpcoord.chords.chord import Chord
from qpcoord.geometry import Array, closest_on_segments, norms, unit_given
from qpcoord.world.obstacles import ObstacleField
from qpcoord.world.obstacles3d import ObstacleField3D


class Matched(NamedTuple):
    """Other robots matched by time to my interior way poses (M of them, K robots)."""

    #: Where each robot is when I reach each way pose: (M, K, 2).
    centres: Array
    #: The leg of its chord it is on then, zero at its goal: (M, K, 2).
    legs: Array
    #: Its smallest clearance from the way pose it is matched to: (K,).
    clearances_m: Array


def all_predicted_centres(
    me: Chord, speed_mps: float, radius_m: float, others: Sequence[Neighbour]
) -> Matched:
    """Where each other robot will be when I reach each of my interior way poses, the leg of its
    chord it is on then (zero at its goal), and how close that comes to my way pose.

    All chords are taken as travelled at top speed from the way pose before the pursued one: my
    way pose at arc length ``s`` is reached at ``s / v``, when robot ``k`` is at arc length
    ``s v_k / v`` along its chord (at its goal, if that is beyond it); compiled
    (:mod:`qpcoord.agents.time_matching`).
    """
    chords = np.concatenate([o.chord for o in others])
    starts = np.zeros(len(others) + 1, dtype=np.int64)
    np.cumsum([o.chord.shape[0] for o in others], out=starts[1:])
    pursued = np.array([o.pursued for o in others], dtype=np.int64)
    speeds = np.array([o.speed_mps for o in others])
    radii = np.array([o.radius_m for o in others])
    return Matched(*matched_centres(
        np.ascontiguousarray(me.poses, dtype=np.float64), me.pursued, radius_m,
        np.ascontiguousarray(chords, dtype=np.float64), starts, pursued, speeds / speed_mps, radii,
    ))  # fmt: skip


def robot_ranges(robots: Sequence[Neighbour], d_r_m: float, gaps_m: Array) -> Array:
    """Ranges toward ``robots``: ``d_r``, or the goal's gap ``gaps_m`` if parked."""
    parked = np.array([n.parked for n in robots], bool)
    return np.where(parked, np.clip(gaps_m, 0.0, d_r_m), d_r_m)


def within_goal_gaps(ranges_m: Array, robots: Sequence[Neighbour], radii_m: Array, goal: Array,
                     radius_m: float) -> Array:  # fmt: skip
    """``ranges_m`` toward ``robots`` (of ``radii_m``), none more than the clearance between my
    goal and the robot's (its chord's last way pose): with every robot home, no pair may be in
    range."""
    ends = np.array([n.chord[-1] for n in robots], float).reshape(-1, 2)
    goal_gaps = np.linalg.norm(ends - goal, axis=1) - radius_m - radii_m
    return np.minimum(ranges_m, np.maximum(goal_gaps, 0.0))


def route_gaps(route: Array, centres: Array, radius_m: float, radii_m: Array) -> Array:
    """Clearance of a robot of ``radius_m`` moving along ``route`` (P, 2) from discs (K,)."""
    if route.shape[0] < 2:
        d = np.linalg.norm(centres - route[0], axis=1)
    else:
        closest = closest_on_segments(centres, route[:-1], route[1:])
        d = np.linalg.norm(closest - centres[:, None], axis=2).min(axis=1)
    return np.asarray(d - radius_m - radii_m)


def planar_field(near: Surroundings, chord: Chord, goal: Array, radius_m: float, speed_mps: float,
                 static_ranges_m: Array, route: Array | None = None) -> ObstacleField:  # fmt: skip
    """The field of a planar chord: robots (present or predicted), static discs, polygons and
    walls, with the ranges of the module docstring."""
    world, robots = near.world, near.robots
    radii = np.array([n.radius_m for n in robots], float)
    moving = None
    if near.repulsion == "predicted" and robots:
        # A robot whose matched centres all stay beyond the range, however far this sampling
        # time's updates move the way poses, exerts no force on them: it is left out (so the
        # field is the same whichever superset of robots the spatial index hands over).
        moving, legs, clearances = all_predicted_centres(chord, speed_mps, radius_m, robots)
        keep = clearances < near.d_r_m + near.travel_m
        robots, moving = tuple(n for n, k in zip(robots, keep, strict=True) if k), moving[:, keep]
        radii, legs = radii[keep], legs[:, keep]
        headings = unit_given(legs, norms(legs, keepdims=True), np.zeros(2))  # zero at a goal
    present = np.array([n.position for n in robots], float).reshape(-1, 2)
    disc_headings = None
    if moving is not None and robots:
        fixed = np.broadcast_to(
            world.circle_centres, (moving.shape[0], *world.circle_centres.shape)
        )
        centres = np.concatenate([moving, fixed], axis=1)
        disc_headings = (
            np.concatenate([headings, np.zeros(fixed.shape)], axis=1) if fixed.size else headings
        )
    else:
        centres = np.concatenate([present, world.circle_centres])
    gaps = np.linalg.norm(present - goal, axis=1) - radius_m - radii
    if route is not None and robots:
        gaps = np.minimum(gaps, route_gaps(route, present, radius_m, radii))
    return ObstacleField(
        disc_centres=centres,
        disc_headings=disc_headings,
        disc_radii_m=np.concatenate([radii, world.circle_radii_m]),
        polygons=world.polygons,
        polygon_stack=world.polygon_stack,
        bounds=world.bounds,
        ranges_m=np.concatenate(
            [
                within_goal_gaps(
                    robot_ranges(robots, near.d_r_m, gaps), robots, radii, goal, radius_m
                ),
                static_ranges_m,
            ]
        ),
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
