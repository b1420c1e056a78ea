"""The elastic chord q^0 ... q^(M+1) of one robot and the way-pose bookkeeping of paper Sect. 3.

``q^0`` is the anchor, ``q^(M+1)`` the goal, and the M interior way poses move under the chord
update. How the anchor and the passed way poses are treated is the *modification*:

* ``basic`` (Sect. 3.1): the anchor stays at the initial pose; the robot pursues the way poses in
  sequence and every interior way pose keeps moving, passed ones included (the source of the
  jerky motion of Fig. 3 and Fig. 7).
* ``first`` (Sect. 3.2): the anchor is reset to the present pose every sampling time and the robot
  always pursues ``q^1``; M stays constant, so the spacing narrows as the goal nears. Way poses
  are never left behind, which gives "resuming motion" when an intruder pushes them away from a
  robot already at its goal.
* ``second`` (Sect. 3.2): the anchor stays fixed and way poses already passed are frozen.

**Pinned way poses.** A chord laid along a guidance path keeps some of its corners
(:meth:`~qpcoord.planning.guidance.Guidance.pins`) as way poses that no update moves and that
``first``'s resampling keeps, until the robot passes them. Between two of them the chord relaxes
to a segment that lies in free space. Without them a chord wrapped round the end of a thin wall
slides across it: the elastic force pulls its way poses straight, Eq. 3 acts on way poses only,
not on the legs between them, and every resampling cuts the corner a little more.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from qpcoord.geometry import Array, Mask, resample, resample_through


class Modification(str, Enum):
    BASIC = "basic"
    FIRST = "first"
    SECOND = "second"


@dataclass
class Chord:
    """Way poses of one robot, planar positions (M+2, 2), the index it pursues, and which way
    poses are pinned (M+2,) (none by default; see the module docstring)."""

    poses: Array
    modification: Modification
    pursued: int = 1
    pinned: Mask = field(default_factory=lambda: np.zeros(0, bool))

    def __post_init__(self) -> None:
        if self.pinned.shape != (self.poses.shape[0],):
            self.pinned = np.zeros(self.poses.shape[0], bool)

    @classmethod
    def straight(
        cls, start: Array, goal: Array, way_poses: int, modification: Modification
    ) -> Chord:
        """The initial chord: M interior way poses evenly spaced on the start-goal segment."""
        s = np.linspace(0.0, 1.0, way_poses + 2)[:, None]
        poses = (1.0 - s) * np.asarray(start, float)[None] + s * np.asarray(goal, float)[None]
        return cls(poses=poses, modification=modification)

    @property
    def way_poses(self) -> int:
        """M, the number of interior way poses."""
        return int(self.poses.shape[0] - 2)

    @property
    def goal(self) -> Array:
        return np.asarray(self.poses[-1])

    def movable(self) -> Mask:
        """Boolean mask (M+2,) of the way poses the update may move (never a pinned one)."""
        mask = np.zeros(self.poses.shape[0], dtype=bool)
        first_movable = self.pursued if self.modification is Modification.SECOND else 1
        mask[first_movable:-1] = True
        return np.asarray(mask & ~self.pinned)

    def path_from(self, position: Array) -> Array:
        """The polyline the robot follows: its position, the pursued way pose, ..., the goal."""
        return np.vstack([np.asarray(position, float)[None], self.poses[self.pursued :]])

    def mark_passed(self, position: Array, reach_m: float) -> None:
        """Advance the pursued index over the way poses the robot has reached or gone beyond.

        A way pose counts as passed when the robot is within ``reach_m`` of it, or beyond the
        plane through it normal to the chord's direction there (a robot pushed sideways by
        its tracking law still passes it).
        """
        p = np.asarray(position, float)
        last = self.poses.shape[0] - 1
        while self.pursued < last:
            q = self.poses[self.pursued]
            tangent = self.poses[self.pursued + 1] - self.poses[self.pursued - 1]
            if np.linalg.norm(p - q) <= reach_m or float(np.dot(p - q, tangent)) > 0.0:
                self.pursued += 1
            else:
                break

    def reanchor(self, position: Array, reach_m: float) -> None:
        """First modification: the anchor becomes the present pose, passed way poses are
        dropped, and the remaining chord is resampled to M evenly spaced interior way poses
        (evenly between the pinned ones, which stay).
        """
        self.pursued = 1
        self.mark_passed(position, reach_m)
        path, n = self.path_from(position), self.poses.shape[0]
        if self.pinned.any():
            keep = np.concatenate([[False], self.pinned[self.pursued :]])
            self.poses, self.pinned = resample_through(path, keep, n)
        else:
            self.poses = resample(path, n)
        self.pursued = 1
