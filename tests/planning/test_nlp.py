"""The CasADi base planner and the python-control tracker (paper Sect. 4, Fig. 11)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from qpcoord import RunResult, load_scenario, solve
from qpcoord.geometry import polygon_distance
from qpcoord.motion.base import BaseState
from qpcoord.motion.plan import Plan
from qpcoord.motion.tracked import TrackedBase
from qpcoord.motion.tracking import (
    LqrSchedule,
    UnicycleTracker,
    closed_loop_response,
    tracking_error,
)
from qpcoord.planning.levels import LevelPlanners, PlanningRobot, ReplanCounts, replan
from qpcoord.planning.nlp import LevelPlanner, SolveStats
from qpcoord.planning.problem import NlpSolver, Obstacles, PlannerSettings, reference_path
from qpcoord.results.metrics import pair_clearance
from qpcoord.robots.catalog import CATALOG
from qpcoord.robots.model import RobotModel
from qpcoord.scenario import parse_scenario
from tests.conftest import PAPER, scenario_dict

BOUNDS = np.array([-5.0, -5.0, 5.0, 5.0])
H = 0.1
N = 30


def unicycle_exact(x: np.ndarray, v: float, w: float, h: float) -> np.ndarray:
    """The unicycle's closed-form motion over ``h`` with constant ``(v, w)`` (not CasADi's)."""
    if abs(w) < 1e-12:
        return x + np.array([v * h * np.cos(x[2]), v * h * np.sin(x[2]), 0.0])
    th = x[2] + w * h
    return np.array(
        [x[0] + v / w * (np.sin(th) - np.sin(x[2])), x[1] - v / w * (np.cos(th) - np.cos(x[2])), th]
    )


CROSSING_MODELS = (CATALOG["bullwinkle"], CATALOG["scout2"])


def solve_crossing(planner: LevelPlanner) -> tuple[list[Plan] | None, SolveStats, Obstacles]:
    """Two skid-steer and differential bases of one level crossing, one moving obstacle."""
    starts = np.array([[-1.5, 0.0, 0.0], [0.0, -1.5, np.pi / 2]])
    goals = [np.array([2.0, 0.0]), np.array([0.0, 2.0])]
    refs = np.stack(
        [
            reference_path(np.stack([s[:2], g]), 0.8 * m.v_max_mps, H, N)
            for s, g, m in zip(starts, goals, CROSSING_MODELS, strict=True)
        ]
    )
    # A higher-priority robot crossing the same area diagonally.
    obstacle = Obstacles(np.linspace([1.0, -1.0], [-1.0, 1.0], N + 1)[None], np.array([0.3]))
    plans, stats = planner.solve(
        0.0, starts, np.zeros((2, 2)), refs, np.zeros(2), np.zeros(2), obstacle
    )
    return plans, stats, obstacle


def crossing_planner(solver: NlpSolver = "fatrop") -> LevelPlanner:
    settings = PlannerSettings(knots=N, obstacle_slots=2, nlp_solver=solver)
    return LevelPlanner(CROSSING_MODELS, H, BOUNDS, settings)


def crossing_plans() -> tuple[list, Obstacles, tuple]:
    plans, stats, obstacle = solve_crossing(crossing_planner())
    assert plans is not None, stats
    return plans, obstacle, CROSSING_MODELS


def states_of(plans: list[Plan] | None) -> np.ndarray:
    assert plans is not None
    return np.stack([p.states for p in plans])


def test_fatrop_and_ipopt_find_the_same_plan() -> None:
    """Both solve the same NLP from the same cold start to the same optimum (their KKT
    tolerance is 1e-6; the plans agree to 1e-5 m and rad)."""
    fatrop, stats, _ = solve_crossing(crossing_planner("fatrop"))
    ipopt, ipopt_stats, _ = solve_crossing(crossing_planner("ipopt"))
    assert stats.success and ipopt_stats.success and stats.attempts == 1
    np.testing.assert_allclose(states_of(fatrop), states_of(ipopt), atol=1e-5)


@pytest.mark.parametrize("solver", ["fatrop", "ipopt"])
def test_a_warm_start_from_the_optimum_stays_there(solver: NlpSolver) -> None:
    """A replan of the same problem starts from the last plan (Fatrop: primal and a small
    barrier; IPOPT: primal-dual) and converges to it again, on the first attempt."""
    planner = crossing_planner(solver)
    first, _, _ = solve_crossing(planner)
    again, stats, _ = solve_crossing(planner)
    assert stats.attempts == 1 and stats.success
    np.testing.assert_allclose(states_of(again), states_of(first), atol=1e-4)


@pytest.mark.parametrize(
    ("failing", "attempts", "tol"), [({"cold"}, 2, 1e-5), ({"cold", "relaxed"}, 3, 1e-3)]
)
def test_when_fatrop_fails_the_relaxed_nlp_then_ipopt_solve_the_level(
    monkeypatch: pytest.MonkeyPatch, failing: set[str], attempts: int, tol: float
) -> None:
    """The fallbacks: a Fatrop solve that fails (here made to raise, as an evaluation error
    does) is retried on the relaxed NLP, by Fatrop and then by IPOPT. Its slacks are an exact
    penalty: where the clearances can be kept, they find the same plan, not relaxed -- to
    Fatrop's tolerance, and to 1e-3 for IPOPT, whose objective scaling (by the gradient, here
    the slacks' price) loosens its tolerance on this NLP (measured: 1.9e-4)."""
    expected, _, _ = solve_crossing(crossing_planner())
    planner = crossing_planner()
    solver_of = planner._solver

    def failing_solver(attempt: str) -> object:
        def fail(**_: object) -> None:
            raise RuntimeError(f"Error in Function::call for '{attempt}' [FatropInterface]")

        return fail if attempt in failing else solver_of(attempt)

    monkeypatch.setattr(planner, "_solver", failing_solver)
    plans, stats, _ = solve_crossing(planner)
    assert stats.success and stats.attempts == attempts and not stats.relaxed, stats
    np.testing.assert_allclose(states_of(plans), states_of(expected), atol=tol)


