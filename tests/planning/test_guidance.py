"""Guidance: straight where nothing is in the way, around a post, through the gap that
exists; and the static-field trap it removes (a top-priority robot behind a post)."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import LineString, MultiPolygon, Polygon

from qpcoord import parse_scenario, solve
from qpcoord.geometry import closest_on_segments, resample
from qpcoord.planning.guidance import GUIDANCE_MARGIN_M, PIN_CUT_M, Guidance
from qpcoord.scenario.schema import PAPER_D_R_M, World
from qpcoord.world.static import StaticWorld
from tests.conftest import scenario_dict

R = 0.305  # Xavier


def world(*circles: tuple[float, float, float]) -> StaticWorld:
    """The 10 m box with posts (a world alone: a wall of posts may cut any robot off)."""
    obstacles = [{"circle": {"center": [x, y], "radius": r}} for x, y, r in circles]
    spec = World.model_validate({"bounds": [-5.0, -5.0, 5.0, 5.0], "obstacles": obstacles})
    return StaticWorld.from_spec(spec)


def clearance(path: np.ndarray, centre: tuple[float, float], radius: float) -> float:
    """Smallest distance of the path's segments from a disc, minus the robot's radius."""
    c = np.array([centre])
    near = closest_on_segments(c, path[:-1], path[1:])[0]
    return float(np.linalg.norm(near - c, axis=1).min() - radius - R)


def test_straight_where_nothing_is_in_the_way() -> None:
    path = Guidance(world((0.0, 3.0, 0.5)), R).path(np.array([-3.0, 0.0]), np.array([3.0, 0.0]))
    np.testing.assert_array_equal(path, [[-3.0, 0.0], [3.0, 0.0]])


def test_around_a_post_with_the_margin() -> None:
    path = Guidance(world((0.0, 0.0, 0.5)), R).path(np.array([-3.0, 0.0]), np.array([3.0, 0.0]))
    assert path.shape[0] > 2
    gap = clearance(path, (0.0, 0.0), 0.5)
    assert GUIDANCE_MARGIN_M - 1e-6 <= gap < GUIDANCE_MARGIN_M + 0.05  # shortest: it hugs
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    assert 6.0 < length < 6.6  # about the arc around the grown disc, not a wide detour


@pytest.mark.parametrize(("half_gap", "through"), [(1.0, True), (0.35, False)])
def test_through_the_gap_that_exists(half_gap: float, through: bool) -> None:
    posts = world((0.0, half_gap + 0.3, 0.3), (0.0, -half_gap - 0.3, 0.3))
    path = Guidance(posts, R).path(np.array([-3.0, 0.0]), np.array([3.0, 0.0]))
    fits = 2 * half_gap >= 2 * (R + GUIDANCE_MARGIN_M)
    assert fits == through
    if through:
        np.testing.assert_array_equal(path, [[-3.0, 0.0], [3.0, 0.0]])
    else:
        assert np.abs(path[:, 1]).max() > half_gap + 0.6  # around a post


@pytest.mark.parametrize("end", ["start", "goal"])
def test_an_end_in_a_neck_is_left_the_way_it_was_entered(end: str) -> None:
    """A robot standing just past a gap 2 cm wider than itself on each side (the margin asks
    for 10 cm) is sent back out and around, not through the neck: the path comes no closer to
    either post than the end stands; the same for a goal in the neck."""
    half = R + 0.02
    posts = ((0.0, half + 0.3, 0.3), (0.0, -half - 0.3, 0.3))
    neck, far = np.array([0.15, 0.0]), np.array([-3.0, 0.0])
    start, goal = (neck, far) if end == "start" else (far, neck)
    path = Guidance(world(*posts), R).path(start, goal)
    stands = float(np.linalg.norm(neck - np.array(posts[0][:2]))) - 0.3 - R
    assert stands < GUIDANCE_MARGIN_M
    for x, y, r in posts:
        assert clearance(path, (x, y), r) >= stands - 2e-3
    assert np.abs(path[:, 1]).max() > half + 0.6  # around a post


def trap(guidance: bool, deadlock_window: float = 0.0, d_r: float | None = None) -> dict:
    posts = [[0.0, 0.0], [1.2, 1.0], [1.2, -1.0], [-1.2, 1.0], [-1.2, -1.0]]
    return scenario_dict(
        name="posts",
        time={"dt": 0.1, "limit": 40.0},
        world={
            "bounds": [-5.0, -5.0, 5.0, 5.0],
            "obstacles": [{"circle": {"center": c, "radius": 0.3}} for c in posts],
        },
        method={"guidance": guidance, "deadlock_window": deadlock_window}
        | ({} if d_r is None else {"d_r": d_r}),
        robots=[
            {"name": "xavier", "model": "xavier", "priority": 1,
             "start": [-3.5, 0.0, 0.0], "goal": [3.5, 0.0, 0.0]},
        ],
    )  # fmt: skip


@pytest.mark.parametrize("update", ["force", "qp"])
def test_the_static_field_trap_behind_a_post(update: str) -> None:
    """At the paper's range (0.8 m) the forces balance straight through five posts and the robot
    stalls; guided, it goes. Unguided but with deadlock resolution it goes too: the reroute lays
    the chord around the posts with the ranges of its new path, so Eq. 3 does not push it back
    into the trap. Guided at each update's default range, it goes as well."""
    paper = PAPER_D_R_M
    stuck = solve(parse_scenario(trap(guidance=False, d_r=paper)), update)
    assert not stuck.metrics.success
    assert stuck.trajectory("xavier")[-1, 0] < -1.0  # it never got past the first posts
    for d_r in (paper, None):
        guided = solve(parse_scenario(trap(guidance=True, d_r=d_r)), update)
        assert guided.metrics.success and guided.metrics.collisions == 0
    freed = solve(parse_scenario(trap(guidance=False, deadlock_window=3.0, d_r=paper)), update)
    assert freed.metrics.success and freed.run_row()["deadlocks_resolved"] >= 1


