"""Robot models: the catalog of bases and manipulators, and the manipulator's MJCF kinematics."""

from qpcoord.robots.catalog import CATALOG, get_model
from qpcoord.robots.model import Drive, RobotModel

__all__ = ["CATALOG", "Drive", "RobotModel", "get_model"]
