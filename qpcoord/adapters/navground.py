"""qpcoord as a navground behaviour: behaviour type ``qpcoord``, judged by navground's records.

navground (``pip install navground``) simulates agents -- kinematics, state estimation, tasks,
collisions -- and asks each agent's behaviour for a command every control step. This module
registers behaviour type ``qpcoord`` (entry point group ``navground_behaviors``): every qpcoord
agent of a world joins one :class:`QpcoordGroup` when navground prepares it, whose
``compute_cmds`` runs once per step for all of them (when the first asks for its command)
through one :class:`~qpcoord.run.coordinator.Coordinator`:

* built on the first step from the members: each agent a qpcoord robot with its navground
  radius and speed limits and its drive (``Omni`` and other omnidirectional kinematics:
  holonomic; ``2WDiff`` and ``2WDiffDyn``: a unicycle whose wheel speeds are bounded,
  ``|v| + |w| B / 2 <= max_speed``, ``B`` the wheel axis), its goal its task's target (its
  heading, or the direction it arrives from); the discs and line obstacles its state estimation
  senses are the static world (lines as thin rectangles), inside a box around everything;
* every step it takes each member's pose (navground's estimate of it: with ``Odometry``, a noisy
  one) as the observation, and returns each setpoint as a ``Twist2``: a world-frame velocity for
  an omnidirectional agent, ``(v, 0)`` and ``w`` in the agent's frame for a unicycle; navground
  makes it feasible and actuates it. A target that moves (the next waypoint) is a new goal.

Properties (set from an experiment's YAML, read from the group's first member): ``update``,
``d_r``, ``way_poses``, ``safety``, ``priority`` (``one_level``, qpcoord's default; ``by_id``:
the agents' order), ``large_levels`` (``scp`` or ``sequential``), the declared uncertainty
(``position_uncertainty``, ``velocity_uncertainty``, ``latency``), and ``max_acceleration`` /
``max_angular_acceleration`` for agents whose navground kinematics have none (0: the catalog
model's).
"""

from __future__ import annotations

from typing import Any, ClassVar, SupportsFloat

import numpy as np
from navground import core

from qpcoord.geometry import Array
from qpcoord.run.coordinator import Coordinator
from qpcoord.run.estimate import Observation, Setpoint
from qpcoord.scenario import parse_scenario
from qpcoord.scenario.schema import MAX_STEPS, Scenario

#: Free space kept around the agents, goals and obstacles inside the world's box (m).
BOX_MARGIN_M = 3.0
#: A line obstacle becomes a rectangle this thick (m).
LINE_THICKNESS_M = 0.02
#: qpcoord settles within this share of the target's tolerance, so navground's task agrees.
TOLERANCE_SHARE = 0.9
#: The goal tolerance where a target gives none (m).
DEFAULT_TOLERANCE_M = 0.1
#: Kinematics types navground drives as unicycles with bounded wheel speeds.
WHEELED = ("2WDiff", "2WDiffDyn")


def _line_rectangle(p1: Array, p2: Array) -> list[list[float]]:
    """A line segment as a thin rectangle around it."""
    d = p2 - p1
    n = np.array([-d[1], d[0]]) / max(float(np.linalg.norm(d)), 1e-12) * LINE_THICKNESS_M / 2
    return [[float(v) for v in q] for q in (p1 - n, p2 - n, p2 + n, p1 + n)]


def _goal(member: core.Behavior) -> tuple[Array, float | None, float]:
    """A member's target position (its own where it has none), heading and tolerance."""
    target = member.target
    position = target.position
    goal = np.asarray(member.position if position is None else position, float)
    heading = target.orientation
    tolerance = target.position_tolerance or DEFAULT_TOLERANCE_M
    return goal, None if heading is None else float(heading), float(tolerance)