def test_route_says_when_there_is_no_path() -> None:
    """A wall of posts from side to side: ``route`` has no path, ``path`` falls back to the
    straight segment (a chord to start from all the same)."""
    posts = world(*[(0.0, y, 0.5) for y in np.arange(-4.5, 5.0, 0.9)])
    start, goal = np.array([-3.0, 0.0]), np.array([3.0, 0.0])
    assert Guidance(posts, R).route(start, goal) is None
    np.testing.assert_array_equal(Guidance(posts, R).path(start, goal), [start, goal])
    assert Guidance(world(), R).route(start, goal) is not None


def door_world(half_door: float) -> StaticWorld:
    """The 10 m box cut in two by a wall along ``x = 0``, with a door around ``y = 0``."""
    walls = [
        {"polygon": [[-0.15, -5.0], [0.15, -5.0], [0.15, -half_door], [-0.15, -half_door]]},
        {"polygon": [[-0.15, half_door], [0.15, half_door], [0.15, 5.0], [-0.15, 5.0]]},
    ]
    spec = World.model_validate({"bounds": [-5.0, -5.0, 5.0, 5.0], "obstacles": walls})
    return StaticWorld.from_spec(spec)


@pytest.mark.parametrize("end", ["start", "goal"])
def test_an_end_against_a_long_wall_is_led_out_of_the_margin_and_through_the_door(
    end: str,
) -> None:
    """A robot pressed 2 cm from a wall, 3 m from the door and from every corner (within the
    margin, where the free space is out of its end's reach): the path steps out to the free
    space and goes through the door. Before, it had no path, and its chord fell back to the
    straight segment through the wall (qp: two of eight robots swapping through a door pinned
    there for the whole run)."""
    against, far = np.array([-0.15 - R - 0.02, -3.0]), np.array([3.0, -3.0])
    start, goal = (against, far) if end == "start" else (far, against)
    door = door_world(0.75)
    path = Guidance(door, R).route(start, goal)
    assert path is not None
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    crossing = np.flatnonzero(np.diff(np.sign(path[:, 0])))[0]  # the segment that crosses x = 0
    assert abs(path[crossing, 1]) < 0.75 - R and abs(path[crossing + 1, 1]) < 0.75 - R
    # It never comes closer to the walls than the end stands.
    walls = MultiPolygon([Polygon(v) for v in door.polygons])
    assert LineString(path).distance(walls) - R >= 0.02 - 2e-3


def serpentine_world() -> StaticWorld:
    """A 12 x 8 m room with three thin walls across it, their 1.5 m gaps at the top, bottom
    and top in turn."""
    walls = [
        [[-3.15, -4.0], [-2.85, -4.0], [-2.85, 2.5], [-3.15, 2.5]],
        [[-0.15, -2.5], [0.15, -2.5], [0.15, 4.0], [-0.15, 4.0]],
        [[2.85, -4.0], [3.15, -4.0], [3.15, 2.5], [2.85, 2.5]],
    ]
    obstacles = [{"polygon": w} for w in walls]
    spec = World.model_validate({"bounds": [-6.0, -4.0, 6.0, 4.0], "obstacles": obstacles})
    return StaticWorld.from_spec(spec)


