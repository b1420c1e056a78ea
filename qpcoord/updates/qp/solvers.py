"""QP backends behind one interface: OSQP's own persistent API, or any solver of qpsolvers.

* ``osqp``: OSQP's solver object set up once per pattern (the pairs in range,
  :class:`~qpcoord.updates.qp.chord_qp.QpPattern`); while it holds, a QP only changes the
  vectors and the values of ``P`` and ``A`` (OSQP's data update). The primal warm start is the zero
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
from numpy.typing import NDArray
from osqp import ext_builtin as osqp_ext

from qpcoord.errors import UnsupportedError
from qpcoord.geometry import Array
from qpcoord.updates.qp.chord_qp import ChordQp, ChordQpData, QpPattern, Sparsity

#: OSQP accuracy: absolute and relative tolerances, and iteration cap.
OSQP_EPS = 1e-9
OSQP_MAX_ITER = 10000
#: OSQP's infinity: bounds beyond it are clipped to it.
OSQP_INFTY = float(osqp_ext.OSQP_INFTY)


@dataclass(frozen=True)
class QpResult:
    found: bool
    x: Array | None
    status: str
    iterations: int


class QpBackend(Protocol):
    name: str

    def solve(self, qp: ChordQp, data: ChordQpData) -> QpResult: ...


def _osqp_settings() -> Any:
    """OSQP's defaults with our tolerances, iteration cap, no polishing and no output."""
    settings = osqp_ext.OSQPSettings()
    osqp_ext.osqp_set_default_settings(settings)
    settings.verbose, settings.polishing = False, False
    settings.eps_abs, settings.eps_rel, settings.max_iter = OSQP_EPS, OSQP_EPS, OSQP_MAX_ITER
    return settings


def _finite(lower: Array, upper: Array) -> tuple[Array, Array]:
    """Bounds clipped to OSQP's infinity, as ``osqp.OSQP`` does before handing them over."""
    return np.maximum(lower, -OSQP_INFTY), np.minimum(upper, OSQP_INFTY)


@dataclass(frozen=True)
class _CscArrays:
    """What ``osqp_ext.CSC`` reads of a scipy CSC matrix, with OSQP's 32-bit indices: the
    matrix without building one (scipy's constructor checks cost more than OSQP's copy)."""

    shape: tuple[int, int]
    nnz: int
    data: Array
    indices: NDArray[np.int32]
    indptr: NDArray[np.int32]


def _csc(pattern: Sparsity, values: Array) -> Any:
    """OSQP's copy of the matrix of ``pattern`` with ``values`` (in CSC order)."""
    return osqp_ext.CSC(
        _CscArrays(pattern.shape, int(values.size), values.astype(np.float64),
                   pattern.indices.astype(np.int32), pattern.indptr.astype(np.int32))
    )  # fmt: skip


class OsqpBackend:
    """OSQP set up once per pattern and updated while the pattern holds.

    It calls OSQP's compiled solver object (``osqp.ext_builtin.OSQPSolver``, the one
    ``osqp.OSQP`` wraps) with the same data, settings and calls as ``osqp.OSQP``'s ``setup``,
    ``update``, ``warm_start`` and ``solve`` would make -- the iterates are the same bit for bit
    -- without that wrapper's per-call work: checks of a ``P`` that is upper triangular and
    sorted by construction, a derivative cache, and a namespace of every ``info`` field per
    solve, which together cost about as much as the solve of a chord QP itself.
    """

    name = "osqp"

    def __init__(self) -> None:
        self._solver: Any = None
        self._pattern: QpPattern | None = None
        self._y = np.zeros(0)

    def solve(self, qp: ChordQp, data: ChordQpData) -> QpResult:
        pattern = data.pattern
        lower, upper = _finite(data.lower, data.upper)
        if self._solver is None or pattern is not self._pattern:
            P, A = _csc(pattern.P, data.P_data), _csc(pattern.A, data.A_data)
            self._solver = osqp_ext.OSQPSolver(
                P, data.q.astype(np.float64), A, lower, upper, *pattern.A.shape, _osqp_settings()
            )
            if self._pattern is not None:
                y = pattern.carried_duals(self._y, self._pattern)
                self._solver.warm_start(np.zeros(pattern.n), y)
            self._pattern = pattern
        else:
            self._solver.update_data_vec(data.q, lower, upper)
            self._solver.update_data_mat(data.P_data, None, data.A_data, None)
            self._solver.warm_start(np.zeros(pattern.n), self._y)
        self._solver.solve()
        info = self._solver.info
        found = info.status_val == osqp.SolverStatus.OSQP_SOLVED
        solution = self._solver.solution
        self._y = np.asarray(solution.y) if found else np.zeros(pattern.n_rows)
        x = np.asarray(solution.x) if found else None
        return QpResult(found, x, str(info.status), int(info.iter))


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