def goals(members: list[QpcoordBehavior]) -> list[tuple[Array, float | None]]:
    """Every member's goal and heading: its target's, unless that overlaps the goal of a member
    before it (navground's tasks may send agents to one spot); such a member waits where it is
    until the spot is free (the other's target moves on)."""
    out: list[tuple[Array, float | None]] = []
    radii = [float(m.radius) for m in members]
    for k, member in enumerate(members):
        goal, heading, _ = _goal(member)
        if any(np.linalg.norm(goal - g) < radii[k] + radii[j] for j, (g, _) in enumerate(out)):
            goal, heading = np.asarray(member.position, float), float(member.orientation)
        out.append((goal, heading))
    return out


def robot_entry(k: int, member: QpcoordBehavior, goal: Array, heading: float | None
                ) -> dict[str, Any]:  # fmt: skip
    """One member as a scenario robot: its footprint, limits, drive, start and goal."""
    kinematics: Any = member.kinematics
    kind = getattr(kinematics, "type", "")
    start = np.asarray(member.position, float)
    limits: dict[str, float] = {"radius_m": float(member.radius),
                                "v_max_mps": float(kinematics.max_speed)}  # fmt: skip
    if kind in WHEELED:
        axis = float(kinematics.wheel_axis)
        limits |= {"track_m": axis, "wheel_speed_max_mps": float(kinematics.max_speed),
                   "omega_max_radps": 2.0 * float(kinematics.max_speed) / axis}  # fmt: skip
        model, drive = "scout2", "skid-steer"
        backward = float(kinematics.max_backward_speed) if kinematics.can_move_backwards else 0.0
        if np.isfinite(backward):
            limits["v_reverse_max_mps"] = backward
        if heading is None:
            rel = goal - start
            heading = float(np.arctan2(rel[1], rel[0])) if np.linalg.norm(rel) > 0 else None
    else:
        model, drive = "xavier", "holonomic"
        if np.isfinite(kinematics.max_angular_speed) and kinematics.max_angular_speed > 0:
            limits["omega_max_radps"] = float(kinematics.max_angular_speed)
    if member.max_acceleration > 0:
        limits["a_max_mps2"] = float(member.max_acceleration)
    if member.max_angular_acceleration > 0:
        limits["alpha_max_radps2"] = float(member.max_angular_acceleration)
    theta = float(member.orientation)
    return {
        "name": f"agent{k:03d}", "model": model, "drive": drive, "limits": limits,
        "priority": k + 1 if member.priority == "by_id" else 1,
        "start": [float(start[0]), float(start[1]), theta],
        "goal": [float(goal[0]), float(goal[1]), theta if heading is None else heading],
    }  # fmt: skip


def world_entry(members: list[QpcoordBehavior], robots: list[dict[str, Any]]) -> dict[str, Any]:
    """The static world the members sense, in a box around everything."""
    discs: dict[tuple[float, ...], None] = {}
    lines: dict[tuple[float, ...], None] = {}
    for member in members:
        state = member.environment_state
        for disc in getattr(state, "static_obstacles", []):
            discs[(*(float(v) for v in disc.position), float(disc.radius))] = None
        for line in getattr(state, "line_obstacles", []):
            lines[(*(float(v) for v in line.p1), *(float(v) for v in line.p2))] = None
    points = [r["start"][:2] for r in robots] + [r["goal"][:2] for r in robots]
    points += [[x, y] for x, y, _ in discs] + [[a, b] for a, b, _, _ in lines]
    points += [[c, d] for _, _, c, d in lines]
    reach = max([r["limits"]["radius_m"] for r in robots] + [r for _, _, r in discs])
    lo = np.min(points, axis=0) - reach - BOX_MARGIN_M
    hi = np.max(points, axis=0) + reach + BOX_MARGIN_M
    obstacles: list[dict[str, Any]] = [
        {"circle": {"center": [x, y], "radius": r}} for x, y, r in discs if r > 0
    ]
    obstacles += [
        {"polygon": _line_rectangle(np.array([a, b]), np.array([c, d]))} for a, b, c, d in lines
    ]
    return {"bounds": [float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])],
            "obstacles": obstacles}  # fmt: skip


