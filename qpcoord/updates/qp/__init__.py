"""The QP reformulation of the chord update (OSQP, directly or through qpsolvers)."""

from qpcoord.updates.qp.chord_qp import ChordQp, ChordQpData, QpSettings
from qpcoord.updates.qp.planar import QpUpdate
from qpcoord.updates.qp.solvers import OsqpBackend, QpResult, QpsolversBackend, make_backend

__all__ = [
    "ChordQp",
    "ChordQpData",
    "OsqpBackend",
    "QpResult",
    "QpSettings",
    "QpUpdate",
    "QpsolversBackend",
    "make_backend",
]
