"""The registry of chord updates: ``force`` (the paper's reference) and ``qp`` (the QP)."""

from __future__ import annotations

from typing import Protocol

from qpcoord.chord import Chord
from qpcoord.errors import UnsupportedError
from qpcoord.forces import ChordParams, ForceUpdate, UpdateReport
from qpcoord.obstacles import ObstacleField
from qpcoord.scenario.schema import UPDATE_NAMES, Method


class ChordUpdate(Protocol):
    """Relaxes one robot's chord in place, ``iterations`` times."""

    name: str

    def update(
        self, chord: Chord, field: ObstacleField, params: ChordParams, iterations: int
    ) -> UpdateReport: ...


UPDATES = UPDATE_NAMES


def make_update(name: str, method: Method) -> ChordUpdate:
    """A fresh chord update by name (a QP update keeps its warm solver, so one per robot)."""
    if name == "force":
        return ForceUpdate()
    if name == "qp":
        from qpcoord.qp import QpSettings, QpUpdate

        settings = QpSettings(
            mu=method.mu,
            trust_region_m=method.trust_region,
            d_safe_m=method.d_safe,
            coupling=method.qp_coupling,
            tangent_damping=method.qp_tangent_damping,
        )
        return QpUpdate(settings, method.qp_solver)
    raise UnsupportedError(f"unknown update {name!r} (known: {', '.join(UPDATES)})")
