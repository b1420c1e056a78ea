"""One protocol for every robot kind, and the values that flow through one sampling time.

The run loop (:mod:`qpcoord.run.coordinator`) knows robots only through :class:`Agent`. Each
sampling time it asks every robot, in this order (paper Sect. 2-4):

1. :meth:`Agent.prepare` -- way-pose bookkeeping before the updates (paper Sect. 3: the first
   modification re-anchors the chord at the present pose; a manipulator's arm chord takes the
   executed base pose);
2. :meth:`Agent.update` -- relax its chord(s) against its :class:`Surroundings`, highest
   priority first (Eq. 2, Eq. 3);
3. :meth:`Agent.plan_request` -- what the level planner needs of it (a base the NLP plans, or the
   future other bases must keep clear of); bases that follow their own plans renew them here;
4. :meth:`Agent.command` -- its nominal motion for the sampling time, without moving;
   :meth:`Agent.safety_body` -- how the safety layer (:mod:`qpcoord.safety`) sees it;
5. :meth:`Agent.apply` -- after the robot executed a command (the nominal one, or the safety
   layer's), where it went: the command's state as observed (:mod:`qpcoord.run.coordinator`).

Robot kinds differ only inside the classes of :mod:`qpcoord.agents` that implement this.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from qpcoord.chords.chord import Chord
from qpcoord.geometry import Array
from qpcoord.motion.base import BaseState
from qpcoord.motion.command import Command
from qpcoord.planning.levels import PlanningRobot
from qpcoord.robots.model import RobotModel
from qpcoord.safety.bodies import SafetyBody
from qpcoord.updates.protocol import UpdateReport
from qpcoord.world.obstacles3d import ObstacleField3D
from qpcoord.world.static import StaticWorld


@dataclass(frozen=True)
class Neighbour:
    """Another robot as one robot's update sees it at this sampling time.

    Attributes:
        position: (2,) its present base position.
        radius_m: its footprint radius; ``height_m`` its cylinder's height.
        parked: whether it has settled at its goal (it does not move).
        chord: (M+2, 2) its chord's base positions: after its update for a higher-priority
            robot, before it for a peer (so peers are treated alike whatever their order).
        pursued: the index of the way pose it pursues on ``chord``.
        speed_mps: its top speed, at which its chord is taken to be travelled.
    """

    position: Array
    radius_m: float
    height_m: float
    parked: bool
    chord: Array
    pursued: int
    speed_mps: float


@dataclass(frozen=True)
class Surroundings:
    """Everything one robot's chord update must avoid: the robots the priority rule and the
    spatial index hand it, the static world, and how to repel from moving robots."""

    robots: tuple[Neighbour, ...]
    world: StaticWorld
    world_3d: ObstacleField3D
    repulsion: str
    d_r_m: float
    #: How far a way pose can move in this sampling time's updates.
    travel_m: float


@dataclass(frozen=True)
class Horizon:
    """A replanning time: ``knots`` sampling times of ``dt_s`` from ``t_s``.

    ``renew`` says whether plans that are kept between replans (the level NLP's, the whole-body
    roll-outs) are due now; plans that follow a chord are renewed every sampling time.
    """

    t_s: float
    dt_s: float
    knots: int
    renew: bool

    @property
    def times_s(self) -> Array:
        import numpy as np

        return self.t_s + self.dt_s * np.arange(self.knots + 1, dtype=float)


@dataclass(frozen=True)
class Sample:
    """What the recorder keeps of a robot at a sample time.

    ``joints`` are a manipulator's arm joints, ``planned`` the configuration its plan had
    (the executed one where it follows its chord itself); both ``None`` for a bare base.
    """

    pose: Array
    joints: Array | None = None
    planned: Array | None = None


@dataclass(frozen=True)
class AgentOutcome:
    """What a robot's run leaves beyond its trajectory, for the metrics."""

    tracking_err_max_m: float
    ee_line_dev_max_m: float
    ee_plan_dev_max_m: float
    arm_at_goal: bool


#: Predicts a robot's positions (N+1, 2) over a horizon, computed only if a planner asks.
Prediction = Callable[[], Array]


