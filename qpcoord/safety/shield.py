r"""The shield: every command the layer lets through keeps a way to stop without contact.

The barrier rows (:mod:`qpcoord.safety.barriers`) bound each pair's closing speed one pair at a
time; in a dense crowd a robot's rows can contradict each other (it cannot brake along every
normal at once) and the QP becomes infeasible, which a fallback on the rows alone cannot
repair. The shield closes that gap with a backup set (after Gurriet et al. 2018, "Towards a
framework for realizable safety critical control through active set invariance"; the backup
controller here is each drive's braking of :mod:`qpcoord.safety.bodies`).

**Invariant.** At every sample, for every pair of robots and every robot and static obstacle,
the *stopping trajectories* -- where each robot goes if from now on it brakes at its limit along
its own motion -- keep a clearance of at least ``margin`` in continuous time (the segments
between samples, :mod:`qpcoord.world.clearance`, the very function the metrics measure with).

**Step.** Each robot has a candidate command (nominal, or the QP's). Its trajectory is one step
under the candidate, then its stopping trajectory from the state that step reaches. While some
pair or obstacle conflicts (clearance < margin) and not both robots of the pair brake already,
the robots of the conflict switch to braking: the lower priority of a pair first (the higher one
keeps its command if that is enough), then the other; a robot against a static obstacle brakes.
Each round adds at least one robot, so it ends.

**Why it is safe.** Braking is a deterministic state feedback, so a braking robot's trajectory
now is the tail, one step on, of the trajectory certified at the previous sample; two braking
robots, or a braking robot and an obstacle, were certified clear then and stay so now. Every
other pair is checked now. By induction from the start (robots at rest, their trajectories
points), every executed step is part of a certified trajectory: no contact, in continuous time,
with any command the layer upstream produces -- nominal, QP solution or fallback.

**Errors within declared bounds** (``method.uncertainty``, :mod:`qpcoord.safety.uncertainty`).
Every footprint is grown by its *tube*: how far the true motion can stray from the trajectory
predicted from the estimate. A braking robot's backup is the sequence of braking setpoints
certified at the previous sample (its velocity state is its last setpoint, so braking from it
continues that sequence): its true motion stays in the tube certified then, so the shield
checks it with that tube (:class:`Certificates`), not one recentred on the new estimate. The
induction above then holds for the true footprints: no contact for any errors within the bounds.

**Recovery.** A robot whose estimate is inside a margin -- clearer than half the shield's margin
less its position uncertainty from no obstacle or robot, which the bounds rule out -- was pushed
there by something beyond them (or started too close). It is steered out along the clearance's
gradient as fast as its drive allows, never braked deeper; the robots it conflicts with yield.
Counted per robot in ``recovering``.

**Arms.** A manipulator's trajectory includes its arm's control points (its backup policy holds
the joints while the base brakes); they are checked against the other robots' cylinders and the
static world in 3-D, in continuous time, by :mod:`qpcoord.safety.arm`, and a conflict there is
settled like a conflict of bases.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from qpcoord.geometry import Array, Index
from qpcoord.motion.command import Command
from qpcoord.safety.arm import (
    ArmTrajectory,
    arm_trajectory,
    clearance_from_robot,
    clearance_from_world,
)
from qpcoord.safety.barriers import disc_normals, polygon_normals, wall_rows
from qpcoord.safety.bodies import HolonomicStopping, SafetyBody, braking_paths
from qpcoord.safety.uncertainty import arm_tube_m, path_length_m, tube_radius_m
from qpcoord.world.clearance import Geometry, listed_pair_clearance, obstacle_clearance
from qpcoord.world.static import StaticWorld


@dataclass(frozen=True)
class Certificates:
    """What the shield certified for every robot at the previous sample: its base centre from
    the present sample on (K, 2), and the radius of its footprint grown by its tube."""

    tails: dict[int, tuple[Array, float]]


@dataclass(frozen=True)
class ShieldOutcome:
    """The certified commands, which robots brake (their command replaced), which recover
    from inside a margin, and the certificates of this sample."""

    commands: list[Command]
    braking: NDArray[np.bool_]
    recovering: NDArray[np.bool_]
    certificates: Certificates | None = None


def trajectory(body: SafetyBody, command: Command, dt_s: float) -> Array:
    """(K, 2) base centre: now, after the command's step, then braking from there to rest."""
    moved = command.state
    return np.vstack([body.state.position, moved.position, body.stopping.path(moved, dt_s)])


