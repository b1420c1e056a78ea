"""Deadlocks: detected when a robot stops gaining on its goal, resolved by a detour."""

from __future__ import annotations

import numpy as np

from qpcoord import parse_scenario, solve
from qpcoord.agents.factory import make_agents
from qpcoord.agents.planar import PlanarAgent, distance_to_polyline
from qpcoord.agents.protocol import Agent
from qpcoord.planning.guidance import GUIDANCE_MARGIN_M
from qpcoord.run.deadlocks import DeadlockMonitor, DeadlockSettings
from qpcoord.scenario.generate import scenario as generated
from qpcoord.scenario.schema import PAPER_D_R_M
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict


def parked_crowd(window: float) -> dict:
    """A robot whose way is barred by three higher-priority robots parked in a row."""
    wall = [[0.0, y] for y in (-0.65, 0.0, 0.65)]
    robots = [
        {"name": f"p{k}", "model": "xavier", "priority": 1, "start": [*c, 0.0], "goal": [*c, 0.0]}
        for k, c in enumerate(wall)
    ]
    robots.append({"name": "mover", "model": "xavier", "priority": 2,
                   "start": [-3.0, 0.0, 0.0], "goal": [3.0, 0.0, 0.0]})  # fmt: skip
    return scenario_dict(
        name="crowd", time={"dt": 0.1, "limit": 40.0}, robots=robots,
        method={"deadlock_window": window, "repulsion": "current"},
    )  # fmt: skip


def test_a_robot_barred_by_a_parked_crowd_is_rerouted_and_arrives() -> None:
    stuck = solve(parse_scenario(parked_crowd(window=0.0)))
    assert not stuck.robot_metrics[3].reached  # the chord alone balances in front of them
    freed = solve(parse_scenario(parked_crowd(window=3.0)))
    assert freed.robot_metrics[3].reached and freed.metrics.collisions == 0
    assert freed.run_row()["deadlocks_resolved"] >= 1


def test_the_monitor_waits_for_its_window_and_counts_only_what_progressed() -> None:
    s = parse_scenario(parked_crowd(window=3.0))
    world = StaticWorld.from_spec(s.world)
    agents = make_agents(s, "force", world)
    monitor = DeadlockMonitor(
        len(agents), s.method.d_r_for("force"), DeadlockSettings(window_s=3.0)
    )
    mover = agents[3]
    assert isinstance(mover, PlanarAgent)
    # Standing still in front of the crowd: nothing for 3 s, then a reroute around it.
    mover.state = type(mover.state)(-1.0, 0.0, 0.0)
    for step in range(30):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[3] == 0
    monitor.check(3.05, agents, 0.1)
    assert monitor.detected[3] == 1 and monitor.resolved[3] == 0
    assert np.abs(mover.chord.poses[:, 1]).max() > 0.9  # the new chord goes around the row
    mover.state = type(mover.state)(-0.5, 1.2, 0.0)  # progress after the reroute
    monitor.check(3.2, agents, 0.1)
    assert monitor.resolved[3] == 1
    assert monitor.detected[:3].sum() == 0  # parked robots are settled, never stuck


def stuck_before_the_row() -> tuple[list[Agent], DeadlockMonitor, PlanarAgent]:
    """The parked crowd's robot found stuck once in front of the row (within 2 d_r of it)."""
    s = parse_scenario(parked_crowd(window=3.0))
    agents = make_agents(s, "qp", StaticWorld.from_spec(s.world))
    monitor = DeadlockMonitor(len(agents), 0.3, DeadlockSettings(window_s=3.0))
    mover = agents[3]
    assert isinstance(mover, PlanarAgent)
    mover.state = type(mover.state)(-1.0, 0.0, 0.0)
    for step in range(32):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[3] == 1
    return list(agents), monitor, mover


def test_a_parked_robot_that_blocked_a_reroute_is_kept_out_of_later_ones() -> None:
    """Stuck in front of the parked row, the robot is rerouted around it; stuck again far back,
    out of reach of the row, it is still rerouted around the row (which stays parked), not
    straight through it; once the row moves off, it is forgotten."""
    agents, monitor, mover = stuck_before_the_row()
    mover.state = type(mover.state)(-2.5, 0.0, 0.0)  # backed away, 1.9 m from the row
    for step in range(32, 64):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[3] == 2
    assert np.abs(mover.chord.poses[:, 1]).max() > 0.9  # around the row, not through it
    for parked in agents[:3]:  # the row drives off its goals: no longer home
        assert isinstance(parked, PlanarAgent)
        here = parked.state
        parked.state = type(here)(here.x_m + 1.0, here.y_m, 0.0, (0.5, 0.0), 0.5)
    for step in range(64, 96):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[3] == 3
    assert np.abs(mover.chord.poses[:, 1]).max() < 1e-9  # nothing remembered in the way


