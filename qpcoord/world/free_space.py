"""Whether a robot's goal can be reached past the static obstacles at all (a scenario check).

The free space of a disc of radius ``r`` is the world's box shrunk by ``r``, less every static
obstacle grown by ``r`` (shapely buffers); a goal in another connected piece than the start is
walled off. The buffers' polygons are inscribed in the grown shapes, so this free space is a
little larger than the true one and a goal counts as walled off only where no way exists (the
guidance's free space, :mod:`qpcoord.planning.guidance`, errs the other way: it keeps a margin
and circumscribes, since its paths must be followed).
"""

from __future__ import annotations

import shapely
from shapely.geometry import Point, Polygon, box
from shapely.ops import unary_union

from qpcoord.geometry import Array
from qpcoord.world.static import StaticWorld

#: Distance within which a point counts as in a piece of free space (m).
TOLERANCE_M = 1e-7


def reachable_space(world: StaticWorld, radius_m: float) -> shapely.Geometry:
    """Where a disc of ``radius_m`` may stand among the static obstacles: the box shrunk by the
    radius, less the obstacles grown by it. The grown obstacles are the buffers' inscribed
    polygons, so this is a little larger than the true free space (the guidance's is smaller)."""
    xmin, ymin, xmax, ymax = (float(v) for v in world.bounds)
    r = radius_m
    grown = [
        Point(c).buffer(float(q) + r)
        for c, q in zip(world.circle_centres, world.circle_radii_m, strict=True)
    ]
    grown += [Polygon(v).buffer(r) for v in world.polygons]
    space = box(xmin + r, ymin + r, xmax - r, ymax - r)
    return space.difference(unary_union(grown)) if grown else space


def connected(space: shapely.Geometry, a: Array, b: Array) -> bool:
    """Whether ``a`` and ``b`` lie in one connected piece of ``space``
    (:func:`reachable_space`): ``False`` only where no way exists -- a gap narrower than the
    disc by less than the buffers' rounding counts as open. ``True`` where ``a`` lies in no
    piece: there is nothing to say about the way from it."""
    here, there = Point(a), Point(b)
    for piece in getattr(space, "geoms", [space]):
        if piece.distance(here) <= TOLERANCE_M:
            return bool(piece.distance(there) <= TOLERANCE_M)
    return True
