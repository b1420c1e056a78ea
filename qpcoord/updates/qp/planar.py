"""The ``qp`` chord update: build the chord QP, solve it, apply the step -- or fall back.

Fallback: when a QP is not solved (infeasible hard clearance, iteration cap, numerical trouble)
the iteration takes the force step ``alpha (ef + rf)`` instead and counts one solver failure.
The force step is the QP's large-damping limit and is always defined, so the chord keeps
relaxing toward the same fixed points and the run goes on; keeping the chord unchanged instead
would leave a robot with a stale plan exactly when its surroundings are hardest.

A chord at rest (``Linearisation.at_rest``: no net force, the hard clearance kept) solves its QP
with the zero step, so it is left as it is without building the QP -- in a crowd, every
robot with nothing in range and a straight chord -- and the sampling time's remaining
iterations, which would find the same chord in the same field, are not run.
"""

from __future__ import annotations

import time

import numpy as np

from qpcoord.chords.chord import Chord
from qpcoord.chords.forces import ChordParams, net_force
from qpcoord.updates.protocol import UpdateReport
from qpcoord.updates.qp.chord_qp import ChordQp, QpSettings
from qpcoord.updates.qp.solvers import QpBackend, make_backend
from qpcoord.world.obstacles import ObstacleField


class QpUpdate:
    """Relaxes a chord by QP steps; one instance per robot (it keeps the warm solver)."""

    name = "qp"

    def __init__(self, settings: QpSettings | None = None, solver: str = "osqp") -> None:
        self.settings = settings or QpSettings()
        self.backend: QpBackend = make_backend(solver)
        self._qp: ChordQp | None = None
        #: Wall time of every iteration that solved a QP (build, solve, apply), for benchmarks.
        self.iteration_s: list[float] = []
        #: Iterations that found the chord at rest and solved nothing.
        self.at_rest = 0

    def _problem(self, chord: Chord, field: ObstacleField, params: ChordParams) -> ChordQp:
        qp = self._qp
        if qp is None or qp.M != chord.way_poses or qp.params != params:
            qp = self._qp = ChordQp(chord.way_poses, params, self.settings)
        return qp

    def update(
        self, chord: Chord, field: ObstacleField, params: ChordParams, iterations: int
    ) -> UpdateReport:
        failures = 0
        qp = self._problem(chord, field, params)
        for k in range(iterations):
            start = time.perf_counter()
            at = qp.linearise(chord, field)
            if at.at_rest:
                # The zero step leaves the chord, the field and so every later iteration's
                # linearisation as they are: the rest of them find it at rest too.
                self.at_rest += iterations - k
                break
            result = self.backend.solve(qp, qp.qp_of(at))
            if result.found and result.x is not None:
                step = qp.step(result.x)
            else:
                failures += 1
                step = params.alpha * net_force(chord, field, params)
            chord.poses[1:-1] += np.where(chord.movable()[1:-1, None], step, 0.0)
            self.iteration_s.append(time.perf_counter() - start)
        return UpdateReport(iterations=iterations, failures=failures)
