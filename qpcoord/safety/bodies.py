r"""How each drive appears to the safety layer: a point, its disc, and the velocities it can take.

The safety QP's variable for robot ``i`` is ``u_i``, the velocity of its point ``P_i`` over the
next sampling time; each drive says which ``u`` it can realise (a polytope ``G u <= h``), how
hard it can always brake, and how a safe ``u`` becomes its command.

**Holonomic base** (a double integrator sampled like :class:`~qpcoord.motion.base.HolonomicDrive`:
``v' = v + a dt``, ``p' = p + v' dt``). ``P`` is the base centre and ``u = v'``; the bounds
``|u - v| <= a_max dt`` and ``|u| <= v_max`` are discs, replaced by inscribed 16-gons (inside the
discs, so a safe ``u`` is always a valid command); its velocity can change by
``a_max cos(pi/16) dt`` in any direction in one step.

**Unicycle** (differential drive, skid steer; ``x' = v cos th, y' = v sin th, th' = w``). Its
axle cannot move sideways, but the look-ahead point ``P = p + l e(th)``, ``e = (cos th, sin th)``,
is fully actuated (the Robotarium's near-identity map):

.. math::

    \dot P = M(\theta) \begin{bmatrix} v \\ \omega \end{bmatrix},\quad
    M = \begin{bmatrix} e & l\,e_\perp \end{bmatrix},\quad
    \begin{bmatrix} v \\ \omega \end{bmatrix} = M^{-1} \dot P =
    \begin{bmatrix} e^T \dot P \\ e_\perp^T \dot P / l \end{bmatrix}

so the drive's bounds -- ``|v| <= v_max``, ``|w| <= w_max``, ``|v - v_0| <= a_max dt``,
``|w - w_0| <= alpha_max dt``, and for skid steer ``|v +- w B/2| <= v_w`` -- are linear in ``u``
through ``M^{-1}`` (at the present heading). It can always change ``u`` by
``min(a_max, l alpha_max) dt`` in any direction.

The barrier rows measure gaps between the true footprints: the disc of radius ``r`` around the
axle centre ``c = P - l e``. Over the step the QP takes ``c`` to move with ``P``'s velocity,
``c + u t``; the true centre strays from that segment by at most the drift

.. math::

    \delta = \tfrac12 (v_{top} w_{top} + l w_{top}^2)\,dt^2 + l\,w_{top}\,dt

(``v_top``, ``w_top``: the largest speed and turn rate reachable this step): with ``(v, w)``
held ``P`` moves on an arc, ``|P''| <= |v w| + l w^2``, and the offset ``l e`` turns by at most
``l w_top dt``. The barrier rows absorb it (:func:`~qpcoord.safety.barriers.closing_speed_bound`).
Taking the gap at ``P`` with a disc of ``r + l`` instead would be simpler, and would close every
gap narrower than the footprints by ``2 l`` to a pair of unicycles. By the next step ``P``'s
velocity has turned with the heading, ``M(th + w dt) (v, w) = R(w dt) u``, by up to the jump
``|u| w_top dt``, which the rows keep in reserve.

**Stopping.** Every drive also has a backup policy, a state feedback the shield
(:mod:`qpcoord.safety.shield`) relies on: brake at the limit along its own motion until at rest.
A holonomic base slows its velocity along itself, ``v' = v (1 - b dt / |v|)`` (zero once
``|v| <= b dt``), ``b = a_max cos(pi/16)``; a unicycle brings its speed and turn rate to zero at
their accelerations, ``v' = v - sgn(v) min(|v|, a_max dt)``, ``w' = w - sgn(w) min(|w|, alpha dt)``,
held over each step (exact arcs, as the plant integrates them). Both are inside every bound of
the drive, and both are deterministic functions of the state, so the stopping trajectory from
the state one braking step later is the tail of the one from now.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from qpcoord.geometry import Array
from qpcoord.motion.base import BaseState, arc_step
from qpcoord.motion.command import Command
from qpcoord.robots.model import Drive, RobotModel
from qpcoord.safety.uncertainty import EXACT, Estimate, tube_radius_m

if TYPE_CHECKING:
    from qpcoord.safety.arm import ArmBody

#: Sides of the polygons that stand in for a holonomic base's speed and acceleration discs.
POLYGON_SIDES = 16
#: A stopping trajectory is cut after this many sampling times (a guard; braking ends far sooner).
MAX_STOP_STEPS = 10_000


class Stopping(Protocol):
    """A drive's backup policy: brake at the limit along its own motion until at rest."""

    def velocity(self, state: BaseState, dt_s: float) -> Array:
        """The world-frame velocity of the body's point over the next braking step."""
        ...

    def path(self, state: BaseState, dt_s: float) -> Array:
        """(K, 2) base centre at the samples while braking from ``state`` to rest (K >= 0)."""
        ...

    def reach(self, state: BaseState, dt_s: float) -> float:
        """A bound on how far from ``state`` that path goes: ``s^2 / 2b + s dt``."""
        ...

    def poses(self, state: BaseState, dt_s: float) -> Array:
        """(K, 3) base poses ``(x, y, theta)`` at the samples until position and heading rest
        (a manipulator's arm turns with the heading); the positions are :meth:`path`'s, held
        once it ends."""
        ...