def test_a_parked_robot_pushed_a_little_off_its_goal_is_still_remembered() -> None:
    """A parked robot pressed by the robot it blocks gives way a little and comes back: pushed
    off its goal by less than its radius (no longer settled) it stays among the blockers of the
    robot's later reroutes; pushed farther it is forgotten."""
    agents, monitor, mover = stuck_before_the_row()

    def push_row(by_m: float) -> None:
        for parked in agents[:3]:
            assert isinstance(parked, PlanarAgent)
            parked.state = type(parked.state)(parked.goal[0] + by_m, parked.goal[1], 0.0)
            assert not parked.settled(0.1)

    push_row(0.2)  # less than a Xavier's 0.305 m radius
    mover.state = type(mover.state)(-2.5, 0.0, 0.0)  # backed away, out of reach of the row
    for step in range(32, 64):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[3] == 2
    assert np.abs(mover.chord.poses[:, 1]).max() > 0.9  # around the row, not through it
    push_row(0.4)
    for step in range(64, 96):
        monitor.check(0.1 * step, agents, 0.1)
    assert monitor.detected[3] == 3
    assert np.abs(mover.chord.poses[:, 1]).max() < 1e-9  # forgotten: straight on


def gate(half_gap: float, model: str = "scout2") -> tuple[PlanarAgent, np.ndarray, np.ndarray]:
    """A robot at (-1, 0) bound for (3, 0), two parked Xaviers at (0, +-half_gap) across its
    way: the robot, their centres and radii."""
    robots = [
        {"name": f"p{k}", "model": "xavier", "priority": 1, "start": [0.0, y, 0.0],
         "goal": [0.0, y, 0.0]} for k, y in enumerate((half_gap, -half_gap))
    ] + [{"name": "mover", "model": model, "priority": 2, "start": [-1.0, 0.0, 0.0],
          "goal": [3.0, 0.0, 0.0]}]  # fmt: skip
    s = parse_scenario(scenario_dict(robots=robots))
    agents = make_agents(s, "force", StaticWorld.from_spec(s.world))
    mover = agents[2]
    assert isinstance(mover, PlanarAgent)
    return mover, np.array([[0.0, half_gap], [0.0, -half_gap]]), np.full(2, 0.305)


def test_a_tracked_base_is_rerouted_around_a_gap_it_could_only_thread() -> None:
    """A gap of 0.89 m between two parked robots fits a Scout (0.41 m and the margins) but
    leaves it less room than its pass radius beyond the margin: the tracked base's detour goes
    around them with that much more room; a holonomic Xavier, which follows its chord itself,
    goes through, as does the Scout where the robots stand farther apart."""
    tracked, centres, radii = gate(0.75)
    assert tracked.reroute(centres, radii)
    reach = 0.75 + 0.305 + 0.205 + tracked.pass_radius_m
    assert np.abs(tracked.chord.poses[:, 1]).max() > reach
    assert tracked.route is not None  # the ranges toward the parked robots follow the route
    holonomic, centres, radii = gate(0.75, "xavier")
    assert holonomic.pass_radius_m == 0.0 and holonomic.reroute(centres, radii)
    assert np.abs(holonomic.chord.poses[:, 1]).max() < 1e-9  # straight through the gap
    roomy, centres, radii = gate(1.5)
    assert roomy.reroute(centres, radii)
    assert np.abs(roomy.chord.poses[:, 1]).max() < 1e-9


def test_a_tracked_base_keeps_what_room_it_can_where_its_pass_radius_closes_every_way() -> None:
    """Blockers across the way, 0.95 m apart: a Scout (0.41 m wide) with the guidance margins
    fits through, but not with its 0.25 m pass radius on each side as well. Its detour keeps
    half of it from the blockers instead of passing them at the bare margin."""
    mover, _, _ = gate(0.75)
    ys = np.array([-4.65, -3.1, -1.55, 0.0, 1.55, 3.1, 4.65])  # 0.3 m discs, 0.95 m apart
    centres = np.stack([np.zeros(ys.size), ys], axis=1)
    radii = np.full(ys.size, 0.3)
    assert mover.pass_radius_m == 0.25 and mover.reroute(centres, radii)
    assert mover.route is not None
    kept = min(distance_to_polyline(c, mover.route) for c in centres) - 0.3 - 0.205
    margin = GUIDANCE_MARGIN_M
    assert margin + 0.5 * mover.pass_radius_m - 1e-3 <= kept < margin + mover.pass_radius_m


