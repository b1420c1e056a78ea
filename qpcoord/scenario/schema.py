"""Scenario files, version 1: the pydantic models, with defaults and units.

Every model forbids unknown keys, NaN and infinities, and coercion between types (a quoted
number is an error, not a number). Geometric checks that need the robot catalog -- starts in
collision, goals outside the bounds -- live in :mod:`qpcoord.scenario.loading`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, cast

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from qpcoord.robots.catalog import robot_model
from qpcoord.robots.model import RobotModel

NAME_PATTERN = r"^[a-z0-9-]+$"
ROBOT_NAME_PATTERN = r"^[A-Za-z0-9_-]+$"

Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Positive = Annotated[float, Field(gt=0.0)]
DEFAULT_ITERATIONS = 3

# Upper bounds on every size that multiplies work, so an absurd file is refused at once instead
# of running for hours (the largest scenes the benchmarks run are well inside them).
MAX_WAY_POSES = 1000
MAX_ITERATIONS = 10_000
MAX_ROBOTS = 1024
MAX_OBSTACLES = 10_000
MAX_POLYGON_VERTICES = 1000
MAX_PLAN_KNOTS = 400
MAX_STEPS = 200_000
MAX_ARM_JOINTS = 32
MAX_FILE_BYTES = 8_000_000
UpdateName = Literal["force", "qp"]
UPDATE_NAMES: tuple[UpdateName, ...] = ("force", "qp")
#: The repulsion range per update (m). The paper's 0.8 m for the force method, whose chord moves
#: ``alpha k_r (d_r - d)`` an iteration and needs the range to be out of the way in time (at 0.5 m
#: a robot crossing a stream of higher ones a little ahead of them is swept along in front of
#: it); 0.3 m for the QP, whose step converges on Eq. 3 each iteration: at 0.8 m robots in a dense
#: scene give way to robots far off their paths (docs/design.md, "The repulsion range").
PAPER_D_R_M = 0.8
DEFAULT_D_R: dict[UpdateName, float] = {"force": PAPER_D_R_M, "qp": 0.3}
NonNegative = Annotated[float, Field(ge=0.0)]


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True, frozen=True)


class TimeSpec(Model):
    """Sampling time and time limit of a run."""

    dt: Positive = Field(0.1, description="sampling time (s)")
    limit: Positive = Field(
        60.0, description=f"time limit of the run (s), at most {MAX_STEPS} sampling times"
    )

    @model_validator(mode="after")
    def _limit_covers_a_step(self) -> TimeSpec:
        if self.limit < self.dt:
            raise ValueError(f"limit {self.limit} s is shorter than one step dt {self.dt} s")
        if self.limit / self.dt > MAX_STEPS:
            raise ValueError(
                f"limit / dt = {self.limit / self.dt:.0f} sampling times, more than {MAX_STEPS}"
            )
        return self


class Circle(Model):
    center: Vec2 = Field(description="centre (m)")
    radius: Positive = Field(description="radius (m)")


class Obstacle(Model):
    """A static obstacle: exactly one of ``circle`` or ``polygon`` (vertices in m, >= 3; a
    simple polygon, whose edges do not cross)."""

    circle: Circle | None = None
    polygon: Annotated[list[Vec2], Field(min_length=3, max_length=MAX_POLYGON_VERTICES)] | None = (
        None
    )
    height: Positive = Field(
        2.0, description="height (m) the footprint is extruded to, for a manipulator's arm"
    )

    @model_validator(mode="after")
    def _exactly_one_shape(self) -> Obstacle:
        if (self.circle is None) == (self.polygon is None):
            raise ValueError("give exactly one of 'circle' or 'polygon'")
        return self


class World(Model):
    bounds: Annotated[list[float], Field(min_length=4, max_length=4)] = Field(
        description="xmin, ymin, xmax, ymax (m); robots must stay inside"
    )
    obstacles: list[Obstacle] = Field(default_factory=list, max_length=MAX_OBSTACLES)

    @field_validator("bounds")
    @classmethod
    def _ordered(cls, b: list[float]) -> list[float]:
        if not (b[0] < b[2] and b[1] < b[3]):
            raise ValueError(f"need xmin < xmax and ymin < ymax, got {b}")
        return b


class Uncertainty(Model):
    """What the safety layer is robust to (docs/safety.md, "Online and uncertain"): contact is
    impossible for any errors within these bounds. All 0 (the default): exact observations
    and plants, as in :func:`qpcoord.solve` without a faulty ``plant``."""

    position_m: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        0.0, description="an observed base position may be off by up to this (m)"
    )
    heading_rad: Annotated[float, Field(ge=0.0, le=0.5)] = Field(
        0.0, description="an observed heading may be off by up to this (rad)"
    )
    velocity_frac: Annotated[float, Field(ge=0.0, lt=1.0)] = Field(
        0.0,
        description="an executed velocity (and turn rate, joint rate) may differ from its "
        "setpoint by up to this fraction of the setpoint's size",
    )
    latency_s: Annotated[float, Field(ge=0.0, le=10.0)] = Field(
        0.0, description="an observation may be up to this old (s) when it reaches the coordinator"
    )

    @property
    def any(self) -> bool:
        """Whether any bound is declared (else the layer is exactly the error-free one)."""
        return bool(self.position_m or self.heading_rad or self.velocity_frac or self.latency_s)


class PlantSpec(Model):
    """qpcoord's simulated plants with bounded, seeded errors (:mod:`qpcoord.run.plants`)."""

    position_noise_m: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        0.0, description="every observed position is off by a draw within this disc (m)"
    )
    heading_noise_rad: Annotated[float, Field(ge=0.0, le=0.5)] = Field(
        0.0, description="every observed heading is off by a draw within +- this (rad)"
    )
    velocity_error_frac: Annotated[float, Field(ge=0.0, lt=1.0)] = Field(
        0.0,
        description="every executed velocity, turn rate and joint rate is off its setpoint by "
        "a draw within this fraction of the setpoint's size, held over the step",
    )
    latency_steps: int = Field(
        0, ge=0, le=100, description="observations reach the coordinator this many steps late"
    )
    drop_rate: Annotated[float, Field(ge=0.0, le=1.0)] = Field(
        0.0, description="chance that a robot misses a setpoint and keeps its previous one"
    )
    seed: int = Field(0, ge=0, description="seed of the draws (deterministic)")


