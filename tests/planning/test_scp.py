"""A large level planned by sequential convex programming, checked against the model, its
bounds, its clearances and the coupled NLP (Fatrop; the oracle); and planned in turn, one NLP
per base."""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from typing import Any

import numpy as np
import pytest

from qpcoord import solve
from qpcoord.geometry import polygon_distance
from qpcoord.motion.base import BaseState
from qpcoord.motion.plan import Plan
from qpcoord.motion.tracked import TrackedBase
from qpcoord.planning import scp
from qpcoord.planning.levels import LevelPlanners, PlanningRobot, replan
from qpcoord.planning.nlp import LevelPlanner
from qpcoord.planning.problem import LargeLevels, Obstacles, PlannerSettings, reference_path
from qpcoord.planning.scp import LevelSCP
from qpcoord.results.metrics import pair_clearance
from qpcoord.robots.catalog import CATALOG
from qpcoord.robots.model import RobotModel
from qpcoord.scenario.generate import scenario as generated
from tests.planning.test_nlp import assert_obeys_the_unicycle_and_every_bound

BOUNDS = np.array([-5.0, -5.0, 5.0, 5.0])
H = 0.1
N = 30
SETTINGS = PlannerSettings(knots=N, obstacle_slots=2)


def swap(
    bases: int, radius_m: float = 1.6
) -> tuple[tuple[RobotModel, ...], np.ndarray, np.ndarray]:
    """Skid-steer and differential bases on a circle, each to the opposite point: every
    straight reference runs through the centre, through all the others'."""
    kinds = ("bullwinkle", "scout2", "peoplebot")
    models = tuple(CATALOG[kinds[i % 3]] for i in range(bases))
    angles = 2 * np.pi * np.arange(bases) / bases + 0.2
    starts = np.stack([radius_m * np.cos(angles), radius_m * np.sin(angles), angles + np.pi], 1)
    refs = np.stack(
        [
            reference_path(np.stack([s[:2], -s[:2]]), 0.8 * m.v_max_mps, H, N)
            for s, m in zip(starts, models, strict=True)
        ]
    )
    return models, starts, refs


def plans_of(planner: LevelPlanner | LevelSCP, bases: int, obstacles: Obstacles) -> list[Plan]:
    _, starts, refs = swap(bases)
    plans, stats = planner.solve(
        0.0, starts, np.zeros((bases, 2)), refs, np.zeros(bases), np.zeros(bases), obstacles
    )
    assert plans is not None, stats
    return plans


@cache
def scp_swap() -> tuple[list[Plan], tuple[RobotModel, ...]]:
    """The SCP's plans for two bases swapping head-on, from a cold start."""
    models, _, _ = swap(2)
    return plans_of(LevelSCP(models, H, BOUNDS, SETTINGS), 2, Obstacles.empty(N)), models


def test_scp_plans_obey_the_unicycle_and_every_bound() -> None:
    plans, models = scp_swap()
    for plan, m in zip(plans, models, strict=True):
        assert_obeys_the_unicycle_and_every_bound(plan, m, 1e-9)


def plan_cost(plans: list[Plan], refs: np.ndarray) -> float:
    """The NLP's cost of ``plans`` (no goal heading)."""
    s = SETTINGS
    total = 0.0
    for p, ref in zip(plans, refs, strict=True):
        total += s.w_ref * float(np.sum((p.states[1:, :2] - ref[1:]) ** 2))
        total += s.w_goal * float(np.sum((p.states[-1, :2] - ref[-1]) ** 2))
        du = np.diff(np.vstack([np.zeros(2), p.inputs]), axis=0)
        total += s.w_dv * float(np.sum(du[:, 0] ** 2)) + s.w_dw * float(np.sum(du[:, 1] ** 2))
    return total


