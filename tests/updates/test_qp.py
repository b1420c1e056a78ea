"""The QP reformulation against the force-based reference (docs/qp.md)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import osqp
import pytest

from qpcoord import load_scenario, parse_scenario, solve
from qpcoord.chords.chord import Chord, Modification
from qpcoord.chords.forces import ChordParams, elastic_force, force_residual, repulsive_force
from qpcoord.geometry import Array
from qpcoord.updates.force import ForceUpdate
from qpcoord.updates.qp import ChordQp, ChordQpData, QpSettings, QpUpdate
from qpcoord.updates.qp.chord_qp import Linearisation, QpPattern
from qpcoord.updates.qp.solvers import OSQP_EPS, OSQP_MAX_ITER, OsqpBackend, QpResult
from qpcoord.world.obstacles import ObstacleField
from tests.conftest import PAPER, scenario_dict

PARAMS = ChordParams(k_c=1.0, k_r=4.0, d_r_m=0.8, alpha=0.2, radius_m=0.3)


def bent_chord(
    M: int,
    start: tuple[float, float] = (0.0, 0.0),
    goal: tuple[float, float] = (5.0, 0.0),
    amp: float = 0.1,
) -> Chord:
    chord = Chord.straight(np.array(start), np.array(goal), M, Modification.FIRST)
    chord.poses[1:-1, 1] += amp * np.sin(2 * np.pi * np.arange(1, M + 1) / (M + 1))
    return chord


def qp_step(
    chord: Chord, field: ObstacleField, params: ChordParams, settings: QpSettings
) -> np.ndarray:
    before = chord.poses.copy()
    report = QpUpdate(settings).update(chord, field, params, 1)
    assert report.failures == 0
    return np.asarray(chord.poses[1:-1] - before[1:-1])


@pytest.mark.parametrize("coupling", ["chord", "pose"])
def test_qp_step_is_the_force_step_to_first_order(coupling: str) -> None:
    errors = []
    for alpha in (0.02, 0.01):
        params = replace(PARAMS, alpha=alpha)
        settings = QpSettings(mu=1.0 / alpha, trust_region_m=10.0, coupling=coupling)  # type: ignore[arg-type]
        chord = bent_chord(12, amp=0.4)
        force_step = alpha * elastic_force(chord.poses, params.k_c)
        errors.append(np.abs(qp_step(chord, ObstacleField(), params, settings) - force_step).max())
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.1)


HEADINGS = {
    "standing": None,
    # The first disc drives south at the chord, which lies ahead of it: pushed aside.
    "moving": np.tile([[0.0, -1.0], [0.0, 0.0]], (6, 1, 1)),
}


@pytest.mark.parametrize("headings", sorted(HEADINGS))
def test_soft_repulsion_gradient_is_eq3_at_the_linearisation_point(headings: str) -> None:
    chord = bent_chord(6, amp=0.0)
    field = ObstacleField(
        disc_centres=np.array([[2.0, 0.9], [3.6, -1.0]]),
        disc_radii_m=np.array([0.3, 0.25]),
        disc_headings=HEADINGS[headings],
    )
    qp = ChordQp(6, PARAMS, QpSettings())
    data = qp.build(chord, field)
    A = qp.matrices(data)[1].toarray()
    soft = slice(data.pattern.n, data.pattern.n + data.pattern.n_slack)
    A_delta, lower = A[soft, : qp.n_delta], data.lower[soft]

    def slack_penalty(delta: np.ndarray) -> float:
        # The optimal slack for a step: the least s >= 0 that satisfies every soft row.
        s = np.maximum(lower - A_delta @ delta, 0.0)
        return 0.5 * PARAMS.k_r * float(s @ s)

    h = 1e-7
    grad = np.array(
        [(slack_penalty(h * e) - slack_penalty(-h * e)) / (2 * h) for e in np.eye(qp.n_delta)]
    )
    d, n = field.clearance(chord.poses[1:-1], PARAMS.radius_m, repulsion=True)
    rf = repulsive_force(d, n, PARAMS.k_r, PARAMS.d_r_m)
    assert np.abs(rf).max() > 0.5  # the obstacles are in range
    if headings == "moving":  # the rule is at work: some push is not along the gradient
        assert not np.allclose(n, field.clearance(chord.poses[1:-1], PARAMS.radius_m)[1])
    np.testing.assert_allclose(grad, -rf.ravel(), atol=1e-6)
    np.testing.assert_allclose(data.q[: qp.n_delta], -elastic_force(chord.poses, 1.0).ravel())


def test_the_hard_clearance_is_linearised_along_the_gradient_not_eq3s_direction() -> None:
    """With a moving disc the soft rows push aside (Eq. 3's direction), while the hard rows
    ``n^T delta >= d_safe - d`` keep the clearance's gradient: along it, their first-order
    change of the clearance is exact."""
    chord = bent_chord(6, amp=0.0)
    field = ObstacleField(
        disc_centres=np.array([[2.0, 0.9], [3.6, -1.0]]),
        disc_radii_m=np.array([0.3, 0.25]),
        disc_headings=HEADINGS["moving"],
    )
    qp = ChordQp(6, PARAMS, QpSettings(d_safe_m=0.05))
    data = qp.build(chord, field)
    A = qp.matrices(data)[1].toarray()
    n, ns = data.pattern.n, data.pattern.n_slack
    pairs = data.pattern.pairs
    j = pairs // data.pattern.obstacles  # pair j K + k
    _, gradient = field.clearance(chord.poses[1:-1], PARAMS.radius_m)
    _, push = field.clearance(chord.poses[1:-1], PARAMS.radius_m, repulsion=True)
    soft, hard = A[n : n + ns], A[n + ns : n + 2 * ns]
    for row, (pair, way_pose) in enumerate(zip(pairs, j, strict=True)):
        cols = slice(2 * way_pose, 2 * way_pose + 2)
        np.testing.assert_allclose(soft[row, cols], push.reshape(-1, 2)[pair])
        np.testing.assert_allclose(hard[row, cols], gradient.reshape(-1, 2)[pair])
    assert not np.allclose(soft[:, : qp.n_delta], hard[:, : qp.n_delta])


def test_chord_hessian_is_positive_semidefinite() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        chord = Chord.straight(np.zeros(2), np.array([4.0, 0.0]), 10, Modification.FIRST)
        chord.poses[1:-1] += rng.normal(scale=0.4, size=(10, 2))
        qp = ChordQp(10, PARAMS, QpSettings(mu=1e-9, tangent_damping=1e-9))
        P, _ = qp.matrices(qp.build(chord, ObstacleField()))
        full = (P + P.T).toarray() - np.diag(P.diagonal())
        assert np.linalg.eigvalsh(full).min() > -1e-9


FIXED_POINT_CASES = {
    "M1 one disc": (1, (2.0, 0.0), [[1.0, -0.9]], [0.3]),
    "M3 one disc": (3, (2.0, 0.0), [[1.0, -1.0]], [0.5]),
    "M5 two discs": (5, (3.0, 0.0), [[1.0, -0.9], [2.0, 0.9]], [0.3, 0.3]),
    "M8 three discs": (8, (4.0, 0.0), [[1.0, -0.9], [2.0, 0.9], [3.0, -0.9]], [0.3, 0.3, 0.3]),
    "M6 large disc": (6, (3.0, 0.0), [[1.5, -2.0]], [1.5]),
    # A disc heading north-west at the chord, which lies ahead of it: Eq. 3 pushes aside.
    "M4 moving disc": (4, (3.0, 0.0), [[1.6, -0.9]], [0.3]),
}
FIXED_POINT_HEADINGS = {"M4 moving disc": [-0.6, 0.8]}


def relax(
    update: ForceUpdate | QpUpdate,
    chord: Chord,
    field: ObstacleField,
    tol: float = 1e-8,
    cap: int = 40000,
) -> int:
    for it in range(cap):
        if force_residual(chord, field, PARAMS) <= tol:
            return it
        update.update(chord, field, PARAMS, 1)
    raise AssertionError(f"no convergence in {cap} iterations")


@pytest.mark.parametrize("case", sorted(FIXED_POINT_CASES))
def test_force_and_qp_share_their_fixed_points(case: str) -> None:
    """Both relax to a force-balance residual <= 1e-8, and each limit is a fixed point of the other.

    For M >= 2 the equilibria of Eq. 2 + 3 are not isolated -- Eq. 2 keeps any spacing along a
    straight stretch, and way poses slide out to the edge of the repulsion range -- so from one
    start the two methods may stop at different points of the same set (see the note in
    ``qpcoord.updates.qp.chord_qp``). Where the equilibrium is isolated (M = 1) they meet.
    """
    M, goal, centres, radii = FIXED_POINT_CASES[case]
    heading = FIXED_POINT_HEADINGS.get(case)
    field = ObstacleField(
        disc_centres=np.array(centres, float),
        disc_radii_m=np.array(radii, float),
        disc_headings=None if heading is None else np.tile(heading, (M, len(radii), 1)),
    )
    by_force = bent_chord(M, goal=goal)
    by_qp = bent_chord(M, goal=goal)
    relax(ForceUpdate(), by_force, field)
    relax(QpUpdate(), by_qp, field)
    for limit, other in ((by_force, QpUpdate()), (by_qp, ForceUpdate())):
        again = Chord(poses=limit.poses.copy(), modification=limit.modification)
        for _ in range(20):
            other.update(again, field, PARAMS, 1)
        np.testing.assert_allclose(again.poses, limit.poses, atol=1e-6)
    if M == 1:
        np.testing.assert_allclose(by_qp.poses, by_force.poses, atol=1e-6)


def test_pairs_out_of_range_have_no_rows_and_change_nothing() -> None:
    """The QP of the pairs in range has the step of the QP of every pair (the rest ``-inf``)."""
    chord = bent_chord(12, amp=0.3)
    field = ObstacleField(
        disc_centres=np.array([[1.2, 0.7], [3.9, -0.6], [9.0, 9.0]]),
        disc_radii_m=np.array([0.3, 0.25, 0.3]),
        bounds=np.array([-5.0, -5.0, 10.0, 10.0]),
    )
    d, _ = field.clearance(chord.poses[1:-1], PARAMS.radius_m)
    in_range = int((d < PARAMS.d_r_m).sum())
    assert 0 < in_range < d.size // 4  # most pairs are out of range

    compact = ChordQp(12, PARAMS, QpSettings())
    data = compact.build(chord, field)
    assert data.pattern.n_slack == in_range
    every = ChordQp(12, PARAMS, QpSettings())
    every.pattern(field.count, np.arange(d.size))  # a pattern the pairs in range fit
    full = every.build(chord, field)
    assert full.pattern.n_slack == d.size
    assert np.isinf(full.lower[full.pattern.n :]).sum() == d.size - in_range

    steps = []
    for qp, qp_data in ((compact, data), (every, full)):
        result = OsqpBackend().solve(qp, qp_data)
        assert result.found and result.x is not None
        steps.append(qp.step(result.x))
    assert np.abs(steps[0]).max() > 1e-2
    np.testing.assert_allclose(steps[0], steps[1], atol=1e-8)


def test_duals_of_pairs_that_stay_in_range_carry_over() -> None:
    chord = bent_chord(8, amp=0.0)
    field = ObstacleField(disc_centres=np.array([[2.0, 0.9]]), disc_radii_m=np.array([0.3]))
    qp = ChordQp(8, PARAMS, QpSettings())
    before = qp.build(chord, field).pattern
    moved = ObstacleField(disc_centres=np.array([[2.4, 0.9]]), disc_radii_m=np.array([0.3]))
    after = qp.build(chord, moved).pattern
    assert after is not before
    common, mine, theirs = np.intersect1d(after.pairs, before.pairs, return_indices=True)
    assert 0 < common.size < after.n_slack  # some pairs stay, some are new
    y = np.arange(1.0, before.n_rows + 1.0)
    carried = after.carried_duals(y, before)
    nd = qp.n_delta
    np.testing.assert_array_equal(carried[:nd], y[:nd])
    for block in range(2):  # the slacks' bounds, then the soft rows
        mine_rows = nd + block * after.n_slack + mine
        np.testing.assert_array_equal(carried[mine_rows], y[nd + block * before.n_slack + theirs])
        new = np.setdiff1d(np.arange(after.n_slack), mine)
        assert not carried[nd + block * after.n_slack + new].any()


def test_a_chord_at_rest_keeps_its_poses_without_a_solve() -> None:
    class Counting(OsqpBackend):
        calls = 0

        def solve(self, qp: ChordQp, data: ChordQpData) -> QpResult:
            Counting.calls += 1
            return super().solve(qp, data)

    straight = Chord.straight(np.zeros(2), np.array([5.0, 0.0]), 10, Modification.FIRST)
    qp = ChordQp(10, PARAMS, QpSettings())
    data = qp.build(straight, ObstacleField())
    assert data.at_rest
    result = OsqpBackend().solve(qp, data)  # solved anyway: the zero step
    assert result.found and result.x is not None
    assert np.abs(qp.step(result.x)).max() < 1e-9

    update = QpUpdate()
    update.backend = Counting()
    linearised = 0
    linearise = ChordQp.linearise

    def counted(self: ChordQp, chord: Chord, field: ObstacleField) -> Linearisation:
        nonlocal linearised
        linearised += 1
        return linearise(self, chord, field)

    before = straight.poses.copy()
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ChordQp, "linearise", counted)
        update.update(straight, ObstacleField(), PARAMS, 3)
    assert Counting.calls == 0
    # The first iteration finds it at rest; the other two would find the same chord.
    assert (linearised, update.at_rest) == (1, 3)
    np.testing.assert_array_equal(straight.poses, before)
    near = ObstacleField(disc_centres=np.array([[2.5, 0.5]]), disc_radii_m=np.array([0.3]))
    assert not qp.build(straight, near).at_rest
    update.update(straight, near, PARAMS, 3)
    assert Counting.calls == 3
    assert np.abs(straight.poses - before).max() > 1e-2


def test_backends_agree_on_one_qp() -> None:
    field = ObstacleField(
        disc_centres=np.array([[2.5, 0.6]]),
        disc_radii_m=np.array([0.3]),
        bounds=np.array([-5.0, -5.0, 5.0, 5.0]),
    )
    steps = []
    for solver in ("osqp", "qpsolvers:osqp", "qpsolvers:daqp"):
        chord = bent_chord(15, amp=0.3)
        before = chord.poses.copy()
        assert QpUpdate(QpSettings(), solver).update(chord, field, PARAMS, 1).failures == 0
        steps.append(chord.poses - before)
    np.testing.assert_allclose(steps[1], steps[0], atol=1e-6)
    np.testing.assert_allclose(steps[2], steps[0], atol=1e-6)


def test_backends_agree_on_a_kept_pattern_with_a_pair_out_of_range() -> None:
    near = ObstacleField(disc_centres=np.array([[2.5, 0.6]]), disc_radii_m=np.array([0.3]))
    farther = ObstacleField(disc_centres=np.array([[2.5, 0.95]]), disc_radii_m=np.array([0.3]))
    probe = ChordQp(12, PARAMS, QpSettings())
    first = probe.build(bent_chord(12, amp=0.3), near)
    second = probe.build(bent_chord(12, amp=0.3), farther)
    assert second.pattern is first.pattern  # kept: no new pair came into range
    assert np.isinf(second.lower[second.pattern.n :]).any()  # a pair left it
    chords = []
    for solver in ("osqp", "qpsolvers:osqp", "qpsolvers:daqp"):
        chord, update = bent_chord(12, amp=0.3), QpUpdate(QpSettings(), solver)
        update.update(chord, near, PARAMS, 1)
        assert update.update(chord, farther, PARAMS, 2).failures == 0
        chords.append(chord.poses)
    assert np.abs(chords[0] - bent_chord(12, amp=0.3).poses).max() > 1e-2
    np.testing.assert_allclose(chords[1], chords[0], atol=1e-6)
    np.testing.assert_allclose(chords[2], chords[0], atol=1e-6)


class WrappedOsqp:
    """The osqp backend's calls made through ``osqp.OSQP``, OSQP's documented Python API."""

    def __init__(self) -> None:
        self.solver: osqp.OSQP | None = None
        self.pattern: QpPattern | None = None
        self.y = np.zeros(0)

    def solve(self, qp: ChordQp, data: ChordQpData) -> Array:
        if self.solver is None or data.pattern is not self.pattern:
            P, A = qp.matrices(data)
            self.solver = osqp.OSQP(algebra="builtin")
            self.solver.setup(
                P=P, q=data.q, A=A, l=data.lower, u=data.upper, verbose=False, eps_abs=OSQP_EPS,
                eps_rel=OSQP_EPS, max_iter=OSQP_MAX_ITER, polishing=False,
            )  # fmt: skip
            if self.pattern is not None:
                y = data.pattern.carried_duals(self.y, self.pattern)
                self.solver.warm_start(x=np.zeros(data.pattern.n), y=y)
            self.pattern = data.pattern
        else:
            self.solver.update(q=data.q, l=data.lower, u=data.upper, Px=data.P_data, Ax=data.A_data)
            self.solver.warm_start(x=np.zeros(data.pattern.n), y=self.y)
        result = self.solver.solve(raise_error=True)
        self.y = np.array(result.y)
        return np.array(result.x)


def test_the_osqp_backend_makes_the_calls_of_osqps_python_api_bit_for_bit() -> None:
    """New pattern, kept pattern (a pair left the range), new pattern (a pair entered it, duals
    carried): the same solutions to the last bit as through ``osqp.OSQP``."""
    fields = [
        ObstacleField(disc_centres=np.array([c]), disc_radii_m=np.array([0.3]))
        for c in ([2.5, 0.6], [2.5, 0.95], [1.0, 0.5])
    ]
    qp, ours, wrapped = ChordQp(12, PARAMS, QpSettings()), OsqpBackend(), WrappedOsqp()
    patterns = []
    for field in fields:
        data = qp.build(bent_chord(12, amp=0.3), field)
        patterns.append(data.pattern)
        result = ours.solve(qp, data)
        assert result.found and result.x is not None
        np.testing.assert_array_equal(result.x, wrapped.solve(qp, data))
    assert patterns[1] is patterns[0] and patterns[2] is not patterns[1]


def test_frozen_way_poses_do_not_move_in_the_qp() -> None:
    chord = Chord.straight(np.zeros(2), np.array([6.0, 0.0]), 5, Modification.SECOND)
    chord.pursued = 3
    field = ObstacleField(
        disc_centres=np.array([[1.0, 0.5], [4.0, 0.5]]), disc_radii_m=np.array([0.3, 0.3])
    )
    before = chord.poses.copy()
    QpUpdate().update(chord, field, PARAMS, 3)
    np.testing.assert_array_equal(chord.poses[:3], before[:3])
    assert np.abs(chord.poses[3:-1] - before[3:-1]).max() > 1e-3


@pytest.mark.parametrize("stem", [p.stem for p in sorted(PAPER.glob("fig[5-9]*.yaml"))])
def test_paper_scenarios_agree_between_force_and_qp(stem: str) -> None:
    """Same success and collision-freedom; per-robot path ratios within a tolerance.

    The tolerance: with 3 updates per sampling time the force method leaves most of a bend's
    relaxation undone (its slowest chord mode decays by ~0.2 % per update at M = 20), while the
    QP's Newton steps across the chord finish it. With ``first`` the chord restarts at the robot
    every sampling time and both follow nearly the same path (largest difference seen 0.066,
    figure 8). With ``basic`` and ``second`` the way poses ahead keep the shape an intruder
    pressed into them: in figures 7 and 9 the Scout leaves *through* PeopleBot's chord, the QP
    chord follows it the whole way while the force chord lags, and PeopleBot's detour differs by
    0.25 of the straight length. The bounds are those differences with a margin.
    """
    scenario = load_scenario(PAPER / f"{stem}.yaml")
    force, qp = solve(scenario, "force"), solve(scenario, "qp")
    assert qp.metrics.success == force.metrics.success
    assert qp.metrics.collisions == force.metrics.collisions == 0
    assert qp.solver_failures == 0
    tolerance = 0.1 if scenario.method.modification == "first" else 0.3
    for a, b in zip(force.robot_metrics, qp.robot_metrics, strict=True):
        assert abs(a.path_ratio - b.path_ratio) < tolerance, (a.name, a.path_ratio, b.path_ratio)


def test_a_failing_qp_is_counted_and_the_run_goes_on() -> None:
    # A hard clearance the trust region cannot reach: every QP near the disc is infeasible.
    data = scenario_dict(
        name="infeasible",
        method={"update": "qp", "d_safe": 0.6, "trust_region": 0.02},
        world={
            "bounds": [-5.0, -5.0, 5.0, 5.0],
            "obstacles": [{"circle": {"center": [0.0, 0.0], "radius": 0.5}}],
        },
    )
    result = solve(parse_scenario(data))
    assert result.solver_failures > 0
    assert result.times_s.size > 10  # the run went on
    assert result.run_row()["solver_failures"] == result.solver_failures


@pytest.mark.parametrize("update", ["force", "qp"])
def test_every_catalog_robot_around_static_obstacles(update: str) -> None:
    """Four lanes 1.8 m apart, one robot of each model, an obstacle off the middle of each lane.

    Every obstacle leaves room on the side it pushes the chord to (a gap narrower than about
    2 d_r between an obstacle and a wall is a potential-field trap for both updates), and every
    goal lies beyond d_r of walls and obstacles (docs/limitations.md).
    """
    lanes = [
        ("x", "xavier", 2.7),
        ("s", "scout2", 0.9),
        ("p", "peoplebot", -0.9),
        ("b", "bullwinkle", -2.7),
    ]
    robots = [
        {"name": n, "model": m, "priority": k + 1, "start": [-3.5, y, 0.0], "goal": [3.5, y, 0.0]}
        for k, (n, m, y) in enumerate(lanes)
    ]
    world = {
        "bounds": [-5.0, -4.5, 5.0, 4.5],
        "obstacles": [
            {"circle": {"center": [-1.0, 2.5], "radius": 0.3}},
            {"circle": {"center": [1.0, 1.0], "radius": 0.2}},
            {"polygon": [[-0.3, -1.2], [0.3, -1.2], [0.3, -0.7], [-0.3, -0.7]]},
            {"polygon": [[1.5, -2.6], [2.1, -2.2], [1.5, -1.8]]},
        ],
    }
    data = scenario_dict(
        name="catalog", time={"dt": 0.1, "limit": 60.0}, world=world, robots=robots
    )
    result = solve(parse_scenario(data), update)
    assert result.metrics.collisions == 0
    assert result.metrics.success
    assert result.solver_failures == 0
    assert min(r.path_ratio for r in result.robot_metrics) > 1.0  # everyone detoured