def braking_paths(positions: Array, velocities: Array, brakes_mps2: Array, dt_s: float
                  ) -> tuple[Array, Array]:  # fmt: skip
    """Holonomic bases braking along their velocities, all at once: (K, R, 2) positions at the
    samples (each held once it rests) and how many samples each moves (R,).

    In closed form: the speed drops by ``b dt`` per step while it stays above zero,
    ``s_k = s - k b dt`` for ``k < s / (b dt)``, so after ``k`` steps the base has gone
    ``dt (k s - b dt k (k + 1) / 2)`` along its velocity's direction.
    """
    speed = np.linalg.norm(velocities, axis=1)
    step = brakes_mps2 * dt_s
    counts = np.where(speed > step, np.ceil(speed / np.where(step > 0, step, 1.0)) - 1, 0)
    counts = np.minimum(counts, MAX_STOP_STEPS).astype(int)
    K = int(counts.max()) if counts.size else 0
    k = np.minimum(np.arange(1, K + 1)[:, None], counts[None, :])
    travelled = dt_s * (k * speed - step * k * (k + 1) / 2.0)
    direction = velocities / np.where(speed > 0, speed, 1.0)[:, None]
    return positions[None] + travelled[..., None] * direction[None], counts


@dataclass(frozen=True)
class HolonomicStopping:
    """A holonomic base slowing along its velocity by ``brake_mps2``, and its turn rate by
    ``turn_brake_radps2`` (``inf``: a drive that stops turning at once)."""

    brake_mps2: float
    turn_brake_radps2: float = np.inf

    def braked(self, vel: Array, dt_s: float) -> Array:
        speed = float(np.linalg.norm(vel))
        if speed <= self.brake_mps2 * dt_s:
            return np.zeros(2)
        return np.asarray(vel * (1.0 - self.brake_mps2 * dt_s / speed))

    def velocity(self, state: BaseState, dt_s: float) -> Array:
        return self.braked(np.asarray(state.vel_mps, float), dt_s)

    def reach(self, state: BaseState, dt_s: float) -> float:
        speed = float(np.hypot(*state.vel_mps))
        return speed**2 / (2.0 * self.brake_mps2) + speed * dt_s

    def path(self, state: BaseState, dt_s: float) -> Array:
        vel = np.asarray(state.vel_mps, float)[None]
        paths, counts = braking_paths(state.position[None], vel, np.array([self.brake_mps2]), dt_s)
        return np.asarray(paths[: counts[0], 0])

    def poses(self, state: BaseState, dt_s: float) -> Array:
        path = self.path(state, dt_s)
        w, step = state.omega_radps, self.turn_brake_radps2 * dt_s
        k = np.arange(1, int(np.ceil(abs(w) / step)) if np.isfinite(step) and step > 0 else 1)
        rates = np.sign(w) * (abs(w) - k * step)
        headings = state.theta_rad + np.cumsum(rates[np.abs(rates) > 0.0]) * dt_s
        K = max(path.shape[0], headings.shape[0])
        out = np.empty((K, 3))
        out[:, :2] = path[-1] if path.shape[0] else state.position
        out[: path.shape[0], :2] = path
        out[:, 2] = headings[-1] if headings.shape[0] else state.theta_rad
        out[: headings.shape[0], 2] = headings
        return out


@dataclass(frozen=True)
class UnicycleStopping:
    """A unicycle bringing its speed and turn rate to zero at their accelerations; its point
    is the look-ahead point at ``lookahead_m``."""

    a_max_mps2: float
    alpha_max_radps2: float
    lookahead_m: float

    def inputs(self, v: float, w: float, dt_s: float) -> tuple[float, float]:
        dv, dw = self.a_max_mps2 * dt_s, self.alpha_max_radps2 * dt_s
        return float(np.sign(v) * max(abs(v) - dv, 0.0)), float(np.sign(w) * max(abs(w) - dw, 0.0))

    def reach(self, state: BaseState, dt_s: float) -> float:
        speed = abs(state.v_mps)
        return speed**2 / (2.0 * self.a_max_mps2) + speed * dt_s

    def velocity(self, state: BaseState, dt_s: float) -> Array:
        M, _ = look_ahead_map(state.theta_rad, self.lookahead_m)
        return np.asarray(M @ np.array(self.inputs(state.v_mps, state.omega_radps, dt_s)))

    def path(self, state: BaseState, dt_s: float) -> Array:
        return self.poses(state, dt_s)[:, :2]

    def poses(self, state: BaseState, dt_s: float) -> Array:
        x, y, th, v, w = state.x_m, state.y_m, state.theta_rad, state.v_mps, state.omega_radps
        out = []
        for _ in range(MAX_STOP_STEPS):
            v, w = self.inputs(v, w, dt_s)
            if v == 0.0 and w == 0.0:
                break
            x, y, th = arc_step(x, y, th, v, w, dt_s)
            out.append((x, y, th))
        return np.array(out, float).reshape(-1, 3)