def trajectories(bodies: Sequence[SafetyBody], commands: Sequence[Command], dt_s: float) -> Array:
    """(T, R, 2): every robot's :func:`trajectory`, held at its end once it has ended; the
    holonomic bases' all at once (:func:`~qpcoord.safety.bodies.braking_paths`)."""
    now = np.array([b.state.position for b in bodies])
    moved = np.array([c.state.position for c in commands])
    brakes = {k: b.stopping.brake_mps2 for k, b in enumerate(bodies)
              if isinstance(b.stopping, HolonomicStopping)}  # fmt: skip
    holonomic = list(brakes)
    others = [k for k in range(len(bodies)) if k not in brakes]
    batch = np.zeros((0, len(holonomic), 2))
    if holonomic:
        velocities = np.array([commands[k].state.vel_mps for k in holonomic], float)
        batch, _ = braking_paths(
            moved[holonomic], velocities, np.array(list(brakes.values())), dt_s
        )
    rest = [bodies[k].stopping.path(commands[k].state, dt_s) for k in others]
    T = 2 + max([batch.shape[0], *(p.shape[0] for p in rest)])
    out = np.empty((T, len(bodies), 2))
    out[0], out[1:] = now, moved
    out[2 : 2 + batch.shape[0], holonomic] = batch
    if batch.shape[0]:
        out[2 + batch.shape[0] :, holonomic] = batch[-1]
    for k, path in zip(others, rest, strict=True):
        out[2 : 2 + path.shape[0], k] = path
        if path.shape[0]:
            out[2 + path.shape[0] :, k] = path[-1]
    return out


def with_trajectory(positions: Array, k: int, path: Array) -> Array:
    """``positions`` (T, R, 2) with robot ``k``'s trajectory replaced by ``path`` (K, 2)."""
    if path.shape[0] > positions.shape[0]:
        grow = np.repeat(positions[-1:], path.shape[0] - positions.shape[0], axis=0)
        positions = np.concatenate([positions, grow])
    positions[: path.shape[0], k] = path
    positions[path.shape[0] :, k] = path[-1]
    return positions


def candidate_pairs(positions: Array, stop_reach_m: Array, footprints_m: Array,
                    margin_m: float) -> tuple[Index, Index]:  # fmt: skip
    """Pairs whose trajectories could come within the margin: each robot's (the candidate and
    the braking one, which stays within ``stop_reach_m``) lies in a disc around where it
    stands."""
    start = positions[0]
    extent = np.linalg.norm(positions - start, axis=2).max(axis=0)
    reach = np.maximum(extent, stop_reach_m) + footprints_m
    radius = 2.0 * float(reach.max()) + margin_m
    pairs = cKDTree(start).query_pairs(radius, output_type="ndarray").reshape(-1, 2)
    i, j = pairs[:, 0], pairs[:, 1]
    near = np.linalg.norm(start[i] - start[j], axis=1) < reach[i] + reach[j] + margin_m
    return i[near], j[near]


def clearances(positions: Array, geometry: Geometry, i: Index, j: Index
               ) -> tuple[Array, Array]:  # fmt: skip
    """Smallest continuous clearance along the trajectories ``positions`` (T, R, 2) of the
    pairs ``(i, j)`` (K,) and of every robot from the static world (R,)."""
    pairs = listed_pair_clearance(positions, geometry.radii_m, i, j).min(axis=0)
    static = obstacle_clearance(positions, geometry).min(axis=(0, 2))
    return pairs, static


def arm_partners(arms: Sequence[int], i: Index, j: Index) -> tuple[Index, Index]:
    """Pairs ``(a, b)``: every manipulator ``a`` with each robot ``b`` it is a candidate pair of."""
    ai: list[int] = []
    aj: list[int] = []
    for a in arms:
        partners = np.concatenate([j[i == a], i[j == a]])
        ai += [a] * partners.size
        aj += [int(b) for b in partners]
    return np.array(ai, int), np.array(aj, int)


def trajectory_turn_rad(body: SafetyBody, command: Command, dt_s: float) -> float:
    """How far the heading turns along :func:`trajectory`: the step, then braking."""
    stop = body.stopping.poses(command.state, dt_s)
    headings = np.concatenate([[command.state.theta_rad], stop[:, 2]])
    return abs(command.state.omega_radps) * dt_s + float(np.abs(np.diff(headings)).sum())


