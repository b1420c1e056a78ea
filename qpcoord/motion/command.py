"""A robot's motion for one sampling time, as the run loop passes it from plan to execution."""

from __future__ import annotations

from dataclasses import dataclass

from qpcoord.geometry import Array
from qpcoord.motion.base import BaseState


@dataclass(frozen=True)
class Command:
    """One robot's motion for one sampling time: the base state it reaches after ``dt`` and,
    for a manipulator that follows its configuration chord, the configuration
    ``(x, y, yaw, q_arm)`` it reaches and the drive's path-time ``rate`` (1 at full speed).
    Every manipulator's command carries its arm ``joints`` after the step (the safety layer's
    shield may hold them where they are)."""

    state: BaseState
    q: Array | None = None
    rate: float = 0.0
    joints: Array | None = None