def test_a_level_every_solver_fails_is_reported_not_raised(monkeypatch: pytest.MonkeyPatch) -> None:
    planner = crossing_planner()

    def fail(**_: object) -> None:
        raise RuntimeError("Error in Function::call [FatropInterface]")

    monkeypatch.setattr(planner, "_solver", lambda attempt: fail)
    plans, stats, _ = solve_crossing(planner)
    assert plans is None and not stats.success and stats.attempts == 3


def assert_obeys_the_unicycle_and_every_bound(plan: Plan, m: RobotModel, tol: float) -> None:
    """The plan's states follow from its controls (the closed-form unicycle, 1e-5 m), which keep
    the drive's speed, acceleration and wheel-speed bounds (from rest) within ``tol``."""
    for k in range(plan.inputs.shape[0]):
        v, w = plan.inputs[k]
        np.testing.assert_allclose(
            unicycle_exact(plan.states[k], v, w, H), plan.states[k + 1], atol=1e-5
        )
    v, w = plan.inputs[:, 0], plan.inputs[:, 1]
    assert np.all(np.abs(v) <= m.v_max_mps + tol)
    assert np.all(np.abs(w) <= m.omega_max_radps + tol)
    dv, dw = np.diff(np.concatenate([[0.0], v])), np.diff(np.concatenate([[0.0], w]))
    assert np.all(np.abs(dv) <= m.a_max_mps2 * H + tol)
    assert np.all(np.abs(dw) <= m.alpha_max_radps2 * H + tol)
    if np.isfinite(m.wheel_speed_max_mps):
        assert np.all(np.abs(v) + np.abs(w) * m.track_m / 2 <= m.wheel_speed_max_mps + tol)


def test_plans_obey_the_unicycle_and_every_bound() -> None:
    plans, _, models = crossing_plans()
    for plan, m in zip(plans, models, strict=True):
        assert_obeys_the_unicycle_and_every_bound(plan, m, 1e-6)


def test_plans_keep_clear_of_the_higher_level_and_of_each_other_in_continuous_time() -> None:
    plans, obstacle, models = crossing_plans()
    paths = np.stack([p.states[:, :2] for p in plans] + [obstacle.paths[0]], axis=1)
    radii = np.array([models[0].radius_m, models[1].radius_m, 0.3])
    gap = pair_clearance(paths, radii)
    assert gap.min() >= 0.0, gap.min()
    # The constraints were active: the bases came within the margin's reach of something.
    assert gap.min() < 0.2