def tube_of(body: SafetyBody, command: Command, path: Array, dt_s: float) -> float:
    """The tube radius of ``body`` along ``path``, its trajectory under ``command``."""
    if body.estimate.exact:
        return 0.0
    turn = trajectory_turn_rad(body, command, dt_s) if body.unicycle else 0.0
    return tube_radius_m(body.estimate, path_length_m(path), turn, body.unicycle)


def static_normals(points: Array, world: StaticWorld) -> tuple[Array, Array]:
    """Gaps (N, K) of points from every static disc, polygon and wall, and the unit normals
    (N, K, 2) along which each gap grows."""
    gaps, normals = [], []
    if world.circle_radii_m.size:
        dist, n = disc_normals(points, world.circle_centres)
        gaps.append(dist - world.circle_radii_m[None])
        normals.append(n)
    if world.polygons:
        d, n = polygon_normals(points, world)
        gaps.append(d)
        normals.append(n)
    wall_gaps, wall_n = wall_rows(points, world.bounds)
    gaps.append(wall_gaps)
    normals.append(np.broadcast_to(wall_n[None], (points.shape[0], 4, 2)))
    return np.concatenate(gaps, axis=1), np.concatenate(normals, axis=1)


def inside_margins(bodies: Sequence[SafetyBody], world: StaticWorld, margin_m: float
                   ) -> tuple[NDArray[np.bool_], Array]:  # fmt: skip
    """Which robots' estimates are inside a margin (module docstring, "Recovery"), and for each
    the direction (R, 2) that leads out: the sum of the normals it is inside, by depth."""
    P = np.array([b.state.position for b in bodies])
    r = np.array([b.footprint_m for b in bodies])
    e = np.array([b.estimate.position_m for b in bodies])
    limit = 0.5 * margin_m
    gaps, normals = static_normals(P, world)
    depth = np.maximum(limit - e[:, None] - (gaps - r[:, None]), 0.0)
    out = np.einsum("rk,rkd->rd", depth, normals)
    inside = depth.max(axis=1) > 0.0
    if len(bodies) > 1:
        pairs = cKDTree(P).query_pairs(2.0 * float(r.max()) + margin_m, output_type="ndarray")
        for a, b in pairs.reshape(-1, 2):
            rel = P[a] - P[b]
            d = float(np.linalg.norm(rel))
            depth_ab = limit - e[a] - e[b] - (d - r[a] - r[b])
            if depth_ab > 0.0:
                n = rel / d if d > 1e-12 else np.array([1.0, 0.0])
                out[a] += depth_ab * n
                out[b] -= depth_ab * n
                inside[a] = inside[b] = True
    return inside, out


def recovery_command(body: SafetyBody, direction: Array, dt_s: float) -> Command:
    """The command that moves ``body``'s point along ``direction`` as fast as its drive allows
    this step: from its present velocity toward full speed along it, as far as its bounds let."""
    norm = float(np.linalg.norm(direction))
    if norm <= 0.0:
        return body.brake(dt_s)
    u0 = np.asarray(body.velocity_mps, float)
    target = direction / norm * body.speed_max_mps
    G, h = body.bounds
    step = target - u0
    slack = h - G @ u0
    rate = G @ step
    with np.errstate(divide="ignore", invalid="ignore"):
        limits = np.where(rate > 0.0, np.maximum(slack, 0.0) / rate, np.inf)
    u = u0 + float(min(1.0, limits.min(initial=np.inf))) * step
    command = body.realise(u)
    return command if body.arm is None else body.arm.hold(command)


