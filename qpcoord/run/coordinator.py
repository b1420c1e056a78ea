"""The online coordinator: measured states in, velocity setpoints out (docs/design.md "One run",
"Online coordination").

The caller owns time and the robots. Every sampling time ``dt`` it calls
:meth:`Coordinator.step` with what it measured; the coordinator

1. takes each observation, carried to the present over its latency with the setpoints it sent
   (:mod:`qpcoord.run.estimate`), as where the robot's last setpoint brought it: the way-pose
   bookkeeping after motion, deadlock and shortcut checks, the record;
2. does what one sampling time of the paper's procedure does: every robot's way-pose
   bookkeeping, then highest priority first its chord updates against what it must avoid
   (Eq. 2, Eq. 3; :mod:`qpcoord.run.neighbours`); the level plans of the bases that execute
   plans (:mod:`qpcoord.planning.levels`); every robot's nominal command;
3. passes the commands through the safety layer (:mod:`qpcoord.safety`, ``safety: on``), robust
   to the declared ``method.uncertainty``, and returns them as :class:`Setpoint` s.

:func:`qpcoord.solve` is this loop closed by qpcoord's simulated plants
(:mod:`qpcoord.run.simulate`). Robot kinds differ only behind
:class:`~qpcoord.agents.protocol.Agent`; this class never asks what a robot is.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from qpcoord.agents.factory import make_agents
from qpcoord.agents.protocol import Agent, Horizon, Sample
from qpcoord.errors import QpcoordError, ScenarioError
from qpcoord.geometry import Array, wrap_angle
from qpcoord.motion.base import BaseState
from qpcoord.motion.command import Command
from qpcoord.planning.levels import LevelPlanners, replan, static_planning_obstacles
from qpcoord.planning.priorities import ranked as ranked_robots
from qpcoord.planning.priorities import resolve_priorities
from qpcoord.planning.problem import PlannerSettings
from qpcoord.results.run import RunResult
from qpcoord.run.deadlocks import DeadlockMonitor, DeadlockSettings
from qpcoord.run.estimate import Observation, Sent, Setpoint, predicted, setpoint_of
from qpcoord.run.neighbours import NeighbourIndex, Snapshot
from qpcoord.run.recorder import Recorder, RunCounts
from qpcoord.run.shortcuts import ShortcutMonitor
from qpcoord.safety.bodies import SafetyBody
from qpcoord.safety.filter import SafetyFilter, SafetySettings
from qpcoord.safety.uncertainty import EXACT, Estimate
from qpcoord.scenario.schema import Pose, Robot, Scenario
from qpcoord.world.static import StaticWorld


@dataclass
class Track:
    """What the coordinator keeps of one robot between calls."""

    observation: Observation
    received_s: float
    sent: Command | None = None
    sent_s: float = 0.0
    #: The velocity state to place a robot with that has a new agent (a new goal) and so no
    #: command of its own to take its observation as the outcome of.
    moving: BaseState | None = None
    history: list[Sent] = field(default_factory=list)
    estimate: Estimate = EXACT
    #: Home under uncertain estimates: it holds still rather than chase the noise.
    holding: bool = False


def _unicycle(agent: Agent) -> bool:
    return agent.model.drive.is_nonholonomic


def observed_command(sent: Command, pose: tuple[float, float, float], joints: Array | None
                     ) -> Command:  # fmt: skip
    """``sent`` with the pose (and joints) the robot was observed at after executing it: its
    velocities stay the setpoint's (what the robot was told, and what limits the next one)."""
    x, y, th = pose
    state = replace(sent.state, x_m=x, y_m=y, theta_rad=th)
    arm = sent.joints if joints is None else joints
    q = sent.q
    if q is not None:
        yaw = q[2] + float(wrap_angle(th - sent.state.theta_rad))
        q = np.concatenate([[x, y, yaw], q[3:] if arm is None else arm])
    return Command(state, q, sent.rate, arm)


