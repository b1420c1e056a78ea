"""Who a robot's chord update must see: the priority rule, and a KD-tree for reach.

A robot avoids every robot of higher priority and every robot of its own (the highest level
ignores the others), as they stood at the start of the sampling time (:class:`Snapshot`), so
robots of equal priority are treated alike whatever their order in the file. Only robots
within reach enter the update (:func:`robots_in_reach`): the KD-tree returns the robots that
some way pose of the chord has within ``d_r + r_i + r_max`` plus how far the way poses can move
in this sampling time's updates; any other robot exerts no force on the chord, so the result is
the one with every robot, at a cost per robot that does not grow with their number.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from qpcoord.agents.protocol import Agent, Neighbour, Surroundings
from qpcoord.geometry import Array
from qpcoord.world.obstacles3d import ObstacleField3D
from qpcoord.world.static import StaticWorld


def robots_in_reach(
    way_poses: Array, reach_m: float, tree: cKDTree, owner: NDArray[np.int_]
) -> set[int]:
    """The robots owning a point of ``tree`` within ``reach_m`` of some way pose.

    ``tree`` holds the points other robots repel from (present poses, or all their way poses for
    ``repulsion: predicted``) and ``owner`` the robot of each point.
    """
    hits = tree.query_ball_point(way_poses, reach_m, return_sorted=False)
    found = [np.asarray(near, dtype=np.intp) for near in hits if near]
    if not found:
        return set()
    return set(np.unique(owner[np.concatenate(found)]).tolist())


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
        self._radii = np.array([a.model.radius_m for a in self.agents])
        self._heights = np.array([a.model.height_m for a in self.agents])
        self._priorities = np.array([a.priority for a in self.agents])
        if self.repulsion == "predicted":
            points = np.concatenate([a.base_chord for a in self.agents])
            owner = np.repeat(
                np.arange(len(self.agents)), [a.base_chord.shape[0] for a in self.agents]
            )
        else:
            points, owner = self.snapshot.positions, np.arange(len(self.agents))
        self._tree, self._owner = cKDTree(points), owner

    def _near(self, i: int) -> Iterable[int]:
        if not self.spatial_index:
            return range(len(self.agents))
        points, radius = self.agents[i].reach_points()
        reach = self.d_r_m + radius + float(self._radii.max()) + self.travel_m
        return robots_in_reach(points, reach, self._tree, self._owner)

    def around(self, i: int) -> Surroundings:
        """What robot ``i`` must avoid now (robots of higher levels already updated)."""
        mine = self._priorities[i]
        others = sorted(j for j in self._near(i) if j != i and self._priorities[j] <= mine)
        snap = self.snapshot
        robots = []
        for j in others:
            higher = self._priorities[j] < mine
            chord = self.agents[j].base_chord if higher else snap.chords[j]
            pursued = self.agents[j].chord.pursued if higher else snap.pursued[j]
            radius, height = float(self._radii[j]), float(self._heights[j])
            parked = bool(snap.parked[j])
            robots.append(Neighbour(snap.positions[j], radius, height, parked, chord, pursued))
        return Surroundings(tuple(robots), self.world, self.world_3d, self.repulsion, self.d_r_m)