def test_scp_is_as_good_as_the_coupled_nlp_where_bases_cross() -> None:
    """Two bases crossing at right angles with a higher-priority robot crossing both (the
    NLP's own test scene): the SCP's plans keep apart as the NLP's do, and their cost is within
    10 % of the NLP's optimum."""
    models = (CATALOG["bullwinkle"], CATALOG["scout2"])
    starts = np.array([[-1.5, 0.0, 0.0], [0.0, -1.5, np.pi / 2]])
    goals = np.array([[2.0, 0.0], [0.0, 2.0]])
    refs = np.stack(
        [
            reference_path(np.stack([s[:2], g]), 0.8 * m.v_max_mps, H, N)
            for s, g, m in zip(starts, goals, models, strict=True)
        ]
    )
    obstacle = Obstacles(np.linspace([1.0, -1.0], [-1.0, 1.0], N + 1)[None], np.array([0.3]))
    radii = np.array([models[0].radius_m, models[1].radius_m, 0.3])
    costs = []
    for planner in (LevelSCP(models, H, BOUNDS, SETTINGS), LevelPlanner(models, H, BOUNDS,
                                                                         SETTINGS)):  # fmt: skip
        plans, stats = planner.solve(
            0.0, starts, np.zeros((2, 2)), refs, np.zeros(2), np.zeros(2), obstacle
        )
        assert plans is not None, stats
        paths = np.stack([p.states[:, :2] for p in plans] + [obstacle.paths[0]], axis=1)
        assert pair_clearance(paths, radii).min() >= 0.0
        costs.append(plan_cost(plans, refs))
    assert costs[0] <= 1.10 * costs[1], costs
    assert costs[1] > 1.0  # the obstacle and the other base cost something


def replanned(
    models: tuple[RobotModel, ...],
    starts: np.ndarray,
    goals: np.ndarray,
    replans: int,
    *,
    hold_first: bool = False,
) -> np.ndarray:
    """The states (R, 3) after ``replans`` SCP replans 0.5 s apart, each from where the last
    plans reach, with references straight to ``goals`` (the first to where the bases stand if
    ``hold_first``); every plan keeps every pair apart at every knot."""
    planner = LevelSCP(models, H, BOUNDS, SETTINGS)
    states, controls = starts.copy(), np.zeros((len(models), 2))
    radii = np.array([m.radius_m for m in models])
    for k in range(replans):
        t = 0.5 * k
        targets = states[:, :2] if hold_first and k == 0 else goals
        refs = np.stack(
            [
                reference_path(np.stack([x[:2], g]), 0.8 * m.v_max_mps, H, N)
                for x, g, m in zip(states, targets, models, strict=True)
            ]
        )
        none = np.zeros(len(models))
        plans, stats = planner.solve(t, states, controls, refs, none, none, Obstacles.empty(N))
        assert plans is not None, stats
        paths = np.stack([p.states[:, :2] for p in plans], axis=1)
        assert pair_clearance(paths, radii).min() >= 0.0
        states = np.array([p.state_at(t + 0.5) for p in plans])
        controls = np.array([p.input_at(t + 0.5) for p in plans])
    return states


def test_bases_meeting_head_on_pass_each_other_over_replans() -> None:
    """Two bases swapping head-on, replanned every 0.5 s along their last plans: the SCP's
    half-planes between moving bodies are turned so that each keeps to its right, so the pair
    does not stop nose to nose (a first-order model of a standing unicycle cannot move sideways)
    but passes, apart at every knot of every plan."""
    models, starts, _ = swap(2)
    states = replanned(models, starts, -starts[:, :2], 16)
    # Each is past the other, on the far half of the line it started on.
    along = np.einsum("rd,rd->r", states[:, :2], starts[:, :2])
    assert np.all(along < 0.0), along


def test_bases_stopped_nose_to_nose_get_going_again() -> None:
    """Two Scouts standing face to face, each with its goal behind the other, after a plan that
    held them still: about a standing unicycle the QPs' linearised dynamics cannot move it
    sideways and a turn does not move it at all, so a shifted standing plan would stay so (they
    did, 0.48 m apart, over 8 s of replans). A standing base's guess is laid along its
    reference again, and both arrive, apart at every knot of every plan."""
    models = (CATALOG["scout2"], CATALOG["scout2"])
    starts = np.array([[-0.3, 0.0, 0.0], [0.3, 0.0, np.pi]])
    goals = np.array([[1.5, 0.0], [-1.5, 0.0]])
    states = replanned(models, starts, goals, 17, hold_first=True)
    assert np.linalg.norm(states[:, :2] - goals, axis=1).max() < 0.1, states


