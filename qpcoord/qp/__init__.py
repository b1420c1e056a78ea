"""The QP reformulation of the chord update (OSQP, directly or through qpsolvers)."""

from qpcoord.qp.chord_qp import ChordQp, ChordQpData, QpSettings
from qpcoord.qp.solvers import OsqpBackend, QpResult, QpsolversBackend, make_backend
from qpcoord.qp.update import QpUpdate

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
