"""mink's IK problems solved by one persistent OSQP instance per task set."""

from __future__ import annotations

from typing import Any

import numpy as np
import osqp
import qpsolvers
import scipy.sparse as sp

from qpcoord.geometry import Array


def _csc_full(matrix: Array, pattern: Array) -> sp.csc_matrix:
    """``matrix`` as CSC keeping every entry of ``pattern``, zeros included."""
    cols, rows = np.nonzero(pattern.T)
    return sp.csc_matrix((matrix[rows, cols], (rows, cols)), shape=matrix.shape)


class PersistentOsqp:
    """mink's IK problems solved by one OSQP instance, set up once and then updated.

    mink builds ``min ½ dqᵀ H dq + cᵀ dq`` s.t. ``G dq <= h``, ``A dq = b`` with the same shapes
    every time for one robot and task set; OSQP gets ``l <= [G; A] dq <= u`` with a dense
    pattern, so a new QP only replaces values (no setup, no factorisation of a new pattern).
    """

    def __init__(self, settings: dict[str, Any]) -> None:
        self.settings = {"polishing": False, **settings}
        self._solver: osqp.OSQP | None = None
        self._shape: tuple[int, int] | None = None

    def solve(self, problem: qpsolvers.Problem) -> Array | None:
        H = np.asarray(problem.P, dtype=float)
        n = H.shape[0]
        blocks = [
            np.asarray(m, float).reshape(-1, n) for m in (problem.G, problem.A) if m is not None
        ]
        C = np.vstack(blocks) if blocks else np.zeros((0, n))
        h = np.asarray(problem.h, float).ravel() if problem.G is not None else np.zeros(0)
        b = np.asarray(problem.b, float).ravel() if problem.A is not None else np.zeros(0)
        lower = np.concatenate([np.full(h.shape, -np.inf), b])
        upper = np.concatenate([h, b])
        q = np.asarray(problem.q, float).ravel()
        upper_tri = np.triu(np.ones((n, n), bool))
        if self._solver is None or self._shape != C.shape:
            self._solver = osqp.OSQP(algebra="builtin")
            self._solver.setup(
                P=_csc_full(H, upper_tri), q=q, A=_csc_full(C, np.ones(C.shape, bool)),
                l=lower, u=upper, verbose=False, **self.settings,
            )  # fmt: skip
            self._shape = C.shape
        else:
            cols, rows = np.nonzero(upper_tri.T)
            self._solver.update(q=q, l=lower, u=upper, Px=H[rows, cols], Ax=C.T.ravel())
            self._solver.warm_start(x=np.zeros(n))
        result = self._solver.solve(raise_error=False)
        if result.info.status_val != osqp.SolverStatus.OSQP_SOLVED:
            return None
        return np.asarray(result.x)
