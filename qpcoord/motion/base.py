"""Robot motion for one sampling time: follow the chord within the base's kinematics and limits.

A base is given the polyline it pursues -- its present position, the pursued way pose, ...,
the goal (``Chord.path_from``) -- and moves along it for ``dt``:

* the speed it aims at brakes for the remaining path, ``v* = min(v_max, sqrt(2 a_max s), s/dt)``;
* a **holonomic** base aims at the point at arc length ``v* dt`` along the path and changes its
  velocity vector by at most ``a_max dt``;
* a **differential-drive / skid-steer** base (unicycle ``x' = v cos th, y' = v sin th,
  th' = w``) steers toward the point at arc length ``L = max(L_min, v t_L)`` along the path
  (where the chord folds back onto the robot, where the path leaves the circle of radius L) with
  ``w* = k_th alpha`` and ``v* max(2 cos(alpha) - 1, 0)`` (it turns in place rather than
  orbit when the point is more than 60 degrees off its heading),
  within speed, turn-rate and acceleration bounds and, for skid-steer, the wheel-speed bound
  ``|v| + |w| B / 2 <= v_w``. Within a look-ahead of the goal it faces the goal point and closes
  in at ``v <= k_v d``, and once at the goal it turns to the goal heading.

This kinematic tracking law sits behind the small :class:`BaseDrive` interface so that a
model-based tracker can replace it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from qpcoord.geometry import Array, first_point_beyond, point_along, polyline_length, wrap_angle
from qpcoord.robots.model import Drive, RobotModel

#: Look-ahead of the unicycle law: minimum distance (m) and time (s) ahead along the path.
LOOKAHEAD_MIN_M = 0.25
LOOKAHEAD_TIME_S = 0.6
#: Heading gain of the unicycle law (1/s).
HEADING_GAIN_PER_S = 3.0
#: Speed gain of the final approach to the goal (1/s).
APPROACH_GAIN_PER_S = 1.0


@dataclass(frozen=True)
class BaseState:
    """Planar state of a base: pose and velocity in the world frame.

    ``v_mps`` is the speed along the heading for a unicycle and the speed (norm of ``vel``) for a
    holonomic base; ``vel_mps`` is the world-frame velocity vector for both.
    """

    x_m: float
    y_m: float
    theta_rad: float
    vel_mps: tuple[float, float] = (0.0, 0.0)
    v_mps: float = 0.0
    omega_radps: float = 0.0

    @property
    def position(self) -> Array:
        return np.array([self.x_m, self.y_m])


class BaseDrive(Protocol):
    """Moves a base along a path for one sampling time."""

    @property
    def pass_radius_m(self) -> float:
        """A way pose this close counts as reached (the law cannot aim closer than this)."""
        ...

    def step(
        self, state: BaseState, path: Array, goal_heading_rad: float, dt_s: float
    ) -> BaseState:
        """The base state after ``dt_s`` following ``path`` (P, 2) that ends at the goal."""
        ...


def _target_speed(model: RobotModel, remaining_m: float, dt_s: float) -> float:
    """The speed to aim at: top speed, braking for the rest of the path, not past its end."""
    brake = np.sqrt(2.0 * model.a_max_mps2 * remaining_m)
    return float(min(model.v_max_mps, brake, remaining_m / dt_s))


def aim_point(path: Array, position: Array, distance_m: float) -> Array:
    """The point ``distance_m`` ahead along the path; where the chord folds back onto the robot
    (that point lies within half the distance of it), where the path leaves that circle.
    """
    aim = point_along(path, distance_m)
    if np.linalg.norm(aim - position) < 0.5 * distance_m:
        aim = first_point_beyond(path, position, distance_m)
    return aim


def _turn_toward(
    model: RobotModel, theta: float, omega: float, target: float, dt_s: float
) -> tuple[float, float]:
    err = float(wrap_angle(target - theta))
    w_des = np.clip(HEADING_GAIN_PER_S * err, -model.omega_max_radps, model.omega_max_radps)
    dw = model.alpha_max_radps2 * dt_s
    w = float(np.clip(w_des, omega - dw, omega + dw))
    # Do not turn past the target within the step.
    if abs(w * dt_s) > abs(err):
        w = err / dt_s
    return w, float(wrap_angle(theta + w * dt_s))


def arc_step(
    x: float, y: float, theta: float, v: float, w: float, dt_s: float
) -> tuple[float, float, float]:
    """A unicycle's pose after ``dt_s`` at constant ``(v, w)``: exact, an arc of radius v/w."""
    if abs(w) > 1e-9:
        return (
            float(x + v / w * (np.sin(theta + w * dt_s) - np.sin(theta))),
            float(y - v / w * (np.cos(theta + w * dt_s) - np.cos(theta))),
            theta + w * dt_s,
        )
    return (
        float(x + v * dt_s * np.cos(theta)),
        float(y + v * dt_s * np.sin(theta)),
        theta + w * dt_s,
    )