class Method(Model):
    """How chords are updated and followed. Every key is optional."""

    update: Literal["force", "qp"] = Field("force", description="chord update: paper forces or QP")
    way_poses: int = Field(
        20, ge=1, le=MAX_WAY_POSES, description="M, interior way poses per chord"
    )
    iterations: dict[UpdateName, Annotated[int, Field(ge=1, le=MAX_ITERATIONS)]] = Field(
        default_factory=lambda: dict.fromkeys(UPDATE_NAMES, DEFAULT_ITERATIONS),
        description="chord updates per sampling time: one number for both updates, or one "
        "per update ({force: 100, qp: 1}; an update not named gets 3)",
    )
    modification: Literal["basic", "first", "second"] = Field(
        "first", description="way-pose bookkeeping of paper Sect. 3"
    )
    application: Literal["parts", "unified"] = Field(
        "parts", description="mobile manipulator: base and arm apart, or one chord (paper Sect. 4)"
    )
    repulsion: Literal["current", "predicted"] = Field(
        "predicted",
        description="repel from other robots' chords' way poses matched by time (predicted) or "
        "from their present poses (current, the paper's; a manipulator's arm always does)",
    )
    k_r: Positive = Field(4.0, description="repulsive coefficient, Eq. 3 (force per m)")
    d_r: Positive | dict[UpdateName, Positive] = Field(
        default_factory=lambda: dict(DEFAULT_D_R),
        description="range of the repulsive potential (m): one number for every update, or one "
        "per update ({force: 0.8, qp: 0.3}; an update not named gets its default, an update "
        "registered by a user the paper's 0.8)",
    )
    alpha: Positive = Field(0.2, description="force-update step gain (m per unit force)")
    reach: Positive = Field(0.1, description="a way pose counts as reached within this (m)")
    goal_tolerance: Positive = Field(0.05, description="settled within this of the goal (m)")
    heading_tolerance: Positive = Field(0.1, description="settled within this heading (rad)")
    snapshot_every: int = Field(10, ge=1, description="sampling times between chord snapshots")
    mu: Positive = Field(
        1e-3, description="QP damping mu (force per m); 1/alpha gives the force step"
    )
    trust_region: Positive = Field(0.3, description="QP bound on each coordinate of a step (m)")
    d_safe: NonNegative | None = Field(None, description="QP hard clearance (m), none by default")
    qp_coupling: Literal["chord", "pose"] = Field(
        "chord",
        description="QP elastic Hessian: whole chord (exact Eq. 2 Jacobian) or per way pose",
    )
    qp_tangent_damping: Positive | None = Field(
        None,
        description="QP damping along the chord (force per m); default 1/alpha, as the force step",
    )
    base_planner: Literal["casadi", "chord"] = Field(
        "casadi",
        description="nonholonomic bases: CasADi plans per priority level, or the chord itself "
        "timed; either is executed by the LQR tracker",
    )
    plan_knots: int = Field(
        40, ge=5, le=MAX_PLAN_KNOTS, description="planning horizon, in sampling times"
    )
    large_levels: Literal["scp", "sequential"] = Field(
        "scp",
        description="a priority level of more than four CasADi-planned bases: all together by "
        "sequential convex programming (scp), or each base by its own NLP in turn, around the "
        "others' latest plans (sequential: sooner arrivals, longer replans)",
    )
    replan_every: int = Field(5, ge=1, description="sampling times between replans")
    guidance: bool = Field(
        True,
        description="initial chords along the shortest path among the static obstacles "
        "(straight where nothing is in the way); off: straight chords, as the paper's",
    )
    deadlock_window: NonNegative = Field(
        3.0,
        description="a robot that gains no 0.1 m toward its goal for this long (s) is rerouted "
        "around the robots that block it; 0 turns deadlock resolution off",
    )
    priority: Literal["given", "auto"] = Field(
        "given",
        description="given: every robot's own priority; auto: rank every robot by the ordering "
        "rule (longest guided path first), whatever its file says",
    )
    safety: bool = Field(
        True,
        description="the safety layer: one barrier QP over all robots every sampling time "
        "makes contact impossible (on), or the paper's raw method (off)",
    )
    safety_margin: NonNegative = Field(
        0.01, description="safety layer: added to every safety distance (m)"
    )
    safety_lookahead: Positive = Field(
        0.15, description="safety layer: look-ahead distance of a unicycle's controlled point (m)"
    )
    uncertainty: Uncertainty = Field(
        default_factory=Uncertainty,
        description="bounds on observation and actuation errors the safety layer is robust to",
    )
    qp_solver: str = Field(
        "osqp",
        pattern=r"^(osqp|qpsolvers:[a-z_]+)$",
        description="'osqp' (persistent OSQP) or 'qpsolvers:<solver>' through qpsolvers",
    )

    @field_validator("safety", "guidance", mode="before")
    @classmethod
    def _on_off(cls, value: Any) -> Any:
        """``on``/``off`` (YAML reads unquoted on/off as booleans already)."""
        return {"on": True, "off": False}.get(value, value) if isinstance(value, str) else value

    @field_validator("iterations", mode="before")
    @classmethod
    def _one_number_for_both(cls, value: Any) -> Any:
        if isinstance(value, int) and not isinstance(value, bool):
            return dict.fromkeys(UPDATE_NAMES, value)
        return value

    def iterations_for(self, update: str) -> int:
        """Chord updates per sampling time for the ``force`` or ``qp`` update."""
        return self.iterations.get(update, DEFAULT_ITERATIONS)  # type: ignore[call-overload]

    def d_r_for(self, update: str) -> float:
        """The repulsion range (m) for the ``force`` or ``qp`` update."""
        if not isinstance(self.d_r, dict):
            return self.d_r
        name = cast(UpdateName, update)
        return self.d_r.get(name, DEFAULT_D_R.get(name, PAPER_D_R_M))


