"""Bases whose chord is planar: a holonomic base that follows its chord, and a nonholonomic
(differential-drive or skid-steer) base that executes time-indexed plans through its tracker.

Both relax the same planar chord (Eq. 2, Eq. 3 against :func:`~qpcoord.agents.fields.planar_field`)
and keep the same way-pose bookkeeping (paper Sect. 3); they differ in how they move:

* :class:`HolonomicAgent` follows the chord within its speed and acceleration bounds
  (:class:`~qpcoord.motion.base.HolonomicDrive`); the level planner predicts it by rolling that
  drive out along the present chord;
* :class:`TrackedAgent` tracks a plan with its LQR tracker and python-control plant
  (:class:`~qpcoord.motion.tracked.TrackedBase`); the plan comes from the CasADi level NLP every
  ``replan_every`` sampling times (``base_planner: casadi``) or from its chord as the look-ahead
  law would follow it, every sampling time (``base_planner: chord``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property, partial

import numpy as np

from qpcoord.agents.fields import planar_field
from qpcoord.agents.protocol import AgentOutcome, Command, Horizon, Sample, Surroundings
from qpcoord.chords.chord import Chord, Modification
from qpcoord.chords.forces import ChordParams
from qpcoord.geometry import Array, closest_on_segments, polyline_length, wrap_angle
from qpcoord.motion.base import BaseState, HolonomicDrive, UnicycleDrive, unicycle_limits
from qpcoord.motion.tracked import PASS_RADIUS_TRACKED_M, TrackedBase, rollout
from qpcoord.planning.guidance import Guidance
from qpcoord.planning.levels import PlanningRobot
from qpcoord.robots.model import RobotModel
from qpcoord.safety.bodies import SafetyBody, holonomic_body, unicycle_body
from qpcoord.scenario.schema import Method, Robot
from qpcoord.updates.protocol import ChordUpdate, UpdateReport
from qpcoord.updates.registry import make_update
from qpcoord.world.static import StaticWorld

#: The shares of its pass radius a tracked base's reroute keeps from its blockers, in turn.
PASS_SHARES = (1.0, 0.5, 0.25)


def distance_to_polyline(point: Array, path: Array) -> float:
    """Distance of a point from a polyline (P, D)."""
    if path.shape[0] < 2:
        return float(np.linalg.norm(point - path[0]))
    c = closest_on_segments(point[None], path[:-1], path[1:])[0]
    return float(np.min(np.linalg.norm(c - point, axis=1)))


def at_goal_pose(
    state: BaseState, goal: Array, goal_heading_rad: float, model: RobotModel, method: Method,
    dt_s: float,
) -> bool:  # fmt: skip
    """Within the goal and heading tolerances, and slower than one step of braking."""
    return (
        float(np.linalg.norm(state.position - goal)) <= method.goal_tolerance
        and abs(float(wrap_angle(state.theta_rad - goal_heading_rad))) <= method.heading_tolerance
        and abs(state.v_mps) <= model.a_max_mps2 * dt_s
    )


def near_goal_pose(state: BaseState, goal: Array, goal_heading_rad: float, method: Method,
                   slack_m: float) -> bool:  # fmt: skip
    """Within the goal tolerance less ``slack_m`` and the heading tolerance, at any speed."""
    return (
        float(np.linalg.norm(state.position - goal)) <= method.goal_tolerance - slack_m
        and abs(float(wrap_angle(state.theta_rad - goal_heading_rad))) <= method.heading_tolerance
    )


def moved_holonomic(state: BaseState, nominal: BaseState, u: Array, dt_s: float) -> BaseState:
    """A holonomic base after ``dt_s`` at velocity ``u`` (heading as the nominal command)."""
    p = state.position + u * dt_s
    return replace(
        nominal, x_m=float(p[0]), y_m=float(p[1]), vel_mps=(float(u[0]), float(u[1])),
        v_mps=float(np.linalg.norm(u)),
    )  # fmt: skip


def tracked_body(model: RobotModel, base: TrackedBase, state: BaseState, command: Command,
                 dt_s: float, lookahead_m: float, priority: int) -> SafetyBody:  # fmt: skip
    """A tracked base for the safety layer: a safe ``(v, w)`` goes through its plant."""

    def realise(vw: Array) -> Command:
        v, w = unicycle_limits(model, float(vw[0]), float(vw[1]), state.v_mps,
                               state.omega_radps, dt_s)  # fmt: skip
        return Command(base.integrate(state, np.array([v, w]), dt_s))

    return unicycle_body(model, state, command.state, dt_s, lookahead_m, priority, realise)


@dataclass
class PlanarAgent(ABC):
    """What every planar base shares: its chord, its update and its bookkeeping; subclasses
    say how the base moves."""

    index: int
    name: str
    priority: int
    model: RobotModel
    state: BaseState
    chord: Chord
    goal: Array
    goal_heading_rad: float
    params: ChordParams
    updater: ChordUpdate
    static_ranges_m: Array
    method: Method
    world: StaticWorld
    tracking_err_max_m: float = 0.0
    #: The guidance path the chord was last laid along by a reroute or a shortcut: the ranges
    #: toward what does not move are the clearances it keeps (:mod:`qpcoord.agents.fields`).
    route: Array | None = None

    @property
    @abstractmethod
    def pass_radius_m(self) -> float:
        """Way poses this close count as passed."""

    @abstractmethod
    def needs_plan(self) -> bool: ...

    @abstractmethod
    def plan_request(self, horizon: Horizon) -> PlanningRobot: ...

    @abstractmethod
    def command(self, t_s: float, dt_s: float) -> Command: ...

    @abstractmethod
    def safety_body(self, command: Command, dt_s: float, lookahead_m: float) -> SafetyBody: ...

    @abstractmethod
    def apply(self, command: Command, t_s: float, dt_s: float) -> None: ...

    @property
    def base_chord(self) -> Array:
        return np.asarray(self.chord.poses[:, :2])

    def reach_points(self) -> tuple[Array, float]:
        return self.base_chord, self.model.radius_m

    def _reach_m(self) -> float:
        return max(self.method.reach, self.pass_radius_m)

    def prepare(self) -> None:
        if self.chord.modification is Modification.FIRST:
            self.chord.reanchor(self.state.position, self._reach_m())

    def update(self, near: Surroundings, iterations: int) -> UpdateReport:
        field = planar_field(near, self.chord, self.goal, self.model.radius_m,
                             self.model.v_max_mps, self.static_ranges_m, self.route)  # fmt: skip
        return self.updater.update(self.chord, field, self.params, iterations)

    def _planning_robot(self, path: Array) -> PlanningRobot:
        return PlanningRobot(
            self.index, self.priority, self.model, self.state, path[:, :2], self.goal_heading_rad
        )

    def _moved(self, error_m: float) -> None:
        """Bookkeeping after a motion: the tracking error, and the way poses passed."""
        self.tracking_err_max_m = max(self.tracking_err_max_m, error_m)
        if self.chord.modification is not Modification.FIRST:
            self.chord.mark_passed(self.state.position, self._reach_m())

    def place(self, state: BaseState, joints: Array | None) -> None:
        self.state = state

    def home(self, slack_m: float) -> bool:
        return near_goal_pose(self.state, self.goal, self.goal_heading_rad, self.method, slack_m)

    def settled(self, dt_s: float) -> bool:
        return at_goal_pose(
            self.state, self.goal, self.goal_heading_rad, self.model, self.method, dt_s
        )

    def reroute(self, centres: Array, radii_m: Array, *, fallback: bool = True) -> bool:
        # A base that follows its plan within its pass radius (a tracked unicycle) keeps that
        # much more from the blockers where a path does: a detour that threads a gap barely
        # wider than the robot is one it cannot follow. Where no path keeps all of it, the
        # path that keeps half or a quarter of it (a shortest path hugs the blockers it passes,
        # so any room it keeps is room the tracker has). Else, and for a holonomic base, the
        # guidance margin; with no path at all, the straight segment (as Guidance.path).
        here, radius = self.state.position, self.model.radius_m
        shares = (*PASS_SHARES, 0.0) if self.pass_radius_m > 0.0 else (0.0,)
        for share in shares:
            wide = self.world.with_discs(centres, radii_m + share * self.pass_radius_m)
            found = Guidance(wide, radius).route(here, self.goal)
            if found is not None:
                self._lay(found)
                return True
        if not fallback:
            return False
        # Even a straight path is a new chord: a stuck chord can be bunched in a pocket of
        # Eq. 3 with a free way out (the ranges it is laid with then keep it straight).
        self._lay(np.stack([here, self.goal]).astype(float))
        return False

    def _lay(self, path: Array) -> None:
        """The chord along a guidance path, and the ranges toward what does not move that keep
        it an equilibrium of Eq. 3: the clearances it keeps, at most ``d_r``."""
        poses, pinned = self.guidance.chord_along(path, self.method.way_poses)
        self.chord = Chord(poses, self.chord.modification, pinned=pinned)
        self.route = path
        self.static_ranges_m = self.world.ranges_along(path, self.model.radius_m, self.params.d_r_m)

    @cached_property
    def guidance(self) -> Guidance:
        """Shortest paths among the static obstacles for this robot (built once)."""
        return Guidance.shared(self.world, self.model.radius_m)

    def shortcut(self, accept: Callable[[Array], bool], slack: float, min_gain_m: float,
                 centres: Array, radii_m: Array) -> bool:  # fmt: skip
        here = self.state.position
        remaining = polyline_length(self.chord.path_from(here))
        # The straight distance bounds the guidance path from below: most checks end here.
        if remaining <= (1.0 + slack) * float(np.linalg.norm(self.goal - here)) + min_gain_m:
            return False
        guidance = (
            Guidance(self.world.with_discs(centres, radii_m), self.model.radius_m)
            if radii_m.size
            else self.guidance
        )
        path = guidance.path(here, self.goal)
        if remaining <= (1.0 + slack) * polyline_length(path) + min_gain_m or not accept(path):
            return False
        self._lay(path)
        return True

    def sample(self) -> Sample:
        s = self.state
        return Sample(np.array([s.x_m, s.y_m, s.theta_rad]))

    def outcome(self) -> AgentOutcome:
        return AgentOutcome(self.tracking_err_max_m, np.nan, np.nan, True)

    def arm_clearance(
        self, poses: Array, joints: Array | None, others: Array, radii_m: Array, heights_m: Array
    ) -> Array | None:
        return None


@dataclass
class HolonomicAgent(PlanarAgent):
    """A base that moves in any direction and follows its chord directly (Xavier)."""

    drive: HolonomicDrive | None = None
    _path: Array | None = None

    @property
    def pass_radius_m(self) -> float:
        assert self.drive is not None
        return self.drive.pass_radius_m

    def needs_plan(self) -> bool:
        return False

    def plan_request(self, horizon: Horizon) -> PlanningRobot:
        assert self.drive is not None
        drive, state, heading = self.drive, self.state, self.goal_heading_rad
        path = self.chord.path_from(state.position)
        robot = self._planning_robot(path)
        robot.predict = lambda: rollout(
            drive, state, path, heading, horizon.t_s, horizon.dt_s, horizon.knots
        ).states[:, :2]
        return robot

    def command(self, t_s: float, dt_s: float) -> Command:
        assert self.drive is not None
        self._path = self.chord.path_from(self.state.position)
        return Command(self.drive.step(self.state, self._path, self.goal_heading_rad, dt_s))

    def safety_body(self, command: Command, dt_s: float, lookahead_m: float) -> SafetyBody:
        return holonomic_body(
            self.model, self.state, command.state, dt_s, self.priority,
            lambda u: Command(moved_holonomic(self.state, command.state, u, dt_s)),
        )  # fmt: skip

    def apply(self, command: Command, t_s: float, dt_s: float) -> None:
        path = self._path if self._path is not None else self.chord.path_from(self.state.position)
        self.state = command.state
        self._moved(distance_to_polyline(self.state.position, path))


@dataclass
class TrackedAgent(PlanarAgent):
    """A differential-drive or skid-steer base executing plans through its tracker."""

    base: TrackedBase | None = None

    @property
    def pass_radius_m(self) -> float:
        return PASS_RADIUS_TRACKED_M

    def _base(self) -> TrackedBase:
        assert self.base is not None
        return self.base

    def needs_plan(self) -> bool:
        return self._base().plan is None

    def plan_request(self, horizon: Horizon) -> PlanningRobot:
        base = self._base()
        path = self.chord.path_from(self.state.position)
        robot = self._planning_robot(path)
        if self.method.base_planner == "chord":
            law = UnicycleDrive(self.model, self.method.goal_tolerance)
            base.plan = rollout(
                law, self.state, path, self.goal_heading_rad, horizon.t_s, horizon.dt_s,
                horizon.knots,
            )  # fmt: skip
            robot.future = base.plan.positions(horizon.times_s)
        elif horizon.renew:
            robot.base = base
        return robot

    def command(self, t_s: float, dt_s: float) -> Command:
        return Command(self._base().step(self.state, t_s, dt_s))

    def safety_body(self, command: Command, dt_s: float, lookahead_m: float) -> SafetyBody:
        return tracked_body(self.model, self._base(), self.state, command, dt_s, lookahead_m,
                            self.priority)  # fmt: skip

    def apply(self, command: Command, t_s: float, dt_s: float) -> None:
        self.state = command.state
        self._moved(self._base().plan_error(self.state, t_s + dt_s))


def start_state(spec: Robot) -> BaseState:
    """A scenario robot's base at rest at its start pose (heading wrapped)."""
    x, y, theta = spec.start.base
    return BaseState(float(x), float(y), float(wrap_angle(theta)))


