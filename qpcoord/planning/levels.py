"""Receding-horizon planning of every priority level's nonholonomic bases, highest level first.

At a replanning time, each level's ``casadi`` bases are planned together by one solver, built
once per level and kept: the level's NLP (:class:`~qpcoord.planning.nlp.LevelPlanner`) for at most
``max_coupled`` bases, sequential convex programming (:class:`~qpcoord.planning.scp.LevelSCP`)
for more. Their references are their chords' remaining paths timed at a nominal speed; their
obstacles are the static ones and the time-indexed futures of every robot of a higher level
(the plans just made for them, or the predictions of robots that follow chords) and of the
level's robots that follow chords. Lower levels then see the new plans. A level whose solve
fails keeps its robots' previous plans while they last, else stops them, and counts a failure.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from qpcoord.geometry import Array, first_point_beyond
from qpcoord.motion.base import BaseState
from qpcoord.motion.plan import Plan
from qpcoord.motion.tracked import TrackedBase
from qpcoord.planning.problem import Obstacles, PlannerSettings, convex_pieces, reference_path
from qpcoord.robots.model import RobotModel
from qpcoord.world.static import StaticWorld

if TYPE_CHECKING:
    from qpcoord.planning.nlp import LevelPlanner
    from qpcoord.planning.scp import LevelSCP

#: The reference path starts where the chord leaves this circle around the base (m): way poses
#: crowded or folded back within it (a chord pushed onto the robot) are not worth reversing to.
FOLD_RADIUS_M = 0.25


def unfolded(path: Array, radius_m: float = FOLD_RADIUS_M) -> Array:
    """``path`` (from the base) with its part inside the circle of ``radius_m`` around the base
    replaced by the straight run to where the path leaves that circle."""
    centre = path[0]
    outside = np.nonzero(np.linalg.norm(path - centre, axis=1) >= radius_m)[0]
    if outside.size == 0:
        return np.vstack([path[:1], path[-1:]])
    k = int(outside[0])
    exit_point = first_point_beyond(path[k - 1 :], centre, radius_m)
    return np.vstack([path[:1], exit_point[None], path[k:]])


@dataclass
class PlanningRobot:
    """What the planner needs of one robot at a replanning time.

    ``base`` is set for the bases the NLP plans; ``future`` (N+1, 2) for the others (their
    predicted positions), and is filled in for planned ones once their level is solved. A robot
    that is cheap to keep but costly to predict gives ``predict`` instead, called only when a
    level needs it as an obstacle.
    """

    index: int
    priority: int
    model: RobotModel
    state: BaseState
    path: Array
    goal_heading_rad: float
    base: TrackedBase | None = None
    future: Array | None = None
    predict: Callable[[], Array] | None = None

    def predicted(self) -> Array | None:
        """Its future positions, predicted on first use."""
        if self.future is None and self.predict is not None:
            self.future = self.predict()
        return self.future


@dataclass
class LevelPlanners:
    """One :class:`LevelPlanner` per priority level, built on first use."""

    step_s: float
    bounds: Array
    settings: PlannerSettings
    planners: dict[tuple[int, tuple[int, ...]], LevelPlanner | LevelSCP] = field(
        default_factory=dict
    )
    #: Obstacles within reach that solves left out for want of slots (see LevelPlanner.solve).
    dropped: int = 0

    def get(
        self, level: int, robots: tuple[int, ...], models: tuple[RobotModel, ...]
    ) -> LevelPlanner | LevelSCP:
        """The planner of the bases ``robots`` (their indices) of ``level``: their NLP for at
        most ``max_coupled`` of them, sequential convex programming for more."""
        key = (level, robots)
        if key not in self.planners:
            # CasADi, only when a level is planned
            from qpcoord.planning.nlp import LevelPlanner
            from qpcoord.planning.scp import LevelSCP

            if len(robots) <= self.settings.max_coupled:
                self.planners[key] = LevelPlanner(models, self.step_s, self.bounds, self.settings)
            else:
                self.planners[key] = LevelSCP(models, self.step_s, self.bounds, self.settings)
        return self.planners[key]


@dataclass(frozen=True)
class ReplanCounts:
    """Levels of one or more replanning times whose solve failed, and levels planned by their
    relaxed NLP (a plan that falls short of some clearance: :mod:`qpcoord.planning.nlp`)."""

    failures: int = 0
    relaxed: int = 0

    def __add__(self, other: ReplanCounts) -> ReplanCounts:
        return ReplanCounts(self.failures + other.failures, self.relaxed + other.relaxed)


def replan(
    robots: list[PlanningRobot],
    static: Obstacles,
    t_s: float,
    planners: LevelPlanners,
    goal_tolerance_m: float,
) -> ReplanCounts:
    """New plans for every level's planned bases, in priority order; returns what failed.

    A level of at most ``max_coupled`` bases is one NLP (Fatrop); a larger one is planned
    together by sequential convex programming (``large_levels: scp``,
    :mod:`qpcoord.planning.scp`), or base by base in turn, each around the others' latest plans
    (``sequential``).
    """
    counts = ReplanCounts()
    at = _Replan(robots, static, t_s, planners, goal_tolerance_m)
    for level in sorted({r.priority for r in robots}):
        mine = [r for r in robots if r.priority == level and r.base is not None]
        if mine:
            counts += _plan_level(mine, level, at)
    return counts


@dataclass(frozen=True)
class _Replan:
    """What every level of one replan is planned with (:func:`replan`'s arguments)."""

    robots: list[PlanningRobot]
    static: Obstacles
    t_s: float
    planners: LevelPlanners
    goal_tolerance_m: float

    @property
    def times(self) -> Array:
        """The horizon's knot times (N+1,)."""
        s = self.planners.settings
        return np.asarray(self.t_s + self.planners.step_s * np.arange(s.knots + 1, dtype=float))


def _plan_level(group: list[PlanningRobot], level: int, at: _Replan) -> ReplanCounts:
    """Plans for ``group``, the planned bases of ``level``: together, or for a level of more
    than ``max_coupled`` bases with ``large_levels: sequential``, in turn -- each base by its
    own NLP, in index order (one Gauss-Seidel sweep), around the level's other bases as planned
    so far: those before it by the plans just made, those after it by their last plans
    (standing where they are before their first). Every NLP is then as small as a lone base's,
    and none of them couples the level's bases."""
    s = at.planners.settings
    if len(group) <= s.max_coupled or s.large_levels == "scp":
        return _plan_together(group, level, at)
    times = at.times
    for r in group:
        assert r.base is not None
        if r.base.plan is not None:
            r.future = r.base.plan.positions(times)
        else:
            r.future = np.repeat(r.state.position[None], s.knots + 1, axis=0)
    counts = ReplanCounts()
    for r in group:
        counts += _plan_together([r], level, at)
    return counts


def _plan_together(group: list[PlanningRobot], level: int, at: _Replan) -> ReplanCounts:
    """Plans for ``group``, bases of ``level``, as one problem; counts a failed or relaxed solve.
    Obstacles: the futures of higher levels (their plans, just made, or the predictions of
    robots that follow chords) and of the level's other robots (chord predictions, and the
    plans of bases planned in turn)."""
    robots, static, t_s, planners = at.robots, at.static, at.t_s, at.planners
    s = planners.settings
    N, h = s.knots, planners.step_s
    times = at.times
    mine = {r.index for r in group}
    futures = [
        (future, r.model.radius_m)
        for r in robots
        if r.index not in mine and r.priority <= level and (future := r.predicted()) is not None
    ]
    obstacles = Obstacles(
        np.concatenate([static.paths, *[f[None] for f, _ in futures]]),
        np.concatenate([static.radii_m, [radius for _, radius in futures]]),
        static.edges,
        static.pieces,
    )
    refs = np.stack(
        [
            reference_path(unfolded(r.path), s.nominal_speed_fraction * r.model.v_max_mps, h, N)
            for r in group
        ]
    )
    states = np.array([[r.state.x_m, r.state.y_m, r.state.theta_rad] for r in group])
    controls = np.array([[r.state.v_mps, r.state.omega_radps] for r in group])
    # 1.0 where the goal lies within the horizon: the NLP's parameter value for its heading.
    goal_in_reach = np.array(
        [
            np.linalg.norm(ref[-1] - r.path[-1]) <= at.goal_tolerance_m
            for ref, r in zip(refs, group, strict=True)
        ],
        float,
    )
    # Goal headings continued from the present heading (the NLP's angle is unwrapped).
    headings = np.array(
        [
            r.state.theta_rad
            + float(np.angle(np.exp(1j * (r.goal_heading_rad - r.state.theta_rad))))
            for r in group
        ]
    )
    planner = planners.get(level, tuple(r.index for r in group), tuple(r.model for r in group))
    plans, stats = planner.solve(t_s, states, controls, refs, headings, goal_in_reach, obstacles)
    planners.dropped += stats.dropped
    for k, r in enumerate(group):
        assert r.base is not None
        if plans is not None:
            r.base.plan = plans[k]
        elif r.base.plan is None or r.base.plan.t_end_s < t_s + h:
            r.base.plan = Plan.standing(t_s, h, states[k], N)
        r.future = r.base.plan.positions(times)
    return ReplanCounts(int(plans is None), int(stats.relaxed))


def static_planning_obstacles(world: StaticWorld, settings: PlannerSettings) -> Obstacles:
    """Static discs as obstacle slots that stand still, every polygon's edges, and in a world
    of more than ``max_exact_polygons`` polygons their convex pieces (the level NLP's rows)."""
    knots = settings.knots
    centres = np.asarray(world.circle_centres, dtype=float).reshape(-1, 2)
    paths = np.repeat(centres[:, None, :], knots + 1, axis=1)
    edges = [np.stack([v, np.roll(v, -1, axis=0)], axis=1) for v in world.polygons]
    return Obstacles(
        paths,
        np.asarray(world.circle_radii_m, dtype=float),
        np.concatenate(edges) if edges else np.zeros((0, 2, 2)),
        convex_pieces(world.polygons) if len(world.polygons) > settings.max_exact_polygons else (),
    )