@dataclass(frozen=True)
class SafetyBody:
    """One robot for one sampling time of the safety layer.

    Attributes:
        point_m: (2,) where the barrier rows measure gaps from: the base centre.
        velocity_mps: (2,) ``P``'s present velocity.
        nominal_mps: (2,) ``P``'s velocity over the step under the nominal command.
        radius_m: the disc around ``point_m`` that covers the robot's footprint.
        drift_m: how far the footprint's centre can stray from the segment
            ``point_m -> point_m + u dt`` over the step.
        jump_mps: how far ``P``'s velocity can turn away from ``u`` by the next step's start.
        bounds: ``(G, h)``, the velocities the drive can realise: ``G u <= h``.
        brake_mps2: the deceleration ``P`` can always achieve, in any direction.
        speed_max_mps: the largest ``|u|`` the bounds allow.
        priority: 1 is highest; the lower robot gives way.
        realise: the robot's command for a safe ``u``.
        state: the base's present state.
        footprint_m: the radius of the base's footprint around its centre, as the metrics
            measure it, plus what the motion between samples can add (a unicycle's arc).
        stopping: the drive's backup policy.
        height_m: the height of the robot's cylinder (what another robot's arm keeps clear of).
        arm: a manipulator's arm, which the shield keeps clear too (:mod:`qpcoord.safety.arm`).
        estimate: how well its state is known and its setpoints executed
            (:mod:`qpcoord.safety.uncertainty`); exact by default.
    """

    point_m: Array
    velocity_mps: Array
    nominal_mps: Array
    radius_m: float
    drift_m: float
    jump_mps: float
    bounds: tuple[Array, Array]
    brake_mps2: float
    speed_max_mps: float
    priority: int
    realise: Callable[[Array], Command]
    state: BaseState
    footprint_m: float
    stopping: Stopping
    height_m: float = np.inf
    arm: ArmBody | None = None
    estimate: Estimate = EXACT

    @property
    def unicycle(self) -> bool:
        """Whether heading errors turn its motion (it executes speeds along its heading)."""
        return isinstance(self.stopping, UnicycleStopping)

    def keep_out_m(self, dt_s: float) -> float:
        """What the errors can add to its footprint over the step and a stop after it (the
        barrier rows' share of the shield's tube; 0 for an exact estimate)."""
        reach = self.stop_reach_m(dt_s) + self.speed_max_mps * dt_s
        return tube_radius_m(self.estimate, reach, 0.0, self.unicycle)

    def braking(self, dt_s: float) -> Array:
        """``u`` of the first step of the drive's backup policy (braking at its limit)."""
        return self.stopping.velocity(self.state, dt_s)

    def brake(self, dt_s: float) -> Command:
        """The command of the backup policy's first step: the base brakes, an arm holds."""
        command = self.realise(self.braking(dt_s))
        return command if self.arm is None else self.arm.hold(command)

    def stop_reach_m(self, dt_s: float) -> float:
        """How far from where it stands the base goes if it brakes from now on, at most."""
        return self.stopping.reach(self.state, dt_s)


def inscribed_polygon(
    centre: Array, radius: float, sides: int = POLYGON_SIDES
) -> tuple[Array, Array]:
    """Rows ``G u <= h`` of the regular polygon inscribed in the disc ``|u - centre| <= radius``."""
    angles = 2.0 * np.pi * (np.arange(sides) + 0.5) / sides
    G = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    h = G @ centre + radius * np.cos(np.pi / sides)
    return G, h


def holonomic_bounds(model: RobotModel, velocity: Array, dt_s: float) -> tuple[Array, Array]:
    """The acceleration polygon around ``velocity`` and those rows of the speed polygon that
    can cut it: a row ``g^T u <= h`` with ``g^T v + a dt <= h`` holds on the whole acceleration
    disc, so leaving it out changes nothing but the QP's size."""
    G1, h1 = inscribed_polygon(velocity, model.a_max_mps2 * dt_s)
    G2, h2 = inscribed_polygon(np.zeros(2), model.v_max_mps)
    cuts = G2 @ velocity + model.a_max_mps2 * dt_s > h2
    return np.vstack([G1, G2[cuts]]), np.concatenate([h1, h2[cuts]])


