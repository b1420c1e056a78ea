"""QP backends behind one interface: OSQP's own persistent API, or any solver of qpsolvers.

* ``osqp``: set up with ``OSQP.setup`` once per pattern (the pairs in range,
  :class:`~qpcoord.updates.qp.chord_qp.QpPattern`); while it holds, a QP only changes the
  vectors and the values of ``P`` and ``A`` (``OSQP.update``). The primal warm start is the zero
  step -- the right guess near a fixed point, where a previous step would be a poor one -- and
  the duals are the previous QP's, carried to the new rows when the pattern changes. Polishing
  stays off: OSQP 1.x prints a line on every polished solve without active constraints whatever
  ``verbose`` says (osqp/osqp#785), and can accept a polished point worse than the ADMM one
  (osqp/osqp#790); a tight tolerance serves instead.
* ``qpsolvers:<name>`` (e.g. ``qpsolvers:osqp``, ``qpsolvers:daqp``): a fresh
  ``qpsolvers.Problem`` per QP, solved by ``qpsolvers.solve_problem`` with the previous solution
  as initial guess when it has the same size; rows reading ``-inf <= ...`` are dropped.

Status is never assumed: a result is ``found`` only when the solver reports an optimal solution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import osqp
import qpsolvers
import scipy.sparse as sp

from qpcoord.errors import UnsupportedError
from qpcoord.geometry import Array
from qpcoord.updates.qp.chord_qp import ChordQp, ChordQpData, QpPattern

#: OSQP accuracy: absolute and relative tolerances, and iteration cap.
OSQP_EPS = 1e-9
OSQP_MAX_ITER = 10000


@dataclass(frozen=True)
class QpResult:
    found: bool
    x: Array | None
    status: str
    iterations: int


class QpBackend(Protocol):
    name: str

    def solve(self, qp: ChordQp, data: ChordQpData) -> QpResult: ...


class OsqpBackend:
    """OSQP set up once per pattern and ``update``-d while the pattern holds."""

    name = "osqp"

    def __init__(self) -> None:
        self._solver: osqp.OSQP | None = None
        self._pattern: QpPattern | None = None
        self._y = np.zeros(0)

    def solve(self, qp: ChordQp, data: ChordQpData) -> QpResult:
        pattern = data.pattern
        if self._solver is None or pattern is not self._pattern:
            P, A = qp.matrices(data)
            self._solver = osqp.OSQP(algebra="builtin")
            self._solver.setup(
                P=P, q=data.q, A=A, l=data.lower, u=data.upper, verbose=False,
                eps_abs=OSQP_EPS, eps_rel=OSQP_EPS, max_iter=OSQP_MAX_ITER, polishing=False,
            )  # fmt: skip
            if self._pattern is not None:
                y = pattern.carried_duals(self._y, self._pattern)
                self._solver.warm_start(x=np.zeros(pattern.n), y=y)
            self._pattern = pattern
        else:
            self._solver.update(
                q=data.q, l=data.lower, u=data.upper, Px=data.P_data, Ax=data.A_data
            )
            self._solver.warm_start(x=np.zeros(pattern.n), y=self._y)
        result = self._solver.solve(raise_error=False)
        found = result.info.status_val == osqp.SolverStatus.OSQP_SOLVED
        self._y = np.asarray(result.y) if found else np.zeros(pattern.n_rows)
        x = np.asarray(result.x) if found else None
        return QpResult(found, x, str(result.info.status), int(result.info.iter))


class QpsolversBackend:
    """Any solver qpsolvers knows, through ``solve_problem``."""

    def __init__(self, solver: str) -> None:
        if solver not in qpsolvers.available_solvers:
            known = ", ".join(sorted(qpsolvers.available_solvers))
            raise UnsupportedError(f"QP solver {solver!r} is not installed (available: {known})")
        self.solver = solver
        self.name = f"qpsolvers:{solver}"
        self._last: Array | None = None

    def solve(self, qp: ChordQp, data: ChordQpData) -> QpResult:
        P, A = qp.matrices(data)
        n = data.pattern.n
        # Rows of pairs that left the range (``-inf <= ...``) are dropped, as not every solver
        # takes an infinite bound.
        keep = np.isfinite(data.lower[n:])
        G = sp.csc_matrix(-A[n:][keep]) if keep.any() else None
        h = -data.lower[n:][keep] if keep.any() else None
        problem = qpsolvers.Problem(
            P=sp.csc_matrix(P + sp.triu(P, k=1).T), q=data.q, G=G, h=h,
            lb=data.lower[:n], ub=np.minimum(data.upper[:n], 1e20),
        )  # fmt: skip
        initvals = self._last if self._last is not None and self._last.shape == (n,) else None
        kwargs: dict[str, Any] = (
            {"eps_abs": OSQP_EPS, "eps_rel": OSQP_EPS, "max_iter": OSQP_MAX_ITER}
            if self.solver == "osqp"
            else {}
        )
        solution = qpsolvers.solve_problem(problem, solver=self.solver, initvals=initvals, **kwargs)
        found = bool(solution.found) and solution.x is not None
        self._last = np.asarray(solution.x) if found else None
        status = "solved" if found else "not found"
        return QpResult(
            found, self._last, status, int(getattr(solution, "extras", {}).get("iter", 0) or 0)
        )


def make_backend(name: str) -> QpBackend:
    """``osqp`` or ``qpsolvers:<solver>``."""
    if name == "osqp":
        return OsqpBackend()
    if name.startswith("qpsolvers:"):
        return QpsolversBackend(name.split(":", 1)[1])
    raise UnsupportedError(f"unknown QP solver {name!r} (use 'osqp' or 'qpsolvers:<solver>')")