def test_a_chord_along_a_serpentine_keeps_pinned_corners_and_its_legs_clear_of_the_walls() -> None:
    """The path winds round three wall ends. Resampled evenly to 20 way poses its legs cut
    the corners so far that a robot following them would touch a wall (and the chord, pulled
    straight from there and resampled every step, slides through the wall); laid
    with pins every leg between two pins or ends lies in the free space that allows cutting
    ``PIN_CUT_M`` of the margin, so the chord pulled straight between its pins keeps clear."""
    serpentine = serpentine_world()
    guidance = Guidance(serpentine, R)
    path = guidance.path(np.array([-5.0, 2.5]), np.array([5.0, -2.5]))
    walls = MultiPolygon([Polygon(v) for v in serpentine.polygons])
    assert LineString(resample(path, 22)).distance(walls) < R - 0.1
    poses, pinned = guidance.chord_along(path, 20)
    assert poses.shape == (22, 2) and 3 <= pinned.sum() <= 12
    assert all(any(np.allclose(p, v) for v in path) for p in poses[pinned])  # corners of it
    stops = np.concatenate([poses[:1], poses[pinned], poses[-1:]])
    legs = LineString(stops)
    assert Guidance(serpentine, R, PIN_CUT_M).free.covers(legs)
    assert legs.distance(walls) - R >= GUIDANCE_MARGIN_M - PIN_CUT_M - 1e-3


def test_no_pins_where_nothing_static_is_in_the_way() -> None:
    guidance = Guidance(world((0.0, 3.0, 0.5)), R)
    path = guidance.path(np.array([-3.0, 0.0]), np.array([3.0, 0.0]))
    assert not guidance.pins(path).any()
    # A detour around something that is not static (here: a bent path in an empty box).
    bent = np.array([[-3.0, 0.0], [0.0, 1.5], [3.0, 0.0]])
    assert not guidance.pins(bent).any()


def test_no_pins_on_a_detour_from_a_robot_pressed_against_a_wall() -> None:
    """A robot pushed against a long wall, 2 cm from it, rerouted round a robot: its legs come
    no closer to the wall than it stands, so nothing is pinned; its path through the door to
    the other side of the wall is."""
    guidance = Guidance(door_world(0.75), R)
    face = -0.15 - R
    start, goal = np.array([face - 0.02, -3.0]), np.array([face - 0.02, -1.5])
    detour = np.array([start, [face - 0.6, -2.25], goal])
    assert not guidance.pins(detour).any()
    through = guidance.path(start, np.array([-face + 0.02, -3.0]))
    assert guidance.pins(through).any()


def _all_pairs_path(guidance: Guidance, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The shortest path on the visibility graph of the ends and the corners, every pair
    tested (no shared corner graph): what :meth:`Guidance.route` must find for ends in free
    space."""
    import networkx as nx
    import shapely

    nodes = [start, goal, *guidance.corners]
    graph = nx.Graph()
    for i in range(len(nodes)):
        for j in range(i + 1, len(nodes)):
            if guidance.free.covers(shapely.LineString([nodes[i], nodes[j]])):
                graph.add_edge(i, j, weight=float(np.linalg.norm(nodes[i] - nodes[j])))
    route = nx.astar_path(graph, 0, 1, heuristic=lambda u, v: float(
        np.linalg.norm(nodes[u] - nodes[v])), weight="weight")  # fmt: skip
    return np.array([nodes[k] for k in route])


def test_the_shared_corner_graph_gives_the_all_pairs_shortest_path() -> None:
    """In a warehouse (racks: corners that see each other across aisles), every robot's path
    from the guidance one world and radius share is the one every pair tested finds, and the
    shared guidance is one object per world content and radius."""
    from qpcoord.planning.guidance import world_key
    from qpcoord.scenario.generate import scenario as generated

    spec = generated("warehouse", 10, 4, racks="2x3", aisle=1.5)
    static = StaticWorld.from_spec(spec.world)
    guidance = Guidance.shared(static, R)
    assert Guidance.shared(StaticWorld.from_spec(spec.world), R) is guidance
    assert Guidance.shared(static, 0.205) is not guidance
    assert world_key(static) != world_key(static.with_discs(np.zeros((1, 2)), np.array([0.1])))
    turns = 0
    for robot in spec.robots:
        start, goal = np.array(robot.start.base[:2]), np.array(robot.goal.base[:2])
        path = guidance.path(start, goal)
        turns += path.shape[0] > 2  # around racks, not straight along an aisle
        np.testing.assert_array_equal(path, _all_pairs_path(guidance, start, goal))
    assert turns >= len(spec.robots) // 2
