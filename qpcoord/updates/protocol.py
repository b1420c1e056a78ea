"""What every chord update provides: relax a chord in place, and report what it did."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from qpcoord.chords.arm_forces import ArmChordParams
    from qpcoord.chords.chord import Chord
    from qpcoord.chords.forces import ChordParams
    from qpcoord.geometry import Array
    from qpcoord.world.obstacles import ObstacleField
    from qpcoord.world.obstacles3d import ObstacleField3D


@dataclass(frozen=True)
class UpdateReport:
    """What one chord update did: iterations run, solver failures met, and way poses whose
    end-effector line could not be held within the limits (kept where they were)."""

    iterations: int
    failures: int = 0
    line_failures: int = 0


class ChordUpdate(Protocol):
    """Relaxes one planar robot's chord in place, ``iterations`` times."""

    name: str

    def update(
        self, chord: Chord, field: ObstacleField, params: ChordParams, iterations: int
    ) -> UpdateReport: ...


class LineConstraint(Protocol):
    """The end effector's start-goal line, held as a hard constraint."""

    def hold(self, q: Array) -> Array | None:
        """A configuration near ``q`` whose end effector is on the line, within the joint
        limits; ``None`` when there is none within reach."""
        ...

    def error(self, q: Array) -> float:
        """Distance of the end effector at ``q`` from the line."""
        ...


class ArmChordUpdate(Protocol):
    """Relaxes one manipulator's configuration-space chord in place, ``iterations`` times.

    ``line`` is the end-effector line the update holds, or ``None``.
    """

    name: str

    @property
    def line(self) -> LineConstraint | None: ...

    def update(
        self, chord: Chord, field: ObstacleField3D, params: ArmChordParams, iterations: int
    ) -> UpdateReport: ...