def test_a_level_without_a_clear_plan_gets_the_one_that_gives_up_least() -> None:
    """A disc clear of the base's margin now but driving through it at 5 m/s: no motion from
    rest gets out of its way in time, so no plan keeps every clearance. The relaxed NLP gives
    a plan, reported as relaxed, that keeps every bound of the drive, falls short of the margin
    only at knots where standing still would too, and at worst by less."""
    m = CATALOG["scout2"]
    planner = LevelPlanner((m,), H, BOUNDS, PlannerSettings(knots=N, obstacle_slots=1))
    start = np.array([[0.0, 0.0, 0.0]])
    ref = reference_path(np.array([[0.0, 0.0], [2.0, 0.0]]), 0.8, H, N)[None]
    path = np.linspace([1.0, 0.0], [1.0 - 0.5 * N, 0.0], N + 1)
    blocked = Obstacles(path[None], np.array([0.5]))
    plans, stats = planner.solve(
        0.0, start, np.zeros((1, 2)), ref, np.zeros(1), np.zeros(1), blocked
    )
    assert plans is not None and stats.success and stats.relaxed, stats
    assert_obeys_the_unicycle_and_every_bound(plans[0], m, 1e-6)
    gaps = np.linalg.norm(plans[0].states[:, :2] - path, axis=1) - m.radius_m - 0.5
    standing = np.linalg.norm(start[0, :2] - path, axis=1) - m.radius_m - 0.5
    margin = planner.settings.margin_m
    short = np.flatnonzero(gaps < margin - 1e-5)
    assert short.size and set(short) <= set(np.flatnonzero(standing < margin)), short
    assert gaps.min() > standing.min(), (gaps.min(), standing.min())


def test_a_replan_answered_by_the_relaxed_nlp_is_counted_and_its_plan_followed() -> None:
    """The same sweep through a Scout, by a higher-priority robot's predicted path: the level
    counts one relaxed plan and no failure, and the Scout gets the plan (not a standing one)."""
    m, xavier = CATALOG["scout2"], CATALOG["xavier"]
    path = np.linspace([1.0, 0.0], [1.0 - 0.5 * N, 0.0], N + 1)
    higher = PlanningRobot(0, 1, xavier, BaseState(1.0, 0.0, np.pi), path[[0, -1]], np.pi,
                           future=path)  # fmt: skip
    scout = PlanningRobot(1, 2, m, BaseState(0.0, 0.0, 0.0), np.array([[0.0, 0.0], [2.0, 0.0]]),
                          0.0, base=TrackedBase(m))  # fmt: skip
    planners = LevelPlanners(H, BOUNDS, PlannerSettings(knots=N, obstacle_slots=1))
    counts = replan([higher, scout], Obstacles.empty(N), 0.0, planners, 0.05)
    assert counts == ReplanCounts(failures=0, relaxed=1)
    assert scout.base is not None and scout.base.plan is not None
    assert np.abs(scout.base.plan.inputs).max() > 0.1  # it moves: the relaxed plan, not standing


@pytest.mark.parametrize("inside_m", [0.03, 0.0, -0.02])
def test_a_base_starting_inside_a_margin_is_planned_and_keeps_its_clearance(
    inside_m: float,
) -> None:
    """A base that starts within the margin of a standing robot (the safety layer allows it,
    and even a slight overlap) gets a plan, keeps the clearance it has, less 1 mm, and drives
    on; with the full margin required from the first knot no plan exists and it would stand
    for good."""
    m = CATALOG["bullwinkle"]
    planner = LevelPlanner((m,), H, BOUNDS, PlannerSettings(knots=N, obstacle_slots=1))
    start = np.array([[0.0, 0.0, 0.0]])
    centre = np.array([0.0, m.radius_m + 0.3 + inside_m])  # beside the base, to its left
    standing = Obstacles(np.repeat(centre[None, None], N + 1, axis=1), np.array([0.3]))
    ref = reference_path(np.array([[0.0, 0.0], [2.0, 0.0]]), 0.8 * m.v_max_mps, H, N)[None]
    plans, stats = planner.solve(0.0, start, np.zeros((1, 2)), ref, np.zeros(1), np.zeros(1),
                                 standing)  # fmt: skip
    assert plans is not None, stats
    gaps = np.linalg.norm(plans[0].states[:, :2] - centre, axis=1) - m.radius_m - 0.3
    assert gaps.min() >= inside_m - 1e-3 - 1e-5
    assert plans[0].states[-1, 0] > 0.5  # it drove on along its reference


