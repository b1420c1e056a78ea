"""What a level's NLP is given: settings, references, and obstacles as time-indexed slots."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from qpcoord.geometry import Array, closest_on_segments, points_at_arc_lengths

#: The solvers of a level's NLP (see PlannerSettings.nlp_solver).
NlpSolver = Literal["fatrop", "ipopt"]
#: How a level of more than ``max_coupled`` bases is planned (see PlannerSettings.large_levels).
LargeLevels = Literal["sequential", "scp"]

#: A far-away position for unused obstacle slots (m).
FAR_M = 1e3


@dataclass(frozen=True)
class PlannerSettings:
    """Knobs of the base planner (see the module docstring)."""

    knots: int = 40
    margin_m: float = 0.05
    #: Disc and edge slots of a planner to start with; doubled when more are within reach,
    #: up to the maxima (beyond them the farthest are left out and counted).
    obstacle_slots: int = 8
    edge_slots: int = 0
    max_obstacle_slots: int = 64
    max_edge_slots: int = 64
    #: The reference path's speed, a fraction of the top speed (docs/planner.md, cost): the
    #: largest of 0.8, 0.9, 0.95 and 1 at which a cold SCP plan of eight bases through one
    #: centre keeps every pair apart (tests/planning/test_scp.py; at 1 it overlaps by 2 cm).
    nominal_speed_fraction: float = 0.95
    w_ref: float = 1.0
    w_goal: float = 10.0
    w_dv: float = 1.0
    w_dw: float = 0.1
    w_heading: float = 5.0
    max_iter: int = 200
    #: The solver of a level's NLP (planning.nlp): ``fatrop``, warm-started from the shifted
    #: plan, with the relaxed NLP and IPOPT as the fallbacks; or ``ipopt`` alone (on both
    #: NLPs), warm-started from the shifted primal-dual solution (kept to compare:
    #: benchmarks/base_planner.py).
    nlp_solver: NlpSolver = "fatrop"
    #: Levels with more bases than this are not planned as one NLP (``large_levels``).
    max_coupled: int = 4
    #: A larger level: ``scp``, all of them together by sequential convex programming
    #: (planning.scp); ``sequential``, each base by its own NLP in turn, around the level's
    #: other bases as planned so far (planning.levels; docs/planner.md compares the two).
    large_levels: LargeLevels = "scp"
    #: Penalty per metre of a clearance's slack in a large level's SCP (see planning.scp).
    w_slack: float = 1e3
    #: A base counts as at its goal within this (m; the scenario's ``goal_tolerance``). A large
    #: level's SCP seeds a base stuck farther than this beside its goal (planning.scp).
    goal_tolerance_m: float = 0.05


def reference_path(path: Array, speed_mps: float, step_s: float, knots: int) -> Array:
    """Points (N+1, 2) along ``path`` at ``speed * h * k`` of arc length, held at its end."""
    s: Array = speed_mps * step_s * np.arange(knots + 1, dtype=float)
    return points_at_arc_lengths(path, s)


def bucket(count: int, smallest: int, largest: int) -> int:
    """Slots for ``count`` obstacles: ``smallest`` if they fit, else doubled from at least 4
    until they do, at most ``largest`` (so a planner is rebuilt for a few sizes only)."""
    if count <= smallest:
        return smallest
    slots = max(smallest, 4)
    while slots < count and slots < largest:
        slots *= 2
    return min(slots, largest)


@dataclass(frozen=True)
class Obstacles:
    """Obstacles of one solve: discs on trajectories (K, N+1, 2) with radii (K,), and static
    segments (E, 2, 2), the edges of the world's polygons."""

    paths: Array
    radii_m: Array
    edges: Array = field(default_factory=lambda: np.zeros((0, 2, 2)))

    @classmethod
    def empty(cls, knots: int) -> Obstacles:
        return cls(np.zeros((0, knots + 1, 2)), np.zeros(0))

    def reachable(self, starts: Array, travel_m: Array, extra_m: Array) -> tuple[Array, Array]:
        r"""How far inside reach every disc and every edge comes: (K,) and (E,), positive when
        within reach.

        Robot ``i`` starts at ``starts[i]`` and moves at most ``travel_m[i] * n / N`` by knot
        ``n`` (its top speed times the time elapsed); it can meet disc ``k`` only if
        :math:`|o_{kn} - x_i| - r_k - e_i \le \text{travel}_i\, n / N` at some knot, and an
        edge only if its distance from :math:`x_i` less ``e_i`` (radius plus margin) is at most
        ``travel_i``. Anything else cannot bind within the horizon.
        """
        disc, edge = self._depths(starts, travel_m, extra_m)
        return disc.max(axis=1, initial=-np.inf), edge.max(axis=1, initial=-np.inf)

    def reach_by_robot(
        self, starts: Array, travel_m: Array, extra_m: Array
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Which discs (K, R) and edges (E, R) are within reach of which robot (see
        :meth:`reachable`)."""
        disc, edge = self._depths(starts, travel_m, extra_m)
        return disc >= 0, edge >= 0

    def _depths(self, starts: Array, travel_m: Array, extra_m: Array) -> tuple[Array, Array]:
        """How far inside each robot's reach every disc (K, R) and edge (E, R) comes."""
        knots = self.paths.shape[1] - 1
        fraction = np.arange(knots + 1) / max(knots, 1)
        gap = np.linalg.norm(self.paths[:, None] - starts[None, :, None], axis=-1)  # (K, R, N+1)
        disc = travel_m[None, :, None] * fraction - (gap - self.radii_m[:, None, None]
                                                    - extra_m[None, :, None])  # fmt: skip
        closest = closest_on_segments(starts, self.edges[:, 0], self.edges[:, 1])  # (R, E, 2)
        edge_gap = np.linalg.norm(starts[:, None] - closest, axis=-1).T  # (E, R)
        edge = travel_m[None] - (edge_gap - extra_m[None])
        return disc.max(axis=2, initial=-np.inf), edge

    def within_reach(
        self, starts: Array, travel_m: Array, extra_m: Array, max_slots: int, max_edges: int
    ) -> tuple[Obstacles, int]:
        """The discs and edges within reach (see :meth:`reachable`), the deepest first, at most
        ``max_slots`` and ``max_edges``; and how many within reach did not fit."""
        disc, edge = self.reachable(starts, travel_m, extra_m)
        discs = np.argsort(-disc, kind="stable")[: int(np.count_nonzero(disc >= 0))]
        edges = np.argsort(-edge, kind="stable")[: int(np.count_nonzero(edge >= 0))]
        dropped = max(discs.size - max_slots, 0) + max(edges.size - max_edges, 0)
        discs, edges = np.sort(discs[:max_slots]), np.sort(edges[:max_edges])
        kept = Obstacles(self.paths[discs], self.radii_m[discs], self.edges[edges])
        return kept, dropped

    def padded(self, slots: int, edge_slots: int) -> Obstacles:
        """These obstacles in ``slots`` disc and ``edge_slots`` edge slots, the unused ones far
        away (every padding disc and edge apart from the others)."""
        knots = self.paths.shape[1] - 1
        pad = slots - self.radii_m.shape[0]
        far = np.full((pad, knots + 1, 2), FAR_M) + np.arange(pad)[:, None, None] * 10.0
        pad_e = edge_slots - self.edges.shape[0]
        far_e = -np.full((pad_e, 2, 2), FAR_M) - np.arange(pad_e)[:, None, None] * 10.0
        far_e[:, 1, 0] -= 1.0
        return Obstacles(
            np.concatenate([self.paths, far]),
            np.concatenate([self.radii_m, np.zeros(pad)]),
            np.concatenate([self.edges, far_e]),
        )
