"""The end-effector line held by mink: Newton's method on the line's equation, within limits."""

from __future__ import annotations

from typing import Any

import mink
import mujoco
import numpy as np

from qpcoord.geometry import Array
from qpcoord.updates.qp.mink_osqp import PersistentOsqp
from qpcoord.updates.qp.mink_tasks import EndEffectorLineTask

#: OSQP on the line-holding QPs: polished, so the equality holds to the linear algebra's
#: precision once the active set is found, not only to the ADMM tolerance.
LINE_OSQP_SETTINGS: dict[str, Any] = {
    "eps_abs": 1e-8, "eps_rel": 1e-8, "max_iter": 20000, "polishing": True,
}  # fmt: skip

#: Joint-limit excess taken for rounding.
LIMIT_ROUNDING = 1e-12


class LineHold:
    r"""Puts a configuration on the end-effector line with mink QPs (Newton's method in limits).

    From ``q_0 = q``, iteration ``k`` solves with mink (``build_ik``) and a polished OSQP

    .. math::

        \min_{\Delta q} \tfrac12 \mu |\Delta q|^2 \quad\text{s.t.}\quad
        E \big(p_{ee}(q_k) + J_{ee}(q_k) \Delta q - a\big) = 0,\quad
        q_k + \Delta q \in [q_{min}, q_{max}]\ (\text{mink's ConfigurationLimit}),\quad
        |\Delta q_i| \le \Delta_{max}\ (\text{VelocityLimit})

    and sets ``q_{k+1} = q_k + Delta q``: the least joint motion that zeroes the linearised
    line error, so the error shrinks quadratically while the limits hold at every iterate.
    :meth:`hold` returns the first iterate within ``tol_m`` of the line and within the joint
    limits, or ``None`` when a QP has no solution (the line is out of reach within the limits)
    or ``max_iterations`` pass. Nothing is clipped: the limits are constraints of every QP.
    """

    def __init__(
        self,
        mj: mujoco.MjModel,
        line: EndEffectorLineTask,
        lower: Array,
        upper: Array,
        *,
        step_max: float,
        mu: float = 1e-3,
        tol_m: float = 1e-9,
        max_iterations: int = 12,
    ) -> None:
        self.configuration = mink.Configuration(mj)
        self.line = line
        self.lower, self.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        names = [mj.joint(i).name for i in range(mj.njnt)]
        self.limits = [
            mink.ConfigurationLimit(mj),
            mink.VelocityLimit(mj, {n: step_max for n in names}),
        ]
        self.mu = mu
        self.tol_m = tol_m
        self.max_iterations = max_iterations
        self.solver = PersistentOsqp(LINE_OSQP_SETTINGS)

    def error(self, q: Array) -> float:
        """Distance of the end effector at ``q`` from the line."""
        self.configuration.update(q)
        return float(np.linalg.norm(self.line.compute_error(self.configuration)))

    def holds(self, q: Array) -> bool:
        """``q`` is within ``tol_m`` of the line and within the joint limits (to rounding);
        leaves the configuration at ``q``."""
        error = self.error(q)  # first: the configuration is the QP's linearisation point
        low, high = self.lower - LIMIT_ROUNDING, self.upper + LIMIT_ROUNDING
        return bool(np.all(q >= low) and np.all(q <= high)) and error <= self.tol_m

    def hold(self, q: Array) -> Array | None:
        """The first Newton iterate from ``q`` that :meth:`holds`, or ``None``."""
        q = np.asarray(q, dtype=float).copy()
        for _ in range(self.max_iterations + 1):
            if self.holds(q):
                return q
            problem = mink.build_ik(
                self.configuration, [], dt=1.0, damping=self.mu, limits=self.limits,
                constraints=[self.line],
            )  # fmt: skip
            step = self.solver.solve(problem)
            if step is None:
                return None
            q += step
        return None