def test_a_blocked_way_falls_back_to_the_narrow_detour() -> None:
    """Blockers from wall to wall but for one narrow gap: the only path is through it."""
    mover, gate_centres, gate_radii = gate(0.75)
    ys = [1.65, -1.65, 2.95, -2.95, 4.25, -4.25]  # footprints 0.1 m apart, to the walls
    centres = np.vstack([gate_centres, [[0.0, y] for y in ys]])
    assert mover.reroute(centres, np.concatenate([gate_radii, np.full(len(ys), 0.6)]))
    assert mover.route is not None and np.abs(mover.route[:, 1]).max() < 0.2  # through y = 0
    assert np.abs(mover.chord.poses[:, 1]).max() < 0.2


def test_with_no_way_round_the_chord_is_laid_straight_and_reroute_says_so() -> None:
    """Blockers from wall to wall with no gap: no route exists; the chord is laid anew straight
    to the goal (a new chord all the same) and ``reroute`` reports that it found none."""
    mover, _, _ = gate(0.75)
    ys = np.arange(-4.5, 4.51, 0.9)  # 0.5 m discs, overlapping, wall to wall
    centres = np.stack([np.zeros(ys.size), ys], axis=1)
    before = mover.chord
    assert not mover.reroute(centres, np.full(ys.size, 0.5))
    assert mover.chord is not before
    assert mover.route is not None and mover.route.shape == (2, 2)
    np.testing.assert_allclose(mover.chord.poses[:, 1], 0.0, atol=1e-12)


def test_a_robot_held_in_a_corridor_gets_through_after_a_reroute() -> None:
    """Five robots swap ends of a corridor in two lanes (the generated family, Xavier), at the
    paper's repulsion range. Without deadlock resolution one of them is held short of its goal
    for good (4 of 5 arrive); with it, a reroute lays its chord anew and everyone arrives without
    contact."""
    g = generated("corridor", 5, 0, model="xavier")
    s = g.model_copy(update={"method": g.method.model_copy(update={"d_r": PAPER_D_R_M})})
    paper = s.model_copy(update={"method": s.method.model_copy(update={"deadlock_window": 0.0})})
    held = solve(paper, "qp")
    assert not held.metrics.success and held.metrics.collisions == 0
    freed = solve(s, "qp")
    assert freed.metrics.success and freed.metrics.collisions == 0
    assert freed.deadlocks_resolved is not None and freed.deadlocks_resolved.sum() >= 1


def two_lanes(update: str) -> dict:
    """Two lanes 1.2 m wide either side of a rack; a Xavier parked in the middle of the upper
    one, which leaves 0.3 m either side: a Scout whose shortest way runs along that lane has to
    take the lower one."""
    rack = [[-4.0, -0.4], [4.0, -0.4], [4.0, 0.4], [-4.0, 0.4]]
    robots = [
        {"name": "parked", "model": "xavier", "priority": 1, "start": [0.0, 1.0, 0.0],
         "goal": [0.0, 1.0, 0.0]},
        {"name": "scout", "model": "scout2", "priority": 2, "start": [-6.5, 1.0, 0.0],
         "goal": [6.5, 1.0, 0.0]},
    ]  # fmt: skip
    return scenario_dict(
        name="lanes", time={"dt": 0.1, "limit": 60.0}, robots=robots,
        world={"bounds": [-7.5, -1.6, 7.5, 1.6], "obstacles": [{"polygon": rack}]},
        method={"update": update},
    )  # fmt: skip


def test_a_robot_parked_across_the_way_far_ahead_is_a_blocker() -> None:
    """The Scout's chord runs along the upper lane through the parked Xavier, which leaves it no
    room beside the rack; the monitor counts the Xavier among the blockers while the Scout is
    still metres short of it, so the reroute takes the lower lane."""
    scenario = parse_scenario(two_lanes("qp"))
    agents = make_agents(scenario, "qp", StaticWorld.from_spec(scenario.world))
    monitor = DeadlockMonitor(len(agents), d_r_m=0.3, settings=DeadlockSettings(window_s=1.0),
                              world=StaticWorld.from_spec(scenario.world))  # fmt: skip
    scout = agents[1]
    assert isinstance(scout, PlanarAgent)
    assert np.abs(scout.chord.poses[:, 1] - 1.0).max() < 1e-9  # along the upper lane
    monitor.check(0.0, agents, 0.1)
    monitor.check(1.5, agents, 0.1)  # no progress for a window: stuck, 6 m short of it
    assert monitor.detected[1] == 1
    assert scout.chord.poses[:, 1].min() < -0.4  # rerouted along the lower lane


def test_a_scout_behind_a_robot_parked_in_its_lane_takes_the_other_and_arrives() -> None:
    result = solve(parse_scenario(two_lanes("qp")))
    assert result.robot_metrics[1].reached and result.metrics.collisions == 0