def parked_beside_its_goal(replans: int) -> np.ndarray:
    """A Scout standing 6 cm beside its goal, heading along the goal's heading but for 0.1
    rad, the other base of its level parked at its own goal 2 m away; its state (3,) after
    ``replans`` SCP replans 0.5 s apart, each from where the last plan reaches, its reference
    straight to the goal and the goal heading on."""
    models = (CATALOG["scout2"], CATALOG["scout2"])
    goals = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    states = np.array([[0.0, -0.06, 0.1], [2.0, 0.0, 0.0]])
    planner = LevelSCP(models, H, BOUNDS, SETTINGS)
    controls = np.zeros((2, 2))
    for k in range(replans):
        t = 0.5 * k
        refs = np.stack(
            [
                reference_path(np.stack([x[:2], g[:2]]), 0.8, H, N)
                for x, g in zip(states, goals, strict=True)
            ]
        )
        on = np.ones(2, bool)
        plans, stats = planner.solve(t, states, controls, refs, goals[:, 2], on, Obstacles.empty(N))
        assert plans is not None, stats
        states = np.array([p.state_at(t + 0.5) for p in plans])
        controls = np.array([p.input_at(t + 0.5) for p in plans])
    return states[0]


def test_a_base_stuck_beside_its_goal_gets_there(monkeypatch: pytest.MonkeyPatch) -> None:
    """A unicycle a few centimetres beside its goal, heading along it, is a fixed point of the
    SCP's QPs: their linearisation about a slow base cannot move it sideways. Its own NLP
    seeds the iterate (``LevelSCP._seed_short``) with the manoeuvre, and it arrives within the
    goal tolerance; without the seed it stays where it stands."""
    tolerance = SETTINGS.goal_tolerance_m
    x = parked_beside_its_goal(12)
    assert np.linalg.norm(x[:2]) <= tolerance and abs(x[2]) <= 0.1, x
    none = False, 0
    monkeypatch.setattr(LevelSCP, "_seed_short", lambda *args: none)
    stuck = parked_beside_its_goal(12)
    assert np.linalg.norm(stuck[:2]) > tolerance, stuck


def test_scp_keeps_clear_of_a_moving_disc_and_a_wall() -> None:
    models, _, _ = swap(2)
    crossing = np.linspace([1.2, -1.2], [-1.2, 1.2], N + 1)[None]
    wall = np.array([[-0.1, -3.0], [0.1, -3.0], [0.1, -0.9], [-0.1, -0.9]])
    obstacles = Obstacles(
        crossing, np.array([0.3]), np.stack([wall, np.roll(wall, -1, axis=0)], axis=1)
    )
    plans = plans_of(LevelSCP(models, H, BOUNDS, SETTINGS), 2, obstacles)
    for p, m in zip(plans, models, strict=True):
        disc = np.linalg.norm(p.states[:, :2] - crossing[0], axis=1) - 0.3 - m.radius_m
        assert disc.min() >= 0.0, disc.min()
        d, _ = polygon_distance(p.states[:, :2], wall)
        assert d.min() >= m.radius_m, d.min()


Solve = tuple[tuple[Any, ...], np.ndarray | None, str]


def record_solves(patch: pytest.MonkeyPatch) -> list[Solve]:
    """Every OSQP solve of the SCP from now on (until ``patch`` is undone): its arguments,
    solution and status."""
    solved: list[Solve] = []
    solve_qp = scp._Session.solve

    def recording(self: scp._Session, *args: Any) -> tuple[np.ndarray | None, str]:
        z, status = solve_qp(self, *args)
        solved.append((args, z, status))
        return z, status

    patch.setattr(scp._Session, "solve", recording)
    return solved


