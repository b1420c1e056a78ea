r"""How far a robot's true motion can stray from what the safety layer predicts for it.

The layer predicts every robot from its *estimate* (the coordinator's observation, carried to
the present over its latency) and the setpoints it sends. ``method.uncertainty`` declares the
errors that estimate and the robot's execution may have:

* the true base position is within ``e_p`` of the estimate, the true heading within ``e_th``
  (the observation's own errors, plus what the setpoints executed since the observation was
  taken can add, :func:`qpcoord.run.estimate.predicted`);
* every executed velocity, turn rate and joint rate is off its setpoint by at most ``f`` of
  the setpoint's size (``|v_exec - v| <= f |v|``), held over each step.

**Tube.** Let a robot execute a sequence of setpoints whose nominal motion (from the estimate)
is ``X(t)`` with path length ``s(t)``. A holonomic base takes world-frame velocities, so its true
position ``p(t) = p(0) + int v_exec`` obeys

.. math::  |p(t) - X(t)| \le e_p + f\,s(t).

A unicycle executes speeds along its true heading; with ``|v_exec e(th_true) - v e(th)| <=
f |v| + |v| |th_true - th|`` and ``|th_true - th| <= e_th + f Theta(t)`` (``Theta`` the nominal
turn so far),

.. math::  |p(t) - X(t)| \le e_p + (f + e_{th} + f\,\Theta(t))\, s(t).

The shield (:mod:`qpcoord.safety.shield`) keeps every robot's footprint grown by the tube radius
at the end of its trajectory (a bound for every ``t``) clear of every other's, and of the
static world: so the true footprints never touch while the errors stay within the bounds. An
arm's control points move with the base, turn with the heading error and with the joint rate
errors: their tube adds ``reach (e_th + f Theta) + f sum_k |dq_k| reach`` (every joint turns
the points beyond it by its error, at a lever below the arm's reach).

With every bound 0 all of this is exactly 0: the layer is the error-free one, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qpcoord.geometry import Array


@dataclass(frozen=True)
class Estimate:
    """How well a robot's present state is known, and how well it executes setpoints.

    Attributes:
        position_m: the true base position is within this of the estimate.
        heading_rad: the true heading is within this of the estimate.
        velocity_frac: every executed rate is within this fraction of its setpoint's size.
    """

    position_m: float = 0.0
    heading_rad: float = 0.0
    velocity_frac: float = 0.0

    @property
    def exact(self) -> bool:
        return self.position_m == 0.0 and self.heading_rad == 0.0 and self.velocity_frac == 0.0


EXACT = Estimate()


def path_length_m(path: Array) -> float:
    """Length of a sampled path (K, 2)."""
    if path.shape[0] < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def tube_radius_m(estimate: Estimate, length_m: float, turn_rad: float, unicycle: bool) -> float:
    """How far the true position can be from a nominal motion of ``length_m`` that turns by
    ``turn_rad`` (module docstring); exactly 0 for an exact estimate."""
    if estimate.exact:
        return 0.0
    growth = estimate.velocity_frac
    if unicycle:
        growth += estimate.heading_rad + estimate.velocity_frac * turn_rad
    return estimate.position_m + growth * length_m


def arm_tube_m(estimate: Estimate, reach_m: float, turn_rad: float, joint_travel_rad: float
               ) -> float:  # fmt: skip
    """What an arm's control points add to their base's tube: the heading error and the joint
    rate errors at the arm's reach."""
    if estimate.exact:
        return 0.0
    f = estimate.velocity_frac
    return reach_m * (estimate.heading_rad + f * turn_rad + f * joint_travel_rad)