def holonomic_body(
    model: RobotModel,
    state: BaseState,
    nominal: BaseState,
    dt_s: float,
    priority: int,
    realise: Callable[[Array], Command],
) -> SafetyBody:
    """A base that moves in any direction: ``P`` is its centre, ``u`` its next velocity."""
    velocity = np.asarray(state.vel_mps, float)
    return SafetyBody(
        point_m=state.position,
        velocity_mps=velocity,
        nominal_mps=(nominal.position - state.position) / dt_s,
        radius_m=model.radius_m,
        drift_m=0.0,
        jump_mps=0.0,
        bounds=holonomic_bounds(model, velocity, dt_s),
        brake_mps2=model.a_max_mps2 * float(np.cos(np.pi / POLYGON_SIDES)),
        speed_max_mps=model.v_max_mps,
        priority=priority,
        realise=realise,
        state=state,
        footprint_m=model.radius_m,
        stopping=HolonomicStopping(model.a_max_mps2 * float(np.cos(np.pi / POLYGON_SIDES))),
        height_m=model.height_m,
    )


def look_ahead_map(theta_rad: float, lookahead_m: float) -> tuple[Array, Array]:
    """``M(theta)`` and its inverse: ``P``'s velocity from ``(v, w)`` and back."""
    e = np.array([np.cos(theta_rad), np.sin(theta_rad)])
    e_perp = np.array([-e[1], e[0]])
    M = np.column_stack([e, lookahead_m * e_perp])
    M_inv = np.vstack([e, e_perp / lookahead_m])
    return M, M_inv


def unicycle_input_bounds(
    model: RobotModel, v0: float, w0: float, dt_s: float
) -> tuple[Array, Array]:
    """Rows ``B (v, w) <= c``: speed, turn rate, accelerations and skid-steer wheel speeds."""
    dv, dw = model.a_max_mps2 * dt_s, model.alpha_max_radps2 * dt_s
    rows = [
        ([1.0, 0.0], model.v_max_mps), ([-1.0, 0.0], -model.v_min_mps),
        ([0.0, 1.0], model.omega_max_radps), ([0.0, -1.0], model.omega_max_radps),
        ([1.0, 0.0], v0 + dv), ([-1.0, 0.0], dv - v0),
        ([0.0, 1.0], w0 + dw), ([0.0, -1.0], dw - w0),
    ]  # fmt: skip
    if model.drive is Drive.SKID_STEER and np.isfinite(model.wheel_speed_max_mps):
        half, v_w = model.track_m / 2.0, model.wheel_speed_max_mps
        rows += [([s1, s2 * half], v_w) for s1 in (1.0, -1.0) for s2 in (1.0, -1.0)]
    return np.array([r for r, _ in rows]), np.array([c for _, c in rows])


def unicycle_body(
    model: RobotModel,
    state: BaseState,
    nominal: BaseState,
    dt_s: float,
    lookahead_m: float,
    priority: int,
    realise_inputs: Callable[[Array], Command],
) -> SafetyBody:
    """A differential-drive or skid-steer base, controlled at its look-ahead point
    ``P = p + l e``, its gaps measured from its footprint."""
    M, M_inv = look_ahead_map(state.theta_rad, lookahead_m)
    B, c = unicycle_input_bounds(model, state.v_mps, state.omega_radps, dt_s)
    # The largest speed and turn rate this step can reach bound the arc's drift.
    v_top = min(model.v_max_mps, abs(state.v_mps) + model.a_max_mps2 * dt_s)
    w_top = min(model.omega_max_radps, abs(state.omega_radps) + model.alpha_max_radps2 * dt_s)
    w_max = model.omega_max_radps
    return SafetyBody(
        point_m=state.position,
        velocity_mps=M @ np.array([state.v_mps, state.omega_radps]),
        nominal_mps=M @ np.array([nominal.v_mps, nominal.omega_radps]),
        radius_m=model.radius_m,
        drift_m=0.5 * (v_top * w_top + lookahead_m * w_top**2) * dt_s**2
        + lookahead_m * w_top * dt_s,
        jump_mps=float(np.hypot(v_top, lookahead_m * w_top)) * w_top * dt_s,
        bounds=(B @ M_inv, c),
        brake_mps2=min(model.a_max_mps2, lookahead_m * model.alpha_max_radps2),
        speed_max_mps=float(np.hypot(model.v_max_mps, lookahead_m * w_max)),
        priority=priority,
        realise=lambda u: realise_inputs(M_inv @ u),
        state=state,
        # The arc between two samples strays at most its sagitta |v w| dt^2 / 8 from the chord.
        footprint_m=model.radius_m + model.v_max_mps * w_max * dt_s**2 / 8.0,
        stopping=UnicycleStopping(model.a_max_mps2, model.alpha_max_radps2, lookahead_m),
        height_m=model.height_m,
    )
