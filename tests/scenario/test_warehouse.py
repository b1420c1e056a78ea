"""The warehouse family: racks where they should be, goals across, in aisles or staging slots,
every start and goal clear of every rack; its options and their errors; the makespan bound."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from qpcoord.cli import EXIT_INVALID, main
from qpcoord.planning.bounds import alone_times_s, makespan_lower_bound_s
from qpcoord.robots.catalog import CATALOG
from qpcoord.scenario import load_scenario, parse_scenario
from qpcoord.scenario.generate import generate
from qpcoord.scenario.warehouse import RACK_DEPTH_M, RACK_LENGTH_M, Layout, parse_racks

MEMBERS = [("3x4", 1.6, 18, 0), ("4x5", 1.4, 24, 3), ("2x6", 2.0, 12, 7)]


@pytest.mark.parametrize(("racks", "aisle", "robots", "seed"), MEMBERS)
def test_racks_aisles_and_goals_across(racks: str, aisle: float, robots: int, seed: int) -> None:
    data = generate("warehouse", robots, seed, racks=racks, aisle=aisle)
    columns, rows = parse_racks(racks)
    layout = Layout(columns, rows, aisle)
    shelves = [Polygon(o["polygon"]) for o in data["world"]["obstacles"]]
    assert len(shelves) == columns * rows
    assert all(s.area == pytest.approx(RACK_LENGTH_M * RACK_DEPTH_M, abs=1e-2) for s in shelves)
    # Neighbouring racks are an aisle apart, along y within a column and along x across columns.
    lows = sorted({round(s.bounds[1], 3) for s in shelves})
    assert np.diff(lows) == pytest.approx(RACK_DEPTH_M + aisle, abs=2e-3)
    lefts = sorted({round(s.bounds[0], 3) for s in shelves})
    assert np.diff(lefts) == pytest.approx(RACK_LENGTH_M + aisle, abs=2e-3)
    _, ymin, _, ymax = data["world"]["bounds"]
    assert ymax - ymin == pytest.approx(layout.height_m, abs=2e-3)  # the outer aisles' walls
    aisle_ys = {round(layout.aisle_y(a), 3) for a in range(rows + 1)}
    in_aisles = []
    for robot in data["robots"]:
        radius = CATALOG[robot["model"]].radius_m
        start, goal = np.array(robot["start"][:2]), np.array(robot["goal"][:2])
        for place in (start, goal):
            assert min(s.distance(Point(place)) for s in shelves) >= radius + 0.1
        assert np.sign(start[0]) == -np.sign(goal[0]) or abs(goal[0]) < layout.width_m / 2
        assert abs(start[0]) > layout.width_m / 2  # in a staging area
        assert robot["start"][2] == robot["goal"][2] == (0.0 if goal[0] > start[0] else 3.1416)
        if abs(goal[0]) < layout.width_m / 2:  # a picking goal: on an aisle's centre line
            assert round(goal[1], 3) in aisle_ys
            in_aisles.append((round(goal[1], 3), int((goal[0] + layout.width_m / 2) // (
                RACK_LENGTH_M + aisle))))  # fmt: skip
            assert np.sign(goal[0]) != np.sign(start[0]) or abs(goal[0]) < RACK_LENGTH_M / 2
    assert in_aisles and len(set(in_aisles)) == len(in_aisles)  # one per aisle segment
    assert generate("warehouse", robots, seed, racks=racks, aisle=aisle) == data


def test_the_widest_robot_must_fit_the_aisles() -> None:
    with pytest.raises(ValueError, match="too narrow"):
        generate("warehouse", 6, 0, aisle=0.7)
    generate("warehouse", 6, 0, aisle=0.7, model="scout2")  # 0.41 m wide


def test_the_command_line_writes_a_warehouse_and_refuses_nonsense(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["generate", "warehouse", "--robots", "12", "--racks", "2x3", "--aisle", "1.5"]
    assert main([*args, "--seed", "2", "--out", str(tmp_path), "--auto-priority"]) == 0
    (path,) = tmp_path.glob("*.yaml")
    assert path.read_text().startswith(
        "# qpcoord generate warehouse --robots 12 --seed 2 --auto-priority --racks 2x3 --aisle 1.5"
    )
    scenario = load_scenario(path)
    assert {r.priority for r in scenario.robots} == {"auto"}
    assert len(scenario.world.obstacles) == 6
    for bad, reason in ((["--racks", "3by4"], "racks must be COLUMNSxROWS"),
                        (["--racks", "0x4"], "at least 1x1")):  # fmt: skip
        assert main(["generate", "warehouse", "--robots", "4", *bad, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip()
        assert reason in err and "\n" not in err
    assert main(["generate", "circle", "--robots", "4", "--racks", "2x2", "--out",
                 str(tmp_path / "c")]) == EXIT_INVALID  # fmt: skip
    assert "shape a warehouse only" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_the_makespan_bound_is_the_slowest_robot_alone_on_its_shortest_path() -> None:
    """Open floor: the straight distance at top speed. Behind a rack: around it, longer than
    straight and no longer than over its corners plus the rounding of the grown corners."""
    base = {"name": "bound", "world": {"bounds": [-6, -6, 6, 6]}, "robots": [
        {"name": "a", "model": "xavier", "start": [-4, 0, 0], "goal": [4, 0, 0]},
        {"name": "b", "model": "scout2", "start": [0, -4, 0], "goal": [0, 5, 0]},
    ]}  # fmt: skip
    open_floor = parse_scenario(base, source="bound")
    assert alone_times_s(open_floor) == pytest.approx([8 / 0.6, 9 / 1.0])
    assert makespan_lower_bound_s(open_floor) == pytest.approx(8 / 0.6)
    rack = [[-0.4, -2.0], [0.4, -2.0], [0.4, 2.0], [-0.4, 2.0]]
    world = {"bounds": [-6, -6, 6, 6], "obstacles": [{"polygon": rack}]}
    walled = parse_scenario(base | {"world": world}, source="bound")
    r = CATALOG["xavier"].radius_m
    over_corners = 2 * np.hypot(4 - 0.4 - r, 2 + r) + 2 * (0.4 + r)  # a box around the grown rack
    straight_around = 2 * np.hypot(4, 2 + r)  # the grown rack's far corners, as the crow flies
    assert straight_around / 0.6 < alone_times_s(walled)[0] <= over_corners / 0.6