class Coordinator:
    """Coordinates the robots of a scenario online, one sampling time per :meth:`step`.

    >>> from qpcoord import Coordinator, Observation, load_scenario
    >>> c = Coordinator(load_scenario("problems/families/circle-n4-s0.yaml"))
    >>> setpoints = c.step(0.0, {name: Observation(*pose) for name, pose in c.poses().items()})
    >>> sorted(setpoints) == sorted(c.poses())
    True
    """

    def __init__(self, scenario: Scenario, update: str | None = None, *,
                 spatial_index: bool = True) -> None:  # fmt: skip
        """Robots, world and method from ``scenario``; ``update``: ``force`` or ``qp`` (default
        the scenario's). ``spatial_index=False`` hands every robot to every update (for
        benchmarks: same result)."""
        self._wall_start = time.perf_counter()
        m = scenario.method
        self.update = update or m.update
        self.dt_s = scenario.time.dt
        self.world = StaticWorld.from_spec(scenario.world)
        self._world_3d = self.world.field_3d()
        self._spatial_index = spatial_index
        self._iterations = m.iterations_for(self.update)
        # How far a way pose can move in a sampling time's updates: exact for the QP (its trust
        # region); the force step alpha |ef + rf| stays below it but deep inside obstacles.
        self._travel = self._iterations * m.trust_region * np.sqrt(2.0)
        self._d_r = m.d_r_for(self.update)
        self._settings = SafetySettings(margin_m=m.safety_margin, lookahead_m=m.safety_lookahead)
        self._planner_settings = PlannerSettings(
            knots=m.plan_knots, goal_tolerance_m=m.goal_tolerance, large_levels=m.large_levels
        )
        self._static_obstacles = static_planning_obstacles(self.world, self._planner_settings)
        self._ranked = ranked_robots(scenario)
        self.scenario = resolve_priorities(scenario, self.world)
        self.agents: list[Agent] = make_agents(self.scenario, self.update, self.world)
        self._tracks: dict[str, Track] = {}
        self._counts = RunCounts()
        self._steps = 0
        self._t_s = 0.0
        self.safety: SafetyFilter | None = None
        self._names_at_build: list[str] = []
        self._rebuild()

    # -- the fleet ---------------------------------------------------------------------------

    def _rebuild(self) -> None:
        """Everything sized by the fleet, anew: after it changed (its windows start over)."""
        m, n = self.scenario.method, len(self.agents)
        for k, agent in enumerate(self.agents):
            agent.index = k
        old = self.safety
        self.safety = SafetyFilter(self.world, n, self._settings) if m.safety else None
        if old is not None and self.safety is not None:
            names = [a.name for a in self.agents]
            for key in ("active", "infeasible", "braking", "recoveries"):
                before = dict(zip(self._names_at_build, getattr(old.stats, key), strict=True))
                getattr(self.safety.stats, key)[:] = [before.get(nm, 0) for nm in names]
        self._names_at_build = [a.name for a in self.agents]
        self._planners = LevelPlanners(self.dt_s, self.world.bounds, self._planner_settings)
        window = m.deadlock_window
        self._deadlocks = (
            DeadlockMonitor(
                n, self._d_r, DeadlockSettings(window_s=window), self._ranked, self.world
            )
            if window > 0
            else None
        )
        self._shortcuts = ShortcutMonitor(n, self.dt_s, world=self.world) if window > 0 else None
        self._recorder = Recorder(self.agents)

    def _agent(self, name: str) -> Agent:
        for a in self.agents:
            if a.name == name:
                return a
        raise KeyError(f"no robot named {name!r}")

    def _built(self, spec: Robot) -> Agent:
        """An agent for ``spec``, built as a run builds its robots."""
        single = self.scenario.model_copy(update={"robots": [spec]})
        return make_agents(single, self.update, self.world)[0]

    def set_goal(self, name: str, goal: Pose | Sequence[float]) -> None:
        """Send robot ``name`` to ``goal`` (a base pose ``[x, y, theta]`` or a :class:`Pose`):
        a new chord from where it is, along its guidance path."""
        agent, k = self._agent(name), [a.name for a in self.agents].index(name)
        goal = goal if isinstance(goal, Pose) else Pose(base=[float(v) for v in goal])
        sample = agent.sample()
        arm = None if sample.joints is None else [float(q) for q in sample.joints]
        if goal.arm is None and arm is not None:
            goal = Pose(base=goal.base, arm=self.scenario.robots[k].goal.arm)
        spec = self.scenario.robots[k].model_copy(update={
            "start": Pose(base=[float(v) for v in sample.pose], arm=arm), "goal": goal,
            "priority": agent.priority,
        })  # fmt: skip
        robots = list(self.scenario.robots)
        robots[k] = spec
        self.scenario = self.scenario.model_copy(update={"robots": robots})
        fresh = self._built(spec)
        fresh.place(agent.state, sample.joints)
        fresh.index = agent.index
        self.agents[k] = fresh
        track = self._tracks.get(name)
        if track is not None and track.sent is not None:
            # The new agent sent nothing yet: it is placed where it is observed next, moving
            # as the old one's last setpoint had it.
            track.moving, track.sent = track.sent.state, None

    def add_robot(self, spec: Robot, observation: Observation) -> None:
        """A robot joins where ``observation`` finds it (``spec.start`` is taken from it)."""
        if spec.name in {a.name for a in self.agents}:
            raise ScenarioError("add_robot", "name", f"a robot named {spec.name!r} is in the run")
        priority = spec.priority
        if priority == "auto":
            priority = 1 + max((a.priority for a in self.agents), default=0)
        arm = None if observation.joints is None else [float(q) for q in observation.joints]
        pose = [observation.x_m, observation.y_m, observation.theta_rad]
        spec = spec.model_copy(
            update={"start": Pose(base=pose, arm=arm or spec.start.arm), "priority": priority}
        )
        self.scenario = self.scenario.model_copy(update={"robots": [*self.scenario.robots, spec]})
        self.agents.append(self._built(spec))
        self._ranked = [*self._ranked, False]
        self._rebuild()
        self._take(spec.name, observation, self._t_s)

    def remove_robot(self, name: str) -> None:
        """Robot ``name`` leaves the run (the others no longer see it)."""
        k = [a.name for a in self.agents].index(name)
        del self.agents[k]
        self._ranked = [r for i, r in enumerate(self._ranked) if i != k]
        robots = [r for r in self.scenario.robots if r.name != name]
        self.scenario = self.scenario.model_copy(update={"robots": robots})
        self._tracks.pop(name, None)
        self._rebuild()

    # -- what it tells -----------------------------------------------------------------------

    def poses(self) -> dict[str, tuple[float, float, float]]:
        """Every robot's present base pose as the coordinator believes it."""
        return {a.name: (a.state.x_m, a.state.y_m, a.state.theta_rad) for a in self.agents}

    def chords(self) -> dict[str, Array]:
        """Every robot's present chord (M+2, D): to display, or to broadcast."""
        return {a.name: np.array(a.chord.poses, copy=True) for a in self.agents}

    def estimates(self) -> dict[str, Estimate]:
        """How uncertain every robot's present estimate is (what the safety layer grows by)."""
        return {a.name: self._tracks[a.name].estimate if a.name in self._tracks else EXACT
                for a in self.agents}  # fmt: skip

    @property
    def time_s(self) -> float | None:
        """The time of the last observation, ``None`` before the first."""
        return self._t_s if self._tracks else None

    @property
    def done(self) -> bool:
        """Every robot settled at its goal."""
        return all(a.settled(self.dt_s) for a in self.agents)

    # -- one sampling time -------------------------------------------------------------------

    def step(self, t_s: float, observations: Mapping[str, Observation]) -> dict[str, Setpoint]:
        """Take ``observations`` at time ``t_s`` and return every robot's setpoint for the next
        sampling time (:meth:`observe`, then :meth:`decide`)."""
        self.observe(t_s, observations)
        return self.decide(t_s)

    def observe(self, t_s: float, observations: Mapping[str, Observation],
                truth: Sequence[Sample] | None = None) -> None:  # fmt: skip
        """Take what was measured at ``t_s``; a robot missing keeps its last observation, aged.
        ``truth``: the true samples of every robot where a simulator knows them (the record
        and its metrics use them instead of the estimates)."""
        unknown = set(observations) - {a.name for a in self.agents}
        if unknown:
            raise KeyError(f"observations of robots not in the run: {sorted(unknown)}")
        for name, observation in observations.items():
            self._take(name, observation, t_s)
        for agent in self.agents:
            if agent.name not in self._tracks:
                raise KeyError(f"robot {agent.name!r} has never been observed")
            self._estimate(agent, t_s)
        self._t_s = t_s
        self._after_motion(t_s, truth)

    def _take(self, name: str, observation: Observation, t_s: float) -> None:
        """Keep ``observation`` as robot ``name``'s latest, its heading wrapped into [-pi, pi)
        (the representation of qpcoord's own states: an odometer's yaw that counts turns is
        the same heading)."""
        if not -np.pi <= observation.theta_rad < np.pi:  # a wrapped heading is kept bit for bit
            observation = replace(observation, theta_rad=float(wrap_angle(observation.theta_rad)))
        track = self._tracks.get(name)
        if track is None:
            self._tracks[name] = Track(observation, t_s)
        else:
            track.observation, track.received_s = observation, t_s

    def _estimate(self, agent: Agent, t_s: float) -> None:
        """The agent at its observation carried to ``t_s``, with the bookkeeping after motion."""
        track = self._tracks[agent.name]
        bounds = self.scenario.method.uncertainty
        now, track.estimate = predicted(
            track.observation, track.received_s, t_s, track.history, bounds, _unicycle(agent)
        )
        if track.sent is not None:
            command = observed_command(track.sent, now.pose, now.joints)
            agent.apply(command, track.sent_s, self.dt_s)
            return
        # Not sent a setpoint yet: at rest, at its old agent's velocity (a new goal), or at its
        # measured velocity (a unicycle's along its heading).
        obs = track.observation
        x, y, th = now.pose
        state = BaseState(x, y, th, omega_radps=obs.omega_radps or 0.0)
        if track.moving is not None:
            state = replace(track.moving, x_m=x, y_m=y, theta_rad=th)
            track.moving = None
        elif obs.vx_mps is not None or obs.vy_mps is not None:
            vel = (obs.vx_mps or 0.0, obs.vy_mps or 0.0)
            if _unicycle(agent):
                v = vel[0] * float(np.cos(th)) + vel[1] * float(np.sin(th))
                vel = (v * float(np.cos(th)), v * float(np.sin(th)))
            else:
                v = float(np.hypot(*vel))
            state = replace(state, vel_mps=vel, v_mps=v)
        agent.place(state, now.joints)

    def _after_motion(self, t_s: float, truth: Sequence[Sample] | None) -> None:
        self._recorder.record(t_s, truth, None if self.safety is None else self.safety.stats)
        if self._steps == 0:
            self._recorder.snapshot(t_s)
            return
        if self._deadlocks is not None:
            self._deadlocks.check(t_s, self.agents, self.dt_s)
        if self._shortcuts is not None:
            self._shortcuts.check(self._steps, self.agents)
        if self._steps % self.scenario.method.snapshot_every == 0 or self.done:
            self._recorder.snapshot(t_s)

    def decide(self, t_s: float) -> dict[str, Setpoint]:
        """Every robot's setpoint from ``t_s`` for one sampling time (module docstring, 2-3)."""
        m, dt, agents = self.scenario.method, self.dt_s, self.agents
        snapshot = Snapshot.take(agents, dt)
        cycle_start = time.perf_counter()
        for a in agents:
            a.prepare()
        index = NeighbourIndex(agents, snapshot, self.world, self._world_3d, m.repulsion,
                               self._d_r, self._travel, self._spatial_index)  # fmt: skip
        # Highest priority first (priorities change only when an automatic one is revised).
        for i in sorted(range(len(agents)), key=lambda i: agents[i].priority):
            report = agents[i].update(index.around(i), self._iterations)
            self._counts.solver_failures += report.failures
            self._counts.ee_line_failures += report.line_failures
        renew = self._steps % m.replan_every == 0 or any(a.needs_plan() for a in agents)
        horizon = Horizon(t_s, dt, m.plan_knots, renew)
        requests = [a.plan_request(horizon) for a in agents]
        planned = replan(requests, self._static_obstacles, t_s, self._planners, m.goal_tolerance)
        self._counts.solver_failures += planned.failures
        self._counts.relaxed_plans += planned.relaxed
        commands = [a.command(t_s, dt) for a in agents]
        if self.safety is not None or m.uncertainty.any:
            bodies = [self._body(a, c) for a, c in zip(agents, commands, strict=True)]
            if m.uncertainty.any:
                for k, a in enumerate(agents):
                    if self._holds(a, bodies[k].stop_reach_m(dt)):
                        commands[k] = bodies[k].brake(dt)
                        bodies[k] = self._body(a, commands[k])
            if self.safety is not None:
                commands = self.safety.filter(bodies, commands, dt)
        self._recorder.cycle_ms.append((time.perf_counter() - cycle_start) * 1e3)
        self._steps += 1
        return {a.name: self._send(a, c, t_s) for a, c in zip(agents, commands, strict=True)}

    def _body(self, agent: Agent, command: Command) -> SafetyBody:
        """How the safety layer sees ``agent``, with the uncertainty of its estimate."""
        body = agent.safety_body(command, self.dt_s, self._settings.lookahead_m)
        estimate = self._tracks[agent.name].estimate
        return body if estimate.exact else replace(body, estimate=estimate)

    def _holds(self, agent: Agent, reach_m: float) -> bool:
        """Whether it brakes to hold still at its goal, so as not to chase the noise of its
        observations: from when it is home by its position uncertainty and the distance it
        brakes in (``reach_m``; its true position then stays within the goal tolerance) until
        its estimate leaves the goal tolerance less that uncertainty."""
        track = self._tracks[agent.name]
        e = track.estimate.position_m
        track.holding = agent.home(e) if track.holding else agent.home(e + reach_m)
        return track.holding

    def _send(self, agent: Agent, command: Command, t_s: float) -> Setpoint:
        track = self._tracks[agent.name]
        joints = agent.sample().joints
        setpoint = setpoint_of(command, agent.state, joints, _unicycle(agent), self.dt_s)
        track.sent, track.sent_s = command, t_s
        track.history.append(Sent(t_s, self.dt_s, setpoint))
        # What any later observation can still need: back to the oldest stamp it may carry.
        keep_s = self.scenario.method.uncertainty.latency_s + self.dt_s
        oldest = min(t_s - keep_s, self._stamp(track))
        track.history = [s for s in track.history if s.t_s + s.dt_s > oldest]
        return setpoint

    def _stamp(self, track: Track) -> float:
        stamp = track.observation.stamp_s
        if stamp is None:
            return track.received_s - self.scenario.method.uncertainty.latency_s
        return stamp

    # -- what it has seen --------------------------------------------------------------------

    def result(self, wall_s: float | None = None) -> RunResult:
        """What it has seen as a :class:`RunResult` (the tables :func:`qpcoord.solve` writes),
        for the robots of the fleet since it last changed."""
        if not self._recorder.times:
            raise QpcoordError("no observation since the fleet last changed: nothing to report")
        counts = replace(self._counts)
        counts.planner_obstacles_dropped = self._planners.dropped
        monitor = self._deadlocks
        counts.priority_swaps = 0 if monitor is None else monitor.swaps
        counts.shortcuts = 0 if self._shortcuts is None else int(self._shortcuts.taken.sum())
        wall = time.perf_counter() - self._wall_start if wall_s is None else wall_s
        return self._recorder.result(
            self.scenario,
            self.update,
            self.world,
            counts,
            wall,
            self.safety,
            None if monitor is None else monitor.resolved,
        )
