"""Who a robot's chord update must see: the priority rule, and a spatial filter for reach.

A robot avoids every robot of higher priority and every robot of its own (the highest level
ignores the others), as they stood at the start of the sampling time (:class:`Snapshot`), so
robots of equal priority are treated alike whatever their order in the file. Only robots that
can be within reach enter the update; any other robot exerts no force on the chord, so the
result is the one with every robot:

* ``repulsion: current``: a KD-tree of the present poses returns the robots that some way pose
  of the chord has within ``d_r + r_i + r_max`` plus how far the way poses can move in this
  sampling time's updates (:func:`robots_in_reach`), at a cost per robot that does not grow with
  their number;
* ``predicted``: a robot is repelled from points of the other's chord, after the other's update
  if it ranks higher. Each chord (with the robot's present position) has a bounding circle,
  renewed once the robot has updated; a robot enters when the two circles come within the range
  plus the travel (:func:`circles_in_reach`, one vector operation over the robots), and the field
  keeps the ones whose matched centres do (:func:`~qpcoord.agents.fields.planar_field`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from qpcoord.agents.protocol import Agent, Neighbour, Surroundings
from qpcoord.geometry import Array, norms
from qpcoord.world.obstacles3d import ObstacleField3D
from qpcoord.world.static import StaticWorld


def robots_in_reach(
    way_poses: Array, reach_m: float, tree: cKDTree, owner: NDArray[np.int_]
) -> set[int]:
    """The robots owning a point of ``tree`` within ``reach_m`` of some way pose.

    ``tree`` holds the points other robots repel from (their present poses) and ``owner`` the
    robot of each point.
    """
    hits = tree.query_ball_point(way_poses, reach_m, return_sorted=False)
    found = [np.asarray(near, dtype=np.intp) for near in hits if near]
    if not found:
        return set()
    return set(np.unique(owner[np.concatenate(found)]).tolist())


def bounding_circle(points: Array) -> tuple[Array, float]:
    """A circle (centre, radius) holding ``points`` (P, 2): the centre of their bounding box."""
    return _circle_about_box(np.ascontiguousarray(points, dtype=np.float64), _NO_POINT, False)


def chord_circle(chord: Array, position: Array) -> tuple[Array, float]:
    """:func:`bounding_circle` of a chord (P, 2) with its robot's position (2,)."""
    return _circle_about_box(
        np.ascontiguousarray(chord, dtype=np.float64), np.asarray(position, np.float64), True
    )


#: The position :func:`_circle_about_box` is handed when there is none.
_NO_POINT = np.zeros(2)


@njit(cache=True)
def _circle_about_box(points: Array, extra: Array, with_extra: bool) -> tuple[Array, float]:
    """The centre ``(min + max) / 2`` of the bounding box of ``points`` (and ``extra``) and the
    largest distance from it: numpy's values bit for bit (minima, maxima and the largest are
    exact in any order), compiled because every robot's circle is renewed after its update."""
    lo = points[0].copy() if points.shape[0] else extra.copy()
    hi = lo.copy()
    for i in range(points.shape[0]):
        for a in range(2):
            lo[a] = min(lo[a], points[i, a])
            hi[a] = max(hi[a], points[i, a])
    if with_extra:
        for a in range(2):
            lo[a] = min(lo[a], extra[a])
            hi[a] = max(hi[a], extra[a])
    centre = 0.5 * (lo + hi)
    radius = 0.0
    for i in range(points.shape[0] + (1 if with_extra else 0)):
        x, y = (points[i, 0], points[i, 1]) if i < points.shape[0] else (extra[0], extra[1])
        dx, dy = x - centre[0], y - centre[1]
        radius = max(radius, np.sqrt(dx * dx + dy * dy))
    return centre, radius


def bounding_circles(chords: Sequence[Array], positions: Array) -> tuple[Array, Array]:
    """:func:`chord_circle` of each robot: centres (N, 2), radii (N,)."""
    circles = [chord_circle(c, p) for c, p in zip(chords, positions, strict=True)]
    return np.array([c for c, _ in circles]).reshape(-1, 2), np.array([r for _, r in circles])