def test_a_base_starting_within_the_margin_of_a_standing_robot_gets_around_it() -> None:
    # The Scout stands 0.02 m from Bullwinkle, inside the planner's 0.05 m margin, and between
    # Bullwinkle and its goal. With the full margin required from the first knot, starting at
    # rest, Bullwinkle could not get clear and no replan ever succeeded; it now keeps its 0.02 m
    # and drives around.
    data = scenario_dict(
        name="blocked",
        time={"dt": 0.1, "limit": 20.0},
        robots=[
            {"name": "scout", "model": "scout2", "priority": 1,
             "start": [0.0, 0.0, 0.0], "goal": [0.0, 0.0, 0.0]},
            {"name": "bw", "model": "bullwinkle", "priority": 2,
             "start": [0.675, 0.0, 3.1416], "goal": [-3.0, 0.0, 3.1416]},
        ],
    )  # fmt: skip
    result = solve(parse_scenario(data), "force")
    assert result.solver_failures == 0
    assert result.metrics.success and result.metrics.collisions == 0


@pytest.mark.parametrize("model", ["scout2", "peoplebot", "bullwinkle"])
def test_a_tracked_base_drives_a_free_run_at_its_top_speed(model: str) -> None:
    """Alone on a free straight run of 6 m, facing its goal, a tracked base arrives within 10%
    of the least time its speed and acceleration bounds allow, ``d / v + v / a`` (accelerate,
    cruise, brake): its plan follows the chord at top speed, not at a fraction of it."""
    data = scenario_dict(
        name="free-run",
        time={"dt": 0.1, "limit": 30.0},
        robots=[{"name": "base", "model": model, "priority": 1,
                 "start": [-3.0, 0.0, 0.0], "goal": [3.0, 0.0, 0.0]}],
    )  # fmt: skip
    result = solve(parse_scenario(data), "qp")
    m, bounds = result.robot_metrics[0], CATALOG[model]
    least_s = 6.0 / bounds.v_max_mps + bounds.v_max_mps / bounds.a_max_mps2
    assert m.reached and m.time_to_goal_s <= 1.1 * least_s, (m.time_to_goal_s, least_s)


@pytest.mark.parametrize("curved", [False, True], ids=["straight", "curved"])
def test_lqr_tracker_converges_from_a_perturbed_start(curved: bool) -> None:
    model = CATALOG["scout2"]
    tracker = UnicycleTracker(model)
    t = np.arange(0.0, 12.0, 0.05)
    v, w = 0.5, (0.2 if curved else 0.0)
    if curved:
        th = w * t
        ref = np.stack([np.sin(th) / w * v, (1 - np.cos(th)) / w * v, th], axis=1)
    else:
        ref = np.stack([v * t, np.zeros_like(t), np.zeros_like(t)], axis=1)
    u_ref = np.stack([np.full_like(t, v), np.full_like(t, w)], axis=1)
    states = closed_loop_response(model, tracker, t, ref, u_ref, np.array([-0.2, 0.3, 0.4]))
    start_error = np.linalg.norm(tracking_error(states[0], ref[0]))
    final_error = np.linalg.norm(tracking_error(states[-1], ref[-1]))
    assert start_error > 0.4
    assert final_error < 1e-3


def test_the_saturated_tracker_the_runs_use_converges_within_the_bounds() -> None:
    """The tracker as runs use it (saturated by speed, turn rate and acceleration) brings a
    perturbed Scout onto a straight reference, every input within its bounds."""
    from qpcoord.motion.tracking import plant, step_plant

    model = CATALOG["scout2"]
    tracker, base = UnicycleTracker(model), plant(model, "base")
    dt, v = 0.1, 0.5
    x, u = np.array([-0.2, 0.3, 0.4]), np.zeros(2)
    for k in range(120):
        ref = np.array([v * k * dt, 0.0, 0.0])
        new = tracker.control(x, ref, np.array([v, 0.0]), u, dt)
        assert abs(new[0]) <= model.v_max_mps + 1e-9 and abs(new[1]) <= model.omega_max_radps + 1e-9
        assert abs(new[0] - u[0]) <= model.a_max_mps2 * dt + 1e-9
        assert abs(new[1] - u[1]) <= model.alpha_max_radps2 * dt + 1e-9
        u = new
        x = step_plant(base, x, u, dt)
    final = np.array([v * 120 * dt, 0.0, 0.0])
    assert np.linalg.norm(tracking_error(x, final)) < 1e-2


def test_the_gain_schedule_stays_finite_at_rest() -> None:
    schedule = UnicycleTracker(CATALOG["bullwinkle"]).schedule
    for v in (0.0, 1e-6, -1e-6, 0.05, 0.5, -0.5):
        K = schedule.gain(v)
        assert np.all(np.isfinite(K)) and abs(K[1, 1]) > 0.0  # still steers toward the path