class Pose(Model):
    """A robot pose: base ``[x, y, theta]`` (m, m, rad) and, for a manipulator, arm joints (rad)."""

    base: Vec3
    arm: Annotated[list[float], Field(max_length=MAX_ARM_JOINTS)] | None = None


class Task(Model):
    ee_line: bool = Field(False, description="keep the end effector on its start-goal segment")


def _bare_list_is_base(value: Any) -> Any:
    return {"base": value} if isinstance(value, list) else value


class Limits(Model):
    """A robot's footprint and drive limits where they differ from its model's (a robot that is
    not in the catalog: a navground agent, another make of base)."""

    radius_m: Positive | None = Field(None, description="footprint disc radius (m)")
    height_m: Positive | None = Field(None, description="height of its cylinder (m)")
    v_max_mps: Positive | None = Field(None, description="top speed (m/s)")
    omega_max_radps: Positive | None = Field(None, description="top turn rate (rad/s)")
    a_max_mps2: Positive | None = Field(None, description="acceleration bound (m/s^2)")
    alpha_max_radps2: Positive | None = Field(
        None, description="angular acceleration bound (rad/s^2)"
    )
    track_m: Positive | None = Field(None, description="wheel track of a unicycle (m)")
    wheel_speed_max_mps: Positive | None = Field(
        None, description="wheel-speed bound of a skid-steer base, |v| + |w| B / 2 (m/s)"
    )
    v_reverse_max_mps: NonNegative | None = Field(
        None, description="how fast a unicycle may back up (m/s; 0: it cannot)"
    )

    def values(self) -> dict[str, float]:
        """The limits given, by the model's field names."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


class Robot(Model):
    name: str = Field(pattern=ROBOT_NAME_PATTERN)
    model: str = Field(description="catalog model name")
    priority: Annotated[int, Field(ge=1)] | Literal["auto"] = Field(
        1,
        description="1 is highest; equal priorities avoid each other; 'auto': ranked by the "
        "ordering rule (longest guided path first) below every robot given a number",
    )
    start: Pose
    goal: Pose
    elastic: dict[str, NonNegative] = Field(
        default_factory=lambda: {"base": 1.0},
        description="elastic coefficient k_c per control point (Eq. 2); 'base' defaults to 1",
    )
    task: Task = Field(default_factory=Task)
    drive: Literal["holonomic", "differential", "skid-steer"] | None = Field(
        None, description="override the model's drive (e.g. a holonomic variant of a base)"
    )
    limits: Limits | None = Field(
        None, description="override the model's footprint and drive limits"
    )

    _wrap_start = field_validator("start", mode="before")(_bare_list_is_base)
    _wrap_goal = field_validator("goal", mode="before")(_bare_list_is_base)

    @property
    def rank(self) -> int:
        """The priority as a number (``auto`` is resolved when a run starts)."""
        if self.priority == "auto":
            raise ValueError(f"robot {self.name}: priority 'auto' is not resolved yet")
        return self.priority

    @property
    def k_c_base(self) -> float:
        return self.elastic.get("base", 1.0)

    def robot_model(self) -> RobotModel:
        """Its model: the catalog's (or its MJCF's), with its drive and limits overridden."""
        return robot_model(self.model, self.drive, None if self.limits is None else
                           self.limits.values())  # fmt: skip


class Scenario(Model):
    """A scenario file, version 1."""

    version: Literal[1] = 1
    name: str = Field(pattern=NAME_PATTERN, description="names the output folders")
    description: str = ""
    time: TimeSpec = Field(default_factory=TimeSpec)
    world: World
    method: Method = Field(default_factory=Method)
    robots: Annotated[list[Robot], Field(min_length=1, max_length=MAX_ROBOTS)]
    plant: PlantSpec | None = Field(
        None, description="simulate with a faulty plant (errors, latency, drops); none: exact"
    )
