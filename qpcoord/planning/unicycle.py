r"""The unicycle both base planners integrate: one RK4 step of

.. math::

    \dot x = v \cos\theta,\quad \dot y = v \sin\theta,\quad \dot\theta = \omega

over a sampling time, as a CasADi function of the state ``(x, y, theta)`` and the control
``(v, omega)`` held over the step (called on symbols it inlines into the caller's graph).
"""

from __future__ import annotations

import casadi as ca


def rk4_step(step_s: float) -> ca.Function:
    """``x (3,), u (2,) -> x+ (3,)``: one RK4 step of ``step_s`` with ``u`` held."""
    h = step_s
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("u", 2)
    f = ca.Function("f", [x, u], [ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1])])
    k1 = f(x, u)
    k2 = f(x + h / 2 * k1, u)
    k3 = f(x + h / 2 * k2, u)
    k4 = f(x + h * k3, u)
    return ca.Function("rk4", [x, u], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
