"""The registry of chord updates: ``force`` (paper) and, once available, ``qp``."""

from __future__ import annotations

from typing import Protocol

from qpcoord.chord import Chord
from qpcoord.errors import UnsupportedError
from qpcoord.forces import ChordParams, ForceUpdate, UpdateReport
from qpcoord.obstacles import ObstacleField


class ChordUpdate(Protocol):
    """Relaxes one robot's chord in place, ``iterations`` times."""

    name: str

    def update(
        self, chord: Chord, field: ObstacleField, params: ChordParams, iterations: int
    ) -> UpdateReport: ...


UPDATES = ("force", "qp")


def make_update(name: str) -> ChordUpdate:
    """A fresh chord update by name (updates may keep warm-start state, so one per robot)."""
    if name == "force":
        return ForceUpdate()
    if name == "qp":
        raise UnsupportedError("update 'qp' is not available yet")
    raise UnsupportedError(f"unknown update {name!r} (known: {', '.join(UPDATES)})")