class Agent(Protocol):
    """A robot in a run, whatever its kind."""

    @property
    def name(self) -> str: ...

    #: 1 is highest; equal priorities avoid each other. Set by the run when an automatic
    #: priority is revised on deadlock (:mod:`qpcoord.planning.priorities`).
    priority: int

    @property
    def model(self) -> RobotModel: ...

    @property
    def state(self) -> BaseState:
        """The base's present state."""
        ...

    @property
    def chord(self) -> Chord:
        """The chord other robots see (planar, or a configuration chord whose first two
        coordinates are the base position)."""
        ...

    @property
    def goal(self) -> Array:
        """(2,) the base's goal position."""
        ...

    @property
    def base_chord(self) -> Array:
        """(M+2, 2) the chord's base positions: what other robots see of it."""
        ...

    def reach_points(self) -> tuple[Array, float]:
        """Planar points of its chord(s) other robots can repel, and their largest radius."""
        ...

    def prepare(self) -> None:
        """Way-pose bookkeeping at the start of a sampling time."""
        ...

    def update(self, near: Surroundings, iterations: int) -> UpdateReport:
        """Relax its chord(s) ``iterations`` times against ``near``."""
        ...

    def needs_plan(self) -> bool:
        """Whether it executes plans and has none: a replan is due at once."""
        ...

    def plan_request(self, horizon: Horizon) -> PlanningRobot:
        """What the level planner needs of it at ``horizon``."""
        ...

    def command(self, t_s: float, dt_s: float) -> Command:
        """Its nominal motion from ``t_s`` for ``dt_s``; nothing moves yet. A manipulator's
        command carries the arm joints it reaches (``Command.joints``), so that the safety
        layer can hold them and :meth:`apply` executes what it let through."""
        ...

    def safety_body(self, command: Command, dt_s: float, lookahead_m: float) -> SafetyBody:
        """How the safety layer sees it with ``command`` as its nominal one (a unicycle at its
        look-ahead point ``lookahead_m`` ahead), and how a safe velocity becomes a command;
        a manipulator's body carries its arm (:mod:`qpcoord.safety.arm`)."""
        ...

    def apply(self, command: Command, t_s: float, dt_s: float) -> None:
        """Take ``command``'s state as where the motion from ``t_s`` for ``dt_s`` brought it
        (the executed state, as observed), and the bookkeeping after motion."""
        ...

    def place(self, state: BaseState, joints: Array | None) -> None:
        """Put it at ``state`` (and its arm at ``joints``) without any bookkeeping: where a
        first observation finds it."""
        ...

    #: Its position in the run's list of robots (the level planner's key).
    index: int

    def settled(self, dt_s: float) -> bool:
        """At its goal pose (and arm goal), at rest."""
        ...

    def home(self, slack_m: float) -> bool:
        """Within the goal tolerance less ``slack_m`` of its goal, at its goal heading (and its
        arm at its goal), whatever its speed."""
        ...

    def reroute(self, centres: Array, radii_m: Array, *, fallback: bool = True) -> bool:
        """Lay its chord anew along the guidance path from where it stands, around the static
        obstacles and the discs ``centres`` (K, 2), ``radii_m`` (K,); whether it found one (where
        none exists a planar chord is laid straight to the goal, unless not ``fallback``: then
        it keeps its chord; a configuration chord keeps its shape)."""
        ...

    def shortcut(self, accept: Callable[[Array], bool], slack: float, min_gain_m: float,
                 centres: Array, radii_m: Array) -> bool:  # fmt: skip
        """Lay its chord along the guidance path from where it stands, around the static
        obstacles and the discs ``centres``, ``radii_m`` (robots that have settled), if the
        rest of its chord is longer than that path by more than ``slack`` times it plus
        ``min_gain_m`` and ``accept(path)``; whether it did. A detour the chord took around
        robots that have since moved away is given up (:mod:`qpcoord.run.shortcuts`)."""
        ...

    def sample(self) -> Sample:
        """Its state for the recorder."""
        ...

    def outcome(self) -> AgentOutcome:
        """What the metrics need beyond the trajectory."""
        ...

    def arm_clearance(
        self, poses: Array, joints: Array | None, others: Array, radii_m: Array, heights_m: Array
    ) -> Array | None:
        """Sampled clearance (T,) of its arm's control points from the other robots (poses
        ``others`` (T, K, 2), ``radii_m``, ``heights_m``) and the static world; ``None`` for a
        robot without an arm."""
        ...
