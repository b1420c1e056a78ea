r"""Motion of a mobile manipulator along its configuration-space chord (unified application).

The robot pursues the polyline ``q, q^pursued, ..., q^(M+1)`` in configuration space
``q = (x, y, yaw, q_arm)``. Every segment ``Δq`` is traversed in the least time the bounds allow,

.. math::

    \tau(\Delta q) = \max\left(\frac{|\Delta q_{xy}|}{v_{max}},
    \frac{|\Delta q_{yaw}|}{\omega_{max}},
    \max_k \frac{|\Delta q_{arm,k}|}{\dot q_{arm,max}}\right),

so at full rate the base, the base's turn and every arm joint stay within their speed bounds and
the configuration moves on the straight segment between way poses (a holonomic base: the
nonholonomic case is planned apart, ``application: parts``). The rate ``σ`` (path time per real
time, 1 at full speed) starts at rest, ramps up and brakes for the rest of the path within the
base's acceleration bound: ``σ <= sqrt(2 a_max s) / v_max`` with ``s = v_max τ_rest``.

When the scenario keeps the end effector on a line and the chord update is the QP, every
executed configuration is put on that line by ``hold`` (mink QPs, within the joint limits: the
way poses are on the line; the straight interpolation between two of them is not, to second
order), so the hard constraint holds along the executed motion, not only at the way poses.
Where the held configuration of a step would break a speed bound, or no configuration near it
is on the line, the step is shortened by bisection (a step of zero always holds).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from qpcoord.geometry import Array
from qpcoord.robots.model import BASE_DOF, RobotModel

#: Halvings of the step when a held configuration breaks a bound.
BISECTIONS = 30


@dataclass(frozen=True)
class ArmState:
    """Configuration ``q`` (n,) and the rate ``sigma`` of the previous step."""

    q: Array
    rate: float = 0.0


def segment_times(model: RobotModel, path: Array) -> Array:
    """Least traversal time of every segment of a configuration polyline (P, n): (P-1,)."""
    dq = np.abs(np.diff(path, axis=0))
    base = np.linalg.norm(dq[:, :2], axis=1) / model.v_max_mps
    yaw = dq[:, 2] / model.omega_max_radps
    arm = (
        dq[:, BASE_DOF:].max(axis=1) / model.arm_speed_max_radps
        if dq.shape[1] > BASE_DOF
        else np.zeros(dq.shape[0])
    )
    return np.asarray(np.maximum(np.maximum(base, yaw), arm))


def point_at_time(path: Array, times: Array, tau_s: float) -> Array:
    """The configuration reached after path time ``tau_s`` along the polyline."""
    cum = np.concatenate(([0.0], np.cumsum(times)))
    if tau_s >= cum[-1]:
        return np.asarray(path[-1], dtype=float)
    k = int(np.searchsorted(cum, tau_s, side="right") - 1)
    frac = (tau_s - cum[k]) / times[k] if times[k] > 0 else 1.0
    return np.asarray(path[k] + frac * (path[k + 1] - path[k]))


@dataclass(frozen=True)
class ManipulatorDrive:
    """Moves a manipulator along its configuration-space path within its speed bounds.

    ``hold`` (optional) maps a configuration onto the end-effector line, ``None`` where it
    cannot within the limits.
    """

    model: RobotModel
    lower: Array
    upper: Array
    hold: Callable[[Array], Array | None] | None = None

    def step(self, state: ArmState, path: Array, dt_s: float) -> ArmState:
        times = segment_times(self.model, path)
        rest_s = float(times.sum())
        if rest_s <= 0.0:
            return ArmState(np.asarray(path[-1], dtype=float), 0.0)
        m = self.model
        brake = np.sqrt(2.0 * m.a_max_mps2 * m.v_max_mps * rest_s) / m.v_max_mps
        ramp = m.a_max_mps2 * dt_s / m.v_max_mps
        rate = float(min(1.0, brake, state.rate + ramp, rest_s / dt_s))
        q0 = np.asarray(path[0], dtype=float)
        tau = rate * dt_s
        target = self._target(path, times, tau)
        if target is not None and self.within_bounds(q0, target, dt_s):
            return ArmState(target, rate)
        # Holding the line can ask for more than the bounds allow: the longest shorter step
        # whose held configuration keeps every bound (a step of zero always does).
        lo, hi, q = 0.0, tau, q0
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            trial = self._target(path, times, mid)
            if trial is not None and self.within_bounds(q0, trial, dt_s):
                lo, q = mid, trial
            else:
                hi = mid
        return ArmState(q, rate * lo / tau)

    def _target(self, path: Array, times: Array, tau_s: float) -> Array | None:
        q = point_at_time(path, times, tau_s)
        return self.hold(q) if self.hold is not None else q

    def within_bounds(self, q0: Array, q: Array, dt_s: float) -> bool:
        """The step ``q0 -> q`` over ``dt_s`` keeps the base speed, turn rate and joint speed
        bounds, and ``q`` the joint limits (to rounding)."""
        m, d = self.model, np.abs(q - q0)
        tol = 1.0 + 1e-9
        return bool(
            np.linalg.norm(d[:2]) <= m.v_max_mps * dt_s * tol
            and d[2] <= m.omega_max_radps * dt_s * tol
            and np.all(d[BASE_DOF:] <= m.arm_speed_max_radps * dt_s * tol)
            and np.all(q >= self.lower - 1e-12)
            and np.all(q <= self.upper + 1e-12)
        )