def scenario_of(members: list[QpcoordBehavior], dt_s: float) -> Scenario:
    """The members of a group as a qpcoord scenario (module docstring)."""
    first = members[0]
    robots = [
        robot_entry(k, m, g, h)
        for k, (m, (g, h)) in enumerate(zip(members, goals(members), strict=True))
    ]
    tolerance = min(_goal(m)[2] for m in members) * TOLERANCE_SHARE
    method: dict[str, Any] = {
        "update": first.update, "way_poses": int(first.way_poses), "safety": bool(first.safety),
        "large_levels": first.large_levels,
        "goal_tolerance": tolerance,
        "uncertainty": {"position_m": float(first.position_uncertainty),
                        "velocity_frac": float(first.velocity_uncertainty),
                        "latency_s": float(first.latency)},
    }  # fmt: skip
    if first.d_r > 0:
        method["d_r"] = float(first.d_r)
    data = {
        "name": "navground-world",
        "time": {"dt": float(dt_s), "limit": float(dt_s) * MAX_STEPS},
        "world": world_entry(members, robots),
        "method": method,
        "robots": robots,
    }
    return parse_scenario(data, source="navground world")


def twist(setpoint: Setpoint) -> core.Twist2:
    """A setpoint as navground's command: world frame, or a unicycle's own."""
    if setpoint.v_mps is not None:
        return core.Twist2((setpoint.v_mps, 0.0), setpoint.omega_radps, frame=core.Frame.relative)
    return core.Twist2((setpoint.vx_mps, setpoint.vy_mps), setpoint.omega_radps,
                       frame=core.Frame.absolute)  # fmt: skip


class QpcoordGroup:
    """The qpcoord agents of one world: one coordinator computes all their commands, once per
    control step, when the first of them asks for its own (the others then take theirs)."""

    def __init__(self) -> None:
        self.members: list[QpcoordBehavior] = []
        self.coordinator: Coordinator | None = None
        self._ids: list[int] = []
        self._goals: dict[str, Array] = {}
        self._t_s = 0.0
        self._pending: dict[int, core.Twist2] = {}

    def join(self, member: QpcoordBehavior) -> None:
        if all(m is not member for m in self.members):
            self.members.append(member)

    def leave(self, member: QpcoordBehavior) -> None:
        self.members = [m for m in self.members if m is not member]
        self._pending.pop(id(member), None)
        if not self.members:
            self.coordinator, self._ids, self._t_s = None, [], 0.0

    def command(self, member: QpcoordBehavior, time_step: SupportsFloat) -> core.Twist2:
        """``member``'s command of this step: a member that has taken its command of the last
        step starts the next (a member navground did not prepare joins then)."""
        if id(member) not in self._pending:
            self.join(member)
            commands = self.compute_cmds(time_step)
            self._pending = {id(m): c for m, c in zip(self.members, commands, strict=True)}
        return self._pending.pop(id(member))

    def compute_cmds(self, time_step: SupportsFloat) -> list[core.Twist2]:
        members = list(self.members)
        dt = float(time_step)
        if self.coordinator is None or [id(m) for m in members] != self._ids:
            scenario = scenario_of(members, dt)
            self.coordinator = Coordinator(scenario)
            self._ids = [id(m) for m in members]
            self._goals = {r.name: np.asarray(r.goal.base[:2]) for r in scenario.robots}
        names = list(self._goals)
        observations = {}
        for name, member, (goal, heading) in zip(names, members, goals(members), strict=True):
            x, y = (float(v) for v in member.position)
            observations[name] = Observation(x, y, float(member.orientation))
            if np.linalg.norm(goal - self._goals[name]) > 1e-9:
                self._goals[name] = goal
                theta = float(member.orientation) if heading is None else heading
                self.coordinator.set_goal(name, [float(goal[0]), float(goal[1]), theta])
        setpoints = self.coordinator.step(self._t_s, observations)
        self._t_s += dt
        return [twist(setpoints[name]) for name in names]