def unicycle_limits(
    model: RobotModel, v: float, w: float, v_prev: float, w_prev: float, dt_s: float
) -> tuple[float, float]:
    """``(v, w)`` within the acceleration bounds from ``(v_prev, w_prev)``, the speed and turn
    rate bounds, and for skid-steer the wheel-speed bound ``|v| + |w| B / 2 <= v_w`` (scaled)."""
    dv, dw = model.a_max_mps2 * dt_s, model.alpha_max_radps2 * dt_s
    v = float(np.clip(v, v_prev - dv, v_prev + dv))
    w = float(np.clip(w, w_prev - dw, w_prev + dw))
    v = float(np.clip(v, model.v_min_mps, model.v_max_mps))
    w = float(np.clip(w, -model.omega_max_radps, model.omega_max_radps))
    if model.drive is Drive.SKID_STEER:
        wheel = abs(v) + abs(w) * model.track_m / 2.0
        if wheel > model.wheel_speed_max_mps:
            scale = model.wheel_speed_max_mps / wheel
            v, w = v * scale, w * scale
    return v, w


@dataclass(frozen=True)
class HolonomicDrive:
    """A base that moves in any direction (Xavier's synchro drive)."""

    model: RobotModel

    @property
    def pass_radius_m(self) -> float:
        return 0.0

    def step(
        self, state: BaseState, path: Array, goal_heading_rad: float, dt_s: float
    ) -> BaseState:
        remaining = polyline_length(path)
        v_star = _target_speed(self.model, remaining, dt_s)
        aim = aim_point(path, state.position, v_star * dt_s)
        v_des = (aim - state.position) / dt_s
        v_old = np.asarray(state.vel_mps)
        dv = v_des - v_old
        dv_max = self.model.a_max_mps2 * dt_s
        n = float(np.linalg.norm(dv))
        v_new = v_old + (dv * (dv_max / n) if n > dv_max else dv)
        speed = float(np.linalg.norm(v_new))
        if speed > self.model.v_max_mps:
            v_new *= self.model.v_max_mps / speed
            speed = self.model.v_max_mps
        p = state.position + v_new * dt_s
        omega, theta = _turn_toward(
            self.model, state.theta_rad, state.omega_radps, goal_heading_rad, dt_s
        )
        return BaseState(
            float(p[0]), float(p[1]), theta, (float(v_new[0]), float(v_new[1])), speed, omega
        )


@dataclass(frozen=True)
class UnicycleDrive:
    """A differential-drive or skid-steer base under the kinematic look-ahead law."""

    model: RobotModel
    goal_tol_m: float

    @property
    def pass_radius_m(self) -> float:
        return LOOKAHEAD_MIN_M

    def _limit(self, v: float, w: float, state: BaseState, dt_s: float) -> tuple[float, float]:
        return unicycle_limits(self.model, v, w, state.v_mps, state.omega_radps, dt_s)

    def step(
        self, state: BaseState, path: Array, goal_heading_rad: float, dt_s: float
    ) -> BaseState:
        remaining = polyline_length(path)
        rel_goal = path[-1] - state.position
        to_goal = float(np.linalg.norm(rel_goal))
        if to_goal <= self.goal_tol_m:
            err = float(wrap_angle(goal_heading_rad - state.theta_rad))
            v_des, w_des = 0.0, HEADING_GAIN_PER_S * err
        elif remaining <= LOOKAHEAD_MIN_M:
            # Final approach: face the goal, then close in no faster than k_v d.
            err = float(wrap_angle(np.arctan2(rel_goal[1], rel_goal[0]) - state.theta_rad))
            v_star = _target_speed(self.model, remaining, dt_s)
            v_des = min(v_star, APPROACH_GAIN_PER_S * to_goal) * max(2.0 * np.cos(err) - 1.0, 0.0)
            w_des = HEADING_GAIN_PER_S * err
        else:
            v_star = _target_speed(self.model, remaining, dt_s)
            lookahead = max(LOOKAHEAD_MIN_M, abs(state.v_mps) * LOOKAHEAD_TIME_S)
            aim = aim_point(path, state.position, lookahead)
            rel = aim - state.position
            err = float(wrap_angle(np.arctan2(rel[1], rel[0]) - state.theta_rad))
            # Full speed when facing the aim, none beyond 60 degrees off: turn first, never orbit.
            v_des = v_star * max(2.0 * np.cos(err) - 1.0, 0.0)
            w_des = HEADING_GAIN_PER_S * err
        v, w = self._limit(v_des, w_des, state, dt_s)
        if abs(w * dt_s) > abs(err) and v == 0.0:
            w = err / dt_s
        x, y, theta = arc_step(state.x_m, state.y_m, state.theta_rad, v, w, dt_s)
        theta_new = float(wrap_angle(theta))
        vel = (v * float(np.cos(theta_new)), v * float(np.sin(theta_new)))
        return replace(
            state,
            x_m=float(x),
            y_m=float(y),
            theta_rad=theta_new,
            vel_mps=vel,
            v_mps=v,
            omega_radps=w,
        )
