"""Robot models: the catalog of planar bases (and, later, the manipulator's MJCF model)."""

from qpcoord.robots.catalog import CATALOG, Drive, RobotModel, get_model

__all__ = ["CATALOG", "Drive", "RobotModel", "get_model"]
