r"""What one robot must avoid during one chord update: discs (robots, circles), polygons, walls.

The clearance ``d`` of a control point of radius ``r`` from an obstacle is the distance between
their shapes -- configuration-space augmentation, the paper's "shape of other robots is augmented
to compensate for the point approximation" (Sect. 2.2): for a disc of radius ``R`` at ``c``,
``d = |p - c| - r - R``. The unit normal ``n`` points from the obstacle's closest point to the
control point, so that moving along ``n`` increases ``d`` (``n = grad_p d``).

Eq. 3 pushes along ``n``, except away from a moving disc (a robot predicted along its chord)
that a way pose lies ahead of: with ``h`` the disc's heading at the matched time and
``c = n . h > 0``, it pushes along

.. math::

    n' = \frac{n - c\,h}{|n - c\,h|}

-- sideways, out of the disc's way, by the same magnitude ``k_r (d_r - d)``; dead ahead
(``n - c h = 0``) to the disc's right, ``(h_y, -h_x)``. Behind or beside a moving disc, and
from anything that stands, ``n' = n``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qpcoord.geometry import EPS_LENGTH_M, Array, Index
from qpcoord.world.disc_clearance import disc_clearance
from qpcoord.world.polygon_clearance import polygon_clearance, stacked

#: The headings :func:`disc_clearance` is handed when it pushes nothing aside.
_NO_HEADINGS = np.zeros((0, 0, 2))
#: The bounds it is handed when there are none.
_NO_BOUNDS = np.zeros(4)


@dataclass(frozen=True)
class ObstacleField:
    """Obstacles seen by one robot.

    Attributes:
        disc_centres: (K, 2) fixed disc centres, or (N, K, 2) one set per way pose (a moving
            robot's predicted poses matched to the chord's way poses).
        disc_headings: (N, K, 2) the unit heading of each disc at the matched time (zero for
            one that stands), or ``None``: every disc stands (see the module docstring).
        disc_radii_m: (K,) disc radii.
        polygons: static polygons, each (V, 2).
        bounds: ``(xmin, ymin, xmax, ymax)`` walls the robot must stay inside, or ``None``.
        ranges_m: repulsion range per obstacle, in :meth:`clearance`'s column order (discs,
            polygons, then the four walls), or ``None`` for the scenario's ``d_r`` everywhere.
        polygon_stack: ``polygons`` stacked for the compiled pass
            (:func:`~qpcoord.world.polygon_clearance.stacked`), or ``None``: stacked per call.
    """

    disc_centres: Array = field(default_factory=lambda: np.zeros((0, 2)))
    disc_radii_m: Array = field(default_factory=lambda: np.zeros(0))
    polygons: tuple[Array, ...] = ()
    bounds: Array | None = None
    ranges_m: Array | None = None
    disc_headings: Array | None = None
    polygon_stack: tuple[Array, Index] | None = None

    def ranges(self, d_r_m: float) -> Array:
        """The repulsion range of every obstacle: (K,)."""
        return np.full(self.count, d_r_m) if self.ranges_m is None else self.ranges_m

    @property
    def count(self) -> int:
        walls = 4 if self.bounds is not None else 0
        return int(self.disc_radii_m.shape[0]) + len(self.polygons) + walls

    def clearance(
        self, points: Array, radius_m: float, *, repulsion: bool = False
    ) -> tuple[Array, Array]:
        """Clearances ``d`` (N, K) and unit normals ``n`` (N, K, 2) of ``points`` (N, 2);
        ``repulsion``: the directions Eq. 3 pushes along instead (``n'``, module docstring).

        Per-way-pose disc centres (N, K, 2) must have N equal to ``points.shape[0]``.
        """
        n_pts, K = points.shape[0], self.disc_radii_m.shape[0]
        centres = self.disc_centres
        if centres.ndim == 2:
            centres = np.broadcast_to(centres, (n_pts, *centres.shape))
        headings = self.disc_headings if repulsion else None
        # Discs, then the walls (left, bottom, right, top) in one compiled pass.
        d, n = disc_clearance(
            points, centres, self.disc_radii_m, radius_m,
            _NO_HEADINGS if headings is None else headings, headings is not None,
            _NO_BOUNDS if self.bounds is None else np.asarray(self.bounds, float),
            self.bounds is not None,
        )  # fmt: skip
        if not self.polygons:
            return d, n
        vertices, offsets = self.polygon_stack or stacked(self.polygons)
        dp, np_ = polygon_clearance(
            np.ascontiguousarray(points, float), vertices, offsets, radius_m
        )
        return (
            np.concatenate([d[:, :K], dp, d[:, K:]], axis=1),
            np.concatenate([n[:, :K], np_, n[:, K:]], axis=1),
        )


def aside(normal: Array, heading: Array) -> Array:
    """The directions Eq. 3 pushes along, given the normals ``n`` (..., 2) from moving discs
    and their headings ``h`` (..., 2): ``n`` unless ``c = n . h > 0``, then ``n - c h``
    normalised, or ``(h_y, -h_x)`` where that vanishes (see the module docstring). Written
    out per coordinate: an update calls it on a few dozen normals at a time, where each numpy
    call costs more than its arithmetic."""
    nx, ny, hx, hy = normal[..., 0], normal[..., 1], heading[..., 0], heading[..., 1]
    c = nx * hx + ny * hy
    ahead = c > 0.0
    if not ahead.any():
        return normal
    sx, sy = nx - c * hx, ny - c * hy
    length = np.sqrt(sx * sx + sy * sy)
    turn = length > EPS_LENGTH_M
    inverse = 1.0 / np.where(turn, length, 1.0)
    out = np.empty_like(normal)
    out[..., 0] = np.where(ahead, np.where(turn, sx * inverse, hy), nx)
    out[..., 1] = np.where(ahead, np.where(turn, sy * inverse, -hx), ny)
    return out
