r"""Plants and tracking controllers of the bases (python-control).

Every base is a python-control ``nlsys`` plant. A unicycle (differential drive, skid-steer):

.. math::

    \dot x = v \cos\theta,\quad \dot y = v \sin\theta,\quad \dot\theta = \omega

A holonomic base: :math:`\dot x = v_x,\ \dot y = v_y,\ \dot\theta = \omega`.

A plan gives reference states :math:`(x_r, y_r, \theta_r)` and inputs :math:`(v_r, \omega_r)` on a
time grid. The unicycle tracker works on the error in the reference's frame,

.. math::

    e_1 = c_r (x - x_r) + s_r (y - y_r),\quad e_2 = -s_r (x - x_r) + c_r (y - y_r),\quad
    e_3 = \mathrm{wrap}(\theta - \theta_r),

whose dynamics linearised about the reference, with :math:`\delta v = v - v_r`,
:math:`\delta\omega = \omega - \omega_r`, are

.. math::

    \dot e = \begin{pmatrix} 0 & \omega_r & 0 \\ -\omega_r & 0 & v_r \\ 0 & 0 & 0 \end{pmatrix} e
           + \begin{pmatrix} 1 & 0 \\ 0 & 0 \\ 0 & 1 \end{pmatrix}
             \begin{pmatrix} \delta v \\ \delta\omega \end{pmatrix}.

The gain :math:`K(v_r)` comes from ``control.lqr`` on this system with :math:`\omega_r = 0`,
scheduled on the reference speed over a grid and interpolated. At :math:`v_r = 0` the lateral
error is uncontrollable (the pair loses rank), so the schedule uses :math:`|v_r| \ge v_{floor}`
with the sign of :math:`v_r`: at rest the tracker still turns toward a lateral error as if about
to move. The control :math:`u = u_r - K(v_r) e` is then saturated by the drive's bounds
(speed, turn rate, acceleration, and for skid-steer :math:`|v| + |\omega| B / 2 \le v_w`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from qpcoord.geometry import Array, wrap_angle
from qpcoord.motion.base import unicycle_limits
from qpcoord.robots.model import Drive, RobotModel

if TYPE_CHECKING:
    import control as ct

#: Lowest reference speed the gain schedule uses (m/s); see the module docstring.
V_FLOOR_MPS = 0.1
#: Speeds at which the LQR gain is computed, as fractions of the top speed.
SCHEDULE_FRACTIONS = np.linspace(-1.0, 1.0, 21)
#: LQR weights (Bryson's rule): acceptable errors and inputs.
ERROR_SCALE = np.array([0.05, 0.05, 0.1])  # m, m, rad
INPUT_FRACTION = 0.5  # of the top speed and turn rate


@cache
def _control() -> ModuleType:
    """python-control, loaded when a base is first tracked: it takes longer to import than the
    rest of qpcoord together, and holonomic robots never need it."""
    import control

    return control


def _unicycle_rhs(t: float, x: Array, u: Array, params: dict[str, float]) -> Array:
    return np.array([u[0] * np.cos(x[2]), u[0] * np.sin(x[2]), u[1]])


def _holonomic_rhs(t: float, x: Array, u: Array, params: dict[str, float]) -> Array:
    return np.array([u[0], u[1], u[2]])


def plant(model: RobotModel, name: str = "base") -> ct.NonlinearIOSystem:
    """The ``nlsys`` plant of a base: unicycle inputs (v, w), holonomic inputs (vx, vy, w)."""
    states = ["x", "y", "theta"]
    if model.drive is Drive.HOLONOMIC:
        return _control().nlsys(
            _holonomic_rhs, None, inputs=["vx", "vy", "w"], outputs=states, states=states, name=name
        )
    return _control().nlsys(
        _unicycle_rhs, None, inputs=["v", "w"], outputs=states, states=states, name=name
    )


def step_plant(system: ct.NonlinearIOSystem, state: Array, u: Array, dt_s: float) -> Array:
    """The plant's state after ``dt_s`` with the input held (python-control simulation)."""
    inputs = np.tile(np.asarray(u, float)[:, None], (1, 2))
    response = _control().input_output_response(
        system, [0.0, dt_s], inputs, np.asarray(state, float)
    )
    return np.asarray(response.states[:, -1])


def error_dynamics(v_ref: float, w_ref: float = 0.0) -> tuple[Array, Array]:
    """``A, B`` of the linearised unicycle error dynamics about ``(v_ref, w_ref)``."""
    A = np.array([[0.0, w_ref, 0.0], [-w_ref, 0.0, v_ref], [0.0, 0.0, 0.0]])
    B = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    return A, B


def tracking_error(state: Array, ref: Array) -> Array:
    """``(e1, e2, e3)``: along-track, cross-track and heading error in the reference's frame."""
    c, s = np.cos(ref[2]), np.sin(ref[2])
    dx, dy = state[0] - ref[0], state[1] - ref[1]
    return np.array([c * dx + s * dy, -s * dx + c * dy, float(wrap_angle(state[2] - ref[2]))])