class QpcoordBehavior(core.Behavior, name="qpcoord"):
    """A navground agent coordinated by qpcoord with the other qpcoord agents of its world.

    A plain behaviour with its own group, not a ``BehaviorGroupMember``: navground (0.7) gives
    a Python group member no type name, so the properties of one could not be set from YAML.
    """

    #: The group of the world being run (navground runs one world at a time per thread).
    _group: ClassVar[QpcoordGroup | None] = None

    def __init__(self, kinematics: core.Kinematics | None = None, radius: float = 0.0) -> None:
        core.Behavior.__init__(self, kinematics, radius)
        self._update = "qp"
        self._d_r = 0.0
        self._way_poses = 20
        self._safety = True
        self._priority = "one_level"
        self._large_levels = "scp"
        self._position_uncertainty = 0.0
        self._velocity_uncertainty = 0.0
        self._latency = 0.0
        self._max_acceleration = 0.0
        self._max_angular_acceleration = 0.0
        self._state = core.GeometricState()

    @classmethod
    def group(cls) -> QpcoordGroup:
        if cls._group is None:
            cls._group = QpcoordGroup()
        return cls._group

    def get_environment_state(self) -> core.EnvironmentState:
        """Its own geometric state, which navground's state estimation fills (neighbours,
        discs, lines): the static world the group's coordinator is built with."""
        return self._state

    def prepare(self) -> None:
        core.Behavior.prepare(self)
        self.group().join(self)

    def close(self) -> None:
        self.group().leave(self)
        core.Behavior.close(self)

    def compute_cmd_internal(self, time_step: SupportsFloat) -> core.Twist2:
        return self.group().command(self, time_step)

    @property
    @core.register("qp", "qpcoord's chord update: qp or force")
    def update(self) -> str:
        return self._update

    @update.setter
    def update(self, value: str) -> None:
        self._update = value

    @property
    @core.register(0.0, "repulsion range d_r (m); 0: qpcoord's default for the update")
    def d_r(self) -> float:
        return self._d_r

    @d_r.setter
    def d_r(self, value: float) -> None:
        self._d_r = value

    @property
    @core.register(20, "interior way poses of every chord")
    def way_poses(self) -> int:
        return self._way_poses

    @way_poses.setter
    def way_poses(self, value: int) -> None:
        self._way_poses = value

    @property
    @core.register(True, "qpcoord's safety layer")
    def safety(self) -> bool:
        return self._safety

    @safety.setter
    def safety(self, value: bool) -> None:
        self._safety = value

    @property
    @core.register("scp", "a level of more than four unicycles: scp (together) or sequential")
    def large_levels(self) -> str:
        return self._large_levels

    @large_levels.setter
    def large_levels(self, value: str) -> None:
        self._large_levels = value

    @property
    @core.register("one_level", "priorities: one_level (all avoid all) or by_id")
    def priority(self) -> str:
        return self._priority

    @priority.setter
    def priority(self, value: str) -> None:
        self._priority = value

    @property
    @core.register(0.0, "declared bound on position errors (m)")
    def position_uncertainty(self) -> float:
        return self._position_uncertainty

    @position_uncertainty.setter
    def position_uncertainty(self, value: float) -> None:
        self._position_uncertainty = value

    @property
    @core.register(0.0, "declared bound on velocity errors (fraction of the command)")
    def velocity_uncertainty(self) -> float:
        return self._velocity_uncertainty

    @velocity_uncertainty.setter
    def velocity_uncertainty(self, value: float) -> None:
        self._velocity_uncertainty = value

    @property
    @core.register(0.0, "declared bound on the age of a pose (s)")
    def latency(self) -> float:
        return self._latency

    @latency.setter
    def latency(self, value: float) -> None:
        self._latency = value

    @property
    @core.register(0.0, "acceleration bound (m/s^2); 0: the catalog model's")
    def max_acceleration(self) -> float:
        return self._max_acceleration

    @max_acceleration.setter
    def max_acceleration(self, value: float) -> None:
        self._max_acceleration = value

    @property
    @core.register(0.0, "angular acceleration bound (rad/s^2); 0: the catalog model's")
    def max_angular_acceleration(self) -> float:
        return self._max_angular_acceleration

    @max_angular_acceleration.setter
    def max_angular_acceleration(self, value: float) -> None:
        self._max_angular_acceleration = value
