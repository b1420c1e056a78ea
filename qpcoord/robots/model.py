"""What a robot is to the planner: its drive, footprint, height and limits (no kinematics)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path

#: Bullwinkle's MJCF model: base joints and arm, control points as ``cp_*`` sites.
BULLWINKLE_MJCF = Path(__file__).with_name("bullwinkle.xml")


class Drive(str, Enum):
    """How a base moves."""

    HOLONOMIC = "holonomic"
    DIFFERENTIAL = "differential"
    SKID_STEER = "skid-steer"

    @property
    def is_nonholonomic(self) -> bool:
        return self is not Drive.HOLONOMIC


@dataclass(frozen=True)
class RobotModel:
    """A catalog robot: planar footprint (vertical cylinder) and drive limits.

    Attributes:
        name: catalog key.
        drive: holonomic, differential or skid-steer.
        radius_m: footprint disc radius; the base control point's share of the body.
        height_m: height of the cylinder other robots' arm control points are checked against.
        v_max_mps: top linear speed.
        omega_max_radps: top turn rate (unused for holonomic bases).
        a_max_mps2: linear acceleration bound.
        alpha_max_radps2: angular acceleration bound.
        track_m: distance B between left and right wheels (skid-steer and differential).
        wheel_speed_max_mps: skid-steer wheel-speed bound, ``|v +- omega B/2| <= v_w``.
        arm_dof: number of arm joints (0 for a bare base).
        arm_speed_max_radps: bound on every arm joint's speed.
        v_reverse_max_mps: how fast a unicycle may back up (0: never; it is bounded by
            ``v_max_mps`` too).
        mjcf: the MJCF model of a manipulator (kinematics and control points), else ``None``.
    """

    name: str
    drive: Drive
    radius_m: float
    height_m: float
    v_max_mps: float
    omega_max_radps: float
    a_max_mps2: float
    alpha_max_radps2: float
    track_m: float = 0.0
    wheel_speed_max_mps: float = float("inf")
    arm_dof: int = 0
    arm_speed_max_radps: float = 0.0
    mjcf: Path | None = None
    v_reverse_max_mps: float = float("inf")

    @property
    def v_min_mps(self) -> float:
        """The lowest speed along its heading: ``-min(v_max, v_reverse_max)``."""
        return -min(self.v_max_mps, self.v_reverse_max_mps)


#: A model name ending so is the path of a user's MJCF file.
MJCF_SUFFIX = ".xml"
#: A mobile manipulator's configuration starts with its base: x, y and yaw.
BASE_DOF = 3
