"""Robot models: the catalog of planar bases (and, later, the manipulator's MJCF model)."""

from qpcoord.robots.catalog import CATALOG, get_model
from qpcoord.robots.model import Drive, RobotModel

__all__ = ["CATALOG", "Drive", "RobotModel", "get_model"]