def shield(bodies: Sequence[SafetyBody], commands: Sequence[Command], world: StaticWorld,
           dt_s: float, margin_m: float, certified: Certificates | None = None
           ) -> ShieldOutcome:  # fmt: skip
    """The commands with every conflicting robot braking instead (module docstring); a
    manipulator's arm is checked along with its base (:mod:`qpcoord.safety.arm`).

    ``certified``: the previous sample's certificates, with which robots with uncertain
    estimates brake (they are returned for the next sample when any estimate is uncertain).
    """
    n = len(bodies)
    out = list(commands)
    if n == 0:
        return ShieldOutcome(out, np.zeros(0, bool), np.zeros(0, bool))
    robust = any(not b.estimate.exact for b in bodies)
    tails = certified.tails if (robust and certified is not None) else {}
    recovering, directions = inside_margins(bodies, world, margin_m)
    for k in map(int, np.flatnonzero(recovering)):
        out[k] = recovery_command(bodies[k], directions[k], dt_s)
    footprints = np.array([b.footprint_m for b in bodies])
    extents = np.array([max(b.footprint_m, b.arm.reach_m) if b.arm else b.footprint_m
                        for b in bodies])  # fmt: skip
    positions = trajectories(bodies, out, dt_s)
    tubes = np.array([tube_of(b, out[k], positions[:, k], dt_s) for k, b in enumerate(bodies)])
    radii = footprints + tubes
    reach = extents + tubes
    for k, (tail, radius) in tails.items():
        if k < n:
            extent = float(np.linalg.norm(tail - positions[0, k], axis=1).max())
            reach[k] = max(reach[k], extent + radius)
    geometry = Geometry.of(world, radii)
    i, j = candidate_pairs(positions, np.array([b.stop_reach_m(dt_s) for b in bodies]),
                           reach, margin_m)  # fmt: skip
    arms = [k for k, b in enumerate(bodies) if b.arm is not None]
    arm_paths: dict[int, ArmTrajectory] = {k: arm_trajectory(bodies[k], out[k], dt_s) for k in arms}
    arm_grow = {k: _arm_tube(bodies[k], out[k], tubes[k], dt_s) for k in arms}
    ai, aj = arm_partners(arms, i, j)
    world_3d = world.field_3d() if arms else None
    braking: NDArray[np.bool_] = np.zeros(n, bool)
    priority = np.array([b.priority for b in bodies])
    for _ in range(n + 1):
        pairs, static = clearances(positions, geometry, i, j)
        arm_pairs = np.array([
            clearance_from_robot(arm_paths[a], _radii(bodies[a]) + arm_grow[a], positions[:, b],
                                 radii[b], bodies[b].height_m)
            for a, b in zip(ai, aj, strict=True)
        ])  # fmt: skip
        for a in arms:
            assert world_3d is not None
            static[a] = min(
                static[a],
                clearance_from_world(arm_paths[a], _radii(bodies[a]) + arm_grow[a], world_3d),
            )
        pi, pj = np.concatenate([i, ai]), np.concatenate([j, aj])
        values = np.concatenate([pairs, arm_pairs]) if arm_pairs.size else pairs
        settled = braking | recovering
        open_pair = (values < margin_m) & ~(settled[pi] & settled[pj])
        add = (static < margin_m) & ~settled
        for a, b in zip(pi[open_pair], pj[open_pair], strict=True):
            if settled[a] or settled[b]:
                add[b if settled[a] else a] = True
            else:
                # The lower robot yields first (larger number; the later one on a tie).
                add[b if (priority[b], b) > (priority[a], a) else a] = True
        add &= ~settled
        if not add.any():
            break
        for k in map(int, np.flatnonzero(add)):
            out[k] = bodies[k].brake(dt_s)
            if k in tails:
                # It continues the braking certified at the previous sample: that tube holds it.
                tail, radii[k] = tails[k]
                positions = with_trajectory(positions, k, tail)
                geometry = replace(geometry, radii_m=radii)
            else:
                path = trajectory(bodies[k], out[k], dt_s)
                positions = with_trajectory(positions, k, path)
                if robust:
                    radii[k] = footprints[k] + tube_of(bodies[k], out[k], path, dt_s)
                    geometry = replace(geometry, radii_m=radii)
            if k in arm_paths:
                arm_paths[k] = arm_trajectory(bodies[k], out[k], dt_s)
        braking |= add
    certificates = (
        Certificates({k: (positions[1:, k].copy(), float(radii[k])) for k in range(n)})
        if robust
        else None
    )
    return ShieldOutcome(out, braking, recovering, certificates)


def _arm_tube(body: SafetyBody, command: Command, tube_m: float, dt_s: float) -> float:
    """What the errors add to an arm's control points: its base's tube, and the heading and
    joint rate errors at its reach (:func:`~qpcoord.safety.uncertainty.arm_tube_m`)."""
    if body.estimate.exact:
        return 0.0
    assert body.arm is not None and command.joints is not None
    travel = float(np.abs(command.joints - body.arm.joints).sum())
    turn = trajectory_turn_rad(body, command, dt_s)
    return tube_m + arm_tube_m(body.estimate, body.arm.reach_m, turn, travel)


def _radii(body: SafetyBody) -> Array:
    assert body.arm is not None
    return body.arm.radii_m