def test_a_qp_that_has_not_converged_still_moves_the_plans(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """OSQP is bounded by iterations; a QP stopped short gives a direction that the merit's
    line search accepts or not, never a failed replan: with 10 iterations per QP the swap is
    still planned, apart (the straight references overlap by 0.655 m), consistent with the
    model and every bound."""
    solved = record_solves(monkeypatch)
    monkeypatch.setitem(scp.OSQP_SETTINGS, "max_iter", 10)
    models, _, _ = swap(2)
    plans = plans_of(LevelSCP(models, H, BOUNDS, SETTINGS), 2, Obstacles.empty(N))
    statuses = [status for *_, status in solved]
    assert "maximum iterations reached" in statuses, statuses
    for plan, m in zip(plans, models, strict=True):
        assert_obeys_the_unicycle_and_every_bound(plan, m, 1e-9)
    paths = np.stack([p.states[:, :2] for p in plans], 1)
    assert pair_clearance(paths, np.array([m.radius_m for m in models])).min() >= 0.0


def test_scp_is_deterministic() -> None:
    models, _, _ = swap(6)
    a = plans_of(LevelSCP(models, H, BOUNDS, SETTINGS), 6, Obstacles.empty(N))
    b = plans_of(LevelSCP(models, H, BOUNDS, SETTINGS), 6, Obstacles.empty(N))
    for p, q in zip(a, b, strict=True):
        assert np.array_equal(p.states, q.states) and np.array_equal(p.inputs, q.inputs)


@pytest.mark.parametrize("large_levels", ["scp", "sequential"])
def test_a_large_level_is_planned_and_kept_apart(large_levels: LargeLevels) -> None:
    """Eight bases of one level through the centre at once (above ``max_coupled``): one SCP
    for all, or one NLP per base in turn; no failure, every pair apart at every knot, and every
    base on its way."""
    models, starts, _ = swap(8, radius_m=2.5)
    robots = [
        PlanningRobot(i, 1, m, BaseState(*s), np.stack([s[:2], -s[:2]]), 0.0, base=TrackedBase(m))
        for i, (m, s) in enumerate(zip(models, starts, strict=True))
    ]
    planners = LevelPlanners(H, BOUNDS, replace(SETTINGS, large_levels=large_levels))
    counts = replan(robots, Obstacles.empty(N), 0.0, planners, 0.1)
    assert counts.failures == 0 and counts.relaxed == 0
    kinds = [type(p) for p in planners.planners.values()]
    assert kinds == ([LevelSCP] if large_levels == "scp" else [LevelPlanner] * 8)
    paths = np.stack([r.base.plan.states[:, :2] for r in robots if r.base and r.base.plan], 1)
    radii = np.array([m.radius_m for m in models])
    assert pair_clearance(paths, radii).min() >= 0.0
    # From 2 |s| away from the goal -s.
    progress = 2 * np.linalg.norm(starts[:, :2], axis=1) - np.linalg.norm(
        paths[-1] + starts[:, :2], axis=1
    )
    assert np.all(progress > 0.3), progress


@pytest.mark.parametrize("large_levels", ["scp", "sequential"])
def test_a_level_of_six_scouts_swapping_across_a_circle_arrives(large_levels: LargeLevels
                                                               ) -> None:  # fmt: skip
    """A whole run: six Scouts of one priority level swap across a circle (every chord through
    the centre), planned together by SCP or in turn: all arrive, no contact, no failed
    replan."""
    s = generated("circle", 6, 0, model="scout2", same_priority=True)
    s = s.model_copy(update={"method": s.method.model_copy(update={"large_levels": large_levels})})
    row = solve(s, "qp").run_row()
    assert row["success"] and row["collisions"] == 0, row
    assert row["solver_failures"] == 0, row


def test_keys_follow_their_rows_to_the_next_replan() -> None:
    """A row at knot ``k`` is the row at knot ``k - shift`` of a replan ``shift`` knots later
    (a soft row's slack bound with it); the present state's rows stay; past knots drop out."""
    knots = np.arange(6)
    pair = scp.row_keys(scp.PAIR, 2, 5, knots)
    assert np.array_equal(scp.shifted_keys(pair, 2)[2:], scp.row_keys(scp.PAIR, 2, 5, knots[:4]))
    assert np.all(scp.shifted_keys(pair, 2)[:2] == -1)
    slack = pair | scp.SLACK_KEY
    assert np.array_equal(scp.shifted_keys(slack, 2)[2:], pair[:4] | scp.SLACK_KEY)
    present = scp.row_keys(scp.X0, a=np.arange(3), comp=1)
    assert np.array_equal(scp.shifted_keys(present, 4), present)
    assert np.unique(np.concatenate([pair, slack, present])).size == 15


def test_a_qp_starts_from_the_duals_of_the_same_rows(monkeypatch: pytest.MonkeyPatch) -> None:
    """The duals of a solved QP are carried by key to the same QP with its rows in reverse
    order, each to its own row. Every QP of a cold start, solved again so from its primal
    solution: with its duals carried OSQP takes at most half the iterations it takes from zero
    duals (median over the QPs; a QP can take more)."""
    solved = record_solves(monkeypatch)
    models, _, _ = swap(4)
    plans_of(LevelSCP(models, H, BOUNDS, SETTINGS), 4, Obstacles.empty(N))
    monkeypatch.undo()
    qps = [args for args, *_ in solved]
    solve_qp = scp._Session.solve
    assert len(qps) >= 5
    runs: dict[bool, list[int]] = {True: [], False: []}
    for P, q, A, lo, up, keys, _ in qps:
        first = scp._Session()
        z, _ = solve_qp(first, P, q, A, lo, up, keys, np.zeros(P.shape[0]))
        assert z is not None and first.duals is not None
        carried = scp._Session(first.duals)._carried(keys[::-1])
        assert np.array_equal(carried, first.duals[1][::-1])
        backwards = A.tocsr()[::-1].tocsc()
        for carry in (True, False):
            again = scp._Session(first.duals if carry else None)
            z_again, status = solve_qp(again, P, q, backwards, lo[::-1], up[::-1], keys[::-1], z)
            assert z_again is not None and status == "solved"
            runs[carry].append(again.iterations)
    assert 2 * np.median(runs[True]) <= np.median(runs[False]), runs


def qps_of_a_cold_start(margin_m: float) -> list[tuple[tuple[Any, ...], np.ndarray]]:
    """Every OSQP solve (arguments, solution) of the first SCP QP of eight bases swapping,
    with rows met by more than ``margin_m`` at the iterate left out (``scp.LAZY_MARGIN_M``)."""
    models, starts, refs = swap(8, radius_m=2.5)
    planner = LevelSCP(models, H, BOUNDS, SETTINGS)
    still = np.zeros((8, 2))
    U = planner._feasible(planner._guess(0.0, starts, refs)[0], still)
    X = planner._rollout(starts, U)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(scp, "LAZY_MARGIN_M", margin_m)
        solved = record_solves(patch)
        given = scp._Given(still, refs, np.zeros(8), np.zeros(8), Obstacles.empty(N))
        planner._qp(starts, X, U, scp.HEADING_TRUST_RAD, scp._Session(), given)
    assert all(z is not None for _, z, _ in solved), solved
    return [(args, z) for args, z, _ in solved if z is not None]


def test_rows_left_out_of_a_qp_do_not_change_its_solution() -> None:
    """Rows far from binding at the iterate are left out until the solution violates one; the
    last solution then meets every row of the QP with none left out, to OSQP's tolerance (the
    first, before rows are let back in, does not), and has its cost. Here every row the
    iterate meets with room to spare is left out."""
    full = qps_of_a_cold_start(np.inf)
    lazy = qps_of_a_cold_start(0.0)
    assert len(full) == 1 and len(lazy) >= 2
    (P, q, A, lo, up, _, _), z_full = full[0]
    assert lazy[-1][0][2].shape[0] < A.shape[0]  # rows are still left out

    def violation(z: np.ndarray) -> tuple[float, float]:
        """The worst violation of a row of the whole QP at ``z``, and OSQP's tolerance."""
        Az = A @ z
        eps = scp.OSQP_SETTINGS["eps_abs"] + scp.OSQP_SETTINGS["eps_rel"] * np.abs(Az).max()
        return max(float((lo - Az).max()), float((Az - up).max())), eps

    first, eps = violation(lazy[0][1])
    assert first > 10 * eps, (first, eps)
    last, eps = violation(lazy[-1][1])
    assert last <= eps, (last, eps)

    def cost(x: np.ndarray) -> float:
        return float(0.5 * x @ (P @ x + P.T @ x - P.diagonal() * x) + q @ x)

    z = lazy[-1][1]
    assert abs(cost(z) - cost(z_full)) <= 1e-3 * abs(cost(z_full)), (cost(z), cost(z_full))
