"""What a level's NLP is given: settings, references, and obstacles as time-indexed slots."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from qpcoord.geometry import Array, Index, closest_on_segments, points_at_arc_lengths
from qpcoord.world.polygon_clearance import polygon_clearance, stacked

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
    #: Disc, edge and piece slots of a planner to start with; doubled when more are in reach,
    #: up to the maxima (beyond them the farthest are left out and counted).
    obstacle_slots: int = 8
    edge_slots: int = 0
    piece_slots: int = 0
    max_obstacle_slots: int = 64
    max_edge_slots: int = 64
    max_piece_slots: int = 64
    #: A world of up to this many polygons is kept clear of by the exact distance to their
    #: edges (one non-smooth row per edge, knot and base); one of more, as a warehouse's racks,
    #: by half-planes of their convex pieces (one linear row per piece: planning.nlp).
    max_exact_polygons: int = 8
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
    """Obstacles of one solve: discs on trajectories (K, N+1, 2) with radii (K,); the static
    world's polygons as segments (E, 2, 2), their edges (what a large level's SCP linearises);
    and as convex *pieces* (what a level's NLP keeps its knots behind, :func:`convex_pieces`),
    stacked (:func:`~qpcoord.world.polygon_clearance.stacked`)."""

    paths: Array
    radii_m: Array
    edges: Array = field(default_factory=lambda: np.zeros((0, 2, 2)))
    pieces: tuple[Array, ...] = ()

    @classmethod
    def empty(cls, knots: int) -> Obstacles:
        return cls(np.zeros((0, knots + 1, 2)), np.zeros(0))

    @cached_property
    def piece_stack(self) -> tuple[Array, Index]:
        """The pieces stacked for the compiled clearance pass."""
        return stacked(self.pieces)

    def piece_clearance(self, points: Array) -> tuple[Array, Array]:
        """Signed distance (M, P) of ``points`` (M, 2) from every piece, and the unit normals
        (M, P, 2) along which it grows."""
        vertices, offsets = self.piece_stack
        return polygon_clearance(np.ascontiguousarray(points, float), vertices, offsets, 0.0)

    def reachable(
        self, starts: Array, travel_m: Array, extra_m: Array
    ) -> tuple[Array, Array, Array]:
        r"""How far inside reach every disc, edge and piece comes: (K,), (E,) and (P,),
        positive when within reach.

        Robot ``i`` starts at ``starts[i]`` and moves at most ``travel_m[i] * n / N`` by knot
        ``n`` (its top speed times the time elapsed); it can meet disc ``k`` only if
        :math:`|o_{kn} - x_i| - r_k - e_i \le \text{travel}_i\, n / N` at some knot, and an
        edge or a piece only if its distance from :math:`x_i` less ``e_i`` (radius plus margin)
        is at most ``travel_i``. Anything else cannot bind within the horizon.
        """
        disc = self._disc_depths(starts, travel_m, extra_m)
        edge = self._edge_depths(starts, travel_m, extra_m)
        piece = self._piece_depths(starts, travel_m, extra_m)
        return (disc.max(axis=1, initial=-np.inf), edge.max(axis=1, initial=-np.inf),
                piece.max(axis=1, initial=-np.inf))  # fmt: skip

    def reach_by_robot(
        self, starts: Array, travel_m: Array, extra_m: Array
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Which discs (K, R) and edges (E, R) are within reach of which robot (see
        :meth:`reachable`)."""
        disc = self._disc_depths(starts, travel_m, extra_m)
        return disc >= 0, self._edge_depths(starts, travel_m, extra_m) >= 0

    def _edge_depths(self, starts: Array, travel_m: Array, extra_m: Array) -> Array:
        """How far inside each robot's reach every edge comes: (E, R)."""
        closest = closest_on_segments(starts, self.edges[:, 0], self.edges[:, 1])  # (R, E, 2)
        edge_gap = np.linalg.norm(starts[:, None] - closest, axis=-1).T  # (E, R)
        return np.asarray(travel_m[None] - (edge_gap - extra_m[None]))

    def _disc_depths(self, starts: Array, travel_m: Array, extra_m: Array) -> Array:
        """How far inside each robot's reach every disc comes: (K, R)."""
        knots = self.paths.shape[1] - 1
        fraction = np.arange(knots + 1) / max(knots, 1)
        gap = np.linalg.norm(self.paths[:, None] - starts[None, :, None], axis=-1)  # (K, R, N+1)
        disc = travel_m[None, :, None] * fraction - (gap - self.radii_m[:, None, None]
                                                    - extra_m[None, :, None])  # fmt: skip
        return np.asarray(disc.max(axis=2, initial=-np.inf))

    def _piece_depths(self, starts: Array, travel_m: Array, extra_m: Array) -> Array:
        """How far inside each robot's reach every piece comes: (P, R)."""
        if not self.pieces:
            return np.zeros((0, starts.shape[0]))
        gap, _ = self.piece_clearance(starts)  # (R, P)
        return np.asarray((travel_m[:, None] - (gap - extra_m[:, None])).T)

    def within_reach(
        self,
        starts: Array,
        travel_m: Array,
        extra_m: Array,
        max_slots: int,
        max_edges: int,
        max_pieces: int,
    ) -> tuple[Obstacles, int]:
        """The discs and the pieces -- or without pieces, the edges -- within reach (see
        :meth:`reachable`), the deepest first, at most ``max_slots``, ``max_edges`` and
        ``max_pieces``; and how many within reach did not fit."""
        disc = self._disc_depths(starts, travel_m, extra_m).max(axis=1, initial=-np.inf)
        piece = self._piece_depths(starts, travel_m, extra_m).max(axis=1, initial=-np.inf)
        edge = (
            np.full(0, -np.inf) if self.pieces
            else self._edge_depths(starts, travel_m, extra_m).max(axis=1, initial=-np.inf)
        )  # fmt: skip
        discs = np.argsort(-disc, kind="stable")[: int(np.count_nonzero(disc >= 0))]
        edges = np.argsort(-edge, kind="stable")[: int(np.count_nonzero(edge >= 0))]
        pieces = np.argsort(-piece, kind="stable")[: int(np.count_nonzero(piece >= 0))]
        dropped = (max(discs.size - max_slots, 0) + max(edges.size - max_edges, 0)
                   + max(pieces.size - max_pieces, 0))  # fmt: skip
        discs, edges = np.sort(discs[:max_slots]), np.sort(edges[:max_edges])
        pieces = np.sort(pieces[:max_pieces])
        kept = Obstacles(self.paths[discs], self.radii_m[discs], self.edges[edges],
                         tuple(self.pieces[k] for k in pieces))  # fmt: skip
        return kept, dropped

    def padded(self, slots: int, edge_slots: int) -> Obstacles:
        """These obstacles in ``slots`` disc and ``edge_slots`` edge slots, the unused ones far
        away (every padding disc and edge apart from the others). Unused piece slots are
        planes no knot can reach (:meth:`planes`)."""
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
            self.pieces,
        )

    def planes(self, guesses: Array, piece_slots: int) -> Array:
        r"""For each base ``i``, knot ``k`` of its guess ``g_{ik}`` (``guesses`` (R, N+1, 2))
        and piece slot ``j``, the half-plane the knot is kept in: ``(n_x, n_y, c)`` with
        :math:`n \cdot p - c \ge 0` the points no nearer the piece's side than the plane
        (R, N+1, slots, 3).

        ``n`` is the unit normal from the piece's point ``q`` closest to ``g`` (out of the
        piece if ``g`` lies inside), and ``c = n . q = n . g - d``, ``d`` the signed distance
        of ``g``: the plane through ``q`` normal to ``n`` supports the convex piece, which lies
        wholly behind it, so :math:`n \cdot p - c \ge r` keeps a disc of radius ``r`` at
        ``p`` off the piece, and the guess itself is ``d`` in front of it. Slots beyond the
        pieces hold ``x \ge -FAR_M``, which no knot comes near.
        """
        R, M = guesses.shape[0], guesses.shape[1]
        out = np.zeros((R, M, piece_slots, 3))
        out[..., 0] = 1.0
        out[..., 2] = -FAR_M
        if self.pieces:
            flat = guesses.reshape(-1, 2)
            d, n = self.piece_clearance(flat)  # (R*M, P)
            self._on_boundary(flat, d, n)
            c = np.einsum("mpd,md->mp", n, flat) - d
            P = len(self.pieces)
            out[:, :, :P, :2] = n.reshape(R, M, P, 2)
            out[:, :, :P, 2] = c.reshape(R, M, P)
        return out

    def _on_boundary(self, points: Array, d: Array, n: Array) -> None:
        """Normals (in ``n``, in place) for the points on a piece's boundary, where the
        closest point is the point itself and gives no direction: a polygon's from a point
        ``ON_BOUNDARY_M`` outward (away from its centroid, outside a convex piece), a
        segment's its left normal (either side of a segment's line supports it)."""
        for m, j in zip(*np.nonzero(np.abs(d) <= ON_BOUNDARY_M), strict=True):
            piece = self.pieces[j]
            if piece.shape[0] == 2:
                along = piece[1] - piece[0]
                n[m, j] = np.array([-along[1], along[0]]) / np.linalg.norm(along)
                continue
            away = points[m] - piece.mean(axis=0)
            nudged = points[m] + 1e3 * ON_BOUNDARY_M * away / np.linalg.norm(away)
            vertices, offsets = stacked((piece,))
            _, normal = polygon_clearance(nudged[None], vertices, offsets, 0.0)
            n[m, j] = normal[0, 0]


#: A guess within this of a piece's boundary takes its normal from a point just outside (m).
ON_BOUNDARY_M = 1e-9


def convex_pieces(polygons: tuple[Array, ...]) -> tuple[Array, ...]:
    """Convex pieces whose union is the polygons' boundary region: a convex polygon whole, a
    non-convex one as its edges (each a two-vertex piece, a segment, which is convex too: a
    disc kept off every edge and outside is kept off the polygon)."""
    from shapely.geometry import Polygon

    pieces: list[Array] = []
    for vertices in polygons:
        shape = Polygon(vertices)
        if shape.convex_hull.area - shape.area <= 1e-9 * max(shape.area, 1.0):
            pieces.append(np.asarray(vertices, float))
        else:
            ends = np.roll(vertices, -1, axis=0)
            pieces.extend(
                np.stack([a, b]).astype(float) for a, b in zip(vertices, ends, strict=True)
            )
    return tuple(pieces)