@dataclass(frozen=True)
class LqrSchedule:
    """LQR gains ``K(v)`` (2x3) on a grid of reference speeds, interpolated between them."""

    speeds: Array
    gains: Array

    @classmethod
    def for_model(cls, model: RobotModel) -> LqrSchedule:
        """The model's schedule: computed once per model in a process (21 LQR solves; every
        tracker of the model shares it, read-only)."""
        return _schedule_of(model)

    @classmethod
    def computed(cls, model: RobotModel) -> LqrSchedule:
        """The schedule of ``model``, from ``control.lqr`` at every grid speed."""
        Q = np.diag(1.0 / ERROR_SCALE**2)
        R = np.diag(
            1.0 / (INPUT_FRACTION * np.array([model.v_max_mps, model.omega_max_radps])) ** 2
        )
        speeds = SCHEDULE_FRACTIONS * model.v_max_mps
        speeds = np.where(
            np.abs(speeds) < V_FLOOR_MPS, np.where(speeds < 0, -1, 1) * V_FLOOR_MPS, speeds
        )
        speeds = np.unique(speeds)
        gains = np.stack([_control().lqr(*error_dynamics(float(v)), Q, R)[0] for v in speeds])
        speeds.setflags(write=False)
        gains.setflags(write=False)
        return cls(speeds=speeds, gains=gains)

    def gain(self, v_ref: float) -> Array:
        """``K(v_ref)``: the floor applies near rest, the grid's ends beyond it."""
        v = v_ref if abs(v_ref) >= V_FLOOR_MPS else (V_FLOOR_MPS if v_ref >= 0 else -V_FLOOR_MPS)
        v = float(np.clip(v, self.speeds[0], self.speeds[-1]))
        flat = [np.interp(v, self.speeds, self.gains[:, i, j]) for i in range(2) for j in range(3)]
        return np.asarray(flat).reshape(2, 3)


@cache
def _schedule_of(model: RobotModel) -> LqrSchedule:
    return LqrSchedule.computed(model)


@dataclass
class UnicycleTracker:
    """Tracks a reference with ``u = u_r - K(v_r) e`` within the drive's bounds."""

    model: RobotModel
    schedule: LqrSchedule = field(init=False)

    def __post_init__(self) -> None:
        self.schedule = LqrSchedule.for_model(self.model)

    def raw(self, state: Array, ref: Array, u_ref: Array) -> Array:
        """The unsaturated control ``(v, w)``."""
        e = tracking_error(state, ref)
        return np.asarray(u_ref, float) - self.schedule.gain(float(u_ref[0])) @ e

    def saturate(self, u: Array, u_prev: Array, dt_s: float) -> Array:
        """``u`` within speed, turn-rate, acceleration and wheel-speed bounds."""
        v, w = unicycle_limits(
            self.model, float(u[0]), float(u[1]), float(u_prev[0]), float(u_prev[1]), dt_s
        )
        return np.array([v, w])

    def control(self, state: Array, ref: Array, u_ref: Array, u_prev: Array, dt_s: float) -> Array:
        return self.saturate(self.raw(state, ref, u_ref), u_prev, dt_s)

    def system(self, name: str = "tracker") -> ct.NonlinearIOSystem:
        """The (unsaturated) tracker as a static ``nlsys``: inputs reference, its inputs, state."""

        def out(t: float, x: Array, u: Array, params: dict[str, float]) -> Array:
            return self.raw(u[5:8], u[0:3], u[3:5])

        return _control().nlsys(
            None, out, name=name, outputs=["v", "w"],
            inputs=["xd", "yd", "thetad", "vd", "wd", "x", "y", "theta"],
        )  # fmt: skip


def closed_loop_response(
    model: RobotModel, tracker: UnicycleTracker, times: Array, ref: Array, u_ref: Array, x0: Array
) -> Array:
    """States (T, 3) of the plant under the tracker along a reference (python-control).

    ``ref`` (T, 3) and ``u_ref`` (T, 2) are the reference's states and inputs at ``times``.
    """
    base = plant(model, "base")
    loop = _control().interconnect(
        [base, tracker.system()],
        connections=[
            ["base.v", "tracker.v"], ["base.w", "tracker.w"],
            ["tracker.x", "base.x"], ["tracker.y", "base.y"], ["tracker.theta", "base.theta"],
        ],
        inplist=["tracker.xd", "tracker.yd", "tracker.thetad", "tracker.vd", "tracker.wd"],
        outlist=["base.x", "base.y", "base.theta"],
    )  # fmt: skip
    response = _control().input_output_response(
        loop, times, np.hstack([ref, u_ref]).T, np.asarray(x0, float),
        solve_ivp_kwargs={"max_step": float(times[1] - times[0])},
    )  # fmt: skip
    return np.asarray(response.outputs).T
