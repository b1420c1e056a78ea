"""The static world of a scenario -- circles, polygons, walls -- built once per run.

Every stage sees the same world through this one value: the planar chord updates
(:meth:`StaticWorld.planar_field`), a manipulator's 3-D field (:meth:`StaticWorld.field_3d`,
footprints extruded to their ``height``), the level planner and the metrics.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from qpcoord.geometry import Array, Index, polyline_length, resample
from qpcoord.world.obstacles import ObstacleField
from qpcoord.world.obstacles3d import ObstacleField3D
from qpcoord.world.polygon_clearance import stacked

if TYPE_CHECKING:
    from qpcoord.scenario.schema import World

#: Spacing of the points at which a path's clearance is sampled (m).
PATH_STEP_M = 0.05


@dataclass(frozen=True)
class StaticWorld:
    """Static obstacles and walls.

    Attributes:
        circle_centres: (K, 2) centres of the circular obstacles.
        circle_radii_m: (K,) their radii.
        circle_heights_m: (K,) their heights (for a manipulator's arm).
        polygons: the polygonal obstacles, each (V, 2).
        polygon_heights_m: their heights.
        bounds: ``(xmin, ymin, xmax, ymax)``, the walls.
    """

    circle_centres: Array
    circle_radii_m: Array
    circle_heights_m: Array
    polygons: tuple[Array, ...]
    polygon_heights_m: tuple[float, ...]
    bounds: Array

    @classmethod
    def from_spec(cls, world: World) -> StaticWorld:
        circles = [o for o in world.obstacles if o.circle is not None]
        polygons = [o for o in world.obstacles if o.polygon is not None]
        return cls(
            circle_centres=np.array([o.circle.center for o in circles if o.circle], float).reshape(
                -1, 2
            ),
            circle_radii_m=np.array([o.circle.radius for o in circles if o.circle], float),
            circle_heights_m=np.array([o.height for o in circles], float),
            polygons=tuple(np.asarray(o.polygon, float) for o in polygons),
            polygon_heights_m=tuple(o.height for o in polygons),
            bounds=np.asarray(world.bounds, float),
        )

    def with_discs(self, centres: Array, radii_m: Array, height_m: float = 2.0) -> StaticWorld:
        """This world with more circular obstacles (robots taken as standing still)."""
        return replace(
            self,
            circle_centres=np.concatenate([self.circle_centres, np.reshape(centres, (-1, 2))]),
            circle_radii_m=np.concatenate([self.circle_radii_m, radii_m]),
            circle_heights_m=np.concatenate(
                [self.circle_heights_m, np.full(len(radii_m), height_m)]
            ),
        )

    @cached_property
    def polygon_stack(self) -> tuple[Array, Index]:
        """The polygons stacked for the compiled clearance pass (built once)."""
        return stacked(self.polygons)

    def planar_field(self) -> ObstacleField:
        """The static obstacles and walls as a planar field (ranges: the scenario's ``d_r``)."""
        return ObstacleField(
            disc_centres=self.circle_centres,
            disc_radii_m=self.circle_radii_m,
            polygons=self.polygons,
            bounds=self.bounds,
            polygon_stack=self.polygon_stack,
        )

    def field_3d(self) -> ObstacleField3D:
        """Circles as cylinders, polygons as prisms of their heights, and the walls."""
        return ObstacleField3D(
            centres=self.circle_centres,
            radii_m=self.circle_radii_m,
            heights_m=self.circle_heights_m,
            polygons=tuple(zip(self.polygons, self.polygon_heights_m, strict=True)),
            bounds=self.bounds,
        )

    def ranges_along(self, path: Array, radius_m: float, d_r_m: float) -> Array:
        """Repulsion ranges toward what does not move, in :class:`ObstacleField` column order
        (circles, polygons, walls): the clearance ``path`` (P, 2) keeps from each, at most
        ``d_r``. Given the robot's goal, a goal closer than ``d_r`` to a wall stays reachable;
        given its guidance path (which ends at the goal), the guided chord is an equilibrium
        of Eq. 3 in a gap narrower than ``2 d_r`` plus the robot's diameter, where the full
        range would push its way poses back onto the robot."""
        points = np.asarray(path, float).reshape(-1, 2)
        if points.shape[0] > 1:
            points = resample(points, max(2, int(np.ceil(polyline_length(points) / PATH_STEP_M))))
        clearance, _ = self.planar_field().clearance(points, radius_m)
        return np.asarray(np.clip(clearance.min(axis=0), 0.0, d_r_m))