def test_the_trackers_of_one_model_share_its_gain_schedule_read_only() -> None:
    """Computed once per model (21 LQR solves), the same as computed afresh, and not writable:
    a tracker that changed it would change every other tracker of the model."""
    model = CATALOG["scout2"]
    first, second = UnicycleTracker(model).schedule, UnicycleTracker(model).schedule
    assert first is second and UnicycleTracker(CATALOG["bullwinkle"]).schedule is not first
    fresh = LqrSchedule.computed(model)
    assert np.array_equal(first.gains, fresh.gains) and np.array_equal(first.speeds, fresh.speeds)
    with pytest.raises(ValueError, match="read-only"):
        first.gains[0, 0, 0] = 0.0


@cache
def fig11(application: str, update: str = "force") -> RunResult:
    return solve(load_scenario(PAPER / f"fig11_{application}.yaml"), update)


def test_fig11_parts_reaches_the_goal_and_tracks_its_plan() -> None:
    result = fig11("parts")
    bw = result.robot_metrics[result.robot_names.index("bullwinkle")]
    assert result.metrics.collisions == 0 and result.metrics.success
    # The plant is the planner's unicycle: what remains is integration error (1.8e-8 m).
    assert bw.tracking_err_max_m <= 1e-6


def test_fig11_unified_base_cannot_follow_and_the_arm_leaves_its_plan() -> None:
    parts, unified = fig11("parts"), fig11("unified")
    i = unified.robot_names.index("bullwinkle")
    p, u = parts.robot_metrics[i], unified.robot_metrics[i]
    assert u.tracking_err_max_m >= 5.0 * max(p.tracking_err_max_m, 1e-3)
    assert u.ee_plan_dev_max_m >= 0.1  # the end effector is 10 cm and more off its plan
    assert unified.metrics.collisions == 0


def test_every_base_type_is_a_python_control_plant() -> None:
    from qpcoord.motion.tracking import plant, step_plant

    holonomic = plant(CATALOG["xavier"])
    np.testing.assert_allclose(
        step_plant(holonomic, np.zeros(3), np.array([0.3, -0.2, 0.5]), 2.0), [0.6, -0.4, 1.0]
    )
    unicycle = plant(CATALOG["scout2"])
    x = step_plant(unicycle, np.zeros(3), np.array([0.5, 0.25]), 2.0)
    np.testing.assert_allclose(x, unicycle_exact(np.zeros(3), 0.5, 0.25, 2.0), atol=1e-4)


def test_only_obstacles_the_horizon_can_reach_take_slots_and_the_rest_is_counted() -> None:
    """A base at the origin that can travel 3 m in the horizon: a disc 2.5 m away is within
    reach, one 4 m away only if it comes towards the base; beyond the maximum the farthest
    within reach (the shallowest inside it) are left out and counted."""
    start, travel, extra = np.zeros((1, 2)), np.array([3.0]), np.array([0.35])
    still = np.repeat(np.array([[2.5, 0.0], [4.0, 0.0]])[:, None], N + 1, axis=1)
    coming = np.linspace([4.0, 1.0], [2.0, 1.0], N + 1)[None]
    obstacles = Obstacles(np.concatenate([still, coming]), np.full(3, 0.2))
    disc, _, _ = obstacles.reachable(start, travel, extra)
    # 2.5 - 0.2 - 0.35 = 1.95 <= 3; 4 - 0.55 = 3.45 > 3; the coming one ends 2.24 - 0.55 away.
    np.testing.assert_allclose(disc[:2], [3.0 - 1.95, 3.0 - 3.45])
    assert disc[2] > 0
    kept, dropped = obstacles.within_reach(
        start, travel, extra, max_slots=8, max_edges=8, max_pieces=8
    )
    assert kept.radii_m.shape == (2,) and dropped == 0
    kept, dropped = obstacles.within_reach(
        start, travel, extra, max_slots=1, max_edges=8, max_pieces=8
    )
    # The deepest within reach stays: the coming disc (3 - 1.69 = 1.31 against 1.05).
    assert dropped == 1 and kept.paths[0, -1, 0] == 2.0
    # An edge, and a piece (a wall's segment, a rack): reachable by their distance, not by
    # their vertices'.
    segment = np.array([[2.0, -5.0], [2.0, 5.0]])
    rack = np.array([[2.5, -3.0], [3.3, -3.0], [3.3, 3.0], [2.5, 3.0]])
    wall = Obstacles(np.zeros((0, N + 1, 2)), np.zeros(0), segment[None], pieces=(segment, rack))
    _, edge, piece = wall.reachable(start, travel, extra)
    np.testing.assert_allclose(edge, [3.0 - (2.0 - 0.35)])
    np.testing.assert_allclose(piece, [3.0 - (2.0 - 0.35), 3.0 - (2.5 - 0.35)])