def goal_heading(spec: Robot) -> float:
    """A scenario robot's goal heading, wrapped to (-pi, pi]."""
    return float(wrap_angle(spec.goal.base[2]))


def initial_chord(
    start: Array, goal: Array, radius_m: float, method: Method, d_r_m: float, world: StaticWorld
) -> tuple[Chord, Array]:
    """The initial chord and the static repulsion ranges that go with it: straight and the
    goal's clearances (the paper's), or along the guidance path among the static obstacles
    and that path's clearances (``guidance: on``)."""
    modification = Modification(method.modification)
    if not method.guidance:
        chord = Chord.straight(start, goal, method.way_poses, modification)
        return chord, world.ranges_along(goal, radius_m, d_r_m)
    guidance = Guidance.shared(world, radius_m)
    path = guidance.path(start, goal)
    poses, pinned = guidance.chord_along(path, method.way_poses)
    chord = Chord(poses=poses, modification=modification, pinned=pinned)
    return chord, world.ranges_along(path, radius_m, d_r_m)


def make_planar(index: int, spec: Robot, model: RobotModel, update: str, method: Method,
                world: StaticWorld) -> PlanarAgent:  # fmt: skip
    """A planar base of the kind its drive asks for: tracked if nonholonomic, else holonomic."""
    start = np.asarray(spec.start.base, float)
    goal = np.asarray(spec.goal.base[:2], float)
    d_r_m = method.d_r_for(update)
    chord, static_ranges = initial_chord(start[:2], goal, model.radius_m, method, d_r_m, world)
    build: Callable[..., PlanarAgent] = (
        partial(TrackedAgent, base=TrackedBase(model))
        if model.drive.is_nonholonomic
        else partial(HolonomicAgent, drive=HolonomicDrive(model))
    )
    return build(
        index=index,
        name=spec.name,
        priority=spec.rank,
        model=model,
        state=start_state(spec),
        chord=chord,
        goal=goal,
        goal_heading_rad=goal_heading(spec),
        params=ChordParams(
            k_c=spec.k_c_base,
            k_r=method.k_r,
            d_r_m=d_r_m,
            alpha=method.alpha,
            radius_m=model.radius_m,
        ),
        updater=make_update(update, method),
        static_ranges_m=static_ranges,
        method=method,
        world=world,
    )
