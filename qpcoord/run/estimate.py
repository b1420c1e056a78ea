r"""What the coordinator is told and what it answers: observations in, setpoints out, and the
estimate of every robot's present state between the two.

**Observations** are measured base poses (and arm joints), possibly noisy, late or missing. An
observation stamped ``s`` reaches the coordinator at ``t >= s``; it is carried to ``t`` with the
setpoints the coordinator sent in between (the robot was executing them): a holonomic base moves
at its world-frame velocity, a unicycle on the arc of its ``(v, w)``, the joints at their rates
(:func:`predicted`). Without a stamp, an observation is taken to be as old as the declared
latency. A robot missing from a call keeps its last observation, carried further.

**Uncertainty of the estimate** (the bounds of ``method.uncertainty``: position ``e_p``, heading
``e_th``, velocity fraction ``f``, latency ``L``). Carried over setpoints of path length ``s`` and
turn ``Theta``, the estimate's position error grows by ``(f + e_th + f Theta) s`` for a unicycle
and ``f s`` for a holonomic base (:mod:`qpcoord.safety.uncertainty`), its heading error by
``f Theta``. Without a stamp the true age is anywhere in ``[0, L]``: the path of the setpoints over
the last ``L`` is added once more (and its turn to the heading error).

**Setpoints** are what a robot's own controller executes over the next sampling time: the
base's world-frame velocity and turn rate, a unicycle's speed along its heading, an arm's joint
rates (:func:`setpoint_of`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from qpcoord.geometry import Array
from qpcoord.motion.base import BaseState, arc_step
from qpcoord.motion.command import Command
from qpcoord.safety.uncertainty import EXACT, Estimate
from qpcoord.scenario.schema import Uncertainty


@dataclass(frozen=True)
class Observation:
    """A robot's measured state.

    Attributes:
        x_m, y_m, theta_rad: the base pose in the world frame.
        vx_mps, vy_mps, omega_radps: its measured velocity, if known (used where the
            coordinator has sent it no setpoint yet: a robot's first observation).
        joints: a manipulator's arm joint angles (rad), if measured; else the commanded ones.
        stamp_s: when it was measured; ``None``: as old as the declared latency.
    """

    x_m: float
    y_m: float
    theta_rad: float
    vx_mps: float | None = None
    vy_mps: float | None = None
    omega_radps: float | None = None
    joints: Sequence[float] | None = None
    stamp_s: float | None = None


@dataclass(frozen=True)
class Setpoint:
    """What one robot is to execute over the next sampling time.

    Attributes:
        vx_mps, vy_mps: the base's velocity in the world frame (for a unicycle
            ``v (cos theta, sin theta)`` at its present heading).
        omega_radps: its turn rate.
        v_mps: a unicycle's (differential drive, skid steer) speed along its heading; ``None``
            for a base that moves in any direction.
        joint_rates_radps: a manipulator's arm joint rates; ``None`` for a bare base.
    """

    vx_mps: float
    vy_mps: float
    omega_radps: float
    v_mps: float | None = None
    joint_rates_radps: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Sent:
    """A setpoint as the coordinator sent it: from ``t_s`` for ``dt_s``."""

    t_s: float
    dt_s: float
    setpoint: Setpoint


def setpoint_of(command: Command, state: BaseState, joints: Array | None, unicycle: bool,
                dt_s: float) -> Setpoint:  # fmt: skip
    """The setpoint that takes a robot at ``state`` (arm at ``joints``) where ``command``
    says, over ``dt_s``: the velocities its state after the step carries."""
    moved = command.state
    rates = None
    if joints is not None and command.joints is not None:
        rates = tuple(float(r) for r in (np.asarray(command.joints) - joints) / dt_s)
    if unicycle:
        v = moved.v_mps
        return Setpoint(
            v * float(np.cos(state.theta_rad)), v * float(np.sin(state.theta_rad)),
            moved.omega_radps, v, rates,
        )  # fmt: skip
    return Setpoint(moved.vel_mps[0], moved.vel_mps[1], moved.omega_radps, None, rates)


@dataclass(frozen=True)
class Carried:
    """An observation carried to the present: pose, joints, and the path it was carried over."""

    pose: tuple[float, float, float]
    joints: Array | None
    length_m: float
    turn_rad: float


def carried(pose: tuple[float, float, float], joints: Array | None, history: Sequence[Sent],
            start_s: float, end_s: float) -> Carried:  # fmt: skip
    """``pose`` and ``joints`` at ``start_s`` carried to ``end_s`` along the setpoints sent."""
    x, y, th = pose
    q = None if joints is None else np.array(joints, float)
    length = turn = 0.0
    for sent in history:
        a, b = max(start_s, sent.t_s), min(end_s, sent.t_s + sent.dt_s)
        if b <= a:
            continue
        h, sp = b - a, sent.setpoint
        if sp.v_mps is not None:
            x, y, th = arc_step(x, y, th, sp.v_mps, sp.omega_radps, h)
            length += abs(sp.v_mps) * h
        else:
            x, y, th = x + sp.vx_mps * h, y + sp.vy_mps * h, th + sp.omega_radps * h
            length += float(np.hypot(sp.vx_mps, sp.vy_mps)) * h
        turn += abs(sp.omega_radps) * h
        if q is not None and sp.joint_rates_radps is not None:
            q = q + np.asarray(sp.joint_rates_radps) * h
    return Carried((float(x), float(y), float(th)), q, length, turn)


def predicted(observation: Observation, received_s: float, now_s: float,
              history: Sequence[Sent], bounds: Uncertainty, unicycle: bool
              ) -> tuple[Carried, Estimate]:  # fmt: skip
    """The observation carried to ``now_s`` and how uncertain that estimate is (module
    docstring); the observation came in at ``received_s``."""
    pose = (observation.x_m, observation.y_m, observation.theta_rad)
    joints = None if observation.joints is None else np.asarray(observation.joints, float)
    stamp = observation.stamp_s if observation.stamp_s is not None else received_s
    if observation.stamp_s is None:
        stamp -= bounds.latency_s
    if stamp >= now_s:
        state = Carried(pose, joints, 0.0, 0.0)
    else:
        state = carried(pose, joints, history, stamp, now_s)
    if not bounds.any:
        return state, EXACT
    f = bounds.velocity_frac
    heading = bounds.heading_rad + f * state.turn_rad
    growth = f + (heading if unicycle else 0.0)
    position = bounds.position_m + growth * state.length_m
    if observation.stamp_s is None and bounds.latency_s > 0.0:
        # The true age is anywhere in [0, L]: the last L of motion once more.
        window = carried(pose, None, history, received_s - bounds.latency_s, received_s)
        position += (1.0 + growth) * window.length_m
        heading += (1.0 + f) * window.turn_rad
    return state, Estimate(position, heading, f)
