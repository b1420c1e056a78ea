"""Guidance: the shortest path among the static obstacles, for a chord to start from.

Elastic chords are local; a straight initial chord across a post is a trap in which Eq. 2 and
Eq. 3 balance (the paper: a potential field "requires some additional means to avoid traps").
A chord that starts along the shortest collision-free path is in the right homotopy class, and
the elastic and repulsive forces then do what the paper describes.

The free space is the world's box shrunk by the robot's radius, less every static obstacle grown
by the radius plus ``margin_m`` (shapely buffers; a circle's polygon circumscribes the grown disc,
so the free space never includes a point too close to it). The shortest path in it runs on the
visibility graph -- start, goal and the grown obstacles' corners, linked where the segment lies in
free space -- searched by networkx (A*, Euclidean heuristic). Where the straight segment is free
the path is that segment, so scenes without obstacles in the way keep their straight chords.
A start or goal within the margin of an obstacle is linked through the margin, but never closer to
an obstacle than it stands: a robot standing in a gap narrower than the margin asks for is sent
back out the way it came, not through the gap's neck. An end that reaches no corner that way (a
robot pressed against a long wall, far from its ends) steps out to the nearest point of the free
space first.

The corners and which of them see each other depend on the world and the radius alone: they are
computed once per guidance, and :meth:`Guidance.shared` hands every robot of one radius in one
world the same guidance, so that a query tests only the lines from its ends (a warehouse's racks
have some two hundred corners: twenty thousand corner pairs, against four hundred lines from the
ends). The graph is built in the same order either way, so the path is the same.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import nearest_points, unary_union

from qpcoord.geometry import Array, Mask, resample_through
from qpcoord.world.static import StaticWorld

#: Segments of a quarter circle in a grown disc's polygon.
QUAD_SEGMENTS = 4
#: Clearance kept beyond the robot's radius (m).
GUIDANCE_MARGIN_M = 0.1
#: How much closer than it stands a path may pass an obstacle near one of its ends (m).
CLEARANCE_SLACK_M = 1e-3
#: Rounding tolerance of the free space (m).
TOLERANCE_M = 1e-7
#: How far into the margin a chord's leg between two pinned way poses may cut (m).
PIN_CUT_M = GUIDANCE_MARGIN_M / 2
#: Shared guidances kept (:meth:`Guidance.shared`), most recently used last.
SHARED_KEPT = 32
_SHARED: OrderedDict[tuple[str, float, float], Guidance] = OrderedDict()


def world_key(world: StaticWorld) -> str:
    """A digest of everything a guidance is built from: the static obstacles and walls."""
    digest = hashlib.sha256()
    for part in (world.circle_centres, world.circle_radii_m, world.bounds, *world.polygons):
        array = np.ascontiguousarray(part, float)
        digest.update(str(array.shape).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class Guidance:
    """Shortest paths for a robot of ``radius_m`` in ``world``."""

    world: StaticWorld
    radius_m: float
    margin_m: float = GUIDANCE_MARGIN_M

    @classmethod
    def shared(
        cls, world: StaticWorld, radius_m: float, margin_m: float = GUIDANCE_MARGIN_M
    ) -> Guidance:
        """The guidance for ``radius_m`` in ``world``, one per world content and radius in a
        process (the least recently used beyond :data:`SHARED_KEPT` are let go): its free
        space and corner graph are built once for every robot of that radius and every query.
        """
        key = (world_key(world), float(radius_m), float(margin_m))
        found = _SHARED.get(key)
        if found is None:
            found = _SHARED[key] = cls(world, float(radius_m), float(margin_m))
            while len(_SHARED) > SHARED_KEPT:
                _SHARED.popitem(last=False)
        _SHARED.move_to_end(key)
        return found

    def _grown(self, extra_m: float) -> shapely.Geometry:
        grow = self.radius_m + extra_m
        # A buffer's vertices lie on the grown circle; scale so its edges do instead.
        scale = 1.0 / np.cos(np.pi / (4 * QUAD_SEGMENTS))
        shapes = [
            Point(c).buffer((r + grow) * scale, quad_segs=QUAD_SEGMENTS)
            for c, r in zip(self.world.circle_centres, self.world.circle_radii_m, strict=True)
        ]
        shapes += [
            Polygon(v).buffer(grow * scale, quad_segs=QUAD_SEGMENTS) for v in self.world.polygons
        ]
        return unary_union(shapes) if shapes else Polygon()

    @cached_property
    def obstacles(self) -> shapely.Geometry:
        return self._grown(self.margin_m)

    @cached_property
    def free(self) -> shapely.Geometry:
        """Free space, closed, grown by a rounding tolerance (corners lie on its boundary)."""
        xmin, ymin, xmax, ymax = (float(b) for b in self.world.bounds)
        r = self.radius_m
        space = box(xmin + r, ymin + r, xmax - r, ymax - r).difference(self.obstacles)
        free = space.buffer(TOLERANCE_M)
        shapely.prepare(free)  # every query of a route asks it whether it covers a line
        return free

    @cached_property
    def corners(self) -> Array:
        """The grown obstacles' corners that lie in free space: (K, 2)."""
        geoms = getattr(self.obstacles, "geoms", [self.obstacles])
        points = [np.asarray(g.exterior.coords)[:-1] for g in geoms if not g.is_empty]
        if not points:
            return np.zeros((0, 2))
        corners = np.concatenate(points)
        return np.asarray(corners[shapely.covers(self.free, shapely.points(corners))])

    @cached_property
    def _corner_edges(self) -> list[tuple[int, int, float]]:
        """The visibility graph's edges between corners ``(i, j, length)``, ``i < j`` in the
        order :meth:`_search` adds them (corner indices from 0)."""
        corners = self.corners
        pairs = [(i, j) for i in range(len(corners)) for j in range(i + 1, len(corners))]
        if not pairs:
            return []
        lines = shapely.linestrings([[corners[i], corners[j]] for i, j in pairs])
        visible = shapely.covers(self.free, lines)
        return [
            (i, j, float(np.linalg.norm(corners[i] - corners[j])))
            for (i, j), ok in zip(pairs, visible, strict=True)
            if ok
        ]

    def _visible(self, a: Array, b: Array, free: shapely.Geometry) -> bool:
        return bool(free.covers(LineString([a, b])))

    def path(self, start: Array, goal: Array) -> Array:
        """The shortest path (P, 2) from ``start`` to ``goal``; the straight segment if it is
        free or if no path exists."""
        path = self.route(start, goal)
        return path if path is not None else np.stack([start, goal]).astype(float)

    def route(self, start: Array, goal: Array) -> Array | None:
        """The shortest path (P, 2) from ``start`` to ``goal``, ``None`` if there is none."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        straight = np.stack([start, goal])
        free = self.free
        if free.is_empty or self._visible(start, goal, free):
            return straight
        # The ends may sit inside the margin (a valid start near a post): link them through
        # it, no closer to an obstacle than they stand.
        loose = free.union(self._ends_region(start, goal))
        shapely.prepare(loose)  # asked whether it covers each line from an end
        found = self._search([start, goal], free, loose)
        if found is None and (exits := self._exits(start, goal)):
            # An end in the margin that reaches no corner (a robot pressed against a long
            # wall) steps out to the free space first.
            found = self._search([start, goal, *exits], free, loose)
        return found

    def _search(
        self, heads: list[Array], free: shapely.Geometry, loose: shapely.Geometry
    ) -> Array | None:
        """A* from the first of ``heads`` to the second on the visibility graph of ``heads``
        and the corners: edges in ``free``, or in ``loose`` for those at an end (the first
        two). The corners' edges among themselves are :attr:`_corner_edges`."""
        nodes = [*heads, *self.corners]
        m = len(heads)
        graph = nx.Graph()
        pairs = [(i, j) for i in range(m) for j in range(i + 1, len(nodes))]
        lines = shapely.linestrings([[nodes[i], nodes[j]] for i, j in pairs])
        from_ends = np.array([i < 2 for i, _ in pairs])
        visible = np.empty(len(pairs), bool)
        visible[from_ends] = shapely.covers(loose, lines[from_ends])
        visible[~from_ends] = shapely.covers(free, lines[~from_ends])
        for (i, j), ok in zip(pairs, visible, strict=True):
            if ok:
                graph.add_edge(i, j, weight=float(np.linalg.norm(nodes[i] - nodes[j])))
        graph.add_weighted_edges_from((i + m, j + m, w) for i, j, w in self._corner_edges)
        if 0 not in graph or 1 not in graph:
            return None
        try:
            route = nx.astar_path(
                graph, 0, 1,
                heuristic=lambda u, v: float(np.linalg.norm(nodes[u] - nodes[v])),
                weight="weight",
            )  # fmt: skip
        except nx.NetworkXNoPath:
            return None
        return np.array([nodes[k] for k in route])

    def _exits(self, start: Array, goal: Array) -> list[Array]:
        """For each end within the margin, the nearest point of the free space: where the way
        out of the margin meets it. An end along a wall far from any corner sees no corner (its
        region reaches only ``4 margin`` into the free space) and had no path without it; the
        exits join the graph only then, as the corners alone give every other path.
        """
        exits = []
        for end in (start, goal):
            point = Point(end)
            if not self.free.covers(point):
                exits.append(np.asarray(nearest_points(self.free, point)[0].coords[0]))
        return exits

    def _ends_region(self, start: Array, goal: Array) -> shapely.Geometry:
        """Around each end within the margin, the points no closer to the obstacles (grown by
        the radius) than the end itself: a path may leave or reach an end inside the margin,
        but not pass closer than it stands. A robot in a gap narrower than the margin asks for
        backs out of it rather than being sent through its neck."""
        reach = 4 * (self.margin_m + 1e-3)
        ends = [p for p in (Point(start), Point(goal)) if not self.free.covers(p)]
        if not ends:
            return Polygon()
        bare = self._bare
        regions = []
        for point in ends:
            clearance = min(self.margin_m, float(bare.distance(point))) - CLEARANCE_SLACK_M
            disc = point.buffer(reach)
            # The obstacles within reach, grown by the end's clearance (clipped first: the
            # clip's own edges grow no nearer to the end than ``reach``).
            near = bare.intersection(point.buffer(reach + self.margin_m))
            if clearance > 0.0:
                near = near.buffer(clearance, quad_segs=QUAD_SEGMENTS)
            regions.append(disc.difference(near))
        return unary_union(regions)

    def pins(self, path: Array) -> Mask:
        """Which interior vertices of ``path`` (P, 2) a chord laid along it keeps as pinned way
        poses (:class:`~qpcoord.chords.chord.Chord`): from its start, and then from each pin,
        the farthest vertex whose straight segment from there keeps its clearance, that is comes
        no closer to the obstacles (grown by the radius) than ``PIN_CUT_M`` or than its nearer
        end stands. A leg may so cut a rounded corner by up to ``margin - PIN_CUT_M`` (few pins
        round a post), and a leg from a robot pressed against a wall may run along it, but no
        leg crosses a wall. Where nothing static is in the way, none. Only the static obstacles
        count: this is about walls, not robots.
        """
        pinned = np.zeros(path.shape[0], bool)
        if path.shape[0] <= 2 or self._bare.is_empty:
            return pinned
        clearance = shapely.distance(self._bare, shapely.points(path))
        last, at = path.shape[0] - 1, 0
        while at < last:
            ahead = np.arange(at + 1, last + 1)
            lines = shapely.linestrings([[path[at], path[j]] for j in ahead])
            needed = np.minimum(PIN_CUT_M, np.minimum(clearance[at], clearance[ahead]))
            kept = shapely.distance(self._bare, lines) >= needed - CLEARANCE_SLACK_M
            seen = ahead[kept]
            at = int(seen.max()) if seen.size else at + 1
            pinned[at] = at < last
        return pinned

    @cached_property
    def _bare(self) -> shapely.Geometry:
        """The obstacles grown by the radius alone."""
        return self._grown(0.0)

    def chord_along(self, path: Array, way_poses: int) -> tuple[Array, Mask]:
        """The ``way_poses + 2`` way poses of a chord laid along ``path`` (its ends included,
        evenly spaced between its pins), and which of them are pinned."""
        return resample_through(path, self.pins(path), way_poses + 2)
