r"""A manipulator's arm in the shield: its control points kept clear in 3-D, in continuous time.

The shield (:mod:`qpcoord.safety.shield`) keeps every robot's *stopping trajectory* clear; for
a manipulator that trajectory includes its arm. The arm's backup policy is to **hold its joints**:
the drives bound joint speeds, not joint accelerations (a manipulator's drive may stop its
joints within one sampling time), so holding is within every bound, and it is a deterministic
state feedback, as the shield's induction needs. The arm then turns with its base, which brakes
as its own drive does (:mod:`qpcoord.safety.bodies`).

**Motion between samples.** Over a sampling time the base moves on its segment or arc and the
joints move at constant rates (the configuration's straight segment, as the drives step it).
Control point ``i`` then moves at most

.. math::

    L_i = s \,\frac{\varphi/2}{\sin(\varphi/2)} + |\Delta\theta|\,\big(\min(\rho_a, \rho_b)
          + L^{arm}_i\big) + L^{arm}_i, \qquad L^{arm}_i = \sum_k |\Delta q_k|\, l_{ik}

(``s`` the base's chord and ``phi = |Delta theta|`` its turn: the arc's length; ``rho`` the
point's horizontal distance from the base's axis at either end, which the arm's own motion
changes by at most ``L^arm``; ``l_ik`` the lever bounds of
:meth:`~qpcoord.robots.manipulator.Manipulator.levers`).

**Clearance in continuous time.** The clearance ``d`` of a sphere from a cylinder or prism is a
signed distance, 1-Lipschitz in the sphere's centre and in the obstacle's translation; along an
interval where the point moves at most ``L`` and the obstacle at most ``L_o``, with ``d_a`` and
``d_b`` at its ends,

.. math::

    \min_t d(t) \ge \tfrac12 (d_a + d_b - L - L_o).

The step itself, where the joints move, is split into sub-intervals so that this bound loses
little (the base's arc strays from the straight interpolation of the sub-samples by at most its
sagitta, ``(s/2) tan(phi/4)``, subtracted too); the braking part is rigid, one interval per sample.
Other robots are the metrics' vertical cylinders (footprint radius, catalog height), moving on
their own certified trajectories; the static world is extruded to its heights, walls included.
The base's own control point is left out: the base disc covers it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from qpcoord.geometry import Array, Index, wrap_angle
from qpcoord.motion.command import Command
from qpcoord.safety.bodies import SafetyBody
from qpcoord.world.obstacles3d import ObstacleField3D, cylinder_clearance

if TYPE_CHECKING:  # Pinocchio is imported only where a scenario has a manipulator.
    from qpcoord.robots.manipulator import Manipulator

#: The step's sub-intervals are made this short at most (m of control-point travel) ...
SUBSTEP_TRAVEL_M = 0.005
#: ... with at most this many of them.
MAX_SUBSTEPS = 64
#: The yaw joint's index in ``q = (x, y, yaw, q_arm)``.
YAW = 2


@dataclass(frozen=True)
class ArmBody:
    """A manipulator's arm for one sampling time of the shield.

    Attributes:
        kinematics: the arm's Pinocchio model.
        points: indices of the control points the shield keeps clear (all but the base's).
        radii_m: their radii.
        levers: (N, n) bounds on their speed per unit joint rate.
        joints: the arm joints now.
        joints_next: the arm joints after the step under the nominal command.
        rate_next: the drive's rate that goes with them.
        hold: the given command with the arm held where it is (and the heading as the base's
            backup policy turns it).
    """

    kinematics: Manipulator
    points: Index
    radii_m: Array
    levers: Array
    joints: Array
    joints_next: Array
    rate_next: float
    hold: Callable[[Command], Command]

    @property
    def reach_m(self) -> float:
        """How far the arm's spheres can reach horizontally from the base's axis."""
        return float((self.levers[:, YAW] + self.radii_m).max())

    def carried(self, command: Command) -> Command:
        """A base command with the arm moving as nominal."""
        return replace(command, joints=self.joints_next, rate=self.rate_next)


def arm_body(arm: Manipulator, joints: Array, joints_next: Array, rate_next: float,
             hold: Callable[[Command], Command]) -> ArmBody:  # fmt: skip
    """The arm of ``arm``'s kinematics at ``joints``, moving to ``joints_next`` this step."""
    keep = np.array([k for k, c in enumerate(arm.control_points) if c.name != "cp_base"], int)
    radii = np.array([arm.control_points[k].radius_m for k in keep])
    return ArmBody(arm, keep, radii, arm.levers()[keep], np.asarray(joints, float),
                   np.asarray(joints_next, float), rate_next, hold)  # fmt: skip


def with_arm(body: SafetyBody, arm: ArmBody) -> SafetyBody:
    """``body`` carrying ``arm``: every realised command moves the arm as nominal."""
    realise = body.realise
    return replace(body, arm=arm, realise=lambda u: arm.carried(realise(u)))


@dataclass(frozen=True)
class ArmTrajectory:
    """Control points along one candidate trajectory.

    Attributes:
        times: (T,) sample times in sampling times from now (fractions within the step).
        points: (T, N, 3) control-point positions.
        travel: (T-1, N) how far each point moves at most in each interval.
        sag: (T-1,) how far the true base strays from the sub-samples' interpolation.
    """

    times: Array
    points: Array
    travel: Array
    sag: Array


def arm_trajectory(body: SafetyBody, command: Command, dt_s: float) -> ArmTrajectory:
    """The arm's control points now, through the step under ``command``, then while the base
    brakes with the joints held where the step leaves them."""
    arm = body.arm
    assert arm is not None and command.joints is not None
    s0, s1 = body.state, command.state
    start = np.concatenate([[s0.x_m, s0.y_m, s0.theta_rad], arm.joints])
    end = np.concatenate(
        [[s1.x_m, s1.y_m, s0.theta_rad + wrap_angle(s1.theta_rad - s0.theta_rad)], command.joints]
    )
    stop = body.stopping.poses(s1, dt_s)
    arm_travel = np.abs(end[3:] - arm.joints) @ arm.levers[:, 3:].T
    chord = float(np.hypot(*(end[:2] - start[:2])))
    turn = abs(float(end[2] - start[2]))
    rough = (
        chord / float(_sinc(np.array(turn))) + turn * arm.levers[:, YAW].max() + arm_travel.max()
    )
    S = int(np.clip(np.ceil(rough / SUBSTEP_TRAVEL_M), 1, MAX_SUBSTEPS))
    frac = np.arange(S + 1) / S
    step_q = start + frac[:, None] * (end - start)
    stop_q = np.column_stack([stop, np.tile(command.joints, (stop.shape[0], 1))])
    configs = np.vstack([step_q, stop_q])
    times = np.concatenate([frac, 1.0 + np.arange(1, stop.shape[0] + 1)])
    points = np.stack([arm.kinematics.positions(q)[arm.points] for q in configs])
    rho = np.linalg.norm(points[..., :2] - configs[:, None, :2], axis=-1)
    d_xy = np.linalg.norm(np.diff(configs[:, :2], axis=0), axis=1)
    d_th = np.abs(np.diff(configs[:, 2]))
    joint_travel = np.abs(np.diff(configs[:, 3:], axis=0)) @ arm.levers[:, 3:].T
    base = d_xy / _sinc(d_th)
    lever = np.minimum(rho[:-1], rho[1:]) + joint_travel
    travel = base[:, None] + d_th[:, None] * lever + joint_travel
    sag = np.zeros(configs.shape[0] - 1)
    sag[:S] = 0.5 * chord * np.tan(turn / 4.0)
    return ArmTrajectory(times, points, travel, sag)


def _sinc(phi: Array) -> Array:
    """``sin(phi/2) / (phi/2)``: an arc's chord over its length (1 for a straight segment)."""
    half = 0.5 * np.asarray(phi, float)
    safe = np.where(half > 1e-9, half, 1.0)
    return np.asarray(np.where(half > 1e-9, np.sin(safe) / safe, 1.0))


def at_times(path: Array, times: Array) -> Array:
    """A sampled path (K, 2) at fractional sample times, straight between samples, held after
    its end."""
    k = np.clip(np.floor(times).astype(int), 0, path.shape[0] - 1)
    nxt = np.minimum(k + 1, path.shape[0] - 1)
    frac = np.clip(times - k, 0.0, 1.0)[:, None]
    return np.asarray(path[k] + frac * (path[nxt] - path[k]))


def held_until(arm: ArmTrajectory, end: float) -> ArmTrajectory:
    """The trajectory with the arm at rest where it ends, at the samples up to ``end``."""
    extra = np.arange(np.floor(arm.times[-1]) + 1.0, end + 0.5)
    if extra.size == 0:
        return arm
    K = extra.size
    return ArmTrajectory(
        np.concatenate([arm.times, extra]),
        np.concatenate([arm.points, np.repeat(arm.points[-1:], K, axis=0)]),
        np.concatenate([arm.travel, np.zeros((K, arm.travel.shape[1]))]),
        np.concatenate([arm.sag, np.zeros(K)]),
    )


def lower_bound(d: Array, travel: Array, moved: Array, sag: Array) -> float:
    """The smallest clearance over the trajectory in continuous time (module docstring), from
    the clearances ``d`` (T, N) at the samples."""
    if d.shape[0] < 2:
        return float(d.min())
    between = 0.5 * (d[:-1] + d[1:] - travel - moved[:, None]) - sag[:, None]
    return float(min(d.min(), between.min()))


def clearance_from_robot(arm: ArmTrajectory, radii_m: Array, path: Array, radius_m: float,
                         height_m: float) -> float:  # fmt: skip
    """Smallest clearance of the arm from a robot's cylinder moving along ``path`` (K, 2)."""
    arm = held_until(arm, path.shape[0] - 1)
    centres = at_times(path, arm.times)
    d = cylinder_clearance(arm.points, radii_m, centres, radius_m, height_m)
    moved = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    return lower_bound(d, arm.travel, moved, arm.sag)


def clearance_from_world(arm: ArmTrajectory, radii_m: Array, world: ObstacleField3D) -> float:
    """Smallest clearance of the arm from the static world (extruded obstacles and walls)."""
    if world.count == 0:
        return np.inf
    T, N, _ = arm.points.shape
    d, _ = world.clearance(arm.points.reshape(-1, 3), np.tile(radii_m, T))
    d = d.min(axis=1).reshape(T, N)
    return lower_bound(d, arm.travel, np.zeros(T - 1), arm.sag)