def circles_in_reach(centre: Array, radius_m: float, centres: Array, radii_m: Array,
                     reach_m: Array) -> NDArray[np.intp]:  # fmt: skip
    """The circles (K, 2), (K,) that come within ``reach_m`` (K,) of the circle ``centre``,
    ``radius_m``."""
    gap = norms(centres - centre) - radii_m - radius_m
    return np.flatnonzero(gap < reach_m)


@dataclass(frozen=True)
class Snapshot:
    """Every robot at the start of a sampling time: positions, whether parked, chords."""

    positions: Array
    parked: Array
    chords: tuple[Array, ...]
    pursued: tuple[int, ...]

    @classmethod
    def take(cls, agents: Sequence[Agent], dt_s: float) -> Snapshot:
        return cls(
            positions=np.array([a.state.position for a in agents]),
            parked=np.array([a.settled(dt_s) for a in agents]),
            chords=tuple(a.base_chord.copy() for a in agents),
            pursued=tuple(a.chord.pursued for a in agents),
        )


@dataclass
class NeighbourIndex:
    """Hands each robot its :class:`Surroundings` for one sampling time."""

    agents: Sequence[Agent]
    snapshot: Snapshot
    world: StaticWorld
    world_3d: ObstacleField3D
    repulsion: str
    d_r_m: float
    travel_m: float
    spatial_index: bool = True

    def __post_init__(self) -> None:
        # Arrays for the vector tests over all robots; Python lists for one robot's numbers
        # (indexing a list costs less than making a numpy scalar).
        priorities = [a.priority for a in self.agents]
        radii = [a.model.radius_m for a in self.agents]
        self._priorities, self._radii = np.array(priorities), np.array(radii)
        self._lists = (
            priorities, radii, [a.model.height_m for a in self.agents],
            [a.model.v_max_mps for a in self.agents],
            np.asarray(self.snapshot.parked, bool).tolist(),
        )  # fmt: skip
        #: Robots handed their surroundings whose update may since have moved their chords.
        self._handed: list[int] = []
        snap = self.snapshot
        if self.repulsion == "predicted":
            # A peer repels from its chord as the snapshot holds it, a robot of higher priority
            # from its chord after its update: a circle for each, around it and the position.
            self._snap_centres, self._snap_radii = bounding_circles(snap.chords, snap.positions)
            chords = [a.base_chord for a in self.agents]
            self._centres, self._circle_radii = bounding_circles(chords, snap.positions)
        else:
            self._tree, self._owner = cKDTree(snap.positions), np.arange(len(self.agents))

    def _renew_circle(self, j: int) -> None:
        self._centres[j], self._circle_radii[j] = chord_circle(
            self.agents[j].base_chord, self.snapshot.positions[j]
        )

    def _near(self, i: int) -> Iterable[int]:
        if not self.spatial_index:
            return range(len(self.agents))
        points, radius = self.agents[i].reach_points()
        if self.repulsion != "predicted":
            reach = self.d_r_m + radius + float(self._radii.max()) + self.travel_m
            return robots_in_reach(points, reach, self._tree, self._owner)
        for j in self._handed:
            self._renew_circle(j)
        self._handed.clear()
        higher = self._priorities < self._priorities[i]
        centres = np.where(higher[:, None], self._centres, self._snap_centres)
        radii = np.where(higher, self._circle_radii, self._snap_radii)
        centre, spread = bounding_circle(points)
        reaches = self.d_r_m + self.travel_m + radius + self._radii
        return circles_in_reach(centre, spread, centres, radii, reaches).tolist()

    def around(self, i: int) -> Surroundings:
        """What robot ``i`` must avoid now (robots of higher levels already updated: every
        robot is handed its surroundings after the ones handed out before it have updated)."""
        priorities, radii, heights, speeds, parked = self._lists
        mine = priorities[i]
        others = sorted(j for j in self._near(i) if j != i and priorities[j] <= mine)
        snap = self.snapshot
        robots = []
        for j in others:
            higher = priorities[j] < mine
            chord = self.agents[j].base_chord if higher else snap.chords[j]
            pursued = self.agents[j].chord.pursued if higher else snap.pursued[j]
            robots.append(
                Neighbour(snap.positions[j], radii[j], heights[j], parked[j], chord, pursued,
                          speeds[j])
            )  # fmt: skip
        if self.repulsion == "predicted":
            self._handed.append(i)
        return Surroundings(
            tuple(robots), self.world, self.world_3d, self.repulsion, self.d_r_m, self.travel_m
        )