def test_a_planner_grows_its_slots_to_every_obstacle_within_reach() -> None:
    """Twelve posts lining a lane the base drives along, a thirteenth in the lane: the planner
    starts with 8 slots and is rebuilt with 16, so its plan keeps clear of all of them."""
    m = CATALOG["scout2"]
    planner = LevelPlanner((m,), H, BOUNDS, PlannerSettings(knots=N, obstacle_slots=8))
    xs = np.arange(0.5, 3.5, 0.5)
    centres = np.vstack(
        [np.column_stack([xs, np.full(6, 0.7)]), np.column_stack([xs, np.full(6, -0.7)]),
         [[1.5, 0.1]]]
    )  # fmt: skip
    posts = Obstacles(np.repeat(centres[:, None], N + 1, axis=1), np.full(13, 0.08))
    start = np.array([[0.0, 0.0, 0.0]])
    ref = reference_path(np.array([[0.0, 0.0], [3.0, 0.0]]), 0.8 * m.v_max_mps, H, N)[None]
    plans, stats = planner.solve(0.0, start, np.zeros((1, 2)), ref, np.zeros(1), np.zeros(1), posts)
    assert planner.slots == 16 and stats.dropped == 0
    assert plans is not None, stats
    knots = plans[0].states[:, :2]
    gaps = np.linalg.norm(knots[:, None] - centres[None], axis=-1) - 0.08 - m.radius_m
    assert gaps[1:].min() >= planner.settings.margin_m - 1e-5
    assert gaps[1:].min() < planner.settings.margin_m + 0.05  # some post bound the plan


def test_a_polygon_is_kept_clear_as_a_polygon() -> None:
    """A long wall across half the way: the plan keeps ``r + margin`` from it at every knot
    (no sampled discs with gaps between them) and goes around its end, although the reference
    it starts from clips the wall: kept off by its edges, and by the half-planes of its one
    convex piece (which the reference's knots inside the margin give planes no plan can keep:
    solved again behind its own)."""
    m = CATALOG["scout2"]
    planner = LevelPlanner((m,), H, BOUNDS, PlannerSettings(knots=N))
    wall = np.array([[1.0, -3.0], [1.2, -3.0], [1.2, 0.4], [1.0, 0.4]])
    edges = np.stack([wall, np.roll(wall, -1, axis=0)], axis=1)
    obstacles = Obstacles(np.zeros((0, N + 1, 2)), np.zeros(0), edges)
    start = np.array([[0.0, 0.0, 0.0]])
    # The guided reference bends around the wall's end, as guidance makes it, but too tightly.
    path = np.array([[0.0, 0.0], [1.1, 0.5], [2.2, 0.0]])
    ref = reference_path(path, 0.8 * m.v_max_mps, H, N)[None]
    plans, stats = planner.solve(
        0.0, start, np.zeros((1, 2)), ref, np.zeros(1), np.zeros(1), obstacles
    )
    assert plans is not None, stats
    knots = plans[0].states[:, :2]
    assert polygon_distance(ref[0], wall)[0].min() < m.radius_m  # the reference clips it
    d, _ = polygon_distance(knots, wall)
    assert d.min() >= m.radius_m + planner.settings.margin_m - 1e-5
    assert knots[:, 1].max() > 0.4 + m.radius_m  # around the wall's end
    by_planes = LevelPlanner((m,), H, BOUNDS, PlannerSettings(knots=N))
    pieces = Obstacles(np.zeros((0, N + 1, 2)), np.zeros(0), edges, (wall,))
    plans, stats = by_planes.solve(
        0.0, start, np.zeros((1, 2)), ref, np.zeros(1), np.zeros(1), pieces
    )
    assert plans is not None and not stats.relaxed, stats
    assert by_planes.edge_slots == 0 and by_planes.piece_slots > 0
    knots = plans[0].states[:, :2]
    d, _ = polygon_distance(knots, wall)
    assert d.min() >= m.radius_m + planner.settings.margin_m - 1e-5
    assert knots[:, 1].max() > 0.4 + m.radius_m
